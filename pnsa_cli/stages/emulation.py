"""Emulation stage: one PNSA (Braun 2018) as the programmable nonlinear spring of a co-designed joint
(Schmit & Okada 2012), issue 15.

From the calibrated actuator and the codesign stage's spring w(q_j) and time law q_j(t), u0(t) of one
joint: the exact torque map over the PNSA angles the task reaches (17)-(21), (24)-(25); the slider
schedule q_m(q_j) that makes the PNSA deliver w (emulation/schedule.py); the slider's force, speed,
power and energy along the task (emulation/energy.py); and a slider law q_m(t) optimised in time for
the actuator effort (11) plus the slider's energy (emulation/programmable.py). The comparison puts
them beside no spring, the best passive linear spring and the passive co-designed spring (the spool)
on the same trajectory; with `co_optimise`, the slider law and the trajectory are also optimised
together (emulation/cooptimise.py), a row on its own trajectory with the whole robot's C (11) beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from pnsa_cli.dynamics.models import TorqueMap
from pnsa_cli.emulation.cooptimise import CoOptimised, SliderLaw, co_optimise
from pnsa_cli.emulation.energy import (
    CycleSummary,
    JointDrive,
    TaskEvaluation,
    TimeLaw,
    best_affine_spring,
    evaluate_task,
    passive_summary,
    schedule_task,
)
from pnsa_cli.emulation.maps import ExactComposite, SliderDrive, SplineMap, Transmission
from pnsa_cli.emulation.programmable import ProgrammableResult, optimise_programmable
from pnsa_cli.emulation.schedule import SpringSchedule, emulate_spring
from pnsa_cli.errors import DesignInfeasible, NumericsError
from pnsa_cli.mechanisms.composite import CompositeModel
from pnsa_cli.papers import braun2018
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.actuator import calibrated_params
from pnsa_cli.stages.codesigned import (
    joint_samples,
    joint_type_of,
    range_bounds,
    spring_function,
    sprung_joint_names,
    sprung_joints,
    trajectory_label,
    trajectory_nodes,
)
from pnsa_cli.stages.common import Stage, design_outcome
from pnsa_cli.stages.emulation_checks import (
    CO_OPTION,
    LIMIT_PREFIX,
    ROW_CHECKS,
    _exact_check,
    _limits,
    _pct,
    emulation_checks,
    objective,
)
from pnsa_cli.stages.task import TaskSetup, robot_of
from pnsa_cli.tolerances import EMU_MAP_MARGIN
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
from pnsa_cli.trajectory.optimize import range_constraints, trajectory_constraints

OPTIONS = ("none", "linear", "spool", "emulation", "programmable")

OPTION_LABELS = {
    "none": "no spring",
    "linear": "passive linear spring (best on this trajectory)",
    "spool": "passive co-designed spring (spool)",
    "emulation": "PNSA emulating the spring, q_m(q_j)",
    "programmable": "PNSA with its optimised law q_m(t)",
    CO_OPTION: "PNSA law q_m(t) and the trajectory optimised together",
}


@dataclass(frozen=True)
class _Setup:
    """The emulated joint and its drive, resolved from the spec and the upstream outputs."""

    name: str
    joint: int  # 1-based, as the codesign tables number joints
    law: TimeLaw
    w: object  # w(q_j) [Nm]
    dw: object  # dw/dq_j [Nm/rad]
    q_range: tuple[float, float]  # joint range the task visits [rad]
    transmission: Transmission
    slider: SliderDrive
    joint_drive: JointDrive
    slider_efficiency_source: str


def _setup(spec: Spec, inputs: dict[str, StageOutput]) -> _Setup:
    em, cd = spec.emulation, inputs["codesign"]
    joint = next(j for j, n in sprung_joints(cd) if n == em.joint)
    rows = joint_samples(cd, em.design, em.trajectory, joint)
    law = TimeLaw(rows.t.to_numpy(), rows.q.to_numpy(), rows.qd.to_numpy(), rows.u0.to_numpy(), rows.weight.to_numpy(),
                  float(spec.task.period))
    L0 = calibrated_params(inputs["calibration"])[0].L0
    lo, hi = _slider_range(spec)
    if em.slider_efficiency is not None:
        eta, source = em.slider_efficiency, "emulation.slider_efficiency"
    elif spec.dynamics is not None:
        eta, source = spec.dynamics.efficiency, "dynamics.efficiency"
    else:
        eta, source = braun2018.DRIVE_EFFICIENCY.value, "Braun 2018 C.8 (0.9 x 0.9)"
    t = em.transmission
    w = spring_function(cd, em.design, em.trajectory, joint)
    q_range = (float(law.q_j.min()), float(law.q_j.max()))
    offset = _auto_offset(w, q_range, t.preload) if t.joint_offset == "auto" else float(t.joint_offset)
    return _Setup(
        name=em.joint, joint=joint, law=law,
        w=w, dw=spring_function(cd, em.design, em.trajectory, joint, derivative=1), q_range=q_range,
        transmission=Transmission(t.ratio, offset, t.preload),
        slider=SliderDrive(L0=L0, q_m_min=float(lo), q_m_max=float(hi), efficiency=float(eta), hold_loss=em.hold_loss),
        joint_drive=JointDrive(em.joint_motor.efficiency, em.joint_motor.resistance, em.joint_motor.torque_constant),
        slider_efficiency_source=source,
    )  # fmt: skip


def _slider_range(spec: Spec) -> tuple[float, float]:
    """[q_m_min, q_m_max] the schedule may use: emulation.slider_range, else the mechanism's whole range."""
    em = spec.emulation
    return em.slider_range if em.slider_range is not None else (0.0, spec.mechanism.q_m_max)


