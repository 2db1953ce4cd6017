"""Co-design stage: joint trajectory and parallel nonlinear springs together (Schmit & Okada 2012, Secs. 2-5).

Table 2's six designs (no, linear and nonlinear springs, each on the initial and on its own
co-optimised trajectory) under the joint range and velocity limits of (3), the lambda sweep (Fig. 6)
and the stiffness-constrained spring (Fig. 7), on the robot of the spec's URDF (Pinocchio).
`check` loads the robot and solves the task's inverse kinematics before anything runs, so a bad
URDF, an unreachable waypoint or a task too fast for the velocity limits is a spec error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.papers import schmit2012
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.robot.drivetrain import joule_weights, reflected_inertia
from pnsa_cli.spec import Spec, section_values, window_edges_off_grid
from pnsa_cli.stages.common import PaperValue, Stage, reproduction_table
from pnsa_cli.stages.drives import drive_outputs, resolve_drives
from pnsa_cli.units import column_unit, cost_unit, listing, mixed, unit
from pnsa_cli.units import per_joint as units_by_joint


@dataclass(frozen=True)
class RobotSetup:
    """The robot and the task as the spec gives them, resolved to arrays for the numerics.

    sprung (n,) bool; effort (n,) [N m or N] and its source; v_max (n,) [rad/s or m/s] of (3) or None
    and its source (urdf | spec | none); transmission (n,) motor/joint ratios [1]; q_min, q_max (n,)
    spring (and trajectory) ranges; q_bar (W, n) the waypoints' joint values; ik_rule: how they were
    found (for the notes).
    """

    robot: Any
    sprung: np.ndarray
    effort: np.ndarray
    effort_source: str
    v_max: np.ndarray | None
    v_source: str
    transmission: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    q_bar: np.ndarray
    ik_rule: str
    drives: list | None = None  # one robot.drivetrain.Drive per joint (robot.drives), or None


def per_joint(value: Any, robot: Any, field: str, default: np.ndarray | None) -> tuple[np.ndarray | None, list[tuple[str, str]]]:
    """One value per joint from a list in URDF order or a name -> value mapping (others: default).

    Returns (array (n,) or None, problems): a list of the wrong length, an unknown joint name, or a
    mapping that leaves a joint without value when there is no default, are spec problems at `field`.
    """
    names = list(robot.joint_names)
    if isinstance(value, dict):
        unknown = [k for k in value if k not in names]
        if unknown:
            return None, [(f"{field}.{k}", f"unknown joint (have: {', '.join(names)})") for k in unknown]
        missing = [k for k in names if k not in value]
        if missing and default is None:
            return None, [(field, f"no value for joint(s) {', '.join(missing)}: give every joint ({', '.join(names)})")]
        out = np.array([float(value[k]) if k in value else float(default[i]) for i, k in enumerate(names)])
        return out, []
    if len(value) != robot.n:
        return None, [(field, f"needs {robot.n} values, one per joint ({', '.join(names)}) (got {len(value)})")]
    return np.asarray(value, float), []


_SETUPS: dict[str, tuple[RobotSetup | None, list[tuple[str, str]]]] = {}


def robot_setup(spec: Spec) -> tuple[RobotSetup | None, list[tuple[str, str]]]:
    """(RobotSetup or None, spec problems), for `check` and `run` alike (the same IK, solved once per process)."""
    import json

    key = json.dumps({k: section_values(spec, (k,))[k] for k in ("robot", "task", "codesign")}, sort_keys=True)
    if key not in _SETUPS:
        if len(_SETUPS) > 8:
            _SETUPS.clear()
        _SETUPS[key] = _robot_setup(spec)
    return _SETUPS[key]


def _robot_setup(spec: Spec) -> tuple[RobotSetup | None, list[tuple[str, str]]]:
    from pnsa_cli.robot.model import Robot, UrdfError

    rb, cd = spec.robot, spec.codesign
    try:
        robot = Robot.from_urdf_string(rb.urdf_xml, ee_frame=rb.end_effector)
    except UrdfError as exc:
        return None, [("robot.urdf", f"{rb.urdf}: {p}") for p in exc.problems]
    except ValueError as exc:
        return None, [("robot.urdf", f"{rb.urdf}: {exc}")]
    names = list(robot.joint_names)
    problems: list[tuple[str, str]] = []
    if rb.springs == "all":
        sprung = np.ones(robot.n, bool)
    else:
        unknown = [j for j in rb.springs if j not in names]
        problems += [(f"robot.springs.{rb.springs.index(j)}", f"unknown joint '{j}' (have: {', '.join(names)})") for j in unknown]
        sprung = np.array([j in rb.springs for j in names])
        if not sprung.any() and not unknown:
            problems.append(("robot.springs", "names no joint: give at least one joint that carries a spring"))
    urdf_effort = np.asarray(robot.effort_max, float)
    effort, more = (urdf_effort, []) if rb.effort_limit == "urdf" else per_joint(rb.effort_limit, robot, "robot.effort_limit", urdf_effort)
    problems += more
    v_max, v_source = None, "none"
    if rb.velocity_limit == "urdf":
        v = np.asarray(robot.v_max, float)
        bad = [names[i] for i in range(robot.n) if not (v[i] > 0 and math.isfinite(v[i]))]
        if bad:
            problems.append(("robot.velocity_limit",
                             f"the URDF gives joint(s) {', '.join(bad)} no positive velocity limit; give one value per joint, or none"))
        v_max, v_source = v, "urdf"
    elif rb.velocity_limit != "none":
        v_max, more = per_joint(rb.velocity_limit, robot, "robot.velocity_limit", np.asarray(robot.v_max, float))
        problems += more
        v_source = "spec"
    transmission, more = (np.ones(robot.n), []) if rb.transmission is None else per_joint(rb.transmission, robot, "robot.transmission", np.ones(robot.n))
    problems += more
    if cd.spring_range == "joint_limits":
        q_min, q_max = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
        open_ended = [names[i] for i in range(robot.n) if not (math.isfinite(q_min[i]) and math.isfinite(q_max[i]))]
        if open_ended:
            problems.append(("codesign.spring_range", f"joint(s) {', '.join(open_ended)} have no finite URDF limits "
                             "(continuous): give one [q_min, q_max] pair per joint"))  # fmt: skip
    elif len(cd.spring_range) != robot.n:
        problems.append(("codesign.spring_range", f"needs {robot.n} pairs, one per joint (got {len(cd.spring_range)})"))
        q_min = q_max = None
    else:
        pairs = np.asarray(cd.spring_range, float)
        q_min, q_max = pairs[:, 0], pairs[:, 1]
    sc_ = cd.stiffness_constraint
    if sc_ is not None:
        if not 1 <= sc_.joint <= robot.n:
            problems.append(("codesign.stiffness_constraint.joint", f"joint {sc_.joint} does not exist (the robot has joints 1..{robot.n})"))
        elif not sprung[sc_.joint - 1]:
            problems.append(("codesign.stiffness_constraint.joint", f"joint {sc_.joint} ({names[sc_.joint - 1]}) carries no spring (robot.springs)"))
    if not 1 <= cd.sweep_joint <= robot.n:
        problems.append(("codesign.sweep_joint", f"joint {cd.sweep_joint} does not exist (the robot has joints 1..{robot.n})"))
    elif not sprung[cd.sweep_joint - 1]:
        problems.append(("codesign.sweep_joint", f"joint {cd.sweep_joint} ({names[cd.sweep_joint - 1]}) carries no spring (robot.springs)"))
    drives, more = resolve_drives(rb.drives, names)
    problems += more
    if cd.objective == "joule":
        if rb.drives is None:
            problems.append(("codesign.objective", "joule needs robot.drives (each joint's resistance, torque constant and ratio)"))
        elif drives is not None:
            dry = [n for n, d in zip(names, drives, strict=True) if not d.resistance > 0]
            if dry:
                problems.append(("codesign.objective", f"joule weighs each joint by R / (k_t n)^2: joint(s) {', '.join(dry)} have "
                                 "resistance 0 in robot.drives, which would leave their torque free"))  # fmt: skip
    q_bar, rules, more = _waypoint_joints(spec, robot)
    problems += more
    if problems:
        return None, problems
    return RobotSetup(robot, sprung, effort, "urdf" if rb.effort_limit == "urdf" else "spec", v_max, v_source, transmission,
                      q_min, q_max, q_bar, "; ".join(dict.fromkeys(rules)), drives), []  # fmt: skip


def _waypoint_joints(spec: Spec, robot: Any) -> tuple[np.ndarray, list[str], list[tuple[str, str]]]:
    """(W, n) joint values of the waypoints, the IK rules used, and the problems (unreachable, outside the limits).

    Joint-space waypoints are taken as given; Cartesian ones (position or pose) are solved in time
    order, each from the previous waypoint's joint values (task.initial_guess for the first). A target
    that repeats an earlier one takes that waypoint's joint values: on a redundant robot the nearest
    solution could differ, and a periodic task (p5 = p1 in Table 1) needs the same joints at both ends.
    """
    from pnsa_cli.robot.numeric_ik import pose_target, position_target
    from pnsa_cli.robot.task_ik import numeric_rule, waypoint_ik

    task = spec.task
    problems: list[tuple[str, str]] = []
    q_prev = None
    if task.initial_guess is not None:
        q_prev, more = per_joint(task.initial_guess, robot, "task.initial_guess", None)
        problems += more
    rows, solved = [], {}
    # one sentence per rule that placed a waypoint, in the order the rules first apply; the numeric IK's says
    # what its first waypoint started from (the rule a call of waypoint_ik reports sees one waypoint only)
    rules: dict[str, str] = {}
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    for i, w in enumerate(task.waypoints):
        path = f"task.waypoints.{i}"
        q = None
        if w.joints is not None:
            q, more = per_joint(w.joints, robot, f"{path}.joints", None)
            problems += more
            if q is not None:
                out = [f"{robot.joint_names[j]} = {q[j]:.4g} outside [{lo[j]:.4g}, {hi[j]:.4g}]" for j in range(robot.n)
                       if not lo[j] - 1e-12 <= q[j] <= hi[j] + 1e-12]  # fmt: skip
                if out:
                    problems.append((f"{path}.joints", f"beyond the URDF joint limits: {'; '.join(out)}"))
                rules.setdefault("joints", "joint-space waypoints as given")
        else:
            field = f"{path}.position" if w.position is not None else f"{path}.pose"
            same = repr(w.position if w.position is not None else w.pose.model_dump())
            if same in solved:
                q = solved[same]
                rows.append(q)
                q_prev = q
                rules.setdefault("repeat", "a waypoint whose target repeats an earlier one's takes that waypoint's joint values")
                continue
            try:
                target = (position_target(w.position, w.name) if w.position is not None
                          else pose_target(w.pose.position, quaternion=w.pose.quaternion, rpy=w.pose.rpy, name=w.name))
                res = waypoint_ik(robot, [target], method=spec.robot.ik, elbow=task.elbow, q_init=q_prev)
                q = res.q[0]
                solved[same] = q
                if res.method == "numeric":
                    first = None  # the first waypoint is given in joint space: every IK start is a previous waypoint
                    if i == 0:
                        first = ("task.initial_guess" if task.initial_guess is not None
                                 else "the zero configuration clipped into the limits (task.initial_guess is not given)")
                    rules.setdefault("numeric", numeric_rule(first))
                else:
                    unused = "; task.initial_guess is not used (the closed form needs no start)" if task.initial_guess is not None else ""
                    rules.setdefault("closed_form", res.rule + unused)
            except (NumericsError, ValueError) as exc:
                problems.append((field, str(exc)))
        rows.append(q if q is not None else np.full(robot.n, np.nan))
        if q is not None:
            q_prev = q
    return np.array(rows).reshape(len(task.waypoints), robot.n), list(rules.values()), problems


def stop_windows(spec: Spec, q_bar) -> list:
    """The task's waypoints as the trajectory's stop windows (Schmit & Okada Sec. 4.4, Table 1) at their joint
    values q_bar (W, n): what the co-design, its feasibility check and the emulation's co-optimisation hold."""
    from pnsa_cli.trajectory.hermite_traj import StopWindow

    return [StopWindow(w.t[0], w.t[1], q, w.name, rest=w.stop) for w, q in zip(spec.task.waypoints, q_bar, strict=True)]


