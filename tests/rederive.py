"""Every limit-type verdict check of a run, derived again from the tables beside it (issue 22: "no check may
pass while a table shows the violation").

`rederive(run_dir)` reads a run folder's Parquet tables and its spec, recomputes each limit-type check it
knows from those tables alone, and returns one line per disagreement (empty: the verdict is what the tables
show). Two kinds of agreement are asked for:
- the check's value is the number the tables give (to rounding of the same samples, REL), where the check is
  computed from the very samples the table holds;
- where the check is judged on something finer than the table (the exact peak speed of a Hermite trajectory
  against its report-grid samples), the table's number may not exceed the check's: a table that shows a
  violation therefore fails the check.
Checks of other kinds (convergence, calibration fits, reproduction) are not limit checks and are not listed;
nor are the part checks that need the solid itself (wall_thickness, part_section: tests/spool/test_solid.py
reads the STEP back and cuts it), while stl_watertight is re-derived from the STL files.
Used on the example and paper runs (tests/stages/test_rederived.py) and on generated designs (tests/generated).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pnsa_cli.report.figures.spool import stl_mesh
from pnsa_cli.spool import manufacture
from pnsa_cli.stages.spool import outline_concavity
from pnsa_cli.tolerances import EMU_LIMIT_RTOL, SPOOL_POLY_CONVEX_REL_TOL
from pnsa_cli.tracking import store

REL = 1e-9  # the check and the table hold the same float64 samples: they differ by rounding at most
STATUS_TOL = 1e-6  # the checks' own acceptance slack (velocity_limit: 1e-6; stiffness: 1e-9 absolute)


def _table(run_dir: Path, stage: str, name: str) -> pd.DataFrame:
    return store.read_table(run_dir / stage / f"{name}.parquet").frame


def _checks(run_dir: Path, stage: str) -> dict[str, pd.Series]:
    path = run_dir / stage / "checks.parquet"
    if not path.is_file():
        return {}
    frame = store.read_table(path).frame
    return {row.check: row for row in frame.itertuples(index=False)}


def _same(problems: list[str], where: str, check, value: float, rel: float = REL) -> None:
    scale = max(abs(value), abs(check.value), 1e-300)
    if not abs(check.value - value) <= rel * scale + 1e-300:
        problems.append(f"{where}: the check says {check.value!r}, the tables give {value!r}")


def _status(problems: list[str], where: str, check, violated: bool) -> None:
    if violated and check.status == "pass":
        problems.append(f"{where} passes while its table shows the violation ({check.message})")
    if not violated and check.status == "fail":
        problems.append(f"{where} fails while its table shows no violation ({check.message})")


def _codesigned(run_dir: Path) -> str:
    """The trajectory the co-design's checks judge: optimal, or given for a recorded motion (issue 24: no outer loop)."""
    t2 = _table(run_dir, "codesign", "table2")
    return "given" if (t2.trajectory == "given").any() else "optimal"


def _codesign(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "codesign")
    if not checks:
        return
    traj, lim, t2 = _table(run_dir, "codesign", "trajectory"), _table(run_dir, "codesign", "limits"), _table(run_dir, "codesign", "table2")
    lim = lim.sort_values("joint")
    label = _codesigned(run_dir)
    opt = traj[(traj.design == "nonlinear") & (traj.trajectory == label)]
    if "effort_limit" in checks:
        peak = opt.groupby("joint").u.apply(lambda u: float(np.max(np.abs(u)))).reindex(lim.joint).to_numpy()
        effort = lim.effort_max.to_numpy(float)
        ratio = np.where(np.isfinite(effort) & (effort > 0), peak / np.where(effort > 0, effort, 1.0), 0.0)
        _same(problems, "codesign.effort_limit", checks["effort_limit"], float(np.max(ratio)))
        _status(problems, "codesign.effort_limit", checks["effort_limit"], bool(np.any(ratio > 1.0)))
    if "velocity_limit" in checks:
        v_max = lim.v_max.to_numpy(float)
        exact = t2[(t2.design == "nonlinear") & (t2.trajectory == label)].set_index("joint").peak_speed.reindex(lim.joint).to_numpy()
        _same(problems, "codesign.velocity_limit", checks["velocity_limit"], float(np.max(exact / v_max)))
        sampled = opt.groupby("joint").qd.apply(lambda v: float(np.max(np.abs(v)))).reindex(lim.joint).to_numpy()
        if float(np.max(sampled / v_max)) > checks["velocity_limit"].value * (1 + REL):
            problems.append("codesign.velocity_limit: the trajectory table's samples are faster than the check's exact peak")
        _status(problems, "codesign.velocity_limit", checks["velocity_limit"], bool(np.any(sampled / v_max > 1.0 + STATUS_TOL)))
    if "joint_range" in checks:
        rng = _table(run_dir, "codesign", "joint_range").sort_values("joint")
        lo = np.where(rng.bounded, rng.q_lower, -np.inf)
        hi = np.where(rng.bounded, rng.q_upper, np.inf)
        q = {j: g.q.to_numpy() for j, g in opt.groupby("joint")}
        beyond = np.array([max(float(np.max(q[j] - h)), float(np.max(lo_j - q[j]))) for j, lo_j, h in zip(rng.joint, lo, hi, strict=True)])
        # the worst joint: by its excess where every joint has one unit, else by its excess relative to its range
        kinds = {"m" if t == "prismatic" else "rad" for t in lim.type}
        width = np.where(np.isfinite(hi - lo) & (hi > lo), hi - lo, 1.0)
        j = int(np.argmax(beyond if len(kinds) == 1 else beyond / width))
        _same(problems, "codesign.joint_range", checks["joint_range"], float(max(beyond[j], 0.0)), rel=1e-12)
        _status(problems, "codesign.joint_range", checks["joint_range"], bool(np.any(beyond > 1e-9)))
    for name, kind in (("stiffness_bounds", "fixed"), ("stiffness_bounds_cooptimised", "co-optimised")):
        if name in checks:
            pts = _table(run_dir, "codesign", "stiffness_points")
            sel = pts[pts.trajectory == kind]
            margin = float(np.min(sel.stiffness - sel.k_min))
            _same(problems, f"codesign.{name}", checks[name], margin, rel=1e-12)
            _status(problems, f"codesign.{name}", checks[name], margin < -1e-9)