def _auto_offset(w, q_range: tuple[float, float], preload: float) -> float:
    """The joint angle in the task's range where w(q_j) = preload (the zero nearest the range's middle): there an
    unpreloaded PNSA's torque, which vanishes at its origin for every slider position (C.6), can meet w."""
    q = np.linspace(*q_range, 2001)
    g = w(q) - preload
    flips = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) <= 0)
    if flips.size == 0:  # the co-designed spring decides it: a design outcome, not a spec error (issue 22)
        raise DesignInfeasible(f"emulation.transmission.joint_offset: auto needs a joint angle where the spring's torque equals the "
                               f"preload {preload:g} Nm, but w runs {g.min() + preload:.4g}..{g.max() + preload:.4g} Nm over the "
                               f"task's {q_range[0]:.3f}..{q_range[1]:.3f} rad: set a preload inside that range or give the offset")  # fmt: skip
    roots = [q[i] if g[i] == 0 else brentq(lambda x: float(w(np.array([x]))[0]) - preload, q[i], q[i + 1], xtol=1e-14)
             for i in flips]  # fmt: skip
    mid = 0.5 * (q_range[0] + q_range[1])
    return float(min(roots, key=lambda r: abs(r - mid)))


def _torque_map(spec: Spec, inputs: dict[str, StageOutput], s: _Setup, progress) -> tuple[ExactComposite, TorqueMap]:
    """The exact PNSA and its spline map over the PNSA angles the task reaches (with a margin) and the slider range."""
    m, em = spec.mechanism, spec.emulation
    p, c = calibrated_params(inputs["calibration"])
    model = CompositeModel(p, c, tau_0=m.imperfection_torque, fe_reading=m.fe_reading)
    qa, qb = np.sort(s.transmission.pnsa_angle(np.array(s.q_range)))
    pad = EMU_MAP_MARGIN * max(qb - qa, 1e-3)
    q = np.linspace(qa - pad, qb + pad, em.map_q_points)
    q_m = np.linspace(s.slider.q_m_min, s.slider.q_m_max, em.map_q_m_points)
    fam = model.family(q, q_m, progress=progress("exact torque map"))
    if not fam.converged.all():
        i, k = np.argwhere(~fam.converged)[0]
        raise NumericsError(
            f"leaf elastica did not converge at q_m = {q_m[i]:.4g}, q = {q[k]:.4g} rad: the transmission "
            f"(emulation.transmission) takes the PNSA to angles {qa:.3g}..{qb:.3g} rad"
        )
    return ExactComposite(model), TorqueMap(q, q_m, fam.f_a.T, motor_force=fam.F_m.T)


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Schedule of the fixed spring, its slider cost, the optimised law and the comparison with passive springs."""
    em = spec.emulation
    s, why = design_outcome(lambda: _setup(spec, inputs))
    if s is None:
        return _not_realisable(spec, why)
    exact, spline = _torque_map(spec, inputs, s, progress)
    tick = progress("slider schedule and programmable law")
    schedule = emulate_spring(s.w, s.dw, s.q_range, s.transmission, s.slider, exact, spline, n_points=em.schedule_points)
    tick(1, 3)
    emu = schedule_task(schedule, s.law, exact, s.joint_drive)
    start = schedule_task(schedule, s.law, SplineMap(spline), s.joint_drive)
    opt = optimise_programmable(s.law, SplineMap(spline), start, s.transmission, s.slider, s.joint_drive,
                                weight=em.slider_energy_weight, n_intervals=em.program_intervals,
                                max_speed=spec.limits.slider_speed)  # fmt: skip
    tick(2, 3)
    prog = evaluate_task(s.law, opt.q_m, opt.q_m_dot, exact, s.transmission, s.slider, s.joint_drive, state=emu.state)
    improved = objective(prog.summary, em.slider_energy_weight) <= objective(emu.summary, em.slider_energy_weight)
    if not improved:
        # optimised on the spline, judged on the exact map: never report a law worse than the one it started from
        rejected, prog = prog, emu
    else:
        rejected = None
    tick(3, 3)
    co = None
    if em.co_optimise:
        co = _cooptimise(spec, s, schedule, spline, exact, opt, emu, inputs,
                         progress("slider law and trajectory co-optimised"))  # fmt: skip
    a, b = best_affine_spring(s.law)
    target = s.w(s.law.q_j)
    summaries = {
        "none": passive_summary(s.law, np.zeros_like(target), s.slider, s.joint_drive),
        "linear": passive_summary(s.law, a + b * s.law.q_j, s.slider, s.joint_drive),
        "spool": passive_summary(s.law, target, s.slider, s.joint_drive),
        "emulation": emu.summary,
        "programmable": prog.summary,
    }
    if co is not None:
        summaries[CO_OPTION] = co.ev.summary
    facts = _Facts(s, schedule, emu, prog, target, summaries, em.slider_energy_weight, opt, rejected,
                   *_exact_check(exact, s, schedule, {"emulation": emu, "programmable": prog}),
                   co=co, others_C11=_others_c11(inputs["codesign"], em.design, em.trajectory, s.joint))  # fmt: skip
    checks = emulation_checks(facts, em.tolerance, spec.limits)
    tables = {
        "schedule": _schedule_table(facts),
        "nodes": _nodes_table(schedule, s),
        "comparison": _comparison_table(facts, checks, spec.limits),
    }
    return StageOutput(tables=tables, metrics=_metrics(facts, a, b), notes=_notes(facts, a, b), checks=checks)


_F, _B, _S = "float64", "bool", "str"
# the columns of the three tables, for an emulation that does not exist (_not_realisable): the same names and types
_DTYPES = {
    "schedule": {"schedule": _S, **dict.fromkeys(("t", "q_joint", "q", "q_m", "q_m_dot", "target_torque", "realised_torque", "residual",
                 "u0", "actuator_torque", "slider_force", "slider_speed", "slider_power", "slider_power_electrical",
                 "joint_power_electrical", "k_joint"), _F), "stable": _B, "reachable": _B, "weight": _F},
    "nodes": {**dict.fromkeys(("q_joint", "q", "q_m", "slope_left", "slope_right", "target_torque", "realised_torque", "residual",
              "band_min", "band_max", "torque_at_q_m_min", "torque_at_q_m_max"), _F), "reachable": _B, "stable": _B, "k_joint": _F,
              "roots": "int64", "resolved_right": _B},
    "comparison": {**dict.fromkeys(("option", "description", "joint", "trajectory"), _S), **dict.fromkeys(("C11", "C11_robot",
                   "objective", "mean_abs_u", "peak_abs_u", "slider_energy", "slider_work_net", "joint_energy", "total_energy",
                   "peak_slider_speed", "peak_slider_force", "peak_slider_power"), _F), "verdict": _S},
}  # fmt: skip


def _not_realisable(spec: Spec, why: str) -> StageOutput:
    """The output of an emulation the co-designed spring rules out (DesignInfeasible, e.g. an auto offset with no
    angle where w meets the preload): a failed `emulation_realisable` check with the reason, and the tables with
    their columns and no rows, since no schedule, law or comparison exists to fill them; no metric."""
    em = spec.emulation
    lo, hi = _slider_range(spec)
    empty = {name: pd.DataFrame({c: pd.Series(dtype=t) for c, t in dtypes.items()}) for name, dtypes in _DTYPES.items()}
    return StageOutput(
        tables={"schedule": _schedule_tab(empty["schedule"], em.joint), "nodes": _nodes_tab(empty["nodes"], em.joint, lo, hi),
                "comparison": _comparison_tab(empty["comparison"], em.joint, em.slider_energy_weight)},
        notes=[f"Joint {em.joint}: no PNSA emulation: {why}"],
        checks=[Check("emulation_realisable", "fail", f"no PNSA emulation of joint {em.joint}: {why}", 1.0, 0.0, "1")],
    )  # fmt: skip


@dataclass(frozen=True)
class _CoDesign:
    """The co-optimised option: the law on the exact map along its own trajectory (the co-design's report grid),
    that time law, the co-designed spring w(q_j) there [Nm], the other joints' C (11) on it [N^2 m^2 s], and
    the optimiser's result (on the co-design's quadrature grid and the spline map)."""

    ev: TaskEvaluation
    law: TimeLaw
    target: np.ndarray
    C_others: float
    result: CoOptimised


def _others_c11(codesign_output: StageOutput, design: str, trajectory: str, joint: int) -> float:
    """C (11) of every joint but `joint` (1-based) with its co-designed spring, from the trajectory table."""
    traj = codesign_output.tables["trajectory"].frame
    trajectory = trajectory_label(codesign_output, trajectory)
    sel = traj[(traj.design == design) & (traj.trajectory == trajectory) & (traj.joint != joint)]
    return 0.5 * float((sel.weight * sel.u**2).sum())


def _cooptimise(spec: Spec, s: _Setup, schedule: SpringSchedule, spline: TorqueMap, exact: ExactComposite,
                opt: ProgrammableResult, emu: TaskEvaluation, inputs: dict[str, StageOutput], tick) -> _CoDesign:
    """The slider law and the robot's trajectory optimised together (emulation/cooptimise.py), from the co-design's
    trajectory and the fixed-trajectory optimum, on the co-design's grid, windows, ranges and speed limits; the
    other joints keep the kind of spring the emulation delivers, refitted at every trajectory."""
    em, cd, task = spec.emulation, spec.codesign, spec.task
    ts, codesign_output = TaskSetup.read(inputs["task"]), inputs["codesign"]
    robot, e, tr = robot_of(spec), s.joint - 1, s.transmission
    q_min, q_max = range_bounds(codesign_output)
    windows = ts.windows()
    grid = time_grid(task.period, cd.time_intervals, cd.gauss_points)
    par = parameterize(robot.n, grid, windows, periodic=task.periodic)
    others = ts.sprung.copy()
    others[e] = False
    springs = spring_options(em.design, q_min, q_max, cd.spring_intervals, cd.lambda_nonlinear, sprung=others) if others.any() else None
    cost = TrajectoryCost(robot, grid, springs)
    X0 = trajectory_nodes(codesign_output, em.design, em.trajectory)
    # q_m^s(t): the fixed-spring schedule along the co-design's trajectory, a fixed function of time
    def base_law(samples) -> SliderLaw:  # q_m^s and its rate at a grid's samples of the trajectory, delta's layout
        q, qd = samples.q[:, e], samples.qd[:, e]
        return SliderLaw(schedule.q_m_at(q), schedule.slope_at(q) * qd, opt.n_intervals, opt.t0, opt.period)

    law_q_m = base_law(cost.evaluate(X0, gradient=False))
    A, b = trajectory_constraints(par, q_min, q_max, ts.v_max)
    # the emulated joint stays on the torque map (PNSA angles mapped back to the joint)
    qa, qb = np.sort(np.array([spline.q[0], spline.q[-1]]) / tr.n_t + tr.q_j0)
    lo, hi = np.full(robot.n, -np.inf), np.full(robot.n, np.inf)
    lo[e], hi[e] = qa + 1e-9 * (qb - qa), qb - 1e-9 * (qb - qa)
    Am, bm = range_constraints(par, lo, hi)
    # the slider's bounds at the report grid's samples, where the rows are judged (q_m^s sampled there too)
    rep0 = cost.report(X0)
    fine = base_law(rep0)
    tick(0, 1)
    res = co_optimise(cost, par, X0, np.vstack([A, Am]), np.concatenate([b, bm]), e, law_q_m, opt.delta, SplineMap(spline), tr,
                      s.slider, em.slider_energy_weight, opt.beta, spec.limits.slider_speed, em.co_optimise_iterations, cd.tolerance,
                      bounds_t=rep0.t, bounds_law=fine)  # fmt: skip
    # judged like the other rows: on the exact map, along the co-design's report grid
    rep1 = cost.report(res.X)
    law = TimeLaw(rep1.t, rep1.q[:, e], rep1.qd[:, e], rep1.u0[:, e], rep1.weights, float(task.period))
    Phi, dPhi = fine.rows(rep1.t)
    q_m = np.clip(fine.base + Phi @ res.delta, s.slider.q_m_min, s.slider.q_m_max)
    q_m_dot = fine.base_dot + dPhi @ res.delta
    warm = emu.state if emu.state.shape == (4, law.t.size) else None
    ev = evaluate_task(law, q_m, q_m_dot, exact, tr, s.slider, s.joint_drive, state=warm)
    C_others = 0.5 * sum(float(rep1.weights @ rep1.u[:, i] ** 2) for i in range(robot.n) if i != e)
    tick(1, 1)
    return _CoDesign(ev, law, s.w(law.q_j), C_others, res)


@dataclass(frozen=True)
class _Facts:
    """What the tables, checks and notes need of one emulation."""

    setup: _Setup
    schedule: SpringSchedule
    emu: TaskEvaluation
    prog: TaskEvaluation
    target: np.ndarray  # w(q_j(t)) [Nm]
    summaries: dict[str, CycleSummary]
    weight: float  # mu [N m s]
    opt: object  # ProgrammableResult (on the spline)
    rejected: TaskEvaluation | None  # the optimised law when it was worse on the exact map
    exact_error: float  # largest |reported - fresh exact solve| / torque scale at random samples [1]
    table_error: float  # largest |exact torque at the table's q_m - w| / torque scale at random reachable angles [1]
    co: _CoDesign | None = None  # the co-optimised option (emulation.co_optimise)
    others_C11: float = 0.0  # C (11) of the robot's other joints with their co-designed springs on the co-design's trajectory

    @property
    def options(self) -> tuple[str, ...]:
        return (*OPTIONS, CO_OPTION) if self.co is not None else OPTIONS

    def robot_C11(self, option: str) -> float:
        """C (11) of the whole robot for an option: the emulated joint's and the other joints' on that option's trajectory."""
        others = self.co.C_others if option == CO_OPTION else self.others_C11
        return self.summaries[option].C11 + others

    def reachable(self, q_j: np.ndarray | None = None, target: np.ndarray | None = None) -> np.ndarray:
        """Per sample: w(q_j) within the exact torque band over the slider range (nodes' band, linear in q_j); of the
        co-design's time law unless other samples q_j [rad] and their w [Nm] are given."""
        sc = self.schedule
        q_j = self.setup.law.q_j if q_j is None else q_j
        target = self.target if target is None else target
        lo = np.interp(q_j, sc.q_j, sc.band_min)
        hi = np.interp(q_j, sc.q_j, sc.band_max)
        slack = 1e-9 * sc.torque_scale
        return (target >= lo - slack) & (target <= hi + slack)


