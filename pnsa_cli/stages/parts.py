"""The spool stage's parts to make (issue 26): a machinist's checks of each synthesised spool, and its solids.

A thin adapter between the spool section (`spool.cable`, `spool.part`, `limits.min_wall`) and the numerics of
pnsa_cli/spool/: part.py (the groove, flanges, bore and anchor as plane profiles), manufacture.py (the checks,
numpy alone) and solid.py (the B-rep solids, build123d: imported only when a part is asked for, it takes ~4 s).
What it returns per joint (`JointPart`) the spool stage gathers into its checks, tables and files.

Schmit & Okada 2012, Sec. 6: each joint's spring is an antagonistic pair of noncircular spools; the cable's
centreline lies on the synthesised pitch curve, so the groove bottom is that curve offset by the cable radius.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from pnsa_cli.errors import DesignInfeasible
from pnsa_cli.results import Check
from pnsa_cli.spool import manufacture
from pnsa_cli.spool.part import Bore, SpoolPart, anchor_outline, bore_outline, groove_bottom
from pnsa_cli.tolerances import PART_SECTION_TOL

# what each check's value means when the spools of a run are gathered: the worst is the smallest or the largest
_WORST = {"wrap_convex": min, "no_self_intersection": max, "wall_thickness": min, "friction_torque_error": max,
          "part_section": max, "stl_watertight": max}  # fmt: skip


@dataclass
class JointPart:
    """One joint's judged part: the per-spool checks ((spool label, ManufacturingCheck) by name), the friction
    curves (rows of the friction table), the files (STEP, STL) and why a solid could not be built, if so."""

    checks: dict[str, list[tuple[str, manufacture.ManufacturingCheck]]] = field(default_factory=dict)
    friction: pd.DataFrame | None = None
    files: dict[str, bytes] = field(default_factory=dict)
    unbuildable: str | None = None

    def add(self, label: str, check: manufacture.ManufacturingCheck) -> None:
        self.checks.setdefault(check.name, []).append((label, check))


def spool_part(sp, limits) -> SpoolPart | None:
    """The SpoolPart of the spec's part section (its defaults from the cable), or None without one."""
    if sp.part is None:
        return None
    b = sp.part.bore
    return SpoolPart(cable_diameter=sp.cable.diameter, bore=Bore(b.diameter, b.key, b.depth, b.width),
                     groove_width=sp.part.groove_width, flange_height=sp.part.flange_height,
                     flange_thickness=sp.part.flange_thickness)  # fmt: skip


def judge_pair(pair, sp, limits, q_visited: tuple[float, float], units: tuple[str, str]) -> JointPart:
    """The machinist's checks of one joint's pair and, with a part section, its solids (issue 26).

    q_visited: the joint range the task visits [rad or m]; units: (coordinate, effort) units of the joint."""
    out = JointPart()
    n = pair.n
    visited = {"variable": (n * q_visited[0], n * q_visited[1]), "constant": (-n * q_visited[1], -n * q_visited[0])}
    spools = {"variable": pair.spool1, "constant": pair.spool2}
    for label, s in spools.items():
        out.add(label, manufacture.wrap_convex(s.phi, s.x, s.y, phi_visited=visited[label]))
        out.add(label, manufacture.no_self_intersection(s.outline_x, s.outline_y))
    fr = manufacture.pair_friction_torque_error(pair, sp.cable.friction, limits.spool_torque_error, q_visited=q_visited)
    out.add("pair", fr)
    out.friction = pd.DataFrame({"joint": pair.joint, "q": fr.angle, "target_torque": fr.target, "winding_torque": fr.winding,
                                 "unwinding_torque": fr.unwinding, "guide_wrap": fr.guide_wrap, "clamp_ratio": fr.clamp_ratio})  # fmt: skip
    part = spool_part(sp, limits)
    if part is None:
        return out
    if limits.min_wall is not None:
        for label, s in spools.items():
            try:
                g = groove_bottom(s, part.cable_radius)
                holes = {"bore": bore_outline(part.bore), "anchor pocket": anchor_outline(s, part)}
                out.add(label, manufacture.wall_thickness(g.x, g.y, holes, limits.min_wall))
            except DesignInfeasible as exc:
                out.unbuildable = f"{label} spool: {exc}"
                return out
    try:
        _solids(pair, part, sp.part.mesh_tolerance, out)
    except DesignInfeasible as exc:
        out.unbuildable = str(exc)
    return out


