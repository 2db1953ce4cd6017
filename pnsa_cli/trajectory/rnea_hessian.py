"""The Hessian of lambda^T u0 (Schmit & Okada 2012, (12)) of a robot over (q, qd, qdd), per sample: what the Newton
step of the outer problem (Section 4.4) needs of the inverse dynamics beyond their first derivatives.

Its own module so that trajectory/cost.py (which assembles C*(X) and its Hessian) and trajectory/task_dynamics.py
(which applies it piece by piece over payload windows) both import it without importing each other.
"""

from __future__ import annotations

import numpy as np

from pnsa_cli.robot.model import Robot
from pnsa_cli.tolerances import TRAJ_HESSIAN_FD_STEP


def rnea_lagrangian_hessian(robot: Robot, q, qd, qdd, lam: np.ndarray, d=None, h: float = TRAJ_HESSIAN_FD_STEP) -> np.ndarray:
    """Per-sample Hessian of λ^T u0(q, qd, qdd) (12) over ξ = (q, qd, qdd) with λ (S, n) held fixed: (S, 3n, 3n).

    u0 = A(q) qdd + c(q, qd) + g(q) with c quadratic in qd (Lagrange's equations of the kinetic energy
    ½ qd^T A(q) qd, which is what the RNEA computes): the (qdd, qdd) and (qd, qdd) blocks are zero, and the
    (qd, qd) block is, with Christoffel symbols Γ_ijk = ½ (∂_k A_ij + ∂_j A_ik - ∂_i A_jk),
        ∂²(λ^T c)/∂qd_j ∂qd_k = Σ_i λ_i (∂_k A_ij + ∂_j A_ik - ∂_i A_jk).
    Everything that is left depends on q: forward differences in q alone of the exact gradient
    [∂u0/∂q^T λ, ∂u0/∂qd^T λ, A(q) λ] (RNEA derivatives) give the (q, ·) rows, and those of A(q) give ∂A/∂q_k
    for the (qd, qd) block: n derivative calls per Hessian.  Steps h max(1, |q|) [rad]; d: the RNEA
    derivatives at (q, qd, qdd) if already computed.
    """
    q, qd, qdd, lam = (np.asarray(a, float) for a in (q, qd, qdd, lam))
    S, n = q.shape
    if getattr(robot, "torque_scale", None) is not None:
        # a scaled robot's rows are s_i u0_i: lambda^T (s u0) = (s lambda)^T u0, and the Christoffel form below needs the
        # symmetric mass matrix of the unscaled robot
        return rnea_lagrangian_hessian(robot.unscaled(), q, qd, qdd, lam * robot.torque_scale[None, :], None, h)

    def grad(dd):
        return np.concatenate(
            [np.einsum("si,sij->sj", lam, dd.du0_dq), np.einsum("si,sij->sj", lam, dd.du0_dqd), np.einsum("si,sij->sj", lam, dd.du0_dqdd)],
            axis=1,
        )

    if d is None:
        d = robot.inverse_dynamics_derivatives(q, qd, qdd, torque=False)
    g0 = grad(d)
    H = np.zeros((S, 3 * n, 3 * n))
    dA = np.empty((S, n, n, n))  # dA[s, k] = ∂A/∂q_k
    for k in range(n):
        step = h * np.maximum(1.0, np.abs(q[:, k]))
        pert = q.copy()
        pert[:, k] += step
        step = pert[:, k] - q[:, k]  # the step actually taken in floating point
        dd = robot.inverse_dynamics_derivatives(pert, qd, qdd, torque=False)
        H[:, k, :] = (grad(dd) - g0) / step[:, None]
        dA[:, k] = (dd.du0_dqdd - d.du0_dqdd) / step[:, None, None]
    qq = H[:, :n, :n]
    H[:, :n, :n] = 0.5 * (qq + np.transpose(qq, (0, 2, 1)))
    H[:, n:, :n] = np.transpose(H[:, :n, n:], (0, 2, 1))
    first = np.einsum("si,skij->sjk", lam, dA)  # Σ_i λ_i ∂_k A_ij
    H[:, n : 2 * n, n : 2 * n] = first + np.transpose(first, (0, 2, 1)) - np.einsum("si,sijk->sjk", lam, dA)
    return H
