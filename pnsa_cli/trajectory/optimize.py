"""Outer trajectory optimisation of Schmit & Okada 2012, Section 4.4: minimise C*(X) over X by SQP.

The equality constraints (2), (7)-(10) are eliminated (X = X_fixed + E z, hermite_traj.parameterize);
the joint ranges and velocity limits (3) are linear inequalities on the Bernstein control points of
every interval (q(t) in range and |qd(t)| <= v_max for all t); scipy's SLSQP
(the paper used Matlab's SQP) minimises C*(X(z)) with the exact envelope-theorem gradient
E^T dC*/dX (cost.TrajectoryCost) or, for comparison, scipy's finite differences.
C*(X) is not convex, so ``multistart`` restarts every design from the initial trajectory and from the
other designs' optima (those the caller lets seed it) and keeps the best, reporting the spread of the final costs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import minimize

from pnsa_cli.errors import NumericsError
from pnsa_cli.tolerances import TRAJ_OUTER_METHOD, TRAJ_SQP_FTOL, TRAJ_SQP_MAXITER
from pnsa_cli.trajectory.blas import single_blas_thread
from pnsa_cli.trajectory.cost import CostResult, TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import Parameterization, peak_speed, range_constraint_matrix, velocity_constraint_matrix
from pnsa_cli.trajectory.sqp import newton_sqp


@dataclass(frozen=True)
class OptimizationResult:
    """X : optimal node vector (35); result : CostResult at X; converged : SLSQP reported success;
    message : SLSQP's message; n_iter, n_fev, n_jev : iterations and cost/gradient evaluations;
    history : (n_iter,) C after each iteration [N² m² s]; C_start : C at the start point;
    violation : largest violation of the inequalities (3) at X [rad or rad/s] (0 when feasible);
    peak_speed : (n,) exact max_t |qd_i(t)| at X [rad/s]; abandoned : a multi-start run stopped early because
    it could not reach another start's cost (Newton path; not converged)."""

    X: np.ndarray
    result: CostResult
    converged: bool
    message: str
    n_iter: int
    n_fev: int
    n_jev: int
    history: np.ndarray
    C_start: float
    violation: float
    peak_speed: np.ndarray
    abandoned: bool = False


