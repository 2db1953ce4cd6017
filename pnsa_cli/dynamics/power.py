"""Mechanical and electrical power of the PNSA slider drive, and the summary metrics of the knee tasks.

Braun, Chalvet & Dahiya 2018, Section V (Figs. 7(d), 8(d): electrical motor power) and C.8 (an 81 %
efficient drive train: 90 % DC motor times 90 % ball screw). The slider moves the leaf-spring clamp; its
velocity is L0 dq_m/dt (q_m is the dimensionless slider position, L = L0 (1 - q_m), (20)), so the
mechanical power the motor delivers against the static slider force F_m of (21) is P = F_m L0 dq_m/dt.

Sign convention: F_m [N] is the force the motor must apply on the slider in the +q_m direction to hold
it (the reaction of the mechanism on the slider is -F_m); P > 0 is work done by the motor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def slider_power(F_m, q_m_dot, L0: float):
    """Mechanical slider power P = F_m * L0 * dq_m/dt [W]; F_m [N], q_m_dot [1/s], L0 [m]."""
    if not np.isfinite(L0) or L0 <= 0.0:
        raise ValueError(f"L0 must be a positive leaf length [m], got {L0!r}")
    return np.asarray(F_m, float) * L0 * np.asarray(q_m_dot, float)


def electrical_power(P_mech, efficiency: float, regenerative: bool = True):
    """Electrical power of the drive [W] for a mechanical slider power P_mech [W] and a drive efficiency [1].

    Motoring (P >= 0) draws P / efficiency. Braking (P < 0) returns efficiency * P to the supply when
    regenerative, else nothing is drawn (0 W; the energy is dissipated in the drive).
    """
    if not 0.0 < efficiency <= 1.0:
        raise ValueError(f"efficiency must lie in (0, 1], got {efficiency!r}")
    P = np.asarray(P_mech, float)
    braking = P * efficiency if regenerative else np.zeros_like(P)
    return np.where(P >= 0.0, P / efficiency, braking)


@dataclass(frozen=True)
class KneeMetrics:
    """Summary numbers of the dynamics stage (SI).

    swing_max_flexion [rad]: largest knee angle in the swing task (NaN: the knee ran past the modelled range, or
    the task could not start; likewise the other task numbers). stance_max_deflection [rad]: largest
    |q| in the stance task. sea_bound_max_rel_error_free / _contact: largest |computed - printed| /
    computed over the SEA grid for (15) / (16). stance_peak_power, swing_peak_power [W]: largest
    |electrical power| of the slider drive in each task.
    """

    swing_max_flexion: float
    stance_max_deflection: float
    sea_bound_max_rel_error_free: float
    sea_bound_max_rel_error_contact: float
    stance_peak_power: float
    swing_peak_power: float


def knee_metrics(stance, swing, sea_table) -> KneeMetrics:
    """Collect the metrics from a stance and a swing `TaskResult` and a `SEAStabilityTable`.

    Over the samples on the torque map (in_range): a task that left the map is judged by the stage's checks.
    A task that could not start (None: no stable posture at its first slider position) has NaN numbers, and so
    has the swing's flexion when the knee ran past the map.
    """
    nan = float("nan")
    st = None if stance is None else stance.in_range
    sw = None if swing is None else swing.in_range
    return KneeMetrics(
        # a swing that ran past the map flexed beyond what the model can say: NaN, never the range's edge
        swing_max_flexion=nan if swing is None or swing.left_range_at is not None else float(np.max(swing.q[sw])),
        stance_max_deflection=nan if stance is None else float(np.max(np.abs(stance.q[st]))),
        sea_bound_max_rel_error_free=float(sea_table.max_rel_error_free),
        sea_bound_max_rel_error_contact=float(sea_table.max_rel_error_contact),
        stance_peak_power=nan if stance is None else float(np.max(np.abs(stance.power_electrical[st]))),
        swing_peak_power=nan if swing is None else float(np.max(np.abs(swing.power_electrical[sw]))),
    )
