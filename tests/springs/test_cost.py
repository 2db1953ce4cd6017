"""Quadratic spring cost (37)-(45), curvature penalty (46)-(62) and linear springs, each checked against
direct quadrature of its defining integral or an independent computation."""

from fractions import Fraction

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.cost import (
    SpringGrid,
    curvature_matrix,
    curvature_penalty,
    evaluate_cost,
    gauss_legendre_grid,
    linear_spring_fit,
    optimal_springs,
    penalty_scale,
    spring_cost_terms,
    spring_torque,
)
from pnsa_cli.springs.hermite import hermite_basis, local_weights, node_positions

T = 4.0


def q_fun(t):
    """Smooth periodic two-joint trajectory (rad) whose range covers every spring interval."""
    t = np.asarray(t, dtype=float)
    return np.stack(
        [0.3 + 0.8 * np.sin(2 * np.pi * t / T) + 0.1 * np.cos(6 * np.pi * t / T),
         1.0 + 0.5 * np.cos(2 * np.pi * t / T)],
        axis=-1,
    )


def u0_fun(t):
    """Smooth torques (Nm) standing in for inverse dynamics."""
    t = np.asarray(t, dtype=float)
    return np.stack([np.sin(3 * t) + 0.2, 2 * np.cos(2 * np.pi * t / T) ** 3 + 1.0], axis=-1)


def make_grid(N=6):
    tt = np.linspace(0, T, 20001)
    qq = q_fun(tt)
    return SpringGrid(qq.min(axis=0) - 1e-3, qq.max(axis=0) + 1e-3, N)


def make_terms(grid, n_sub=40, n_points=4):
    t, w = gauss_legendre_grid(np.linspace(0, T, n_sub + 1), n_points)
    return spring_cost_terms(q_fun(t), u0_fun(t), w, grid)


# ----------------------------------------------------------------------------------------- quadrature
def test_gauss_legendre_grid_exact_for_degree_2n_minus_1():
    t, w = gauss_legendre_grid([0.0, 0.3, 1.0, 2.5], 3)
    assert t.shape == w.shape == (9,)
    for d in range(6):
        np.testing.assert_allclose(np.sum(w * t**d), 2.5 ** (d + 1) / (d + 1), rtol=1e-13)
    assert abs(np.sum(w * t**6) - 2.5**7 / 7) > 1e-6  # degree 6 is not exact for 3 points


# ----------------------------------------------------------------------------------- Q and G (52)-(61)
def test_curvature_matrix_against_quadrature_and_paper_blocks():
    # Q = sum_j int_0^1 psi~_j'' psi~_j''^T drho (52), computed by adaptive quadrature of (17)-(20)''.
    N = 3
    E = np.empty((4, 4))
    for a in range(4):
        for b in range(4):
            E[a, b] = scipy.integrate.quad(lambda r, a=a, b=b: local_weights(r, 2)[a] * local_weights(r, 2)[b], 0, 1)[0]
    Q_ref = np.zeros((2 * N + 2, 2 * N + 2))
    for j in range(N):
        Q_ref[2 * j:2 * j + 4, 2 * j:2 * j + 4] += E
    Q = curvature_matrix(N)
    np.testing.assert_allclose(Q, Q_ref, atol=1e-12)
    # Paper blocks (56), (57), (59) are right
    np.testing.assert_allclose(Q[:2, :2], [[12, 6], [6, 4]], atol=1e-12)  # Q0 (56)
    np.testing.assert_allclose(Q[-2:, -2:], [[12, -6], [-6, 4]], atol=1e-12)  # Q1 (57)
    np.testing.assert_allclose(Q[2:4, 2:4], [[24, 0], [0, 8]], atol=1e-12)  # Q3 (59)
    # ... but the printed Q2 (58) = [[-12, 6], [-6, 4]] is wrong in its (2,2) entry: it is 2.
    np.testing.assert_allclose(Q[:2, 2:4], [[-12, 6], [-6, 2]], atol=1e-12)
    # Consequence checked independently: the corrected Q annihilates affine profiles (zero curvature),
    # the printed one does not.
    nodes = node_positions(0.0, 1.0, N)
    y_affine = np.empty(2 * N + 2)
    y_affine[0::2] = 0.7 - 2.0 * nodes
    y_affine[1::2] = -2.0 / N
    assert np.max(np.abs(Q @ y_affine)) < 1e-12
    Q_printed = Q.copy()
    for j in range(N):
        Q_printed[2 * j + 1, 2 * j + 3] = Q_printed[2 * j + 3, 2 * j + 1] = 4.0
    assert np.max(np.abs(Q_printed @ y_affine)) > 0.1


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), N=st.integers(1, 6), lam=st.floats(1e-3, 1e3))
def test_penalty_equals_defining_integral(seed, N, lam):
    # 1/2 y^T G y (61) == 1/2 lambda/(N dq) int (d2w/dq2)^2 dq (48), integral by adaptive quadrature per interval
    rng = np.random.default_rng(seed)
    q_min, q_max = -0.4, 1.3
    grid = SpringGrid([q_min], [q_max], N)
    y = rng.normal(size=2 * N + 2)
    G = curvature_penalty(lam, grid)
    nodes = node_positions(q_min, q_max, N)
    dq = (q_max - q_min) / N

    def w2(x):
        return (hermite_basis([min(x, q_max)], q_min, q_max, N, 2) @ y)[0] ** 2

    integral = sum(scipy.integrate.quad(w2, nodes[j] + 1e-13, nodes[j + 1] - 1e-13)[0] for j in range(N))
    np.testing.assert_allclose(0.5 * y @ G @ y, 0.5 * lam / (N * dq) * integral, rtol=1e-9)


