"""Electric drivetrain of a joint: DC motor and gearbox between a joint's actuator torque and its supply.

Schmit & Okada 2012 rate a design by C = ½∫‖u‖² dt (11), the actuator torque u = u0 - w (13) with u0 the
inverse dynamics (12) and w the parallel spring torque.  A builder pays joules, not N² m² s: this module
turns u into what the motor and its supply see, per joint i (index dropped below).

Model (one motor per joint, rigid gearbox, SI units)
-----------------------------------------------------
* Gear ratio n: motor angle per joint coordinate, θ_m = n q, ω_m = n qd [rad/s].  Revolute joints:
  n [rad/rad], u [N m].  Prismatic joints (ball screw, rack, cable drum): n [rad/m], u [N]; then
  u/n is still a motor torque in N m and n² J_m a mass in kg.
* Joint friction, on the output side of the gearbox (where MuJoCo's ``dof_damping`` and
  ``dof_frictionloss`` act, and where robot identification such as Gaz et al. 2019 puts it):
  τ_f = coulomb sign(qd) + viscous qd, coulomb [N m at the joint, N for prismatic], viscous
  [N m s/rad at the joint, N s/m]; no friction at qd = 0 (static friction is not modelled).
  The gearbox delivers τ_out = u + τ_f.
* Gearbox of efficiency η (its losses, speed-independent): the torque it needs at its input is
  τ_g = τ_out / (n η) while the motor drives the joint (τ_out qd >= 0, holding a load at rest included),
  τ_g = τ_out η / n while the joint back-drives the motor (τ_out qd < 0): the losses always oppose the
  power flow, so a lowered load returns only η of its work to the motor.
* Motor: τ_m = J_m n qdd + τ_g [N m] (the rotor, inertia J_m [kg m²], is accelerated before the gearbox),
  current i = τ_m / k_t [A] with the torque constant k_t [N m/A] (= back-EMF constant in SI units,
  V s/rad), winding resistance R [Ohm]:
      Joule loss            P_J  = R i²                 [W]
      shaft power           P_m  = τ_m ω_m              [W]
      electrical power      P_el = R i² + τ_m ω_m       [W]  (= v i with v = R i + k_t ω_m; inductance
                                                               ignored: periodic motion, zero mean)
  Electrical energy per cycle: ∫P_el dt with regeneration (a supply that takes power back), or
  ∫max(P_el, 0) dt without (braking power burnt in a resistor or the driver).
* The rotor seen from the joint is an extra diagonal inertia n² J_m [kg m² or kg]: its torque
  n² J_m qdd adds to u0 of (12) (`reflected_inertia_torque`; MuJoCo's ``dof_armature``).

Joule objective
---------------
With η = 1, no friction and no rotor, the Joule loss of joint i is R_i (u_i / (k_t,i n_i))², so the
copper loss per cycle is J = Σ_i c_i ∫u_i² dt with c_i = R_i / (k_t,i n_i)² [W/(N m)², W/N² for a
prismatic joint]: a per-joint weighting of C (11), J = Σ_i 2 c_i C_i.  It is quadratic in u = u0 - w,
and (13) decouples the joints (the spring design's K is block diagonal), so the closed form of the
springs (44)/(62) holds unchanged: joint i's optimal spring under J is the C-optimal spring with the
curvature weight λ_i / c_i (identical for λ_i = 0); only the trajectory's trade-off between joints changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pnsa_cli.tolerances import DRIVE_HOLD_SPEED


@dataclass(frozen=True)
class Drive:
    """One joint's motor and gearbox (units in the module docstring; revolute / prismatic).

    ratio n [rad/rad | rad/m] > 0; torque_constant k_t [N m/A] > 0; resistance R [Ohm] >= 0;
    rotor_inertia J_m [kg m²] >= 0 (set 0 if u already holds the reflected inertia);
    coulomb [N m | N] >= 0 and viscous [N m s/rad | N s/m] >= 0 joint friction at the gearbox output;
    efficiency η in (0, 1]; regenerative: whether the supply takes back power (selects `energy`);
    continuous_torque: the motor's rated continuous torque at its shaft [N m] (datasheet), or None.
    """

    ratio: float
    torque_constant: float
    resistance: float
    rotor_inertia: float = 0.0
    coulomb: float = 0.0
    viscous: float = 0.0
    efficiency: float = 1.0
    regenerative: bool = True
    continuous_torque: float | None = None

    def __post_init__(self):
        for name in ("ratio", "torque_constant", "resistance", "rotor_inertia", "coulomb", "viscous", "efficiency"):
            if not np.isfinite(float(getattr(self, name))):
                raise ValueError(f"drive {name} must be finite, got {getattr(self, name)}")
        checks = (
            (self.ratio > 0, f"gear ratio n must be > 0 (motor rad per joint rad or m), got {self.ratio}"),
            (self.torque_constant > 0, f"torque constant k_t must be > 0 N m/A, got {self.torque_constant}"),
            (self.resistance >= 0, f"winding resistance R must be >= 0 Ohm, got {self.resistance}"),
            (self.rotor_inertia >= 0, f"rotor inertia J_m must be >= 0 kg m^2, got {self.rotor_inertia}"),
            (self.coulomb >= 0, f"Coulomb friction must be >= 0 N m, got {self.coulomb}"),
            (self.viscous >= 0, f"viscous friction must be >= 0 N m s/rad, got {self.viscous}"),
            (0 < self.efficiency <= 1, f"gearbox efficiency must lie in (0, 1], got {self.efficiency}"),
            (self.continuous_torque is None or self.continuous_torque > 0,
             f"continuous torque rating must be > 0 N m, got {self.continuous_torque}"),
        )  # fmt: skip
        for ok, message in checks:
            if not ok:
                raise ValueError(message)


@dataclass(frozen=True)
class DriveSeries:
    """The drivetrain at each of S samples, (S, n) per joint.

    tau_out: torque the gearbox delivers, u + friction [N m | N]; driving: bool, τ_out qd >= 0 (else back-driven);
    tau_m: motor torque [N m]; omega_m: motor speed [rad/s]; current [A]; joule_power R i² [W];
    shaft_power τ_m ω_m [W]; joint_power u qd, the actuator's power into the joint [W];
    electrical_power P_el = R i² + τ_m ω_m [W].
    """

    tau_out: np.ndarray
    driving: np.ndarray
    tau_m: np.ndarray
    omega_m: np.ndarray
    current: np.ndarray
    joule_power: np.ndarray
    shaft_power: np.ndarray
    joint_power: np.ndarray
    electrical_power: np.ndarray


@dataclass(frozen=True)
class DriveEnergy:
    """Per-cycle figures of the drives, (n,) per joint and summed over joints.

    period T = Σ weights [s]; series: the DriveSeries they come from;
    energy_regen = ∫P_el dt and energy_no_regen = ∫max(P_el, 0) dt [J]; energy: each drive's own
    (regenerative or not) [J]; joule_energy ∫R i² dt [J]; joint_work ∫u qd dt [J];
    peak_current max|i| over the samples [A]; rms_current sqrt(∫i² dt / T) [A];
    rms_motor_torque sqrt(∫τ_m² dt / T) [N m]; continuous_torque the ratings [N m] (nan: none given);
    torque_ratio rms_motor_torque / continuous_torque (nan: no rating); within_rating: ratio <= 1
    (True where there is no rating); total_energy, total_energy_regen, total_energy_no_regen,
    total_joule_energy [J]: sums over joints.
    """

    period: float
    series: DriveSeries
    energy_regen: np.ndarray
    energy_no_regen: np.ndarray
    energy: np.ndarray
    joule_energy: np.ndarray
    joint_work: np.ndarray
    peak_current: np.ndarray
    rms_current: np.ndarray
    rms_motor_torque: np.ndarray
    continuous_torque: np.ndarray
    torque_ratio: np.ndarray
    within_rating: np.ndarray

    @property
    def total_energy(self) -> float:
        return float(self.energy.sum())

    @property
    def total_energy_regen(self) -> float:
        return float(self.energy_regen.sum())

    @property
    def total_energy_no_regen(self) -> float:
        return float(self.energy_no_regen.sum())

    @property
    def total_joule_energy(self) -> float:
        return float(self.joule_energy.sum())


def _column(drives: Sequence[Drive], name: str) -> np.ndarray:
    return np.array([float(getattr(d, name)) for d in drives])


def _samples(a, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1 and n == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (S, {n}), one column per drive, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def _weights(weights, S: int) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    if w.shape != (S,):
        raise ValueError(f"quadrature weights must have shape ({S},), one per sample, got {w.shape}")
    if np.any(w < 0) or not np.all(np.isfinite(w)) or not w.sum() > 0:
        raise ValueError("quadrature weights must be finite, >= 0 and sum to a positive period [s]")
    return w


def reflected_inertia(drives: Sequence[Drive]) -> np.ndarray:
    """n² J_m per joint (n,) [kg m² for a revolute joint, kg for a prismatic one]: the rotor seen from the joint."""
    return _column(drives, "ratio") ** 2 * _column(drives, "rotor_inertia")


def reflected_inertia_torque(drives: Sequence[Drive], qdd) -> np.ndarray:
    """n² J_m qdd (S, n) [N m | N]: the torque the rotors add to u0 of (12) at accelerations qdd (S, n) [rad/s² | m/s²]."""
    qdd = _samples(qdd, len(drives), "qdd")
    return qdd * reflected_inertia(drives)[None, :]


def drive_series(drives: Sequence[Drive], qd, qdd, u) -> DriveSeries:
    """The drive model of the module docstring at S samples.

    Parameters
    ----------
    drives : one Drive per joint (n).
    qd, qdd : (S, n) joint velocities [rad/s | m/s] and accelerations [rad/s² | m/s²].
    u : (S, n) actuator torque the joint needs [N m | N], e.g. u = u0 - w of (13) (springs excluded:
        a parallel spring acts between the links, not through the gearbox).
    """
    n = len(drives)
    if n == 0:
        raise ValueError("no drives given")
    qd, qdd, u = _samples(qd, n, "qd"), _samples(qdd, n, "qdd"), _samples(u, n, "u")
    if not (qd.shape == qdd.shape == u.shape):
        raise ValueError(f"qd, qdd and u must have the same shape, got {qd.shape}, {qdd.shape}, {u.shape}")
    ratio, eta, kt, R = (_column(drives, k) for k in ("ratio", "efficiency", "torque_constant", "resistance"))
    tau_out = u + _column(drives, "coulomb") * np.sign(qd) + _column(drives, "viscous") * qd
    # holding a load at rest draws like driving it; a simulated rest is a speed of rounding noise, not a back-drive
    driving = (tau_out * qd >= 0.0) | (np.abs(qd) <= DRIVE_HOLD_SPEED)
    tau_g = np.where(driving, tau_out / (ratio * eta), tau_out * eta / ratio)
    tau_m = _column(drives, "rotor_inertia") * ratio * qdd + tau_g
    omega_m = ratio * qd
    current = tau_m / kt
    joule = R * current**2
    shaft = tau_m * omega_m
    return DriveSeries(
        tau_out=tau_out,
        driving=driving,
        tau_m=tau_m,
        omega_m=omega_m,
        current=current,
        joule_power=joule,
        shaft_power=shaft,
        joint_power=u * qd,
        electrical_power=joule + shaft,
    )


def drive_energy(drives: Sequence[Drive], qd, qdd, u, weights) -> DriveEnergy:
    """Energy, currents and torque rating of the drives over one period of a periodic motion.

    qd, qdd, u as in `drive_series`; weights (S,) quadrature weights [s] of the samples over one period,
    ∫f dt = weights @ f (a DesignResult's ``weights``; for a fixed step dt, all dt).  The joint angle q
    does not enter: losses depend on speed, acceleration and torque only.
    """
    s = drive_series(drives, qd, qdd, u)
    w = _weights(weights, s.current.shape[0])
    T = float(w.sum())
    rating = np.array([np.nan if d.continuous_torque is None else float(d.continuous_torque) for d in drives])
    regen = w @ s.electrical_power
    no_regen = w @ np.maximum(s.electrical_power, 0.0)
    rms_tau = np.sqrt(w @ s.tau_m**2 / T)
    ratio = rms_tau / rating
    return DriveEnergy(
        period=T,
        series=s,
        energy_regen=regen,
        energy_no_regen=no_regen,
        energy=np.where([d.regenerative for d in drives], regen, no_regen),
        joule_energy=w @ s.joule_power,
        joint_work=w @ s.joint_power,
        peak_current=np.max(np.abs(s.current), axis=0),
        rms_current=np.sqrt(w @ s.current**2 / T),
        rms_motor_torque=rms_tau,
        continuous_torque=rating,
        torque_ratio=ratio,
        within_rating=np.where(np.isnan(rating), True, ratio <= 1.0),
    )


def joule_weights(drives: Sequence[Drive]) -> np.ndarray:
    """c_i = R_i / (k_t,i n_i)² per joint (n,) [W/(N m)² revolute, W/N² prismatic]: the Joule objective's weights."""
    return _column(drives, "resistance") / (_column(drives, "torque_constant") * _column(drives, "ratio")) ** 2


def joule_objective(drives: Sequence[Drive], u, weights) -> float:
    """J = Σ_i R_i/(k_t,i n_i)² ∫u_i² dt [J] from samples u (S, n) [N m | N] and quadrature weights (S,) [s].

    The copper loss per cycle of ideal gearboxes (η = 1) without friction or rotor inertia; a weighted C (11).
    """
    u = _samples(u, len(drives), "u")
    w = _weights(weights, u.shape[0])
    return float(joule_weights(drives) @ (w @ u**2))
