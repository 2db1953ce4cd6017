"""C*(X) (45)/(62) and its exact envelope-theorem gradient, on the paper arm at reduced resolution (N_t = 20)."""

import numpy as np
import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs import cost as sc
from pnsa_cli.trajectory.cost import SpringOptions, TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.paper_example import table1_windows
from tests.trajectory.conftest import arm_problem


@pytest.fixture(scope="module")
def setup():
    # a smooth admissible perturbation of the initial trajectory (keeps the windows and the ranges)
    p = arm_problem(seed=7)
    return p.robot, p.grid, p.X0, p.par, p.X


def _options(robot, kind, lam=0.2):
    return SpringOptions(
        robot.q_lower, robot.q_upper, 6, kind=kind, lam=np.full(3, lam) if kind == "nonlinear" else None
    )


def _central_fd(cost, X, h=1e-6):
    return np.array(
        [(cost.evaluate(X + h * e, False).C - cost.evaluate(X - h * e, False).C) / (2 * h) for e in np.eye(X.size)]
    )


@pytest.mark.parametrize("kind", ["none", "nonlinear", "linear"])
def test_exact_gradient_matches_central_differences(setup, kind):
    robot, g, _, _, X = setup
    cost = TrajectoryCost(robot, g, None if kind == "none" else _options(robot, kind))
    grad = cost.evaluate(X).grad
    fd = _central_fd(cost, X)
    rel = np.abs(grad - fd).max() / np.abs(fd).max()
    assert rel < 1e-5, rel  # measured ~1e-9


def test_gradient_with_zero_curvature_weight(setup):
    robot, g, _, _, X = setup
    # lambda = 0 needs samples in every spring interval: ranges just around the trajectory
    cost = TrajectoryCost(
        robot,
        g,
        SpringOptions(np.array([-3.2, 0.3, -2.8]), np.array([2.6, 1.6, -1.0]), 4, "nonlinear", lam=np.zeros(3)),
    )
    grad = cost.evaluate(X).grad
    fd = _central_fd(cost, X)
    assert np.abs(grad - fd).max() / np.abs(fd).max() < 1e-5


def test_cost_is_quadrature_of_11_and_matches_springs_cstar(setup):
    robot, g, _, _, X = setup
    cost = TrajectoryCost(robot, g, _options(robot, "nonlinear"))
    r = cost.evaluate(X)
    # C11 = 1/2 sum_k w_k ||u_k||^2 and u = u0 - w (13)
    assert r.C11 == pytest.approx(0.5 * np.sum(r.weights[:, None] * r.u**2), rel=1e-13)
    # springs package's C* = C0 - 1/2 Z^T (K+G)^-1 Z (62), computed there independently by QR
    terms = sc.spring_cost_terms(r.q, r.u0, r.weights, cost.spring_grid)
    G = sc.curvature_penalty(np.full(3, 0.2), cost.spring_grid)
    cstar = terms.C0 - 0.5 * terms.Z @ np.linalg.solve(terms.K + G, terms.Z)
    assert r.C == pytest.approx(cstar, rel=1e-9)
    # springs lower the cost: C*(X) <= C0(X); the curvature penalty is non-negative
    assert r.C < r.C0 and r.C >= r.C11 - 1e-12


def test_optimal_spring_beats_perturbed_springs(setup):
    # Y* minimises C(X, Y): any other Y costs more (checks the envelope-theorem premise)
    robot, g, _, _, X = setup
    cost = TrajectoryCost(robot, g, _options(robot, "nonlinear"))
    r = cost.evaluate(X)
    terms = sc.spring_cost_terms(r.q, r.u0, r.weights, cost.spring_grid)
    rng = np.random.default_rng(3)
    for _ in range(5):
        Yp = r.Y.ravel() + 0.05 * rng.standard_normal(r.Y.size)
        c_act, pen = sc.evaluate_cost(terms, Yp, np.full(3, 0.2))
        assert c_act + pen > r.C


def test_quadrature_resolution_changes_cost_little(setup):
    # TRAJ_GAUSS_POINTS = 4 is enough: 4 vs 8 Gauss points per interval agree to < 1e-4 relative (measured 2e-6)
    robot, _, _, _, _ = setup
    W = table1_windows(robot)
    Cs = []
    for ng in (4, 8):
        g = time_grid(20.0, 20, ng)
        par = parameterize(3, g, W)
        z = par.z_of(initial_trajectory(W, g)) + 0.05 * np.random.default_rng(7).standard_normal(par.n_free)
        Cs.append(TrajectoryCost(robot, g, _options(robot, "nonlinear")).evaluate(par.X_of(z), False).C)
    assert Cs[0] == pytest.approx(Cs[1], rel=1e-4)


def test_report_grid_agrees_with_optimisation_grid(setup):
    robot, g, X0, _, _ = setup
    cost = TrajectoryCost(robot, g, None)
    fine = cost.report(X0)
    coarse = cost.evaluate(X0, False)
    assert fine.C11 == pytest.approx(coarse.C11, rel=1e-4)
    assert fine.mean_abs_u == pytest.approx(coarse.mean_abs_u, rel=5e-3)


