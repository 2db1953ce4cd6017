"""The runner: cache hits and misses, --force, --explain, failed stages, concurrent runs, temporary folders.

Expected behaviour from issue 2 (Pipeline and Runs sections) and pnsa_cli/pipeline/runner.py's
docstring. Runs use tests/specs/small.yaml; most share the session's `paper_runs` folder and cache.
"""

from __future__ import annotations

import itertools
import json
import shutil
import subprocess
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from pnsa_cli.pipeline import graph
from pnsa_cli.pipeline.load import load_spec
from pnsa_cli.pipeline.runner import run_spec
from pnsa_cli.tracking import runs, store
from tests.conftest import REPO, SMALL_SPEC, run_main


def manifest(run_dir):
    return json.loads((run_dir / "manifest.json").read_text())


def cache_entries(cache_root, stage="analytic"):
    folder = cache_root / stage
    return sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []


# ----------------------------------------------------------------------------------------------
# Cache: hit, miss, force, explain


def test_first_run_misses_rerun_hits_force_misses(paper_runs):
    base, rerun, forced = (manifest(paper_runs.base), manifest(paper_runs.rerun), manifest(paper_runs.forced))
    assert "analytic" in base["stages"] and all(s["cache"] == "miss" for s in base["stages"].values())
    assert set(rerun["stages"]) == set(base["stages"]) and all(s["cache"] == "hit" for s in rerun["stages"].values())
    assert all(s["cache"] == "miss" for s in forced["stages"].values())
    for m in (base, rerun, forced):
        assert m["status"] == "complete"
    # the same spec gives the same keys whether computed, reused or forced
    keys = {name: s["key"] for name, s in base["stages"].items()}
    assert {n: s["key"] for n, s in rerun["stages"].items()} == keys
    assert {n: s["key"] for n, s in forced["stages"].items()} == keys
    assert base["spec_hash"] == rerun["spec_hash"] == forced["spec_hash"]


def test_cache_hit_reproduces_the_tables_exactly(paper_runs):
    assert manifest(paper_runs.rerun)["tables"] == manifest(paper_runs.base)["tables"]
    assert manifest(paper_runs.forced)["tables"] == manifest(paper_runs.base)["tables"]


def test_changed_value_reruns_and_explain_names_the_field(paper_runs):
    kc = manifest(paper_runs.kc)
    assert kc["stages"]["analytic"]["cache"] == "miss"
    assert kc["stages"]["analytic"]["key"] != manifest(paper_runs.base)["stages"]["analytic"]["key"]
    why = "runs: spec values changed (actuator.cam.k_c: 21900.0 -> 25000.0)"
    readers = [
        n
        for n in kc["stages"]
        if any(r in ("actuator", "actuator.cam", "actuator.cam.k_c") for r in graph.by_name()[n].reads)
    ]
    assert readers, "no stage reads actuator.cam.k_c"
    for name in readers:  # the stage that reads the value names it; stages downstream say their upstream changed
        assert kc["stages"][name]["explain"] == why
    assert f"    {why}" in paper_runs.kc_cli.out_lines
    assert "    reused: an identical entry is in the cache" in paper_runs.rerun_cli.out_lines
    assert all(s["explain"] == "reruns: --force" for s in manifest(paper_runs.forced)["stages"].values())


PENDULUM_SPEC = """name: pendulum-explain
robot: {urdf: pendulum.urdf, end_effector: end_effector}
task:
  period: 3.0
  periodic: true
  waypoints:
    - {name: low, t: [0.0, 0.5], joints: [-0.5]}
    - {name: high, t: [1.5, 2.0], joints: [0.6]}
    - {name: back, t: [3.0, 3.0], joints: [-0.5]}
codesign: {time_intervals: 12, spring_intervals: 4, max_iterations: 20, lambda_sweep: [0.2], spring_range: [[-1.0, 1.0]]}
"""


