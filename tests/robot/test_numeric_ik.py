"""Numeric IK: FK(IK(target)) = target on every example robot, poses, the limits, the nearest-to-reference
rule against an independent search over the self-motion of a redundant arm, and the failures (with why)."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot import numeric_ik as nik
from pnsa_cli.robot.model import Robot
from pnsa_cli.tolerances import ROBOT_NIK_ACCEPT_ANG, ROBOT_NIK_ACCEPT_POS

ROBOTS = Path(__file__).resolve().parents[2] / "specs" / "robots"


def robot(name: str) -> Robot:
    return Robot.from_urdf_file(ROBOTS / f"{name}.urdf")


def random_reachable(r: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A configuration within the limits and its end-effector position and rotation: a target known to be reachable."""
    q = rng.uniform(r.q_lower, r.q_upper)
    (p,), (R,) = r.frame_pose(q)
    return q, p, R


def angle_between(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(Ra.T @ Rb)))


# ----------------------------------------------------------------------------- conventions


def test_rpy_is_the_urdf_convention():
    # a URDF joint origin's rpy, as Pinocchio reads it, is the rotation rpy_to_rotation builds
    rpy = (0.3, -0.7, 1.9)
    xml = (
        '<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" '
        'iyy="1" iyz="0" izz="1"/></inertial></link><link name="end_effector"/><joint name="j" type="revolute">'
        '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
        f'</joint><joint name="t" type="fixed"><parent link="b"/><child link="end_effector"/><origin rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/></joint></robot>'
    )
    (_,), (R,) = Robot.from_urdf_string(xml).frame_pose(np.zeros(1))
    assert nik.rpy_to_rotation(rpy) == pytest.approx(R, abs=1e-15)
    assert nik.rpy_to_rotation(rpy) == pytest.approx(Rotation.from_euler("xyz", rpy).as_matrix(), abs=1e-15)


def test_quaternion_is_scalar_last():
    quat = np.array([0.1, -0.4, 0.3, 0.85])
    quat /= np.linalg.norm(quat)
    assert nik.quaternion_to_rotation(quat) == pytest.approx(Rotation.from_quat(quat).as_matrix(), abs=1e-15)
    # four-digit YAML values are normalised; a wrong norm is refused
    assert nik.quaternion_to_rotation([0, 0, 0.7071, 0.7071]) == pytest.approx(Rotation.from_euler("z", np.pi / 2).as_matrix(), abs=1e-15)
    with pytest.raises(ValueError, match="unit norm, got norm 2"):
        nik.quaternion_to_rotation([0, 0, 0, 2])


def test_pose_residual_jacobian_matches_finite_differences():
    r = robot("ur5e")
    _, p, R = random_reachable(r, np.random.default_rng(0))
    task = nik._Task(r, nik.pose_target(p + 0.05, rotation=R @ nik.rpy_to_rotation((0.2, 0.1, -0.3))), nik.reach(r))
    q = np.array([0.3, -1.2, 1.0, -0.5, 0.8, 0.2])
    r0, J, _, _ = task.eval(q)
    h = 1e-6
    fd = np.stack([(task.eval(q + h * e)[0] - task.eval(q - h * e)[0]) / (2 * h) for e in np.eye(6)], axis=1)
    assert J == pytest.approx(fd, abs=1e-7)


# ----------------------------------------------------------------------------- FK(IK(target)) = target


@pytest.mark.parametrize(
    "name, count",
    [("pendulum", 4), ("mini-cheetah-leg", 4), ("schmit2012-arm", 4), ("schmit2012-arm-wrist", 3), ("ur5e", 3), ("panda", 2)],
)
def test_position_targets_are_reached_within_the_limits(name, count):
    r = robot(name)
    rng = np.random.default_rng(10)
    for _ in range(count):
        _, p, _ = random_reachable(r, rng)
        sol = nik.solve_ik(r, nik.position_target(p))
        (p_sol,) = r.forward_kinematics(sol.q)
        assert np.linalg.norm(p_sol - p) <= ROBOT_NIK_ACCEPT_POS
        assert sol.position_error == pytest.approx(np.linalg.norm(p_sol - p), abs=1e-15)
        assert sol.orientation_error is None
        assert r.within_limits(sol.q)[0]


