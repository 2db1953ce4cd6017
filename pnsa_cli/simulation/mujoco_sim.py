"""A co-designed robot in MuJoCo: its URDF compiled by MuJoCo, springs, feedforward and PD in closed loop.

Schmit & Okada 2012 predict, from the rigid-body model (1) A(q) qdd + B(q, qd) = u + w(q), the actuator
torque u = u0 - w (13) with u0 from inverse dynamics (12) (Pinocchio's RNEA in pnsa), and rate it by
C = ½∫‖u‖² dt (11).  This module checks that prediction in a simulator that shares none of that code:
MuJoCo compiles the same URDF with its own importer, its `mj_inverse` must reproduce (12), and a
closed-loop simulation with the designed springs must need the predicted torque to follow the planned
motion.  Perturbations (masses, payload, joint friction, spring curve) show how far a built robot may
stray from the design.

URDF import (what MuJoCo needs to have Pinocchio's dynamics)
-------------------------------------------------------------
A ``<mujoco><compiler .../></mujoco>`` element is added to the URDF (merged into one it may have):
* ``fusestatic="false"``: MuJoCo fuses bodies attached by fixed joints into their parent by default for
  URDF; kept apart, every URDF link is a MuJoCo body of the same name (payload bodies, frames).  The
  dynamics are the same either way.
* ``inertiafromgeom="false"``: inertia only from ``<inertial>``, as Pinocchio; a link without one is
  massless in both.  ``<visual>`` and ``<collision>`` elements are removed before compiling
  (``discardvisual`` as well): Pinocchio's RNEA has no contacts, and their meshes would need files.
* ``boundmass``/``boundinertia`` = 1e-12 kg, kg m²: MuJoCo refuses a moving body without mass or inertia
  (a massless intermediate link, a link with no ``<inertial>``), Pinocchio accepts it; the bound changes
  torques by ~1e-11 N m.
* ``balanceinertia="true"``: MuJoCo refuses principal inertias that break the triangle inequality
  A + B >= C, which CAD tensors sometimes do (the Mini Cheetah thigh's); balancing replaces all three by
  their mean, which changed the hip torque by 1 %.  Such bodies are compiled balanced and then given
  back the URDF's principal inertias and axes (MuJoCo checks the inequality only when compiling);
  `MujocoRobot.rebalanced_bodies` names them.
Gravity is set to (0, 0, -9.81) m/s² (Pinocchio's default); contacts are disabled; joint damping and
friction from URDF ``<dynamics>`` are not part of the design model (RNEA ignores them): they are set to
zero and kept in ``urdf_damping``/``urdf_frictionloss`` for a caller to pass as a Perturbation.  Joint
limits stay (a joint stop is part of the robot).  Joints are mapped to the caller's order by name.

Closed loop (`MujocoRobot.simulate`)
------------------------------------
Each joint i receives the spring torque (1 + s) w_i(q_i) as a passive force, evaluated by a passive
callback at every stage of the integrator (a spring is physical and acts continuously), and the motor
torque u_i = u_ff,i + Kp_i (q_ref,i - q_i) + Kd_i (qd_ref,i - qd_i), computed from the state at the start
of each step and held over it (a digital controller at the simulation rate).  The feedforward, planned in
advance, is held at its exact mean over the step (`PeriodicReference.mean_u`), so every step gets the
planned impulse, also where u jumps inside it (at the trajectory nodes, where qdd jumps).  Sampled at the
step's start it would lag by half a step (~qd dt/2 of tracking error); sampled at the midpoint, a step
that straddles a jump takes one side's value (8e-3 rad instead of 3e-5 rad on the Mini Cheetah's light
shank at 1 ms).  Integrator: MuJoCo's RK4.  The motion is smooth and contact-free, and the checks ask for
errors far below 1e-3 rad: on the pendulum design of the tests, feedforward only, RK4 at 1 ms tracks to
2.2e-6 rad (second order in dt, which the held torque sets); implicitfast and Euler, first order and
built for stiff damping and contacts this model does not have, miss by 2.0e-3 rad.
"""

from __future__ import annotations

import copy
import threading
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.hermite import local_weights

