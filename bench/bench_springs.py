"""Benchmark of the stiffness-constrained spring design (Schmit & Okada 2012, Section 4.3).

Compares, on a realistic size (3 joints, N = 9 spring intervals, 20 s trajectory, 320 samples,
lambda = 0.2):
  * the QP path (StiffnessConstrainedSprings: OSQP set up once, update + solve + exact KKT refinement)
    against the paper's enumeration of active sets (kkt.enumerate_active_sets) for m = 4, 8, 12
    stiffness constraints (target: QP >= 100x faster at m = 12);
  * the constrained design (closed form + QP) against the unconstrained closed form (44)/(62)
    (target: <= 5x), both from the same cost terms, plus the same ratio for the solves from the
    matrices K, Z, G alone.
Each timing is the median over repeated solves with slightly different trajectories (so OSQP is
really updated). BLAS is pinned to one thread: these are small dense problems, and on a shared
machine multithreaded BLAS only adds contention. Writes bench/results/springs.json and prints a table.
Run:  python bench/bench_springs.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pnsa_cli.springs.cost import (  # noqa: E402
    SpringGrid,
    curvature_penalty,
    gauss_legendre_grid,
    optimal_springs,
    spring_cost_terms,
)
from pnsa_cli.springs.hermite import hermite_interpolate  # noqa: E402
from pnsa_cli.springs.kkt import enumerate_active_sets  # noqa: E402
from pnsa_cli.springs.qp import StiffnessConstrainedSprings, stiffness_constraints  # noqa: E402

T = 20.0
N_T = 20  # trajectory intervals (1 s)
N = 9  # spring intervals
LAMBDA = 0.2
K_MIN = 0.05  # Nm/rad, Fig. 7
DWELL = np.array([[0.2, 1.0, -0.6, 0.5], [-0.4, 0.3, 0.9, 0.1], [1.2, 0.4, 0.8, -0.2]])  # rad, 3 joints


def samples(perturb: float):
    """3-joint trajectory dwelling at DWELL[i] in [0,1], [5,6], [10,11], [15,16] s (Table 1 timing)."""
    tn = np.arange(N_T + 1.0)
    stops = [0, 1, 5, 6, 10, 11, 15, 16, 20]
    moving = ~np.isin(tn, stops)
    t, w = gauss_legendre_grid(np.linspace(0, T, 81), 4)
    q = np.empty((t.size, 3))
    u0 = np.empty((t.size, 3))
    for i in range(3):
        p = DWELL[i]
        xn = np.interp(tn, stops, [p[0], p[0], p[1], p[1], p[2], p[2], p[3], p[3], p[0]])
        xn = xn + (0.15 + perturb) * np.sin(1.3 * tn + i) * moving
        vn = np.gradient(xn, tn) * moving
        x = np.empty(2 * (N_T + 1))
        x[0::2], x[1::2] = xn, vn
        q[:, i] = hermite_interpolate(x, t, 0.0, T, N_T)
        qdd = hermite_interpolate(x, t, 0.0, T, N_T, derivative=2)
        u0[:, i] = (0.05 + 0.02 * i) * qdd + (0.12 + 0.3 * i) * np.sin(3 * q[:, i] + i)
    return q, u0, w


def median_time(fn, repeats: int) -> float:
    ts = []
    for k in range(repeats):
        t0 = time.perf_counter()
        fn(k)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main() -> None:
    q0, _, _ = samples(0.0)
    grid = SpringGrid(q0.min(axis=0) - 0.3, q0.max(axis=0) + 0.3, N)
    G = curvature_penalty(LAMBDA, grid)
    variants = []
    for k in range(12):
        q, u0, w = samples(0.01 * k)
        variants.append(spring_cost_terms(np.clip(q, grid.q_min, grid.q_max), u0, w, grid))
    designs = [optimal_springs(t, LAMBDA) for t in variants]

    rows = []
    for m in (4, 8, 12):
        per = [m // 3 + (1 if i < m % 3 else 0) for i in range(3)]
        positions = [np.linspace(grid.q_min[i] + 0.35, grid.q_max[i] - 0.35, per[i]) for i in range(3)]
        # bounds at the unconstrained stiffness +/- so that roughly half of the constraints bind
        k_free = [-(grid.basis(i, positions[i], 1) @ designs[0].Y[grid.block(i)]) for i in range(3)]
        k_min = [k_free[i] + np.where(np.arange(per[i]) % 2 == 0, 0.3, -0.3) for i in range(3)]
        cons = stiffness_constraints(grid, positions, k_min)
        solver = StiffnessConstrainedSprings.for_grid(grid, cons)
        solver.solve_design(designs[0])  # set-up happens here, once

        def qp_design_fn(k, solver=solver):
            solver.solve_design(designs[k % len(designs)])

        def qp_matrix_fn(k, solver=solver):
            solver.solve(variants[k % 12].K, variants[k % 12].Z, G)

        def enum_fn(k, cons=cons):
            enumerate_active_sets(variants[k % 12].K, variants[k % 12].Z, cons.A, cons.b, G)

        def closed_fn(k):
            optimal_springs(variants[k % 12], LAMBDA)

        def both_fn(k, solver=solver):
            solver.solve_design(optimal_springs(variants[k % 12], LAMBDA))

        def chol_fn(k):
            scipy.linalg.cho_solve(scipy.linalg.cho_factor(variants[k % 12].K + G), variants[k % 12].Z)

        qp_design = median_time(qp_design_fn, 200)
        qp_matrix = median_time(qp_matrix_fn, 200)
        enum = median_time(enum_fn, 3 if m == 12 else 10)
        closed = median_time(closed_fn, 200)
        both = median_time(both_fn, 200)
        chol = median_time(chol_fn, 200)
        # agreement check of the two constrained solvers on the first trajectory
        a = solver.solve_design(designs[0])
        e = enumerate_active_sets(variants[0].K, variants[0].Z, cons.A, cons.b, G)
        rows.append(
            dict(
                m=m,
                n_active=int(a.active_mask.sum()),
                qp_solve_design_s=qp_design,
                qp_solve_matrices_s=qp_matrix,
                enumeration_s=enum,
                speedup_enum_over_qp=enum / qp_design,
                closed_form_s=closed,
                closed_form_plus_qp_s=both,
                ratio_constrained_over_unconstrained=both / closed,
                cholesky_solve_s=chol,
                ratio_qp_matrices_over_cholesky=qp_matrix / chol,
                max_rel_diff_Y_qp_vs_enum=float(np.abs(a.Y - e.Y).max() / np.abs(e.Y).max()),
                same_active_set=bool(np.array_equal(a.active_mask, e.active_mask)),
                min_stiffness_margin=float(np.min(-(cons.A @ a.Y) - cons.bound)),
            )
        )
    out = dict(
        benchmark="springs: stiffness-constrained QP vs active-set enumeration vs closed form",
        size=dict(joints=3, N=N, samples=int(variants[0].q.shape[0]), n_params=grid.n_params, lam=LAMBDA),
        blas_threads=os.environ.get("OPENBLAS_NUM_THREADS"),
        python=platform.python_version(),
        machine=platform.machine(),
        rows=rows,
        targets=dict(speedup_at_m12=">= 100", ratio_constrained_over_unconstrained="<= 5"),
    )
    res_dir = ROOT / "bench" / "results"
    res_dir.mkdir(parents=True, exist_ok=True)
    (res_dir / "springs.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"3 joints, N = {N}, {out['size']['samples']} samples, {grid.n_params} spring parameters, lambda = {LAMBDA}")
    print(f"{'m':>3} {'act':>3} {'QP [ms]':>8} {'enum [ms]':>10} {'speedup':>8} {'closed [ms]':>11} "
          f"{'cl+QP [ms]':>10} {'ratio':>6} {'QP(K,Z,G)/chol':>14} {'dY rel':>8}")
    for r in rows:
        print(f"{r['m']:>3} {r['n_active']:>3} {1e3 * r['qp_solve_design_s']:>8.3f} {1e3 * r['enumeration_s']:>10.2f} "
              f"{r['speedup_enum_over_qp']:>8.0f} {1e3 * r['closed_form_s']:>11.3f} "
              f"{1e3 * r['closed_form_plus_qp_s']:>10.3f} "
              f"{r['ratio_constrained_over_unconstrained']:>6.2f} {r['ratio_qp_matrices_over_cholesky']:>14.1f} "
              f"{r['max_rel_diff_Y_qp_vs_enum']:>8.1e}")
    print(f"wrote {res_dir / 'springs.json'}")


if __name__ == "__main__":
    main()
