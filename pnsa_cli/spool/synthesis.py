"""Noncircular cable spool whose linear spring, pulling the wound cable, realises a target torque profile.

Schmit & Okada 2012, Section 6 (the mechanism of their ref. [36]); the paper gives no synthesis
equations, so the derivation is ours: (S1)-(S10) here, the pair (S11)-(S13) in ``pair.py``, all
written out in ``docs/paper-notes.md (cable spools)``.

Mechanism (the "top-tangent" winding used everywhere in this package):
  * the spool turns about O by phi (counter-clockwise positive); its body frame coincides with the
    world frame at phi = 0;
  * the anchor A sits at (d, 0) in the world frame; from A the cable runs to the spring, whose
    elongation delta equals the increase of the cable path length L from the cable clamp on the spool
    to A (straight tangent length + wound arc);
  * the cable leaves the spool on the side y > 0 of OA, so turning the spool by +phi winds cable in
    (dL/dphi = +r, r the moment arm) and the spring resists it: dE/dphi = F r = tau >= 0;
  * at the first angle phi_min the spring carries its preload F_0 (delta = 0) and the clamp is at the
    contact point, so the whole arc gets wound as phi runs up to phi_max.

Sign convention: ``tau`` is the restoring torque tau = dE_spring/dphi (what must be applied to turn
the spool by +phi); the spool applies -tau to its shaft. ``pair`` maps the paper's joint torque w
(applied to the joint, (1)) onto two such spools.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq
from scipy.spatial import ConvexHull

from pnsa_cli.errors import DesignInfeasible
from pnsa_cli.tolerances import (
    SPOOL_ANCHOR_CLEARANCE,
    SPOOL_CURVATURE_REL_TOL,
    SPOOL_DEFAULT_N_PHI,
    SPOOL_HUB_N_POINTS,
    SPOOL_HUB_RADIUS_FRACTION,
    SPOOL_MAX_SWEEP_MARGIN,
    SPOOL_STIFFNESS_MAXITER,
    SPOOL_STIFFNESS_RTOL,
    SPOOL_STIFFNESS_SCAN_HI,
    SPOOL_STIFFNESS_SCAN_LO,
    SPOOL_STIFFNESS_SCAN_N,
    SPOOL_SUPPORT_REL_TOL,
)


@dataclass(frozen=True)
class LinearSpring:
    """A linear extension spring behind the anchor A.

    Parameters
    ----------
    k_s : stiffness [N/m], >= 0 (0 is a constant-force spring).
    F_0 : preload [N], the force at the first spool angle phi_min; > 0 keeps the cable taut there.
    d : distance |OA| from the spool axis to the anchor [m], > 0.
    """

    k_s: float
    F_0: float
    d: float

    def __post_init__(self) -> None:
        for name in ("k_s", "F_0", "d"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"spring {name} must be finite, got {getattr(self, name)!r}")
        if self.k_s < 0.0:
            raise ValueError(f"spring stiffness k_s must be >= 0 N/m, got {self.k_s}")
        if self.d <= 0.0:
            raise ValueError(f"anchor distance d must be > 0 m, got {self.d}")


@dataclass(frozen=True)
class SpoolDesign:
    """One synthesised spool, sampled on a uniform grid of spool angles.

    Per-angle arrays (length n_points): phi [rad], q [rad] (joint angle, q = phi / gear), tau [Nm]
    (target restoring torque), energy [J] (= W, (S2)), force [N] (S3), elongation [m] (S3),
    moment_arm r [m] (S4), normal_angle theta [rad] (body frame, (S6)), x, y [m] (body-frame contact
    point, (S8)), radius [m] (|(x, y)|), curvature_radius rho [m] (S9), torque [Nm] (= force * r).
    outline_x, outline_y [m]: closed convex polygon in the body frame, counter-clockwise, first point
    not repeated; the arc points come first in reverse phi order (index 0 is the phi_max contact,
    index n_points - 1 = clamp_index is the phi_min contact, where the cable is clamped), followed by
    the hub closure.
    """

    joint: str
    spring: LinearSpring
    gear: float
    phi: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    energy: np.ndarray
    force: np.ndarray
    elongation: np.ndarray
    moment_arm: np.ndarray
    normal_angle: np.ndarray
    x: np.ndarray
    y: np.ndarray
    radius: np.ndarray
    curvature_radius: np.ndarray
    torque: np.ndarray
    outline_x: np.ndarray
    outline_y: np.ndarray
    clamp_index: int
    hub_radius: float

    @property
    def max_radius(self) -> float:
        """Largest distance of the outline from O [m]."""
        return float(np.max(np.hypot(self.outline_x, self.outline_y)))


@dataclass(frozen=True)
class _Arc:
    phi: np.ndarray
    tau: np.ndarray
    W: np.ndarray
    F: np.ndarray
    delta: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    psi_dot: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    rho: np.ndarray | None


class _ArmReachesAnchor(DesignInfeasible):
    """The spring is too soft for the anchor distance: r = tau/F >= d (S4)-(S6)."""


class _Cusp(DesignInfeasible):
    """The cable tangent reverses its turning, (S7) fails."""


def _where(joint: str, phi: float, gear: float, q_unit: str = "rad") -> str:
    return f"q = {phi / gear:.6g} {q_unit} (spool phi = {phi:.6g} rad) of joint '{joint}'"


def _profile(phi: np.ndarray, tau: np.ndarray) -> CubicSpline:
    phi = np.asarray(phi, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if phi.ndim != 1 or tau.shape != phi.shape:
        raise ValueError(f"phi and tau must be 1-D arrays of one length, got {phi.shape} and {tau.shape}")
    if phi.size < 2:
        raise ValueError("at least two torque samples are needed")
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(tau))):
        raise ValueError("phi and tau must be finite")
    if np.any(np.diff(phi) <= 0.0):
        raise ValueError("spool angles phi must be strictly increasing")
    # C2 interpolant of the sampled profile: the outline needs tau' (S5) and tau'' (S9).
    return CubicSpline(phi, tau)


def _arc(spline: CubicSpline, phi: np.ndarray, spring: LinearSpring, *, joint: str, gear: float,
         with_curvature: bool = True, q_unit: str = "rad") -> _Arc:
    """Moment arm and envelope (S2)-(S9) on the grid phi; raises only where a formula has no value."""
    k_s, F_0, d = spring.k_s, spring.F_0, spring.d
    tau = spline(phi)
    dtau = spline(phi, 1)
    # The cable can only pull: a non-positive restoring torque would need a pushing cable.
    bad = np.flatnonzero(tau <= 0.0)
    if bad.size:
        i = bad[0]
        raise DesignInfeasible(
            f"cable would go slack: target spool torque {tau[i]:.6g} Nm is not positive at "
            + _where(joint, phi[i], gear, q_unit)
        )
    # (S2) stored energy = work of the target torque from phi_min
    anti = spline.antiderivative()
    W = anti(phi) - anti(phi[0])
    # the spring carries F_0 at phi_min: a cable without tension there is slack
    if not F_0 > 0.0:
        raise DesignInfeasible(
            f"cable would go slack: spring force {F_0:.6g} N (the preload F_0) is not positive at "
            + _where(joint, phi[0], gear, q_unit)
        )
    # (S3) spring force from the energy balance F_0 delta + k_s delta^2 / 2 = W (W >= 0 as tau > 0)
    F = np.sqrt(F_0 * F_0 + 2.0 * k_s * W)
    # (S3) delta = (F - F_0)/k_s written without the 0/0 of a constant-force spring
    delta = 2.0 * W / (F + F_0)
    # (S4) moment arm from torque = force x arm
    r = tau / F
    bad = np.flatnonzero(r >= d)
    if bad.size:
        i = bad[0]
        raise _ArmReachesAnchor(
            f"moment arm {r[i]:.6g} m reaches the anchor distance d = {d:.6g} m (spring too soft) at "
            + _where(joint, phi[i], gear, q_unit)
        )
    # (S5) r' = (tau' - k_s r^2) / F, from F' = k_s tau / F
    dF = k_s * tau / F
    dr = (dtau - k_s * r * r) / F
    # (S6) body-frame normal of the cable line: theta = alpha - phi, alpha = arccos(r / d)
    alpha = np.arccos(r / d)
    theta = alpha - phi
    ell = np.sqrt(d * d - r * r)
    # (S7) psi = phi - alpha turns monotonically unless the contact point reverses (cusp)
    psi_dot = 1.0 + dr / ell
    bad = np.flatnonzero(psi_dot <= 0.0)
    if bad.size:
        i = bad[0]
        raise _Cusp(
            f"spool outline is not convex: the cable tangent reverses its turning (cusp, dpsi/dphi = "
            f"{psi_dot[i]:.3g}) at " + _where(joint, phi[i], gear, q_unit)
        )
    # (S8) envelope of the lines x . n(theta) = r: x = p n + p_theta t, p_theta = dr/dtheta = -r'/psi'
    p_theta = -dr / psi_dot
    c, s = np.cos(theta), np.sin(theta)
    x = r * c - p_theta * s
    y = r * s + p_theta * c
    rho = None
    if with_curvature:
        # (S9) rho = p + p_thetatheta, with r'' and psi'' from differentiating (S5) and (S7)
        ddtau = spline(phi, 2)
        ddr = (ddtau - 2.0 * k_s * r * dr - dr * dF) / F
        dpsi_dot = (ddr * ell * ell + r * dr * dr) / ell**3
        rho = r + (ddr * psi_dot - dr * dpsi_dot) / psi_dot**3
    return _Arc(phi=phi, tau=tau, W=W, F=F, delta=delta, r=r, dr=dr, psi_dot=psi_dot, theta=theta,
                x=x, y=y, rho=rho)


def _check(arc: _Arc, spring: LinearSpring, *, joint: str, gear: float, r_min: float | None,
           r_max: float | None, q_unit: str = "rad") -> np.ndarray:
    """Convexity, single wrap, supporting cable lines and radius bounds; returns the contact radii."""
    phi, d = arc.phi, spring.d
    R = np.hypot(arc.x, arc.y)
    scale = float(np.max(R))
    bad = np.flatnonzero(arc.rho <= SPOOL_CURVATURE_REL_TOL * scale)
    if bad.size:
        i = bad[0]
        raise DesignInfeasible(
            f"spool outline is not convex where the cable wraps (radius of curvature {arc.rho[i]:.3g} m) at "
            + _where(joint, phi[i], gear, q_unit)
        )
    # (S10) one wrap at most: the normal sweeps psi(phi_max) - psi(phi_min) < 2 pi
    psi = phi - np.arccos(arc.r / d)
    sweep = psi - psi[0]
    bad = np.flatnonzero(sweep >= 2.0 * np.pi - SPOOL_MAX_SWEEP_MARGIN)
    if bad.size:
        i = bad[0]
        raise DesignInfeasible(
            f"spool outline self-intersects: the cable wraps a full turn (normal sweep {sweep[i]:.4g} rad) at "
            + _where(joint, phi[i], gear, q_unit)
        )
    # every cable line must support the whole arc, else the cable cuts through the spool elsewhere
    n_x, n_y = np.cos(arc.theta), np.sin(arc.theta)
    tol = SPOOL_SUPPORT_REL_TOL * scale
    for i in range(phi.size):
        excess = arc.x * n_x[i] + arc.y * n_y[i] - arc.r[i]
        j = int(np.argmax(excess))
        if excess[j] > tol:
            raise DesignInfeasible(
                "spool outline self-intersects: the cable line at " + _where(joint, phi[i], gear, q_unit)
                + f" cuts through the outline near q = {phi[j] / gear:.6g} {q_unit}"
            )
    r_lo = 0.0 if r_min is None else float(r_min)
    bad = np.flatnonzero(arc.r <= r_lo)
    if bad.size:
        i = bad[0]
        raise DesignInfeasible(
            f"moment arm {arc.r[i]:.6g} m is below the bound {r_lo:.6g} m at " + _where(joint, phi[i], gear, q_unit)
        )
    r_hi = (1.0 - SPOOL_ANCHOR_CLEARANCE) * d
    what = f"the anchor clearance {r_hi:.6g} m (d = {d:.6g} m)"
    if r_max is not None and r_max < r_hi:
        r_hi, what = float(r_max), f"the bound {float(r_max):.6g} m"
    bad = np.flatnonzero(R > r_hi)
    if bad.size:
        i = bad[0]
        raise DesignInfeasible(
            f"spool radius {R[i]:.6g} m exceeds {what} at " + _where(joint, phi[i], gear, q_unit)
        )
    return R


def _close_outline(x: np.ndarray, y: np.ndarray, r_hub: float, *, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of the arc and a hub circle around O, keeping every arc point in order."""
    t = np.linspace(0.0, 2.0 * np.pi, SPOOL_HUB_N_POINTS, endpoint=False)
    # arc traced with decreasing theta (clockwise); the polygon is counter-clockwise
    ax, ay = x[::-1], y[::-1]
    m = ax.size
    px = np.concatenate([ax, r_hub * np.cos(t)])
    py = np.concatenate([ay, r_hub * np.sin(t)])
    hull = ConvexHull(np.column_stack([px, py]))
    v = list(hull.vertices)  # counter-clockwise for 2-D input
    if 0 not in v or (m - 1) not in v:
        raise DesignInfeasible(f"spool outline of joint '{joint}': the arc ends are not on the hull of the part")
    k = v.index(m - 1)
    v = v[k:] + v[:k]  # start at the phi_min end, then the closure, then the arc from index 0
    k0 = v.index(0)
    closure = [i for i in v[1:k0] if i >= m]
    if len(closure) != k0 - 1:
        raise DesignInfeasible(f"spool outline of joint '{joint}': the hub closure crosses the wrapped arc")
    idx = np.concatenate([np.arange(m), np.asarray(closure, dtype=int)])
    return px[idx], py[idx]