def test_explain_prints_a_hash_of_the_urdf_never_its_text(tmp_path):
    """Regression (issue 22): `--explain` after an edit of the URDF printed robot.urdf_xml's whole text, before
    and after. It prints each version's length and sha256 (12 hex digits), computed here with hashlib."""
    import hashlib

    urdf = tmp_path / "pendulum.urdf"
    before = (REPO / "specs" / "robots" / "pendulum.urdf").read_text()
    assert '<mass value="1"/>' in before
    after = before.replace('<mass value="1"/>', '<mass value="1.5"/>')
    urdf.write_text(before)
    spec = tmp_path / "pendulum.yaml"
    spec.write_text(PENDULUM_SPEC)
    out = tmp_path / "runs"
    r = run_main("run", spec, "--out", out, "--no-figures")
    assert r.code == 0, r.stderr
    urdf.write_text(after)
    r = run_main("run", spec, "--out", out, "--no-figures", "--explain")
    assert r.code == 0, r.stderr

    def summary(text):
        return f"<{len(text)} characters, sha256 {hashlib.sha256(text.encode()).hexdigest()[:12]}>"

    why = f"runs: spec values changed (robot.urdf_xml: {summary(before)} -> {summary(after)})"
    assert any(line.strip() == why for line in r.out_lines), r.stdout
    printed = r.stdout + r.stderr
    assert "<robot" not in printed and "<?xml" not in printed and "inertia" not in printed
    run_dir = Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())
    stages = manifest(run_dir)["stages"]  # and the manifest (the report's Stages table)
    assert stages["task"]["explain"] == why
    assert stages["codesign"]["explain"] == f"{why}; upstream stage(s) changed: task"


def test_an_edited_stage_module_reruns_only_that_stage_and_explain_says_why(tmp_path, paper_runs):
    """calibration is reused; analytic's code changed (tests/pipeline/doubles.py runs it from another module)."""
    out = tmp_path / "runs"
    shutil.copytree(paper_runs.base, out / paper_runs.base.name)  # an earlier complete run of this spec to compare with
    shutil.copytree(paper_runs.cache, tmp_path / "cache")  # its own copy: the edited entry must not reach other tests
    r = _run_with("EDITED_ANALYTIC", out, "--explain", "--cache", str(tmp_path / "cache"))
    assert r.code == 0, r.stderr
    m = manifest(runs.resolve("latest", out))
    base = manifest(paper_runs.base)
    assert {n: s["cache"] for n, s in m["stages"].items()} == {"calibration": "hit", "analytic": "miss"}
    assert m["stages"]["calibration"]["key"] == base["stages"]["calibration"]["key"]
    assert m["stages"]["analytic"]["explain"] == "runs: its code changed"  # and nothing else did
    assert "    runs: its code changed" in r.out_lines
    assert m["tables"] == base["tables"]  # the same numbers, recomputed


def test_run_output_lines(paper_runs):
    lines = paper_runs.rerun_cli.out_lines
    assert ["analytic", "hit"] in [line.split()[:2] for line in lines]
    assert lines[-1] == f"run {paper_runs.rerun.name}: complete -> {paper_runs.rerun}"


# ----------------------------------------------------------------------------------------------
# A failing stage


def _run_with(registry: str, out, *args):
    """`pnsa run` of the small spec with the analytic stage of tests/pipeline/doubles.py's registry."""
    return run_main("run", SMALL_SPEC, "--out", out, "-q", "--registry", f"tests.pipeline.doubles:{registry}", *args)


def _only_run(out):
    dirs = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    assert len(dirs) == 1, dirs
    return dirs[0]


def test_failing_stage_leaves_a_failed_run_and_no_cache_entry(tmp_path):
    out = tmp_path / "runs"
    r = _run_with("BOOM_NUMERICS", out)
    assert r.code == 1
    run_dir = _only_run(out)
    assert r.err_lines == [
        "error: leaf spring has no active length left at q_m = 1",
        f"run folder (status failed): {run_dir}",
    ]
    m = manifest(run_dir)
    assert m["status"] == "failed" and m["ended"] is not None
    assert m["error"]["stage"] == "analytic"
    assert m["error"]["type"] == "NumericsError"
    assert m["error"]["message"] == "leaf spring has no active length left at q_m = 1"
    assert "traceback" not in m["error"]  # a pnsa error is a reason, not a bug
    assert m["stages"]["analytic"]["status"] == "failed"
    assert m["run_id"] == run_dir.name
    assert not (run_dir / "report.html").exists()
    # the stage that finished (calibration) keeps its metrics and checks: a failed sweep point reports them
    assert set(pq.read_table(run_dir / "metrics.parquet").column("stage").to_pylist()) == {"calibration"}
    assert m["verdict"]["partial"] is True and m["verdict"]["status"] == "feasible" and m["verdict"]["checks"] == 0
    assert (run_dir / "spec.yaml").is_file()
    assert cache_entries(out / ".cache") == []
    assert not list(out.glob(".tmp-*"))


