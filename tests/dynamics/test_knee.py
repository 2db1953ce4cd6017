"""Knee tasks of Section V on torque maps: slider profile, stance, swing, energy conservation."""

import numpy as np
import pytest
from scipy.optimize import brentq

from pnsa_cli import tolerances as tol
from pnsa_cli.dynamics.knee import SliderProfile, simulate_stance, simulate_swing
from pnsa_cli.dynamics.models import torque_map_rhs
from pnsa_cli.dynamics.step import integrate, stable_equilibrium
from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms.closed_form import k_a0, k_a3
from tests.dynamics.params import stance, swing

from .conftest import CAM, LEAF, closed_form_torque


def test_slider_profile_levels_and_velocity():
    p = SliderProfile(levels=(0.58, 0.78, 0.58), holds=(1.0, 2.0, 1.0), ramps=(2.0, 1.5))
    bp = p.breakpoints()
    assert bp == pytest.approx([0, 1, 3, 5, 6.5, 7.5])
    assert p.position(bp) == pytest.approx([0.58, 0.58, 0.78, 0.78, 0.58, 0.58], abs=1e-15)
    # velocity is the derivative of position (central differences, O(h^2) = 1e-10)
    t = np.linspace(0.01, 7.49, 301)
    h = 1e-5
    fd = (p.position(t + h) - p.position(t - h)) / (2 * h)
    assert np.max(np.abs(fd - p.velocity(t))) < 1e-8
    # zero slider velocity at the ends of every ramp (C1; the quintic is C2)
    assert np.all(np.abs(p.velocity(bp)) < 1e-15)
    # peak speed of a quintic ramp: 15/8 * dl / T
    assert p.velocity(2.0) == pytest.approx(15 / 8 * 0.2 / 2.0, rel=1e-12)
    with pytest.raises(ValueError):
        SliderProfile(levels=(0.1, 0.2), holds=(1.0,), ramps=(1.0,))


def test_energy_conserved_without_damping_at_fixed_slider(closed_form_map):
    # beta = 0 and fixed q_m: 1/2 J q'^2 + V(q) is a first integral (V from integrating the map)
    J, qm = 0.02, 0.7
    rhs = torque_map_rhs(closed_form_map, J, 0.0, lambda t: qm)
    t = np.linspace(0.0, 2.0, 201)
    sol = integrate(rhs, [0.3, 0.0], t, "energy test", rtol=tol.DYN_ENERGY_RTOL, atol=tol.DYN_ENERGY_ATOL)
    q, qd = sol.y
    E = 0.5 * J * qd**2 + closed_form_map.potential(q, qm)
    assert np.ptp(E) / abs(E[0]) < 1e-8  # measured ~1e-11 over ~25 oscillations


def _static(tmap, load, qm, near):
    q, ok = stable_equilibrium(lambda s: tmap.torque(s, np.full_like(s, qm)) + load(s), *tmap.q_range, near)
    assert ok
    return q


def test_stance_defaults_on_prototype_closed_form(closed_form_map):
    p = stance()
    r = simulate_stance(closed_form_map, p, n=321)
    # starts at rest in static equilibrium
    assert abs(closed_form_map.torque(r.q[0], 0.58) + p.load(r.q[0])) < 1e-9
    # end of the high-stiffness hold (t = 5 s): settled on the static posture at q_m = 0.78
    i = np.argmin(np.abs(r.t - 5.0))
    assert r.q_m[i] == pytest.approx(0.78, abs=1e-12)
    q78 = _static(closed_form_map, p.load, 0.78, 0.0)
    assert abs(r.q[i] - q78) < 2e-4
    # defaults as documented: near the origin at 0.78, visibly deflected at 0.58
    assert 0.01 < r.q[i] < 0.02 and 0.08 < r.q[0] < 0.1
    # the paper's estimate M/q equals -f_a/q at a static posture, i.e. k_a(0, q_m) - k_a3 q^2 for the
    # cubic law (22)+(26) (map interpolation error ~1e-6 relative)
    k_static = p.load(q78) / q78
    assert k_static == pytest.approx(k_a0(0.78, LEAF, CAM) - k_a3(0.78, LEAF, CAM) * q78**2, rel=1e-5)
    # the simulated estimate still carries the 1.2e-5 rad settling residue: 0.07 % of 139 Nm/rad
    assert r.stiffness_estimate[i] == pytest.approx(k_static, rel=2e-3)
    assert r.stiffness_estimate[0] == pytest.approx(-closed_form_torque(r.q[0], 0.58) / r.q[0], rel=1e-6)
    assert r.stiffness_valid.all()
    # returns to the deflected posture at the end
    assert abs(r.q[-1] - r.q[0]) < 2e-3
    # power: zero while the slider holds; F_m L0 q_m' elsewhere
    hold = np.abs(r.q_m_dot) == 0.0
    assert np.all(r.power_mechanical[hold] == 0.0)
    assert np.allclose(r.power_mechanical, r.motor_force * 0.077 * r.q_m_dot, rtol=0, atol=1e-15)


