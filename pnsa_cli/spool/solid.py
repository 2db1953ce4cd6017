"""Solids of the parts that realise the springs: cable spools, the antagonistic pair on one shaft, the PNSA cam.

Schmit & Okada 2012, Section 6 (spools synthesised in ``synthesis.py`` and ``pair.py``) and Braun 2018,
(24) (the cam plate, ``pnsa_cli.mechanisms.cam``), built as OpenCascade B-reps with build123d, and
exported as STEP (for CAD and CAM) and binary STL (for 3-D printing), both as bytes: nothing here
touches a file of the project; the store writes the bytes.

Units: the functions take SI metres (``SpoolPart``, ``Bore``, ``CamParams``, tolerances) and return
meshes in metres, but a build123d shape's coordinates are **millimetres**. OpenCascade's confusion
tolerance is a fixed length (1e-7 in model units) and every STEP and STL consumer assumes mm, so the
metre -> mm scale is applied once, here, where the geometry enters OCP (``MM``).

Frames: the spool's body frame of ``SpoolDesign`` with the rotation axis along z; a spool occupies
0 <= z <= SpoolPart.width (first flange, groove, second flange), the groove's mid-plane at
SpoolPart.groove_mid_z, the cable anchor's pocket opening in the face z = 0.

Importing this module imports build123d (about 3.7 s on the 2-core machine), which is why
``pnsa_cli.spool`` does not import it: only code that builds solids pays for it.

API
---
spool_solid(spool: SpoolDesign, part: SpoolPart) -> Solid     one spool: groove, flanges, keyed bore, cable anchor
pair_solid(pair: PairDesign, part, *, hub_length=None, hub_diameter=None, joined=True, q=0.0) -> Solid | Compound
                                                  both spools of a joint on one shaft (one part, or three labelled)
cam_solid(cam: CamParams, thickness, bore: Bore) -> Solid     the PNSA's cam plate (24) with its bore
step_bytes(shape) -> bytes                        AP214 STEP text, millimetres, written to memory
tessellate(shape, tolerance, angular_tolerance) -> Mesh       triangle mesh [m] (for preview figures; .open_edges)
section_deviation(shape, spool, part) -> (m, points)          the solid's groove bottom against the synthesis
stl_bytes(shape, tolerance, angular_tolerance) -> bytes       binary STL of that mesh, millimetres
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
from build123d import Axis, Compound, Edge, Face, Plane, Solid, Unit, Wire, export_step
from OCP.BRep import BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location
from scipy.spatial import cKDTree

from pnsa_cli.errors import DesignInfeasible, NumericsError
from pnsa_cli.mechanisms.closed_form import CamParams
from pnsa_cli.spool.manufacture import wall_thickness
from pnsa_cli.spool.pair import PairDesign
from pnsa_cli.spool.part import (
    Bore,
    SpoolPart,
    anchor,
    anchor_outline,
    bore_outline,
    cam_centre,
    flange_outline,
    groove_bottom,
)
from pnsa_cli.spool.synthesis import SpoolDesign
from pnsa_cli.tolerances import SOLID_ANGULAR_DEFLECTION, SOLID_MERGE_REL_TOL, SOLID_OVERCUT, SOLID_SPLINE_TOL

MM = 1000.0  # model units (mm) per metre
# STEP headers carry a time stamp; a fixed one keeps the bytes a function of the design alone, so a
# run's content hashes and the stage cache see an unchanged part as unchanged.
STEP_TIMESTAMP = "2000-01-01T00:00:00"


@dataclass(frozen=True)
class Mesh:
    """A closed triangle mesh: vertices (n, 3) [m], faces (k, 3) vertex indices, counter-clockwise seen
    from outside (outward normals by the right-hand rule). Vertices shared by neighbouring B-rep faces
    are merged, so a watertight solid gives a watertight mesh."""

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def area(self) -> float:
        """Surface area [m^2]."""
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        return float(0.5 * np.sum(np.linalg.norm(np.cross(b - a, c - a), axis=1)))

    @property
    def volume(self) -> float:
        """Enclosed volume [m^3] by the divergence theorem (sum of signed tetrahedra from the origin)."""
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        return float(np.sum(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6.0)

    @property
    def open_edges(self) -> int:
        """Edges not shared by exactly two triangles in opposite directions: 0 for a watertight, consistently
        oriented surface (every slicer's condition), counted from the faces alone."""
        e = np.concatenate([self.faces[:, [0, 1]], self.faces[:, [1, 2]], self.faces[:, [2, 0]]])
        key = np.sort(e, axis=1)
        _, inverse, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        forward = np.bincount(inverse.ravel(), weights=(e[:, 0] < e[:, 1]).astype(float), minlength=count.size)
        return int(np.sum((count != 2) | (forward != 1)))


def _mm(x) -> np.ndarray:
    return np.asarray(x, dtype=float) * MM


def _profile_face(x: np.ndarray, y: np.ndarray, arc_points: int) -> Face:
    """A planar face (z = 0, mm) bounded by a B-spline along the smooth arc and straight closure edges.

    x, y [mm] are a closed counter-clockwise ``part.Profile`` whose first ``arc_points`` vertices lie on
    the smooth offset of the wrapped arc. The spline approximates them to SOLID_SPLINE_TOL (a few dozen
    poles instead of hundreds: small STEP files, fast booleans); the closure's edges join its ends.
    """
    pts = [(float(u), float(v), 0.0) for u, v in zip(x, y, strict=True)]
    arc = Edge.make_spline_approx(pts[:arc_points], tol=SOLID_SPLINE_TOL * MM, max_deg=6)
    start, end = arc.position_at(0.0), arc.position_at(1.0)
    closure = [tuple(end)] + pts[arc_points:] + [tuple(start)]
    edges = [arc] + [Edge.make_line(p, q) for p, q in zip(closure[:-1], closure[1:], strict=True)]
    return Face(Wire(edges))


def _extrude(face: Face, z0: float, height: float) -> Solid:
    return Solid.extrude(face.moved(Plane.XY.offset(z0).location), (0.0, 0.0, height))


def _bore_solid(bore: Bore, z0: float, length: float) -> Solid:
    """The bore (with its flat or keyway) as a solid to cut, in mm, along z from z0 over length."""
    rb = bore.radius * MM
    cyl = Solid.make_cylinder(rb, length, Plane.XY.offset(z0))
    if bore.key == "none":
        hole = cyl
    elif bore.key == "flat":
        # the hole is the part of the circle on the axis' side of the chord at rb - depth
        c = rb - bore.depth * MM
        keep = Solid.make_box(c + rb, 2.0 * rb, length).translate((-rb, -rb, z0))
        hole = _solid(cyl.intersect(keep), "bore with its flat")
    else:
        w = bore.width * MM
        slot = Solid.make_box(rb + bore.depth * MM, w, length).translate((0.0, -0.5 * w, z0))
        hole = _solid(cyl.fuse(slot), "bore with its keyway")
    return hole.rotate(Axis.Z, math.degrees(bore.angle))


def _solid(shape, what: str) -> Solid:
    """The one valid solid of a boolean's result, or NumericsError saying which part failed."""
    solids = shape.solids()
    if len(solids) != 1 or not solids[0].is_valid:
        raise NumericsError(f"{what}: OpenCascade gave {len(solids)} solid(s) (valid: "
                            f"{[s.is_valid for s in solids]}); the part's dimensions leave no single solid")
    return solids[0].clean()


def _spool_body(spool: SpoolDesign, part: SpoolPart) -> Solid:
    """Flanges, groove and cable anchor of one spool in its body frame (mm), without the bore.

    Refuses (NumericsError, with the wall check's words) a bore or pocket that breaks through the groove
    bottom or into each other: OpenCascade would still return one solid, with the groove cut open.
    """
    g = groove_bottom(spool, part.cable_radius)
    wall = wall_thickness(g.x, g.y, {"bore": bore_outline(part.bore), "anchor pocket": anchor_outline(spool, part)},
                          min_wall=np.finfo(float).eps)
    if wall.value <= 0.0:
        raise DesignInfeasible(f"spool of joint '{spool.joint}' cannot be cut: {wall.message}")
    f = flange_outline(spool, part)
    groove = _profile_face(_mm(g.x), _mm(g.y), g.n_arc)
    rim = _profile_face(_mm(f.x), _mm(f.y), f.n_arc)
    t_f, w_g = part.flange_thickness * MM, part.groove_width * MM
    body = _extrude(rim, 0.0, t_f).fuse(_extrude(groove, t_f, w_g), _extrude(rim, t_f + w_g, t_f))
    body = _solid(body, f"spool body of joint '{spool.joint}'")
    # Cable anchor at the clamp: a passage from inside the groove (the pitch point, a cable radius above
    # the bottom) to the axis of the pocket, and the pocket itself, drilled
    # from the face z = 0 to one pocket radius past the groove's mid-plane, where the end stop seats.
    a = anchor(spool, part)
    z_mid = part.groove_mid_z * MM
    start = (*_mm(a.clamp), z_mid)
    passage = Solid.make_cylinder(a.passage_radius * MM, float(np.linalg.norm(a.pocket - a.clamp)) * MM,
                                  Plane(origin=start, z_dir=(float(a.direction[0]), float(a.direction[1]), 0.0)))
    over = SOLID_OVERCUT * MM
    pocket = Solid.make_cylinder(a.pocket_radius * MM, z_mid + a.pocket_radius * MM + over,
                                 Plane(origin=(*_mm(a.pocket), -over)))
    return _solid(body.cut(passage, pocket), f"cable anchor of joint '{spool.joint}'")


def spool_solid(spool: SpoolDesign, part: SpoolPart) -> Solid:
    """One cable spool as a solid [mm]: the part that realises the synthesised spring (Schmit & Okada Sec. 6).

    The groove's flat bottom is the pitch curve offset inward by the cable radius (``part.groove_bottom``),
    so the cable's centreline follows the synthesised curve and the moment arm stays r (S4); the arc is
    a B-spline through the offset synthesis points, the hub closure straight edges. Flanges either side
    rise ``part.flange_height`` above the groove bottom. The keyed bore (``part.bore``) runs through; the
    cable anchor (``part.anchor``) is a passage from the groove bottom at the clamp into an axial pocket
    for the cable's end stop, opening in the face z = 0. Raises NumericsError when the bore or the
    pocket breaks through the groove bottom or into each other (``manufacture.wall_thickness`` < 0),
    or the booleans leave no single valid solid. A wall that is merely thin is built: judging it
    against a minimum is ``manufacture.wall_thickness``'s job.
    """
    body = _spool_body(spool, part)
    bore = _bore_solid(part.bore, -SOLID_OVERCUT * MM, (part.width + 2.0 * SOLID_OVERCUT) * MM)
    out = _solid(body.cut(bore), f"bore of the spool of joint '{spool.joint}'")
    out.label = f"{spool.joint} spool"
    return out


def _inscribed_radius(x: np.ndarray, y: np.ndarray) -> float:
    """Distance [m] from the axis O to the nearest edge of a closed polygon around it."""
    P = np.column_stack([x, y])
    Q = np.roll(P, -1, axis=0)
    e = Q - P
    t = np.clip(-np.sum(P * e, axis=1) / np.sum(e * e, axis=1), 0.0, 1.0)
    return float(np.min(np.linalg.norm(P + t[:, None] * e, axis=1)))


def pair_solid(pair: PairDesign, part: SpoolPart, *, hub_length: float | None = None,
               hub_diameter: float | None = None, joined: bool = True, q: float = 0.0) -> Solid | Compound:
    """Both spools of one joint's antagonistic pair (S11)-(S13) on one shaft [mm], posed at joint angle q [rad].

    Spool 1 (phi_1 = n q) sits at 0 <= z <= W (W = part.width), a hub of ``hub_length`` (default two
    cable diameters, room for the two cables' flanges) follows, then spool 2. Spool 2's angle runs the
    other way (phi_2 = -n q), so it is mounted turned over (rotated by pi about the x axis): its own
    counter-clockwise is then clockwise on the shaft, both anchors A sit on +x (each at its own d),
    spool 1's cable leaves on the y > 0 side and spool 2's on y < 0, and one shaft angle n q poses both.
    Both anchor pockets open in the assembly's outer faces. The keyed bore (``part.bore``, its angle in
    spool 1's frame) runs through all of it.

    hub_diameter defaults to 0.9 times the smaller groove bottom's inscribed circle about the axis
    (it then never shows above either spool's core). joined=True fuses spools and hub into one
    solid (one printed or machined part keeps the two spools' phase exactly); joined=False returns a
    Compound of three labelled solids (spool 1, hub as a spacer, spool 2) to assemble on a keyed shaft.
    """
    W = part.width * MM
    L = (2.0 * part.cable_diameter if hub_length is None else float(hub_length)) * MM
    if not L > 0.0:
        raise ValueError(f"hub_length must be > 0 m, got {hub_length}")
    if hub_diameter is None:
        r_in = min(_inscribed_radius(g.x, g.y) for g in (groove_bottom(s, part.cable_radius) for s in (pair.spool1, pair.spool2)))
        r_hub = 0.9 * r_in * MM
    else:
        r_hub = 0.5 * float(hub_diameter) * MM
    bx, by = bore_outline(part.bore)
    r_bore = float(np.max(np.hypot(bx, by))) * MM
    if not r_hub > r_bore:
        raise DesignInfeasible(f"hub of joint '{pair.joint}' ({2 * r_hub:.3g} mm across) does not clear its bore "
                            f"and key ({2 * r_bore:.3g} mm across)")
    s1 = _spool_body(pair.spool1, part)
    s2 = _spool_body(pair.spool2, part).rotate(Axis.X, 180.0).translate((0.0, 0.0, 2.0 * W + L))
    hub = Solid.make_cylinder(r_hub, L + 2.0 * SOLID_OVERCUT * MM, Plane.XY.offset(W - SOLID_OVERCUT * MM))
    total = 2.0 * W + L
    bore = _bore_solid(part.bore, -SOLID_OVERCUT * MM, total + 2.0 * SOLID_OVERCUT * MM)
    angle = math.degrees(pair.n * float(q))
    if joined:
        body = _solid(s1.fuse(hub, s2), f"spool pair of joint '{pair.joint}'")
        out = _solid(body.cut(bore), f"bore of the spool pair of joint '{pair.joint}'").rotate(Axis.Z, angle)
        out.label = f"{pair.joint} spool pair"
        return out
    hub = Solid.make_cylinder(r_hub, L, Plane.XY.offset(W))
    parts = []
    for shape, label in ((s1, "spool 1"), (hub, "hub"), (s2, "spool 2")):
        p = _solid(shape.cut(bore), f"{label} of joint '{pair.joint}'").rotate(Axis.Z, angle)
        p.label = f"{pair.joint} {label}"
        parts.append(p)
    out = Compound(children=parts)
    out.label = f"{pair.joint} spool pair"
    return out


def cam_solid(cam: CamParams, thickness: float, bore: Bore) -> Solid:
    """The PNSA's negative-stiffness cam (Braun 2018, Sec. IV-B, (24)) as a plate [mm] at q = 0.

    (24) is the polar equation of a circle of radius R whose centre sits 5R/8 from the rotation axis
    (``pnsa_cli.mechanisms.cam``): the plate is that disc, ``thickness`` [m] thick along z from 0, with
    the keyed bore about the axis. The roller touches its rim. Raises NumericsError when the bore
    breaks through the rim (the bore and key must stay inside the 3R/8 of material on the near side).
    """
    if not (np.isfinite(thickness) and thickness > 0.0):
        raise ValueError(f"cam plate thickness must be > 0 m, got {thickness}")
    cx, cy = cam_centre(cam)
    bx, by = bore_outline(bore)
    reach = float(np.max(np.hypot(bx - cx, by - cy)))
    if reach >= cam.R:
        raise DesignInfeasible(f"cam bore and key reach {reach * 1e3:.3g} mm from the cam circle's centre, beyond "
                            f"its radius R = {cam.R * 1e3:.3g} mm: the bore breaks through the rim")
    t = thickness * MM
    disc = Solid.make_cylinder(cam.R * MM, t).translate((cx * MM, cy * MM, 0.0))
    hole = _bore_solid(bore, -SOLID_OVERCUT * MM, t + 2.0 * SOLID_OVERCUT * MM)
    out = _solid(disc.cut(hole), "cam plate")
    out.label = "cam"
    return out


def section_deviation(shape: Solid, spool: SpoolDesign, part: SpoolPart, n: int = 4000) -> tuple[float, int]:
    """How far the cut part's groove bottom is from where the synthesis puts it: (largest |distance to the
    pitch curve - cable radius| [m], points compared), on the section of ``shape`` by the groove's mid-plane.

    The groove bottom must lie one cable radius inside the synthesised pitch curve everywhere (the cable's
    centreline on the pitch curve keeps the moment arm r of (S4)), except where the anchor's passage leaves
    the groove. An independent check of the solid: it reads the B-rep OpenCascade built, not the profile
    it was built from."""
    from build123d import section

    faces = section(shape, Plane.XY.offset(part.groove_mid_z * MM)).faces()
    if len(faces) != 1:
        raise NumericsError(f"the spool of joint '{spool.joint}' cut at its groove's mid-plane gives {len(faces)} faces, not one")
    # edge by edge (a wire's own position_at walks all its edges for every point), points spread by length
    edges = faces[0].outer_wire().edges()
    lengths = np.array([e.length for e in edges])
    counts = np.maximum(2, np.round(n * lengths / lengths.sum()).astype(int))
    P = np.concatenate([np.array([tuple(v) for v in e.positions(np.linspace(0.0, 1.0, k, endpoint=False))])
                        for e, k in zip(edges, counts, strict=True)])[:, :2] / MM
    a = anchor(spool, part)
    e = a.pocket - a.clamp
    t = np.clip((P - a.clamp) @ e / (e @ e), 0.0, 1.0)
    P = P[np.linalg.norm(P - (a.clamp + t[:, None] * e), axis=1) > a.pocket_radius + 2.0 * part.cable_radius]
    A = np.column_stack([spool.outline_x, spool.outline_y])
    E = np.roll(A, -1, axis=0) - A
    dist = np.empty(P.shape[0])
    for k in range(0, P.shape[0], 500):  # blocks keep the (points x edges) arrays small
        Q = P[k:k + 500]
        u = np.clip(np.einsum("nmk,mk->nm", Q[:, None, :] - A[None], E) / np.sum(E * E, axis=1), 0.0, 1.0)
        dist[k:k + 500] = np.min(np.linalg.norm(Q[:, None, :] - (A[None] + u[..., None] * E[None]), axis=2), axis=1)
    return float(np.max(np.abs(dist - part.cable_radius))), int(P.shape[0])


def step_bytes(shape: Solid | Compound) -> bytes:
    """The shape as an AP214 STEP file's bytes (length unit mm), written to memory (OCP's WriteStream).

    The header's time stamp is fixed (``STEP_TIMESTAMP``) so the same part always gives the same bytes.
    """
    buf = io.BytesIO()
    export_step(shape, buf, unit=Unit.MM, timestamp=STEP_TIMESTAMP)
    return buf.getvalue()


def tessellate(shape: Solid | Compound, tolerance: float, angular_tolerance: float = SOLID_ANGULAR_DEFLECTION) -> Mesh:
    """Triangle mesh [m] of a shape's faces: OpenCascade's BRepMesh with a linear deflection of
    ``tolerance`` [m] (no mesh point is farther than that from the exact surface) and an angular
    deflection [rad]. Nodes on the edges two faces share are merged (within SOLID_MERGE_REL_TOL of the
    tolerance), so a closed solid gives a closed mesh.
    """
    if not (np.isfinite(tolerance) and tolerance > 0.0):
        raise ValueError(f"mesh tolerance must be > 0 m, got {tolerance}")
    w = shape.wrapped
    BRepMesh_IncrementalMesh(w, tolerance * MM, False, angular_tolerance, True).Perform()
    nodes, tris, offset = [], [], 0
    for f in shape.faces():
        face = f.wrapped
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            raise NumericsError("a face of the solid has no triangulation (the mesher failed on it)")
        trsf = loc.Transformation()
        nodes.append(np.array([(p.X(), p.Y(), p.Z()) for p in
                               (tri.Node(i).Transformed(trsf) for i in range(1, tri.NbNodes() + 1))], dtype=float))
        t = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=np.int64) - 1
        if face.Orientation() == TopAbs_REVERSED:
            t = t[:, ::-1]
        tris.append(t + offset)
        offset += nodes[-1].shape[0]
    V = np.concatenate(nodes) / MM
    F = np.concatenate(tris)
    # merge coincident nodes: each node maps to the lowest index within the merge radius
    tree = cKDTree(V)
    radius = SOLID_MERGE_REL_TOL * tolerance
    rep = np.arange(V.shape[0])
    for i, j in sorted(tree.query_pairs(radius)):
        rep[j] = min(rep[j], rep[i])
    rep = rep[rep]  # chains i < j < k collapse onto i (pairs are sorted by i)
    keep, inverse = np.unique(rep, return_inverse=True)
    F = inverse[F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    return Mesh(vertices=V[keep], faces=F)


def stl_bytes(shape: Solid | Compound, tolerance: float, angular_tolerance: float = SOLID_ANGULAR_DEFLECTION) -> bytes:
    """Binary STL of the shape's mesh (``tessellate``), coordinates in millimetres (what slicers assume)."""
    return mesh_stl_bytes(tessellate(shape, tolerance, angular_tolerance))


def mesh_stl_bytes(mesh: Mesh) -> bytes:
    """Binary STL of a mesh, coordinates in millimetres."""
    V = mesh.vertices * MM
    a, b, c = (V[mesh.faces[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1), np.finfo(float).tiny)[:, None]
    rec = np.zeros(mesh.faces.shape[0], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"] = n
    rec["v"] = np.stack([a, b, c], axis=1)
    header = b"pnsa binary STL, units mm".ljust(80, b" ")
    return header + np.uint32(rec.size).tobytes() + rec.tobytes()
