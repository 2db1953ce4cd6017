"""`pnsa sweep` / `pnsa sweeps` from the command line: validation before anything runs (exit 2),
selection output and selection.json, figures, listing, diff between points, and resume after SIGKILL.

Expected messages are those `pnsa validate` prints for the same value (checked side by side), with
the point index in front (issue 8: "every point validated before anything runs, with the same
one-line errors as pnsa validate").
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pnsa_cli.tracking import store
from tests.conftest import REPO, SMALL_SPEC


def sweep_dirs(out: Path) -> list[Path]:
    root = out / "sweeps"
    return sorted(root.iterdir()) if root.is_dir() else []


def published(out: Path) -> list[Path]:
    if not out.is_dir():
        return []
    return sorted(
        p
        for p in out.iterdir()
        if not p.name.startswith(".") and p.name != "sweeps" and (p / "manifest.json").is_file()
    )


# ----------------------------------------------------------------------------------------------
# Validation: exit 2, nothing run


@pytest.mark.parametrize(
    ("grid", "expected"),
    [
        (["actuator.cam.kc=1000,2000"], ["points 0-1: actuator.cam.kc: unknown field (did you mean 'k_c'?)"]),
        (
            ["actuator.cam.k_c=soft,20000,hard"],
            [
                "point 0: actuator.cam.k_c: must be a number N/m (got 'soft')",
                "point 2: actuator.cam.k_c: must be a number N/m (got 'hard')",
            ],
        ),
        (["actuator.cam.k_c=-5,20000"], ["point 0: actuator.cam.k_c: must be > 0 N/m (got -5)"]),
        (
            ["analytic.q_points=11:21:3", "actuator.a=-1:0.03:2"],
            [
                "points 0, 2, 4: actuator.a: must be > 0 m (got -1.0)",
            ],
        ),
        (
            ["analytic.q_points=10:20:4"],
            [
                "point 1: analytic.q_points: must be an integer (got 13.3333333333333)",
                "point 2: analytic.q_points: must be an integer (got 16.6666666666667)",
            ],
        ),
        (["actuator.a=1:2"], ["--grid actuator.a: a range is start:stop:count or start:stop:count:log (got '1:2')"]),
        (["actuator.a=0.1:0.2:zero"], ["--grid actuator.a: range count must be an integer >= 1 (got 'zero')"]),
        (
            ["actuator.a=0.02,0.03;actuator.e=0.01"],
            [
                "--grid 'actuator.a=0.02,0.03;actuator.e=0.01': zipped parameters must have the same number of values "
                "(actuator.a has 2, actuator.e has 1)",
            ],
        ),
        (["name.first=1"], ["point 0: name.first: cannot set inside 'name', which is not a section"]),
    ],
)
def test_bad_grids_exit_2_before_anything_runs(tmp_path, sweep_cli, grid, expected):
    out = tmp_path / "runs"
    args = [a for g in grid for a in ("--grid", g)]
    res = sweep_cli("sweep", SMALL_SPEC, *args, "--out", out, "-q")
    assert res.code == 2, res.stderr
    assert res.err_lines == expected
    assert not out.exists()  # nothing ran, no folder made


def test_point_errors_are_the_validate_errors(sweep_cli, cli):
    bad = sweep_cli(
        "sweep", SMALL_SPEC, "--grid", "actuator.cam.k_c=-5", "--grid", "analytic.q_points=2.5", "--dry-run"
    )
    ref = cli("validate", SMALL_SPEC, "--set", "actuator.cam.k_c=-5", "--set", "analytic.q_points=2.5")
    assert bad.code == ref.code == 2
    assert bad.err_lines == [f"point 0: {line}" for line in ref.err_lines]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--where", "q_m0 > 0.4"], "--where: constraints select a design only with --best metric=min|max"),
        (["--best", "k_total_min=lowest"], "--best: goal must be min or max (got 'lowest')"),
        (["--best", "k=min", "--where", "import os"], "--where: expected name op number, got 'import os'"),
        (["--workers", "0"], "--workers: must be >= 1 (got 0)"),
        (["--scheduler", "tcp://x:1", "--dask", "local"], "--scheduler: give either --scheduler ADDRESS"),
    ],
)
def test_bad_options_exit_2(tmp_path, sweep_cli, args, expected):
    res = sweep_cli("sweep", SMALL_SPEC, "--grid", "actuator.a=0.02", "--out", tmp_path / "runs", "-q", *args)
    assert res.code == 2 and len(res.err_lines) == 1 and res.err_lines[0].startswith(expected), res.stderr


def test_example_sweep_files_are_valid(sweep_cli):
    pnsa = REPO / "specs" / "sweeps" / "pnsa-analytic.yaml"
    arm = REPO / "specs" / "paper" / "schmit2012-arm.yaml"
    counts = {}
    for f in sorted((REPO / "specs" / "sweeps").glob("*.yml")):
        extra = ("--set", "stages=[codesign]") if f.name.startswith("arm-") else ()
        res = sweep_cli("sweep", arm if extra else pnsa, "--sweep-file", f, *extra, "--dry-run")
        assert res.code == 0, (f, res.stderr)
        counts[f.name] = int(res.out_lines[-1].split()[0])
    assert counts == {"arm-lambda.yml": 5, "arm-yaw-speed.yml": 5, "pnsa-cam-arm.yml": 21, "pnsa-leaf-preload.yml": 16}


# ----------------------------------------------------------------------------------------------
# A small sweep: selection, figures, listing, diff


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    from tests.conftest import run_main

    out = tmp_path_factory.mktemp("cli") / "runs"
    res = run_main(
        "sweep",
        SMALL_SPEC,
        "--grid",
        "actuator.cam.k_c=16000:28000:4",
        "--grid",
        "actuator.a=0.025,0.03,0.035",
        "--workers",
        "2",
        "--out",
        out,
        "-q",
        "--best",
        "k_total_min=min",
        "--where",
        "q_m0_analytic>0.3",
        "--metric",
        "k_total_min",
        "--metric",
        "analytic.q_m0_analytic",
    )
    return out, res


def test_selection_is_printed_stored_and_correct(small_sweep):
    out, res = small_sweep
    assert res.code == 0, res.stderr
    [d] = sweep_dirs(out)
    t = store.read_table(d / "sweep.parquet").frame
    feasible = t[(t.status == "complete") & (t["analytic.q_m0_analytic"] > 0.3)]
    best = feasible.loc[feasible["analytic.k_total_min"].idxmin()]  # brute force over the stored table
    sel = json.loads((d / "selection.json").read_text())
    assert sel["point"] == int(best.point) and sel["run_id"] == best.run_id and sel["value"] == best["analytic.k_total_min"]
    assert sel["feasible"] == len(feasible) and sel["candidates"] == 12 and sel["where"] == ["q_m0_analytic > 0.3"]
    assert sel["column"] == "analytic.k_total_min"
    line = [x for x in res.out_lines if x.startswith("best ")]
    assert line and f"point {int(best.point)} " in line[0] and best.run_id in line[0]
    assert line[0].startswith("best analytic.k_total_min=min where q_m0_analytic > 0.3 among the 12 completed points (none infeasible): ")
    info = json.loads((d / "sweep.json").read_text())
    assert info["selection"]["point"] == sel["point"] and info["best"] == "k_total_min=min"
    assert info["plotted"] == ["analytic.k_total_min", "analytic.q_m0_analytic"]
    # the points kept no run folder; the chosen design was run once more as a tracked run, with its figures
    assert [p.name for p in published(out)] == [sel["run_id"]] and set(t.run_id) == {"", sel["run_id"]}
    chosen = out / sel["run_id"]
    assert (chosen / "report.html").is_file() and (chosen / "analytic" / "figures" / "analytic_stiffness.png").is_file()
    m = store.read_metrics(chosen / "metrics.parquet")
    for r in m.itertuples():  # the run computed what the point had: its row holds the run's metrics, exactly
        assert best[f"{r.stage}.{r.metric}"] == r.value


def test_figures_are_written(small_sweep):
    out, _ = small_sweep
    [d] = sweep_dirs(out)
    names = sorted(p.name for p in (d / "figures").iterdir())
    assert names == sorted(
        f"{n}.{ext}"
        for n in ("vs_actuator_cam_k_c", "vs_actuator_a", "heatmap_actuator_cam_k_c__actuator_a")
        for ext in ("png", "svg")
    )
    assert json.loads((d / "sweep.json").read_text())["figures"] == [
        "vs_actuator_cam_k_c",
        "vs_actuator_a",
        "heatmap_actuator_cam_k_c__actuator_a",
    ]


def test_sweeps_lists_and_points_diff(small_sweep, sweep_cli, cli, tmp_path):
    out, _ = small_sweep
    listing = sweep_cli("sweeps", "--out", out)
    [d] = sweep_dirs(out)
    assert listing.code == 0 and d.name in listing.stdout and "complete" in listing.stdout
    # --runs: every point a tracked run, so two points can be diffed
    out = tmp_path / "runs"
    res = sweep_cli("sweep", SMALL_SPEC, "--runs", "--grid", "actuator.cam.k_c=16000,28000", "--grid", "actuator.a=0.025,0.035",
                    "--workers", "1", "--out", out, "-q", "--no-sweep-figures")
    assert res.code == 0, res.stderr
    [d] = sweep_dirs(out)
    t = store.read_table(d / "sweep.parquet").frame
    assert len(published(out)) == 4 and set(t.run_id) == {p.name for p in published(out)}
    res = cli("diff", t.run_id[0], t.run_id[3], "--out", out, "--format", "json")
    assert res.code == 0, res.stderr
    diff = json.loads(res.stdout)
    assert "analytic.k_II1" in {m["metric"] for m in diff["metrics"]}  # k_c changed between them (diff names are stage-qualified)
    assert {s["path"] for s in diff["spec"]} >= {"actuator.cam.k_c", "actuator.a"}


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--best", "k_totl_max=max"],
         ["--best k_totl_max: not a metric or swept value of this sweep (did you mean 'analytic.k_total_max'?)"]),
        (["--best", "analytic.k_total_max=max", "--where", "q_m0_analytc > 0.1 and actuator.aa < 3"],
         ["--where q_m0_analytc: not a metric or swept value of this sweep (did you mean 'analytic.q_m0_analytic'?)",
          "--where actuator.aa: not a swept value or a stage's metric of this sweep (did you mean 'actuator.a'?)"]),
        (["--metric", "mechanism.k_total_min"],
         ["--metric mechanism.k_total_min: not a swept value or a stage's metric of this sweep (did you mean 'analytic.k_total_min'?)"]),
    ],
    ids=["typo-best", "typos-where", "stage-not-run"],
)
def test_unknown_names_exit_2_before_any_point_runs(tmp_path, sweep_cli, args, expected):
    out = tmp_path / "runs"
    res = sweep_cli("sweep", SMALL_SPEC, "--grid", "actuator.a=0.02,0.03", "--workers", "1", "--out", out, "-q", *args)
    assert res.code == 2 and res.err_lines == expected, res.stderr
    assert not out.exists()  # no point ran, no folder was made


def test_a_bare_name_two_stages_write_exits_2_naming_both(tmp_path, sweep_cli):
    out = tmp_path / "runs"
    res = sweep_cli("sweep", SMALL_SPEC, "--set", "stages=[analytic, mechanism]", "--set", "mechanism.q_points=11",
                    "--grid", "actuator.a=0.02,0.03", "--out", out, "-q", "--best", "k_total_min=max", "--dry-run")
    assert res.code == 2 and res.err_lines == [
        "--best k_total_min: 2 stages write this metric: analytic.k_total_min, mechanism.k_total_min (name one)"
    ]


# ----------------------------------------------------------------------------------------------
# Resume after SIGKILL


def kill_once(args: list[str], ready, poll_s: float) -> bool:
    """Run `pnsa ARGS` in a subprocess and SIGKILL it once ready() holds; True if it was still running then."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "pnsa_cli.cli", *args], cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 60
        while not ready():
            assert proc.poll() is None, f"sweep ended before it could be killed: {proc.stderr.read().decode()}"
            assert time.monotonic() < deadline, "sweep too slow to reach 4 points"
            time.sleep(poll_s)
        still_running = proc.poll() is None
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
    return still_running


