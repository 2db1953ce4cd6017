"""The stage registry: which stages a spec selects, in what order, and what their cache keys depend on.

Expected behaviour from pnsa_cli/pipeline/graph.py's docstrings and issue 2 ("changing one value
reruns only the stages that read it and those downstream").
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli import spec as spec_mod
from pnsa_cli.pipeline import graph
from pnsa_cli.stages.common import Stage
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
        for section in stage.requires:
            assert section in spec_mod.Spec.model_fields, section
        for path in stage.reads:
            assert spec_mod.lookup_field(spec_mod.Spec, path.split(".")) is not None, path
    assert len(graph.by_name()) == len(graph.STAGES)


def test_the_schema_offers_exactly_the_registry_stage_names():
    schema = spec_mod.json_schema([s.name for s in graph.STAGES])
    arrays = [b for b in schema["properties"]["stages"]["anyOf"] if b.get("type") == "array"]
    assert arrays[0]["items"]["enum"] == [s.name for s in graph.STAGES]


def _fake(name, needs=(), section="x"):
    return Stage(name=name, run=None, figures=None, section=section, reads=(), needs=needs, tables=())


@pytest.fixture
def fake_registry():
    """a <- b <- c, and d alone; registry order a, b, c, d; sections sa..sd."""
    return (
        _fake("a", section="sa"),
        _fake("b", ("a",), section="sb"),
        _fake("c", ("b",), section="sc"),
        _fake("d", section="sd"),
    )


def _spec(stages=None, **sections):
    return SimpleNamespace(stages=stages, **{f"s{n}": sections.get(n) for n in "abcd"})


def test_select_adds_dependencies_transitively_in_registry_order(fake_registry):
    assert [s.name for s in graph.select(_spec(stages=["c"]), fake_registry)] == ["a", "b", "c"]
    assert [s.name for s in graph.select(_spec(stages=["d", "b"]), fake_registry)] == ["a", "b", "d"]
    assert [s.name for s in graph.select(_spec(stages=[]), fake_registry)] == []


def test_select_by_present_sections(fake_registry):
    assert [s.name for s in graph.select(_spec(c={}), fake_registry)] == ["a", "b", "c"]
    assert [s.name for s in graph.select(_spec(d={}, a={}), fake_registry)] == ["a", "d"]
    assert [s.name for s in graph.select(_spec(), fake_registry)] == []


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
    downstream = dataclasses.replace(graph.by_name()["analytic"], name="down", needs=("analytic",))
    monkeypatch.setattr(graph, "code_hash", lambda stage: "code-v1")
    k1 = graph.cache_key(graph.key_inputs(downstream, spec, {"analytic": "aaaa"}))
    k2 = graph.cache_key(graph.key_inputs(downstream, spec, {"analytic": "bbbb"}))
    assert k1 != k2
    monkeypatch.setattr(graph, "code_hash", lambda stage: "code-v2")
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


def _code_hashes_in(package_root) -> dict[str, str]:
    """{stage: code_hash} of the package copy at package_root, computed in a fresh interpreter."""
    import json
    import subprocess
    import sys

    code = (
        "import json; from pnsa_cli.pipeline import graph; "
        "print(json.dumps({s.name: [graph.code_hash(s), graph.figure_hash(s)] for s in graph.STAGES}))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={"PYTHONPATH": str(package_root), "PATH": "/usr/bin:/bin"},
        cwd=package_root,  # `python -c` puts the working directory first on sys.path
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def package_copies(tmp_path_factory):
    """Copies of pnsa_cli: unchanged, with one note of the spool stage edited, with one of its figures
    edited, and with a numeric module of the mechanism stage edited (one comment line)."""
    import shutil

    import pnsa_cli

    src = Path(pnsa_cli.__file__).parent
    root = tmp_path_factory.mktemp("copies")
    edits = {
        "before": None,
        "spool_note": ("stages/spool.py", "forward torque \"\n", "forward torque (edited) \"\n"),
        "spool_figure": ("report/figures/spool.py", '"spool outlines (body frame)"', '"spool outlines (body frame, edited)"'),
        "leaf_spring": ("mechanisms/leaf_spring.py", "FE_READINGS = ", "# an edited comment\nFE_READINGS = "),
    }
    hashes = {}
    for name, edit in edits.items():
        target = root / name
        shutil.copytree(src, target / "pnsa_cli", ignore=shutil.ignore_patterns("__pycache__"))
        if edit is not None:
            path, old, new = edit
            file = target / "pnsa_cli" / path
            text = file.read_text()
            assert text.count(old) == 1, (path, old)
            file.write_text(text.replace(old, new))
        hashes[name] = _code_hashes_in(target)
    return hashes


def test_editing_one_stage_module_changes_only_that_stage_code_hash(package_copies):
    before, after = package_copies["before"], package_copies["spool_note"]
    assert [n for n in before if before[n][0] != after[n][0]] == ["spool"]
    assert all(before[n][1] == after[n][1] for n in before)  # no figure key moves


def test_editing_a_figure_module_changes_only_that_stage_figure_hash(package_copies):
    before, after = package_copies["before"], package_copies["spool_figure"]
    assert all(before[n][0] == after[n][0] for n in before)  # no numerics rerun
    assert [n for n in before if before[n][1] != after[n][1]] == ["spool"]


def test_editing_a_numeric_module_changes_the_stages_that_import_it(package_copies):
    before, after = package_copies["before"], package_copies["leaf_spring"]
    changed = {n for n in before if before[n][0] != after[n][0]}
    # the analytic stage never runs the elastica; it and dynamics rerun anyway, through their upstream keys;
    # the emulation builds its own exact map with it
    assert changed == {"calibration", "mechanism", "emulation"}