def _schedule_table(f: _Facts) -> Table:
    s, law = f.setup, f.setup.law
    reach = f.reachable()
    frames = []
    laws = [("emulation", f.emu, law, f.target, reach), ("programmable", f.prog, law, f.target, reach)]
    if f.co is not None:
        laws.append((CO_OPTION, f.co.ev, f.co.law, f.co.target, f.reachable(f.co.law.q_j, f.co.target)))
    for label, ev, lw, target, ok in laws:
        frames.append(pd.DataFrame({
            "schedule": label, "t": lw.t, "q_joint": lw.q_j, "q": ev.q, "q_m": ev.q_m, "q_m_dot": ev.q_m_dot,
            "target_torque": target, "realised_torque": ev.tau_j, "residual": ev.tau_j - target, "u0": lw.u0,
            "actuator_torque": ev.u, "slider_force": ev.F_m, "slider_speed": s.slider.L0 * ev.q_m_dot,
            "slider_power": ev.slider_power, "slider_power_electrical": ev.slider_power_electrical,
            "joint_power_electrical": ev.joint_power_electrical, "k_joint": ev.k_joint, "stable": ev.stable,
            "reachable": ok, "weight": lw.weights,
        }))  # fmt: skip
    return _schedule_tab(pd.concat(frames, ignore_index=True), s.name)


