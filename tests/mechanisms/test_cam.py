"""Exact cam model (24)-(25) against the printed closed forms (26)-(27) and an energy derivation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from pnsa_cli.mechanisms import cam
from pnsa_cli.mechanisms.closed_form import CamParams, k_II1, k_II3

PROTO = CamParams(R=0.016, r=0.006, k_c=21900.0)  # Fig. 6 caption


def _odd_fit(q, f):
    A = np.vstack([q, q**3, q**5, q**7]).T
    return np.linalg.lstsq(A, f, rcond=None)[0]


def test_profile_is_circle_offset_five_eighths_R():
    # (24) at theta - q = 0 and pi gives the largest and smallest radius; a circle of radius R with
    # centre offset d has rho_max = d + R, rho_min = R - d, so d = 5R/8 (not 3R/8, which is rho_min).
    rho_max = cam.cam_profile(0.0, 0.0, PROTO)
    rho_min = cam.cam_profile(np.pi, 0.0, PROTO)
    assert rho_max == pytest.approx(13.0 / 8.0 * PROTO.R, rel=1e-15)
    assert rho_min == pytest.approx(3.0 / 8.0 * PROTO.R, rel=1e-15)
    assert cam.cam_offset(PROTO) == pytest.approx((rho_max - rho_min) / 2.0, rel=1e-15)
    # every point of (24) lies at distance R from the offset centre
    th = np.linspace(0.0, 2.0 * np.pi, 73)
    rho = cam.cam_profile(th, 0.4, PROTO)
    d = cam.cam_offset(PROTO)
    dist = np.hypot(rho * np.cos(th) - d * np.cos(0.4), rho * np.sin(th) - d * np.sin(0.4))
    np.testing.assert_allclose(dist, PROTO.R, rtol=1e-13)


@pytest.mark.parametrize("q", [0.0, 0.05, 0.3, -0.7, 1.2])
def test_closed_form_contact_solves_corrected_25(q):
    # independent: Newton on the sign-corrected (25) with the profile (24)
    th1, th2, cq = cam.solve_contact(q, PROTO, guess=(0.5 * q, 0.3 * q, 1.9))
    s = cam.cam_state(q, PROTO)
    assert th1 == pytest.approx(float(s.theta_1), abs=1e-11)
    assert th2 == pytest.approx(float(s.theta_2), abs=1e-11)
    assert cq == pytest.approx(float(s.c), rel=1e-12)


def test_printed_25_has_no_solution_at_origin():
    # printed third line s = tan(theta_2) needs theta_2 = pi/2 at q = 0 (vertical tangent, s -> inf),
    # but the printed first line, rho sin(0) - r sin(theta_2) = 0, then gives r = 0.
    s0 = cam.cam_profile_slope(1e-9, 0.0, PROTO)
    assert abs(s0) > 1e6
    assert abs(PROTO.r * np.sin(np.arctan(s0))) == pytest.approx(PROTO.r, rel=1e-9)


def test_slope_at_origin_equals_27():
    # analytic stiffness of the exact model at q = 0 versus (27): an algebraic identity, so only
    # rounding separates them
    s = cam.cam_state(0.0, PROTO)
    assert float(s.k_II) == pytest.approx(k_II1(PROTO), rel=1e-13)
    # and the central difference of the exact torque
    h = 1e-5
    fd = -(cam.cam_state(h, PROTO).f_II - cam.cam_state(-h, PROTO).f_II) / (2 * h)
    assert float(fd) == pytest.approx(k_II1(PROTO), rel=1e-9)


def test_cubic_of_printed_moment_is_26_and_energy_cubic_differs():
    q = np.linspace(-0.08, 0.08, 17)
    s = cam.cam_state(q, PROTO)
    k1e, k3e, *_ = _odd_fit(q, s.f_II)
    k1p, k3p, *_ = _odd_fit(q, s.f_II_printed)
    # printed moment (1/2) k_c c^2 sin 2theta_2 expands to exactly (26): fit error ~1e-9 (q^9 truncation)
    assert -k1p == pytest.approx(k_II1(PROTO), rel=1e-9)
    assert k3p == pytest.approx(k_II3(PROTO), rel=1e-7)
    # the energy-consistent torque expands to k_II3_energy, 28.5 % smaller in magnitude than (26)
    assert k3e == pytest.approx(cam.k_II3_energy(PROTO), rel=1e-7)
    d_over_D = cam.cam_offset(PROTO) / (PROTO.R + PROTO.r)
    assert k_II3(PROTO) == pytest.approx(cam.k_II3_energy(PROTO) + k_II1(PROTO) * d_over_D**2, rel=1e-13)
    assert abs(k3e - k3p) / abs(k3p) > 0.2


@settings(max_examples=40, deadline=None)
@given(q=st.floats(-2.5, 2.5), R=st.floats(0.005, 0.05), rho=st.floats(0.0, 1.0))
def test_torque_is_minus_dV_dq(q, R, rho):
    c = CamParams(R=R, r=rho * R, k_c=21900.0)
    h = 1e-6
    dV = (cam.cam_state(q + h, c).V - cam.cam_state(q - h, c).V) / (2 * h)
    s = cam.cam_state(q, c)
    scale = c.k_c * c.R**2
    assert float(s.f_II) == pytest.approx(-float(dV), abs=1e-8 * scale)
    # analytic stiffness against a central difference of the torque
    dk = -(cam.cam_state(q + h, c).f_II - cam.cam_state(q - h, c).f_II) / (2 * h)
    assert float(s.k_II) == pytest.approx(float(dk), abs=1e-7 * scale)


def test_work_equals_energy_drop_and_printed_moment_does_not():
    # quadrature of the torque from 0 to q equals V(0) - V(q) for the energy form only
    q1 = 0.9
    W, _ = quad(lambda x: float(cam.cam_state(x, PROTO).f_II), 0.0, q1, epsabs=1e-13)
    Wp, _ = quad(lambda x: float(cam.cam_state(x, PROTO).f_II_printed), 0.0, q1, epsabs=1e-13)
    dV = float(cam.cam_state(0.0, PROTO).V - cam.cam_state(q1, PROTO).V)
    assert W == pytest.approx(dV, rel=1e-10)
    assert abs(Wp - dV) / dV > 0.02


def test_force_balance_on_roller_gives_energy_torque():
    # roller on a guide along the line of centres: normal force N with N cos(theta_2) = k_c c, acting
    # on the line through the roller centre at angle theta_2, whose distance from the axis is c sin(theta_2)
    q = np.linspace(-1.5, 1.5, 31)
    s = cam.cam_state(q, PROTO)
    N = PROTO.k_c * s.c / np.cos(s.theta_2)
    np.testing.assert_allclose(N * s.c * np.sin(s.theta_2), s.f_II, rtol=1e-12, atol=1e-14)


def test_odd_symmetry_and_sign():
    q = np.linspace(0.01, 2.0, 40)
    s_p = cam.cam_state(q, PROTO)
    s_m = cam.cam_state(-q, PROTO)
    np.testing.assert_allclose(s_m.f_II, -s_p.f_II, rtol=1e-13)
    assert np.all(s_p.f_II > 0)  # "pushes the output away from the origin"
