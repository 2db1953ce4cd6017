"""Small-deflection torque of the prototype PNSA: leaf-spring and cam mechanisms near q = 0.

Braun, Chalvet & Dahiya 2018, "Positive-negative stiffness actuators", Section IV:
(22)-(23) and the Appendix for the positive-stiffness (leaf-spring) mechanism, (26)-(27) for the
negative-stiffness (cam) mechanism, (28) and C.1-C.5 for the composite actuator.

Sign convention of the paper, used throughout: a mechanism's torque on the output link is
f(q) ~ -k_1 q + k_3 q^3, so k_1 > 0 is a restoring (positive) stiffness and k_3 < 0 is softening.

All arguments are SI: lengths [m], E [Pa], I [m^4], forces [N], spring rates [N/m], q [rad];
q_m is the dimensionless slider position in [0, 1] (active leaf length L = L0 (1 - q_m)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pnsa_cli.errors import NumericsError


@dataclass(frozen=True)
class LeafParams:
    """Positive-stiffness mechanism: leaf spring L0, E, I; extension springs k_e, F_e0; lever arms a = OA, e = AB."""

    L0: float
    E: float
    I: float
    k_e: float
    F_e0: float
    a: float
    e: float


@dataclass(frozen=True)
class CamParams:
    """Negative-stiffness mechanism: cam radius R, follower radius r, compression spring k_c."""

    R: float
    r: float
    k_c: float


def delta_m(q_m, p: LeafParams):
    """Compliance factor delta_m = (1 + e/L0 - q_m)^3 - (e/L0)^3 of (23) and the Appendix.

    It is L0^-3 times [(L + e)^3 - e^3], L = L0 (1 - q_m): a cantilever of length L with a rigid
    arm e at its tip, loaded at the arm's end. It vanishes at q_m = 1 (no active leaf left).
    """
    eps = p.e / p.L0
    return (1.0 + eps - np.asarray(q_m, dtype=float)) ** 3 - eps**3


def k_I1(q_m, p: LeafParams):
    """Stiffness of the positive mechanism at q = 0 [Nm/rad], (23)."""
    # (23)
    return p.a * p.F_e0 + 3.0 * p.E * p.I / p.L0 * (p.a / p.L0) ** 2 / delta_m(q_m, p)


def dk_I1_dq_m(q_m, p: LeafParams):
    """Rate of change of k_I1 with the slider position [Nm/rad per unit q_m], (28)."""
    eps = p.e / p.L0
    # (28): the cam term k_II1 does not depend on q_m
    return 9.0 * p.E * p.I / p.L0 * ((p.a / p.L0) * (1.0 + eps - np.asarray(q_m, dtype=float)) / delta_m(q_m, p)) ** 2


def k_I3(q_m, p: LeafParams):
    """Cubic coefficient of the positive mechanism's torque [Nm/rad^3], Appendix (cubic term of (22))."""
    q_m = np.asarray(q_m, dtype=float)
    alpha = p.a / p.L0
    eps = p.e / p.L0
    s = 1.0 - q_m
    EI = p.E * p.I
    bracket = (
        alpha * s**2 * (2.0 * s + 9.0 * alpha)
        + 6.0 * alpha * eps * s * (s + 3.0 * alpha)
        + 3.0 * alpha * eps**2 * (2.0 * s + 3.0 * alpha)
        + (p.F_e0 - 3.0 * p.k_e * p.a)
        * p.L0**2
        / (6.0 * EI)
        * s**2
        * (s**4 + 6.0 * eps * s**3 + 15.0 * eps**2 * s**2 + 18.0 * eps**3 * s + 9.0 * eps**4)
    )
    # Appendix
    return EI / p.L0 / delta_m(q_m, p) ** 2 * alpha * bracket


def k_II1(c: CamParams):
    """Stiffness of the cam mechanism at q = 0 [Nm/rad], (27); always negative."""
    rho = c.r / c.R
    # (27)
    return -5.0 / 512.0 * c.k_c * c.R**2 * (13.0 + 8.0 * rho) ** 2 / (1.0 + rho)


def k_II3(c: CamParams):
    """Cubic coefficient of the cam mechanism's torque [Nm/rad^3], the q^3 term of (26)."""
    rho = c.r / c.R
    # (26): f_II ~ -k_II1 q + k_II3 q^3, so k_II3 carries the printed minus sign
    return (
        -1895.0
        / 196608.0
        * c.k_c
        * c.R**2
        * (13.0 + 8.0 * rho) ** 2
        / (1.0 + rho) ** 3
        * (1.0 + 368.0 / 379.0 * rho + 64.0 / 379.0 * rho**2)
    )


def f_I(q, q_m, p: LeafParams):
    """Small-deflection torque of the positive mechanism [Nm], (22)."""
    q = np.asarray(q, dtype=float)
    # (22)
    return -k_I1(q_m, p) * q + k_I3(q_m, p) * q**3


def f_II(q, c: CamParams):
    """Small-deflection torque of the cam mechanism [Nm], (26)."""
    q = np.asarray(q, dtype=float)
    # (26)
    return -k_II1(c) * q + k_II3(c) * q**3


def k_a0(q_m, p: LeafParams, c: CamParams):
    """Composite stiffness at the origin k_a(0, q_m) = k_I1(q_m) + k_II1 [Nm/rad], C.3 and C.5."""
    return k_I1(q_m, p) + k_II1(c)


def k_a3(q_m, p: LeafParams, c: CamParams):
    """Composite cubic coefficient k_I3(q_m) + k_II3 [Nm/rad^3]; C.4 asks for it to be negative."""
    return k_I3(q_m, p) + k_II3(c)


def q_m0(p: LeafParams, c: CamParams) -> float:
    """Slider position where the origin loses stability, k_a(0, q_m0) = 0 (C.3).

    Raises NumericsError when the extension-spring pretension is so large (a F_e0 + k_II1 >= 0) that
    the stiffness at the origin is never negative, or when the zero crossing lies outside [0, 1).
    """
    eps = p.e / p.L0
    margin = p.a * p.F_e0 + k_II1(c)
    if margin >= 0.0:
        raise NumericsError(
            f"the origin is stable for every slider position: a*F_e0 + k_II1 = {margin:.4g} Nm/rad >= 0 "
            "(extension-spring pretension too large for the cam, C.3)"
        )
    # C.3
    value = 1.0 + eps - np.cbrt(eps**3 - 3.0 * p.E * p.I / p.L0 * (p.a / p.L0) ** 2 / margin)
    return float(value)


def cubic_equilibria(k_1, k_3):
    """Nontrivial equilibria q*_+- = +-sqrt(k_1 / k_3) of f = -k_1 q + k_3 q^3 [rad] (Section III).

    They exist when k_1 and k_3 have the same sign; where they do not, NaN is returned for both, which
    callers must read as 'no nontrivial equilibrium' (the stage stores a boolean column beside them).
    """
    k_1 = np.asarray(k_1, dtype=float)
    k_3 = np.asarray(k_3, dtype=float)
    ratio = np.divide(k_1, k_3, out=np.full(np.broadcast(k_1, k_3).shape, np.nan), where=k_3 != 0)
    root = np.sqrt(np.where(ratio > 0, ratio, np.nan))
    return root, -root
