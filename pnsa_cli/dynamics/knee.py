"""Knee joint driven by a PNSA torque map: the stance (stabilisation) and swing tasks of Section V.

Braun, Chalvet & Dahiya 2018, Section V (Figs. 7 and 8). The paper gives neither loads, inertias nor
slider speeds; they are inputs (`StanceParams`, `SwingParams`) with defaults stated below. The joint
obeys J q'' + b q' = f_a(q, q_m(t)) + tau_load(q) with the slider following a prescribed smooth profile
(`SliderProfile`, quintic C2 ramps): the ball-screw position loop is assumed much faster than the joint.

Stance (V-A, inverted pendulum): a mass m at distance l above the joint, gravity torque m g l sin q
(destabilising), plus a constant moment M_ext from the pulley weight. Net static moment
M = m g l sin q + M_ext; the stiffness estimate of the paper is M / q (valid for |q| << 1, footnote 5).
Defaults (m = 3 kg, l = 0.5 m, M_ext = 2 Nm, J = m l^2, b = 2.5 N m s/rad) are chosen for the prototype
closed-form map f_I + f_II of (22), (26) (k_a(0, 0.58) = 38 Nm/rad, k_a(0, 0.78) = 140 Nm/rad): the
joint sits at ~0.016 rad at q_m = 0.78 and ~0.085 rad at q_m = 0.58.

Swing (V-B), the simplest model: the thigh is held fixed by the hip spring at an angle phi_t forward of
the downward vertical; the shank (with foot) is a pendulum of mass m, COM distance l below the knee and
inertia J about the knee. Knee flexion q rotates the shank backwards, so the shank's angle from the
downward vertical is phi_t - q and gravity gives tau = m g l sin(phi_t - q): it flexes the knee while
the shank points forward (the symmetry-breaking 'imperfection' of Section III) and resists flexion past
q = phi_t. Defaults: a light shank m = 0.3 kg, l = 0.15 m, J = (4/3) m l^2 (uniform rod of length 2 l),
phi_t = 0.3 rad, b = 0.1 N m s/rad, slider 0.78 -> 0 -> 1.

Unilateral joint (Section III: "a unilateral actuator, i.e., q >= 0"; the knee of Section V cannot
hyperextend): with a `JointStop` the joint is a hybrid system. Free flight integrates the equation
above until q reaches the stop from above; the impact is rigid with Newton's restitution,
q'+ = -e q'- (e = 0: plastic); a rebound slower than DYN_STOP_REST_SPEED is rest. At rest the stop
carries the net moment pushing into it, stop torque = -(f_a + tau_load) >= 0, and the joint leaves
when f_a(q_stop, q_m(t)) + tau_load(q_stop) turns positive (a terminal event on the slider's motion).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pnsa_cli import tolerances as tol
from pnsa_cli.dynamics.models import TorqueMap, map_exit_event, require_inside, torque_map_rhs
from pnsa_cli.dynamics.power import electrical_power, slider_power
from pnsa_cli.dynamics.step import integrate, stable_equilibrium
from pnsa_cli.errors import DesignInfeasible, NumericsError

G = 9.81  # gravitational acceleration [m/s^2]


# ----------------------------------------------------------------------------- slider profile
def _smoothstep(tau):
    """Quintic 10 t^3 - 15 t^4 + 6 t^5 and its derivative: zero velocity and acceleration at both ends."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2), 30.0 * tau**2 * (1.0 - tau) ** 2