# ------------------------------------------------------------------------------- C0, Z, K (39)-(41)
def _node_crossings(grid):
    """Times where some q_i(t) crosses a spring node: the integrands' second derivatives jump there."""
    tt = np.linspace(0, T, 4001)
    qq = q_fun(tt)
    out = []
    for i in range(grid.n_joints):
        for x in grid.nodes(i):
            g = qq[:, i] - x
            for k in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0):
                out.append(scipy.optimize.brentq(lambda s, i=i, x=x: q_fun(s)[i] - x, tt[k], tt[k + 1], xtol=1e-15))
    return sorted(out)


def _quad(f, points):
    return scipy.integrate.quad(f, 0.0, T, points=points, limit=400, epsabs=1e-14, epsrel=1e-13)[0]


def test_K_Z_C0_against_adaptive_quadrature_of_their_integrals():
    # With the node-crossing times as extra breakpoints every integrand is a polynomial in q(t) on each
    # piece, so 5-point Gauss-Legendre sums must reproduce the adaptive-quadrature integrals to ~1e-12.
    grid = make_grid(N=4)
    pts = _node_crossings(grid)
    t, w = gauss_legendre_grid(np.union1d(np.linspace(0, T, 41), pts), 5)
    terms = spring_cost_terms(q_fun(t), u0_fun(t), w, grid)
    i = 0
    blk = grid.block(i)

    def psi(t):
        return hermite_basis([q_fun(t)[i]], grid.q_min[i], grid.q_max[i], grid.n_intervals)[0]

    nb = grid.block_size
    K_ref = scipy.integrate.quad_vec(lambda t: np.outer(psi(t), psi(t)), 0.0, T, points=pts, epsabs=1e-14,
                                     epsrel=1e-13, limit=2000)[0]  # (41)
    Z_ref = scipy.integrate.quad_vec(lambda t: psi(t) * u0_fun(t)[i], 0.0, T, points=pts, epsabs=1e-14,
                                     epsrel=1e-13, limit=2000)[0]  # (40)
    assert K_ref.shape == (nb, nb)
    C0_ref = 0.5 * _quad(lambda t: float(np.sum(u0_fun(t) ** 2)), [])  # (39)
    np.testing.assert_allclose(terms.K[blk, blk], K_ref, atol=1e-11 * np.abs(K_ref).max())
    np.testing.assert_allclose(terms.Z[blk], Z_ref, atol=1e-11 * np.abs(Z_ref).max())
    np.testing.assert_allclose(terms.C0, C0_ref, rtol=1e-12)
    # K is block diagonal (29): no coupling between the springs of different joints
    assert np.all(terms.K[blk, grid.block(1)] == 0)


