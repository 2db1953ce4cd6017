"""The programmable spring q_m(t): exact gradients, the two cost inequalities, the slider-energy trade-off."""

import numpy as np
import pytest

from pnsa_cli.emulation.energy import JointDrive, TimeLaw, evaluate_task, passive_summary, schedule_task
from pnsa_cli.emulation.maps import ExactComposite, SliderDrive, SplineMap, Transmission
from pnsa_cli.emulation.programmable import (
    optimise_programmable,
    periodic_hermite_basis,
    programmable_cost,
    programmable_law,
    softplus,
)
from pnsa_cli.emulation.schedule import emulate_spring

JOINT = JointDrive(efficiency=0.9, resistance=0.8, torque_constant=2.5)
RNG = np.random.default_rng(11)


def sine_law(A, T, n, u0, offset=0.0):
    t = np.arange(n) * T / n
    om = 2 * np.pi / T
    q = offset + A * np.sin(om * t)
    qd = A * om * np.cos(om * t)
    return TimeLaw.periodic_uniform(t, q, qd, u0(t, q, qd), T)


def directional_fd(fun, x, d, h):
    return (fun(x + h * d) - fun(x - h * d)) / (2 * h)


def test_cost_gradients_match_central_differences(fold):
    """dJ/dq_m, dJ/d(dq_m/dt), dJ/dq_j, dJ/du0 per sample (with the slider energy and a holding loss in J)
    against directional central differences; J is smooth (softplus), so agreement is to ~1e-9."""
    m, _ = fold
    law = sine_law(0.4, 1.0, 200, lambda t, q, qd: np.sin(2 * np.pi * t) + 0.3 * qd, offset=0.1)
    tr = Transmission(0.9, q_j0=0.02, tau_j0=0.1)
    slider = SliderDrive(L0=m.L0, q_m_max=1.0, efficiency=0.8, hold_loss=1e-3, q_m_min=0.0)
    om = 2 * np.pi
    q_m = 0.5 + 0.2 * np.sin(om * law.t + 0.4)
    q_m_dot = 0.2 * om * np.cos(om * law.t + 0.4)
    args = (m, law, tr, slider)
    beta, mu = 3.0, 0.7
    c = programmable_cost(*args, q_m, q_m_dot, mu, beta)
    assert c.value == pytest.approx(c.C11 + mu * c.slider_energy_smooth, rel=1e-14)
    d = RNG.standard_normal(law.t.size)
    h = 1e-6
    checks = [
        (c.grad_q_m, lambda x: programmable_cost(*args, x, q_m_dot, mu, beta).value, q_m),
        (c.grad_q_m_dot, lambda x: programmable_cost(*args, q_m, x, mu, beta).value, q_m_dot),
        (c.grad_q_j, lambda x: programmable_cost(m, TimeLaw(law.t, x, law.qd_j, law.u0, law.weights, law.period), tr, slider,
                                                 q_m, q_m_dot, mu, beta).value, law.q_j),
        (c.grad_u0, lambda x: programmable_cost(m, TimeLaw(law.t, law.q_j, law.qd_j, x, law.weights, law.period), tr, slider,
                                                q_m, q_m_dot, mu, beta).value, law.u0),
    ]
    for g, fun, x in checks:
        fd = directional_fd(fun, x, d, h)
        assert g @ d == pytest.approx(fd, rel=1e-7, abs=1e-12)


def test_periodic_basis_is_periodic_and_its_derivative_is_the_time_derivative():
    T, N = 2.0, 7
    t = np.linspace(0.3, 0.3 + T, 91)
    B, dB = periodic_hermite_basis(t, 0.3, T, N), periodic_hermite_basis(t, 0.3, T, N, derivative=1)
    x = RNG.standard_normal(2 * N)
    np.testing.assert_allclose(B[0] @ x, B[-1] @ x, rtol=1e-13)
    np.testing.assert_allclose(dB[0] @ x, dB[-1] @ x, rtol=1e-13)
    h = 1e-6
    tt = t[1:-1]
    fd = (periodic_hermite_basis(tt + h, 0.3, T, N) @ x - periodic_hermite_basis(tt - h, 0.3, T, N) @ x) / (2 * h)
    np.testing.assert_allclose(dB[1:-1] @ x, fd, rtol=0, atol=1e-7 * np.max(np.abs(fd)))


