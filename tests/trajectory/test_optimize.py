"""Outer SQP on C*(X) (Section 4.4), multi-start and the Table 2 / Fig. 6 / Fig. 7 drivers, at reduced resolution."""

import numpy as np
import pytest

from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import compare_designs, constrained_cost, constrained_spring, lambda_sweep, spring_options
from pnsa_cli.trajectory.hermite_traj import evaluate, parameterize, peak_speed, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.optimize import multistart, optimize_trajectory, range_constraints, velocity_constraints
from pnsa_cli.trajectory.paper_example import fit_schmit_arm, schmit_robot, table1_windows


@pytest.fixture(scope="module")
def setup():
    robot = schmit_robot(fit_schmit_arm().params)
    W = table1_windows(robot)
    g = time_grid(20.0, 20, 4)
    return robot, W, g, parameterize(3, g, W), initial_trajectory(W, g)


def test_sqp_lowers_cost_and_keeps_every_constraint(setup):
    robot, W, g, par, X0 = setup
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    opt = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, maxiter=40)
    assert opt.result.C < 0.8 * opt.C_start
    # windows: end effector on the waypoints, at rest
    for w in W:
        q, qd, _ = evaluate(opt.X, 3, g, np.linspace(w.t1, w.t2, 3))
        assert q == pytest.approx(np.tile(w.q_bar, (3, 1)), abs=1e-12)
        assert np.abs(qd).max() < 1e-12
    A, b = range_constraints(par, robot.q_lower, robot.q_upper)
    assert np.min(A @ par.z_of(opt.X) + b) > -1e-8


def test_velocity_limit_binds_and_costs_effort(setup, opt_none):
    # (3) with a joint-1 limit below the free optimum's peak speed but above the task's mean speed
    robot, W, g, par, X0 = setup
    cost, free = opt_none
    free_peak = peak_speed(free.X, 3, g)
    v_max = np.array([0.8 * free_peak[0], np.inf, np.inf])
    lim = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, v_max=v_max)
    assert lim.converged, lim.message
    peak = peak_speed(lim.X, 3, g)
    assert peak[0] <= v_max[0] * (1 + 1e-7)
    assert peak[0] == pytest.approx(v_max[0], rel=0.05)  # the bound is active: the optimum presses on it
    # both runs start from X0; the limited optimum is feasible for the free problem, so a lower cost here
    # would mean the free run stopped at a worse local optimum (not seen; SLSQP converges for both)
    assert free.converged
    assert lim.result.C >= free.result.C * (1 - 1e-9)
    A, b = velocity_constraints(par, v_max)
    assert np.min(A @ par.z_of(lim.X) + b) > -1e-8
    # no bound on joints 2 and 3: rows only for joint 1
    assert A.shape[0] <= 2 * (2 * g.n_t + 1)


def test_velocity_limits_that_do_not_bind_change_nothing(setup, opt_none):
    robot, W, g, par, X0 = setup
    cost, free = opt_none
    loose = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, v_max=np.full(3, 100.0))
    assert loose.result.C == pytest.approx(free.result.C, rel=1e-6)


@pytest.fixture(scope="module")
def opt_none(setup):
    robot, W, g, par, X0 = setup
    cost = TrajectoryCost(robot, g, None)
    return cost, optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, gradient="exact")


@pytest.mark.slow
def test_exact_and_fd_gradients_reach_the_same_optimum(setup, opt_none):
    robot, W, g, par, X0 = setup
    _, ex = opt_none
    fd = optimize_trajectory(TrajectoryCost(robot, g, None), par, X0, robot.q_lower, robot.q_upper, gradient="fd")
    assert ex.converged
    assert fd.result.C == pytest.approx(ex.result.C, rel=1e-3)
    assert fd.n_fev > 10 * ex.n_fev  # FD spends one cost evaluation per free parameter per gradient


