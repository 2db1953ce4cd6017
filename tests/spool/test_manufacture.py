"""A machinist's checks on the spool part: good designs pass, deliberately bad ones fail saying where,
and the capstan friction's torque against independent computations (solve_ivp, the forward model)."""

from __future__ import annotations

import re
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from pnsa_cli.spool.forward import forward_design
from pnsa_cli.spool.manufacture import (
    bend_radius,
    friction_torque_error,
    no_self_intersection,
    pair_friction_torque_error,
    wall_thickness,
    wrap_convex,
)
from pnsa_cli.spool.part import Bore, anchor_outline, bore_outline, groove_bottom
from pnsa_cli.spool.synthesis import LinearSpring, synthesize_spool

BEND_RADIUS = 5e-3  # a 1 mm fibre cable's bend radius, ~5 diameters (steel cable would need ~20)
MIN_WALL = 1e-3  # three 0.4 mm perimeters of an FDM print, or a safe milled web


def phi_in(message: str) -> float:
    m = re.search(r"phi = (-?[0-9.eE+-]+) rad", message)
    assert m, message
    return float(m.group(1))


def dented(s, phi0: float, depth: float = 3e-4, width: float = 0.05):
    """The pitch curve pushed inward along its normal by a Gaussian dent at phi0 [rad] (depth [m])."""
    g = depth * np.exp(-(((s.phi - phi0) / width) ** 2))
    return s.x - g * np.cos(s.normal_angle), s.y - g * np.sin(s.normal_angle)


# ------------------------------------------------------------------------------------------------ good designs


@pytest.mark.parametrize("which", ["spool1", "spool2"])
def test_a_good_pair_passes_every_check(made_pair, made_part, which):
    s = getattr(made_pair, which)
    for check in (wrap_convex(s.phi, s.x, s.y), bend_radius(s.phi, s.x, s.y, BEND_RADIUS),
                  no_self_intersection(s.outline_x, s.outline_y)):
        assert check.passed, check.message
    g = groove_bottom(s, made_part.cable_radius)
    assert no_self_intersection(g.x, g.y).passed
    holes = {"bore": bore_outline(made_part.bore), "anchor pocket": anchor_outline(s, made_part)}
    w = wall_thickness(g.x, g.y, holes, MIN_WALL)
    assert w.passed, w.message
    assert w.value > MIN_WALL


def test_bend_radius_is_the_synthesised_curvature_radius(made_pair):
    # Menger curvature of three samples against the closed form (S9) at the interior samples (the
    # circle through three points needs both neighbours; spool 1 is tightest at its first sample, so
    # the check sees the second): O(h^2) apart, h = 4/720 rad, measured 3.6e-5 relative at worst
    # point by point and 1.8e-6 at the minimum; 1e-4 leaves margin yet catches an O(h) slip (~5e-3).
    s = made_pair.spool1
    c = bend_radius(s.phi, s.x, s.y, BEND_RADIUS)
    interior = s.curvature_radius[1:-1]
    assert c.value == pytest.approx(np.min(interior), rel=1e-4)
    # and where: at the synthesis' tightest interior point (within a few samples: the minimum is smooth)
    assert abs(c.index - (1 + int(np.argmin(interior)))) <= 3
    assert phi_in(c.message) == pytest.approx(c.phi, abs=1e-5)


def test_bend_radius_of_a_sampled_circle_is_exact():
    # Points on a circle: the circle through any three of them is the circle itself (to rounding).
    R = 0.02
    phi = np.linspace(0.0, 3.0, 200)
    x, y = R * np.cos(-phi), R * np.sin(-phi)  # clockwise with phi, as a synthesised arc
    c = bend_radius(phi, x, y, 0.01)
    assert c.passed and c.value == pytest.approx(R, rel=1e-12)
    assert wrap_convex(phi, x, y).value == pytest.approx(3.0 / 199, rel=1e-12)  # each edge turns by the step


# ----------------------------------------------------------------------------------------------- bad designs


def test_a_concave_wrap_fails_where_the_dent_is(made_pair):
    s = made_pair.spool1
    x, y = dented(s, 0.5)
    c = wrap_convex(s.phi, x, y)
    assert not c.passed and c.value < 0.0
    # the dent's curvature is most concave at its centre: reported within one grid step (4/720 rad)
    assert abs(c.phi - 0.5) <= 4.0 / 720 + 1e-12
    assert phi_in(c.message) == pytest.approx(c.phi, abs=1e-5)
    assert "turns inward" in c.message
    assert c.point == (float(x[c.index]), float(y[c.index]))