def _schedule_tab(frame: pd.DataFrame, name: str) -> Table:
    return Table(
        frame,
        {
            "schedule": f"emulation|programmable|{CO_OPTION}", "t": "s", "q_joint": "rad", "q": "rad (PNSA angle)", "q_m": "1", "q_m_dot": "1/s",
            "target_torque": "Nm", "realised_torque": "Nm", "residual": "Nm", "u0": "Nm", "actuator_torque": "Nm",
            "slider_force": "N", "slider_speed": "m/s", "slider_power": "W", "slider_power_electrical": "W",
            "joint_power_electrical": "W", "k_joint": "Nm/rad", "stable": "bool", "reachable": "bool", "weight": "s",
        },
        f"the PNSA on joint {name} along the task: the schedule q_m(q_j) run in time (emulation) and the optimised law q_m(t) "
        f"(programmable) on the co-design's trajectory, and ({CO_OPTION}, with emulation.co_optimise) the law optimised with the "
        "trajectory, along that trajectory; target w(q_j) (the co-designed spring), realised joint torque tau_j = tau_j0 + n_t f_a (exact model), "
        "actuator torque u = u0 - tau_j (13), slider force F_m (21) along +q_m, mechanical power F_m L0 dq_m/dt, electrical "
        "power max(P, 0)/eta + c_h F_m^2; k_joint = n_t^2 k_a at a fixed slider; reachable: w lies in the slider's torque band",
    )  # fmt: skip


