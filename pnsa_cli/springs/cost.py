"""Actuator-torque cost of a trajectory as a quadratic function of the parallel-spring torque profiles.

Schmit & Okada 2012, Sections 2.2, 4.1, 4.2. Robot joints are driven by an actuator u and a parallel
spring w_i(q_i) (1), so u = u0 - w(q) (13) with u0 from inverse dynamics (12). The cost
C = 1/2 int ||u||^2 dt (11) with the Hermite spring profiles w(q) = Psi(q)^T Y (27) is

    C(X, Y) = C0 - Z^T Y + 1/2 Y^T K Y                                         (38)
    C0 = 1/2 int ||u0||^2 dt,  Z = int Psi(q) u0 dt,  K = int Psi(q) Psi(q)^T dt   (39)-(41)

and with the curvature penalty 1/2 sum_i lambda_i/(N dq_i) int (d2 w_i/dq_i^2)^2 dq_i = 1/2 Y^T G Y
(47)-(61) the optimal springs and the cost at optimal spring design are

    Y*(X) = (K + G)^{-1} Z,   C*(X) = C0 - 1/2 Z^T (K + G)^{-1} Z                 (44), (45), (62).

Quadrature. The time integrals are replaced by a weighted sum over the samples t_k supplied by the
caller: int f dt ~ sum_k w_k f(t_k). `gauss_legendre_grid` gives composite Gauss-Legendre nodes and
weights on caller-chosen breakpoints (use the trajectory nodes (30), refined, as breakpoints: u0 jumps
there because qdd of a C1 cubic Hermite trajectory does). C0, Z and K are then *exactly* the
quadrature sums; the integrand is C1 but its second derivative jumps where q_i(t) crosses a spring node
(15), so a composite rule converges at third order in the time step whatever its degree
(tests/springs/test_cost.py measures it).

Decoupling. Psi is block diagonal (29) and w_i depends on q_i only, so K = blockdiag(K_i) with
K_i = int psi_i psi_i^T dt, Z_i = int psi_i u0_i dt, and G is block diagonal (61): each spring is
designed independently given the trajectory. Joint i's block holds parameters
[2(N+1) i, 2(N+1)(i+1)).

Numerically stable solve. K_i = A_i^T A_i with A_i = diag(sqrt(w_k)) psi_i(q_i(t_k))^T, Z_i = A_i^T b_i
with b_i = sqrt(w_k) u0_i(t_k), and Q = L^T L with the exact integer factor of `curvature_factor`
(whose null space is exactly the affine profiles). Y*_i is computed as the least-squares solution of
the stacked system [sqrt(mu_i) L; A_i] y_i ~ [0; b_i], mu_i = lambda_i/(N dq_i^4), by Householder QR
with column pivoting and the heavy penalty rows first (row sorting, Powell & Reid), never by forming
(K + G)^{-1}. The cost is evaluated as the residual 1/2 ||b - A Y||^2 + 1/2 Y^T G Y, which equals (62)
at the optimum without its cancellation. The triangular factors are kept (SpringFactor) so that
springs/qp.py re-uses them for the stiffness-constrained problem.

Linear springs (Table 2, "optimal linear spring"). A linear spring here is an affine profile
w_i(q) = c_i + b_i (q - q_ref_i): preload c_i (Nm) and stiffness k_i = -b_i (Nm/rad) (restoring
convention of Section 4.3). Affine profiles are exactly the null space of Q, so the penalised design
tends to the least-squares affine fit as lambda_i -> inf (with error O(1/lambda_i)); `linear_spring_fit`
computes that limit exactly. A joint with no spring has y_i = 0 (has_spring[i] = False).

Gradient for the outer trajectory optimisation (envelope theorem). C*(X) = min_Y C(X, Y) over a
feasible set that does not depend on X: the stiffness constraints (73) depend only on the spring
grid and the designer's positions, so they are independent of X as long as the spring ranges
[q_min_i, q_max_i] are held fixed while X changes. The minimiser is unique (K + G positive definite),
so by Danskin's theorem C* is differentiable and

    dC*/dX = dC/dX (X, Y) at Y = Y*(X),

with or without active stiffness constraints (the multiplier term eta^T (Theta^T Y + D) of (76) does
not depend on X, so it contributes nothing; C* stays C1 even where the active set changes). With the
quadrature above and Y held fixed,

    dC/dX = sum_k w_k (u0_k - w(q_k))^T (du0_k/dX - diag(dw/dq(q_k)) dq_k/dX),

so the trajectory side needs u = u0 - w(q) and dw/dq at the samples: `spring_torque`. If the spring
ranges are tied to the trajectory (e.g. min/max of q(t)), the envelope argument fails for the
constrained problem and the range dependence must be differentiated explicitly.

Units: q in rad, u0 and w in Nm, t in s; Y in Nm; K in s; Z in Nm s; C0 and C in N^2 m^2 s;
lambda_i in s rad^4 (so that the penalty has the unit of C).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.hermite import hermite_basis, locate, node_positions
from pnsa_cli.tolerances import SPRING_RANK_RTOL, SPRING_REST_RTOL


@dataclass(frozen=True)
class SpringGrid:
    """Spring ranges [q_min_i, q_max_i] (rad) of the n joints, each split into N equal intervals (15)."""

    q_min: np.ndarray
    q_max: np.ndarray
    n_intervals: int

    def __post_init__(self):
        q_min = np.atleast_1d(np.asarray(self.q_min, dtype=float)).copy()
        q_max = np.atleast_1d(np.asarray(self.q_max, dtype=float)).copy()
        if q_min.ndim != 1 or q_min.shape != q_max.shape:
            raise ValueError(f"q_min and q_max must be 1-D of equal length, got {q_min.shape}, {q_max.shape}")
        if not (np.all(np.isfinite(q_min)) and np.all(np.isfinite(q_max))):
            raise ValueError("spring ranges must be finite")
        bad = np.flatnonzero(~(q_max > q_min))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"spring range of joint {i} is empty: [{q_min[i]}, {q_max[i]}] rad")
        n = self.n_intervals
        if isinstance(n, bool) or int(n) != n or int(n) < 1:
            raise ValueError(f"n_intervals must be a positive integer, got {n!r}")
        q_min.flags.writeable = False
        q_max.flags.writeable = False
        object.__setattr__(self, "q_min", q_min)
        object.__setattr__(self, "q_max", q_max)
        object.__setattr__(self, "n_intervals", int(n))

    @property
    def n_joints(self) -> int:
        return int(self.q_min.shape[0])

    @property
    def block_size(self) -> int:
        """Number 2(N+1) of parameters of one spring (25)."""
        return 2 * (self.n_intervals + 1)

    @property
    def n_params(self) -> int:
        return self.n_joints * self.block_size

    @property
    def dq(self) -> np.ndarray:
        """Interval lengths dq_i (rad) (15)."""
        return (self.q_max - self.q_min) / self.n_intervals

    def block(self, i: int) -> slice:
        """Slice of joint i's parameters y_i in Y (28)."""
        return slice(i * self.block_size, (i + 1) * self.block_size)

    def nodes(self, i: int) -> np.ndarray:
        """Spring nodes q_ij of joint i (rad) (15)."""
        return node_positions(self.q_min[i], self.q_max[i], self.n_intervals)

    def basis(self, i: int, q_i, derivative: int = 0) -> np.ndarray:
        """Rows psi_i(q_i)^T (or d/dq, d2/dq2) of joint i's spring, shape (len(q_i), 2(N+1)) (24), (65)."""
        return hermite_basis(q_i, self.q_min[i], self.q_max[i], self.n_intervals, derivative)


