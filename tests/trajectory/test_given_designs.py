"""Springs on a given trajectory equal an independent least-squares fit on the same samples (issue 24, given_designs).

On a fixed trajectory X there is no outer loop: Table 2's springs are the weighted least squares of u0 (12) at the
optimisation grid's samples q(t_k), weights w_k (the quadrature of (11)). Here numpy's lstsq on sqrt(w_k)-weighted rows,
built from the samples alone, stands beside given_designs (which goes through TrajectoryCost, springs/cost.py's QR with
pivoting and the report grid):
* the linear design's w_i = c + b q_i is the weighted least squares of u0_i on [1, q_i] (to 1e-9);
* the nonlinear design with lambda = 0 is the weighted least squares of u0_i on the Hermite spring basis psi_i(q_i)
  (SpringGrid.basis) (to 1e-8), with spring ranges just around the motion and N small enough that every spring
  interval holds samples;
both for the bare arm and for the arm with a payload in a window (TaskDynamics: u0 is then the task's).
And the identity a multi-task design will rest on: the springs of two fixed trajectories together are one fit on their
concatenated samples with their own weights, i.e. K = K_1 + K_2 and Z = Z_1 + Z_2 in (44).
"""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.springs import cost as sc
from pnsa_cli.trajectory import designs
from pnsa_cli.trajectory.hermite_traj import evaluate, time_grid
from pnsa_cli.trajectory.task_dynamics import PayloadWindow, TaskDynamics
from tests.trajectory.conftest import arm_problem

T, N_T, N_GAUSS, N_SPRING = 20.0, 20, 4, 4


@pytest.fixture(scope="module")
def problem():
    return arm_problem(seed=7, n_t=N_T, n_gauss=N_GAUSS)


def _dynamics(problem, which):
    robot = problem.robot
    if which == "robot":
        return robot
    return TaskDynamics(robot, (PayloadWindow(4.0, 9.0, robot.with_payload(1.2, (0.03, -0.02, 0.05), (0.004, 0.005, 0.006, 0.0, 0.0, 0.0))),))


def _samples(problem, dynamics):
    """q(t_k), u0(t_k), w_k on the grid given_designs optimises on (built here again from T, N_t, Gauss points)."""
    g = time_grid(T, N_T, N_GAUSS)
    q, qd, qdd = evaluate(problem.X, 3, g)
    u0 = dynamics.inverse_dynamics(q, qd, qdd) if dynamics is problem.robot else dynamics.inverse_dynamics(g.t, q, qd, qdd)
    return q, u0, g.weights


def _ranges(problem):
    """Spring ranges just around the motion (its dense samples), so that no spring interval is empty."""
    tt = np.linspace(0.0, T, 4001)
    q = evaluate(problem.X, 3, time_grid(T, N_T, N_GAUSS), tt)[0]
    pad = 1e-3 * (q.max(axis=0) - q.min(axis=0))
    return q.min(axis=0) - pad, q.max(axis=0) + pad


def _comparison(problem, dynamics, lam=0.0):
    q_min, q_max = _ranges(problem)
    return designs.given_designs(dynamics, problem.X, T, q_min, q_max, n_t=N_T, n_spring=N_SPRING, lam_nonlinear=lam, n_gauss=N_GAUSS)


def _wls(M, b, w):
    sw = np.sqrt(w)
    return np.linalg.lstsq(sw[:, None] * M, sw * b, rcond=None)[0]


@pytest.mark.parametrize("which", ["robot", "payload"])
def test_linear_spring_is_the_weighted_least_squares_on_1_and_q(problem, which):
    dyn = _dynamics(problem, which)
    comp = _comparison(problem, dyn)
    assert comp.rows == (("given", "none"), ("given", "linear"), ("given", "nonlinear"))
    q, u0, w = _samples(problem, dyn)
    sg = sc.SpringGrid(comp.q_min, comp.q_max, N_SPRING)
    lin = comp.get("given", "linear")
    for i in range(3):
        c, b = _wls(np.column_stack([np.ones_like(q[:, i]), q[:, i]]), u0[:, i], w)
        qg = np.linspace(sg.q_min[i], sg.q_max[i], 9)
        spring = sg.basis(i, qg) @ lin.Y[i]
        np.testing.assert_allclose(spring, c + b * qg, rtol=0, atol=1e-9 * np.abs(u0[:, i]).max())
        # its stiffness is -b where the profile is reported
        np.testing.assert_allclose(lin.stiffness_profile[i], -b, rtol=1e-9, atol=1e-9 * abs(b))


