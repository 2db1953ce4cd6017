"""`pnsa rm` and `pnsa gc` (issue 17, "Clean-up and storage"): what goes, what stays, what was freed.

The rules are those of pnsa_cli/tracking/clean.py's docstring: a run in progress is never touched
(nor, while one is, any cache entry); a sweep goes with its points, a single point is marked
removed in its sweep's table; a cache entry goes once no remaining run refers to it. Sizes are
measured here with os.walk before anything is removed, and compared with what pnsa says it freed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from datetime import timedelta

import pytest

from pnsa_cli.errors import StoreError
from pnsa_cli.pipeline import graph
from pnsa_cli.tracking import clean, runs, store
from tests.conftest import SMALL_SPEC, run_main
from tests.sweep.doubles import REGISTRY


def _run(out, *args):
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--no-figures", "--registry", REGISTRY, *args)
    assert r.code == 0, r.stderr
    return out / r.out_lines[-1].rsplit("/", 1)[1]


def _sweep(out, *grid):
    r = run_main("sweep", "--runs", SMALL_SPEC, *(a for g in grid for a in ("--grid", g)), "--workers", "1", "--out", out, "-q",
                 "--no-sweep-figures", "--registry", REGISTRY)
    assert r.code == 0, r.stderr
    return runs.list_sweep_dirs(out)[-1]


def du(path) -> int:
    total = 0
    for root, _, files in os.walk(path):
        total += sum(os.lstat(os.path.join(root, f)).st_size for f in files)
    return total


def keys(run_dir) -> set[tuple[str, str]]:
    return {(n, s["key"]) for n, s in runs.load_manifest(run_dir)["stages"].items()}


def entries(out) -> set[tuple[str, str]]:
    return {(s, k) for s, k, _ in store.Cache(out / ".cache").entries()}


def size_text(n):
    from pnsa_cli.cli.clean import size_text

    return size_text(n)


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """Three runs (two share every cache entry, one has its own), then a two-point sweep."""
    out = tmp_path_factory.mktemp("clean") / "runs"
    a = _run(out, "--set", "actuator.cam.k_c=20000")
    b = _run(out, "--set", "actuator.cam.k_c=20000", "--name", "same-again")
    c = _run(out, "--set", "actuator.cam.k_c=25000")
    sweep = _sweep(out, "actuator.cam.k_c=21000,23000")
    return out, {"a": a.name, "b": b.name, "c": c.name, "sweep": sweep.name}


@pytest.fixture
def folder(template, tmp_path):
    """A fresh copy of the template folder for each test (clean-up changes it)."""
    src, names = template
    out = tmp_path / "runs"
    shutil.copytree(src, out, symlinks=True)
    return out, {k: (out / "sweeps" / v if k == "sweep" else out / v) for k, v in names.items()}


def listing(out):
    return sorted(str(p.relative_to(out)) for p in out.rglob("*"))


def test_rm_removes_the_run_and_only_the_cache_entries_nobody_else_uses(folder):
    out, r = folder
    assert keys(r["a"]) == keys(r["b"])  # the same spec values: the same entries
    own = keys(r["c"]) - set().union(*(keys(d) for d, _ in runs.all_runs(out) if d != r["c"]))
    assert own  # k_c = 25000 has entries of its own
    expected = du(r["c"]) + sum(du(out / ".cache" / s / k) for s, k in own)
    res = run_main("rm", r["c"].name, "--out", out)
    assert res.code == 0, res.stderr
    assert not r["c"].exists() and entries(out) & own == set()
    assert entries(out) >= keys(r["a"])
    assert res.out_lines[-1] == f"freed {size_text(expected)}: 1 run, {len(own)} cache entries"
    # the shared entries stay while one run still uses them
    res = run_main("rm", r["a"].name, "--out", out)
    assert res.out_lines[-1].endswith(": 1 run") and entries(out) >= keys(r["b"])


def test_rm_dry_run_removes_nothing_and_says_what_it_would(folder):
    out, r = folder
    before = listing(out)
    res = run_main("rm", r["c"].name, "--out", out, "--dry-run")
    assert res.code == 0 and listing(out) == before
    assert res.out_lines[0].startswith(f"  would remove run        {r['c'].name}  ")
    assert res.out_lines[-1].startswith("would free ") and res.out_lines[-1].endswith("(dry run: nothing removed)")


def test_rm_of_a_sweep_point_marks_it_removed_and_a_rerun_computes_only_it(folder):
    out, r = folder
    table = store.read_table(r["sweep"] / "sweep.parquet").frame
    point = out / table["run_id"][1]
    res = run_main("rm", point.name, "--out", out)
    assert res.code == 0 and not point.exists()
    assert f"  sweep {r['sweep'].name}: point 1 marked removed in sweep.parquet; rerunning the sweep computes them again" in res.out_lines
    after = store.read_table(r["sweep"] / "sweep.parquet").frame
    assert list(after["status"]) == ["complete", "removed"] and after["analytic.k_II1"][1] == table["analytic.k_II1"][1]
    assert json.loads((r["sweep"] / "sweep.json").read_text())["removed"] == 1
    assert "(removed)" in (r["sweep"] / "report.html").read_text()  # the page was rebuilt
    again = run_main("sweep", "--runs", SMALL_SPEC, "--grid", "actuator.cam.k_c=21000,23000", "--workers", "1", "--out", out, "-q",
                     "--no-sweep-figures", "--registry", REGISTRY)
    assert again.code == 0, again.stderr
    assert f"sweep {r['sweep'].name}: finished in its earlier folder, 2 points: 2 done, 0 failed, 0 cached, 1 reused" in again.stdout
    final = store.read_table(r["sweep"] / "sweep.parquet").frame
    assert list(final["status"]) == ["complete", "complete"] and final["run_id"][0] == table["run_id"][0]


def test_rm_of_a_sweep_takes_its_points(folder):
    out, r = folder
    points = [out / p for p in store.read_table(r["sweep"] / "sweep.parquet").frame["run_id"]]
    res = run_main("rm", r["sweep"].name, "--out", out)
    assert res.code == 0, res.stderr
    assert not r["sweep"].exists() and not any(p.exists() for p in points)
    assert any(line.startswith(f"  removed sweep      {r['sweep'].name}  ") and line.endswith(" (with its 2 points)") for line in res.out_lines)
    assert not any(line.startswith("  removed point ") for line in res.out_lines)
    assert res.out_lines[-1].startswith("freed ") and ": 1 sweep, 2 sweep points, " in res.out_lines[-1]
    assert all(d.exists() for k, d in r.items() if k != "sweep")


def test_gc_keep_last_and_older_than(folder):
    out, r = folder
    # make a and b ten days old (as if run then); c and the sweep are today's
    for key in ("a", "b"):
        man = runs.load_manifest(r[key])
        man["started"] = runs.iso(runs.utc_now() - timedelta(days=10))
        store.write_json(r[key] / "manifest.json", man)
    res = run_main("gc", "--older-than", "7d", "--out", out)
    assert res.code == 0, res.stderr
    assert not r["a"].exists() and not r["b"].exists() and r["c"].exists() and r["sweep"].exists()
    assert f"  removed run        {r['a'].name}  " in res.stdout and "(older than 7d)" in res.stdout
    _run(out, "--set", "actuator.cam.k_c=26000")
    res = run_main("gc", "--keep-last", "1", "--out", out)
    assert not r["c"].exists() and r["sweep"].exists()  # the latest run and the latest sweep stay
    assert runs.resolve("latest", out).exists() and len([d for d, m in runs.all_runs(out) if not runs.is_point(m)]) == 1
    assert "(not among the 1 latest runs)" in res.stdout
    kept = set().union(*(keys(d) for d, _ in runs.all_runs(out)))
    assert entries(out) == kept  # every entry left is used, every used one is left


def test_gc_never_touches_a_run_in_progress_nor_the_cache_meanwhile(folder):
    out, r = folder
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    try:
        for name, pid in ((".tmp-live", sleeper.pid), (".tmp-dead", dead.pid)):
            man = runs.load_manifest(r["c"]) | {"status": "running", "pid": pid, "host": runs.socket.gethostname(),
                                                        "started": runs.iso(runs.utc_now())}  # after its process started
            store.write_json(out / name / "manifest.json", man)
        shutil.rmtree(r["c"])  # its cache entries are unreferenced now, but a run is in progress
        res = run_main("gc", "--out", out)
        assert res.code == 0, res.stderr
        assert (out / ".tmp-live").exists() and not (out / ".tmp-dead").exists()
        assert f"  .tmp-live: in progress (pid {sleeper.pid} on {runs.socket.gethostname()}), kept" in res.out_lines
        assert "  cache: every entry kept while 1 run(s) are in progress (they may be about to use one)" in res.out_lines
        stop = run_main("rm", str(out / ".tmp-live"), "--out", out)
        assert stop.code == 1 and stop.err_lines == [
            f"error: {out / '.tmp-live'}: still running (pid {sleeper.pid} on {runs.socket.gethostname()}); it is never removed while it runs"
        ]
    finally:
        sleeper.kill()
        sleeper.wait()
    res = run_main("gc", "--out", out)  # the live run is gone now: its folder and the unused entries go
    assert not (out / ".tmp-live").exists() and "cache entr" in res.out_lines[-1]


def test_gc_removes_points_no_sweep_refers_to(folder):
    out, r = folder
    points = [out / p for p in store.read_table(r["sweep"] / "sweep.parquet").frame["run_id"]]
    shutil.rmtree(r["sweep"])  # removed by hand: its points are orphans
    res = run_main("gc", "--out", out, "--dry-run")
    assert f"  would remove point      {points[0].name}  " in res.stdout and f"(a point of sweep {r['sweep'].name}, which is gone)" in res.stdout
    run_main("gc", "--out", out)
    assert not any(p.exists() for p in points) and r["a"].exists()


def test_gc_removes_figures_an_older_figure_module_drew(folder):
    out, r = folder
    stage, key = next((s, k) for s, k in sorted(keys(r["a"])) if s == "analytic")
    current = graph.figure_key(graph.by_name()[stage], key)
    for fkey in (current, "0000000000000000"):
        store.write_json(out / ".cache" / stage / key / f"figures-{fkey}" / "figures.json", {"figures": []})
    res = run_main("gc", "--out", out)
    assert res.code == 0, res.stderr
    assert (out / ".cache" / stage / key / f"figures-{current}").is_dir()
    assert not (out / ".cache" / stage / key / "figures-0000000000000000").exists()
    assert "removed 1 stale figure folder (drawn by an older figure module;" in res.stdout


def test_nothing_outside_the_folder_is_removed(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    with pytest.raises(StoreError, match="not a folder inside"):
        store.remove_dir(outside, tmp_path / "runs")
    with pytest.raises(StoreError, match="not a folder inside"):
        store.remove_dir(tmp_path / "runs", tmp_path / "runs")
    assert outside.is_dir()


def test_clean_folder_and_bad_options(folder):
    out, _ = folder
    assert run_main("gc", "--out", out).out_lines == ["nothing to remove"]
    bad = run_main("gc", "--out", out, "--older-than", "a week")
    assert bad.code == 2 and bad.err_lines == ["--older-than: expected a duration such as 30m, 2h, 7d or 1w (got 'a week')"]
    neg = run_main("gc", "--out", out, "--keep-last", "-1")
    assert neg.code == 2 and neg.err_lines == ["--keep-last: must be >= 0 (got -1)"]
    none = run_main("rm", "nosuchrun", "--out", out)
    assert none.code == 1 and none.err_lines[0].startswith("error: nosuchrun: no such run or sweep in ")


def test_plan_bytes_are_what_the_folders_held(folder):
    out, r = folder
    plan = clean.plan_rm(out, [r["sweep"].name])
    assert plan.bytes == sum(du(i.path) for i in plan.items)


def test_a_pid_given_to_a_later_process_does_not_keep_a_dead_run():
    """The run's process died and the system gave its pid to a newer process: that one started after
    the run did, so the run is not in progress (Linux, where /proc tells when a process started)."""
    me = os.getpid()
    host = runs.socket.gethostname()
    assert runs.process_alive(me, host, runs.iso(runs.utc_now())) is True  # started before this "run"
    if runs._process_start(me) is None:
        pytest.skip("no /proc here: the start time of a process cannot be read")
    assert runs.process_alive(me, host, "2000-01-01T00:00:00Z") is False  # this process is younger than that run
    assert runs.process_alive(me, "another-host", None) is None
