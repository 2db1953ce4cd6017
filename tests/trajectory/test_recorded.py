"""The smoothing spline of a recorded motion (trajectory/recorded.py fit_samples, issue 24), held to what a smoothing
spline must do whatever its implementation:

* a signal that lies in the spline space (a cubic Hermite on the grid's nodes, evaluated by scipy's CubicHermiteSpline,
  not by pnsa's basis) is reproduced with smoothing 0, and generalised cross-validation picks a weight that leaves it
  reproduced (no noise: nothing to smooth);
* for a fixed weight the nodes are the penalised least squares of (samples, curvature), solved here by numpy's lstsq on
  the stacked system, with the curvature Gram built on a grid of another Gauss order;
* on a smooth periodic signal with noise of known sigma, GCV's residual RMS is sigma to within 30 % (the residuals
  of a good smoother are the noise: E RSS = sigma^2 (M - dof)) and qdd, what the inverse dynamics (12) need, stays
  within 15 % of the true qdd in RMS and 25 % of its amplitude everywhere (second differences of the noisy samples
  are off by several times the amplitude);
* periodic=True ties value and slope at 0 and T (boundary conditions (2)); samples outside [0, T] are refused.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.interpolate

from pnsa_cli.springs.hermite import hermite_basis
from pnsa_cli.trajectory.hermite_traj import parameterize, time_grid
from pnsa_cli.trajectory.recorded import GCV_GRID, fit_samples
from pnsa_cli.trajectory.task_dynamics import TimeSpline

T, N_T = 2.0, 20


@pytest.fixture(scope="module")
def grid():
    return time_grid(T, N_T, 4)


def _random_spline(grid, seed):
    """(node vector x (32), scipy's spline of it): values and slopes at the nodes drawn at random."""
    rng = np.random.default_rng(seed)
    f = rng.normal(0.0, 1.0, N_T + 1)
    s = rng.normal(0.0, 3.0, N_T + 1)  # [1/s]
    x = np.empty(2 * (N_T + 1))
    x[0::2], x[1::2] = f, s * grid.dt  # (32): slopes enter times Delta t
    return x, scipy.interpolate.CubicHermiteSpline(grid.t_nodes, f, s)


def _scale(grid, t):
    """tr(A^T A) / tr(R): the unit GCV's weights are searched in (recorded.GCV_GRID), from an independent R."""
    A = hermite_basis(t, 0.0, T, N_T, 0)
    g2 = time_grid(T, N_T, 3)  # phi'' is piecewise linear: 3 Gauss points integrate its square exactly, as 4 do
    R = (g2.ddphi * g2.weights[:, None]).T @ g2.ddphi
    return np.trace(A.T @ A) / np.trace(R), R


@pytest.mark.parametrize("seed", range(3))
def test_a_signal_in_the_spline_space_is_reproduced(grid, seed):
    x, spline = _random_spline(grid, seed)
    t = np.linspace(0.0, T, 401)
    q = spline(t)
    exact = fit_samples(t, q, grid, periodic=False, smoothing=0.0)
    assert np.abs(exact.nodes[0] - x).max() <= 1e-8 * np.abs(x).max()
    assert exact.rms[0] <= 1e-10 and exact.max_abs[0] <= 1e-9
    assert exact.dof[0] == pytest.approx(2 * (N_T + 1), abs=1e-6)  # every node free: tr H = n_z
    gcv = fit_samples(t, q, grid, periodic=False)
    scale, _ = _scale(grid, t)
    assert gcv.smoothing[0] <= 1e-8 * scale, gcv.smoothing[0] / scale  # nothing to smooth: a small weight
    # and small enough that the curve is the data's: qdd (what the dynamics see) to 1e-6 of its amplitude
    tt = np.linspace(0.0, T, 997)
    qdd = TimeSpline(T, N_T, gcv.nodes)(tt, 2)[:, 0]
    assert np.abs(qdd - spline(tt, 2)).max() <= 1e-6 * np.abs(spline(tt, 2)).max()


@pytest.mark.parametrize("periodic", [False, True])
def test_a_fixed_weight_gives_the_penalised_least_squares(grid, periodic):
    rng = np.random.default_rng(4)
    t = np.sort(rng.uniform(0.0, T, 150))
    q = np.sin(2 * np.pi * t / T) + 0.2 * t + rng.normal(0.0, 0.05, t.size)
    scale, R = _scale(grid, t)
    mu = 1e-4 * scale
    fit = fit_samples(t, q, grid, periodic=periodic, smoothing=mu)
    E = parameterize(1, grid, [], periodic=periodic).E
    A = hermite_basis(t, 0.0, T, N_T, 0) @ E
    s, V = np.linalg.eigh(E.T @ R @ E)
    rows = np.sqrt(np.clip(s, 0.0, None))[:, None] * V.T  # (sqrt(mu) rows)^T (sqrt(mu) rows) = mu E^T R E
    z = np.linalg.lstsq(np.vstack([A, np.sqrt(mu) * rows]), np.concatenate([q, np.zeros(len(s))]), rcond=None)[0]
    np.testing.assert_allclose(fit.nodes[0], E @ z, rtol=0, atol=1e-9 * np.abs(E @ z).max())
    r = q - A @ z
    assert fit.rms[0] == pytest.approx(np.sqrt(np.mean(r * r)), rel=1e-8)
    assert fit.smoothing[0] == mu


def _smooth(t):
    w = 2 * np.pi / T
    q = np.sin(w * t) + 0.3 * np.cos(2 * w * t + 0.5)
    qdd = -(w**2) * np.sin(w * t) - 0.3 * (2 * w) ** 2 * np.cos(2 * w * t + 0.5)
    return q, qdd


@pytest.mark.parametrize("seed", range(3))
def test_noise_of_known_sigma_is_what_the_smoother_leaves(grid, seed):
    sigma = 0.01
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, T, 401)
    q_true, _ = _smooth(t)
    fit = fit_samples(t, q_true + rng.normal(0.0, sigma, t.size), grid, periodic=True)
    assert fit.rms[0] == pytest.approx(sigma, rel=0.3), fit.rms[0] / sigma
    assert fit.dof[0] < 0.2 * t.size  # it smooths: far fewer degrees of freedom than samples
    scale, _ = _scale(grid, t)
    assert GCV_GRID[0] * scale < fit.smoothing[0] < GCV_GRID[-1] * scale  # an interior choice, not an end of the search
    tt = np.linspace(0.0, T, 801)
    _, qdd_true = _smooth(tt)
    qdd = TimeSpline(T, N_T, fit.nodes)(tt, 2)[:, 0]
    amplitude = np.abs(qdd_true).max()
    err = qdd - qdd_true
    # GCV weighs the error of q, not of qdd (it undersmooths for derivatives): over 20 seeds the RMS error of qdd was
    # 3-11 % of qdd's RMS and the largest 5-18 % of its amplitude (at the nodes, where a C1 cubic's qdd jumps)
    assert np.sqrt(np.mean(err**2)) <= 0.15 * np.sqrt(np.mean(qdd_true**2))
    assert np.abs(err).max() <= 0.25 * amplitude, np.abs(err).max() / amplitude
    # the same samples differenced twice: what the spline spares the dynamics (off by far more than the amplitude)
    noisy = q_true + rng.normal(0.0, sigma, t.size)
    dd = np.diff(noisy, 2) / (t[1] - t[0]) ** 2
    assert np.abs(dd - _smooth(t[1:-1])[1]).max() > 5 * amplitude


