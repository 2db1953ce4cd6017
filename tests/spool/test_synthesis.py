"""Spool synthesis (S1)-(S10): hand-solved spools, independent geometry checks, failures, invariants."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from pnsa_cli.errors import NumericsError
from pnsa_cli.spool.synthesis import LinearSpring, spring_for_max_radius, synthesize_spool


def _q_in(msg: str) -> float:
    """The joint angle an error message names ('q = <value> rad')."""
    m = re.search(r"q = (-?[0-9.eE+-]+) rad", msg)
    assert m, msg
    return float(m.group(1))


def smooth_tau(phi):
    # a positive, smooth, clearly nonlinear restoring torque [Nm]
    return 1.0 + 0.4 * np.sin(1.5 * phi) + 0.2 * phi


# ---------------------------------------------------------------------------------------- closed forms


def test_constant_force_spring_and_constant_torque_give_a_circle():
    # k_s = 0: F = F_0 (S3), r = tau/F_0 (S4), r' = 0 so psi' = 1 and the envelope (S8) is a circle.
    tau, F_0 = 0.6, 20.0
    s = synthesize_spool(np.array([0.0, 2.0]), np.array([tau, tau]), LinearSpring(0.0, F_0, 0.15), joint="j")
    R = tau / F_0
    assert np.max(np.abs(s.moment_arm - R)) < 1e-15
    assert np.max(np.abs(s.radius - R)) < 1e-15
    assert np.max(np.abs(s.curvature_radius - R)) < 1e-14
    assert np.max(np.abs(s.force - F_0)) == 0.0
    # delta = W / F_0 = tau (phi - phi_min) / F_0 = R (phi - phi_min): the wound arc length
    assert np.max(np.abs(s.elongation - R * s.phi)) < 1e-15


def test_linear_spring_with_linear_torque_gives_a_circle():
    # Hand-solved (S14): a circle of radius R winds delta = R (phi - phi_0), so F = F_0 + k_s R (phi - phi_0)
    # and tau = F R = R F_0 + k_s R^2 (phi - phi_0); the synthesis must return that circle.
    R, F_0, k_s, phi0 = 0.03, 20.0, 500.0, -0.7
    phi = np.linspace(phi0, phi0 + 2.0, 9)
    tau = R * F_0 + k_s * R * R * (phi - phi0)
    s = synthesize_spool(phi, tau, LinearSpring(k_s, F_0, 0.15), joint="j")
    assert np.max(np.abs(s.moment_arm - R)) < 1e-15
    assert np.max(np.abs(s.radius - R)) < 1e-15
    assert np.max(np.abs(s.curvature_radius - R)) < 1e-13
    assert np.max(np.abs(s.elongation - R * (s.phi - phi0))) < 1e-15
    assert np.max(np.abs(s.force - (F_0 + k_s * R * (s.phi - phi0)))) < 1e-12
    # the polygon: arc points on the circle, hub closure strictly inside it, O inside the part
    r_poly = np.hypot(s.outline_x, s.outline_y)
    assert np.all(r_poly <= R * (1 + 1e-15))
    assert s.hub_radius == pytest.approx(0.5 * R)


def test_constant_torque_with_linear_spring_matches_closed_form():
    # (S3)-(S4) by hand for constant tau: W = tau (phi - phi_0), r = tau / sqrt(F_0^2 + 2 k_s tau (phi - phi_0))
    tau, F_0, k_s = 1.0, 30.0, 400.0
    s = synthesize_spool(np.array([0.0, 1.5]), np.array([tau, tau]), LinearSpring(k_s, F_0, 0.2), joint="j")
    r = tau / np.sqrt(F_0**2 + 2 * k_s * tau * s.phi)
    assert np.max(np.abs(s.moment_arm - r) / r) < 1e-14
    # and the elongation solves F_0 delta + k_s delta^2 / 2 = W  (S1)-(S2)
    d = s.elongation
    assert np.max(np.abs(F_0 * d + 0.5 * k_s * d * d - tau * s.phi)) < 1e-13


def test_energy_equals_quadrature_of_target_torque():
    # (S2) against adaptive quadrature of the analytic profile (the synthesis integrates a spline of it)
    phi = np.linspace(-1.0, 1.0, 201)
    s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(800.0, 40.0, 0.15), joint="j")
    for i in (100, 400, 720):
        W = quad(smooth_tau, phi[0], s.phi[i])[0]
        assert s.energy[i] == pytest.approx(W, rel=1e-8)
        d = s.elongation[i]
        assert 40.0 * d + 0.5 * 800.0 * d * d == pytest.approx(s.energy[i], rel=1e-12)


# ------------------------------------------------------------------------ envelope, independent checks


def _line_intersections(s):
    n = np.stack([np.cos(s.normal_angle), np.sin(s.normal_angle)], axis=1)
    A = np.stack([n[:-1], n[1:]], axis=1)  # (m-1, 2, 2): rows are the two lines' normals
    b = np.stack([s.moment_arm[:-1], s.moment_arm[1:]], axis=1)
    return np.linalg.solve(A, b[..., None])[..., 0]


@pytest.mark.parametrize("k_s", [0.0, 300.0, 1500.0])
def test_envelope_is_the_limit_of_neighbouring_cable_lines(k_s):
    # Independent of (S8): the envelope point is the limit of the intersection of two neighbouring
    # cable lines x.n(theta_i) = r_i. Midpoint error is O(h^2), so doubling the grid must quarter it.
    phi = np.linspace(-1.0, 1.0, 201)
    errs = []
    for n_points in (361, 721):
        s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k_s, 40.0, 0.15), joint="j", n_points=n_points)
        X = _line_intersections(s)
        mid = 0.5 * np.stack([s.x[:-1] + s.x[1:], s.y[:-1] + s.y[1:]], axis=1)
        errs.append(np.max(np.linalg.norm(X - mid, axis=1)) / s.max_radius)
    assert errs[1] < 1e-5
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_curvature_radius_matches_finite_differences_of_the_outline():
    # (S9) against rho = dx/dtheta . t(theta) by central differences of the contact points (S8)
    phi = np.linspace(-1.0, 1.0, 201)
    s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(300.0, 40.0, 0.15), joint="j", n_points=4001)
    dx, dy = np.gradient(s.x, s.normal_angle), np.gradient(s.y, s.normal_angle)
    rho_fd = -dx * np.sin(s.normal_angle) + dy * np.cos(s.normal_angle)
    inner = slice(2, -2)
    rel = np.abs(rho_fd - s.curvature_radius)[inner] / np.abs(s.curvature_radius[inner])
    assert np.max(rel) < 1e-4


def test_cable_lines_are_tangent_to_the_outline_at_the_contact_point():
    # each contact point lies on its cable line, and the outline tangent there is the line direction
    phi = np.linspace(-1.0, 1.0, 201)
    s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(300.0, 40.0, 0.15), joint="j", n_points=4001)
    c, sn = np.cos(s.normal_angle), np.sin(s.normal_angle)
    assert np.max(np.abs(s.x * c + s.y * sn - s.moment_arm)) < 1e-15
    tx, ty = np.gradient(s.x), np.gradient(s.y)
    cosang = np.abs(tx * c + ty * sn) / np.hypot(tx, ty)
    assert np.max(cosang[1:-1]) < 1e-6


def test_world_cable_line_passes_through_the_anchor():
    # rotate each contact point by phi into the world: the line to A = (d, 0) is at distance r from O
    phi = np.linspace(-1.0, 1.0, 101)
    d = 0.15
    s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(300.0, 40.0, d), joint="j")
    Tx = np.cos(s.phi) * s.x - np.sin(s.phi) * s.y
    Ty = np.sin(s.phi) * s.x + np.cos(s.phi) * s.y
    dist = np.abs((Tx - d) * 0.0 - Ty * (0.0 - d)) / np.hypot(Tx - d, Ty)  # |AT x AO| / |AT|
    assert np.max(np.abs(dist - s.moment_arm)) < 1e-15
    assert np.all(Ty > 0)  # the cable leaves on the y > 0 side of OA (top tangent)


# --------------------------------------------------------------------------------------------- failures


def test_torque_crossing_zero_makes_the_cable_slack_and_names_joint_and_angle():
    phi = np.linspace(-1.0, 1.0, 81)
    with pytest.raises(NumericsError, match=r"slack.*joint 'elbow'") as e:
        synthesize_spool(phi, 0.3 - phi, LinearSpring(300.0, 40.0, 0.15), joint="elbow", gear=2.0)
    # the first non-positive grid point: phi just at or above 0.3, reported as q = phi / gear
    assert _q_in(str(e.value)) == pytest.approx(0.15, abs=2.0 / 720)


def test_zero_preload_makes_the_cable_slack_at_the_first_angle():
    phi = np.linspace(0.0, 1.0, 11)
    with pytest.raises(NumericsError, match=r"slack: spring force 0 N .*joint 'wrist'") as e:
        synthesize_spool(phi, np.ones_like(phi), LinearSpring(300.0, 0.0, 0.15), joint="wrist")
    assert _q_in(str(e.value)) == 0.0


def test_sharp_torque_bump_gives_a_concave_outline_named_at_the_bump():
    # a narrow torque bump: r'' << 0 at its top, so rho = p + p'' < 0 there (S9)
    phi = np.linspace(-1.0, 1.0, 401)
    tau = 1.0 + 0.8 * np.exp(-((phi - 0.4) / 0.05) ** 2)
    with pytest.raises(NumericsError, match=r"not convex.*joint 'shoulder'") as e:
        synthesize_spool(phi, tau, LinearSpring(0.0, 40.0, 0.15), joint="shoulder")
    assert abs(_q_in(str(e.value)) - 0.4) < 0.1


def test_more_than_one_turn_self_intersects():
    # constant torque, constant force: a circle whose normal sweeps the spool angle range, here > 2 pi
    phi = np.array([0.0, 7.0])
    with pytest.raises(NumericsError, match=r"self-intersects: the cable wraps a full turn.*joint 'j'") as e:
        synthesize_spool(phi, np.array([0.6, 0.6]), LinearSpring(0.0, 20.0, 0.15), joint="j")
    assert _q_in(str(e.value)) == pytest.approx(2 * np.pi - 0.05, abs=7.0 / 720)


def test_expanding_spiral_cable_cuts_through_the_outline():
    # k_s = 0 and tau ~ exp(b phi): a logarithmic spiral, locally convex (rho = (1 + b^2) p / ... > 0),
    # but after ~1.6 turns of pi its outer part crosses the first cable line.
    phi = np.linspace(0.0, 5.5, 200)
    tau = 0.2 * np.exp(0.35 * phi)
    with pytest.raises(NumericsError, match=r"self-intersects: the cable line at .* cuts through"):
        synthesize_spool(phi, tau, LinearSpring(0.0, 40.0, 0.5), joint="j")


def test_radius_bounds_are_enforced():
    phi = np.linspace(-1.0, 1.0, 101)
    spring = LinearSpring(300.0, 40.0, 0.15)
    s = synthesize_spool(phi, smooth_tau(phi), spring, joint="j")
    with pytest.raises(NumericsError, match=r"exceeds the bound 0.02 m at q = .* of joint 'j'"):
        synthesize_spool(phi, smooth_tau(phi), spring, joint="j", r_max=0.02)
    with pytest.raises(NumericsError, match=r"moment arm .* is below the bound"):
        synthesize_spool(phi, smooth_tau(phi), spring, joint="j", r_min=float(np.max(s.moment_arm)) * 0.99)
    # the anchor clearance: a soft spring makes the spool too large for d
    with pytest.raises(NumericsError, match=r"anchor"):
        synthesize_spool(phi, smooth_tau(phi), LinearSpring(0.0, 8.0, 0.15), joint="j")


# ------------------------------------------------------------------------------------------ invariants


@settings(max_examples=25, deadline=None)
@given(s=st.floats(0.05, 20.0), k_s=st.floats(0.0, 2000.0), F_0=st.floats(30.0, 100.0))
def test_similarity_scaling_of_stiffness_preload_and_anchor(s, k_s, F_0):
    # (S15): (k_s, F_0, d) -> (s k_s, sqrt(s) F_0, d / sqrt(s)) scales F by sqrt(s), r by 1/sqrt(s),
    # keeps r/d and hence theta (S6) and psi' (S7): every length of the spool scales by 1/sqrt(s).
    phi = np.linspace(-1.0, 1.0, 41)
    a = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k_s, F_0, 0.15), joint="j", n_points=181)
    b = synthesize_spool(phi, smooth_tau(phi), LinearSpring(s * k_s, np.sqrt(s) * F_0, 0.15 / np.sqrt(s)),
                         joint="j", n_points=181)
    scale = a.max_radius
    assert np.max(np.abs(b.x * np.sqrt(s) - a.x)) < 1e-12 * scale
    assert np.max(np.abs(b.y * np.sqrt(s) - a.y)) < 1e-12 * scale
    assert np.max(np.abs(b.elongation * np.sqrt(s) - a.elongation)) < 1e-12 * scale + 1e-15
    assert np.allclose(b.normal_angle, a.normal_angle, rtol=0, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.05, 20.0), k_s=st.floats(0.0, 2000.0))
def test_torque_and_spring_scaled_together_leave_the_geometry(a, k_s):
    # (S16): (tau, F_0, k_s) -> a (tau, F_0, k_s) gives F -> a F (S3) and r = tau/F unchanged
    phi = np.linspace(-1.0, 1.0, 41)
    A = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k_s, 40.0, 0.15), joint="j", n_points=181)
    B = synthesize_spool(phi, a * smooth_tau(phi), LinearSpring(a * k_s, a * 40.0, 0.15), joint="j", n_points=181)
    assert np.max(np.abs(B.outline_x - A.outline_x)) < 1e-12 * A.max_radius
    assert np.max(np.abs(B.outline_y - A.outline_y)) < 1e-12 * A.max_radius


@settings(max_examples=25, deadline=None)
@given(phi0=st.floats(-3.0, 3.0))
def test_shifting_the_angle_range_rotates_the_outline(phi0):
    # theta = alpha - phi (S6): the same torque samples placed at phi + phi0 give the outline rotated by -phi0
    phi = np.linspace(-1.0, 1.0, 41)
    A = synthesize_spool(phi, smooth_tau(phi), LinearSpring(300.0, 40.0, 0.15), joint="j", n_points=181)
    B = synthesize_spool(phi + phi0, smooth_tau(phi), LinearSpring(300.0, 40.0, 0.15), joint="j", n_points=181)
    c, s = np.cos(-phi0), np.sin(-phi0)
    assert np.max(np.abs(B.x - (c * A.x - s * A.y))) < 1e-12
    assert np.max(np.abs(B.y - (s * A.x + c * A.y))) < 1e-12


@settings(max_examples=20, deadline=None)
@given(k1=st.floats(0.0, 1000.0), dk=st.floats(1.0, 1000.0))
def test_stiffer_spring_never_lengthens_the_moment_arm(k1, dk):
    # (S3)-(S4): r = tau / sqrt(F_0^2 + 2 k_s W) with W >= 0 decreases in k_s at every angle
    phi = np.linspace(-1.0, 1.0, 41)
    A = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k1, 40.0, 0.15), joint="j", n_points=181)
    B = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k1 + dk, 40.0, 0.15), joint="j", n_points=181)
    assert np.all(B.moment_arm <= A.moment_arm * (1 + 1e-15))
    assert B.moment_arm[0] == A.moment_arm[0]  # W = 0 at phi_min: the arm there is tau/F_0 whatever k_s


# --------------------------------------------------------------------------------------------- sizing


def test_fixed_preload_sizing_hits_the_target_and_orders_the_sizes():
    # With F_0 fixed the arm at phi_min is tau(-1) / F_0 = 1.60 / 60 = 27 mm whatever k_s (S15), so
    # reachable targets lie above that; a smaller spool needs a stiffer spring.
    phi = np.linspace(-1.0, 1.0, 101)
    tau = smooth_tau(phi) * 4.0
    F_0, d = 60.0, 0.25
    ks = []
    for target in (0.093, 0.06, 0.04):
        spring = spring_for_max_radius(phi, tau, d, target, F_0=F_0, joint="j")
        assert spring.F_0 == F_0 and spring.d == d
        s = synthesize_spool(phi, tau, spring, joint="j")
        assert s.max_radius == pytest.approx(target, rel=1e-8)
        ks.append(spring.k_s)
    assert ks[0] < ks[1] < ks[2]


def test_fixed_pre_extension_sizing_spans_the_papers_93_to_19_mm():
    # Sec. 6 / ref. [36] Fig. 6: one spring profile realised by spools of 93 mm down to 19 mm max radius.
    # With a fixed pre-extension x_0 (F_0 = k_s x_0) every arm shrinks with k_s, so the whole range is
    # reachable; here the pair's spool 1 of w = 2 sin 2q - 0.5 q with n = 2.
    q = np.linspace(-1.0, 1.0, 81)
    w = 2.0 * np.sin(2.0 * q) - 0.5 * q
    c = max(0.0, w.max()) + 0.1 * np.abs(w).max()
    phi, tau = 2.0 * q, (c - w) / 2.0
    ks = []
    for target in (0.093, 0.05, 0.019):
        spring = spring_for_max_radius(phi, tau, 0.25, target, x_0=0.05, joint="j", gear=2.0)
        assert spring.F_0 == pytest.approx(0.05 * spring.k_s, rel=1e-15)
        s = synthesize_spool(phi, tau, spring, joint="j", gear=2.0)
        assert s.max_radius == pytest.approx(target, rel=1e-8)
        ks.append(spring.k_s)
    assert ks[0] < ks[1] < ks[2]


def test_unreachable_radius_raises():
    phi = np.linspace(-1.0, 1.0, 101)
    with pytest.raises(NumericsError, match=r"no spring stiffness gives joint 'j' a spool of max radius 0.005 m"):
        spring_for_max_radius(phi, smooth_tau(phi), 0.15, 0.005, F_0=40.0, joint="j")
    with pytest.raises(ValueError, match="exactly one"):
        spring_for_max_radius(phi, smooth_tau(phi), 0.15, 0.05, F_0=40.0, x_0=0.01, joint="j")


@pytest.mark.parametrize("k_s", [0.0, 300.0, 1500.0])
def test_outline_polygon_is_simple_convex_ccw_and_holds_the_axis(k_s):
    # the part that gets cut: counter-clockwise, convex at every vertex, exterior angles summing to
    # exactly one turn (so it cannot cross itself), and the axis O strictly inside
    phi = np.linspace(-1.0, 1.0, 101)
    s = synthesize_spool(phi, smooth_tau(phi), LinearSpring(k_s, 40.0, 0.15), joint="j")
    x, y = s.outline_x, s.outline_y
    ex, ey = np.roll(x, -1) - x, np.roll(y, -1) - y
    turn = np.arctan2(ex * np.roll(ey, -1) - ey * np.roll(ex, -1), ex * np.roll(ex, -1) + ey * np.roll(ey, -1))
    assert np.all(turn > -1e-12)
    assert np.sum(turn) == pytest.approx(2 * np.pi, abs=1e-9)
    # O on the inner side of every edge, by at least the hub radius minus the chord sag
    dist_O = (ex * (0 - y) - ey * (0 - x)) / np.hypot(ex, ey)
    assert np.min(dist_O) > 0.9 * s.hub_radius
    # the clamp vertex is the phi_min contact point
    assert (x[s.clamp_index], y[s.clamp_index]) == (s.x[0], s.y[0])