def test_stationarity_at_the_optimum(setup, opt_none):
    # at an interior SLSQP optimum the projected gradient E^T dC*/dX is small relative to its start value
    robot, W, g, par, X0 = setup
    cost, opt = opt_none
    assert opt.converged
    g0 = np.linalg.norm(par.E.T @ cost.evaluate(X0).grad)
    A, b = range_constraints(par, robot.q_lower, robot.q_upper)
    if np.min(A @ par.z_of(opt.X) + b) > 1e-6:  # no range constraint active
        assert np.linalg.norm(par.E.T @ opt.result.grad) < 1e-3 * g0


def test_multistart_keeps_the_best_and_reports_spread(setup):
    robot, W, g, par, X0 = setup
    rng = (robot.q_lower, robot.q_upper)
    costs = {d: TrajectoryCost(robot, g, spring_options(d, *rng, 4, 0.2)) for d in ("none", "linear")}
    ms = multistart(costs, par, X0, {d: rng for d in costs}, maxiter=15)
    for _d, m in ms.items():
        assert all(r.violation <= 1e-8 for r in m.runs)  # every start kept the ranges: then the best is the cheapest
        assert m.best.result.C == pytest.approx(m.final_costs.min())
        assert m.spread == pytest.approx(m.final_costs.max() - m.final_costs.min())
        assert m.start_names[0] == "initial" and len(m.final_costs) == 2


@pytest.mark.slow
def test_compare_designs_orders_as_table2(setup, record_property):
    # Table 2's qualitative content: springs help, nonlinear beats linear, co-optimising helps each design
    robot, W, *_ = setup
    calls = []
    res = compare_designs(
        robot,
        W,
        20.0,
        robot.q_lower,
        robot.q_upper,
        n_t=20,
        n_spring=4,
        lam_nonlinear=0.2,
        maxiter=25,
        progress=lambda a, b: calls.append((a, b)),
    )
    C = {row: c for row, c in zip(res.rows, res.C11, strict=False)}
    for traj in ("initial", "optimal"):
        assert C[traj, "nonlinear"] < C[traj, "linear"] < C[traj, "none"]
    for d in ("none", "linear", "nonlinear"):
        assert C["optimal", d] < C["initial", d]
    assert res.get("initial", "none").mean_abs_u == pytest.approx([0.139, 5.16, 1.58], rel=1e-3)
    # the other five rows differ from the paper (unknown arm, reduced N_t here): report, not assert
    import csv
    from pathlib import Path

    with open(Path(__file__).resolve().parents[1] / "reference" / "schmit2012_table2.csv") as fh:
        fh.readline()
        paper = {
            (r["trajectory"], r["design"]): [float(r[k]) for k in ("u1_Nm", "u2_Nm", "u3_Nm")]
            for r in csv.DictReader(fh)
        }
    record_property(
        "table2_ours_vs_paper",
        {
            f"{t}/{d}": (np.round(m, 4).tolist(), paper[t, d])
            for (t, d), m in zip(res.rows, res.mean_abs_u, strict=False)
        },
    )
    # every design from the initial trajectory (3), then the linear and nonlinear each from the two others' optima
    # (4); the no-spring design from no other optimum, so that the springs cannot move it (issue 22)
    assert calls[-1] == (7, 7)
    assert res.get("optimal", "none").start_names == ("initial",)
    r = res.get("optimal", "nonlinear")
    # the comparison's own cost object reproduces the reported objective at the optimum
    from pnsa_cli.trajectory.designs import design_cost

    assert design_cost(res, robot, "nonlinear").evaluate(r.X, False).C == pytest.approx(r.final_costs.min(), rel=1e-12)
    assert r.q_profile.shape == r.w_profile.shape == r.stiffness_profile.shape
    assert r.u == pytest.approx(r.u0 - r.w)


