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

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.model import Robot
from pnsa_cli.springs import cost as sc
from pnsa_cli.springs import qp
from pnsa_cli.springs.cost import SpringGrid
from pnsa_cli.tolerances import TRAJ_REPORT_GAUSS_POINTS, TRAJ_REPORT_MIN_INTERVALS
from pnsa_cli.trajectory.hermite_traj import TimeGrid, evaluate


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
    stiffness_min : per joint, minimum stiffness d_ij [N m/rad].
    """

    q_min: np.ndarray
    q_max: np.ndarray
    n_intervals: int
    kind: str = "nonlinear"
    lam: np.ndarray | None = None
    stiffness_points: tuple[tuple[float, ...], ...] = ()
    stiffness_min: tuple[tuple[float, ...], ...] = ()

    def check(self, n: int) -> None:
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
    """C*(X) and dC*/dX for one robot, time grid and spring design, caching the last evaluation."""

    def __init__(self, robot: Robot, grid: TimeGrid, springs: SpringOptions | None):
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
        self.n_evaluations = 0

    def _check_range(self, q: np.ndarray) -> None:
        sg = self.spring_grid
        tol = 1e-12 * (sg.q_max - sg.q_min)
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
            lin = sc.linear_spring_fit(terms)
            return lin.Y, lin.C_star, lin.C_star
        design = sc.optimal_springs(terms, sp.lam if sp.lam is not None else 0.0)
        if sp.has_constraints():
            if self._qp is None:
                cons = qp.stiffness_constraints(
                    self.spring_grid, [list(p) for p in sp.stiffness_points], [list(d) for d in sp.stiffness_min]
                )
                self._qp = qp.StiffnessConstrainedSprings.for_grid(self.spring_grid, cons)
            con = self._qp.solve_design(design)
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
            d = self.robot.inverse_dynamics_derivatives(q, qd, qdd)
            u0 = d.u0
        else:
            u0 = self.robot.inverse_dynamics(q, qd, qdd)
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
        return res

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
        u0 = self.robot.inverse_dynamics(q, qd, qdd)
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

    def __call__(self, X: np.ndarray) -> float:
        return self.evaluate(X, gradient=True).C

    def jac(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X, gradient=True).grad
