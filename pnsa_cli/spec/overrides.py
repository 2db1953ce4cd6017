"""Spec data edits and views: ``--set path=value`` overrides, sweep points, resolved values, the JSON Schema."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import yaml

from pnsa_cli.errors import SpecError
from pnsa_cli.spec.models import Spec


def set_value(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of spec data with the dotted path set to value (missing sections created).

    The one way pnsa edits spec data: `--set` overrides and the values of a sweep point both use it.
    """
    out = copy.deepcopy(data)
    node = out
    parts = path.split(".")
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise SpecError([(path, f"cannot set inside '{part}', which is not a section")])
        node = child
    node[parts[-1]] = copy.deepcopy(value)
    return out


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``path=value`` overrides (value read as a YAML scalar or flow list) to a copy of data.

    Every bad override is reported at once, one line each.
    """
    out, problems = apply_overrides_partly(data, overrides)
    if problems:
        raise SpecError(problems)
    return out


def apply_overrides_partly(data: dict[str, Any], overrides: Sequence[str]) -> tuple[dict[str, Any], list[tuple[str, str]]]:
    """(a copy of data with every override that can be applied, a problem for each that cannot).

    So that a caller reports the overrides that cannot be applied together with what validation finds in
    the others' values, instead of only the first kind.
    """
    out = data
    problems: list[tuple[str, str]] = []
    for item in overrides:
        if "=" not in item:
            problems.append(("--set", f"expected path=value, got {item!r}"))
            continue
        path, raw = item.split("=", 1)
        path = path.strip()
        if not path or any(not part for part in path.split(".")):
            problems.append(("--set", f"empty field path in {item!r}"))
            continue
        try:
            value = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            value = raw
        try:
            out = set_value(out, path, value)
        except SpecError as exc:
            problems += exc.problems
    return (copy.deepcopy(out) if out is data else out), problems


def json_schema(stage_names: Sequence[str] = ()) -> dict[str, Any]:
    """JSON Schema of the spec, for editors (`pnsa schema > specs/schema.json`).

    stage_names: the registry's stage names, offered as the allowed items of `stages`.
    """
    schema = Spec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "pnsa design spec"
    if stage_names:
        stages = schema["properties"]["stages"]
        for branch in stages.get("anyOf", [stages]):
            if branch.get("type") == "array":
                branch["items"] = {**branch["items"], "enum": list(stage_names)}
    return schema


def resolved_dict(spec: Spec) -> dict[str, Any]:
    """The spec with every default filled, as plain JSON-compatible data."""
    return spec.model_dump(mode="json")


def section_values(spec: Spec, paths: tuple[str, ...]) -> dict[str, Any]:
    """The resolved values at the given dotted paths (what a stage reads)."""
    data = resolved_dict(spec)
    out: dict[str, Any] = {}
    for path in paths:
        node: Any = data
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        out[path] = node
    return out
