"""Tasks stage: several tasks, one set of springs (issue 24; Schmit & Okada 2012, Secs. 2-5, over a weighted sum).

Each entry of `tasks:` is a task (waypoints or a recorded motion, payloads) with a weight. Every task first gets its
own co-design (Table 2's designs, as the codesign stage makes them: its own springs, its own optimal trajectory).
Then one linear and one nonlinear spring per sprung joint serve all tasks: the springs minimise the weighted sum
of the tasks' costs (11) on the tasks' samples stacked (the closed form (44) of one task), and every waypoint
task's trajectory is co-optimised with them (trajectory/multitask.py; a recorded task keeps its motion). The
tables give each task's cost with the shared springs beside its own optimum (the compromise), and the springs
beside each task's own, with the joint range each task visits.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.common import Stage
from pnsa_cli.stages.task import TaskSetup, resolve, robot_of, spring_ranges
from pnsa_cli.units import column_unit, cost_unit
from pnsa_cli.units import per_joint as units_by_joint

SHARED_DESIGNS = ("linear", "nonlinear")


def _task_view(spec: Spec, task):
    """What the task stage's resolution reads of a spec, for one of its tasks."""
    return SimpleNamespace(robot=spec.robot, task=task, codesign=spec.codesign)


def _own(spec: Spec, task, setup: TaskSetup, robot, q_min, q_max, progress):
    """(the task's own Table 2 comparison, its co-design trajectory label, its dynamics, grid, given X or None)."""
    from pnsa_cli.trajectory import designs
    from pnsa_cli.trajectory.hermite_traj import evaluate, time_grid
    from pnsa_cli.trajectory.recorded import fit_samples

    cd = spec.codesign
    grid = time_grid(task.period, cd.time_intervals, cd.gauss_points)
    sprung = None if setup.sprung.all() else setup.sprung
    X_given, torque_nodes = None, None
    if setup.recording is not None:
        rec = setup.recording
        mu = None if task.trajectory.smoothing == "auto" else float(task.trajectory.smoothing)
        X_given = fit_samples(rec.t, rec.q, grid, task.periodic, mu).nodes.ravel()
        measured = np.flatnonzero(rec.measured)
        if measured.size:
            torque_nodes = fit_samples(rec.t, rec.tau[:, measured], grid, task.periodic, mu).nodes
        q = evaluate(X_given, setup.n, grid)[0]
        if np.any(q < q_min - 1e-9 * (q_max - q_min)) or np.any(q > q_max + 1e-9 * (q_max - q_min)):
            raise NumericsError(f"task {task.name}: the recorded motion's spline leaves the spring range (codesign.spring_range)")
    dyn = setup.dynamics(robot, task.period, cd.time_intervals, torque_nodes)
    if X_given is not None:
        comp = designs.given_designs(dyn, X_given, task.period, q_min, q_max, n_t=cd.time_intervals, n_spring=cd.spring_intervals,
                                     lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points, sprung=sprung, v_max=setup.v_max)  # fmt: skip
        return comp, designs.GIVEN, dyn, grid, X_given
    comp = designs.compare_designs(
        dyn, setup.windows(), task.period, q_min, q_max, n_t=cd.time_intervals, n_spring=cd.spring_intervals,
        lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points, maxiter=cd.max_iterations, ftol=cd.tolerance,
        progress=progress(f"task {task.name}: its own co-design"), periodic=task.periodic, v_max=setup.v_max, sprung=sprung,
    )  # fmt: skip
    return comp, "optimal", dyn, grid, None


