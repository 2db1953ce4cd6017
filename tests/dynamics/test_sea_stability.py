"""SEA stiffness limits (15), (16): eigenvalue search vs Routh-Hurwitz vs passivity vs the printed bounds."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.dynamics.sea_stability import (
    destabilising_environment,
    hurwitz_stable,
    k_max_contact,
    k_max_free,
    k_max_stable,
    min_port_resistance,
    port_impedance,
    port_resistance_dc,
    routh_hurwitz_bound_free,
    sea_characteristic_coefficients,
    sea_stability_table,
    sea_state_matrix,
    spectral_abscissa,
)
from pnsa_cli.mechanisms import actuators

pos = st.floats(0.05, 100.0)
GRID = [(5.0, 2.0, 10.0), (1.0, 0.1, 1000.0), (80.0, 20.0, 1.0), (20.0, 5.0, 100.0), (2.0, 30.0, 3.0)]


@settings(max_examples=40, deadline=None)
@given(a=pos, b=pos, k0=pos, kd=st.floats(0.01, 500.0), ke=st.floats(0.0, 100.0))
def test_hand_characteristic_polynomial_matches_state_matrix(a, b, k0, kd, ke):
    # the hand-derived coefficients vs the characteristic polynomial of the state matrix (numpy)
    num = np.poly(sea_state_matrix(a, b, k0, kd, k_e=ke))
    hand = sea_characteristic_coefficients(a, b, k0, kd, k_e=ke)
    scale = np.abs(hand).max()
    assert np.max(np.abs(num - hand)) / scale < 1e-9


@pytest.mark.parametrize("a,b,k0", GRID)
def test_free_bound_eigenvalues_vs_routh_hurwitz_vs_printed(a, b, k0):
    k_eig = k_max_free(a, b, k0)
    k_rh = routh_hurwitz_bound_free(a, b, k0)
    assert k_eig == pytest.approx(k_rh, rel=1e-9)  # two independent routes agree (measured < 1e-12)
    assert k_eig == pytest.approx(float(actuators.sea_bound_free(a, b, k0)), rel=1e-9)  # (15) is right
    # the Hurwitz test flips across the bound
    assert hurwitz_stable(sea_characteristic_coefficients(a, b, k0, 0.999 * k_eig))
    assert not hurwitz_stable(sea_characteristic_coefficients(a, b, k0, 1.001 * k_eig))
    assert spectral_abscissa(sea_state_matrix(a, b, k0, 1.001 * k_eig)) > 0.0


def test_port_impedance_matches_hand_formula():
    # Z(s) = s + beta + (k_0 - alpha^2 (k_0 - k_d)/(s + alpha)^2)/s, derived from (10), (11), (13), (14)
    a, b, k0, kd = 5.0, 2.0, 10.0, 12.0
    w = np.array([0.05, 0.3, 1.0, 7.0, 40.0])
    s = 1j * w
    hand = s + b + (k0 - a**2 * (k0 - kd) / (s + a) ** 2) / s
    assert np.max(np.abs(port_impedance(a, b, k0, kd, w) - hand) / np.abs(hand)) < 1e-12
    # Re Z(j w) = beta + 2 alpha^3 (k_0 - k_d) / (alpha^2 + w^2)^2 and its w -> 0 limit
    assert np.allclose(hand.real, b + 2 * a**3 * (k0 - kd) / (a**2 + w**2) ** 2, rtol=1e-12)
    assert port_resistance_dc(a, b, k0, kd) == pytest.approx(b - 2 * (kd - k0) / a, rel=1e-10)
    r, w_min = min_port_resistance(a, b, k0, kd)
    assert w_min == 0.0 and r == pytest.approx(b - 2 * (kd - k0) / a, rel=1e-10)


@pytest.mark.parametrize("a,b,k0", GRID)
def test_contact_bound_is_printed_16(a, b, k0):
    k_c = k_max_contact(a, b, k0)
    assert k_c == pytest.approx(float(actuators.sea_bound_contact(a, b, k0)), rel=1e-9)
    assert k_c < k_max_free(a, b, k0)  # (16) < (15) for beta > 0


@pytest.mark.parametrize("a,b,k0", GRID[:3])
def test_above_contact_bound_a_passive_environment_destabilises(a, b, k0):
    # independent eigenvalue check: just above (16) build the mass-spring-damper that cancels Z at a low
    # frequency; with half its damping the coupled loop has a right-half-plane eigenvalue
    k_c = k_max_contact(a, b, k0)
    kd = 1.05 * k_c
    assert kd < k_max_free(a, b, k0)  # the free loop is still stable
    omega = 1e-2 * a
    m_e, b_e, k_e = destabilising_environment(a, b, k0, kd, omega)
    assert min(m_e, b_e, k_e) >= 0.0
    lam = np.linalg.eigvals(sea_state_matrix(a, b, k0, kd, m_e, b_e, k_e))
    assert np.min(np.abs(lam - 1j * omega)) < 1e-6 * max(1.0, omega)  # pole on the axis at omega
    assert spectral_abscissa(sea_state_matrix(a, b, k0, kd, m_e, 0.5 * b_e, k_e)) > 0.0


@settings(max_examples=60, deadline=None)
@given(m_e=st.floats(0.0, 1e3), b_e=st.floats(0.0, 50.0), k_e=st.floats(0.0, 1e4))
def test_below_contact_bound_every_sampled_passive_environment_is_stable(m_e, b_e, k_e):
    a, b, k0 = 5.0, 2.0, 10.0
    kd = 0.98 * float(actuators.sea_bound_contact(a, b, k0))
    assert spectral_abscissa(sea_state_matrix(a, b, k0, kd, m_e, b_e, k_e)) < 0.0


def test_spring_environment_alone_never_reaches_16():
    # a pure spring environment is passive but far from the worst case: its own limit stays above (16)
    a, b, k0 = 5.0, 2.0, 10.0
    k16 = float(actuators.sea_bound_contact(a, b, k0))
    for k_e in (0.0, 1.0, 10.0, 100.0, 1e3):
        assert k_max_stable(a, b, k0, k_e=k_e) > k16


def test_table_reduced_grid_and_progress():
    calls = []
    t = sea_stability_table((1.0, 20.0), (0.5, 5.0), (2.0, 200.0), progress=lambda d, n: calls.append((d, n)))
    assert calls[-1] == (8, 8) and len(t.case) == 16
    assert set(t.case) == {"free", "contact"}
    assert t.max_rel_error_free < 1e-9 and t.max_rel_error_contact < 1e-9
    assert np.all(t.k_max_printed[t.case == "contact"] <= t.k_max_printed[t.case == "free"])


def test_invalid_parameters_raise():
    with pytest.raises(ValueError):
        k_max_free(1.0, 0.0, 1.0)
    with pytest.raises(ValueError):
        destabilising_environment(5.0, 2.0, 10.0, 12.0, 1.0)  # k_d < (16): passive, nothing to build