@pytest.mark.parametrize("name, count", [("ur5e", 3), ("panda", 2)])
def test_pose_targets_are_reached_within_the_limits(name, count):
    r = robot(name)
    rng = np.random.default_rng(11)
    for k in range(count):
        _, p, R = random_reachable(r, rng)
        quat = Rotation.from_matrix(R).as_quat()  # [x, y, z, w]
        target = nik.pose_target(p, quaternion=quat) if k % 2 == 0 else nik.pose_target(p, rpy=Rotation.from_matrix(R).as_euler("xyz"))
        sol = nik.solve_ik(r, target)
        (p_sol,), (R_sol,) = r.frame_pose(sol.q)
        assert np.linalg.norm(p_sol - p) <= ROBOT_NIK_ACCEPT_POS
        assert angle_between(R_sol, R) <= ROBOT_NIK_ACCEPT_ANG
        assert sol.orientation_error == pytest.approx(angle_between(R_sol, R), abs=1e-12)
        assert r.within_limits(sol.q)[0]


# ----------------------------------------------------------------------------- the joint limits


def test_limits_exclude_the_mirrored_knee():
    # the leg reaches every foot position with the knee bent either way; its URDF allows only q_knee in
    # [0.2, 2.8], so the one solution is the configuration that made the target, from any start
    r = robot("mini-cheetah-leg")
    rng = np.random.default_rng(12)
    for _ in range(3):
        q, p, _ = random_reachable(r, rng)
        psi = np.arctan2(-p[0], -p[2])  # direction hip -> foot, measured like the hip angle (about +y from -z)
        mirror = np.array([2 * psi - q[0], -q[1]])  # same foot, knee bent the other way, outside the limits
        assert r.forward_kinematics(mirror)[0] == pytest.approx(p, abs=1e-12)
        for start in (None, np.array([0.0, 0.2]), np.array([1.0, 2.5])):
            sol = nik.solve_ik(r, nik.position_target(p), q_ref=start)
            assert sol.q == pytest.approx(q, abs=1e-9)


def test_target_reachable_only_outside_the_limits_is_refused_with_the_distance():
    # the pendulum reaches its circle of radius 0.5 m for q in [-pi, pi]; with q in [-0.5, 0.5] the
    # nearest point of a target at q = 1.5 is the limit q = 0.5: known closest distance
    xml = re.sub(r'lower="[^"]*" upper="[^"]*"', 'lower="-0.5" upper="0.5"', (ROBOTS / "pendulum.urdf").read_text())
    r = Robot.from_urdf_string(xml)
    assert r.q_upper[0] == 0.5
    p = r.forward_kinematics(np.array([1.5]))[0]
    expect = np.linalg.norm(p - r.forward_kinematics(np.array([0.5]))[0])
    with pytest.raises(NumericsError) as err:
        nik.solve_ik(r, nik.position_target(p, name="p7"))
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith("p7 at (")
    assert "not reachable within the joint limits" in msg
    assert f"stops {expect:.3g} m from it" in msg


def test_unreachable_waypoint_names_it_and_the_distance():
    # 2.5 m from the paper arm's shoulder (reach l2 + l3 = 1.6 m): the best attempt stops 0.9 m short
    r = robot("schmit2012-arm")
    target = np.array([2.5, 0.0, 0.5])
    expected = r"^task.waypoints.3 \(p4\) at \(2.5, 0, 0.5\) m is not reachable within the joint limits: the best of 17 attempts stops 0.9 m from it$"
    with pytest.raises(NumericsError, match=expected):
        nik.solve_waypoints(r, target[None], names=["task.waypoints.3 (p4)"])


GENERATED7 = Path(__file__).resolve().parents[1] / "generated" / "regressions" / "ik-singular-matrix"


def test_a_damped_step_singular_to_rounding_does_not_refuse_a_reachable_target():
    """Issue 22 (ik-singular-matrix): on a generated 7-joint arm Levenberg-Marquardt's damping shrank below the rounding of
    J^T J (6 free joints, 3 rows) and np.linalg.solve raised 'Singular matrix', which the task stage took for a bad
    waypoint; the same damped step by least squares reaches the target, the forward kinematics of a configuration
    within the limits. A target beyond the arm's reach is still refused with the distance."""
    r = Robot.from_urdf_string((GENERATED7 / "robot.urdf").read_text(), ee_frame="end_effector")
    q1 = np.array([1.5, -0.5601002520529921, 0.0, 1.0e-10, 1.0e-05, 0.0, 0.0])
    p2 = np.array([-0.7532375947509894, -0.5254675928535992, 0.36946532806797916])
    sol = nik.solve_ik(r, nik.position_target(p2, "p2"), q1)
    assert sol.position_error <= ROBOT_NIK_ACCEPT_POS
    assert np.linalg.norm(r.forward_kinematics(sol.q)[0] - p2) <= ROBOT_NIK_ACCEPT_POS + 1e-12
    assert np.all((sol.q >= r.q_lower) & (sol.q <= r.q_upper))
    with pytest.raises(NumericsError, match=r"^far at \(.*\) m is not reachable within the joint limits: the best of \d+ attempts stops"):
        nik.solve_ik(r, nik.position_target(p2 + np.array([0.0, 0.0, 10.0]), "far"), q1)


