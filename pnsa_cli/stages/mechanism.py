"""Mechanism stage: the exact large-deflection PNSA (Braun 2018, Sec. IV-A/B, (17)-(21), (24)-(25)).

The elastica and cam models with continuation: the torque family, the stiffness at the origin,
every equilibrium and its stability, the quasi-static down/up slider sweeps (hysteresis) and a
datasheet after Grioli et al. 2015.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms import closed_form as cf
from pnsa_cli.mechanisms.cam import cam_state, k_II3_energy
from pnsa_cli.mechanisms.composite import CompositeModel
from pnsa_cli.mechanisms.datasheet import datasheet
from pnsa_cli.mechanisms.equilibria import equilibria, hysteresis_sweep
from pnsa_cli.mechanisms.leaf_spring import k_I1_beam_column
from pnsa_cli.papers import braun2018
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.actuator import calibrated_params
from pnsa_cli.stages.common import PaperValue, Stage, design_outcome, reproduction_table


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Exact large-deflection PNSA: torque family, stiffness at the origin, equilibria, hysteresis, datasheet."""
    m = spec.mechanism
    p, c = calibrated_params(inputs["calibration"])
    model = CompositeModel(p, c, tau_0=m.imperfection_torque, fe_reading=m.fe_reading)
    q = np.linspace(-m.q_max, m.q_max, m.q_points)
    q_m = np.linspace(0.0, m.q_m_max, m.q_m_points)
    family = model.family(q, q_m, progress=progress("exact torque family"))
    if not family.converged.all():
        bad = np.argwhere(~family.converged)[0]
        raise NumericsError(f"leaf elastica did not converge at q_m = {q_m[bad[0]]:.4g}, q = {q[bad[1]]:.4g} rad")
    g = np.linspace(0.0, m.q_m_max, m.stiffness_points)
    k_exact = np.asarray(model.k_a_origin(g), dtype=float)
    k_neg_exact = float(cam_state(0.0, c).k_II)
    sweep_q_m = np.linspace(0.0, m.q_m_max, m.sweep_points)
    q_half = np.linspace(0.0 if m.unilateral else -m.q_max, m.q_max, m.q_points)
    eq_family = model.family(q_half, sweep_q_m, progress=progress("equilibrium family"))
    eq = equilibria(model, sweep_q_m, q_max=m.q_max, n_q=m.q_points, unilateral=m.unilateral, family=eq_family)
    sweep = hysteresis_sweep(model, sweep_q_m[::-1], q_max=m.q_max, unilateral=m.unilateral, family=eq_family)
    sheet = datasheet(
        p, c, q_m_max=m.q_m_max, settings=tuple(m.datasheet_settings), q_max=m.q_max, n_q=m.q_points, n_qm=m.q_m_points,
        progress=progress("datasheet"),
        model=model,
        equilibria_set=eq,  # the same equilibria (with the joint's stop or without), not solved a second time
    )
    tables = {
        "curves": _mechanism_curves(family, p, c),
        "cam": _cam_table(cam_state(q, c)),
        "stiffness": _mechanism_stiffness(g, k_exact, k_neg_exact, p, c),
        "equilibria": _equilibria_table(eq, sweep, m.unilateral),
        "datasheet": _datasheet_table(sheet, m.unilateral),
        "datasheet_curves": _datasheet_curves(sheet),
    }
    metrics = _mechanism_metrics(family, eq, sweep, sheet, p, c, k_exact)
    targeted = set(inputs["calibration"].tables["targets"].frame["target"])  # a calibrated match proves nothing

    def fitted(target: str) -> str:
        return "fitted" if target in targeted else "prediction"

    tables["reproduction"] = reproduction_table(
        [
            PaperValue.of(braun2018.K_ORIGIN_MIN, sheet.k_total_min, quantity="minimum stiffness at the origin k_a(0, 0), exact model",
                          kind=fitted("k_a_origin_qm_zero")),
            *(
                [PaperValue.of(braun2018.Q_M0, eq.q_m0_exact, quantity="mode switch q_m0, exact model", kind=fitted("q_m0"))]
                if eq.q_m0_exact is not None
                else []
            ),
            PaperValue.of(
                braun2018.MAX_FLEXION,
                eq.q_eq_max,
                "the paper's 60 deg is the loaded knee of Fig. 8 (loads not given); this is the bare actuator's static equilibrium",
                kind="shape",
                quantity="largest equilibrium flexion (static, exact model)",
            ),
            PaperValue.of(braun2018.MOTOR_FORCE_AT_ORIGIN, sheet.motor_force_at_origin_max, tolerance=1e-9),
        ]
    )
    notes, checks = _mechanism_notes(eq, sweep, sheet, p), _checks(eq, sweep, sheet, m, spec.limits)
    files = {}
    if m.cam_part is not None:  # the cam plate of (24) to cut or print (issue 26)
        made, why = design_outcome(lambda: _cam_files(c, m.cam_part))
        if made is None:
            checks.append(Check("cam_part_buildable", "fail", f"no cam plate can be cut as specified: {why}", 1.0, 0.0, "1"))
        else:
            files = made
            notes.append(f"Cam plate (24): R = {c.R * 1e3:.3g} mm circle centred {0.625 * c.R * 1e3:.3g} mm from the axis, "
                         f"{m.cam_part.thickness * 1e3:.3g} mm thick, bore {m.cam_part.bore.diameter * 1e3:.3g} mm ({m.cam_part.bore.key}): "
                         "cam.step and cam.stl in mm")  # fmt: skip
    return StageOutput(tables=tables, metrics=metrics, notes=notes, checks=checks, files=files)