@dataclass(frozen=True)
class SliderProfile:
    """Slider position q_m(t): hold levels[0] for holds[0] s, ramp to levels[1] in ramps[0] s, hold, ...

    levels (dimensionless), holds [s] (one per level), ramps [s] (one per transition), C2 quintic ramps.
    """

    levels: tuple[float, ...]
    holds: tuple[float, ...]
    ramps: tuple[float, ...]

    def __post_init__(self):
        if len(self.levels) < 1 or len(self.holds) != len(self.levels) or len(self.ramps) != len(self.levels) - 1:
            raise ValueError("SliderProfile needs len(holds) == len(levels) and len(ramps) == len(levels) - 1")
        if any(h < 0.0 for h in self.holds) or any(r <= 0.0 for r in self.ramps):
            raise ValueError("holds must be >= 0 s and ramps > 0 s")

    def breakpoints(self) -> np.ndarray:
        """Times [s] at which a hold or a ramp starts or ends, from 0 to the total duration."""
        t = [0.0]
        for i, h in enumerate(self.holds):
            t.append(t[-1] + h)
            if i < len(self.ramps):
                t.append(t[-1] + self.ramps[i])
        return np.array(t)

    @property
    def duration(self) -> float:
        return float(self.breakpoints()[-1])

    def _eval(self, t):
        t = np.asarray(t, float)
        pos = np.full(t.shape, float(self.levels[0]))
        vel = np.zeros(t.shape)
        start = 0.0
        for i, r in enumerate(self.ramps):
            start += self.holds[i]
            s, ds = _smoothstep((t - start) / r)
            dl = self.levels[i + 1] - self.levels[i]
            pos = pos + dl * s
            vel = vel + dl * ds / r * ((t >= start) & (t <= start + r))
            start += r
        return pos, vel

    def position(self, t):
        """q_m(t) (dimensionless)."""
        return self._eval(t)[0]

    def velocity(self, t):
        """dq_m/dt [1/s]."""
        return self._eval(t)[1]


# ----------------------------------------------------------------------------- joint stop
@dataclass(frozen=True)
class JointStop:
    """A unilateral stop q >= q_stop [rad] with restitution e in [0, 1) (module docstring)."""

    q_stop: float = 0.0
    restitution: float = 0.0

    def __post_init__(self):
        if not 0.0 <= self.restitution < 1.0:
            raise ValueError(f"restitution must lie in [0, 1), got {self.restitution}")


# ----------------------------------------------------------------------------- task parameters
@dataclass(frozen=True, kw_only=True)
class StanceParams:
    """Stance (stabilisation) task: inverted pendulum m [kg] at l [m], extra moment M_ext [Nm].

    J [kg m^2] output inertia (None: m l^2), b [N m s/rad] damping, L0 [m] leaf length (slider speed
    L0 dq_m/dt), efficiency of the drive (C.8), profile of the slider (Sec. V-A: 0.58 -> 0.78 -> 0.58).
    Every physical input is required: the spec (dynamics.stance) owns the defaults.
    """

    m: float
    l: float
    M_ext: float
    b: float
    L0: float
    efficiency: float
    profile: SliderProfile
    J: float | None = None

    @property
    def inertia(self) -> float:
        return self.m * self.l**2 if self.J is None else self.J

    def load(self, q):
        """External moment on the joint [Nm]: gravity m g l sin q (destabilising) + M_ext."""
        return self.m * G * self.l * np.sin(q) + self.M_ext


