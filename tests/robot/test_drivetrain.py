"""The drivetrain (motor + gearbox) model against closed forms: a held load costs I² R t, a lowered load
regenerates what the efficiency model says, the Joule objective is its quadrature, energy is conserved
through an ideal drive, and a ball screw's motor torque is F lead / (2π η)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.robot.drivetrain import (
    Drive,
    drive_energy,
    drive_series,
    joule_objective,
    joule_weights,
    reflected_inertia,
    reflected_inertia_torque,
)


def gauss_weights(T: float, intervals: int = 10, points: int = 4) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(points)
    edges = np.linspace(0.0, T, intervals + 1)
    h = np.diff(edges)[:, None]
    return (edges[:-1, None] + 0.5 * h * (x + 1)).ravel(), (0.5 * h * w).ravel()


def periodic_grid(T: float, S: int) -> tuple[np.ndarray, np.ndarray]:
    """Uniform samples of one period and their weights: exact for trigonometric polynomials of degree < S."""
    return np.arange(S) * T / S, np.full(S, T / S)


MAXON = Drive(ratio=100.0, torque_constant=0.0302, resistance=0.343, rotor_inertia=1.2e-5, efficiency=0.8, continuous_torque=0.1)


def test_a_held_load_costs_i_squared_r_t():
    T, u = 2.0, 3.0  # N m at the joint, held still for 2 s
    t, w = gauss_weights(T)
    z = np.zeros((t.size, 1))
    e = drive_energy([MAXON], z, z, np.full((t.size, 1), u), w)
    i = u / (MAXON.ratio * MAXON.efficiency) / MAXON.torque_constant  # holding counts as driving
    assert e.series.driving.all()
    assert e.energy_regen[0] == pytest.approx(i**2 * MAXON.resistance * T, rel=1e-14)
    assert e.energy_no_regen[0] == pytest.approx(i**2 * MAXON.resistance * T, rel=1e-14)
    assert e.joule_energy[0] == pytest.approx(i**2 * MAXON.resistance * T, rel=1e-14)
    assert e.peak_current[0] == pytest.approx(i, rel=1e-14) and e.rms_current[0] == pytest.approx(i, rel=1e-14)
    assert e.period == pytest.approx(T, rel=1e-14)


def test_lowering_a_load_back_drives_the_motor_and_regenerates_only_with_a_regenerative_supply():
    """Raise a 3 N m load at 0.5 rad/s for 1 s, lower it at the same speed for 1 s (constant speeds, no rotor)."""
    d = Drive(ratio=50.0, torque_constant=0.05, resistance=0.2, efficiency=0.7, regenerative=False)
    t, w = gauss_weights(2.0, intervals=2, points=3)  # the speed jumps at t = 1 s, an interval edge
    u = np.full((t.size, 1), 3.0)
    qd = np.where(t < 1.0, 0.5, -0.5)[:, None]
    e = drive_energy([d], qd, np.zeros_like(qd), u, w)
    assert e.series.driving[:, 0].tolist() == (t < 1.0).tolist()
    i_up, i_down = 3.0 / (50 * 0.7) / 0.05, 3.0 * 0.7 / 50 / 0.05
    p_up = 0.2 * i_up**2 + 3.0 * 0.5 / 0.7  # losses, and the work through a gearbox that keeps 70 % of it
    p_down = 0.2 * i_down**2 - 3.0 * 0.5 * 0.7  # the motor gets back 70 % of the load's work, less its copper loss
    assert p_down < 0  # the segment regenerates
    assert e.energy_regen[0] == pytest.approx(p_up + p_down, rel=1e-13)
    assert e.energy_no_regen[0] == pytest.approx(p_up, rel=1e-13)
    assert e.energy[0] == e.energy_no_regen[0]  # this drive's supply is not regenerative
    assert drive_energy([Drive(50.0, 0.05, 0.2, efficiency=0.7)], qd, np.zeros_like(qd), u, w).energy[0] == e.energy_regen[0]
    assert e.joint_work[0] == pytest.approx(0.0, abs=1e-14)  # what is raised is lowered again


def test_the_joule_objective_is_the_direct_quadrature_and_the_copper_loss_of_ideal_gearboxes():
    rng = np.random.default_rng(5)
    drives = [Drive(ratio=r, torque_constant=k, resistance=R) for r, k, R in ((120.0, 0.03, 0.4), (80.0, 0.07, 1.1), (2 * np.pi / 0.005, 0.02, 0.9))]
    t, w = gauss_weights(3.0)
    u = rng.normal(size=(t.size, 3)) * [2.0, 5.0, 150.0]  # the third joint is a ball screw: u in N
    direct = sum(drives[i].resistance / (drives[i].torque_constant * drives[i].ratio) ** 2 * sum(w[s] * u[s, i] ** 2 for s in range(t.size))
                 for i in range(3))  # fmt: skip
    assert joule_objective(drives, u, w) == pytest.approx(direct, rel=1e-13)
    assert joule_weights(drives) == pytest.approx([d.resistance / (d.torque_constant * d.ratio) ** 2 for d in drives], rel=1e-15)
    qd = rng.normal(size=u.shape)
    assert joule_objective(drives, u, w) == pytest.approx(drive_energy(drives, qd, rng.normal(size=u.shape), u, w).total_joule_energy, rel=1e-13)


def test_ball_screw_motor_torque_is_force_times_lead_over_two_pi_eta():
    lead = 0.005  # m per motor turn
    d = Drive(ratio=2 * np.pi / lead, torque_constant=0.05, resistance=1.0, efficiency=0.9)
    s = drive_series([d], np.array([[0.1]]), np.zeros((1, 1)), np.array([[200.0]]))  # 200 N pushed at 0.1 m/s
    assert s.tau_m[0, 0] == pytest.approx(200.0 * lead / (2 * np.pi * 0.9), rel=1e-14)
    assert s.omega_m[0, 0] == pytest.approx(0.1 / lead * 2 * np.pi, rel=1e-14)
    assert s.shaft_power[0, 0] == pytest.approx(200.0 * 0.1 / 0.9, rel=1e-14)


def test_the_rotor_is_an_extra_joint_inertia_n_squared_j_m():
    d = Drive(ratio=9.0, torque_constant=0.1, resistance=0.5, rotor_inertia=6.3e-5)
    qdd = np.array([[4.0], [-2.5]])
    assert reflected_inertia([d])[0] == pytest.approx(81 * 6.3e-5, rel=1e-15)
    assert reflected_inertia_torque([d], qdd)[:, 0] == pytest.approx(81 * 6.3e-5 * qdd[:, 0], rel=1e-15)
    # with no load, the motor torque seen through the (ideal) gearbox is that joint torque
    s = drive_series([d], np.array([[1.0], [1.0]]), qdd, np.zeros((2, 1)))
    assert d.ratio * s.tau_m[:, 0] == pytest.approx(reflected_inertia_torque([d], qdd)[:, 0], rel=1e-14)


def test_an_ideal_drive_conserves_energy_over_a_period():
    """η = 1, no friction: ∫P_el = ∫R i² + ∫u qd (the rotor's kinetic energy returns each period)."""
    T, S = 1.5, 64
    t, w = periodic_grid(T, S)
    om = 2 * np.pi / T
    qd = np.stack([0.8 * om * np.cos(om * t), 0.3 * 2 * om * np.cos(2 * om * t + 0.4)], axis=1)
    qdd = np.stack([-0.8 * om**2 * np.sin(om * t), -0.3 * 4 * om**2 * np.sin(2 * om * t + 0.4)], axis=1)
    u = np.stack([1.0 + 2.0 * np.sin(om * t + 0.3), -0.5 + np.cos(om * t)], axis=1)
    drives = [Drive(100.0, 0.03, 0.3, rotor_inertia=2e-5), Drive(50.0, 0.06, 0.8, rotor_inertia=5e-5)]
    e = drive_energy(drives, qd, qdd, u, w)
    assert e.energy_regen == pytest.approx(e.joule_energy + e.joint_work, rel=1e-12, abs=1e-12)
    assert np.all(e.energy_no_regen >= e.energy_regen)


@settings(max_examples=40, deadline=None)
@given(
    eta=st.floats(0.3, 1.0), coulomb=st.floats(0.0, 0.5), viscous=st.floats(0.0, 0.3),
    phase=st.floats(0.0, 6.3), bias=st.floats(-2.0, 2.0),
)  # fmt: skip
def test_gearbox_and_friction_losses_never_create_energy(eta, coulomb, viscous, phase, bias):
    """Whatever the load, the supply pays at least the Joule loss plus the work done on the joint."""
    T, S = 2.0, 48
    t, w = periodic_grid(T, S)
    om = 2 * np.pi / T
    qd = (om * np.cos(om * t))[:, None]
    qdd = (-(om**2) * np.sin(om * t))[:, None]
    u = (bias + 3.0 * np.sin(om * t + phase))[:, None]
    d = Drive(80.0, 0.04, 0.6, rotor_inertia=3e-5, coulomb=coulomb, viscous=viscous, efficiency=eta)
    e = drive_energy([d], qd, qdd, u, w)
    assert e.energy_regen[0] >= e.joule_energy[0] + e.joint_work[0] - 1e-12
    assert e.energy_no_regen[0] >= max(e.energy_regen[0], 0.0) - 1e-15


def test_friction_acts_at_the_joint_against_the_motion_and_not_at_rest():
    d = Drive(ratio=10.0, torque_constant=0.1, resistance=1.0, coulomb=0.3, viscous=0.05)
    s = drive_series([d], np.array([[2.0], [-2.0], [0.0]]), np.zeros((3, 1)), np.ones((3, 1)))
    assert s.tau_out[:, 0] == pytest.approx([1 + 0.3 + 0.1, 1 - 0.3 - 0.1, 1.0], rel=1e-15)


def test_rms_motor_torque_is_judged_against_the_continuous_rating():
    t, w = gauss_weights(1.0)
    u = np.full((t.size, 2), 7.6)  # 7.6 N m / 100 / 0.8 = 0.095 N m at each motor
    z = np.zeros_like(u)
    e = drive_energy([MAXON, Drive(100.0, 0.0302, 0.343, efficiency=0.8, continuous_torque=0.09)], z, z, u, w)
    assert e.rms_motor_torque == pytest.approx([0.095, 0.095], rel=1e-14)
    assert e.torque_ratio == pytest.approx([0.95, 0.095 / 0.09], rel=1e-14)
    assert e.within_rating.tolist() == [True, False]
    unrated = drive_energy([Drive(100.0, 0.03, 0.3)], z[:, :1], z[:, :1], u[:, :1], w)
    assert np.isnan(unrated.torque_ratio[0]) and unrated.within_rating[0]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(ratio=0.0), "gear ratio n must be > 0"),
        (dict(torque_constant=-0.1), "torque constant k_t must be > 0 N m/A"),
        (dict(efficiency=1.2), r"gearbox efficiency must lie in \(0, 1\]"),
        (dict(resistance=float("nan")), "drive resistance must be finite"),
        (dict(continuous_torque=0.0), "continuous torque rating must be > 0 N m"),
    ],
)
def test_an_unphysical_drive_is_refused_with_the_reason(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Drive(**{"ratio": 100.0, "torque_constant": 0.03, "resistance": 0.3, **kwargs})


def test_samples_of_the_wrong_shape_are_refused():
    t, w = gauss_weights(1.0)
    with pytest.raises(ValueError, match=r"u must have shape \(S, 2\)"):
        drive_energy([MAXON, MAXON], np.zeros((t.size, 2)), np.zeros((t.size, 2)), np.zeros((t.size, 3)), w)
    with pytest.raises(ValueError, match="quadrature weights must have shape"):
        joule_objective([MAXON], np.zeros((t.size, 1)), w[:-1])