def _cam_files(c: cf.CamParams, cam_part) -> dict[str, bytes]:
    """STEP and STL of the PNSA's cam plate (Braun 2018, (24): a circle of radius R centred 5R/8 from the axis)."""
    from pnsa_cli.spool import solid
    from pnsa_cli.spool.part import Bore

    b = cam_part.bore
    body = solid.cam_solid(c, cam_part.thickness, Bore(b.diameter, b.key, b.depth, b.width))
    return {"cam.step": solid.step_bytes(body), "cam.stl": solid.stl_bytes(body, cam_part.mesh_tolerance)}


def _mechanism_curves(f, p: cf.LeafParams, c: cf.CamParams) -> Table:
    rows = []
    n_qm, n_q = f.f_a.shape
    QM, Q = np.meshgrid(f.q_m, f.q, indexing="ij")
    zeros = np.zeros_like(Q)
    exact = {
        "positive": (f.f_I, f.k_I, f.F_m),
        "negative": (f.f_II, f.k_II, zeros),
        "composite": (f.f_a, f.k_a, f.F_m),
    }
    k1 = cf.k_I1(QM, p)
    k3 = cf.k_I3(QM, p)
    analytic = {
        "positive": (-k1 * Q + k3 * Q**3, k1 - 3 * k3 * Q**2),
        "negative": (-cf.k_II1(c) * Q + cf.k_II3(c) * Q**3, cf.k_II1(c) - 3 * cf.k_II3(c) * Q**2 + zeros),
    }
    analytic["composite"] = (analytic["positive"][0] + analytic["negative"][0], analytic["positive"][1] + analytic["negative"][1])
    for name, (torque, stiffness, force) in exact.items():
        rows.append(_curve_block("exact", name, QM, Q, torque, stiffness, force, True, f.converged))
    for name, (torque, stiffness) in analytic.items():
        rows.append(_curve_block("analytic", name, QM, Q, torque, stiffness, np.full_like(Q, np.nan), False, np.ones_like(Q, bool)))
    frame = pd.concat(rows, ignore_index=True)
    units = {
        "model": "exact|analytic",
        "mechanism": "positive|negative|composite",
        "q_m": "1",
        "q": "rad",
        "torque": "Nm",
        "stiffness": "Nm/rad",
        "motor_force": "N",
        "motor_force_modelled": "bool",
        "converged": "bool",
    }
    return Table(frame, units, "torque-deflection families; motor_force only where motor_force_modelled (exact model)")


def _curve_block(model, mechanism_name, QM, Q, torque, stiffness, force, modelled, converged) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "model": model, "mechanism": mechanism_name, "q_m": QM.ravel(), "q": Q.ravel(),
            "torque": np.asarray(torque, float).ravel(), "stiffness": np.asarray(stiffness, float).ravel(),
            "motor_force": np.asarray(force, float).ravel(), "motor_force_modelled": modelled,
            "converged": np.asarray(converged, bool).ravel(),
        }
    )  # fmt: skip


def _cam_table(state) -> Table:
    frame = pd.DataFrame(
        {"q": state.q, "f_II": state.f_II, "f_II_printed": state.f_II_printed, "stiffness": state.k_II,
         "theta_1": state.theta_1, "theta_2": state.theta_2, "compression": state.c, "energy": state.V}
    )  # fmt: skip
    units = {
        "q": "rad",
        "f_II": "Nm",
        "f_II_printed": "Nm",
        "stiffness": "Nm/rad",
        "theta_1": "rad",
        "theta_2": "rad",
        "compression": "m",
        "energy": "J",
    }
    return Table(frame, units, "exact cam mechanism (24)-(25): energy-consistent and printed moment, contact angles, compression")


