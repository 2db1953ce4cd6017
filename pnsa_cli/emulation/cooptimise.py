"""The PNSA's slider law q_m(t) and the robot's trajectory optimised together (issue 15, `co_optimise`).

programmable.py optimises q_m(t) on a fixed trajectory. Here the trajectory X (Schmit & Okada (32), free
coordinates z of the stop windows' affine elimination) moves too, so the task can be done in a way the
programmable spring serves better. The objective is the co-design's (60) over the whole robot, with the
emulated joint e's passive spring replaced by the PNSA:

    J(X, delta) = sum_{i != e} [ (1/2) int (u0_i - w_i*(X)(q_i))^2 dt + penalty_i ]           (11), (13), (60)
                + (1/2) int (u0_e - tau_j(q_e(t), q_m(t)))^2 dt  +  mu E_s                   programmable.py

with the other joints' springs w_i* the closed-form optimum at X (their inner problem, (27)-(29); by the
envelope theorem their share of dJ/dX is the co-design's own gradient (61)-(64)), and q_m(t) = q_m^s(t) +
delta(t): q_m^s a fixed function of time (the fixed-spring schedule run along the starting trajectory) and
delta periodic cubic Hermite (Schmit & Okada (30)-(33)). The cost is evaluated on the co-design's quadrature
grid (its Gauss samples and weights). The emulated joint's part and its gradient come from
programmable_cost (dJ/dq_j, dJ/du0, dJ/dq_m, dJ/d(dq_m/dt) per sample); dJ/dX takes dJ/du0 through the
RNEA derivatives du0_e/d(q, qd, qdd) of every joint (the robot's coupling) and dJ/dq_j through the Hermite
rows (30)-(33).

Constraints, all linear in (z, delta): the co-design's joint ranges and velocity limits (3) on Bernstein
control points (optimize.trajectory_constraints, so they hold at every t), joint e inside the PNSA angles
the torque map covers (same form), and the slider range q_m_min <= q_m <= q_m_max (and optionally
L0 |dq_m/dt| <= v_max) at a dense set of samples (the stage gives the co-design's report grid, the samples
every row is judged on; the cost grid's Gauss samples alone let the law overshoot between them), by
constraint generation. SLSQP keeps linear constraints along its steps, so a feasible start stays on the
map. The start (X0, delta0) is the co-design's trajectory with the fixed-trajectory optimum; the result is
never worse than it (J on the cost grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from pnsa_cli import tolerances as tol
from pnsa_cli.emulation.energy import TimeLaw
from pnsa_cli.emulation.maps import PointMap, SliderDrive, Transmission
from pnsa_cli.emulation.programmable import feasible_fraction, periodic_hermite_basis, programmable_cost
from pnsa_cli.trajectory.blas import single_blas_thread
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import Parameterization


@dataclass(frozen=True)
class SliderLaw:
    """q_m(t) = base(t) + Phi(t) delta on given samples: base [1], base_dot [1/s] at the samples, and the
    periodic Hermite delta's layout (n_intervals N_t, t0 [s], period [s]) shared with programmable.py."""

    base: np.ndarray
    base_dot: np.ndarray
    n_intervals: int
    t0: float
    period: float

    def rows(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, dPhi/dt) of delta at samples t [s]."""
        return (periodic_hermite_basis(t, self.t0, self.period, self.n_intervals),
                periodic_hermite_basis(t, self.t0, self.period, self.n_intervals, derivative=1))  # fmt: skip


@dataclass(frozen=True)
class RobotProgrammableCost:
    """J [N^2 m^2 s] at (X, delta): value; C_others [N^2 m^2 s] the other joints' share (with their
    curvature penalties); joint [N^2 m^2 s] the emulated joint's C11 (11) + mu E_s; C11_joint its C11 alone;
    grad_X (n_X,), grad_delta (2 N_t,); the law at the samples: law (TimeLaw of joint e), q_m [1], q_m_dot [1/s]."""

    value: float
    C_others: float
    joint: float
    C11_joint: float
    grad_X: np.ndarray
    grad_delta: np.ndarray
    law: TimeLaw
    q_m: np.ndarray
    q_m_dot: np.ndarray


def _joint_term(d, grid, e: int, n: int, g_u0: np.ndarray, g_q: np.ndarray | None) -> np.ndarray:
    """dX of sum_s [g_u0(s) u0_e(s) + g_q(s) q_e(s)] (per-sample weights already in g_u0, g_q): the RNEA
    derivatives carry u0_e to every joint's q, qd, qdd; the Hermite rows carry those to X (joint-major)."""
    blocks = []
    for j in range(n):
        a = g_u0 * d.du0_dq[:, e, j] + (g_q if (g_q is not None and j == e) else 0.0)
        blocks.append(grid.phi.T @ a + grid.dphi.T @ (g_u0 * d.du0_dqd[:, e, j]) + grid.ddphi.T @ (g_u0 * d.du0_dqdd[:, e, j]))
    return np.concatenate(blocks)