def test_softplus_exceeds_the_positive_part_by_at_most_log2_over_beta():
    P, beta = np.linspace(-5, 5, 10001), 4.0
    gap = softplus(P, beta) - np.maximum(P, 0.0)
    assert np.all(gap > 0) and np.max(gap) == pytest.approx(np.log(2) / beta, rel=1e-12)


@pytest.fixture(scope="module")
def damped_task(minimal):
    """u0 = w(q) - c dq/dt: the passive spring w meets the elastic part; no function of q can meet the
    damping-like part, a slider law in time can (where q != 0: f_a(0, q_m) = 0 for every q_m, C.6)."""
    m, sp = minimal
    w = lambda q: -1.0 * q - 0.5 * q**3
    dw = lambda q: -1.0 - 1.5 * q**2
    law = sine_law(0.8, 2.0, 400, lambda t, q, qd: w(q) - 0.3 * qd)
    slider = SliderDrive(L0=m.L0, q_m_max=1.0, q_m_min=0.0, efficiency=0.81, hold_loss=0.0)
    s = emulate_spring(w, dw, (-0.8, 0.8), Transmission(1.0), slider, m, sp, n_points=17)
    assert s.reachable.all()
    return m, w, law, slider, s, schedule_task(s, law, m, JOINT)


def test_programmable_law_beats_the_emulation_and_the_passive_spring(damped_task):
    """With mu = 0 and a schedule that meets w everywhere, the emulation's C equals the passive spring's
    (to the table tolerance) and the optimum is far below both. No slider law can beat the pointwise
    bound C_lb = (1/2) int dist(u0, band(q(t)))^2 dt (band: the torques the slider range gives at q(t)),
    and the optimum gets within 5 % of the way there (measured: 1.8 %, with N_t = 20)."""
    m, w, law, slider, s, start = damped_task
    passive = passive_summary(law, w(law.q_j), slider, JOINT)
    assert start.summary.C11 == pytest.approx(passive.C11, rel=1e-6)
    r = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=20)
    assert r.success
    assert r.final_cost <= r.start_cost
    assert r.final_C11 <= 0.25 * passive.C11
    lo, hi = m.torque(law.q_j, 0.0), m.torque(law.q_j, 1.0)
    proj = np.clip(law.u0, np.minimum(lo, hi), np.maximum(lo, hi))
    C_lb = 0.5 * law.weights @ (law.u0 - proj) ** 2
    assert C_lb <= r.final_C11
    assert r.final_C11 - C_lb <= 0.05 * (passive.C11 - C_lb)
    assert r.evaluation.summary.C11 == pytest.approx(r.final_C11, rel=1e-12)
    assert np.all((r.q_m >= 0.0) & (r.q_m <= 1.0))


def test_slider_energy_weight_trades_effort_for_slider_energy(damped_task):
    """Raising mu moves the optimum towards less slider energy and more actuator effort; the smoothed
    energy exceeds the exact positive part by at most T log 2 / (beta eta)."""
    m, w, law, slider, s, start = damped_task
    free = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=20)
    paid = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=5.0, n_intervals=20)
    assert paid.success and paid.final_cost <= paid.start_cost
    E_free, E_paid = free.evaluation.summary.slider_energy, paid.evaluation.summary.slider_energy
    assert E_paid < 0.8 * E_free
    assert paid.final_C11 > free.final_C11
    gap = paid.final_slider_energy_smooth - E_paid
    assert 0.0 <= gap <= law.period * np.log(2) / (paid.beta * slider.efficiency)


