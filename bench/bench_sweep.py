"""Benchmark: sweeps of the paper's PNSA (analytic): 1 vs 2 workers, this tree vs the baseline, and Dask vs the pool.

1. Scaling (issue 16, target 3: the 2-worker efficiency >= 0.9 of the bare two-process ceiling; issue 8's
   1.8x speedup is retired, the ceiling being 1.5-1.7x on this VM): specs/sweeps/pnsa-analytic.yaml swept
   over 64 values of actuator.cam.k_c with this tree's default points (computed in memory, no run folder:
   ~25 ms each), and once more over 8 values with every point a run folder (--runs, reported, not judged),
   every point a cache miss (a fresh runs folder each time), run in
   ROUNDS interleaved rounds of three, so that the machine's drift (this is a shared VM whose speed
   moves by 20 % from minute to minute) falls on all three alike:
   - serial: the sweep in-process (1 worker);
   - pool:   the sweep on a 2-worker process pool (pool start-up included);
   - bare:   the machine's ceiling for this work: the same 8 points split between two plain forked
             processes that do nothing but call run_point (no pool, no sweep folder, no parent loop).
   speedup = serial / pool, ceiling = serial / bare, executor efficiency = bare / pool (= speedup /
   ceiling); the medians over the rounds are reported and the target is judged on the median
   efficiency. The per-point slowdown (mean point time in the bare processes / in the serial run) says
   how much slower one point runs while the other vCPU runs one too; it, not the executor, is what
   separates the ceiling from 2. An interference probe runs the 8 points in-process alone and beside a
   pure-Python counting loop on the other vCPU, and times that loop on two processes: on a machine
   whose vCPUs are two free cores the slowdown is ~1 and the loop scales ~2.
   Sweep figures are off (they are drawn in the parent after the points, the same for all three);
   no per-point figures.
2. Versus the baseline (issue 16, target 3: an 8-point sweep at one worker >= 3x faster than commit
   3004e53): `pnsa sweep specs/sweeps/pnsa-analytic.yaml --grid <the 8 k_c values> --workers 1 --out
   <fresh folder> --quiet`, each side's CLI in a fresh interpreter (bench/baseline.py: run_python for the
   baseline worktree, run_current for this tree), baseline and this tree alternating, BASELINE_ROUNDS
   rounds, the fastest of each side kept. Each side runs with its defaults: the baseline makes every
   point a run folder and draws its stage figures (it had no way not to), this tree computes the points
   in memory (`--runs` keeps run folders, `--figures` draws them too); both draw the sweep's own figures
   and page. This tree with `--runs` is timed beside them (reported, not judged). Timed: the command (after both sides have
   imported the CLI and the sweep and runner modules, `start_s`), and the whole process from the outside.
   The target is judged on the command; the process time (with interpreter and import start-up, what a
   user waits for) is reported beside it.
3. The per-point split (issue 16, target 3: per-point time >= 80 % numerics), from the same runs: of
   each point's wall time (the sweep table's `seconds`, run_point in its worker), the stage functions'
   time (every Stage.run wrapped in a timer by the snippet: the numerics alone) against the rest, and,
   for a point with a run folder, from its manifest.json, the stages' `numerics_seconds` (the stage
   function plus writing its tables to the cache and copying them into the run folder) and the run's
   `seconds`; for a point without, the stage seconds its points.jsonl line records. The median
   fraction over the points of this tree's fastest round is judged (stage functions / point wall).
4. Executor overhead: the same 16 points as cache hits (the cheapest possible point, so the
   executor's own cost shows), on the 2-worker process pool and on a 2-worker Dask LocalCluster
   (worker processes). Overhead per point = (Dask time - pool time) / 16; start-up of the pool and
   of the cluster are reported separately.

`--quick` (a check that the script works, not a measurement): 2 points instead of 8, 4 instead of 16 and 64,
one round of each; the JSON then says "quick": true.

Results go to bench/results/sweep.json.  Run: .venv/bin/python bench/bench_sweep.py [--quick]
"""

from __future__ import annotations

import os
import queue
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import baseline  # noqa: E402  (bench/baseline.py, beside this file)

