"""Springs on chosen joints (issue 14): an unsprung joint has w = 0 and leaves the other springs as they are.

The cost (11) is a sum over joints and spring i sees only q_i, so leaving out joint 2's spring must give
exactly the all-springs design on joints 1 and 3, joint 2's u = u0, and a gradient and Hessian that
still agree with finite differences (paper arm, N_t = 20).
"""

import numpy as np
import pytest

from pnsa_cli.trajectory.cost import SpringOptions, TrajectoryCost
from tests.trajectory.conftest import arm_problem

SPRUNG = (True, False, True)


@pytest.fixture(scope="module")
def setup():
    p = arm_problem(seed=11)
    return p.robot, p.grid, p.X


def _cost(robot, g, kind, sprung):
    lam = np.full(3, 0.2) if kind == "nonlinear" else None
    return TrajectoryCost(robot, g, SpringOptions(robot.q_lower, robot.q_upper, 6, kind=kind, lam=lam, sprung=sprung))


@pytest.mark.parametrize("kind", ["nonlinear", "linear"])
def test_unsprung_joint_has_no_spring_and_the_others_are_unchanged(setup, kind):
    robot, g, X = setup
    part = _cost(robot, g, kind, SPRUNG).evaluate(X)
    full = _cost(robot, g, kind, None).evaluate(X)
    assert np.all(part.w[:, 1] == 0.0) and np.all(part.Y[1] == 0.0)
    np.testing.assert_array_equal(part.u[:, 1], part.u0[:, 1])
    np.testing.assert_array_equal(part.u0, full.u0)  # the trajectory's dynamics do not depend on the springs
    np.testing.assert_allclose(part.w[:, [0, 2]], full.w[:, [0, 2]], rtol=1e-10, atol=1e-12)
    # (11) by hand: joint 2 contributes 1/2 int u0_2^2, the others what the all-springs design gives them
    w = g.weights
    expected = full.C11 - 0.5 * w @ full.u[:, 1] ** 2 + 0.5 * w @ full.u0[:, 1] ** 2
    assert part.C11 == pytest.approx(expected, rel=1e-12)


def test_gradient_and_hessian_with_an_unsprung_joint_match_differences(setup):
    robot, g, X = setup
    cost = _cost(robot, g, "nonlinear", SPRUNG)
    grad = cost.evaluate(X).grad
    h = 1e-6
    rng = np.random.default_rng(3)
    for e in rng.standard_normal((4, X.size)):
        e /= np.linalg.norm(e)
        fd = (cost.evaluate(X + h * e, False).C - cost.evaluate(X - h * e, False).C) / (2 * h)
        assert grad @ e == pytest.approx(fd, rel=1e-5, abs=1e-7)
        H = cost.hessian(X)
        fd_g = (cost.evaluate(X + h * e).grad - cost.evaluate(X - h * e).grad) / (2 * h)
        np.testing.assert_allclose(H @ e, fd_g, rtol=2e-4, atol=2e-5 * np.abs(fd_g).max())