def test_failing_figures_fail_the_run_and_cache_no_figures(tmp_path):
    """The stage's numbers are complete and stay cached; its figures, which failed, are not."""
    out = tmp_path / "runs"
    r = _run_with("BOOM_FIGURES", out)
    assert r.code == 1 and r.err_lines[0] == "error: figure failed on purpose"
    assert manifest(_only_run(out))["status"] == "failed"
    [entry] = cache_entries(out / ".cache")
    assert not list((out / ".cache" / "analytic" / entry).glob("figures-*"))
    assert not list((out / ".cache").rglob(".tmp-*"))


def test_unexpected_exception_is_one_line_and_kept_in_the_manifest(tmp_path, monkeypatch):
    monkeypatch.delenv("PNSA_DEBUG", raising=False)
    out = tmp_path / "runs"
    r = _run_with("BOOM_BUG", out)
    assert r.code == 1 and "Traceback" not in r.stderr
    run_dir = _only_run(out)
    # issue 22: a bug says it is one, and the traceback a user can attach to a report stays in the run folder
    assert r.err_lines == [f"internal error (a bug in pnsa): ZeroDivisionError: division by zero on purpose; the traceback is in "
                           f"{run_dir / 'error.txt'}"]
    m = manifest(run_dir)
    assert m["status"] == "failed" and m["error"]["type"] == "ZeroDivisionError"
    assert "ZeroDivisionError" in m["error"]["traceback"]
    text = (run_dir / "error.txt").read_text()
    assert text.startswith("Traceback (most recent call last):") and "division by zero on purpose" in text


def test_failed_run_is_shown_as_failed(tmp_path):
    out = tmp_path / "runs"
    _run_with("BOOM_NUMERICS", out)
    run_dir = _only_run(out)
    listing = run_main("runs", "--out", out, "--wide")
    assert listing.code == 0
    row = next(line for line in listing.out_lines if run_dir.name in line)
    assert " failed (analytic) " in row
    shown = run_main("show", "latest", "--out", out)
    assert shown.code == 0
    assert "  error in stage analytic: leaf spring has no active length left at q_m = 1" in shown.out_lines
    assert runs.previous_run(out, "small-pnsa") is None  # a failed run never counts as a complete one


# ----------------------------------------------------------------------------------------------
# Concurrent runs, same-second runs, interrupted runs