def _nodes_table(sc: SpringSchedule, s: _Setup) -> Table:
    frame = pd.DataFrame({
        "q_joint": sc.q_j, "q": sc.q, "q_m": sc.q_m, "slope_left": sc.slope_left, "slope_right": sc.slope_right,
        "target_torque": sc.target, "realised_torque": sc.realised, "residual": sc.residual,
        "band_min": sc.band_min, "band_max": sc.band_max, "torque_at_q_m_min": sc.tau_at_q_m_min,
        "torque_at_q_m_max": sc.tau_at_q_m_max, "reachable": sc.reachable, "stable": sc.stable, "k_joint": sc.k_joint,
        "roots": sc.n_roots, "resolved_right": np.append(sc.resolved, True),
    })  # fmt: skip
    return _nodes_tab(frame, s.name, s.slider.q_m_min, s.slider.q_m_max)


def _nodes_tab(frame: pd.DataFrame, name: str, q_m_min: float, q_m_max: float) -> Table:
    return Table(
        frame,
        {
            "q_joint": "rad", "q": "rad (PNSA angle)", "q_m": "1", "slope_left": "1/rad", "slope_right": "1/rad",
            "target_torque": "Nm", "realised_torque": "Nm", "residual": "Nm", "band_min": "Nm", "band_max": "Nm",
            "torque_at_q_m_min": "Nm", "torque_at_q_m_max": "Nm", "reachable": "bool", "stable": "bool", "k_joint": "Nm/rad",
            "roots": "1", "resolved_right": "bool",
        },
        f"the schedule table q_m(q_j) of joint {name} at its nodes (cubic Hermite with one-sided slopes dq_m/dq_j), and the "
        f"exact joint torque band over the slider range [{q_m_min:g}, {q_m_max:g}]; roots: slider positions "
        "that meet w at the node (0: saturated); resolved_right: the interval to the next node meets the table tolerances",
    )  # fmt: skip