@dataclass(frozen=True, kw_only=True)
class SwingParams:
    """Swing task: shank pendulum m [kg], COM l [m] below the knee, thigh fixed at phi_t [rad] forward.

    J [kg m^2] shank inertia about the knee (None: (4/3) m l^2), b [N m s/rad], L0 [m], efficiency,
    profile of the slider (Sec. V-B: 0.78 -> 0 -> high). Every physical input is required: the spec
    (dynamics.swing) owns the defaults.
    """

    m: float
    l: float
    thigh_angle: float
    b: float
    L0: float
    efficiency: float
    profile: SliderProfile
    J: float | None = None

    @property
    def inertia(self) -> float:
        return 4.0 / 3.0 * self.m * self.l**2 if self.J is None else self.J

    def load(self, q):
        """Gravity moment on the knee [Nm]: m g l sin(phi_t - q) (flexes the knee while the shank points forward)."""
        return self.m * G * self.l * np.sin(self.thigh_angle - q)


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class TaskResult:
    """Time series of one knee task (SI, angles in rad).

    task: "stance" | "swing". torque: actuator torque f_a [Nm]; load_moment: tau_load(q) [Nm];
    stiffness_estimate: M / q [Nm/rad] with M = load_moment (stance) and stiffness_valid where |q| is
    large enough; actuator_stiffness: k_a(q, q_m) of the map [Nm/rad]; motor_force F_m [N];
    power_mechanical = F_m L0 dq_m/dt [W]; power_electrical through the drive efficiency [W];
    at_stop: resting on the joint stop (bool); stop_torque: moment the stop carries [Nm] (>= 0, zero in
    flight); impacts: number of impacts on the stop (all False / zero without a stop). in_range: False from
    the instant the knee leaves the torque map's q range (a design outcome: the joint runs past what the
    mechanism stage modelled); the states are NaN there and left_range_at [s] / left_range_q [rad] say
    when and where (None while it stays inside).
    """

    task: str
    t: np.ndarray
    q_m: np.ndarray
    q_m_dot: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    torque: np.ndarray
    load_moment: np.ndarray
    stiffness_estimate: np.ndarray
    stiffness_valid: np.ndarray
    actuator_stiffness: np.ndarray
    motor_force: np.ndarray
    power_mechanical: np.ndarray
    power_electrical: np.ndarray
    at_stop: np.ndarray
    stop_torque: np.ndarray
    impacts: int
    in_range: np.ndarray | None = None
    left_range_at: float | None = None
    left_range_q: float | None = None

    def __post_init__(self):
        if self.in_range is None:
            object.__setattr__(self, "in_range", np.ones(self.t.size, bool))


@dataclass(frozen=True)
class SwingResult:
    """Swing task series plus its mode-switch numbers.

    max_flexion [rad], NaN where the knee ran past the torque map's deflection range (its flexion is then beyond
    what the model can say, not the range's edge). q_m_leave: slider position when the knee first flexes past
    DYN_SWING_LEAVE_ANGLE (going down); q_m_return: slider position when it first comes back below it
    afterwards (going up); hysteresis = q_m_return - q_m_leave. left_origin/returned flag whether these happened
    (the q_m values are NaN where the flag is False).
    """

    series: TaskResult
    max_flexion: float
    q_m_leave: float
    q_m_return: float
    hysteresis: float
    left_origin: bool
    returned: bool