def test_stance_impossible_load_raises(closed_form_map):
    # gravity stiffness m g l = 49 Nm/rad above k_a(0, 0.58) = 38 Nm/rad: no stable posture. A design outcome
    # (issue 22: its stage turns it into a failed check), naming the spec fields that would change it
    from pnsa_cli.errors import DesignInfeasible

    with pytest.raises(DesignInfeasible, match=r"no stable static posture .* q_m = 0.58 \(dynamics.stance.slider.levels\[0\]\).*"
                                               r"dynamics.stance.mass"):
        simulate_stance(closed_form_map, stance(m=10.0), n=51)


def test_swing_on_softening_map_flexes_and_returns_with_hysteresis(minimal_map):
    p = swing()
    s = simulate_swing(minimal_map, p, n=401)
    r = s.series
    assert s.left_origin and s.returned
    # at the q_m = 0 hold the knee flexes toward the static posture there (~60 deg, Fig. 8(b))
    q0 = _static(minimal_map, p.load, 0.0, 1.0)
    assert 0.95 * q0 < s.max_flexion < 1.15 * q0
    # mode-switch hysteresis: the quasi-static slider position at which the static posture crosses the
    # threshold lies between the (lagging) dynamic leave and return positions
    qm_static = brentq(lambda m: _static(minimal_map, p.load, m, 0.5) - tol.DYN_SWING_LEAVE_ANGLE, 0.3, 0.78)
    assert s.q_m_leave < qm_static < s.q_m_return
    assert s.hysteresis == pytest.approx(s.q_m_return - s.q_m_leave)
    # back near the origin at the stiff end (q_m = 1)
    assert abs(r.q[-1]) < tol.DYN_SWING_LEAVE_ANGLE
    # crossing positions are consistent with the stored series
    j = np.argmax(r.q > tol.DYN_SWING_LEAVE_ANGLE)
    assert r.q_m[j] <= s.q_m_leave + 1e-2


def test_swing_on_prototype_cubic_map_leaves_the_map():
    # the prototype's cubic closed form f_I + f_II hardens outward below q_m0 = 0.063 (k_I3 + k_II3 =
    # +3.45 Nm/rad^3 > 0 at q_m = 0): no nontrivial equilibrium, so the knee must run off the map and the
    # task must say so: it stops at the map's edge, flags what follows, and never returns clipped numbers
    from pnsa_cli.dynamics.models import TorqueMap

    q = np.linspace(-1.0, 1.5, 51)
    qm = np.linspace(0.0, 0.95, 39)
    m = TorqueMap.from_function(closed_form_torque, q, qm)
    p = swing(m=0.05, profile=SliderProfile(levels=(0.78, 0.0, 0.9), holds=(0.1, 2.0, 0.1), ramps=(0.5, 0.5)))
    r = simulate_swing(m, p, n=101)
    s = r.series
    assert s.left_range_at is not None and s.left_range_q == pytest.approx(1.5, abs=1e-9)
    assert s.in_range[0] and not s.in_range[-1]
    assert np.isnan(s.q[~s.in_range]).all() and np.isfinite(s.q[s.in_range]).all()
    # issue 22: the edge of the map is not a flexion the knee reached, it is where the model stops: NaN; and the knee
    # crossed the leave threshold on its way out, so it left the origin (swing_returns and swing_within_range agree)
    assert np.nanmax(s.q) <= 1.5 + 1e-9 and np.isnan(r.max_flexion)
    assert r.left_origin and not r.returned
    # the samples before the exit are the time grid's own, in order, up to the exit instant
    assert np.all(np.diff(s.t) > 0) and s.t[s.in_range][-1] == pytest.approx(s.left_range_at)


# ----------------------------------------------------------------------------- the unilateral stop
# A linear spring whose centre c(q_m) = q_m - 0.5 follows the slider: tau = -K (q - c). With a constant
# load the free flight is a harmonic oscillation in closed form, so impact times and speeds, rest and
# release can be checked against formulas rather than against a second run of the same integrator.
K_LIN, J_LIN = 8.0, 0.02
OMEGA = np.sqrt(K_LIN / J_LIN)


