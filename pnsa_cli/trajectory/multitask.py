"""Several tasks, one set of springs (issue 24): the co-design of Schmit & Okada 2012 over a weighted sum of tasks.

Each task k has its own trajectory X_k (on its own time grid: its period, N_t intervals), its own robot dynamics
(payloads, measured torques) and a weight w_k > 0; the parallel springs Y are one set. The cost is

    C(X_1..X_m, Y) = sum_k w_k C_k(X_k, Y) + 1/2 Y^T G Y,    C_k = C0_k - Z_k^T Y + 1/2 Y^T K_k Y      (38), (60)

so the optimal springs for fixed trajectories are those of (44) with K = sum w_k K_k and Z = sum w_k Z_k: the
closed form of one task on the tasks' samples stacked, each weighted by w_k times its quadrature weight (the QP of
the stiffness bounds likewise). The outer problem minimises C*(X_1..X_m) = min_Y C over every free trajectory at
once; by the envelope theorem (Danskin) its gradient in X_k is w_k dC_k/dX_k at the shared Y*: each task's own
gradient (TrajectoryCost.evaluate with Y given). A task whose trajectory is given (a recording) has no free nodes
and only enters the springs. The outer problem is solved by SLSQP with this exact gradient (the Newton path's
Hessian would couple the tasks through Y; the reference path of trajectory/optimize.py), from several starts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from pnsa_cli.errors import NumericsError
from pnsa_cli.trajectory.cost import CostResult, TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import Parameterization
from pnsa_cli.trajectory.optimize import trajectory_constraints

BOUND_TOL = 1e-6  # rad or rad/s (m, m/s): how far SLSQP's iterate may leave a bound (3) and still keep it
KKT_RTOL = 1e-4  # |projected gradient| / |gradient| that counts as a first-order optimum where SLSQP's line search stalls


def _kkt_residual(g: np.ndarray, A: np.ndarray, slack: np.ndarray) -> float:
    """|g - A_act^T lambda| / |g| with lambda >= 0 on the constraints active at the point (slack <= 1e-7): 0 at a KKT
    point of min f s.t. A z + b >= 0 (nonnegative least squares for the multipliers)."""
    from scipy.optimize import nnls

    scale = max(float(np.linalg.norm(g)), 1e-300)
    active = slack <= 1e-7
    if not active.any():
        return float(np.linalg.norm(g)) / scale
    _, r = nnls(A[active].T, g)
    return float(r) / scale


@dataclass(frozen=True)
class TaskTerm:
    """One task of a shared-spring design: its cost (robot or TaskDynamics, grid, the shared SpringOptions), its weight
    w_k [1], and for a task whose trajectory is optimised its parameterisation and bounds (3) (par None: given X)."""

    cost: TrajectoryCost
    weight: float
    par: Parameterization | None = None
    q_lower: np.ndarray | None = None
    q_upper: np.ndarray | None = None
    v_max: np.ndarray | None = None


@dataclass(frozen=True)
class SharedResult:
    """The shared springs at the tasks' trajectories: Xs, each task's CostResult at the shared springs (C11 its own
    term (11) without weight or penalty), Y the springs, C the weighted total with the penalty (60), converged and
    message (the outer optimiser's; True, 'given' without one), start: which start gave it."""

    Xs: tuple[np.ndarray, ...]
    results: tuple[CostResult, ...]
    Y: np.ndarray
    C: float
    converged: bool
    message: str
    start: str


def shared_springs(terms: Sequence[TaskTerm], Xs: Sequence[np.ndarray]) -> tuple[np.ndarray, float]:
    """(Y*, C including the curvature penalty) of the springs optimal for every task's trajectory together."""
    qs, u0s, ws = [], [], []
    for term, X in zip(terms, Xs, strict=True):
        q, u0, w = term.cost.samples(X)
        qs.append(q)
        u0s.append(u0)
        ws.append(term.weight * w)
    Y, C_with, _ = terms[0].cost.spring_parameters(np.vstack(qs), np.vstack(u0s), np.concatenate(ws))
    return np.asarray(Y, float), float(C_with)


def evaluate(terms: Sequence[TaskTerm], Xs: Sequence[np.ndarray], gradient: bool = True) -> tuple[float, list, list[CostResult], np.ndarray]:
    """(C, per-task gradients dC/dX_k, per-task results at the shared springs, Y) of C*(X_1..X_m)."""
    if terms[0].cost.springs is None:
        raise ValueError("a shared-spring design needs springs (SpringOptions); without them the tasks do not interact")
    Y, C = shared_springs(terms, Xs)
    results = [t.cost.evaluate(X, gradient=gradient, Y=Y) for t, X in zip(terms, Xs, strict=True)]
    grads = [t.weight * r.grad if gradient else None for t, r in zip(terms, results, strict=True)]
    return C, grads, results, Y


def optimise(terms: Sequence[TaskTerm], starts: dict[str, Sequence[np.ndarray]], *, maxiter: int, ftol: float,
             progress: Callable[[int, int], None] | None = None) -> SharedResult:
    """Minimise C* over every free task's trajectory from each named start (one X per task), keep the best."""
    free = [k for k, t in enumerate(terms) if t.par is not None]
    blocks, A_rows, b_rows, offsets = [], [], [], [0]
    for k in free:
        t = terms[k]
        A, b = trajectory_constraints(t.par, t.q_lower, t.q_upper, t.v_max)
        blocks.append((A, b))
        offsets.append(offsets[-1] + t.par.n_free)
    n_z = offsets[-1]
    for (A, b), lo, hi in zip(blocks, offsets[:-1], offsets[1:], strict=True):
        full = np.zeros((A.shape[0], n_z))
        full[:, lo:hi] = A
        A_rows.append(full)
        b_rows.append(b)
    A = np.vstack(A_rows) if A_rows else np.zeros((0, n_z))
    b = np.concatenate(b_rows) if b_rows else np.zeros(0)
    best: tuple | None = None
    total = len(starts) * max(int(maxiter), 1)
    done = [0]
    for name, X0s in starts.items():
        X0s = [np.asarray(X, float) for X in X0s]

        def Xs_of(z, X0s=X0s):
            out = list(X0s)
            for j, k in enumerate(free):
                out[k] = terms[k].par.X_of(z[offsets[j]:offsets[j + 1]])
            return out

        def fun(z, Xs_of=Xs_of):
            C, grads, _, _ = evaluate(terms, Xs_of(z), gradient=True)
            g = np.concatenate([terms[k].par.E.T @ grads[k] for k in free]) if free else np.zeros(0)
            return C, g

        z0 = np.concatenate([terms[k].par.z_of(X0s[k]) for k in free]) if free else np.zeros(0)
        if free:
            def cb(z):
                done[0] += 1
                if progress is not None:
                    progress(min(done[0], total), total)

            cons = [{"type": "ineq", "fun": lambda z: A @ z + b, "jac": lambda z: A}] if A.size else []
            res = minimize(fun, z0, jac=True, method="SLSQP", constraints=cons, callback=cb,
                           options={"maxiter": int(maxiter), "ftol": float(ftol)})  # fmt: skip
            z, ok, msg = res.x, bool(res.success), str(res.message)
            viol = float(np.max(-(A @ z + b), initial=0.0))
            if not ok and res.status == 8:  # SLSQP's line search found no descent: judge first-order optimality itself
                residual = _kkt_residual(fun(z)[1], A, A @ z + b)
                ok = residual <= KKT_RTOL
                msg += f" (first-order optimality {residual:.2g} of the gradient: {'met' if ok else 'not met'})"
            if viol > BOUND_TOL:
                ok, msg = False, msg + f"; bounds (3) violated by {viol:.3g}"
        else:
            z, ok, msg, viol = z0, True, "given trajectories: no outer loop", 0.0
        Xs = Xs_of(z)
        C, _, results, Y = evaluate(terms, Xs, gradient=False)
        if not np.isfinite(C):
            raise NumericsError(f"the shared-spring cost is not finite from the start {name!r}")
        cand = (viol > BOUND_TOL, viol if viol > BOUND_TOL else C, SharedResult(tuple(Xs), tuple(results), Y, C, ok, msg, name))
        if best is None or cand[:2] < best[:2]:  # within the bounds first, then the lowest cost
            best = cand
        done[0] = max(done[0], (list(starts).index(name) + 1) * max(int(maxiter), 1))
        if progress is not None:
            progress(min(done[0], total), total)
    return best[2]
