"""Actuator-torque cost of a robot trajectory at its optimal springs, C*(X) (45)/(62)/(88), and its exact gradient.

Schmit & Okada 2012, Sections 4.1-4.4.  For trajectory parameters X (35):
  u0(t) from inverse dynamics (12) at the quadrature samples of q(t) = Φ^T(t) X (34);
  per joint i, with ψ_i the springs package's Hermite basis on the fixed spring range [q_i,min, q_i,max]:
  Z_i = ∫ ψ_i(q_i(t)) u0_i(t) dt (40),  K_i = ∫ ψ_i ψ_i^T dt (41)  (K is block diagonal because w_i
  depends only on q_i), G_i the curvature penalty (61), optional stiffness constraints (73);
  Y*(X) from the springs package; C*(X) = C(X, Y*) with
  C(X, Y) = ½ ∫ ||u0 - Ψ^T Y||² dt + ½ Y^T G Y   (60).
Gradient (envelope theorem, the spring range and stiffness constraints do not depend on X, so
dC*/dX = ∂C/∂X at Y = Y*):
  dC/dX = ∫ (u0 - w)^T (du0/dX - dw/dq dq/dX) dt,
  du0/dX = ∂u0/∂q Φ^T + ∂u0/∂qd dΦ^T/dt + A(q) d²Φ^T/dt²  (RNEA derivatives), dw_i/dq_i = ψ_i'^T y_i.
Designs: ``springs=None`` (u = u0, no spring) or SpringOptions (nonlinear with curvature weights λ,
optionally stiffness-constrained; or linear = the λ -> ∞ limit), Section 5 / Table 2.  The spring
algebra (Z, K, Y*, G, affine fit, constrained QP) is the springs package's; this module assembles
the trajectory side and the gradient.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.model import Robot
from pnsa_cli.springs import cost as sc
from pnsa_cli.springs import qp
from pnsa_cli.springs.cost import SpringGrid
from pnsa_cli.springs.hermite import locate
from pnsa_cli.tolerances import HERMITE_RANGE_REL_TOL, TRAJ_REPORT_GAUSS_POINTS, TRAJ_REPORT_MIN_INTERVALS
from pnsa_cli.trajectory.hermite_traj import TimeGrid, evaluate
from pnsa_cli.trajectory.rnea_hessian import rnea_lagrangian_hessian
from pnsa_cli.trajectory.task_dynamics import TaskDynamics


def mean_abs(u: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(1/T) ∫ |u_i(t)| dt per joint (Table 2's measure) from samples u (S, n) and quadrature weights (S,) [s]."""
    return (weights[:, None] * np.abs(u)).sum(axis=0) / weights.sum()


