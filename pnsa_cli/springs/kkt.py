"""Stiffness-constrained spring design by enumerating every active set (Schmit & Okada 2012, Sec. 4.3).

The paper solves min_Y C0 - Z^T Y + 1/2 Y^T K Y s.t. Theta^T Y + D <= 0 (38), (73) by trying all 2^m
combinations of active constraints: for an active set with rows (Theta_act, D_act) the KKT system
(80)-(81) gives

    Kc   = Theta_act^T K^{-1} Theta_act                          (86)
    Zc   = Theta_act^T K^{-1} Z + D_act                          (87)
    eta  = Kc^{-1} Zc                                            (85)
    Y*   = K^{-1} (Z - Theta_act eta)                            (84)
    C*   = C0 - 1/2 Z^T K^{-1} Z + 1/2 Zc^T Kc^{-1} Zc           (88, corrected: the paper prints Z^T
                                                                   for the first factor of the last term)

and the combination is accepted if inactive constraints hold (82) and eta_act >= 0 (83); among the
accepted ones the lowest C* wins. With the curvature penalty K is replaced by K + G (end of 4.3).
Constraints here are written A Y <= b with A = Theta^T, b = -D. The strict inequalities of (82), (83)
are relaxed to KKT_ENUM_RTOL so that degenerate constraints (active with eta = 0) are accepted.
Active sets whose Kc is singular (dependent constraints) are skipped, as the paper assumes Kc
invertible. The cost grows as 2^m: this is the independent reference for springs/qp.py and for the
benchmark, not a production path (m is capped at KKT_ENUM_MAX_CONSTRAINTS).
Units as in springs/qp.py.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pnsa_cli.errors import NumericsError
from pnsa_cli.tolerances import KKT_ENUM_MAX_CONSTRAINTS, KKT_ENUM_RTOL


@dataclass(frozen=True)
class EnumeratedSprings:
    """Best KKT point found by enumeration.

    Y: spring parameters (Nm) (84). active_set: the accepted combination (m,) bool.
    active_mask: constraints holding with equality at Y (m,) (comparable with qp.ConstrainedSprings).
    multipliers: eta (m,), zero off the active set (85). cost_increase: 1/2 Zc^T Kc^{-1} Zc, i.e.
    C* - (C0 - 1/2 Z^T K^{-1} Z) of (88) (N^2 m^2 s). n_combinations: 2^m tried; n_accepted: how many
    satisfied (82)-(83).
    """

    Y: np.ndarray
    active_set: np.ndarray
    active_mask: np.ndarray
    multipliers: np.ndarray
    cost_increase: float
    n_combinations: int
    n_accepted: int

    def __iter__(self):
        """Unpacks as (Y, active_mask, multipliers)."""
        return iter((self.Y, self.active_mask, self.multipliers))


def enumerate_active_sets(
    K,
    Z,
    A_ineq,
    b_ineq,
    G=None,
    free=None,
    progress: Callable[[int, int], None] | None = None,
) -> EnumeratedSprings:
    """Solve the stiffness-constrained spring design by the paper's active-set enumeration (76)-(88).

    Parameters
    ----------
    K : array_like (n_params, n_params)
        (41) (s). Z : array_like (n_params,) (40) (Nm s).
    A_ineq, b_ineq : array_like (m, n_params), (m,)
        Constraints A Y <= b (A = Theta^T (1/rad), b = -D (Nm/rad)) (73).
    G : array_like (n_params, n_params), optional
        Curvature penalty (61) (s); K is replaced by K + G.
    free : index array, optional
        Parameters that may vary; the others are fixed at zero (joints without spring). Default all.
    progress : callable(done, total), optional
        Called every 256 combinations and at the end.

    Returns
    -------
    EnumeratedSprings. Raises NumericsError if no combination satisfies the KKT conditions
    (contradictory constraints) or K + G is not positive definite.
    """
    K = np.asarray(K, dtype=float)
    Z = np.asarray(Z, dtype=float)
    n_params = Z.shape[0]
    H = K if G is None else K + np.asarray(G, dtype=float)
    A = np.asarray(A_ineq, dtype=float).reshape(-1, n_params)
    b = np.asarray(b_ineq, dtype=float).ravel()
    m = b.shape[0]
    if A.shape[0] != m:
        raise ValueError(f"A_ineq has {A.shape[0]} rows but b_ineq {m} entries")
    if m > KKT_ENUM_MAX_CONSTRAINTS:
        raise ValueError(f"enumeration of 2^{m} active sets refused (limit m <= {KKT_ENUM_MAX_CONSTRAINTS})")
    idx = np.arange(n_params) if free is None else np.asarray(free, dtype=np.int64)
    Hf = H[np.ix_(idx, idx)]
    Af = A[:, idx]
    try:
        cho = scipy.linalg.cho_factor(Hf)
    except np.linalg.LinAlgError as exc:
        raise NumericsError("K + G is not positive definite: the spring profile is undetermined") from exc
    KiZ = scipy.linalg.cho_solve(cho, Z[idx])  # K^{-1} Z
    KiT = scipy.linalg.cho_solve(cho, Af.T)  # K^{-1} Theta
    KK = Af @ KiT  # Theta^T K^{-1} Theta: (86) for every active set is a sub-block
    ZZ = Af @ KiZ - b  # Theta^T K^{-1} Z + D: (87)
    row_norm = np.linalg.norm(Af, axis=1)
    y_scale = np.linalg.norm(KiZ)

    best = None
    n_acc = 0
    total = 1 << m
    for code in range(total):
        S = np.array([(code >> r) & 1 for r in range(m)], dtype=bool)
        if np.any(S):
            Kc = KK[np.ix_(S, S)]  # (86)
            Zc = ZZ[S]  # (87)
            try:
                cKc = scipy.linalg.cho_factor(Kc)
            except np.linalg.LinAlgError:
                continue  # dependent active constraints: Kc singular, skipped as in the paper
            dg = np.abs(np.diag(cKc[0]))
            if dg.min() <= KKT_ENUM_RTOL * dg.max():
                continue  # numerically dependent active constraints
            eta_S = scipy.linalg.cho_solve(cKc, Zc)  # (85)
            Yf = KiZ - KiT[:, S] @ eta_S  # (84)
            inc = 0.5 * float(Zc @ eta_S)  # last term of (88): 1/2 Zc^T Kc^{-1} Zc
        else:
            eta_S = np.zeros(0)
            Yf = KiZ
            inc = 0.0
        slack = Af @ Yf - b
        scale = row_norm * (np.linalg.norm(Yf) + y_scale) + np.abs(b) + 1e-300
        if np.any(slack[~S] > KKT_ENUM_RTOL * scale[~S]):  # (82)
            continue
        eta_scale = np.linalg.norm(Hf, 2) * (np.linalg.norm(Yf) + y_scale) / np.maximum(row_norm[S], 1e-300)
        if np.any(eta_S < -KKT_ENUM_RTOL * eta_scale):  # (83)
            continue
        n_acc += 1
        if best is None or inc < best[0]:
            best = (inc, S, Yf, eta_S, slack, scale)
        if progress is not None and (code % 256 == 255):
            progress(code + 1, total)
    if progress is not None:
        progress(total, total)
    if best is None:
        raise NumericsError("no active set satisfies the KKT conditions: the stiffness constraints contradict")
    inc, S, Yf, eta_S, slack, scale = best
    Y = np.zeros(n_params)
    Y[idx] = Yf
    eta = np.zeros(m)
    eta[S] = np.maximum(eta_S, 0.0)
    return EnumeratedSprings(
        Y=Y,
        active_set=S,
        active_mask=slack >= -KKT_ENUM_RTOL * scale,
        multipliers=eta,
        cost_increase=inc,
        n_combinations=total,
        n_accepted=n_acc,
    )
