"""Several tasks, one set of springs (trajectory/multitask.py, issue 24), against independent computations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.robot.model import Robot
from pnsa_cli.springs import cost as sc
from pnsa_cli.trajectory import multitask
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.hermite_traj import StopWindow, node_vector, parameterize, time_grid
from pnsa_cli.trajectory.task_dynamics import PayloadWindow, TaskDynamics

ROBOTS = Path(__file__).resolve().parents[2] / "specs" / "robots"


def _arm() -> Robot:
    return Robot.from_urdf_file(ROBOTS / "two-link-arm.urdf")


def _motion(grid, a: float, b: float, phase: float) -> np.ndarray:
    """A smooth periodic joint motion as the trajectory's node vector (values and slopes of two sinusoids)."""
    t = grid.t_nodes
    w = 2 * np.pi / grid.T
    q = np.column_stack([a * np.sin(w * t + phase), 1.0 + b * np.cos(w * t)])
    qd = np.column_stack([a * w * np.cos(w * t + phase), -b * w * np.sin(w * t)])
    return node_vector(q, qd, grid.dt)


def _terms(design: str, lam: float = 0.05):
    robot = _arm()
    q_min, q_max = np.array([-1.2, 0.2]), np.array([1.2, 1.9])
    g1, g2 = time_grid(2.0, 12, 3), time_grid(3.0, 12, 3)
    loaded = TaskDynamics(robot, (PayloadWindow(0.5, 1.5, robot.with_payload(3.0, [0.05, 0.0, 0.0])),))
    s = spring_options(design, q_min, q_max, 4, lam)
    t1 = multitask.TaskTerm(TrajectoryCost(loaded, g1, s), 1.0, parameterize(2, g1, [], periodic=True), q_min, q_max)
    t2 = multitask.TaskTerm(TrajectoryCost(robot, g2, s), 2.5, parameterize(2, g2, [], periodic=True), q_min, q_max)
    return [t1, t2], [_motion(g1, 0.8, 0.5, 0.3), _motion(g2, 0.5, 0.6, -0.7)]


@pytest.mark.parametrize("design", ["nonlinear", "linear"])
def test_the_shared_springs_of_fixed_trajectories_are_one_fit_on_the_stacked_samples(design):
    """The multi-task optimum of fixed trajectories is one least-squares problem on both tasks' samples, each weighted
    by its task's weight times its quadrature weight: solved here directly (numpy lstsq of the stacked rows with the
    curvature penalty's rows, or the affine basis), not through the springs package's QR."""
    terms, Xs = _terms(design, lam=0.05)
    Y, C = multitask.shared_springs(terms, Xs)
    sg = terms[0].cost.spring_grid
    samples = [t.cost.samples(X) for t, X in zip(terms, Xs, strict=True)]
    q = np.vstack([s[0] for s in samples])
    u0 = np.vstack([s[1] for s in samples])
    w = np.concatenate([t.weight * s[2] for t, s in zip(terms, samples, strict=True)])
    mu = sc.penalty_scale(np.full(2, 0.05), sg)
    L = sc.curvature_factor(sg.n_intervals)
    for i in range(2):
        psi = sg.basis(i, q[:, i], 0)
        if design == "linear":
            A = np.sqrt(w)[:, None] * np.column_stack([np.ones(len(q)), q[:, i]])
            c, *_ = np.linalg.lstsq(A, np.sqrt(w) * u0[:, i], rcond=None)
            want = c[0] + c[1] * q[:, i]
        else:
            A = np.vstack([np.sqrt(w)[:, None] * psi, np.sqrt(mu[i]) * L])
            y, *_ = np.linalg.lstsq(A, np.concatenate([np.sqrt(w) * u0[:, i], np.zeros(L.shape[0])]), rcond=None)
            want = psi @ y
        got = sc.spring_torque(Y.ravel(), q, sg, 0)[:, i]
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9 * np.max(np.abs(u0)))


def test_the_gradient_of_the_shared_cost_agrees_with_finite_differences():
    """dC*/dX_k by the envelope theorem over every task (each task's own gradient at the shared springs, times its
    weight) against central differences of C*(X_1, X_2), the springs refitted at every point; one task carries a
    payload in a window."""
    terms, Xs = _terms("nonlinear")
    _, grads, _, _ = multitask.evaluate(terms, Xs)
    rng = np.random.default_rng(3)
    for k in range(2):
        for j in rng.choice(Xs[k].size, 6, replace=False):
            h = 1e-6 * max(1.0, abs(Xs[k][j]))
            up, dn = [x.copy() for x in Xs], [x.copy() for x in Xs]
            up[k][j] += h
            dn[k][j] -= h
            fd = (multitask.evaluate(terms, up, gradient=False)[0] - multitask.evaluate(terms, dn, gradient=False)[0]) / (2 * h)
            assert grads[k][j] == pytest.approx(fd, rel=2e-5, abs=1e-7 * np.max(np.abs(grads[k])))


def test_shared_optimisation_lowers_the_sum_and_never_beats_a_task_alone():
    """From every task's own optimum the shared optimum's weighted sum is no higher than at the start, and no task's
    cost with the shared springs is below its cost with springs of its own on its own optimum."""
    robot = _arm()
    q_min, q_max = np.array([-1.5, 0.1]), np.array([1.5, 2.4])
    grids = [time_grid(2.0, 8, 3), time_grid(2.0, 8, 3)]
    windows = [[StopWindow(0.0, 0.25, np.array([-0.5, 1.0]), "a"), StopWindow(1.0, 1.25, np.array([0.6, 1.6]), "b"),
                StopWindow(2.0, 2.0, np.array([-0.5, 1.0]), "a2")],
               [StopWindow(0.0, 0.25, np.array([0.2, 0.6]), "c"), StopWindow(1.0, 1.25, np.array([1.0, 0.9]), "d"),
                StopWindow(2.0, 2.0, np.array([0.2, 0.6]), "c2")]]  # fmt: skip
    s = spring_options("nonlinear", q_min, q_max, 4, 0.05)
    from pnsa_cli.trajectory.initial import initial_trajectory
    from pnsa_cli.trajectory.optimize import optimize_trajectory

    terms, own, own_C = [], [], []
    for g, w in zip(grids, windows, strict=True):
        par = parameterize(2, g, w, periodic=True)
        cost = TrajectoryCost(robot, g, s)
        r = optimize_trajectory(cost, par, initial_trajectory(w, g), q_min, q_max, maxiter=60)
        own.append(r.X)
        own_C.append(r.result.C11)
        terms.append(multitask.TaskTerm(TrajectoryCost(robot, g, s), 1.0, par, q_min, q_max))
    start = multitask.evaluate(terms, own, gradient=False)[0]
    res = multitask.optimise(terms, {"own": own}, maxiter=200, ftol=1e-10)
    assert res.C <= start + 1e-9 * start
    for k in range(2):
        assert res.results[k].C11 >= own_C[k] * (1 - 1e-6)
