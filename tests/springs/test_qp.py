"""Stiffness-constrained spring design (63)-(75): QP (OSQP, set up once) against the paper's enumeration
(76)-(88) and against the KKT conditions checked directly."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.cost import (
    SpringGrid,
    curvature_penalty,
    evaluate_cost,
    gauss_legendre_grid,
    optimal_springs,
    spring_cost_terms,
    spring_torque,
)
from pnsa_cli.springs.hermite import hermite_interpolate
from pnsa_cli.springs.kkt import enumerate_active_sets
from pnsa_cli.springs.qp import StiffnessConstrainedSprings, stiffness_constraints

# ------------------------------------------------------------------------------------ Fig. 7-like case
T7 = 20.0
P7 = np.array([0.2, 1.0, -0.6, 0.5])  # dwell positions p1-p4 (rad) of a joint, Table 1 timing
LAMBDA7 = 0.2  # Fig. 5(a)/6 value of lambda_1
KMIN7 = 0.05  # Fig. 7: stiffness >= 0.05 Nm/rad at p1-p4


def fig7_samples(amp=0.15, n_sub=80):
    """Joint trajectory that dwells at p1 [0,1] s, p2 [5,6] s, p3 [10,11] s, p4 [15,16] s and returns to p1
    at 20 s (Table 1 timing), as a C1 Hermite trajectory (30)-(33) with 1 s nodes; u0 = inertia + a
    position-dependent load (Nm)."""
    tn = np.arange(21.0)
    dwell = [0, 1, 5, 6, 10, 11, 15, 16, 20]
    xn = np.interp(tn, dwell, [P7[0], P7[0], P7[1], P7[1], P7[2], P7[2], P7[3], P7[3], P7[0]])
    moving = ~np.isin(tn, dwell)
    xn = xn + amp * np.sin(1.3 * tn) * moving
    vn = np.gradient(xn, tn) * moving
    x = np.empty(42)
    x[0::2], x[1::2] = xn, vn * 1.0  # (32): v dt with dt = 1 s
    t, w = gauss_legendre_grid(np.linspace(0, T7, n_sub + 1), 4)
    q = hermite_interpolate(x, t, 0.0, T7, 20)
    qdd = hermite_interpolate(x, t, 0.0, T7, 20, derivative=2)
    u0 = 0.05 * qdd + 0.12 * np.sin(3 * q)
    return q[:, None], u0[:, None], w


def fig7_problem():
    q, u0, w = fig7_samples()
    grid = SpringGrid([q.min() - 0.02], [q.max() + 0.02], 6)
    terms = spring_cost_terms(q, u0, w, grid)
    cons = stiffness_constraints(grid, [P7], KMIN7)
    return grid, terms, cons


def kkt_residuals(K, Z, G, cons, Y, eta):
    """Independent check of (76)-(79): stationarity, primal and dual feasibility, complementarity."""
    H = K + G
    stat = np.abs(H @ Y - Z + cons.A.T @ eta).max() / (np.abs(Z).max() + np.abs(H @ Y).max())  # (76)
    slack = cons.A @ Y - cons.b  # (77): Theta^T Y + D <= 0
    return stat, slack.max(), eta.min(), np.abs(eta * slack).max()


def test_constraint_rows_are_minus_stiffness():
    # A Y = dw/dq at p (64), so A Y <= b  <=>  k = -dw/dq >= k_min (63).
    grid = SpringGrid([-1.0, 0.0], [1.0, 2.0], 5)
    pos = [[-0.3, 0.7, 1.0], [0.0, 1.1]]
    cons = stiffness_constraints(grid, pos, [0.1, [0.2, 0.3]])
    Y = np.random.default_rng(0).normal(size=grid.n_params)
    dw = spring_torque(Y, np.array([[-0.3, 0.0], [0.7, 1.1], [1.0, 1.1]]), grid, derivative=1)
    np.testing.assert_allclose(cons.A @ Y, [dw[0, 0], dw[1, 0], dw[2, 0], dw[0, 1], dw[1, 1]], rtol=1e-12)
    np.testing.assert_allclose(cons.b, [-0.1, -0.1, -0.1, -0.2, -0.3])
    assert list(cons.joint) == [0, 0, 0, 1, 1] and list(cons.position_index) == [0, 1, 2, 0, 1]
    # a linear spring with restoring stiffness k: w = -k q; satisfies k >= k_min iff k >= k_min
    for k, ok in ((0.5, True), (0.15, False)):
        Yl = np.empty(grid.n_params)
        for i in range(2):
            y = np.empty(grid.block_size)
            y[0::2], y[1::2] = -k * grid.nodes(i), -k * grid.dq[i]  # (25) of w = -k q
            Yl[grid.block(i)] = y
        assert np.all(cons.A @ Yl <= cons.b + 1e-12) == ok


def test_position_outside_range_names_index():
    grid = SpringGrid([-1.0, 0.0], [1.0, 2.0], 4)
    with pytest.raises(NumericsError, match=r"joint 1 position 2 \(q = 2.5 rad\)"):
        stiffness_constraints(grid, [[0.0], [0.5, 1.0, 2.5]], 0.05)


def test_fig7_like_case_active_set_and_kkt():
    grid, terms, cons = fig7_problem()
    design = optimal_springs(terms, LAMBDA7)
    k_free = -spring_torque(design.Y, P7[:, None], grid, 1)[:, 0]
    assert np.sum(k_free < KMIN7) >= 2 and np.sum(k_free > KMIN7) >= 1  # the unconstrained spring violates some
    solver = StiffnessConstrainedSprings.for_grid(grid, cons)
    res = solver.solve_design(design)
    k = -spring_torque(res.Y, P7[:, None], grid, 1)[:, 0]
    assert np.all(k >= KMIN7 - 1e-10)
    np.testing.assert_allclose(k[res.active_mask], KMIN7, atol=1e-10)  # active tangents sit on the bound
    assert np.all(k[~res.active_mask] > KMIN7 + 1e-4)
    G = curvature_penalty(LAMBDA7, grid)
    stat, viol, eta_min, comp = kkt_residuals(terms.K, terms.Z, G, cons, res.Y, res.multipliers)
    assert stat < 1e-10 and viol < 1e-10 and eta_min >= 0 and comp < 1e-10
    # the paper's enumeration gives the same design and active set
    ref = enumerate_active_sets(terms.K, terms.Z, cons.A, cons.b, G)
    np.testing.assert_allclose(res.Y, ref.Y, rtol=0, atol=1e-9 * np.abs(ref.Y).max())
    assert np.array_equal(res.active_mask, ref.active_mask) and np.array_equal(ref.active_set, ref.active_mask)
    np.testing.assert_allclose(res.multipliers, ref.multipliers, atol=1e-8 * ref.multipliers.max())
    # costs: constrained C* (88) = residual evaluation of (60) at Y; above the unconstrained C*
    np.testing.assert_allclose(res.C_star, sum(evaluate_cost(terms, res.Y, LAMBDA7)), rtol=1e-10)
    np.testing.assert_allclose(res.cost_increase, ref.cost_increase, rtol=1e-8)
    assert design.C_star < res.C_star < terms.C0
    # Cholesky path with explicit matrices gives the same answer
    Y2, active2, eta2 = solver.solve(terms.K, terms.Z, G)
    np.testing.assert_allclose(Y2, res.Y, atol=1e-9 * np.abs(res.Y).max())
    assert np.array_equal(active2, res.active_mask) and np.allclose(eta2, res.multipliers, atol=1e-9)


def test_setup_once_and_resolve_with_new_trajectory():
    grid, terms, cons = fig7_problem()
    solver = StiffnessConstrainedSprings.for_grid(grid, cons)
    solver.solve_design(optimal_springs(terms, LAMBDA7))
    osqp_object = solver._solver
    G = curvature_penalty(LAMBDA7, grid)
    for amp in (0.05, 0.25, 0.4):
        q, u0, w = fig7_samples(amp=amp)
        t2 = spring_cost_terms(np.clip(q, grid.q_min[0], grid.q_max[0]), u0, w, grid)
        res = solver.solve_design(optimal_springs(t2, LAMBDA7))
        assert solver._solver is osqp_object  # updated, not rebuilt
        fresh = StiffnessConstrainedSprings.for_grid(grid, cons).solve(t2.K, t2.Z, G)
        ref = enumerate_active_sets(t2.K, t2.Z, cons.A, cons.b, G)
        np.testing.assert_allclose(res.Y, ref.Y, atol=1e-9 * np.abs(ref.Y).max())
        np.testing.assert_allclose(fresh.Y, ref.Y, atol=1e-9 * np.abs(ref.Y).max())
        assert np.array_equal(res.active_mask, ref.active_mask)


def test_inactive_constraints_leave_closed_form():
    grid, terms, _ = fig7_problem()
    design = optimal_springs(terms, LAMBDA7)
    cons = stiffness_constraints(grid, [P7], -10.0)  # stiffness >= -10 Nm/rad: satisfied anyway
    res = StiffnessConstrainedSprings.for_grid(grid, cons).solve_design(design)
    np.testing.assert_allclose(res.Y, design.Y, atol=1e-12 * np.abs(design.Y).max())
    assert not res.active_mask.any() and np.all(res.multipliers == 0) and res.cost_increase < 1e-20
    none = stiffness_constraints(grid, [[]], 0.05)
    res0 = StiffnessConstrainedSprings.for_grid(grid, none).solve_design(design)
    np.testing.assert_allclose(res0.Y, design.Y, rtol=0, atol=1e-14 * np.abs(design.Y).max())


def test_contradictory_constraints_name_positions():
    grid, terms, _ = fig7_problem()
    cons = stiffness_constraints(grid, [[0.2, 0.5]], [[0.05, 0.3]], k_max=[[1.0, 0.1]])
    solver = StiffnessConstrainedSprings.for_grid(grid, cons)
    with pytest.raises(NumericsError, match="contradict") as info:
        solver.solve_design(optimal_springs(terms, LAMBDA7))
    msg = str(info.value)
    assert "joint 0 position 1 (q = 0.5 rad, k >= 0.3" in msg and "joint 0 position 1 (q = 0.5 rad, k <= 0.1" in msg
    assert "position 0" not in msg
    with pytest.raises(NumericsError, match="contradict"):
        enumerate_active_sets(terms.K, terms.Z, cons.A, cons.b, curvature_penalty(LAMBDA7, grid))


def test_no_spring_joint():
    grid = SpringGrid([-1.0, -1.0], [1.0, 1.0], 4)
    t, w = gauss_legendre_grid(np.linspace(0, 4, 41), 3)
    q = np.stack([0.9 * np.sin(t * np.pi / 2), 0.9 * np.cos(t * np.pi / 2)], axis=1)
    u0 = np.stack([np.sin(2 * q[:, 0]), 0.3 * q[:, 1]], axis=1)
    terms = spring_cost_terms(q, u0, w, grid)
    design = optimal_springs(terms, 0.1, has_spring=[False, True])
    cons = stiffness_constraints(grid, [[], [0.0, 0.5]], 0.2)
    res = StiffnessConstrainedSprings.for_grid(grid, cons, has_spring=[False, True]).solve_design(design)
    assert np.all(res.Y[grid.block(0)] == 0)
    assert np.all(-spring_torque(res.Y, np.array([[0.0, 0.0], [0.0, 0.5]]), grid, 1)[:, 1] >= 0.2 - 1e-10)
    bad = stiffness_constraints(grid, [[0.1], []], 0.2)
    with pytest.raises(NumericsError, match="joint without spring.*joint 0 position 0"):
        StiffnessConstrainedSprings.for_grid(grid, bad, has_spring=[False, True])


def test_large_lambda_constrained_paths_agree():
    # lambda = 1e6: stacked-QR factor path against the Cholesky path and the enumeration.
    grid, terms, cons = fig7_problem()
    cons = stiffness_constraints(grid, [P7], 0.2)
    design = optimal_springs(terms, 1e6)
    solver = StiffnessConstrainedSprings.for_grid(grid, cons)
    a = solver.solve_design(design)
    G = curvature_penalty(1e6, grid)
    b = StiffnessConstrainedSprings.for_grid(grid, cons).solve(terms.K, terms.Z, G)
    ref = enumerate_active_sets(terms.K, terms.Z, cons.A, cons.b, G)
    np.testing.assert_allclose(a.Y, b.Y, atol=1e-6 * np.abs(a.Y).max())
    np.testing.assert_allclose(a.Y, ref.Y, atol=1e-6 * np.abs(a.Y).max())
    assert np.array_equal(a.active_mask, ref.active_mask) and a.active_mask.any()


def test_envelope_theorem_with_active_constraints():
    # dC*/dx of the constrained optimum (finite differences, active set unchanged) == dC/dx at fixed Y*.
    grid = SpringGrid([-0.6], [1.6], 5)
    t, w = gauss_legendre_grid(np.linspace(0, 4.0, 81), 3)
    cons = stiffness_constraints(grid, [[-0.2, 0.4, 1.2]], 1.0)
    solver = StiffnessConstrainedSprings.for_grid(grid, cons)

    def terms_at(x):
        q = x[0] + x[1] * np.sin(np.pi * t / 2)
        u0 = -0.3 * x[1] * (np.pi / 2) ** 2 * np.sin(np.pi * t / 2) + 2.0 * np.sin(q)
        return spring_cost_terms(q[:, None], u0[:, None], w, grid)

    def C_star(x):
        return solver.solve_design(optimal_springs(terms_at(x), 0.05)).C_star

    x = np.array([0.4, 0.9])
    res = solver.solve_design(optimal_springs(terms_at(x), 0.05))
    assert res.active_mask.any()
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        g_star = (C_star(x + e) - C_star(x - e)) / (2 * h)
        C_plus = sum(evaluate_cost(terms_at(x + e), res.Y, 0.05))
        C_minus = sum(evaluate_cost(terms_at(x - e), res.Y, 0.05))
        g_fixed = (C_plus - C_minus) / (2 * h)
        np.testing.assert_allclose(g_star, g_fixed, rtol=1e-5, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    N=st.integers(2, 5),
    n_joints=st.integers(1, 2),
    m=st.integers(1, 7),
    lam=st.sampled_from([0.0, 0.01, 0.2, 5.0]),
)
def test_qp_matches_enumeration_on_random_problems(seed, N, n_joints, m, lam):
    rng = np.random.default_rng(seed)
    q_min = rng.uniform(-1.0, 0.0, n_joints)
    q_max = q_min + rng.uniform(0.5, 2.0, n_joints)
    grid = SpringGrid(q_min, q_max, N)
    n_s = 60 * N
    q = q_min + (q_max - q_min) * rng.uniform(0, 1, (n_s, n_joints))
    c = rng.normal(size=(3, n_joints))
    u0 = c[0] * np.sin(3 * q) + c[1] * q + c[2] + 0.05 * rng.normal(size=q.shape)
    w = np.full(n_s, 1.0 / n_s)
    terms = spring_cost_terms(q, u0, w, grid)
    joint_of = rng.integers(0, n_joints, m)
    positions = [q_min[i] + (q_max[i] - q_min[i]) * rng.uniform(0, 1, np.sum(joint_of == i)) for i in range(n_joints)]
    Y_free = optimal_springs(terms, lam).Y
    free_k = [-grid.basis(i, p, derivative=1) @ Y_free[grid.block(i)] for i, p in enumerate(positions)]
    # bounds around the unconstrained stiffness so that some constraints bind and some do not
    k_min = [fk + rng.uniform(-1.0, 1.0, fk.shape) * (np.abs(fk) + 0.1) for fk in free_k]
    cons = stiffness_constraints(grid, positions, k_min)
    G = curvature_penalty(lam, grid)
    ref = enumerate_active_sets(terms.K, terms.Z, cons.A, cons.b, G)
    # keep clearly non-degenerate problems: active rows with clear multipliers, inactive rows with clear slack
    slack = cons.A @ ref.Y - cons.b
    assume(np.all(ref.multipliers[ref.active_set] > 1e-6 * max(1.0, ref.multipliers.max())))
    assume(np.all(slack[~ref.active_set] < -1e-6 * (np.abs(cons.b).max() + 1.0)))
    res = StiffnessConstrainedSprings.for_grid(grid, cons).solve_design(optimal_springs(terms, lam))
    np.testing.assert_allclose(res.Y, ref.Y, rtol=0, atol=1e-6 * np.abs(ref.Y).max())
    assert np.array_equal(res.active_mask, ref.active_mask)
    np.testing.assert_allclose(res.multipliers, ref.multipliers, rtol=1e-5, atol=1e-8 * max(1.0, ref.multipliers.max()))


def test_fig7_case_agrees_with_cvxpy():
    """A third, independent solver: the same QP (63)-(75) posed in cvxpy (its default conic solver, not
    OSQP's ADMM and not the paper's enumeration) gives the same spring and the same active set."""
    import cvxpy as cp

    grid, terms, cons = fig7_problem()
    G = curvature_penalty(LAMBDA7, grid)
    H = terms.K + G
    H = 0.5 * (H + H.T)
    Y = cp.Variable(H.shape[0])
    # (60) up to the constant C0: 1/2 Y'(K + G)Y - Z'Y, subject to the stiffness rows A Y <= b
    problem = cp.Problem(cp.Minimize(0.5 * cp.quad_form(Y, cp.psd_wrap(H)) - terms.Z @ Y), [cons.A @ Y <= cons.b])
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert problem.status == cp.OPTIMAL
    res = StiffnessConstrainedSprings.for_grid(grid, cons).solve_design(optimal_springs(terms, LAMBDA7))
    # with 1e-12 gap and feasibility tolerances the interior point agrees to 2e-10 of the largest node
    # value (measured); at Clarabel's default 1e-8 tolerances the weakly determined last node is off by 5e-6
    np.testing.assert_allclose(res.Y, Y.value, rtol=0, atol=1e-8 * np.abs(res.Y).max())
    eta = problem.constraints[0].dual_value
    assert np.array_equal(res.active_mask, eta > 1e-6 * max(1.0, eta.max()))


@pytest.mark.parametrize("gap", [0.0, 1e-13, 1e-9, 1e-7])
def test_two_bounds_at_one_joint_angle_are_one_bound(gap):
    """Regression (issue 22: a UR5e whose shoulder sits at the same angle at two waypoints, each with the Fig. 7 bound,
    ended in 'active stiffness constraints are inconsistent'). Bounds gap rad apart give the spring of the one bound
    to gap times the profile's sensitivity (measured: 4.9e-10 at 1e-9 rad), and both hold."""
    q, u0, w = fig7_samples()
    grid = SpringGrid([q.min() - 0.02], [q.max() + 0.02], 6)
    terms = spring_cost_terms(q, u0, w, grid)
    one = StiffnessConstrainedSprings.for_grid(grid, stiffness_constraints(grid, [[0.2]], 0.5)).solve_design(optimal_springs(terms, LAMBDA7))
    cons = stiffness_constraints(grid, [[0.2, 0.2 + gap]], 0.5)
    two = StiffnessConstrainedSprings.for_grid(grid, cons).solve_design(optimal_springs(terms, LAMBDA7))
    assert one.active_mask.all()  # the bound binds
    np.testing.assert_allclose(two.Y, one.Y, rtol=0, atol=1e-6 * gap / 1e-9 + 1e-12 * np.abs(one.Y).max() + 1e-15)
    # counted once, the second bound holds to its slope over the gap: |d^2w/dq^2| ~ 3 Nm/rad^2 here, so 3e-9 Nm/rad at 1e-9 rad
    assert np.all(cons.A @ two.Y <= cons.b + 1e-8)
