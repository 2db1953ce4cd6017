"""Property-based validation (hypothesis): any spec data is accepted or rejected with field paths, never a crash.

tests/test_spec.py already checks one bad value at a known leaf; here the specs are random:
- valid specs drawn from the declared bounds of every numeric field (pydantic metadata of spec/models.py) must be
  accepted with exactly the drawn values;
- random mutations anywhere in a valid spec (replace, delete, add a key, junk subtree), random override
  strings and random YAML text must give a `Spec` or a `SpecError` whose every line starts with a dotted
  field path into the data (or, for a whole-file problem, a reason) and is one short line -- any other
  exception is a crash.
"""

from __future__ import annotations

import copy
import math
from typing import Any, get_args

import annotated_types as at
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pnsa_cli import spec as spec_mod
from pnsa_cli.errors import SpecError
from pnsa_cli.spec.messages import path_part
from pnsa_cli.tracking import store
from tests.robustness.conftest import MECH_SPEC

BASE = yaml.safe_load(MECH_SPEC.read_text())
SECTIONS = {
    ("actuator", "leaf"): spec_mod.LeafSpring,
    ("actuator", "extension_spring"): spec_mod.ExtensionSpring,
    ("actuator", "cam"): spec_mod.Cam,
    ("actuator",): spec_mod.Actuator,
    ("analytic",): spec_mod.Analytic,
    ("mechanism",): spec_mod.Mechanism,
}


def _bounds(info) -> dict[str, float]:
    out = {}
    for m in info.metadata:
        for key in ("gt", "ge", "lt", "le"):
            if isinstance(m, getattr(at, key.capitalize())):
                out[key] = getattr(m, key)
    return out


def _value_strategy(info) -> st.SearchStrategy | None:
    b = _bounds(info)
    kinds = {info.annotation, *get_args(info.annotation)} & {int, float}  # an optional number (float | None) too
    if kinds == {int}:
        return st.integers(int(b.get("ge", b.get("gt", -(10**6)) + 1)), int(b.get("le", b.get("lt", 10**6) - 1)))
    if kinds == {float}:
        lo, hi = b.get("ge", b.get("gt", -1e6)), b.get("le", b.get("lt", 1e6))
        return st.floats(lo, hi, exclude_min="gt" in b, exclude_max="lt" in b, allow_nan=False)
    return None


NUMERIC_LEAVES = [
    (path + (name,), strat)
    for path, model in SECTIONS.items()
    for name, info in model.model_fields.items()
    if (strat := _value_strategy(info)) is not None
]


def _set(data: dict, path: tuple, value: Any) -> None:
    node = data
    for part in path[:-1]:
        node = node.setdefault(part, {})
    node[path[-1]] = value


def _get(data: dict, path: tuple) -> Any:
    node = data
    for part in path:
        node = node[part]
    return node


@st.composite
def valid_specs(draw) -> tuple[dict, dict]:
    data = copy.deepcopy(BASE)
    chosen = {}
    for path, strat in NUMERIC_LEAVES:
        if draw(st.booleans()):
            value = draw(strat)
            _set(data, path, value)
            chosen[path] = value
    return data, chosen


def _relations_hold(data: dict) -> bool:
    """The drawn values respect the cross-field rules of spec/__init__.py (datasheet settings within q_m_max)."""
    m = data.get("mechanism", {})
    return max(m.get("datasheet_settings", [0.0, 0.3, 0.6, 0.9])) <= m.get("q_m_max", 0.9) + 1e-12


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_specs())
def test_values_inside_the_declared_bounds_are_accepted_exactly(drawn):
    data, chosen = drawn
    try:
        parsed = spec_mod.parse(data)
    except SpecError as exc:
        # the only rule the per-field bounds cannot express: the datasheet must stay inside the modelled range
        assert not _relations_hold(data), exc.lines()
        assert exc.lines() == [
            f"mechanism.datasheet_settings: must stay <= mechanism.q_m_max = {data['mechanism']['q_m_max']:g}"
        ]
        return
    for path, value in chosen.items():
        got = parsed
        for part in path:
            got = getattr(got, part)
        assert got == value and type(got) is type(value), (path, got, value)


# Any key at all, including the ones that once broke the one-line rule: a newline (now shown as its repr)
# and names like pydantic's own location tags ('literal', 'function-...'), regressions of corpus cases
# newline-in-key, key-named-literal and key-named-function.
KEYS = st.text(max_size=10) | st.sampled_from(["literal", "function-after", "leaf\nL0"])
JUNK = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**20), 10**20)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=30),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(KEYS, children, max_size=4),
    max_leaves=12,
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out


ALL_PATHS = _paths(BASE)