def robot_programmable_cost(cost: TrajectoryCost, X, joint: int, law_q_m: SliderLaw, delta, pm: PointMap,
                            transmission: Transmission, slider: SliderDrive, weight: float, beta: float,
                            state=None) -> RobotProgrammableCost:
    """J and its exact gradient (module docstring). `cost` must leave joint `joint` (0-based) unsprung: its
    TrajectoryCost share is then (1/2) int u0_e^2, which is replaced by the PNSA's."""
    sp = cost.springs
    if sp is not None and sp.has_spring(joint):
        raise ValueError(f"joint {joint + 1} carries a passive spring in the trajectory cost; the PNSA replaces it")
    res = cost.evaluate(X, gradient=True)
    d = cost.inverse_dynamics_derivatives(X)
    g, e = cost.grid, joint
    wts = g.weights
    law = TimeLaw(g.t, res.q[:, e], res.qd[:, e], res.u0[:, e], wts, g.T)
    Phi, dPhi = law_q_m.rows(g.t)
    delta = np.asarray(delta, float)
    q_m = np.clip(law_q_m.base + Phi @ delta, slider.q_m_min, slider.q_m_max)
    q_m_dot = law_q_m.base_dot + dPhi @ delta
    c = programmable_cost(pm, law, transmission, slider, q_m, q_m_dot, weight, beta, state)
    own = 0.5 * float(wts @ res.u0[:, e] ** 2)  # joint e's share of res.C: w_e = 0 there
    n = cost.n
    grad_X = res.grad - _joint_term(d, g, e, n, wts * res.u0[:, e], None) + _joint_term(d, g, e, n, c.grad_u0, c.grad_q_j)
    grad_delta = Phi.T @ c.grad_q_m + dPhi.T @ c.grad_q_m_dot
    return RobotProgrammableCost(value=res.C - own + c.value, C_others=res.C - own, joint=c.value, C11_joint=c.C11,
                                 grad_X=grad_X, grad_delta=grad_delta, law=law, q_m=q_m, q_m_dot=q_m_dot)  # fmt: skip


@dataclass(frozen=True)
class CoOptimised:
    """The co-optimised trajectory X and slider correction delta; J at the start and at the end [N^2 m^2 s]
    (final <= start), the end's RobotProgrammableCost (`final`), SLSQP's success, message and iterations, and
    the largest violation of the linear constraints [rad, rad/s or 1] at the end."""

    X: np.ndarray
    delta: np.ndarray
    start_value: float
    final_value: float
    final: RobotProgrammableCost
    success: bool
    message: str
    iterations: int
    violation: float


