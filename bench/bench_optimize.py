"""Benchmark: a design study (pnsa optimize) against a full grid on specs/examples/pnsa-synthesis.yaml, and the
2-worker study's efficiency against two bare processes (issue 27).

1. Study vs grid (target: the study reaches the grid's best objective with at most 10 % of the grid's
   evaluations). Five of the example's values, the transmission (ratio, joint_offset, preload) and the
   extension spring (k_e, F_e0), over GRID_BOX; the grid has 3 values of each (3^5 = 243 points, every
   point a sweep point of `pnsa sweep`, run once: its best feasible slider energy and its table are kept in
   bench/results/optimize-grid.json and reused while the spec, the box and the code are unchanged, `--regrid`
   runs it again). Then SEEDS studies (TPE, 2 workers, seeds 0..SEEDS-1) over the same box as continuous
   ranges, each of at most 10 % of the grid's points and without the spec's own design as its first trial: for each, the number of trials after which its best
   design that is not infeasible is at least as good as the grid's best (`trials_to_grid_best`, None when it
   never gets there). The ratio reported is the median over the seeds of trials_to_grid_best / grid points.
2. Efficiency (target >= 0.9, like bench/bench_sweep.py's): a 2-worker study of EFF_TRIALS trials (pool
   start-up included) against the same trials' values split between two plain forked processes that do
   nothing but call run_point; efficiency = bare wall time / study wall time, median of ROUNDS rounds. The
   study's own work between trials (ask, tell, the journal, points.jsonl) is what the ratio measures.

Results go to bench/results/optimize.json.  Run: .venv/bin/python bench/bench_optimize.py [--quick] [--regrid]
"""

from __future__ import annotations

import hashlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_sweep import bare  # noqa: E402  (bench/bench_sweep.py: the two bare forked processes)

from pnsa_cli.pipeline import code  # noqa: E402
from pnsa_cli.sweep.executors import PointResult, ProcessPoolExecutor  # noqa: E402
from pnsa_cli.sweep.grid import make_grid, parse_grid_option  # noqa: E402
from pnsa_cli.sweep.study import StudyDefinition, objective_value, parse_param, prepare, run_study  # noqa: E402
from pnsa_cli.sweep.sweep import SweepDefinition, run_sweep  # noqa: E402
from pnsa_cli.sweep.sweep import prepare as prepare_sweep  # noqa: E402
from pnsa_cli.tracking import store  # noqa: E402

QUICK = "--quick" in sys.argv[1:]
REGRID = "--regrid" in sys.argv[1:]
SPEC = ROOT / "specs" / "examples" / "pnsa-synthesis.yaml"
OBJECTIVE = "emulation.slider_energy_emulation"
# lo, hi: around the example's hand-picked transmission and the paper's extension spring
GRID_BOX = {
    "emulation.transmission.ratio": (0.50, 0.65),
    "emulation.transmission.joint_offset": (-0.45, -0.35),
    "emulation.transmission.preload": (6.0, 6.7),
    "actuator.extension_spring.k_e": (1100.0, 1600.0),
    "actuator.extension_spring.F_e0": (55.0, 85.0),
}
LEVELS = 2 if QUICK else 3
SEEDS = 1 if QUICK else 3
BUDGET = 0.10  # the study's evaluations, a share of the grid's
EFF_TRIALS = 4 if QUICK else 24
ROUNDS = 1 if QUICK else 3
TARGET_EFFICIENCY = 0.9
RESULTS = ROOT / "bench" / "results"


def grid_key() -> str:
    """What the grid's result depends on: the spec, the box, the levels and the code the stages run."""
    blob = json.dumps({"spec": store.read_text(SPEC), "box": GRID_BOX, "levels": LEVELS,
                       "code": [code.closure("pnsa_cli.stages.emulation"), code.closure("pnsa_cli.stages.codesign")]},
                      sort_keys=True, default=str)  # fmt: skip
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def run_grid(out: Path) -> dict:
    groups = [parse_grid_option(f"{p}={lo}:{hi}:{LEVELS}") for p, (lo, hi) in GRID_BOX.items()]
    definition = SweepDefinition(name="bench-grid", base=store.read_spec_file(SPEC), grid=make_grid(groups), spec_source=str(SPEC),
                                 spec_dir=str(SPEC.parent))  # fmt: skip
    prepared = prepare_sweep(definition)
    # the codesign stage is the same at every point: cached once, as a study does, so the grid pays for emulations only
    from pnsa_cli.sweep.study import _warm_cache

    _warm_cache(prepare(_definition(seed=0)), out / ".cache", False)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        result = run_sweep(prepared, out, ex, figures=False)
    seconds = time.perf_counter() - t0
    t = result.table
    ok = (t.status == "complete") & (t.verdict != "infeasible")
    best = t[ok].sort_values(OBJECTIVE).iloc[0] if ok.any() else None
    return {
        "key": grid_key(), "points": len(t), "seconds": round(seconds, 1), "feasible": int(ok.sum()),
        "failed": int((t.status != "complete").sum()), "best": None if best is None else float(best[OBJECTIVE]),
        "best_point": None if best is None else {p: float(best[p]) for p in GRID_BOX},
        "median_point_s": round(float(t.seconds.median()), 3),
    }  # fmt: skip