@st.composite
def mutated_specs(draw) -> dict:
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(ALL_PATHS))
        try:
            parent = _get(data, path[:-1]) if len(path) > 1 else data
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced the parent
        if not isinstance(parent, dict | list):
            continue
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        key = path[-1]
        if isinstance(parent, list) and not (isinstance(key, int) and key < len(parent)):
            continue
        if isinstance(parent, dict) and key not in parent and action != "add":
            continue
        if action == "replace":
            parent[key] = draw(JUNK)
        elif action == "delete":
            del parent[key]
        elif isinstance(parent, dict):
            parent[draw(KEYS.filter(bool))] = draw(JUNK)
    return data


def assert_clean_rejection(exc: SpecError, data: Any) -> None:
    keys = set(map(str, data)) if isinstance(data, dict) else set()
    # a key that is not printable is shown as its repr, so that its problem stays on one line
    top = set(spec_mod.Spec.model_fields) | keys | {repr(k) for k in keys if not k.isprintable()}
    assert exc.problems, "a SpecError without a problem"
    for path, message in exc.problems:
        line = f"{path}: {message}" if path else message
        assert "\n" not in line and len(line) < 400, line
        assert message, line
        if path:  # a key may itself contain dots: the path starts with a top-level key, whole
            assert any(path == k or path.startswith(f"{k}.") for k in top), (path, sorted(top))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_specs())
def test_random_mutations_are_accepted_or_rejected_with_field_paths(data):
    try:
        spec_mod.parse(data)
    except SpecError as exc:
        assert_clean_rejection(exc, data)


@settings(max_examples=200, deadline=None)
@given(JUNK)
def test_any_data_at_all_is_accepted_or_rejected_cleanly(data):
    try:
        spec_mod.parse(data)
    except SpecError as exc:
        assert_clean_rejection(exc, data)


OVERRIDE = st.tuples(
    st.sampled_from([".".join(map(str, p)) for p in ALL_PATHS] + ["", ".", "a..b", "actuator.leaf.L0.x", "zz"]),
    st.sampled_from(["=", "", "=="]),
    st.text(max_size=20)
    | st.sampled_from(["[1, 2", "{a: 1}", ".nan", "-.inf", "yes", "0x10", "1e400", "!!python/name:os"]),
).map("".join)


@settings(max_examples=200, deadline=None)
@given(st.lists(OVERRIDE, min_size=1, max_size=3))
def test_random_overrides_are_accepted_or_rejected_with_field_paths(overrides):
    try:
        spec_mod.parse(spec_mod.apply_overrides(BASE, overrides))
    except SpecError as exc:
        # a key that is not printable is named as its repr, so one line stays one line (spec/messages.path_part)
        top = set(spec_mod.Spec.model_fields) | {"--set"} | {path_part(o.split("=", 1)[0].strip()) for o in overrides}
        for path, message in exc.problems:
            assert message and "\n" not in message
            assert not path or any(path == k or path.startswith(f"{k}.") for k in top), path


YAML_TOKENS = st.sampled_from(
    ["name: x\n", "a: &a [1, 2]\n", "b: *a\n", "- 1\n", "  k: v\n", "!!python/object:os.system\n", "? [1]\n: 2\n",
     "{", "}", "[", "]", "&x ", "*x ", "*y", "'", '"', "\t", ": ", "---\n", "...\n", "%YAML 1.1\n",
     "!!binary |\n  AAAA\n",
     "\x00", "\x07", "\ufeff", "1e400\n", ".nan\n", "<<: *a\n", "name: x\nname: y\n"]
)  # fmt: skip


def _load_then_parse(text: str) -> None:
    try:
        data = store.parse_spec_text(text, source="spec.yaml")
    except SpecError as exc:
        (line,) = exc.lines()
        assert line.startswith("spec.yaml: ") and "\n" not in line
        return
    try:
        spec_mod.parse(data)
    except SpecError as exc:
        assert_clean_rejection(exc, data)


PRINTABLE = st.text(st.characters(blacklist_categories=("Cc", "Cs")), max_size=8)

@settings(max_examples=300, deadline=None)
@given(st.lists(YAML_TOKENS | PRINTABLE, max_size=12).map("".join))
def test_random_printable_yaml_text_never_crashes_the_loader(text):
    _load_then_parse(text)


@settings(max_examples=300, deadline=None)
@given(st.lists(YAML_TOKENS | st.text(max_size=8), max_size=12).map("".join))
def test_any_yaml_text_never_crashes_the_loader(text):
    _load_then_parse(text)


def test_bound_strategies_cover_every_numeric_field():
    """The valid-spec generator reads every numeric field of the sections it draws (none silently skipped)."""
    numeric = {
        path + (n,)
        for path, model in SECTIONS.items()
        for n, info in model.model_fields.items()
        if {info.annotation, *get_args(info.annotation)} & {int, float}
    }
    assert numeric == {p for p, _ in NUMERIC_LEAVES}
    assert len(numeric) >= 20
    assert all(math.isfinite(v) for p, _ in NUMERIC_LEAVES for v in _bounds(_field(p)).values())


def _field(path: tuple):
    model = SECTIONS[path[:-1]]
    return model.model_fields[path[-1]]
