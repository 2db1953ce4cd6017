"""The Newton SQP of the outer problem (Section 4.4) held to independent references, at reduced resolution (N_t = 20).

* its Hessian d²C*/dX² against central differences of the exact envelope-theorem gradient (which
  tests/trajectory/test_cost.py holds to differences of C* itself), for every design, with active stiffness
  constraints too; the Gauss-Newton part alone is far off (large residuals), so the test can fail;
* its QP subproblem against cvxpy/Clarabel on random strictly convex QPs with active rows;
* its optima against the old SLSQP path (method="slsqp") from the same starts, and Table 2's multi-start bests.
"""

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg

from pnsa_cli.trajectory import blas
from pnsa_cli.trajectory.cost import SpringOptions, TrajectoryCost
from pnsa_cli.trajectory.designs import compare_designs, constrained_cost
from pnsa_cli.trajectory.optimize import optimize_trajectory, trajectory_constraints
from pnsa_cli.trajectory.sqp import active_set_qp, newton_sqp
from tests.trajectory.conftest import arm_problem


@pytest.fixture(scope="module")
def setup():
    p = arm_problem(seed=3)
    return p.robot, p.windows, p.grid, p.X0, p.par, p.X


def _cost(robot, g, W, kind):
    if kind == "none":
        return TrajectoryCost(robot, g, None)
    opts = SpringOptions(robot.q_lower, robot.q_upper, 6, kind="nonlinear" if kind == "constrained" else kind,
                         lam=np.full(3, 0.2) if kind != "linear" else None)  # fmt: skip
    cost = TrajectoryCost(robot, g, opts)
    if kind == "constrained":  # Fig. 7's bounds on spring 1 at p1-p4, high enough that they are active
        cost = constrained_cost(cost, [w.q_bar[0] for w in W[:4]], k_min=2.0, joint=0)
    return cost


@pytest.mark.parametrize("kind", ["none", "linear", "nonlinear", "constrained"])
def test_hessian_matches_central_differences_of_the_gradient(setup, kind):
    robot, W, g, _, par, X = setup
    cost = _cost(robot, g, W, kind)
    E = par.E
    H = E.T @ cost.hessian(X) @ E
    if kind == "constrained":
        _, active = cost._last_inner
        assert active.sum() >= 2  # the null-space branch of the Schur complement is exercised
    h = 1e-6
    fd = np.column_stack([E.T @ (cost.evaluate(X + h * E[:, k]).grad - cost.evaluate(X - h * E[:, k]).grad) / (2 * h)
                          for k in range(par.n_free)])  # fmt: skip
    fd = 0.5 * (fd + fd.T)
    rel = np.abs(H - fd).max() / np.abs(fd).max()
    assert rel < 1e-5, rel  # measured ~1e-8 (forward-difference RNEA second derivatives)
    gn = E.T @ cost.hessian(X, kind="gauss-newton") @ E
    assert np.abs(gn - fd).max() / np.abs(fd).max() > 1e-2  # the residual terms matter: the check above has teeth


@pytest.mark.parametrize("seed", range(4))
def test_active_set_qp_matches_an_interior_point_solver(seed):
    rng = np.random.default_rng(seed)
    n, m = 12, 30
    M = rng.standard_normal((n, n))
    B = M @ M.T + 0.1 * np.eye(n)
    g = 3.0 * rng.standard_normal(n)
    A = rng.standard_normal((m, n))
    s = np.abs(rng.standard_normal(m)) * (rng.random(m) < 0.7)  # some rows active at d = 0 (s = 0)
    d, W, pred = active_set_qp(scipy.linalg.cholesky(B), g, A, s, [])
    x = cp.Variable(n)
    prob = cp.Problem(cp.Minimize(g @ x + 0.5 * cp.quad_form(x, B)), [A @ x + s >= 0])
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert np.min(A @ d + s) >= -1e-10  # every iterate feasible (to the rounding of the working-set solve)
    assert len(W) >= 1  # rows bind, else this is an unconstrained test
    assert -pred == pytest.approx(prob.value, rel=1e-8, abs=1e-10)
    assert np.abs(d - x.value).max() <= 1e-6 * max(1.0, np.abs(x.value).max())