from pnsa_cli.sweep.executors import (  # noqa: E402
    DaskExecutor,
    InProcessExecutor,
    PointTask,
    ProcessPoolExecutor,
    limit_blas_threads,
    run_point,
)
from pnsa_cli.sweep.grid import make_grid, parse_grid_option  # noqa: E402
from pnsa_cli.sweep.sweep import SweepDefinition, prepare, run_sweep  # noqa: E402
from pnsa_cli.tolerances import SWEEP_WORKER_BLAS_THREADS  # noqa: E402
from pnsa_cli.tracking import store  # noqa: E402

QUICK = "--quick" in sys.argv[1:]  # a check that the script runs: 2 points, one round
SPEC = ROOT / "specs" / "sweeps" / "pnsa-analytic.yaml"  # the paper PNSA, analytic stage only
SPEC_REL = "specs/sweeps/pnsa-analytic.yaml"  # the same file in each tree (identical at 3004e53)
POINTS = 2 if QUICK else 8
SCALING_GRID = f"actuator.cam.k_c=16000:30000:{POINTS}"
# points without run folders (the default) take ~25 ms: the scaling of those is measured on 64 of them, so that
# the pool's start-up and the parent's per-point work are weighed against enough numerics to mean something
ROW_POINTS = 4 if QUICK else 64
ROW_GRID = f"actuator.cam.k_c=16000:30000:{ROW_POINTS}"
OVERHEAD_POINTS = 4 if QUICK else 16
OVERHEAD_GRID = f"actuator.cam.k_c=16000:31000:{OVERHEAD_POINTS}"
ROUNDS = 1 if QUICK else 3
BASELINE_ROUNDS = 1 if QUICK else 2
RETIRED_SPEEDUP = 1.8  # issue 8's target, retired by issue 16 (the bare ceiling is 1.5-1.7x here)
TARGET_EFFICIENCY = 0.9  # issue 16: pool / bare two-process ceiling
TARGET_RATIO = 3.0  # issue 16: baseline / this tree, 8-point sweep at one worker
TARGET_NUMERICS = 0.8  # issue 16: median fraction of a point's wall time spent in the stage functions
BARE_TIMEOUT_S = 600.0
CLI_TIMEOUT_S = 1800.0


def sweep(grid: str, name: str = "bench"):
    definition = SweepDefinition(
        name=name, base=store.read_spec_file(SPEC), grid=make_grid([parse_grid_option(grid)]), spec_source=str(SPEC)
    )
    return prepare(definition)


def timed(prepared, out: Path, executor, point_runs: bool = False) -> tuple[float, float, object]:
    """(start-up seconds, sweep seconds, result) of one sweep on an executor."""
    t0 = time.perf_counter()
    with executor as ex:
        t1 = time.perf_counter()
        result = run_sweep(prepared, out, ex, figures=False, point_runs=point_runs)
        t2 = time.perf_counter()
    return t1 - t0, t2 - t1, result


def _bare_worker(tasks: list[PointTask], results) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_blas_threads(SWEEP_WORKER_BLAS_THREADS)  # what the pool's workers do too
    done = [run_point(t) for t in tasks]
    results.put([r.seconds if r.status == "complete" else None for r in done])


