"""Minimal force laws of the three compliant-actuator classes: VSA, SEA and PNSA.

Braun, Chalvet & Dahiya 2018, Sections II-III: the VSA model (7)-(8), the SEA model with the
simple impedance controller (13)-(14) and its printed stability bounds (15)-(16), and the minimal PNSA
f_a = -(k_0 + k_1 q_m) q + k_3 q^3 with its two operation modes (Section III).

Forces are per unit output inertia, as in (1) and (10): the paper writes qdd + beta qd = f_a, so
stiffnesses here are [1/s^2] in the dimensionless examples and [Nm/rad] when an inertia of 1 kg m^2
is implied. The functions do not care; the caller keeps units consistent.
"""

from __future__ import annotations

import numpy as np


def vsa_force(q, q_1m, q_2m, k_0, k_1):
    """Output force of the minimal VSA, (7): f_a = -(k_0 + k_1 q_2m)(q - q_1m)."""
    # (7)
    return -(k_0 + k_1 * np.asarray(q_2m)) * (np.asarray(q) - q_1m)


def sea_force(q, q_m, k_0):
    """Output force of the minimal SEA, (13): f_a = -k_0 (q - q_m)."""
    # (13)
    return -k_0 * (np.asarray(q) - q_m)


def sea_impedance_control(q, k_0, k_d, q_d):
    """Motor command of the simple impedance controller after the step, (14): u = q - k_d (q - q_d) / k_0."""
    # (14) for t >= 0, where 1(t) = 1
    return np.asarray(q) - k_d / k_0 * (np.asarray(q) - q_d)


def sea_bound_free(alpha, beta, k_0):
    """Largest stable desired SEA stiffness without interaction, as printed in (15)."""
    # (15)
    return (alpha * beta + 2 * k_0) * (2 * alpha * (alpha + beta) ** 2 + beta * k_0) / (alpha * (2 * alpha + beta) ** 2)


def sea_bound_contact(alpha, beta, k_0):
    """Largest desired SEA stiffness that stays stable against a passive environment, as printed in (16)."""
    # (16)
    return k_0 + 0.5 * alpha * beta


def pnsa_minimal_force(q, q_m, k_0, k_1, k_3):
    """Output force of the minimal PNSA, f_a = -(k_0 + k_1 q_m) q + k_3 q^3 (Section III)."""
    q = np.asarray(q, dtype=float)
    return -(k_0 + k_1 * np.asarray(q_m, dtype=float)) * q + k_3 * q**3


def pnsa_minimal_stiffness(q, q_m, k_0, k_1, k_3):
    """Stiffness k_a = -df_a/dq = k_0 + k_1 q_m - 3 k_3 q^2 of the minimal PNSA.

    The paper prints '+ 3 k_3 q^2' (mode II); with that sign the nontrivial equilibria would be
    unstable, contradicting the text. See docs/paper-notes.md, 'Minimal PNSA stiffness sign'.
    """
    q = np.asarray(q, dtype=float)
    return k_0 + k_1 * np.asarray(q_m, dtype=float) - 3.0 * k_3 * q**2


def pnsa_minimal_q_m0(k_0, k_1):
    """Bifurcation slider position of the minimal PNSA, q_m0 = -k_0 / k_1 (Section III, mode I)."""
    return -k_0 / k_1
