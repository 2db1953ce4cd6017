"""Joint values q-bar of a task's waypoints on any serial robot: closed form where it applies, numeric otherwise.

Schmit & Okada 2012, (7)-(10): the end effector stops at each waypoint from t1 to t2, i.e. the joints
hold q-bar, the inverse kinematics of the waypoint. The paper's yaw-pitch-pitch arm has the closed
form of ``pnsa_cli.robot.ik``; any other robot, and any waypoint with an orientation, goes through
``pnsa_cli.robot.numeric_ik``. ``method="auto"`` takes the closed form exactly when ``arm_geometry``
accepts the robot and every waypoint is a position; ``"closed_form"`` and ``"numeric"`` force one.
Both paths agree on the paper arm to ~1e-12 rad where their branch rules pick the same solution
(tests/robot/test_task_ik.py says when that is).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pnsa_cli.robot.ik import arm_geometry, inverse_kinematics
from pnsa_cli.robot.model import Robot
from pnsa_cli.robot.numeric_ik import IKTarget, as_targets, solve_waypoint_sequence
from pnsa_cli.tolerances import ROBOT_NIK_RESTARTS

METHODS = ("auto", "closed_form", "numeric")


@dataclass(frozen=True)
class WaypointIK:
    """Joint values of W waypoints and how they were found.

    q : (W, n) [rad or m]; method : 'closed_form' or 'numeric'; rule : one sentence saying how the
    branch (closed form) or the solution among many (numeric) was chosen, for a report's notes;
    why : why this method was used (e.g. the closed form's refusal of the robot); position_error (W,) [m]
    and orientation_error (W,) [rad] or None when no waypoint has an orientation (NaN for the position-only
    waypoints among pose ones).
    """

    q: np.ndarray
    method: str
    rule: str
    why: str
    position_error: np.ndarray
    orientation_error: np.ndarray | None


def closed_form_rule(elbow: str = "up", unwrap_yaw: bool = False) -> str:
    """How the closed form picks its branch, in one clause for a report's notes."""
    yaw = "unwrapped to within pi of the previous waypoint's" if unwrap_yaw else "principal value in (-pi, pi]"
    return f"closed form (pnsa_cli.robot.ik): shoulder front, yaw = atan2(y, x) {yaw}, elbow {elbow}"


def numeric_rule(first: str | None) -> str:
    """How the numeric IK picks one solution among many, in one clause for a report's notes.

    first -- what the first waypoint's solution is nearest to (its reference, e.g. "the zero configuration"),
             or None where the first waypoint is not solved here (given in joint space): no clause for it
    """
    text = (
        "numeric IK (damped least squares within the joint limits, from a reference and "
        f"{ROBOT_NIK_RESTARTS} seeded restarts): each waypoint takes the solution nearest to the previous "
        "waypoint's joint values (Euclidean in joint coordinates)"
    )
    return text + (f", the first the one nearest to {first}" if first else "")


def waypoint_ik(
    robot: Robot,
    targets: Sequence[IKTarget] | np.ndarray,
    *,
    method: str = "auto",
    elbow: str = "up",
    unwrap_yaw: bool = False,
    q_init: np.ndarray | None = None,
    names: Sequence[str] | None = None,
) -> WaypointIK:
    """Joint values of the waypoints ``targets`` (IKTarget list, or (W, 3) positions [m] with ``names``).

    ``elbow`` and ``unwrap_yaw`` choose the closed form's branch (pnsa_cli.robot.ik); ``q_init`` is the
    numeric IK's reference for the first waypoint (default the zero configuration clipped into the
    limits), each later waypoint taking the solution nearest to the previous one's.

    Raises ValueError for an unknown method, or when the closed form is forced on a robot it does not fit
    or on a pose target; NumericsError (naming the waypoint) for an unreachable waypoint, a solution
    outside the joint limits (closed form), or a pose asked of a robot that cannot orient its end effector.
    """
    if method not in METHODS:
        raise ValueError(f"IK method must be one of {METHODS}, got {method!r}")
    tlist = as_targets(targets, names)
    has_pose = any(t.rotation is not None for t in tlist)
    use_closed, why = False, "forced by method='numeric'"
    if method != "numeric":
        try:
            arm_geometry(robot)
            fits = None
        except ValueError as exc:
            fits = str(exc)
        if method == "closed_form":
            if fits is not None:
                raise ValueError(f"closed-form IK does not apply: {fits}")
            if has_pose:
                raise ValueError("closed-form IK solves positions only; a waypoint has an orientation")
            use_closed, why = True, "forced by method='closed_form'"
        elif fits is not None:
            why = f"no closed form: {fits}"
        elif has_pose:
            why = "a waypoint has an orientation, which the closed form does not solve"
        else:
            use_closed, why = True, "the robot is the yaw-pitch-pitch arm of the closed form"
    pts = np.array([t.position for t in tlist])
    if use_closed:
        q = inverse_kinematics(robot, pts, elbow=elbow, unwrap_yaw=unwrap_yaw, names=[t.name for t in tlist])
        rule = closed_form_rule(elbow, unwrap_yaw)
        method_used = "closed_form"
    else:
        q = np.stack([s.q for s in solve_waypoint_sequence(robot, tlist, q_init=q_init)])
        rule = numeric_rule("the given q_init" if q_init is not None else "the zero configuration (clipped into the limits)")
        method_used = "numeric"
    p, R = robot.frame_pose(q)
    pos_err = np.linalg.norm(p - pts, axis=1)
    ori_err = None
    if has_pose:
        ori_err = np.full(len(tlist), np.nan)
        for k, t in enumerate(tlist):
            if t.rotation is not None:
                ori_err[k] = float(np.linalg.norm(pin.log3(t.rotation.T @ R[k])))
    return WaypointIK(q=q, method=method_used, rule=rule, why=why, position_error=pos_err, orientation_error=ori_err)
