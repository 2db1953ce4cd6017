"""Slider schedules of a fixed spring: closed-form inverses, saturation, branch choice, the origin, the exact map."""

import numpy as np
import pytest
from scipy.optimize import brentq

from pnsa_cli import tolerances as tol
from pnsa_cli.emulation.maps import ExactComposite, SliderDrive, Transmission
from pnsa_cli.emulation.schedule import emulate_spring
from pnsa_cli.errors import NumericsError

ONE = Transmission(1.0)
RNG = np.random.default_rng(15)


def cubic_spring(k, c):
    """w = -k q - c q^3 [Nm] and its slope."""
    return (lambda q: -k * q - c * q**3), (lambda q: -k - 3 * c * q**2)


def test_minimal_pnsa_schedule_is_the_closed_form_inverse(minimal):
    """f_a is linear in q_m: q_m = ((k_3 q^3 - w) / q - k_0) / k_1; nodes to the root tolerance, slopes to
    rounding, and the table between nodes within the 1e-7 it promises (checked on 200 random points)."""
    m, sp = minimal
    w, dw = cubic_spring(1.0, 0.8)
    s = emulate_spring(w, dw, (0.1, 1.0), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=9)
    exact = lambda q: m.root(q, w(q))
    assert s.reachable.all() and s.resolved.all() and s.stable.all()
    np.testing.assert_allclose(s.q_m, exact(s.q_j), rtol=0, atol=1e-9)
    # d/dq of the closed form: ((3 k3 q^2 - w') q - (k3 q^3 - w)) / (q^2 k1)
    dq_m = ((3 * m.k_3 * s.q_j**2 - dw(s.q_j)) * s.q_j - (m.k_3 * s.q_j**3 - w(s.q_j))) / (s.q_j**2 * m.k_1)
    np.testing.assert_allclose(s.slope_left, dq_m, rtol=1e-12)
    x = RNG.uniform(0.1, 1.0, 200)
    tau = m.torque(x, s.q_m_at(x))
    assert np.max(np.abs(tau - w(x))) <= 10 * tol.EMU_INTERP_RTOL * s.torque_scale
    assert np.max(np.abs(s.residual)) <= 1e-12


