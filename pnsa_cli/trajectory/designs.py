"""Designs of Schmit & Okada 2012, Table 2, with the λ sweep (Fig. 6) and the stiffness-constrained spring (Fig. 7).

Table 2: no spring (u = u0), optimal linear spring, optimal nonlinear spring; each on the initial
trajectory (springs optimal for it) and on its own co-optimised trajectory (Section 4.4, SLSQP on
C*(X), multi-start).  Reported per design: mean |u_i| = (1/T)∫|u_i| dt and the cost C (11) without
the curvature penalty, on a fine report grid.  The "linear" design is the λ -> ∞ limit (exact affine
least-squares spring, the paper used "λ_i big enough"); the "nonlinear" design uses λ_i = 0.2 by
default (the Fig. 6 value of the Fig. 5(a) spring).
Fig. 6: spring 1's profile on a fixed trajectory for several λ_1 (other λ_i unchanged).
Fig. 7: spring 1 with stiffness -dw_1/dq_1 >= 0.05 N m/rad at the waypoint angles p1-p4, on the
nonlinear design's optimal trajectory as in the paper; beyond the paper, the trajectory can be
co-optimised with the constrained spring (the bounds sit at stop-window angles, fixed by the task, so
the inner problem is the QP (63) at every X and the envelope-theorem gradient still holds).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from pnsa_cli.robot.model import Robot
from pnsa_cli.springs import cost as sc
from pnsa_cli.tolerances import (
    TRAJ_GAUSS_POINTS,
    TRAJ_PROFILE_POINTS,
    TRAJ_SQP_FTOL,
    TRAJ_SQP_MAXITER,
)
from pnsa_cli.trajectory.blas import single_blas_thread
from pnsa_cli.trajectory.cost import SpringOptions, TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import StopWindow, parameterize, peak_speed, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.optimize import OptimizationResult, multistart, optimize_trajectory

DESIGNS = ("none", "linear", "nonlinear")
TRAJECTORIES = ("initial", "optimal")


@dataclass(frozen=True)
class DesignResult:
    """One row-half of Table 2.

    design : "none" | "linear" | "nonlinear"; trajectory : "initial" | "optimal";
    X : node vector (35); Y : (n, 2(N+1)) spring parameters (25) [N m] ((n, 0) for no spring);
    t, q, qd, qdd, u0, w, u : report-grid samples (S,), (S, n) [s, rad, rad/s, rad/s², N m];
    mean_abs_u : (n,) [N m]; C11 : (11) without penalty [N² m² s]; C : optimised objective (60) [N² m² s];
    q_profile, w_profile, stiffness_profile : (n, P) spring angle grid [rad], torque w_i [N m] and
    stiffness -dw_i/dq_i [N m/rad] (zeros for no spring);
    converged : SLSQP success (True for the initial trajectory); message : solver message;
    start_names, final_costs, spread : multi-start labels, final C of each start [N² m² s], max - min;
    abandoned : starts given up because they could not reach the best one's cost (their final C is where they stopped);
    peak_speed : (n,) exact max_t |qd_i(t)| [rad/s] (hermite_traj.peak_speed), bounded by (3) on optimal rows.
    """

    design: str
    trajectory: str
    X: np.ndarray
    Y: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u0: np.ndarray
    w: np.ndarray
    u: np.ndarray
    mean_abs_u: np.ndarray
    C11: float
    C: float
    q_profile: np.ndarray
    w_profile: np.ndarray
    stiffness_profile: np.ndarray
    converged: bool
    message: str
    start_names: tuple[str, ...]
    final_costs: np.ndarray
    spread: float
    peak_speed: np.ndarray
    weights: np.ndarray | None = None  # (S,) quadrature weights of the report grid [s]: int f dt = weights @ f
    abandoned: int = 0
    # the objective the design minimised, without the penalty, in its own unit: C (11) [N^2 m^2 s] for effort, the
    # copper loss per cycle [J] for joule (`physical`); C above is the optimised (60) in that same unit
    objective: float | None = None


@dataclass(frozen=True)
class DesignComparison:
    """The six designs of Table 2.

    rows : tuple of (trajectory, design) in table order (initial none/linear/nonlinear, optimal ...);
    results : tuple of DesignResult in the same order; mean_abs_u : (6, n) [N m]; C11 : (6,) [N² m² s];
    q_min, q_max : spring ranges [rad]; n_spring : N; lam_nonlinear : (n,) λ of the nonlinear design;
    n_t : trajectory intervals; T : period [s]; n_gauss : Gauss points per interval of the optimisation grid;
    v_max : (n,) velocity limits of the optimised trajectories [rad/s] (inf: none), None when not imposed.
    """

    rows: tuple[tuple[str, str], ...]
    results: tuple[DesignResult, ...]
    mean_abs_u: np.ndarray
    C11: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    n_spring: int
    lam_nonlinear: np.ndarray
    n_t: int
    T: float
    n_gauss: int
    v_max: np.ndarray | None = None
    sprung: tuple[bool, ...] | None = None  # joints with a parallel spring (None: all)

    def get(self, trajectory: str, design: str) -> DesignResult:
        return self.results[self.rows.index((trajectory, design))]


def spring_options(design: str, q_min, q_max, n_spring: int, lam_nonlinear, sprung=None) -> SpringOptions | None:
    """SpringOptions of a Table 2 design (None for no spring); sprung (n,) bool: joints with a spring (None: all)."""
    sprung = None if sprung is None else tuple(bool(s) for s in sprung)
    if design == "none":
        return None
    if design == "linear":
        return SpringOptions(np.asarray(q_min, float), np.asarray(q_max, float), n_spring, kind="linear", sprung=sprung)
    if design == "nonlinear":
        return SpringOptions(
            np.asarray(q_min, float),
            np.asarray(q_max, float),
            n_spring,
            kind="nonlinear",
            lam=np.broadcast_to(np.asarray(lam_nonlinear, float), np.shape(q_min)).copy(),
            sprung=sprung,
        )
    raise ValueError(f"unknown design {design!r}; expected one of {DESIGNS}")


def spring_profiles(cost: TrajectoryCost, Y: np.ndarray, n_points: int = TRAJ_PROFILE_POINTS, q_range=None):
    """(q grid (n, P) [rad], w (n, P) [N m], stiffness -dw/dq (n, P) [N m/rad]) of the design's springs.

    A design without springs has w = 0 on the grid of q_range = (q_min, q_max) (n,), the spring ranges of the designs
    it is compared with (the URDF limits are infinite on a continuous joint: the grid was NaN there)."""
    if cost.springs is None:
        if q_range is None:
            raise ValueError("the profile grid of a design without springs needs the spring ranges (q_range)")
        qg = np.linspace(*(np.asarray(b, float) for b in q_range), n_points).T
        return qg, np.zeros_like(qg), np.zeros_like(qg)
    sg = cost.spring_grid
    qg = np.linspace(sg.q_min, sg.q_max, n_points)  # (P, n)
    w = sc.spring_torque(Y.ravel(), qg, sg, 0)
    k = -sc.spring_torque(Y.ravel(), qg, sg, 1)
    return qg.T, w.T, k.T


def _result(
    cost: TrajectoryCost,
    X,
    design,
    trajectory,
    converged=True,
    message="initial trajectory",
    start_names=(),
    final_costs=None,
    spread=0.0,
    abandoned=0,
    q_range=None,
) -> DesignResult:
    final_costs = np.zeros(0) if final_costs is None else final_costs
    rep = cost.report(X)
    qg, wg, kg = spring_profiles(cost, rep.Y, q_range=q_range)
    return DesignResult(
        design=design,
        trajectory=trajectory,
        X=np.asarray(X, float).copy(),
        Y=rep.Y,
        t=rep.t,
        q=rep.q,
        qd=rep.qd,
        qdd=rep.qdd,
        u0=rep.u0,
        w=rep.w,
        u=rep.u,
        mean_abs_u=rep.mean_abs_u,
        C11=rep.C11,
        C=rep.C,
        q_profile=qg,
        w_profile=wg,
        stiffness_profile=kg,
        converged=bool(converged),
        message=str(message),
        start_names=tuple(start_names),
        final_costs=np.asarray(final_costs, float),
        spread=float(spread),
        peak_speed=peak_speed(X, cost.n, cost.grid),
        weights=rep.weights,
        abandoned=int(abandoned),
        objective=rep.C11,
    )


@single_blas_thread
def compare_designs(
    robot: Robot,
    windows: list[StopWindow],
    T: float,
    q_min: np.ndarray,
    q_max: np.ndarray,
    *,
    n_t: int,
    n_spring: int,
    lam_nonlinear,
    n_gauss: int = TRAJ_GAUSS_POINTS,
    maxiter: int = TRAJ_SQP_MAXITER,
    ftol: float = TRAJ_SQP_FTOL,
    progress: Callable[[int, int], None] | None = None,
    periodic: bool = True,
    v_max: np.ndarray | None = None,
    method: str | None = None,
    sprung=None,
) -> DesignComparison:
    """Table 2: the three designs on the initial trajectory and co-optimised (multi-start SLSQP).

    q_min, q_max (n,) [rad] are the spring ranges, also used as the trajectory's joint ranges (3) so that
    every design's trajectory stays where its springs are defined (and every optimum can seed the others).
    v_max (n,) [rad/s], if given, bounds the joint speeds of the optimised trajectories (3); the initial
    trajectory is the task's and is reported as it is. method: the outer solver ("newton" or "slsqp", None =
    TRAJ_OUTER_METHOD), see optimize.optimize_trajectory. sprung (n,) bool: the joints that carry a parallel
    spring (None: all); the others have w = 0 in every design.
    """
    q_min, q_max = np.asarray(q_min, float), np.asarray(q_max, float)
    v_max = None if v_max is None else np.broadcast_to(np.asarray(v_max, float), (robot.n,)).copy()
    grid = time_grid(T, n_t, n_gauss)
    par = parameterize(robot.n, grid, windows, periodic=periodic)
    X0 = initial_trajectory(windows, grid, periodic=periodic)
    lam = np.broadcast_to(np.asarray(lam_nonlinear, float), (robot.n,)).copy()
    costs = {d: TrajectoryCost(robot, grid, spring_options(d, q_min, q_max, n_spring, lam, sprung)) for d in DESIGNS}
    ranges = {d: (q_min, q_max) for d in DESIGNS}
    # The no-spring design's cost does not involve the springs: so that its optimum does not depend on which joints
    # carry them (nor on their ranges, N or lambda), it starts only from the initial trajectory. Started from the
    # sprung designs' optima too, it reached the same optimum to rounding (final costs within 1e-13 relative on the
    # paper arm), and kept whichever start rounding favoured: its torques moved by up to 3e-7 relative with
    # robot.springs (issue 22). The sprung designs still start from each other's optima and the no-spring one's.
    seeds = {d: () if d == "none" else tuple(o for o in DESIGNS if o != d) for d in DESIGNS}
    ms = multistart(costs, par, X0, ranges, maxiter=maxiter, ftol=ftol, progress=progress, v_max=v_max, method=method,
                    seeds=seeds)
    rows, results = [], []
    for d in DESIGNS:
        rows.append(("initial", d))
        results.append(_result(costs[d], X0, d, "initial", q_range=(q_min, q_max)))
    for d in DESIGNS:
        m = ms[d]
        rows.append(("optimal", d))
        results.append(
            _result(
                costs[d],
                m.best.X,
                d,
                "optimal",
                m.best.converged,
                m.best.message,
                m.start_names,
                m.final_costs,
                m.spread,
                sum(r.abandoned for r in m.runs),
                q_range=(q_min, q_max),
            )
        )
    return DesignComparison(
        rows=tuple(rows),
        results=tuple(results),
        mean_abs_u=np.array([r.mean_abs_u for r in results]),
        C11=np.array([r.C11 for r in results]),
        q_min=q_min,
        q_max=q_max,
        n_spring=int(n_spring),
        lam_nonlinear=lam,
        n_t=int(n_t),
        T=float(T),
        n_gauss=int(n_gauss),
        v_max=v_max,
        sprung=None if sprung is None else tuple(bool(s) for s in sprung),
    )


GIVEN = "given"  # the trajectory label of designs on a trajectory the task gives (a recording): no outer loop


@single_blas_thread
def given_designs(
    robot,
    X: np.ndarray,
    T: float,
    q_min: np.ndarray,
    q_max: np.ndarray,
    *,
    n_t: int,
    n_spring: int,
    lam_nonlinear,
    n_gauss: int = TRAJ_GAUSS_POINTS,
    sprung=None,
    v_max: np.ndarray | None = None,
) -> DesignComparison:
    """Table 2's three designs (no, linear, nonlinear springs) on one trajectory X (35) that the task gives, e.g. a
    recorded motion fitted by trajectory/recorded.py: each spring is optimal for it ((44), or the affine least squares),
    and there is no outer loop. robot: a Robot, or a TaskDynamics (payloads, measured torques); v_max (n,): the
    velocity limits (3) the motion is judged against (it is not changed to meet them)."""
    q_min, q_max = np.asarray(q_min, float), np.asarray(q_max, float)
    grid = time_grid(T, n_t, n_gauss)
    lam = np.broadcast_to(np.asarray(lam_nonlinear, float), (robot.n,)).copy()
    results = tuple(
        _result(TrajectoryCost(robot, grid, spring_options(d, q_min, q_max, n_spring, lam, sprung)), X, d, GIVEN, message="the task's trajectory",
                q_range=(q_min, q_max))
        for d in DESIGNS
    )  # fmt: skip
    return DesignComparison(
        rows=tuple((GIVEN, d) for d in DESIGNS), results=results, mean_abs_u=np.array([r.mean_abs_u for r in results]),
        C11=np.array([r.C11 for r in results]), q_min=q_min, q_max=q_max, n_spring=int(n_spring), lam_nonlinear=lam, n_t=int(n_t),
        T=float(T), n_gauss=int(n_gauss), v_max=None if v_max is None else np.broadcast_to(np.asarray(v_max, float), (robot.n,)).copy(),
        sprung=None if sprung is None else tuple(bool(s) for s in sprung),
    )  # fmt: skip


def physical(comparison: DesignComparison, scale: np.ndarray) -> DesignComparison:
    """A comparison optimised on a scaled robot (Robot.scaled: joint i's torques times scale_i, the joule objective)
    in physical units again: torques, springs and stiffnesses divided by scale_i, C11 (11) recomputed from the
    physical u [N^2 m^2 s], mean |u| likewise; `objective` keeps what was minimised (the scaled C11, e.g. J), and C,
    final_costs and spread stay in the objective's unit."""
    s = np.asarray(scale, float)
    out = []
    for r in comparison.results:
        u0, w, u = r.u0 / s, r.w / s, r.u / s
        Y = r.Y / s[:, None] if np.size(r.Y) else r.Y
        C11 = 0.5 * float(r.weights @ np.sum(u * u, axis=1))
        out.append(replace(r, Y=Y, u0=u0, w=w, u=u, mean_abs_u=r.mean_abs_u / s, C11=C11, w_profile=r.w_profile / s[:, None],
                           stiffness_profile=r.stiffness_profile / s[:, None], objective=r.C11))  # fmt: skip
    return replace(comparison, results=tuple(out), mean_abs_u=np.array([r.mean_abs_u for r in out]),
                   C11=np.array([r.C11 for r in out]))  # fmt: skip


def design_cost(comparison: DesignComparison, robot: Robot, design: str = "nonlinear") -> TrajectoryCost:
    """The TrajectoryCost a comparison used for ``design`` (same grid, spring ranges, N, λ), e.g. to run
    lambda_sweep / constrained_spring on comparison.get("optimal", "nonlinear").X (Figs. 6, 7)."""
    grid = time_grid(comparison.T, comparison.n_t, comparison.n_gauss)
    return TrajectoryCost(
        robot,
        grid,
        spring_options(design, comparison.q_min, comparison.q_max, comparison.n_spring, comparison.lam_nonlinear, comparison.sprung),
    )


@dataclass(frozen=True)
class LambdaSweep:
    """Fig. 6: lambdas (L,) [s rad⁴] tried for spring ``joint``; q_profile (P,) [rad]; w_profile (L, P) [N m];
    stiffness_profile (L, P) [N m/rad]; C11 (L,) actuator cost on the fixed trajectory [N² m² s];
    curvature (L,) mean squared curvature (1/(N Δq))∫(w'')² dq of (47) [N² m² rad⁻⁴]."""

    joint: int
    lambdas: np.ndarray
    q_profile: np.ndarray
    w_profile: np.ndarray
    stiffness_profile: np.ndarray
    C11: np.ndarray
    curvature: np.ndarray


@single_blas_thread
def lambda_sweep(
    cost: TrajectoryCost, X: np.ndarray, lambdas, joint: int = 0, n_points: int = TRAJ_PROFILE_POINTS
) -> LambdaSweep:
    """Spring ``joint``'s optimal profile on the fixed trajectory X for each λ_joint (Fig. 6).

    ``cost`` must be a nonlinear design; its other λ_i are kept.  The trajectory is not re-optimised.
    """
    sp = cost.springs
    if sp is None or sp.kind != "nonlinear":
        raise ValueError("the λ sweep needs a nonlinear spring design")
    base = cost.evaluate(X, gradient=False)
    sg = cost.spring_grid
    terms = sc.spring_cost_terms(base.q, base.u0, base.weights, sg)
    lam0 = np.zeros(cost.n) if sp.lam is None else np.asarray(sp.lam, float)
    qg = np.linspace(sg.q_min[joint], sg.q_max[joint], n_points)
    Q = np.zeros((n_points, cost.n))
    Q[:, joint] = qg
    for i in range(cost.n):
        if i != joint:
            Q[:, i] = sg.q_min[i]
    W, Kp, C11, curv = [], [], [], []
    xg, wg = np.polynomial.legendre.leggauss(8)
    for lam_j in np.asarray(lambdas, float):
        lam = lam0.copy()
        lam[joint] = lam_j
        des = sc.optimal_springs(terms, lam, has_spring=sp.sprung)
        W.append(sc.spring_torque(des.Y, Q, sg, 0)[:, joint])
        Kp.append(-sc.spring_torque(des.Y, Q, sg, 1)[:, joint])
        C11.append(des.C_actuator)
        # (47) by Gauss quadrature on every spring interval (w'' is linear there)
        nodes = sg.nodes(joint)
        qq = (nodes[:-1, None] + 0.5 * sg.dq[joint] * (xg[None, :] + 1)).ravel()
        ww = np.tile(0.5 * sg.dq[joint] * wg, sg.n_intervals)
        QQ = np.tile(sg.q_min, (qq.size, 1))
        QQ[:, joint] = qq
        d2 = sc.spring_torque(des.Y, QQ, sg, 2)[:, joint]
        curv.append(float(ww @ d2**2) / (sg.n_intervals * sg.dq[joint]))
    return LambdaSweep(
        joint=joint,
        lambdas=np.asarray(lambdas, float),
        q_profile=qg,
        w_profile=np.array(W),
        stiffness_profile=np.array(Kp),
        C11=np.array(C11),
        curvature=np.array(curv),
    )


@dataclass(frozen=True)
class ConstrainedSpring:
    """Fig. 7: spring ``joint`` designed with -dw/dq >= k_min at ``points`` on the fixed trajectory X.

    points (m,) [rad]; k_min (m,) [N m/rad]; stiffness_at_points (m,) achieved [N m/rad];
    unconstrained_stiffness_at_points (m,) [N m/rad]; active (m,) bool (constraint holds with equality);
    q_profile (P,), w_profile (P,), stiffness_profile (P,) of the constrained spring; w_unconstrained (P,);
    C (60) constrained and C_unconstrained [N² m² s]; C11 (11) without the penalty and mean_abs_u (n,)
    [N m] of the constrained design on the fine report grid (as Table 2).
    """

    joint: int
    points: np.ndarray
    k_min: np.ndarray
    stiffness_at_points: np.ndarray
    unconstrained_stiffness_at_points: np.ndarray
    active: np.ndarray
    q_profile: np.ndarray
    w_profile: np.ndarray
    stiffness_profile: np.ndarray
    w_unconstrained: np.ndarray
    C: float
    C_unconstrained: float
    C11: float = float("nan")
    mean_abs_u: np.ndarray | None = None


def constrained_cost(cost: TrajectoryCost, points, k_min, joint: int = 0) -> TrajectoryCost:
    """The nonlinear design's cost with -dw_joint/dq >= k_min at ``points`` [rad] added (63)."""
    sp = cost.springs
    if sp is None or sp.kind != "nonlinear":
        raise ValueError("stiffness constraints need a nonlinear spring design")
    pts = np.atleast_1d(np.asarray(points, float))
    kmin = np.broadcast_to(np.asarray(k_min, float), pts.shape).copy()
    sp_pts = tuple(tuple(pts) if i == joint else () for i in range(cost.n))
    sp_min = tuple(tuple(kmin) if i == joint else () for i in range(cost.n))
    con_opts = SpringOptions(sp.q_min, sp.q_max, sp.n_intervals, "nonlinear", sp.lam, sp_pts, sp_min, sprung=sp.sprung)
    return TrajectoryCost(cost.robot if cost.dynamics is None else cost.dynamics, cost.grid, con_opts)


@single_blas_thread
def constrained_spring(
    cost: TrajectoryCost,
    X: np.ndarray,
    points,
    k_min,
    joint: int = 0,
    n_points: int = TRAJ_PROFILE_POINTS,
) -> ConstrainedSpring:
    """Re-design spring ``joint`` of a nonlinear design with stiffness lower bounds (63) on the fixed X (Fig. 7)."""
    con_cost = constrained_cost(cost, points, k_min, joint)
    pts = np.atleast_1d(np.asarray(points, float))
    kmin = np.broadcast_to(np.asarray(k_min, float), pts.shape).copy()
    rc = con_cost.evaluate(X, gradient=False)
    ru = cost.evaluate(X, gradient=False)
    sg = cost.spring_grid
    Qp = np.tile(sg.q_min, (pts.size, 1))
    Qp[:, joint] = pts
    k_c = -sc.spring_torque(rc.Y.ravel(), Qp, sg, 1)[:, joint]
    k_u = -sc.spring_torque(ru.Y.ravel(), Qp, sg, 1)[:, joint]
    qg, wg, kg = spring_profiles(con_cost, rc.Y, n_points)
    _, wu, _ = spring_profiles(cost, ru.Y, n_points)
    scale = max(1.0, float(np.max(np.abs(kmin))))
    rep = con_cost.report(X)
    return ConstrainedSpring(
        joint=joint,
        points=pts,
        k_min=kmin,
        stiffness_at_points=k_c,
        unconstrained_stiffness_at_points=k_u,
        active=np.abs(k_c - kmin) <= 1e-6 * scale,
        q_profile=qg[joint],
        w_profile=wg[joint],
        stiffness_profile=kg[joint],
        w_unconstrained=wu[joint],
        C=rc.C,
        C_unconstrained=ru.C,
        C11=rep.C11,
        mean_abs_u=rep.mean_abs_u,
    )


@single_blas_thread
def cooptimised_constrained_spring(
    comparison: DesignComparison,
    robot: Robot,
    windows: list[StopWindow],
    points,
    k_min,
    joint: int = 0,
    periodic: bool = True,
    maxiter: int = TRAJ_SQP_MAXITER,
    ftol: float = TRAJ_SQP_FTOL,
    progress: Callable[[int, int], None] | None = None,
    method: str | None = None,
    report: tuple[DesignComparison, Robot] | None = None,
) -> tuple[ConstrainedSpring, OptimizationResult]:
    """Fig. 7 with the trajectory co-optimised: minimise C*(X) with the stiffness bounds in the inner QP.

    Starts from the unconstrained nonlinear optimum (feasible: same windows, ranges and speed limits)
    and keeps the comparison's joint ranges and velocity limits (3). Returns the constrained spring on
    the new trajectory (its C_unconstrained is the unconstrained spring's cost on that same trajectory)
    and the SQP result. report: (comparison, robot) the returned spring is evaluated with on the optimised trajectory
    (the physical ones when the optimisation ran on a scaled robot; k_min is then the optimisation's, scaled).
    """
    cost = design_cost(comparison, robot, "nonlinear")
    con_cost = constrained_cost(cost, points, k_min, joint)
    par = parameterize(robot.n, cost.grid, windows, periodic=periodic)
    X0 = comparison.get("optimal", "nonlinear").X
    opt = optimize_trajectory(
        con_cost, par, X0, comparison.q_min, comparison.q_max, maxiter=maxiter, ftol=ftol, progress=progress, v_max=comparison.v_max,
        method=method,
    )
    if report is not None:
        cost = design_cost(report[0], report[1], "nonlinear")
        k_min = k_min / (1.0 if robot.torque_scale is None else float(robot.torque_scale[joint]))
    return constrained_spring(cost, opt.X, points, k_min, joint), opt
