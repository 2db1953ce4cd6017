"""Closed-form inverse kinematics of a yaw-pitch-pitch arm (Schmit & Okada 2012, Fig. 2).

The end-effector position p = (x, y, z) of an arm with a vertical yaw joint through the base origin,
a shoulder pitch joint at height l1 and an elbow pitch joint (both pitch axes horizontal and
perpendicular to the arm plane, positive angle = lift), is

    x = c1 rho,  y = s1 rho,  z = l1 + l2 sin q2 + l3 sin(q2 + q3),  rho = l2 cos q2 + l3 cos(q2 + q3).

Branch (stated once, used everywhere):
- shoulder "front": q1 = atan2(y, x) in (-pi, pi] so that rho >= 0 (q1 = 0 on the yaw axis x = y = 0),
  optionally shifted by a multiple of 2 pi to be closest to a reference angle,
- elbow "up" (default): q3 <= 0, i.e. the elbow lies above the shoulder-to-tip line; "down": q3 >= 0.
The geometry (l1, l2, l3) is read from the Pinocchio model at q = 0 and the structure is checked, so
a URDF of another shape raises instead of giving wrong angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.model import Robot
from pnsa_cli.tolerances import ROBOT_GEOMETRY_TOL, ROBOT_IK_FK_TOL


@dataclass(frozen=True)
class YawPitchPitchGeometry:
    """l1: shoulder height [m]; l2: shoulder-to-elbow [m]; l3: elbow-to-end-effector [m]."""

    l1: float
    l2: float
    l3: float


def arm_geometry(robot: Robot) -> YawPitchPitchGeometry:
    """Read (l1, l2, l3) from the model and check it is the yaw-pitch-pitch arm of the module docstring.

    Raises ValueError if the joints are not laid out as: yaw axis +z through the origin, shoulder on that
    axis, elbow and end effector along +x at the shoulder height at q = 0, pitch axes -y (positive lifts).
    """
    if robot.n != 3:
        raise ValueError(f"closed-form IK needs a 3-joint yaw-pitch-pitch arm, robot has {robot.n} joints")
    q0 = np.zeros(3)
    o = robot.joint_origins(q0)[0]  # yaw, shoulder, elbow, end effector
    tol = ROBOT_GEOMETRY_TOL
    if np.linalg.norm(o[0]) > tol or np.linalg.norm(o[1][:2]) > tol:
        raise ValueError(
            "robot is not a yaw-pitch-pitch arm: yaw and shoulder joints are not on the z axis through the origin"
        )
    l1 = float(o[1][2])
    l2 = float(np.linalg.norm(o[2] - o[1]))
    l3 = float(np.linalg.norm(o[3] - o[2]))
    for a, b in ((o[1], o[2]), (o[2], o[3])):
        d = b - a
        if abs(d[1]) > tol or abs(d[2]) > tol or d[0] <= 0:
            raise ValueError("robot is not a yaw-pitch-pitch arm: at q = 0 links 2 and 3 do not point along +x")
    # axis check by finite rotation: yaw by +pi/2 must send the tip to +y; pitch by a small +angle must lift it
    tip_yaw = robot.forward_kinematics(np.array([np.pi / 2, 0.0, 0.0]))[0]
    if abs(tip_yaw[1] - (l2 + l3)) > 1e3 * tol:
        raise ValueError("robot is not a yaw-pitch-pitch arm: joint 1 is not a +z yaw axis")
    for k in (1, 2):
        qq = np.zeros(3)
        qq[k] = np.pi / 2
        tip = robot.forward_kinematics(qq)[0]
        expect_z = l1 + (l2 + l3 if k == 1 else l3)
        if abs(tip[2] - expect_z) > 1e3 * tol:
            raise ValueError(f"robot is not a yaw-pitch-pitch arm: joint {k + 1} is not a lifting pitch axis (-y)")
    return YawPitchPitchGeometry(l1=l1, l2=l2, l3=l3)


def ik_yaw_pitch_pitch(
    p: np.ndarray,
    geom: YawPitchPitchGeometry,
    elbow: str = "up",
    yaw_reference: float | None = None,
    name: str = "waypoint",
) -> np.ndarray:
    """Joint angles (3,) [rad] putting the end effector at p (3,) [m], on the branch of the module docstring.

    Raises NumericsError naming ``name`` and the shoulder distance if p is outside the reachable shell
    |l2 - l3| <= |p - shoulder| <= l2 + l3.
    """
    p = np.asarray(p, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be a finite 3-vector, got {p!r}")
    if elbow not in ("up", "down"):
        raise ValueError(f"elbow branch must be 'up' or 'down', got {elbow!r}")
    x, y, z = p
    rho = float(np.hypot(x, y))
    q1 = float(np.arctan2(y, x)) if rho > 0.0 else 0.0
    if yaw_reference is not None:
        q1 += 2.0 * np.pi * np.round((yaw_reference - q1) / (2.0 * np.pi))
    s = z - geom.l1
    d = float(np.hypot(rho, s))
    lo, hi = abs(geom.l2 - geom.l3), geom.l2 + geom.l3
    if d > hi or d < lo:
        raise NumericsError(
            f"{name} at ({x:.4g}, {y:.4g}, {z:.4g}) m is unreachable: distance {d:.4g} m from the shoulder "
            f"is outside the reachable range [{lo:.4g}, {hi:.4g}] m"
        )
    c3 = (d * d - geom.l2**2 - geom.l3**2) / (2.0 * geom.l2 * geom.l3)
    c3 = min(1.0, max(-1.0, c3))
    q3 = float(np.arccos(c3))
    if elbow == "up":
        q3 = -q3
    q2 = float(np.arctan2(s, rho) - np.arctan2(geom.l3 * np.sin(q3), geom.l2 + geom.l3 * np.cos(q3)))
    return np.array([q1, q2, q3])


def inverse_kinematics(
    robot: Robot,
    points: np.ndarray,
    elbow: str = "up",
    unwrap_yaw: bool = False,
    names: list[str] | None = None,
) -> np.ndarray:
    """Joint angles (P, 3) [rad] for Cartesian waypoints (P, 3) [m], checked by FK(IK(p)) = p.

    ``unwrap_yaw`` picks each yaw within pi of the previous waypoint's (continuous yaw sequence); otherwise
    the principal value in (-pi, pi] is used.  Raises NumericsError for an unreachable waypoint (naming it
    and its distance) or if the solution leaves the URDF joint limits or fails the FK check.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    geom = arm_geometry(robot)
    names = names or [f"waypoint {k + 1}" for k in range(len(pts))]
    out = np.empty((len(pts), 3))
    ref = None
    for k, p in enumerate(pts):
        out[k] = ik_yaw_pitch_pitch(p, geom, elbow=elbow, yaw_reference=ref, name=names[k])
        if unwrap_yaw:
            ref = out[k, 0]
    err = np.linalg.norm(robot.forward_kinematics(out) - pts, axis=1)
    bad = np.flatnonzero(err > ROBOT_IK_FK_TOL)
    if bad.size:
        k = int(bad[0])
        raise NumericsError(f"inverse kinematics misses {names[k]} by {err[k]:.3g} m (FK check)")
    inside = (out >= robot.q_lower) & (out <= robot.q_upper)
    for k in range(len(pts)):
        if not inside[k].all():
            j = int(np.flatnonzero(~inside[k])[0])
            raise NumericsError(
                f"{names[k]} needs joint {robot.joint_names[j]} = {out[k, j]:.4g} rad, outside its limits "
                f"[{robot.q_lower[j]:.4g}, {robot.q_upper[j]:.4g}] rad on the elbow-{elbow} branch"
            )
    return out
