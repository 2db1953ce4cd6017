"""Co-design stage: joint trajectory and parallel nonlinear springs together (Schmit & Okada 2012, Secs. 2-5).

Table 2's six designs (no, linear and nonlinear springs, each on the initial and on its own
co-optimised trajectory) under the joint range and velocity limits of (3), the lambda sweep (Fig. 6)
and the stiffness-constrained spring (Fig. 7), on the robot of the spec's URDF (Pinocchio), from the
task stage's resolved robot and task (TaskSetup: joints, bounds, the waypoints' joint values). `check`
says before anything runs what of the codesign section does not fit the robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.papers import schmit2012
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.robot.drivetrain import joule_weights, reflected_inertia
from pnsa_cli.spec import Spec
from pnsa_cli.stages.codesign_outputs import codesign_metrics, codesign_tables
from pnsa_cli.stages.common import PaperValue, Stage, reproduction_table
from pnsa_cli.stages.drives import drive_outputs, resolve_drives
from pnsa_cli.stages.task import TaskSetup, load_robot, resolve, resolve_joints, robot_of, spring_ranges
from pnsa_cli.units import column_unit, cost_unit, listing, unit
from pnsa_cli.units import per_joint as units_by_joint


def _joint_number_problems(field: str, joint: int, names, sprung) -> list[tuple[str, str]]:
    if not 1 <= joint <= len(names):
        return [(field, f"joint {joint} does not exist (the robot has joints 1..{len(names)})")]
    if not sprung[joint - 1]:
        return [(field, f"joint {joint} ({names[joint - 1]}) carries no spring (robot.springs)")]
    return []


def codesign_problems(spec: Spec, setup: TaskSetup) -> list[tuple[str, str]]:
    """What of the codesign section does not fit the robot: the spring ranges, the joints the Fig. 6 sweep and the
    Fig. 7 constraint name, the drives and the joule objective's need of them."""
    cd, rb = spec.codesign, spec.robot
    problems = spring_ranges(spec, setup)[2]
    if cd.stiffness_constraint is not None:
        problems += _joint_number_problems("codesign.stiffness_constraint.joint", cd.stiffness_constraint.joint, setup.names, setup.sprung)
    problems += _joint_number_problems("codesign.sweep_joint", cd.sweep_joint, setup.names, setup.sprung)
    drives, more = resolve_drives(rb.drives, list(setup.names))
    problems += more
    if cd.objective == "joule":
        if rb.drives is None:
            problems.append(("codesign.objective", "joule needs robot.drives (each joint's resistance, torque constant and ratio)"))
        elif drives is not None:
            dry = [n for n, d in zip(setup.names, drives, strict=True) if not d.resistance > 0]
            if dry:
                problems.append(("codesign.objective", f"joule weighs each joint by R / (k_t n)^2: joint(s) {', '.join(dry)} have "
                                 "resistance 0 in robot.drives, which would leave their torque free"))  # fmt: skip
    return problems


@dataclass(frozen=True)
class _Setup:
    """The task stage's setup with what the co-design adds: the spring ranges and the drives."""

    task: TaskSetup
    robot: Any
    q_min: np.ndarray
    q_max: np.ndarray
    drives: list | None


def _setup(spec: Spec, inputs: dict[str, StageOutput]) -> _Setup:
    setup = TaskSetup.read(inputs["task"])
    q_min, q_max, problems = spring_ranges(spec, setup)
    problems += resolve_drives(spec.robot.drives, list(setup.names))[1]
    if problems:
        path, message = problems[0]
        raise NumericsError(f"{path}: {message}")
    return _Setup(setup, robot_of(spec), q_min, q_max, resolve_drives(spec.robot.drives, list(setup.names))[0])


@dataclass(frozen=True)
class _Designs:
    """Table 2's designs and what they were computed on: comp in physical units (comp_opt: as optimised, scaled by the
    joule objective's weights `scale`); dynamics: the robot (with its payloads, measured torques and, for joule, rotors)
    whose torques the tables hold; optimised: the same, scaled; label: the co-design's trajectory, optimal or given
    (a recorded motion); fit: the recording's spline fit (tables), or {}."""

    comp_opt: Any
    comp: Any
    dynamics: Any
    optimised: Any
    scale: np.ndarray | None
    label: str
    fit: dict[str, Table]


