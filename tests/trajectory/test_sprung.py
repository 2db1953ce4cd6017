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


def test_stiffness_constraint_on_a_partly_sprung_robot_matches_cvxpy(setup):
    """Regression (issue 22): the Fig. 7 bounds on joint 1 while joint 2 has no spring ended in 'factor blocks
    differ from the blocks this solver was set up with' (the QP was set up with a block for every joint). The
    constrained spring must now be the QP's optimum: posed again in cvxpy (Clarabel, an interior point, not
    the active-set projection), same springs, and joint 2 still without one."""
    import cvxpy as cp

    from pnsa_cli.springs import cost as sc
    from pnsa_cli.trajectory.designs import constrained_cost

    robot, g, X = setup
    cost = _cost(robot, g, "nonlinear", SPRUNG)
    points, k_min = [0.1, 0.4, 0.8], 0.3  # the unconstrained spring's stiffness there is 0.20-0.21 Nm/rad
    con = constrained_cost(cost, points, k_min, joint=0)
    r = con.evaluate(X)
    assert np.all(r.w[:, 1] == 0.0) and np.all(r.Y[1] == 0.0)
    sg = con.spring_grid
    terms = sc.spring_cost_terms(r.q, r.u0, g.weights, sg)
    H = terms.K + sc.curvature_penalty(np.full(3, 0.2), sg)
    free = np.concatenate([np.arange(sg.n_params)[sg.block(i)] for i in (0, 2)])
    Hf = 0.5 * (H + H.T)[np.ix_(free, free)]
    from pnsa_cli.springs.qp import stiffness_constraints

    rows = stiffness_constraints(sg, [points, [], []], [k_min, 0.0, 0.0])
    Y = cp.Variable(free.size)
    problem = cp.Problem(cp.Minimize(0.5 * cp.quad_form(Y, cp.psd_wrap(Hf)) - terms.Z[free] @ Y), [rows.A[:, free] @ Y <= rows.b])
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert problem.status == cp.OPTIMAL
    # the tolerance of test_qp's Fig. 7 comparison with cvxpy: 1e-8 of the largest node value
    np.testing.assert_allclose(np.asarray(r.Y).ravel()[free], Y.value, rtol=0, atol=1e-8 * np.abs(Y.value).max())
    stiff = -sc.spring_torque(np.asarray(r.Y).ravel(), np.column_stack([points, np.zeros(3), np.zeros(3)]), sg, 1)[:, 0]
    assert np.all(stiff >= k_min * (1 - 1e-6)) and np.sum(np.abs(stiff - k_min) <= 1e-6 * k_min) >= 2  # two bounds bind (measured)
