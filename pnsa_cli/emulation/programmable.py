"""A programmable spring: the PNSA's slider moved in time, q_m(t), beyond anything a spool can do.

A spool (Schmit & Okada 2012, Section 6) or a fixed slider schedule q_m(q_j) (schedule.py) gives a
conservative spring of the joint angle alone. With q_m a free function of time the PNSA's joint torque
tau_j(q_j(t), q_m(t)) can differ between the passes of a cycle through the same angle; the slider then
pays with electrical energy. The slider law minimises

    J = (1/2) int_0^T (u0 - tau_j(q(t), q_m(t)))^2 dt  +  mu * E_s,                  Schmit & Okada (11), (13)
    E_s = int_0^T [ softplus_beta(P) / eta + c_h F_m^2 ] dt,   P = F_m L0 dq_m/dt,   Braun 2018 (20), (21), C.8

over one period, with u0 the no-spring torque (12). mu [N m s] converts the slider's electrical
energy [J = N m] into the unit of C [N^2 m^2 s]; mu = k_t^2 / (2 R) of the joint motor (energy.JointDrive)
weighs one joule of slider energy against one joule of the joint motor's copper loss. softplus_beta(P)
= log(1 + exp(beta P)) / beta is a smooth positive part (exact as beta -> inf; it exceeds max(P, 0) by at
most log(2) / beta, so E_s by at most T log(2) / (beta eta)); beta = EMU_SOFTPLUS_SHARPNESS / P_ref
[1/W], P_ref the peak slider power of the starting law. The exact positive-part energy is reported
by evaluating the result (energy.evaluate_task).

Parametrisation: q_m(t) = q_m^s(t) + delta(t), with q_m^s the starting law (the fixed-spring
schedule run along the task, energy.schedule_task) and delta a periodic cubic Hermite function over
[t_0, t_0 + T] (Schmit & Okada (30)-(33), springs/hermite.py, node N_t + 1 tied to node 1). delta = 0
is the starting law exactly, so the optimum's J is at most the emulation's; with mu = 0 and a schedule
that meets w everywhere, at most the passive spring's C (up to the schedule's 1e-7 torque tolerance).
The bounds q_m_min <= q_m(t) <= q_m_max are linear in delta and imposed at every sample of the time law
(the dense set; between samples a violation is bounded by the curvature of q_m over one sample step),
by constraint generation: SLSQP gets the rows of the samples near a bound and a few per interval, and
the rows of every sample its solution violates or brings near a bound are added until none is
violated (EMU_BOUND_ROUNDS at most). An optional slider speed bound L0 |dq_m/dt| <= v_max (the drive's
speed) is linear in delta too (Phi' rows) and imposed the same way.
The gradient is exact for the map it is run on (chain rule through df_a/dq_m, dF_m/dq_m, F_m of the
spline or the exact map): dJ/d delta = Phi^T dJ/dq_m + Phi'^T dJ/d(dq_m/dt). `programmable_cost` also
returns dJ/dq_j and dJ/du0 per sample at a fixed slider law, for a later co-optimisation with the
trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit

from pnsa_cli import tolerances as tol
from pnsa_cli.emulation.energy import JointDrive, TaskEvaluation, TimeLaw, evaluate_task
from pnsa_cli.emulation.maps import PointMap, SliderDrive, Transmission, require_converged
from pnsa_cli.springs.hermite import hermite_basis


@dataclass(frozen=True)
class ProgrammableCost:
    """J [N^2 m^2 s] = C11 + weight * slider_energy_smooth, with C11 (11) [N^2 m^2 s] and the smoothed
    slider energy [J]; gradients of J per sample with respect to q_m [N^2 m^2 s], dq_m/dt [N^2 m^2 s^2],
    q_j [N^2 m^2 s / rad] and u0 [N m s] (quadrature weights included); state: the map's warm starts."""

    value: float
    C11: float
    slider_energy_smooth: float
    grad_q_m: np.ndarray
    grad_q_m_dot: np.ndarray
    grad_q_j: np.ndarray
    grad_u0: np.ndarray
    state: np.ndarray


def softplus(P, beta: float):
    """Smooth positive part log(1 + exp(beta P)) / beta [W] of P [W], beta [1/W]."""
    return np.logaddexp(0.0, beta * np.asarray(P, float)) / beta


