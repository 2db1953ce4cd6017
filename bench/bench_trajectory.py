"""Benchmark of the outer trajectory optimisation (Schmit & Okada 2012, Section 4.4) on the paper example.

1. N_t = 40, nonlinear-spring design: SLSQP with the exact envelope-theorem gradient vs SLSQP with
   scipy's finite-difference gradient, from the initial trajectory.  Reports wall times, evaluations,
   final costs (must agree within 0.1 %) and the speed-up (target >= 30x) in process CPU time (the
   machine is shared, so wall time is recorded too but varies with the load).
2. Wall time of the exact-gradient optimisation vs N_t in (20, 40, 80).
Writes bench/results/trajectory.json.  Run: PYTHONPATH=. .venv/bin/python bench/bench_trajectory.py
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.optimize import optimize_trajectory
from pnsa_cli.trajectory.paper_example import TABLE1_T, schmit_robot, table1_windows

OUT = Path(__file__).resolve().parent / "results" / "trajectory.json"
# iteration cap of the benchmark runs: high enough that N_t = 80 converges (300 does not)
MAXITER = 1000


def run(robot, n_t: int, gradient: str, design: str = "nonlinear") -> dict:
    W = table1_windows(robot)
    g = time_grid(TABLE1_T, n_t, 4)
    par = parameterize(robot.n, g, W)
    X0 = initial_trajectory(W, g)
    cost = TrajectoryCost(robot, g, spring_options(design, robot.q_lower, robot.q_upper, 6, 0.2))
    t0, c0 = time.perf_counter(), time.process_time()
    res = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, gradient=gradient, maxiter=MAXITER)
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {
        "n_t": n_t,
        "gradient": gradient,
        "design": design,
        "n_free": int(par.n_free),
        "seconds": dt,
        "cpu_seconds": dc,
        "C_start": res.C_start,
        "C_final": res.result.C,
        "converged": res.converged,
        "message": res.message,
        "n_iter": res.n_iter,
        "n_fev": res.n_fev,
        "n_jev": res.n_jev,
        "cost_evaluations": cost.n_evaluations,
    }


def main() -> None:
    robot = schmit_robot()
    # the machine is shared: time the exact run 3 times and keep the fastest (the FD run takes minutes)
    exact_runs = [run(robot, 40, "exact") for _ in range(3)]
    exact = min(exact_runs, key=lambda r: r["cpu_seconds"])
    exact["all_seconds"] = [r["seconds"] for r in exact_runs]
    exact["all_cpu_seconds"] = [r["cpu_seconds"] for r in exact_runs]
    fd = run(robot, 40, "fd")
    rel = abs(fd["C_final"] - exact["C_final"]) / exact["C_final"]
    scaling = [run(robot, n, "exact") for n in (20, 40, 80)]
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
        "time_vs_nt": scaling,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2))
    print(
        json.dumps(
            {
                "speedup": out["exact_vs_fd_nt40"]["speedup"],
                "rel": rel,
                "times": [(s["n_t"], round(s["seconds"], 2), round(s["cpu_seconds"], 2)) for s in scaling],
            }
        )
    )


if __name__ == "__main__":
    main()
