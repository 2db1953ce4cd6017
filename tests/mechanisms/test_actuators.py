"""Minimal actuator laws of Braun 2018 Sections II-III against numeric derivatives."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.mechanisms import actuators as act


@given(q=st.floats(-1, 1), q_m=st.floats(0, 1))
@settings(max_examples=50, deadline=None)
def test_minimal_pnsa_stiffness_is_minus_the_torque_slope(q, q_m):
    """Regression for the printed '+ 3 k_3 q^2' of mode II (docs/paper-notes.md): the check is -df/dq."""
    k_0, k_1, k_3 = -3.0, 5.0, -20.0
    h = 1e-6
    slope = (act.pnsa_minimal_force(q + h, q_m, k_0, k_1, k_3) - act.pnsa_minimal_force(q - h, q_m, k_0, k_1, k_3)) / (2 * h)
    assert act.pnsa_minimal_stiffness(q, q_m, k_0, k_1, k_3) == pytest.approx(-slope, rel=1e-6, abs=1e-6)


def test_minimal_pnsa_nontrivial_equilibria_are_stable():
    """Section III mode II: q*_+- = +-sqrt((k_0 + k_1 q_m)/k_3) are stable, the origin unstable."""
    k_0, k_1, k_3, q_m = -3.0, 5.0, -20.0, 0.2
    q_star = np.sqrt((k_0 + k_1 * q_m) / k_3)
    assert act.pnsa_minimal_force(q_star, q_m, k_0, k_1, k_3) == pytest.approx(0.0, abs=1e-12)
    assert act.pnsa_minimal_stiffness(q_star, q_m, k_0, k_1, k_3) > 0
    assert act.pnsa_minimal_stiffness(0.0, q_m, k_0, k_1, k_3) < 0
    assert act.pnsa_minimal_q_m0(k_0, k_1) == pytest.approx(0.6)


def test_vsa_equilibrium_and_stiffness_8():
    """(8): q* = q_1m and k_a = k_0 + k_1 q_2m, from the force law (7) by root and derivative."""
    k_0, k_1, q_1m, q_2m = 2.0, 3.0, 0.4, 0.5
    assert act.vsa_force(q_1m, q_1m, q_2m, k_0, k_1) == 0.0
    h = 1e-6
    slope = (act.vsa_force(q_1m + h, q_1m, q_2m, k_0, k_1) - act.vsa_force(q_1m - h, q_1m, q_2m, k_0, k_1)) / (2 * h)
    assert -slope == pytest.approx(k_0 + k_1 * q_2m, rel=1e-9)


def test_sea_impedance_controller_sets_the_closed_loop_stiffness_12():
    """With q_m = u(q) in steady state, (12) gives k_a = -d f_a(q, u(q))/dq = k_d*, at q* = q_d*."""
    k_0, k_d, q_d = 4.0, 1.5, 0.3
    f = lambda q: act.sea_force(q, act.sea_impedance_control(q, k_0, k_d, q_d), k_0)  # noqa: E731
    h = 1e-6
    assert f(q_d) == pytest.approx(0.0, abs=1e-12)
    assert -(f(q_d + h) - f(q_d - h)) / (2 * h) == pytest.approx(k_d, rel=1e-8)
