"""The "initial trajectory" of Schmit & Okada 2012 (Fig. 3, Table 2 first row), as a node vector X.

The paper does not print the initial trajectory; Fig. 3 only shows it.  Reading used here (stated in
docs/paper-notes.md (robot, trajectory)): the joints rest at the IK solution q̄ of each waypoint
during its window (Table 1), and between the end t_a of one window and the start t_b of the next move
along the joint-space cubic with zero end velocities,

    q(t) = q̄_a + (q̄_b - q̄_a) (3 s² - 2 s³),  s = (t - t_a) / (t_b - t_a),

i.e. the Hermite interpolation through the waypoints' IK that stops in each window with zero
velocity.  A periodic motion returns after the last window to the first one (the gap wraps around
t = T); a non-periodic one (task.periodic: false) rests at its first window's angles before that window
and at its last window's after it, so its ends may differ.  Because each segment is one cubic, the Hermite node vector X (30)-(35)
built from its node values and slopes represents it exactly for any N_t whose nodes contain the
window edges.
"""

from __future__ import annotations

import numpy as np

from pnsa_cli.trajectory.hermite_traj import StopWindow, TimeGrid, node_vector, window_node_indices


def _state(t: float, windows: list[StopWindow], T: float, periodic: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and velocities of the initial trajectory at time t in [0, T]."""
    ws = sorted(windows, key=lambda w: w.t1)
    for w in ws:
        if w.t1 - 1e-12 <= t <= w.t2 + 1e-12:
            return np.asarray(w.q_bar, float), np.zeros(len(w.q_bar))
    m = len(ws)
    if not periodic:  # no segment wraps around t = T: rest at the nearer end's window
        if t < ws[0].t1:
            return np.asarray(ws[0].q_bar, float), np.zeros(len(ws[0].q_bar))
        if t > ws[-1].t2:
            return np.asarray(ws[-1].q_bar, float), np.zeros(len(ws[-1].q_bar))
        m -= 1
    for a in range(m):
        wa, wb = ws[a], ws[(a + 1) % m]
        ta = wa.t2
        tb = wb.t1 if a + 1 < m else wb.t1 + T  # wrap-around segment of the periodic motion
        tt = t if (a + 1 < m or t >= ta) else t + T
        if ta < tt < tb:
            s = (tt - ta) / (tb - ta)
            dq = np.asarray(wb.q_bar, float) - np.asarray(wa.q_bar, float)
            return wa.q_bar + dq * (3 * s**2 - 2 * s**3), dq * (6 * s - 6 * s**2) / (tb - ta)
    raise ValueError(f"time {t} s is not covered by the windows and their connecting segments")


def initial_trajectory(windows: list[StopWindow], grid: TimeGrid, periodic: bool = True) -> np.ndarray:
    """Node vector X (35) of the initial trajectory (module docstring) on ``grid``, periodic (2) or not.

    Raises ValueError if a window edge is not a node time (see window_node_indices) or if a periodic
    trajectory's first and last windows disagree at t = 0 / t = T (by more than parameterize allows).
    """
    if not windows:
        raise ValueError("the initial trajectory needs at least one stop window")
    for w in windows:
        window_node_indices(w, grid)
    ws = sorted(windows, key=lambda w: w.t1)
    for a, b in zip(ws[:-1], ws[1:], strict=False):
        if b.t1 <= a.t2:
            raise ValueError(
                f"windows {a.name} and {b.name} overlap or touch; the initial trajectory needs a gap to move"
            )
    q_nodes, qd_nodes = zip(*(_state(float(t), ws, grid.T, periodic) for t in grid.t_nodes), strict=False)
    q_nodes, qd_nodes = np.array(q_nodes), np.array(qd_nodes)
    if periodic:
        # the same absolute 1e-12 as parameterize's periodicity (2): np.allclose's relative 1e-5 took ends 1e-7
        # apart as equal, and the node copied below then missed the last window's angle by that much
        gap = np.abs(np.asarray(ws[0].q_bar, float) - np.asarray(ws[-1].q_bar, float))
        if ws[0].t1 <= 0.0 and ws[-1].t2 >= grid.T and np.any(gap > 1e-12):
            raise ValueError(
                f"{ws[0].name} at t = 0 and {ws[-1].name} at t = T have different joint angles; the motion is not periodic"
            )
        # the node at T equals the node at 0
        q_nodes[-1], qd_nodes[-1] = q_nodes[0], qd_nodes[0]
    return node_vector(q_nodes, qd_nodes, grid.dt)