def test_planar_leg_off_its_plane_says_it_moves_in_two_directions():
    r = robot("mini-cheetah-leg")
    _, p, _ = random_reachable(r, np.random.default_rng(13))
    with pytest.raises(NumericsError, match=r"stops 0.05 m from it \(the end effector moves in only 2 independent directions\)"):
        nik.solve_ik(r, nik.position_target(p + np.array([0.0, 0.05, 0.0])))


def test_unreachable_pose_reports_distance_and_angle():
    r = robot("ur5e")
    _, p, R = random_reachable(r, np.random.default_rng(14))
    with pytest.raises(NumericsError, match=r"not reachable within the joint limits: .* m from it and .* rad from its orientation$"):
        nik.solve_ik(r, nik.pose_target(p * 3.0, rotation=R))


def test_pose_a_three_joint_arm_cannot_take_is_refused_with_why():
    r = robot("schmit2012-arm")
    with pytest.raises(NumericsError, match=r"p2: the position \(0.6, 0.8, 0.4\) m is reachable, but not in this orientation: "
                                            r"the end effector has only 3 independent motions \(3 joints\).* is 1.\d+ rad from the "
                                            r"one asked: give that orientation, or a position target"):
        nik.solve_waypoints(r, [nik.position_target([0.3, 0.1, 0.2], "p1"), nik.pose_target([0.6, 0.8, 0.4], rpy=(0, 0, 0), name="p2")])
    # a 4-joint arm whose pitch axes are parallel cannot orient freely either
    with pytest.raises(NumericsError, match=r"only 4 independent motions"):
        nik.solve_ik(robot("schmit2012-arm-wrist"), nik.pose_target([1.0, 0.2, 0.6], rpy=(0, 0, 0)))


@pytest.mark.parametrize("name", ["schmit2012-arm", "schmit2012-arm-wrist", "mini-cheetah-leg"])
def test_a_pose_the_joints_can_give_is_reached_on_a_robot_with_fewer_than_6_motions(name):
    """Regression (issue 22: a SCARA could not take a reachable tool yaw): the pose of an in-limit configuration,
    which the robot can hold by construction, is solved to the acceptance tolerances in position and orientation."""
    r = robot(name)
    for seed in (21, 22, 23):
        q, p, R = random_reachable(r, np.random.default_rng(seed))
        sol = nik.solve_ik(r, nik.pose_target(p, rotation=R))
        p_got, R_got = r.frame_pose(sol.q)
        assert np.linalg.norm(p_got[0] - p) <= ROBOT_NIK_ACCEPT_POS
        assert angle_between(R, R_got[0]) <= ROBOT_NIK_ACCEPT_ANG


# ----------------------------------------------------------------------------- the nearest-to-reference rule


def _wrist_arm_solutions(r: Robot, p: np.ndarray, phi: float) -> list[np.ndarray]:
    """Every configuration of the paper arm + wrist with the tip at p and absolute tool pitch phi
    (q2 + q3 + q4 = phi), from the planar two-link closed form: an independent parameterisation of the
    one-dimensional solution set of a position target."""
    l1, l2, l3, l4 = 0.5, 0.8, 0.8, 0.15
    out = []
    for yaw in (np.arctan2(p[1], p[0]), np.arctan2(p[1], p[0]) + np.pi):
        rho = np.hypot(p[0], p[1]) * (1 if np.cos(yaw - np.arctan2(p[1], p[0])) > 0 else -1)
        x, z = rho - l4 * np.cos(phi), p[2] - l1 - l4 * np.sin(phi)
        c3 = (x * x + z * z - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        if abs(c3) > 1:
            continue
        for q3 in (np.arccos(c3), -np.arccos(c3)):
            q2 = np.arctan2(z, x) - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
            for turn in (-2 * np.pi, 0.0, 2 * np.pi):
                q = np.array([np.arctan2(np.sin(yaw), np.cos(yaw)) + turn, q2, q3, phi - q2 - q3])
                q[1:] = (q[1:] + np.pi) % (2 * np.pi) - np.pi
                if r.within_limits(q)[0]:
                    out.append(q)
    return out


def test_redundant_arm_takes_the_nearest_solution_to_the_reference():
    r = robot("schmit2012-arm-wrist")
    rng = np.random.default_rng(15)
    checked = 0
    while checked < 2:
        q_true, p, _ = random_reachable(r, rng)
        q_ref = np.clip(q_true + rng.uniform(-0.6, 0.6, 4), r.q_lower, r.q_upper)
        sol = nik.solve_ik(r, nik.position_target(p), q_ref=q_ref)
        if np.any(np.isclose(sol.q, r.q_lower) | np.isclose(sol.q, r.q_upper)):
            continue  # a joint held on a bound: the 1-D search below would have to find a kink; take another
        checked += 1

        # brute force over the tool pitch, then a 1-D minimisation around the best sample
        def dist(phi, p=p, q_ref=q_ref):
            sols = _wrist_arm_solutions(r, p, phi)
            return min((np.linalg.norm(s - q_ref) for s in sols), default=np.inf)

        grid = np.linspace(-np.pi, np.pi, 721)
        d = np.array([dist(phi) for phi in grid])
        k = int(np.argmin(d))
        best = minimize_scalar(dist, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 720)]), method="bounded", options={"xatol": 1e-12})
        assert np.linalg.norm(sol.q - q_ref) == pytest.approx(best.fun, abs=1e-9)
        assert np.linalg.norm(r.forward_kinematics(sol.q)[0] - p) <= ROBOT_NIK_ACCEPT_POS


