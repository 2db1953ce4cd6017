"""Antagonistic pair of cable spools that together realise a joint spring torque of either sign.

Schmit & Okada 2012, Section 6. w(q) is the paper's spring torque: the torque the spring applies to
the joint, entering (1) as A q'' + B = u + w, with restoring torque -w and stiffness -dw/dq (Sec. 4.3,
(63)). A conservative mechanism with energy E(q) applies -dE/dq, so the pair must store
dE/dq = -w. One spool mechanism only pulls (its restoring torque is > 0), so the restoring torque -w is
shifted up by a constant c and realised by spool 1, while spool 2 realises the constant -c (the
"constant spring"), mounted so that it winds when the joint turns negative:

  (S11) spool 1: phi_1 = n q,  tau_1 = (c - w) / n
  (S12) spool 2: phi_2 = -n q, tau_2 = c / n,  so d(E_1 + E_2)/dq = n tau_1 - n tau_2 = -w
  (S13) c = max(0, max w) + margin * max |w| (spool.joints[].shift_margin)

(tau = dE/dphi is each spool's restoring torque, as in ``synthesis``.) See docs/paper-notes.md (cable spools)
for why this differs in sign from a literal "spool torque = w/n".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pnsa_cli.spool.forward import ForwardResult, forward_design
from pnsa_cli.spool.synthesis import LinearSpring, SpoolDesign, spring_for_max_radius, synthesize_spool
from pnsa_cli.tolerances import SPOOL_DEFAULT_N_PHI


@dataclass(frozen=True)
class PairDesign:
    """Both spools of one joint: q [rad] and w [Nm] as given, shift c [Nm], reduction ratio n [-]."""

    joint: str
    q: np.ndarray
    w: np.ndarray
    c: float
    n: float
    spool1: SpoolDesign
    spool2: SpoolDesign


@dataclass(frozen=True)
class PairCheck:
    """Forward check of a pair against the target w(q) at the given joint angles.

    q [rad], w_target [Nm], w_realised [Nm] (the torque applied to the joint, -(n tau_1 - n tau_2),
    from the cable geometry), w_energy [Nm] (the same, -d(E_1 + E_2)/dq, by central differences),
    max_rel_error and rms_rel_error of w_realised - w_target relative to max |w_target|,
    energy_max_rel_error of w_energy - w_realised on the same scale, and each spool's forward result
    (phi_1 = n q, phi_2 = -n q).
    """

    joint: str
    q: np.ndarray
    w_target: np.ndarray
    w_realised: np.ndarray
    w_energy: np.ndarray
    max_rel_error: float
    rms_rel_error: float
    energy_max_rel_error: float
    spool1: ForwardResult
    spool2: ForwardResult


def shift_constant(w: np.ndarray, margin: float) -> float:
    """(S13) the constant c [Nm] that makes spool 1's restoring torque c - w >= margin * max|w| > 0."""
    w = np.asarray(w, dtype=float)
    peak = float(np.max(np.abs(w)))
    if not peak > 0.0:
        raise ValueError("the torque profile is identically zero; no spool is needed")
    return max(0.0, float(np.max(w))) + margin * peak


def spring_for_pair_max_radius(
    q: np.ndarray,
    w: np.ndarray,
    c: float,
    *,
    n: float,
    d: float,
    r_target: float,
    x_0: float,
    joint: str,
    n_points: int = SPOOL_DEFAULT_N_PHI,
    q_unit: str = "rad",
) -> LinearSpring:
    """One linear spring for both spools of the pair (S11)-(S12) such that neither outline is larger
    than r_target [m]: each spool alone is sized to exactly r_target (`spring_for_max_radius`, fixed
    pre-extension x_0 [m], anchor distance d [m]) and the stiffer of the two springs is kept. At a fixed
    pre-extension every moment arm shrinks as the spring stiffens, so the other spool then stays inside.
    """
    q = np.asarray(q, dtype=float)
    w = np.asarray(w, dtype=float)
    s1 = spring_for_max_radius(n * q, (c - w) / n, d, r_target, joint=joint, x_0=x_0, gear=n, n_points=n_points, q_unit=q_unit)
    s2 = spring_for_max_radius(-n * q[::-1], np.full(q.size, c / n), d, r_target, joint=joint, x_0=x_0, gear=-n, n_points=n_points,
                               q_unit=q_unit)
    return s1 if s1.k_s >= s2.k_s else s2