def test_a_dent_the_cable_never_reaches_passes(made_pair):
    # the cable wraps from the clamp (phi = -2) to the contact point of the largest angle visited
    s = made_pair.spool1
    x, y = dented(s, 1.5)
    assert wrap_convex(s.phi, x, y, phi_visited=(-2.0, 1.0)).passed
    assert not wrap_convex(s.phi, x, y, phi_visited=(-2.0, 1.6)).passed
    with pytest.raises(ValueError, match="synthesised range"):
        wrap_convex(s.phi, x, y, phi_visited=(-2.0, 2.5))


def test_a_radius_under_the_bend_radius_fails_there(made_pair):
    s = made_pair.spool1
    rho_min = float(np.min(s.curvature_radius[1:-1]))  # the interior samples, as above
    c = bend_radius(s.phi, s.x, s.y, 1.2 * rho_min)
    assert not c.passed
    assert c.value == pytest.approx(rho_min, rel=1e-4)
    assert "under its" in c.message and f"bends to a {c.value * 1e3:.4g} mm radius at phi = " in c.message
    # a concave dent fails with a negative radius, whatever the limit
    x, y = dented(s, 0.5)
    d = bend_radius(s.phi, x, y, 1e-6)
    assert not d.passed and d.value < 0.0 and "concave" in d.message
    assert abs(d.phi - 0.5) <= 4.0 / 720 + 1e-12


def test_a_bow_tie_crosses_at_its_centre():
    x = np.array([0.0, 0.01, 0.01, 0.0])
    y = np.array([0.0, 0.01, 0.0, 0.01])
    c = no_self_intersection(x, y)
    assert not c.passed and c.value == 1.0
    assert c.point == pytest.approx((0.005, 0.005), abs=1e-15)
    assert "(5, 5) mm" in c.message and c.index == 0


def test_a_vertex_pulled_across_the_spool_makes_its_outline_cross(made_pair):
    s = made_pair.spool1
    x, y = s.outline_x.copy(), s.outline_y.copy()
    k = 300
    x[k], y[k] = -0.5 * x[k], -0.5 * y[k]  # the vertex jumps to the far side of the axis
    c = no_self_intersection(x, y)
    assert not c.passed and c.value >= 2  # each of its two new edges leaves the outline
    # the reported point lies on the first crossing edge, one of the pulled vertex's two edges or one they cross
    p = np.array(c.point)
    a, b = np.array([x[c.index], y[c.index]]), np.array([x[(c.index + 1) % x.size], y[(c.index + 1) % x.size]])
    e, f = b - a, p - a
    assert abs(e[0] * f[1] - e[1] * f[0]) / np.linalg.norm(e) < 1e-12
    assert f"edge {c.index}" in c.message


def brute_force_crossings(pts):
    """Pairs of non-adjacent edges of a closed integer polygon that meet, in exact rational arithmetic."""
    n = len(pts)

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (v > 0) - (v < 0)

    def on(a, b, c):
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    count = 0
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            a, b, c, d = pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]
            o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
            if (o1 * o2 < 0 and o3 * o4 < 0) or (o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d)) \
                    or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b)):
                count += 1
    return count


@pytest.mark.parametrize("seed", range(6))
def test_crossing_count_matches_exact_arithmetic_on_random_polygons(seed):
    # Random polygons on a small integer grid (many collinear and touching cases), counted by the
    # vectorised float test against a brute force in exact rationals.
    rng = np.random.default_rng(seed)
    pts = [tuple(Fraction(int(v)) for v in p) for p in rng.integers(0, 12, size=(25, 2))]
    while any(pts[i] == pts[(i + 1) % len(pts)] for i in range(len(pts))):
        pts = [tuple(Fraction(int(v)) for v in p) for p in rng.integers(0, 12, size=(25, 2))]
    xy = np.array([[float(a), float(b)] for a, b in pts]) * 1e-3
    assert no_self_intersection(xy[:, 0], xy[:, 1]).value == brute_force_crossings(pts)


def test_walls_of_a_round_part_are_the_radius_differences():
    # outer 10 mm radius, bore 4 mm diameter: 8 mm wall; a keyway 0.5 mm deep and 1 mm wide (0.25 of
    # the bore) comes nearest with its corners, hypot(2.5, 0.5) mm from the axis
    t = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)
    ox, oy = 0.01 * np.cos(t), 0.01 * np.sin(t)
    # the 2000-gon's chords come 0.01 (1 - cos(pi/2000)) = 1.2e-8 m nearer the axis than the circle
    w = wall_thickness(ox, oy, {"bore": bore_outline(Bore(4e-3, key="none"))}, MIN_WALL)
    assert w.passed and w.value == pytest.approx(8e-3, abs=2e-8)
    k = wall_thickness(ox, oy, {"bore": bore_outline(Bore(4e-3, key="keyway", depth=5e-4, angle=1.0))}, MIN_WALL)
    assert k.value == pytest.approx(0.01 - np.hypot(2.5e-3, 0.5e-3), abs=2e-8)
    # the thinnest wall is off one of the keyway's corners, in its direction (to one 2000-gon step)
    off = abs(np.arctan2(k.point[1], k.point[0]) - 1.0)
    assert off == pytest.approx(np.arctan2(0.5, 2.5), abs=2.0 * np.pi / 2000)


