"""The task section: what the robot must do over one period (Schmit & Okada 2012, Table 1 and (2), (7)-(10)), and
what the designer brings beyond the paper (issue 24): a recorded motion instead of waypoints, payloads that come and
go."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from pnsa_cli.spec.base import Section, quantity


class Pose(Section):
    """An end-effector pose: position and orientation (a quaternion or roll-pitch-yaw)."""

    position: list[Annotated[float, Field(ge=-1e3, le=1e3)]] = Field(
        description="End-effector position (x, y, z) [m]", min_length=3, max_length=3
    )
    quaternion: list[Annotated[float, Field(ge=-1, le=1)]] | None = Field(
        None, description="Orientation as a unit quaternion [x, y, z, w] (scalar last) [1]", min_length=4, max_length=4
    )
    rpy: list[Annotated[float, Field(ge=-7, le=7)]] | None = Field(
        None, description="Orientation as roll, pitch, yaw about fixed x, y, z (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)) [rad]",
        min_length=3, max_length=3,
    )  # fmt: skip

    @model_validator(mode="after")
    def _one_orientation(self) -> Pose:
        if (self.quaternion is None) == (self.rpy is None):
            raise ValueError("give exactly one orientation: quaternion or rpy")
        if self.quaternion is not None and abs(math.sqrt(sum(v * v for v in self.quaternion)) - 1.0) > 1e-3:
            raise ValueError(f"quaternion: must have unit length (got {math.sqrt(sum(v * v for v in self.quaternion)):.4g})")
        return self


class Waypoint(Section):
    """Where the robot must stop during a time window (Table 1, (7)-(10)): exactly one of an end-effector
    position, an end-effector pose, or the joint values themselves."""

    name: str = Field(description="Label, e.g. p1", min_length=1, max_length=64)
    t: list[Annotated[float, Field(ge=0, le=1e6)]] = Field(
        description="Stop window [t1, t2], t1 = t2 for a single instant [s]", min_length=2, max_length=2
    )
    position: list[Annotated[float, Field(ge=-1e3, le=1e3)]] | None = Field(
        None, description="End-effector position (x, y, z) [m]", min_length=3, max_length=3
    )
    pose: Pose | None = Field(None, description="End-effector position and orientation")
    joints: list[Annotated[float, Field(ge=-1e3, le=1e3)]] | dict[str, float] | None = Field(
        None,
        description="Joint values [rad, or m for a prismatic joint]: one per joint in URDF order, or joint name -> value",
    )
    stop: bool = Field(
        True, description="Rest at the waypoint (zero joint speed, (9)-(10)); false: pass through it at t1 = t2 with a free speed"
    )

    @model_validator(mode="after")
    def _ordered(self) -> Waypoint:
        if self.t[1] < self.t[0]:
            raise ValueError(f"t: window end {self.t[1]:g} s is before its start {self.t[0]:g} s")
        if not self.stop and self.t[1] != self.t[0]:
            raise ValueError(f"stop: a waypoint passed through without stopping is an instant: t1 = t2 (got {self.t[0]:g}, {self.t[1]:g} s)")
        given = [k for k in ("position", "pose", "joints") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of position, pose or joints (got {', '.join(given) or 'none'})")
        return self


MAX_RECORDED_VALUES = 400_000  # numbers a recording may carry into the spec (the file's columns become part of the cache key)


class RecordedTrajectory(Section):
    """A recorded motion as the task (issue 24): a CSV or Parquet file with a column `t` [s] (or `cycle` [%] of
    task.period) and one column per URDF joint named by the joint [rad, or m for a prismatic joint]; optional columns
    `<joint>_torque` [N m or N, or per kg of task.body_mass] are measured joint torques used instead of the inverse
    dynamics for that joint. The samples are fitted by a smoothing spline on the co-design's time grid (qd, qdd are the
    spline's); the springs are designed on this motion, with no outer loop."""

    file: str = Field(description="CSV or Parquet file, relative to the spec file's folder", min_length=1, max_length=4096)
    columns: dict[str, list[float]] | None = Field(
        None, description="The file's columns, filled in when the spec is loaded (part of the cache key)", max_length=1000
    )
    fixed: dict[str, float] = Field(
        default_factory=dict,
        description="Joint name -> value [rad, or m] of the joints the file has no column for (default 0)",
        max_length=100,
    )
    angles: Literal["rad", "deg"] = Field("rad", description="Unit of the revolute and continuous joints' columns (prismatic: m)")
    scale: dict[str, float] = Field(
        default_factory=dict,
        description="Column name -> factor on its values before use, e.g. -1 for a torque whose sign convention is the "
        "opposite of the URDF joint's (biomechanics: knee flexion angle positive, extensor moment positive) [1]",
        max_length=1000,
    )
    smoothing: Literal["auto"] | Annotated[float, Field(ge=0, le=1e6)] = Field(
        "auto",
        description="Weight mu of int qdd^2 dt against the squared residuals of the smoothing spline, or auto: "
        "generalised cross-validation, per column [s^3]",
    )

    @model_validator(mode="after")
    def _columns(self) -> RecordedTrajectory:
        if self.columns is None:
            return self
        unknown = [k for k in self.scale if k not in self.columns]
        if unknown:
            raise ValueError(f"scale: {', '.join(repr(k) for k in unknown)} is not a column of {self.file} (have: {', '.join(self.columns)})")
        lengths = {len(v) for v in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"file: the columns of {self.file} differ in length ({sorted(lengths)})")
        if sum(len(v) for v in self.columns.values()) > MAX_RECORDED_VALUES:
            raise ValueError(f"file: {self.file} holds more than {MAX_RECORDED_VALUES} numbers; thin it out")
        clock = [c for c in ("t", "cycle") if c in self.columns]
        if len(clock) != 1:
            raise ValueError(f"file: {self.file} needs exactly one time column, t [s] or cycle [%] (got {', '.join(clock) or 'neither'})")
        t = self.columns[clock[0]]
        if len(t) < 4:
            raise ValueError(f"file: {self.file} has {len(t)} rows; a motion needs at least 4 samples")
        for k in range(1, len(t)):
            if not t[k] > t[k - 1]:
                raise ValueError(f"file: {self.file}, column {clock[0]!r}, row {k + 1}: {t[k]:g} is not after the previous row's "
                                 f"{t[k - 1]:g}; the samples must be in increasing time")  # fmt: skip
        if clock[0] == "cycle" and not (0.0 <= t[0] and t[-1] <= 100.0):
            row = 1 if t[0] < 0 else len(t)
            raise ValueError(f"file: {self.file}, column 'cycle', row {row}: {t[row - 1]:g} % is outside 0..100 % of the cycle")
        return self