@dataclass(frozen=True)
class SpringCostTerms:
    """The quadratic structure (38)-(41) of the cost in the spring parameters for one trajectory.

    C0 (N^2 m^2 s), Z (Nm s, shape (n_params,)), K (s, shape (n_params, n_params), block diagonal).
    design[i] = diag(sqrt(w_k)) psi_i(q_i(t_k))^T and target[:, i] = sqrt(w_k) u0_i(t_k) are the
    least-squares form: K_i = design[i]^T design[i], Z_i = design[i]^T target[:, i].
    q (rad) and weights (s) are the samples the sums were built from.
    """

    grid: SpringGrid
    C0: float
    Z: np.ndarray
    K: np.ndarray
    design: tuple[np.ndarray, ...]
    target: np.ndarray
    q: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class SpringFactor:
    """Factored K + G, block by block: F_b = R_b P_b^T with F_b^T F_b = (K + G)_b.

    blocks[b] are the parameter indices of block b (only springs that exist); R[b] upper triangular,
    perm[b] the column permutation (F_b y = R_b y[perm_b]); c[b] = F_b^{-T} Z_b, so the unconstrained
    optimum of block b is F_b^{-1} c_b and the cost is C = C0 - 1/2 sum ||c_b||^2 + 1/2 ||F Y - c||^2.
    Parameters outside every block are fixed to zero (joints without a spring).
    """

    n_params: int
    blocks: tuple[np.ndarray, ...]
    R: tuple[np.ndarray, ...]
    perm: tuple[np.ndarray, ...]
    c: tuple[np.ndarray, ...]

    @property
    def free(self) -> np.ndarray:
        """Indices of all free parameters, in block order (the order of the v coordinates)."""
        if not self.blocks:
            return np.zeros(0, dtype=np.int64)
        return np.concatenate([b[p] for b, p in zip(self.blocks, self.perm, strict=True)])

    def params_from_v(self, v: np.ndarray) -> np.ndarray:
        """Y from the whitened coordinates v = F Y (stacked block by block)."""
        Y = np.zeros(self.n_params)
        start = 0
        for b, R, p in zip(self.blocks, self.R, self.perm, strict=True):
            k = b.shape[0]
            Y[b[p]] = scipy.linalg.solve_triangular(R, v[start:start + k], lower=False)
            start += k
        return Y

    def whiten_rows(self, A: np.ndarray) -> np.ndarray:
        """A F^{-1} restricted to the free parameters (columns in v order): constraints A Y in terms of v."""
        A = np.asarray(A, dtype=float)
        out = np.zeros((A.shape[0], sum(b.shape[0] for b in self.blocks)))
        start = 0
        for b, R, p in zip(self.blocks, self.R, self.perm, strict=True):
            k = b.shape[0]
            # (A_b P) R^{-1} = (R^{-T} (A_b P)^T)^T
            out[:, start:start + k] = scipy.linalg.solve_triangular(R, A[:, b[p]].T, trans="T", lower=False).T
            start += k
        return out

    @property
    def v0(self) -> np.ndarray:
        """Whitened unconstrained optimum F Y* (stacked c_b)."""
        return np.concatenate(self.c) if self.c else np.zeros(0)