def test_a_wall_too_thin_fails_where_it_is(made_pair, made_part):
    s = made_pair.spool1
    g = groove_bottom(s, made_part.cable_radius)
    # the groove bottom's nearest point to the axis: on the closure chord, between two vertices
    A = np.column_stack([g.x, g.y])
    E = np.roll(A, -1, axis=0) - A
    t = np.clip(-np.sum(A * E, axis=1) / np.sum(E * E, axis=1), 0.0, 1.0)
    near = A + t[:, None] * E
    j = int(np.argmin(np.hypot(near[:, 0], near[:, 1])))
    r_in = float(np.hypot(*near[j]))
    # a bore leaving 0.3 mm to that point (the inscribed circle's contact)
    bore = Bore(2.0 * (r_in - 3e-4), key="none")
    w = wall_thickness(g.x, g.y, {"bore": bore_outline(bore)}, MIN_WALL)
    assert not w.passed
    # the nearest point of a 256-gon bore comes (r - r cos(pi/256)) = 0.5 um short of the circle
    assert w.value == pytest.approx(3e-4, abs=1e-6)
    assert np.hypot(w.point[0] - near[j, 0], w.point[1] - near[j, 1]) < 2e-4
    assert "0.3 mm" in w.message and "under" in w.message and "polar angle" in w.message


def test_a_bore_through_the_groove_and_a_pocket_into_the_bore_have_no_wall(made_pair, made_part):
    s = made_pair.spool1
    g = groove_bottom(s, made_part.cable_radius)
    big = wall_thickness(g.x, g.y, {"bore": bore_outline(Bore(16e-3, key="none"))}, MIN_WALL)
    assert not big.passed and big.value < 0.0 and "breaks through" in big.message
    t = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    pocket = (1e-3 * np.cos(t), 1e-3 * np.sin(t))  # a pocket drilled on the axis, through the 3 mm bore
    into = wall_thickness(g.x, g.y, {"bore": bore_outline(made_part.bore), "anchor pocket": pocket}, MIN_WALL)
    assert not into.passed and into.value < 0.0 and "runs into the anchor pocket" in into.message


# --------------------------------------------------------------------------------------------------- friction


def capstan_on_the_wrap(s, i: int, mu: float):
    """solve_ivp of the capstan equation along the wrapped pitch curve, from the contact point of
    phi[i] back to the clamp, with the friction fully holding (dT/ds = -mu kappa T towards the clamp),
    and the torque about O of the loads the cable puts on the spool (distributed + clamp)."""
    X, Y = CubicSpline(s.phi, s.x), CubicSpline(s.phi, s.y)

    def geometry(p):
        dx, dy, ddx, ddy = X(p, 1), Y(p, 1), X(p, 2), Y(p, 2)
        speed = np.hypot(dx, dy)
        kappa = np.abs(dx * ddy - dy * ddx) / speed**3
        return dx, dy, ddx, ddy, speed, kappa

    def rhs(p, T):
        *_, speed, kappa = geometry(p)
        return mu * kappa * speed * T  # T falls as phi falls towards the clamp

    F = s.force[i]
    sol = solve_ivp(rhs, (s.phi[i], s.phi[0]), [F], rtol=1e-9, atol=1e-12 * F, dense_output=True)
    p = np.linspace(s.phi[0], s.phi[i], 20001)
    T = sol.sol(p)[0]
    dx, dy, ddx, ddy, speed, kappa = geometry(p)
    tx, ty = dx / speed, dy / speed  # unit tangent towards the contact point
    dT = rhs(p, T)
    dtx = (ddx * speed**2 - dx * (dx * ddx + dy * ddy)) / speed**3
    dty = (ddy * speed**2 - dy * (dx * ddx + dy * ddy)) / speed**3
    gx, gy = dT * tx + T * dtx, dT * ty + T * dty  # d(T t)/dphi: the cable's load on the spool per radian
    moment = X(p) * gy - Y(p) * gx
    M = (X(p[0]) * T[0] * ty[0] - Y(p[0]) * T[0] * tx[0]) + np.trapezoid(moment, p)
    return T[0], M