#: Pinocchio's default gravity [m/s²], the one Robot.inverse_dynamics uses.
GRAVITY = (0.0, 0.0, -9.81)
#: Lower bound on every body's mass [kg] and principal inertias [kg m²] (MuJoCo refuses massless moving bodies).
MASS_BOUND = 1e-12
_COMPILER = {
    "discardvisual": "true",
    "fusestatic": "false",
    "inertiafromgeom": "false",
    "balanceinertia": "true",
    "boundmass": repr(MASS_BOUND),
    "boundinertia": repr(MASS_BOUND),
}
# MuJoCo's passive callback is one global of the library: one simulation at a time installs it.
_CALLBACK_LOCK = threading.Lock()

SpringFunction = Callable[[float], float]


# ------------------------------------------------------------------------------------------------ URDF


def _rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


def _floats(text: str | None, count: int) -> list[float]:
    return [0.0] * count if text is None else [float(v) for v in text.split()]


def _link_inertias(root: ET.Element) -> dict[str, tuple[float, np.ndarray]]:
    """URDF link name -> (mass [kg], inertia tensor about the COM in the link frame's axes [kg m²])."""
    out = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        R = _rpy_matrix(_floats(None if origin is None else origin.get("rpy"), 3))
        mass_el, el = inertial.find("mass"), inertial.find("inertia")
        mass = 0.0 if mass_el is None else float(mass_el.get("value", 0.0))
        ixx, ixy, ixz, iyy, iyz, izz = (0.0 if el is None else float(el.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        out[link.get("name")] = (mass, R @ tensor @ R.T)
    return out


def mujoco_urdf(urdf_xml: str) -> str:
    """The URDF text as MuJoCo's compiler should read it for pnsa: geometry removed, the compiler options of
    the module docstring added to (or merged into) its ``<mujoco><compiler/>`` element."""
    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise ValueError(f"URDF text is not XML: {exc}") from exc
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    ext = root.find("mujoco")
    if ext is None:
        ext = ET.SubElement(root, "mujoco")
    compiler = ext.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(ext, "compiler")
    for k, v in _COMPILER.items():
        compiler.set(k, v)
    return ET.tostring(root, encoding="unicode")


def _compiled_tensor(model: mujoco.MjModel, b: int) -> np.ndarray:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[b])
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[b]) @ R.T


def _restore_inertias(model: mujoco.MjModel, inertias: dict) -> tuple[str, ...]:
    """Give bodies whose principal inertias the compiler balanced their URDF values back; their names."""
    restored = []
    for name, (mass, tensor) in inertias.items():
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0 or mass <= MASS_BOUND:
            continue
        scale = max(float(np.trace(tensor)), MASS_BOUND)
        if np.max(np.abs(_compiled_tensor(model, b) - tensor)) <= 1e-9 * scale:
            continue
        lam, V = np.linalg.eigh(tensor)
        if np.linalg.det(V) < 0:  # a rotation, not a reflection
            V[:, 2] = -V[:, 2]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, V.ravel())
        model.body_inertia[b] = np.maximum(lam, MASS_BOUND)
        model.body_iquat[b] = quat
        restored.append(name)
    return tuple(restored)


# ------------------------------------------------------------------------------------------------ inputs


def _per_joint(value, n: int, name: str, lower: float = 0.0) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} needs one value or {n} values, one per joint, got shape {a.shape}")
    if not np.all(a >= lower) or np.any(np.isnan(a)):
        raise ValueError(f"{name} must be >= {lower} for every joint, got {a.tolist()}")
    return a


