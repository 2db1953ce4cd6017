"""A recorded motion as the task's trajectory (issue 24): samples fitted by a smoothing cubic Hermite spline.

The co-design represents a trajectory by its cubic Hermite nodes on N_t equal intervals (Schmit & Okada 2012,
(30)-(35)). A recording (joint values q_k at times t_k, or a torque) becomes such a trajectory by penalised least
squares, per joint,

    min_x  sum_k (phi(t_k)^T x - q_k)^2 + mu int_0^T (phi''(t)^T x)^2 dt,

with x = x_fixed + E z holding the periodic boundary conditions (2) when the task is periodic (hermite_traj.
parameterize with no windows). That is a smoothing spline on the trajectory's own basis: qd and qdd, which the
inverse dynamics (12) need, are the spline's derivatives, not differences of noisy samples. mu [s^3] is chosen by
generalised cross-validation (Craven & Wahba 1979), GCV(mu) = M |(I - H) q|^2 / (M - tr H)^2 with H the hat matrix,
unless the caller fixes it. The fit reports its residuals, so the designer sees how far the spline is from the data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pnsa_cli.springs.hermite import hermite_basis
from pnsa_cli.trajectory.blas import single_blas_thread
from pnsa_cli.trajectory.hermite_traj import TimeGrid, parameterize

GCV_GRID = np.logspace(-14.0, 2.0, 65)  # mu relative to tr(A^T A) / tr(R): the search of the smoothing weight


@dataclass(frozen=True)
class SplineFit:
    """The smoothing fit of k sampled signals.

    nodes (k, 2(n_t + 1)): each signal's Hermite node vector x (32); smoothing (k,) mu [s^3 times the signal's unit^0]
    (the weight of int (x'')^2 dt against the sum of squared residuals); rms, max_abs (k,): residuals at the samples
    [the signal's unit]; dof (k,): effective degrees of freedom tr H (M samples at most).
    """

    nodes: np.ndarray
    smoothing: np.ndarray
    rms: np.ndarray
    max_abs: np.ndarray
    dof: np.ndarray


def _curvature_gram(grid: TimeGrid) -> np.ndarray:
    """R = int phi'' phi''^T dt, exact on the grid's Gauss points (phi'' is piecewise linear)."""
    return (grid.ddphi * grid.weights[:, None]).T @ grid.ddphi


@single_blas_thread
def fit_samples(t: np.ndarray, values: np.ndarray, grid: TimeGrid, periodic: bool, smoothing: float | None = None) -> SplineFit:
    """Fit each column of values (M, k) sampled at times t (M,) in [0, T] [s] (see module doc).

    smoothing: mu [s^3] for every column, or None: each column's own by GCV. Raises ValueError if a sample lies outside
    [0, T] or there are fewer than 2 samples.
    """
    t = np.asarray(t, float)
    Vals = np.asarray(values, float).reshape(len(t), -1)
    M, k = Vals.shape
    if M < 2:
        raise ValueError(f"a recording needs at least 2 samples (got {M})")
    if t.min() < -1e-12 * grid.T or t.max() > grid.T * (1 + 1e-12):
        raise ValueError(f"samples at t in [{t.min():g}, {t.max():g}] s lie outside the period [0, {grid.T:g}] s")
    par = parameterize(1, grid, [], periodic=periodic)
    A = hermite_basis(np.clip(t, 0.0, grid.T), 0.0, grid.T, grid.n_t, 0) @ par.E  # (M, n_z)
    R = par.E.T @ _curvature_gram(grid) @ par.E
    AtA = A.T @ A
    scale = np.trace(AtA) / max(np.trace(R), 1e-300)
    nodes = np.empty((k, par.E.shape[0]))
    mus, rms, mx, dofs = (np.empty(k) for _ in range(4))
    for j in range(k):
        b = Vals[:, j]
        candidates = [float(smoothing)] if smoothing is not None else list(scale * GCV_GRID)
        best = None
        for mu in candidates:
            G = AtA + mu * R
            try:
                factor = scipy.linalg.cho_factor(G)
                solve = lambda rhs, f=factor: scipy.linalg.cho_solve(f, rhs)  # noqa: E731
            except np.linalg.LinAlgError:  # mu = 0 on fewer samples than nodes: the least-squares minimum norm
                pinv = np.linalg.pinv(G)
                solve = lambda rhs, p=pinv: p @ rhs  # noqa: E731
            z = solve(A.T @ b)
            r = b - A @ z
            tr = float(np.trace(solve(AtA)))  # tr H = tr(A G^-1 A^T) = tr(G^-1 A^T A): n_z x n_z, not M x M
            gcv = M * float(r @ r) / max(M - tr, 1e-9) ** 2
            if best is None or gcv < best[0]:
                best = (gcv, mu, z, r, tr)
        _, mu, z, r, tr = best
        nodes[j] = par.X_of(z)
        mus[j], rms[j], mx[j], dofs[j] = mu, float(np.sqrt(np.mean(r * r))), float(np.max(np.abs(r))), tr
    return SplineFit(nodes, mus, rms, mx, dofs)
