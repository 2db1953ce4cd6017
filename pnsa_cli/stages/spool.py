"""Spool stage: the noncircular cable spools that realise the co-designed springs (Schmit & Okada 2012, Sec. 6).

Both spools of each joint's antagonistic pair, the independent forward check of their torque, and
DXF and SVG outlines.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import DesignInfeasible
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.codesigned import joint_types, spring_nodes, sprung_joint_names, sprung_joints, trajectory_label
from pnsa_cli.stages.common import Stage
from pnsa_cli.stages.parts import JointPart, friction_rows, judge_pair, part_checks, visited_range
from pnsa_cli.tolerances import SPOOL_POLY_CONVEX_REL_TOL
from pnsa_cli.units import column_unit, unit
from pnsa_cli.units import per_joint as units_by_joint


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Both spools of every joint's antagonistic pair, their forward check and CAD outlines.

    A joint whose pair cannot be made as specified (DesignInfeasible: the cable would go slack, the outline
    would not be convex, a spool would reach its anchor) gets no outline and fails the `spool_realisable`
    check with the reason; the other joints' spools are still made and judged."""
    sp, up = spec.spool, inputs["codesign"]
    joints = sprung_joints(up)
    types = joint_types(up)
    traj = up.tables["trajectory"].frame
    traj = traj[(traj.design == sp.design) & (traj.trajectory == trajectory_label(up, sp.trajectory))]
    profiles, outlines, validation, metrics, files, notes, judged, impossible = [], [], [], [], {}, [], [], []
    parts: dict[str, JointPart] = {}
    tick = progress("spools and parts" if sp.part is not None else "spools")
    for k, ((joint, name), settings) in enumerate(zip(joints, sp.joints, strict=True)):
        try:
            made = _pair(sp, settings, up, traj, joint, name, types[joint - 1])
        except DesignInfeasible as exc:
            impossible.append((name, str(exc)))
            notes.append(f"{name}: no spool pair as specified: {exc}")
            tick(k + 1, len(joints))
            continue
        profiles += made.profiles
        outlines += made.outlines
        validation.append(made.validation)
        files.update(made.files)
        metrics += made.metrics
        notes.append(made.note)
        judged.append(made.facts)
        if sp.cable is not None:  # a machinist's checks, and with spool.part the solids
            pair = made.facts.pair
            q_units = (unit("position", types[joint - 1]), unit("effort", types[joint - 1]))
            parts[name] = judge_pair(pair, sp, spec.limits, visited_range(traj, joint, float(pair.q[0]), float(pair.q[-1])), q_units)
            files.update(parts[name].files)
        tick(k + 1, len(joints))
    # the units of the joints the tables hold: a joint whose pair cannot be made has no rows (nor its kind of unit)
    held = [(j, n) for j, n in joints if n not in {name for name, _ in impossible}] or joints
    held_types = [types[j - 1] for j, _ in held]
    held_names = [n for _, n in held]
    tables = {
        "profiles": Table(
            pd.concat(profiles, ignore_index=True) if profiles else pd.DataFrame({c: pd.Series(dtype=t) for c, t in _PROFILE_DTYPES.items()}),
            {"joint": "", "spool": "variable|constant", "phi": "rad", "radius": "m", "x": "m", "y": "m", "elongation": "m", "force": "N"},
            "spool contact curves: polar angle, radius, body-frame point, spring extension and force",
        ),
        "outlines": Table(
            pd.concat(outlines, ignore_index=True) if outlines else pd.DataFrame({c: pd.Series(dtype=t) for c, t in _OUTLINE_DTYPES.items()}),
            {"joint": "", "spool": "variable|constant", "x": "m", "y": "m", "wrapped": "bool", "curvature_radius": "m"},
            "each spool's cut outline, counter-clockwise in its body frame (what the DXF and SVG hold): the arc the cable "
            "wraps (wrapped, with its radius of curvature (S9)) then the hub closure (curvature_radius NaN, not wrapped)",
        ),
        "validation": Table(
            pd.concat(validation, ignore_index=True) if validation
            else pd.DataFrame({c: pd.Series(dtype=t) for c, t in _VALIDATION_DTYPES.items()}),
            {"joint": "", "q": column_unit("position", held_types), "target_torque": column_unit("effort", held_types),
             "realised_torque": column_unit("effort", held_types), "energy_torque": column_unit("effort", held_types)},
            "forward check: the pair's torque (force on a prismatic joint) from the cable geometry against the designed spring",
            units_by_joint({"q": "position", "target_torque": "effort", "realised_torque": "effort", "energy_torque": "effort"},
                           held_types, held_names),
        ),
    }  # fmt: skip
    if sp.cable is not None:
        rows = friction_rows(parts)
        kinds = [types[j - 1] for j, n in joints if n in parts]
        tables["friction"] = Table(
            pd.concat(rows, ignore_index=True) if rows else pd.DataFrame({c: pd.Series(dtype=t) for c, t in _FRICTION_DTYPES.items()}),
            {"joint": "", "q": column_unit("position", kinds), "target_torque": column_unit("effort", kinds),
             "winding_torque": column_unit("effort", kinds), "unwinding_torque": column_unit("effort", kinds), "guide_wrap": "rad",
             "clamp_ratio": "1"},
            "the pair's joint torque with capstan friction (spool.cable.friction) where each cable turns over its anchor's "
            "guide, as the joint angle increases (winding) and decreases (unwinding), against the frictionless design; "
            "guide_wrap: spool 1's cable bend at its guide; clamp_ratio: the least clamp tension over the spring force",
            units_by_joint({"q": "position", "target_torque": "effort", "winding_torque": "effort", "unwinding_torque": "effort"},
                           kinds, [n for _, n in joints if n in parts]),
        )  # fmt: skip
    # listed only when it fails: a pair that was made is judged by the checks of the pair (spool_checks)
    checks = [Check(
        "spool_realisable", "fail",
        "no spool pair as specified for " + "; ".join(f"{n} ({why})" for n, why in impossible),
        float(len(impossible)), 0.0, "1",
    )] if impossible else []  # fmt: skip
    bend = spec.limits.cable_bend_radius if spec.limits.cable_bend_radius is not None else (
        None if sp.cable is None else sp.cable.bend_radius)
    checks += spool_checks(judged, spec.limits, bend) if judged else []
    checks += part_checks(parts) if parts else []
    if sp.part is not None and parts:
        notes.append(_part_note(sp, spec.limits))
    return StageOutput(tables=tables, metrics=metrics, notes=notes, files=files, checks=checks)