@dataclass(frozen=True)
class SpringOptions:
    """Which springs the cost designs at each X, on fixed spring ranges.

    q_min, q_max : (n,) spring ranges [rad] (fixed inputs, e.g. the joint limits of the spec);
    n_intervals : N, Hermite intervals per spring (15);
    kind : "nonlinear" (Y* of (44)/(62) with curvature weights lam) or "linear" (the exact λ -> ∞ limit,
        the least-squares affine spring of springs.cost.linear_spring_fit; Table 2 "optimal linear spring");
    lam : (n,) curvature weights λ_i of (48) [s rad⁴] (nonlinear only; 0 = unpenalised (44));
    stiffness_points : per joint, angles q̄_ij [rad] where -dw_i/dq_i >= stiffness_min_ij (63) (nonlinear only);
    stiffness_min : per joint, minimum stiffness d_ij [N m/rad];
    sprung : (n,) bool, which joints carry a parallel spring (None: all). An unsprung joint has w_i = 0
        and no spring parameters move: its y_i stays 0 (the cost (11) is a sum over joints, so the other
        springs' optimum does not change).
    """

    q_min: np.ndarray
    q_max: np.ndarray
    n_intervals: int
    kind: str = "nonlinear"
    lam: np.ndarray | None = None
    stiffness_points: tuple[tuple[float, ...], ...] = ()
    stiffness_min: tuple[tuple[float, ...], ...] = ()
    sprung: tuple[bool, ...] | None = None

    def has_spring(self, i: int) -> bool:
        return True if self.sprung is None else bool(self.sprung[i])

    def check(self, n: int) -> None:
        if self.sprung is not None and len(self.sprung) != n:
            raise ValueError(f"SpringOptions.sprung must have {n} entries, got {len(self.sprung)}")
        for nm in ("q_min", "q_max"):
            if np.shape(getattr(self, nm)) != (n,):
                raise ValueError(f"SpringOptions.{nm} must have {n} entries, got shape {np.shape(getattr(self, nm))}")
        if self.kind not in ("nonlinear", "linear"):
            raise ValueError(f"spring kind must be 'nonlinear' or 'linear', got {self.kind!r}")
        if self.lam is not None and (np.shape(self.lam) != (n,) or np.any(np.asarray(self.lam) < 0)):
            raise ValueError(f"curvature weights λ must be {n} values >= 0")
        if self.stiffness_points:
            if self.kind != "nonlinear":
                raise ValueError("stiffness constraints apply to the nonlinear spring design only")
            for i, p in enumerate(self.stiffness_points):
                if len(p) and not self.has_spring(i):
                    raise ValueError(f"joint {i + 1} has no spring, so its stiffness cannot be bounded")
            if len(self.stiffness_points) != n or len(self.stiffness_min) != n:
                raise ValueError(f"stiffness_points and stiffness_min need one tuple per joint ({n})")
            for p, d in zip(self.stiffness_points, self.stiffness_min, strict=False):
                if len(p) != len(d):
                    raise ValueError("each stiffness point needs its minimum stiffness")

    def grid(self) -> SpringGrid:
        return SpringGrid(np.asarray(self.q_min, float), np.asarray(self.q_max, float), self.n_intervals)

    def has_constraints(self) -> bool:
        return any(len(p) for p in self.stiffness_points)


@dataclass(frozen=True)
class CostResult:
    """Everything computed at one X.

    C : C(X, Y*) (60) including the curvature penalty [N² m² s]; C11 : ½ ∫||u||² dt (11) without penalty;
    C0 : (39) no-spring cost; grad : dC*/dX (n_X,) (None if not requested);
    Y : (n, 2(N+1)) optimal spring parameters y_i (25) [N m] (zeros for no spring);
    t, weights : samples [s] and quadrature weights [s]; q, qd, qdd, u0, w, u : (S, n) samples
    [rad, rad/s, rad/s², N m]; mean_abs_u : (n,) (1/T)∫|u_i| dt [N m] at the quadrature samples.
    """

    C: float
    C11: float
    C0: float
    grad: np.ndarray | None
    Y: np.ndarray
    t: np.ndarray
    weights: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u0: np.ndarray
    w: np.ndarray
    u: np.ndarray
    mean_abs_u: np.ndarray