def synthesize_spool(
    phi: np.ndarray,
    tau: np.ndarray,
    spring: LinearSpring,
    *,
    joint: str,
    gear: float = 1.0,
    n_points: int = SPOOL_DEFAULT_N_PHI,
    r_min: float | None = None,
    r_max: float | None = None,
    q_unit: str = "rad",
) -> SpoolDesign:
    """Synthesise the spool outline realising the restoring torque tau(phi) with a linear spring.

    Parameters
    ----------
    phi : strictly increasing spool angles [rad] of the target samples (phi_min = phi[0]).
    tau : target restoring torque dE/dphi [Nm] at phi; must stay > 0 (the cable can only pull).
    spring : the linear spring, its preload at phi_min and the anchor distance (SI).
    joint : joint name used in error messages.
    gear : dphi/dq [-], only to report joint angles q = phi / gear in results and messages.
    n_points : number of uniform spool angles the outline is synthesised at.
    r_min : smallest allowed moment arm [m] (default: > 0).
    r_max : largest allowed outline radius [m] (always also < (1 - SPOOL_ANCHOR_CLEARANCE) d).
    q_unit : unit of the joint coordinate q in messages ("rad", or "m" for a prismatic joint, whose gear is in rad/m).

    Raises DesignInfeasible naming the joint and angle when the cable would go slack, the outline is
    not convex, wraps over itself or leaves the radius bounds.
    """
    if n_points < 3:
        raise ValueError(f"n_points must be >= 3, got {n_points}")
    if not np.isfinite(gear) or gear == 0.0:
        raise ValueError(f"gear must be finite and non-zero, got {gear}")
    spline = _profile(phi, tau)
    grid = np.linspace(float(spline.x[0]), float(spline.x[-1]), int(n_points))
    arc = _arc(spline, grid, spring, joint=joint, gear=gear, q_unit=q_unit)
    R = _check(arc, spring, joint=joint, gear=gear, r_min=r_min, r_max=r_max, q_unit=q_unit)
    r_hub = SPOOL_HUB_RADIUS_FRACTION * float(np.min(arc.r))
    ox, oy = _close_outline(arc.x, arc.y, r_hub, joint=joint)
    return SpoolDesign(
        joint=joint, spring=spring, gear=float(gear), phi=grid, q=grid / gear, tau=arc.tau, energy=arc.W,
        force=arc.F, elongation=arc.delta, moment_arm=arc.r, normal_angle=arc.theta, x=arc.x, y=arc.y,
        radius=R, curvature_radius=arc.rho, torque=arc.F * arc.r, outline_x=ox, outline_y=oy,
        clamp_index=int(grid.size - 1), hub_radius=r_hub,
    )


