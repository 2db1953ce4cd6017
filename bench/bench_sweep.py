"""Benchmark: the same 8-point sweep with 1 and 2 workers, and the per-point overhead of Dask vs the pool.

1. Scaling (issue 8 target: >= 1.8x with 2 workers on 2 cores): the paper's PNSA (analytic) swept over 8
   values of actuator.cam.k_c, every point a cache miss (a fresh runs folder each time), once
   in-process (1 worker) and once on a 2-worker process pool. Sweep figures are off (they are drawn
   in the parent after the points, the same for both); stage figures are on (part of each point).
2. Executor overhead: the same 16 points as cache hits (the cheapest possible point, so the
   executor's own cost shows), on the 2-worker process pool and on a 2-worker Dask LocalCluster
   (worker processes). Overhead per point = (Dask time - pool time) / 16; start-up of the pool and
   of the cluster are reported separately.

Timed in this process; results go to bench/results/sweep.json.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pnsa_cli.sweep.executors import DaskExecutor, InProcessExecutor, ProcessPoolExecutor  # noqa: E402
from pnsa_cli.sweep.grid import make_grid, parse_grid_option  # noqa: E402
from pnsa_cli.sweep.sweep import SweepDefinition, prepare, run_sweep  # noqa: E402
from pnsa_cli.tracking import store  # noqa: E402

SPEC = ROOT / "specs" / "sweeps" / "pnsa-analytic.yaml"  # the paper PNSA, analytic stage only
SCALING_GRID = "actuator.cam.k_c=16000:30000:8"
OVERHEAD_GRID = "actuator.cam.k_c=16000:31000:16"
TARGET_SPEEDUP = 1.8


def sweep(grid: str):
    definition = SweepDefinition(
        name="bench", base=store.read_spec_file(SPEC), grid=make_grid([parse_grid_option(grid)]), spec_source=str(SPEC)
    )
    return prepare(definition)


def timed(prepared, out: Path, executor) -> tuple[float, float, object]:
    """(start-up seconds, sweep seconds, result) of one sweep on an executor."""
    t0 = time.perf_counter()
    with executor as ex:
        t1 = time.perf_counter()
        result = run_sweep(prepared, out, ex, figures=False)
        t2 = time.perf_counter()
    return t1 - t0, t2 - t1, result


def _burn(n: int) -> int:
    total = 0
    for i in range(n):
        total += i
    return total


def cpu_parallelism(n: int = 5_000_000, jobs: int = 4) -> float:
    """Speedup of a pure-Python CPU loop on 2 forked processes: what the machine gives right now.

    On an idle 2-core machine this is ~2; on a shared one it says how much of the second core the
    sweep could have had, so a missed sweep target can be told apart from a slow executor.
    """
    import concurrent.futures as cf
    import multiprocessing as mp

    t0 = time.perf_counter()
    for _ in range(jobs):
        _burn(n)
    serial = time.perf_counter() - t0
    with cf.ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as pool:
        pool.submit(_burn, 1).result()
        t0 = time.perf_counter()
        list(pool.map(_burn, [n] * jobs))
        parallel = time.perf_counter() - t0
    return serial / parallel


def main() -> None:
    probe_before = cpu_parallelism()
    scaling = sweep(SCALING_GRID)
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        _, serial, r1 = timed(scaling, Path(a), InProcessExecutor())
        pool_start, parallel, r2 = timed(scaling, Path(b), ProcessPoolExecutor(2))
    for r in (r1, r2):
        if r.counts.done != 8 or r.counts.cached != 0:
            raise RuntimeError(f"benchmark sweep did not compute 8 points: {r.counts}")
    speedup = serial / (pool_start + parallel)
    probe_after = cpu_parallelism()

    overhead = sweep(OVERHEAD_GRID)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        with InProcessExecutor() as ex:  # fill the cache
            run_sweep(overhead, out, ex, figures=False)
        _, pool_hits, rp = timed(overhead, out, ProcessPoolExecutor(2))
        dask_start, dask_hits, rd = timed(overhead, out, DaskExecutor(workers=2, processes=True))
    for kind, r in (("pool", rp), ("dask", rd)):
        if r.counts.cached != 16:  # e.g. pnsa sources edited while the benchmark ran (new code hash)
            raise RuntimeError(f"overhead sweep on the {kind} was not all cache hits: {r.counts}")
    n = 16
    result = {
        "spec": str(SPEC.relative_to(ROOT)),
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "scaling": {
            "grid": SCALING_GRID,
            "points": 8,
            "serial_s": round(serial, 3),
            "pool_2_workers_s": round(parallel, 3),
            "pool_start_s": round(pool_start, 3),
            "speedup": round(speedup, 3),
            "target_speedup": TARGET_SPEEDUP,
            "meets_target": speedup >= TARGET_SPEEDUP,
            "cpu_parallelism_before": round(probe_before, 3),
            "cpu_parallelism_after": round(probe_after, 3),
            "note": "cpu_parallelism: speedup of a pure-Python loop on 2 processes just before/after; "
            "~2 on an idle 2-core machine, lower when other work shares the cores",
        },
        "executor_overhead": {
            "grid": OVERHEAD_GRID,
            "points": n,
            "note": "cache-hit points; per-point overhead = (dask - pool) / points",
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
        f"8-point sweep: 1 worker {s['serial_s']:.2f} s, 2 workers {s['pool_2_workers_s'] + s['pool_start_s']:.2f} s, "
        f"speedup {s['speedup']:.2f}x (target >= {TARGET_SPEEDUP}x; the machine gave a CPU loop "
        f"{s['cpu_parallelism_before']:.2f}x / {s['cpu_parallelism_after']:.2f}x before / after); "
        f"per cached point: pool {o['pool_per_point_s'] * 1e3:.0f} ms, Dask {o['dask_per_point_s'] * 1e3:.0f} ms "
        f"(cluster start {o['dask_cluster_start_s']:.1f} s) -> {path.relative_to(ROOT)}"
    )


if __name__ == "__main__":
    main()