class Payload(Section):
    """A rigid payload carried by the end effector during a time window (issue 24): its mass, centre of mass and
    inertia in the end-effector frame. The inverse dynamics carry it inside its window and not outside."""

    name: str = Field("payload", description="Label", min_length=1, max_length=64)
    t: list[Annotated[float, Field(ge=0, le=1e6)]] | None = Field(
        None, description="Carried during [t0, t1] [s] (window edges are trajectory node times)", min_length=2, max_length=2
    )
    from_: str | None = Field(
        None, alias="from", description="Instead of t: picked up as the arm leaves this waypoint (the end of its window)", max_length=64
    )
    to: str | None = Field(None, description="With from: put down as the arm leaves this waypoint (the end of its window)", max_length=64)
    mass: float = quantity("kg", "Mass of the payload", gt=0, le=1e5)
    com: list[Annotated[float, Field(ge=-100, le=100)]] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], description="Centre of mass in the end-effector frame [m]", min_length=3, max_length=3
    )
    inertia: list[Annotated[float, Field(ge=-1e5, le=1e5)]] = Field(
        default_factory=lambda: [0.0] * 6,
        description="Inertia about the centre of mass, [ixx, iyy, izz, ixy, ixz, iyz] in the end-effector frame's axes [kg m^2]",
        min_length=6, max_length=6,
    )  # fmt: skip

    model_config = {**Section.model_config, "populate_by_name": True}

    @model_validator(mode="after")
    def _when(self) -> Payload:
        if (self.t is None) == (self.from_ is None):
            raise ValueError("give the window as t: [t0, t1] or as from/to waypoint names (one of them)")
        if (self.from_ is None) != (self.to is None):
            raise ValueError("from and to go together: the waypoints the payload is picked up at and put down at")
        if self.t is not None and not self.t[0] < self.t[1]:
            raise ValueError(f"t: the window [{self.t[0]:g}, {self.t[1]:g}] s must have t0 < t1")
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
        tol = 1e-9 * max(float(np.max(np.abs(moments))), 1e-300)
        if moments[0] < -tol or moments[2] > moments[0] + moments[1] + tol:
            raise ValueError(f"inertia: principal moments {', '.join(f'{m:.4g}' for m in moments)} kg m^2 are no rigid body's "
                             "(each >= 0, none larger than the other two together)")  # fmt: skip
        return self