@pytest.mark.slow
def test_two_runs_at_once_into_one_folder_both_complete(tmp_path, paper_runs):
    out = tmp_path / "runs"
    # Both reuse the session cache (a cold pair costs ~20 s on a loaded 2-core machine); what races
    # here is the run id, the temporary folders and their renaming into one runs folder.
    cmd = [
        sys.executable,
        "-m",
        "pnsa_cli.cli",
        "run",
        str(SMALL_SPEC),
        "--out",
        str(out),
        "-q",
        "--cache",
        str(paper_runs.cache),
    ]
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin", "COLUMNS": "200"}
    procs = [
        subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    results = [p.communicate(timeout=120) + (p.returncode,) for p in procs]
    for _stdout, stderr, code in results:
        assert code == 0, stderr
    dirs = sorted(p for p in out.iterdir() if not p.name.startswith("."))
    assert len(dirs) == 2
    assert {manifest(d)["run_id"] for d in dirs} == {d.name for d in dirs}
    assert all(manifest(d)["status"] == "complete" for d in dirs)
    assert all(s["cache"] == "hit" for d in dirs for s in manifest(d)["stages"].values())
    assert not list(out.glob(".tmp-*"))


@pytest.fixture
def frozen_clock(monkeypatch):
    """A clock stuck in one UTC second (2030-01-02 03:04:05) that still advances by 1 us per reading."""
    t = datetime(2030, 1, 2, 3, 4, 5, tzinfo=UTC)
    ticks = itertools.count()
    monkeypatch.setattr(runs, "utc_now", lambda: t + timedelta(microseconds=next(ticks)))
    return t


def test_same_spec_same_second_gets_distinct_ids(tmp_path, paper_runs, frozen_clock):
    out = tmp_path / "runs"
    spec = load_spec(SMALL_SPEC, None)
    first = run_spec(spec, out, cache_dir=paper_runs.cache)
    second = run_spec(spec, out, cache_dir=paper_runs.cache)
    assert second.run_id == f"{first.run_id}_2"
    assert manifest(second.run_dir)["run_id"] == second.run_id == second.run_dir.name


def test_renamed_run_stamps_its_own_id_everywhere(tmp_path, paper_runs, frozen_clock):
    out = tmp_path / "runs"
    spec = load_spec(SMALL_SPEC, None)
    run_spec(spec, out, cache_dir=paper_runs.cache)
    second = run_spec(spec, out, cache_dir=paper_runs.cache)
    ids = {p.name: pq.read_schema(p).metadata[b"pnsa.run_id"].decode() for p in second.run_dir.rglob("*.parquet")}
    assert ids and set(ids.values()) == {second.run_id}, ids
    assert f"<title>pnsa {second.run_id}</title>" in (second.run_dir / "report.html").read_text()


def test_latest_is_the_last_started_run_even_within_one_second(tmp_path, paper_runs, frozen_clock):
    out = tmp_path / "runs"
    specs = [load_spec(SMALL_SPEC, None), load_spec(SMALL_SPEC, ["actuator.cam.k_c=25000"])]
    ids = [runs.new_run_id(frozen_clock, s.name, s.model_dump(mode="json")) for s in specs]
    specs.sort(key=lambda s: runs.new_run_id(frozen_clock, s.name, s.model_dump(mode="json")), reverse=True)
    assert len(set(ids)) == 2
    run_spec(specs[0], out, cache_dir=paper_runs.cache)
    last = run_spec(specs[1], out, cache_dir=paper_runs.cache)  # started last, smaller id
    assert runs.resolve("latest", out) == last.run_dir


def test_interrupted_run_folder_is_not_a_run(tmp_path, paper_runs):
    out = tmp_path / "runs"
    out.mkdir()
    real = out / paper_runs.base.name
    shutil.copytree(paper_runs.base, real)
    # what a killed process leaves: a hidden temporary folder, even one whose manifest looks complete
    tmp_run = out / ".tmp-20991231T235959Z_small-pnsa_deadbeef-abc123"
    shutil.copytree(paper_runs.base, tmp_run)
    assert manifest(tmp_run)["status"] == "complete"
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # the process that built it is gone (its pid is free)
    store.write_json(tmp_run / "manifest.json", manifest(tmp_run) | {"pid": gone.pid})
    assert [d for d, _ in runs.all_runs(out)] == [real]
    assert runs.resolve("latest", out) == real
    with pytest.raises(Exception, match="no such run"):
        runs.resolve("20991231", out)
    listing = run_main("runs", "--out", out)
    assert listing.code == 0
    assert (f"1 unfinished run folder whose process is gone (interrupted, never published; `pnsa gc` removes them): {tmp_run.name}"
            in listing.out_lines)
    assert sum(line.startswith(runs.short_ids([real.name])[real.name]) for line in listing.out_lines) == 1
    assert not any(".tmp-" in line for line in listing.out_lines if "unfinished" not in line)


def test_keyboard_interrupt_in_a_stage_publishes_a_failed_run(tmp_path):
    out = tmp_path / "runs"
    r = _run_with("INTERRUPTED", out)
    assert r.code != 0 and "Traceback" not in r.stderr
    m = manifest(_only_run(out))
    assert m["status"] == "failed" and m["error"]["type"] == "KeyboardInterrupt" and m["error"]["stage"] == "analytic"
    assert cache_entries(out / ".cache") == []
    assert not list(out.glob(".tmp-*"))


def test_keyboard_interrupt_exits_130_saying_interrupted(tmp_path):
    r = _run_with("INTERRUPTED", tmp_path / "runs")
    assert (r.code, r.err_lines[:1]) == (130, ["interrupted"])


@pytest.mark.slow
def test_force_repairs_a_corrupt_cache_entry(tmp_path, paper_runs):
    out = tmp_path / "runs"
    out.mkdir()
    shutil.copytree(paper_runs.cache, out / ".cache")
    key = manifest(paper_runs.base)["stages"]["analytic"]["key"]
    (out / ".cache" / "analytic" / key / "stiffness.parquet").write_bytes(b"not parquet")  # e.g. a disk error
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--force")
    assert r.code == 0, r.stderr
    run_dir = _only_run(out)
    assert manifest(run_dir)["tables"] == manifest(paper_runs.base)["tables"]