def synthesize_pair(
    q: np.ndarray,
    w: np.ndarray,
    spring1: LinearSpring,
    spring2: LinearSpring | None = None,
    *,
    n: float,
    joint: str,
    c: float,
    n_points: int = SPOOL_DEFAULT_N_PHI,
    r_min: float | None = None,
    r_max: float | None = None,
    q_unit: str = "rad",
) -> PairDesign:
    """Synthesise the antagonistic pair (S11)-(S13) for one joint.

    Parameters
    ----------
    q : strictly increasing joint angles [rad] (positions [m] of a prismatic joint) spanning the joint range.
    w : target spring torque [Nm] (force [N] on a prismatic joint) at q, any sign: the torque applied to the joint as in (1), so the
        restoring torque is -w and the stiffness -dw/dq (Sec. 4.3).
    spring1, spring2 : linear spring (k_s [N/m], F_0 [N], anchor distance d [m]) of each spool;
        spring2 defaults to spring1. Each carries its preload at its own spool's first angle
        (q_min for spool 1, q_max for spool 2).
    n : reduction ratio phi = n q [1], > 0 ([rad/m] on a prismatic joint: the spool torque w / n is then in Nm).
    joint : joint name for error messages.
    c : shift [Nm] of the counter spool, e.g. `shift_constant` (S13). Must make c - w > 0.
    n_points, r_min, r_max, q_unit : as in ``synthesize_spool``.
    """
    q = np.asarray(q, dtype=float)
    w = np.asarray(w, dtype=float)
    if not (np.isfinite(n) and n > 0.0):
        raise ValueError(f"reduction ratio n must be > 0, got {n}")
    c = float(c)
    spring2 = spring1 if spring2 is None else spring2
    # (S11)
    s1 = synthesize_spool(n * q, (c - w) / n, spring1, joint=joint, gear=n, n_points=n_points,
                          r_min=r_min, r_max=r_max, q_unit=q_unit)
    # (S12) spool 2's own angle runs the other way, so its grid is q reversed
    s2 = synthesize_spool(-n * q[::-1], np.full(q.size, c / n), spring2, joint=joint, gear=-n,
                          n_points=n_points, r_min=r_min, r_max=r_max, q_unit=q_unit)
    return PairDesign(joint=joint, q=q, w=w, c=c, n=float(n), spool1=s1, spool2=s2)


def check_pair(
    pair: PairDesign,
    q: np.ndarray | None = None,
    w: np.ndarray | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> PairCheck:
    """Forward-check both spools of a pair against the target torque.

    q, w : joint angles [rad] and target torque [Nm] there; default the pair's own samples. Give
        both to check between the samples (e.g. the analytic or Hermite profile on a dense grid).
    progress : optional callback progress(done, total).
    """
    if (q is None) != (w is None):
        raise ValueError("give both q and w, or neither")
    q = pair.q if q is None else np.asarray(q, dtype=float)
    w = pair.w if w is None else np.asarray(w, dtype=float)
    if q.shape != w.shape:
        raise ValueError(f"q and w must have one shape, got {q.shape} and {w.shape}")
    n = pair.n

    def step(k: int) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, total: progress(k * total + done, 2 * total)

    f1 = forward_design(pair.spool1, n * q, progress=step(0))
    f2 = forward_design(pair.spool2, -n * q, progress=step(1))
    # (S12) dE_1/dq = n tau_1, dE_2/dq = -n tau_2; the joint receives -dE/dq
    w_real = -(n * f1.torque - n * f2.torque)
    w_energy = -(n * f1.torque_energy - n * f2.torque_energy)
    peak = float(np.max(np.abs(w)))
    err = w_real - w
    return PairCheck(
        joint=pair.joint, q=q, w_target=w, w_realised=w_real, w_energy=w_energy,
        max_rel_error=float(np.max(np.abs(err)) / peak),
        rms_rel_error=float(np.sqrt(np.mean(err * err)) / peak),
        energy_max_rel_error=float(np.max(np.abs(w_energy - w_real)) / peak),
        spool1=f1, spool2=f2,
    )