def test_killed_sweep_without_run_folders_resumes_from_its_point_log(tmp_path, sweep_cli):
    """The default sweep killed mid-way: every point logged in points.jsonl before the kill stands for itself."""
    out = tmp_path / "runs"
    # points without run folders take ~30 ms: enough of them that the kill comes before the end
    args = ["sweep", str(SMALL_SPEC), "--grid", "actuator.cam.k_c=15000:30000:40", "--grid", "actuator.a=0.02,0.025,0.03",
            "--workers", "1", "--out", str(out), "-q", "--no-sweep-figures"]

    def logged() -> list:
        return [r for d in sweep_dirs(out) for r in store.read_json_lines(d / "points.jsonl")]

    assert kill_once(args, lambda: len(logged()) >= 4, poll_s=0.005)
    before = {r["index"] for r in logged()}
    assert 4 <= len(before) < 120
    [d] = sweep_dirs(out)
    assert json.loads((d / "sweep.json").read_text())["status"] == "running"  # SIGKILL: nobody could update it
    res = sweep_cli(*args)  # the same command again
    assert res.code == 0, res.stderr
    assert sweep_dirs(out) == [d]  # resumed into the same folder
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "complete" and len(info["attempts"]) == 2 and info["done"] == 120
    assert info["reused"] == len(before) and published(out) == []
    t = store.read_table(d / "sweep.parquet").frame
    assert set(t.point[t.reused]) == before and (t.status == "complete").all()
    assert sorted(r["index"] for r in logged()) == list(range(120))  # each point once: none ran twice


