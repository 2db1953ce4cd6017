"""The part's plane profiles: groove bottom and flange rim as offsets of the pitch curve, bore, anchor, cam (24)."""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms.closed_form import CamParams
from pnsa_cli.spool.part import (
    Bore,
    SpoolPart,
    anchor,
    anchor_outline,
    bore_outline,
    cam_outline,
    flange_outline,
    groove_bottom,
)
from pnsa_cli.spool.synthesis import LinearSpring, synthesize_spool


def polyline_distance(P, x, y, closed=True):
    """Distance from each point P (n, 2) to a polyline through (x, y), brute force."""
    A = np.column_stack([x, y])
    B = np.roll(A, -1, axis=0) if closed else A[1:]
    A = A if closed else A[:-1]
    E = B - A
    t = np.clip(np.einsum("nmk,mk->nm", P[:, None, :] - A[None], E) / np.sum(E * E, axis=1), 0.0, 1.0)
    return np.min(np.linalg.norm(P[:, None, :] - (A[None] + t[..., None] * E[None]), axis=2), axis=1)


def test_defaults_follow_the_cable_diameter():
    p = SpoolPart(cable_diameter=2e-3, bore=Bore(6e-3))
    assert (p.groove_width, p.flange_height, p.flange_thickness) == pytest.approx((2.5e-3, 4e-3, 3e-3), rel=1e-15)
    assert (p.anchor_hole_diameter, p.anchor_pocket_diameter, p.anchor_depth) == pytest.approx((2.2e-3, 5e-3, 6.5e-3), rel=1e-15)
    assert p.width == pytest.approx(8.5e-3) and p.groove_mid_z == pytest.approx(4.25e-3)
    assert (Bore(8e-3).depth, Bore(8e-3, key="keyway").depth, Bore(8e-3, key="keyway").width) == pytest.approx((8e-4, 1e-3, 2e-3))


