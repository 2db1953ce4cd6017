"""Validate stage: the co-designed robot in MuJoCo, closed loop, nominal and perturbed (issue 25).

Schmit & Okada 2012 predict the actuator torque u = u0 - w (13) of each design from the rigid-body model (1),
(12) and rate it by C = 1/2 int |u|^2 dt (11). Here MuJoCo, which compiles the same URDF with its own importer
(pnsa_cli/simulation/mujoco_sim.py), runs each Table 2 design: the designed springs w_i(q_i) as passive joint
torques, the design's feedforward u plus a PD loop on its planned motion, for several cycles. A Monte Carlo over
how a built robot differs (link masses, a spring constant off its nominal, joint damping and Coulomb friction)
says how much of the predicted saving survives; every design sees the same draws, so the savings are paired.
Energy is the drives' electrical energy per cycle when robot.drives is given (the rotors' inertia then in the
simulated robot too), else the actuators' positive mechanical work.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.codesigned import joint_types, spring_nodes, sprung_joints, trajectory_label
from pnsa_cli.stages.common import Stage
from pnsa_cli.stages.drives import resolve_drives
from pnsa_cli.stages.task import per_joint, robot_of
from pnsa_cli.units import column_unit
from pnsa_cli.units import per_joint as units_by_joint

STEPS_PER_CYCLE = 2000  # the default step: the period in 2000 steps, rounded to a whole number per trajectory interval
LOOP_STEPS = 50  # steps per period of the PD loop's bandwidth, at least
TRACKING_POINTS = 400  # samples per joint and design of the tracking table (the last cycle, evenly thinned)


def _reference(traj: pd.DataFrame, design: str, trajectory: str, n: int, period: float, n_t: int, rotor: np.ndarray):
    """The design's planned motion and feedforward (with the rotor torque rotor qdd its model left out)."""
    from pnsa_cli.simulation.mujoco_sim import PeriodicReference

    rows = traj[(traj.design == design) & (traj.trajectory == trajectory)]
    cols = {k: np.column_stack([rows[rows.joint == j].sort_values("t")[k].to_numpy() for j in range(1, n + 1)])
            for k in ("q", "qd", "qdd", "u")}  # fmt: skip
    t = rows[rows.joint == 1].sort_values("t").t.to_numpy()
    weights = rows[rows.joint == 1].sort_values("t").weight.to_numpy()
    ref = PeriodicReference(period, t, cols["q"], cols["qd"], cols["u"] + rotor * cols["qdd"], cols["qdd"], np.linspace(0.0, period, n_t + 1))
    return ref, cols, weights


def _springs(up: StageOutput, design: str, trajectory: str, n: int) -> list:
    from pnsa_cli.simulation.mujoco_sim import hermite_spring

    springs: list = [None] * n
    if design == "none":
        return springs
    for joint, _ in sprung_joints(up):
        y, lo, hi, n_int = spring_nodes(up, design, trajectory, joint)
        springs[joint - 1] = hermite_spring(y, lo, hi, n_int)
    return springs


MIN_BANDWIDTH = 5.0  # Hz: a position loop of a robot joint; below it a slow task's loop cannot hold an arm up (the paper
# arm, unstable about its lifted postures at ~0.6 Hz, strayed 1.9 rad at 0.5 Hz = 10 / T)


def bandwidth(v, period: float) -> float:
    """The PD loop's bandwidth [Hz]: the spec's, or ten times the task's frequency and at least MIN_BANDWIDTH."""
    return float(v.bandwidth) if v.bandwidth is not None else max(10.0 / period, MIN_BANDWIDTH)