def test_killed_sweep_resumes_without_recomputing_completed_points(tmp_path, sweep_cli):
    out = tmp_path / "runs"
    args = [
        "sweep",
        "--runs",
        str(SMALL_SPEC),
        "--grid",
        "actuator.cam.k_c=15000:30000:4",
        "--grid",
        "actuator.a=0.02,0.025,0.03",
        "--workers",
        "1",
        "--out",
        str(out),
        "-q",
        "--no-sweep-figures",
    ]
    assert kill_once(args, lambda: len(published(out)) >= 4, poll_s=0.02)
    before = {json.loads((d / "manifest.json").read_text())["spec_hash"] for d in published(out)}
    assert 4 <= len(before) < 12
    [d] = sweep_dirs(out)
    assert json.loads((d / "sweep.json").read_text())["status"] == "running"  # SIGKILL: nobody could update it
    cached_keys = {p.name for p in (out / ".cache" / "analytic").iterdir() if not p.name.startswith(".")}
    first_runs = set(published(out))

    res = sweep_cli(*args)  # the same command again
    assert res.code == 0, res.stderr
    assert sweep_dirs(out) == [d]  # resumed into the same folder
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "complete" and len(info["attempts"]) == 2 and info["done"] == 12
    # every point published before the kill stands for itself (even those sweep.parquet had not recorded yet)
    assert info["reused"] == len(first_runs) and len(published(out)) == 12
    new_runs = [r for r in published(out) if r not in first_runs]
    for r in new_runs:
        m = json.loads((r / "manifest.json").read_text())
        assert m["spec_hash"] not in before
        stage = m["stages"]["analytic"]
        # computed, unless the killed process had cached it just before publishing its run
        assert stage["cache"] == ("hit" if stage["key"] in cached_keys else "miss")
    t = store.read_table(d / "sweep.parquet").frame
    assert set(t["run_id"]) == {r.name for r in published(out)} and t["reused"].sum() == len(first_runs)


