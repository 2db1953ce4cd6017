"""The design spec: pydantic v2 models per section, validated once, SI units in every field.

A spec is YAML on disk (`tracking.store.read_spec_file` reads it safely); `parse(data)` turns the
plain dict into a `Spec` or raises `SpecError` listing every problem at once, one per field path,
e.g. ``actuator.cam.k_c: must be > 0 N/m (got -5)``. `apply_overrides` handles ``--set a.b=value``.
"""

from __future__ import annotations

import difflib
import math
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator
from pydantic.fields import FieldInfo

from pnsa_cli.errors import SpecError

STAGE_NAMES = ("analytic",)


def quantity(unit: str, description: str, default: Any = ..., **constraints: Any) -> Any:
    """A numeric spec field whose description ends with its SI unit, e.g. ``[N/m]``."""
    return Field(default, description=f"{description} [{unit}]", json_schema_extra={"unit": unit}, **constraints)


def count(description: str, default: Any = ..., **constraints: Any) -> Any:
    """An integer spec field (a number of points, intervals, iterations): dimensionless, unit [1]."""
    return quantity("1", description, default, **constraints)


class Section(BaseModel):
    """Every spec section rejects unknown keys, non-finite numbers, and booleans where a number is due."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, frozen=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        # YAML reads yes/no/on/off/true as booleans, and pydantic would take them as 1.0 and 0.0.
        if isinstance(value, bool) and info.field_name is not None:
            annotation = cls.model_fields[info.field_name].annotation
            if annotation in (float, int):
                want = "an integer" if annotation is int else "a number"
                raise ValueError(f"must be {want}{_unit(cls.model_fields[info.field_name])} (got {value!r})")
        return value


class LeafSpring(Section):
    """The variable-length leaf spring of the positive-stiffness mechanism (Braun 2018, Fig. 5)."""

    L0: float = quantity("m", "Total (effective) length of the leaf spring, Fig. 5(b)", gt=0, le=2.0)
    E: float = quantity("Pa", "Young's modulus of the leaf material", gt=1e6, le=2e12)
    I: float = quantity("m^4", "Total area moment of inertia of the leaf stack", gt=0, le=1e-4)


class ExtensionSpring(Section):
    """The extension springs at the leaf's free end (Braun 2018, Fig. 5(a), green)."""

    k_e: float = quantity("N/m", "Stiffness of the extension springs", ge=0, le=1e7)
    F_e0: float = quantity("N", "Pretension force of the extension springs", ge=0, le=1e5)


class Cam(Section):
    """The eccentric circular cam and roller follower of the negative-stiffness mechanism (Fig. 6)."""

    R: float = quantity("m", "Cam radius", gt=0, le=1.0)
    r: float = quantity("m", "Cam follower (roller) radius", gt=0, le=1.0)
    k_c: float = quantity("N/m", "Stiffness of the compression spring", gt=0, le=1e8)


class Actuator(Section):
    """The prototype positive-negative stiffness actuator of Braun 2018, Section IV."""

    leaf: LeafSpring
    extension_spring: ExtensionSpring
    cam: Cam
    a: float = quantity("m", "Lever arm OA of the output link, Fig. 5(a) (not given in the paper)", gt=0, le=1.0)
    e: float = quantity("m", "Connector length AB, Fig. 5(a) (not given in the paper)", ge=0, le=1.0)


class MinimalModel(Section):
    """Coefficients of the minimal PNSA f_a = -(k_0 + k_1 q_m) q + k_3 q^3 (Braun 2018, Section III)."""

    k_0: float = quantity("Nm/rad", "Stiffness at q_m = 0 (negative for a PNSA)")
    k_1: float = quantity("Nm/rad", "Slider gain of the stiffness", gt=0)
    k_3: float = quantity("Nm/rad^3", "Cubic coefficient (negative: softening)")


class Analytic(Section):
    """Settings of the analytic (small-deflection) PNSA stage (Braun 2018, Sections III-IV)."""

    q_m_points: int = count("Slider positions in the stiffness table over [0, q_m_max]", 101, ge=3, le=100_001)
    q_m_max: float = quantity("1", "Largest slider position tabulated (the stiffness diverges at 1)", 0.95, gt=0, lt=1)
    q_max: float = quantity("rad", "Half-range of output deflection in the torque curves", 0.5, gt=0, le=math.pi / 2)
    q_points: int = count("Deflection points per torque curve", 121, ge=3, le=100_001)
    q_m_curves: list[Annotated[float, Field(ge=0, lt=1)]] = Field(
        default_factory=lambda: [0.0, 0.2, 0.4, 0.6, 0.8],
        description="Slider positions of the torque-deflection family [1]",
        min_length=1,
        max_length=50,
    )
    minimal: MinimalModel | None = Field(
        None,
        description="Minimal-model coefficients; when omitted they are derived from the prototype's analytic "
        "model at its bifurcation point (normal form: k_1 = dk_a/dq_m, k_0 = -k_1 q_m0, k_3 = k_I3 + k_II3)",
    )


class Spec(Section):
    """A pnsa design: which stages to run and the sections they read."""

    name: str = Field(
        description="Short name of the design, used in run ids",
        min_length=1,
        max_length=64,
        pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
    )
    description: str = Field("", description="Free text shown in the report", max_length=10_000)
    stages: list[Literal[STAGE_NAMES]] | None = Field(  # type: ignore[valid-type]
        None, description="Stages to run (their dependencies are added); default: every stage whose section is present"
    )
    notes: dict[str, str] = Field(
        default_factory=dict,
        description="Choices the spec makes where the papers are silent: spec field path -> reason (shown in the report)",
    )
    actuator: Actuator | None = None
    analytic: Analytic | None = None