@pytest.mark.parametrize("kind", ["none", "nonlinear"])
def test_newton_reaches_the_slsqp_optimum_from_the_initial_trajectory(setup, kind):
    robot, W, g, X0, par, _ = setup
    runs = {}
    for method in ("slsqp", "newton"):
        cost = _cost(robot, g, W, kind)
        runs[method] = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, maxiter=1000, v_max=robot.v_max, method=method)
    old, new = runs["slsqp"], runs["newton"]
    assert old.converged and new.converged, (old.message, new.message)
    # same local optimum (SLSQP's ftol 1e-10 leaves ~1e-11 relative); Newton in far fewer iterations
    assert new.result.C == pytest.approx(old.result.C, rel=1e-8)
    assert new.n_iter < old.n_iter / 2
    A, b = trajectory_constraints(par, robot.q_lower, robot.q_upper, robot.v_max)
    assert np.min(A @ par.z_of(new.X) + b) >= -1e-12


@pytest.mark.slow
def test_table2_multistart_bests_are_no_higher_than_the_slsqp_path(setup):
    robot, W, g, *_ = setup
    kw = dict(n_t=20, n_spring=6, lam_nonlinear=0.2, v_max=robot.v_max)
    old = compare_designs(robot, W, 20.0, robot.q_lower, robot.q_upper, method="slsqp", **kw)
    new = compare_designs(robot, W, 20.0, robot.q_lower, robot.q_upper, method="newton", **kw)
    for d in ("none", "linear", "nonlinear"):
        o, n = old.get("optimal", d), new.get("optimal", d)
        assert n.converged
        assert n.C <= o.C * (1 + 1e-6), (d, o.C, n.C)  # the optimised objective (60)
        assert n.C11 <= o.C11 * (1 + 1e-4), (d, o.C11, n.C11)  # Table 2's C (11) follows it


def test_one_blas_thread_inside_and_the_old_count_after():
    libs = blas._openblas()
    if not libs:
        pytest.skip("no OpenBLAS found in this process")
    before = [get() for get, _ in libs]
    with blas.blas_threads(1):
        assert all(get() == 1 for get, _ in libs)
    assert [get() for get, _ in libs] == before


def test_hopeless_needs_the_rate_to_miss_the_incumbent_by_far():
    """sqp.hopeless: a run is given up only when TRAJ_GIVE_UP_FACTOR times its recent rate, for every iteration
    left, would still leave it above the incumbent; never before TRAJ_GIVE_UP_MIN_ITER iterations."""
    from pnsa_cli.tolerances import TRAJ_GIVE_UP_FACTOR, TRAJ_GIVE_UP_MIN_ITER, TRAJ_GIVE_UP_WINDOW
    from pnsa_cli.trajectory.sqp import hopeless

    crawl = list(120.0 - 0.003 * np.arange(40))  # the paper arm's crawl: 3e-3 a step, 13 above the best start
    assert hopeless(crawl, 40, 300, incumbent=107.0, ftol=1e-10) == pytest.approx(0.003)
    assert hopeless(crawl[:TRAJ_GIVE_UP_MIN_ITER - 1], TRAJ_GIVE_UP_MIN_ITER - 1, 300, 107.0, 1e-10) is None  # too young
    # reachable at the boundary: factor x rate x left = the gap
    left = 300 - 40
    gap = TRAJ_GIVE_UP_FACTOR * 0.003 * left
    assert hopeless(crawl, 40, 300, incumbent=crawl[-1] - 0.99 * gap, ftol=1e-10) is None
    assert hopeless(crawl, 40, 300, incumbent=crawl[-1] - 1.01 * gap, ftol=1e-10) is not None
    # a run that is still falling fast is not given up, however far the incumbent
    fast = list(200.0 - 5.0 * np.arange(30))
    assert hopeless(fast, 30, 300, incumbent=0.0, ftol=1e-10) is None
    # a run already at (or below) the incumbent is never hopeless, even at rate 0
    flat = [107.0] * (TRAJ_GIVE_UP_WINDOW + 25)
    assert hopeless(flat, 30, 300, incumbent=107.0, ftol=1e-10) is None