def test_periodic_ties_value_and_slope_at_0_and_T(grid):
    t = np.linspace(0.0, T, 101)
    q = t / T + 0.1 * np.sin(3.0 * t)  # not periodic: ends differ in value and slope
    for mu in (None, 0.0):
        per = fit_samples(t, q, grid, periodic=True, smoothing=mu).nodes[0]
        assert per[0] == per[-2] and per[1] == per[-1]
        free = fit_samples(t, q, grid, periodic=False, smoothing=mu).nodes[0]
        assert abs(free[0] - free[-2]) > 0.5 and abs(free[1] - free[-1]) > 1e-3  # the data alone would not tie them
    two = fit_samples(t, np.column_stack([q, 2 * q]), grid, periodic=True)
    assert two.nodes.shape == (2, 2 * (N_T + 1))
    assert np.all(two.nodes[:, 0] == two.nodes[:, -2]) and np.all(two.nodes[:, 1] == two.nodes[:, -1])


@pytest.mark.parametrize("t", [np.array([-0.01, 0.5, 1.0, 2.0]), np.array([0.0, 0.5, 1.0, 2.01])])
def test_samples_outside_the_period_are_refused(grid, t):
    with pytest.raises(ValueError, match="outside the period"):
        fit_samples(t, np.zeros_like(t), grid, periodic=True)


def test_fewer_than_two_samples_are_refused(grid):
    with pytest.raises(ValueError, match="at least 2 samples"):
        fit_samples(np.array([0.5]), np.array([1.0]), grid, periodic=False)


def test_regression_fit_samples_runs_on_one_blas_thread(grid, monkeypatch):
    """Regression (issue 24): fit_samples ran with OpenBLAS's default two threads; on a loaded 2-core machine its 65 GCV
    solves took 2-4 s for 401 samples instead of 0.05 s (trajectory/blas.py: the hand-off costs 10-100x)."""
    from pnsa_cli.trajectory import blas, recorded

    libs = blas._openblas()
    if not libs:
        pytest.skip("no OpenBLAS whose thread count can be read")
    seen = []
    real = recorded.parameterize

    def spy(*args, **kwargs):
        seen.append([int(get()) for get, _ in blas._openblas()])
        return real(*args, **kwargs)

    monkeypatch.setattr(recorded, "parameterize", spy)
    t = np.linspace(0.0, T, 41)
    fit_samples(t, np.sin(t), grid, periodic=True)
    assert seen and all(n == 1 for n in seen[0]), seen
