"""Benchmark: exact PNSA family on the 11 x 121 (q_m x q) grid, continuation + warm starts vs naive.

Writes bench/results/mechanism.json. Run: PYTHONPATH=. .venv/bin/python bench/bench_mechanism.py
"""

import json
import pathlib
import time

import numpy as np

from pnsa_cli import tolerances as tol
from pnsa_cli.mechanisms.closed_form import CamParams, LeafParams
from pnsa_cli.mechanisms.composite import CompositeModel


def main():
    p = LeafParams(L0=0.077, E=200e9, I=11.6e-12, k_e=1360.0, F_e0=70.0, a=0.03, e=0.02)
    c = CamParams(R=0.016, r=0.006, k_c=21900.0)
    q = np.linspace(-tol.MECH_FAMILY_Q_MAX, tol.MECH_FAMILY_Q_MAX, tol.MECH_FAMILY_N_Q)
    qm = np.linspace(0.0, 0.9, tol.MECH_FAMILY_N_QM)
    m = CompositeModel(p, c)
    t0 = time.perf_counter()
    fc = m.family(q, qm, continuation=True)
    t_cont = time.perf_counter() - t0
    t0 = time.perf_counter()
    fn = m.family(q, qm, continuation=False)
    t_naive = time.perf_counter() - t0
    both = fc.converged & fn.converged
    out = {
        "grid": [int(qm.size), int(q.size)],
        "q_max_rad": float(q[-1]),
        "continuation_s": t_cont,
        "naive_s": t_naive,
        "speedup": t_naive / t_cont,
        "continuation_converged": int(fc.converged.sum()),
        "naive_converged": int(fn.converged.sum()),
        "points": int(q.size * qm.size),
        "continuation_newton_iterations": fc.newton_iterations,
        "naive_newton_iterations": fn.newton_iterations,
        "max_abs_torque_difference_Nm": float(np.max(np.abs(fc.f_a[both] - fn.f_a[both]))) if both.any() else None,
    }
    path = pathlib.Path(__file__).parent / "results" / "mechanism.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