def codesign_robot(spec: Spec) -> RobotSetup:
    """The resolved robot and task of a valid spec (validation has reported any problem already)."""
    setup, problems = robot_setup(spec)
    if setup is None:
        path, message = problems[0]
        raise NumericsError(f"{path}: {message}")
    return setup


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Table 2 designs (none, linear, nonlinear x initial, optimal), the lambda sweep (Fig. 6), Fig. 7."""
    from pnsa_cli.trajectory import designs

    cd, task = spec.codesign, spec.task
    rs = codesign_robot(spec)
    robot, q_bar, q_min, q_max, v_max = rs.robot, rs.q_bar, rs.q_min, rs.q_max, rs.v_max
    windows = stop_windows(spec, q_bar)
    # the joule objective: the rotors' n^2 J_m in the dynamics, each joint's torque weighted by sqrt(2 R / (k_t n)^2)
    joule = cd.objective == "joule"
    dynamics = robot.with_armature(reflected_inertia(rs.drives)) if joule else robot
    scale = np.sqrt(2.0 * joule_weights(rs.drives)) if joule else None
    optimised = dynamics.scaled(scale) if joule else robot
    comp_opt = designs.compare_designs(
        optimised, windows, task.period, q_min, q_max, n_t=cd.time_intervals, n_spring=cd.spring_intervals,
        lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points, maxiter=cd.max_iterations, ftol=cd.tolerance,
        progress=progress("outer optimisation (multi-start SQP)"),
        periodic=task.periodic, v_max=v_max, sprung=None if rs.sprung.all() else rs.sprung,
    )  # fmt: skip
    comp = designs.physical(comp_opt, scale) if joule else comp_opt
    j = cd.sweep_joint - 1
    nl_cost = designs.design_cost(comp, dynamics, "nonlinear")  # a fixed trajectory's springs do not depend on the objective
    X_opt = comp.get("optimal", "nonlinear").X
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
    tables = _codesign_tables(comp, rs, sweep, constrained, co, windows, task, paper)
    metrics = _codesign_metrics(comp, robot, windows, task, constrained, co)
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
    checks = _checks(comp, robot, ("nonlinear", "optimal"), constrained, co, rs.effort)
    if joule:
        metrics += [Metric(f"objective_{r.design}_{r.trajectory}", float(r.objective), "J",
                           "copper loss per cycle the design minimised (codesign.objective: joule), sum R/(k_t n)^2 int u^2 dt")
                    for r in comp.results]  # fmt: skip
        notes.append("Objective: the drives' copper loss per cycle (codesign.objective: joule), with the rotors' reflected inertia "
                     "n^2 J_m in the dynamics; the tables' torques include it, C (11) is reported beside it.")  # fmt: skip
    if rs.drives is not None:
        table, more, rating = drive_outputs(comp, robot, rs.drives, joule, ("nonlinear", "optimal"))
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


def _codesign_tables(comp, rs: RobotSetup, sweep, constrained, co, windows, task, paper) -> dict[str, Table]:
    robot, ratio = rs.robot, rs.transmission
    types = robot.joint_types
    sprung_types = [t for t, s in zip(types, rs.sprung, strict=True) if s]
    sprung_numbers = [i + 1 for i in range(robot.n) if rs.sprung[i]]
    col = lambda q: column_unit(q, types)  # noqa: E731 (a column over every joint)
    scol = lambda q: column_unit(q, sprung_types)  # noqa: E731 (a column over the sprung joints)
    traj, springs, nodes, table2 = [], [], [], []
    for r in comp.results:
        n_s = r.t.size
        for i in range(robot.n):
            w_i = r.w[:, i] if r.w.size else np.zeros(n_s)
            traj.append(pd.DataFrame({
                "design": r.design, "trajectory": r.trajectory, "t": r.t, "joint": i + 1, "q": r.q[:, i], "qd": r.qd[:, i],
                "qdd": r.qdd[:, i], "u0": r.u0[:, i], "w": w_i, "u": r.u[:, i], "u_motor": r.u[:, i] / ratio[i],
                "w_motor": w_i / ratio[i], "weight": r.weights,
            }))  # fmt: skip
            if rs.sprung[i]:
                springs.append(pd.DataFrame({
                    "design": r.design, "trajectory": r.trajectory, "joint": i + 1, "q": r.q_profile[i], "w": r.w_profile[i],
                    "stiffness": r.stiffness_profile[i], "w_motor": r.w_profile[i] / ratio[i],
                }))  # fmt: skip
            table2.append(
                {
                    "design": r.design,
                    "trajectory": r.trajectory,
                    "joint": i + 1,
                    "mean_abs_u": float(r.mean_abs_u[i]),
                    "paper_mean_abs_u": np.nan if paper is None else paper[(r.trajectory, r.design)][i],
                    "has_paper_value": paper is not None,
                    "peak_speed": float(r.peak_speed[i]),
                    "peak_abs_u": float(np.max(np.abs(r.u[:, i]))),
                }
            )
        X = np.asarray(r.X, float).reshape(robot.n, -1)
        for i in range(robot.n):
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "X",
                        "joint": i + 1,
                        "index": np.arange(X.shape[1]),
                        "value": X[i],
                    }
                )
            )
        Y = np.asarray(r.Y, float).reshape(robot.n, -1) if np.size(r.Y) else np.zeros((robot.n, 0))
        for i in np.flatnonzero(rs.sprung):  # an unsprung joint has no spring parameters (its y_i = 0)
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "Y",
                        "joint": i + 1,
                        "index": np.arange(Y.shape[1]),
                        "value": Y[i],
                    }
                )
            )
    lam = pd.concat(
        [pd.DataFrame({"lambda": l, "q": sweep.q_profile, "w": sweep.w_profile[k], "stiffness": sweep.stiffness_profile[k],
                       "C11": sweep.C11[k], "curvature": sweep.curvature[k], "joint": sweep.joint + 1})
         for k, l in enumerate(sweep.lambdas)], ignore_index=True,
    )  # fmt: skip
    tables = {
        "trajectory": Table(
            pd.concat(traj, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": "initial|optimal",
                "t": "s",
                "joint": "1",
                "q": col("position"),
                "qd": col("velocity"),
                "qdd": col("acceleration"),
                "u0": col("effort"),
                "w": col("effort"),
                "u": col("effort"),
                "u_motor": col("effort_motor"),
                "w_motor": col("effort_motor"),
                "weight": "s",
            },
            "joint trajectories and torques: u0 (12) without springs, w the spring torque, u = u0 - w (13); u_motor and "
            "w_motor at the motor, through robot.transmission (N instead of Nm for a prismatic joint); weight: the sample's "
            "quadrature weight (int f dt = sum weight f over one period)",
            units_by_joint({"q": "position", "qd": "velocity", "qdd": "acceleration", "u0": "effort", "w": "effort", "u": "effort",
                       "u_motor": "effort_motor", "w_motor": "effort_motor"}, types),  # fmt: skip
        ),
        "springs": Table(
            pd.concat(springs, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": "initial|optimal",
                "joint": "1",
                "q": scol("position"),
                "w": scol("effort"),
                "stiffness": scol("stiffness"),
                "w_motor": scol("effort_motor"),
            },
            "spring torque profiles w_i(q_i), stiffness -dw/dq and the torque at the motor, of the sprung joints",
            units_by_joint({"q": "position", "w": "effort", "stiffness": "stiffness", "w_motor": "effort_motor"}, sprung_types, sprung_numbers),
        ),
        "nodes": Table(
            pd.concat(nodes, ignore_index=True),
            {
                "design": "",
                "trajectory": "",
                "vector": "X|Y",
                "joint": "1",
                "index": "1",
                "value": f"{col('trajectory_node')} for X; {scol('effort_node') if sprung_types else 'Nm'} for Y",
            },
            "trajectory nodes X (32) and spring nodes Y (25) of each design",
        ),
        "table2": Table(
            pd.DataFrame(table2),
            {
                "design": "",
                "trajectory": "",
                "joint": "1",
                "mean_abs_u": col("effort"),
                "paper_mean_abs_u": col("effort"),
                "has_paper_value": "bool",
                "peak_speed": col("velocity"),
                "peak_abs_u": col("effort"),
            },
            "Table 2: mean |u_i| per design, beside the paper's, and the exact peak joint speed (limits.parquet has its bound)",
            units_by_joint({"mean_abs_u": "effort", "paper_mean_abs_u": "effort", "peak_speed": "velocity", "peak_abs_u": "effort"}, types),
        ),
        "lambda_sweep": Table(
            lam,
            {
                "lambda": unit("curvature_weight", types[sweep.joint]),
                "q": unit("position", types[sweep.joint]),
                "w": unit("effort", types[sweep.joint]),
                "stiffness": unit("stiffness", types[sweep.joint]),
                "C11": cost_unit(types),
                "curvature": unit("curvature", types[sweep.joint]),
                "joint": "1",
            },
            "Fig. 6: the spring of codesign.sweep_joint for several lambda",
        ),
    }
    if constrained is not None:
        versions = [("fixed", constrained)] + ([("co-optimised", co[0])] if co is not None else [])
        tables["constrained_spring"] = Table(
            pd.concat(
                [
                    pd.DataFrame({"trajectory": kind, "q": c.q_profile, "w": c.w_profile, "stiffness": c.stiffness_profile,
                                  "w_unconstrained": c.w_unconstrained})
                    for kind, c in versions
                ],
                ignore_index=True,
            ),  # fmt: skip
            {"trajectory": "fixed|co-optimised", "q": unit("position", types[constrained.joint]), "w": unit("effort", types[constrained.joint]),
             "stiffness": unit("stiffness", types[constrained.joint]), "w_unconstrained": unit("effort", types[constrained.joint])},
            "Fig. 7: spring with stiffness lower bounds, on the unconstrained optimum's trajectory (fixed) and, if asked, "
            "on a trajectory co-optimised with it; w_unconstrained is the unconstrained spring on the same trajectory",
        )
        tables["stiffness_points"] = Table(
            pd.concat(
                [
                    pd.DataFrame(
                        {
                            "trajectory": kind,
                            "q": c.points,
                            "k_min": c.k_min,
                            "stiffness": c.stiffness_at_points,
                            "stiffness_unconstrained": c.unconstrained_stiffness_at_points,
                            "active": c.active,
                            "w": np.interp(c.points, c.q_profile, c.w_profile),
                        }
                    )
                    for kind, c in versions
                ],
                ignore_index=True,
            ),
            {
                "trajectory": "fixed|co-optimised",
                "q": unit("position", types[constrained.joint]),
                "k_min": unit("stiffness", types[constrained.joint]),
                "stiffness": unit("stiffness", types[constrained.joint]),
                "stiffness_unconstrained": unit("stiffness", types[constrained.joint]),
                "active": "bool",
                "w": unit("effort", types[constrained.joint]),
            },
            "Fig. 7: the constrained points, active or not",
        )
    fk = robot.forward_kinematics(rs.q_bar)
    rows = []
    for k, w in enumerate(task.waypoints):
        kind = "position" if w.position is not None else "pose" if w.pose is not None else "joints"
        p = w.position if w.position is not None else w.pose.position if w.pose is not None else fk[k]
        rows.append({"name": w.name, "kind": kind, "t1": w.t[0], "t2": w.t[1], "x": float(p[0]), "y": float(p[1]), "z": float(p[2])})
    tables["waypoints"] = Table(
        pd.DataFrame(rows),
        {"name": "", "kind": "position|pose|joints", "t1": "s", "t2": "s", "x": "m", "y": "m", "z": "m"},
        "Table 1: stop windows; x, y, z the end effector there (the target, or the forward kinematics of joint-space waypoints)",
    )
    tables["limits"] = Table(
        pd.DataFrame(
            {
                "joint": np.arange(1, robot.n + 1),
                "name": list(robot.joint_names),
                "type": list(robot.joint_types),
                "sprung": rs.sprung,
                "q_min": comp.q_min,
                "q_max": comp.q_max,
                "v_max": np.full(robot.n, np.inf) if comp.v_max is None else comp.v_max,
                "v_max_source": rs.v_source,
                "effort_max": rs.effort,
                "effort_source": rs.effort_source,
                "transmission": ratio,
            }
        ),
        {"joint": "1", "name": "", "type": "revolute|continuous|prismatic", "sprung": "bool", "q_min": col("position"),
         "q_max": col("position"), "v_max": col("velocity"), "v_max_source": "urdf|spec|none",
         "effort_max": col("effort"), "effort_source": "urdf|spec", "transmission": "1"},
        "Bounds (3) of the optimised trajectories: joint range (= spring range) and speed, the effort limits and the "
        "motor/joint ratios; v_max (and effort_max) is inf, not NaN, where there is no bound",
        units_by_joint({"q_min": "position", "q_max": "position", "v_max": "velocity", "effort_max": "effort"}, types),
    )  # fmt: skip
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    bounded = np.isfinite(lo) & np.isfinite(hi)
    tables["joint_range"] = Table(
        pd.DataFrame({"joint": np.arange(1, robot.n + 1), "name": list(robot.joint_names), "q_lower": np.where(bounded, lo, np.nan),
                      "q_upper": np.where(bounded, hi, np.nan), "bounded": bounded}),
        {"joint": "1", "name": "", "q_lower": col("position"), "q_upper": col("position"), "bounded": "bool"},
        "the URDF's own joint range, which the joint_range check judges the co-design against (the spring range of "
        "limits.parquet may be narrower or, given in codesign.spring_range, wider); a continuous joint is unbounded (NaN)",
        units_by_joint({"q_lower": "position", "q_upper": "position"}, types),
    )  # fmt: skip
    paths = []
    for r in comp.results:
        xyz = robot.forward_kinematics(r.q)
        paths.append(
            pd.DataFrame({"design": r.design, "trajectory": r.trajectory, "t": r.t, "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]})
        )
    tables["path"] = Table(
        pd.concat(paths, ignore_index=True),
        {"design": "", "trajectory": "", "t": "s", "x": "m", "y": "m", "z": "m"},
        "end-effector path (Fig. 4)",
    )
    return tables


def _stop_violation(r, robot, windows) -> float:
    worst = 0.0
    for w in windows:
        inside = (r.t >= w.t1 - 1e-12) & (r.t <= w.t2 + 1e-12)
        if not inside.any():
            continue
        target = robot.forward_kinematics(w.q_bar[None, :])[0]
        xyz = robot.forward_kinematics(r.q[inside])
        worst = max(worst, float(np.max(np.linalg.norm(xyz - target, axis=1))))
    return worst


def _peak_speed_metrics(name: str, peak_speed: np.ndarray, types, what: str) -> list[Metric]:
    """Largest joint speed of a trajectory, peak_speed_<name> in its joints' unit; on a robot with both kinds of
    joints, over the rotary joints [rad/s], and peak_linear_speed_<name> over the prismatic ones [m/s]: a speed
    in rad/s is never compared with one in m/s."""
    if not mixed(types):
        return [Metric(f"peak_speed_{name}", float(np.max(peak_speed)), unit("velocity", types[0]), f"largest |qd_i(t)| of {what}")]
    out = []
    for metric, joint_unit, which in ((f"peak_speed_{name}", "rad/s", "revolute"), (f"peak_linear_speed_{name}", "m/s", "prismatic")):
        sel = [i for i, t in enumerate(types) if unit("velocity", t) == joint_unit]
        out.append(Metric(metric, float(np.max(peak_speed[sel])), joint_unit, f"largest |qd_i(t)| of {what} over its {which} joints"))
    return out


def _codesign_metrics(comp, robot, windows, task, constrained, co) -> list[Metric]:
    metrics = []
    types = robot.joint_types
    c_unit = cost_unit(types)
    for r in comp.results:
        metrics.append(Metric(f"cost_{r.design}_{r.trajectory}", r.C11, c_unit, "C of (11), without the penalty"))
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_{r.design}_{r.trajectory}", float(r.mean_abs_u[i]), unit("effort", types[i]),
                                  "(1/T) int |u_i| dt"))
        if r.trajectory == "optimal":
            metrics.append(Metric(f"multistart_spread_{r.design}", r.spread, c_unit, "max - min final cost over the starts"))
            metrics.append(Metric(f"multistart_abandoned_{r.design}", float(r.abandoned), "1",
                                  "starts given up: they could not reach the best start's cost at their rate of decrease"))
            metrics.append(Metric(f"converged_{r.design}", float(r.converged), "bool", "SQP reported success"))
            metrics += _peak_speed_metrics(r.design, r.peak_speed, types, "the optimum")
            if comp.v_max is not None:
                use = float(np.max(r.peak_speed / comp.v_max))
                metrics.append(Metric(f"speed_limit_use_{r.design}", use, "1", "max_i peak |qd_i| / its velocity limit (3); 1 = at the limit"))
    metrics.append(
        Metric(
            "max_stop_violation",
            max(_stop_violation(r, robot, windows) for r in comp.results),
            "m",
            "largest end-effector distance from a waypoint inside its window",
        )
    )
    metrics.append(
        Metric(
            "saving_nonlinear_optimal",
            1 - comp.get("optimal", "nonlinear").C11 / comp.get("initial", "none").C11,
            "1",
            "relative cost saving of the co-designed nonlinear spring",
        )
    )
    if constrained is not None:
        metrics += _constrained_metrics(constrained, "fixed", "on the fixed trajectory", types)
    if co is not None:
        c, opt = co
        metrics += _constrained_metrics(c, "cooptimised", "trajectory co-optimised", types)
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_constrained_cooptimised", float(c.mean_abs_u[i]), unit("effort", types[i]),
                                  "(1/T) int |u_i| dt"))
        metrics.append(Metric("converged_constrained_cooptimised", float(opt.converged), "bool", "SQP reported success"))
        metrics += _peak_speed_metrics("constrained_cooptimised", opt.peak_speed, types, "that trajectory")
        if comp.v_max is not None:
            metrics.append(
                Metric(
                    "speed_limit_use_constrained_cooptimised", float(np.max(opt.peak_speed / comp.v_max)), "1", "max_i peak |qd_i| / its limit (3)"
                )
            )
    return metrics


def _constrained_metrics(c, kind: str, where: str, types) -> list[Metric]:
    """Metrics of one Fig. 7 spring (kind: fixed | cooptimised); the fixed one keeps the paper's names."""
    tail = "" if kind == "fixed" else "_cooptimised"
    return [
        Metric(f"active_stiffness_constraints{tail}", float(np.sum(c.active)), "1", f"Fig. 7: active bounds, {where}"),
        Metric(
            f"constrained_min_stiffness_margin{tail}",
            float(np.min(c.stiffness_at_points - c.k_min)),
            unit("stiffness", types[c.joint]),
            f"smallest stiffness minus bound at the points (>= 0), {where}",
        ),
        Metric(f"cost_constrained_{kind}", c.C11, cost_unit(types), f"C of (11) with the Fig. 7 spring, {where}"),
        Metric(f"objective_constrained_{kind}", c.C, cost_unit(types), f"C of (60) with the curvature penalty, {where}"),
    ]