# ----------------------------------------------------------------------------- simulation
def _simulate(
    task: str,
    tmap: TorqueMap,
    J: float,
    b: float,
    load: Callable,
    profile: SliderProfile,
    L0: float,
    efficiency: float,
    q0: float,
    n: int,
    progress,
    method: str,
    extra_events=(),
    stop: JointStop | None = None,
):
    t_eval = np.linspace(0.0, profile.duration, n)
    rhs = torque_map_rhs(tmap, J, b, lambda t: float(profile.position(t)), load=lambda q: float(load(q)))
    exit_event = map_exit_event(tmap, lambda t, x: float(profile.position(t)))
    n_extra = len(extra_events)
    ev_t, ev_y = [[] for _ in extra_events], [[] for _ in extra_events]
    ts, ys, rest = [], [], []

    def keep(t, y, resting):
        # every piece starts where the previous one ended: that sample is kept once
        drop = 1 if ts else 0
        ts.append(np.asarray(t, float)[drop:])
        ys.append(np.asarray(y, float).reshape(2, -1)[:, drop:])
        rest.append(np.full(ts[-1].size, resting))

    if stop is not None:
        q_s = stop.q_stop

        def net_at_stop(t, x=None):
            return float(tmap.torque(q_s, float(profile.position(t)))) + float(load(q_s))

        def impact(t, x):
            return x[0] - q_s

        def guard(t, x):  # impact while lifting off
            return x[0] - q_s + tol.DYN_STOP_CONTACT_SLOP

        def lift(t, x):
            return x[0] - q_s - tol.DYN_STOP_CONTACT_SLOP

        impact.terminal, impact.direction = True, -1
        guard.terminal, guard.direction = True, -1
        lift.terminal, lift.direction = True, 1
        net_at_stop.terminal, net_at_stop.direction = True, 1
        resting = q0 <= q_s and net_at_stop(0.0) <= 0.0
        x = np.array([q_s, 0.0]) if resting or q0 < q_s else np.array([q0, 0.0])
    else:
        resting = False
        x = np.array([q0, 0.0])
    lifting = stop is not None and not resting and x[0] <= q_s + tol.DYN_STOP_CONTACT_SLOP
    impacts = 0
    left: tuple[float, float] | None = None  # (time, angle) where the knee left the torque map's q range
    bps = profile.breakpoints()
    segments = [(a, c) for a, c in zip(bps[:-1], bps[1:], strict=True) if c > a]
    for k, (a, c) in enumerate(segments):
        if left is not None:
            break
        t0 = a
        while t0 < c:
            span = np.concatenate(([t0], t_eval[(t_eval > t0) & (t_eval < c)], [c]))
            where = f"the {task} task (t in [{t0:.3g}, {c:.3g}] s)"
            if resting and net_at_stop(t0) > 0.0:
                resting, lifting = False, True  # the slider moved while no sample fell in between: leave at once
            if resting:
                sol = integrate(
                    lambda t, x: np.zeros(2), x, span, where, events=[exit_event, net_at_stop], method=method,
                    max_step=(c - a) * tol.DYN_STOP_REST_MAX_STEP_FRACTION,
                )  # fmt: skip
                if sol.t_events[0].size:
                    raise NumericsError(
                        f"the slider left the torque map's grid (q_m in {tmap.q_m_range}) at t = {float(sol.t_events[0][0]):.4g} s "
                        f"while the knee rested on its stop in the {task} task"
                    )
                if sol.t_events[1].size:
                    tr = float(sol.t_events[1][0])
                    keep(np.append(sol.t[sol.t < tr], tr), np.tile([[q_s], [0.0]], (1, int(np.sum(sol.t < tr)) + 1)), True)
                    resting, lifting, t0 = False, True, tr
                    continue
                keep(sol.t, sol.y, True)
                t0 = c
                continue
            events = [exit_event, *extra_events] + ([] if stop is None else [guard, lift] if lifting else [impact])
            sol = integrate(rhs, x, span, where, events=events, method=method)
            for j in range(n_extra):  # before the exit test: a crossing on the way out of the map happened too
                ev_t[j].extend(sol.t_events[1 + j])
                ev_y[j].extend(sol.y_events[1 + j])
            if sol.t_events[0].size:  # past the modelled deflection: the task ends there, flagged
                te, xe = float(sol.t_events[0][0]), np.asarray(sol.y_events[0][0], float)
                before = sol.t < te
                keep(np.append(sol.t[before], te), np.column_stack([sol.y[:, before], xe]), False)
                left = (te, float(xe[0]))
                break
            if stop is not None and sol.t_events[1 + n_extra].size:
                te = float(sol.t_events[1 + n_extra][0])
                v_minus = float(sol.y_events[1 + n_extra][0][1])
                before = sol.t < te
                keep(np.append(sol.t[before], te), np.column_stack([sol.y[:, before], [q_s, v_minus]]), False)
                if v_minus < -tol.DYN_STOP_REST_SPEED:  # slower arrivals are touches, not impacts
                    impacts += 1
                if impacts > tol.DYN_STOP_MAX_IMPACTS:
                    raise NumericsError(
                        f"the knee chatters on its stop (more than {tol.DYN_STOP_MAX_IMPACTS} impacts) in {where}; "
                        "lower dynamics.stop_restitution"
                    )
                v_plus = -stop.restitution * v_minus
                if v_plus < tol.DYN_STOP_REST_SPEED:
                    resting = net_at_stop(te) <= 0.0
                    lifting = not resting
                    x = np.array([q_s, 0.0])
                else:
                    lifting = False
                    x = np.array([q_s, v_plus])
                t0 = te
                continue
            if lifting and sol.t_events[2 + n_extra].size:
                tl = float(sol.t_events[2 + n_extra][0])
                before = sol.t < tl
                keep(np.append(sol.t[before], tl), np.column_stack([sol.y[:, before], sol.y_events[2 + n_extra][0]]), False)
                lifting, x, t0 = False, np.asarray(sol.y_events[2 + n_extra][0], float), tl
                continue
            keep(sol.t, sol.y, False)
            x = sol.y[:, -1]
            t0 = c
        if progress is not None:
            progress(k + 1, len(segments))
    t = np.concatenate(ts)
    y = np.concatenate(ys, axis=1)
    at_stop = np.concatenate(rest)
    inside = np.ones(t.size, bool)
    if left is not None:  # the rest of the task's time grid, beyond the model
        after = t_eval[t_eval > left[0]]
        t = np.concatenate([t, after])
        y = np.concatenate([y, np.full((2, after.size), np.nan)], axis=1)
        at_stop = np.concatenate([at_stop, np.zeros(after.size, bool)])
        inside = np.concatenate([inside, np.zeros(after.size, bool)])
        inside[t.size - after.size - 1] = True  # the exit instant itself is still on the map's edge
    q, qd = y
    qm = profile.position(t)
    qmd = profile.velocity(t)
    q_on = np.where(inside, q, 0.0)  # the map is evaluated only where the knee is on it; NaN beyond

    def on_map(values):
        return np.where(inside, values, np.nan)

    tau = on_map(tmap.torque(q_on, qm))
    M = on_map(load(q_on))
    stop_torque = np.where(at_stop, np.maximum(0.0, -(tau + M)), 0.0)
    valid = inside & (np.abs(q_on) > tol.DYN_STIFFNESS_MIN_ANGLE)
    k_est = np.where(valid, M / np.where(valid, q_on, 1.0), np.nan)
    F_m = on_map(tmap.motor_force(q_on, qm))
    P = slider_power(F_m, qmd, L0)
    result = TaskResult(
        task, t, qm, qmd, q, qd, tau, M, k_est, valid, on_map(tmap.stiffness(q_on, qm)), F_m, P, electrical_power(P, efficiency),
        at_stop=at_stop, stop_torque=stop_torque, impacts=impacts, in_range=inside,
        left_range_at=None if left is None else left[0], left_range_q=None if left is None else left[1],
    )  # fmt: skip
    return result, ev_t, ev_y