def _box(L: np.ndarray, par: Parameterization, lo: np.ndarray, hi: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with A z + b >= 0  <=>  lo <= L X(z) <= hi, where rows of L are joint-major blocks.

    lo, hi (n,) per joint (non-finite: no bound). Rows that do not depend on z (stop-window nodes)
    are dropped; if such a constant row is out of bounds the task cannot meet them: NumericsError."""
    n = par.n_joints
    R = L.shape[0] // n
    lo = np.repeat(np.asarray(lo, float), R)
    hi = np.repeat(np.asarray(hi, float), R)
    LE = L @ par.E
    LX = L @ par.X_fixed
    keep_lo, keep_hi = np.isfinite(lo), np.isfinite(hi)
    active = np.any(LE != 0.0, axis=1)
    A = np.vstack([LE[active & keep_lo], -LE[active & keep_hi]])
    b = np.concatenate([LX[active & keep_lo] - lo[active & keep_lo], hi[active & keep_hi] - LX[active & keep_hi]])
    fixed_viol = (~active) & ((LX < lo - 1e-12) | (LX > hi + 1e-12))
    if np.any(fixed_viol):
        raise NumericsError(f"a stop-window {what} lies outside the bounds given to the optimiser")
    return A, b


def feasible_start(z0: np.ndarray, A: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """z0 itself when it keeps A z + b >= 0 (to tol), else the nearest point that does (least squares in z).

    A start can miss the bounds (3) by a little or by more: an initial trajectory through a via point overshoots
    its range, another design's optimum keeps them only to the 1e-8 its run accepted, and the bounds hold on the
    Bernstein control points, which may leave the range where the samples do not. Starting from the nearest
    feasible point changes no start that was feasible."""
    if not A.size or np.min(A @ z0 + b) >= -tol:
        return z0
    from scipy.optimize import minimize as _minimize

    res = _minimize(lambda z: 0.5 * float((z - z0) @ (z - z0)), z0, jac=lambda z: z - z0, method="SLSQP",
                    constraints=[{"type": "ineq", "fun": lambda z: A @ z + b + 0.5 * tol, "jac": lambda z: A}],
                    options={"maxiter": 500, "ftol": 1e-14})  # fmt: skip
    if np.min(A @ res.x + b) < -tol:
        raise NumericsError("no trajectory near the start keeps the joint ranges and velocity limits (3): the bounds leave no "
                            f"room between the task's windows (largest miss {-np.min(A @ res.x + b):.3g} rad or rad/s)")  # fmt: skip
    return res.x


def range_constraints(par: Parameterization, q_lower: np.ndarray, q_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with A z + b >= 0  <=>  every Bernstein control point of q_i in [q_lower_i, q_upper_i]
    (sufficient for q_i(t) in range at all t), joint ranges of (3)."""
    return _box(range_constraint_matrix(par.n_joints, par.grid), par, q_lower, q_upper, "joint angle")


def velocity_constraints(par: Parameterization, v_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with A z + b >= 0  <=>  every Bernstein control point of qd_i in [-v_max_i, v_max_i]
    (sufficient for |qd_i(t)| <= v_max_i at all t), velocity limits of (3); v_max [rad/s], inf = none."""
    v = np.asarray(v_max, float)
    return _box(velocity_constraint_matrix(par.n_joints, par.grid), par, -v, v, "joint velocity")


def trajectory_constraints(
    par: Parameterization, q_lower: np.ndarray, q_upper: np.ndarray, v_max: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The inequalities of (3) stacked: joint ranges, and velocity limits when v_max is given."""
    A, b = range_constraints(par, q_lower, q_upper)
    if v_max is None:
        return A, b
    Av, bv = velocity_constraints(par, v_max)
    return np.vstack([A, Av]), np.concatenate([b, bv])


@single_blas_thread
def optimize_trajectory(
    cost: TrajectoryCost,
    par: Parameterization,
    X0: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    gradient: str = "exact",
    maxiter: int = TRAJ_SQP_MAXITER,
    ftol: float = TRAJ_SQP_FTOL,
    progress: Callable[[int, int], None] | None = None,
    v_max: np.ndarray | None = None,
    method: str | None = None,
    incumbent: float | None = None,
) -> OptimizationResult:
    """Minimise C*(X) from X0 (which must satisfy the equality constraints).

    incumbent (Newton path): another start's cost; the run is abandoned once it cannot reach it (sqp.hopeless).

    method: "newton" (trajectory/sqp.py: exact Hessian, feasible active-set SQP) or "slsqp" (scipy's SLSQP,
    dense BFGS, the reference path); None: TRAJ_OUTER_METHOD with the exact gradient, SLSQP with "fd".
    gradient: "exact" (envelope theorem + RNEA derivatives) or "fd" (scipy 2-point differences of C*).
    Ranges q_lower, q_upper (n,) [rad] must contain every stop-window angle; v_max (n,) [rad/s], if given, bounds |qd_i(t)| (inf: no bound for that joint).
    """
    if gradient not in ("exact", "fd"):
        raise ValueError(f"gradient must be 'exact' or 'fd', got {gradient!r}")
    if method is None:
        method = TRAJ_OUTER_METHOD if gradient == "exact" else "slsqp"
    if method not in ("newton", "slsqp"):
        raise ValueError(f"method must be 'newton' or 'slsqp', got {method!r}")
    if method == "newton" and gradient != "exact":
        raise ValueError("the Newton SQP needs the exact gradient")
    z0 = par.z_of(X0)
    A, b = trajectory_constraints(par, q_lower, q_upper, v_max)
    E = par.E
    if par.n_free == 0:
        return _only_trajectory(cost, par)
    z0 = feasible_start(z0, A, b)
    if method == "newton":
        return _optimize_newton(cost, par, z0, A, b, maxiter, ftol, progress, incumbent)

    def f(z):
        return cost.evaluate(par.X_of(z), gradient=(gradient == "exact")).C

    def jac(z):
        return E.T @ cost.evaluate(par.X_of(z), gradient=True).grad

    history: list[float] = []
    it = [0]

    def cb(z):
        it[0] += 1
        history.append(cost.evaluate(par.X_of(z), gradient=(gradient == "exact")).C)
        if progress is not None:
            progress(it[0], maxiter)

    C_start = f(z0)
    cons = [{"type": "ineq", "fun": lambda z: A @ z + b, "jac": lambda z: A}] if A.size else []
    res = minimize(
        f,
        z0,
        jac=jac if gradient == "exact" else None,
        method="SLSQP",
        constraints=cons,
        callback=cb,
        options={"maxiter": int(maxiter), "ftol": float(ftol)},
    )
    X = par.X_of(res.x)
    final = cost.evaluate(X, gradient=True)
    viol = float(np.max(-(A @ res.x + b), initial=0.0))
    converged = bool(res.success) and viol <= 1e-8
    msg = str(res.message) + ("" if viol <= 1e-8 else f"; range/velocity constraints (3) violated by {viol:.3g} (rad or rad/s)")
    return OptimizationResult(
        X=X,
        result=final,
        converged=converged,
        message=msg,
        n_iter=int(res.nit),
        n_fev=int(res.nfev),
        n_jev=int(getattr(res, "njev", 0) or 0),
        history=np.array(history),
        C_start=float(C_start),
        violation=viol,
        peak_speed=peak_speed(X, par.n_joints, par.grid),
    )


def _only_trajectory(cost: TrajectoryCost, par: Parameterization) -> OptimizationResult:
    """The stop windows (and periodicity) fix every node: the one trajectory they allow is the optimum, converged
    without an iteration (an SQP over no variable has nothing to do; its Hessian scale was a max over nothing)."""
    X = par.X_of(np.zeros(0))
    final = cost.evaluate(X, gradient=True)
    return OptimizationResult(
        X=X,
        result=final,
        converged=True,
        message="no free trajectory parameter: the stop windows fix every node, so the trajectory they allow is optimal",
        n_iter=0,
        n_fev=1,
        n_jev=1,
        history=np.zeros(0),
        C_start=float(final.C),
        violation=0.0,
        peak_speed=peak_speed(X, par.n_joints, par.grid),
    )


def _optimize_newton(cost: TrajectoryCost, par: Parameterization, z0, A, b, maxiter, ftol, progress,
                     incumbent: float | None = None) -> OptimizationResult:
    E = par.E
    Es = sp.csr_matrix(E)

    def fun(z):
        r = cost.evaluate(par.X_of(z), gradient=True)
        return r.C, Es.T @ r.grad

    def hess(z):
        H = cost.hessian(par.X_of(z))
        return np.asarray((Es.T @ (Es.T @ H).T).T)

    it = [0]

    def cb(z, f):
        it[0] += 1
        if progress is not None:
            progress(it[0], maxiter)

    C_start = cost.evaluate(par.X_of(z0), gradient=True).C
    res = newton_sqp(fun, hess, z0, A, b, maxiter=int(maxiter), ftol=float(ftol), callback=cb, incumbent=incumbent)
    X = par.X_of(res.z)
    final = cost.evaluate(X, gradient=True)
    viol = float(np.max(-(A @ res.z + b), initial=0.0))
    converged = bool(res.converged) and viol <= 1e-8
    msg = res.message + ("" if viol <= 1e-8 else f"; range/velocity constraints (3) violated by {viol:.3g} (rad or rad/s)")
    return OptimizationResult(
        X=X,
        result=final,
        converged=converged,
        message=msg,
        n_iter=res.n_iter,
        n_fev=res.n_fev,
        n_jev=res.n_fev,
        history=res.history,
        C_start=float(C_start),
        violation=viol,
        peak_speed=peak_speed(X, par.n_joints, par.grid),
        abandoned=res.abandoned,
    )


@dataclass(frozen=True)
class MultiStartResult:
    """best : the lowest-cost OptimizationResult that keeps the bounds (3); start_names : label of each start;
    final_costs : (n_starts,) C at each start's optimum (where it was abandoned, for a start that could not reach
    the best: OptimizationResult.abandoned); spread : max - min of the final costs of the runs that keep the bounds
    (of all, if none does) [N² m² s]."""

    best: OptimizationResult
    start_names: tuple[str, ...]
    final_costs: np.ndarray
    spread: float
    runs: tuple[OptimizationResult, ...]


@single_blas_thread
def multistart(
    costs: dict[str, TrajectoryCost],
    par: Parameterization,
    X_init: np.ndarray,
    ranges: dict[str, tuple[np.ndarray, np.ndarray]],
    gradient: str = "exact",
    maxiter: int = TRAJ_SQP_MAXITER,
    ftol: float = TRAJ_SQP_FTOL,
    progress: Callable[[int, int], None] | None = None,
    v_max: np.ndarray | None = None,
    method: str | None = None,
    seeds: Mapping[str, Sequence[str]] | None = None,
) -> dict[str, MultiStartResult]:
    """Optimise every design from the initial trajectory, then again from each other design's optimum.

    costs: design name -> TrajectoryCost; ranges: design name -> (q_lower, q_upper) [rad] for its trajectory.
    v_max: velocity limits (n,) [rad/s] of every design's trajectory, or None.
    seeds: design name -> the designs whose optima (from the initial trajectory) it starts from too, in order;
    default every other design. A design given none here depends on nothing but its own cost and X_init.
    A start that lies outside a design's range (or speed limits) is skipped for that design; method as in
    optimize_trajectory. A later start of a design is abandoned once it cannot reach the best cost of that
    design's starts so far (Newton path, sqp.hopeless): it could not be the best.  Returns name -> MultiStartResult.
    """
    names = list(costs)
    seeded = {nm: [o for o in names if o != nm] if seeds is None else [o for o in seeds.get(nm, ()) if o != nm] for nm in names}
    total = len(names) + sum(len(v) for v in seeded.values())
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    first = {}
    for nm in names:
        first[nm] = optimize_trajectory(
            costs[nm], par, X_init, *ranges[nm], gradient=gradient, maxiter=maxiter, ftol=ftol, v_max=v_max, method=method
        )
        tick()
    out = {}
    for nm in names:
        runs = [first[nm]]
        labels = ["initial"]
        lo, hi = ranges[nm]
        for other in seeded[nm]:
            Xs = first[other].X
            q = first[other].result.q
            too_fast = v_max is not None and np.any(np.abs(first[other].result.qd) > np.asarray(v_max) + 1e-9)
            if np.any(q < np.asarray(lo) - 1e-9) or np.any(q > np.asarray(hi) + 1e-9) or too_fast:
                tick()
                continue
            kept = [r.result.C for r in runs if r.violation <= 1e-8]
            runs.append(
                optimize_trajectory(
                    costs[nm], par, Xs, lo, hi, gradient=gradient, maxiter=maxiter, ftol=ftol, v_max=v_max, method=method,
                    incumbent=min(kept) if kept else None,
                )
            )
            labels.append(f"optimum of {other}")
            tick()
        fc = np.array([r.result.C for r in runs])
        # the cheapest run that keeps the bounds (3); if none does (an iteration cap), the least violating
        feasible = np.array([r.violation <= 1e-8 for r in runs])
        k = int(np.argmin(np.where(feasible, fc, np.inf))) if feasible.any() else int(np.argmin([r.violation for r in runs]))
        kept = fc[feasible] if feasible.any() else fc
        out[nm] = MultiStartResult(
            best=runs[k], start_names=tuple(labels), final_costs=fc, spread=float(kept.max() - kept.min()), runs=tuple(runs)
        )
    return out