def _part_note(sp, limits) -> str:
    b = sp.part.bore
    return (f"Parts: cable {sp.cable.diameter * 1e3:.3g} mm (friction {sp.cable.friction:g} at the anchors' guides), bore "
            f"{b.diameter * 1e3:.3g} mm ({b.key}); each spool as <joint>_<variable|constant>.step and .stl, each pair as "
            f"<joint>_pair.step and .stl (spool 1, hub, spool 2 as they go onto one shaft); spool STLs to "
            f"{sp.part.mesh_tolerance * 1e3:g} mm, millimetres" + ("" if limits.min_wall is not None else
            "; no limits.min_wall given, so the walls are not judged"))  # fmt: skip


_PROFILE_DTYPES = {"joint": "str", "spool": "str", "phi": "float64", "radius": "float64", "x": "float64", "y": "float64",
                   "elongation": "float64", "force": "float64"}  # fmt: skip
_OUTLINE_DTYPES = {"joint": "str", "spool": "str", "x": "float64", "y": "float64", "wrapped": "bool", "curvature_radius": "float64"}
_FRICTION_DTYPES = {"joint": "str", "q": "float64", "target_torque": "float64", "winding_torque": "float64", "unwinding_torque": "float64",
                    "guide_wrap": "float64", "clamp_ratio": "float64"}  # fmt: skip
_VALIDATION_DTYPES = {"joint": "str", "q": "float64", "target_torque": "float64", "realised_torque": "float64", "energy_torque": "float64"}


@dataclass(frozen=True)
class _Made:
    """One joint's spool pair as the stage reports it."""

    profiles: list
    outlines: list
    validation: pd.DataFrame
    files: dict
    metrics: list
    note: str
    facts: _PairFacts