def test_quadrature_converges_under_refinement():
    # Composite 3-point Gauss-Legendre on a uniform grid: the error of K and Z against a much finer grid
    # falls at third order in the step (fitted log-log slope; the integrands are C1 with second-derivative
    # jumps where q crosses a spring node, so no composite rule does better than h^3 there).
    grid = make_grid(N=5)
    ref = make_terms(grid, n_sub=5120, n_points=3)
    levels = [10, 20, 40, 80, 160, 320]
    errs = []
    for n_sub in levels:
        t = make_terms(grid, n_sub=n_sub, n_points=3)
        errs.append(max(np.abs(t.K - ref.K).max() / np.abs(ref.K).max(),
                        np.abs(t.Z - ref.Z).max() / np.abs(ref.Z).max()))
    slope = -np.polyfit(np.log(levels), np.log(errs), 1)[0]
    assert slope > 2.7, (errs, slope)  # measured 3.36
    assert errs[-1] < 1e-6  # measured 2.9e-7 at 320 subintervals of 12.5 ms


def test_linear_trajectory_gives_hermite_mass_matrix_exactly():
    # q(t) = q_min + L t / T makes K = (T/L) int psi psi^T dq: the textbook cubic Hermite mass matrix
    # (dq/420) [[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]] per interval
    # in the (f, s dq) variables. 4 Gauss points per node-aligned interval integrate degree 6 exactly.
    N, q_min, q_max = 5, -0.5, 1.0
    grid = SpringGrid([q_min], [q_max], N)
    t, w = gauss_legendre_grid(np.linspace(0, T, N + 1), 4)
    q = q_min + (q_max - q_min) * t / T
    terms = spring_cost_terms(q[:, None], np.ones((t.size, 1)), w, grid)
    M = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]]) / 420.0
    dq = (q_max - q_min) / N
    K_ref = np.zeros((2 * N + 2, 2 * N + 2))
    for j in range(N):
        K_ref[2 * j:2 * j + 4, 2 * j:2 * j + 4] += T / (q_max - q_min) * dq * M
    np.testing.assert_allclose(terms.K, K_ref, atol=1e-14)
    # Z with u0 = 1: int psi dt; f-columns sum to T (partition of unity)
    np.testing.assert_allclose(terms.Z[0::2].sum(), T, rtol=1e-14)


# --------------------------------------------------------------------------- closed form (44), (45), (62)
@pytest.mark.parametrize("lam", [0.0, 0.2, 30.0])
def test_closed_form_is_stationary_and_cost_matches_62(lam):
    grid = make_grid()
    terms = make_terms(grid)
    d = optimal_springs(terms, lam)
    G = curvature_penalty(lam, grid)
    H = terms.K + G
    r = H @ d.Y - terms.Z  # (43)/(44): (K + G) Y* = Z, backward error at rounding level
    assert np.abs(r).max() < 1e-13 * np.linalg.norm(H, 2) * np.abs(d.Y).max()
    C62 = terms.C0 - 0.5 * terms.Z @ np.linalg.solve(H, terms.Z)  # (45)/(62)
    np.testing.assert_allclose(d.C_star, C62, rtol=1e-10)
    C60 = terms.C0 - terms.Z @ d.Y + 0.5 * d.Y @ H @ d.Y  # (60)
    np.testing.assert_allclose(d.C_star, C60, rtol=1e-10)
    # residual form is the actuator torque cost 1/2 sum w ||u0 - w(q)||^2 (11), (13)
    w_q = spring_torque(d.Y, terms.q, grid)
    u = u0_fun(_times(terms)) - w_q
    np.testing.assert_allclose(d.C_actuator, 0.5 * np.sum(terms.weights[:, None] * u**2), rtol=1e-12)
    assert d.C_star < terms.C0


def _times(terms, n_sub=40, n_points=4):
    t, _ = gauss_legendre_grid(np.linspace(0, T, n_sub + 1), n_points)
    assert t.size == terms.q.shape[0]
    return t


