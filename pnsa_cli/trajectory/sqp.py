"""Newton SQP for the outer trajectory problem of Schmit & Okada 2012, Section 4.4: min C*(X(z)) s.t. A z + b >= 0.

The paper (and trajectory/optimize.py's reference path) uses a quasi-Newton SQP (Matlab's; scipy's SLSQP):
dense BFGS, whose iteration count grows with the number n_z of free trajectory parameters, and a dense
least-squares QP over every inequality row of (3) at each iteration. This solver uses what the problem gives:

* the exact Hessian of C*(X) (TrajectoryCost.hessian: RNEA second derivatives and the inner spring solve
  (44)/(62)/(84) eliminated by its Schur complement), so Newton's method converges in tens of iterations,
  nearly independently of N_t;
* the constraints (3) are linear, so every iterate is kept feasible: a step d solves the QP
  min g^T d + 1/2 d^T (H + mu I) d  s.t.  A (z + d) + b >= 0
  by a primal active-set method started from d = 0 (feasible), warm-started with the previous working set;
  the ratio test keeps each QP iterate feasible, so no merit function is needed;
* C*(X) is not convex: mu >= 0 (Levenberg-Marquardt) makes H + mu I positive definite and is adapted from the
  ratio of actual to predicted decrease, as a trust region would.

Stops when the predicted and the actual decrease of an accepted step are below ftol max(1, |C|) (the
relative-decrease test of SLSQP's ftol), or after maxiter iterations (not converged).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pnsa_cli.errors import NumericsError
from pnsa_cli.tolerances import (
    TRAJ_GIVE_UP_FACTOR,
    TRAJ_GIVE_UP_MIN_ITER,
    TRAJ_GIVE_UP_WINDOW,
    TRAJ_NEWTON_MU_INIT,
    TRAJ_NEWTON_MU_MAX,
    TRAJ_NEWTON_QP_MAX_CHANGES,
    TRAJ_NEWTON_QP_STEP_RTOL,
    TRAJ_NEWTON_QP_TOL,
    TRAJ_NEWTON_REUSE_RHO,
)


@dataclass(frozen=True)
class NewtonResult:
    """z : final free parameters; C : C*(X(z)); converged : stopping test met; message; n_iter : accepted or
    rejected Newton iterations; n_fev : cost evaluations; n_hev : Hessians; history : C after each iteration;
    working_set : constraint rows active at z (indices into A); abandoned : stopped because it could not reach
    the incumbent cost (not converged)."""

    z: np.ndarray
    C: float
    converged: bool
    message: str
    n_iter: int
    n_fev: int
    n_hev: int
    history: np.ndarray
    working_set: tuple[int, ...]
    abandoned: bool = False


def hopeless(history: list[float], it: int, maxiter: int, incumbent: float, ftol: float) -> float | None:
    """The average decrease per iteration over the last TRAJ_GIVE_UP_WINDOW iterations when even
    TRAJ_GIVE_UP_FACTOR times it, kept up for the maxiter - it iterations left, would end above the incumbent
    cost (another start's); None while the run may still reach it (or is too young to judge)."""
    if it < TRAJ_GIVE_UP_MIN_ITER or len(history) <= TRAJ_GIVE_UP_WINDOW:
        return None
    rate = max(0.0, (history[-1 - TRAJ_GIVE_UP_WINDOW] - history[-1]) / TRAJ_GIVE_UP_WINDOW)
    reachable = history[-1] - TRAJ_GIVE_UP_FACTOR * rate * (maxiter - it)
    return rate if reachable > incumbent + ftol * max(1.0, abs(incumbent)) else None


def active_set_qp(
    R: np.ndarray, g: np.ndarray, A: np.ndarray, s: np.ndarray, working: list[int] | None = None
) -> tuple[np.ndarray, list[int], float]:
    """min g^T d + 1/2 d^T B d  s.t.  A d + s >= 0, with B = R^T R (R upper triangular) and s >= 0 (d = 0 feasible).

    Primal active-set method (Nocedal & Wright, Alg. 16.3): equality-constrained steps on a working set W
    (A_W B^{-1} A_W^T eta = A_W B^{-1} (g + B d)), a ratio test that stops at the first blocking row (added to W),
    and a row with a negative multiplier dropped. Every iterate is feasible; rows added are linearly independent
    of W by construction. Returns (d, W, predicted decrease -(g^T d + 1/2 d^T B d)).
    """
    n = g.size
    scale = max(1.0, float(np.max(np.abs(g)))) if n else 1.0

    def binv(v):
        # R comes from a checked Cholesky factorisation and v from finite rows: skip scipy's finiteness scan
        # (it runs once per working-set row and step)
        return scipy.linalg.cho_solve((R, False), v, check_finite=False)

    A_norms = np.linalg.norm(A, axis=1).clip(1e-300)  # the rows do not change within one QP

    x0 = binv(g)  # B^{-1} g
    d = np.zeros(n)
    W: list[int] = [r for r in (working or []) if s[r] <= TRAJ_NEWTON_QP_TOL * (1.0 + abs(s[r]))]
    cols: dict[int, np.ndarray] = {}
    for _ in range(TRAJ_NEWTON_QP_MAX_CHANGES):
        if W:
            new = [r for r in W if r not in cols]
            if new:  # one solve for all the rows new to the working set (a warm start brings many at once)
                for r, col in zip(new, binv(A[new].T).T, strict=True):
                    cols[r] = col
            V = np.stack([cols[r] for r in W], axis=1)  # B^{-1} A_W^T
            gd = g + R.T @ (R @ d)
            Sm = A[W] @ V
            eta = scipy.linalg.lstsq(Sm, V.T @ gd, check_finite=False)[0]
            p = V @ eta - (x0 + d)
        else:
            eta = np.zeros(0)
            p = -(x0 + d)
        # zero up to the rounding of the equality-constrained solve (relative to the step sizes in play)
        if np.linalg.norm(p) <= TRAJ_NEWTON_QP_STEP_RTOL * (np.linalg.norm(x0) + np.linalg.norm(d)):
            if eta.size == 0 or eta.min() >= -TRAJ_NEWTON_QP_TOL * scale:
                pred = -(g @ d + 0.5 * float(np.sum((R @ d) ** 2)))
                return d, W, pred
            W.pop(int(np.argmin(eta)))
            continue
        Ap = A @ p
        slack = A @ d + s
        block = Ap < -TRAJ_NEWTON_QP_TOL * np.linalg.norm(p) * A_norms
        if W:
            block[W] = False
        alpha, hit = 1.0, -1
        if np.any(block):
            ratios = np.where(block, np.maximum(slack, 0.0) / np.where(block, -Ap, 1.0), np.inf)
            hit = int(np.argmin(ratios))
            if ratios[hit] < 1.0:
                alpha = float(ratios[hit])
            else:
                hit = -1
        d = d + alpha * p
        if hit >= 0:
            W.append(hit)
    raise NumericsError(f"trajectory QP subproblem: no optimal working set after {TRAJ_NEWTON_QP_MAX_CHANGES} changes")


def newton_sqp(
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
    hess: Callable[[np.ndarray], np.ndarray],
    z0: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    maxiter: int,
    ftol: float,
    callback: Callable[[np.ndarray, float], None] | None = None,
    incumbent: float | None = None,
) -> NewtonResult:
    """Minimise f(z) subject to A z + b >= 0 from a feasible z0, with f, grad = fun(z) and the Hessian hess(z).

    Levenberg-Marquardt-regularised Newton steps from active_set_qp; a step is accepted when the actual
    decrease is at least 1e-4 of the predicted one (mu shrinks when the model predicts well, grows otherwise).
    incumbent: the best cost another start reached; the run is abandoned (not converged) once its rate of
    decrease cannot bring it there within maxiter (`hopeless`).
    """
    z = np.asarray(z0, float).copy()
    m = A.shape[0]
    if m and np.min(A @ z + b) < -1e-9:
        raise NumericsError("the start point of the trajectory optimisation violates the bounds (3)")
    f, gr = fun(z)
    n_fev, n_hev = 1, 0
    H = hess(z)
    n_hev += 1
    hscale = max(1.0, float(np.max(np.abs(np.diag(H)))))
    mu = TRAJ_NEWTON_MU_INIT * hscale
    W: list[int] = []
    nu = 2.0
    stale = 0
    history: list[float] = []
    converged, message = False, f"iteration limit ({maxiter}) reached"
    abandoned = False
    it = 0
    while it < maxiter:
        it += 1
        s = A @ z + b if m else np.zeros(0)
        while True:
            try:
                R = scipy.linalg.cholesky(H + mu * np.eye(z.size), lower=False)
                break
            except np.linalg.LinAlgError:
                mu = max(4.0 * mu, 1e-8 * hscale)
                if mu > TRAJ_NEWTON_MU_MAX * hscale:
                    raise NumericsError("Newton SQP: the regularised Hessian of C*(X) stays indefinite") from None
        d, Wn, pred = active_set_qp(R, gr, A, s, W)
        model = gr @ d + 0.5 * d @ (H @ d)  # the unregularised quadratic model
        f_new, g_new = fun(z + d)
        n_fev += 1
        actual = f - f_new
        tol = ftol * max(1.0, abs(f))
        if pred <= tol and abs(actual) <= tol:
            if actual >= 0:
                z, f, gr = z + d, f_new, g_new
            history.append(f)
            if callback is not None:
                callback(z, f)
            converged, message = True, "Optimization terminated successfully (predicted and actual decrease below ftol)"
            W = Wn
            break
        rho = actual / -model if model < 0 else (1.0 if actual > 0 else -1.0)
        if actual > 0 and rho > 1e-4:
            z, f, gr = z + d, f_new, g_new
            W = Wn
            # Nielsen's update (Madsen, Nielsen & Tingleff 2004, (2.21)): shrink by up to 3 when the model predicts well
            mu = mu * max(1.0 / 3.0, 1.0 - (2.0 * min(rho, 1.0) - 1.0) ** 3)
            nu = 2.0
            # a Hessian serves two steps when the model predicted the last one well (Shamanskii's variant of Newton)
            stale = 0 if (rho < TRAJ_NEWTON_REUSE_RHO or stale >= 1) else stale + 1
            if stale == 0:
                H = hess(z)
                n_hev += 1
                hscale = max(1.0, float(np.max(np.abs(np.diag(H)))))
        else:
            mu = max(nu * mu, 1e-8 * hscale)
            nu *= 2.0
            if mu > TRAJ_NEWTON_MU_MAX * hscale:
                converged = actual >= -tol and pred <= 1e3 * tol
                message = "no decrease possible along the Newton directions (step below rounding)"
                history.append(f)
                break
        history.append(f)
        if callback is not None:
            callback(z, f)
        rate = None if incumbent is None else hopeless(history, it, maxiter, incumbent, ftol)
        if rate is not None:
            abandoned = True
            message = (f"abandoned after {it} iterations: at {rate:.3g} a step (the last {TRAJ_GIVE_UP_WINDOW}), "
                       f"C = {f:.6g} cannot reach another start's {incumbent:.6g} within {maxiter} iterations")
            break
    s = A @ z + b if m else np.zeros(0)
    return NewtonResult(
        z=z,
        C=float(f),
        converged=converged,
        message=message,
        n_iter=it,
        n_fev=n_fev,
        n_hev=n_hev,
        history=np.array(history),
        working_set=tuple(int(r) for r in W if s[r] <= 1e-9),
        abandoned=abandoned,
    )