def _pair(sp, settings, up: StageOutput, traj: pd.DataFrame, joint: int, name: str, joint_type: str) -> _Made:
    """Synthesise, check and draw one sprung joint's antagonistic pair (Schmit & Okada Sec. 6)."""
    from pnsa_cli.spool import cad
    from pnsa_cli.spool.pair import check_pair, shift_constant, spring_for_pair_max_radius, synthesize_pair
    from pnsa_cli.spool.synthesis import spring_for_max_radius
    from pnsa_cli.springs.hermite import hermite_interpolate

    q_unit, w_unit = unit("position", joint_type), unit("effort", joint_type)
    y, spring_lo, spring_hi, n_int = spring_nodes(up, sp.design, sp.trajectory, joint)
    q_lo, q_hi = spring_lo, spring_hi
    if sp.range == "trajectory":
        visited = traj[traj.joint == joint].q
        q_lo, q_hi = max(q_lo, float(visited.min()) - sp.range_margin), min(q_hi, float(visited.max()) + sp.range_margin)
    w_of = lambda q, y=y, a=spring_lo, b=spring_hi, n=n_int: hermite_interpolate(y, q, a, b, n)  # noqa: E731
    q = np.linspace(q_lo, q_hi, sp.points)
    w = w_of(q)
    n = settings.reduction_ratio
    c = shift_constant(w, margin=settings.shift_margin)
    if settings.sized == "pair":
        spring = spring_for_pair_max_radius(q, w, c, n=n, d=settings.anchor_distance, r_target=settings.max_radius,
                                            x_0=settings.pre_extension, joint=name, n_points=sp.outline_points, q_unit=q_unit)  # fmt: skip
    else:
        spring = spring_for_max_radius(n * q, (c - w) / n, settings.anchor_distance, settings.max_radius, joint=name,
                                       x_0=settings.pre_extension, gear=n, n_points=sp.outline_points, q_unit=q_unit)  # fmt: skip
    pair = synthesize_pair(q, w, spring, n=n, joint=name, c=c, n_points=sp.outline_points, q_unit=q_unit)
    q_check = np.linspace(q_lo, q_hi, sp.check_points)
    check = check_pair(pair, q_check, w_of(q_check))
    peak = float(np.max(np.abs(check.w_target)))
    profiles, outlines, files = [], [], {}
    for label, s in (("variable", pair.spool1), ("constant", pair.spool2)):
        arc = s.x.size  # _close_outline keeps the whole arc, reversed, then adds the hub closure
        rho = np.concatenate([s.curvature_radius[::-1], np.full(s.outline_x.size - arc, np.nan)])
        outlines.append(pd.DataFrame({"joint": name, "spool": label, "x": s.outline_x, "y": s.outline_y,
                                      "wrapped": np.arange(s.outline_x.size) < arc, "curvature_radius": rho}))  # fmt: skip
        profiles.append(pd.DataFrame({"joint": name, "spool": label, "phi": s.phi, "radius": s.radius, "x": s.x, "y": s.y,
                                      "elongation": s.elongation, "force": s.force}))  # fmt: skip
        files[f"{name}_{label}.dxf"] = cad.dxf_text(cad.spool_dxf(s.outline_x, s.outline_y, units="mm")).encode()
        files[f"{name}_{label}.svg"] = cad.spool_svg(s.outline_x, s.outline_y, units="mm").encode()
    validation = pd.DataFrame({"joint": name, "q": check.q, "target_torque": check.w_target, "realised_torque": check.w_realised,
                               "energy_torque": check.w_energy})  # fmt: skip
    radii = np.concatenate([np.hypot(s.outline_x, s.outline_y) for s in (pair.spool1, pair.spool2)])
    metrics = [
        Metric(f"max_radius_{name}", float(radii.max()), "m", "largest radius of the pair's outlines"),
        Metric(f"min_radius_{name}", float(np.min([pair.spool1.radius.min(), pair.spool2.radius.min()])), "m", "smallest contact radius"),
        Metric(f"torque_error_max_{name}", check.max_rel_error, "1", "max |realised - target| / peak |target| (forward model)"),
        Metric(f"torque_error_rms_{name}", check.rms_rel_error, "1", "RMS error relative to the peak"),
        Metric(f"spring_elongation_max_{name}", float(max(pair.spool1.elongation.max(), pair.spool2.elongation.max())), "m",
               "largest extension of the linear spring beyond its pre-extension"),
        Metric(f"spring_stiffness_{name}", spring.k_s, "N/m", "linear spring chosen for the target size"),
        Metric(f"shift_{name}", c, w_unit, "constant torque of the counter spool (S13)"),
    ]  # fmt: skip
    ratio = f"n = {n:g}" if unit("spool_ratio", joint_type) == "1" else f"n = {n:g} rad/m"
    note = (
        f"{name}: q in [{q_lo:.3f}, {q_hi:.3f}] {q_unit}, {ratio}, k_s = {spring.k_s:.4g} N/m, pre-extension "
        f"{settings.pre_extension * 1e3:.0f} mm; radius {radii.min() * 1e3:.1f}-{radii.max() * 1e3:.1f} mm; forward torque "
        f"error {100 * check.max_rel_error:.3g} % of the {peak:.3g} {w_unit} peak."
    )
    return _Made(profiles, outlines, validation, files, metrics, note, _PairFacts(name, settings, pair, check.max_rel_error, peak, w_unit))


@dataclass(frozen=True)
class _PairFacts:
    """What the checks need of one joint's pair."""

    joint: str
    settings: Any
    pair: Any
    torque_error: float  # max |realised - target| / peak |target| of the forward check
    peak: float  # [Nm], [N] on a prismatic joint
    peak_unit: str = "Nm"


