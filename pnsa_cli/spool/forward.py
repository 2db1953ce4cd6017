"""Torque that a given spool polygon and linear spring actually produce, by cable geometry alone.

Forward check of the synthesis in ``synthesis.py`` (Schmit & Okada 2012, Section 6), built to share
none of its formulas: the outline is taken as the polygon that would be cut, rotated by phi, the cable
tangent from the anchor A = (d, 0) is the polygon vertex seen most clockwise from A (the cable leaves
on the y > 0 side of OA and wraps counter-clockwise, see ``synthesis``), and

  * free path L = |A - V| + wound polygon length from the contact vertex V to the clamp,
  * elongation delta = L(phi) - L(phi_ref), force F = F_0 + k_s delta,
  * torque = F x (distance from O to the cable line), and, separately,
  * torque_energy = dE/dphi by central differences of E = F_0 delta + k_s delta^2 / 2.

Everything here is polygon computational geometry, in SI units and radians.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pnsa_cli.errors import NumericsError
from pnsa_cli.spool.synthesis import LinearSpring, SpoolDesign
from pnsa_cli.tolerances import SPOOL_ENERGY_FD_STEP, SPOOL_FORWARD_BLOCK, SPOOL_POLY_CONVEX_REL_TOL


@dataclass(frozen=True)
class ForwardResult:
    """Cable state of one spool at the spool angles phi [rad].

    contact_index: polygon vertex the cable leaves from; tangent_length [m] |A - V|; wound_length [m]
    polygon length from V to the clamp; free_path [m] = tangent + wound; elongation [m] from phi_ref;
    force [N]; moment_arm [m] (signed distance from O to the cable line, > 0 when the spring resists
    +phi); torque [Nm] = force * moment_arm; energy [J]; torque_energy [Nm] = dE/dphi (central
    differences, step SPOOL_ENERGY_FD_STEP); taut: force > 0 at each angle.
    """

    phi: np.ndarray
    contact_index: np.ndarray
    tangent_length: np.ndarray
    wound_length: np.ndarray
    free_path: np.ndarray
    elongation: np.ndarray
    force: np.ndarray
    moment_arm: np.ndarray
    torque: np.ndarray
    energy: np.ndarray
    torque_energy: np.ndarray
    taut: np.ndarray


def _polygon(x: np.ndarray, y: np.ndarray, d: float, joint: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape or x.size < 3:
        raise ValueError("outline must be two 1-D arrays of one length >= 3")
    ex, ey = np.roll(x, -1) - x, np.roll(y, -1) - y
    seg = np.hypot(ex, ey)
    if np.any(seg == 0.0):
        raise ValueError("outline has repeated consecutive points (do not repeat the first point at the end)")
    R2 = float(np.max(x * x + y * y))
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if area2 <= 0.0:
        raise NumericsError(
            f"spool outline of joint '{joint}' is not counter-clockwise (signed area {area2 / 2:.3g} m^2)"
        )
    turn = ex * np.roll(ey, -1) - ey * np.roll(ex, -1)
    bad = np.flatnonzero(turn < -SPOOL_POLY_CONVEX_REL_TOL * R2)
    if bad.size:
        i = (bad[0] + 1) % x.size
        raise NumericsError(
            f"spool outline of joint '{joint}' is not convex at vertex {i} ({x[i]:.6g}, {y[i]:.6g}) m"
        )
    if np.sqrt(R2) >= d:
        raise NumericsError(
            f"anchor of joint '{joint}' lies within the spool's reach (max radius {np.sqrt(R2):.6g} m >= d = {d:.6g} m)"
        )
    s = np.concatenate([[0.0], np.cumsum(seg)[:-1]])  # counter-clockwise arc length at each vertex
    return x, y, s, float(np.sum(seg))


def _state(x, y, s, perimeter, clamp, phi, d):
    """Contact vertex, tangent length, signed arm and wound length for each phi."""
    V = np.empty(phi.size, dtype=int)
    c, sn = np.cos(phi), np.sin(phi)
    for b in range(0, phi.size, SPOOL_FORWARD_BLOCK):
        cb, sb = c[b:b + SPOOL_FORWARD_BLOCK, None], sn[b:b + SPOOL_FORWARD_BLOCK, None]
        X = cb * x - sb * y - d  # rotated vertex minus A
        Y = sb * x + cb * y
        # angle of A->P from A->O (counter-clockwise positive); the cable side is the most clockwise
        V[b:b + SPOOL_FORWARD_BLOCK] = np.argmin(np.arctan2(-Y, -X), axis=1)
    Px = c * x[V] - sn * y[V]
    Py = sn * x[V] + c * y[V]
    ell = np.hypot(Px - d, Py)
    # distance from O to the line A->P: |OA x AP| / |AP|, signed so the top tangent is positive
    arm = d * Py / ell
    wound = np.mod(s[clamp] - s[V], perimeter)
    return V, ell, arm, wound


def forward_spool(
    outline_x: np.ndarray,
    outline_y: np.ndarray,
    spring: LinearSpring,
    phi: np.ndarray,
    *,
    phi_ref: float,
    clamp_index: int,
    joint: str,
    progress: Callable[[int, int], None] | None = None,
) -> ForwardResult:
    """Cable path, spring force and torque of a spool polygon at the spool angles phi.

    Parameters
    ----------
    outline_x, outline_y : closed convex counter-clockwise polygon in the spool body frame [m].
    spring : linear spring and anchor distance d [m]; it carries F_0 at phi_ref.
    phi : spool angles [rad] to evaluate.
    phi_ref : spool angle [rad] at which the spring elongation is zero (force F_0).
    clamp_index : polygon vertex where the cable end is clamped.
    joint : joint name for error messages.
    progress : optional callback progress(done, total) over the three geometry passes.
    """
    x, y, s, perimeter = _polygon(outline_x, outline_y, spring.d, joint)
    if not 0 <= clamp_index < x.size:
        raise ValueError(f"clamp_index {clamp_index} outside the polygon's {x.size} vertices")
    phi = np.asarray(phi, dtype=float)
    h = SPOOL_ENERGY_FD_STEP
    passes = (phi, phi - h, phi + h)
    out = []
    for k, ph in enumerate(passes):
        out.append(_state(x, y, s, perimeter, clamp_index, ph, spring.d))
        if progress is not None:
            progress(k + 1, len(passes))
    _, ell_ref, _, wound_ref = _state(x, y, s, perimeter, clamp_index, np.array([float(phi_ref)]), spring.d)
    L_ref = ell_ref[0] + wound_ref[0]

    def energy(ell, wound):
        delta = ell + wound - L_ref
        return delta, spring.F_0 * delta + 0.5 * spring.k_s * delta * delta

    V, ell, arm, wound = out[0]
    delta, E = energy(ell, wound)
    _, E_minus = energy(out[1][1], out[1][3])
    _, E_plus = energy(out[2][1], out[2][3])
    F = spring.F_0 + spring.k_s * delta
    return ForwardResult(
        phi=phi, contact_index=V, tangent_length=ell, wound_length=wound, free_path=ell + wound,
        elongation=delta, force=F, moment_arm=arm, torque=F * arm, energy=E,
        torque_energy=(E_plus - E_minus) / (2.0 * h), taut=F > 0.0,
    )


def forward_design(design: SpoolDesign, phi: np.ndarray | None = None, *,
                   progress: Callable[[int, int], None] | None = None) -> ForwardResult:
    """forward_spool on a synthesised spool's own polygon, clamp and reference angle (phi_min)."""
    return forward_spool(
        design.outline_x, design.outline_y, design.spring, design.phi if phi is None else phi,
        phi_ref=float(design.phi[0]), clamp_index=design.clamp_index, joint=design.joint, progress=progress,
    )