def _gains(v, robot, q_mean: np.ndarray, armature: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """kp, kd per joint: the spec's, or a PD loop of the bandwidth on the mass matrix's diagonal (rotors included) at the
    mean posture."""
    if v.kp is not None:
        names = list(robot.joint_names)
        return per_joint(v.kp, names, "validate.kp", None)[0], per_joint(v.kd, names, "validate.kd", None)[0]
    import pinocchio as pin

    A = np.diag(pin.crba(robot.model, robot.model.createData(), q_mean)).copy() + armature
    w = 2.0 * np.pi * bandwidth(v, period)
    return A * w * w, 2.0 * v.damping_ratio * A * w


def _energy(drives, qd, qdd, u, weights) -> float:
    """Per cycle [J]: the drives' electrical energy, or without drives the actuators' positive mechanical work int max(u qd, 0)."""
    if drives is None:
        return float(weights @ np.sum(np.maximum(u * qd, 0.0), axis=1))
    from pnsa_cli.robot.drivetrain import drive_energy

    return drive_energy(drives, qd, qdd, u, weights).total_energy


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Each design in MuJoCo: nominal and under the Monte Carlo's perturbations; tracking, torque, C and energy."""
    from pnsa_cli.robot.drivetrain import reflected_inertia
    from pnsa_cli.simulation.mujoco_sim import MujocoRobot, Perturbation, PerturbationRanges
    v, up, cd = spec.validate, inputs["codesign"], spec.codesign
    robot = robot_of(spec)
    n, T = robot.n, float(spec.task.period)
    drives = resolve_drives(spec.robot.drives, list(robot.joint_names))[0]
    joule = cd.objective == "joule"
    # The built robot has its rotors: their reflected inertia n^2 J_m is in the simulated dynamics whenever drives are
    # given. A design that left it out (objective effort) gets it in its feedforward, as a controller that knows its
    # motors would, and its torque is judged without it, like its prediction; the joule objective's design has it in
    # its dynamics already. The energy is the drive model's on the links' share u - n^2 J_m qdd (the rotor's own
    # torque is the drive's, before the gearbox).
    armature = reflected_inertia(drives) if drives is not None else np.zeros(n)
    extra = armature if not joule else np.zeros(n)  # the rotor torque the design's u lacks
    in_design = armature - extra  # the rotor torque the design's u carries (joule): the links get u less it
    mj = MujocoRobot(spec.robot.urdf_xml, robot.joint_names, armature=armature)
    # the step: about STEPS_PER_CYCLE a period, and short against the PD loop (a held torque's loop of bandwidth f is
    # stable for dt << 1 / f: at dt = 1 / (20 f) the paper arm's loop diverged, at 1 / (100 f) it tracks to 2e-6 rad)
    per = int(np.ceil(max(STEPS_PER_CYCLE, T * LOOP_STEPS * bandwidth(v, T)) / cd.time_intervals))
    dt = T / (cd.time_intervals * per) if v.time_step is None else float(v.time_step)
    p = v.perturbations
    draws = PerturbationRanges(link_mass=p.range_of("link_mass"), spring_scale=p.range_of("spring"), damping=tuple(p.damping),
                               friction=tuple(p.friction), seed=p.seed).sample(p.samples, n_joints=n)  # fmt: skip
    samples = (Perturbation(), *draws)
    traj = up.tables["trajectory"].frame
    tick = progress(f"MuJoCo: {len(v.designs)} designs x {len(samples)} samples")
    rows, tracking = [], []
    for k, design in enumerate(v.designs):
        ref, cols, weights = _reference(traj, design, trajectory_label(up, v.trajectory), n, T, cd.time_intervals, extra)
        springs = _springs(up, design, v.trajectory, n)
        kp, kd = _gains(v, robot, cols["q"].mean(axis=0), armature, T)
        pred_C = 0.5 * float(weights @ np.sum(cols["u"] ** 2, axis=1))
        pred_E = _energy(drives, cols["qd"], cols["qdd"], cols["u"] - in_design * cols["qdd"], weights)
        for s, pert in enumerate(samples):
            sim = mj.simulate(ref, springs, kp, kd, cycles=v.cycles, dt=dt, perturbation=pert)
            last = sim.last_cycle
            u_motor = sim.u[last] - extra * sim.qdd[last]  # judged like the design's u: the rotor in it only where it is in the design
            # a torque held over a step does its work at the step's mean speed (the start's would bias the rotor's
            # energy by -n^2 J_m sum(dv^2)/2 a cycle: 4 % of a pendulum's here)
            qd_mid = sim.qd[last] + 0.5 * sim.dt * sim.qdd[last]
            E = _energy(drives, qd_mid, sim.qdd[last], u_motor - in_design * sim.qdd[last], sim.last_cycle_weights)
            rows.append({
                "design": design, "sample": s, "link_mass": float(pert.link_mass), "spring_scale": float(pert.spring_scale),
                "damping": float(np.mean(pert.damping)), "friction": float(np.mean(pert.friction)), "predicted_C": pred_C,
                "simulated_C": 0.5 * sim.dt * float(np.sum(u_motor**2)), "predicted_energy": pred_E, "simulated_energy": E,
                "tracking_rms": float(np.max(sim.rms_error)), "tracking_peak": float(np.max(sim.peak_error)),
            })  # fmt: skip
            if s == 0:
                tracking.append(_tracking_rows(design, sim))
            tick(k * len(samples) + s + 1, len(v.designs) * len(samples))
    summary = pd.DataFrame(rows)
    types = joint_types(up)
    tables = {
        "summary": Table(
            summary,
            {"design": "none|linear|nonlinear", "sample": "1", "link_mass": "1", "spring_scale": "1", "damping": "N m s/rad (N s/m prismatic)",
             "friction": "Nm (N prismatic)", "predicted_C": column_unit("cost", types), "simulated_C": column_unit("cost", types),
             "predicted_energy": "J", "simulated_energy": "J", "tracking_rms": column_unit("position", types),
             "tracking_peak": column_unit("position", types)},
            "each design in MuJoCo (closed loop: feedforward u plus PD, the designed springs passive), sample 0 nominal, the others "
            "the Monte Carlo's draws (the same for every design): relative link-mass and spring changes, mean joint damping and "
            "friction; C (11) and the energy per cycle predicted and over the last simulated cycle; tracking error, worst joint "
            + ("(energy: the drives' electrical energy)" if drives is not None else "(energy: the actuators' positive mechanical work)"),
        ),
        "tracking": Table(
            pd.concat(tracking, ignore_index=True),
            {"design": "none|linear|nonlinear", "t": "s", "joint": "1", "q_ref": column_unit("position", types), "q": column_unit("position", types),
             "error": column_unit("position", types), "u_predicted": column_unit("effort", types), "u": column_unit("effort", types)},
            "the nominal simulation's last cycle: planned and simulated joint coordinate, their difference, the planned "
            "feedforward and the motor torque the loop applied",
            units_by_joint({"q_ref": "position", "q": "position", "error": "position", "u_predicted": "effort", "u": "effort"}, types),
        ),
    }  # fmt: skip
    metrics, checks = _judge(summary, spec.limits.saving_retained, types)
    notes = [
        f"MuJoCo {_mujoco_version()}: the URDF compiled by MuJoCo's own importer; RK4, {dt * 1e3:.3g} ms steps ({int(round(T / dt))} per "
        f"cycle), {v.cycles} cycles, the last one judged; PD gains kp {_fmt(kp)}, kd {_fmt(kd)} "
        + ("(the spec's)." if v.kp is not None else f"({bandwidth(v, T):.3g} Hz, zeta {v.damping_ratio:g}, on A(q) at the mean posture)."),
        f"Monte Carlo: {p.samples} samples (seed {p.seed}): link masses {_range(p.range_of('link_mass'))}, springs "
        f"{_range(p.range_of('spring'))}, damping "
        f"{p.damping[0]:g}..{p.damping[1]:g}, Coulomb friction {p.friction[0]:g}..{p.friction[1]:g} (joint units).",
        ("Energy: the drives of robot.drives, with the rotors' inertia in the simulated robot." if drives is not None
         else "Energy: without robot.drives, the actuators' positive mechanical work per cycle (no motor model)."),
    ]
    return StageOutput(tables=tables, metrics=metrics, notes=notes, checks=checks)


def _range(r: tuple[float, float]) -> str:
    return f"+-{r[1]:.0%}" if r[0] == -r[1] else f"{r[0]:+.0%}..{r[1]:+.0%}"


def _mujoco_version() -> str:
    import mujoco

    return mujoco.__version__


def _fmt(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.3g}" for x in values) + "]"