def _slider_rows(law: SliderLaw, t, lo: float, hi: float, v: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows R delta + r >= 0 of the slider range (and |dq_m/dt| <= v [1/s]) at samples t, where law.base is sampled,
    and each row's span (hi - lo, or 2 v) for the margins."""
    Phi, dPhi = law.rows(t)
    R, r, span = [-Phi, Phi], [hi - law.base, law.base - lo], [hi - lo, hi - lo]
    if v is not None:
        R += [-dPhi, dPhi]
        r += [v - law.base_dot, v + law.base_dot]
        span += [2.0 * v, 2.0 * v]
    return np.vstack(R), np.concatenate(r), np.repeat(span, np.size(t))


@single_blas_thread
def co_optimise(cost: TrajectoryCost, par: Parameterization, X0, A: np.ndarray, b: np.ndarray, joint: int,
                law_q_m: SliderLaw, delta0, pm: PointMap, transmission: Transmission, slider: SliderDrive,
                weight: float, beta: float, max_speed: float | None, maxiter: int, ftol: float,
                bounds_t=None, bounds_law: SliderLaw | None = None) -> CoOptimised:
    """Minimise J over (z, delta) from (X0, delta0).

    A z + b >= 0: the trajectory's linear inequalities (ranges, velocity limits, joint e on the map). The slider
    range (and the speed bound max_speed [m/s], if given) is imposed at the samples bounds_t [s] of bounds_law (the
    same q_m^s sampled there; default: the cost grid's samples and law_q_m): a dense set, by constraint generation
    as in programmable.py (a few samples per interval of the law, then every row a solution violates, at most
    EMU_BOUND_ROUNDS solves). law_q_m.base, base_dot are sampled at cost.grid.t.
    """
    z0 = par.z_of(np.asarray(X0, float))
    delta0 = np.asarray(delta0, float)
    nz, nd = z0.size, delta0.size
    if bounds_t is None:
        bounds_t, bounds_law = cost.grid.t, law_q_m
    bounds_t = np.asarray(bounds_t, float)
    v = None if max_speed is None else float(max_speed) / slider.L0
    R, r, span = _slider_rows(bounds_law, bounds_t, slider.q_m_min, slider.q_m_max, v)
    R = np.hstack([np.zeros((R.shape[0], nz)), R])  # on x = [z, delta]
    Gt = np.hstack([A, np.zeros((A.shape[0], nd))])
    state = {"s": None}

    def at(x) -> RobotProgrammableCost:
        return robot_programmable_cost(cost, par.X_of(x[:nz]), joint, law_q_m, x[nz:], pm, transmission, slider,
                                       weight, beta, state["s"])  # fmt: skip

    x0 = np.concatenate([z0, delta0])
    c0 = at(x0)
    scale = max(c0.value, np.finfo(float).tiny)

    def fun(x):
        c = at(x)
        return c.value / scale, np.concatenate([par.E.T @ c.grad_X, c.grad_delta]) / scale

    # a few samples per interval of the law to start with (each a row per bound), then the rows a solution
    # violates: SLSQP's work grows with its rows, and a law that rides a bound would bring thousands near it
    every = np.zeros(bounds_t.size, bool)
    every[:: max(1, bounds_t.size // (tol.EMU_BOUND_ROWS_PER_INTERVAL * int(law_q_m.n_intervals)))] = True
    rows = np.tile(every, R.shape[0] // bounds_t.size)
    x, nit, res = x0, 0, None
    for _ in range(tol.EMU_BOUND_ROUNDS):
        G, h = np.vstack([Gt, R[rows]]), np.concatenate([b, r[rows]])
        res = minimize(fun, x, jac=True, method="SLSQP", constraints=[{"type": "ineq", "fun": lambda x, G=G, h=h: G @ x + h,
                       "jac": lambda x, G=G: G}], options={"maxiter": int(maxiter), "ftol": float(ftol)})  # fmt: skip
        x, nit = np.asarray(res.x, float), nit + int(getattr(res, "nit", 0))
        slack = R @ x + r
        viol = (slack < -tol.EMU_BOUND_ATOL * np.maximum(1.0, span)) & ~rows
        if not np.any(viol):
            break
        rows |= viol

    def violation(x) -> float:
        return float(max(np.max(-(Gt @ x + b), initial=0.0), np.max(-(R @ x + r), initial=0.0), 0.0))

    success, message = bool(res.success), str(res.message)
    if violation(x) > tol.EMU_BOUND_FEAS_TOL:
        # stopped outside the linear constraints: step back along the segment from the feasible start, never clip
        # (a clipped q_m with an unclipped dq_m/dt is a spike no slider can follow)
        G_all, h_all = np.vstack([Gt, R]), np.concatenate([b, r])
        alpha = feasible_fraction(-G_all, h_all, x0, x, tol.EMU_BOUND_ATOL * np.maximum(1.0, np.concatenate([np.ones(b.size), span])))
        broke = violation(x)
        x = x0 + alpha * (x - x0)
        success, message = False, (f"SLSQP stopped ({message}) with the constraints broken by {broke:.3g}; the design is its "
                                   f"largest step back inside them ({alpha:.3g} of the way from the start)")  # fmt: skip
    c1 = at(x)
    if not c1.value <= c0.value:  # never hand back a design worse than the start (it is feasible and known)
        x, c1, success, message = x0, c0, False, f"no descent from the fixed-trajectory optimum ({message})"
    return CoOptimised(X=par.X_of(x[:nz]), delta=x[nz:], start_value=c0.value, final_value=c1.value, final=c1,
                       success=success, message=message, iterations=nit, violation=violation(x))  # fmt: skip