def outline_concavity(x: np.ndarray, y: np.ndarray) -> float:
    """Largest inward turn of a closed counter-clockwise polygon, as -min cross / R^2 (<= 0 when convex)."""
    px, py = np.asarray(x, float), np.asarray(y, float)
    ex, ey = np.roll(px, -1) - px, np.roll(py, -1) - py
    cross = ex * np.roll(ey, -1) - ey * np.roll(ex, -1)
    return float(-np.min(cross) / (np.max(px**2 + py**2) or 1.0))


def spool_checks(pairs: list[_PairFacts], limits, bend_radius: float | None = None) -> list[Check]:
    """Both spools within max_radius, outlines convex, cable bend radius, forward torque within 1 % of the peak."""
    over, worst_ratio = [], 0.0
    for f in pairs:
        for label, spool in (("variable", f.pair.spool1), ("constant", f.pair.spool2)):
            r = float(np.max(np.hypot(spool.outline_x, spool.outline_y)))
            ratio = r / f.settings.max_radius
            worst_ratio = max(worst_ratio, ratio)
            if ratio > 1.0 + 1e-9:
                over.append(f"{f.joint} {label} spool {r * 1e3:.1f} mm > {f.settings.max_radius * 1e3:.1f} mm")
    checks = [
        Check("max_radius", "fail" if over else "pass",
              ("spools beyond their spool.joints[].max_radius: " + "; ".join(over)
               + " (sized: pair chooses the spring for both spools)") if over
              else f"every spool stays within its max_radius (largest at {worst_ratio:.0%} of it)",
              worst_ratio, 1.0, "1"),
    ]  # fmt: skip
    concave = []
    worst = -np.inf
    for f in pairs:
        for label, spool in (("variable", f.pair.spool1), ("constant", f.pair.spool2)):
            c = outline_concavity(spool.outline_x, spool.outline_y)
            worst = max(worst, c)
            if c > SPOOL_POLY_CONVEX_REL_TOL:
                concave.append(f"{f.joint} {label}")
    checks.append(Check(
        "outline_convex", "fail" if concave else "pass",
        f"the cut outline turns inward on {', '.join(concave)}: the cable would leave it" if concave
        else "every cut outline is convex, so the cable stays on it",
        worst, SPOOL_POLY_CONVEX_REL_TOL, "1",
    ))  # fmt: skip
    bend = limits.cable_bend_radius if bend_radius is None else bend_radius
    if bend is not None:
        tight = min(((float(np.min(s.curvature_radius)), f.joint, label, s) for f in pairs
                     for label, s in (("variable", f.pair.spool1), ("constant", f.pair.spool2))), key=lambda t: t[0])
        i = int(np.argmin(tight[3].curvature_radius))
        ok = tight[0] >= bend
        checks.append(Check(
            "cable_bend_radius", "pass" if ok else "fail",
            f"the tightest wrap is {tight[0] * 1e3:.2f} mm on the {tight[1]} {tight[2]} spool at phi = {tight[3].phi[i]:.4g} rad, "
            f"({tight[3].x[i] * 1e3:.4g}, {tight[3].y[i] * 1e3:.4g}) mm "
            f"({'at least' if ok else 'below'} the cable's {bend * 1e3:.2f} mm bend radius)",
            tight[0], float(bend), "m",
        ))  # fmt: skip
    bad = max(pairs, key=lambda f: f.torque_error)
    limit = float(limits.spool_torque_error)
    ok = bad.torque_error <= limit
    checks.append(Check(
        "torque_error", "pass" if ok else "fail",
        f"the spools' torque from the cable geometry stays within {bad.torque_error:.2%} of the {bad.peak:.3g} {bad.peak_unit} peak "
        f"(worst joint {bad.joint}; limit {limit:.0%})" if ok
        else f"the {bad.joint} spools miss the designed torque by {bad.torque_error:.1%} of the {bad.peak:.3g} {bad.peak_unit} peak "
        f"(limit {limit:.0%})",
        bad.torque_error, limit, "1",
    ))  # fmt: skip
    return checks


def check(spec: Spec) -> list[tuple[str, str]]:
    """One spool entry per sprung joint of the robot (loading the URDF is too costly for the pure parse)."""
    sprung = sprung_joint_names(spec) if spec.spool is not None else None
    if sprung is not None and len(spec.spool.joints) != len(sprung):
        return [("spool.joints", f"needs {len(sprung)} entries, one per sprung joint ({', '.join(sprung)}) (got {len(spec.spool.joints)})")]
    return []


STAGE = Stage(
    name="spool",
    run=run,
    figures="pnsa_cli.report.figures.spool",
    section="spool",
    reads=("spool", "limits.cable_bend_radius", "limits.spool_torque_error", "limits.min_wall"),
    needs=("codesign",),
    tables=("profiles", "outlines", "validation"),
    check=check,
)