def hermite_spring(y, q_min: float, q_max: float, n_intervals: int) -> SpringFunction:
    """The spring torque w_i(q_i) = ψ(q_i)^T y_i (24) [N m | N] of one joint as a fast scalar function.

    y (2(N+1),): the spring's Hermite parameters (25) [N m] (a row of DesignResult.Y), on N equal intervals
    of [q_min, q_max] [rad | m] (15).  Outside the range the torque is held at the end value (the design
    does not say what the spring does there; `SimulationResult.q` tells whether the motion left the range).
    Same interpolant as springs.hermite.hermite_interpolate, for one point at a time (16)-(21).
    """
    y = np.asarray(y, dtype=float)
    N = int(n_intervals)
    if N < 1 or y.shape != (2 * (N + 1),):
        raise ValueError(f"spring parameters must have shape ({2 * (N + 1)},) for N = {n_intervals} intervals, got {y.shape}")
    lo, hi = float(q_min), float(q_max)
    if not hi > lo:
        raise ValueError(f"spring range needs q_max > q_min, got [{lo}, {hi}]")
    dx = (hi - lo) / N
    # (16) on interval j is a cubic in rho: its power-basis coefficients, from the Hermite weights (17)-(20) at
    # four points (exact), so that one evaluation is a few float operations (it runs at every integrator stage)
    rho = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    to_power = np.linalg.solve(np.vander(rho, 4, increasing=True), local_weights(rho))  # (4 powers, 4 weights)
    coef = [tuple(float(c) for c in to_power @ y[2 * j : 2 * j + 4]) for j in range(N)]

    def w(q: float) -> float:
        s = (min(max(q, lo), hi) - lo) / dx
        j = min(int(s), N - 1)
        r = s - j  # rho of (21)
        c0, c1, c2, c3 = coef[j]
        return c0 + r * (c1 + r * (c2 + r * c3))

    return w