@pytest.mark.parametrize("mu", [0.0, 0.15, 0.4])
def test_friction_on_the_wrap_sets_the_clamp_load_not_the_torque(made_pair, mu):
    # The derivation in friction_torque_error's docstring, checked numerically: the torque of every
    # load the wrapped cable puts on the spool is T_P r whatever the friction, and the clamp holds as
    # little as F exp(-mu wrap).
    s = made_pair.spool1
    i = 600
    c = friction_torque_error(s, mu, 0.01)
    T_clamp, M = capstan_on_the_wrap(s, i, mu)
    # the clamp: solve_ivp (RK45) to 1e-9 on a spline of the samples, the check's wrap from the normals (S6):
    # they agree to the spline's curvature and the solver's tolerance, measured 3e-8 (mu 0.15) and
    # 1.5e-7 (mu 0.4), asserted 1e-6
    assert T_clamp / s.force[i] == pytest.approx(c.clamp_ratio[i], rel=1e-6)
    # the torque: trapezoid of 20001 points on the spline's tangent at P, measured 1.2e-7 (5e-9 at mu = 0),
    # asserted 1e-6; friction that changed the torque would show at mu (~1e-1), not 1e-6
    assert abs(M) == pytest.approx(s.force[i] * s.moment_arm[i], rel=1e-6)


def test_friction_closed_form_on_a_circle():
    # constant force, constant torque: a circle of R = tau/F_0, the guide wrap beta = arcsin(R/d) at
    # every angle, so the worst error is winding's exp(mu beta) - 1 (larger than 1 - exp(-mu beta))
    tau, F_0, d, mu = 0.5, 25.0, 0.12, 0.2
    s = synthesize_spool(np.array([0.0, 3.0]), np.array([tau, tau]), LinearSpring(0.0, F_0, d), joint="j")
    c = friction_torque_error(s, mu, 0.01)
    beta = np.arcsin(tau / F_0 / d)
    assert c.value == pytest.approx(np.expm1(mu * beta), rel=1e-12)
    assert not c.passed and "winding" in c.message
    assert friction_torque_error(s, 0.0, 0.01).value == 0.0
    # a spring pulling at an angle bends the cable more (or less) over the guide
    assert friction_torque_error(s, mu, 0.01, spring_angle=0.3).value == pytest.approx(np.expm1(mu * (beta + 0.3)), rel=1e-12)


def forward_with_guide(spool, phi, mu):
    """Winding / unwinding torque from the forward model's cable geometry (forward.py), independent of
    the synthesis: force x arm of the polygon, and the guide's bend from the contact vertex's position."""
    f = forward_design(spool, phi)
    c, sn = np.cos(phi), np.sin(phi)
    px = c * spool.outline_x[f.contact_index] - sn * spool.outline_y[f.contact_index]
    py = sn * spool.outline_x[f.contact_index] + c * spool.outline_y[f.contact_index]
    beta = np.abs(np.arctan2(0.0 - py, spool.spring.d - px))  # the free span's heading at A, from +x
    return f.torque * np.exp(mu * beta), f.torque * np.exp(-mu * beta)


def test_pair_friction_against_the_forward_model(made_pair):
    mu = 0.1
    c = pair_friction_torque_error(made_pair, mu, 0.01)
    n, q = made_pair.n, c.angle
    w1, u1 = forward_with_guide(made_pair.spool1, n * q, mu)
    w2, u2 = forward_with_guide(made_pair.spool2, -n * q, mu)
    up, down = -n * (w1 - u2), -n * (u1 - w2)
    peak = np.max(np.abs(c.target))
    # the forward polygon misses the synthesis by 1.5e-6 of the peak between samples (test_pair); its
    # vertex sits on the cable line, so the bend agrees to the same order: 1e-5 of the peak
    assert np.max(np.abs(up - c.winding)) / peak < 1e-5
    assert np.max(np.abs(down - c.unwinding)) / peak < 1e-5
    e = max(np.max(np.abs(up - c.target)), np.max(np.abs(down - c.target))) / peak
    assert c.value == pytest.approx(e, rel=1e-4)
    # 6.6 % at mu = 0.1 (steel cable on a steel pin): over the spec's 1 %, and said so with where
    assert not c.passed and c.value > 0.05
    assert f"q = {q[c.index]:.6g} rad" in c.message and "increasing" in c.message
    # a pulley on bearings (equivalent mu ~ 1e-3) passes
    assert pair_friction_torque_error(made_pair, 1e-3, 0.01).passed
    # frictionless, the pair realises its design exactly: -n (tau_1 - tau_2) is the target w (S12)
    z = pair_friction_torque_error(made_pair, 0.0, 0.01)
    assert z.value == 0.0 and z.passed
    # (against the profile itself: linear interpolation of the 721-point designs, ~h^2 tau''/8 ~ 1e-5)
    assert np.max(np.abs(z.target - (2.0 * np.sin(2.0 * q) - 0.5 * q))) / peak < 1e-4