def _designs(spec: Spec, rs: _Setup, progress) -> _Designs:
    from pnsa_cli.trajectory import designs
    from pnsa_cli.trajectory.hermite_traj import time_grid

    cd, task, ts = spec.codesign, spec.task, rs.task
    grid = time_grid(task.period, cd.time_intervals, cd.gauss_points)
    X_given, torque_nodes, fit = None, None, {}
    if ts.recording is not None:
        X_given, torque_nodes, fit = _fit_recording(spec, ts, grid)
    base = ts.dynamics(rs.robot, task.period, cd.time_intervals, torque_nodes)  # payloads, measured torques
    # the joule objective: the rotors' n^2 J_m in the dynamics, each joint's torque weighted by sqrt(2 R / (k_t n)^2)
    joule = cd.objective == "joule"
    dynamics = base.with_armature(reflected_inertia(rs.drives)) if joule else base
    scale = np.sqrt(2.0 * joule_weights(rs.drives)) if joule else None
    optimised = dynamics.scaled(scale) if joule else base
    sprung = None if ts.sprung.all() else ts.sprung
    if X_given is not None:
        progress("springs on the recorded motion")(0, 1)
        comp_opt = designs.given_designs(optimised, X_given, task.period, rs.q_min, rs.q_max, n_t=cd.time_intervals,
                                         n_spring=cd.spring_intervals, lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points,
                                         sprung=sprung, v_max=ts.v_max)  # fmt: skip
        progress("springs on the recorded motion")(1, 1)
    else:
        comp_opt = designs.compare_designs(
            optimised, ts.windows(), task.period, rs.q_min, rs.q_max, n_t=cd.time_intervals, n_spring=cd.spring_intervals,
            lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points, maxiter=cd.max_iterations, ftol=cd.tolerance,
            progress=progress("outer optimisation (multi-start SQP)"), periodic=task.periodic, v_max=ts.v_max, sprung=sprung,
        )  # fmt: skip
    comp = designs.physical(comp_opt, scale) if joule else comp_opt
    return _Designs(comp_opt, comp, dynamics, optimised, scale, designs.GIVEN if X_given is not None else "optimal", fit)


