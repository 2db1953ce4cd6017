"""Task stage: the robot and its task resolved once (issue 23), for every stage that moves the robot.

Schmit & Okada 2012, Sec. 2 and 4.4: a serial robot (1) from its URDF, the joints that carry a parallel spring,
the bounds (3) of its motion (joint range, speed, effort) and the task's stop windows (Table 1, (7)-(10)) at the
joint values q-bar of their waypoints, found by inverse kinematics (closed form where the arm fits it, else the
numeric IK). The stage's result, `TaskSetup`, is typed: it writes itself to the tables `joints`, `waypoints` and
`waypoint_joints` and reads itself back (`TaskSetup.read`), so codesign, spool, emulation and validate read the
same resolved task and none of them solves the IK again or imports another stage.

`check` runs the same resolution before anything runs (the URDF loaded and checked, the IK solved, the windows
on the co-design's time grid, moves the velocity limits allow): a bad robot or task is a spec error, exit 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.results import StageOutput, Table
from pnsa_cli.spec import Spec, window_edges_off_grid
from pnsa_cli.stages.common import Stage
from pnsa_cli.units import column_unit
from pnsa_cli.units import per_joint as units_by_joint


def per_joint(value: Any, names: list[str], field: str, default: np.ndarray | None) -> tuple[np.ndarray | None, list[tuple[str, str]]]:
    """One value per joint from a list in URDF order or a name -> value mapping (others: default).

    Returns (array (n,) or None, problems): a list of the wrong length, an unknown joint name, or a mapping
    that leaves a joint without value when there is no default, are spec problems at `field`.
    """
    names = list(names)
    if isinstance(value, dict):
        unknown = [k for k in value if k not in names]
        if unknown:
            return None, [(f"{field}.{k}", f"unknown joint (have: {', '.join(names)})") for k in unknown]
        missing = [k for k in names if k not in value]
        if missing and default is None:
            return None, [(field, f"no value for joint(s) {', '.join(missing)}: give every joint ({', '.join(names)})")]
        return np.array([float(value[k]) if k in value else float(default[i]) for i, k in enumerate(names)]), []
    if len(value) != len(names):
        return None, [(field, f"needs {len(names)} values, one per joint ({', '.join(names)}) (got {len(value)})")]
    return np.asarray(value, float), []


@dataclass(frozen=True)
class TaskSetup:
    """The robot and the task as the spec gives them, resolved to arrays for the numerics (SI, URDF joint order).

    names, types (n,); sprung (n,) bool: joints with a parallel spring; q_lower, q_upper (n,) the URDF's range
    [rad or m] (inf for a continuous joint); effort (n,) [N m or N] and its source (urdf | spec); v_max (n,)
    [rad/s or m/s] of (3), or None with v_source none (urdf | spec otherwise); transmission (n,) motor/joint ratios;
    waypoints: their names, kinds (position | pose | joints), windows t1, t2 [s], stop flags and where the end
    effector is there, xyz (W, 3) [m] (the target, or the forward kinematics of joint-space waypoints); q_bar (W, n)
    the waypoints' joint values; ik_rules: one sentence per rule that placed a waypoint.
    """

    names: tuple[str, ...]
    types: tuple[str, ...]
    sprung: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    effort: np.ndarray
    effort_source: str
    v_max: np.ndarray | None
    v_source: str
    transmission: np.ndarray
    waypoint_names: tuple[str, ...]
    kinds: tuple[str, ...]
    t1: np.ndarray
    t2: np.ndarray
    stop: np.ndarray
    xyz: np.ndarray
    q_bar: np.ndarray
    ik_rules: tuple[str, ...]

    @property
    def n(self) -> int:
        return len(self.names)

    def windows(self) -> list:
        """The stop windows (Schmit & Okada Sec. 4.4, Table 1) at their joint values: what the trajectory holds."""
        from pnsa_cli.trajectory.hermite_traj import StopWindow

        return [StopWindow(float(a), float(b), q, name, rest=bool(s))
                for a, b, q, name, s in zip(self.t1, self.t2, self.q_bar, self.waypoint_names, self.stop, strict=True)]  # fmt: skip

    # ------------------------------------------------------------------------------------ as tables and back
    def tables(self) -> dict[str, Table]:
        types = list(self.types)
        col = lambda q: column_unit(q, types)  # noqa: E731
        bounded = np.isfinite(self.q_lower) & np.isfinite(self.q_upper)
        joints = pd.DataFrame({
            "joint": np.arange(1, self.n + 1), "name": list(self.names), "type": types, "sprung": self.sprung,
            "q_lower": np.where(bounded, self.q_lower, np.nan), "q_upper": np.where(bounded, self.q_upper, np.nan), "bounded": bounded,
            "v_max": np.full(self.n, np.inf) if self.v_max is None else self.v_max, "v_max_source": self.v_source,
            "effort_max": self.effort, "effort_source": self.effort_source, "transmission": self.transmission,
        })  # fmt: skip
        wp = pd.DataFrame({"name": list(self.waypoint_names), "kind": list(self.kinds), "t1": self.t1, "t2": self.t2, "stop": self.stop,
                           "x": self.xyz[:, 0], "y": self.xyz[:, 1], "z": self.xyz[:, 2]})  # fmt: skip
        wq = pd.DataFrame({"waypoint": np.repeat(list(self.waypoint_names), self.n), "index": np.repeat(np.arange(len(self.waypoint_names)), self.n),
                           "joint": np.tile(np.arange(1, self.n + 1), len(self.waypoint_names)), "q": self.q_bar.ravel()})  # fmt: skip
        return {
            "joints": Table(
                joints,
                {"joint": "1", "name": "", "type": "revolute|continuous|prismatic", "sprung": "bool", "q_lower": col("position"),
                 "q_upper": col("position"), "bounded": "bool", "v_max": col("velocity"), "v_max_source": "urdf|spec|none",
                 "effort_max": col("effort"), "effort_source": "urdf|spec", "transmission": "1"},
                "the robot's joints: the URDF's range (NaN, bounded false: continuous), the speed bound (3) (inf: none) and the "
                "effort limit with their sources, the motor/joint ratio, and which joints carry a parallel spring",
                units_by_joint({"q_lower": "position", "q_upper": "position", "v_max": "velocity", "effort_max": "effort"}, types),
            ),  # fmt: skip
            "waypoints": Table(
                wp, {"name": "", "kind": "position|pose|joints", "t1": "s", "t2": "s", "stop": "bool", "x": "m", "y": "m", "z": "m"},
                "the task's stop windows (Table 1) in time order: the waypoint's kind, its window, rest or pass-through, and the end "
                "effector there (the target, or the forward kinematics of joint-space waypoints)",
            ),
            "waypoint_joints": Table(
                wq, {"waypoint": "", "index": "1", "joint": "1", "q": col("position")},
                "the waypoints' joint values q-bar (the inverse kinematics' solution, or as given), one row per waypoint and joint",
                units_by_joint({"q": "position"}, types),
            ),
        }

    @classmethod
    def read(cls, output: StageOutput) -> TaskSetup:
        """The TaskSetup a task stage's output holds (in memory, or read back from its tables)."""
        j = output.tables["joints"].frame.sort_values("joint")
        wp = output.tables["waypoints"].frame
        wq = output.tables["waypoint_joints"].frame.sort_values(["index", "joint"])
        n, W = len(j), len(wp)
        bounded = j.bounded.to_numpy(bool)
        v = j.v_max.to_numpy(float)
        return cls(
            names=tuple(str(x) for x in j.name), types=tuple(str(x) for x in j.type), sprung=j.sprung.to_numpy(bool),
            q_lower=np.where(bounded, j.q_lower.to_numpy(float), -np.inf), q_upper=np.where(bounded, j.q_upper.to_numpy(float), np.inf),
            effort=j.effort_max.to_numpy(float), effort_source=str(j.effort_source.iloc[0]),
            v_max=None if str(j.v_max_source.iloc[0]) == "none" else v, v_source=str(j.v_max_source.iloc[0]),
            transmission=j.transmission.to_numpy(float), waypoint_names=tuple(str(x) for x in wp.name), kinds=tuple(str(x) for x in wp.kind),
            t1=wp.t1.to_numpy(float), t2=wp.t2.to_numpy(float), stop=wp.stop.to_numpy(bool), xyz=wp[["x", "y", "z"]].to_numpy(float),
            q_bar=wq.q.to_numpy(float).reshape(W, n), ik_rules=tuple(output.notes[1:]) if output.notes else (),
        )  # fmt: skip


