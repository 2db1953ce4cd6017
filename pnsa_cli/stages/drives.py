"""What the co-design's designs cost at the battery (issue 25): each joint's drive from robot.drives, and per design
the motor current, copper loss and electrical energy per cycle, in the units a builder decides in (J, W, A).

A thin adapter between the spec's `robot.drives` and pnsa_cli/robot/drivetrain.py: it resolves one Drive per
joint (named joints override an `all` entry), and turns a Table 2 design's samples (Schmit & Okada 2012: u =
u0 - w (13) on the report grid, with its quadrature weights) into the drive table, metrics and the motor-rating
check. The springs act between the links, not through the gearbox: the drive sees u, not u0.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.results import Check, Metric, Table
from pnsa_cli.robot.drivetrain import Drive, drive_energy, reflected_inertia


def resolve_drives(spec_drives, joint_names) -> tuple[list[Drive] | None, list[tuple[str, str]]]:
    """(one Drive per joint in URDF order, or None; spec problems) of robot.drives."""
    if spec_drives is None:
        return None, []
    names = list(joint_names)
    unknown = [k for k in spec_drives if k != "all" and k not in names]
    if unknown:
        return None, [(f"robot.drives.{k}", f"unknown joint (have: {', '.join(names)}; or `all` for every joint)") for k in unknown]
    missing = [n for n in names if n not in spec_drives and "all" not in spec_drives]
    if missing:
        return None, [("robot.drives", f"no drive for joint(s) {', '.join(missing)}: name every joint, or give an `all` entry")]
    out = []
    for n in names:
        d = spec_drives.get(n, spec_drives.get("all"))
        out.append(Drive(ratio=d.ratio, torque_constant=d.torque_constant, resistance=d.resistance, rotor_inertia=d.rotor_inertia,
                         coulomb=d.friction.coulomb, viscous=d.friction.viscous, efficiency=d.efficiency,
                         regenerative=d.regenerative, continuous_torque=d.continuous_torque))  # fmt: skip
    return out, []


def drive_outputs(comp, robot, drives: list[Drive], rotor_in_dynamics: bool, design: tuple[str, str]) -> tuple[Table, list[Metric], list[Check]]:
    """The drive table, metrics and motor-rating check of every Table 2 design (design: the co-design's row)."""
    names = list(robot.joint_names)  # energies are J whatever the joint; a motor's torque is N m (its shaft turns)
    # a design whose dynamics carry the rotors (the joule objective) has n^2 J_m qdd in its u: the gearbox delivers
    # only the rest to the links, and the rotor's own torque is the drive model's (before the gearbox, no losses)
    rotor = reflected_inertia(drives) if rotor_in_dynamics else np.zeros(len(drives))
    rows, metrics, energies = [], [], {}
    for r in comp.results:
        e = drive_energy(drives, r.qd, r.qdd, r.u - rotor * r.qdd, r.weights)
        energies[(r.trajectory, r.design)] = e
        for i in range(robot.n):
            rows.append({"design": r.design, "trajectory": r.trajectory, "joint": i + 1, "energy": float(e.energy[i]),
                         "energy_regen": float(e.energy_regen[i]), "energy_no_regen": float(e.energy_no_regen[i]),
                         "joule_energy": float(e.joule_energy[i]), "joint_work": float(e.joint_work[i]),
                         "mean_power": float(e.energy[i]) / e.period, "peak_current": float(e.peak_current[i]),
                         "rms_current": float(e.rms_current[i]), "rms_motor_torque": float(e.rms_motor_torque[i]),
                         "continuous_torque": float(e.continuous_torque[i]), "rated": bool(np.isfinite(e.continuous_torque[i]))})  # fmt: skip
        tag = f"{r.design}_{r.trajectory}"
        metrics += [
            Metric(f"energy_{tag}", e.total_energy, "J", "electrical energy per cycle of every drive (robot.drives; with or without "
                   "regeneration as each drive says)"),
            Metric(f"mean_power_{tag}", e.total_energy / e.period, "W", "that energy over the period: the supply's mean power"),
            Metric(f"joule_energy_{tag}", e.total_joule_energy, "J", "copper loss per cycle, sum of R i^2 dt"),
        ]  # fmt: skip
    # the saving is counted from no springs on the task's own motion: the initial trajectory, or the given one (a
    # recorded task has no other)
    base = energies[("initial", "none")] if ("initial", "none") in energies else energies[(design[1], "none")]
    best = energies[(design[1], design[0])]
    if base.total_energy > 0:
        metrics.append(Metric(f"energy_saving_nonlinear_{design[1]}", 1.0 - best.total_energy / base.total_energy, "1",
                              "relative electrical energy saved per cycle by the co-designed springs and trajectory"))  # fmt: skip
    frame = pd.DataFrame(rows)
    table = Table(
        frame,
        {"design": "none|linear|nonlinear", "trajectory": "|".join(dict.fromkeys(r.trajectory for r in comp.results)), "joint": "1",
         "energy": "J", "energy_regen": "J",
         "energy_no_regen": "J", "joule_energy": "J", "joint_work": "J", "mean_power": "W", "peak_current": "A", "rms_current": "A",
         "rms_motor_torque": "Nm at the motor", "continuous_torque": "Nm at the motor", "rated": "bool"},
        "each design's drives over one cycle (robot.drives): electrical energy (the drive's own choice of regeneration, and "
        "both), copper loss, the actuator's work on the joint, mean electrical power, peak and RMS current, RMS motor "
        "torque against the motor's continuous rating (NaN, rated false: none given)"
        + ("; the rotors' n^2 J_m are in the dynamics (codesign.objective: joule)" if rotor_in_dynamics else ""),
    )  # fmt: skip
    checks = []
    rated = np.isfinite(best.continuous_torque)
    if rated.any():
        ratio = np.where(rated, best.torque_ratio, 0.0)
        j = int(np.argmax(ratio))
        over = [f"{names[i]} {best.rms_motor_torque[i]:.3g} > {best.continuous_torque[i]:.3g} N m" for i in range(robot.n) if rated[i] and ratio[i] > 1]
        checks.append(Check(
            "motor_rating", "fail" if over else "pass",
            f"the co-design's motors run above their continuous rating (RMS torque): {'; '.join(over)}: they overheat" if over
            else f"every rated motor runs within its continuous torque (largest use: {names[j]} at {ratio[j]:.0%} RMS)",
            float(ratio[j]), 1.0, "1",
        ))  # fmt: skip
    return table, metrics, checks
