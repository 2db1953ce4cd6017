"""The stage registry: which stages a spec selects, in what order, and what their cache keys depend on.

Expected behaviour from pnsa_cli/pipeline/graph.py's docstrings and issue 2 ("changing one value
reruns only the stages that read it and those downstream").
"""

from __future__ import annotations

import copy
import dataclasses
from types import SimpleNamespace

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli import spec as spec_mod
from pnsa_cli.pipeline import graph
from tests.conftest import SMALL_SPEC

BASE = yaml.safe_load(SMALL_SPEC.read_text())


def parse(change=None):
    data = copy.deepcopy(BASE)
    if change:
        change(data)
    return spec_mod.parse(data)


def key(spec, stage="analytic", upstream=None):
    return graph.cache_key(graph.key_inputs(graph.BY_NAME[stage], spec, upstream or {}))


# ----------------------------------------------------------------------------------------------
# Selection and order


def test_select_real_registry():
    assert [s.name for s in graph.select(parse())] == ["analytic"]
    assert graph.select(spec_mod.parse({"name": "nothing"})) == []
    explicit = parse(lambda d: d.__setitem__("stages", ["analytic"]))
    assert [s.name for s in graph.select(explicit)] == ["analytic"]


def test_registry_is_in_dependency_order_and_consistent_with_the_spec():
    seen: set[str] = set()
    for stage in graph.STAGES:
        assert set(stage.needs) <= seen, f"{stage.name} needs {stage.needs} but only {seen} come before it"
        seen.add(stage.name)
        assert stage.section in spec_mod.Spec.model_fields
        for path in stage.reads:
            assert spec_mod.lookup_field(spec_mod.Spec, path.split(".")) is not None, path
    assert set(spec_mod.STAGE_NAMES) == {s.name for s in graph.STAGES}
    assert len(graph.BY_NAME) == len(graph.STAGES)


def _fake(name, needs=(), section="x"):
    return graph.Stage(
        name=name, run=None, figures=None, section=section, reads=(), needs=needs, tables=(), code=()
    )


@pytest.fixture
def fake_registry(monkeypatch):
    """a <- b <- c, and d alone; registry order a, b, c, d; sections sa..sd."""
    stages = [
        _fake("a", section="sa"),
        _fake("b", ("a",), section="sb"),
        _fake("c", ("b",), section="sc"),
        _fake("d", section="sd"),
    ]
    monkeypatch.setattr(graph, "STAGES", stages)
    monkeypatch.setattr(graph, "BY_NAME", {s.name: s for s in stages})
    return stages


def _spec(stages=None, **sections):
    return SimpleNamespace(stages=stages, **{f"s{n}": sections.get(n) for n in "abcd"})


def test_select_adds_dependencies_transitively_in_registry_order(fake_registry):
    assert [s.name for s in graph.select(_spec(stages=["c"]))] == ["a", "b", "c"]
    assert [s.name for s in graph.select(_spec(stages=["d", "b"]))] == ["a", "b", "d"]
    assert [s.name for s in graph.select(_spec(stages=[]))] == []


def test_select_by_present_sections(fake_registry):
    assert [s.name for s in graph.select(_spec(c={}))] == ["a", "b", "c"]
    assert [s.name for s in graph.select(_spec(d={}, a={}))] == ["a", "d"]
    assert [s.name for s in graph.select(_spec())] == []


# ----------------------------------------------------------------------------------------------
# Cache keys


def test_key_changes_when_a_read_value_changes():
    k0 = key(parse())
    assert key(parse(lambda d: d["actuator"]["cam"].__setitem__("k_c", 25000.0))) != k0
    assert key(parse(lambda d: d["analytic"].__setitem__("q_points", 33))) != k0
    assert key(parse(lambda d: d["analytic"].__setitem__("q_m_curves", [0.0, 0.6]))) != k0


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.__setitem__("name", "another-name"),
        lambda d: d.__setitem__("description", "a different description"),
        lambda d: d["notes"].__setitem__("actuator.cam.k_c", "a new note"),
        lambda d: d.__setitem__("stages", ["analytic"]),
    ],
    ids=["name", "description", "notes", "stages"],
)
def test_key_ignores_sections_the_stage_does_not_read(change):
    assert key(parse(change)) == key(parse())


def test_key_depends_on_resolved_values_not_on_spelling():
    k0 = key(parse())
    # an explicit default equals an omitted one (q_m_max default is 0.95; q_max default is 0.5)
    assert key(parse(lambda d: d["analytic"].pop("q_m_max"))) == k0
    assert key(parse(lambda d: d["analytic"].pop("q_max"))) == k0
    # an integer literal equals the same float (pydantic coerces 21900 -> 21900.0)
    assert key(parse(lambda d: d["actuator"]["cam"].__setitem__("k_c", 21900))) == k0


def test_key_changes_with_upstream_key_and_code(monkeypatch):
    spec = parse()
    downstream = dataclasses.replace(graph.BY_NAME["analytic"], name="down", needs=("analytic",))
    monkeypatch.setitem(graph.BY_NAME, "down", downstream)
    monkeypatch.setattr(graph, "code_hash", lambda name: "code-v1")
    k1 = graph.cache_key(graph.key_inputs(downstream, spec, {"analytic": "aaaa"}))
    k2 = graph.cache_key(graph.key_inputs(downstream, spec, {"analytic": "bbbb"}))
    assert k1 != k2
    monkeypatch.setattr(graph, "code_hash", lambda name: "code-v2")
    assert graph.cache_key(graph.key_inputs(downstream, spec, {"analytic": "aaaa"})) != k1


_ACTUATOR_FIELDS = [
    ("leaf", "L0"),
    ("leaf", "E"),
    ("leaf", "I"),
    ("extension_spring", "k_e"),
    ("extension_spring", "F_e0"),
    ("cam", "R"),
    ("cam", "r"),
    ("cam", "k_c"),
    (None, "a"),
    (None, "e"),
]


@settings(max_examples=40, deadline=None)
@given(field=st.sampled_from(_ACTUATOR_FIELDS), factor=st.floats(0.5, 0.99) | st.floats(1.01, 1.2))
def test_any_actuator_value_enters_the_key(field, factor):
    section, name = field

    def change(d):
        node = d["actuator"] if section is None else d["actuator"][section]
        node[name] = node[name] * factor

    assert key(parse(change)) != key(parse())