def _shared(spec: Spec, tasks, setups, owns, q_min, q_max, design: str, progress):
    """The shared `design` spring over every task, each waypoint task's trajectory co-optimised with it."""
    from pnsa_cli.trajectory import multitask
    from pnsa_cli.trajectory.cost import TrajectoryCost
    from pnsa_cli.trajectory.designs import spring_options
    from pnsa_cli.trajectory.hermite_traj import parameterize

    cd = spec.codesign
    terms, own_X, none_X = [], [], []
    for task, setup, (comp, label, dyn, grid, X_given) in zip(tasks, setups, owns, strict=True):
        springs = spring_options(design, q_min, q_max, cd.spring_intervals, cd.lambda_nonlinear, None if setup.sprung.all() else setup.sprung)
        par = None if X_given is not None else parameterize(setup.n, grid, setup.windows(), periodic=task.periodic)
        terms.append(multitask.TaskTerm(TrajectoryCost(dyn, grid, springs), float(task.weight), par, q_min, q_max, setup.v_max))
        own_X.append(comp.get(label, design).X)
        none_X.append(comp.get(label, "none").X)
    starts = {"each task's own optimum": own_X, "each task's no-spring optimum": none_X}
    return multitask.optimise(terms, starts, maxiter=cd.max_iterations, ftol=cd.tolerance,
                              progress=progress(f"{design} springs shared by the tasks"))  # fmt: skip


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    robot = robot_of(spec)
    tasks = list(spec.tasks)
    setups = []
    for task in tasks:
        setup, _, problems = resolve(_task_view(spec, task))
        if setup is None:
            path, message = problems[0]
            raise NumericsError(f"tasks.{tasks.index(task)}: {path}: {message}")
        setups.append(setup)
    q_min, q_max, problems = spring_ranges(spec, setups[0])
    if problems:
        raise NumericsError(f"{problems[0][0]}: {problems[0][1]}")
    owns = [_own(spec, t, s, robot, q_min, q_max, progress) for t, s in zip(tasks, setups, strict=True)]
    shared = {d: _shared(spec, tasks, setups, owns, q_min, q_max, d, progress) for d in SHARED_DESIGNS}
    sprung = [int(i) for i in np.flatnonzero(setups[0].sprung)]
    return StageOutput(tables=_tables(spec, robot, tasks, owns, shared, q_min, q_max, sprung), metrics=_metrics(robot, tasks, owns, shared),
                       notes=_notes(spec, tasks, owns, shared), checks=_checks(robot, tasks, setups, shared))  # fmt: skip


def _costs(tasks, owns, shared) -> pd.DataFrame:
    rows = []
    for k, (task, (comp, label, *_)) in enumerate(zip(tasks, owns, strict=True)):
        base = "initial" if label == "optimal" else label
        for d in SHARED_DESIGNS:
            own = comp.get(label, d).C11
            mine = float(shared[d].results[k].C11)
            rows.append({"task": task.name, "weight": float(task.weight), "design": d, "C_no_spring": comp.get(base, "none").C11,
                         "C_no_spring_optimal": comp.get(label, "none").C11, "C_own": own, "C_shared": mine,
                         "compromise": mine / own - 1.0 if own > 0 else np.nan,
                         "saving_shared": 1.0 - mine / comp.get(base, "none").C11})  # fmt: skip
    return pd.DataFrame(rows)