def test_redundant_solution_is_stationary_on_the_solution_set():
    # first-order condition of min |q - q_ref| s.t. FK(q) = p: q - q_ref has no component in J's null space
    r = robot("panda")
    rng = np.random.default_rng(16)
    q_true, p, R = random_reachable(r, rng)
    q_ref = np.clip(q_true + rng.uniform(-0.3, 0.3, 7), r.q_lower, r.q_upper)
    for target in (nik.position_target(p), nik.pose_target(p, rotation=R)):
        sol = nik.solve_ik(r, target, q_ref=q_ref)
        free = ~(np.isclose(sol.q, r.q_lower, atol=1e-12) | np.isclose(sol.q, r.q_upper, atol=1e-12))
        J = nik._Task(r, target, nik.reach(r)).eval(sol.q)[1][:, free]
        _, s, Vt = np.linalg.svd(J)
        null = Vt[int(np.sum(s > 1e-9 * s[0])) :]
        assert null.shape[0] >= 1
        assert np.linalg.norm(null @ (sol.q - q_ref)[free]) < 1e-8
        # and it is nearer than the configuration that made the target
        assert np.linalg.norm(sol.q - q_ref) <= np.linalg.norm(q_true - q_ref) + 1e-12


def test_whole_turns_go_to_the_reference():
    # UR5e joints span +-2 pi: q and q - 2 pi on a wrist are the same pose; the one nearer the reference wins
    r = robot("ur5e")
    q = np.array([0.4, -1.1, 1.3, -0.9, 1.2, 5.5])
    (p,), (R,) = r.frame_pose(q)
    sol = nik.solve_ik(r, nik.pose_target(p, rotation=R), q_ref=q + 0.05)
    assert sol.q == pytest.approx(q, abs=1e-9)
    sol = nik.solve_ik(r, nik.pose_target(p, rotation=R), q_ref=q - np.array([0, 0, 0, 0, 0, 2 * np.pi]) + 0.05)
    assert sol.q == pytest.approx(q - np.array([0, 0, 0, 0, 0, 2 * np.pi]), abs=1e-9)


def test_waypoint_sequence_follows_a_path_without_jumps():
    # 2.2 cm steps along a line: each solution nearest the previous, so the joints move by little
    # (another of the arm's solutions for the same point is typically 1-3 rad away)
    r = robot("panda")
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    p0 = r.forward_kinematics(q0)[0]
    path = p0 + np.outer(np.linspace(0.0, 0.1, 6), [0.0, 1.0, -0.5])
    Q = nik.solve_waypoints(r, path, q_init=q0)
    assert Q.shape == (6, 7)
    assert Q[0] == pytest.approx(q0, abs=1e-9)  # the initial guess itself reaches the first waypoint
    assert np.max(np.linalg.norm(np.diff(Q, axis=0), axis=1)) < 0.1
    assert np.max(np.linalg.norm(r.forward_kinematics(Q) - path, axis=1)) <= ROBOT_NIK_ACCEPT_POS


def test_bad_inputs_raise_value_errors():
    r = robot("pendulum")
    with pytest.raises(ValueError, match="initial guess must be 1 finite joint values"):
        nik.solve_waypoints(r, np.zeros((1, 3)), q_init=np.zeros(2))
    with pytest.raises(ValueError, match=r"shape \(W, 3\)"):
        nik.solve_waypoints(r, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="exactly one of quaternion, rpy or rotation"):
        nik.pose_target([0, 0, 0], quaternion=[0, 0, 0, 1], rpy=[0, 0, 0])
