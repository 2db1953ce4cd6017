"""TorqueMap interpolation and the state-space right-hand sides of (1)-(2), (10)-(11), Section III."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from pnsa_cli.dynamics.models import (
    PNSAParams,
    SEAParams,
    TorqueMap,
    VSAParams,
    pnsa_minimal_rhs,
    sea_rhs,
    torque_map_rhs,
    vsa_rhs,
)
from pnsa_cli.mechanisms import actuators

from .conftest import K0, K1, K3, closed_form_torque


def test_bicubic_map_reproduces_minimal_pnsa_exactly(minimal_map):
    # f is cubic in q and linear in q_m; a not-a-knot interpolating bicubic spline reproduces it
    # exactly, so off-grid values and the derivative must match to rounding.
    q = np.array([-1.23, -0.31, 0.017, 0.5, 1.41])
    qm = np.array([0.013, 0.37, 0.6, 0.81, 0.99])
    exact = actuators.pnsa_minimal_force(q, qm, K0, K1, K3)
    assert np.max(np.abs(minimal_map.torque(q, qm) - exact)) < 1e-11
    k_exact = actuators.pnsa_minimal_stiffness(q, qm, K0, K1, K3)
    assert np.max(np.abs(minimal_map.stiffness(q, qm) - k_exact)) < 1e-10


def test_closed_form_map_interpolation_error(closed_form_map):
    # Non-polynomial in q_m (1/delta_m); grid 41 x 45: error of cubic splines ~ h^4 f'''' is small.
    q = np.linspace(-0.39, 0.39, 17)
    qm = np.linspace(0.41, 0.94, 17)
    Q, QM = np.meshgrid(q, qm, indexing="ij")
    exact = closed_form_torque(Q, QM)
    err = np.abs(closed_form_map.torque(Q, QM) - exact)
    scale = np.abs(exact).max(axis=0)  # largest |torque| at each q_m
    # measured: 5.3e-3 relative at q_m = 0.94, next to the grid edge where delta_m -> 0.015 makes k_I1
    # vary fastest; far smaller below q_m = 0.8
    assert (err / scale).max() < 1e-2
    assert (err / scale)[:, qm < 0.8].max() < 1e-5


@settings(max_examples=25, deadline=None)
@given(i=st.integers(0, 40), j=st.integers(0, 44))
def test_map_interpolates_grid_nodes(closed_form_map, i, j):
    q, qm = closed_form_map.q[i], closed_form_map.q_m[j]
    assert abs(closed_form_map.torque(q, qm) - closed_form_torque(q, qm)) < 1e-10


def test_potential_matches_quadrature(closed_form_map):
    # V(q) = -int_0^q f_a ds, exact spline antiderivative vs adaptive quadrature of the interpolant
    qm = 0.713
    for q in (-0.35, 0.1, 0.3):
        ref, _ = quad(lambda s: float(closed_form_map.torque(s, qm)), 0.0, q, epsabs=1e-13, epsrel=1e-13)
        assert abs(closed_form_map.potential(q, qm) - (-ref)) < 1e-11


def test_motor_force_zero_without_grid():
    q = np.linspace(-1, 1, 5)
    qm = np.linspace(0, 1, 6)
    m = TorqueMap(q, qm, np.zeros((5, 6)))
    assert not m.has_motor_force
    assert np.all(m.motor_force(np.array([0.2, 0.3]), np.array([0.5, 0.5])) == 0.0)


def test_map_validation():
    q = np.linspace(-1, 1, 5)
    qm = np.linspace(0, 1, 6)
    with pytest.raises(ValueError):
        TorqueMap(q, qm, np.zeros((6, 5)))
    with pytest.raises(ValueError):
        TorqueMap(q[::-1], qm, np.zeros((5, 6)))
    with pytest.raises(ValueError):
        TorqueMap(q, qm, np.full((5, 6), np.nan))
    with pytest.raises(ValueError):
        TorqueMap(q[:3], qm, np.zeros((3, 6)))
    m = TorqueMap(q, qm, np.zeros((5, 6)))
    assert bool(m.contains(0.5, 0.5)) and not bool(m.contains(1.5, 0.5))


def test_rhs_match_hand_evaluation():
    # (1)-(2) with (7) at an arbitrary state, evaluated by hand
    p = VSAParams(alpha=3.0, beta=0.5, k_0=2.0, k_1=4.0)
    x = [0.1, -0.2, 0.3, 0.05, 0.7, -0.1]
    d = vsa_rhs(p, lambda t: (0.4, 0.9))(0.0, x)
    f = -(2.0 + 4.0 * 0.7) * (0.1 - 0.3)
    assert d == pytest.approx(
        [-0.2, f - 0.5 * -0.2, 0.05, 9 * (0.4 - 0.3) - 6 * 0.05, -0.1, 9 * (0.9 - 0.7) - 6 * -0.1]
    )
    # (10)-(11) with (13)-(14) after the step: u = q - k_d (q - q_d)/k_0
    s = SEAParams(alpha=3.0, beta=0.5, k_0=2.0)
    x = [0.1, -0.2, 0.3, 0.05]
    d = sea_rhs(s, k_d=5.0, q_d=0.4)(1.0, x)
    u = 0.1 - 5.0 * (0.1 - 0.4) / 2.0
    assert d == pytest.approx([-0.2, -2.0 * (0.1 - 0.3) + 0.1, 0.05, 9 * (u - 0.3) - 6 * 0.05])
    # before the step u = q
    d0 = sea_rhs(s, k_d=5.0, q_d=0.4, t_step=2.0)(1.0, x)
    assert d0[3] == pytest.approx(9 * (0.1 - 0.3) - 6 * 0.05)
    # minimal PNSA
    pp = PNSAParams(alpha=3.0, beta=0.5, k_0=K0, k_1=K1, k_3=K3)
    d = pnsa_minimal_rhs(pp, lambda t: 0.2)(0.0, x)
    assert d[1] == pytest.approx(-(K0 + K1 * 0.3) * 0.1 + K3 * 0.1**3 + 0.1)


def test_torque_map_rhs_includes_inertia_and_load(minimal_map):
    rhs = torque_map_rhs(minimal_map, J=0.5, b=0.2, q_m_of_t=lambda t: 0.3, load=lambda q: 1.5)
    d = rhs(0.0, [0.4, 1.0])
    f = actuators.pnsa_minimal_force(0.4, 0.3, K0, K1, K3)
    assert d[1] == pytest.approx((f + 1.5 - 0.2) / 0.5, rel=1e-10)
    with pytest.raises(ValueError):
        torque_map_rhs(minimal_map, J=0.0, b=0.2, q_m_of_t=lambda t: 0.3)