def programmable_cost(pm: PointMap, law: TimeLaw, transmission: Transmission, slider: SliderDrive, q_m, q_m_dot,
                      weight: float, beta: float, state=None) -> ProgrammableCost:
    """The cost J of the module docstring for slider samples q_m [1], dq_m/dt [1/s] on the map `pm`.

    weight: mu [N m s] on the slider energy; beta [1/W]: softplus sharpness.
    """
    if not np.isfinite(weight) or weight < 0.0:
        raise ValueError(f"slider energy weight must be >= 0 N m s, got {weight!r}")
    if not np.isfinite(beta) or beta <= 0.0:
        raise ValueError(f"softplus sharpness must be > 0 1/W, got {beta!r}")
    tr, wq = transmission, law.weights
    q_m, q_m_dot = np.asarray(q_m, float), np.asarray(q_m_dot, float)
    q = tr.pnsa_angle(law.q_j)
    p = pm.evaluate(q, q_m, state)
    require_converged(p, q, q_m, "evaluating the programmable-spring cost")
    # (13), (11)
    e = law.u0 - tr.joint_torque(p.f_a)
    C = 0.5 * float(wq @ e**2)
    L0, eta, c_h = slider.L0, slider.efficiency, slider.hold_loss
    P = p.F_m * L0 * q_m_dot
    S = float(wq @ (softplus(P, beta) / eta + c_h * p.F_m**2))
    dS_dP = wq * expit(beta * P) / eta
    g_qm = -wq * e * tr.n_t * p.df_dq_m + weight * (dS_dP * L0 * q_m_dot * p.dF_dq_m + wq * 2.0 * c_h * p.F_m * p.dF_dq_m)
    g_qmd = weight * dS_dP * p.F_m * L0
    # q = n_t (q_j - q_j0): every q-partial carries one n_t
    g_qj = tr.n_t * (-wq * e * tr.n_t * p.df_dq + weight * (dS_dP * L0 * q_m_dot * p.dF_dq + wq * 2.0 * c_h * p.F_m * p.dF_dq))
    return ProgrammableCost(value=C + weight * S, C11=C, slider_energy_smooth=S, grad_q_m=g_qm, grad_q_m_dot=g_qmd,
                            grad_q_j=g_qj, grad_u0=wq * e, state=p.state)


def feasible_fraction(A: np.ndarray, b: np.ndarray, x0: np.ndarray, x: np.ndarray, atol) -> float:
    """Largest alpha in [0, 1] with A (x0 + alpha (x - x0)) <= b + atol on every row x0 meets.

    The rows are linear, so their feasible set is convex: from a start x0 that meets them, the segment towards
    an x that breaks some stays inside up to the first row it crosses. Rows x0 itself breaks (a start beyond a
    speed bound) cannot be mended by the step and are left out."""
    A = np.asarray(A, float)
    x0, x = np.asarray(x0, float), np.asarray(x, float)
    atol = np.broadcast_to(np.asarray(atol, float), np.shape(b))
    slack = np.asarray(b, float) - A @ x0
    rate = A @ (x - x0)
    binding = (slack >= -atol) & (rate > 0)
    if not binding.any():
        return 1.0
    return float(np.clip(np.min((np.maximum(slack[binding], 0.0) + atol[binding]) / rate[binding]), 0.0, 1.0))


def periodic_hermite_basis(t, t0: float, period: float, n_intervals: int, derivative: int = 0) -> np.ndarray:
    """Rows of a periodic cubic Hermite function of time (Schmit & Okada (31)-(33) with node N_t + 1 = node 1).

    Parameters: t [s] in [t0, t0 + T]; period T [s]; n_intervals N_t. Returns (n, 2 N_t): weights of
    [x_1, v_1 dt, ..., x_Nt, v_Nt dt] for the value (derivative 0) or the time derivative (1, per s).
    """
    B = hermite_basis(np.asarray(t, float) - t0, 0.0, period, n_intervals, derivative)
    n2 = 2 * n_intervals
    B[:, 0:2] += B[:, n2 : n2 + 2]
    return B[:, :n2]


@dataclass(frozen=True)
class ProgrammableResult:
    """The optimised slider law and how it compares with its start (SI).

    t [s], q_m [1], q_m_dot [1/s]: the optimised law at the time law's samples; delta: its periodic
    Hermite correction parameters (2 N_t) over the starting law, n_intervals N_t, on [t0, t0 + period] [s];
    weight mu [N m s];
    beta [1/W]; start_cost, final_cost [N^2 m^2 s]: J on the optimisation map (final <= start);
    start_C11, final_C11 [N^2 m^2 s]; start_slider_energy_smooth, final_slider_energy_smooth [J];
    success, message, iterations, evaluations: SLSQP's (iterations summed over the constraint rounds);
    bound_violation [1]: largest excursion of q_m^s + delta beyond the slider range at any sample
    (<= EMU_BOUND_FEAS_TOL: where SLSQP stops beyond the bounds, the law returned is its largest step back inside them
    from the start, feasible_fraction, never a clip that would leave dq_m/dt inconsistent); evaluation: the optimum on
    the optimisation map;
    exact: the optimum on the exact map (None if none was given): its summary has the exact
    positive-part slider energy.
    """

    t: np.ndarray
    q_m: np.ndarray
    q_m_dot: np.ndarray
    delta: np.ndarray
    n_intervals: int
    t0: float
    period: float
    weight: float
    beta: float
    start_cost: float
    final_cost: float
    start_C11: float
    final_C11: float
    start_slider_energy_smooth: float
    final_slider_energy_smooth: float
    success: bool
    message: str
    iterations: int
    evaluations: int
    bound_violation: float
    evaluation: TaskEvaluation
    exact: TaskEvaluation | None


