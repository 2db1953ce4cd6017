"""Hermite basis (15)-(26), (30)-(33), (65)-(69) checked against independent constructions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.springs.hermite import (
    hermite_basis,
    hermite_interpolate,
    hermite_parameters,
    local_weights,
    locate,
    node_positions,
)

ranges = st.tuples(
    st.floats(-5.0, 5.0, allow_nan=False), st.floats(0.1, 10.0, allow_nan=False)
).map(lambda t: (t[0], t[0] + t[1]))


def _cubic_from_endpoints(f0, f1, d0, d1):
    """Monomial coefficients (highest first) of the cubic p on [0,1] with p(0)=f0, p(1)=f1, p'(0)=d0, p'(1)=d1,
    obtained by solving the 4x4 interpolation system (independent of the closed forms (17)-(20))."""
    M = np.array([[0, 0, 0, 1], [1, 1, 1, 1], [0, 0, 1, 0], [3, 2, 1, 0]], dtype=float)
    return np.linalg.solve(M, np.array([f0, f1, d0, d1], dtype=float))


def test_local_weights_match_solved_hermite_system():
    # (17)-(20) and their derivatives (66)-(69) against cubics obtained by solving the interpolation system.
    rho = np.linspace(0.0, 1.0, 41)
    # order [beta, delta, alpha, gamma] multiplies [f_j, s_j dx, f_j+1, s_j+1 dx]
    unit = [(1, 0, 0, 0), (0, 0, 1, 0), (0, 1, 0, 0), (0, 0, 0, 1)]
    for col, (f0, f1, d0, d1) in enumerate(unit):
        c = _cubic_from_endpoints(f0, f1, d0, d1)
        for d in range(4):
            expected = np.polyval(np.polyder(c, d) if d else c, rho)
            np.testing.assert_allclose(local_weights(rho, d)[:, col], expected, atol=1e-13)


def test_node_positions_uniform_and_exact_end():
    x = node_positions(-0.3, 1.7, 7)
    assert x.shape == (8,)
    assert x[0] == -0.3 and x[-1] == 1.7  # (15): q_{N+1} = q_max exactly
    np.testing.assert_allclose(np.diff(x), 2.0 / 7, rtol=1e-13)


@settings(max_examples=60, deadline=None)
@given(
    rng=ranges,
    n=st.integers(1, 12),
    coeffs=st.lists(st.floats(-3, 3, allow_nan=False), min_size=4, max_size=4),
)
def test_cubics_are_reproduced_exactly(rng, n, coeffs):
    # A global cubic is C1 piecewise cubic, so the interpolant of its node values/slopes is the cubic itself.
    x_min, x_max = rng
    c = np.array(coeffs)
    nodes = node_positions(x_min, x_max, n)
    y = hermite_parameters(np.polyval(c, nodes), np.polyval(np.polyder(c), nodes), x_min, x_max, n)
    x = np.linspace(x_min, x_max, 57)
    scale = 1 + np.max(np.abs(c)) * (1 + max(abs(x_min), abs(x_max))) ** 3
    for d in range(3):
        exact = np.polyval(np.polyder(c, d) if d else c, x)
        np.testing.assert_allclose(hermite_interpolate(y, x, x_min, x_max, n, d), exact, atol=1e-10 * scale)


@settings(max_examples=40, deadline=None)
@given(rng=ranges, n=st.integers(1, 10), seed=st.integers(0, 2**32 - 1))
def test_derivatives_match_finite_differences(rng, n, seed):
    # derivative=1 and 2 are the x-derivatives of the same interpolant (central differences, h^2 error).
    x_min, x_max = rng
    y = np.random.default_rng(seed).normal(size=2 * (n + 1))
    dx = (x_max - x_min) / n
    # points strictly inside subintervals, away from the nodes where d2 jumps
    x = (x_min + dx * (np.arange(n)[:, None] + np.array([0.21, 0.5, 0.77])[None, :])).ravel()
    h = 1e-4 * dx
    for d in (1, 2):
        fd = (hermite_interpolate(y, x + h, x_min, x_max, n, d - 1)
              - hermite_interpolate(y, x - h, x_min, x_max, n, d - 1)) / (2 * h)
        an = hermite_interpolate(y, x, x_min, x_max, n, d)
        scale = np.max(np.abs(y)) / dx**d
        np.testing.assert_allclose(an, fd, atol=1e-6 * scale)


def test_interpolation_property_and_c1_continuity():
    x_min, x_max, n = -1.0, 2.0, 6
    rng = np.random.default_rng(3)
    f, s = rng.normal(size=n + 1), rng.normal(size=n + 1)
    y = hermite_parameters(f, s, x_min, x_max, n)
    nodes = node_positions(x_min, x_max, n)
    np.testing.assert_allclose(hermite_interpolate(y, nodes, x_min, x_max, n), f, atol=1e-14)
    np.testing.assert_allclose(hermite_interpolate(y, nodes, x_min, x_max, n, 1), s, atol=1e-12)
    eps = 1e-9
    inner = nodes[1:-1]
    for d in (0, 1):
        left = hermite_interpolate(y, inner - eps, x_min, x_max, n, d)
        right = hermite_interpolate(y, inner + eps, x_min, x_max, n, d)
        np.testing.assert_allclose(left, right, atol=1e-7)


def test_last_node_belongs_to_last_interval():
    # (21), (23): rho(q_max) = 1 and chi_N(q_max) = 1
    n = 5
    j, rho = locate([0.0, 1.0, 3.0], 0.0, 3.0, n)
    assert list(j) == [0, 1, 4] and rho[0] == 0.0 and rho[2] == 1.0
    row = hermite_basis([3.0], 0.0, 3.0, n)[0]
    expected = np.zeros(2 * (n + 1))
    expected[-2] = 1.0  # alpha(1) = 1 on f_{N+1}; all other weights vanish
    np.testing.assert_allclose(row, expected, atol=1e-15)
    row2 = hermite_basis([3.0], 0.0, 3.0, n, derivative=2)[0]
    assert np.all(row2[:-4] == 0) and np.any(row2[-4:] != 0)


def test_partition_of_unity_and_shape():
    B = hermite_basis(np.linspace(0, 1, 33), 0.0, 1.0, 4)
    assert B.shape == (33, 10)
    np.testing.assert_allclose(B[:, 0::2].sum(axis=1), 1.0, atol=1e-14)


def test_outside_range_raises_and_rounding_is_clamped():
    with pytest.raises(ValueError, match=r"x\[1\]"):
        hermite_basis([0.5, 1.0 + 1e-6], 0.0, 1.0, 3)
    with pytest.raises(ValueError):
        hermite_basis([-1e-3], 0.0, 1.0, 3)
    B = hermite_basis([1.0 + 1e-14, -1e-14], 0.0, 1.0, 3)
    np.testing.assert_allclose(B, hermite_basis([1.0, 0.0], 0.0, 1.0, 3), atol=0)
    with pytest.raises(ValueError):
        hermite_basis([0.5], 1.0, 1.0, 3)
    with pytest.raises(ValueError):
        hermite_basis([0.5], 0.0, 1.0, 0)
    with pytest.raises(ValueError):
        hermite_basis([0.5], 0.0, 1.0, 3, derivative=3)
    with pytest.raises(ValueError):
        hermite_basis([np.nan], 0.0, 1.0, 3)
