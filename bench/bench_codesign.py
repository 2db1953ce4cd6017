"""Issue 16, target 2: the co-design stage against the baseline (commit 3004e53), and against CasADi + IPOPT.

Measured side by side in one run, each side in a fresh process (bench/baseline.py):
1. The codesign stage of specs/paper/schmit2012-arm.yaml, cold (the stage function on the resolved spec, no
   cache): wall time, baseline vs this tree, rounds interleaved, fastest of each kept; and every Table 2 cost C (11)
   (target: >= 3x faster, each cost no higher than the baseline's within 1e-6 relative).
2. N_t = 80, nonlinear springs, from the initial trajectory (bench_trajectory.RUN): the time each side needs to
   reach the baseline's final cost within 1e-6 (target: >= 5x), with N_t = 20 / 40 / 80 times old and new.
3. The peer (bench/peer_casadi.py): IPOPT on the full-space problem (trajectory and spring nodes together, exact
   Hessian by CasADi's AD) on the same N_t = 40 and 80 problems: graph build and solve times, its cost, and the
   time to reach the baseline's cost (IPOPT iterations cost about the same, so iteration k of K is read as
   k/K of the solve time).
Writes bench/results/codesign.json.  Run: .venv/bin/python bench/bench_codesign.py  (needs the `bench` extra)
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import baseline  # noqa: E402
import bench_trajectory  # noqa: E402

OUT = HERE / "results" / "codesign.json"
SPEC = baseline.ROOT / "specs" / "paper" / "schmit2012-arm.yaml"
# the same design as the baseline wrote it: issue 14 moved velocity_limit from codesign to robot, which
# the baseline's parser rejects, so each side reads the spec file of its own tree
BASELINE_SPEC = baseline.TREE / "specs" / "paper" / "schmit2012-arm.yaml"
ROUNDS = 2
REL = 1e-6

STAGE = """
import importlib, json, time
from pathlib import Path
try:  # this tree: one module per stage and the loader in pipeline/load.py (issue 12)
    from pnsa_cli.pipeline.load import load_spec
    codesign = importlib.import_module("pnsa_cli.stages.codesign").run
except ImportError:  # the baseline (3004e53): pipeline/stages.py and cli.load_spec
    from pnsa_cli.cli import load_spec
    from pnsa_cli.pipeline import stages
    codesign = stages.codesign