def optimise_programmable(
    law: TimeLaw,
    pm: PointMap,
    start: TaskEvaluation,
    transmission: Transmission,
    slider: SliderDrive,
    joint: JointDrive,
    weight: float = 0.0,
    n_intervals: int = tol.EMU_PROGRAM_INTERVALS,
    sharpness: float = tol.EMU_SOFTPLUS_SHARPNESS,
    exact: PointMap | None = None,
    max_speed: float | None = None,
) -> ProgrammableResult:
    """Optimise q_m(t) = q_m^s(t) + delta(t) for J (module docstring) from the starting law `start`.

    Parameters
    ----------
    law : the task's time law (samples and quadrature weights of one period).
    pm : the map the optimisation runs on (maps.SplineMap for speed, or the exact map).
    start : the starting law along `law` (energy.schedule_task of the fixed-spring schedule).
    transmission, slider, joint : as elsewhere in the package.
    weight : mu [N m s] on the slider's electrical energy (0: actuator effort only).
    n_intervals : periodic Hermite intervals N_t of delta over the period.
    sharpness : beta P_ref of the softplus (dimensionless).
    exact : optional exact map the optimum is evaluated on afterwards.
    max_speed : optional slider speed bound [m/s]: L0 |dq_m/dt| <= max_speed at every sample (linear in
        delta, imposed like the position bounds). A start that exceeds it may be handed back improved in
        cost but still beyond it (success False, the excess in the message).
    """
    if start.t.shape != law.t.shape or not np.allclose(start.t, law.t):
        raise ValueError("the starting law must be sampled at the time law's samples")
    tr = transmission
    Phi = periodic_hermite_basis(law.t, float(law.t[0]), law.period, n_intervals)
    dPhi = periodic_hermite_basis(law.t, float(law.t[0]), law.period, n_intervals, derivative=1)
    base, base_dot = start.q_m, start.q_m_dot
    F_ref = float(np.max(np.abs(start.F_m)))
    P_ref = max(float(np.max(np.abs(start.slider_power))), F_ref * slider.L0 * (slider.q_m_max - slider.q_m_min) / law.period)
    beta = sharpness / max(P_ref, np.finfo(float).tiny)
    state = {"s": start.state if start.state.shape[0] else None}

    def cost(delta) -> ProgrammableCost:
        # SLSQP's iterates satisfy the linear bounds up to rounding; the clip keeps a map that refuses
        # q_m outside its range (the exact leaf solver) away from such rounding
        qm = np.clip(base + Phi @ delta, slider.q_m_min, slider.q_m_max)
        c = programmable_cost(pm, law, tr, slider, qm, base_dot + dPhi @ delta, weight, beta, state["s"])
        if c.state.shape[0]:
            state["s"] = c.state
        return c

    x0 = np.zeros(Phi.shape[1])
    c0 = cost(x0)
    scale = max(c0.value, np.finfo(float).tiny)
    n_eval = [0]

    def fun(x):
        n_eval[0] += 1
        c = cost(x)
        return c.value / scale, (Phi.T @ c.grad_q_m + dPhi.T @ c.grad_q_m_dot) / scale

    # bounds at every sample, by constraint generation: SLSQP's work grows with the number of rows, and
    # most samples are far from a bound; start with the samples near one and a few per interval, add
    # every sample the solution violates, and solve again from there. Rows: A x <= b, position bounds
    # first (Phi), then the speed bound (dPhi) when one is given.
    lo, hi = slider.q_m_min, slider.q_m_max
    A_all, b_all, span = [Phi, -Phi], [hi - base, base - lo], [hi - lo, hi - lo]
    if max_speed is not None:
        v = float(max_speed) / slider.L0  # [1/s]
        A_all += [dPhi, -dPhi]
        b_all += [v - base_dot, v + base_dot]
        span += [2.0 * v, 2.0 * v]
    A_all, b_all = np.vstack(A_all), np.concatenate(b_all)
    margin = tol.EMU_BOUND_MARGIN * np.repeat(span, law.t.size)
    rows = b_all <= margin
    every = np.zeros(law.t.size, bool)
    every[:: max(1, law.t.size // (tol.EMU_BOUND_ROWS_PER_INTERVAL * int(n_intervals)))] = True
    rows |= np.tile(every, len(span))
    x, nit = x0, 0
    for _ in range(tol.EMU_BOUND_ROUNDS):
        A, b = A_all[rows], b_all[rows]
        cons = {"type": "ineq", "fun": lambda x, A=A, b=b: b - A @ x, "jac": lambda x, A=A: -A}
        res = minimize(fun, x, jac=True, method="SLSQP", constraints=[cons],
                       options={"ftol": tol.EMU_SQP_FTOL, "maxiter": tol.EMU_SQP_MAXITER})
        x, nit = np.asarray(res.x, float), nit + int(getattr(res, "nit", 0))
        slack = b_all - A_all @ x
        viol = (slack < -tol.EMU_BOUND_ATOL * np.maximum(1.0, np.repeat(span, law.t.size))) & ~rows
        if not np.any(viol):
            break
        # with the violated rows come those the solution brings near a bound: the next solve moves there
        rows |= viol | (slack <= margin)
    def excess(x) -> tuple[float, float]:
        """(largest excursion beyond the slider range [1], largest speed beyond max_speed [m/s]) of base + Phi x."""
        out = float(max(np.max(base + Phi @ x - hi), np.max(lo - base - Phi @ x), 0.0))
        fast = 0.0 if max_speed is None else float(max(np.max(slider.L0 * np.abs(base_dot + dPhi @ x)) - max_speed, 0.0))
        return out, fast

    violation, speed_excess = excess(x)
    success, message = bool(res.success), str(res.message)
    if violation > tol.EMU_BOUND_FEAS_TOL or (max_speed is not None and speed_excess > tol.EMU_BOUND_FEAS_TOL * float(max_speed)):
        # SLSQP stopped outside the bounds. Clipping q_m into the range afterwards would leave dq_m/dt as it was and
        # put a spike where the clip acts; the bounds are linear in delta, so the segment from the start (inside
        # them) towards x stays inside up to the last point that meets every row: hand that back
        alpha = feasible_fraction(A_all, b_all, x0, x, tol.EMU_BOUND_ATOL * np.maximum(1.0, np.repeat(span, law.t.size)))
        broken = (f"slider range by {violation:.3g}" if violation > tol.EMU_BOUND_FEAS_TOL else
                  f"slider speed by {speed_excess:.3g} m/s")  # fmt: skip
        x = alpha * x
        success, message = False, (f"SLSQP stopped ({message}) beyond the {broken}; the law is its largest step back inside "
                                   f"the bounds ({alpha:.3g} of the way from the starting law)")  # fmt: skip
        violation, speed_excess = excess(x)
    c1 = cost(x)
    start_speed_ok = max_speed is None or float(np.max(slider.L0 * np.abs(base_dot))) <= max_speed
    if not c1.value <= c0.value and start_speed_ok:
        # never hand back a law worse than the start (the start is feasible and its cost is known)
        x, c1, success, message = x0, c0, False, f"no descent from the starting law ({message})"
    q_m = np.clip(base + Phi @ x, slider.q_m_min, slider.q_m_max)
    q_m_dot = base_dot + dPhi @ x
    ev = evaluate_task(law, q_m, q_m_dot, pm, tr, slider, joint, state=state["s"])
    ex = None
    if exact is not None:
        warm = start.state if start.state.shape[0] == 4 else None
        ex = evaluate_task(law, q_m, q_m_dot, exact, tr, slider, joint, state=warm)
    return ProgrammableResult(
        t=law.t, q_m=q_m, q_m_dot=q_m_dot, delta=x, n_intervals=int(n_intervals), t0=float(law.t[0]), period=float(law.period),
        weight=float(weight), beta=float(beta),
        start_cost=c0.value, final_cost=c1.value, start_C11=c0.C11, final_C11=c1.C11,
        start_slider_energy_smooth=c0.slider_energy_smooth, final_slider_energy_smooth=c1.slider_energy_smooth,
        success=success, message=message, iterations=nit, evaluations=n_eval[0], bound_violation=violation,
        evaluation=ev, exact=ex,
    )


def programmable_law(result: ProgrammableResult, start: TaskEvaluation, slider: SliderDrive) -> tuple[np.ndarray, np.ndarray]:
    """The optimised law q_m [1], dq_m/dt [1/s] at the samples of another run `start` of the same starting
    law (e.g. optimise on a coarse time law, report on the fine one): q_m^s + delta at start.t."""
    Phi = periodic_hermite_basis(start.t, result.t0, result.period, result.n_intervals)
    dPhi = periodic_hermite_basis(start.t, result.t0, result.period, result.n_intervals, derivative=1)
    q_m = np.clip(start.q_m + Phi @ result.delta, slider.q_m_min, slider.q_m_max)
    return q_m, start.q_m_dot + dPhi @ result.delta