@dataclass(frozen=True)
class SpringDesign:
    """Optimal spring parameters for one trajectory and the cost they leave.

    Y: spring parameters (Nm), shape (n_params,) (28); zero on joints without a spring.
    C_star: cost at optimal spring design (45)/(62), including the curvature penalty (N^2 m^2 s).
    C_actuator: 1/2 int ||u0 - w(q)||^2 dt, the actuator part alone (N^2 m^2 s).
    penalty: 1/2 Y^T G Y (N^2 m^2 s).
    lambdas: curvature weights used (s rad^4), has_spring: which joints carry a spring.
    factor: the factored K + G, re-used by the stiffness-constrained solver.
    """

    Y: np.ndarray
    C_star: float
    C_actuator: float
    penalty: float
    lambdas: np.ndarray
    has_spring: np.ndarray
    factor: SpringFactor


@dataclass(frozen=True)
class LinearSpringDesign:
    """Least-squares affine springs w_i(q) = c_i + b_i (q - q_ref_i), the lambda -> inf limit of (62).

    Y: the same profiles in the Hermite parameters (25) (Nm); offset c (Nm); slope b = dw/dq (Nm/rad);
    stiffness k = -b (Nm/rad, restoring convention of Section 4.3); q_ref = mid-range (rad);
    C_star = 1/2 int ||u0 - w||^2 dt (N^2 m^2 s).
    """

    Y: np.ndarray
    offset: np.ndarray
    slope: np.ndarray
    stiffness: np.ndarray
    q_ref: np.ndarray
    C_star: float
    has_spring: np.ndarray