def _mechanism_stiffness(g, k_exact, k_neg_exact, p, c) -> Table:
    k_I1 = cf.k_I1(g, p)
    frame = pd.concat(
        [
            pd.DataFrame({"q_m": g, "model": "exact", "k_positive": k_exact - k_neg_exact, "k_negative": k_neg_exact, "k_total": k_exact}),
            pd.DataFrame({"q_m": g, "model": "analytic", "k_positive": k_I1, "k_negative": cf.k_II1(c), "k_total": k_I1 + cf.k_II1(c)}),
        ],
        ignore_index=True,
    )
    units = {"q_m": "1", "model": "exact|analytic", "k_positive": "Nm/rad", "k_negative": "Nm/rad", "k_total": "Nm/rad"}
    return Table(frame, units, "stiffness at the origin q = 0 of each mechanism")


def _branch(q_star, at_stop):
    return np.where(at_stop | (np.abs(q_star) < 1e-9), "origin", np.where(q_star > 0, "positive", "negative"))


def _equilibria_table(eq, sweep, unilateral: bool) -> Table:
    """Static equilibria, a 'beyond' row where the joint runs past the modelled range, and the sweeps.

    A joint pushed past q_max (static: f_a > 0 at the range end; sweep: it flowed to the end) has no
    equilibrium the model can name: its row is flagged beyond_range, with q_eq and stiffness NaN,
    never the range edge written as if it were an equilibrium.
    """
    static = pd.DataFrame(
        {"q_m": eq.q_m, "q_eq": eq.q_star, "stiffness": eq.k_a, "stable": eq.stable, "branch": _branch(eq.q_star, eq.at_stop),
         "sweep": "static", "step": -1, "jumped": False, "beyond_range": False}
    )  # fmt: skip
    out = eq.q_m_grid[~_has_stable(eq)]  # no stable equilibrium on the range: the joint ends beyond it
    beyond = pd.DataFrame(
        {"q_m": out, "q_eq": np.nan, "stiffness": np.nan, "stable": False, "branch": "beyond", "sweep": "static", "step": -1,
         "jumped": False, "beyond_range": True}
    )  # fmt: skip
    if len(beyond):
        static = pd.concat([static, beyond], ignore_index=True).sort_values("q_m", kind="stable", ignore_index=True)
    direction = np.where(sweep.direction > 0, "up", "down")
    end = np.asarray(sweep.hit_range_end, bool)
    swept = pd.DataFrame(
        {"q_m": sweep.q_m, "q_eq": np.where(end, np.nan, sweep.q), "stiffness": np.where(end, np.nan, sweep.k_a),
         # stable: restoring there, or held by the unilateral stop at the origin; a joint that ran to the range end is not
         "stable": ((sweep.k_a > 0) | (unilateral & (np.abs(sweep.q) < 1e-9))) & ~end,
         "branch": np.where(end, "beyond", _branch(sweep.q, np.zeros(sweep.q.size, bool))), "sweep": direction,
         "step": np.arange(sweep.q.size), "jumped": sweep.jumped, "beyond_range": end}
    )  # fmt: skip
    frame = pd.concat([static, swept], ignore_index=True)
    units = {
        "q_m": "1",
        "q_eq": "rad",
        "stiffness": "Nm/rad",
        "stable": "bool",
        "branch": "origin|positive|negative|beyond",
        "sweep": "static|down|up",
        "step": "1",
        "jumped": "bool",
        "beyond_range": "bool",
    }
    return Table(
        frame,
        units,
        "equilibria of the exact composite model; quasi-static slider sweeps down then up; beyond_range: the joint runs "
        "past the modelled deflection range (q_eq and stiffness NaN there)",
    )


def _has_stable(eq) -> np.ndarray:
    """Per slider setting of the grid: does a stable equilibrium exist within the modelled range?"""
    return np.array([bool(np.any(eq.stable[eq.q_m == qm])) for qm in eq.q_m_grid])


