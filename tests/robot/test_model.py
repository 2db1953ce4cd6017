"""Inverse dynamics (12) of the URDF arm checked against independent computations.

Expected numbers come from (a) the closed-form static gravity torque of the Fig. 2 arm,
(b) Euler-Lagrange equations assembled from Pinocchio's kinetic/potential energy (an algorithm
independent of RNEA) by finite differences, (c) central differences of RNEA for its derivatives.
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.robot.arm_urdf import ArmParameters, schmit_arm_urdf
from pnsa_cli.robot.model import Robot

G = 9.81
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
    q_lower=(-np.pi, -np.pi / 2, -np.pi),
    q_upper=(np.pi, np.pi / 2, 0.2),
)


@pytest.fixture(scope="module")
def robot():
    return Robot.from_urdf_string(schmit_arm_urdf(P))


def test_gravity_model_is_minus_z(robot):
    # Pinocchio default gravity; the brief requires gravity along -z
    assert np.allclose(robot.model.gravity.linear, [0.0, 0.0, -G], atol=1e-2)


angles = st.floats(-np.pi, np.pi, allow_nan=False)


@settings(max_examples=25, deadline=None)
@given(angles, angles, angles)
def test_static_torque_matches_closed_form_gravity(q1, q2, q3):
    # holding torques of the Fig. 2 arm at rest (lift angles positive):
    # u3 = m3 g h3 cos(q2+q3), u2 = m2 g h2 cos q2 + m3 g (l2 cos q2 + h3 cos(q2+q3)), u1 = 0
    r = Robot.from_urdf_string(schmit_arm_urdf(P))
    g = float(-r.model.gravity.linear[2])
    q = np.array([q1, q2, q3])
    u = r.inverse_dynamics(q, np.zeros(3), np.zeros(3))[0]
    u3 = P.m3 * g * P.h3 * np.cos(q2 + q3)
    u2 = P.m2 * g * P.h2 * np.cos(q2) + P.m3 * g * (P.l2 * np.cos(q2) + P.h3 * np.cos(q2 + q3))
    assert u == pytest.approx([0.0, u2, u3], abs=1e-10)


def _energies(r, q, v):
    T = pin.computeKineticEnergy(r.model, r.data, q, v)
    V = pin.computePotentialEnergy(r.model, r.data, q)
    return T, V


def test_rnea_matches_euler_lagrange_from_energies(robot):
    # u = M qdd + (dM/dt) qd - dT/dq + dV/dq, every term from energy functions by finite differences
    rng = np.random.default_rng(0)
    n = 3
    h = 1e-5
    for _ in range(5):
        q, v, a = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)

        def mass(qq):
            # T is exactly quadratic in v: M_ij = T(e_i + e_j) - T(e_i) - T(e_j)
            E = np.eye(n)
            t = [_energies(robot, qq, E[i])[0] for i in range(n)]
            M = np.empty((n, n))
            for i in range(n):
                for j in range(n):
                    M[i, j] = _energies(robot, qq, E[i] + E[j])[0] - t[i] - t[j]
            return M

        M = mass(q)
        dMdt = sum((mass(q + h * e) - mass(q - h * e)) / (2 * h) * v[k] for k, e in enumerate(np.eye(n)))
        dT = np.array(
            [(_energies(robot, q + h * e, v)[0] - _energies(robot, q - h * e, v)[0]) / (2 * h) for e in np.eye(n)]
        )
        dV = np.array(
            [(_energies(robot, q + h * e, v)[1] - _energies(robot, q - h * e, v)[1]) / (2 * h) for e in np.eye(n)]
        )
        u_el = M @ a + dMdt @ v - dT + dV
        u = robot.inverse_dynamics(q, v, a)[0]
        assert u == pytest.approx(u_el, rel=1e-6, abs=1e-7)


def test_rnea_derivatives_match_central_differences(robot):
    rng = np.random.default_rng(1)
    S = 6
    q, v, a = rng.uniform(-2, 2, (S, 3)), rng.uniform(-2, 2, (S, 3)), rng.uniform(-3, 3, (S, 3))
    d = robot.inverse_dynamics_derivatives(q, v, a)
    assert d.u0 == pytest.approx(robot.inverse_dynamics(q, v, a), abs=1e-12)
    h = 1e-6
    for arg, D in ((0, d.du0_dq), (1, d.du0_dqd), (2, d.du0_dqdd)):
        for j in range(3):
            e = np.zeros((S, 3))
            e[:, j] = h
            xs_p = [q, v, a]
            xs_m = [q, v, a]
            xs_p = [x + e if k == arg else x for k, x in enumerate(xs_p)]
            xs_m = [x - e if k == arg else x for k, x in enumerate(xs_m)]
            fd = (robot.inverse_dynamics(*xs_p) - robot.inverse_dynamics(*xs_m)) / (2 * h)
            assert D[:, :, j] == pytest.approx(fd, rel=1e-6, abs=1e-7)
    # the qdd derivative is the symmetric mass matrix A(q) of (1)
    assert np.allclose(d.du0_dqdd, np.transpose(d.du0_dqdd, (0, 2, 1)))
    # without the torque: the same derivatives (every sample its own copy, not a view of Pinocchio's data)
    bare = robot.inverse_dynamics_derivatives(q, v, a, torque=False)
    assert bare.u0 is None
    for got, want in ((bare.du0_dq, d.du0_dq), (bare.du0_dqd, d.du0_dqd), (bare.du0_dqdd, d.du0_dqdd)):
        np.testing.assert_array_equal(got, want)
    assert np.abs(d.du0_dq[0] - d.du0_dq[1]).max() > 1e-3
    assert np.all(np.linalg.eigvalsh(d.du0_dqdd) > 0)


def test_regressor_reproduces_rnea(robot):
    rng = np.random.default_rng(2)
    q, v, a = rng.uniform(-2, 2, (4, 3)), rng.uniform(-2, 2, (4, 3)), rng.uniform(-3, 3, (4, 3))
    Y = robot.torque_regressor(q, v, a)
    pi = robot.dynamic_parameters()
    assert Y.shape == (4, 3, 30)
    assert np.einsum("sij,j->si", Y, pi) == pytest.approx(robot.inverse_dynamics(q, v, a), abs=1e-10)
    # body 2's mass is the second body's first dynamic parameter
    assert pi[10] == pytest.approx(P.m2)


def test_forward_kinematics_closed_form(robot):
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, (10, 3))
    rho = P.l2 * np.cos(q[:, 1]) + P.l3 * np.cos(q[:, 1] + q[:, 2])
    expect = np.stack(
        [
            np.cos(q[:, 0]) * rho,
            np.sin(q[:, 0]) * rho,
            P.l1 + P.l2 * np.sin(q[:, 1]) + P.l3 * np.sin(q[:, 1] + q[:, 2]),
        ],
        axis=1,
    )
    assert robot.forward_kinematics(q) == pytest.approx(expect, abs=1e-12)


def test_position_jacobian_matches_fd(robot):
    q = np.array([0.3, 0.4, -1.1])
    J = robot.position_jacobian(q)
    h = 1e-6
    fd = np.stack(
        [
            (robot.forward_kinematics(q + h * e)[0] - robot.forward_kinematics(q - h * e)[0]) / (2 * h)
            for e in np.eye(3)
        ],
        axis=1,
    )
    assert J == pytest.approx(fd, abs=1e-8)


def test_limits_read_from_urdf(robot):
    assert robot.q_lower == pytest.approx(P.q_lower)
    assert robot.q_upper == pytest.approx(P.q_upper)
    assert robot.within_limits(np.array([[0, 0, 0], [0, 2.0, 0]])).tolist() == [True, False]


def test_bad_urdf_gives_clear_error(tmp_path):
    with pytest.raises(ValueError, match="not well-formed XML"):
        Robot.from_urdf_string("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ValueError, match="does not exist"):
        Robot.from_urdf_file(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("not xml at all")
    with pytest.raises(ValueError, match="not well-formed XML"):
        Robot.from_urdf_file(bad)
    with pytest.raises(ValueError, match="no frame named"):
        Robot.from_urdf_string(schmit_arm_urdf(P), ee_frame="gripper")


def test_bad_grid_shapes_raise(robot):
    with pytest.raises(ValueError, match="shape"):
        robot.inverse_dynamics(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="NaN"):
        robot.inverse_dynamics(np.array([np.nan, 0, 0]), np.zeros(3), np.zeros(3))


def test_arm_parameters_checked():
    from dataclasses import replace

    with pytest.raises(ValueError, match="outside its link"):
        schmit_arm_urdf(replace(P, h2=0.9))
    with pytest.raises(ValueError, match="positive"):
        schmit_arm_urdf(replace(P, m3=-1.0))