def _codesign_notes(comp, rs: RobotSetup, cd) -> list[str]:
    names, types = rs.robot.joint_names, rs.robot.joint_types
    rng = listing([f"[{a:.3g}, {b:.3g}]" for a, b in zip(rs.q_min, rs.q_max, strict=True)], [unit("position", t) for t in types])
    src = "the URDF joint limits" if cd.spring_range == "joint_limits" else "the spec"
    best = comp.get("optimal", "nonlinear")
    if comp.v_max is None:
        speed = "No joint velocity limit (robot.velocity_limit: none)."
    else:
        vsrc = "the URDF" if rs.v_source == "urdf" else "the spec"
        speed = (
            f"Joint velocity limits (3) from {vsrc}: {listing([f'{v:.3g}' for v in comp.v_max], [unit('velocity', t) for t in types])}, "
            "imposed on the optimised "
            "trajectories for all t (Bernstein control points of qd); the initial trajectory is the task's, as given."
        )
    springs = "every joint" if rs.sprung.all() else ", ".join(n for n, s in zip(names, rs.sprung, strict=True) if s) + " only"
    abandoned = {r.design: r.abandoned for r in comp.results if r.trajectory == "optimal" and r.abandoned}
    gave_up = [] if not abandoned else [
        f"Multi-start: {sum(abandoned.values())} start(s) given up before converging "
        f"({', '.join(f'{d}: {k}' for d, k in abandoned.items())}): at their rate of decrease they could not reach the best "
        "start's cost within the iteration limit. Their final cost (and so the spread) is where they stopped; each design's "
        "optimum is its best start."
    ]
    return [
        f"Robot: {rs.robot.n} joints ({', '.join(names)}); parallel springs on {springs} (robot.springs). Waypoints: {rs.ik_rule}.",
        f"Spring ranges from {src}: {rng}; the same ranges bound the trajectory, so C*(X) stays smooth (fixed spring nodes).",
        speed,
        f"N_t = {cd.time_intervals}, N = {cd.spring_intervals}, lambda = {cd.lambda_nonlinear:g} "
        f"{' or '.join(dict.fromkeys(unit('curvature_weight', t) for t in types))}; the linear design is the exact "
        "lambda -> infinity limit (affine least squares).",
        f"Co-designed nonlinear springs: C = {best.C11:.4g} {cost_unit(types)} against {comp.get('initial', 'none').C11:.4g} without springs on the "
        f"initial trajectory; multi-start spread {best.spread:.3g}.",
        *gave_up,
    ]