def _initial_posture(tmap: TorqueMap, load: Callable, q_m0: float, q_near: float, task: str, stop: JointStop | None = None) -> float:
    require_inside(tmap, q_near, q_m0, f"the start of the {task} task")
    q_lo, q_hi = tmap.q_range
    if stop is not None:
        q_lo = max(q_lo, stop.q_stop)
        q_near = max(q_near, stop.q_stop)
    net = lambda s: tmap.torque(s, np.full_like(s, q_m0)) + load(s)  # noqa: E731
    # Released at rest from q_near, the joint moves with the net moment to the first stable posture on
    # that side; the nearest stable root overall can lie against the load (regression: the stance task
    # started at -0.51 rad against its +0.1 Nm extra moment and ended on the other branch).
    push = float(net(np.array([q_near]))[0])
    if stop is not None and push <= 0.0 and q_near <= stop.q_stop:
        return stop.q_stop  # pressed against the stop: resting there
    if push > 0.0:
        q0, found = stable_equilibrium(net, q_near, q_hi, q_near)
    elif push < 0.0:
        q0, found = stable_equilibrium(net, q_lo, q_near, q_near)
    else:
        q0, found = stable_equilibrium(net, q_lo, q_hi, q_near)
    if not found and stop is not None and push < 0.0 and float(net(np.array([stop.q_stop]))[0]) <= 0.0:
        return stop.q_stop  # pushed down all the way to a stop below q_near
    if not found:
        raise DesignInfeasible(
            f"no stable static posture of the {task} load at the initial slider position q_m = {q_m0:.3g} "
            f"(dynamics.{task}.slider.levels[0]): the load's stiffness exceeds the actuator's over the modelled deflection "
            f"[{q_lo:.3g}, {q_hi:.3g}] rad; start the slider where the actuator is stiffer, or lighten dynamics.{task}.mass"
        )
    return q0