def test_saturation_reports_the_residual_and_a_kink_node_where_the_root_leaves_the_range(minimal):
    """w = -3 q needs q_m = 1 - 0.3 q^2, above q_m_max = 0.9 for q < sqrt(1/3): there the slider sits on
    the bound and the residual is f_a(q, 0.9) - w = 0.5 q - 1.5 q^3; the kink is at q = sqrt(1/3)."""
    m, sp = minimal
    w, dw = cubic_spring(3.0, 0.0)
    s = emulate_spring(w, dw, (0.05, 1.0), ONE, SliderDrive(L0=m.L0, q_m_max=0.9, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=9)
    sat = s.q_j < np.sqrt(1 / 3) - 1e-9
    assert not s.reachable[sat].any() and s.reachable[~sat].all()
    np.testing.assert_allclose(s.q_m[sat], 0.9, rtol=0, atol=0)
    np.testing.assert_allclose(s.residual[sat], 0.5 * s.q_j[sat] - 1.5 * s.q_j[sat] ** 3, rtol=1e-12)
    k = np.argmin(np.abs(s.q_j - np.sqrt(1 / 3)))
    assert abs(s.q_j[k] - np.sqrt(1 / 3)) <= 1e-10
    # one-sided slopes: flat on the bound, the root's slope -0.6 q on the other side
    assert s.slope_left[k] == 0.0 and s.slope_right[k] == pytest.approx(-0.6 * s.q_j[k], rel=1e-9)
    assert s.resolved.all()
    x = RNG.uniform(0.05, 1.0, 200)
    np.testing.assert_allclose(s.q_m_at(x), np.clip(1 - 0.3 * x**2, 0, 0.9), rtol=0, atol=1e-7)
    # the band edges bracket the target exactly where it is reachable
    inside = (s.target >= s.band_min - 1e-12) & (s.target <= s.band_max + 1e-12)
    np.testing.assert_array_equal(inside, s.reachable)


def test_branch_choice_prefers_the_stable_root_then_the_least_travel(fold):
    """Two slider positions give w = f_a(q, 0.85): 0.85 (k_a = 1.4 > 0) and 2q - 0.25, unstable
    (k_a < 0) for q < 0.375 and stable above. The stable one is taken where only it is stable, and
    kept where both are (least travel: the other would move the slider by 2 Delta q per step)."""
    m, sp = fold
    w = lambda q: m.torque(q, 0.85)
    dw = lambda q: -(m.k_0 + m.k_1 * 0.85) + 0 * q
    s = emulate_spring(w, dw, (0.15, 0.6), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=10)
    other = 2 * s.q_j - 0.25
    assert np.all(s.n_roots[other > 0.02] == 2)  # the choice was real at every such node
    assert np.all(m.k_0 + m.k_1 * other[s.q_j < 0.37] < 0)
    # the two branches cross at q = 0.55 (a double root, df_a/dq_m = 0): there the torque tolerance
    # 1e-10 Nm only pins q_m to ~1e-8
    np.testing.assert_allclose(s.q_m, 0.85, rtol=0, atol=1e-7)
    assert s.stable.all()
    # a load of -1.5 Nm/rad destabilises the 0.85 branch everywhere (k_joint 1.4 - 1.5 < 0) and leaves
    # the other stable only above q = 4.5 / 8; the least-travel path stays on 0.85 up to the crossing at
    # q = 0.55 and follows the other branch from there: continuous, and stable wherever anything is
    s2 = emulate_spring(w, dw, (0.15, 0.6), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=10,
                        load_stiffness=lambda q: -1.5 + 0 * q)
    lo, hi = s2.q_j <= 0.55, s2.q_j >= 0.55
    np.testing.assert_allclose(s2.q_m[lo], 0.85, atol=1e-7)
    np.testing.assert_allclose(s2.q_m[hi], 2 * s2.q_j[hi] - 0.25, atol=1e-7)
    assert s2.stable[s2.q_j > 4.5 / 8 + 1e-9].all() and not s2.stable[s2.q_j < 4.5 / 8 - 1e-9].any()
    assert s2.resolved.all()
    # continuous: on a dense grid (step 2.25e-5 rad) no step of the table exceeds 3 x the grid step
    # (the branches' slopes are 0 and 2; the cubic at the crossing overshoots to 2.3); a jump between
    # the two roots anywhere but at the crossing would be at least 0.01
    x = np.linspace(0.15, 0.6, 20001)
    assert np.max(np.abs(np.diff(s2.q_m_at(x)))) <= 3.0 * (x[1] - x[0])


def test_interior_saturation_and_the_fold_are_flagged_where_they_are(fold):
    """The torque is a parabola in q_m with its minimum at the vertex q_m* = 0.3 + q. A target below it
    (0.05 cos 3q under the vertex torque, q < pi/6) is
    out of reach: the best slider position is the vertex and the residual f_a(q, q_m*) - w. A target
    that crosses into the band at q_f (a fold: dq_m/dq -> inf there) is reached beyond q_f, and only
    the table interval at q_f fails the tolerance."""
    m, sp = fold
    vert = lambda q: m.torque(q, 0.3 + q)
    # d/dq f(q, 0.3 + q) = -(k_0 + k_1 (0.3 + q)): the q_m-partial vanishes at the vertex
    dvert = lambda q: -(m.k_0 + m.k_1 * (0.3 + q))
    slider = SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0)
    w = lambda q: vert(q) - 0.05 * np.cos(3 * q)
    s = emulate_spring(w, lambda q: dvert(q) + 0.15 * np.sin(3 * q), (0.0, 0.5), ONE, slider, m, sp, n_points=6)
    assert not s.reachable.any()
    np.testing.assert_allclose(s.q_m, 0.3 + s.q_j, rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.residual, 0.05 * np.cos(3 * s.q_j), rtol=1e-9)
    assert s.resolved.all()
    # w2 - vertex torque = 0.02 - 0.05 cos 3q changes sign at q_f = arccos(0.4) / 3
    w2 = lambda q: vert(q) + 0.02 - 0.05 * np.cos(3 * q)
    q_f = np.arccos(0.4) / 3
    s2 = emulate_spring(w2, lambda q: dvert(q) + 0.15 * np.sin(3 * q), (0.0, 0.6), ONE, slider, m, sp, n_points=7)
    np.testing.assert_array_equal(s2.reachable, s2.q_j > q_f)
    # unresolved: the interval holding q_f and at most its neighbour on the sqrt-shaped root branch, all
    # bisected down to the last round (1/256 of the initial 0.1 rad)
    bad = np.nonzero(~s2.resolved)[0]
    assert 1 <= bad.size <= 2
    assert np.any((s2.q_j[bad] <= q_f) & (s2.q_j[bad + 1] >= q_f))
    assert np.all(np.abs(s2.q_j[bad] - q_f) <= 2 * 0.1 / 2**tol.EMU_REFINE_MAX_ROUNDS)
    assert np.all(s2.q_j[bad + 1] - s2.q_j[bad] <= (1 + 1e-9) * 0.1 / 2**tol.EMU_REFINE_MAX_ROUNDS)