# ---------------------------------------------------------------------------------------------- resolution


def load_robot(spec: Spec):
    """(Robot or None, problems) of the spec's URDF: every impossible element named (robot/urdf_check.py)."""
    from pnsa_cli.robot.model import FrameMissing, Robot, UrdfError

    rb = spec.robot
    try:
        return Robot.from_urdf_string(rb.urdf_xml, ee_frame=rb.end_effector), []
    except UrdfError as exc:
        return None, [("robot.urdf", f"{rb.urdf}: {p}") for p in exc.problems]
    except FrameMissing as exc:  # the URDF loads; the spec names a frame it lacks
        return None, [("robot.end_effector", f"{rb.urdf} {exc}")]
    except ValueError as exc:
        return None, [("robot.urdf", f"{rb.urdf}: {exc}")]


def robot_of(spec: Spec):
    """The spec's Robot, for a stage downstream of this one (which has loaded and checked it already)."""
    robot, problems = load_robot(spec)
    if robot is None:
        path, message = problems[0]
        raise NumericsError(f"{path}: {message}")
    return robot


def resolve_joints(spec: Spec, robot: Any) -> tuple[dict[str, Any], list[tuple[str, str]]]:
    """The joints' part of a TaskSetup (no inverse kinematics: cheap, for the checks of the stages downstream) and
    the spec problems of robot.springs, robot.effort_limit, robot.velocity_limit and robot.transmission."""
    rb, names = spec.robot, list(robot.joint_names)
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
    effort, more = (urdf_effort, []) if rb.effort_limit == "urdf" else per_joint(rb.effort_limit, names, "robot.effort_limit", urdf_effort)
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
        v_max, more = per_joint(rb.velocity_limit, names, "robot.velocity_limit", np.asarray(robot.v_max, float))
        problems += more
        v_source = "spec"
    transmission, more = (np.ones(robot.n), []) if rb.transmission is None else per_joint(rb.transmission, names, "robot.transmission", np.ones(robot.n))
    problems += more
    fields = dict(
        names=tuple(names), types=tuple(robot.joint_types), sprung=sprung, q_lower=np.asarray(robot.q_lower, float),
        q_upper=np.asarray(robot.q_upper, float), effort=effort, effort_source="urdf" if rb.effort_limit == "urdf" else "spec",
        v_max=v_max, v_source=v_source, transmission=transmission,
    )  # fmt: skip
    return fields, problems