class TrajectoryCost:
    """C*(X) and dC*/dX for one robot, time grid and spring design, caching the last evaluation.

    robot: a Robot, or a TaskDynamics (payloads that come and go, measured torques: u0 depends on the sample's time);
    `robot` is then its bare robot and `dynamics` the TaskDynamics.
    """

    def __init__(self, robot: Robot | TaskDynamics, grid: TimeGrid, springs: SpringOptions | None):
        self.dynamics = robot if isinstance(robot, TaskDynamics) else None
        robot = robot.robot if isinstance(robot, TaskDynamics) else robot
        self.robot = robot
        self.grid = grid
        self.springs = springs
        self.n = robot.n
        self.spring_grid: SpringGrid | None = None
        self._qp = None  # stiffness-constrained QP, set up on first use (springs.qp)
        if springs is not None:
            springs.check(self.n)
            self.spring_grid = springs.grid()
        self._last_X: np.ndarray | None = None
        self._last: CostResult | None = None
        self._last_deriv = None  # RNEA derivatives at _last_X (when its gradient was computed)
        self._last_inner: tuple[str, np.ndarray | None] | None = None  # inner design kind, active stiffness rows
        self.n_evaluations = 0
        self.n_hessians = 0

    def _check_range(self, q: np.ndarray) -> None:
        sg = self.spring_grid
        tol = HERMITE_RANGE_REL_TOL * (sg.q_max - sg.q_min)  # the springs clamp within the same slack
        for i in range(self.n):
            lo, hi = q[:, i].min(), q[:, i].max()
            if lo < sg.q_min[i] - tol[i] or hi > sg.q_max[i] + tol[i]:
                raise NumericsError(
                    f"joint {i + 1} leaves its spring range [{sg.q_min[i]:.4g}, {sg.q_max[i]:.4g}] rad "
                    f"(trajectory samples span [{lo:.4g}, {hi:.4g}] rad)"
                )

    def spring_parameters(self, q: np.ndarray, u0: np.ndarray, weights: np.ndarray):
        """(Y (n_params,), C including penalty, C without penalty) of the design at samples q, u0."""
        sp = self.springs
        terms = sc.spring_cost_terms(q, u0, weights, self.spring_grid)
        if sp.kind == "linear":
            lin = sc.linear_spring_fit(terms, has_spring=sp.sprung)
            self._last_inner = ("linear", None)
            return lin.Y, lin.C_star, lin.C_star
        design = sc.optimal_springs(terms, sp.lam if sp.lam is not None else 0.0, has_spring=sp.sprung)
        self._last_inner = ("nonlinear", None)
        if sp.has_constraints():
            if self._qp is None:
                cons = qp.stiffness_constraints(
                    self.spring_grid, [list(p) for p in sp.stiffness_points], [list(d) for d in sp.stiffness_min]
                )
                self._qp = qp.StiffnessConstrainedSprings.for_grid(self.spring_grid, cons, has_spring=sp.sprung)
            con = self._qp.solve_design(design)
            self._last_inner = ("nonlinear", np.asarray(con.active_mask, bool).copy())
            c_act, pen = sc.evaluate_cost(terms, con.Y, sp.lam if sp.lam is not None else 0.0)
            return con.Y, c_act + pen, c_act
        return design.Y, design.C_star, design.C_actuator

    def evaluate(self, X: np.ndarray, gradient: bool = True) -> CostResult:
        X = np.asarray(X, dtype=float)
        if (
            self._last is not None
            and self._last_X is not None
            and np.array_equal(X, self._last_X)
            and (self._last.grad is not None or not gradient)
        ):
            return self._last
        self.n_evaluations += 1
        g = self.grid
        wts = g.weights
        q, qd, qdd = evaluate(X, self.n, g)
        if gradient:
            d = self._derivatives(g.t, q, qd, qdd)
            u0 = d.u0
        else:
            u0 = self._u0(g.t, q, qd, qdd)
        if self.springs is None:
            Y = np.zeros(0)
            w = np.zeros_like(u0)
            dw = np.zeros_like(u0)
        else:
            self._check_range(q)
            Y, C_with, C_act = self.spring_parameters(q, u0, wts)
            # (27): w = Ψ^T Y, and dw_i/dq_i (64)
            w = sc.spring_torque(Y, q, self.spring_grid, 0)
            dw = sc.spring_torque(Y, q, self.spring_grid, 1)
        # (13)
        u = u0 - w
        # (11)
        C11 = 0.5 * float(wts @ np.sum(u * u, axis=1))
        # (39)
        C0 = 0.5 * float(wts @ np.sum(u0 * u0, axis=1))
        # ½ Y^T G Y of (60), as evaluated by the springs package
        penalty = 0.0 if self.springs is None else float(C_with - C_act)
        # (60)
        C = C11 + penalty
        grad = None
        if gradient:
            r = u  # u0 - w
            a = np.einsum("si,sij->sj", r, d.du0_dq) - r * dw
            b = np.einsum("si,sij->sj", r, d.du0_dqd)
            c = np.einsum("si,sij->sj", r, d.du0_dqdd)
            grad = np.concatenate(
                [
                    g.phi.T @ (wts * a[:, j]) + g.dphi.T @ (wts * b[:, j]) + g.ddphi.T @ (wts * c[:, j])
                    for j in range(self.n)
                ]
            )
        if not (np.isfinite(C) and (grad is None or np.all(np.isfinite(grad)))):
            raise NumericsError("non-finite cost or gradient of C*(X)")
        res = CostResult(
            C=C,
            C11=C11,
            C0=C0,
            grad=grad,
            Y=Y.reshape(self.n, -1) if Y.size else np.zeros((self.n, 0)),
            t=g.t,
            weights=wts,
            q=q,
            qd=qd,
            qdd=qdd,
            u0=u0,
            w=w,
            u=u,
            mean_abs_u=mean_abs(u, wts),
        )
        self._last_X = X.copy()
        self._last = res
        self._last_deriv = d if gradient else None
        return res

    def _u0(self, t, q, qd, qdd) -> np.ndarray:
        """u0 (12) at samples of times t: the robot's, or the task's (payloads, measured torques)."""
        return self.robot.inverse_dynamics(q, qd, qdd) if self.dynamics is None else self.dynamics.inverse_dynamics(t, q, qd, qdd)

    def _derivatives(self, t, q, qd, qdd):
        if self.dynamics is None:
            return self.robot.inverse_dynamics_derivatives(q, qd, qdd)
        return self.dynamics.inverse_dynamics_derivatives(t, q, qd, qdd)

    def inverse_dynamics_derivatives(self, X: np.ndarray):
        """The RNEA derivatives du0/dq, du0/dqd, du0/dqdd (S, n, n) at X's samples, as the gradient used them."""
        self.evaluate(X, gradient=True)
        return self._last_deriv

    def report(
        self, X: np.ndarray, n_min_intervals: int = TRAJ_REPORT_MIN_INTERVALS, n_gauss: int = TRAJ_REPORT_GAUSS_POINTS
    ) -> CostResult:
        """The design at X (springs Y* from the optimisation grid) re-evaluated on a fine report grid.

        Each trajectory interval is split evenly so that there are >= n_min_intervals subintervals with
        n_gauss Gauss points each; mean |u| (Table 2) and C (11) are accurate there because |u| has kinks.
        ``grad`` is None; C includes the curvature penalty of the design, C11 does not.
        """
        design = self.evaluate(X, gradient=False)
        g = self.grid
        refine = int(np.ceil(n_min_intervals / g.n_t))
        t, wts = sc.gauss_legendre_grid(np.linspace(0.0, g.T, g.n_t * refine + 1), n_gauss)
        q, qd, qdd = evaluate(X, self.n, g, t)
        u0 = self._u0(t, q, qd, qdd)
        if self.springs is None:
            w = np.zeros_like(u0)
        else:
            self._check_range(q)
            w = sc.spring_torque(design.Y.ravel(), q, self.spring_grid, 0)
        u = u0 - w
        C11 = 0.5 * float(wts @ np.sum(u * u, axis=1))
        C0 = 0.5 * float(wts @ np.sum(u0 * u0, axis=1))
        return CostResult(
            C=C11 + (design.C - design.C11),
            C11=C11,
            C0=C0,
            grad=None,
            Y=design.Y,
            t=t,
            weights=wts,
            q=q,
            qd=qd,
            qdd=qdd,
            u0=u0,
            w=w,
            u=u,
            mean_abs_u=mean_abs(u, wts),
        )

    # ------------------------------------------------------------------ second derivatives
    def _local_basis(self):
        """(k, B): interval index k (S,) of every sample and the 4 nonzero basis values of φ, dφ/dt, d²φ/dt² there,
        B (S, 3, 4) [1, 1/s, 1/s²] (a sample of interval k depends on the nodes k, k+1 only, (31)-(33))."""
        if getattr(self, "_basis_cache", None) is None:
            g = self.grid
            k, _ = locate(g.t, 0.0, g.T, g.n_t)
            cols = 2 * k[:, None] + np.arange(4)[None, :]
            rows = np.arange(k.size)[:, None]
            B = np.stack([g.phi[rows, cols], g.dphi[rows, cols], g.ddphi[rows, cols]], axis=1)
            self._basis_cache = (k, B)
        return self._basis_cache

    def _per_interval(self, k: np.ndarray, vals: np.ndarray) -> np.ndarray:
        """Sum of vals (S, ...) over the samples of each trajectory interval: (n_t, ...)."""
        n_t = self.grid.n_t
        if k.size and np.all(np.diff(k) >= 0) and np.unique(k).size == n_t:  # interval-major samples, as time_grid makes
            return np.add.reduceat(vals, np.searchsorted(k, np.arange(n_t)), axis=0)
        out = np.zeros((n_t, *vals.shape[1:]))
        np.add.at(out, k, vals)
        return out

    def _scatter_xx(self, Hs: np.ndarray) -> np.ndarray:
        """Σ_s (dξ_s/dX)^T Hs[s] (dξ_s/dX) for per-sample matrices Hs (S, 3n, 3n) over ξ = (q, qd, qdd) (34)."""
        n, g = self.n, self.grid
        k, B = self._local_basis()
        Hl = np.einsum("sac,saibj,sbe->sicje", B, Hs.reshape(-1, 3, n, 3, n), B, optimize=True)
        Hk = self._per_interval(k, Hl)
        nn2 = g.n_node_params
        H4 = np.zeros((n, nn2, n, nn2))
        kk = 2 * np.arange(g.n_t)
        for c in range(4):
            for e in range(4):
                H4[:, kk + c, :, kk + e] += Hk[:, :, c, :, e]
        return H4.reshape(n * nn2, n * nn2)

    def _scatter_xy(self, M: np.ndarray) -> np.ndarray:
        """Σ_s (dξ_s/dX)^T M[s] for per-sample matrices M (S, 3n, p): (n_X, p)."""
        n, g = self.n, self.grid
        k, B = self._local_basis()
        p = M.shape[2]
        Ml = np.einsum("sac,sajy->sjcy", B, M.reshape(-1, 3, n, p), optimize=True)
        Mk = self._per_interval(k, Ml)
        out = np.zeros((n, g.n_node_params, p))
        kk = 2 * np.arange(g.n_t)
        for c in range(4):
            out[:, kk + c, :] += Mk[:, :, c, :].transpose(1, 0, 2)
        return out.reshape(n * g.n_node_params, p)

    def _inner_basis(self, i: int) -> np.ndarray:
        """T_i (2(N+1), p): the spring parameters y_i = T_i c the inner problem moves at the last evaluation.

        Linear design: the affine profiles (null space of Q, Section 4.2); nonlinear: all of y_i, or the null
        space of the stiffness rows (70) that are active at the last X (they hold y_i on an affine subspace)."""
        sg = self.spring_grid
        nb = sg.block_size
        kind, active = self._last_inner
        if kind == "linear":
            T = np.zeros((nb, 2))
            T[0::2, 0] = 1.0
            T[0::2, 1] = sg.nodes(i) - 0.5 * (sg.q_min[i] + sg.q_max[i])
            T[1::2, 1] = sg.dq[i]  # (25): s dq
            return T
        if active is None or not np.any(active):
            return np.eye(nb)
        rows = self._qp.A[active][:, sg.block(i)]
        rows = rows[np.any(rows != 0.0, axis=1)]
        return np.eye(nb) if rows.shape[0] == 0 else scipy.linalg.null_space(rows)

    def hessian(self, X: np.ndarray, kind: str = "exact") -> np.ndarray:
        """d²C*/dX² (n_X, n_X) of the cost at optimal spring design (45)/(62)/(88), for Newton steps on X.

        C*(X) = min_Y C(X, Y) (60), so (implicit function theorem on ∂C/∂Y = 0, (43))
        d²C*/dX² = C_XX - C_XY T (T^T C_YY T)^{-1} T^T C_YX, with C_YY = K + G (41), (61) and T the directions the
        inner problem moves (all of Y; the affine profiles for the linear design; the null space of the active
        stiffness rows (81) with constraints, exact where the active set does not change).
        C_XX = Σ_s w_s (dξ_s/dX)^T [J_s^T J_s + Σ_i u_i ∇²u_i] (dξ_s/dX) with ξ = (q, qd, qdd), J = du/dξ,
        u = u0 - w (13). kind "exact" includes the residual-weighted second derivatives: those of u0 (12) by forward
        differences of the exact RNEA derivatives (Pinocchio), -u_i w_i'' of the spring and -u_i ψ_i' in C_XY;
        "gauss-newton" drops them (positive semidefinite).
        """
        if kind not in ("exact", "gauss-newton"):
            raise ValueError(f"hessian kind must be 'exact' or 'gauss-newton', got {kind!r}")
        res = self.evaluate(X, gradient=True)
        d = self._last_deriv
        self.n_hessians += 1
        n = self.n
        wts = self.grid.weights
        u, q = res.u, res.q
        J = np.concatenate([d.du0_dq, d.du0_dqd, d.du0_dqdd], axis=2)  # (S, n, 3n): du/dξ
        idx = np.arange(n)
        if self.springs is not None:
            Yv = res.Y.ravel()
            J[:, idx, idx] -= sc.spring_torque(Yv, q, self.spring_grid, 1)  # (13): du_i/dq_i = du0_i/dq_i - w_i'
        Hs = np.einsum("sia,sib->sab", J, J)
        if kind == "exact":
            if self.dynamics is None:
                Hs += rnea_lagrangian_hessian(self.robot, q, res.qd, res.qdd, u, d)
            else:
                Hs += self.dynamics.lagrangian_hessian(self.grid.t, q, res.qd, res.qdd, u, d)
            if self.springs is not None:
                d2w = sc.spring_torque(Yv, q, self.spring_grid, 2)
                Hs[:, idx, idx] -= u * d2w
        Hs *= wts[:, None, None]
        H = self._scatter_xx(Hs)
        if self.springs is None:
            return H
        sg = self.spring_grid
        mu = sc.penalty_scale(self.springs.lam if self.springs.lam is not None else 0.0, sg)
        Q = sc.curvature_matrix(sg.n_intervals)
        for i in range(n):
            if not self.springs.has_spring(i):
                continue  # its y_i = 0 is fixed: nothing to eliminate
            psi = sg.basis(i, q[:, i], 0)
            M = -J[:, i, :, None] * psi[:, None, :]  # d²C/dξ dy_i = -w_s J_i^T ψ_i^T - w_s u_i ψ_i' e_{q_i}
            if kind == "exact":
                M[:, i, :] -= u[:, i, None] * sg.basis(i, q[:, i], 1)
            M *= wts[:, None, None]
            T = self._inner_basis(i)
            Cxc = self._scatter_xy(M) @ T
            Cyy = (psi * wts[:, None]).T @ psi + (mu[i] * Q if self.springs.kind == "nonlinear" else 0.0)  # K_i + G_i
            Ccc = T.T @ Cyy @ T
            H -= Cxc @ scipy.linalg.solve(Ccc, Cxc.T, assume_a="sym")
        return 0.5 * (H + H.T)

    def __call__(self, X: np.ndarray) -> float:
        return self.evaluate(X, gradient=True).C

    def jac(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X, gradient=True).grad