@pytest.mark.parametrize("which", ["robot", "payload"])
def test_nonlinear_spring_at_zero_lambda_is_the_weighted_least_squares_on_the_hermite_basis(problem, which):
    dyn = _dynamics(problem, which)
    comp = _comparison(problem, dyn, lam=0.0)
    q, u0, w = _samples(problem, dyn)
    sg = sc.SpringGrid(comp.q_min, comp.q_max, N_SPRING)
    nl = comp.get("given", "nonlinear")
    for i in range(3):
        j, _ = np.divmod((q[:, i] - sg.q_min[i]) / sg.dq[i], 1.0)
        counts = np.bincount(np.clip(j.astype(int), 0, N_SPRING - 1), minlength=N_SPRING)
        assert counts.min() >= 4, counts  # every spring interval holds samples: the fit is determined
        Psi = sg.basis(i, q[:, i])
        y = _wls(Psi, u0[:, i], w)
        assert np.abs(nl.Y[i] - y).max() <= 1e-8 * np.abs(y).max(), np.abs(nl.Y[i] - y).max() / np.abs(y).max()
        # the design's spring torque on the report grid is the fit's, evaluated there
        np.testing.assert_allclose(nl.w[:, i], sg.basis(i, nl.q[:, i]) @ y, rtol=0, atol=1e-8 * np.abs(u0[:, i]).max())
    # with no spring u = u0; the springs take torque off: C (11) falls from none to linear to nonlinear
    none = comp.get("given", "none")
    np.testing.assert_array_equal(none.u, none.u0)
    assert none.C11 > comp.get("given", "linear").C11 > nl.C11


def test_the_payload_changes_the_springs(problem):
    bare = _comparison(problem, problem.robot).get("given", "nonlinear").Y
    loaded = _comparison(problem, _dynamics(problem, "payload")).get("given", "nonlinear").Y
    assert np.abs(loaded - bare).max() > 1e-2 * np.abs(bare).max()


@pytest.mark.parametrize("lam", [0.0, 0.2])
def test_two_trajectories_springs_are_one_fit_on_their_concatenated_samples(lam):
    """spring_cost_terms + optimal_springs on the stacked samples of two fixed trajectories (a grid each, weights kept)
    equal (K_1 + K_2 + G)^-1 (Z_1 + Z_2) from each trajectory's own terms, and a weighted lstsq with the penalty rows."""
    a, b = arm_problem(seed=7), arm_problem(seed=8, n_t=40)  # different trajectories on different grids
    parts = []
    for p in (a, b):
        q, qd, qdd = evaluate(p.X, 3, p.grid)
        parts.append((q, p.robot.inverse_dynamics(q, qd, qdd), p.grid.weights))
    q_all = np.vstack([p[0] for p in parts])
    sg = sc.SpringGrid(q_all.min(axis=0) - 1e-6, q_all.max(axis=0) + 1e-6, N_SPRING)
    stacked = sc.spring_cost_terms(q_all, np.vstack([p[1] for p in parts]), np.concatenate([p[2] for p in parts]), sg)
    Y = sc.optimal_springs(stacked, lam).Y
    t1, t2 = (sc.spring_cost_terms(*p, sg) for p in parts)
    G = sc.curvature_penalty(np.full(3, lam), sg)
    ref = np.linalg.solve(t1.K + t2.K + G, t1.Z + t2.Z)
    assert np.abs(Y - ref).max() <= 1e-8 * np.abs(ref).max()
    assert stacked.C0 == pytest.approx(t1.C0 + t2.C0, rel=1e-13)
    # and each joint's block is the lstsq of both trajectories' weighted rows (and the penalty's, G = mu L^T L)
    mu = sc.penalty_scale(np.full(3, lam), sg)
    L = sc.curvature_factor(N_SPRING)
    for i in range(3):
        rows = [np.sqrt(w)[:, None] * sg.basis(i, q[:, i]) for q, _, w in parts] + [np.sqrt(mu[i]) * L]
        rhs = [np.sqrt(w) * u0[:, i] for _, u0, w in parts] + [np.zeros(L.shape[0])]
        y = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
        assert np.abs(Y[sg.block(i)] - y).max() <= 1e-8 * np.abs(y).max()
    # one trajectory alone gives other springs: the identity is not trivially true
    alone = sc.optimal_springs(t1, lam).Y
    assert np.abs(alone - Y).max() > 1e-3 * np.abs(Y).max()


def test_regression_given_designs_runs_on_one_blas_thread(problem, monkeypatch):
    """Regression (issue 24): given_designs, unlike compare_designs, ran on OpenBLAS's default two threads; the knee
    example's codesign stage took 2.4 s instead of 0.5 s on the loaded 2-core machine (trajectory/blas.py)."""
    from pnsa_cli.trajectory import blas

    if not blas._openblas():
        pytest.skip("no OpenBLAS whose thread count can be read")
    seen = []
    real = designs.time_grid

    def spy(*args, **kwargs):
        seen.append([int(get()) for get, _ in blas._openblas()])
        return real(*args, **kwargs)

    monkeypatch.setattr(designs, "time_grid", spy)
    _comparison(problem, problem.robot)
    assert seen and all(n == 1 for n in seen[0]), seen