@pytest.mark.slow
def test_dask_local_cluster_from_the_command_line(tmp_path, sweep_cli):
    """`--dask local`: a LocalCluster of 2 worker processes (fresh interpreters, the real stages)."""
    out = tmp_path / "runs"
    res = sweep_cli(
        "sweep",
        SMALL_SPEC,
        "--grid",
        "actuator.cam.k_c=17000,23000",
        "--dask",
        "local",
        "--workers",
        "2",
        "--out",
        out,
        "-q",
        "--no-sweep-figures",
    )
    assert res.code == 0, res.stderr
    [d] = sweep_dirs(out)
    info = json.loads((d / "sweep.json").read_text())
    assert info["attempts"][0]["executor"] == {"kind": "dask", "scheduler": "local", "workers": 2, "processes": True}
    assert info["done"] == 2 and published(out) == []  # the points came back as rows: nothing on the workers' disk


def logged_points(out: Path) -> int:
    """Points the sweep has logged in points.jsonl (a line per point, as it finishes)."""
    return sum(len(store.read_json_lines(d / "points.jsonl")) for d in sweep_dirs(out))


def test_ctrl_c_on_the_pool_marks_the_sweep_interrupted(tmp_path):
    """SIGINT to the parent of a 2-worker pool: exit 130, folder marked interrupted, workers stopped."""
    out = tmp_path / "runs"
    args = [
        "sweep",
        str(SMALL_SPEC),
        "--grid",
        "actuator.cam.k_c=15000:30000:400",  # ~25 ms a point: seconds of work, so that Ctrl-C comes mid-way
        "--workers",
        "2",
        "--out",
        str(out),
        "-q",
        "--no-sweep-figures",
    ]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "pnsa_cli.cli", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while logged_points(out) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, "sweep ended or stalled before Ctrl-C"
            time.sleep(0.005)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "sweep interrupted: the same command resumes it" in stderr and "Traceback" not in stderr
    [d] = sweep_dirs(out)
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "interrupted" and info["attempts"][0]["status"] == "interrupted"
    assert 2 <= info["done"] < 400 and info["pending"] == 400 - info["done"]
    assert info["done"] == logged_points(out)  # written on Ctrl-C: every point that finished is counted
