"""TaskDynamics (issue 24): payloads carried in time windows and measured torques, through u0 (12), the exact gradient of
C*(X) and its Newton Hessian, on the paper arm at reduced resolution (N_t = 20, T = 20 s, Delta t = 1 s).

Two payloads on the arm, carried during [3, 7] s and [12, 15] s (node times): u0 inside a window must be the payload
robot's (Robot.with_payload, tests/robot/test_payload.py holds that to Pinocchio) and the bare robot's outside; the cost's
gradient must agree with central differences of C itself and its Hessian with central differences of the gradient, as
tests/trajectory/test_cost.py and test_sqp.py hold them for the bare robot; a measured torque replaces u0 on its joint
and drops out of the derivatives (but for its drive's rotor, n^2 J_m qdd, which the recording did not see); with_armature
and scaled act on every robot the task holds.
"""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.hermite_traj import evaluate
from pnsa_cli.trajectory.task_dynamics import PayloadWindow, TaskDynamics, TimeSpline
from tests.trajectory.conftest import arm_problem

WINDOWS = ((3.0, 7.0), (12.0, 15.0))  # s, node times of the grid (Delta t = 1 s)
PAYLOADS = (  # mass [kg], com [m] and inertia [ixx, iyy, izz, ixy, ixz, iyz] [kg m^2] in the end-effector frame
    (0.8, (0.05, -0.03, 0.04), (0.004, 0.005, 0.006, 0.0005, -0.0004, 0.0003)),
    (1.5, (-0.02, 0.06, -0.05), (0.010, 0.008, 0.012, -0.001, 0.0008, 0.0006)),
)
ARMATURE = np.array([0.05, 0.1, 0.02])  # kg m^2
SCALE = np.array([2.0, 0.5, 1.3])
LAM = 0.2


@pytest.fixture(scope="module")
def problem():
    return arm_problem(seed=7)


def _task(robot, measured=(), torques=None) -> TaskDynamics:
    loaded = tuple(PayloadWindow(a, b, robot.with_payload(m, c, I)) for (a, b), (m, c, I) in zip(WINDOWS, PAYLOADS, strict=True))
    return TaskDynamics(robot, loaded, measured, torques)


def _torque_spline(grid, seed=5) -> TimeSpline:
    """A measured torque on joint 2 [N m]: a smooth periodic profile plus random nodes."""
    rng = np.random.default_rng(seed)
    nodes = np.zeros((1, grid.n_node_params))
    nodes[0, 0::2] = 3.0 * np.sin(2 * np.pi * grid.t_nodes / grid.T) + rng.normal(0.0, 0.5, grid.n_t + 1)
    nodes[0, 1::2] = rng.normal(0.0, 0.3, grid.n_t + 1)
    return TimeSpline(grid.T, grid.n_t, nodes)


def _cost(dynamics, problem, design):
    r = problem.robot
    return TrajectoryCost(dynamics, problem.grid, spring_options(design, r.q_lower, r.q_upper, 6, np.full(3, LAM)))


def _central_fd(cost, X, h=1e-6):
    return np.array([(cost.evaluate(X + h * e, False).C - cost.evaluate(X - h * e, False).C) / (2 * h) for e in np.eye(X.size)])


def _window_masks(t):
    inside = [(t >= a) & (t <= b) for a, b in WINDOWS]
    return inside, ~np.any(inside, axis=0)


# ---------------------------------------------------------------------------------------------------------------- u0
def test_u0_is_the_payload_robots_inside_each_window_and_the_bare_robots_outside(problem):
    robot, g, X = problem.robot, problem.grid, problem.X
    task = _task(robot)
    u0 = _cost(task, problem, "none").evaluate(X, False).u0
    q, qd, qdd = evaluate(X, 3, g)
    inside, outside = _window_masks(g.t)
    assert all(m.sum() == 4 * (b - a) for m, (a, b) in zip(inside, WINDOWS, strict=True))  # 4 Gauss points per interval
    bare = robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_array_equal(u0[outside], bare[outside])
    for m, p in zip(inside, task.payloads, strict=True):
        np.testing.assert_array_equal(u0[m], p.robot.inverse_dynamics(q[m], qd[m], qdd[m]))
        assert np.abs(u0[m] - bare[m]).max() > 0.05 * np.abs(bare[m]).max()  # the payload is felt
    # the report grid (finer, other sample times) switches robots at the same edges
    rep = _cost(task, problem, "none").report(X)
    inside, outside = _window_masks(rep.t)
    np.testing.assert_allclose(rep.u0[outside], robot.inverse_dynamics(rep.q[outside], rep.qd[outside], rep.qdd[outside]), rtol=0, atol=0)
    for m, p in zip(inside, task.payloads, strict=True):
        np.testing.assert_allclose(rep.u0[m], p.robot.inverse_dynamics(rep.q[m], rep.qd[m], rep.qdd[m]), rtol=0, atol=0)


