"""The initial trajectory (stated reading of Fig. 3): rest in each window, joint-space smoothstep between."""

import contextlib

import numpy as np
import pytest

from pnsa_cli.papers.schmit2012 import TABLE1
from pnsa_cli.trajectory.hermite_traj import evaluate, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.paper_example import fit_schmit_arm, schmit_robot, table1_windows


@pytest.fixture(scope="module")
def robot():
    return schmit_robot(fit_schmit_arm().params)


@pytest.mark.parametrize("n_t", [20, 40, 60])
def test_initial_trajectory_is_exact_smoothstep_for_any_aligned_grid(robot, n_t):
    W = table1_windows(robot)
    g = time_grid(20.0, n_t, 3)
    X = initial_trajectory(W, g)
    # segment p1 -> p2 on [1, 5] s: q = qa + (qb - qa)(3 s^2 - 2 s^3), s = (t - 1)/4
    t = np.linspace(1.0, 5.0, 17)
    s = (t - 1.0) / 4.0
    expect = W[0].q_bar + np.outer(3 * s**2 - 2 * s**3, W[1].q_bar - W[0].q_bar)
    q, qd, _ = evaluate(X, 3, g, t)
    assert q == pytest.approx(expect, abs=1e-13)
    assert qd[[0, -1]] == pytest.approx(np.zeros((2, 3)), abs=1e-13)


def test_initial_trajectory_puts_end_effector_on_table1_waypoints(robot):
    W = table1_windows(robot)
    g = time_grid(20.0, 20, 3)
    X = initial_trajectory(W, g)
    for (name, t1, t2, p), _w in zip(TABLE1, W, strict=False):
        q, _, _ = evaluate(X, 3, g, np.array([t1, 0.5 * (t1 + t2), t2]))
        assert robot.forward_kinematics(q) == pytest.approx(np.tile(p, (3, 1)), abs=1e-12), name


def test_overlapping_windows_rejected(robot):
    W = table1_windows(robot)
    from dataclasses import replace

    bad = [W[0], replace(W[1], t1=1.0)]
    with pytest.raises(ValueError, match="overlap"):
        initial_trajectory(bad, time_grid(20.0, 20, 2))


@pytest.mark.parametrize("q_end", [0.5, 0.5000001, 0.9])
def test_non_periodic_ends_may_differ_by_any_amount(q_end):
    """Issue 22 (nonperiodic-ends-differ, -nearly-equal): with periodic=False the last window's angles are its own, even
    1e-7 from the first's (np.allclose took those as equal and copied the node at 0 onto the node at T), and X meets
    the non-periodic constraints exactly."""
    from pnsa_cli.trajectory.hermite_traj import StopWindow, parameterize

    W = [StopWindow(0.0, 0.0, np.array([0.5]), "p1"), StopWindow(0.5, 0.5, np.array([0.9]), "p2"),
         StopWindow(1.0, 1.0, np.array([q_end]), "p3")]  # fmt: skip
    g = time_grid(1.0, 4, 2)
    X = initial_trajectory(W, g, periodic=False)
    q, qd, _ = evaluate(X, 1, g, np.array([0.0, 0.5, 1.0]))
    assert q[:, 0].tolist() == [0.5, 0.9, q_end]
    assert np.all(qd == 0.0)
    parameterize(1, g, W, periodic=False).z_of(X)  # raises if X misses a window
    with pytest.raises(ValueError, match="not periodic") if q_end != 0.5 else contextlib.nullcontext():
        initial_trajectory(W, g)


def test_non_periodic_rests_before_the_first_and_after_the_last_window():
    """Without periodicity no segment wraps around t = T: the joints rest at the first window's angles before it and at
    the last window's after it."""
    from pnsa_cli.trajectory.hermite_traj import StopWindow

    W = [StopWindow(0.25, 0.25, np.array([0.2]), "p1"), StopWindow(0.5, 0.5, np.array([0.7]), "p2")]
    g = time_grid(1.0, 4, 2)
    q, qd, _ = evaluate(initial_trajectory(W, g, periodic=False), 1, g, np.array([0.0, 0.1, 0.6, 0.9, 1.0]))
    assert q[:, 0].tolist() == [0.2, 0.2, 0.7, 0.7, 0.7]
    assert np.all(qd == 0.0)
