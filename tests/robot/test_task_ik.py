"""The numeric IK equals the closed form on the paper arm, and waypoint_ik picks the right one.

How the branch is selected, stated honestly: the paper URDF's limits (q2 in [-pi/2, pi/2], q3 in [-pi, 0])
leave two solutions for most points: the closed form's (shoulder front, rho >= 0, elbow up) and a
reach-backwards one (yaw turned by about pi, rho < 0, the elbow folded over). The closed form always
takes the first; the numeric IK takes the solution nearest to its reference. The tests below show when
these agree: solving Table 1 in order from the zero configuration (which lies on the front branch), and
any point from a start within 0.1 rad of the closed form's solution.
"""

from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.papers.schmit2012 import TABLE1
from pnsa_cli.robot import numeric_ik as nik
from pnsa_cli.robot.ik import inverse_kinematics
from pnsa_cli.robot.model import Robot
from pnsa_cli.robot.task_ik import waypoint_ik

ROBOTS = Path(__file__).resolve().parents[2] / "specs" / "robots"
ARM = Robot.from_urdf_file(ROBOTS / "schmit2012-arm.urdf")
POINTS = np.array([p for *_, p in TABLE1])
NAMES = [n for n, *_ in TABLE1]


def test_table1_in_order_equals_the_closed_form():
    closed = inverse_kinematics(ARM, POINTS, names=NAMES)
    numeric = nik.solve_waypoints(ARM, POINTS, names=NAMES)  # reference: the zero configuration, then each previous
    assert np.max(np.abs(numeric - closed)) < 1e-9


def test_random_points_from_a_start_near_the_closed_form_branch():
    rng = np.random.default_rng(20)
    for _ in range(6):
        q = rng.uniform(ARM.q_lower, ARM.q_upper)
        p = ARM.forward_kinematics(q)[0]
        closed = inverse_kinematics(ARM, p[None])[0]
        start = np.clip(closed + rng.uniform(-0.1, 0.1, 3), ARM.q_lower, ARM.q_upper)
        sol = nik.solve_ik(ARM, nik.position_target(p), q_ref=start)
        assert np.max(np.abs(sol.q - closed)) < 1e-9


def test_the_other_branch_is_real_and_taken_when_nearer():
    # a configuration on the reach-backwards branch: the tip lies behind the yaw axis (rho < 0)
    q_back = np.array([0.7156, -0.7847, -2.8259])
    assert ARM.within_limits(q_back)[0]
    assert 0.8 * np.cos(q_back[1]) + 0.8 * np.cos(q_back[1] + q_back[2]) < 0
    p = ARM.forward_kinematics(q_back)[0]
    closed = inverse_kinematics(ARM, p[None])[0]
    assert ARM.forward_kinematics(closed)[0] == pytest.approx(p, abs=1e-12)
    assert np.max(np.abs(closed - q_back)) > 1.0  # the closed form answers with the front branch
    sol = nik.solve_ik(ARM, nik.position_target(p), q_ref=q_back + 0.05)
    assert sol.q == pytest.approx(q_back, abs=1e-9)  # the numeric IK keeps the nearer, backwards one


def test_dispatch_uses_the_closed_form_only_where_it_applies():
    auto = waypoint_ik(ARM, POINTS, names=NAMES)
    assert auto.method == "closed_form" and "yaw-pitch-pitch" in auto.why
    forced = waypoint_ik(ARM, POINTS, names=NAMES, method="numeric")
    assert forced.method == "numeric" and "nearest to the previous waypoint" in forced.rule
    assert np.max(np.abs(auto.q - forced.q)) < 1e-9
    assert np.max(auto.position_error) < 1e-12 and np.max(forced.position_error) < 1e-12
    assert auto.orientation_error is None

    ur5e = Robot.from_urdf_file(ROBOTS / "ur5e.urdf")
    pts = ur5e.forward_kinematics(np.array([[0.3, -1.0, 1.2, -0.5, 1.0, 0.2], [0.1, -1.3, 1.5, -0.6, 0.8, 0.0]]))
    res = waypoint_ik(ur5e, pts)
    assert res.method == "numeric"
    assert res.why == "no closed form: closed-form IK needs a 3-joint yaw-pitch-pitch arm, robot has 6 joints"
    assert np.max(res.position_error) < 1e-9
    with pytest.raises(ValueError, match="closed-form IK does not apply: .* robot has 6 joints"):
        waypoint_ik(ur5e, pts, method="closed_form")
    with pytest.raises(ValueError, match="IK method must be one of"):
        waypoint_ik(ur5e, pts, method="fast")


def test_dispatch_with_orientations():
    ur5e = Robot.from_urdf_file(ROBOTS / "ur5e.urdf")
    (p,), (R,) = ur5e.frame_pose(np.array([0.3, -1.0, 1.2, -0.5, 1.0, 0.2]))
    res = waypoint_ik(ur5e, [nik.pose_target(p, rotation=R, name="a"), nik.position_target(p + 0.05, name="b")])
    assert res.method == "numeric"
    assert res.orientation_error[0] < 1e-9 and np.isnan(res.orientation_error[1])
    # the paper arm cannot orient freely: auto falls to the numeric IK, which says why this orientation is out of reach
    with pytest.raises(NumericsError, match="is reachable, but not in this orientation: the end effector has only 3 independent"):
        waypoint_ik(ARM, [nik.pose_target(POINTS[0], rpy=(0, 0, 0), name="p1")])
    with pytest.raises(ValueError, match="positions only"):
        waypoint_ik(ARM, [nik.pose_target(POINTS[0], rpy=(0, 0, 0), name="p1")], method="closed_form")
