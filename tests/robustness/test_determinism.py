"""Determinism and provenance (issue 7): the same spec twice gives identical tables, and user-given names
cannot write outside --out."""

from __future__ import annotations

import os

import pytest

from pnsa_cli.tracking import store
from tests.conftest import run_main
from tests.robustness.conftest import FAST_SPEC, finish, run_dir_of, start_run


@pytest.mark.slow
def test_same_spec_twice_in_fresh_processes_gives_identical_tables(tmp_path, monkeypatch):
    """Two cold runs (separate caches, different hash seeds, at once): equal content hash per table."""
    out = tmp_path / "runs"
    procs = []
    for seed in ("1", "2"):
        monkeypatch.setenv("PYTHONHASHSEED", seed)
        procs.append(start_run(FAST_SPEC, out, "--cache", tmp_path / f"cache{seed}"))
    a, b = (run_dir_of(finish(p)) for p in procs)
    man_a, man_b = (store.read_json(d / "manifest.json") for d in (a, b))
    assert all(s["cache"] == "miss" for m in (man_a, man_b) for s in m["stages"].values())  # both computed
    assert man_a["tables"] and man_a["tables"] == man_b["tables"]
    assert man_a["spec_hash"] == man_b["spec_hash"]
    # the hashes in the manifest are those of the files (so equal hashes mean equal files' data)
    for rel, h in man_a["tables"].items():
        assert store.table_hash(store.read_table(a / rel)) == h == store.table_hash(store.read_table(b / rel))
    pd_a, pd_b = (store.read_metrics(d / "metrics.parquet") for d in (a, b))
    assert pd_a.equals(pd_b)
    r = run_main("diff", a, b, "--check", "--out", out)
    assert r.code == 0, r.stdout
    assert f"0 of {len(pd_a)} metrics differ" in r.stdout
    assert "spec: identical" in r.stdout


NAMES = [
    "../../etc",
    "/etc/passwd",
    "..",
    ".",
    ".hidden",
    "a/../../b",
    "-rf",
    "x" * 300,
    "\u00e9t\u00e9 \u2603",
    "~root",
]


@pytest.mark.parametrize("name", NAMES, ids=[f"name{i}" for i in range(len(NAMES))])
def test_run_name_cannot_write_outside_out(tmp_path, fast_cache, name):
    base = tmp_path / "sandbox"
    out = base / "runs"
    r = run_main("run", FAST_SPEC, "--out", out, "-q", "--cache", fast_cache, "--name", name)
    assert r.code == 0, r.stderr
    run = run_dir_of(r)
    assert run.parent == out and not run.name.startswith(".") and "/" not in run.name
    assert len(run.name) <= 120
    assert sorted(p.name for p in base.iterdir()) == ["runs"]  # nothing beside --out
    assert [p for p in out.iterdir()] == [run]  # nothing else inside it either
    assert store.read_json(run / "manifest.json")["run_id"] == run.name


def test_spec_name_with_a_path_is_rejected_not_sanitised(tmp_path):
    spec = tmp_path / "evil.yaml"
    spec.write_text(FAST_SPEC.read_text().replace("name: robust-fast", "name: ../../../tmp/evil"))
    r = run_main("run", spec, "--out", tmp_path / "runs")
    assert r.code == 2 and len(r.err_lines) == 1 and r.err_lines[0].startswith("name: string should match pattern")
    assert not (tmp_path / "runs").exists()


def test_run_reference_outside_out_is_only_read(tmp_path, fast_cache):
    """`pnsa show <path>` reads a run folder given as a path; it never writes there."""
    run = run_dir_of(run_main("run", FAST_SPEC, "--out", tmp_path / "runs", "-q", "--cache", fast_cache))
    before = {p: p.stat().st_mtime_ns for p in run.rglob("*")}
    r = run_main("show", os.path.relpath(run), "--out", tmp_path / "elsewhere")
    assert r.code == 0, r.stderr
    assert {p: p.stat().st_mtime_ns for p in run.rglob("*")} == before
    assert not (tmp_path / "elsewhere").exists()
