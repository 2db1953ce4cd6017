"""Trajectory nodes (30)-(36) and the exact elimination of the constraints (2), (7)-(10)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.trajectory.hermite_traj import (
    StopWindow,
    evaluate,
    node_vector,
    parameterize,
    peak_speed,
    range_constraint_matrix,
    time_grid,
    velocity_constraint_matrix,
    window_node_indices,
)

WINDOWS = [
    StopWindow(0.0, 1.0, np.array([0.3, 0.5, -2.0]), "p1"),
    StopWindow(5.0, 6.0, np.array([0.9, 0.8, -1.7]), "p2"),
    StopWindow(20.0, 20.0, np.array([0.3, 0.5, -2.0]), "p5"),
]


def test_quadrature_is_gauss_exact():
    g = time_grid(20.0, 10, 4)
    assert g.weights.sum() == pytest.approx(20.0, rel=1e-14)
    # 4 Gauss points per interval integrate degree 7 exactly: int_0^20 t^7 dt = 20^8 / 8
    assert g.weights @ g.t**7 == pytest.approx(20.0**8 / 8, rel=1e-13)


def test_hermite_trajectory_reproduces_a_cubic_and_its_derivatives():
    # a global cubic is represented exactly by its node values and slopes (Section 3)
    g = time_grid(4.0, 8, 3)
    c = np.array([0.2, -0.5, 0.3, -0.04])
    f = lambda t: c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3  # noqa: E731
    df = lambda t: c[1] + 2 * c[2] * t + 3 * c[3] * t**2  # noqa: E731
    ddf = lambda t: 2 * c[2] + 6 * c[3] * t  # noqa: E731
    X = node_vector(f(g.t_nodes)[:, None], df(g.t_nodes)[:, None], g.dt)
    q, qd, qdd = evaluate(X, 1, g)
    assert q[:, 0] == pytest.approx(f(g.t), abs=1e-13)
    assert qd[:, 0] == pytest.approx(df(g.t), abs=1e-13)
    assert qdd[:, 0] == pytest.approx(ddf(g.t), abs=1e-12)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_eliminated_constraints_hold_exactly_for_any_free_parameters(seed):
    g = time_grid(20.0, 20, 4)
    par = parameterize(3, g, WINDOWS)
    z = np.random.default_rng(seed).normal(size=par.n_free)
    X = par.X_of(z)
    assert np.abs(par.A_eq @ X - par.b_eq).max() < 1e-14
    # (7)-(10): at rest at q_bar for every t inside each window, not only at nodes
    for w in WINDOWS:
        tt = np.linspace(w.t1, w.t2, 7)
        q, qd, qdd = evaluate(X, 3, g, tt)
        assert q == pytest.approx(np.tile(w.q_bar, (7, 1)), abs=1e-13)
        assert np.abs(qd).max() < 1e-13
        if w.t2 > w.t1:  # qdd at the right edge is the right-hand limit (next interval), so skip it
            assert np.abs(qdd[:-1]).max() < 1e-12
    # (2): periodic position and velocity
    q, qd, _ = evaluate(X, 3, g, np.array([0.0, 20.0]))
    assert q[0] == pytest.approx(q[1], abs=1e-14)
    assert qd[0] == pytest.approx(qd[1], abs=1e-14)
    assert par.z_of(X) == pytest.approx(z, abs=1e-13)


def test_elimination_dimension_matches_constraint_rank():
    g = time_grid(20.0, 20, 4)
    par = parameterize(3, g, WINDOWS)
    assert par.n_free + np.linalg.matrix_rank(par.A_eq) == par.X_fixed.size
    # dt = 1 s: p1 fixes nodes 0, 1; p2 nodes 5, 6; p5 node 20 (= node 0 by periodicity):
    # 21 - 5 = 16 free nodes per joint, each with a value and a slope
    assert par.n_free == 3 * 2 * 16


def test_misaligned_window_is_rejected():
    g = time_grid(20.0, 15, 4)  # dt = 4/3 s: t = 1 s is not a node
    with pytest.raises(ValueError, match="not a trajectory node time"):
        window_node_indices(WINDOWS[0], g)


def test_conflicting_periodic_windows_are_rejected():
    g = time_grid(20.0, 20, 2)
    bad = [WINDOWS[0], StopWindow(20.0, 20.0, np.array([0.0, 0.0, 0.0]), "p5")]
    with pytest.raises(ValueError, match="periodicity"):
        parameterize(3, g, bad)


def test_range_rows_are_bernstein_points_bounding_the_cubic():
    g = time_grid(20.0, 10, 3)
    X = np.random.default_rng(0).normal(size=2 * 2 * 11)
    L = range_constraint_matrix(2, g)
    R = L.shape[0] // 2
    assert R == 3 * 10 + 1
    LX = L @ X
    # node rows are the node values
    assert LX[:11] == pytest.approx(X[0:22:2])
    # the convex-hull property: on every interval q(t) lies between the min and max control point
    for i in range(2):
        for k in range(10):
            tt = np.linspace(g.t_nodes[k], g.t_nodes[k + 1], 50)
            q = evaluate(X, 2, g, tt)[0][:, i]
            cp = [LX[i * R + k], LX[i * R + 11 + 2 * k], LX[i * R + 11 + 2 * k + 1], LX[i * R + k + 1]]
            assert q.min() >= min(cp) - 1e-12 and q.max() <= max(cp) + 1e-12
    # and the control points are exact: b1 - b0 = slope * dt / 3 (derivative of the Bernstein form)
    _, qd, _ = evaluate(X, 2, g, np.array([0.0]))
    assert (LX[11] - LX[0]) * 3 / g.dt == pytest.approx(qd[0, 0])


def test_velocity_rows_are_the_bernstein_form_of_qd():
    # independent check: the quadratic Bezier with control points V X equals qd(t) of the Hermite basis
    g = time_grid(8.0, 6, 3)
    X = np.random.default_rng(3).normal(size=2 * 2 * 7)
    V = velocity_constraint_matrix(2, g)
    R = V.shape[0] // 2
    assert R == 2 * 6 + 1
    D = (V @ X).reshape(2, R)
    for i in range(2):
        for k in range(6):
            s = np.linspace(0.0, 1.0, 41)
            tt = g.t_nodes[k] + s * g.dt
            qd = evaluate(X, 2, g, tt)[1][:, i]
            d0, d1, d2 = D[i, k], D[i, 7 + k], D[i, k + 1]
            bez = (1 - s) ** 2 * d0 + 2 * s * (1 - s) * d1 + s**2 * d2
            assert qd == pytest.approx(bez, abs=1e-12 * (1 + np.abs(bez).max()))
            # convex hull: |qd| <= max |control point| on the interval
            assert np.abs(qd).max() <= max(abs(d0), abs(d1), abs(d2)) + 1e-12


def test_peak_speed_is_the_exact_maximum():
    g = time_grid(4.0, 8, 4)
    X = np.random.default_rng(1).normal(size=3 * 2 * 9)
    dense = np.abs(evaluate(X, 3, g, np.linspace(0.0, 4.0, 200_001))[1]).max(axis=0)
    peak = peak_speed(X, 3, g)
    # the dense grid can only miss the peak: it lies below by at most ~ |qdd| (dt_sample)^2
    assert np.all(peak >= dense - 1e-12)
    assert peak == pytest.approx(dense, rel=1e-7)
    # a trajectory at rest has zero speed
    assert peak_speed(np.zeros_like(X), 3, g) == pytest.approx(np.zeros(3), abs=0)
