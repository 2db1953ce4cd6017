"""The cut part around a synthesised spool: cable groove, flanges, keyed bore and cable anchor, as 2-D profiles.

Schmit & Okada 2012, Section 6 realise each nonlinear spring with a noncircular spool; the synthesis
(``synthesis.py``) gives the *pitch curve*, the path of the cable's centreline, whose tangent lines carry
the moment arm r (S4). A real cable has a diameter d_c, so the part is cut to the groove bottom, the
pitch curve offset inward by the cable radius a = d_c / 2 along its normal, and flanges either side
keep the cable in the groove. This module holds the part's parameters and the plane profiles that both
the solid (``solid.py``, build123d) and the machinist's checks (``manufacture.py``, numpy) use, so the
two judge and cut the same geometry. Everything is in SI metres and radians, in the spool body frame
of ``SpoolDesign`` (rotation axis O at the origin, z along the axis).

The PNSA's cam plate (Braun 2018, (24)) has its profile here too: a circle of radius R whose centre
sits 5R/8 from the rotation axis (``pnsa_cli.mechanisms.cam``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from pnsa_cli.errors import DesignInfeasible
from pnsa_cli.mechanisms.cam import cam_offset, cam_profile
from pnsa_cli.mechanisms.closed_form import CamParams
from pnsa_cli.spool.synthesis import SpoolDesign
from pnsa_cli.tolerances import PART_BORE_N_POINTS, PART_CAM_N_POINTS

KEYS = ("flat", "keyway", "none")


def _positive(obj, names: tuple[str, ...]) -> None:
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and np.isfinite(v) and v > 0.0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite length > 0 m, got {v!r}")


def _fill(obj, defaults: dict[str, float]) -> None:
    # a frozen dataclass fills its derived defaults once, so every later reader sees plain floats
    for name, value in defaults.items():
        if getattr(obj, name) is None:
            object.__setattr__(obj, name, float(value))


@dataclass(frozen=True)
class Bore:
    """The shaft bore and what transmits the torque: a D-flat, a keyway or nothing (a press fit, a pin).

    Parameters
    ----------
    diameter : bore diameter [m], the shaft's.
    key : "flat" (the hole is a D: the shaft's flat leaves material at distance diameter/2 - depth from
        the axis), "keyway" (a rectangular slot of ``width`` cut from the bore out to diameter/2 + depth,
        DIN 6885 style), or "none".
    depth : flat: depth of the flat below the bore circle [m] (default 0.1 diameter, e.g. a 5 mm
        D-shaft with 4.5 mm across the flat); keyway: slot depth beyond the bore circle [m] (default
        0.125 diameter, the hub depth t2 of a DIN 6885 key, 1 mm on an 8 mm shaft).
    width : keyway width [m] (default 0.25 diameter, a 2 mm key on an 8 mm shaft); unused otherwise.
    angle : body-frame direction [rad] of the flat's normal or the keyway's centre line; the shaft's
        flat or key must point there when the spool angle phi is 0.
    """

    diameter: float
    key: str = "flat"
    depth: float | None = None
    width: float | None = None
    angle: float = 0.0

    def __post_init__(self) -> None:
        if self.key not in KEYS:
            raise ValueError(f"Bore.key must be one of {', '.join(KEYS)}, got {self.key!r}")
        _fill(self, {"depth": (0.125 if self.key == "keyway" else 0.1) * self.diameter, "width": 0.25 * self.diameter})
        _positive(self, ("diameter", "depth", "width"))
        if not np.isfinite(self.angle):
            raise ValueError(f"Bore.angle must be finite, got {self.angle!r}")
        if self.key == "flat" and self.depth >= self.diameter:
            raise ValueError(f"Bore.depth of the flat ({self.depth} m) must be less than the bore diameter {self.diameter} m")
        if self.key == "keyway" and self.width >= self.diameter:
            raise ValueError(f"Bore.width of the keyway ({self.width} m) must be less than the bore diameter {self.diameter} m")

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter


@dataclass(frozen=True)
class SpoolPart:
    """Manufacturing parameters of one spool; lengths in metres, defaults derived from the cable.

    Along the axis (z from 0): flange, groove, flange. The groove's flat bottom is the pitch curve
    offset inward by the cable radius, so the cable's centreline runs on the synthesised curve.

    Parameters
    ----------
    cable_diameter : d_c [m].
    bore : the shaft bore (``Bore``).
    groove_width : axial width of the groove [m], default 1.25 d_c: the single wrap (S10) lies flat
        in it with a quarter diameter of play.
    flange_height : radial height of the flanges above the groove bottom [m], default 2 d_c (one cable
        diameter of rim above the cable).
    flange_thickness : axial thickness of each flange [m], default 1.5 d_c.
    anchor_hole_diameter : the cable passage from the groove bottom at the clamp into the anchor pocket
        [m], default 1.1 d_c; it must be narrower than the groove.
    anchor_pocket_diameter : the axial pocket, drilled from the first flange's outer face to just past
        the groove's mid-plane, that holds the cable's crimped end stop (ferrule or ball) [m], default
        2.5 d_c.
    anchor_depth : distance from the groove bottom, along the passage (``anchor``), to the pocket's
        axis [m], default anchor_pocket_diameter / 2 + 2 d_c: the shoulder between the groove and the
        pocket, which takes the stop's pull, is then about one cable diameter even where the clamp sits
        on a sharp corner of the outline (``wall_thickness`` measures it).
    """

    cable_diameter: float
    bore: Bore
    groove_width: float | None = None
    flange_height: float | None = None
    flange_thickness: float | None = None
    anchor_hole_diameter: float | None = None
    anchor_pocket_diameter: float | None = None
    anchor_depth: float | None = None

    def __post_init__(self) -> None:
        _positive(self, ("cable_diameter",))
        if not isinstance(self.bore, Bore):
            raise ValueError(f"SpoolPart.bore must be a Bore, got {type(self.bore).__name__}")
        d = float(self.cable_diameter)
        _fill(self, {"groove_width": 1.25 * d, "flange_height": 2.0 * d, "flange_thickness": 1.5 * d,
                     "anchor_hole_diameter": 1.1 * d, "anchor_pocket_diameter": 2.5 * d})
        _fill(self, {"anchor_depth": 0.5 * self.anchor_pocket_diameter + 2.0 * d})
        _positive(self, tuple(f.name for f in fields(self) if f.name != "bore"))
        if self.groove_width <= d:
            raise ValueError(f"SpoolPart.groove_width {self.groove_width} m must exceed the cable diameter {d} m")
        if self.flange_height <= d:
            raise ValueError(f"SpoolPart.flange_height {self.flange_height} m must exceed the cable diameter {d} m "
                             "(the flanges must hold the cable in the groove)")
        if not d <= self.anchor_hole_diameter < self.groove_width:
            raise ValueError(f"SpoolPart.anchor_hole_diameter {self.anchor_hole_diameter} m must pass the cable "
                             f"({d} m) and stay narrower than the groove ({self.groove_width} m)")
        if self.anchor_pocket_diameter <= self.anchor_hole_diameter:
            raise ValueError(f"SpoolPart.anchor_pocket_diameter {self.anchor_pocket_diameter} m must exceed the "
                             f"passage {self.anchor_hole_diameter} m, or the cable's end stop pulls through")
        if self.anchor_depth <= 0.5 * self.anchor_pocket_diameter:
            raise ValueError(f"SpoolPart.anchor_depth {self.anchor_depth} m must exceed the pocket radius "
                             f"{0.5 * self.anchor_pocket_diameter} m, or the pocket opens into the groove")

    @property
    def cable_radius(self) -> float:
        """a = d_c / 2 [m], the offset from the pitch curve to the groove bottom."""
        return 0.5 * self.cable_diameter

    @property
    def width(self) -> float:
        """Axial length of the spool [m]: two flanges and the groove."""
        return 2.0 * self.flange_thickness + self.groove_width

    @property
    def groove_mid_z(self) -> float:
        """Axial position of the groove's mid-plane [m], where the cable's centreline runs."""
        return self.flange_thickness + 0.5 * self.groove_width


@dataclass(frozen=True)
class Profile:
    """A closed counter-clockwise polygon [m] (first point not repeated) around the axis O.

    Its first ``n_arc`` vertices lie on one smooth curve (the offset of the wrapped arc, from the corner
    where it meets the hub closure to the other corner): a solid interpolates them with a spline. The
    other vertices are the straight hub closure's corners.
    """

    x: np.ndarray
    y: np.ndarray
    n_arc: int


def _support_lines(spool: SpoolDesign) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The outline's support lines n . x <= c in boundary order: (normals (K, 2), c (K,), arc index or -1).

    The wrapped arc contributes its cable lines (S6), x . n(theta) = r: the synthesised curve is their
    envelope (S8), so each is the tangent at its contact point. They come in outline order (phi_max
    first), then the edges of the hub closure from the clamp back to the phi_max contact.
    """
    x, y = np.asarray(spool.outline_x, float), np.asarray(spool.outline_y, float)
    m, N = spool.phi.size, x.size
    theta = np.asarray(spool.normal_angle, float)[::-1]  # outline vertex k < m is phi index m - 1 - k
    arc_n = np.column_stack([np.cos(theta), np.sin(theta)])
    arc_c = np.asarray(spool.moment_arm, float)[::-1]
    k = np.arange(m - 1, N)  # closure edges k -> k + 1 (mod N)
    ex, ey = x[(k + 1) % N] - x[k], y[(k + 1) % N] - y[k]
    length = np.hypot(ex, ey)
    edge_n = np.column_stack([ey / length, -ex / length])
    edge_c = edge_n[:, 0] * x[k] + edge_n[:, 1] * y[k]
    normals = np.concatenate([arc_n, edge_n])
    c = np.concatenate([arc_c, edge_c])
    arc = np.concatenate([np.arange(m), np.full(k.size, -1)])
    return normals, c, arc