def _row_verdict(f: _Facts, option: str, checks: list[Check], limits) -> str:
    """pass | warn | fail of one PNSA row: its own checks, and the slider limits on its own peaks."""
    status = {c.name: c.status for c in checks}
    own = [*ROW_CHECKS[option], *(LIMIT_PREFIX[option] + name for name, *_ in _limits(limits))]
    found = [status[n] for n in own if n in status]
    return "fail" if "fail" in found else "warn" if "warn" in found else "pass"


def _comparison_table(f: _Facts, checks: list[Check], limits) -> Table:
    rows = []
    for o in f.options:
        sm = f.summaries[o]
        rows.append({
            "option": o, "description": OPTION_LABELS[o], "joint": f.setup.name,
            "trajectory": "co-optimised" if o == CO_OPTION else "co-design", "C11": sm.C11, "C11_robot": f.robot_C11(o),
            "objective": objective(sm, f.weight),
            "mean_abs_u": sm.mean_abs_u,
            "peak_abs_u": sm.peak_abs_u, "slider_energy": sm.slider_energy, "slider_work_net": sm.slider_work_net,
            "joint_energy": sm.joint_energy, "total_energy": sm.total_energy, "peak_slider_speed": sm.peak_slider_speed,
            "peak_slider_force": sm.peak_slider_force, "peak_slider_power": sm.peak_slider_power,
            "verdict": _row_verdict(f, o, checks, limits) if o in ROW_CHECKS else "reference",
        })  # fmt: skip
    return _comparison_tab(pd.DataFrame(rows), f.setup.name, f.weight)


