"""The joule objective's robot (issue 25): joint torques weighted per joint (Robot.scaled) with the rotors' reflected
inertia in the dynamics (Robot.with_armature). Its cost's gradient and Newton Hessian must still be exact (against
central differences), and a fixed trajectory's springs must not depend on the weights (each joint's term of (60),
penalty included, is only multiplied by its weight)."""

import numpy as np
import pytest

from pnsa_cli.trajectory.cost import SpringOptions, TrajectoryCost
from tests.trajectory.conftest import arm_problem

SCALE = np.array([2.0, 0.5, 1.3])
ARMATURE = np.array([0.05, 0.1, 0.02])


@pytest.fixture(scope="module")
def setup():
    p = arm_problem(seed=7)
    return p.robot, p.grid, p.X


def _cost(robot, g):
    return TrajectoryCost(robot, g, SpringOptions(robot.q_lower, robot.q_upper, 6, kind="nonlinear", lam=np.full(3, 0.2)))


def test_scaled_gradient_and_hessian_match_central_differences(setup):
    robot, g, X = setup
    cost = _cost(robot.with_armature(ARMATURE).scaled(SCALE), g)
    grad, H = cost.evaluate(X).grad, cost.hessian(X)
    h = 1e-6
    for e in np.random.default_rng(2).standard_normal((3, X.size)):
        e /= np.linalg.norm(e)
        fd = (cost.evaluate(X + h * e, False).C - cost.evaluate(X - h * e, False).C) / (2 * h)
        assert grad @ e == pytest.approx(fd, rel=1e-5, abs=1e-7)
        fd_g = (cost.evaluate(X + h * e).grad - cost.evaluate(X - h * e).grad) / (2 * h)
        # the tolerance of test_sprung's unscaled check: the Hessian's own q-differences are forward, 2e-4 relative
        np.testing.assert_allclose(H @ e, fd_g, rtol=2e-4, atol=2e-5 * np.abs(fd_g).max())


def test_a_fixed_trajectorys_springs_do_not_depend_on_the_weights(setup):
    robot, g, X = setup
    plain = _cost(robot.with_armature(ARMATURE), g).evaluate(X, False)
    weighted = _cost(robot.with_armature(ARMATURE).scaled(SCALE), g).evaluate(X, False)
    np.testing.assert_allclose(weighted.Y / SCALE[:, None], plain.Y, rtol=1e-9, atol=1e-12 * np.abs(plain.Y).max())
    np.testing.assert_allclose(weighted.u / SCALE, plain.u, rtol=1e-9, atol=1e-12 * np.abs(plain.u).max())
    # (11) of the weighted robot is the weighted sum of the joints' shares
    assert weighted.C11 == pytest.approx(0.5 * float(g.weights @ ((SCALE * plain.u) ** 2).sum(axis=1)), rel=1e-12)
    # the armature is n^2 J_m qdd on each joint's own torque
    bare = _cost(robot, g).evaluate(X, False)
    np.testing.assert_allclose(plain.u0 - bare.u0, ARMATURE * plain.qdd, rtol=1e-9, atol=1e-12)