def _meet(n1, c1, n2, c2) -> np.ndarray:
    det = n1[0] * n2[1] - n1[1] * n2[0]
    return np.array([(c1 * n2[1] - c2 * n1[1]) / det, (n1[0] * c2 - n2[0] * c1) / det])


def _outside(p: np.ndarray, n: np.ndarray, c: float, scale: float) -> bool:
    return float(n @ p) - c > 1e-12 * scale


def _offset_profile(spool: SpoolDesign, s: float, what: str) -> Profile:
    """The outline offset by s [m] along its outward normal (s < 0: inward), as a Profile.

    The offset region of a convex part is the intersection of its support half-planes n . x <= c + s;
    inward, lines whose stretch of boundary is shorter than the offset drop out (a corner swallows the
    first arc points next to it), so the surviving lines are found by the half-plane intersection of
    lines sorted by angle (a deque, O(K)). Where two consecutive cable lines survive, the vertex is the
    exact offset point P - |s| n(theta) of the smooth curve (S8); elsewhere it is the corner where two
    surviving lines meet. Raises NumericsError when the offset leaves nothing around the axis or folds
    the wrapped arc (|s| beyond its radius of curvature).
    """
    normals, c, arc = _support_lines(spool)
    c = c + s
    scale = float(np.max(np.hypot(spool.outline_x, spool.outline_y)))
    if np.min(c) <= 0.0:
        i = int(np.argmin(c))
        raise DesignInfeasible(f"{what} of joint '{spool.joint}' does not enclose the axis: the offset of {abs(s) * 1e3:.3g} mm "
                            f"crosses it at support line {i} of the outline")
    dq: list[int] = []
    for i in range(c.size):
        while len(dq) >= 2 and _outside(_meet(normals[dq[-1]], c[dq[-1]], normals[dq[-2]], c[dq[-2]]), normals[i], c[i], scale):
            dq.pop()
        while len(dq) >= 2 and _outside(_meet(normals[dq[0]], c[dq[0]], normals[dq[1]], c[dq[1]]), normals[i], c[i], scale):
            dq.pop(0)
        dq.append(i)
    while len(dq) >= 3 and _outside(_meet(normals[dq[-1]], c[dq[-1]], normals[dq[-2]], c[dq[-2]]), normals[dq[0]], c[dq[0]], scale):
        dq.pop()
    while len(dq) >= 3 and _outside(_meet(normals[dq[0]], c[dq[0]], normals[dq[1]], c[dq[1]]), normals[dq[-1]], c[dq[-1]], scale):
        dq.pop(0)
    L = len(dq)
    # junction j joins line dq[j-1] to dq[j]; smooth where both are consecutive cable lines
    smooth = [arc[dq[j - 1]] >= 0 and arc[dq[j]] == arc[dq[j - 1]] + 1 for j in range(L)]
    corners = [j for j in range(L) if not smooth[j]]
    arc_lines = [j for j in range(L) if arc[dq[j]] >= 0]
    if len(corners) < 2 or not arc_lines:
        raise DesignInfeasible(f"{what} of joint '{spool.joint}': the offset of {abs(s) * 1e3:.3g} mm leaves no wrapped arc")
    # the arc run starts at the corner before the first surviving cable line of the run (closure -> arc)
    first = next(j for j in corners if arc[dq[j]] >= 0 and arc[dq[j - 1]] < 0) if any(
        arc[dq[j]] >= 0 and arc[dq[j - 1]] < 0 for j in corners) else corners[0]
    order = [(first + t) % L for t in range(L)]
    P, n_arc, in_arc = [], 0, True
    theta_x, theta_y = spool.x[::-1], spool.y[::-1]  # outline order
    for t, j in enumerate(order):
        line = dq[j]
        if not smooth[j]:
            prev = dq[j - 1]
            P.append(_meet(normals[prev], c[prev], normals[line], c[line]))
            if t > 0 and in_arc:
                in_arc = False
                n_arc = len(P)
                if arc[line] >= 0:
                    raise DesignInfeasible(
                        f"{what} of joint '{spool.joint}' folds the wrapped arc near ({P[-1][0]:.6g}, {P[-1][1]:.6g}) m: "
                        f"the offset of {abs(s) * 1e3:.3g} mm exceeds its radius of curvature there"
                    )
        nxt = (j + 1) % L
        if arc[line] >= 0 and smooth[j] and smooth[nxt]:
            k = int(arc[line])
            P.append(np.array([theta_x[k], theta_y[k]]) + s * normals[line])
    if in_arc:
        n_arc = len(P)
    P = np.asarray(P)
    return Profile(x=P[:, 0], y=P[:, 1], n_arc=int(n_arc))