def resolve(spec: Spec) -> tuple[TaskSetup | None, Any, list[tuple[str, str]]]:
    """(TaskSetup or None, Robot or None, spec problems) of the spec's robot and task."""
    robot, problems = load_robot(spec)
    if robot is None:
        return None, None, problems
    fields, problems = resolve_joints(spec, robot)
    q_bar, rules, more = _waypoint_joints(spec, robot)
    problems += more
    if problems:
        return None, robot, problems
    task = spec.task
    fk = robot.forward_kinematics(q_bar)
    kinds, xyz = [], []
    for k, w in enumerate(task.waypoints):
        kinds.append("position" if w.position is not None else "pose" if w.pose is not None else "joints")
        xyz.append(w.position if w.position is not None else w.pose.position if w.pose is not None else fk[k])
    setup = TaskSetup(
        **fields, waypoint_names=tuple(w.name for w in task.waypoints), kinds=tuple(kinds),
        t1=np.array([w.t[0] for w in task.waypoints], float), t2=np.array([w.t[1] for w in task.waypoints], float),
        stop=np.array([w.stop for w in task.waypoints], bool), xyz=np.asarray(xyz, float).reshape(-1, 3), q_bar=q_bar,
        ik_rules=tuple(rules),
    )  # fmt: skip
    return setup, robot, []