def _comparison_tab(frame: pd.DataFrame, name: str, weight: float) -> Table:
    return Table(
        frame,
        {
            "option": "|".join((*OPTIONS, CO_OPTION)), "description": "", "joint": "", "trajectory": "co-design|co-optimised",
            "C11": "N^2 m^2 s", "C11_robot": "N^2 m^2 s", "objective": "N^2 m^2 s", "mean_abs_u": "Nm",
            "peak_abs_u": "Nm", "slider_energy": "J", "slider_work_net": "J", "joint_energy": "J", "total_energy": "J",
            "peak_slider_speed": "m/s", "peak_slider_force": "N", "peak_slider_power": "W", "verdict": "pass|warn|fail|reference",
        },
        f"joint {name} over one cycle, per option, on the co-design's trajectory (or, for '{CO_OPTION}', on the trajectory "
        "optimised with the slider law): Schmit & Okada's C (11) of the joint, C11_robot of every joint (the others with "
        "their co-designed springs, refitted on a new trajectory), the objective "
        f"C + mu E_s (mu = {weight:g} N m s), mean and peak |u|, electrical energy of the slider drive (positive work only) and "
        "of the joint motor, their total; verdict: the checks that concern that PNSA row and the slider limits on its own "
        "peaks, 'reference' for the ideal passive options (the spool stage judges cut spools)",
    )  # fmt: skip


def _metrics(f: _Facts, a: float, b: float) -> list[Metric]:
    sm = f.summaries
    law = f.setup.law
    res = np.abs(f.emu.tau_j - f.target)
    out = [
        Metric("residual_max", float(res.max()), "Nm", "largest |realised - target| of the emulated spring over the cycle"),
        Metric("joint_offset", f.setup.transmission.q_j0, "rad", "joint angle at the PNSA's origin (resolved when auto)"),
        Metric("time_reachable", float(law.weights @ f.reachable()) / law.period, "1", "share of the cycle where w lies in the slider's band"),
        Metric("linear_spring_offset", a, "Nm", "best passive linear spring on this trajectory: w = a + b q_j, a"),
        Metric("linear_spring_slope", b, "Nm/rad", "its slope b"),
        Metric("program_iterations", float(f.opt.iterations), "1", "SLSQP iterations of the programmable law (on the spline map)"),
    ]
    for o in f.options:
        out += [
            Metric(f"C11_{o}", sm[o].C11, "N^2 m^2 s", f"C (11), {OPTION_LABELS[o]}"),
            Metric(f"C11_robot_{o}", f.robot_C11(o), "N^2 m^2 s", f"C (11) of every joint, {OPTION_LABELS[o]}"),
            Metric(f"total_energy_{o}", sm[o].total_energy, "J", f"electrical energy per cycle, {OPTION_LABELS[o]}"),
        ]
    if f.co is not None:
        out.append(Metric("cooptimise_iterations", float(f.co.result.iterations), "1",
                          "SLSQP iterations of the slider law and trajectory optimised together"))  # fmt: skip
    for o in [o for o in f.options if o in ROW_CHECKS]:
        out += [
            Metric(f"slider_energy_{o}", sm[o].slider_energy, "J", f"slider drive energy per cycle (positive work only), {OPTION_LABELS[o]}"),
            Metric(f"peak_slider_force_{o}", sm[o].peak_slider_force, "N", f"largest slider holding force, {OPTION_LABELS[o]}"),
            Metric(f"peak_slider_speed_{o}", sm[o].peak_slider_speed, "m/s", f"largest slider speed, {OPTION_LABELS[o]}"),
        ]
    return out