def groove_bottom(spool: SpoolDesign, cable_radius: float) -> Profile:
    """The groove bottom [m]: the spool's closed outline offset inward by the cable radius a.

    On the wrapped arc each pitch point (S8) moves by -a n(theta) along its cable line's normal (S6),
    the exact offset of the smooth curve: the cable's centreline then runs on the synthesised curve
    and keeps the moment arm r (S4). Next to the hub closure's corners the first arc points drop out
    (the corner moves along the arc as it is offset inward) and the closure is offset as a polygon.
    Raises NumericsError where a exceeds the arc's radius of curvature (the offset would fold).
    """
    if not (np.isfinite(cable_radius) and cable_radius > 0.0):
        raise ValueError(f"cable radius must be > 0 m, got {cable_radius}")
    return _offset_profile(spool, -float(cable_radius), "groove bottom")


def flange_outline(spool: SpoolDesign, part: SpoolPart) -> Profile:
    """The flanges' rim [m]: the groove bottom offset outward by ``part.flange_height``.

    That is the outline offset outward by flange_height - a: along n(theta) on the arc, the miter of
    the closure's edges at its corners (an outward offset of a convex polygon loses no line).
    """
    return _offset_profile(spool, part.flange_height - part.cable_radius, "flange rim")


def bore_outline(bore: Bore, n: int = PART_BORE_N_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The bore's hole [m] in the body frame as a closed counter-clockwise polygon (first point not repeated).

    A circle of radius diameter/2 about O, with the flat (a chord at distance radius - depth in the
    direction ``angle``: the hole is the D the shaft fits) or the keyway (a slot of ``width`` out to
    radius + depth along ``angle``). The solid cuts the same shape with exact circles and lines.
    """
    rb = bore.radius
    if bore.key == "none":
        t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        u, v = rb * np.cos(t), rb * np.sin(t)
    elif bore.key == "flat":
        c = rb - bore.depth
        half = np.arccos(c / rb)  # the chord's half angle seen from O
        t = np.linspace(half, 2.0 * np.pi - half, n)
        u, v = rb * np.cos(t), rb * np.sin(t)  # the arc, then the chord closes it back to the first point
    else:
        w = 0.5 * bore.width
        half = np.arcsin(w / rb)
        t = np.linspace(half, 2.0 * np.pi - half, n)
        x_top = rb + bore.depth
        u = np.concatenate([rb * np.cos(t), [x_top, x_top]])
        v = np.concatenate([rb * np.sin(t), [-w, w]])
    c, s = np.cos(bore.angle), np.sin(bore.angle)
    return c * u - s * v, s * u + c * v


@dataclass(frozen=True)
class Anchor:
    """Where the cable ends, at the clamp (the phi_min contact point, ``SpoolDesign.clamp_index``).

    clamp [m]: the pitch point; mouth [m]: where the passage's axis crosses the groove bottom's line
    there; direction: the unit vector the passage is drilled along, into the part; pocket [m]: the pocket's axis in the body frame;
    passage_radius, pocket_radius [m].
    """

    clamp: np.ndarray
    mouth: np.ndarray
    direction: np.ndarray
    pocket: np.ndarray
    passage_radius: float
    pocket_radius: float


def anchor(spool: SpoolDesign, part: SpoolPart) -> Anchor:
    """The cable anchor at the end of the wrap: a passage from the clamp into an axial pocket.

    The clamp is the contact point at phi_min: there the spring carries its preload F_0 and the whole
    arc up to the contact point at phi_max winds onto the spool from it (``synthesis``). The outline
    has a corner there, where the wrapped arc meets the straight hub closure, so the passage runs
    along the corner's inward bisector (between the cable line's normal (S6) and the closure edge's),
    the direction that keeps the pocket farthest from both faces; where the closure continues the arc
    smoothly that is the arc's inward normal. The cable turns into it by less than a right angle.
    """
    normals, _, _ = _support_lines(spool)
    m = spool.phi.size
    bisector = normals[m - 1] + normals[m]  # the clamp's cable line and the closure edge leaving it
    u = -bisector / np.linalg.norm(bisector)
    th = float(spool.normal_angle[0])
    n = np.array([np.cos(th), np.sin(th)])
    clamp = np.array([float(spool.x[0]), float(spool.y[0])])
    mouth = clamp + (part.cable_radius / float(-(u @ n))) * u  # the axis crosses the groove bottom's line n . x = r - a
    return Anchor(clamp=clamp, mouth=mouth, direction=u, pocket=mouth + part.anchor_depth * u,
                  passage_radius=0.5 * part.anchor_hole_diameter, pocket_radius=0.5 * part.anchor_pocket_diameter)


def anchor_outline(spool: SpoolDesign, part: SpoolPart, n: int = PART_BORE_N_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The pocket's circle [m] in the groove's mid-plane (closed counter-clockwise polygon), for wall checks."""
    a = anchor(spool, part)
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return a.pocket[0] + a.pocket_radius * np.cos(t), a.pocket[1] + a.pocket_radius * np.sin(t)


def cam_outline(cam: CamParams, n: int = PART_CAM_N_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The cam plate's rim [m] at q = 0 from the polar equation (24): rho(theta) for n uniform theta.

    Braun 2018, (24): rho = R/8 [5 cos theta + sqrt(64 - 25 sin^2 theta)], a circle of radius R centred
    5R/8 from the axis (``cam_offset``); counter-clockwise, first point not repeated.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rho = cam_profile(t, 0.0, cam)
    return rho * np.cos(t), rho * np.sin(t)


def cam_centre(cam: CamParams) -> tuple[float, float]:
    """Body-frame centre [m] of the cam circle at q = 0: (5R/8, 0), (24)."""
    return cam_offset(cam), 0.0