def test_newton_gives_up_a_crawling_start_only_against_a_lower_incumbent():
    """f = 100 + |z|^4 from z = 3: Newton steps shrink z by 2/3, so f creeps down to 100 with a geometric rate.
    Against an incumbent of 50 (out of reach) the run is abandoned, not converged; against 100.5 it goes on."""
    from pnsa_cli.tolerances import TRAJ_GIVE_UP_MIN_ITER, TRAJ_GIVE_UP_WINDOW

    A, b = np.zeros((0, 1)), np.zeros(0)

    def fun(z):
        return 100.0 + float(z[0] ** 4), np.array([4.0 * z[0] ** 3])

    def hess(z):
        return np.array([[12.0 * z[0] ** 2]])

    gone = newton_sqp(fun, hess, np.array([3.0]), A, b, maxiter=300, ftol=1e-14, incumbent=50.0)
    assert gone.abandoned and not gone.converged and "abandoned after" in gone.message
    # judged from iteration TRAJ_GIVE_UP_MIN_ITER on, and hopeless within one window of it, once the damped
    # first steps' large decreases have left the window (measured: iteration 21, C - 100 = 7e-7)
    assert TRAJ_GIVE_UP_MIN_ITER <= gone.n_iter <= TRAJ_GIVE_UP_MIN_ITER + TRAJ_GIVE_UP_WINDOW and gone.C > 99.99
    kept = newton_sqp(fun, hess, np.array([3.0]), A, b, maxiter=300, ftol=1e-14, incumbent=100.5)
    free = newton_sqp(fun, hess, np.array([3.0]), A, b, maxiter=300, ftol=1e-14)
    assert not kept.abandoned and kept.n_iter == free.n_iter and kept.C == free.C


@pytest.mark.slow
def test_an_abandoned_start_would_not_have_been_the_best(setup):
    """Every start the multi-start gives up, run again from the same point without an incumbent up to the
    iteration cap (the reference: what the solver did before starts were given up), still ends above its
    design's best start: giving up lost nothing. On the arm at N_t = 20 the no-spring design gives up its start from
    the linear optimum after 55 iterations, at C = 133.5 against its best start's ~107."""
    from pnsa_cli.trajectory.designs import DESIGNS, spring_options
    from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
    from pnsa_cli.trajectory.initial import initial_trajectory
    from pnsa_cli.trajectory.optimize import multistart

    robot, W, *_ = setup
    g = time_grid(20.0, 20, 4)
    par = parameterize(3, g, W)
    X0 = initial_trajectory(W, g)
    lo, hi = robot.q_lower, robot.q_upper
    costs = {d: TrajectoryCost(robot, g, spring_options(d, lo, hi, 6, np.full(3, 0.2))) for d in DESIGNS}
    ms = multistart(costs, par, X0, {d: (lo, hi) for d in DESIGNS}, v_max=robot.v_max)
    given_up = [(d, label, run) for d, m in ms.items() for label, run in zip(m.start_names, m.runs, strict=True) if run.abandoned]
    assert given_up, "no start was given up: the test would check nothing"
    for d, label, run in given_up:
        assert not run.converged and run.n_iter < 300
        start = ms[label.removeprefix("optimum of ")].runs[0].X
        full = optimize_trajectory(costs[d], par, start, lo, hi, v_max=robot.v_max)
        assert full.result.C > ms[d].best.result.C, (d, label, full.result.C, ms[d].best.result.C)
