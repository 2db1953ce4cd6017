"""Braun 2018 closed forms (23), (27), (28), C.3 against independent computations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms import closed_form as cf

# Prototype values of Fig. 5 and Fig. 6; a and e are the spec's choices (not in the paper).
LEAF = cf.LeafParams(L0=0.077, E=200e9, I=11.6e-12, k_e=1360.0, F_e0=70.0, a=0.0286, e=0.020)
CAM = cf.CamParams(R=0.016, r=0.006, k_c=21900.0)


def test_leaf_stiffness_term_is_a_cantilever_with_a_rigid_arm():
    """(23)'s elastic term is a^2 / compliance of a cantilever of length L with a rigid arm e at its tip.

    Independent route: the unit-load method, compliance = int_0^L (L + e - x)^2 / EI dx, by quadrature.
    """
    EI = LEAF.E * LEAF.I
    for q_m in (0.0, 0.3, 0.6, 0.9):
        L = LEAF.L0 * (1 - q_m)
        compliance, _ = quad(lambda x: (L + LEAF.e - x) ** 2 / EI, 0.0, L)  # noqa: B023 - used at once
        expected = LEAF.a * LEAF.F_e0 + LEAF.a**2 / compliance
        assert cf.k_I1(q_m, LEAF) == pytest.approx(expected, rel=1e-12)


def test_slope_28_matches_a_central_difference_of_23():
    q_m = np.linspace(0.0, 0.95, 40)
    h = 1e-6
    numeric = (cf.k_I1(q_m + h, LEAF) - cf.k_I1(q_m - h, LEAF)) / (2 * h)
    np.testing.assert_allclose(cf.dk_I1_dq_m(q_m, LEAF), numeric, rtol=1e-7)


def test_q_m0_C3_is_the_root_of_the_stiffness_at_the_origin():
    root = brentq(lambda s: cf.k_a0(s, LEAF, CAM), 0.0, 0.99, xtol=1e-14)
    assert cf.q_m0(LEAF, CAM) == pytest.approx(root, abs=1e-12)


def test_q_m0_refuses_a_design_without_negative_stiffness():
    strong_pretension = cf.LeafParams(**{**LEAF.__dict__, "F_e0": 500.0})
    with pytest.raises(NumericsError, match="pretension"):
        cf.q_m0(strong_pretension, CAM)


def test_cam_stiffness_27_is_the_linear_coefficient_of_26():
    """(27) is printed separately from (26); both must give the same k_II1 (f_II ~ -k_II1 q)."""
    q = 1e-4
    slope = -(cf.f_II(q, CAM) - cf.f_II(-q, CAM)) / (2 * q)
    assert slope == pytest.approx(cf.k_II1(CAM), rel=1e-7)
    assert cf.k_II1(CAM) < 0


def test_cam_stiffness_value_for_the_prototype():
    # By hand: 5/512 * 21900 * 0.016^2 * (13 + 8*0.375)^2 / 1.375 = 2.5 * 21900 * 2.56e-4 / 1.375
    assert cf.k_II1(CAM) == pytest.approx(-2.5 * 21900 * 2.56e-4 / 1.375, rel=1e-12)


@given(
    q_m=st.floats(0.0, 0.99),
    q=st.floats(-0.3, 0.3),
)
@settings(max_examples=60, deadline=None)
def test_torque_is_odd_and_vanishes_at_the_origin(q_m, q):
    """C.1 and the odd symmetry f_a(q) = -f_a(-q) of Section III."""
    f = lambda x: cf.f_I(x, q_m, LEAF) + cf.f_II(x, CAM)  # noqa: E731
    assert f(0.0) == 0.0
    assert f(q) == pytest.approx(-f(-q), abs=1e-12)


def test_cubic_equilibria_are_roots_and_stable():
    k_1, k_3 = -2.0, -30.0  # negative stiffness, softening: mode II of Section III
    plus, minus = cf.cubic_equilibria(k_1, k_3)
    f = lambda q: -k_1 * q + k_3 * q**3  # noqa: E731
    assert f(plus) == pytest.approx(0.0, abs=1e-12) and minus == -plus
    h = 1e-6
    stiffness = -(f(plus + h) - f(plus - h)) / (2 * h)
    assert stiffness == pytest.approx(-2 * k_1, rel=1e-6)  # positive: stable
    none_plus, _ = cf.cubic_equilibria(2.0, -30.0)
    assert np.isnan(none_plus)


def test_delta_m_vanishes_when_no_active_leaf_is_left():
    assert cf.delta_m(1.0, LEAF) == pytest.approx(0.0, abs=1e-15)