@dataclass(frozen=True)
class PeriodicReference:
    """A periodic joint motion and its feedforward torque, from samples over one period.

    period T [s]; t (S,) sample times in [0, T), increasing; q, qd (S, n) [rad, rad/s | m, m/s];
    u (S, n) feedforward actuator torque [N m | N] (the design's u = u0 - w (13)); qdd (S, n) [rad/s²]
    or None; breakpoints: times in [0, T] where qdd and u may jump (the nodes of a C1 Hermite trajectory,
    (30)), or None for a reference smooth over the period.

    Between breakpoints (each piece needs two samples or more) q is the cubic Hermite interpolant of
    (q, qd), qd that of (qd, qdd) (a cubic spline without qdd) and u a cubic spline, extended to the
    piece's ends; without breakpoints the samples are extended by one period on each side.  The
    interpolants of a pnsa trajectory are exact for q and qd (cubic on every piece).  `mean_u` integrates
    the u interpolant exactly, across breakpoints, for a torque held over a time step.
    """

    period: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    qdd: np.ndarray | None = None
    breakpoints: np.ndarray | None = None
    _pieces: tuple = field(init=False, repr=False, compare=False)
    _u_before: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        T = float(self.period)
        if not (np.isfinite(T) and T > 0):
            raise ValueError(f"reference period must be > 0 s, got {self.period}")
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] >= T:
            raise ValueError(f"reference times must increase strictly within [0, {T}) s (got {t.size} samples)")
        arrays = {}
        for name in ("q", "qd", "u", "qdd"):
            a = getattr(self, name)
            if a is None:
                arrays[name] = None
                continue
            a = np.asarray(a, dtype=float)
            if a.ndim == 1:
                a = a[:, None]
            if a.shape[0] != t.size or a.ndim != 2 or not np.all(np.isfinite(a)):
                raise ValueError(f"reference {name} must be finite with shape ({t.size}, n), got {np.shape(getattr(self, name))}")
            arrays[name] = a
        n = arrays["q"].shape[1]
        if any(a is not None and a.shape[1] != n for a in arrays.values()):
            raise ValueError("reference q, qd, u (and qdd) must have one column per joint each")
        if self.breakpoints is None:
            te = np.concatenate([t - T, t, t + T])
            ext = {k: None if a is None else np.concatenate([a, a, a]) for k, a in arrays.items()}
            pieces = [(0.0, T, self._splines(te, ext["q"], ext["qd"], ext["qdd"], ext["u"]))]
        else:
            b = np.unique(np.concatenate([[0.0, T], np.asarray(self.breakpoints, dtype=float)]))
            if b[0] < 0 or b[-1] > T:
                raise ValueError(f"breakpoints must lie in [0, {T}] s")
            pieces = []
            for lo, hi in zip(b[:-1], b[1:], strict=True):
                inside = (t >= lo) & (t < hi)
                if inside.sum() < 2:
                    raise ValueError(f"the reference has {int(inside.sum())} sample(s) in [{lo:.6g}, {hi:.6g}) s between breakpoints; "
                                     "each piece needs two or more")  # fmt: skip
                sel = {k: None if a is None else a[inside] for k, a in arrays.items()}
                pieces.append((float(lo), float(hi), self._splines(t[inside], sel["q"], sel["qd"], sel["qdd"], sel["u"])))
        # ∫u dt from 0 to the start of each piece, and over the period
        widths = [F(hi) - F(lo) for lo, hi, (*_, F) in pieces]
        object.__setattr__(self, "_u_before", np.cumsum([np.zeros(n), *widths], axis=0))
        object.__setattr__(self, "_pieces", tuple(pieces))
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "period", T)

    @staticmethod
    def _splines(t, q, qd, qdd, u):
        u_spline = CubicSpline(t, u, axis=0)
        return (
            CubicHermiteSpline(t, q, qd, axis=0),
            CubicSpline(t, qd, axis=0) if qdd is None else CubicHermiteSpline(t, qd, qdd, axis=0),
            u_spline,
            u_spline.antiderivative(),
        )

    @property
    def n(self) -> int:
        return int(self.q.shape[1])

    @classmethod
    def from_design(cls, design, period: float, n_t: int) -> PeriodicReference:
        """From a trajectory.designs.DesignResult (its report-grid t, q, qd, qdd, u) with period T [s] and its
        N_t trajectory intervals (the breakpoints T k / N_t where qdd jumps)."""
        return cls(period, design.t, design.q, design.qd, design.u, design.qdd, np.linspace(0.0, period, int(n_t) + 1))

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, u) at times t (m,) [s], any real times (the reference repeats with its period); each (m, n)."""
        tau, which = self._locate(t)
        out = [np.empty((tau.size, self.n)) for _ in range(3)]
        for j, (*_, splines) in enumerate(self._pieces):
            at = which == j
            if at.any():
                for k in range(3):
                    out[k][at] = splines[k](tau[at])
        return out[0], out[1], out[2]

    def _locate(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Times t modulo the period, and the piece each falls in."""
        tau = np.mod(np.asarray(t, dtype=float).ravel(), self.period)
        starts = np.array([lo for lo, *_ in self._pieces])
        return tau, np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, len(starts) - 1)

    def _u_integral(self, t) -> np.ndarray:
        """∫_0^t u dt (m, n) [N m s] at any real times t (m,), whole periods included."""
        t = np.asarray(t, dtype=float).ravel()
        tau, which = self._locate(t)
        out = np.floor(t / self.period)[:, None] * self._u_before[-1][None, :]
        for j, (lo, _, (*_, F)) in enumerate(self._pieces):
            at = which == j
            if at.any():
                out[at] += self._u_before[j] + F(tau[at]) - F(lo)
        return out

    def mean_u(self, t0, t1) -> np.ndarray:
        """Mean feedforward (1/(t1 - t0)) ∫_{t0}^{t1} u dt (m, n) [N m | N] over the intervals [t0, t1] (m,) [s]."""
        t0, t1 = np.asarray(t0, dtype=float).ravel(), np.asarray(t1, dtype=float).ravel()
        if t0.shape != t1.shape or np.any(t1 <= t0):
            raise ValueError("mean_u needs intervals with t1 > t0")
        return (self._u_integral(t1) - self._u_integral(t0)) / (t1 - t0)[:, None]


# ------------------------------------------------------------------------------------------------ perturbations


@dataclass(frozen=True)
class Perturbation:
    """How a built robot differs from its design (all zero: the design itself).

    link_mass: relative change of the mass and inertia (about the COM) of every body but the payload
    (0.1 = 10 % heavier); payload_mass: the same for the payload body (`MujocoRobot(payload_body=...)`);
    damping: joint viscous damping [N m s/rad | N s/m] (MuJoCo ``dof_damping``); friction: joint Coulomb
    friction [N m | N] (MuJoCo ``dof_frictionloss``, a soft constraint); each one value or one per joint;
    spring_scale: relative change of every spring torque, w -> (1 + spring_scale) w.
    """

    link_mass: float = 0.0
    payload_mass: float = 0.0
    damping: float | tuple[float, ...] = 0.0
    friction: float | tuple[float, ...] = 0.0
    spring_scale: float = 0.0

    def __post_init__(self):
        for name in ("link_mass", "payload_mass"):
            if not float(getattr(self, name)) > -1.0:
                raise ValueError(f"{name} must be > -1 (a mass cannot vanish), got {getattr(self, name)}")
        if not float(self.spring_scale) >= -1.0:
            raise ValueError(f"spring_scale must be >= -1 (-1 removes the springs), got {self.spring_scale}")
        for name in ("damping", "friction"):
            v = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if v.ndim != 1 or np.any(np.isnan(v)) or np.any(v < 0):
                raise ValueError(f"{name} must be >= 0, one value or one per joint, got {getattr(self, name)}")
            if np.ndim(getattr(self, name)) > 0:
                object.__setattr__(self, name, tuple(float(x) for x in v))


