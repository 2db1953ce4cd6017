"""The slider law and the trajectory co-optimised (emulation/cooptimise.py, issue 15 `co_optimise`).

On the paper arm (Table 1 windows, reduced grid) with the PNSA on the shoulder (joint 2) and nonlinear
springs on joints 1 and 3; the PNSA is the minimal model of tests/emulation/conftest.py, analytic, so the
map itself is exact. Independent references: central differences of J in X and in delta; J of a PNSA
that exerts nothing equals the co-design's own cost with the shoulder unsprung, gradient included.
"""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.emulation.cooptimise import SliderLaw, co_optimise, robot_programmable_cost
from pnsa_cli.emulation.maps import SliderDrive, Transmission
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import spring_options
from pnsa_cli.trajectory.optimize import range_constraints, trajectory_constraints
from tests.emulation.conftest import L0, MinimalPNSA
from tests.trajectory.conftest import arm_problem

E = 1  # the shoulder, 0-based
N_DELTA = 6  # periodic Hermite intervals of delta over the period
SLIDER = SliderDrive(L0=L0, q_m_min=0.0, q_m_max=1.0, efficiency=0.6, hold_loss=1e-4)
WEIGHT, BETA = 0.3, 40.0  # mu [N m s], softplus sharpness [1/W]


@pytest.fixture(scope="module")
def arm_pnsa():
    p = arm_problem(seed=7, n_t=20, n_gauss=4, scale=0.02)
    lo, hi = p.robot.q_lower.copy(), p.robot.q_upper.copy()
    cost = TrajectoryCost(p.robot, p.grid, spring_options("nonlinear", lo, hi, 4, 0.2, sprung=(True, False, True)))
    mid = 0.5 * float(cost.evaluate(p.X0, gradient=False).q[:, E].min() + cost.evaluate(p.X0, gradient=False).q[:, E].max())
    tr = Transmission(n_t=0.8, q_j0=mid)
    t = p.grid.t
    law = SliderLaw(base=0.5 + 0.1 * np.sin(2 * np.pi * t / p.grid.T), base_dot=0.1 * 2 * np.pi / p.grid.T * np.cos(2 * np.pi * t / p.grid.T),
                    n_intervals=N_DELTA, t0=0.0, period=p.grid.T)  # fmt: skip
    return p, cost, tr, law, lo, hi


def _J(cost, p, law, tr, pnsa, X, delta):
    return robot_programmable_cost(cost, X, E, law, delta, pnsa, tr, SLIDER, WEIGHT, BETA)


def test_gradient_agrees_with_central_differences_in_x_and_in_delta(arm_pnsa):
    p, cost, tr, law, _, _ = arm_pnsa
    pnsa = MinimalPNSA(k_0=-2.0, k_1=30.0, k_3=-5.0)
    rng = np.random.default_rng(3)
    delta = 0.05 * rng.standard_normal(2 * N_DELTA)
    c = _J(cost, p, law, tr, pnsa, p.X, delta)
    assert np.all((c.q_m > SLIDER.q_m_min) & (c.q_m < SLIDER.q_m_max))  # inside the range: no clip in the differences
    z = p.par.z_of(p.X)
    g_z = p.par.E.T @ c.grad_X
    h = 1e-6
    for k in rng.choice(z.size, 12, replace=False):
        dz = np.zeros_like(z)
        dz[k] = h
        fd = (_J(cost, p, law, tr, pnsa, p.par.X_of(z + dz), delta).value - _J(cost, p, law, tr, pnsa, p.par.X_of(z - dz), delta).value) / (2 * h)
        assert g_z[k] == pytest.approx(fd, rel=1e-5, abs=1e-7 * abs(c.value))
    for k in range(delta.size):
        dd = np.zeros_like(delta)
        dd[k] = h
        fd = (_J(cost, p, law, tr, pnsa, p.X, delta + dd).value - _J(cost, p, law, tr, pnsa, p.X, delta - dd).value) / (2 * h)
        assert c.grad_delta[k] == pytest.approx(fd, rel=1e-5, abs=1e-7 * abs(c.value))


