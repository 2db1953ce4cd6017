"""Robot on any serial chain: inverse dynamics and FK against an independent numpy RNEA, joint kinds,
units and limits from the URDF, continuous joints, and the chains that are refused (with why)."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pnsa_cli.robot.model import Robot
from tests.robot.rnea_reference import RefChain

DATA = Path(__file__).resolve().parent / "data"
ROBOTS = Path(__file__).resolve().parents[2] / "specs" / "robots"
MIXED = (DATA / "mixed4.urdf").read_text()
EXAMPLES = sorted(p.name for p in ROBOTS.glob("*.urdf"))


def _states(robot: Robot, rng: np.random.Generator, count: int):
    lo = np.maximum(robot.q_lower, -3.0)
    hi = np.minimum(robot.q_upper, 3.0)
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.uniform(-2, 2, robot.n), rng.uniform(-3, 3, robot.n)


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_mixed_chain_inverse_dynamics_matches_independent_rnea():
    robot = Robot.from_urdf_string(MIXED)
    ref = RefChain(MIXED)
    assert robot.joint_types == ("revolute", "revolute", "prismatic", "revolute")
    for q, qd, qdd in _states(robot, np.random.default_rng(0), 12):
        assert _rel_err(robot.inverse_dynamics(q, qd, qdd)[0], ref.inverse_dynamics(q, qd, qdd)) < 1e-9
    # gravity alone (qd = qdd = 0): the static load the springs of (13) act against
    q = np.array([0.4, -0.7, 0.12, 1.1])
    z = np.zeros(4)
    assert _rel_err(robot.inverse_dynamics(q, z, z)[0], ref.inverse_dynamics(q, z, z)) < 1e-9


def test_the_reference_comparison_can_fail():
    """1 % more bracket mass (a fixed link Pinocchio merges) moves the torques far beyond the 1e-9 bound."""
    robot = Robot.from_urdf_string(MIXED)
    heavier = RefChain(MIXED.replace('<mass value="0.4"/>', '<mass value="0.404"/>'))
    q, qd, qdd = next(_states(robot, np.random.default_rng(1), 1))
    assert _rel_err(robot.inverse_dynamics(q, qd, qdd)[0], heavier.inverse_dynamics(q, qd, qdd)) > 1e-4


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_robot_dynamics_and_pose_match_independent_model(name):
    xml = (ROBOTS / name).read_text()
    robot = Robot.from_urdf_string(xml)
    ref = RefChain(xml)
    for q, qd, qdd in _states(robot, np.random.default_rng(2), 4):
        assert _rel_err(robot.inverse_dynamics(q, qd, qdd)[0], ref.inverse_dynamics(q, qd, qdd)) < 1e-9
        p, R = robot.frame_pose(q)
        p_ref, R_ref = ref.frame_pose(q, "end_effector")
        assert np.abs(p[0] - p_ref).max() < 1e-12
        assert np.abs(R[0] - R_ref).max() < 1e-12
        assert robot.forward_kinematics(q)[0] == pytest.approx(p[0], abs=0)


def test_frame_jacobian_matches_finite_differences_of_the_pose():
    robot = Robot.from_urdf_string(MIXED)
    q = np.array([0.3, -0.5, 0.1, 0.8])
    p, R, J = robot.frame_jacobian(q)
    h = 1e-6
    for k in range(4):
        e = np.zeros(4)
        e[k] = h
        (pp,), (Rp,) = robot.frame_pose(q + e)
        (pm,), (Rm,) = robot.frame_pose(q - e)
        assert J[:3, k] == pytest.approx((pp - pm) / (2 * h), abs=1e-8)
        # LOCAL_WORLD_ALIGNED angular rows: R(q + dq) = exp([w]) R(q), w in base-frame axes
        w = np.array(pin.log3(Rp @ Rm.T)) / (2 * h)
        assert J[3:, k] == pytest.approx(w, abs=1e-8)
    assert robot.position_jacobian(q) == pytest.approx(J[:3], abs=0)


def test_kinds_units_and_limits_read_from_the_urdf():
    robot = Robot.from_urdf_string(MIXED)
    assert robot.n == 4  # the two fixed joints are not counted
    assert robot.joint_names == ("j1", "j2", "j3", "j4")
    assert robot.position_units == ("rad", "rad", "m", "rad")
    assert robot.velocity_units == ("rad/s", "rad/s", "m/s", "rad/s")
    assert robot.effort_units == ("N m", "N m", "N", "N m")
    assert robot.q_lower.tolist() == [-3, -2, -0.1, -2.5]
    assert robot.q_upper.tolist() == [3, 2, 0.25, 2.5]
    assert robot.v_max.tolist() == [3, 3, 0.5, 4]
    assert robot.effort_max.tolist() == [80, 60, 300, 20]


def test_continuous_joint_has_its_angle_as_coordinate():
    xml = MIXED.replace('<joint name="j1" type="revolute">', '<joint name="j1" type="continuous">').replace(
        '<joint name="j4" type="revolute">', '<joint name="j4" type="continuous">'
    )
    robot = Robot.from_urdf_string(xml)
    assert robot.joint_types == ("continuous", "revolute", "prismatic", "continuous")
    assert robot.model.nq == robot.model.nv == 4
    assert robot.q_lower[[0, 3]].tolist() == [-np.inf, -np.inf] and robot.q_upper[[0, 3]].tolist() == [np.inf, np.inf]
    assert robot.effort_max.tolist() == [80, 60, 300, 20]  # URDF efforts survive the rebuild
    # same dynamics and kinematics as Pinocchio's own (cos q, sin q) model, and as the reference
    raw = pin.buildModelFromXML(xml)
    data = raw.createData()
    ref = RefChain(xml)
    for q, qd, qdd in _states(robot, np.random.default_rng(3), 5):
        q[0], q[3] = 5.0 * q[0], -4.0 * q[3]  # beyond +-pi: an unbounded angle
        q_raw = np.array([np.cos(q[0]), np.sin(q[0]), q[1], q[2], np.cos(q[3]), np.sin(q[3])])
        tau = robot.inverse_dynamics(q, qd, qdd)[0]
        assert tau == pytest.approx(np.array(pin.rnea(raw, data, q_raw, qd, qdd)), rel=1e-12, abs=1e-12)
        assert _rel_err(tau, ref.inverse_dynamics(q, qd, qdd)) < 1e-9
        pin.framesForwardKinematics(raw, data, q_raw)
        assert robot.forward_kinematics(q)[0] == pytest.approx(data.oMf[raw.getFrameId("end_effector")].translation, abs=1e-14)


def test_continuous_joint_about_a_skew_axis():
    xml = MIXED.replace('<joint name="j2" type="revolute">', '<joint name="j2" type="continuous">')
    robot = Robot.from_urdf_string(xml)
    ref = RefChain(xml)
    for q, qd, qdd in _states(robot, np.random.default_rng(4), 3):
        assert _rel_err(robot.inverse_dynamics(q, qd, qdd)[0], ref.inverse_dynamics(q, qd, qdd)) < 1e-9


@pytest.mark.parametrize(
    "old, new, message",
    [
        # l2's bracket hangs on l1 as well: two joints share a parent
        ('<parent link="bracket"/>\n    <child link="l3"/>', '<parent link="l1"/>\n    <child link="l3"/>',
         r"tree, not a serial chain: joints 'j2' and 'j3' both hang on joint 'j1'"),
        ('<joint name="j1" type="revolute">', '<joint name="j1" type="floating">',
         r"joint 'j1' type=\"floating\": pnsa models fixed-base robots"),
        ('<joint name="j1" type="revolute">', '<joint name="j1" type="planar">', r"joint 'j1' type=\"planar\": pnsa models fixed-base robots"),
        ('<parent link="l4"/>\n    <child link="end_effector"/>', '<parent link="l3"/>\n    <child link="end_effector"/>',
         r"end-effector frame 'end_effector' is carried by 'j3', so joints \['j4'\] do not move it"),
        ('<axis xyz="1 0 0"/>\n    <limit lower="-2.5"', '<axis xyz="1 0 0"/>\n    <mimic joint="j1"/>\n    <limit lower="-2.5"',
         r"joint 'j4' <mimic joint=\"j1\">: coupled joints are not modelled"),
    ],
)  # fmt: skip
def test_chains_that_are_not_serial_fixed_base_1dof_are_refused_by_name(old, new, message):
    assert old in MIXED
    with pytest.raises(ValueError, match=message):
        Robot.from_urdf_string(MIXED.replace(old, new))


def test_mimic_is_refused_from_a_file_too(tmp_path):
    f = tmp_path / "m.urdf"
    f.write_text(MIXED.replace('<axis xyz="1 0 0"/>\n    <limit lower="-2.5"', '<axis xyz="1 0 0"/>\n    <mimic joint="j1"/>\n    <limit lower="-2.5"'))
    with pytest.raises(ValueError, match=r"joint 'j4' <mimic joint=\"j1\">: coupled joints"):
        Robot.from_urdf_file(f)