def _speed_needed(spec: Spec, q_bar: Any, v_max: Any, types) -> list[tuple[str, str]]:
    """Stop-to-stop moves the velocity limits (3) make impossible: say which.

    The waypoints are in time order, the first window starts at 0 and the last ends at T, so the
    moves are between consecutive windows. The optimiser bounds the Bernstein points of qd on every
    interval (hermite_traj.velocity_constraint_matrix); from rest to rest over a gap of m intervals of
    dt = T / N_t a joint can then move at most v_max (gap - 2 dt / 3): dt v_max on each interior
    interval and 2/3 of it on the first and the last, whose end slope is zero (tight: a trajectory at
    the bound on every control point reaches it). A larger move has no feasible trajectory.
    """
    dt = spec.task.period / spec.codesign.time_intervals
    pu, vu = [unit("position", t) for t in types], [unit("velocity", t) for t in types]
    windows = list(zip(spec.task.waypoints, q_bar, strict=True))
    problems = []
    for (wa, qa), (wb, qb) in zip(windows, windows[1:], strict=False):
        gap = wb.t[0] - wa.t[1]
        if gap <= 0 or not (wa.stop and wb.stop):  # adjacent windows share a node; a via point need not start from rest
            continue
        reach = gap - 2.0 * dt / 3.0
        for i in range(len(qa)):
            move = abs(float(qb[i] - qa[i]))
            need = move / reach
            if need > v_max[i] * (1 + 1e-9):
                problems.append(
                    (
                        "robot.velocity_limit",
                        f"joint {i + 1} must move {move:.4g} {pu[i]} from {wa.name} to {wb.name} in {gap:.4g} s, which needs at least "
                        f"{need:.4g} {vu[i]} at N_t = {spec.codesign.time_intervals} (move / (gap - 2 dt/3)); its limit is {v_max[i]:.4g} {vu[i]}",
                    )
                )
    return problems


