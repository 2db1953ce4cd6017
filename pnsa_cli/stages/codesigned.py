"""What the stages downstream of codesign read of its output: the sprung joints, a co-designed spring
and one joint's time law (Schmit & Okada 2012: the spring's Hermite nodes Y_i of (24)-(25), the
trajectory q_i(t) and the no-spring torque u0_i(t) of (12) at the report grid's quadrature samples).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from pnsa_cli.results import StageOutput
from pnsa_cli.springs.hermite import hermite_interpolate


def trajectory_label(codesign_output: StageOutput, trajectory: str) -> str:
    """The codesign table's label of the trajectory a downstream section names: as named, except that `optimal` (the
    co-designed trajectory, the sections' default) of a recorded task is its one trajectory, `given`."""
    labels = set(codesign_output.tables["table2"].frame.trajectory)
    return "given" if trajectory == "optimal" and labels == {"given"} else trajectory


def sprung_joints(codesign_output: StageOutput) -> list[tuple[int, str]]:
    """(1-based joint number, URDF name) of every joint with a spring, as the codesign stage's limits table lists them."""
    limits = codesign_output.tables["limits"].frame.sort_values("joint")
    return [(int(j), str(n)) for j, n, s in zip(limits["joint"], limits["name"], limits["sprung"], strict=True) if s]


def joint_types(codesign_output: StageOutput) -> list[str]:
    """URDF type (revolute, continuous, prismatic) of joints 1..n, as the codesign stage's limits table lists them."""
    limits = codesign_output.tables["limits"].frame.sort_values("joint")
    return [str(t) for t in limits["type"]]


def range_bounds(codesign_output: StageOutput) -> tuple[np.ndarray, np.ndarray]:
    """(q_min, q_max) (n,) of joints 1..n: the spring ranges that bound the co-designed trajectories (3), from limits."""
    limits = codesign_output.tables["limits"].frame.sort_values("joint")
    return limits["q_min"].to_numpy(float), limits["q_max"].to_numpy(float)


def spring_nodes(codesign_output: StageOutput, design: str, trajectory: str, joint: int):
    """(Y_i, q_min, q_max, N) of one co-designed spring, from the nodes and springs tables."""
    trajectory = trajectory_label(codesign_output, trajectory)
    nodes = codesign_output.tables["nodes"].frame
    sel = nodes[(nodes.design == design) & (nodes.trajectory == trajectory) & (nodes.vector == "Y") & (nodes.joint == joint)]
    y = sel.sort_values("index")["value"].to_numpy()
    prof = codesign_output.tables["springs"].frame
    prof = prof[(prof.design == design) & (prof.trajectory == trajectory) & (prof.joint == joint)]
    return y, float(prof.q.min()), float(prof.q.max()), y.size // 2 - 1


def trajectory_nodes(codesign_output: StageOutput, design: str, trajectory: str) -> np.ndarray:
    """X (32) of one design's trajectory, joint-major as the trajectory cost takes it, from the nodes table."""
    trajectory = trajectory_label(codesign_output, trajectory)
    nodes = codesign_output.tables["nodes"].frame
    sel = nodes[(nodes.design == design) & (nodes.trajectory == trajectory) & (nodes.vector == "X")]
    return sel.sort_values(["joint", "index"])["value"].to_numpy(float)


def spring_function(codesign_output: StageOutput, design: str, trajectory: str, joint: int,
                    derivative: int = 0) -> Callable[[np.ndarray], np.ndarray]:
    """w_i(q) [Nm] (derivative 0) or dw_i/dq [Nm/rad] (1) of one co-designed spring, from its nodes (24)."""
    y, lo, hi, n = spring_nodes(codesign_output, design, trajectory, joint)
    return lambda q: hermite_interpolate(y, np.asarray(q, float), lo, hi, n, derivative)


def joint_samples(codesign_output: StageOutput, design: str, trajectory: str, joint: int) -> pd.DataFrame:
    """One joint's rows of the trajectory table (t, q, qd, u0, w, u, weight, ...) in time order."""
    trajectory = trajectory_label(codesign_output, trajectory)
    traj = codesign_output.tables["trajectory"].frame
    sel = traj[(traj.design == design) & (traj.trajectory == trajectory) & (traj.joint == joint)]
    return sel.sort_values("t").reset_index(drop=True)


def _spec_robot(spec):
    """The spec's robot, or None when there is none or its URDF does not load (the codesign stage's own check says why)."""
    if spec.robot is None or spec.robot.urdf_xml is None:
        return None
    from pnsa_cli.robot.model import Robot

    try:
        return Robot.from_urdf_string(spec.robot.urdf_xml, ee_frame=spec.robot.end_effector)
    except ValueError:
        return None


def sprung_joint_names(spec) -> list[str] | None:
    """URDF names of the joints the spec springs (robot.springs), or None when the URDF does not load
    (the codesign stage's own check reports that); for the checks of the stages downstream."""
    robot = _spec_robot(spec)
    if robot is None:
        return None
    springs = spec.robot.springs
    return list(robot.joint_names) if springs == "all" else [n for n in robot.joint_names if n in springs]


def joint_type_of(spec, name: str) -> str | None:
    """URDF type of the spec robot's joint `name` (None if the URDF does not load or has no such joint)."""
    robot = _spec_robot(spec)
    if robot is None or name not in robot.joint_names:
        return None
    return robot.joint_types[robot.joint_names.index(name)]