def _tracking_rows(design: str, sim) -> pd.DataFrame:
    last = np.arange(sim.t.size)[sim.last_cycle]
    pick = last[np.unique(np.linspace(0, last.size - 1, TRACKING_POINTS).round().astype(int))]
    t0 = sim.t[last[0]]
    frames = [pd.DataFrame({"design": design, "t": sim.t[pick] - t0, "joint": i + 1, "q_ref": sim.q_ref[pick, i], "q": sim.q[pick, i],
                            "error": sim.error[pick, i], "u_predicted": sim.u_ff[pick, i], "u": sim.u[pick, i]})
              for i in range(sim.q.shape[1])]  # fmt: skip
    return pd.concat(frames, ignore_index=True)


def _judge(summary: pd.DataFrame, retained_limit: float, types) -> tuple[list[Metric], list[Check]]:
    """Metrics per design (nominal), and the saving the median sample keeps of the predicted one."""
    metrics, checks = [], []
    nominal = summary[summary["sample"] == 0].set_index("design")
    pos = column_unit("position", types)
    for d, r in nominal.iterrows():
        metrics += [
            Metric(f"tracking_peak_{d}", float(r.tracking_peak), pos, "largest tracking error of the nominal simulation, worst joint"),
            Metric(f"simulated_C_ratio_{d}", float(r.simulated_C / r.predicted_C), "1", "nominal simulated C (11) over the predicted"),
            Metric(f"simulated_energy_{d}", float(r.simulated_energy), "J", "energy per cycle of the nominal simulation"),
        ]
    worst = float(nominal.tracking_peak.max())
    checks.append(Check(
        "nominal_tracking", "pass" if worst <= 1e-3 else "warn",
        f"unperturbed, the simulated robot follows the plan to {worst:.2g} ({pos}) at worst: MuJoCo and the design model agree"
        if worst <= 1e-3 else f"unperturbed, the simulated robot strays {worst:.3g} ({pos}) from the plan: the design's model and "
        "MuJoCo's disagree, or the PD loop is too soft for the step (validate.bandwidth, validate.time_step)",
        worst, 1e-3, pos,
    ))  # fmt: skip
    if {"none", "nonlinear"} <= set(summary.design):
        none = summary[summary.design == "none"].set_index("sample")
        nl = summary[summary.design == "nonlinear"].set_index("sample")
        predicted = float(none.predicted_C.iloc[0] - nl.predicted_C.iloc[0])
        kept = (none.simulated_C - nl.simulated_C) / predicted
        kept = kept[kept.index > 0] if len(kept) > 1 else kept  # the Monte Carlo's samples (the nominal one alone without any)
        median = float(np.median(kept))
        metrics += [
            Metric("saving_predicted", predicted / float(none.predicted_C.iloc[0]), "1", "predicted relative saving of C (11), nonlinear over none"),
            Metric("saving_retained_median", median, "1", "median over the perturbed samples of the simulated saving over the predicted"),
            Metric("saving_retained_min", float(kept.min()), "1", "the worst sample's share of the predicted saving"),
        ]  # fmt: skip
        e_pred = float(none.predicted_energy.iloc[0] - nl.predicted_energy.iloc[0])
        if e_pred != 0.0:  # the energy a builder pays: does its saving survive too? (reported; the verdict judges C)
            e_kept = (none.simulated_energy - nl.simulated_energy) / e_pred
            e_kept = e_kept[e_kept.index > 0] if len(e_kept) > 1 else e_kept
            metrics += [
                Metric("energy_saving_predicted", e_pred, "J", "predicted energy saved per cycle, nonlinear over none"),
                Metric("energy_saving_retained_median", float(np.median(e_kept)), "1", "median over the samples of the simulated "
                       "energy saving over the predicted (negative: the springs cost energy there)"),
            ]  # fmt: skip
        ok = median >= retained_limit
        checks.append(Check(
            "saving_retained", "pass" if ok else "fail",
            f"the nonlinear springs keep {median:.0%} of their predicted C (11) saving in the median of {len(kept)} "
            f"{'perturbed ' if 0 not in kept.index else ''}samples "
            f"(worst {kept.min():.0%}; limits.saving_retained {retained_limit:.0%})",
            median, float(retained_limit), "1",
        ))  # fmt: skip
    return metrics, checks


STAGE = Stage(
    name="validate",
    run=run,
    figures="pnsa_cli.report.figures.validate",
    section="validate",
    reads=("validate", "limits.saving_retained", "robot", "task", "codesign"),
    needs=("codesign",),
    tables=("summary", "tracking"),
    requires=("robot", "task", "codesign"),
    key_metrics=("saving_retained_median", "tracking_peak_nonlinear"),
)