# ---------------------------------------------------------------------------------------------------------- gradient
@pytest.mark.parametrize("design", ["none", "linear", "nonlinear"])
def test_gradient_with_payload_windows_matches_central_differences_of_C(problem, design):
    cost = _cost(_task(problem.robot), problem, design)
    grad = cost.evaluate(problem.X).grad
    fd = _central_fd(cost, problem.X)
    rel = np.abs(grad - fd).max() / np.abs(fd).max()
    assert rel < 1e-6, rel  # measured ~1e-9
    # the payloads change the gradient (else a cost that ignored them would pass too)
    bare = _cost(problem.robot, problem, design).evaluate(problem.X).grad
    assert np.abs(bare - grad).max() > 1e-2 * np.abs(grad).max()


# ----------------------------------------------------------------------------------------------------------- Hessian
def _hessian_case(problem, case):
    robot = problem.robot
    if case == "payloads":
        return _task(robot)
    task = _task(robot, (1,), _torque_spline(problem.grid))
    return task if case == "payloads+measured" else task.with_armature(ARMATURE).scaled(SCALE)


@pytest.mark.parametrize("design", ["none", "linear", "nonlinear"])
@pytest.mark.parametrize("case", ["payloads", "payloads+measured", "payloads+measured+joule"])
def test_hessian_matches_central_differences_of_the_gradient(problem, case, design):
    cost = _cost(_hessian_case(problem, case), problem, design)
    X, E = problem.X, problem.par.E
    H = E.T @ cost.hessian(X) @ E
    h = 1e-6
    fd = np.column_stack([E.T @ (cost.evaluate(X + h * E[:, k]).grad - cost.evaluate(X - h * E[:, k]).grad) / (2 * h)
                          for k in range(problem.par.n_free)])  # fmt: skip
    fd = 0.5 * (fd + fd.T)
    rel = np.abs(H - fd).max() / np.abs(fd).max()
    assert rel < 1e-5, rel  # test_sqp's tolerance for the bare robot (measured ~1e-8 there)
    gn = E.T @ cost.hessian(X, kind="gauss-newton") @ E
    assert np.abs(gn - fd).max() / np.abs(fd).max() > 1e-2  # the residual terms matter: the check above has teeth


# -------------------------------------------------------------------------------------------------- measured torques
def test_a_measured_torque_replaces_u0_on_its_joint_and_has_no_derivatives(problem):
    robot, g, X = problem.robot, problem.grid, problem.X
    tau = _torque_spline(g)
    task = _task(robot, (1,), tau)
    plain = _task(robot)
    cost = _cost(task, problem, "nonlinear")
    r = cost.evaluate(X)
    np.testing.assert_allclose(r.u0[:, 1], tau(g.t)[:, 0], rtol=1e-14, atol=1e-14)
    ref = _cost(plain, problem, "nonlinear").evaluate(X)
    np.testing.assert_array_equal(r.u0[:, [0, 2]], ref.u0[:, [0, 2]])  # the other joints keep the modelled torque
    d = cost.inverse_dynamics_derivatives(X)
    for k in ("du0_dq", "du0_dqd", "du0_dqdd"):
        assert np.all(getattr(d, k)[:, 1, :] == 0.0), k
        rd = getattr(_cost(plain, problem, "nonlinear").inverse_dynamics_derivatives(X), k)
        np.testing.assert_array_equal(getattr(d, k)[:, [0, 2], :], rd[:, [0, 2], :])
    fd = _central_fd(cost, X)
    rel = np.abs(r.grad - fd).max() / np.abs(fd).max()
    assert rel < 1e-6, rel
    # joint 2's spring is designed on the measured torque: its spring torque differs from the modelled torque's design
    assert np.abs(r.w[:, 1] - ref.w[:, 1]).max() > 1e-2 * np.abs(ref.w[:, 1]).max()