def _tables(spec: Spec, robot, tasks, owns, shared, q_min, q_max, sprung: list[int]) -> dict[str, Table]:
    from pnsa_cli.trajectory.cost import TrajectoryCost
    from pnsa_cli.trajectory.designs import spring_options, spring_profiles
    from pnsa_cli.trajectory.hermite_traj import time_grid

    types = list(robot.joint_types)
    c_unit = cost_unit(types)
    col = lambda q: column_unit(q, types)  # noqa: E731
    springs, ranges, traj = [], [], []
    for d in SHARED_DESIGNS:
        res = shared[d]
        for k, task in enumerate(tasks):
            r = res.results[k]
            for i in range(robot.n):
                traj.append(pd.DataFrame({"task": task.name, "design": d, "t": r.t, "joint": i + 1, "q": r.q[:, i], "qd": r.qd[:, i],
                                          "qdd": r.qdd[:, i], "u0": r.u0[:, i], "w": r.w[:, i], "u": r.u[:, i], "weight": r.weights}))  # fmt: skip
                if d == "nonlinear":
                    ranges.append({"task": task.name, "joint": i + 1, "q_min": float(r.q[:, i].min()), "q_max": float(r.q[:, i].max())})
    cd = spec.codesign
    grid = time_grid(tasks[0].period, cd.time_intervals, cd.gauss_points)
    profile = TrajectoryCost(robot, grid, spring_options("nonlinear", q_min, q_max, cd.spring_intervals, cd.lambda_nonlinear))
    for d in SHARED_DESIGNS:
        qg, wg, kg = spring_profiles(profile, shared[d].Y)
        springs += [pd.DataFrame({"spring": "shared", "task": "", "design": d, "joint": i + 1, "q": qg[i], "w": wg[i], "stiffness": kg[i]})
                    for i in sprung]  # fmt: skip
        for task, (comp, label, *_) in zip(tasks, owns, strict=True):
            r = comp.get(label, d)
            springs += [pd.DataFrame({"spring": "own", "task": task.name, "design": d, "joint": i + 1, "q": r.q_profile[i],
                                      "w": r.w_profile[i], "stiffness": r.stiffness_profile[i]}) for i in sprung]  # fmt: skip
    sprung_types = [types[i] for i in sprung]
    return {
        "tasks": Table(
            _costs(tasks, owns, shared),
            {"task": "", "weight": "1", "design": "linear|nonlinear", "C_no_spring": c_unit, "C_no_spring_optimal": c_unit, "C_own": c_unit,
             "C_shared": c_unit, "compromise": "1", "saving_shared": "1"},
            "each task's C (11): without springs (its initial or given motion, and its no-spring optimum), with its own "
            "co-designed springs (C_own), and with the springs shared by every task on its trajectory co-optimised with "
            "them (C_shared); compromise = C_shared / C_own - 1, what sharing costs the task; saving_shared = 1 - C_shared / C_no_spring",
        ),  # fmt: skip
        "springs": Table(
            pd.concat(springs, ignore_index=True),
            {"spring": "shared|own", "task": "", "design": "linear|nonlinear", "joint": "1", "q": column_unit("position", sprung_types),
             "w": column_unit("effort", sprung_types), "stiffness": column_unit("stiffness", sprung_types)},
            "the springs shared by the tasks (task empty) and each task's own, w_i(q_i) and -dw/dq over the spring range",
            units_by_joint({"q": "position", "w": "effort", "stiffness": "stiffness"}, sprung_types, [i + 1 for i in sprung]),
        ),  # fmt: skip
        "ranges": Table(
            pd.DataFrame(ranges), {"task": "", "joint": "1", "q_min": col("position"), "q_max": col("position")},
            "the joint range each task visits on its trajectory with the shared nonlinear springs: where each task uses the spring",
            units_by_joint({"q_min": "position", "q_max": "position"}, types),
        ),
        "trajectory": Table(
            pd.concat(traj, ignore_index=True),
            {"task": "", "design": "linear|nonlinear", "t": "s", "joint": "1", "q": col("position"), "qd": col("velocity"),
             "qdd": col("acceleration"), "u0": col("effort"), "w": col("effort"), "u": col("effort"), "weight": "s"},
            "each task's trajectory with the shared springs: u0 (12), the spring torque w, u = u0 - w (13); weight: the "
            "sample's quadrature weight (int f dt = sum weight f over the task's period)",
            units_by_joint({"q": "position", "qd": "velocity", "qdd": "acceleration", "u0": "effort", "w": "effort", "u": "effort"}, types),
        ),  # fmt: skip
    }