@pytest.fixture(scope="module")
def linear_map():
    from pnsa_cli.dynamics.models import TorqueMap

    q = np.linspace(-1.5, 1.5, 61)
    q_m = np.linspace(0.0, 1.0, 21)
    return TorqueMap.from_function(lambda Q, QM: -K_LIN * (Q - (QM - 0.5)), q, q_m)  # bicubic: exact for this map


def _linear_task(levels, holds, ramps):
    # m = 0: the stance load is the constant M_ext (here none); J explicit, no damping
    return stance(m=0.0, l=1.0, M_ext=0.0, J=J_LIN, b=0.0, profile=SliderProfile(levels, holds, ramps))


def test_stop_changes_nothing_when_never_reached(linear_map):
    from pnsa_cli.dynamics.knee import JointStop

    params = _linear_task((1.0, 0.8), (0.2, 0.5), (0.3,))  # centre 0.5 -> 0.3: stays far above q = 0
    free = simulate_stance(linear_map, params, n=201)
    held = simulate_stance(linear_map, params, n=201, stop=JointStop(0.0, 0.0))
    np.testing.assert_array_equal(free.q, held.q)
    assert held.impacts == 0 and not held.at_stop.any() and not held.stop_torque.any()


@pytest.mark.parametrize("e", [0.0, 0.5])
def test_impact_time_speed_and_rebound_match_the_harmonic_solution(linear_map, e):
    from pnsa_cli.dynamics.knee import JointStop

    # centre 0.5 -> -0.3 in 1 ms, then hold: from there on a free oscillation about c = -0.3 until q = 0
    params = _linear_task((1.0, 0.2), (0.1, 0.6), (1e-3,))
    t1 = 0.1 + 1e-3
    free = simulate_stance(linear_map, params, n=601)
    k1 = int(np.argmin(np.abs(free.t - t1)))
    assert free.t[k1] == pytest.approx(t1, abs=1e-12)  # the ramp's end is a sample
    c = -0.3
    a, b = free.q[k1] - c, free.q_dot[k1] / OMEGA  # q = c + a cos(w s) + b sin(w s), s = t - t1
    amp, phase = np.hypot(a, b), np.arctan2(b, a)
    s_hit = (np.arccos(-c / amp) + phase) / OMEGA  # first s > 0 with q = 0 on the way down
    v_hit = -amp * OMEGA * np.sin(OMEGA * s_hit - phase)
    assert v_hit < 0

    held = simulate_stance(linear_map, params, n=601, stop=JointStop(0.0, e))
    hits = np.flatnonzero((held.q == 0.0) & (held.q_dot < 0))
    assert hits.size >= 1
    assert held.t[hits[0]] == pytest.approx(t1 + s_hit, abs=1e-7)
    assert held.q_dot[hits[0]] == pytest.approx(v_hit, rel=1e-6)
    assert np.all(held.q >= -1e-12)  # never through the stop
    if e == 0.0:
        assert held.impacts == 1
        rest = held.t > held.t[hits[0]]
        assert held.at_stop[rest].all()
        # at rest the stop carries the spring's pull towards c < 0: K |c|
        np.testing.assert_allclose(held.stop_torque[rest], K_LIN * 0.3, rtol=1e-9)
    else:
        # rebound at e |v|: in the phase plane (q - c, q'/w) the flight is the arc of the circle about
        # the centre with q - c > -c, from angle atan2(v+/w, -c) to its mirror image, run clockwise at
        # rate w: s2 = 2 atan2(v+/w, -c) / w, hitting again at -v+
        v_plus = -e * v_hit
        s2 = 2.0 * np.arctan2(v_plus / OMEGA, -c) / OMEGA
        assert held.t[hits[1]] - held.t[hits[0]] == pytest.approx(s2, abs=1e-7)
        assert held.q_dot[hits[1]] == pytest.approx(-v_plus, rel=1e-6)
        # flights are conservative (b = 0), so every impact comes at e times the previous rebound's speed:
        # |v_k| = e^(k-1) |v_hit|, and the series stops at the first rebound e |v_k| < DYN_STOP_REST_SPEED
        n_expected = int(np.ceil(np.log(tol.DYN_STOP_REST_SPEED / abs(v_hit)) / np.log(e)))
        assert abs(held.impacts - n_expected) <= 1  # +-1: the integrator's speed error at the cut
        assert held.at_stop[-1] and held.stop_torque[-1] == pytest.approx(K_LIN * 0.3, rel=1e-9)