def test_origin_node_matches_the_stiffness(minimal):
    """At q = 0 every q_m gives f_a = 0 (C.6); the schedule matches the stiffness there, q_m =
    (-w'(0) - k_0) / k_1, the limit of the roots, and stays continuous across the origin."""
    m, sp = minimal
    w, dw = cubic_spring(1.0, 0.5)
    s = emulate_spring(w, dw, (-0.8, 0.8), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=9)
    i0 = np.argmin(np.abs(s.q_j))
    assert s.q_j[i0] == 0.0
    assert s.q_m[i0] == pytest.approx((1.0 - m.k_0) / m.k_1, abs=1e-10)
    assert s.reachable.all() and s.resolved.all()
    x = RNG.uniform(-0.8, 0.8, 200)
    exact = m.root(x, w(x))
    np.testing.assert_allclose(s.q_m_at(x), exact, rtol=0, atol=tol.EMU_INTERP_QM_ATOL)


def test_origin_at_the_end_of_the_covered_range_is_differenced_inside_it(minimal):
    """Issue 22 (emulation-origin-at-the-range-edge): the origin's slope needs w'' by a difference of w'; with the
    origin at an end of the covered range (the joint offset at the spring's limit, which the task reaches) the central
    difference stepped past the spring's end, where its interpolant raises. It is one-sided there: the origin node is
    that of the same spring covered on both sides, and the table follows the closed-form roots."""
    m, sp = minimal
    w_all, dw_all = cubic_spring(1.0, 0.5)

    def inside(f):
        def g(q):
            q = np.asarray(q, float)
            if np.any((q < 0.0) | (q > 0.8)):
                raise ValueError(f"{q} lies outside the interpolation range [0.0, 0.8]")
            return f(q)
        return g

    drive = SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0)
    edge = emulate_spring(inside(w_all), inside(dw_all), (0.0, 0.8), ONE, drive, m, sp, n_points=9)
    both = emulate_spring(w_all, dw_all, (-0.8, 0.8), ONE, drive, m, sp, n_points=17)
    i, k = np.argmin(np.abs(edge.q_j)), np.argmin(np.abs(both.q_j))
    assert edge.q_j[i] == both.q_j[k] == 0.0
    assert edge.q_m[i] == pytest.approx(both.q_m[k], abs=1e-12)
    assert edge.reachable.all() and edge.resolved.all()
    x = RNG.uniform(1e-3, 0.8, 200)
    np.testing.assert_allclose(edge.q_m_at(x), m.root(x, w_all(x)), rtol=0, atol=tol.EMU_INTERP_QM_ATOL)


@pytest.mark.parametrize("x", [0.0, 0.5e-4, 0.5, 1.0 - 0.5e-4, 1.0])
def test_second_derivative_of_the_spring_stays_in_its_range(x):
    """Central differences inside, the one-sided three-point rule within a step of an end: both exact for a quadratic
    w' (w'' = 6 q - 2 of w' = 3 q^2 - 2 q + 1), and never asked outside [0, 1]."""
    from pnsa_cli.emulation.schedule import _second_derivative

    def dw(q):
        assert np.all((q >= 0.0) & (q <= 1.0)), q
        return 3 * q**2 - 2 * q + 1

    assert _second_derivative(dw, x, 1e-4, 0.0, 1.0) == pytest.approx(6 * x - 2, abs=1e-9)
    assert _second_derivative(dw, x, 0.5, 0.0, 1.0) == pytest.approx(6 * x - 2, abs=1e-12)  # h cut to a third


def test_joint_range_outside_the_map_is_a_numerics_error(minimal):
    m, sp = minimal
    w, dw = cubic_spring(1.0, 0.0)
    with pytest.raises(NumericsError, match="outside the torque map's q range"):
        emulate_spring(w, dw, (0.0, 2.0), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp)