def test_time_spline_is_the_cubic_hermite_of_its_nodes(problem):
    """TimeSpline's values and slopes at the node times are its nodes (values, slopes times Delta t)."""
    g = problem.grid
    tau = _torque_spline(g)
    np.testing.assert_allclose(tau(g.t_nodes)[:, 0], tau.nodes[0, 0::2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(tau(g.t_nodes, 1)[:, 0] * g.dt, tau.nodes[0, 1::2], rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------- armature and scaling
def test_with_armature_and_scaled_act_on_every_robot_of_the_task(problem):
    robot, g, X = problem.robot, problem.grid, problem.X
    tau = _torque_spline(g)
    q, qd, qdd = evaluate(X, 3, g)
    task = _task(robot, (1,), tau).with_armature(ARMATURE).scaled(SCALE)
    # the same task built from robots that were each given the rotors and the weights
    each = robot.with_armature(ARMATURE).scaled(SCALE)
    by_hand = TaskDynamics(
        each,
        tuple(PayloadWindow(a, b, robot.with_payload(m, c, I).with_armature(ARMATURE).scaled(SCALE))
              for (a, b), (m, c, I) in zip(WINDOWS, PAYLOADS, strict=True)),
    )  # fmt: skip
    u0 = task.inverse_dynamics(g.t, q, qd, qdd)
    ref = by_hand.inverse_dynamics(g.t, q, qd, qdd)
    np.testing.assert_allclose(u0[:, [0, 2]], ref[:, [0, 2]], rtol=1e-13, atol=1e-13 * np.abs(ref).max())
    # the measured joint: its recorded torque plus its rotor's n^2 J_m qdd (the recording did not see the rotor), weighted
    np.testing.assert_allclose(u0[:, 1], SCALE[1] * (tau(g.t)[:, 0] + ARMATURE[1] * qdd[:, 1]), rtol=1e-13)
    # armature and weights are not no-ops here: n^2 J_m qdd and the scale show in u0
    unweighted = _task(robot).inverse_dynamics(g.t, q, qd, qdd)
    np.testing.assert_allclose(u0[:, [0, 2]] / SCALE[[0, 2]] - unweighted[:, [0, 2]], (ARMATURE * qdd)[:, [0, 2]], rtol=1e-9, atol=1e-10)
    # the derivatives agree too
    d, dr = task.inverse_dynamics_derivatives(g.t, q, qd, qdd), by_hand.inverse_dynamics_derivatives(g.t, q, qd, qdd)
    for k in ("du0_dq", "du0_dqd", "du0_dqdd"):
        np.testing.assert_allclose(getattr(d, k)[:, [0, 2]], getattr(dr, k)[:, [0, 2]], rtol=1e-13, atol=1e-13 * np.abs(getattr(dr, k)).max())
    # the measured joint's row: only its rotor moves with the trajectory, n^2 J_m on its own qdd, weighted
    assert np.all(d.du0_dq[:, 1] == 0.0) and np.all(d.du0_dqd[:, 1] == 0.0)
    np.testing.assert_array_equal(d.du0_dqdd[:, 1], np.tile(SCALE[1] * ARMATURE[1] * np.eye(3)[1], (len(g.t), 1)))
    # unscaled undoes the weights, not the rotors
    back = task.unscaled().inverse_dynamics(g.t, q, qd, qdd)
    np.testing.assert_allclose(back, u0 / SCALE, rtol=1e-13, atol=1e-13 * np.abs(back).max())
    np.testing.assert_allclose(back[:, 1], tau(g.t)[:, 0] + ARMATURE[1] * qdd[:, 1], rtol=1e-13)


@pytest.mark.parametrize("design", ["none", "nonlinear"])
def test_regression_a_measured_joint_keeps_its_rotor_inertia_and_its_gradient(problem, design):
    """Regression (issue 24): with_armature on a TaskDynamics left a measured joint's u0 the bare recorded torque, so the
    joule objective's rotors (n^2 J_m qdd, on the knee example's drive larger than the knee moment itself) vanished on
    exactly the joints whose torque was recorded, and the drive table subtracted a rotor torque the u0 never had."""
    robot, g, X = problem.robot, problem.grid, problem.X
    tau = _torque_spline(g)
    task = _task(robot, (1,), tau).with_armature(ARMATURE).scaled(SCALE)
    cost = _cost(task, problem, design)
    r = cost.evaluate(X)
    np.testing.assert_allclose(r.u0[:, 1], SCALE[1] * (tau(g.t)[:, 0] + ARMATURE[1] * r.qdd[:, 1]), rtol=1e-13)
    fd = _central_fd(cost, X)
    rel = np.abs(r.grad - fd).max() / np.abs(fd).max()
    assert rel < 1e-6, rel