def _solids(pair, part: SpoolPart, tolerance: float, out: JointPart) -> None:
    """STEP and STL of both spools and of the pair as a three-part assembly on one shaft (its STL, coarser, for the
    preview), each spool's solid checked against the synthesis (its mid-plane section) and its mesh for open edges."""
    from pnsa_cli.spool import solid

    for label, s in (("variable", pair.spool1), ("constant", pair.spool2)):
        body = solid.spool_solid(s, part)
        out.files[f"{pair.joint}_{label}.step"] = solid.step_bytes(body)
        mesh = solid.tessellate(body, tolerance)
        out.files[f"{pair.joint}_{label}.stl"] = solid.mesh_stl_bytes(mesh)
        dev, points = solid.section_deviation(body, s, part)
        out.add(label, manufacture.ManufacturingCheck(
            "part_section", dev <= PART_SECTION_TOL, dev, PART_SECTION_TOL, "m",
            f"the solid's groove bottom at its mid-plane lies {dev * 1e3:.3g} mm at most from the pitch curve offset by the cable "
            f"radius ({points} points away from the anchor; limit {PART_SECTION_TOL * 1e3:g} mm)",
        ))  # fmt: skip
        holes = mesh.open_edges
        out.add(label, manufacture.ManufacturingCheck(
            "stl_watertight", holes == 0, float(holes), 0.0, "1",
            "the STL is watertight (every edge shared by two triangles, consistently oriented)" if holes == 0
            else f"the STL has {holes} open or inconsistent edges: a slicer may reject it",
        ))  # fmt: skip
    assembly = solid.pair_solid(pair, part, joined=False)  # spool 1, hub, spool 2: as they go onto the shaft
    out.files[f"{pair.joint}_pair.step"] = solid.step_bytes(assembly)
    out.files[f"{pair.joint}_pair.stl"] = solid.mesh_stl_bytes(solid.tessellate(assembly, 4.0 * tolerance))  # the preview's


_LABELS = {
    "wrap_convex": "the pitch curve is convex wherever the cable wraps in the task",
    "no_self_intersection": "no cut outline crosses itself",
    "wall_thickness": "every wall of the parts is at least limits.min_wall",
    "friction_torque_error": "capstan friction at the anchors' guides keeps the joint torque within limits.spool_torque_error",
    "part_section": "each solid's groove bottom is the synthesis' pitch curve offset by the cable radius",
    "stl_watertight": "every STL is watertight",
}


def part_checks(parts: dict[str, JointPart]) -> list[Check]:
    """The spool stage's checks of the parts: each the worst spool of the run, with where it happens."""
    checks = []
    for name in _WORST:
        found = [(j, label, c) for j, p in parts.items() for label, c in p.checks.get(name, [])]
        if not found:
            continue
        pick = _WORST[name]
        worst = pick(found, key=lambda f: f[2].value)
        failed = [f"{j} {label}" for j, label, c in found if not c.passed]
        j, label, c = worst
        where = f"{j} {label} spool" if label != "pair" else f"joint {j}"
        message = (f"{where}: {c.message}" if failed else f"{_LABELS[name]} (worst: {where}: {c.message})")
        if failed and len(failed) > 1:
            message += f"; fails on {', '.join(failed)}"
        checks.append(Check(name, "fail" if failed else "pass", message, float(c.value), float(c.limit), c.unit))
    broken = {j: p.unbuildable for j, p in parts.items() if p.unbuildable}
    if broken:  # listed only when it fails, like spool_realisable
        checks.append(Check("part_buildable", "fail", "no part can be cut for " + "; ".join(f"{j} ({why})" for j, why in broken.items()),
                            float(len(broken)), 0.0, "1"))  # fmt: skip
    return checks


def friction_rows(parts: dict[str, JointPart]) -> list[pd.DataFrame]:
    return [p.friction for p in parts.values() if p.friction is not None]


def visited_range(traj: pd.DataFrame, joint: int, lo: float, hi: float) -> tuple[float, float]:
    """The joint range the task visits [rad or m], within the synthesised [lo, hi]."""
    q = traj[traj.joint == joint].q.to_numpy()
    return float(np.clip(q.min(), lo, hi)), float(np.clip(q.max(), lo, hi))