def test_lambda_sweep_makes_spring_more_linear(setup):
    robot, W, g, par, X0 = setup
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    sw = lambda_sweep(cost, X0, [0.02, 0.2, 2.0, 20.0], joint=0)
    # (48): a larger λ_1 trades actuator cost for lower mean squared curvature (47)
    assert np.all(np.diff(sw.curvature) < 0)
    assert np.all(np.diff(sw.C11) > 0)
    # λ = 0.2 entry equals the design's own spring 1
    base = cost.evaluate(X0, False)
    from pnsa_cli.springs import cost as sc

    Q = np.tile(cost.spring_grid.q_min, (sw.q_profile.size, 1))
    Q[:, 0] = sw.q_profile
    assert sw.w_profile[1] == pytest.approx(sc.spring_torque(base.Y.ravel(), Q, cost.spring_grid)[:, 0], abs=1e-10)


def test_fig7_constraint_holds_at_p1_to_p4(setup):
    robot, W, g, par, X0 = setup
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    pts = [w.q_bar[0] for w in W[:4]]
    cs = constrained_spring(cost, X0, pts, 0.05)
    assert np.all(cs.stiffness_at_points >= 0.05 - 1e-9)
    # where the unconstrained spring already satisfies the bound the constraint may be inactive;
    # where it violates it the constraint must be active, and constraining can only cost more
    assert np.all(cs.active[cs.unconstrained_stiffness_at_points < 0.05])
    assert cs.C >= cs.C_unconstrained - 1e-12


def test_cooptimising_the_trajectory_with_the_fig7_bounds_lowers_the_constrained_cost(setup):
    # the outer SQP with the stiffness QP inside: from the fixed trajectory it can only go down, and the
    # bounds still hold at the new optimum (they sit at stop-window angles, which the task fixes)
    robot, W, g, par, X0 = setup
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 6, 0.2))
    pts = [w.q_bar[0] for w in W[:4]]
    con = constrained_cost(cost, pts, 0.05)
    fixed = constrained_spring(cost, X0, pts, 0.05)
    opt = optimize_trajectory(con, par, X0, robot.q_lower, robot.q_upper, maxiter=30)
    after = constrained_spring(cost, opt.X, pts, 0.05)
    assert after.C == pytest.approx(opt.result.C, rel=1e-12)
    assert after.C < 0.9 * fixed.C
    assert np.all(after.stiffness_at_points >= 0.05 - 1e-8)
    assert after.C >= after.C_unconstrained - 1e-12
    # the report-grid figures of the constrained design are filled in
    assert after.mean_abs_u.shape == (3,) and np.all(after.mean_abs_u > 0)
    assert after.C11 > 0


def test_rest_to_rest_reach_under_a_velocity_bound_is_v_times_gap_minus_two_thirds_dt(setup):
    # the validation's feasibility rule (spec._speed_needed) against an LP on the very constraint rows
    # the optimiser gets: p3 -> p4 moves joint 1 by |dq| in 4 s, N_t = 20 (dt = 1 s)
    from scipy.optimize import linprog

    from pnsa_cli.trajectory.optimize import trajectory_constraints

    robot, W, g, par, X0 = setup
    move = abs(W[3].q_bar[0] - W[2].q_bar[0])
    gap = W[3].t1 - W[2].t2
    threshold = move / (gap - 2.0 * g.dt / 3.0)
    assert threshold > move / gap  # stricter than the mean speed

    def feasible(v1: float) -> bool:
        A, b = trajectory_constraints(par, robot.q_lower, robot.q_upper, np.array([v1, np.inf, np.inf]))
        res = linprog(np.zeros(A.shape[1]), A_ub=-A, b_ub=b, bounds=(None, None), method="highs")
        return res.status == 0

    assert feasible(threshold * (1 + 1e-6))
    assert not feasible(threshold * (1 - 1e-6))