def _fit_recording(spec: Spec, ts: TaskSetup, grid) -> tuple[np.ndarray, np.ndarray | None, dict[str, Table]]:
    """X (35) of the recorded motion's smoothing spline on the co-design's grid, the measured torques' spline nodes, and
    the fit's tables: how far the spline is from each sample (trajectory/recorded.py)."""
    from pnsa_cli.trajectory.hermite_traj import evaluate
    from pnsa_cli.trajectory.recorded import fit_samples
    from pnsa_cli.trajectory.task_dynamics import TimeSpline

    rec, task = ts.recording, spec.task
    mu = None if task.trajectory.smoothing == "auto" else float(task.trajectory.smoothing)
    fit = fit_samples(rec.t, rec.q, grid, task.periodic, mu)
    measured = np.flatnonzero(rec.measured)
    tfit = fit_samples(rec.t, rec.tau[:, measured], grid, task.periodic, mu) if measured.size else None
    q_fit = evaluate(fit.nodes.ravel(), ts.n, grid, rec.t)[0]
    tau_fit = np.full_like(rec.tau, np.nan)
    if tfit is not None:
        tau_fit[:, measured] = TimeSpline(grid.T, grid.n_t, tfit.nodes)(rec.t)
    types = list(ts.types)
    rows, per = [], []
    for i in range(ts.n):
        k = int(np.flatnonzero(measured == i)[0]) if i in measured else None
        per.append({"joint": i + 1, "name": ts.names[i], "column": bool(rec.columns[i]), "smoothing": fit.smoothing[i],
                    "rms": fit.rms[i], "max_abs": fit.max_abs[i], "dof": fit.dof[i], "torque_measured": k is not None,
                    "torque_rms": np.nan if k is None else tfit.rms[k], "torque_max_abs": np.nan if k is None else tfit.max_abs[k]})  # fmt: skip
        rows.append(pd.DataFrame({"t": rec.t, "joint": i + 1, "q": rec.q[:, i], "q_fit": q_fit[:, i], "torque": rec.tau[:, i],
                                  "torque_fit": tau_fit[:, i]}))  # fmt: skip
    col = lambda q: column_unit(q, types)  # noqa: E731
    tables = {
        "recording_fit": Table(
            pd.DataFrame(per),
            {"joint": "1", "name": "", "column": "bool", "smoothing": "s^3", "rms": col("position"), "max_abs": col("position"),
             "dof": "1", "torque_measured": "bool", "torque_rms": col("effort"), "torque_max_abs": col("effort")},
            "the smoothing spline of the recorded motion on the co-design's grid, per joint: its weight mu of int qdd^2 dt "
            "(generalised cross-validation, or task.trajectory.smoothing), the residuals at the samples (RMS, largest) and "
            "the effective degrees of freedom; the same for a measured torque",
            units_by_joint({"rms": "position", "max_abs": "position", "torque_rms": "effort", "torque_max_abs": "effort"}, types),
        ),  # fmt: skip
        "recording_samples": Table(
            pd.concat(rows, ignore_index=True),
            {"t": "s", "joint": "1", "q": col("position"), "q_fit": col("position"), "torque": col("effort"), "torque_fit": col("effort")},
            "each recorded sample beside the spline the springs were designed on (torque: the measured one and its spline, "
            "NaN where the inverse dynamics give the torque)",
            units_by_joint({"q": "position", "q_fit": "position", "torque": "effort", "torque_fit": "effort"}, types),
        ),
    }
    return fit.nodes.ravel(), (None if tfit is None else tfit.nodes), tables


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Table 2 designs (none, linear, nonlinear x initial, optimal; or x given for a recorded motion), the lambda sweep
    (Fig. 6), Fig. 7."""
    from pnsa_cli.trajectory import designs

    cd, task = spec.codesign, spec.task
    rs = _setup(spec, inputs)
    ts = rs.task
    robot, q_bar = rs.robot, ts.q_bar
    windows = ts.windows()
    d = _designs(spec, rs, progress)
    comp_opt, comp, dynamics, optimised, scale, co_label = d.comp_opt, d.comp, d.dynamics, d.optimised, d.scale, d.label
    joule = scale is not None
    j = cd.sweep_joint - 1
    nl_cost = designs.design_cost(comp, dynamics, "nonlinear")  # a fixed trajectory's springs do not depend on the objective
    X_opt = comp.get(co_label, "nonlinear").X
    sweep = designs.lambda_sweep(nl_cost, X_opt, lambdas=cd.lambda_sweep or [cd.lambda_nonlinear], joint=j)
    constrained, co = None, None
    if cd.stiffness_constraint is not None:
        sc_ = cd.stiffness_constraint
        jc = sc_.joint - 1
        names = [w.name for w in task.waypoints]
        points = [q_bar[names.index(n), jc] for n in sc_.at_waypoints]
        constrained = designs.constrained_spring(nl_cost, X_opt, points, k_min=sc_.k_min, joint=jc)
        if sc_.co_optimise:
            co = designs.cooptimised_constrained_spring(
                comp_opt, optimised, windows, points, k_min=sc_.k_min * (scale[jc] if joule else 1.0), joint=jc, periodic=task.periodic,
                maxiter=cd.max_iterations, ftol=cd.tolerance, progress=progress("Fig. 7 spring, trajectory co-optimised"),
                report=(comp, dynamics) if joule else None,
            )  # fmt: skip
    paper = schmit2012.TABLE2 if cd.compare_with_table2 else None  # only the paper's own task has Table 2 to compare with
    tables = {**codesign_tables(comp, rs, sweep, constrained, co, windows, task, paper), **d.fit}
    metrics = codesign_metrics(comp, robot, windows, task, constrained, co, co_label)
    rows = [
        PaperValue(
            schmit2012.TABLE2_SOURCE,
            f"mean |u{i + 1}|, {r.design} spring, {r.trajectory} trajectory",
            paper[(r.trajectory, r.design)][i],
            float(r.mean_abs_u[i]),
            "Nm",
            "fitted (arm masses)" if (r.trajectory, r.design) == ("initial", "none") else "prediction",
            kind="fitted" if (r.trajectory, r.design) == ("initial", "none") else "prediction",
            tolerance=0.15,
        )
        for r in comp.results
        for i in range(robot.n)
        if paper is not None
    ]
    tables["reproduction"] = reproduction_table(rows)
    notes = _codesign_notes(comp, rs, cd)
    checks = _checks(comp, robot, ("nonlinear", co_label), constrained, co, ts.effort)
    if joule:
        metrics += [Metric(f"objective_{r.design}_{r.trajectory}", float(r.objective), "J",
                           "copper loss per cycle the design minimised (codesign.objective: joule), sum R/(k_t n)^2 int u^2 dt")
                    for r in comp.results]  # fmt: skip
        notes.append("Objective: the drives' copper loss per cycle (codesign.objective: joule), with the rotors' reflected inertia "
                     "n^2 J_m in the dynamics; the tables' torques include it, C (11) is reported beside it.")  # fmt: skip
    if rs.drives is not None:
        table, more, rating = drive_outputs(comp, robot, rs.drives, joule, ("nonlinear", co_label))
        tables["drive"], metrics, checks = table, metrics + more, checks + rating
    return StageOutput(tables=tables, metrics=metrics, notes=notes, checks=checks)


def _checks(comp, robot, design: tuple[str, str], constrained, co, effort: np.ndarray | None = None) -> list[Check]:
    """The co-designed design (nonlinear springs, optimal trajectory) within the robot's limits; every SQP converged."""
    r = comp.get(design[1], design[0])
    which = f"the {design[0]}-spring design on its {design[1]} trajectory"
    names = list(robot.joint_names)
    checks = []
    effort = np.asarray(robot.effort_max if effort is None else effort, float)
    peak_u = np.max(np.abs(r.u), axis=0)
    ratio = np.where(np.isfinite(effort) & (effort > 0), peak_u / np.where(effort > 0, effort, 1.0), 0.0)
    eu = robot.effort_units  # 'N m' or 'N' per joint
    over = [f"{names[i]} {peak_u[i]:.3g} > {effort[i]:.3g} {eu[i]}" for i in range(robot.n) if ratio[i] > 1.0]
    j = int(np.argmax(ratio))
    checks.append(Check(
        "effort_limit", "fail" if over else "pass",
        f"{which} needs more actuator torque than the effort limits allow: {'; '.join(over)}" if over
        else f"{which} stays within the effort limits (largest use: {names[j]} at {ratio[j]:.0%} of {effort[j]:.3g} {eu[j]})",
        float(ratio[j]), 1.0, "1",
    ))  # fmt: skip
    if comp.v_max is not None:
        use = r.peak_speed / comp.v_max
        j = int(np.argmax(use))
        bad = [f"{names[i]} {r.peak_speed[i]:.3g} > {comp.v_max[i]:.3g} {robot.velocity_units[i]}" for i in range(robot.n) if use[i] > 1.0 + 1e-6]
        checks.append(Check(
            "velocity_limit", "fail" if bad else "pass",
            f"{which} moves faster than the velocity limits (3): {'; '.join(bad)}" if bad
            else f"{which} stays within the velocity limits (3) (largest use: {names[j]} at {use[j]:.0%})",
            float(use[j]), 1.0, "1",
        ))  # fmt: skip
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    beyond = np.maximum(np.max(r.q - hi, axis=0), np.max(lo - r.q, axis=0))
    pu = robot.position_units
    # the worst joint: by its excess where every joint has one unit, else by the excess relative to the joint's range
    width = np.where(np.isfinite(hi - lo) & (hi > lo), hi - lo, 1.0)
    j = int(np.argmax(beyond if len(set(pu)) == 1 else beyond / width))
    out = [f"{names[i]} by {beyond[i]:.3g} {pu[i]}" for i in range(robot.n) if beyond[i] > 1e-9]
    checks.append(Check(
        "joint_range", "fail" if out else "pass",
        f"{which} leaves the URDF joint range: {'; '.join(out)} (codesign.spring_range is wider than the joint limits)" if out
        else f"{which} stays within the URDF joint range",
        float(max(beyond[j], 0.0)), 0.0, pu[j],
    ))  # fmt: skip
    versions = ([("fixed", constrained)] if constrained is not None else []) + ([("co-optimised", co[0])] if co is not None else [])
    for kind, c in versions:
        margin = float(np.min(c.stiffness_at_points - c.k_min))
        name = "stiffness_bounds" if kind == "fixed" else "stiffness_bounds_cooptimised"
        k_unit = unit("stiffness", robot.joint_types[c.joint])
        checks.append(Check(
            name, "pass" if margin >= -1e-9 else "fail",
            f"the Fig. 7 spring ({kind} trajectory) {'meets' if margin >= -1e-9 else 'misses'} its stiffness bounds at the "
            f"waypoints: smallest margin {margin:+.3g} {k_unit}",
            margin, 0.0, k_unit,
        ))  # fmt: skip
    if all(x.trajectory == "given" for x in comp.results):  # a recorded motion: no outer optimisation to converge
        return checks
    unconverged = [x for x in comp.results if not x.converged]
    names = [f"{x.design} ({x.trajectory})" for x in unconverged]
    if co is not None and not co[1].converged:
        names.append("Fig. 7 spring, co-optimised trajectory")
    # the co-design itself not converged fails; a comparison design (no or linear springs) only warns
    own = any(x.design == design[0] and x.trajectory == design[1] for x in unconverged) or (co is not None and not co[1].converged)
    checks.append(Check(
        "sqp_converged", "fail" if own else "warn" if names else "pass",
        f"the outer optimisation did not converge for: {', '.join(names)}; raise codesign.max_iterations or loosen "
        "codesign.tolerance" + ("" if own else " (a comparison design: its numbers are an upper bound)") if names
        else f"the outer optimisation converged for all {len(comp.results)} designs",
        float(len(names)), 0.0, "1",
    ))  # fmt: skip
    return checks


