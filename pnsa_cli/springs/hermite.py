"""Piecewise cubic Hermite interpolation on a uniform grid: spring torques w_i(q_i) and joint trajectories q_i(t).

Schmit & Okada 2012, Section 3, equations (15)-(26) (spring torque profile over the joint range) and
(30)-(33) (joint trajectory over time) use the same scheme, so one basis serves both:

* The interval [x_min, x_max] is split into N equal subintervals of length dx, giving the N+1 nodes
  x_j = (j-1) dx + x_min, j = 1..N+1, with x_{N+1} = x_max exactly  (15)/(30).
* On the subinterval [x_j, x_{j+1}) with local coordinate rho = (x - x_j)/dx in [0, 1)  (21) the
  interpolant is  alpha f_{j+1} + beta f_j + (gamma s_{j+1} + delta s_j) dx  (16) with the cubic Hermite
  weights (17)-(20).
* The parameter vector is y = [f_1, s_1 dx, ..., f_{N+1}, s_{N+1} dx]  (25) (values and dx-scaled
  slopes, so all entries share one unit), and the interpolant is psi(x)^T y  (24), (26).

x == x_max belongs to the last subinterval with rho = 1  (21), (23). The derivatives are those of the
same interpolant: d psi/dx = psi'(rho)/dx  (65)-(69) and d2 psi/dx2 = psi''(rho)/dx^2. The second
derivative jumps at interior nodes; at a node it is taken from the subinterval to the right (the node
belongs to [x_j, x_{j+1}) by (23)), except x_max which belongs to the last subinterval.

Points outside [x_min, x_max] raise ValueError; points within HERMITE_RANGE_REL_TOL * (x_max - x_min)
outside (rounding of a range computed from the samples themselves) are clamped onto the boundary.
All outputs are dense numpy arrays.
"""

from __future__ import annotations

import numpy as np

from pnsa_cli.tolerances import HERMITE_RANGE_REL_TOL


def _check_grid(x_min: float, x_max: float, n_intervals: int) -> tuple[float, float, int]:
    x_min = float(x_min)
    x_max = float(x_max)
    if not (np.isfinite(x_min) and np.isfinite(x_max)):
        raise ValueError(f"interpolation range [{x_min}, {x_max}] must be finite")
    if not x_max > x_min:
        raise ValueError(f"interpolation range needs x_max > x_min, got [{x_min}, {x_max}]")
    if isinstance(n_intervals, bool) or int(n_intervals) != n_intervals or int(n_intervals) < 1:
        raise ValueError(f"n_intervals must be a positive integer, got {n_intervals!r}")
    return x_min, x_max, int(n_intervals)


def node_positions(x_min: float, x_max: float, n_intervals: int) -> np.ndarray:
    """Interpolation nodes x_j = (j-1) dx + x_min, j = 1..N+1, with the last node exactly x_max  (15)/(30).

    Parameters
    ----------
    x_min, x_max : float
        Ends of the interpolation range (rad for a spring, s for a trajectory).
    n_intervals : int
        Number N of equal subintervals.

    Returns
    -------
    np.ndarray of shape (N+1,), same unit as x_min.
    """
    x_min, x_max, n = _check_grid(x_min, x_max, n_intervals)
    dx = (x_max - x_min) / n
    x = x_min + dx * np.arange(n + 1, dtype=float)  # (15)
    x[-1] = x_max
    return x