def simulate_stance(
    tmap: TorqueMap,
    params: StanceParams,
    n: int = tol.DYN_N_SAMPLES,
    progress: Callable[[int, int], None] | None = None,
    method: str = "DOP853",
    stop: JointStop | None = None,
) -> TaskResult:
    """Stance (stabilisation) task of Section V-A on a torque map, starting at rest in static equilibrium.

    Returns the `TaskResult` with the paper's stiffness estimate M / q (Fig. 7(c) analogue).
    Raises NumericsError when no stable posture exists at the start or the joint leaves the map.
    stop: the unilateral joint stop, or None for a joint free on both sides.
    """
    q_m0 = float(params.profile.position(0.0))
    q0 = _initial_posture(tmap, params.load, q_m0, 0.0, "stance", stop)
    res, _, _ = _simulate(
        "stance",
        tmap,
        params.inertia,
        params.b,
        params.load,
        params.profile,
        params.L0,
        params.efficiency,
        q0,
        n,
        progress,
        method,
        stop=stop,
    )
    return res


def simulate_swing(
    tmap: TorqueMap,
    params: SwingParams,
    n: int = tol.DYN_N_SAMPLES,
    progress: Callable[[int, int], None] | None = None,
    method: str = "DOP853",
    leave_angle: float = tol.DYN_SWING_LEAVE_ANGLE,
    stop: JointStop | None = None,
) -> SwingResult:
    """Swing task of Section V-B on a torque map (Fig. 8 analogue): flexion through the bifurcation and back.

    The knee starts at rest in its static posture at the first slider level. Mode-switch hysteresis is
    measured with the flexion threshold leave_angle [rad] (see `SwingResult`).
    """
    q_m0 = float(params.profile.position(0.0))
    q0 = _initial_posture(tmap, params.load, q_m0, 0.0, "swing", stop)
    if q0 >= leave_angle:
        raise DesignInfeasible(
            f"the knee starts flexed: its static posture at q_m = {q_m0:.3g} (dynamics.swing.slider.levels[0]) is {q0:.3g} rad, "
            f"beyond the {leave_angle:.3g} rad that counts as leaving the origin; start the slider higher, where the actuator is stiffer"
        )

    def crossing(t, x):
        return x[0] - leave_angle

    res, ev_t, _ = _simulate(
        "swing",
        tmap,
        params.inertia,
        params.b,
        params.load,
        params.profile,
        params.L0,
        params.efficiency,
        q0,
        n,
        progress,
        method,
        extra_events=(crossing,),
        stop=stop,
    )
    times = np.sort(np.asarray(ev_t[0], float))
    # crossings alternate up/down starting from below the threshold
    ups = times[0::2]
    downs = times[1::2]
    left = ups.size > 0
    returned = left and downs.size > 0
    q_m_leave = float(params.profile.position(ups[0])) if left else float("nan")
    # first return below the threshold after leaving (later crossings are ringing about the origin)
    q_m_return = float(params.profile.position(downs[0])) if returned else float("nan")
    hyst = q_m_return - q_m_leave if returned else float("nan")
    # a knee that ran past the torque map's range flexed further than the model can say: no number, not the edge
    flexion = float(np.max(res.q[res.in_range])) if res.left_range_at is None else float("nan")
    return SwingResult(res, flexion, q_m_leave, q_m_return, hyst, bool(left), bool(returned))