def _spool(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "spool")
    if not checks:
        return
    outlines, val = _table(run_dir, "spool", "outlines"), _table(run_dir, "spool", "validation")
    settings = dict(zip(_sprung_names(run_dir), spec["spool"]["joints"], strict=True))
    made = list(dict.fromkeys(outlines.joint))
    missing = [n for n in settings if n not in made]
    if "spool_realisable" in checks:
        _same(problems, "spool.spool_realisable", checks["spool_realisable"], float(len(missing)))
    elif missing:  # listed only when it fails
        problems.append(f"spool: no pair for {missing}, yet no spool_realisable check fails")
    if not made:
        return
    if "max_radius" in checks:
        ratio = max(float(np.max(np.hypot(g.x, g.y))) / settings[j]["max_radius"] for (j, _), g in outlines.groupby(["joint", "spool"]))
        _same(problems, "spool.max_radius", checks["max_radius"], ratio)
        _status(problems, "spool.max_radius", checks["max_radius"], ratio > 1.0 + 1e-9)
    if "outline_convex" in checks:
        worst = max(outline_concavity(g.x.to_numpy(), g.y.to_numpy()) for _, g in outlines.groupby(["joint", "spool"]))
        _same(problems, "spool.outline_convex", checks["outline_convex"], worst)
        _status(problems, "spool.outline_convex", checks["outline_convex"], worst > SPOOL_POLY_CONVEX_REL_TOL)
    if "cable_bend_radius" in checks:
        tight = float(outlines[outlines.wrapped].curvature_radius.min())
        _same(problems, "spool.cable_bend_radius", checks["cable_bend_radius"], tight)
        _status(problems, "spool.cable_bend_radius", checks["cable_bend_radius"], tight < checks["cable_bend_radius"].limit)
    if "no_self_intersection" in checks:
        crossings = max(manufacture.no_self_intersection(g.x.to_numpy(), g.y.to_numpy()).value for _, g in outlines.groupby(["joint", "spool"]))
        _same(problems, "spool.no_self_intersection", checks["no_self_intersection"], float(crossings))
        _status(problems, "spool.no_self_intersection", checks["no_self_intersection"], crossings > 0)
    if "wrap_convex" in checks:
        prof = _table(run_dir, "spool", "profiles")
        traj = _table(run_dir, "codesign", "trajectory")
        opt = traj[(traj.design == spec["spool"]["design"]) & (traj.trajectory == spec["spool"]["trajectory"])]
        lim = _table(run_dir, "codesign", "limits").set_index("name")
        worst = []
        for (j, side), g in prof.groupby(["joint", "spool"]):
            q = opt[opt.joint == int(lim.loc[j, "joint"])].q
            n = settings[j]["reduction_ratio"]
            phi = g.phi.to_numpy()
            lo, hi = (n * q.min(), n * q.max()) if side == "variable" else (-n * q.max(), -n * q.min())
            lo, hi = max(lo, phi[0]), min(hi, phi[-1])
            worst.append(manufacture.wrap_convex(phi, g.x.to_numpy(), g.y.to_numpy(), phi_visited=(lo, hi)).value)
        _same(problems, "spool.wrap_convex", checks["wrap_convex"], float(min(worst)))
        _status(problems, "spool.wrap_convex", checks["wrap_convex"], min(worst) < checks["wrap_convex"].limit)
    if "friction_torque_error" in checks:
        fr = _table(run_dir, "spool", "friction")
        err = max(float(np.max(np.maximum(np.abs(g.winding_torque - g.target_torque), np.abs(g.unwinding_torque - g.target_torque)))
                        / np.max(np.abs(g.target_torque))) for _, g in fr.groupby("joint"))
        _same(problems, "spool.friction_torque_error", checks["friction_torque_error"], err, rel=1e-12)
        _status(problems, "spool.friction_torque_error", checks["friction_torque_error"], err > checks["friction_torque_error"].limit)
    if "stl_watertight" in checks:  # from the STL files themselves, through a mesh of our own
        holes = max(_open_edges((run_dir / "spool" / f).read_bytes()) for f in (p.name for p in (run_dir / "spool").glob("*_*able.stl")))
        _same(problems, "spool.stl_watertight", checks["stl_watertight"], float(holes))
        _status(problems, "spool.stl_watertight", checks["stl_watertight"], holes > 0)
    if "torque_error" in checks:
        worst = max(float(np.max(np.abs(g.realised_torque - g.target_torque)) / np.max(np.abs(g.target_torque))) for _, g in val.groupby("joint"))
        _same(problems, "spool.torque_error", checks["torque_error"], worst, rel=1e-6)
        _status(problems, "spool.torque_error", checks["torque_error"], worst > checks["torque_error"].limit)


