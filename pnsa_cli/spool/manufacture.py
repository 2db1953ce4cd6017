"""The checks a machinist makes on a spool part before cutting it, and the torque its cable friction costs.

Schmit & Okada 2012, Section 6 realise each spring with a noncircular spool, a cable clamped on it and
a linear spring behind an anchor A at distance d (``synthesis.py``). The synthesis guarantees its
outline in exact arithmetic; these checks judge the sampled curve and the cut part that leave the
program, each from the numbers alone (numpy, no B-rep):

wrap_convex(phi, x, y, phi_visited)           the pitch curve turns one way wherever the cable wraps
bend_radius(phi, x, y, min_radius, ...)       its smallest signed radius of curvature vs the cable's bend radius
no_self_intersection(x, y)                    a closed outline crosses itself nowhere
wall_thickness(outer_x, outer_y, holes, min_wall)   the thinnest wall around the bore, keyway and anchor pocket
friction_torque_error(spool, mu, ...)         capstan friction: realised torque winding vs unwinding, one spool
pair_friction_torque_error(pair, mu, ...)     the same for the joint torque of an antagonistic pair

Each returns a frozen ``ManufacturingCheck`` (``FrictionCheck`` for the two friction checks): the
number, the limit, pass or fail, and where (array index, spool angle phi, body-frame point) with a
message that says it. Arrays are in the synthesis' order: ``SpoolDesign.phi`` ascending, the clamp at
phi[0], ``x``, ``y`` the pitch (contact) points [m] in the body frame. SI units throughout.

For a synthesised spool and its part (``part.py``), the stage would call, e.g.::

    wrap_convex(s.phi, s.x, s.y, phi_visited=(phi_lo, phi_hi))
    bend_radius(s.phi, s.x, s.y, limits.cable_bend_radius, phi_visited=(phi_lo, phi_hi))
    no_self_intersection(s.outline_x, s.outline_y)
    g = groove_bottom(s, part.cable_radius)
    wall_thickness(g.x, g.y, {"bore": bore_outline(part.bore), "anchor pocket": anchor_outline(s, part)}, min_wall)
    pair_friction_torque_error(pair, mu, limits.spool_torque_error, q_visited=(q_lo, q_hi))
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pnsa_cli.spool.pair import PairDesign
from pnsa_cli.spool.synthesis import SpoolDesign
from pnsa_cli.tolerances import MANUFACTURE_CONVEX_TURN_TOL, MANUFACTURE_SEGMENT_BLOCK


@dataclass(frozen=True)
class ManufacturingCheck:
    """One check's verdict: ``value`` [``unit``] against ``limit``; where it is worst: ``index`` into
    the checked array, spool angle ``phi`` [rad] (None where the point is not on the wrapped arc),
    ``point`` (x, y) [m] in the body frame; ``message`` says all of it in words."""

    name: str
    passed: bool
    value: float
    limit: float
    unit: str
    message: str
    index: int | None = None
    phi: float | None = None
    point: tuple[float, float] | None = None


@dataclass(frozen=True)
class FrictionCheck(ManufacturingCheck):
    """``friction_torque_error``'s verdict and its curves, at the angles ``angle`` [rad] of the task range
    (spool angle phi for one spool, joint angle q for a pair): target [Nm] (frictionless design),
    winding and unwinding [Nm] (realised while the angle increases / decreases), guide_wrap [rad] (the
    cable's bend over the guide at A), wrap [rad] (the cable's turn on the spool from the clamp to the
    contact point; for a pair, spool 1's) and clamp_ratio [-] (the least clamp tension over the spring
    force, e^(-mu wrap), when the wrap's friction is fully engaged)."""

    angle: np.ndarray | None = None
    target: np.ndarray | None = None
    winding: np.ndarray | None = None
    unwinding: np.ndarray | None = None
    guide_wrap: np.ndarray | None = None
    wrap: np.ndarray | None = None
    clamp_ratio: np.ndarray | None = None


def _curve(phi, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    phi, x, y = (np.asarray(a, dtype=float) for a in (phi, x, y))
    if phi.ndim != 1 or x.shape != phi.shape or y.shape != phi.shape or phi.size < 3:
        raise ValueError(f"phi, x and y must be 1-D arrays of one length >= 3, got {phi.shape}, {x.shape}, {y.shape}")
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("phi, x and y must be finite")
    if np.any(np.diff(phi) <= 0.0):
        raise ValueError("spool angles phi must be strictly increasing (the synthesis' order, clamp at phi[0])")
    return phi, x, y


def _wrapped(phi: np.ndarray, phi_visited: tuple[float, float] | None) -> int:
    """Number of leading samples the cable covers over the task: from the clamp (phi[0]) to the contact
    point of the largest angle visited, plus the next sample so that contact point is inside the span."""
    if phi_visited is None:
        return phi.size
    lo, hi = float(min(phi_visited)), float(max(phi_visited))
    span = phi[-1] - phi[0]
    if lo < phi[0] - 1e-12 * span or hi > phi[-1] + 1e-12 * span:
        raise ValueError(f"visited spool angles [{lo:.6g}, {hi:.6g}] rad leave the synthesised range "
                         f"[{phi[0]:.6g}, {phi[-1]:.6g}] rad: the spool has no pitch curve there")
    return int(min(phi.size, np.searchsorted(phi, hi, side="left") + 2))


def _turns(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed turning angle [rad] and Menger curvature [1/m] at the interior vertices of an open polyline
    traced in the given order (counter-clockwise turns positive), and the interior vertex indices."""
    ex, ey = np.diff(x), np.diff(y)
    cross = ex[:-1] * ey[1:] - ey[:-1] * ex[1:]
    dot = ex[:-1] * ex[1:] + ey[:-1] * ey[1:]
    turn = np.arctan2(cross, dot)
    chord = np.hypot(x[2:] - x[:-2], y[2:] - y[:-2])
    # curvature of the circle through three consecutive points: 2 sin(turn) / chord
    kappa = 2.0 * cross / (np.hypot(ex[:-1], ey[:-1]) * np.hypot(ex[1:], ey[1:]) * chord)
    kappa[np.abs(turn) <= MANUFACTURE_CONVEX_TURN_TOL] = 0.0  # straight to rounding: neither convex nor concave
    return turn, kappa, np.arange(1, x.size - 1)


def _where(phi: float, x: float, y: float) -> str:
    return f"phi = {phi:.6g} rad, (x, y) = ({x * 1e3:.4g}, {y * 1e3:.4g}) mm"


def wrap_convex(phi, x, y, phi_visited: tuple[float, float] | None = None) -> ManufacturingCheck:
    """The pitch curve is convex over every angle the cable wraps during the task.

    At spool angle phi the cable lies on the pitch curve from the clamp (the contact point of phi[0])
    to the contact point of phi, then leaves along the cable line to the anchor (Schmit & Okada Sec. 6,
    ``synthesis``). Where the curve turns inward the taut cable bridges the hollow instead of lying on
    it, its moment arm is no longer r (S4), and the torque is not the designed one. Over the task's
    visited angles ``phi_visited`` = (min, max) [rad] (default: the whole synthesised range), the union
    of wrapped arcs runs from the clamp to the contact point of the largest angle visited.

    Value: the smallest turning angle [rad] between consecutive edges of that arc, traced from the
    clamp's far end back to the clamp (counter-clockwise, the outline's sense); convex means >= 0, and
    the check allows -MANUFACTURE_CONVEX_TURN_TOL for rounding.
    """
    phi, x, y = _curve(phi, x, y)
    n = _wrapped(phi, phi_visited)
    # phi ascending traces the arc clockwise (``synthesis``); reversed it turns counter-clockwise
    turn, _, idx = _turns(x[:n][::-1], y[:n][::-1])
    k = int(np.argmin(turn))
    i = n - 1 - int(idx[k])  # back to the synthesis' index
    limit = -MANUFACTURE_CONVEX_TURN_TOL
    ok = bool(turn[k] >= limit)
    span = f"phi in [{phi[0]:.6g}, {phi[n - 1]:.6g}] rad"
    msg = (f"the pitch curve is convex wherever the cable wraps ({span}); its smallest turn is {turn[k]:.3g} rad at "
           + _where(phi[i], x[i], y[i])) if ok else (
           f"the pitch curve turns inward by {-turn[k]:.3g} rad at " + _where(phi[i], x[i], y[i])
           + f", inside the wrapped arc ({span}): the cable bridges the hollow there and misses the designed moment arm")
    return ManufacturingCheck("wrap_convex", ok, float(turn[k]), limit, "rad", msg, index=i, phi=float(phi[i]),
                              point=(float(x[i]), float(y[i])))


def bend_radius(phi, x, y, min_radius: float, phi_visited: tuple[float, float] | None = None) -> ManufacturingCheck:
    """The cable bends nowhere tighter than its bend radius where it wraps.

    Radius of curvature of the pitch curve (the cable's centreline), signed: positive where the curve
    is convex (the cable lies on it), negative where it is concave; from the circle through each three
    consecutive points (Menger curvature), independent of the synthesis' closed form (S9). A steel or
    fibre cable bent below its minimum bend radius (typically 10-20 diameters) loses fatigue life; a
    concave part is always a failure (``wrap_convex``). Over the wrapped arc of ``phi_visited`` as in
    ``wrap_convex``.

    Value [m]: the worst signed radius: the sharpest concave one if the curve turns inward anywhere,
    else the smallest convex one; straight parts (radius infinite) never fail.
    """
    phi, x, y = _curve(phi, x, y)
    if not (np.isfinite(min_radius) and min_radius > 0.0):
        raise ValueError(f"minimum bend radius must be > 0 m, got {min_radius}")
    n = _wrapped(phi, phi_visited)
    _, kappa, idx = _turns(x[:n][::-1], y[:n][::-1])
    concave = kappa < 0.0
    k = int(np.argmin(kappa)) if np.any(concave) else int(np.argmax(kappa))
    i = n - 1 - int(idx[k])
    rho = float(1.0 / kappa[k]) if kappa[k] != 0.0 else float("inf")
    ok = bool(kappa[k] >= 0.0 and rho >= min_radius)
    where = _where(phi[i], x[i], y[i])
    if ok:
        msg = f"the tightest wrap of the cable is a {rho * 1e3:.4g} mm radius at {where} (bend radius {min_radius * 1e3:.4g} mm)"
    elif kappa[k] < 0.0:
        msg = (f"the pitch curve is concave (radius of curvature {rho * 1e3:.4g} mm) at {where}: the cable cannot lie on it "
               f"(bend radius {min_radius * 1e3:.4g} mm)")
    else:
        msg = f"the cable bends to a {rho * 1e3:.4g} mm radius at {where}, under its {min_radius * 1e3:.4g} mm bend radius"
    return ManufacturingCheck("bend_radius", ok, rho, float(min_radius), "m", msg, index=i, phi=float(phi[i]),
                              point=(float(x[i]), float(y[i])))


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def no_self_intersection(x, y) -> ManufacturingCheck:
    """A closed outline (first point not repeated) crosses or touches itself nowhere.

    Segment-segment tests of every pair of non-adjacent edges (orientation signs, touching and
    collinear overlaps included), vectorised in blocks: O(n^2) work, ~10 ms at 1000 points. A
    self-crossing cut outline has no inside: a CAM program or slicer rejects it or cuts something
    else. Value: the number of crossing edge pairs (limit 0); where: the first crossing's point and
    the index of its lower edge (edge i joins vertex i to i + 1).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape or x.size < 3:
        raise ValueError("outline must be two 1-D arrays of one length >= 3")
    n = x.size
    ax, ay, bx, by = x, y, np.roll(x, -1), np.roll(y, -1)
    scale = float(np.max(np.hypot(x, y))) or 1.0
    eps = 1e-12 * scale * scale  # orientation products are areas [m^2]
    count, first = 0, None
    j = np.arange(n)
    for start in range(0, n, MANUFACTURE_SEGMENT_BLOCK):
        i = np.arange(start, min(n, start + MANUFACTURE_SEGMENT_BLOCK))[:, None]
        # every pair once (j > i), neither the same edge nor neighbours (they share a vertex)
        valid = (j[None, :] > i + 1) & ~((i == 0) & (j[None, :] == n - 1))
        d1 = _orient(ax[i], ay[i], bx[i], by[i], ax[None, :], ay[None, :])
        d2 = _orient(ax[i], ay[i], bx[i], by[i], bx[None, :], by[None, :])
        d3 = _orient(ax[None, :], ay[None, :], bx[None, :], by[None, :], ax[i], ay[i])
        d4 = _orient(ax[None, :], ay[None, :], bx[None, :], by[None, :], bx[i], by[i])
        s1, s2, s3, s4 = (np.where(np.abs(d) <= eps, 0, np.sign(d)) for d in (d1, d2, d3, d4))
        proper = (s1 * s2 < 0) & (s3 * s4 < 0)
        # a zero orientation: the point lies on the other segment's line; it touches if within its box
        tol = 1e-12 * scale

        def on(px, py, qx, qy, rx, ry, tol=tol):
            return ((np.minimum(px, qx) - tol <= rx) & (rx <= np.maximum(px, qx) + tol)
                    & (np.minimum(py, qy) - tol <= ry) & (ry <= np.maximum(py, qy) + tol))

        touch = (((s1 == 0) & on(ax[i], ay[i], bx[i], by[i], ax[None, :], ay[None, :]))
                 | ((s2 == 0) & on(ax[i], ay[i], bx[i], by[i], bx[None, :], by[None, :]))
                 | ((s3 == 0) & on(ax[None, :], ay[None, :], bx[None, :], by[None, :], ax[i], ay[i]))
                 | ((s4 == 0) & on(ax[None, :], ay[None, :], bx[None, :], by[None, :], bx[i], by[i])))
        hit = valid & (proper | touch)
        count += int(np.count_nonzero(hit))
        if first is None and hit.any():
            r, c = np.argwhere(hit)[0]
            first = (int(i[r, 0]), int(c))
    if first is None:
        return ManufacturingCheck("no_self_intersection", True, 0.0, 0.0, "1",
                                  f"the closed outline of {n} points crosses itself nowhere")
    a, b = first
    # crossing point of edges a and b (their lines' intersection; a touching end point if parallel)
    p = np.array([ax[a], ay[a]])
    r = np.array([bx[a] - ax[a], by[a] - ay[a]])
    q = np.array([ax[b], ay[b]])
    s = np.array([bx[b] - ax[b], by[b] - ay[b]])
    den = r[0] * s[1] - r[1] * s[0]
    if abs(den) > 1e-15 * float(np.hypot(*r) * np.hypot(*s)):
        t = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / den
        X = p + t * r
    else:
        X = q
    msg = (f"the outline crosses itself: edge {a} (vertices {a}-{(a + 1) % n}) meets edge {b} at "
           f"({X[0] * 1e3:.4g}, {X[1] * 1e3:.4g}) mm" + (f", and {count - 1} more crossing(s)" if count > 1 else ""))
    return ManufacturingCheck("no_self_intersection", False, float(count), 0.0, "1", msg, index=a,
                              point=(float(X[0]), float(X[1])))


def _segment_distance(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point P (n, 2) to the closed polygon with edges A -> B (m, 2), and the nearest edge."""
    E = B - A
    t = np.clip(np.einsum("nmk,mk->nm", P[:, None, :] - A[None], E) / np.sum(E * E, axis=1), 0.0, 1.0)
    D = np.linalg.norm(P[:, None, :] - (A[None] + t[..., None] * E[None]), axis=2)
    j = np.argmin(D, axis=1)
    return D[np.arange(P.shape[0]), j], j


def _inside(P: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Point-in-polygon by the even-odd ray test along +x, for each point P (n, 2)."""
    A, B = poly, np.roll(poly, -1, axis=0)
    ya, yb = A[None, :, 1], B[None, :, 1]
    py = P[:, None, 1]
    straddle = (ya > py) != (yb > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = A[None, :, 0] + (py - ya) * (B[None, :, 0] - A[None, :, 0]) / (yb - ya)
    return np.count_nonzero(straddle & (P[:, None, 0] < xc), axis=1) % 2 == 1


def _wall(P: np.ndarray, Q: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Smallest distance between the boundaries of two closed polygons, and the two nearest points."""
    dP, jP = _segment_distance(P, Q, np.roll(Q, -1, axis=0))
    dQ, jQ = _segment_distance(Q, P, np.roll(P, -1, axis=0))
    if dP.min() <= dQ.min():
        k = int(np.argmin(dP))
        a, b = P[k], _nearest(P[k], Q[jP[k]], np.roll(Q, -1, axis=0)[jP[k]])
    else:
        k = int(np.argmin(dQ))
        a, b = _nearest(Q[k], P[jQ[k]], np.roll(P, -1, axis=0)[jQ[k]]), Q[k]
    return float(min(dP.min(), dQ.min())), a, b


def _nearest(p, a, b):
    e = b - a
    return a + np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0) * e


def wall_thickness(outer_x, outer_y, holes: Mapping[str, tuple[np.ndarray, np.ndarray]], min_wall: float) -> ManufacturingCheck:
    """The thinnest wall of the cut part: each hole to the outer boundary, and the holes to each other.

    ``outer`` is the part's boundary in the section checked (for a spool, the groove bottom of
    ``part.groove_bottom``, where the part is thinnest), ``holes`` names closed polygons that must lie
    inside it and apart from each other: the bore with its flat or keyway (``part.bore_outline``), the
    cable anchor's pocket (``part.anchor_outline``). A wall under ``min_wall`` (a printer's two or three
    perimeters, or what a cutter leaves without breaking through) tears or prints open; a hole that
    leaves the outline or meets another hole has no wall at all (value < 0: minus how far it reaches
    through). Value [m]: the thinnest wall; where: its point on the first boundary named in the message.
    """
    O = np.column_stack([np.asarray(outer_x, float), np.asarray(outer_y, float)])
    if not (np.isfinite(min_wall) and min_wall > 0.0):
        raise ValueError(f"minimum wall must be > 0 m, got {min_wall}")
    if not holes:
        raise ValueError("give at least one hole (the bore)")
    H = {name: np.column_stack([np.asarray(hx, float), np.asarray(hy, float)]) for name, (hx, hy) in holes.items()}
    walls = []  # (thickness, what, point on the first boundary)
    for name, P in H.items():
        t, a, b = _wall(P, O)
        out = ~_inside(P, O)
        if out.any():
            d, _ = _segment_distance(P[out], O, np.roll(O, -1, axis=0))
            k = int(np.argmax(d))
            walls.append((-float(d[k]), f"the {name} breaks through the outer boundary", P[out][k]))
        else:
            walls.append((t, f"between the outer boundary and the {name}", b))
    names = list(H)
    for u in range(len(names)):
        for v in range(u + 1, len(names)):
            P, Q = H[names[u]], H[names[v]]
            inP, inQ = _inside(P, Q), _inside(Q, P)
            if inP.any() or inQ.any():
                # overlap: how deep the deeper of the two reaches into the other
                depth, point = -1.0, None
                for A, B, inside in ((P, Q, inP), (Q, P, inQ)):
                    if inside.any():
                        d, _ = _segment_distance(A[inside], B, np.roll(B, -1, axis=0))
                        k = int(np.argmax(d))
                        if d[k] > depth:
                            depth, point = float(d[k]), A[inside][k]
                walls.append((-depth, f"the {names[u]} runs into the {names[v]}", point))
            else:
                t, a, _ = _wall(P, Q)
                walls.append((t, f"between the {names[u]} and the {names[v]}", a))
    t, what, p = min(walls, key=lambda w: w[0])
    ok = bool(t >= min_wall)
    ang = float(np.arctan2(p[1], p[0]))
    where = f"at ({p[0] * 1e3:.4g}, {p[1] * 1e3:.4g}) mm, polar angle {ang:.4g} rad"
    if t < 0:
        msg = f"{what} by {-t * 1e3:.3g} mm {where}: no wall is left (minimum {min_wall * 1e3:.3g} mm)"
    else:
        msg = (f"the thinnest wall is {t * 1e3:.3g} mm, {what}, {where} "
               f"({'at least' if ok else 'under'} the {min_wall * 1e3:.3g} mm minimum)")
    return ManufacturingCheck("wall_thickness", ok, t, float(min_wall), "m", msg, point=(float(p[0]), float(p[1])))


def _spool_friction(spool: SpoolDesign, mu: float, spring_angle: float):
    """Per synthesis sample: guide wrap beta, spool wrap theta, winding and unwinding restoring torque."""
    F, r, d = np.asarray(spool.force, float), np.asarray(spool.moment_arm, float), spool.spring.d
    # the free span from the contact point to A = (d, 0) runs along (sqrt(d^2 - r^2), -r) / d (S6);
    # the spring pulls from A along the direction spring_angle, so the cable bends over the guide by
    beta = np.abs(spring_angle + np.arcsin(r / d))
    # the cable's turn on the spool from the clamp to the contact point: its tangent turns with the
    # cable line's normal, which decreases as phi grows (the arc is traced clockwise, ``synthesis``)
    theta = np.asarray(spool.normal_angle, float)
    wrap = theta[0] - theta
    tau_wind = F * r * np.exp(mu * beta)
    tau_unwind = F * r * np.exp(-mu * beta)
    return beta, wrap, tau_wind, tau_unwind


def _check_mu(mu: float, spring_angle: float) -> None:
    if not (np.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"friction coefficient mu must be >= 0, got {mu}")
    if not np.isfinite(spring_angle):
        raise ValueError(f"spring_angle must be finite, got {spring_angle}")


def friction_torque_error(spool: SpoolDesign, mu: float, limit: float, *, phi_visited: tuple[float, float] | None = None,
                          spring_angle: float = 0.0) -> FrictionCheck:
    """Torque error of one spool from capstan friction, winding against unwinding, over the task range.

    Mechanism (Schmit & Okada Sec. 6, ``synthesis``): the cable is clamped at C (the contact point of
    phi_min), lies on the pitch curve from C to the contact point P(phi), runs straight to the anchor A
    at (d, 0), bends there over a guide (an eyelet or pin) by beta, and pulls the spring, whose force F
    follows its own law F = F_0 + k_s delta, delta the change of the path length C -> A.

    Capstan (Euler-Eytelwein): on a curved contact with friction mu a sliding cable's tension changes
    as dT/ds = +-mu kappa T, so across a total turn phi_c, T_tight / T_slack = exp(mu phi_c).

    1. The wrap on the spool changes no torque. Take the spool with the cable wound on it, s from C
       (s = 0) to P (s = S), unit tangent t(s) towards P, tension T(s). The cable pulls the spool with
       d(T t)/ds per length and with T(0) t(0) at the clamp, so the torque about O is
           M = x(0) x T(0) t(0) + int_0^S x x d(T t)/ds ds = x(S) x T(S) t(S)
       (by parts, dx/ds = t and t x t = 0): the moment of the free span's tension T_P about O, T_P r,
       whatever T(s) does along the wrap. Friction there only sets what the clamp holds: the wound cable
       does not slide (it is laid down and lifted off at P), its tension is statically indeterminate
       within F exp(-mu theta) <= T(0) <= F with theta(phi) the wrap's turn, so the clamp must hold F
       and may see as little as F exp(-mu theta) (``clamp_ratio``).
    2. The cable slides over the guide at A, by dL/dphi = r per radian (S4): winding (phi increasing)
       pulls it from the spring side, and friction opposes, so T_P = F exp(+mu beta); unwinding
       T_P = F exp(-mu beta). The free span leaves A along (sqrt(d^2 - r^2), -r) / d (the cable line
       of (S6) at distance r from O), the spring pulls along ``spring_angle`` [rad] from +x (0: straight
       on, away from O), so beta = |spring_angle + arcsin(r / d)|.
    Realised restoring torque: tau_wind = F r exp(mu beta), tau_unwind = F r exp(-mu beta); the
    designed one is tau = F r. Value [-]: max over the visited angles (default: the synthesised range)
    of |tau_real - tau| over both directions, divided by the peak target torque there; passes if <=
    ``limit`` (e.g. the spec's limits.spool_torque_error). mu is the cable's friction coefficient on the
    guide (a pulley on bearings: its bearing friction torque over the cable's pull and the pulley's
    radius, an equivalent mu of ~1e-3).
    """
    _check_mu(mu, spring_angle)
    phi = np.asarray(spool.phi, float)
    beta, wrap, tw, tu = _spool_friction(spool, float(mu), float(spring_angle))
    n = _wrapped(phi, phi_visited)
    lo = 0 if phi_visited is None else int(np.searchsorted(phi, min(phi_visited), side="right") - 1)
    sel = slice(max(lo, 0), n)
    tau = np.asarray(spool.force, float) * np.asarray(spool.moment_arm, float)
    peak = float(np.max(np.abs(tau[sel])))
    err = np.maximum(np.abs(tw - tau), np.abs(tu - tau))[sel] / peak
    k = int(np.argmax(err))
    i = sel.start + k
    direction = "winding" if abs(tw[i] - tau[i]) >= abs(tu[i] - tau[i]) else "unwinding"
    ok = bool(err[k] <= limit)
    msg = (f"capstan friction (mu = {mu:.3g}) on the guide at A moves the torque by up to {err[k]:.3%} of the "
           f"{peak:.4g} Nm peak while {direction} at {_where(phi[i], spool.x[i], spool.y[i])} (guide wrap "
           f"{beta[i]:.3g} rad; limit {limit:.3%}); the {wrap[n - 1]:.3g} rad wrap on the spool only lowers the clamp's "
           f"load to {np.exp(-mu * wrap[n - 1]):.3g} of the spring force")
    return FrictionCheck("friction_torque_error", ok, float(err[k]), float(limit), "1", msg, index=i, phi=float(phi[i]),
                         point=(float(spool.x[i]), float(spool.y[i])), angle=phi[sel], target=tau[sel], winding=tw[sel],
                         unwinding=tu[sel], guide_wrap=beta[sel], wrap=wrap[sel], clamp_ratio=np.exp(-mu * wrap[sel]))


def pair_friction_torque_error(pair: PairDesign, mu: float, limit: float, *, q_visited: tuple[float, float] | None = None,
                               spring_angle: float = 0.0, n_points: int | None = None) -> FrictionCheck:
    """Joint torque error of an antagonistic pair (S11)-(S13) from capstan friction at both guides.

    Each spool as in ``friction_torque_error``. As the joint angle q increases spool 1 winds
    (phi_1 = n q) and spool 2 unwinds (phi_2 = -n q); as it decreases, the other way round. The joint
    receives w = -n (tau_1 - tau_2) (S12), so
        w_up(q)   = -n (tau_1,wind(q) - tau_2,unwind(q)),   w_down(q) = -n (tau_1,unwind(q) - tau_2,wind(q)),
    against the frictionless w_target = -n (tau_1 - tau_2). Value [-]: max |w_real - w_target| over both
    directions and the visited joint angles ``q_visited`` (default the pair's range), divided by the peak
    |w_target| there, the normalisation of the spool stage's ``torque_error`` check, so it compares with
    limits.spool_torque_error. Sampled at ``n_points`` joint angles (default spool 1's grid).
    """
    _check_mu(mu, spring_angle)
    s1, s2, n = pair.spool1, pair.spool2, pair.n
    q_lo, q_hi = (float(pair.q[0]), float(pair.q[-1])) if q_visited is None else (float(min(q_visited)), float(max(q_visited)))
    if q_lo < pair.q[0] - 1e-12 or q_hi > pair.q[-1] + 1e-12:
        raise ValueError(f"visited joint angles [{q_lo:.6g}, {q_hi:.6g}] rad leave the pair's range [{pair.q[0]:.6g}, {pair.q[-1]:.6g}] rad")
    q = np.linspace(q_lo, q_hi, s1.phi.size if n_points is None else int(n_points))
    f1, f2 = _spool_friction(s1, float(mu), float(spring_angle)), _spool_friction(s2, float(mu), float(spring_angle))

    def at(spool: SpoolDesign, values: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return np.interp(phi, spool.phi, values)

    phi1, phi2 = n * q, -n * q
    t1 = at(s1, s1.force * s1.moment_arm, phi1)
    t2 = at(s2, s2.force * s2.moment_arm, phi2)
    w_target = -n * (t1 - t2)
    w_up = -n * (at(s1, f1[2], phi1) - at(s2, f2[3], phi2))
    w_down = -n * (at(s1, f1[3], phi1) - at(s2, f2[2], phi2))
    peak = float(np.max(np.abs(w_target)))
    e_up, e_down = np.abs(w_up - w_target) / peak, np.abs(w_down - w_target) / peak
    err = np.maximum(e_up, e_down)
    k = int(np.argmax(err))
    direction = "increasing" if e_up[k] >= e_down[k] else "decreasing"
    ok = bool(err[k] <= limit)
    msg = (f"capstan friction (mu = {mu:.3g}) at the two guides moves joint '{pair.joint}''s spring torque by up to "
           f"{err[k]:.3%} of the {peak:.4g} Nm peak at q = {q[k]:.6g} rad with q {direction} (limit {limit:.3%})")
    beta1 = at(s1, f1[0], phi1)
    wrap1 = at(s1, f1[1], phi1)
    return FrictionCheck("friction_torque_error", ok, float(err[k]), float(limit), "1", msg, index=k, phi=float(phi1[k]),
                         angle=q, target=w_target, winding=w_up, unwinding=w_down, guide_wrap=beta1, wrap=wrap1,
                         clamp_ratio=np.exp(-mu * wrap1))
