"""The spool, pair and cam solids: STEP read back and cut at the groove's mid-plane against the synthesis,
STL watertight with the B-rep's volume, the pair's mounting convention, the cam against (24).

build123d (and so OpenCascade) is imported inside the fixtures, not at the top: both xdist workers
collect every test module, and only the worker that runs these should pay its ~3.7 s import. That
import alone is over the fast tier's ~3 s per test, so the whole module is in the slow tier (`make
test` runs it; `make test-fast` keeps the numpy profiles and checks of test_part and test_manufacture).
"""

from __future__ import annotations

import importlib
import io

import numpy as np
import pytest

from pnsa_cli.mechanisms.cam import cam_profile
from pnsa_cli.mechanisms.closed_form import CamParams
from pnsa_cli.spool.part import Bore, anchor, groove_bottom

pytestmark = pytest.mark.slow  # the module docstring says why

# Issue 26's tolerance between the cut part and the synthesis: a twentieth of a millimetre, what a
# good FDM print or a finishing pass holds. The solid itself is far closer (see the measured values).
SECTION_TOL = 5e-5
STL_TOL = 1e-5  # linear deflection of the STL [m]: 0.01 mm, below a printer's resolution


@pytest.fixture(scope="module")
def solid():
    return importlib.import_module("pnsa_cli.spool.solid")


@pytest.fixture(scope="module")
def spool1_solid(solid, made_pair, made_part):
    return solid.spool_solid(made_pair.spool1, made_part)


@pytest.fixture(scope="module")
def reread(solid, spool1_solid, tmp_path_factory):
    """The STEP bytes written to a file of the test's own and imported again (build123d reads paths only)."""
    from build123d import import_step

    path = tmp_path_factory.mktemp("step") / "spool1.step"
    path.write_bytes(solid.step_bytes(spool1_solid))
    return import_step(path)


def section_points(shape, z_mm: float, n: int = 4000):
    """Points [m] along the outer boundary of the shape's section by the plane z = z_mm (mm), and the
    section's face (one face expected)."""
    from build123d import Plane, section

    faces = section(shape, Plane.XY.offset(z_mm)).faces()
    assert len(faces) == 1, f"the section has {len(faces)} faces"
    wire = faces[0].outer_wire()
    pts = np.array([tuple(v) for v in wire.positions(np.linspace(0.0, 1.0, n, endpoint=False))])
    assert np.max(np.abs(pts[:, 2] - z_mm)) < 1e-9
    return pts[:, :2] / 1000.0, faces[0]


def distance_to_polygon(P, x, y):
    A = np.column_stack([x, y])
    E = np.roll(A, -1, axis=0) - A
    t = np.clip(np.einsum("nmk,mk->nm", P[:, None, :] - A[None], E) / np.sum(E * E, axis=1), 0.0, 1.0)
    return np.min(np.linalg.norm(P[:, None, :] - (A[None] + t[..., None] * E[None]), axis=2), axis=1)


def away_from_anchor(P, spool, part):
    """Points not within the anchor passage and pocket (the cable's way out of the groove)."""
    a = anchor(spool, part)
    e = a.pocket - a.clamp
    t = np.clip((P - a.clamp) @ e / (e @ e), 0.0, 1.0)
    d = np.linalg.norm(P - (a.clamp + t[:, None] * e), axis=1)
    return d > a.pocket_radius + 2e-4