def locate(x, x_min: float, x_max: float, n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """Subinterval index j (0-based) and local coordinate rho in [0, 1] of each point  (21), (23).

    Parameters
    ----------
    x : array_like, shape (m,)
        Points (same unit as x_min).
    x_min, x_max, n_intervals
        The grid, as in node_positions.

    Returns
    -------
    (j, rho): integer array (m,) with 0 <= j <= N-1 and float array (m,) with rho in [0, 1]; rho == 1
    only at x == x_max (the last node belongs to the last subinterval).
    """
    x_min, x_max, n = _check_grid(x_min, x_max, n_intervals)
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        x = x.reshape(1)
    if x.ndim != 1:
        raise ValueError(f"x must be one-dimensional, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.isfinite(x))[0])
        raise ValueError(f"x[{bad}] = {x[bad]} is not finite")
    slack = HERMITE_RANGE_REL_TOL * (x_max - x_min)
    outside = (x < x_min - slack) | (x > x_max + slack)
    if np.any(outside):
        bad = int(np.flatnonzero(outside)[0])
        raise ValueError(
            f"x[{bad}] = {x[bad]!r} lies outside the interpolation range [{x_min!r}, {x_max!r}]"
        )
    x = np.clip(x, x_min, x_max)
    dx = (x_max - x_min) / n
    s = (x - x_min) / dx
    j = np.clip(np.floor(s).astype(np.int64), 0, n - 1)
    rho = s - j  # (21): rho = (x - x_min)/dx mod 1, and rho(x_max) = 1
    rho = np.clip(rho, 0.0, 1.0)
    rho[x == x_max] = 1.0
    return j, rho


def local_weights(rho, derivative: int = 0) -> np.ndarray:
    """Hermite weights [beta, delta, alpha, gamma] of (17)-(20), or their rho-derivatives (66)-(69).

    The column order is the order in which the weights multiply [f_j, s_j dx, f_{j+1}, s_{j+1} dx].

    Parameters
    ----------
    rho : array_like, shape (m,)
        Local coordinate in [0, 1] (dimensionless).
    derivative : int
        0, 1, 2 or 3: order of the derivative with respect to rho.

    Returns
    -------
    np.ndarray of shape (m, 4), dimensionless.
    """
    r = np.asarray(rho, dtype=float)
    one = np.ones_like(r)
    if derivative == 0:
        beta = 2 * r**3 - 3 * r**2 + 1  # (18)
        delta = r * (r - 1) ** 2  # (20)
        alpha = r**2 * (3 - 2 * r)  # (17)
        gamma = r**2 * (r - 1)  # (19)
    elif derivative == 1:
        beta = 6 * r * (r - 1)  # (67)
        delta = 3 * r**2 - 4 * r + 1  # (69)
        alpha = 6 * r * (1 - r)  # (66)
        gamma = 3 * r**2 - 2 * r  # (68)
    elif derivative == 2:
        beta = 12 * r - 6
        delta = 6 * r - 4
        alpha = 6 - 12 * r
        gamma = 6 * r - 2
    elif derivative == 3:
        beta = 12 * one
        delta = 6 * one
        alpha = -12 * one
        gamma = 6 * one
    else:
        raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
    return np.stack([beta, delta, alpha, gamma], axis=-1)


def hermite_basis(x, x_min: float, x_max: float, n_intervals: int, derivative: int = 0) -> np.ndarray:
    """Rows psi(x_r)^T of the Hermite interpolant, or of its first/second derivative in x  (24)-(26), (65).

    Parameters
    ----------
    x : array_like, shape (m,)
        Evaluation points in [x_min, x_max] (rad for a spring range, s for a trajectory).
    x_min, x_max : float
        Ends of the interpolation range, same unit as x.
    n_intervals : int
        Number N of equal subintervals.
    derivative : int
        0 (value), 1 (d/dx) or 2 (d2/dx2).

    Returns
    -------
    np.ndarray of shape (m, 2*(N+1)): row r holds the weights of the parameter vector
    [f_1, s_1 dx, ..., f_{N+1}, s_{N+1} dx]  (25) giving the interpolant (derivative=0, unit of f),
    its slope (derivative=1, unit of f per unit of x) or its curvature (derivative=2, per unit of x^2)
    at x_r. Dense.
    """
    if derivative not in (0, 1, 2):
        raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
    x_min, x_max, n = _check_grid(x_min, x_max, n_intervals)
    j, rho = locate(x, x_min, x_max, n)
    dx = (x_max - x_min) / n
    w = local_weights(rho, derivative) / dx**derivative  # (65): psi' = psi'(rho)/dx
    m = j.shape[0]
    out = np.zeros((m, 2 * (n + 1)))
    rows = np.arange(m)[:, None]
    cols = 2 * j[:, None] + np.arange(4)[None, :]  # (26): node j gets beta/delta, node j+1 alpha/gamma
    out[rows, cols] = w
    return out


def hermite_interpolate(y, x, x_min: float, x_max: float, n_intervals: int, derivative: int = 0) -> np.ndarray:
    """Evaluate the interpolant psi(x)^T y (or its derivative) at the points x  (24).

    Parameters
    ----------
    y : array_like, shape (2*(N+1),)
        Parameters [f_1, s_1 dx, ..., f_{N+1}, s_{N+1} dx]  (25).
    x, x_min, x_max, n_intervals, derivative
        As in hermite_basis.

    Returns
    -------
    np.ndarray of shape (m,).
    """
    y = np.asarray(y, dtype=float)
    if y.shape != (2 * (int(n_intervals) + 1),):
        raise ValueError(f"y must have shape ({2 * (int(n_intervals) + 1)},), got {y.shape}")
    return hermite_basis(x, x_min, x_max, n_intervals, derivative) @ y


def hermite_parameters(f, dfdx, x_min: float, x_max: float, n_intervals: int) -> np.ndarray:
    """Parameter vector (25) of the interpolant with values f and slopes dfdx at the N+1 nodes.

    Parameters
    ----------
    f : array_like, shape (N+1,)
        Values at the nodes (unit of f).
    dfdx : array_like, shape (N+1,)
        Slopes at the nodes (unit of f per unit of x).

    Returns
    -------
    np.ndarray of shape (2*(N+1),): [f_1, s_1 dx, ..., f_{N+1}, s_{N+1} dx].
    """
    x_min, x_max, n = _check_grid(x_min, x_max, n_intervals)
    f = np.asarray(f, dtype=float)
    dfdx = np.asarray(dfdx, dtype=float)
    if f.shape != (n + 1,) or dfdx.shape != (n + 1,):
        raise ValueError(f"f and dfdx must have shape ({n + 1},), got {f.shape} and {dfdx.shape}")
    dx = (x_max - x_min) / n
    y = np.empty(2 * (n + 1))
    y[0::2] = f
    y[1::2] = dfdx * dx  # (25): slopes enter scaled by dx
    return y
