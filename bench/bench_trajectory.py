"""Benchmark of the outer trajectory optimisation (Schmit & Okada 2012, Section 4.4) on the paper example.

1. N_t = 40, nonlinear-spring design, SLSQP (the reference path, method="slsqp"): the exact envelope-theorem
   gradient vs scipy's finite differences, from the initial trajectory. Wall and CPU times, evaluations,
   final costs (must agree within 0.1 %) and the speed-up (target >= 30x, CPU time).
2. Time vs N_t in (20, 40, 80), old against new in the same run: the baseline (bench/baseline.py, commit
   3004e53: SLSQP) and this tree's default outer solver (the Newton SQP), each in a fresh process, with
   the cost after every evaluation so that the time to reach the baseline's cost can be read off
   (bench_codesign.py reports that ratio).
Writes bench/results/trajectory.json.  Run: .venv/bin/python bench/bench_trajectory.py
"""

from __future__ import annotations

import json
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import baseline  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "trajectory.json"
# iteration cap of the benchmark runs: high enough that SLSQP converges at N_t = 80 (300 does not)
MAXITER = 1000

# One optimisation from the initial trajectory, nonlinear springs, joint ranges (3), no speed limit. The same
# text runs against both trees; it uses only what both have (optimize_trajectory's default solver).
RUN = """
import json, time
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.optimize import optimize_trajectory
from pnsa_cli.trajectory.paper_example import TABLE1_T, schmit_robot, table1_windows  # both trees have it here
robot = schmit_robot()
W = table1_windows(robot)
out = []
for n_t in N_TS:
    g = time_grid(TABLE1_T, n_t, 4)
    par = parameterize(robot.n, g, W)
    X0 = initial_trajectory(W, g)
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    trace, evaluate, t0 = [], cost.evaluate, [0.0]
    def traced(X, gradient=True):
        r = evaluate(X, gradient)
        trace.append((time.perf_counter() - t0[0], r.C))
        return r
    cost.evaluate = traced
    t0[0], c0 = time.perf_counter(), time.process_time()
    res = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, maxiter=MAXITER)
    dt, dc = time.perf_counter() - t0[0], time.process_time() - c0
    out.append({"n_t": n_t, "n_free": int(par.n_free), "seconds": dt, "cpu_seconds": dc, "C_final": float(res.result.C),
                "converged": bool(res.converged), "message": res.message, "n_iter": int(res.n_iter), "n_fev": int(res.n_fev),
                "cost_evaluations": int(cost.n_evaluations), "trace": trace})
print(json.dumps(out))
"""


def scaling(n_ts=(20, 40, 80), rounds: int = 1) -> dict:
    """Old (baseline tree) and new (this tree) runs at each N_t, interleaved; the fastest round of each kept."""
    code = RUN.replace("N_TS", repr(tuple(n_ts))).replace("MAXITER", str(MAXITER))
    old_runs, new_runs = [], []
    for _ in range(rounds):
        old_runs.append(baseline.run_python(code))
        new_runs.append(baseline.run_current(code))

    def best(runs):
        return [min((r[k] for r in runs), key=lambda x: x["seconds"]) for k in range(len(n_ts))]

    return {"old": best(old_runs), "new": best(new_runs), "rounds": rounds}


def time_to_cost(trace, target: float) -> float | None:
    """First time [s] at which an evaluated cost is <= target (None if never)."""
    for t, c in trace:
        if c <= target:
            return t
    return None


def exact_vs_fd(robot, n_t: int, gradient: str) -> dict:
    from pnsa_cli.trajectory.cost import TrajectoryCost
    from pnsa_cli.trajectory.designs import spring_options
    from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
    from pnsa_cli.trajectory.initial import initial_trajectory
    from pnsa_cli.trajectory.optimize import optimize_trajectory
    from pnsa_cli.trajectory.paper_example import TABLE1_T, table1_windows

    W = table1_windows(robot)
    g = time_grid(TABLE1_T, n_t, 4)
    par = parameterize(robot.n, g, W)
    X0 = initial_trajectory(W, g)
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    t0, c0 = time.perf_counter(), time.process_time()
    res = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, gradient=gradient, maxiter=MAXITER, method="slsqp")
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {"n_t": n_t, "gradient": gradient, "method": "slsqp", "n_free": int(par.n_free), "seconds": dt, "cpu_seconds": dc,
            "C_start": res.C_start, "C_final": res.result.C, "converged": res.converged, "message": res.message,
            "n_iter": res.n_iter, "n_fev": res.n_fev, "n_jev": res.n_jev, "cost_evaluations": cost.n_evaluations}  # fmt: skip


def main() -> None:
    from pnsa_cli.trajectory.paper_example import schmit_robot

    robot = schmit_robot()
    # the machine is shared: time the exact run 3 times and keep the fastest (the FD run takes minutes)
    exact_runs = [exact_vs_fd(robot, 40, "exact") for _ in range(3)]
    exact = min(exact_runs, key=lambda r: r["cpu_seconds"])
    exact["all_seconds"] = [r["seconds"] for r in exact_runs]
    exact["all_cpu_seconds"] = [r["cpu_seconds"] for r in exact_runs]
    fd = exact_vs_fd(robot, 40, "fd")
    rel = abs(fd["C_final"] - exact["C_final"]) / exact["C_final"]
    sc = scaling()
    rows = []
    for o, n in zip(sc["old"], sc["new"], strict=True):
        t_old = time_to_cost(o["trace"], o["C_final"] * (1 + 1e-6))
        t_new = time_to_cost(n["trace"], o["C_final"] * (1 + 1e-6))
        rows.append({"n_t": o["n_t"], "old_seconds": o["seconds"], "new_seconds": n["seconds"], "old_C": o["C_final"], "new_C": n["C_final"],
                     "old_time_to_old_cost": t_old, "new_time_to_old_cost": t_new,
                     "ratio_time_to_old_cost": (t_old / t_new) if (t_old and t_new) else None})  # fmt: skip
    for r in (*sc["old"], *sc["new"]):
        r.pop("trace")
    out = {
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "exact_vs_fd_nt40": {
            "exact": exact,
            "fd": fd,
            "relative_cost_difference": rel,
            "same_cost_within_0.1pct": bool(rel < 1e-3),
            # CPU time of this process: the 2-core machine is shared, wall time swings 3x with the load
            "speedup": fd["cpu_seconds"] / exact["cpu_seconds"],
            "speedup_wall": fd["seconds"] / exact["seconds"],
            "target_speedup": 30.0,
        },
        "time_vs_nt": {"baseline_commit": baseline.COMMIT, "old": sc["old"], "new": sc["new"], "summary": rows},
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2))
    print(json.dumps({"speedup_exact_vs_fd": out["exact_vs_fd_nt40"]["speedup"], "rel": rel,
                      "old_vs_new": [(r["n_t"], round(r["old_seconds"], 2), round(r["new_seconds"], 2)) for r in rows]}))  # fmt: skip


if __name__ == "__main__":
    main()