@pytest.mark.parametrize("kwargs, fragment", [
    ({"groove_width": 1e-3}, "groove_width"),
    ({"flange_height": 0.9e-3}, "flange_height"),
    ({"anchor_hole_diameter": 2e-3}, "anchor_hole_diameter"),
    ({"anchor_pocket_diameter": 1.05e-3}, "anchor_pocket_diameter"),
    ({"anchor_depth": 1e-3}, "anchor_depth"),
    ({"flange_thickness": -1.0}, "flange_thickness"),
])  # fmt: skip
def test_impossible_parts_are_refused_naming_the_field(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        SpoolPart(cable_diameter=1e-3, bore=Bore(3e-3), **kwargs)
    with pytest.raises(ValueError, match="key"):
        Bore(3e-3, key="spline")


def test_groove_bottom_is_the_pitch_curve_offset_by_the_cable_radius(made_pair, made_part):
    s, a = made_pair.spool1, made_part.cable_radius
    g = groove_bottom(s, a)
    P = np.column_stack([g.x, g.y])
    # Every groove point lies a cable radius from the pitch curve (the synthesised polygon): exactly
    # at its own pitch point, and the polygon's chords sag inside the curve by h^2 / (8 rho) =
    # (0.098 mm)^2 / (8 * 13.7 mm) = 9e-8 m at most, so 1e-7 m bounds the difference.
    d = polyline_distance(P, s.outline_x, s.outline_y)
    assert np.max(np.abs(d - a)) < 1e-7
    # the smooth run: n_arc points, every one a cable radius inside along the cable line's normal
    assert g.n_arc > 0.9 * s.phi.size
    # the groove bottom stays convex and counter-clockwise (its signed area is positive)
    area = 0.5 * np.sum(g.x * np.roll(g.y, -1) - np.roll(g.x, -1) * g.y)
    assert area > 0


def test_flange_rim_is_flange_height_above_the_groove_bottom(made_pair, made_part):
    s = made_pair.spool1
    f = flange_outline(s, made_part)
    g = groove_bottom(s, made_part.cable_radius)
    # on the arc the rim is the groove bottom moved by flange_height along the same normals (the chord
    # sag of the groove polygon, 1e-7 m, bounds the difference). Within a few points of the two corners
    # the groove's arc was trimmed (its corner moved along the arc) and the rim is farther: skip 10.
    # At the closure's corners the rim is a miter, farther still: no rim point is nearer.
    d = polyline_distance(np.column_stack([f.x[10:f.n_arc - 10], f.y[10:f.n_arc - 10]]), g.x, g.y)
    assert np.max(np.abs(d - made_part.flange_height)) < 1e-7
    assert np.min(polyline_distance(np.column_stack([f.x, f.y]), g.x, g.y)) > made_part.flange_height - 1e-7


def test_a_cable_thicker_than_the_curvature_radius_folds_the_groove():
    # a circle of 3 mm radius (constant force, constant torque): a 4 mm cable radius cannot be offset inward
    s = synthesize_spool(np.array([0.0, 2.0]), np.array([0.3, 0.3]), LinearSpring(0.0, 100.0, 0.1), joint="knee")
    assert groove_bottom(s, 1e-3).x.size > 10
    with pytest.raises(NumericsError, match="knee"):
        groove_bottom(s, 4e-3)


@pytest.mark.parametrize("key", ["none", "flat", "keyway"])
def test_bore_outline_closed_forms(key):
    b = Bore(4e-3, key=key, angle=0.7)
    x, y = bore_outline(b)
    c, s = np.cos(-0.7), np.sin(-0.7)
    u, v = c * x - s * y, s * x + c * y  # back into the key's own frame
    r = np.hypot(u, v)
    assert np.max(r) == pytest.approx(2e-3 if key != "keyway" else np.hypot(2.5e-3, 0.5e-3), rel=1e-12)
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    R, t, w = 2e-3, b.depth, b.width
    half = np.arccos((R - t) / R)
    exact = {
        "none": np.pi * R * R,
        "flat": np.pi * R * R - (R * R * half - (R - t) * R * np.sin(half)),  # circle minus the circular segment
        "keyway": np.pi * R * R + w * (R + t) - (R * R * np.arcsin(w / (2 * R)) + 0.5 * w * np.sqrt(R * R - w * w / 4)),
    }[key]
    # the polygon's chords of 256 points lose (2 pi / 256)^2 / 6 = 1e-4 of the circle's area at most
    assert area == pytest.approx(exact, rel=2e-4)
    if key == "flat":
        assert np.max(u) == pytest.approx(R - t, rel=1e-12)


def test_anchor_pocket_sits_inside_the_groove_bottom_on_the_corner_bisector(made_pair, made_part):
    s = made_pair.spool1
    a = anchor(s, made_part)
    assert np.hypot(*(a.clamp - np.array([s.x[0], s.y[0]]))) == 0.0  # the clamp is the phi_min contact point
    assert np.linalg.norm(a.direction) == pytest.approx(1.0, rel=1e-15)
    # the mouth is on the groove bottom's line at the clamp (x . n = r - a), the pocket anchor_depth beyond it
    n = np.array([np.cos(s.normal_angle[0]), np.sin(s.normal_angle[0])])
    assert a.mouth @ n == pytest.approx(s.moment_arm[0] - made_part.cable_radius, rel=1e-12)
    assert np.linalg.norm(a.pocket - a.mouth) == pytest.approx(made_part.anchor_depth, rel=1e-12)
    px, py = anchor_outline(s, made_part)
    g = groove_bottom(s, made_part.cable_radius)
    d = polyline_distance(np.column_stack([px, py]), g.x, g.y)
    assert np.min(d) > 1e-3  # the shoulder: about one cable diameter (1.3 mm here)


def test_cam_outline_is_the_circle_of_24():
    # (24): a circle of radius R centred 5R/8 from the axis
    cam = CamParams(R=0.02, r=0.005, k_c=1e4)
    x, y = cam_outline(cam)
    assert np.max(np.abs(np.hypot(x - 0.0125, y) - 0.02)) < 1e-15
    assert np.max(np.hypot(x, y)) == pytest.approx(13 / 8 * 0.02, rel=1e-15)
    assert np.min(np.hypot(x, y)) == pytest.approx(3 / 8 * 0.02, rel=1e-12)