spec = load_spec(Path(SPEC), None)
t0 = time.perf_counter()
out = codesign(spec, {}, lambda _label: (lambda done, total: None))
dt = time.perf_counter() - t0
m = {x.name: x.value for x in out.metrics}
print(json.dumps({"seconds": dt, "costs": {k: v for k, v in m.items() if k.startswith(("cost_", "objective_"))}}))
"""


def stage() -> dict:
    old, new = [], []
    for _ in range(ROUNDS):
        old.append(baseline.run_python(f"SPEC = {str(BASELINE_SPEC)!r}\n" + STAGE))
        new.append(baseline.run_current(f"SPEC = {str(SPEC)!r}\n" + STAGE))
    # how much of the ratio is the BLAS threads (the new code runs its numerics on one): the baseline on one too
    old_1 = baseline.run_python(f"SPEC = {str(BASELINE_SPEC)!r}\n" + STAGE, extra_env={"OPENBLAS_NUM_THREADS": "1"})
    o = min(old, key=lambda r: r["seconds"])
    n = min(new, key=lambda r: r["seconds"])
    table2 = {}
    for k, c_old in o["costs"].items():
        c_new = n["costs"][k]
        table2[k] = {"old": c_old, "new": c_new, "rel_change": (c_new - c_old) / abs(c_old), "not_higher": bool(c_new <= c_old * (1 + REL))}
    t2 = [k for k in table2 if k.startswith("cost_") and k.split("_")[1] in ("none", "linear", "nonlinear")]
    return {
        "spec": str(SPEC.relative_to(baseline.ROOT)),
        "old_seconds": [r["seconds"] for r in old],
        "new_seconds": [r["seconds"] for r in new],
        "old_best_seconds": o["seconds"],
        "new_best_seconds": n["seconds"],
        "speedup": o["seconds"] / n["seconds"],
        "old_one_blas_thread_seconds": old_1["seconds"],
        "speedup_vs_old_on_one_blas_thread": old_1["seconds"] / n["seconds"],
        "target_speedup": 3.0,
        "costs": table2,
        "table2_not_higher": all(table2[k]["not_higher"] for k in t2),
    }


def peer(n_ts, targets: dict[int, float], ours: dict[int, dict]) -> list[dict]:
    import peer_casadi

    from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
    from pnsa_cli.trajectory.initial import initial_trajectory
    from pnsa_cli.trajectory.paper_example import TABLE1_T, schmit_robot, table1_windows

    robot = schmit_robot()
    err = peer_casadi.check_rnea(robot)
    assert err < 1e-9, f"CasADi RNEA differs from pin.rnea by {err} N m"
    W = table1_windows(robot)
    rows = []
    for n_t in n_ts:
        g = time_grid(TABLE1_T, n_t, 4)
        par = parameterize(robot.n, g, W)
        r = peer_casadi.solve(robot, g, par, initial_trajectory(W, g), robot.q_lower, robot.q_upper, 6, 0.2)
        objs = r["objective_per_iteration"]
        k = next((i for i, c in enumerate(objs) if c <= targets[n_t] * (1 + REL)), None)
        t_to = None if k is None else r["solve_seconds"] * k / max(1, len(objs) - 1)
        rows.append({"n_t": n_t, "rnea_max_error_Nm": err, "build_seconds": r["build_seconds"], "solve_seconds": r["solve_seconds"],
                     "iterations": r["iterations"], "status": r["status"], "C": r["C"], "C_star_at_its_z": r["C_star_at_z"],
                     "baseline_C": targets[n_t], "time_to_baseline_cost": t_to,
                     "ours_time_to_baseline_cost": ours[n_t]["new_time_to_old_cost"], "ours_seconds": ours[n_t]["new_seconds"], "ours_C": ours[n_t]["new_C"],
                     "baseline_seconds": ours[n_t]["old_seconds"]})  # fmt: skip
    return rows


def main() -> None:
    st = stage()
    sc = bench_trajectory.scaling(rounds=1)
    summary = {}
    for o, n in zip(sc["old"], sc["new"], strict=True):
        target = o["C_final"] * (1 + REL)
        t_old, t_new = bench_trajectory.time_to_cost(o["trace"], target), bench_trajectory.time_to_cost(n["trace"], target)
        summary[o["n_t"]] = {"n_t": o["n_t"], "old_seconds": o["seconds"], "new_seconds": n["seconds"], "old_C": o["C_final"], "new_C": n["C_final"],
                             "old_time_to_old_cost": t_old, "new_time_to_old_cost": t_new,
                             "ratio_time_to_old_cost": (t_old / t_new) if (t_old and t_new) else None}  # fmt: skip
    peers = peer((40, 80), {k: v["old_C"] for k, v in summary.items()}, summary)
    out = {
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "baseline_commit": baseline.COMMIT,
        "stage_cold": st,
        "outer_vs_nt": list(summary.values()),
        "nt80_time_to_baseline_cost_ratio": summary[80]["ratio_time_to_old_cost"],
        "nt80_target_ratio": 5.0,
        "peer_casadi_ipopt": peers,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2))
    print(json.dumps({"stage_speedup": st["speedup"], "stage_s": (st["old_best_seconds"], st["new_best_seconds"]),
                      "table2_not_higher": st["table2_not_higher"], "nt80_ratio": out["nt80_time_to_baseline_cost_ratio"],
                      "vs_nt": [(r["n_t"], round(r["old_seconds"], 2), round(r["new_seconds"], 2)) for r in summary.values()],
                      "peer": [(p["n_t"], round(p["build_seconds"], 1), round(p["solve_seconds"], 2), p["time_to_baseline_cost"])
                               for p in peers]}))  # fmt: skip


if __name__ == "__main__":
    main()