def _exact_solve(A, b):
    """Gaussian elimination in exact rational arithmetic."""
    n = len(A)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(n):
        p = next(r for r in range(c, n) if M[r][c] != 0)
        M[c], M[p] = M[p], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            if f:
                M[r] = [x - f * y for x, y in zip(M[r], M[c], strict=True)]
    x = [Fraction(0)] * n
    for r in range(n - 1, -1, -1):
        x[r] = (M[r][n] - sum(M[r][k] * x[k] for k in range(r + 1, n))) / M[r][r]
    return x


def test_lambda_1e6_against_exact_rational_reference():
    # Exact solution of (K + G) Y = Z for the float data (design matrix, weights, mu) converted exactly to
    # rationals, with the exact integer Q: the stacked-QR result must agree to 1e-12 relative although
    # cond(K + G) = 7e8 and 5e9 here.
    N = 4
    grid = make_grid(N)
    t, w = gauss_legendre_grid(np.linspace(0, T, 21), 3)
    terms = spring_cost_terms(q_fun(t), u0_fun(t), w, grid)
    lam = 1e6
    d = optimal_springs(terms, lam)
    mu = penalty_scale(lam, grid)
    Q_int = [[Fraction(int(round(v))) for v in row] for row in curvature_matrix(N)]
    for i in range(grid.n_joints):
        A = [[Fraction(float(v)) for v in row] for row in terms.design[i]]
        b = [Fraction(float(v)) for v in terms.target[:, i]]
        nb = grid.block_size
        H = [[sum((A[k][a] * A[k][c] for k in range(len(A))), Fraction(0)) + Fraction(float(mu[i])) * Q_int[a][c]
              for c in range(nb)] for a in range(nb)]
        Zx = [sum((A[k][a] * b[k] for k in range(len(A))), Fraction(0)) for a in range(nb)]
        Y_exact = np.array([float(v) for v in _exact_solve(H, Zx)])
        err = np.abs(d.Y[grid.block(i)] - Y_exact).max() / np.abs(Y_exact).max()
        assert err < 1e-12, err  # measured 1.4e-15 and 4.9e-16; np.linalg.solve(K + G, Z) gives 6e-9 and 1.1e-7
        assert np.linalg.cond(np.array([[float(v) for v in r] for r in H])) > 1e8  # the case is really stiff


def test_large_lambda_tends_to_least_squares_linear_spring():
    grid = make_grid()
    terms = make_terms(grid)
    lin = linear_spring_fit(terms)
    # independent affine fit: weighted polyfit of u0_i against q_i
    for i in range(grid.n_joints):
        b, c = np.polyfit(terms.q[:, i] - lin.q_ref[i], terms.target[:, i] / np.sqrt(terms.weights), 1,
                          w=np.sqrt(terms.weights))
        np.testing.assert_allclose([lin.offset[i], lin.slope[i]], [c, b], rtol=1e-10)
        np.testing.assert_allclose(lin.stiffness[i], -b, rtol=1e-10)
    # the Hermite parameters reproduce the affine profile
    qq = np.stack([np.linspace(grid.q_min[i], grid.q_max[i], 17) for i in range(2)], axis=1)
    np.testing.assert_allclose(spring_torque(lin.Y, qq, grid), lin.offset + lin.slope * (qq - lin.q_ref), atol=1e-12)
    # O(1/lambda) convergence of the penalised design to the affine fit, and agreement at 1e10
    dist = [np.abs(optimal_springs(terms, lam).Y - lin.Y).max() for lam in (1e4, 1e6, 1e8)]
    ratios = np.array(dist[:-1]) / np.array(dist[1:])
    assert np.all((ratios > 50) & (ratios < 200)), ratios
    d10 = optimal_springs(terms, 1e10)
    assert np.abs(d10.Y - lin.Y).max() < 1e-8 * np.abs(lin.Y).max()
    np.testing.assert_allclose(d10.C_star, lin.C_star, rtol=1e-8)
    # nonlinear springs never do worse than linear ones, linear never worse than none (Table 2 ordering)
    assert optimal_springs(terms, 0.0).C_star <= lin.C_star <= terms.C0