def _open_edges(stl: bytes) -> int:
    """Edges of an STL's triangles not shared by exactly two of them in opposite directions (0: watertight)."""
    tri, _ = stl_mesh(stl)
    V, idx = np.unique(np.round(tri.reshape(-1, 3), 9), axis=0, return_inverse=True)  # the file's float32 corners, merged
    F = idx.reshape(-1, 3)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    _, inverse, count = np.unique(np.sort(e, axis=1), axis=0, return_inverse=True, return_counts=True)
    forward = np.bincount(inverse.ravel(), weights=(e[:, 0] < e[:, 1]).astype(float), minlength=count.size)
    return int(np.sum((count != 2) | (forward != 1)))


def _sprung_names(run_dir: Path) -> list[str]:
    lim = _table(run_dir, "codesign", "limits").sort_values("joint")
    return [str(n) for n, s in zip(lim.name, lim.sprung, strict=True) if s]


_SLIDER = {"slider_force_limit": ("slider_force", True), "slider_speed_limit": ("slider_speed", True),
           "drive_power_limit": ("slider_power_electrical", False)}  # fmt: skip
_LAWS = {"": "emulation", "programmable_": "programmable", "cooptimised_": "cooptimised"}


def _emulation(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "emulation")
    if not checks:
        return
    sched = _table(run_dir, "emulation", "schedule")
    if "emulation_realisable" in checks:
        _unrealisable_emulation(run_dir, spec, checks, problems)
        return
    for prefix, law in _LAWS.items():
        rows = sched[sched.schedule == law]
        for name, (column, absolute) in _SLIDER.items():
            c = checks.get(prefix + name)
            if c is None:
                if len(rows) and name.split("_limit")[0] in ("slider_force", "slider_speed", "drive_power") and _limit_given(spec, name):
                    problems.append(f"emulation.{prefix}{name}: the {law} law has samples and a limit, but no check")
                continue
            v = rows[column].abs().max() if absolute else rows[column].max()
            _same(problems, f"emulation.{prefix}{name}", c, float(v))
            _status(problems, f"emulation.{prefix}{name}", c, float(v) > c.limit * (1 + EMU_LIMIT_RTOL))
    emu = sched[sched.schedule == "emulation"]
    if "emulation_residual" in checks:
        res = float(emu.residual.abs().max())
        _same(problems, "emulation.emulation_residual", checks["emulation_residual"], res)
        _status(problems, "emulation.emulation_residual", checks["emulation_residual"], res > checks["emulation_residual"].limit)
    if "stable_branch" in checks:
        _same(problems, "emulation.stable_branch", checks["stable_branch"], float(emu.k_joint.min()))


def _unrealisable_emulation(run_dir: Path, spec: dict, checks: dict, problems: list[str]) -> None:
    """No emulation exists: no table has rows and no other check is listed; an auto offset failed because the
    co-designed spring never meets the preload on the task, so its samples in the trajectory table may not cross it."""
    rows = {t: len(_table(run_dir, "emulation", t)) for t in ("schedule", "nodes", "comparison")}
    if any(rows.values()):
        problems.append(f"emulation.emulation_realisable fails, yet its tables have rows: {rows}")
    if set(checks) != {"emulation_realisable"}:
        problems.append(f"emulation.emulation_realisable fails, yet the emulation has other checks: {sorted(checks)}")
    em = spec["emulation"]
    if em["transmission"].get("joint_offset") == "auto":
        lim = _table(run_dir, "codesign", "limits").set_index("name")
        traj = _table(run_dir, "codesign", "trajectory")
        sel = traj[(traj.design == em["design"]) & (traj.trajectory == em["trajectory"]) & (traj.joint == int(lim.loc[em["joint"], "joint"]))]
        gap = sel.w.to_numpy(float) - float(em["transmission"]["preload"])
        if np.any(gap <= 0) and np.any(gap >= 0):
            problems.append("emulation.emulation_realisable fails for want of an angle where w meets the preload, yet the trajectory "
                            "table's w crosses it")


