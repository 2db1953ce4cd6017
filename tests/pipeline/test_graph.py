"""The stage registry: which stages a spec selects, in what order, and what their cache keys depend on.

Expected behaviour from pnsa_cli/pipeline/graph.py's docstrings and issue 2 ("changing one value
reruns only the stages that read it and those downstream").
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
from pathlib import Path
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


def key(spec, stage="analytic"):
    """The stage's cache key as the runner computes it: upstream keys first, in registry order."""
    keys: dict[str, str] = {}
    for s in graph.select(spec):
        keys[s.name] = graph.cache_key(graph.key_inputs(s, spec, keys))
    return keys[stage]


# ----------------------------------------------------------------------------------------------
# Selection and order


def _closed_and_ordered(selected):
    names = [s.name for s in selected]
    for i, s in enumerate(selected):
        assert set(s.needs) <= set(names[:i]), (s.name, s.needs, names)
    return names


def test_select_real_registry():
    assert "analytic" in _closed_and_ordered(graph.select(parse()))
    assert graph.select(spec_mod.parse({"name": "nothing"})) == []
    explicit = _closed_and_ordered(graph.select(parse(lambda d: d.__setitem__("stages", ["analytic"]))))
    assert explicit[-1] == "analytic"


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
    return graph.Stage(name=name, run=None, figures=None, section=section, reads=(), needs=needs, tables=(), code=())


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


def _code_hash_in(package_root) -> str:
    import subprocess
    import sys

    code = "from pnsa_cli.pipeline.graph import code_hash; print(code_hash('analytic'))"
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={"PYTHONPATH": str(package_root), "PATH": "/usr/bin:/bin"},
        cwd=package_root,  # `python -c` puts the working directory first on sys.path
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return proc.stdout.strip()


def test_code_hash_covers_the_helpers_a_stage_calls(tmp_path):
    """Copy the package, change one metric's description in stages._analytic_metrics (which changes the
    stage's output), and compare code_hash('analytic') of the two copies in fresh interpreters."""
    import shutil

    import pnsa_cli
    from pnsa_cli.pipeline import stages

    src = Path(pnsa_cli.__file__).parent
    before, after = tmp_path / "before", tmp_path / "after"
    for root in (before, after):
        shutil.copytree(src, root / "pnsa_cli", ignore=shutil.ignore_patterns("__pycache__"))
    target = after / "pnsa_cli" / "pipeline" / "stages.py"
    text = target.read_text()
    helper = inspect.getsource(stages._analytic_metrics)
    assert helper in text and '"cam stiffness at the origin (27)"' in helper
    target.write_text(
        text.replace(helper, helper.replace('"cam stiffness at the origin (27)"', '"cam stiffness (27), edited"'))
    )
    assert _code_hash_in(before) != _code_hash_in(after)