# ----------------------------------------------------------------------------------------------
# Validation with one readable line per problem


def lookup_field(model: type[BaseModel], loc: list[str | int]) -> FieldInfo | None:
    """The FieldInfo at a dotted location of a model, following nested sections, or None."""
    info: FieldInfo | None = None
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(current, type) and issubclass(current, BaseModel)) or part not in current.model_fields:
            return None
        info = current.model_fields[part]
        current = _section_type(info.annotation)
    return info


def _section_type(annotation: Any) -> Any:
    args = getattr(annotation, "__args__", None)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in args or ():
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return annotation


def _unit(info: FieldInfo | None) -> str:
    extra = info.json_schema_extra if info is not None and isinstance(info.json_schema_extra, dict) else {}
    unit = extra.get("unit", "")
    return "" if unit in ("", "1") else f" {unit}"


def _short(value: Any) -> str:
    """repr of a bad input, bounded: a list or mapping is described, never expanded."""
    if isinstance(value, dict | list | tuple):
        return f"a {type(value).__name__} of {len(value)} item(s)"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _num(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _message(err: dict[str, Any], model: type[BaseModel]) -> tuple[str, str]:
    loc = [p for p in err["loc"] if not (isinstance(p, str) and (p.startswith("function-") or p == "literal"))]
    path = ".".join(str(p) for p in loc)
    kind = err["type"]
    ctx = err.get("ctx", {}) or {}
    got = err.get("input")
    info = lookup_field(model, loc)
    unit = _unit(info)
    if kind == "extra_forbidden":
        parent = lookup_field(model, loc[:-1]) if len(loc) > 1 else None
        parent_model = _section_type(parent.annotation) if parent is not None else model
        names = list(parent_model.model_fields) if isinstance(parent_model, type) else []
        close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(names)})"
        return path, f"unknown field{hint}"
    if kind == "missing":
        return path, "required field is missing"
    bounds = {
        "greater_than": (">", "gt"),
        "greater_than_equal": (">=", "ge"),
        "less_than": ("<", "lt"),
        "less_than_equal": ("<=", "le"),
    }
    if kind in bounds:
        op, key = bounds[kind]
        return path, f"must be {op} {_num(ctx.get(key))}{unit} (got {_short(got)})"
    if kind == "finite_number":
        return path, f"must be a finite number (got {_short(got)})"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        want = "an integer" if kind.startswith("int") else "a number"
        return path, f"must be {want}{unit} (got {_short(got)})"
    if kind == "value_error":
        text = str(ctx.get("error", err["msg"]))
        if ": " in text and not path:
            head, tail = text.split(": ", 1)
            return head, tail
        return path, text
    msg = err["msg"]
    return path, f"{msg[0].lower()}{msg[1:]} (got {_short(got)})" if got is not None else msg


def cross_checks(data: dict[str, Any]) -> list[tuple[str, str]]:
    """Problems that involve more than one field, found on the raw data so they are reported together
    with the field problems (pydantic runs model validators only once every field is valid)."""
    problems: list[tuple[str, str]] = []
    misspelled_section = any(k not in Spec.model_fields for k in data)  # its own line says so already
    if data.get("analytic") is not None and data.get("actuator") is None and not misspelled_section:
        problems.append(("actuator", "required field is missing (the analytic stage models this actuator)"))
    notes = data.get("notes")
    if isinstance(notes, dict):
        for path in notes:
            if not isinstance(path, str) or lookup_field(Spec, path.split(".")) is None:
                problems.append(("notes", f"'{path}' is not a spec field"))
    return problems


def parse(data: Any) -> Spec:
    """Validate a plain dict as a Spec; raise SpecError with every problem, one per field path."""
    if not isinstance(data, dict):
        raise SpecError([("", f"a spec must be a mapping of sections, got {type(data).__name__}")])
    problems = cross_checks(data)
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        problems += [_message(e, Spec) for e in exc.errors(include_url=False)]
        spec = None
    if problems:
        raise SpecError(sorted(set(problems), key=problems.index))
    return spec


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``path=value`` overrides (value read as a YAML scalar or flow list) to a copy of data."""
    out = _deep_copy(data)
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
        node = out
        parts = path.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                problems.append((path, f"cannot set inside '{part}', which is not a section"))
                break
            node = child
        else:
            node[parts[-1]] = value
    if problems:
        raise SpecError(problems)
    return out


def _deep_copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def json_schema() -> dict[str, Any]:
    """JSON Schema of the spec, for editors (`pnsa schema > specs/schema.json`)."""
    schema = Spec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "pnsa design spec"
    return schema


def resolved_dict(spec: Spec) -> dict[str, Any]:
    """The spec with every default filled, as plain JSON-compatible data."""
    return spec.model_dump(mode="json")


def section_values(spec: Spec, paths: tuple[str, ...]) -> dict[str, Any]:
    """The resolved values at the given top-level section paths (what a stage reads)."""
    data = resolved_dict(spec)
    out: dict[str, Any] = {}
    for path in paths:
        node: Any = data
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        out[path] = node
    return out