@pytest.mark.parametrize("method", ["newton", "slsqp"])
def test_windows_that_fix_every_node_leave_the_one_trajectory_they_allow(setup, method):
    """Issue 22 (every-node-fixed): windows on every node leave no free parameter; the SQP had nothing to reduce its
    Hessian scale over. The optimum is the only trajectory allowed (the initial one), converged, without iterating."""
    from dataclasses import replace

    robot, W, _, _, _ = setup
    g = time_grid(1.0, 4, 2)
    fixed = [replace(W[0], t1=0.0, t2=0.25), replace(W[1], t1=0.5, t2=0.75), replace(W[0], name="p1 again", t1=1.0, t2=1.0)]
    par = parameterize(3, g, fixed)
    assert par.n_free == 0
    X0 = initial_trajectory(fixed, g)
    cost = TrajectoryCost(robot, g, spring_options("nonlinear", robot.q_lower, robot.q_upper, 2, 0.2))
    opt = optimize_trajectory(cost, par, X0, robot.q_lower, robot.q_upper, v_max=np.full(3, 10.0), method=method)
    assert opt.converged and opt.n_iter == 0, opt.message
    np.testing.assert_array_equal(opt.X, X0)
    assert opt.result.C == opt.C_start == cost.evaluate(X0).C


def test_the_no_spring_design_lies_on_the_spring_range_of_a_continuous_joint():
    """Issue 22 (continuous-joint-no-spring-design-nan): the no-spring design's profile rows took their q grid from the
    URDF limits, (-inf, inf) on a continuous joint: NaN q and numpy's 'invalid value' warning. They lie on the spring
    range the designs are compared on, as the sprung designs' rows do."""
    import warnings
    from pathlib import Path

    from pnsa_cli.robot.model import Robot
    from pnsa_cli.trajectory.designs import spring_profiles
    from pnsa_cli.trajectory.hermite_traj import StopWindow

    urdf = Path(__file__).resolve().parents[1] / "generated" / "regressions" / "continuous-joint-no-spring-design-nan" / "robot.urdf"
    robot = Robot.from_urdf_string(urdf.read_text(), ee_frame="end_effector")
    assert robot.joint_types == ("continuous",) and not np.isfinite(robot.q_upper).any()
    W = [StopWindow(0.0, 0.0, np.array([0.0]), "p1"), StopWindow(0.5, 0.5, np.array([1.0]), "p2"),
         StopWindow(1.0, 1.0, np.array([0.0]), "p3")]  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = compare_designs(robot, W, 1.0, np.array([-0.5]), np.array([1.5]), n_t=4, n_spring=2, lam_nonlinear=0.2, n_gauss=2, maxiter=3)
    for r in res.results:
        np.testing.assert_array_equal(r.q_profile, np.linspace(-0.5, 1.5, r.q_profile.shape[1])[None, :], err_msg=r.design)
    none = res.get("initial", "none")
    assert np.all(none.w_profile == 0.0) and np.all(none.stiffness_profile == 0.0)
    with pytest.raises(ValueError, match="needs the spring ranges"):
        spring_profiles(TrajectoryCost(robot, time_grid(1.0, 4, 2), None), np.zeros((1, 0)))


def test_an_infeasible_start_moves_to_the_nearest_feasible_point_and_a_feasible_one_stays():
    """Regression (issue 22, a generated design): a start that misses the bounds (3) on its Bernstein control points
    (another design's optimum kept them only to 1e-8) stopped the run; it now starts from the nearest feasible point,
    which for a box is the clipped point, and a feasible start is returned unchanged (the same object)."""
    from pnsa_cli.trajectory.optimize import feasible_start

    A = np.vstack([np.eye(3), -np.eye(3)])  # -1 <= z <= 1
    b = np.ones(6)
    z_in = np.array([0.2, -0.5, 0.99])
    assert feasible_start(z_in, A, b) is z_in
    z_out = np.array([1.0 + 3e-9, -1.7, 0.3])
    z = feasible_start(z_out, A, b)
    assert np.min(A @ z + b) >= -1e-9
    np.testing.assert_allclose(z, np.clip(z_out, -1, 1), atol=1e-8)