def test_slider_speed_bound_holds_at_every_sample_and_costs_effort(damped_task):
    """With L0 |dq_m/dt| <= v_max at half the free optimum's peak speed (above the start's), every sample of
    the optimum keeps the bound, the cost still falls below the start's, and the bound costs effort."""
    m, w, law, slider, s, start = damped_task
    free = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=20)
    v_free = slider.L0 * np.max(np.abs(free.q_m_dot))
    v_start = slider.L0 * np.max(np.abs(start.q_m_dot))
    v_max = 0.5 * v_free
    assert v_start < v_max  # the start is feasible, so the bound is one the optimiser must keep
    bound = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=20, max_speed=v_max)
    assert bound.success, bound.message
    assert slider.L0 * np.max(np.abs(bound.q_m_dot)) <= v_max * (1 + 1e-9)
    assert bound.final_cost < bound.start_cost
    assert bound.final_C11 > free.final_C11
    assert np.all((bound.q_m >= 0.0) & (bound.q_m <= 1.0))


def test_programmable_law_on_the_paper_pnsa_spline_improves_on_the_exact_map(paper_pnsa, paper_spline):
    """Optimised on the spline map, evaluated on the exact one: still below the emulation's exact C."""
    ex = ExactComposite(paper_pnsa)
    w = lambda q: -2.0 * (q - 0.3) + 0.1
    slider = SliderDrive(L0=0.077, q_m_min=0.0, q_m_max=0.9, efficiency=0.81, hold_loss=0.0)
    tr = Transmission(1.0)
    s = emulate_spring(w, lambda q: -2.0 + 0 * q, (0.2, 0.45), tr, slider, ex, paper_spline, n_points=5)
    law = sine_law(0.12, 1.0, 32, lambda t, q, qd: w(q) - 0.05 * qd, offset=0.325)
    start = schedule_task(s, law, ex, JOINT)
    r = optimise_programmable(law, SplineMap(paper_spline), start, tr, slider, JOINT, weight=0.0, n_intervals=6, exact=ex)
    assert r.exact is not None
    assert r.exact.summary.C11 <= 0.5 * start.summary.C11


def test_slider_bounds_hold_at_every_sample_when_they_bind(minimal):
    """On a narrow slider range the optimum presses on both bounds; constraint generation must leave no
    sample beyond them (before the clip), and the law carries over to a finer time grid of the same task."""
    m, sp = minimal
    w = lambda q: -1.0 * q - 0.5 * q**3
    u0 = lambda t, q, qd: w(q) - 0.3 * qd
    slider = SliderDrive(L0=m.L0, q_m_min=0.45, q_m_max=0.75, efficiency=0.81, hold_loss=0.0)
    s = emulate_spring(w, lambda q: -1.0 - 1.5 * q**2, (-0.8, 0.8), Transmission(1.0), slider, m, sp, n_points=17)
    coarse, fine = sine_law(0.8, 2.0, 200, u0), sine_law(0.8, 2.0, 1000, u0)
    start_c, start_f = schedule_task(s, coarse, m, JOINT), schedule_task(s, fine, m, JOINT)
    r = optimise_programmable(coarse, m, start_c, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=20)
    assert r.success and r.bound_violation <= 1e-9
    raw = start_c.q_m + periodic_hermite_basis(coarse.t, r.t0, r.period, r.n_intervals) @ r.delta
    assert np.all((raw >= 0.45 - 1e-9) & (raw <= 0.75 + 1e-9))
    at_lo, at_hi = np.mean(raw <= 0.45 + 1e-6), np.mean(raw >= 0.75 - 1e-6)
    assert at_lo > 0.02 and at_hi > 0.02  # both bounds bind somewhere: the test is not vacuous
    q_m, q_m_dot = programmable_law(r, start_c, slider)
    np.testing.assert_allclose(q_m, r.q_m, rtol=0, atol=1e-15)
    q_m_f, q_m_dot_f = programmable_law(r, start_f, slider)
    on_fine = evaluate_task(fine, q_m_f, q_m_dot_f, m, Transmission(1.0), slider, JOINT)
    assert on_fine.summary.C11 == pytest.approx(r.final_C11, rel=1e-3)  # measured 4e-5