def test_resting_knee_leaves_the_stop_when_the_net_moment_turns_positive(linear_map):
    from pnsa_cli.dynamics.knee import JointStop

    # starts pressed on the stop (centre -0.4); the slider ramps the centre to +0.4: the net moment at
    # q = 0 is K c(q_m(t)), zero at the ramp's midpoint (the quintic passes 0.5 at half time)
    params = _linear_task((0.1, 0.9), (0.2, 0.5), (0.4,))
    held = simulate_stance(linear_map, params, n=401, stop=JointStop(0.0, 0.0))
    assert held.at_stop[0] and held.q[0] == 0.0
    last = np.flatnonzero(held.at_stop)[-1]
    assert held.t[last] == pytest.approx(0.2 + 0.2, abs=1e-7)
    assert held.stop_torque[last] == pytest.approx(0.0, abs=1e-6)
    assert np.all(held.q[: last + 1] == 0.0)
    assert held.q[-1] > 0.1 and held.impacts == 0
    # while resting, the stop torque is -K c(q_m(t)), read off the slider position
    rest = held.at_stop
    np.testing.assert_allclose(held.stop_torque[rest], np.maximum(0.0, K_LIN * -(held.q_m[rest] - 0.5)), atol=1e-9)


def test_restitution_outside_zero_one_is_rejected():
    from pnsa_cli.dynamics.knee import JointStop

    with pytest.raises(ValueError, match="restitution"):
        JointStop(0.0, 1.0)


def test_plastic_impact_with_the_net_moment_pulling_away_leaves_the_stop_at_once(linear_map):
    from pnsa_cli.dynamics.knee import JointStop

    # centre 0.5 -> +0.1 in 1 ms: the knee swings down about c = 0.1 (amplitude ~0.4) and hits q = 0 while
    # the spring pulls it back up (net moment K c > 0 at the stop). A plastic impact leaves it at rest at
    # q = 0 with the net moment away from the stop: it must fly again, an oscillation about c of
    # amplitude c, touching q = 0 at zero speed (touches, not impacts) and rising to 2c
    params = _linear_task((1.0, 0.6), (0.1, 0.8), (1e-3,))
    held = simulate_stance(linear_map, params, n=801, stop=JointStop(0.0, 0.0))
    assert held.impacts == 1
    assert not held.at_stop.any()
    hit = np.flatnonzero((held.q == 0.0) & (held.q_dot < -1.0))[0]
    after = held.t > held.t[hit]
    # the samples miss the crest by at most half a sample interval: c (w dt/2)^2 / 2 below it
    dt = params.profile.duration / 800
    assert 2 * 0.1 - 0.1 * (OMEGA * dt / 2) ** 2 / 2 - 1e-9 <= held.q[after].max() <= 2 * 0.1 + 1e-7
    assert held.q[after].min() >= -1e-8


def test_a_pnsa_hovering_at_the_stop_registers_no_phantom_impacts(minimal_map):
    from pnsa_cli.dynamics.knee import JointStop

    # f_a(0, q_m) = 0 for a PNSA and no load moment at q = 0: the knee sits at the stop's edge while the
    # slider moves through the bifurcation and back (a review found solver noise counted as impacts here)
    params = stance(m=0.3, l=0.1, M_ext=0.0, b=0.5, profile=SliderProfile((0.3, 0.9, 0.3), (0.5, 0.5, 1.0), (0.5, 0.5)))
    held = simulate_stance(minimal_map, params, n=301, stop=JointStop())
    assert held.q.min() >= -tol.DYN_STOP_CONTACT_SLOP
    flight_zero = (held.q == 0.0) & ~held.at_stop
    assert np.all(held.q_dot[flight_zero] <= 1e-9)  # no "impact" while moving away from the stop
    assert held.impacts == 0


def test_slider_leaving_the_map_while_resting_on_the_stop_is_an_error(linear_map):
    from pnsa_cli.dynamics.knee import JointStop

    params = _linear_task((0.2, -0.1), (0.2, 0.2), (0.2,))  # centre below 0: rests; then q_m < 0 is off the map
    with pytest.raises(NumericsError, match="left the torque map's grid .* rested on its stop"):
        simulate_stance(linear_map, params, n=101, stop=JointStop(0.0, 0.0))
