"""Closed-form IK of the yaw-pitch-pitch arm: FK(IK(p)) = p, the stated branch, and clear failures."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.arm_urdf import ArmParameters, schmit_arm_urdf
from pnsa_cli.robot.ik import arm_geometry, ik_yaw_pitch_pitch, inverse_kinematics
from pnsa_cli.robot.model import Robot

P = ArmParameters(
    l1=0.5,
    l2=0.8,
    l3=0.7,
    h1=0.2,
    h2=0.35,
    h3=0.3,
    m1=2.0,
    m2=1.3,
    m3=0.7,
    r1=0.05,
    r2=0.03,
    r3=0.025,
    q_lower=(-np.pi, -np.pi, -np.pi),
    q_upper=(np.pi, np.pi, np.pi),
)
ROBOT = Robot.from_urdf_string(schmit_arm_urdf(P))
GEOM = arm_geometry(ROBOT)


def test_geometry_read_from_model():
    assert (GEOM.l1, GEOM.l2, GEOM.l3) == pytest.approx((0.5, 0.8, 0.7), abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), st.floats(-3.0, -0.05))
def test_fk_of_ik_is_identity_and_recovers_elbow_up_angles(q1, q2, q3):
    # a configuration on the stated branch (q3 < 0, rho > 0) is recovered exactly
    q = np.array([q1, q2, q3])
    p = ROBOT.forward_kinematics(q)[0]
    rho = np.hypot(p[0], p[1])
    if rho < 1e-3:
        return
    sol = ik_yaw_pitch_pitch(p, GEOM, elbow="up")
    assert ROBOT.forward_kinematics(sol)[0] == pytest.approx(p, abs=1e-9)
    if P.l2 * np.cos(q2) + P.l3 * np.cos(q2 + q3) > 0:  # same shoulder branch
        assert sol == pytest.approx(q, abs=1e-7)
    down = ik_yaw_pitch_pitch(p, GEOM, elbow="down")
    assert down[2] >= 0
    assert ROBOT.forward_kinematics(down)[0] == pytest.approx(p, abs=1e-9)


def test_unreachable_waypoint_names_point_and_distance():
    far = np.array([2.0, 0.0, 0.5])  # 2.0 m from the shoulder, reach is 1.5 m
    with pytest.raises(NumericsError, match=r"p9.*distance 2 m.*\[0.1, 1.5\]"):
        inverse_kinematics(ROBOT, far[None, :], names=["p9"])
    near = np.array([0.05, 0.0, 0.5])  # inside the inner hole |l2 - l3| = 0.1 m
    with pytest.raises(NumericsError, match="unreachable"):
        inverse_kinematics(ROBOT, near[None, :])


def test_joint_limits_are_enforced():
    tight = Robot.from_urdf_string(
        schmit_arm_urdf(
            ArmParameters(**{**P.__dict__, "q_lower": (-0.1, -np.pi, -np.pi), "q_upper": (0.1, np.pi, np.pi)})
        )
    )
    with pytest.raises(NumericsError, match="outside its limits"):
        inverse_kinematics(tight, np.array([[0.0, 1.0, 0.8]]))


def test_yaw_unwrapping_picks_nearest_turn():
    pts = np.array([[-0.5, 0.1, 0.6], [-0.5, -0.1, 0.6]])
    principal = inverse_kinematics(ROBOT, pts)
    assert principal[1, 0] - principal[0, 0] == pytest.approx(-2 * np.pi + 2 * np.arctan2(0.1, 0.5), abs=1e-12)
    wide = Robot.from_urdf_string(
        schmit_arm_urdf(
            ArmParameters(
                **{**P.__dict__, "q_lower": (-2 * np.pi, -np.pi, -np.pi), "q_upper": (2 * np.pi, np.pi, np.pi)}
            )
        )
    )
    unwrapped = inverse_kinematics(wide, pts, unwrap_yaw=True)
    assert unwrapped[1, 0] - unwrapped[0, 0] == pytest.approx(2 * np.arctan2(0.1, 0.5), abs=1e-12)


def test_wrong_structure_rejected():
    xml = schmit_arm_urdf(P).replace('<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>')
    with pytest.raises(ValueError, match="yaw"):
        arm_geometry(Robot.from_urdf_string(xml))