def test_feasible_fraction_is_the_last_point_of_the_segment_inside_every_row():
    """Independent check: bisection along the segment on the rows the start meets."""
    from pnsa_cli.emulation.programmable import feasible_fraction

    rng = np.random.default_rng(5)
    A = rng.standard_normal((40, 6))
    x0 = np.zeros(6)
    b = rng.uniform(0.1, 1.0, 40)  # x0 meets every row
    x = 3.0 * rng.standard_normal(6)
    alpha = feasible_fraction(A, b, x0, x, 0.0)
    inside = lambda a: bool(np.all(A @ (x0 + a * (x - x0)) <= b + 1e-12))  # noqa: E731
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inside(mid) else (lo, mid)
    assert alpha == pytest.approx(lo, abs=1e-12) and inside(alpha)
    assert feasible_fraction(A, b, x0, 1e-6 * x, 0.0) == 1.0  # a step that stays inside is kept whole


def test_a_law_SLSQP_leaves_beyond_the_bounds_is_stepped_back_not_clipped(minimal, monkeypatch):
    """Regression (issue 22: on a SCARA, the law SLSQP left beyond the slider range was clipped afterwards, so one
    saturated sample kept dq_m/dt = 271 1/s, 20.8 m/s against a 0.1 m/s limit). Here SLSQP is made to stop at a
    point far beyond both the range and the speed bound: the law handed back must meet both at every sample,
    its dq_m/dt must be the derivative of its q_m (the same correction, no clip), and it must say it stopped."""
    import scipy.optimize

    from pnsa_cli.emulation import programmable

    m, sp = minimal
    w = lambda q: -1.0 * q - 0.5 * q**3
    slider = SliderDrive(L0=m.L0, q_m_min=0.45, q_m_max=0.75, efficiency=0.81, hold_loss=0.0)
    s = emulate_spring(w, lambda q: -1.0 - 1.5 * q**2, (-0.8, 0.8), Transmission(1.0), slider, m, sp, n_points=17)
    law = sine_law(0.8, 2.0, 200, lambda t, q, qd: w(q) - 0.3 * qd)
    start = schedule_task(s, law, m, JOINT)
    v_max = 2.0 * slider.L0 * float(np.max(np.abs(start.q_m_dot))) + 1e-3

    def stops_outside(fun, x, **kw):
        return scipy.optimize.OptimizeResult(x=np.full_like(x, 0.4), success=False, message="Iteration limit reached", nit=3)

    monkeypatch.setattr(programmable, "minimize", stops_outside)
    r = optimise_programmable(law, m, start, Transmission(1.0), slider, JOINT, weight=0.0, n_intervals=10, max_speed=v_max)
    assert not r.success and "step back inside the bounds" in r.message
    Phi = periodic_hermite_basis(law.t, r.t0, r.period, r.n_intervals)
    dPhi = periodic_hermite_basis(law.t, r.t0, r.period, r.n_intervals, derivative=1)
    raw = start.q_m + Phi @ r.delta
    assert np.all((raw >= 0.45 - 1e-9) & (raw <= 0.75 + 1e-9))  # inside without any clip
    np.testing.assert_allclose(r.q_m, raw, atol=1e-9)
    np.testing.assert_allclose(r.q_m_dot, start.q_m_dot + dPhi @ r.delta, rtol=0, atol=1e-12)
    assert slider.L0 * np.max(np.abs(r.q_m_dot)) <= v_max * (1 + 1e-9)
    assert r.bound_violation <= 1e-9