def _limit_given(spec: dict, check_name: str) -> bool:
    key = {"slider_force_limit": "slider_force", "slider_speed_limit": "slider_speed", "drive_power_limit": "drive_power"}[check_name]
    return (spec.get("limits") or {}).get(key) is not None


def _mechanism(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "mechanism")
    if "slider_force_limit" in checks:
        force = float(_table(run_dir, "mechanism", "datasheet_curves").hold_force.abs().max())
        _same(problems, "mechanism.slider_force_limit", checks["slider_force_limit"], force)
        _status(problems, "mechanism.slider_force_limit", checks["slider_force_limit"], force > checks["slider_force_limit"].limit)


def _dynamics(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "dynamics")
    if not checks:
        return
    tasks = _table(run_dir, "dynamics", "tasks")
    on = tasks[tasks.in_range]
    if "drive_power_limit" in checks:
        peak = float(on.power.abs().max())
        _same(problems, "dynamics.drive_power_limit", checks["drive_power_limit"], peak)
        _status(problems, "dynamics.drive_power_limit", checks["drive_power_limit"], peak > checks["drive_power_limit"].limit)
    if "slider_force_limit" in checks:
        force = float(tasks.motor_force.abs().max())
        _same(problems, "dynamics.slider_force_limit", checks["slider_force_limit"], force)
        _status(problems, "dynamics.slider_force_limit", checks["slider_force_limit"], force > checks["slider_force_limit"].limit)
    if "stance_deflection" in checks:
        dq = float(on[on.task == "stance"].q.abs().max())
        _same(problems, "dynamics.stance_deflection", checks["stance_deflection"], dq)
        _status(problems, "dynamics.stance_deflection", checks["stance_deflection"], dq > checks["stance_deflection"].limit)
    if "swing_flexion" in checks:
        swing = tasks[tasks.task == "swing"]
        c = checks["swing_flexion"]
        if swing.in_range.all():
            flex = float(swing.q.max())
            _same(problems, "dynamics.swing_flexion", c, flex)
            _status(problems, "dynamics.swing_flexion", c, flex < c.limit)
        elif np.isfinite(c.value):
            problems.append("dynamics.swing_flexion: the swing ran past the map, yet the check reports a flexion as a number")


def _validate(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "validate")
    if not checks:
        return
    summary = _table(run_dir, "validate", "summary")
    if "nominal_tracking" in checks:
        worst = float(summary[summary["sample"] == 0].tracking_peak.max())
        _same(problems, "validate.nominal_tracking", checks["nominal_tracking"], worst)
    if "saving_retained" in checks:
        none = summary[summary.design == "none"].set_index("sample")
        nl = summary[summary.design == "nonlinear"].set_index("sample")
        kept = (none.simulated_C - nl.simulated_C) / float(none.predicted_C.iloc[0] - nl.predicted_C.iloc[0])
        kept = kept[kept.index > 0] if len(kept) > 1 else kept  # the perturbed samples
        c = checks["saving_retained"]
        _same(problems, "validate.saving_retained", c, float(np.median(kept)))
        _status(problems, "validate.saving_retained", c, float(np.median(kept)) < c.limit)


def _drive(run_dir: Path, spec: dict, problems: list[str]) -> None:
    checks = _checks(run_dir, "codesign")
    if "motor_rating" in checks:
        drive = _table(run_dir, "codesign", "drive")
        sel = drive[(drive.design == "nonlinear") & (drive.trajectory == _codesigned(run_dir)) & drive.rated]
        worst = float((sel.rms_motor_torque / sel.continuous_torque).max())
        _same(problems, "codesign.motor_rating", checks["motor_rating"], worst)
        _status(problems, "codesign.motor_rating", checks["motor_rating"], worst > 1.0)


def rederive(run_dir: str | Path) -> list[str]:
    """One line per limit-type check of the run whose verdict or value disagrees with its tables (module docstring)."""
    run_dir = Path(run_dir)
    import yaml

    spec = yaml.safe_load((run_dir / "spec.yaml").read_text())  # the resolved spec: every default written out
    problems: list[str] = []
    for part in (_codesign, _drive, _spool, _emulation, _mechanism, _dynamics, _validate):
        part(run_dir, spec, problems)
    return problems