def _metrics(robot, tasks, owns, shared) -> list[Metric]:
    c_unit = cost_unit(robot.joint_types)
    costs = _costs(tasks, owns, shared)
    out = [Metric(f"cost_shared_{d}", float(shared[d].C), c_unit, "the weighted sum of the tasks' C (11) with the shared springs, "
                  "with the curvature penalty") for d in SHARED_DESIGNS]  # fmt: skip
    for r in costs.itertuples():
        out.append(Metric(f"compromise_{r.design}_{r.task}", float(r.compromise), "1", "C_shared / C_own - 1 of the task"))
        out.append(Metric(f"saving_shared_{r.design}_{r.task}", float(r.saving_shared), "1", "1 - C_shared / C without springs"))
    return out


def _notes(spec: Spec, tasks, owns, shared) -> list[str]:
    lines = [f"{len(tasks)} tasks ({', '.join(f'{t.name}: weight {t.weight:g}' for t in tasks)}); one linear and one nonlinear spring "
             "per sprung joint minimise the weighted sum of their costs (11) on the tasks' samples stacked."]  # fmt: skip
    for d in SHARED_DESIGNS:
        s = shared[d]
        lines.append(f"Shared {d} springs: started from every task's own optimum and from every task's no-spring optimum; "
                     f"the best came from {s.start} (outer optimiser: {s.message}).")  # fmt: skip
    return lines


def _checks(robot, tasks, setups, shared) -> list[Check]:
    """Each task within its effort limits (with its payloads) on the shared nonlinear springs; the shared optimisation
    converged."""
    res = shared["nonlinear"]
    checks, over, worst = [], [], (0.0, "", "")
    eu = robot.effort_units
    for task, setup, r in zip(tasks, setups, res.results, strict=True):
        peak = np.max(np.abs(r.u), axis=0)
        ratio = np.where(np.isfinite(setup.effort) & (setup.effort > 0), peak / np.where(setup.effort > 0, setup.effort, 1.0), 0.0)
        j = int(np.argmax(ratio))
        if ratio[j] > worst[0]:
            worst = (float(ratio[j]), task.name, robot.joint_names[j])
        over += [f"{task.name}: {robot.joint_names[i]} {peak[i]:.3g} > {setup.effort[i]:.3g} {eu[i]}" for i in range(robot.n) if ratio[i] > 1.0]
    checks.append(Check(
        "effort_limit", "fail" if over else "pass",
        f"with the shared nonlinear springs a task needs more actuator effort than the limits allow: {'; '.join(over)}" if over
        else f"every task stays within the effort limits with the shared nonlinear springs (largest use: {worst[1]}, {worst[2]} at {worst[0]:.0%})",
        worst[0], 1.0, "1",
    ))  # fmt: skip
    bad = [d for d in SHARED_DESIGNS if not shared[d].converged]
    checks.append(Check(
        "shared_converged", "fail" if "nonlinear" in bad else "warn" if bad else "pass",
        f"the shared optimisation did not converge for the {' and '.join(bad)} springs ({'; '.join(shared[d].message for d in bad)}): "
        "raise codesign.max_iterations" if bad else "the shared optimisation converged for the linear and the nonlinear springs",
        float(len(bad)), 0.0, "1",
    ))  # fmt: skip
    return checks


def check(spec: Spec) -> list[tuple[str, str]]:
    """Every task's robot, joints and waypoints resolve (the task stage's checks, per task)."""
    if spec.tasks is None or spec.robot is None or spec.robot.urdf_xml is None:
        return []
    problems = []
    for k, task in enumerate(spec.tasks):
        _, _, found = resolve(_task_view(spec, task))
        problems += [(f"tasks.{k}.{p[len('task.'):]}" if p.startswith("task.") else p, m) for p, m in found]
    return problems


STAGE = Stage(
    name="tasks",
    run=run,
    figures="pnsa_cli.report.figures.tasks",
    section="tasks",
    reads=("robot", "tasks", "codesign"),
    needs=(),
    tables=("tasks", "springs", "ranges", "trajectory"),
    requires=("robot", "codesign"),
    check=check,
    key_metrics=("cost_shared_nonlinear",),
)