def _waypoint_joints(spec: Spec, robot: Any) -> tuple[np.ndarray, list[str], list[tuple[str, str]]]:
    """(W, n) joint values of the waypoints, the IK rules used, and the problems (unreachable, outside the limits).

    Joint-space waypoints are taken as given; Cartesian ones (position or pose) are solved in time order, each from
    the previous waypoint's joint values (task.initial_guess for the first). A target that repeats an earlier one
    takes that waypoint's joint values: on a redundant robot the nearest solution could differ, and a periodic task
    (p5 = p1 in Table 1) needs the same joints at both ends.
    """
    from pnsa_cli.robot.numeric_ik import pose_target, position_target
    from pnsa_cli.robot.task_ik import numeric_rule, waypoint_ik

    task, names = spec.task, list(robot.joint_names)
    problems: list[tuple[str, str]] = []
    q_prev = None
    if task.initial_guess is not None:
        q_prev, more = per_joint(task.initial_guess, names, "task.initial_guess", None)
        problems += more
    rows, solved = [], {}
    # one sentence per rule that placed a waypoint, in the order the rules first apply; the numeric IK's says what
    # its first waypoint started from (the rule a call of waypoint_ik reports sees one waypoint only)
    rules: dict[str, str] = {}
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    for i, w in enumerate(task.waypoints):
        path = f"task.waypoints.{i}"
        q = None
        if w.joints is not None:
            q, more = per_joint(w.joints, names, f"{path}.joints", None)
            problems += more
            if q is not None:
                out = [f"{names[j]} = {q[j]:.4g} outside [{lo[j]:.4g}, {hi[j]:.4g}]" for j in range(robot.n)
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


def speed_needed(spec: Spec, setup: TaskSetup) -> list[tuple[str, str]]:
    """Stop-to-stop moves the velocity limits (3) make impossible on the co-design's grid: say which.

    The waypoints are in time order, the first window starts at 0 and the last ends at T, so the moves are
    between consecutive windows. The optimiser bounds the Bernstein points of qd on every interval
    (hermite_traj.velocity_constraint_matrix); from rest to rest over a gap of m intervals of dt = T / N_t a
    joint can then move at most v_max (gap - 2 dt / 3): dt v_max on each interior interval and 2/3 of it on the
    first and the last, whose end slope is zero (tight: a trajectory at the bound on every control point reaches
    it). A larger move has no feasible trajectory.
    """
    from pnsa_cli.units import unit

    dt = spec.task.period / spec.codesign.time_intervals
    pu, vu = [unit("position", t) for t in setup.types], [unit("velocity", t) for t in setup.types]
    windows = list(zip(spec.task.waypoints, setup.q_bar, strict=True))
    problems = []
    for (wa, qa), (wb, qb) in zip(windows, windows[1:], strict=False):
        gap = wb.t[0] - wa.t[1]
        if gap <= 0 or not (wa.stop and wb.stop):  # adjacent windows share a node; a via point need not start from rest
            continue
        reach = gap - 2.0 * dt / 3.0
        for i in range(len(qa)):
            move = abs(float(qb[i] - qa[i]))
            need = move / reach
            if need > setup.v_max[i] * (1 + 1e-9):
                problems.append(("robot.velocity_limit",
                                 f"joint {i + 1} must move {move:.4g} {pu[i]} from {wa.name} to {wb.name} in {gap:.4g} s, which needs at least "
                                 f"{need:.4g} {vu[i]} at N_t = {spec.codesign.time_intervals} (move / (gap - 2 dt/3)); its limit is "
                                 f"{setup.v_max[i]:.4g} {vu[i]}"))  # fmt: skip
    return problems


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """The robot and task resolved (validation has reported any problem already)."""
    setup, _, problems = resolve(spec)
    if setup is None:
        path, message = problems[0]
        raise NumericsError(f"{path}: {message}")
    progress("robot and task")(1, 1)
    notes = [f"Robot: {setup.n} joints ({', '.join(setup.names)}); parallel springs on "
             f"{'every joint' if setup.sprung.all() else ', '.join(n for n, s in zip(setup.names, setup.sprung, strict=True) if s) + ' only'} "
             "(robot.springs).", *setup.ik_rules]  # fmt: skip
    return StageOutput(tables=setup.tables(), notes=notes)


def check(spec: Spec) -> list[tuple[str, str]]:
    """Load the robot and solve the task's inverse kinematics now, so a bad URDF, an unreachable waypoint, joint
    names or counts that do not fit the robot, stop windows the trajectory cannot hold (a jump between adjacent
    windows, periodic ends that differ: the trajectory's own `parameterize` says so), or a task too fast for the
    velocity limits (3) are spec errors (exit 2) before any run folder exists. The windows need the co-design's grid
    (codesign.time_intervals, gauss_points) and are checked when the spec has one."""
    if spec.robot is None or spec.robot.urdf_xml is None or spec.task is None:
        return []
    setup, _, problems = resolve(spec)
    if problems or spec.codesign is None or window_edges_off_grid(spec):
        return problems
    from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid

    cd = spec.codesign
    try:
        parameterize(setup.n, time_grid(spec.task.period, cd.time_intervals, cd.gauss_points), setup.windows(), spec.task.periodic)
    except ValueError as exc:
        return [("task.waypoints", str(exc))]
    return [] if setup.v_max is None else speed_needed(spec, setup)


STAGE = Stage(
    name="task",
    run=run,
    figures="pnsa_cli.report.figures.task",
    section="task",
    reads=("robot", "task"),
    needs=(),
    tables=("joints", "waypoints", "waypoint_joints"),
    requires=("robot",),
    check=check,
)