def _codesign_notes(comp, rs: _Setup, cd) -> list[str]:
    types = rs.robot.joint_types
    rng = listing([f"[{a:.3g}, {b:.3g}]" for a, b in zip(rs.q_min, rs.q_max, strict=True)], [unit("position", t) for t in types])
    src = "the URDF joint limits" if cd.spring_range == "joint_limits" else "the spec"
    label = "optimal" if ("optimal", "nonlinear") in comp.rows else "given"
    base = "initial" if label == "optimal" else label
    best = comp.get(label, "nonlinear")
    if comp.v_max is None:
        speed = "No joint velocity limit (robot.velocity_limit: none)."
    else:
        vsrc = "the URDF" if rs.task.v_source == "urdf" else "the spec"
        speed = (
            f"Joint velocity limits (3) from {vsrc}: {listing([f'{v:.3g}' for v in comp.v_max], [unit('velocity', t) for t in types])}, "
            "imposed on the optimised "
            "trajectories for all t (Bernstein control points of qd); the initial trajectory is the task's, as given."
            if label == "optimal" else
            f"Joint velocity limits (3) from {vsrc}: {listing([f'{v:.3g}' for v in comp.v_max], [unit('velocity', t) for t in types])}; "
            "the recorded motion is given, so the velocity_limit check judges it against them."
        )  # fmt: skip
    abandoned = {r.design: r.abandoned for r in comp.results if r.trajectory == "optimal" and r.abandoned}
    gave_up = [] if not abandoned else [
        f"Multi-start: {sum(abandoned.values())} start(s) given up before converging "
        f"({', '.join(f'{d}: {k}' for d, k in abandoned.items())}): at their rate of decrease they could not reach the best "
        "start's cost within the iteration limit. Their final cost (and so the spread) is where they stopped; each design's "
        "optimum is its best start."
    ]
    return [
        f"Spring ranges from {src}: {rng}; the same ranges bound the trajectory, so C*(X) stays smooth (fixed spring nodes).",
        speed,
        f"N_t = {cd.time_intervals}, N = {cd.spring_intervals}, lambda = {cd.lambda_nonlinear:g} "
        f"{' or '.join(dict.fromkeys(unit('curvature_weight', t) for t in types))}; the linear design is the exact "
        "lambda -> infinity limit (affine least squares).",
        (f"Co-designed nonlinear springs: C = {best.C11:.4g} {cost_unit(types)} against {comp.get(base, 'none').C11:.4g} without springs on the "
         f"initial trajectory; multi-start spread {best.spread:.3g}." if label == "optimal" else
         f"Springs on the recorded motion (no outer loop: the motion is given): C = {best.C11:.4g} {cost_unit(types)} with the "
         f"nonlinear springs against {comp.get(base, 'none').C11:.4g} without."),
        *gave_up,
    ]