class Task(Section):
    """The repetitive task: a period, and either stop windows at waypoints (Table 1, (7)-(10)) or a recorded motion;
    the boundary conditions (2); payloads that come and go."""

    period: float = quantity("s", "Period T of the motion", gt=0, le=1e5)
    waypoints: list[Waypoint] | None = Field(None, description="Stop windows in time order", min_length=1, max_length=100)
    trajectory: RecordedTrajectory | None = Field(None, description="A recorded motion instead of waypoints")
    payloads: list[Payload] = Field(default_factory=list, description="Payloads carried by the end effector, each in its window", max_length=50)
    body_mass: float | None = quantity(
        "kg", "Body mass the recording's torques are normalised by (biomechanics: moments in N m/kg)", None, gt=0, le=1e4
    )
    elbow: Literal["up", "down"] = Field("up", description="Branch of the yaw-pitch-pitch closed-form inverse kinematics")
    initial_guess: list[float] | dict[str, float] | None = Field(
        None,
        description="Joint values the numeric inverse kinematics starts the first Cartesian waypoint from [rad or m]: "
        "one per joint or joint name -> value (default: the URDF's zero configuration, clipped to the limits); each "
        "later waypoint takes the solution nearest to the previous one",
    )
    periodic: bool = Field(True, description="q(0) = q(T), qd(0) = qd(T) (boundary conditions (2))")

    @property
    def recorded(self) -> bool:
        return self.trajectory is not None

    @model_validator(mode="after")
    def _windows(self) -> Task:
        if (self.waypoints is None) == (self.trajectory is None):
            raise ValueError("give the motion as waypoints or as a recorded trajectory (one of them)")
        if self.body_mass is not None and self.trajectory is None:
            raise ValueError("body_mass: normalises a recording's torques; there is no recorded trajectory")
        for i, p in enumerate(self.payloads):
            if p.t is not None and p.t[1] > self.period + 1e-9:
                raise ValueError(f"payloads.{i}.t: the window ends at {p.t[1]:g} s, after the period {self.period:g} s")
            if p.from_ is not None and self.waypoints is None:
                raise ValueError(f"payloads.{i}.from: a recorded task has no waypoints; give the window as t: [t0, t1]")
        if self.waypoints is None:
            return self
        previous = None
        for i, w in enumerate(self.waypoints):
            if w.t[1] > self.period + 1e-9:
                raise ValueError(f"waypoints.{i}.t: window ends at {w.t[1]:g} s, after the period {self.period:g} s")
            if previous is not None and w.t[0] < previous[1]:
                raise ValueError(f"waypoints.{i}.t: window starts at {w.t[0]:g} s, before the previous one ends ({previous[1]:g} s)")
            previous = w.t
        if self.waypoints[0].t[0] != 0.0 or abs(self.waypoints[-1].t[1] - self.period) > 1e-9:
            raise ValueError(
                "waypoints: the first window must start at 0 s and the last must end at the period "
                f"({self.period:g} s); the motion is defined between windows only (Table 1 repeats p1 at t = T)"
            )
        names = [w.name for w in self.waypoints]
        for i, p in enumerate(self.payloads):
            for key, name in (("from", p.from_), ("to", p.to)):
                if name is not None and name not in names:
                    raise ValueError(f"payloads.{i}.{key}: '{name}' is not a waypoint (have {', '.join(names)})")
            if p.from_ is not None and names.index(p.to) <= names.index(p.from_):
                raise ValueError(f"payloads.{i}.to: '{p.to}' must come after '{p.from_}' in the cycle (a payload is carried "
                                 "forward in time within one period)")  # fmt: skip
        return self

    def payload_windows(self) -> list[tuple[float, float]]:
        """[t0, t1] [s] of each payload: its t, or from the end of its `from` waypoint's window to the end of its `to`'s
        (a payload changes hands as the arm leaves a waypoint: it rests empty at the pick and loaded at the place)."""
        ends = {w.name: w.t[1] for w in self.waypoints or ()}
        return [tuple(p.t) if p.t is not None else (ends[p.from_], ends[p.to]) for p in self.payloads]


class NamedTask(Task):
    """One of several tasks that one set of springs serves (issue 24): a task with a name and a weight in the sum."""

    name: str = Field(description="Label of the task, e.g. pick-place", min_length=1, max_length=64, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
    weight: float = quantity("1", "Weight w_k of this task's cost (11) in the sum the shared springs minimise", 1.0, gt=0, le=1e6)