@dataclass(frozen=True)
class PerturbationRanges:
    """Uniform ranges (low, high) of each Perturbation field, and the seed of the Monte Carlo draws.

    Units as in Perturbation; damping and friction ranges are per joint (drawn independently for each of
    ``n_joints`` joints when `sample` is given it, else one value for every joint).
    """

    link_mass: tuple[float, float] = (0.0, 0.0)
    payload_mass: tuple[float, float] = (0.0, 0.0)
    damping: tuple[float, float] = (0.0, 0.0)
    friction: tuple[float, float] = (0.0, 0.0)
    spring_scale: tuple[float, float] = (0.0, 0.0)
    seed: int = 0

    def __post_init__(self):
        for f in fields(self):
            if f.name == "seed":
                continue
            lo, hi = (float(x) for x in getattr(self, f.name))
            if not lo <= hi:
                raise ValueError(f"range of {f.name} needs low <= high, got ({lo}, {hi})")
        Perturbation(**{f.name: getattr(self, f.name)[0] for f in fields(Perturbation)})  # the lows must be physical

    def sample(self, count: int, n_joints: int | None = None) -> tuple[Perturbation, ...]:
        """``count`` Perturbations drawn uniformly from the ranges; the same seed gives the same draws."""
        rng = np.random.default_rng(self.seed)
        out = []
        for _ in range(int(count)):
            draw = {}
            for f in fields(Perturbation):
                lo, hi = getattr(self, f.name)
                per_joint = f.name in ("damping", "friction") and n_joints is not None
                v = rng.uniform(lo, hi, size=n_joints if per_joint else None)
                draw[f.name] = tuple(float(x) for x in v) if per_joint else float(v)
            out.append(Perturbation(**draw))
        return tuple(out)


# ------------------------------------------------------------------------------------------------ results


@dataclass(frozen=True)
class SimulationResult:
    """A closed-loop run sampled at the start of every step (K = cycles x steps_per_cycle samples).

    t (K,) [s]; q, qd (K, n) measured [rad, rad/s | m, m/s]; qdd (K, n) mean acceleration over each step
    [rad/s² | m/s²]; q_ref, qd_ref (K, n) the reference; error = q - q_ref (K, n);
    u_ff, u_fb, u (K, n) feedforward, PD and total motor torque held over each step [N m | N] (u clipped to
    the torque limit); w (K, n) spring torques at the step's start [N m | N];
    dt [s] (the requested step, shortened so that a period holds a whole number of steps); steps_per_cycle;
    cycles; rms_error, peak_error (n,) over the last cycle and peak_error_all (n,) over the whole run
    [rad | m]; C_last_cycle = ½∫‖u‖² dt over the last cycle (11) [N² m² s] (exact for the held torques);
    saturated (n,) fraction of steps at the torque limit.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    error: np.ndarray
    u_ff: np.ndarray
    u_fb: np.ndarray
    u: np.ndarray
    w: np.ndarray
    dt: float
    steps_per_cycle: int
    cycles: int
    rms_error: np.ndarray
    peak_error: np.ndarray
    peak_error_all: np.ndarray
    C_last_cycle: float
    saturated: np.ndarray

    @property
    def last_cycle(self) -> slice:
        """Index range of the last cycle's samples."""
        return slice(self.t.size - self.steps_per_cycle, self.t.size)

    @property
    def last_cycle_weights(self) -> np.ndarray:
        """Quadrature weights [s] of the last cycle's samples (each held torque lasts dt)."""
        return np.full(self.steps_per_cycle, self.dt)


# ------------------------------------------------------------------------------------------------ the model

