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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.results import StageOutput, Table
from pnsa_cli.spec import Spec, window_edges_off_grid
from pnsa_cli.stages.common import Stage
from pnsa_cli.units import column_unit, unit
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
class Recording:
    """A recorded motion (task.trajectory), in SI and the URDF's sign convention: samples at t (M,) [s] in [0, T];
    q (M, n) [rad or m] (a joint without a column holds its task.trajectory.fixed value); tau (M, n) [N m or N] the
    measured torques, NaN on the joints without one; columns (n,) bool: the joint has a column in the file."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    columns: np.ndarray

    @property
    def measured(self) -> np.ndarray:
        """(n,) bool: the joints whose torque the recording gives (used instead of the inverse dynamics (12))."""
        return np.all(np.isfinite(self.tau), axis=0) if len(self.t) else np.zeros(self.q.shape[1], bool)


@dataclass(frozen=True)
class Payloads:
    """The payloads the end effector carries (task.payloads): names, windows [t0, t1] [s], mass (P,) [kg], com (P, 3)
    [m] in the end-effector frame, inertia (P, 6) [kg m^2] about the COM as [ixx, iyy, izz, ixy, ixz, iyz]."""

    names: tuple[str, ...] = ()
    t0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t1: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mass: np.ndarray = field(default_factory=lambda: np.zeros(0))
    com: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))

    def __len__(self) -> int:
        return len(self.names)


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
    recording: Recording | None = None
    payloads: Payloads = field(default_factory=Payloads)

    @property
    def n(self) -> int:
        return len(self.names)

    def dynamics(self, robot: Any, T: float, n_t: int, torque_nodes: np.ndarray | None = None):
        """What the trajectory cost differentiates (trajectory/task_dynamics.py): the robot, or the robot with the payloads
        in their windows and the measured torques (their spline nodes (k, 2(n_t+1)) on the co-design's grid, fitted by
        trajectory/recorded.py) on the joints that have them. The Robot itself when there is neither."""
        from pnsa_cli.trajectory.task_dynamics import PayloadWindow, TaskDynamics, TimeSpline

        measured = () if self.recording is None else tuple(int(i) for i in np.flatnonzero(self.recording.measured))
        if not len(self.payloads) and not measured:
            return robot
        p = self.payloads
        windows = tuple(PayloadWindow(float(p.t0[k]), float(p.t1[k]), robot.with_payload(p.mass[k], p.com[k], p.inertia[k]))
                        for k in range(len(p)))  # fmt: skip
        torques = None if not measured else TimeSpline(float(T), int(n_t), np.asarray(torque_nodes, float))
        return TaskDynamics(robot, windows, measured, torques)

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
        rec = self.recording
        if rec is None:
            recording = pd.DataFrame({"t": np.zeros(0), "joint": np.zeros(0, int), "q": np.zeros(0), "torque": np.zeros(0), "column": np.zeros(0, bool)})
        else:
            M = len(rec.t)
            recording = pd.DataFrame({"t": np.tile(rec.t, self.n), "joint": np.repeat(np.arange(1, self.n + 1), M), "q": rec.q.T.ravel(),
                                      "torque": rec.tau.T.ravel(), "column": np.repeat(rec.columns, M)})  # fmt: skip
        p = self.payloads
        payloads = pd.DataFrame({
            "name": list(p.names), "t0": p.t0, "t1": p.t1, "mass": p.mass, "com_x": p.com[:, 0], "com_y": p.com[:, 1], "com_z": p.com[:, 2],
            **{k: p.inertia[:, i] for i, k in enumerate(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))},
        })  # fmt: skip
        return {
            "rules": Table(pd.DataFrame({"rule": pd.Series(list(self.ik_rules), dtype=str)}), {"rule": ""},
                           "how the waypoints' joint values were found, one sentence per rule (the notes say them too)"),
            "recording": Table(
                recording, {"t": "s", "joint": "1", "q": col("position"), "torque": col("effort"), "column": "bool"},
                "the recorded motion (task.trajectory) in SI and the URDF's signs, one row per sample and joint: q (the "
                "file's column, or task.trajectory.fixed where column is false) and the measured torque (NaN where the "
                "file has none: the inverse dynamics give it); empty for a waypoint task",
                units_by_joint({"q": "position", "torque": "effort"}, types),
            ),
            "payloads": Table(
                payloads, {"name": "", "t0": "s", "t1": "s", "mass": "kg", "com_x": "m", "com_y": "m", "com_z": "m", "ixx": "kg m^2",
                           "iyy": "kg m^2", "izz": "kg m^2", "ixy": "kg m^2", "ixz": "kg m^2", "iyz": "kg m^2"},
                "the payloads the end effector carries, each during [t0, t1]: mass, centre of mass and inertia about it in "
                "the end-effector frame",
            ),  # fmt: skip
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
            recording=_read_recording(output.tables["recording"].frame, n), payloads=_read_payloads(output.tables["payloads"].frame),
        )  # fmt: skip


def _read_recording(frame: pd.DataFrame, n: int) -> Recording | None:
    if frame.empty:
        return None
    f = frame.sort_values(["joint", "t"])
    M = len(f) // n
    grid = lambda c: f[c].to_numpy(float).reshape(n, M).T  # noqa: E731
    return Recording(t=f.t.to_numpy(float)[:M], q=grid("q"), tau=grid("torque"), columns=f.column.to_numpy(bool).reshape(n, M)[:, 0])


def _read_payloads(frame: pd.DataFrame) -> Payloads:
    if frame.empty:
        return Payloads()
    return Payloads(tuple(str(x) for x in frame.name), frame.t0.to_numpy(float), frame.t1.to_numpy(float), frame.mass.to_numpy(float),
                    frame[["com_x", "com_y", "com_z"]].to_numpy(float), frame[["ixx", "iyy", "izz", "ixy", "ixz", "iyz"]].to_numpy(float))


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
    task = spec.task
    recording = None
    if task.recorded:
        recording, more = _recording(spec, robot)
        problems += more
        q_bar, rules = np.zeros((0, robot.n)), ["the recorded motion of task.trajectory, fitted by a smoothing spline"]
    else:
        q_bar, rules, more = _waypoint_joints(spec, robot)
        problems += more
    if problems:
        return None, robot, problems
    waypoints = task.waypoints or []
    fk = robot.forward_kinematics(q_bar) if len(q_bar) else np.zeros((0, 3))
    kinds, xyz = [], []
    for k, w in enumerate(waypoints):
        kinds.append("position" if w.position is not None else "pose" if w.pose is not None else "joints")
        xyz.append(w.position if w.position is not None else w.pose.position if w.pose is not None else fk[k])
    windows = task.payload_windows()
    payloads = Payloads(
        tuple(p.name for p in task.payloads), np.array([a for a, _ in windows], float), np.array([b for _, b in windows], float),
        np.array([p.mass for p in task.payloads], float), np.array([p.com for p in task.payloads], float).reshape(-1, 3),
        np.array([p.inertia for p in task.payloads], float).reshape(-1, 6),
    )  # fmt: skip
    setup = TaskSetup(
        **fields, waypoint_names=tuple(w.name for w in waypoints), kinds=tuple(kinds),
        t1=np.array([w.t[0] for w in waypoints], float), t2=np.array([w.t[1] for w in waypoints], float),
        stop=np.array([w.stop for w in waypoints], bool), xyz=np.asarray(xyz, float).reshape(-1, 3), q_bar=q_bar,
        ik_rules=tuple(rules), recording=recording, payloads=payloads,
    )  # fmt: skip
    return setup, robot, []


def _recording(spec: Spec, robot: Any) -> tuple[Recording | None, list[tuple[str, str]]]:
    """The recorded motion in SI and the URDF's signs, and the problems of its columns against the robot (every error
    names the file, the column and, for a value, the row)."""
    rec, task = spec.task.trajectory, spec.task
    names, types = list(robot.joint_names), list(robot.joint_types)
    cols, file = rec.columns or {}, rec.file
    problems: list[tuple[str, str]] = []
    torque_of = {f"{n}_torque": n for n in names}
    clock = "t" if "t" in cols else "cycle"
    unknown = [c for c in cols if c not in (clock, *names, *torque_of)]
    if unknown:
        problems.append(("task.trajectory.file", f"{file}: column(s) {', '.join(repr(c) for c in unknown)} name no joint of the URDF "
                         f"(have: {', '.join(names)}; torques as <joint>_torque; time as t [s] or cycle [%])"))  # fmt: skip
    bad = [k for k in rec.fixed if k not in names]
    if bad:
        problems.append(("task.trajectory.fixed", f"unknown joint(s) {', '.join(bad)} (have: {', '.join(names)})"))
    if not any(n in cols for n in names):
        problems.append(("task.trajectory.file", f"{file}: no column names a joint of the URDF ({', '.join(names)}): nothing moves"))
    if problems:
        return None, problems
    T = float(task.period)
    column = lambda c: np.asarray(cols[c], float) * float(rec.scale.get(c, 1.0))  # noqa: E731
    t = column(clock) * (T / 100.0 if clock == "cycle" else 1.0)
    gaps = np.diff(t)
    if abs(t[0]) > 1e-9 * T or t[-1] > T * (1 + 1e-9) or T - t[-1] > gaps.max() * (1 + 1e-9):
        problems.append(("task.trajectory.file", f"{file}, column {clock!r}: the samples span [{cols[clock][0]:g}, {cols[clock][-1]:g}] "
                         f"{'%' if clock == 'cycle' else 's'}; they must start at 0 and reach the period ({T:g} s"
                         f"{', 100 %' if clock == 'cycle' else ''}) within one sample spacing"))  # fmt: skip
    M = len(t)
    q, tau, has = np.zeros((M, robot.n)), np.full((M, robot.n), np.nan), np.zeros(robot.n, bool)
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    for i, (name, kind) in enumerate(zip(names, types, strict=True)):
        angle = np.pi / 180.0 if rec.angles == "deg" and kind != "prismatic" else 1.0
        if name in cols:
            has[i] = True
            q[:, i] = angle * column(name)
        else:
            q[:, i] = float(rec.fixed.get(name, 0.0))
        beyond = np.flatnonzero((q[:, i] < lo[i] - 1e-12) | (q[:, i] > hi[i] + 1e-12))
        if beyond.size:
            k = int(beyond[0])
            pu = unit("position", kind)
            where = f"column {name!r}, row {k + 1}" if name in cols else f"task.trajectory.fixed.{name}"
            problems.append(("task.trajectory.file" if name in cols else f"task.trajectory.fixed.{name}",
                             f"{file}, {where}: {q[k, i]:.4g} {pu} is outside the URDF joint range [{lo[i]:.4g}, {hi[i]:.4g}] {pu}"
                             + (f" ({len(beyond)} samples are)" if len(beyond) > 1 else "")))  # fmt: skip
        if f"{name}_torque" in cols:
            tau[:, i] = column(f"{name}_torque") * (task.body_mass if task.body_mass is not None else 1.0)
    if problems:
        return None, problems
    return Recording(t, q, tau, has), []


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


def spring_ranges(spec: Spec, setup: TaskSetup) -> tuple[np.ndarray | None, np.ndarray | None, list[tuple[str, str]]]:
    """(q_min, q_max, problems): each joint's spring range, which also bounds the optimised trajectory (3): the URDF's
    joint limits (codesign.spring_range: joint_limits) or one [q_min, q_max] pair per joint."""
    cd = spec.codesign
    if cd.spring_range == "joint_limits":
        open_ended = [setup.names[i] for i in range(setup.n) if not (math.isfinite(setup.q_lower[i]) and math.isfinite(setup.q_upper[i]))]
        problems = [] if not open_ended else [("codesign.spring_range", f"joint(s) {', '.join(open_ended)} have no finite URDF "
                                               "limits (continuous): give one [q_min, q_max] pair per joint")]  # fmt: skip
        return setup.q_lower, setup.q_upper, problems
    if len(cd.spring_range) != setup.n:
        return None, None, [("codesign.spring_range", f"needs {setup.n} pairs, one per joint (got {len(cd.spring_range)})")]
    pairs = np.asarray(cd.spring_range, float)
    return pairs[:, 0], pairs[:, 1], []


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
    windows = list(zip(spec.task.waypoints or [], setup.q_bar, strict=True))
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
    rec = setup.recording
    if rec is not None:
        tr = spec.task.trajectory
        fixed = [n for n, c in zip(setup.names, rec.columns, strict=True) if not c]
        measured = [n for n, m in zip(setup.names, rec.measured, strict=True) if m]
        notes.append(f"Recorded motion: {tr.file}, {len(rec.t)} samples over {spec.task.period:g} s"
                     + ("; angles in degrees in the file" if tr.angles == "deg" else "")
                     + (f"; columns scaled: {', '.join(f'{k} x {v:g}' for k, v in tr.scale.items())}" if tr.scale else "")
                     + (f"; {', '.join(fixed)} held at task.trajectory.fixed (no column)" if fixed else "")
                     + (f"; measured torques on {', '.join(measured)} replace the inverse dynamics there" if measured else "")
                     + (f" (given per kg, times task.body_mass = {spec.task.body_mass:g} kg)" if measured and spec.task.body_mass else "")
                     + ".")  # fmt: skip
    for k, name in enumerate(setup.payloads.names):
        p = setup.payloads
        notes.append(f"Payload {name}: {p.mass[k]:g} kg carried during [{p.t0[k]:g}, {p.t1[k]:g}] s, centre of mass "
                     f"({', '.join(f'{c:g}' for c in p.com[k])}) m in the end-effector frame {spec.robot.end_effector!r}.")  # fmt: skip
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
    tables=("joints", "waypoints", "waypoint_joints", "recording", "payloads", "rules"),
    requires=("robot",),
    check=check,
)