# ----------------------------------------------------------------------------- the exact paper PNSA
def exact_spring(ex, m_of_q, tr):
    """w(q_j) = tau_j(q_j, m(q_j)) on the exact map, so the schedule's answer is m itself."""
    def w(qj):
        qj = np.asarray(qj, float)
        return tr.joint_torque(ex.evaluate(tr.pnsa_angle(qj), m_of_q(qj)).f_a)

    def dw(qj, h=1e-6):
        qj = np.asarray(qj, float)
        return (w(qj + h) - w(qj - h)) / (2 * h)

    return w, dw


def test_exact_schedule_recovers_a_known_slider_law(paper_pnsa, paper_spline):
    """On 0.15..0.5 rad f_a is monotone in q_m, so w = f_a(q, 0.2 + 0.5 q) has one answer; the nodes meet
    it to the root tolerance and random points of the table match direct exact solves to 1e-6 of the
    torque scale (direct: Brent on the exact torque, cold starts)."""
    ex = ExactComposite(paper_pnsa)
    tr = Transmission(1.0)
    law = lambda q: 0.2 + 0.5 * q
    w, dw = exact_spring(ex, law, tr)
    s = emulate_spring(w, dw, (0.15, 0.5), tr, SliderDrive(L0=0.077, q_m_min=0.0, q_m_max=0.9, efficiency=0.81, hold_loss=0.0), ex, paper_spline, n_points=6)
    assert s.reachable.all() and s.resolved.all()
    # k_a < 0 at small deflection and low q_m (negative-stiffness mode, Braun 2018 Sec. III), and flagged so
    np.testing.assert_array_equal(s.stable, s.k_joint > 0)
    assert not s.stable[0] and s.stable[-1]
    np.testing.assert_allclose(s.q_m, law(s.q_j), rtol=0, atol=1e-8)
    x = RNG.uniform(0.15, 0.5, 4)
    realised = tr.joint_torque(ex.evaluate(x, s.q_m_at(x)).f_a)
    # an independent solve: Brent on the exact torque (cold starts) in +-0.01 around the table's value,
    # 100 times the claimed q_m accuracy (Brent raises if the root is not inside)
    target, qm_t = w(x), s.q_m_at(x)
    direct = np.array([brentq(lambda qm, xi=xi, ti=ti: ex.evaluate(xi, qm).f_a[0] - ti, qi - 0.01, qi + 0.01, xtol=1e-12)
                       for xi, ti, qi in zip(x, target, qm_t, strict=True)])
    assert np.max(np.abs(realised - target)) <= 1e-6 * s.torque_scale
    np.testing.assert_allclose(qm_t, direct, atol=tol.EMU_INTERP_QM_ATOL)
    np.testing.assert_allclose(s.realised, w(s.q_j), rtol=0, atol=1e-9 * s.torque_scale)


def test_exact_schedule_keeps_its_branch_where_the_map_folds_in_q_m(paper_pnsa, paper_spline):
    """At 0.65..0.9 rad f_a(q, .) has a minimum inside the slider range, so w = f_a(q, 0.45) is met by 0.45
    and by a second position near the top of the range; the schedule stays on 0.45 (least travel)."""
    ex = ExactComposite(paper_pnsa)
    tr = Transmission(1.0)
    w, dw = exact_spring(ex, lambda q: 0.45 + 0 * q, tr)
    s = emulate_spring(w, dw, (0.65, 0.9), tr, SliderDrive(L0=0.077, q_m_min=0.0, q_m_max=0.9, efficiency=0.81, hold_loss=0.0), ex, paper_spline, n_points=5)
    assert np.any(s.n_roots >= 2)
    np.testing.assert_allclose(s.q_m, 0.45, atol=1e-8)
    assert s.resolved.all() and s.stable.all()


def test_resolved_at_marks_the_samples_in_flagged_intervals(fold):
    m, sp = fold
    vert = lambda q: m.torque(q, 0.3 + q)
    w2 = lambda q: vert(q) + 0.02 - 0.05 * np.cos(3 * q)
    dw2 = lambda q: -(m.k_0 + m.k_1 * (0.3 + q)) + 0.15 * np.sin(3 * q)
    s = emulate_spring(w2, dw2, (0.0, 0.6), ONE, SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0), m, sp, n_points=7)
    x = np.linspace(0.0, 0.6, 20001)
    bad = ~s.resolved_at(x)
    q_f = np.arccos(0.4) / 3
    assert bad.any() and np.all(np.abs(x[bad] - q_f) <= 2 * 0.1 / 2**tol.EMU_REFINE_MAX_ROUNDS)