_BAD = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC))


def _diverged(d: mujoco.MjData) -> bool:
    """MuJoCo flagged a non-finite or huge state or acceleration, or the state is not finite."""
    return any(d.warning[w].number for w in _BAD) or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all())


class MujocoRobot:
    """A fixed-base serial robot compiled from its URDF by MuJoCo, with joints in the caller's order.

    Parameters
    ----------
    urdf_xml : the URDF text (the one the design's Robot was built from).
    joint_names : the joints in coordinate order (Robot.joint_names); MuJoCo's joints are mapped by name,
        and the URDF may have no other movable joint.
    armature : extra diagonal joint inertia [kg m² | kg], one value or one per joint, e.g. the reflected rotor
        inertia n² J_m of robot.drivetrain (MuJoCo ``dof_armature``); 0 by default, as in the design.
    payload_body : name of the URDF link that is the payload (Perturbation.payload_mass scales it), or None.

    Attributes
    ----------
    model : the compiled MjModel (unperturbed; RK4, gravity (0, 0, -9.81), contacts off);
    n, joint_names, joint_types ('hinge' | 'slide' per joint), qpos_adr, dof_adr (n,) MuJoCo addresses;
    rebalanced_bodies : links whose URDF inertia broke the triangle inequality (restored after compiling);
    massless_links : links with no positive mass in the URDF (given MASS_BOUND);
    urdf_damping, urdf_frictionloss : (n,) the URDF's ``<dynamics>`` values (not applied).
    """

    def __init__(self, urdf_xml: str, joint_names: Sequence[str], *, armature=0.0, payload_body: str | None = None):
        text = mujoco_urdf(urdf_xml)
        root = ET.fromstring(urdf_xml)
        inertias = _link_inertias(root)
        try:
            model = mujoco.MjModel.from_xml_string(text)
        except ValueError as exc:
            raise ValueError(f"MuJoCo's URDF compiler refuses the robot: {exc}") from exc
        self.rebalanced_bodies = _restore_inertias(model, inertias)
        self.massless_links = tuple(link.get("name") for link in root.iter("link") if inertias.get(link.get("name"), (0.0,))[0] <= 0.0)
        names = tuple(joint_names)
        mj_names = tuple(model.joint(j).name for j in range(model.njnt))
        if sorted(mj_names) != sorted(names) or model.nv != len(names):
            raise ValueError(f"MuJoCo's model has joints {list(mj_names)} (nv = {model.nv}), the robot {list(names)}; they must be the same 1-DOF joints")
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in names]
        kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}
        bad = [names[k] for k, j in enumerate(ids) if int(model.jnt_type[j]) not in kinds]
        if bad:
            raise ValueError(f"joints {bad} are not 1-DOF hinge or slide joints in MuJoCo's model")
        self.n = len(names)
        self.joint_names = names
        self.joint_types = tuple(kinds[int(model.jnt_type[j])] for j in ids)
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in ids], dtype=int)
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in ids], dtype=int)
        self.urdf_damping = np.array(model.dof_damping[self.dof_adr], dtype=float)
        self.urdf_frictionloss = np.array(model.dof_frictionloss[self.dof_adr], dtype=float)
        model.dof_damping[:] = 0.0
        model.dof_frictionloss[:] = 0.0
        model.dof_armature[self.dof_adr] = _per_joint(armature, self.n, "armature")
        model.opt.gravity[:] = GRAVITY
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        if payload_body is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, payload_body) < 0:
            raise ValueError(f"payload body {payload_body!r} is not a link of the URDF")
        self.payload_body = payload_body
        data = mujoco.MjData(model)
        mujoco.mj_setConst(model, data)
        self.model = model
        self._inverse = self._inverse_pair(model)

    @staticmethod
    def _inverse_pair(model: mujoco.MjModel) -> tuple[mujoco.MjModel, mujoco.MjData]:
        # rigid-body inverse dynamics, as RNEA: no limit or friction-loss constraint forces
        m = copy.deepcopy(model)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        return m, mujoco.MjData(m)

    # -------------------------------------------------------------------------------------------- dynamics
    def _grid(self, a, name: str) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != self.n or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite with shape (S, {self.n}) or ({self.n},), got {np.shape(a)}")
        return a

    def inverse_dynamics(self, q, qd, qdd, perturbation: Perturbation | None = None) -> np.ndarray:
        """u0 (12) by MuJoCo's ``mj_inverse``: M(q) qdd + bias(q, qd) [N m | N] at S samples (S, n), the
        armature included, constraints excluded; inputs (S, n) [rad, rad/s, rad/s² | m, m/s, m/s²].

        With a perturbation: the perturbed robot's masses and its joint damping (+ b qd); the Coulomb
        friction is a constraint in MuJoCo and the spring is not part of u0, so neither enters."""
        q, qd, qdd = self._grid(q, "q"), self._grid(qd, "qd"), self._grid(qdd, "qdd")
        if not (q.shape == qd.shape == qdd.shape):
            raise ValueError("q, qd, qdd must have the same shape")
        m, d = self._inverse if perturbation is None else self._inverse_pair(self.perturbed_model(perturbation))
        out = np.empty_like(q)
        for s in range(q.shape[0]):
            d.qpos[self.qpos_adr] = q[s]
            d.qvel[self.dof_adr] = qd[s]
            d.qacc[self.dof_adr] = qdd[s]
            mujoco.mj_inverse(m, d)
            out[s] = d.qfrc_inverse[self.dof_adr]
        return out

    def perturbed_model(self, perturbation: Perturbation | None = None) -> mujoco.MjModel:
        """A copy of the model with the perturbation's masses, inertias, damping and friction."""
        p = perturbation or Perturbation()
        if p.payload_mass != 0.0 and self.payload_body is None:
            raise ValueError("a payload perturbation needs the payload body (MujocoRobot(payload_body=...))")
        m = copy.deepcopy(self.model)
        payload = -1 if self.payload_body is None else mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.payload_body)
        for b in range(1, m.nbody):
            # the same relative change of mass and inertia: the body's density changes, its shape does not
            factor = 1.0 + (p.payload_mass if b == payload else p.link_mass)
            m.body_mass[b] *= factor
            m.body_inertia[b] *= factor
        m.dof_damping[self.dof_adr] = _per_joint(p.damping, self.n, "damping")
        m.dof_frictionloss[self.dof_adr] = _per_joint(p.friction, self.n, "friction")
        mujoco.mj_setConst(m, mujoco.MjData(m))
        return m

    # -------------------------------------------------------------------------------------------- closed loop
    def simulate(
        self,
        reference: PeriodicReference,
        springs: Sequence[SpringFunction | None] | None = None,
        kp=0.0,
        kd=0.0,
        *,
        cycles: int = 3,
        dt: float = 1e-3,
        perturbation: Perturbation | None = None,
        torque_limit=None,
        q0=None,
        qd0=None,
    ) -> SimulationResult:
        """Run the robot in closed loop over ``cycles`` periods of the reference (module docstring).

        Parameters
        ----------
        reference : the planned motion q_ref(t), qd_ref(t) and its feedforward u_ff(t) (PeriodicReference).
        springs : per joint, w_i(q_i) [N m | N] as a function of the joint coordinate (e.g. `hermite_spring`),
            or None for a joint without spring; None: no springs.
        kp, kd : PD gains [N m/rad, N m s/rad | N/m, N s/m], one value or one per joint (0: feedforward only).
        cycles : number of periods simulated; dt : time step [s], shortened to T / ceil(T / dt).
        perturbation : how the built robot differs from the design (None: not at all).
        torque_limit : (n,) motor torque bounds |u_i| <= limit_i [N m | N] (e.g. Robot.effort_max), or None.
        q0, qd0 : initial state (n,), by default the reference's at t = 0.
        """
        n = self.n
        if reference.n != n:
            raise ValueError(f"the reference has {reference.n} joints, the robot {n}")
        springs = [None] * n if springs is None else list(springs)
        if len(springs) != n:
            raise ValueError(f"springs needs one function (or None) per joint ({n}), got {len(springs)}")
        kp, kd = _per_joint(kp, n, "kp"), _per_joint(kd, n, "kd")
        limit = None if torque_limit is None else _per_joint(torque_limit, n, "torque_limit")
        if int(cycles) < 1:
            raise ValueError(f"cycles must be >= 1, got {cycles}")
        if not dt > 0:
            raise ValueError(f"time step must be > 0 s, got {dt}")
        p = perturbation or Perturbation()
        T = reference.period
        steps = int(np.ceil(T / dt - 1e-9))
        h = T / steps
        K = int(cycles) * steps
        tk = np.arange(steps) * h
        q_ref, qd_ref, _ = reference.sample(tk)
        u_ff = reference.mean_u(tk, tk + h)  # held over the step, with the planned impulse
        m = self.perturbed_model(p)
        m.opt.timestep = h
        d = mujoco.MjData(m)
        qa, da = self.qpos_adr, self.dof_adr
        d.qpos[qa] = q_ref[0] if q0 is None else self._grid(q0, "q0")[0]
        d.qvel[da] = qd_ref[0] if qd0 is None else self._grid(qd0, "qd0")[0]
        scale = 1.0 + float(p.spring_scale)
        sprung = [(i, int(da[i]), int(qa[i]), fn) for i, fn in enumerate(springs) if fn is not None]
        address = d._address

        def passive(m_, d_):
            if d_._address != address:  # another model simulated meanwhile keeps its own passive forces
                return
            qpos, f = d_.qpos, d_.qfrc_passive
            for _, dof, adr, fn in sprung:
                f[dof] += scale * fn(float(qpos[adr]))

        Q, V = np.empty((K + 1, n)), np.empty((K + 1, n))
        U_fb, U, W = np.empty((K, n)), np.empty((K, n)), np.zeros((K, n))
        qpos, qvel, applied = d.qpos, d.qvel, d.qfrc_applied
        warnings: list[str] = []  # MuJoCo's, which it would otherwise print and append to MUJOCO_LOG.TXT in the cwd
        with _CALLBACK_LOCK:
            previous, previous_warning = mujoco.get_mjcb_passive(), mujoco.get_mju_user_warning()
            mujoco.set_mjcb_passive(passive)
            mujoco.set_mju_user_warning(lambda message: warnings.append(str(message)))
            try:
                for k in range(K):
                    j = k % steps
                    q, v = qpos[qa], qvel[da]
                    Q[k], V[k] = q, v
                    fb = kp * (q_ref[j] - q) + kd * (qd_ref[j] - v)
                    u = u_ff[j] + fb
                    if limit is not None:
                        u = np.clip(u, -limit, limit)
                    applied[da] = u
                    U_fb[k], U[k] = fb, u
                    for i, _, adr, fn in sprung:
                        W[k, i] = scale * fn(float(qpos[adr]))
                    mujoco.mj_step(m, d)
                    if (j == steps - 1 or k % 256 == 255) and _diverged(d):
                        said = f" (MuJoCo: {warnings[0].strip()})" if warnings else ""
                        raise NumericsError(f"the MuJoCo simulation diverged by t = {(k + 1) * h:.6g} s{said}; lower the PD gains or the time step")
                Q[K], V[K] = qpos[qa], qvel[da]
            finally:
                mujoco.set_mjcb_passive(previous)
                mujoco.set_mju_user_warning(previous_warning)
        tile = lambda a: np.tile(a, (int(cycles), 1))  # noqa: E731
        q_ref_all, qd_ref_all = tile(q_ref), tile(qd_ref)
        err = Q[:K] - q_ref_all
        last = slice(K - steps, K)
        saturated = np.zeros(n) if limit is None else np.mean(np.abs(U) >= limit * (1 - 1e-12), axis=0)
        return SimulationResult(
            t=np.arange(K) * h,
            q=Q[:K],
            qd=V[:K],
            qdd=np.diff(V, axis=0) / h,
            q_ref=q_ref_all,
            qd_ref=qd_ref_all,
            error=err,
            u_ff=tile(u_ff),
            u_fb=U_fb,
            u=U,
            w=W,
            dt=h,
            steps_per_cycle=steps,
            cycles=int(cycles),
            rms_error=np.sqrt(np.mean(err[last] ** 2, axis=0)),
            peak_error=np.max(np.abs(err[last]), axis=0),
            peak_error_all=np.max(np.abs(err), axis=0),
            # (11), the held torques integrated exactly
            C_last_cycle=0.5 * h * float(np.sum(U[last] ** 2)),
            saturated=saturated,
        )