def _checks(eq, sweep, sheet, m, limits) -> list[Check]:
    """A stable equilibrium at every slider setting (fail), and the slider force within the drive's limit."""
    grid = eq.q_m_grid
    has_stable = _has_stable(eq)
    missing = grid[~has_stable]
    span = f"±{m.q_max:g} rad" if not m.unilateral else f"[0, {m.q_max:g}] rad"
    if missing.size == 0:
        checks = [Check("stable_equilibrium_everywhere", "pass",
                        f"every one of the {grid.size} slider settings in [0, {grid[-1]:.3g}] has a stable equilibrium within {span}",
                        0.0, 0.0, "1")]  # fmt: skip
    else:
        runs = _ranges(grid, ~has_stable)
        checks = [Check(
            "stable_equilibrium_everywhere", "fail",
            f"no stable equilibrium within {span} for q_m in {runs} ({missing.size} of {grid.size} slider settings): the joint "
            "runs to the end of its modelled range there",
            float(missing.size), 0.0, "1",
        )]  # fmt: skip
    if limits.slider_force is not None:
        peak = float(sheet.max_hold_force)
        ok = peak <= limits.slider_force
        checks.append(Check(
            "slider_force_limit", "pass" if ok else "fail",
            f"the slider must hold up to {peak:.3g} N over the datasheet's deflections ({'within' if ok else 'beyond'} the drive's "
            f"{limits.slider_force:g} N, limits.slider_force)",
            peak, float(limits.slider_force), "N",
        ))  # fmt: skip
    return checks


def _ranges(grid: np.ndarray, mask: np.ndarray) -> str:
    """The stretches of grid where mask holds, as '[0, 0.15], [0.6, 0.7]'."""
    parts, start = [], None
    for i, flag in enumerate(mask):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == mask.size - 1):
            stop = i if flag else i - 1
            parts.append(f"[{grid[start]:.3g}, {grid[stop]:.3g}]" if stop > start else f"{{{grid[start]:.3g}}}")
            start = None
    return ", ".join(parts)


def _datasheet_table(s, unilateral: bool) -> Table:
    # the largest stable deflection is the joint's: on q >= 0 against its stop, or on either side without one
    deflection = ("largest stable equilibrium deflection (unilateral joint)" if unilateral
                  else "largest stable equilibrium deflection |q| (no joint stop: either side)")
    rows = [
        ("stiffness at the origin, min", s.k_origin_min, "Nm/rad"),
        ("stiffness at the origin, max", s.k_origin_max, "Nm/rad"),
        ("slider range modelled", float(s.q_m_grid[-1]), "1"),
        ("passive deflection range, min", s.deflection_range[0], "rad"),
        ("passive deflection range, max", s.deflection_range[1], "rad"),
        ("maximum torque", s.max_torque, "Nm"),
        ("motor force to hold a deflection, max", s.max_hold_force, "N"),
        ("motor force to change stiffness at the origin, max", s.motor_force_at_origin_max, "N"),
        ("bifurcation point q_m0 (exact)", np.nan if s.q_m0_exact is None else s.q_m0_exact, "1"),
        ("bifurcation point q_m0 (analytic, C.3)", np.nan if s.q_m0_analytic is None else s.q_m0_analytic, "1"),
        (deflection, s.q_eq_max, "rad"),
    ]
    frame = pd.DataFrame(rows, columns=["quantity", "value", "unit"])
    frame["available"] = np.isfinite(frame["value"])
    return Table(
        frame,
        {"quantity": "", "value": "see unit", "unit": "", "available": "bool"},
        "actuator datasheet after Grioli et al. 2015 (value NaN where not available)",
    )


def _datasheet_curves(s) -> Table:
    QM, Q = np.meshgrid(s.q_m_settings, s.q, indexing="ij")
    frame = pd.DataFrame(
        {"q_m": QM.ravel(), "q": Q.ravel(), "torque": np.asarray(s.torque).ravel(), "hold_force": np.asarray(s.hold_force).ravel()}
    )
    frame["converged"] = np.isfinite(frame["torque"])
    return Table(
        frame,
        {"q_m": "1", "q": "rad", "torque": "Nm", "hold_force": "N", "converged": "bool"},
        "datasheet torque-deflection and holding motor force at the chosen slider settings",
    )


def _switch_points(sweep) -> tuple[float, float]:
    """Slider positions where the joint leaves the origin going down and returns to it going up."""
    off = np.abs(sweep.q) > 1e-6
    down, up = sweep.direction <= 0, sweep.direction > 0
    leave = sweep.q_m[down & off]
    back = sweep.q_m[up & ~off]
    return (float(leave.max()) if leave.size else np.nan, float(back.min()) if back.size else np.nan)