def polar_radius_at(angles, x, y):
    """Where the ray from O at each polar angle leaves a closed polygon around O [m] (exact on its edges)."""
    A = np.column_stack([x, y])
    E = np.roll(A, -1, axis=0) - A
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    # O + t d = A + s E: t = (A x E) / (d x E), s = (A x d) / (d x E)
    den = d[:, None, 0] * E[None, :, 1] - d[:, None, 1] * E[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (A[None, :, 0] * E[None, :, 1] - A[None, :, 1] * E[None, :, 0]) / den
        u = (A[None, :, 0] * d[:, None, 1] - A[None, :, 1] * d[:, None, 0]) / den
    hit = (u >= -1e-12) & (u <= 1 + 1e-12) & (t > 0)
    return np.min(np.where(hit, t, np.inf), axis=1)


def test_step_section_is_the_pitch_curve_offset_by_the_cable_radius(reread, made_pair, made_part):
    s, a = made_pair.spool1, made_part.cable_radius
    P, face = section_points(reread, made_part.groove_mid_z * 1000.0)
    P = P[away_from_anchor(P, s, made_part)]
    assert P.shape[0] > 3400  # the anchor's passage and pocket take 13 % of the boundary
    # The cable's centreline: every point of the groove bottom lies one cable radius from the
    # synthesised pitch curve (its polygon). Measured 9.6e-8 m: the spline's 1e-7 m tolerance and
    # the polygon's 9e-8 m chord sag; issue 26's bound is 0.05 mm.
    d = distance_to_polygon(P, s.outline_x, s.outline_y)
    assert np.max(np.abs(d - a)) < SECTION_TOL
    assert np.max(np.abs(d - a)) < 1e-6
    # Polar radius at 3400+ angles against the synthesis' groove bottom (pitch points moved by -a
    # n(theta), part.groove_bottom), same bounds (measured 9.6e-8 m).
    beta = np.arctan2(P[:, 1], P[:, 0])
    g = groove_bottom(s, a)
    err = np.abs(np.hypot(P[:, 0], P[:, 1]) - polar_radius_at(beta, g.x, g.y))
    assert np.max(err) < SECTION_TOL
    # The bore is the section's one hole, of the D-flat's area (circle minus its 0.3 mm segment)
    R, t = made_part.bore.radius, made_part.bore.depth
    half = np.arccos((R - t) / R)
    bore_area = np.pi * R * R - (R * R * half - (R - t) * R * np.sin(half))
    assert len(face.inner_wires()) == 1
    hole = face.inner_wires()[0]
    from build123d import Face

    assert Face(hole).area / 1e6 == pytest.approx(bore_area, rel=1e-9)


def test_the_radial_reading_of_pitch_radius_minus_cable_radius(solid, made_pair, made_part):
    # Read literally, "polar radius = pitch radius - cable radius at the same polar angle" holds only
    # where the curve's normal is radial: the groove bottom sits a along the normal n(theta), which on
    # spool 1 leans up to 34 degrees from the radius (S8: x = r n + p_theta t), so the radial gap there
    # is up to a (sec 34 deg - 1) = 0.1 mm (measured 0.111 mm). Spool 2 (constant torque) leans 2.8
    # degrees at most, a (sec - 1) = 0.6 um: there the literal reading holds to 0.05 mm (measured 0.6 um).
    s = made_pair.spool2
    shape = solid.spool_solid(s, made_part)
    P, _ = section_points(shape, made_part.groove_mid_z * 1000.0, n=2000)
    P = P[away_from_anchor(P, s, made_part)]
    beta = np.arctan2(P[:, 1], P[:, 0])
    # only the angles the wrapped arc covers (the hub closure has no pitch radius)
    arc_ang = np.arctan2(s.y, s.x)
    lo, hi = np.min(np.unwrap(arc_ang)), np.max(np.unwrap(arc_ang))
    # and 0.1 rad clear of its ends: there the groove's corner, moved along the arc by the offset, ends it
    m = (beta - lo) % (2 * np.pi)
    inside = (m > 0.1) & (m < (hi - lo) - 0.1)
    R_pitch = polar_radius_at(beta[inside], s.x, s.y)
    err = np.abs(np.hypot(P[inside, 0], P[inside, 1]) - (R_pitch - made_part.cable_radius))
    assert inside.sum() > 500
    assert np.max(err) < SECTION_TOL


def test_step_round_trip_keeps_the_solid(reread, spool1_solid):
    assert len(reread.solids()) == 1 and reread.is_valid
    # STEP stores the B-spline poles and planes to 15+ digits: the volume survives to ~1e-12
    assert reread.volume == pytest.approx(spool1_solid.volume, rel=1e-9)


def test_stl_is_watertight_with_the_b_rep_volume(solid, spool1_solid):
    import trimesh  # the test extra; never part of the package
    data = solid.stl_bytes(spool1_solid, STL_TOL)
    mesh = trimesh.load(io.BytesIO(data), file_type="stl")
    assert mesh.is_watertight and mesh.is_winding_consistent
    # Every mesh point is within the deflection of the surface, so the volumes differ by at most the
    # surface area times it (mm: the STL's unit).
    V, A = spool1_solid.volume, spool1_solid.area
    assert abs(mesh.volume - V) <= A * STL_TOL * 1000.0
    # the numpy mesh the preview draws: the same closed surface, in metres, outward faces
    m = solid.tessellate(spool1_solid, STL_TOL)
    assert m.volume * 1e9 == pytest.approx(mesh.volume, rel=1e-6)
    assert abs(m.volume * 1e9 - V) <= A * STL_TOL * 1000.0
    edges = np.sort(np.concatenate([m.faces[:, [0, 1]], m.faces[:, [1, 2]], m.faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge between exactly two triangles: closed


def test_step_and_stl_bytes_depend_on_the_part_alone(solid, spool1_solid, made_pair, made_part):
    # a fixed STEP time stamp: the same design gives the same bytes (content hashes, the stage cache)
    again = solid.spool_solid(made_pair.spool1, made_part)
    assert solid.step_bytes(again) == solid.step_bytes(spool1_solid)
    data = solid.stl_bytes(spool1_solid, STL_TOL)
    n = int(np.frombuffer(data[80:84], "<u4")[0])
    assert len(data) == 84 + 50 * n


def test_a_keyway_is_cut_and_a_bore_through_the_groove_is_refused(solid, made_pair, made_part):
    from pnsa_cli.errors import NumericsError
    from pnsa_cli.spool.part import SpoolPart

    s = made_pair.spool1
    keyed = SpoolPart(cable_diameter=1e-3, bore=Bore(3e-3, key="keyway", angle=1.0))
    shape = solid.spool_solid(s, keyed)
    P, face = section_points(shape, keyed.groove_mid_z * 1000.0, n=500)
    corners = np.array([tuple(v) for v in face.inner_wires()[0].vertices()])[:, :2]
    r = np.hypot(corners[:, 0], corners[:, 1]) / 1000.0
    # the slot reaches radius + depth at its corners' middle: 1.5 + 0.375 mm along angle 1.0
    assert np.max(r) == pytest.approx(np.hypot(1.875e-3, 0.375e-3), rel=1e-6)
    # a 14 mm bore through a groove bottom 6.5 mm from the axis: one solid still, but cut open
    with pytest.raises(NumericsError, match="elbow' cannot be cut: the bore breaks through"):
        solid.spool_solid(s, SpoolPart(cable_diameter=1e-3, bore=Bore(14e-3, key="none")))


# ------------------------------------------------------------------------------------------- the pair


@pytest.fixture(scope="module")
def posed_pair(solid, made_pair, made_part):
    """The pair at q = 0.3 rad, as one part and as three (about 2.5 s on the 2-core machine)."""
    return (solid.pair_solid(made_pair, made_part, q=0.3),
            solid.pair_solid(made_pair, made_part, q=0.3, joined=False))


def test_pair_spools_sit_on_one_shaft_turned_over(posed_pair, made_pair, made_part):
    joined, parts = posed_pair
    W, L, n, q, a = made_part.width, 2.0 * made_part.cable_diameter, made_pair.n, 0.3, made_part.cable_radius
    assert len(joined.solids()) == 1 and joined.is_valid
    assert [c.label for c in parts.children] == ["elbow spool 1", "elbow hub", "elbow spool 2"]
    # one part or three, the same material (the fuse adds and loses nothing); OpenCascade integrates
    # the volume of spline-bounded solids to ~1e-6 (measured 1.7e-6 between the two), so 1e-5
    assert joined.volume == pytest.approx(sum(c.volume for c in parts.children), rel=1e-5)
    c, sn = np.cos(n * q), np.sin(n * q)
    for spool, z_mid, flip in ((made_pair.spool1, made_part.groove_mid_z, 1.0),
                               (made_pair.spool2, W + L + made_part.groove_mid_z, -1.0)):
        P, _ = section_points(joined, z_mid * 1000.0, n=1500)
        # back into the spool's own frame: undo the shaft's turn n q, then spool 2's turning over (y -> -y)
        u, v = c * P[:, 0] + sn * P[:, 1], -sn * P[:, 0] + c * P[:, 1]
        Q = np.column_stack([u, flip * v])
        Q = Q[away_from_anchor(Q, spool, made_part)]
        d = distance_to_polygon(Q, spool.outline_x, spool.outline_y)
        assert np.max(np.abs(d - a)) < SECTION_TOL
    # both anchors' pockets open in the assembly's outer faces: the faces at z = 0 and z = 2W + L have
    # one more hole than the bore
    from build123d import Plane, section

    for z in (0.2 * made_part.flange_thickness, 2 * W + L - 0.2 * made_part.flange_thickness):
        holes = section(joined, Plane.XY.offset(z * 1000.0)).faces()[0].inner_wires()
        assert len(holes) == 2


def test_pair_mesh_is_closed(solid, posed_pair):
    m = solid.tessellate(posed_pair[0], 2e-5)
    edges = np.sort(np.concatenate([m.faces[:, [0, 1]], m.faces[:, [1, 2]], m.faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)
    assert m.volume * 1e9 == pytest.approx(posed_pair[0].volume, rel=2e-3)


# -------------------------------------------------------------------------------------------- the cam


def test_cam_plate_section_is_the_profile_of_24(solid):
    cam = CamParams(R=0.02, r=0.005, k_c=1e4)
    bore = Bore(6e-3, key="keyway")
    plate = solid.cam_solid(cam, 5e-3, bore)
    P, face = section_points(plate, 2.5, n=720)
    beta = np.arctan2(P[:, 1], P[:, 0])
    # (24) at q = 0 against the exact circle OpenCascade cuts: to rounding
    assert np.max(np.abs(np.hypot(P[:, 0], P[:, 1]) - cam_profile(beta, 0.0, cam))) < 1e-12
    # material: the disc less the keyed bore; volume = area x thickness
    from build123d import Face

    hole_area = Face(face.inner_wires()[0]).area
    assert plate.volume == pytest.approx((np.pi * 20.0**2 - hole_area) * 5.0, rel=1e-9)
    from pnsa_cli.errors import NumericsError

    with pytest.raises(NumericsError, match="breaks through the rim"):
        solid.cam_solid(cam, 5e-3, Bore(16e-3, key="none"))
