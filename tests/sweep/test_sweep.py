"""Sweeps end to end: points computed in memory (the default) or as ordinary runs (`point_runs`, --runs) on
every executor, the sweep folder, failures, interruption. The run-folder points are the reference the
in-memory ones are held to, column for column.

Behaviour from issue 8 and pnsa_cli/sweep/sweep.py's docstring. Points use tests/specs/small.yaml
with the figure-free analytic stage of tests/sweep/conftest.py. The physics checks (which prove a
swept value reached the right spec field of the right run) come from the closed forms' structure:
k_II1 (27) is proportional to k_c and independent of a; k_I1(0) (23) does not depend on k_c; and
k_a(0, 0) = k_I1(0) + k_II1 (C.5).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from pnsa_cli.sweep.executors import DaskExecutor, InProcessExecutor, ProcessPoolExecutor
from pnsa_cli.sweep.grid import make_grid, parse_grid_option
from pnsa_cli.sweep.sweep import SweepDefinition, prepare, run_sweep
from pnsa_cli.tracking import store
from tests.conftest import SMALL_SPEC
from tests.sweep.doubles import FAIL_K_C, REGISTRY

K_C = "actuator.cam.k_c=15000:30000:5"  # 15000, 18750, 22500, 26250, 30000 N/m
ARM = "actuator.a=0.02,0.03,0.04,0.05"  # m
METRICS = [f"analytic.{m}" for m in ("k_II1", "k_II3", "k_I1_min", "k_total_min", "k_total_max", "minimal_k_1", "minimal_k_3")]


def definition(*grid: str, name: str = "t", **kw) -> SweepDefinition:
    return SweepDefinition(
        name=name,
        base=store.read_spec_file(SMALL_SPEC),
        grid=make_grid([parse_grid_option(g) for g in grid]),
        spec_source=str(SMALL_SPEC),
        **kw,
    )


def points(*grid: str):
    return prepare(definition(*grid))


def manifest(run_dir):
    return json.loads((run_dir / "manifest.json").read_text())


def run_dirs(out):
    return sorted(p for p in out.iterdir() if not p.name.startswith(".") and (p / "manifest.json").is_file())


@pytest.fixture(scope="module")
def pnsa20(tmp_path_factory):
    """The 20-point PNSA sweep (k_c x a), in-process; shared by the checks below."""
    out = tmp_path_factory.mktemp("pnsa20") / "runs"
    with InProcessExecutor() as ex:
        result = run_sweep(points(K_C, ARM), out, ex, figures=False, point_runs=True)
    return out, result


def test_points_without_run_folders_match_the_runs_exactly(tmp_path, pnsa20):
    """The default sweep: every point computed in memory, the same row as its run, nothing written but the sweep."""
    out = tmp_path / "runs"
    with InProcessExecutor() as ex:
        lean = run_sweep(points(K_C, ARM), out, ex, figures=False)
    ref = pnsa20[1].table
    assert lean.status == "complete" and lean.counts.done == 20 and lean.counts.cached == 0
    same = [c for c in ref.columns if c not in ("run_id", "seconds")]
    assert set(lean.table.columns) == set(ref.columns)
    pd.testing.assert_frame_equal(lean.table[same], ref[same], check_exact=True)  # metrics, checks, verdicts, reasons
    assert set(lean.table["run_id"]) == {""}
    assert sorted(p.name for p in out.iterdir()) == ["sweeps"]  # no run folder, no cache
    log = store.read_json_lines(lean.sweep_dir / "points.jsonl")
    assert sorted(r["index"] for r in log) == list(range(20)) and all(len(r["keys"]) == 2 for r in log)
    info = json.loads((lean.sweep_dir / "sweep.json").read_text())
    assert info["point_runs"] is False and json.loads((pnsa20[1].sweep_dir / "sweep.json").read_text())["point_runs"] is True
    # every point's stage keys are the keys its run used: the same cache entries, the same code
    for r in log:
        run = pnsa20[0] / ref["run_id"][r["index"]]
        assert r["keys"] == {n: e["key"] for n, e in manifest(run)["stages"].items()}
    # the time of a point is its stage functions', nearly all of it
    assert all(0 < sum(r["stage_seconds"].values()) <= r["seconds"] for r in log)


def test_twenty_point_sweep_runs_every_point_as_a_run(pnsa20):
    out, result = pnsa20
    t = result.table
    assert result.status == "complete" and (result.counts.done, result.counts.failed, result.counts.cached, result.counts.reused) == (
        20,
        0,
        0,
        0,
    )
    assert list(t["point"]) == list(range(20)) and set(t["status"]) == {"complete"}
    assert len(run_dirs(out)) == 20
    # each point's run has the point's values in its resolved spec
    grid_points = make_grid([parse_grid_option(K_C), parse_grid_option(ARM)]).points()
    for row in t.to_dict(orient="records"):
        run = out / row["run_id"]
        spec = yaml.safe_load((run / "spec.yaml").read_text())
        assert spec["actuator"]["cam"]["k_c"] == row["actuator.cam.k_c"]
        assert spec["actuator"]["a"] == row["actuator.a"]
        assert manifest(run)["status"] == "complete"
        m = store.read_metrics(run / "metrics.parquet")
        assert len(m) > 10
        for r in m.itertuples():
            assert row[f"{r.stage}.{r.metric}"] == r.value  # every scalar metric of the run is a column, exactly
        point = grid_points[row["point"]]
        assert manifest(run)["overrides"] == [f"actuator.cam.k_c={point['actuator.cam.k_c']}", f"actuator.a={point['actuator.a']}"]
        assert manifest(run)["sweep"] == {"id": result.sweep_id, "point": row["point"]}


def test_swept_values_reach_the_right_fields(pnsa20):
    t = pnsa20[1].table
    # (27): k_II1 proportional to k_c, independent of a
    ratio = t["analytic.k_II1"] / t["actuator.cam.k_c"]
    assert np.ptp(ratio) <= 1e-12 * abs(ratio.iloc[0])
    # (23): k_I1(0) depends on a only
    for _, grp in t.groupby("actuator.a"):
        assert np.ptp(grp["analytic.k_I1_min"]) <= 1e-12 * grp["analytic.k_I1_min"].abs().max()
    assert t.groupby("actuator.a")["analytic.k_I1_min"].first().is_monotonic_increasing  # stiffer with a longer arm
    # C.5 decomposition
    np.testing.assert_allclose(t["analytic.k_total_min"], t["analytic.k_I1_min"] + t["analytic.k_II1"], rtol=1e-12, atol=1e-12)


def test_sweep_folder_contents(pnsa20):
    out, result = pnsa20
    d = result.sweep_dir
    assert d.parent == out / "sweeps" and d.name.endswith("_t_" + prepare(definition(K_C, ARM)).digest[:8])
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "complete" and info["point_count"] == 20
    assert (info["done"], info["failed"], info["cached"], info["reused"], info["pending"]) == (20, 0, 0, 0, 0)
    assert info["grid"] == [
        {"actuator.cam.k_c": [15000, 18750, 22500, 26250, 30000]},
        {"actuator.a": [0.02, 0.03, 0.04, 0.05]},
    ]
    assert info["attempts"][0]["executor"] == {"kind": "in-process", "workers": 1}
    table = store.read_table(d / "sweep.parquet")
    pd.testing.assert_frame_equal(table.frame, result.table, check_dtype=False, check_exact=True)  # text as str
    assert table.units["actuator.cam.k_c"] == "N/m" and table.units["actuator.a"] == "m"
    assert table.units["analytic.k_II1"] == "Nm/rad" and table.units["seconds"] == "s"
    assert (d / "report.html").is_file() and d.name in (d / "report.html").read_text()
    assert store.table_metadata(d / "sweep.parquet")["pnsa.sweep_id"] == d.name


def test_process_pool_gives_the_same_results(tmp_path, pnsa20):
    out = tmp_path / "runs"
    with ProcessPoolExecutor(2) as ex:
        result = run_sweep(points(K_C, ARM), out, ex, figures=False)
    assert result.counts.done == 20 and result.counts.cached == 0  # a fresh cache: all computed in workers
    ref = pnsa20[1].table
    pd.testing.assert_frame_equal(result.table[METRICS], ref[METRICS], check_exact=True)
    assert json.loads((result.sweep_dir / "sweep.json").read_text())["attempts"][0]["executor"]["workers"] == 2
    assert not list(out.glob(".tmp-*"))


@pytest.mark.parametrize("point_runs", [False, True])
def test_dask_local_cluster_gives_the_same_results(tmp_path, pnsa20, point_runs):
    out = tmp_path / "runs"
    with DaskExecutor(workers=2, processes=False) as ex:
        result = run_sweep(
            prepare(definition("actuator.cam.k_c=15000,22500", "actuator.a=0.02,0.03,0.04")), out, ex, figures=False,
            point_runs=point_runs,
        )
    assert result.status == "complete" and result.counts.done == 6 and len(run_dirs(out)) == (6 if point_runs else 0)
    ref = pnsa20[1].table.set_index(["actuator.cam.k_c", "actuator.a"])
    got = result.table.set_index(["actuator.cam.k_c", "actuator.a"])
    pd.testing.assert_frame_equal(got[METRICS], ref.loc[got.index, METRICS], check_exact=True)
    assert json.loads((result.sweep_dir / "sweep.json").read_text())["attempts"][0]["executor"]["kind"] == "dask"


@pytest.mark.parametrize("point_runs", [False, True])
def test_another_grid_is_a_new_folder_of_cache_hits(pnsa20, point_runs):
    """The cache entries of a sweep with --runs serve a later sweep, with run folders or without (read only)."""
    out, first = pnsa20
    before = run_dirs(out)
    with InProcessExecutor() as ex:
        again = run_sweep(
            prepare(definition("actuator.cam.k_c=15000:30000:5", "actuator.a=0.02,0.03", name=f"t{point_runs}")), out, ex,
            figures=False, point_runs=point_runs,
        )
    assert not again.resumed and not again.unchanged and again.sweep_dir != first.sweep_dir
    assert again.counts.cached == again.counts.done == 10 and again.counts.reused == 0
    assert len(run_dirs(out)) == len(before) + (10 if point_runs else 0)
    ref = first.table.set_index(["actuator.cam.k_c", "actuator.a"])
    got = again.table.set_index(["actuator.cam.k_c", "actuator.a"])
    pd.testing.assert_frame_equal(got[METRICS], ref.loc[got.index, METRICS], check_exact=True)


@pytest.mark.parametrize("point_runs", [False, True])
def test_rerun_of_an_unchanged_finished_sweep_reuses_its_folder_and_runs(tmp_path, point_runs):
    out = tmp_path / "runs"
    grid = ("actuator.cam.k_c=16000,24000", "actuator.a=0.025,0.035")
    with InProcessExecutor() as ex:
        first = run_sweep(prepare(definition(*grid)), out, ex, figures=False, point_runs=point_runs)
    before = run_dirs(out)
    assert len(before) == (4 if point_runs else 0)
    with InProcessExecutor() as ex:
        again = run_sweep(prepare(definition(*grid)), out, ex, figures=False, point_runs=point_runs)
    assert again.unchanged and again.sweep_dir == first.sweep_dir and again.counts.reused == again.counts.done == 4
    assert run_dirs(out) == before  # no new run folder
    assert list(again.table["run_id"]) == list(first.table["run_id"]) and list(again.table["reused"]) == [True] * 4
    pd.testing.assert_frame_equal(again.table[METRICS], first.table[METRICS], check_exact=True)
    info = json.loads((first.sweep_dir / "sweep.json").read_text())
    assert [a["reused"] for a in info["attempts"]] == [0, 4] and info["status"] == "complete"
    # --force recomputes: a new folder, new runs
    with InProcessExecutor() as ex:
        forced = run_sweep(prepare(definition(*grid)), out, ex, figures=False, force=True, point_runs=point_runs)
    assert forced.sweep_dir != first.sweep_dir and forced.counts.reused == 0 and len(run_dirs(out)) == (8 if point_runs else 0)
    pd.testing.assert_frame_equal(forced.table[METRICS], first.table[METRICS], check_exact=True)


def test_a_sweep_with_runs_reuses_points_without_run_folders_only_as_runs(tmp_path):
    """--runs asks for run folders: a finished sweep whose points have none is not taken up, a new folder is;
    the other way round, a sweep without --runs takes up the runs of a finished sweep with them."""
    out = tmp_path / "runs"
    grid = ("actuator.cam.k_c=16000,24000",)
    with InProcessExecutor() as ex:
        lean = run_sweep(prepare(definition(*grid)), out, ex, figures=False)
        runs_sweep = run_sweep(prepare(definition(*grid)), out, ex, figures=False, point_runs=True)
        lean_again = run_sweep(prepare(definition(*grid)), out, ex, figures=False)
    assert runs_sweep.sweep_dir != lean.sweep_dir and runs_sweep.counts.reused == 0 and len(run_dirs(out)) == 2
    assert lean_again.unchanged and lean_again.sweep_dir == runs_sweep.sweep_dir
    assert list(lean_again.table["run_id"]) == list(runs_sweep.table["run_id"])


@pytest.mark.parametrize("point_runs", [False, True])
def test_a_point_whose_code_changed_is_not_reused(tmp_path, monkeypatch, point_runs):
    """A finished sweep whose points' stage keys are no longer current (the code changed) starts a new
    folder, and the old one stays as the record of what the old code gave."""
    from pnsa_cli.sweep import sweep as sweep_module

    out = tmp_path / "runs"
    with InProcessExecutor() as ex:
        first = run_sweep(prepare(definition("actuator.cam.k_c=16000,24000")), out, ex, figures=False, point_runs=point_runs)
    real = sweep_module.expected_keys
    monkeypatch.setattr(sweep_module, "expected_keys", lambda data, registry: {**real(data, registry), "analytic": "changed"})
    with InProcessExecutor() as ex:
        again = run_sweep(prepare(definition("actuator.cam.k_c=16000,24000")), out, ex, figures=False, point_runs=point_runs)
    # with runs, the cache entries are hits (the patched keys are the sweep's view, not the runner's)
    assert again.sweep_dir != first.sweep_dir and again.counts.reused == 0 and again.counts.cached == (2 if point_runs else 0)
    assert json.loads((first.sweep_dir / "sweep.json").read_text())["status"] == "complete"


class InterruptAfter:
    """An in-process executor whose user presses Ctrl-C after n points."""

    def __init__(self, n):
        self.n, self.inner = n, InProcessExecutor()

    def describe(self):
        return {"kind": "in-process", "workers": 1}

    def run(self, tasks):
        points = self.inner.run(tasks)  # lazy: a point is computed when it is asked for
        for _ in range(self.n):
            yield next(points)
        raise KeyboardInterrupt


@pytest.mark.parametrize("point_runs", [False, True])
def test_interrupted_sweep_is_marked_and_resumes_from_the_cache(tmp_path, point_runs):
    out = tmp_path / "runs"
    prepared = prepare(definition("actuator.cam.k_c=16000:24000:3", "actuator.a=0.025,0.035"))
    with pytest.raises(KeyboardInterrupt) as info:
        run_sweep(prepared, out, InterruptAfter(3), figures=False, point_runs=point_runs)
    sweeps = list((out / "sweeps").iterdir())
    assert len(sweeps) == 1
    assert any("rerun the same command to resume" in n and str(sweeps[0]) in n for n in info.value.__notes__)
    state = json.loads((sweeps[0] / "sweep.json").read_text())
    assert state["status"] == "interrupted" and (state["done"], state["pending"]) == (3, 3)
    partial = store.read_table(sweeps[0] / "sweep.parquet").frame
    assert list(partial["status"]) == ["complete"] * 3 + ["pending"] * 3

    with InProcessExecutor() as ex:
        result = run_sweep(
            prepare(definition("actuator.cam.k_c=16000:24000:3", "actuator.a=0.025,0.035")), out, ex, figures=False,
            point_runs=point_runs,
        )
    assert result.resumed and result.sweep_dir == sweeps[0] and result.status == "complete"
    assert list(result.table["reused"]) == [True] * 3 + [False] * 3  # the 3 done before Ctrl-C are not run again
    assert list(result.table["run_id"][:3]) == list(partial["run_id"][:3]) and len(run_dirs(out)) == (6 if point_runs else 0)
    assert list(result.table["cached"]) == [False] * 6  # the resumed points were not read from a cache either
    if not point_runs:  # 3 lines before Ctrl-C, 3 after
        assert sorted(r["index"] for r in store.read_json_lines(sweeps[0] / "points.jsonl")) == list(range(6))
    state = json.loads((sweeps[0] / "sweep.json").read_text())
    assert [a["status"] for a in state["attempts"]] == ["interrupted", "complete"] and state["reused"] == 3


@pytest.mark.parametrize("point_runs", [False, True])
def test_failed_point_is_recorded_and_the_others_finish(tmp_path, sweep_cli, point_runs):
    out = tmp_path / "runs"
    runs_flag = ("--runs",) if point_runs else ()
    res = sweep_cli(
        "sweep",
        *runs_flag,
        SMALL_SPEC,
        "--set",
        "actuator.a=0.04",  # the calibration double warns: a check of the stage before the failure
        "--grid",
        f"actuator.cam.k_c=15000,{FAIL_K_C:g},20000",
        "--workers",
        "1",
        "--out",
        out,
        "-q",
        "--no-sweep-figures",
        "--registry",
        REGISTRY,
    )
    assert res.code == 1, res.stderr
    [d] = list((out / "sweeps").iterdir())
    t = store.read_table(d / "sweep.parquet").frame
    assert list(t["status"]) == ["complete", "failed", "complete"]
    assert "injected test failure at actuator.cam.k_c = 12345 N/m" in t["error"][1]
    if point_runs:
        failed_run = out / t["run_id"][1]
        assert manifest(failed_run)["status"] == "failed"  # the runner's failed run folder, linked from the row
    else:
        assert set(t["run_id"]) == {""} and sorted(p.name for p in out.iterdir()) == ["sweeps"]
    assert np.isnan(t["analytic.k_II1"][1]) and np.isfinite(t["analytic.k_II1"][[0, 2]]).all()
    # the failed point keeps the metrics and checks of the stage that completed before the failure
    assert t["calibration.a"][1] == 0.04 and t["check.calibration.lever_arm_compact"][1] == "warn"
    assert t["check.analytic.negative_stiffness"][1] == "" and t["verdict"][1] == "warnings"
    assert t["reason"][1] == "run failed: injected test failure at actuator.cam.k_c = 12345 N/m"
    assert list(t["check.analytic.negative_stiffness"][[0, 2]]) == ["fail", "fail"]  # a = 0.04 m: no negative stiffness
    assert t["reason"][0].startswith("analytic.negative_stiffness: k_a(0, 0) = ") and t["verdict"][0] == "infeasible"
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "failed" and (info["done"], info["failed"]) == (2, 1)
    assert "1 failed" in res.stdout
    # the same sweep again: a numerics failure of the same inputs and code would recur, so it is reused too
    again = sweep_cli("sweep", *runs_flag, SMALL_SPEC, "--set", "actuator.a=0.04", "--grid", f"actuator.cam.k_c=15000,{FAIL_K_C:g},20000",
                      "--workers", "1", "--out", out, "-q", "--no-sweep-figures", "--registry", REGISTRY)
    assert again.code == 1 and list((out / "sweeps").iterdir()) == [d]
    assert (f"sweep {d.name}: unchanged, reused (3 points, nothing ran; 1 failed in the numerics and would fail again: "
            f"--force reruns them) -> {d}") in again.out_lines
    assert list(store.read_table(d / "sweep.parquet").frame["run_id"]) == list(t["run_id"])


def test_failed_point_on_the_pool_does_not_stop_the_others(tmp_path):
    out = tmp_path / "runs"
    with ProcessPoolExecutor(2) as ex:
        result = run_sweep(
            prepare(definition(f"actuator.cam.k_c={FAIL_K_C:g},15000,20000,25000", registry=REGISTRY)), out, ex, figures=False
        )
    assert list(result.table["status"]) == ["failed", "complete", "complete", "complete"]
    assert result.table["error"][0].startswith("injected test failure")


@pytest.mark.slow
def test_point_figures_on_the_pool_when_asked(tmp_path):
    """Points draw their stage figures only when asked (rendered in forked workers) through a 2-worker pool."""
    out = tmp_path / "runs"
    with ProcessPoolExecutor(2) as ex:
        result = run_sweep(points("actuator.cam.k_c=18000,26000"), out, ex, figures=False, point_figures=True)
    assert result.counts.done == 2
    for run_id in result.table["run_id"]:
        figs = sorted(p.name for p in (out / run_id / "analytic" / "figures").glob("*.png"))
        assert figs == ["analytic_curves.png", "analytic_modes.png", "analytic_stiffness.png"]


def blas_threads() -> dict[str, int]:
    """Thread count of every OpenBLAS loaded in this process, read with its own getter."""
    import ctypes

    with open("/proc/self/maps", encoding="utf-8") as fh:
        paths = {line.split()[-1] for line in fh if "openblas" in line.lower() and line.rstrip().endswith(".so")}
    out = {}
    for path in paths:
        lib = ctypes.CDLL(path)
        for sym in ("openblas_get_num_threads", "scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads"):
            if hasattr(lib, sym):
                out[path.rsplit("/", 1)[-1]] = getattr(lib, sym)()
                break
    return out


def test_pool_workers_run_single_threaded_blas():
    """The pool's worker initializer sets every loaded OpenBLAS to SWEEP_WORKER_BLAS_THREADS."""
    import scipy.linalg  # noqa: F401 - load scipy's OpenBLAS too, as the stages do

    from pnsa_cli.tolerances import SWEEP_WORKER_BLAS_THREADS

    parent = blas_threads()
    with ProcessPoolExecutor(2) as ex:
        workers = ex._pool.submit(blas_threads).result()
    assert len(workers) == len(parent) >= 1, (parent, workers)
    assert set(workers.values()) == {SWEEP_WORKER_BLAS_THREADS}, workers