def test_no_spring_joint_has_zero_parameters():
    grid = make_grid()
    terms = make_terms(grid)
    both = optimal_springs(terms, 0.2)
    only0 = optimal_springs(terms, 0.2, has_spring=[True, False])
    assert np.all(only0.Y[grid.block(1)] == 0)
    np.testing.assert_allclose(only0.Y[grid.block(0)], both.Y[grid.block(0)], rtol=1e-12)  # decoupled (29)
    C0_1 = 0.5 * np.sum(terms.target[:, 1] ** 2)
    C_0 = evaluate_cost(terms, np.concatenate([both.Y[grid.block(0)], np.zeros(grid.block_size)]), 0.2)
    np.testing.assert_allclose(only0.C_star, sum(C_0), rtol=1e-12)
    assert only0.C_star > both.C_star and abs(sum(C_0) - C0_1) < sum(C_0)
    none = optimal_springs(terms, 0.2, has_spring=[False, False])
    np.testing.assert_allclose(none.C_star, terms.C0, rtol=1e-14)
    lin = linear_spring_fit(terms, has_spring=[False, True])
    assert np.all(lin.Y[grid.block(0)] == 0)


def test_uncovered_spring_interval_raises_unless_penalised():
    # The trajectory stays in the lower half of joint 0's range: with lambda = 0 its K is singular.
    grid = SpringGrid([-1.0], [1.0], 4)
    t, w = gauss_legendre_grid(np.linspace(0, T, 41), 3)
    q = (-1.0 + 0.9 * (1 - np.cos(2 * np.pi * t / T)) / 2)[:, None]
    terms = spring_cost_terms(q, np.sin(t)[:, None], w, grid)
    with pytest.raises(NumericsError, match=r"joint 1: no trajectory sample in its spring interval\(s\) \[3, 4\] of 4; set lambda_1 > 0"):
        optimal_springs(terms, 0.0)
    d = optimal_springs(terms, 0.1)  # the curvature penalty determines the profile where no sample is
    assert np.all(np.isfinite(d.Y))
    with pytest.raises(ValueError, match="joint 0"):
        spring_cost_terms(q + 1.5, np.sin(t)[:, None], w, grid)