def test_a_pnsa_that_exerts_nothing_leaves_the_codesign_cost_and_gradient(arm_pnsa):
    p, cost, tr, law, _, _ = arm_pnsa
    nothing = MinimalPNSA(k_0=0.0, k_1=0.0, k_3=0.0)  # f_a = 0, F_m = 0: the shoulder is unsprung
    c = robot_programmable_cost(cost, p.X, E, law, np.zeros(2 * N_DELTA), nothing, tr, SLIDER, 0.0, BETA)
    ref = cost.evaluate(p.X, gradient=True)
    assert c.value == pytest.approx(ref.C, rel=1e-13)
    np.testing.assert_allclose(c.grad_X, ref.grad, rtol=1e-11, atol=1e-12 * np.abs(ref.grad).max())
    np.testing.assert_allclose(c.grad_delta, 0.0, atol=1e-14)
    assert c.C11_joint == pytest.approx(0.5 * float(p.grid.weights @ ref.u0[:, E] ** 2), rel=1e-13)


def test_a_passive_spring_on_the_emulated_joint_is_refused(arm_pnsa):
    p, _, tr, law, lo, hi = arm_pnsa
    sprung_everywhere = TrajectoryCost(p.robot, p.grid, spring_options("nonlinear", lo, hi, 4, 0.2))
    with pytest.raises(ValueError, match="joint 2 carries a passive spring"):
        robot_programmable_cost(sprung_everywhere, p.X, E, law, np.zeros(2 * N_DELTA), MinimalPNSA(), tr, SLIDER, WEIGHT, BETA)


def test_co_optimisation_descends_within_every_bound(arm_pnsa):
    p, cost, tr, law, lo, hi = arm_pnsa
    pnsa = MinimalPNSA(k_0=-2.0, k_1=30.0, k_3=-5.0)
    A, b = trajectory_constraints(p.par, lo, hi, np.full(3, 2.0))
    q_e = cost.evaluate(p.X0, gradient=False).q[:, E]
    span = q_e.max() - q_e.min()
    on_map_lo, on_map_hi = np.full(3, -np.inf), np.full(3, np.inf)
    on_map_lo[E], on_map_hi[E] = q_e.min() - 0.1 * span, q_e.max() + 0.1 * span
    Am, bm = range_constraints(p.par, on_map_lo, on_map_hi)
    A, b = np.vstack([A, Am]), np.concatenate([b, bm])
    start = _J(cost, p, law, tr, pnsa, p.X0, np.zeros(2 * N_DELTA))
    res = co_optimise(cost, p.par, p.X0, A, b, E, law, np.zeros(2 * N_DELTA), pnsa, tr, SLIDER, WEIGHT, BETA,
                      max_speed=0.05, maxiter=200, ftol=1e-9)  # fmt: skip
    assert res.start_value == pytest.approx(start.value, rel=1e-13)
    # from the initial trajectory: the co-design alone halves the arm's C (11) from there (Table 2, nonlinear
    # springs: 7.75 initial -> 3.87 optimal), so a working descent must gain far more than 10 %
    assert res.final_value < 0.9 * res.start_value
    assert res.violation <= 1e-8
    z = p.par.z_of(res.X)
    assert np.all(A @ z + b >= -1e-8)
    final = _J(cost, p, law, tr, pnsa, res.X, res.delta)
    assert final.value == pytest.approx(res.final_value, rel=1e-12)
    assert np.all(final.q_m >= SLIDER.q_m_min - 1e-12) and np.all(final.q_m <= SLIDER.q_m_max + 1e-12)
    Phi, dPhi = law.rows(p.grid.t)
    assert np.max(SLIDER.L0 * np.abs(law.base_dot + dPhi @ res.delta)) <= 0.05 * (1 + 1e-8)
    # the trajectory moved: the joints' stop windows are kept, so the start and end angles are the task's
    assert not np.allclose(res.X, p.X0)
    np.testing.assert_allclose(p.par.A_eq @ res.X, p.par.b_eq, atol=1e-9)