# ----------------------------------------------------------------------------------------------
# The arm: a sweep over the curvature weight lambda of the co-design (Schmit 2012, (61), Fig. 6)

SCHMIT_SMALL = SMALL_SPEC.parent / "schmit_small.yaml"
LAMBDAS = "codesign.lambda_nonlinear=0.2,20"  # s rad^4


def arm_points():
    base = store.read_spec_file(SCHMIT_SMALL)
    base["stages"] = ["codesign"]  # the co-design alone (no spools): ~3 s a point
    definition = SweepDefinition(
        name="arm-lambda",
        base=base,
        grid=make_grid([parse_grid_option(LAMBDAS)]),
        spec_source=str(SCHMIT_SMALL),
        spec_dir=str(SCHMIT_SMALL.parent),
    )
    return prepare(definition)


def check_lambda_sweep(t):
    """lambda reaches only the nonlinear design, and the penalised fit moves toward the linear one.

    At the fixed initial trajectory the spring is a penalised least-squares fit (37)-(45), (61): its
    torque cost cannot fall as lambda grows, and lambda -> inf is the linear (affine) spring, so
    cost_nonlinear(0.2) <= cost_nonlinear(20) <= cost_linear. The no-spring and linear columns do not
    depend on lambda at all (bit-equal).
    """
    assert list(t["status"]) == ["complete", "complete"], list(t["error"])
    assert t["codesign.cost_none_initial"][0] == t["codesign.cost_none_initial"][1]
    assert t["codesign.cost_linear_initial"][0] == t["codesign.cost_linear_initial"][1]
    nl = t["codesign.cost_nonlinear_initial"]
    assert nl[0] <= nl[1] <= t["codesign.cost_linear_initial"][0]
    assert nl[0] < nl[1]  # the weight really changed between the points


@pytest.mark.slow
def test_arm_lambda_sweep_on_the_pool(tmp_path):
    with ProcessPoolExecutor(2) as ex:
        result = run_sweep(arm_points(), tmp_path / "runs", ex, figures=False)
    check_lambda_sweep(result.table)


@pytest.mark.slow
def test_arm_lambda_sweep_on_a_dask_local_cluster(tmp_path):
    with DaskExecutor(workers=2, processes=False) as ex:
        result = run_sweep(arm_points(), tmp_path / "runs", ex, figures=False)
    check_lambda_sweep(result.table)