def check(spec: Spec) -> list[tuple[str, str]]:
    """What of the codesign section does not fit the robot (codesign_problems), before anything runs. The robot, its
    joints and the task are the task stage's to check: when they have a problem this says nothing more."""
    if spec.robot is None or spec.robot.urdf_xml is None or spec.task is None or spec.codesign is None:
        return []
    robot, problems = load_robot(spec)
    if robot is None:
        return []
    fields, problems = resolve_joints(spec, robot)
    if problems:
        return []
    problems = codesign_problems(spec, _joints_only(fields))
    if problems or spec.codesign.spring_range == "joint_limits":  # the task stage holds the waypoints to the URDF range
        return problems
    setup, _, _ = resolve(spec)
    return [] if setup is None else _waypoints_outside(setup, *spring_ranges(spec, setup)[:2])


def _waypoints_outside(setup: TaskSetup, q_min: np.ndarray, q_max: np.ndarray) -> list[tuple[str, str]]:
    """The waypoints whose joint values lie outside an explicit spring range, which bounds the trajectory (3) too."""
    pu = [unit("position", t) for t in setup.types]
    bad = [f"{name} has {setup.names[i]} = {setup.q_bar[k, i]:.4g} {pu[i]}, outside [{q_min[i]:.4g}, {q_max[i]:.4g}]"
           for k, name in enumerate(setup.waypoint_names) for i in range(setup.n)
           if not q_min[i] - 1e-12 <= setup.q_bar[k, i] <= q_max[i] + 1e-12]  # fmt: skip
    if not bad:
        return []
    return [("codesign.spring_range", f"the waypoints must lie inside the spring range, which also bounds the trajectory: {'; '.join(bad)}")]


def _joints_only(fields: dict) -> TaskSetup:
    """A TaskSetup of the joints alone (no waypoints), for the checks that need no inverse kinematics."""
    empty = np.zeros(0)
    return TaskSetup(**fields, waypoint_names=(), kinds=(), t1=empty, t2=empty, stop=np.zeros(0, bool), xyz=np.zeros((0, 3)),
                     q_bar=np.zeros((0, len(fields["names"]))), ik_rules=())  # fmt: skip


STAGE = Stage(
    name="codesign",
    run=run,
    figures="pnsa_cli.report.figures.codesign",
    section="codesign",
    reads=("robot", "task", "codesign"),
    needs=("task",),
    tables=("trajectory", "springs", "nodes", "table2", "lambda_sweep", "waypoints", "path", "limits", "joint_range", "reproduction"),
    requires=("robot", "task"),
    check=check,
    key_metrics=("cost_nonlinear_optimal", "saving_nonlinear_optimal"),
)