def gauss_legendre_grid(breaks, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on the subintervals between increasing breakpoints.

    Parameters
    ----------
    breaks : array_like, shape (m+1,)
        Strictly increasing breakpoints (s), e.g. node_positions(0, T, N_t * refine).
    n_points : int
        Gauss points per subinterval; exact for polynomials of degree 2 n_points - 1 on each.

    Returns
    -------
    (t, weights): arrays of shape (m * n_points,) (s, s); sum(weights) = breaks[-1] - breaks[0].
    """
    breaks = np.asarray(breaks, dtype=float)
    if breaks.ndim != 1 or breaks.shape[0] < 2 or not np.all(np.diff(breaks) > 0):
        raise ValueError("breaks must be a strictly increasing 1-D array of at least two times")
    if isinstance(n_points, bool) or int(n_points) != n_points or int(n_points) < 1:
        raise ValueError(f"n_points must be a positive integer, got {n_points!r}")
    x, w = np.polynomial.legendre.leggauss(int(n_points))
    a, h = breaks[:-1, None], np.diff(breaks)[:, None]
    t = a + 0.5 * h * (x[None, :] + 1.0)
    return t.ravel(), (0.5 * h * w[None, :]).ravel()


def _check_samples(q, u0, weights, grid: SpringGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = np.asarray(q, dtype=float)
    u0 = np.asarray(u0, dtype=float)
    weights = np.asarray(weights, dtype=float)
    n = grid.n_joints
    if q.ndim == 1 and n == 1:
        q = q[:, None]
    if u0.ndim == 1 and n == 1:
        u0 = u0[:, None]
    if q.ndim != 2 or q.shape[1] != n:
        raise ValueError(f"q must have shape (n_samples, {n}), got {q.shape}")
    if u0.shape != q.shape:
        raise ValueError(f"u0 must have the shape of q {q.shape}, got {u0.shape}")
    if weights.shape != (q.shape[0],):
        raise ValueError(f"weights must have shape ({q.shape[0]},), got {weights.shape}")
    for name, arr in (("q", q), ("u0", u0), ("weights", weights)):
        if not np.all(np.isfinite(arr)):
            k = int(np.flatnonzero(~np.isfinite(arr).reshape(arr.shape[0], -1).all(axis=1))[0])
            raise ValueError(f"{name} is not finite at sample {k}")
    if np.any(weights < 0):
        raise ValueError(f"quadrature weight {int(np.flatnonzero(weights < 0)[0])} is negative")
    return q, u0, weights


def spring_cost_terms(q, u0, weights, grid: SpringGrid) -> SpringCostTerms:
    """C0, Z, K of (39)-(41) as quadrature sums over the trajectory samples.

    Parameters
    ----------
    q : array_like, shape (n_samples, n)
        Joint positions q(t_k) (rad); each column must lie in its spring range.
    u0 : array_like, shape (n_samples, n)
        Spring-free actuator torques u0(t_k) (Nm) from inverse dynamics (12).
    weights : array_like, shape (n_samples,)
        Quadrature weights w_k (s): int f dt ~ sum_k w_k f(t_k) (e.g. from gauss_legendre_grid).
    grid : SpringGrid
        Spring ranges and N.

    Returns
    -------
    SpringCostTerms with C0 (N^2 m^2 s), Z (Nm s), K (s).
    """
    q, u0, weights = _check_samples(q, u0, weights, grid)
    sw = np.sqrt(weights)
    n = grid.n_joints
    design = []
    K = np.zeros((grid.n_params, grid.n_params))
    Z = np.zeros(grid.n_params)
    target = sw[:, None] * u0
    for i in range(n):
        try:
            A_i = sw[:, None] * grid.basis(i, q[:, i])
        except ValueError as exc:
            raise ValueError(f"joint {i}: {exc} (spring range)") from exc
        design.append(A_i)
        blk = grid.block(i)
        K[blk, blk] = A_i.T @ A_i  # (41)
        Z[blk] = A_i.T @ target[:, i]  # (40)
    C0 = 0.5 * float(np.sum(target**2))  # (39)
    return SpringCostTerms(grid=grid, C0=C0, Z=Z, K=K, design=tuple(design), target=target, q=q, weights=weights)


def curvature_matrix(n_intervals: int) -> np.ndarray:
    """Q of (54)-(59): sum_j int_0^1 (d2 psi~_j/drho2)(d2 psi~_j/drho2)^T drho, shape (2(N+1), 2(N+1)).

    Uses the corrected off-diagonal block Q2 = [[-12, 6], [-6, 2]] (the paper prints 4 for the (2,2)
    entry of (58); int_0^1 delta'' gamma'' drho = int_0^1 (6 rho - 4)(6 rho - 2) drho = 2).
    """
    L = curvature_factor(n_intervals)
    return L.T @ L


def curvature_factor(n_intervals: int) -> np.ndarray:
    """Integer-weighted factor L, shape (2N, 2(N+1)), with L^T L = Q of (55).

    On interval j the curvature of the local cubic is linear in rho, a + rho d with
    a = [-6, -4, 6, -2], d = [12, 6, -12, 6] acting on [f_j, s_j dq, f_{j+1}, s_{j+1} dq]; then
    int_0^1 (a + rho d)(a + rho d)^T drho = u u^T + 3 v v^T with u = a + d/2 = [0, -1, 0, 1] and
    v = d/6 = [2, 1, -2, 1]. The rows u and sqrt(3) v vanish exactly on affine profiles
    (f_{j+1} - f_j = s dq), so the null space of L is exactly the linear springs.
    """
    if isinstance(n_intervals, bool) or int(n_intervals) != n_intervals or int(n_intervals) < 1:
        raise ValueError(f"n_intervals must be a positive integer, got {n_intervals!r}")
    n = int(n_intervals)
    L = np.zeros((2 * n, 2 * (n + 1)))
    for j in range(n):
        L[2 * j, 2 * j:2 * j + 4] = [0.0, -1.0, 0.0, 1.0]
        L[2 * j + 1, 2 * j:2 * j + 4] = np.sqrt(3.0) * np.array([2.0, 1.0, -2.0, 1.0])
    return L


def _lambdas(lambdas, n: int) -> np.ndarray:
    if lambdas is None:
        return np.zeros(n)
    lam = np.asarray(lambdas, dtype=float)
    if lam.ndim == 0:
        lam = np.full(n, float(lam))
    if lam.shape != (n,):
        raise ValueError(f"lambdas must be a scalar or have shape ({n},), got {lam.shape}")
    if not np.all(np.isfinite(lam)) or np.any(lam < 0):
        raise ValueError(f"curvature weights lambda must be finite and >= 0, got {lam}")
    return lam


def penalty_scale(lambdas, grid: SpringGrid) -> np.ndarray:
    """mu_i = lambda_i / (N dq_i^4) of (61), per joint (s rad^4 / rad^4 = s)."""
    lam = _lambdas(lambdas, grid.n_joints)
    return lam / (grid.n_intervals * grid.dq**4)  # (61)


def curvature_penalty(lambdas, grid: SpringGrid) -> np.ndarray:
    """G = blockdiag(lambda_i / (N dq_i^4) Q) of (61), shape (n_params, n_params) (s).

    Parameters
    ----------
    lambdas : float or array_like, shape (n,)
        Curvature weights lambda_i >= 0 (s rad^4).
    grid : SpringGrid
    """
    mu = penalty_scale(lambdas, grid)
    Q = curvature_matrix(grid.n_intervals)
    G = np.zeros((grid.n_params, grid.n_params))
    for i in range(grid.n_joints):
        blk = grid.block(i)
        G[blk, blk] = mu[i] * Q  # (61)
    return G


def _has_spring(has_spring, n: int) -> np.ndarray:
    if has_spring is None:
        return np.ones(n, dtype=bool)
    hs = np.asarray(has_spring, dtype=bool)
    if hs.shape != (n,):
        raise ValueError(f"has_spring must have shape ({n},), got {hs.shape}")
    return hs


def _unvisited_intervals(terms: SpringCostTerms, i: int) -> list[int]:
    grid = terms.grid
    j, _ = locate(terms.q[:, i], grid.q_min[i], grid.q_max[i], grid.n_intervals)
    w = np.bincount(j, weights=terms.weights, minlength=grid.n_intervals)
    return [int(k) for k in np.flatnonzero(w <= 0)]


def at_rest(terms: SpringCostTerms, i: int) -> bool:
    """Whether the samples hold joint i at one angle: they span at most SPRING_REST_RTOL of its spring range."""
    q = terms.q[:, i]
    return bool(np.max(q) - np.min(q) <= SPRING_REST_RTOL * (terms.grid.q_max[i] - terms.grid.q_min[i]))


def rest_angle(terms: SpringCostTerms, i: int) -> float:
    """The angle q_i of a joint at rest (the middle of its samples' span; the angle itself when they are equal)."""
    q = terms.q[:, i]
    return 0.5 * (float(np.min(q)) + float(np.max(q)))


def _least_stiff_rows(M: np.ndarray, rhs: np.ndarray, L: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """[M; scale B], [rhs; 0]: the stacked system of one spring with rows B that fix the directions M leaves
    undetermined (its right singular vectors N below SPRING_RANK_RTOL scale) to the profile of least curvature and
    stiffness, min ||L y||^2 + sum_j (s_j dq)^2 over y + N c: B = U^T D with D = [L; the node slopes of (25)] and U an
    orthonormal basis of the range of D N. B y = 0 can be met by the free c alone, so the least-squares solution of
    the stacked system keeps every direction M determines and is that least stiff one; a joint that rests at one
    angle gets the constant spring w_i = its weighted mean u0_i there (the lambda -> inf limit: linear_spring_fit)."""
    nb = M.shape[1]
    _, sv, Vt = scipy.linalg.svd(M, full_matrices=False)
    N = Vt[sv <= SPRING_RANK_RTOL * scale].T
    slopes = np.zeros((nb // 2, nb))
    slopes[np.arange(nb // 2), 2 * np.arange(nb // 2) + 1] = 1.0  # (25): y = [f_1, s_1 dq, ...]
    D = np.vstack([L, slopes])
    U = scipy.linalg.orth(D @ N)
    return np.vstack([M, scale * (U.T @ D)]), np.concatenate([rhs, np.zeros(U.shape[1])])


def optimal_springs(terms: SpringCostTerms, lambdas=None, has_spring: Sequence[bool] | None = None) -> SpringDesign:
    """Optimal spring parameters Y* = (K + G)^{-1} Z (44)/(62) by stacked least squares, and C* (45)/(62).

    Parameters
    ----------
    terms : SpringCostTerms
        From spring_cost_terms.
    lambdas : float or array_like (n,), optional
        Curvature weights lambda_i (s rad^4) of (48); None or 0 gives the unpenalised design (44)-(45).
    has_spring : sequence of bool (n,), optional
        False for a joint without spring (its y_i = 0, "no spring" design); default all True.

    Returns
    -------
    SpringDesign. A joint that the samples hold at one angle (at_rest) leaves its spring undetermined but for its value
    there: it gets the least stiff profile (_least_stiff_rows), the constant least-squares spring, whatever lambda_i.
    Raises NumericsError when K + G is singular otherwise (lambda_i = 0 and no sample in some spring interval).
    """
    grid = terms.grid
    n, nb = grid.n_joints, grid.block_size
    lam = _lambdas(lambdas, n)
    mu = penalty_scale(lam, grid)
    hs = _has_spring(has_spring, n)
    L = curvature_factor(grid.n_intervals)
    Y = np.zeros(grid.n_params)
    blocks, Rs, perms, cs = [], [], [], []
    for i in range(n):
        if not hs[i]:
            continue
        A_i = terms.design[i]
        b_i = terms.target[:, i]
        rest = at_rest(terms, i)
        if rest:  # the samples at the one angle the joint holds: they determine w_i there, and nothing else
            A_i = np.sqrt(terms.weights)[:, None] * grid.basis(i, np.full(terms.q.shape[0], rest_angle(terms, i)))
        if mu[i] > 0:
            M = np.vstack([np.sqrt(mu[i]) * L, A_i])  # heavy penalty rows first (row sorting)
            rhs = np.concatenate([np.zeros(L.shape[0]), b_i])
        else:
            M, rhs = A_i, b_i
        if M.shape[0] < nb:
            raise NumericsError(
                f"spring of joint {i + 1}: {M.shape[0]} samples cannot determine its {nb} parameters; "
                "refine the time grid or set lambda > 0"
            )
        Qf, R, p = scipy.linalg.qr(M, mode="economic", pivoting=True)
        scale = np.linalg.norm(A_i) + np.sqrt(mu[i]) * np.linalg.norm(L)
        if np.min(np.abs(np.diag(R))) <= SPRING_RANK_RTOL * scale and (rest or mu[i] > 0):
            # a joint at rest fixes w_i at its angle only; with lambda_i > 0 the penalty fixes all but the slope of an
            # affine profile (its null space), which escapes the samples too only when they sit (to rounding) at one angle
            M, rhs = _least_stiff_rows(M, rhs, L, scale)
            Qf, R, p = scipy.linalg.qr(M, mode="economic", pivoting=True)
        if np.min(np.abs(np.diag(R))) <= SPRING_RANK_RTOL * scale:
            missing = [k + 1 for k in _unvisited_intervals(terms, i)]
            where = (
                f"no trajectory sample in its spring interval(s) {missing} of {grid.n_intervals}"
                if missing
                else "the samples do not determine the profile"
            )
            raise NumericsError(
                f"K + G is singular for the spring of joint {i + 1}: {where}; set lambda_{i + 1} > 0 or shrink the range"
            )
        c = Qf.T @ rhs
        Y[i * nb + p] = scipy.linalg.solve_triangular(R, c, lower=False)  # (44)/(62) via R y[p] = Q^T rhs
        blocks.append(np.arange(i * nb, (i + 1) * nb))
        Rs.append(R)
        perms.append(p)
        cs.append(c)
    factor = SpringFactor(n_params=grid.n_params, blocks=tuple(blocks), R=tuple(Rs), perm=tuple(perms), c=tuple(cs))
    C_act, pen = evaluate_cost(terms, Y, lam)
    return SpringDesign(
        Y=Y, C_star=C_act + pen, C_actuator=C_act, penalty=pen, lambdas=lam, has_spring=hs, factor=factor
    )


def evaluate_cost(terms: SpringCostTerms, Y, lambdas=None) -> tuple[float, float]:
    """(C_actuator, penalty) for given spring parameters: 1/2 sum_k w_k ||u0_k - w(q_k)||^2 (11)/(13)
    and 1/2 Y^T G Y (60), both evaluated in residual form (N^2 m^2 s). Their sum is C(X, Y) of (60)."""
    grid = terms.grid
    Y = np.asarray(Y, dtype=float)
    if Y.shape != (grid.n_params,):
        raise ValueError(f"Y must have shape ({grid.n_params},), got {Y.shape}")
    mu = penalty_scale(lambdas, grid)
    L = curvature_factor(grid.n_intervals)
    C_act = 0.0
    pen = 0.0
    for i in range(grid.n_joints):
        y_i = Y[grid.block(i)]
        r = terms.target[:, i] - terms.design[i] @ y_i  # sqrt(w_k) u_i(t_k), (13)
        C_act += 0.5 * float(r @ r)
        if mu[i] > 0:
            g = L @ y_i
            pen += 0.5 * mu[i] * float(g @ g)
    return C_act, pen


def linear_spring_fit(terms: SpringCostTerms, has_spring: Sequence[bool] | None = None) -> LinearSpringDesign:
    """Least-squares affine springs: min over (c_i, b_i) of 1/2 sum_k w_k (u0_i - c_i - b_i (q_i - q_ref_i))^2.

    This is the lambda_i -> inf limit of optimal_springs (affine profiles are the null space of Q), i.e.
    Table 2's "optimal linear spring". A joint whose samples take a single value (at_rest) leaves the
    stiffness undetermined: its spring is the least stiff of the fits, the constant c_i = weighted mean of u0_i
    (b_i = 0), as optimal_springs chooses for it.
    """
    grid = terms.grid
    n, nb = grid.n_joints, grid.block_size
    hs = _has_spring(has_spring, n)
    sw = np.sqrt(terms.weights)
    q_ref = 0.5 * (grid.q_min + grid.q_max)
    offset = np.zeros(n)
    slope = np.zeros(n)
    Y = np.zeros(grid.n_params)
    for i in range(n):
        if not hs[i]:
            continue
        dqs = (terms.q[:, i] - q_ref[i]) / (0.5 * (grid.q_max[i] - grid.q_min[i]))  # in [-1, 1]
        M = sw[:, None] * np.stack([np.ones_like(dqs), dqs], axis=1)
        Qf, R = np.linalg.qr(M)
        if at_rest(terms, i) or abs(R[1, 1]) <= SPRING_RANK_RTOL * np.linalg.norm(M):  # the trajectory does not move joint i
            coef = np.array([float(sw @ terms.target[:, i]) / float(sw @ sw), 0.0])
        else:
            coef = scipy.linalg.solve_triangular(R, Qf.T @ terms.target[:, i])
        offset[i] = coef[0]
        slope[i] = coef[1] / (0.5 * (grid.q_max[i] - grid.q_min[i]))
        nodes = grid.nodes(i)
        y = np.empty(nb)
        y[0::2] = offset[i] + slope[i] * (nodes - q_ref[i])
        y[1::2] = slope[i] * grid.dq[i]  # (25): s dq
        Y[grid.block(i)] = y
    C_act, _ = evaluate_cost(terms, Y)
    return LinearSpringDesign(
        Y=Y, offset=offset, slope=slope, stiffness=-slope, q_ref=q_ref, C_star=C_act, has_spring=hs
    )


def spring_torque(Y, q, grid: SpringGrid, derivative: int = 0) -> np.ndarray:
    """Spring torques w(q) = Psi(q)^T Y (27) (Nm), or dw/dq (Nm/rad) for derivative=1, at samples q.

    Parameters
    ----------
    Y : array_like, shape (n_params,)
        Spring parameters (Nm).
    q : array_like, shape (n_samples, n)
        Joint positions (rad) inside the spring ranges.
    derivative : int
        0: w_i(q_i); 1: dw_i/dq_i (64) (the restoring stiffness is its negative, Section 4.3);
        2: d2 w_i/dq_i^2.

    Returns
    -------
    np.ndarray of shape (n_samples, n).
    """
    Y = np.asarray(Y, dtype=float)
    if Y.shape != (grid.n_params,):
        raise ValueError(f"Y must have shape ({grid.n_params},), got {Y.shape}")
    q = np.asarray(q, dtype=float)
    if q.ndim == 1 and grid.n_joints == 1:
        q = q[:, None]
    if q.ndim != 2 or q.shape[1] != grid.n_joints:
        raise ValueError(f"q must have shape (n_samples, {grid.n_joints}), got {q.shape}")
    out = np.empty(q.shape)
    for i in range(grid.n_joints):
        out[:, i] = grid.basis(i, q[:, i], derivative) @ Y[grid.block(i)]  # (24), (64)
    return out
