"""From a spec file to a validated `Spec`: the one path `run`, `validate` and `sweep` share.

1. `read_spec_data(path, overrides)`: the YAML file (read safely by the store), with `--set` applied.
2. `point_data(data, base_dir, point)`: a sweep point's values set, then the files the spec names
   (robot.urdf) read in beside it, so stages never touch disk and the files enter the cache key.
3. `validate(data)`: every problem at once, one line each: sections a selected stage needs that are
   missing and unknown stage names (both from the registry), every field (the pure `spec.parse`),
   then the stages' own feasibility checks (`Stage.check`: loading a URDF, inverse kinematics).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pnsa_cli import spec as spec_mod
from pnsa_cli.errors import SpecError
from pnsa_cli.spec import Spec
from pnsa_cli.tracking import store

if TYPE_CHECKING:
    from pnsa_cli.pipeline.graph import Registry

# The registry (every stage module and the numerics they import) is loaded only once a spec file has
# been read: a spec that fails to read or parse as YAML is reported at once, without that import.


def read_spec_data(path: Path, overrides: list[str] | None = None, problems: list[tuple[str, str]] | None = None) -> dict[str, Any]:
    """The spec file's plain data with the `--set path=value` overrides applied.

    problems -- where given, an override that cannot be applied (no `=`, a path inside a value) is added
                there instead of raised, and the others still apply: `validate(data, earlier=problems)` then
                reports it together with every problem of the rest, one line each
    """
    data = store.read_spec_file(path)
    if not overrides:
        return data
    if problems is None:
        return spec_mod.apply_overrides(data, overrides)
    data, found = spec_mod.apply_overrides_partly(data, overrides)
    problems.extend(found)
    return data


def point_data(data: dict[str, Any], base_dir: Path, point: dict[str, Any] | None = None) -> dict[str, Any]:
    """Spec data with a sweep point's values set and the referenced files (robot.urdf) read in."""
    for path, value in (point or {}).items():
        data = spec_mod.set_value(data, path, value)
    return store.attach_referenced_files(data, base_dir)


def load_spec_data(path: Path, overrides: list[str] | None = None, point: dict[str, Any] | None = None,
                   problems: list[tuple[str, str]] | None = None) -> dict[str, Any]:
    """read_spec_data then point_data: what `pnsa run` and `pnsa validate` hand to `validate`."""
    return point_data(read_spec_data(path, overrides, problems), path.parent, point)


def section_problems(data: Any, registry: Registry | None = None) -> list[tuple[str, str]]:
    """Unknown stage names, and sections that a selected stage needs but the spec lacks.

    Found on the raw data, so they are reported together with the field problems. Derived from the
    registry: every selected stage (those `stages:` names or whose section is present, and the stages
    they need) reads its own section and its `requires`.
    """
    from pnsa_cli.pipeline import graph

    registry = graph.STAGES if registry is None else registry
    if not isinstance(data, dict):
        return []
    table = graph.by_name(registry)
    problems: list[tuple[str, str]] = []
    stages = data.get("stages")
    names = None
    if isinstance(stages, list):
        names = []
        for i, name in enumerate(stages):
            if isinstance(name, str) and name not in table:
                close = difflib.get_close_matches(name, list(table), n=1, cutoff=0.6)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (have: {', '.join(table)})"
                problems.append((f"stages.{i}", f"unknown stage '{name}'{hint}"))
            elif isinstance(name, str):
                names.append(name)
    if any(k not in Spec.model_fields for k in data):  # a misspelled section: its own line says so already
        return problems
    selected = graph.selected_names(names, data.get, registry)
    direct = set(names) if names is not None else {s.name for s in registry if data.get(s.section) is not None}
    readers: dict[str, list[str]] = {}  # missing section -> the selected stages that read it, in registry order
    for stage in registry:
        if stage.name not in selected:
            continue
        for section in (stage.section, *stage.requires):
            if data.get(section) is None and stage.name not in readers.setdefault(section, []):
                readers[section].append(stage.name)
    for section, names_ in readers.items():
        if not names_:
            continue
        hint = ("; a spec of several tasks (tasks:) runs the tasks stage: give stages: [tasks]"
                if section == "task" and data.get("tasks") is not None else "")  # fmt: skip
        if len(names_) == 1:
            by = "" if names_[0] in direct else _wanted_by(names_[0], direct, registry)
            problems.append((section, f"required field is missing (read by the {names_[0]} stage{by}){hint}"))
        else:
            problems.append((section, f"required field is missing (read by the {', '.join(names_[:-1])} and {names_[-1]} stages){hint}"))
    return spec_mod.unique(problems)


def _wanted_by(name: str, direct: set[str], registry: Registry) -> str:
    """', which the X stage needs' for a stage selected only because a directly selected stage needs it."""
    from pnsa_cli.pipeline import graph

    for stage in registry:
        if stage.name in direct and name in graph.selected_names([stage.name], lambda _: None, registry):
            return f", which the {stage.name} stage needs"
    return ""


def validate(data: Any, registry: Registry | None = None, earlier: list[tuple[str, str]] | tuple = ()) -> Spec:
    """The validated Spec, or SpecError with every problem (field paths, one line each).

    earlier -- problems found before (overrides that could not be applied), reported first with the rest
    """
    from pnsa_cli.pipeline import graph

    registry = graph.STAGES if registry is None else registry
    problems = [*earlier, *section_problems(data, registry)]
    spec, found = spec_mod.parse_model(data)
    problems += found
    if spec is not None and not problems_block_checks(problems):
        for stage in graph.select(spec, registry):
            if stage.check is not None:
                problems += stage.check(spec)
    if problems or spec is None:
        raise SpecError(spec_mod.unique(problems))
    return spec


def problems_block_checks(problems: list[tuple[str, str]]) -> bool:
    """A missing section leaves a stage's check nothing to check; other problems do not stop it."""
    return any(message.startswith("required field is missing") for _, message in problems)


def load_spec(path: Path, overrides: list[str] | None = None, registry: Registry | None = None) -> Spec:
    """The validated Spec of a spec file (with `--set` overrides): `pnsa run` and `pnsa validate`."""
    earlier: list[tuple[str, str]] = []
    data = load_spec_data(path, overrides, problems=earlier)
    return validate(data, registry, earlier)