def spring_for_max_radius(
    phi: np.ndarray,
    tau: np.ndarray,
    d: float,
    r_target: float,
    *,
    joint: str,
    F_0: float | None = None,
    x_0: float | None = None,
    gear: float = 1.0,
    n_points: int = SPOOL_DEFAULT_N_PHI,
    q_unit: str = "rad",
) -> LinearSpring:
    """The linear spring whose spool outline for tau(phi) has the largest radius r_target [m].

    The stiffness k_s is chosen; give exactly one of
      F_0 : a fixed preload [N]. A stiffer spring raises F (S3) and shrinks r = tau/F (S4), but at
            phi_min the arm is tau(phi_min)/F_0 whatever k_s, so the reachable sizes are bounded below
            and very stiff springs make a cusp (S7);
      x_0 : a fixed pre-extension [m], F_0 = k_s x_0 (one spring type, more or less stiff). Then every
            arm shrinks like 1/k_s for stiff springs, so any size is reachable - this is how ref. [36]
            can make one profile's spool anywhere from 93 mm down to 19 mm.
    d is the anchor distance [m]. The outline checks run only when the spool is synthesised with the
    returned spring. Raises DesignInfeasible if no stiffness in the scanned range fits.
    """
    if (F_0 is None) == (x_0 is None):
        raise ValueError("give exactly one of the preload F_0 or the pre-extension x_0")
    if not (np.isfinite(r_target) and 0.0 < r_target < d):
        raise ValueError(f"target max radius must lie in (0, d = {d}) m, got {r_target}")
    if F_0 is not None and not F_0 > 0.0:
        raise ValueError(f"preload F_0 must be > 0 N to size a spool, got {F_0}")
    if x_0 is not None and not x_0 > 0.0:
        raise ValueError(f"pre-extension x_0 must be > 0 m to size a spool, got {x_0}")
    spline = _profile(phi, tau)
    grid = np.linspace(float(spline.x[0]), float(spline.x[-1]), int(n_points))
    W_end = float(spline.integrate(grid[0], grid[-1]))
    if not W_end > 0.0:
        raise DesignInfeasible(f"target torque of joint '{joint}' stores no energy over the range; cannot size the spool")
    if F_0 is not None:
        # stiffness at which the force grows by sqrt(2) over the range (2 k_s W_end = F_0^2 in (S3))
        k_ref = F_0 * F_0 / (2.0 * W_end)
    else:
        # stiffness whose preload alone gives the largest torque the arm r_target: k x_0 r = max tau
        k_ref = float(np.max(spline(grid))) / (r_target * x_0)

    def spring(log_k: float) -> LinearSpring:
        k = float(np.exp(log_k))
        return LinearSpring(k, F_0 if F_0 is not None else k * x_0, d)

    def excess(log_k: float) -> float | None:
        try:
            a = _arc(spline, grid, spring(log_k), joint=joint, gear=gear, with_curvature=False, q_unit=q_unit)
        except _ArmReachesAnchor:
            return d - r_target  # too soft: larger than any admissible spool
        except _Cusp:
            return None  # this stiffness gives no outline at all
        return float(np.max(np.hypot(a.x, a.y))) - r_target

    log_k = np.log(k_ref) + np.linspace(np.log(SPOOL_STIFFNESS_SCAN_LO), np.log(SPOOL_STIFFNESS_SCAN_HI),
                                        SPOOL_STIFFNESS_SCAN_N)
    values = [excess(v) for v in log_k]
    for i in range(len(values) - 1):
        a, b = values[i], values[i + 1]
        if a is not None and b is not None and a > 0.0 >= b:
            def f(v: float) -> float:
                e = excess(v)
                return -r_target if e is None else e  # a cusp only appears on the stiff side

            root = brentq(f, log_k[i], log_k[i + 1], rtol=SPOOL_STIFFNESS_RTOL, maxiter=SPOOL_STIFFNESS_MAXITER)
            return spring(root)
    held = f"F_0 = {F_0:.6g} N" if F_0 is not None else f"x_0 = {x_0:.6g} m"
    if values[0] is not None and values[0] <= 0.0:
        raise DesignInfeasible(
            f"spool of joint '{joint}' is already smaller than {r_target:.6g} m with the softest scanned "
            f"spring k_s = {np.exp(log_k[0]):.3g} N/m at {held}"
        )
    reached = min((v for v in values if v is not None), default=None)
    floor = f"; the arm at phi_min is tau/F_0 = {float(spline(grid[0])) / F_0:.6g} m whatever k_s" if F_0 else ""
    raise DesignInfeasible(
        f"no spring stiffness gives joint '{joint}' a spool of max radius {r_target:.6g} m at {held} "
        f"(smallest reached {'none' if reached is None else f'{reached + r_target:.6g} m'}{floor})"
    )