def _notes(f: _Facts, a: float, b: float) -> list[str]:
    s, sm = f.setup, f.summaries
    t = s.transmission
    best = min(OPTIONS, key=lambda o: sm[o].total_energy)
    lines = [
        f"Joint {s.name}: q = {t.n_t:g} (q_j {'-' if t.q_j0 >= 0 else '+'} {abs(t.q_j0):.4g} rad), tau_j = {t.tau_j0:g} Nm + "
        f"{t.n_t:g} f_a; the task reaches "
        f"q_j {s.q_range[0]:.3f}..{s.q_range[1]:.3f} rad, PNSA angles "
        f"{np.min(f.emu.q):.3f}..{np.max(f.emu.q):.3f} rad; slider {s.slider.q_m_min:g}..{s.slider.q_m_max:g}, "
        f"drive efficiency {s.slider.efficiency:g} ({s.slider_efficiency_source}), holding loss {s.slider.hold_loss:g} W/N^2.",
        "Branch rule: where several slider positions give the torque, the schedule reaches w rather than saturates, prefers a "
        "branch where the PNSA's own equilibrium is stable (n_t^2 k_a > 0), and among those takes the least total slider travel.",
        f"Slider cost of the emulation: peak {sm['emulation'].peak_slider_force:.3g} N, {sm['emulation'].peak_slider_speed * 1e3:.3g} mm/s, "
        f"{sm['emulation'].slider_energy:.3g} J per cycle (net mechanical work {sm['emulation'].slider_work_net:.3g} J).",
        f"Comparison on this trajectory: total electrical energy {sm['none'].total_energy:.3g} J without a spring, "
        f"{sm['spool'].total_energy:.3g} J with the spool, {sm['emulation'].total_energy:.3g} J emulated "
        f"({_pct(sm['emulation'].total_energy, sm['spool'].total_energy)} against the spool), "
        f"{sm['programmable'].total_energy:.3g} J programmable ({_pct(sm['programmable'].total_energy, sm['spool'].total_energy)}); "
        f"lowest: {OPTION_LABELS[best]}.",
        f"C (11): {sm['spool'].C11:.4g} spool, {sm['emulation'].C11:.4g} emulated, {sm['programmable'].C11:.4g} programmable "
        f"N^2 m^2 s; best linear spring w = {a:.4g} Nm {'-' if b < 0 else '+'} {abs(b):.4g} Nm/rad q_j gives {sm['linear'].C11:.4g}.",
        "The joint motor model is the spec's (emulation.joint_motor); the energies depend on it, C (11) does not.",
    ]
    if f.co is not None:
        c, p = f.summaries[CO_OPTION], f.summaries["programmable"]
        lines.append(
            f"Co-optimised with the trajectory: the joint's C (11) {p.C11:.4g} -> {c.C11:.4g} N^2 m^2 s, the whole robot's "
            f"{f.robot_C11('programmable'):.4g} -> {f.robot_C11(CO_OPTION):.4g} ({_pct(f.robot_C11(CO_OPTION), f.robot_C11('programmable'))}), "
            f"slider energy {p.slider_energy:.3g} -> {c.slider_energy:.3g} J, this joint's total {p.total_energy:.3g} -> {c.total_energy:.3g} J per cycle "
            "(the other joints' springs refitted on the new trajectory; the spool rows stay on the co-design's)."
        )  # fmt: skip
    if f.rejected is not None:
        lines.append("The law optimised on the spline map did worse on the exact map; the programmable row repeats the emulation.")
    elif not f.opt.success:
        lines.append(f"The programmable law's optimiser stopped early: {f.opt.message}")
    return lines


def check(spec: Spec) -> list[tuple[str, str]]:
    """The emulated joint is one the robot springs (loading the URDF is too costly for the pure parse)."""
    if spec.emulation is None:
        return []
    sprung = sprung_joint_names(spec)
    if sprung is not None and spec.emulation.joint not in sprung:
        return [("emulation.joint", f"must name a sprung joint of the robot ({', '.join(sprung) or 'none is sprung'}), got "
                                    f"{spec.emulation.joint!r}")]  # fmt: skip
    if sprung is not None and joint_type_of(spec, spec.emulation.joint) == "prismatic":
        return [("emulation.joint", f"{spec.emulation.joint!r} is a prismatic joint: the PNSA is a rotary actuator and "
                                    "emulation.transmission turns a joint angle into its angle; emulate a revolute joint's spring")]  # fmt: skip
    return []


STAGE = Stage(
    name="emulation",
    run=run,
    figures="pnsa_cli.report.figures.emulation",
    section="emulation",
    reads=(
        "emulation", "mechanism.fe_reading", "mechanism.imperfection_torque", "mechanism.q_m_max", "dynamics.efficiency",
        "task.period", "limits.slider_force", "limits.drive_power", "limits.slider_speed",
        # emulation.co_optimise runs the co-design's outer loop again (its upstream key covers these too)
        "codesign", "task", "robot",
    ),
    needs=("calibration", "task", "codesign"),
    tables=("schedule", "nodes", "comparison"),
    requires=("actuator", "mechanism", "robot", "task", "codesign"),
    check=check,
    key_metrics=("residual_max", "total_energy_emulation", "total_energy_programmable", "total_energy_spool"),
)