def test_leaving_the_spring_range_is_a_numerics_error(setup):
    robot, g, X0, _, _ = setup
    narrow = SpringOptions(np.array([-1.0, 0.0, -3.0]), np.array([1.0, 1.0, 0.0]), 4, "nonlinear", lam=np.full(3, 0.2))
    with pytest.raises(NumericsError, match="joint 1 leaves its spring range"):
        TrajectoryCost(robot, g, narrow).evaluate(X0)


def test_linear_design_is_affine_and_is_the_large_lambda_limit(setup):
    robot, g, _, _, X = setup
    lin = TrajectoryCost(robot, g, _options(robot, "linear")).evaluate(X, False)
    big = TrajectoryCost(robot, g, _options(robot, "nonlinear", lam=1e6)).evaluate(X, False)
    # affine: second differences of node values vanish and node slopes are equal
    y = lin.Y
    assert np.abs(np.diff(y[:, 0::2], 2, axis=1)).max() < 1e-10
    assert np.abs(np.diff(y[:, 1::2], axis=1)).max() < 1e-10
    assert big.C11 == pytest.approx(lin.C11, rel=1e-3)
    # the affine fit is admissible for the penalised problem with zero penalty, so min C(lambda) <= C(affine)
    assert big.C <= lin.C11 + 1e-9


_ROBOTS = {
    "arm": "specs/robots/schmit2012-arm.urdf",  # 3 revolute
    "panda": "specs/robots/panda.urdf",  # 7 revolute, unaligned axes
    "mixed4": "tests/robot/data/mixed4.urdf",  # revolute, prismatic and continuous joints
}


@pytest.mark.parametrize("name", sorted(_ROBOTS))
def test_rnea_lagrangian_hessian_matches_second_differences_of_rnea(name):
    """The per-sample Hessian of λ^T u0 (its (qd, qd) block from Christoffel symbols of ∂A/∂q) against
    central second differences of λ^T pin.rnea itself, over (q, qd, qdd) together."""
    from pathlib import Path

    from pnsa_cli.robot.model import Robot
    from pnsa_cli.trajectory.cost import rnea_lagrangian_hessian

    robot = Robot.from_urdf_file(Path(__file__).resolve().parents[2] / _ROBOTS[name])
    n, S = robot.n, 3
    rng = np.random.default_rng(5)
    q = rng.uniform(-1, 1, (S, n))
    qd, qdd, lam = rng.uniform(-2, 2, (3, S, n))
    H = rnea_lagrangian_hessian(robot, q, qd, qdd, lam)
    h, N = 1e-4, 3 * n
    for s in range(S):
        x0 = np.concatenate([q[s], qd[s], qdd[s]])

        def f(x, s=s):
            return lam[s] @ robot.inverse_dynamics(x[None, :n], x[None, n : 2 * n], x[None, 2 * n :])[0]

        ref = np.empty((N, N))
        E = np.eye(N) * h
        for i in range(N):
            for j in range(i, N):
                ref[i, j] = ref[j, i] = (f(x0 + E[i] + E[j]) - f(x0 + E[i] - E[j]) - f(x0 - E[i] + E[j]) + f(x0 - E[i] - E[j])) / (4 * h * h)
        scale = np.abs(ref).max()
        # measured 2e-8 to 9e-8 (forward differences in q, step 1e-7; the second differences' own error)
        assert np.abs(H[s] - ref).max() < 1e-5 * scale, (name, s, np.abs(H[s] - ref).max() / scale)
        # the (qd, qd) block is not zero: the Christoffel term is exercised
        assert np.abs(ref[n : 2 * n, n : 2 * n]).max() > 1e-2 * scale


@pytest.mark.parametrize("hair", [0.0, 1e-8])
@pytest.mark.parametrize("kind", ["nonlinear", "linear"])
def test_hessian_of_a_design_whose_sprung_joint_rests(setup, kind, hair):
    """Issue 22 (sprung-joint-moved-by-a-hair): a sprung joint the trajectory holds (or moves by 1e-8 rad) leaves the
    inner spring problem's Ccc = T^T (K + G) T singular to rounding (its spring's slope); the Hessian eliminates only
    what the springs determine (a minimum-norm solve) and is finite and symmetric, with no LinAlgError or
    ill-conditioning warning (scipy's solve raised or warned there)."""
    import warnings

    from pnsa_cli.trajectory.hermite_traj import node_vector, split_X

    robot, g, _, _, X = setup
    x = split_X(X, 3, g).copy()
    still = 0.5 * (robot.q_lower[1] + robot.q_upper[1])
    q_nodes, v_nodes = x[:, 0::2].T.copy(), x[:, 1::2].T / g.dt
    q_nodes[:, 1] = still + hair * np.sin(2 * np.pi * g.t_nodes / g.T)
    v_nodes[:, 1] = hair * 2 * np.pi / g.T * np.cos(2 * np.pi * g.t_nodes / g.T)
    Xr = node_vector(q_nodes, v_nodes, g.dt)
    cost = TrajectoryCost(robot, g, _options(robot, kind))
    r = cost.evaluate(Xr)
    assert np.all(np.isfinite(r.w)) and np.ptp(r.w[:, 1]) <= 1e-9 * np.abs(r.w[:, 1]).max()  # the constant spring
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        H = cost.hessian(Xr)
    assert np.all(np.isfinite(H))
    np.testing.assert_array_equal(H, H.T)