def _definition(seed: int, name: str = "bench-study") -> StudyDefinition:
    params = tuple(parse_param(f"{p}={lo}:{hi}") for p, (lo, hi) in GRID_BOX.items())
    # no starting design: the spec's own values lie inside the box and beat the grid (which does not hold them), so a
    # study started from them would reach the grid's best at trial 0 and say nothing about the sampler
    return StudyDefinition(name=f"{name}-{seed}", base=store.read_spec_file(SPEC), params=params, objective=OBJECTIVE, seed=seed,
                           spec_source=str(SPEC), spec_dir=str(SPEC.parent), start_from_spec=False)  # fmt: skip


def study_vs_grid(grid: dict) -> list[dict]:
    budget = max(1, int(BUDGET * grid["points"]))
    rows = []
    for seed in range(SEEDS):
        with tempfile.TemporaryDirectory() as tmp:
            prepared = prepare(_definition(seed))
            t0 = time.perf_counter()
            with ProcessPoolExecutor(2) as ex:
                result = run_study(prepared, Path(tmp), ex, trials=budget, best=False, figures=False)
            seconds = time.perf_counter() - t0
            t = result.table.sort_values("point")
        ok = ((t.status == "complete") & (t.verdict != "infeasible")).to_numpy()
        values = t[OBJECTIVE].to_numpy(dtype=float)
        reached = None
        running = float("inf")
        for k in range(len(t)):
            if ok[k] and values[k] < running:
                running = values[k]
            if grid["best"] is not None and running <= grid["best"]:
                reached = k + 1
                break
        best = min((v for v, o in zip(values, ok, strict=True) if o), default=None)
        rows.append({"seed": seed, "trials": len(t), "seconds": round(seconds, 1), "feasible": int(ok.sum()), "best": best,
                     "trials_to_grid_best": reached,
                     "ratio": None if reached is None else round(reached / grid["points"], 4)})  # fmt: skip
        print(rows[-1], flush=True)
    return rows


def efficiency_round() -> dict:
    """A 2-worker study of EFF_TRIALS trials against the same trials' values on two bare forked processes."""
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        prepared = prepare(_definition(seed=7, name="bench-eff"))
        from pnsa_cli.sweep.study import _warm_cache

        for folder in (a, b):
            _warm_cache(prepared, Path(folder) / ".cache", False)  # both sides read the cached codesign
        t0 = time.perf_counter()
        with ProcessPoolExecutor(2) as ex:
            result = run_study(prepared, Path(a), ex, trials=EFF_TRIALS, best=False, figures=False)
        study_s = time.perf_counter() - t0
        lines = store.read_json_lines(result.sweep_dir / "points.jsonl")
        from pnsa_cli.pipeline import load

        points = [load.point_data(prepared.definition.base, SPEC.parent, line["params"]) for line in lines]
        fake = type("P", (), {"data": points})()
        bare_s, _ = bare(fake, Path(b))
        objective = [objective_value(PointResult.from_json(x), OBJECTIVE) for x in lines]
    return {"study_s": round(study_s, 3), "bare_s": round(bare_s, 3), "efficiency": round(bare_s / study_s, 3),
            "trials": len(lines), "objective_finite": sum(v == v for v in objective)}  # fmt: skip


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    grid_file = RESULTS / "optimize-grid.json"
    grid = json.loads(grid_file.read_text()) if grid_file.is_file() else None
    if REGRID or QUICK or grid is None or grid.get("key") != grid_key():
        with tempfile.TemporaryDirectory() as tmp:
            grid = run_grid(Path(tmp))
        if not QUICK:
            grid_file.write_text(json.dumps(grid, indent=2) + "\n")
    print("grid", grid, flush=True)
    studies = study_vs_grid(grid)
    ratios = [s["ratio"] for s in studies]
    reached = [r for r in ratios if r is not None]
    rounds = [efficiency_round() for _ in range(ROUNDS)]
    print("efficiency", rounds, flush=True)
    eff = statistics.median(r["efficiency"] for r in rounds)
    result = {
        "quick": QUICK, "spec": str(SPEC.relative_to(ROOT)), "objective": OBJECTIVE, "box": GRID_BOX, "grid": grid,
        "budget_trials": max(1, int(BUDGET * grid["points"])), "studies": studies,
        "ratio_median": statistics.median(reached) if len(reached) == len(ratios) else None,
        "reached_grid_best": f"{len(reached)} of {len(ratios)} seeds",
        "target_ratio": BUDGET, "efficiency_rounds": rounds, "efficiency": eff, "target_efficiency": TARGET_EFFICIENCY,
    }  # fmt: skip
    (RESULTS / "optimize.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in ("ratio_median", "reached_grid_best", "efficiency")}))


if __name__ == "__main__":
    main()