def bare(prepared, out: Path, point_runs: bool = False) -> tuple[float, list[float]]:
    """(wall seconds, point seconds) of the points split between two plain forked processes."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    tasks = [PointTask(i, d, str(out), f"bench-p{i}", str(SPEC), run_folder=point_runs) for i, d in enumerate(prepared.data)]
    results = ctx.Queue()
    t0 = time.perf_counter()
    procs = [ctx.Process(target=_bare_worker, args=(tasks[k::2], results)) for k in range(2)]
    for proc in procs:
        proc.start()
    try:  # a worker that dies never answers: wait for a generous multiple of a point's time, not forever
        seconds = [x for _ in procs for x in results.get(timeout=BARE_TIMEOUT_S)]
    except queue.Empty:
        for proc in procs:
            proc.terminate()
            proc.join()
        raise RuntimeError("a bare benchmark process died without a result") from None
    for proc in procs:
        proc.join()
    wall = time.perf_counter() - t0
    if any(proc.exitcode != 0 for proc in procs) or len(seconds) != len(tasks) or None in seconds:
        raise RuntimeError("a bare benchmark process failed a point")  # a failed point is fast: no ceiling from it
    return wall, seconds


def scaling_round(prepared, reverse: bool, point_runs: bool = False) -> dict[str, float]:
    """One round: serial sweep, 2-worker pool sweep, bare 2-process ceiling, each on fresh folders
    (in the reverse order every other round, so a drift of the machine's speed favours none)."""
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b, tempfile.TemporaryDirectory() as c:
        jobs = {
            "serial": lambda: timed(prepared, Path(a), InProcessExecutor(), point_runs),
            "pool": lambda: timed(prepared, Path(b), ProcessPoolExecutor(2), point_runs),
            "bare": lambda: bare(prepared, Path(c), point_runs),
        }
        got = {name: jobs[name]() for name in (reversed(list(jobs)) if reverse else jobs)}
    _, serial, r1 = got["serial"]
    pool_start, pool, r2 = got["pool"]
    bare_wall, bare_seconds = got["bare"]
    for r in (r1, r2):
        if r.counts.done != len(prepared.points) or r.counts.cached != 0:
            raise RuntimeError(f"benchmark sweep did not compute {len(prepared.points)} points: {r.counts}")
    serial_point = float(r1.table["seconds"].mean())
    return {
        "serial_s": round(serial, 3),
        "pool_s": round(pool_start + pool, 3),
        "pool_start_s": round(pool_start, 3),
        "bare_s": round(bare_wall, 3),
        "serial_point_s": round(serial_point, 3),
        "pool_point_s": round(float(r2.table["seconds"].mean()), 3),
        "bare_point_s": round(statistics.mean(bare_seconds), 3),
        "speedup": round(serial / (pool_start + pool), 3),
        "ceiling": round(serial / bare_wall, 3),
        "efficiency": round(bare_wall / (pool_start + pool), 3),
        "point_slowdown": round(statistics.mean(bare_seconds) / serial_point, 3),
    }


def _count(n: int) -> int:
    total = 0
    for i in range(n):
        total += i
    return total


def _count_forever(stop) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while not stop.is_set():
        _count(200_000)


def interference(prepared) -> dict[str, float]:
    """What the second vCPU costs the first: the 8 points in-process, alone and beside a pure-Python
    counting loop on the other vCPU, and how that loop itself scales on two processes."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    with tempfile.TemporaryDirectory() as a:
        _, alone, _ = timed(prepared, Path(a), InProcessExecutor())
    stop = ctx.Event()
    loop = ctx.Process(target=_count_forever, args=(stop,))
    loop.start()
    try:
        with tempfile.TemporaryDirectory() as b:
            _, beside, _ = timed(prepared, Path(b), InProcessExecutor())
    finally:
        stop.set()
        loop.join()
    n, jobs = 5_000_000, 4
    t0 = time.perf_counter()
    for _ in range(jobs):
        _count(n)
    serial = time.perf_counter() - t0
    with ctx.Pool(2) as pool:
        pool.map(_count, [1, 1])
        t0 = time.perf_counter()
        pool.map(_count, [n] * jobs)
        parallel = time.perf_counter() - t0
    return {
        "points_alone_s": round(alone, 3),
        "points_beside_counting_loop_s": round(beside, 3),
        "slowdown_beside_counting_loop": round(beside / alone, 3),
        "counting_loop_two_process_speedup": round(serial / parallel, 3),
    }


# `pnsa sweep` at one worker in a fresh interpreter, the same snippet on both sides (bench/baseline.py puts
# the baseline's pnsa_cli first, or this tree's). Each side's defaults: the baseline draws every point's
# figures, this tree does not. Every stage function is wrapped in a timer (its numerics alone); the wrapper
# keeps the function's module, so the stage's code hash is the same. SPEC, GRID and OUT are set in front of it
# (cli_sweep). Prints one JSON line.
SWEEP_CLI = r"""
import dataclasses, functools, glob, json, os, sys, time
t_process = time.perf_counter()
import pandas as pd
import pnsa_cli.cli, pnsa_cli.pipeline.runner, pnsa_cli.sweep.executors, pnsa_cli.sweep.sweep
from pnsa_cli.pipeline import graph

STAGE_S = []  # (stage, seconds of its function), in the order they ran: at one worker, point after point


def timed(stage):
    run = stage.run

    @functools.wraps(run)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return run(*args, **kwargs)
        finally:
            STAGE_S.append((stage.name, time.perf_counter() - t0))

    return dataclasses.replace(stage, run=wrapper)


wrapped = [timed(s) for s in graph.STAGES]
if isinstance(graph.STAGES, list):  # the baseline: a list (and a dict by name) its functions read directly
    graph.STAGES[:] = wrapped
    graph.BY_NAME.update({s.name: s for s in wrapped})
else:  # this tree: a tuple the sweep looks up by name ("pnsa_cli.pipeline.graph:STAGES") when it runs
    graph.STAGES = tuple(wrapped)
start_s = time.perf_counter() - t_process
sys.argv = ["pnsa", "sweep", SPEC, "--grid", GRID, "--workers", "1", "--out", OUT, "--quiet", *EXTRA]
t0 = time.perf_counter()
pnsa_cli.cli.main()
command_s = time.perf_counter() - t0

(table_path,) = glob.glob(os.path.join(OUT, "sweeps", "*", "sweep.parquet"))
table = pd.read_parquet(table_path)
points, k = [], 0
# this tree: points without run folders, logged in points.jsonl (the stage seconds evaluate_spec measured)
logged = {}
log_path = os.path.join(os.path.dirname(table_path), "points.jsonl")
if os.path.exists(log_path):
    for line in open(log_path):
        rec = json.loads(line)
        logged[rec["index"]] = rec
nan = float("nan")
for row in table.itertuples():
    assert row.status == "complete", row
    if row.run_id:  # a point with its run folder (the baseline's only kind)
        man = json.load(open(os.path.join(OUT, row.run_id, "manifest.json")))
        names = list(man["stages"])
        run_s = man["seconds"]
        stages_s = sum(s["seconds"] for s in man["stages"].values())
        stages_numerics_s = sum(s.get("numerics_seconds", nan) for s in man["stages"].values())
    else:
        names = list(logged[int(row.point)]["stage_seconds"])
        run_s = nan
        stages_s = stages_numerics_s = sum(logged[int(row.point)]["stage_seconds"].values())
    functions = STAGE_S[k:k + len(names)]
    k += len(names)
    assert [n for n, _ in functions] == names, (functions, names)
    points.append({
        "point": int(row.point),
        "run_folder": bool(row.run_id),
        "wall_s": float(row.seconds),  # run_point in its worker: the point's wall time
        "run_s": run_s,  # the runner's own clock (from its run folder's set-up to the report); none without a folder
        "stage_functions_s": sum(t for _, t in functions),  # numerics alone
        # with cache writes and figures (a run folder), or with the cache lookup (without)
        "stages_s": stages_s,
        # this tree only: the stage function with its tables written to the cache and copied into the run
        "stages_numerics_s": stages_numerics_s,
    })
assert k == len(STAGE_S), (k, len(STAGE_S))
pngs = glob.glob(os.path.join(OUT, "*", "*", "figures", "*.png")) + glob.glob(os.path.join(OUT, "*", "*", "*.png"))
print(json.dumps({
    "start_s": start_s, "command_s": command_s, "points": points,
    "point_figures": len([f for f in pngs if os.sep + "sweeps" + os.sep not in f and os.sep + ".cache" + os.sep not in f]),
    "sweep_figures": len(glob.glob(os.path.join(OUT, "sweeps", "*", "figures", "*.png"))),
}))
"""


def cli_sweep(side: str) -> dict:
    """One `pnsa sweep` at one worker in a fresh process on a fresh runs folder: the snippet's figures and
    the whole process's wall time (interpreter start-up included) as the parent sees it. side: "baseline",
    "current" (this tree's default: points without run folders) or "runs" (this tree with --runs)."""
    extra = ["--runs"] if side == "runs" else []
    with tempfile.TemporaryDirectory() as tmp:
        code = f"SPEC, GRID, OUT, EXTRA = {SPEC_REL!r}, {SCALING_GRID!r}, {tmp!r}, {extra!r}\n" + SWEEP_CLI
        run = baseline.run_python if side == "baseline" else baseline.run_current
        t0 = time.perf_counter()
        got = run(code, timeout=CLI_TIMEOUT_S)
        got["process_s"] = time.perf_counter() - t0
    if len(got["points"]) != POINTS:
        raise RuntimeError(f"{side}: the sweep ran {len(got['points'])} points, not {POINTS}")
    got["points_s"] = sum(p["wall_s"] for p in got["points"])
    return got


def split(points: list[dict]) -> dict:
    """Where a point's wall time goes (medians over the points), and the fraction that is numerics."""

    def med(f) -> float:
        return round(statistics.median(f(p) for p in points), 4)

    folders = all(p["run_folder"] for p in points)
    out = {
        "run_folders": folders,
        "wall_s": med(lambda p: p["wall_s"]),
        "stage_functions_s": med(lambda p: p["stage_functions_s"]),
        "stages_besides_functions_s": med(lambda p: p["stages_s"] - p["stage_functions_s"]),
        "numerics_fraction_median": med(lambda p: p["stage_functions_s"] / p["wall_s"]),
        "manifest_numerics_fraction_median": med(lambda p: p["stages_numerics_s"] / p["wall_s"]),
    }
    if folders:
        out |= {
            "stage_storage_s": med(lambda p: p["stages_numerics_s"] - p["stage_functions_s"]),
            "run_bookkeeping_s": med(lambda p: p["run_s"] - p["stages_s"]),
            "outside_run_clock_s": med(lambda p: p["wall_s"] - p["run_s"]),
        }
    else:  # a point computed in memory: the rest is the spec's parse, the stage keys and the result's assembly
        out["outside_stages_s"] = med(lambda p: p["wall_s"] - p["stages_s"])
    # the baseline's manifests have no numerics_seconds (its stage seconds include the figures)
    return {k: v for k, v in out.items() if v == v}


def versus_baseline() -> dict:
    """The 8-point sweep at one worker, baseline and this tree alternating; the fastest round of each."""
    baseline.ensure()
    rounds: dict[str, list[dict]] = {"baseline": [], "current": [], "runs": []}
    for k in range(BASELINE_ROUNDS):
        for side in ("baseline", "current", "runs") if k % 2 == 0 else ("runs", "current", "baseline"):
            rounds[side].append(cli_sweep(side))
            r = rounds[side][-1]
            print(f"  {side:>8} round {k + 1}/{BASELINE_ROUNDS}: command {r['command_s']:.2f} s (process {r['process_s']:.2f} s, "
                  f"start-up {r['start_s']:.2f} s), points {r['points_s']:.2f} s, {r['point_figures']} point figures", flush=True)
    old = min(rounds["baseline"], key=lambda r: r["command_s"])
    new = min(rounds["current"], key=lambda r: r["command_s"])
    with_runs = min(rounds["runs"], key=lambda r: r["command_s"])
    ratio = old["command_s"] / new["command_s"]
    new_split = split(new["points"])

    def side(r: dict, name: str) -> dict:
        keep = ("start_s", "command_s", "process_s", "points_s", "point_figures", "sweep_figures")
        return {**{k: round(r[k], 3) for k in keep}, "command_s_rounds": [round(x["command_s"], 3) for x in rounds[name]]}

    return {
        "command": f"pnsa sweep {SPEC_REL} --grid {SCALING_GRID} --workers 1 --out <fresh folder> --quiet",
        "baseline_commit": baseline.COMMIT,
        "points": POINTS,
        "rounds": BASELINE_ROUNDS,
        "note": "each side in a fresh interpreter with its own defaults: the baseline draws every point's stage "
        "figures (it always did), this tree draws none (pnsa sweep --figures asks for them); both draw the sweep's "
        "figures and page. command_s: the CLI call after both imported the CLI, sweep and runner modules (start_s); "
        "process_s: the whole subprocess as the parent sees it; points_s: the sum of the points' wall times. "
        "Fastest round (by command_s) of each side.",
        "baseline": side(old, "baseline"),
        "current": side(new, "current"),
        "current_with_runs": side(with_runs, "runs"),
        "ratio": round(ratio, 3),
        "ratio_with_runs": round(old["command_s"] / with_runs["command_s"], 3),
        "ratio_process": round(old["process_s"] / new["process_s"], 3),
        "ratio_points": round(old["points_s"] / new["points_s"], 3),
        "target_ratio": TARGET_RATIO,
        "meets_target": ratio >= TARGET_RATIO,
        "split": {
            "note": "medians over the points of each side's fastest round. wall: run_point in its worker; "
            "stage_functions: the Stage.run functions alone (numerics); stages_besides_functions: the manifest's "
            "stage seconds minus that (tables written to the cache and copied into the run folder, figures, "
            "stage.json read back); stage_storage (this tree): the manifest's numerics_seconds minus the functions "
            "(the cache write and the copy alone); run_bookkeeping: the run's manifest seconds minus its stages "
            "(spec.yaml, manifest writes, metrics table); outside_run_clock: wall minus the run's manifest seconds "
            "(spec parse, environment and git, reserving and publishing the run folder, report.html, which is "
            "written after the manifest's clock stops, and reading the run back for the sweep table). "
            "numerics_fraction = stage functions / wall (judged); manifest_numerics_fraction = the stages' "
            "numerics_seconds / wall.",
            "current": new_split,
            "current_with_runs": split(with_runs["points"]),
            "baseline": split(old["points"]),
            "target_numerics_fraction": TARGET_NUMERICS,
            "meets_target": new_split["numerics_fraction_median"] >= TARGET_NUMERICS,
            "current_points": new["points"],
        },
    }


def main() -> None:
    scaling = sweep(ROW_GRID)  # the default sweep: points without run folders
    probe = interference(scaling)
    print(
        f"  a point runs {probe['slowdown_beside_counting_loop']:.2f}x slower beside a counting loop, which itself "
        f"scales {probe['counting_loop_two_process_speedup']:.2f}x on two processes",
        flush=True,
    )
    rounds = []
    for k in range(ROUNDS):
        rounds.append(scaling_round(scaling, reverse=bool(k % 2)))
        r = rounds[-1]
        print(
            f"  round {k + 1}/{ROUNDS}: serial {r['serial_s']:.2f} s, pool {r['pool_s']:.2f} s, bare {r['bare_s']:.2f} s "
            f"-> speedup {r['speedup']:.2f}x, ceiling {r['ceiling']:.2f}x",
            flush=True,
        )

    def median(key: str) -> float:
        return round(statistics.median(r[key] for r in rounds), 3)

    efficiency = median("efficiency")
    with_runs = sweep(SCALING_GRID)  # the same with --runs, as before: 8 points, each a run folder
    runs_rounds = [scaling_round(with_runs, reverse=bool(k % 2), point_runs=True) for k in range(ROUNDS)]
    runs_efficiency = round(statistics.median(r["efficiency"] for r in runs_rounds), 3)
    shown = ", ".join(f"{r['efficiency']:.2f}" for r in runs_rounds)
    print(f"  with --runs ({POINTS} points): efficiency {runs_efficiency:.2f} (rounds: {shown})", flush=True)
    versus = versus_baseline()
    v, sp = versus, versus["split"]["current"]
    print(
        f"  {POINTS}-point sweep at one worker: baseline {v['baseline']['command_s']:.2f} s, this tree "
        f"{v['current']['command_s']:.2f} s -> {v['ratio']:.2f}x (target >= {TARGET_RATIO}x; whole process "
        f"{v['ratio_process']:.2f}x, points alone {v['ratio_points']:.2f}x); a point: {sp['wall_s']:.3f} s, of which "
        f"{sp['stage_functions_s']:.3f} s stage functions -> {sp['numerics_fraction_median']:.2f} numerics "
        f"(target >= {TARGET_NUMERICS}; with the stages' cache writes {sp['manifest_numerics_fraction_median']:.2f})",
        flush=True,
    )

    n = OVERHEAD_POINTS
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        with InProcessExecutor() as ex:  # fill the cache (only points with run folders write entries)
            run_sweep(sweep(OVERHEAD_GRID, "bench-fill"), out, ex, figures=False, point_runs=True)
        # each timed sweep under a name of its own: a rerun of the same sweep would reuse its points
        # and run nothing, while this measures a point run from the cache
        _, pool_hits, rp = timed(sweep(OVERHEAD_GRID, "bench-pool"), out, ProcessPoolExecutor(2))
        dask_start, dask_hits, rd = timed(sweep(OVERHEAD_GRID, "bench-dask"), out, DaskExecutor(workers=2, processes=True))
    for kind, r in (("pool", rp), ("dask", rd)):
        if r.counts.cached != n:  # e.g. pnsa sources edited while the benchmark ran (new code hash)
            raise RuntimeError(f"overhead sweep on the {kind} was not all cache hits: {r.counts}")
    result = {
        "quick": QUICK,
        **({"note": "--quick: 2 points, one round: a check that the script runs, not a measurement"} if QUICK else {}),
        "spec": str(SPEC.relative_to(ROOT)),
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "scaling": {
            "grid": ROW_GRID,
            "points": ROW_POINTS,
            "point_runs": False,
            "rounds": rounds,
            "speedup_median": median("speedup"),
            "ceiling_median": median("ceiling"),
            "efficiency_median": efficiency,
            "point_slowdown_median": median("point_slowdown"),
            "target_efficiency": TARGET_EFFICIENCY,
            "meets_target": efficiency >= TARGET_EFFICIENCY,
            "retired_target_speedup": RETIRED_SPEEDUP,
            "interference": probe,
            "note": "speedup = serial / pool; ceiling = serial / two bare forked processes running the same points; "
            "efficiency = bare / pool = speedup / ceiling (issue 16 target: >= 0.9); point_slowdown = mean point "
            "time in the bare processes / serially. The 1.8x speedup of issue 8 is retired (issue 16): the bare "
            "ceiling itself is 1.5-1.7x on this VM. This tree's default points: computed in memory, no run "
            "folder, no figures (the bare processes run the same run_point).",
        },
        "scaling_with_runs": {
            "grid": SCALING_GRID,
            "points": POINTS,
            "point_runs": True,
            "rounds": runs_rounds,
            "efficiency_median": runs_efficiency,
            "speedup_median": round(statistics.median(r["speedup"] for r in runs_rounds), 3),
            "ceiling_median": round(statistics.median(r["ceiling"] for r in runs_rounds), 3),
            "note": "the same measurement with every point a run folder (pnsa sweep --runs), reported, not judged",
        },
        "versus_baseline": versus,
        "executor_overhead": {
            "grid": OVERHEAD_GRID,
            "points": n,
            "note": "cache-hit points (computed in memory, their stages read from the cache a sweep with --runs filled); "
        "per-point overhead = (dask - pool) / points",
            "pool_2_workers_s": round(pool_hits, 3),
            "dask_local_2_workers_s": round(dask_hits, 3),
            "dask_cluster_start_s": round(dask_start, 3),
            "pool_per_point_s": round(pool_hits / n, 4),
            "dask_per_point_s": round(dask_hits / n, 4),
            "dask_overhead_per_point_s": round((dask_hits - pool_hits) / n, 4),
        },
    }
    path = ROOT / "bench" / "results" / "sweep.json"
    store.write_json(path, result)
    s, o = result["scaling"], result["executor_overhead"]
    print(
        f"{ROW_POINTS}-point sweep, median of {ROUNDS} rounds: 2-worker efficiency {s['efficiency_median']:.2f} of the bare "
        f"ceiling (target >= {TARGET_EFFICIENCY}; speedup {s['speedup_median']:.2f}x, two bare processes reach "
        f"{s['ceiling_median']:.2f}x); a point runs {s['point_slowdown_median']:.2f}x slower while the other vCPU "
        f"runs one; vs baseline {v['ratio']:.2f}x (target >= {TARGET_RATIO}x), numerics {sp['numerics_fraction_median']:.2f} "
        f"of a point (target >= {TARGET_NUMERICS}); per cached point: pool {o['pool_per_point_s'] * 1e3:.0f} ms, "
        f"Dask {o['dask_per_point_s'] * 1e3:.0f} ms (cluster start {o['dask_cluster_start_s']:.1f} s) "
        f"-> {path.relative_to(ROOT)}{' (--quick)' if QUICK else ''}"
    )


if __name__ == "__main__":
    main()