def check(spec: Spec) -> list[tuple[str, str]]:
    """Load the robot and solve the task's inverse kinematics now, so a bad URDF, an unreachable
    waypoint, joint names or counts that do not fit the robot, stop windows the trajectory cannot hold
    (a jump between adjacent windows, periodic ends that differ: the stage's own `parameterize` says so),
    or a task too fast for the velocity limits (3) are spec errors (exit 2) before any run folder exists.
    Runs on every spec that parses as a model, also when the parse found problems between fields; the
    trajectory's own checks need every window edge on a node time (the parse reports those that are not)."""
    if spec.robot is None or spec.robot.urdf_xml is None or spec.task is None or spec.codesign is None:
        return []
    rs, problems = robot_setup(spec)
    if problems or window_edges_off_grid(spec):
        return problems
    from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid

    cd = spec.codesign
    windows = stop_windows(spec, rs.q_bar)
    try:
        parameterize(rs.robot.n, time_grid(spec.task.period, cd.time_intervals, cd.gauss_points), windows, spec.task.periodic)
    except ValueError as exc:
        return [("task.waypoints", str(exc))]
    return [] if rs.v_max is None else _speed_needed(spec, rs.q_bar, rs.v_max, rs.robot.joint_types)


STAGE = Stage(
    name="codesign",
    run=run,
    figures="pnsa_cli.report.figures.codesign",
    section="codesign",
    reads=("robot", "task", "codesign"),
    needs=(),
    tables=("trajectory", "springs", "nodes", "table2", "lambda_sweep", "waypoints", "path", "limits", "joint_range", "reproduction"),
    requires=("robot", "task"),
    check=check,
    key_metrics=("cost_nonlinear_optimal", "saving_nonlinear_optimal"),
)
