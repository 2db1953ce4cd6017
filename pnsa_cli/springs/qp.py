"""Spring torque profiles under local stiffness bounds (inequality-constrained design, Schmit & Okada 2012, 4.3).

Sign convention (Section 2.1 and the text before (63)): w_i(q_i) is the torque the spring applies to
joint i, so u = u0 - w (13); the restoring torque of the spring is -w_i and its stiffness is
k_i(q) = -dw_i/dq_i. Fig. 5 and Fig. 7 plot the restoring torque -w: rising curve = positive
stiffness. A lower bound k_i(p) >= d (63) (Fig. 7: d = 0.05 Nm/rad at the dwell positions p1-p4) is
psi_i'(p)^T y_i + d <= 0 (64)-(70); stacked over all bounds Theta^T Y + D <= 0 (73)-(75). Here every
constraint is written A Y <= b with A = Theta^T and b = -D; optional upper bounds k_i(p) <= d_max
give rows -psi_i'(p)^T y_i <= d_max.

The problem min_Y C(X, Y) = C0 - Z^T Y + 1/2 Y^T (K + G) Y subject to A Y <= b (38), (60), (73) is
a strictly convex QP. It is solved in whitened coordinates v = F Y, F^T F = K + G (F from the stacked
QR of springs/cost.py, or a Cholesky factor of K + G): the objective becomes 1/2 ||v - v0||^2 with
v0 = F^{-T} Z, i.e. a projection of the unconstrained optimum v0 onto {v : A F^{-1} v <= b}. The OSQP
problem is set up once (P = I constant, the sparsity pattern of A F^{-1} fixed by the joint blocks)
and each new trajectory only updates q = -v0 and the values of A F^{-1}; OSQP is warm started.

OSQP's answer is then made exact: its active set is used to solve the equality-constrained projection
(80)-(81) in least-squares form, the KKT conditions (76)-(79) are verified (primal feasibility and
eta >= 0 to QP_KKT_RTOL), and a constraint is dropped (negative multiplier) or added (violated)
until they hold. The cost increase over the unconstrained design is 1/2 ||v - v0||^2, equal to the
last term 1/2 Zc^T Kc^{-1} Zc of (88) (Kc, Zc the paper's calligraphic K, Z).

Infeasible constraint sets (only possible with upper bounds, or a bound on a joint without spring)
raise NumericsError naming the conflicting constraints by joint and position index, taken from
OSQP's certificate of primal infeasibility.

The constraints depend only on the spring grid and the designer's positions, not on the trajectory,
so the envelope theorem of springs/cost.py applies unchanged: dC*/dX = dC/dX at Y = Y*(X).
Units: q, p in rad; k, d in Nm/rad; Y in Nm; costs in N^2 m^2 s; multipliers in N m s rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.linalg
import scipy.sparse as sp

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.cost import SpringDesign, SpringFactor, SpringGrid
from pnsa_cli.tolerances import (
    QP_ACTIVE_RANK_RTOL,
    QP_ACTIVE_SET_MAX_CHANGES,
    QP_INFEASIBILITY_CERT_RTOL,
    QP_KKT_RTOL,
    QP_OSQP_EPS,
    QP_OSQP_MAX_ITER,
)


@dataclass(frozen=True)
class StiffnessConstraints:
    """Linear stiffness bounds A Y <= b at designer-chosen joint positions (70)-(75).

    A = Theta^T (m, n_params) (1/rad); b = -D (m,) (Nm/rad). Row r bounds the stiffness of joint
    joint[r] at its position_index[r]-th chosen position position[r] (rad): kind[r] == "min" means
    -dw/dq >= bound[r], "max" means -dw/dq <= bound[r] (Nm/rad). labels[r] names the row in errors.
    """

    A: np.ndarray
    b: np.ndarray
    joint: np.ndarray
    position_index: np.ndarray
    position: np.ndarray
    bound: np.ndarray
    kind: tuple[str, ...]
    labels: tuple[str, ...]

    @property
    def m(self) -> int:
        return int(self.b.shape[0])


def _per_joint(values, counts: list[int], name: str) -> list[np.ndarray]:
    n = len(counts)
    if np.isscalar(values):
        return [np.full(c, float(values)) for c in counts]
    values = list(values)
    if len(values) != n:
        raise ValueError(f"{name} needs one entry per joint ({n}), got {len(values)}")
    out = []
    for i, (v, c) in enumerate(zip(values, counts, strict=True)):
        arr = np.asarray(v, dtype=float)
        arr = np.full(c, float(arr)) if arr.ndim == 0 else arr.ravel()
        if arr.shape != (c,):
            raise ValueError(f"{name}[{i}] needs {c} values (one per position), got {arr.shape[0]}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}[{i}] must be finite")
        out.append(arr)
    return out


def stiffness_constraints(
    grid: SpringGrid,
    positions: Sequence[Sequence[float]],
    k_min,
    k_max=None,
) -> StiffnessConstraints:
    """Build Theta^T Y + D <= 0 (63)-(75) for stiffness bounds at chosen joint positions.

    Parameters
    ----------
    grid : SpringGrid
        Spring ranges and N.
    positions : sequence of n sequences
        positions[i] are the joint-i positions (rad) where the stiffness is bounded (may be empty).
    k_min : float, or sequence of n floats / arrays
        Lower stiffness bounds d_ij (Nm/rad) of (63) at those positions; None entries are not allowed
        (use -inf-free values; use an empty position list for no constraint).
    k_max : same structure, optional
        Upper stiffness bounds (Nm/rad); rows -psi'^T y <= k_max are appended after all lower bounds.

    Returns
    -------
    StiffnessConstraints. Raises NumericsError if a position lies outside its joint's spring range.
    """
    n = grid.n_joints
    positions = list(positions)
    if len(positions) != n:
        raise ValueError(f"positions needs one list per joint ({n}), got {len(positions)}")
    pos = [np.atleast_1d(np.asarray(p, dtype=float)).ravel() for p in positions]
    counts = [p.shape[0] for p in pos]
    lo = _per_joint(k_min, counts, "k_min")
    hi = _per_joint(k_max, counts, "k_max") if k_max is not None else None
    rows, b, joint, pidx, ppos, bound, kind, labels = [], [], [], [], [], [], [], []
    for i in range(n):
        for j, p in enumerate(pos[i]):
            if not np.isfinite(p) or p < grid.q_min[i] or p > grid.q_max[i]:
                raise NumericsError(
                    f"stiffness constraint at joint {i} position {j} (q = {p:.6g} rad) lies outside the "
                    f"spring range [{grid.q_min[i]:.6g}, {grid.q_max[i]:.6g}] rad"
                )
    passes = [("min", lo)] + ([("max", hi)] if hi is not None else [])
    for which, bounds in passes:
        for i in range(n):
            if counts[i] == 0:
                continue
            dpsi = grid.basis(i, pos[i], derivative=1)  # (65): rows psi_i'(p)^T
            for j in range(counts[i]):
                row = np.zeros(grid.n_params)
                d = float(bounds[i][j])
                if which == "min":
                    row[grid.block(i)] = dpsi[j]  # (70): psi'^T y + d <= 0
                    b.append(-d)
                    txt = f"k >= {d:.6g} Nm/rad"
                else:
                    row[grid.block(i)] = -dpsi[j]  # -dw/dq <= d  <=>  -psi'^T y <= d
                    b.append(d)
                    txt = f"k <= {d:.6g} Nm/rad"
                rows.append(row)
                joint.append(i)
                pidx.append(j)
                ppos.append(float(pos[i][j]))
                bound.append(d)
                kind.append(which)
                labels.append(f"joint {i} position {j} (q = {pos[i][j]:.6g} rad, {txt})")
    A = np.array(rows).reshape(len(rows), grid.n_params)
    return StiffnessConstraints(
        A=A,
        b=np.array(b, dtype=float),
        joint=np.array(joint, dtype=np.int64),
        position_index=np.array(pidx, dtype=np.int64),
        position=np.array(ppos, dtype=float),
        bound=np.array(bound, dtype=float),
        kind=tuple(kind),
        labels=tuple(labels),
    )


@dataclass(frozen=True)
class ConstrainedSprings:
    """Solution of the stiffness-constrained spring design.

    Y: spring parameters (Nm), shape (n_params,). active_mask: constraints holding with equality (m,).
    multipliers: KKT multipliers eta >= 0 of (76)-(79) (m,), zero on inactive constraints.
    cost_increase: C*(constrained) - C*(unconstrained) = 1/2 Zc^T Kc^{-1} Zc of (88) (N^2 m^2 s).
    C_star: constrained cost at optimal spring design (88) if the unconstrained C* was known, else nan
    with C_star_known False. osqp_iterations and active_set_changes describe the work done.
    """

    Y: np.ndarray
    active_mask: np.ndarray
    multipliers: np.ndarray
    cost_increase: float
    C_star: float
    C_star_known: bool
    osqp_iterations: int
    active_set_changes: int

    def __iter__(self):
        """Unpacks as (Y, active_mask, multipliers)."""
        return iter((self.Y, self.active_mask, self.multipliers))


class StiffnessConstrainedSprings:
    """QP min 1/2 Y^T (K + G) Y - Z^T Y s.t. A Y <= b, set up once and re-solved as K, Z change.

    Parameters
    ----------
    n_params : int
        Length of Y.
    A_ineq : array_like, shape (m, n_params)
        Constraint rows (Theta^T of (73)); fixed for the life of the object.
    b_ineq : array_like, shape (m,)
        Right-hand sides (-D of (73)).
    blocks : sequence of index arrays, optional
        Groups of parameters that K + G couples (one per spring); K + G must vanish between groups.
        Parameters in no group are fixed to zero (joints without a spring). Default: one group of all.
    labels : sequence of str, optional
        Names of the constraints for error messages.
    """

    def __init__(self, n_params: int, A_ineq, b_ineq, *, blocks=None, labels: Sequence[str] | None = None):
        self.n_params = int(n_params)
        A = np.asarray(A_ineq, dtype=float).reshape(-1, self.n_params)
        b = np.asarray(b_ineq, dtype=float).ravel()
        if b.shape != (A.shape[0],):
            raise ValueError(f"b_ineq must have shape ({A.shape[0]},), got {b.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
            raise ValueError("constraint data must be finite")
        self.A = A
        self.b = b
        self.m = A.shape[0]
        if blocks is None:
            blocks = [np.arange(self.n_params)]
        self.blocks = tuple(np.asarray(bk, dtype=np.int64).ravel() for bk in blocks)
        allidx = np.concatenate(self.blocks) if self.blocks else np.zeros(0, dtype=np.int64)
        if np.unique(allidx).size != allidx.size or np.any((allidx < 0) | (allidx >= self.n_params)):
            raise ValueError("blocks must be disjoint index sets inside range(n_params)")
        self.labels = tuple(labels) if labels is not None else tuple(f"constraint {r}" for r in range(self.m))
        if len(self.labels) != self.m:
            raise ValueError(f"labels needs {self.m} entries, got {len(self.labels)}")
        # Pattern of A F^{-1}: row r is dense over every block it touches.
        touch = np.zeros((self.m, len(self.blocks)), dtype=bool)
        for k, bk in enumerate(self.blocks):
            touch[:, k] = np.any(A[:, bk] != 0, axis=1)
        sizes = [bk.size for bk in self.blocks]
        mask = np.repeat(touch, sizes, axis=1) if self.blocks else np.zeros((self.m, 0), dtype=bool)
        # Rows touching no free parameter: 0 <= b_r, decided once and for all.
        self._trivial = ~np.any(mask, axis=1)
        bad = np.flatnonzero(self._trivial & (b < 0))
        if bad.size:
            raise NumericsError(
                "stiffness constraints cannot hold on a joint without spring: "
                + "; ".join(self.labels[r] for r in bad)
            )
        self._rows = np.flatnonzero(~self._trivial)
        sub = mask[self._rows]
        cols, rows = np.nonzero(sub.T)  # column-major order = CSC data order
        self._csc_rows, self._csc_cols = rows, cols
        self._n_v = int(sum(sizes))
        indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=self._n_v))])
        self._pattern = (rows.astype(np.int32), indptr.astype(np.int32))
        self._solver: osqp.OSQP | None = None

    @classmethod
    def for_grid(
        cls, grid: SpringGrid, constraints: StiffnessConstraints, has_spring: Sequence[bool] | None = None
    ) -> StiffnessConstrainedSprings:
        """The solver for a spring grid: one block per joint with a spring (block diagonal K + G, (29))."""
        hs = np.ones(grid.n_joints, dtype=bool) if has_spring is None else np.asarray(has_spring, dtype=bool)
        if hs.shape != (grid.n_joints,):
            raise ValueError(f"has_spring must have shape ({grid.n_joints},), got {hs.shape}")
        blocks = [np.arange(grid.n_params)[grid.block(i)] for i in range(grid.n_joints) if hs[i]]
        return cls(grid.n_params, constraints.A, constraints.b, blocks=blocks, labels=constraints.labels)

    # ------------------------------------------------------------------------------------------ solves
    def solve(self, K, Z, G=None) -> ConstrainedSprings:
        """Solve with K (41), Z (40) and optional G (61) given as matrices (Cholesky of K + G per block)."""
        K = np.asarray(K, dtype=float)
        Z = np.asarray(Z, dtype=float)
        if K.shape != (self.n_params, self.n_params) or Z.shape != (self.n_params,):
            raise ValueError(f"K must be ({self.n_params}, {self.n_params}) and Z ({self.n_params},)")
        H = K if G is None else K + np.asarray(G, dtype=float)
        Rs, perms, cs = [], [], []
        for k, bk in enumerate(self.blocks):
            others = np.setdiff1d(np.concatenate(self.blocks), bk)
            if others.size and np.any(H[np.ix_(bk, others)] != 0):
                raise ValueError(f"K + G couples parameter block {k} with another block")
            try:
                R = scipy.linalg.cholesky(H[np.ix_(bk, bk)], lower=False)
            except np.linalg.LinAlgError as exc:
                raise NumericsError(
                    f"K + G is not positive definite on parameter block {k}: the spring profile is not "
                    "determined by the trajectory samples (set lambda > 0)"
                ) from exc
            Rs.append(R)
            perms.append(np.arange(bk.size))
            cs.append(scipy.linalg.solve_triangular(R, Z[bk], trans="T", lower=False))  # v0 = R^{-T} Z
        factor = SpringFactor(n_params=self.n_params, blocks=self.blocks, R=tuple(Rs), perm=tuple(perms), c=tuple(cs))
        return self.solve_factored(factor)

    def solve_design(self, design: SpringDesign) -> ConstrainedSprings:
        """Solve re-using the stacked-QR factor of an unconstrained SpringDesign (stable at large lambda);
        the result's C_star is the constrained cost at optimal spring design (88)."""
        return self.solve_factored(design.factor, C_star_unconstrained=design.C_star)

    def solve_factored(self, factor: SpringFactor, C_star_unconstrained: float | None = None) -> ConstrainedSprings:
        """Solve given F (F^T F = K + G) and v0 = F^{-T} Z as a SpringFactor."""
        if factor.n_params != self.n_params or len(factor.blocks) != len(self.blocks) or any(
            not np.array_equal(a, b) for a, b in zip(factor.blocks, self.blocks, strict=True)
        ):
            raise ValueError("factor blocks differ from the blocks this solver was set up with")
        v0 = factor.v0
        Aw = factor.whiten_rows(self.A)  # A F^{-1}
        rows = self._rows
        iters = 0
        changes = 0
        if rows.size == 0:
            v = v0.copy()
            active = np.zeros(0, dtype=bool)
        else:
            data = Aw[rows][self._csc_rows, self._csc_cols]
            if self._solver is None:
                self._setup(v0, data)
            else:
                self._solver.update(q=-v0, Ax=data)
            res = self._solver.solve(raise_error=False)
            iters = int(res.info.iter)
            status = res.info.status_val
            infeasible = (osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE, osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE)
            if status in infeasible:
                self._raise_infeasible(np.asarray(res.prim_inf_cert, dtype=float))
            if res.x is None or not np.all(np.isfinite(res.x)):
                guess = np.zeros(rows.size, dtype=bool)
            else:
                y = np.asarray(res.y, dtype=float)
                guess = y > QP_KKT_RTOL * max(1.0, float(np.max(np.abs(y))) if y.size else 1.0)
            v, eta_r, active, changes = self._refine(Aw[rows], self.b[rows], v0, guess)
        eta = np.zeros(self.m)
        mask = np.zeros(self.m, dtype=bool)
        if rows.size:
            eta[rows] = eta_r
            mask[rows] = active
        Y = factor.params_from_v(v)
        dv = v - v0
        inc = 0.5 * float(dv @ dv)
        known = C_star_unconstrained is not None
        return ConstrainedSprings(
            Y=Y,
            active_mask=mask,
            multipliers=eta,
            cost_increase=inc,
            C_star=float(C_star_unconstrained) + inc if known else float("nan"),
            C_star_known=known,
            osqp_iterations=iters,
            active_set_changes=changes,
        )

    # ------------------------------------------------------------------------------------------ helpers
    def _setup(self, v0: np.ndarray, data: np.ndarray) -> None:
        rows_idx, indptr = self._pattern
        A = sp.csc_matrix((data, rows_idx, indptr), shape=(self._rows.size, self._n_v))
        P = sp.identity(self._n_v, format="csc")
        solver = osqp.OSQP()
        solver.setup(
            P,
            -v0,
            A,
            np.full(self._rows.size, -np.inf),
            self.b[self._rows],
            verbose=False,
            polishing=False,
            eps_abs=QP_OSQP_EPS,
            eps_rel=QP_OSQP_EPS,
            eps_prim_inf=QP_OSQP_EPS,
            max_iter=QP_OSQP_MAX_ITER,
            warm_starting=True,
        )
        self._solver = solver

    def _raise_infeasible(self, cert: np.ndarray) -> None:
        cert = np.abs(cert)
        top = float(np.max(cert)) if cert.size else 0.0
        involved = self._rows[cert > QP_INFEASIBILITY_CERT_RTOL * top] if top > 0 else self._rows
        raise NumericsError(
            "stiffness constraints contradict each other (no spring profile satisfies them): "
            + "; ".join(self.labels[r] for r in involved)
        )

    def _refine(self, A: np.ndarray, b: np.ndarray, v0: np.ndarray, guess: np.ndarray):
        """Exact projection of v0 onto {A v <= b} from a guessed active set, verified by (76)-(79)."""
        m = b.shape[0]
        row_norm = np.linalg.norm(A, axis=1)
        S = guess.copy()
        for changes in range(QP_ACTIVE_SET_MAX_CHANGES + 1):
            eta = np.zeros(m)
            if np.any(S):
                As, bs = A[S], b[S]
                # min-norm, with rows that are (nearly) the same bound counted once: two waypoints at one joint angle
                # give two equal rows, which an exact-rank solve treats as independent and answers with noise
                delta = scipy.linalg.lstsq(As, As @ v0 - bs, cond=QP_ACTIVE_RANK_RTOL)[0]  # A_S (v0 - v) = A_S v0 - b_S (80)-(81)
                v = v0 - delta
                eta[S] = scipy.linalg.lstsq(As.T, delta, cond=QP_ACTIVE_RANK_RTOL)[0]  # v0 - v = A_S^T eta_S (76)
                if np.linalg.norm(As.T @ eta[S] - delta) > QP_KKT_RTOL * (np.linalg.norm(delta) + np.linalg.norm(v0)):
                    raise NumericsError(
                        "active stiffness constraints are inconsistent (contradictory bounds): "
                        + "; ".join(self.labels[r] for r in self._rows[S])
                    )
            else:
                v = v0.copy()
            scale = row_norm * (np.linalg.norm(v) + np.linalg.norm(v0)) + np.abs(b) + 1e-300
            viol = (A @ v - b) / scale  # (77)
            eta_scale = (np.linalg.norm(v0) + np.linalg.norm(v)) / np.maximum(row_norm, 1e-300) + 1e-300
            neg = np.where(S, eta / eta_scale, 0.0)  # (78)
            worst_viol = int(np.argmax(viol))
            worst_neg = int(np.argmin(neg))
            if viol[worst_viol] <= QP_KKT_RTOL and neg[worst_neg] >= -QP_KKT_RTOL:
                active = viol >= -QP_KKT_RTOL  # at equality (79)
                return v, np.where(S, np.maximum(eta, 0.0), 0.0), active, changes
            if neg[worst_neg] < -QP_KKT_RTOL:
                S[worst_neg] = False
            else:
                S[worst_viol] = True
        raise NumericsError(
            f"stiffness-constrained spring QP: KKT conditions not met after {QP_ACTIVE_SET_MAX_CHANGES} "
            "active-set changes"
        )