def _mechanism_metrics(f, eq, sweep, s, p, c, k_exact) -> list[Metric]:
    leave, back = _switch_points(sweep)
    metrics = [
        Metric("a", p.a, "m", "lever arm OA used by the models"),
        Metric("e", p.e, "m", "connector AB used by the models"),
        Metric("k_II1", s.k_II1, "Nm/rad", "cam stiffness at the origin (27)"),
        Metric("k_II3_printed", float(cf.k_II3(c)), "Nm/rad^3", "cam cubic coefficient as printed in (26)"),
        Metric("k_II3_corrected", k_II3_energy(c), "Nm/rad^3", "energy-consistent cam cubic coefficient (docs/paper-notes.md)"),
        Metric("k_I1_at_0_printed", float(cf.k_I1(0.0, p)), "Nm/rad", "(23) at q_m = 0"),
        Metric(
            "k_I1_at_0_beam_column", float(k_I1_beam_column(0.0, p)), "Nm/rad", "exact leaf slope at q_m = 0 with the tension's stiffening"
        ),
        Metric("k_total_min", s.k_total_min, "Nm/rad", "exact k_a(0, 0)"),
        Metric("k_total_max", float(k_exact[-1]), "Nm/rad", "exact k_a(0, q_m_max)"),
        Metric("q_eq_max", eq.q_eq_max, "rad", "largest stable equilibrium deflection over the slider range"),
        Metric("slope_error_positive", s.slope_error_positive, "1", "max |exact k_I(0, q_m) / (23) - 1|"),
        Metric("slope_error_negative", s.slope_error_negative, "1", "|exact k_II(0) / (27) - 1|"),
        Metric("motor_force_at_origin_max", s.motor_force_at_origin_max, "N", "max |F_m| at q = 0 over q_m (C.6: zero)"),
        Metric("max_torque", s.max_torque, "Nm", "max |f_a| over the datasheet curves"),
        Metric("converged_fraction", float(f.converged.mean()), "1", "family points where the elastica converged"),
        Metric("newton_iterations", float(f.newton_iterations), "1", "total Newton iterations of the family"),
    ]
    if eq.q_m0_exact is not None:
        metrics.append(Metric("q_m0_exact", eq.q_m0_exact, "1", "root of the exact k_a(0, q_m)"))
    if s.q_m0_analytic is not None:
        metrics.append(Metric("q_m0_analytic", s.q_m0_analytic, "1", "C.3 closed form"))
    if np.isfinite(leave):
        metrics.append(Metric("mode_switch_down", leave, "1", "slider position where the joint leaves the origin, sweeping down"))
    if np.isfinite(back):
        metrics.append(Metric("mode_switch_up", back, "1", "slider position where the joint is back at the origin, sweeping up"))
    if np.isfinite(leave) and np.isfinite(back):
        metrics.append(Metric("mode_switch_hysteresis", back - leave, "1", "up minus down switch position (Sec. V-B)"))
    return metrics


def _mechanism_notes(eq, sweep, s, p) -> list[str]:
    leave, back = _switch_points(sweep)
    notes = [
        f"Models use a = {p.a * 1e3:.2f} mm, e = {p.e * 1e3:.2f} mm (see the calibration stage).",
        f"Exact k_a(0, q_m) spans {s.k_origin_min:.3g} to {s.k_origin_max:.3g} Nm/rad; the closed form (23) differs from the exact "
        f"leaf slope by up to {100 * s.slope_error_positive:.1f} % (tension stiffening the printed formula omits, docs/paper-notes.md).",
    ]
    if eq.q_m0_exact is None:
        notes.append("The exact origin never loses stability on the modelled slider range.")
    else:
        notes.append(
            f"The exact origin loses stability below q_m0 = {eq.q_m0_exact:.4f}; largest stable deflection {np.degrees(eq.q_eq_max):.1f} deg."
        )
    if np.isfinite(leave):
        notes.append(
            f"Sweeping the slider down the joint leaves the origin at q_m = {leave:.3f}"
            + (
                f" and is back at it at q_m = {back:.3f} sweeping up (hysteresis {back - leave:.3f})."
                if np.isfinite(back)
                else " and does not return on the way up."
            )
        )
    return notes


STAGE = Stage(
    name="mechanism",
    run=run,
    figures="pnsa_cli.report.figures.mechanism",
    section="mechanism",
    reads=("mechanism", "limits.slider_force"),
    needs=("calibration",),
    tables=("curves", "cam", "stiffness", "equilibria", "datasheet", "datasheet_curves", "reproduction"),
    key_metrics=("q_m0_exact", "q_eq_max"),
)