def test_envelope_theorem_gradient():
    # dC*/dx (finite differences of the re-optimised cost) equals dC/dx at fixed Y = Y*(x) (module docstring).
    grid = SpringGrid([-0.6], [1.6], 5)
    t, w = gauss_legendre_grid(np.linspace(0, T, 81), 3)

    def samples(x):
        q = x[0] + x[1] * np.sin(2 * np.pi * t / T)
        qdd = -x[1] * (2 * np.pi / T) ** 2 * np.sin(2 * np.pi * t / T)
        u0 = 0.3 * qdd + 2.0 * np.sin(q)  # pendulum inverse dynamics
        return q[:, None], u0[:, None]

    def C_star(x):
        q, u0 = samples(x)
        return optimal_springs(spring_cost_terms(q, u0, w, grid), 0.05).C_star

    def C_fixed(x, Y):
        q, u0 = samples(x)
        return sum(evaluate_cost(spring_cost_terms(q, u0, w, grid), Y, 0.05))

    x = np.array([0.4, 0.9])
    q, u0 = samples(x)
    Y = optimal_springs(spring_cost_terms(q, u0, w, grid), 0.05).Y
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        g_star = (C_star(x + e) - C_star(x - e)) / (2 * h)
        g_fixed = (C_fixed(x + e, Y) - C_fixed(x - e, Y)) / (2 * h)
        np.testing.assert_allclose(g_star, g_fixed, rtol=1e-6, atol=1e-9)
        # and the analytic chain rule with w, dw/dq at the samples (what the trajectory side implements)
        dq = np.array([1.0, 0.0])[k] + np.array([0.0, 1.0])[k] * np.sin(2 * np.pi * t / T)
        ddq = np.array([0.0, 1.0])[k] * -(2 * np.pi / T) ** 2 * np.sin(2 * np.pi * t / T)
        du0 = 0.3 * ddq + 2.0 * np.cos(q[:, 0]) * dq
        u = u0[:, 0] - spring_torque(Y, q, grid)[:, 0]
        g_chain = np.sum(w * u * (du0 - spring_torque(Y, q, grid, 1)[:, 0] * dq))
        np.testing.assert_allclose(g_chain, g_fixed, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("hair", [0.0, 1e-8])
@pytest.mark.parametrize("lam", [0.0, 0.2, 1e6])
def test_a_joint_at_rest_gets_the_constant_least_squares_spring(hair, lam):
    """Issue 22 (sprung-joint-the-task-does-not-move, -moved-by-a-hair): a joint the samples hold at one angle (or within
    SPRING_REST_RTOL of its range) fixes its spring's torque there and no stiffness; every design then takes the least
    stiff profile, the constant c = (sum_k w_k u0_k) / (sum_k w_k) (the least-squares constant), and a finite C*. Before,
    the linear fit raised with a 0-based joint, the penalised design raised 'K + G is singular' for lambda > 0, and a
    1e-8 rad hair gave a least-squares stiffness of ~1e8 Nm/rad (the timing of u0 read through a joint that stands still)."""
    from pnsa_cli.springs import qp

    moving = make_grid(4)  # joint 1 covers every interval, so lambda = 0 determines its spring
    grid = SpringGrid([moving.q_min[0], -1.5], [moving.q_max[0], 1.5], 4)
    t, w = gauss_legendre_grid(np.linspace(0, T, 41), 3)
    q = q_fun(t)
    q[:, 1] = 0.5 + hair * np.sin(2 * np.pi * t / T)
    u0 = u0_fun(t)
    terms = spring_cost_terms(q, u0, w, grid)
    c = float(w @ u0[:, 1]) / float(w.sum())
    qq = np.stack([np.zeros(9), np.linspace(-1.5, 1.5, 9)], axis=1)
    C_const = 0.5 * float(w @ (u0[:, 1] - c) ** 2)
    lin = linear_spring_fit(terms)
    assert lin.slope[1] == 0.0 and lin.offset[1] == pytest.approx(c, rel=1e-14)
    unsprung = linear_spring_fit(terms, has_spring=[True, False]).C_star  # joint 2 carries its whole u0
    assert lin.C_star == pytest.approx(unsprung - 0.5 * float(w @ u0[:, 1] ** 2) + C_const, rel=1e-12)
    d = optimal_springs(terms, lam)
    np.testing.assert_allclose(spring_torque(d.Y, qq, grid)[:, 1], c, rtol=1e-9)
    np.testing.assert_allclose(spring_torque(d.Y, qq, grid, 1)[:, 1], 0.0, atol=1e-9 * abs(c))
    # the joint that moves is designed as before (decoupled, (29))
    np.testing.assert_allclose(d.Y[grid.block(0)], optimal_springs(terms, lam, has_spring=[True, False]).Y[grid.block(0)], rtol=1e-12)
    # the factor the stiffness-constrained QP re-uses is that of the least stiff design: its optimum is d.Y, and a
    # stiffness bound on the resting joint can be met (at a cost)
    np.testing.assert_allclose(d.factor.params_from_v(d.factor.v0), d.Y, rtol=1e-12, atol=1e-12 * np.abs(d.Y).max())
    cons = qp.stiffness_constraints(grid, [[], [0.5]], [[], [2.0]])
    con = qp.StiffnessConstrainedSprings.for_grid(grid, cons).solve_design(d)
    assert -spring_torque(con.Y, np.array([[0.0, 0.5]]), grid, 1)[0, 1] == pytest.approx(2.0, rel=1e-6)


def test_a_joint_that_moves_a_little_more_than_at_rest_is_fitted_by_least_squares():
    """Above SPRING_REST_RTOL of its range a joint's motion determines its spring as before: the linear fit is the
    weighted least-squares line through its samples."""
    from pnsa_cli.tolerances import SPRING_REST_RTOL

    grid = SpringGrid([-1.0], [1.0], 2)
    t, w = gauss_legendre_grid(np.linspace(0, T, 41), 3)
    s = np.sin(2 * np.pi * t / T)
    q = (0.2 + 10 * SPRING_REST_RTOL * s)[:, None]
    u0 = (1.0 + 3.0 * s)[:, None]
    lin = linear_spring_fit(spring_cost_terms(q, u0, w, grid))
    assert lin.slope[0] == pytest.approx(3.0 / (10 * SPRING_REST_RTOL), rel=1e-6)
