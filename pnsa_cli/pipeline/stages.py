"""Stages: thin adapters from a validated spec section to the numerics and back to tables.

A stage takes the spec, the outputs of the stages it needs and a progress factory, converts spec
values to plain floats and arrays, calls pure numeric functions, and returns a StageOutput. It reads
and writes no files and prints nothing; the runner does that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pnsa_cli import tolerances as tol
from pnsa_cli.dynamics import knee, models, power, sea_stability, step
from pnsa_cli.dynamics.tables import sea_stability_columns, step_columns, task_columns
from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms import calibration as cal
from pnsa_cli.mechanisms import closed_form as cf
from pnsa_cli.mechanisms import pnsa
from pnsa_cli.mechanisms.actuators import sea_bound_contact, sea_bound_free
from pnsa_cli.mechanisms.cam import cam_state, k_II3_energy
from pnsa_cli.mechanisms.composite import CompositeModel
from pnsa_cli.mechanisms.datasheet import datasheet
from pnsa_cli.mechanisms.equilibria import equilibria, hysteresis_sweep
from pnsa_cli.mechanisms.leaf_spring import k_I1_beam_column
from pnsa_cli.spec import CALIBRATION_PARAMETERS, Actuator, Spec
from pnsa_cli.tracking.store import Metric, StageOutput, Table


@dataclass(frozen=True)
class PaperValue:
    """One number of a paper that a stage reproduces."""

    source: str  # "Braun 2018, C.5"
    quantity: str
    paper: float
    ours: float
    unit: str
    note: str = ""


def reproduction_table(rows: list[PaperValue]) -> Table:
    """The rows a stage contributes to runs/reproduction.md: the paper's value, ours, the difference."""
    frame = pd.DataFrame(
        {
            "source": [r.source for r in rows],
            "quantity": [r.quantity for r in rows],
            "paper": pd.Series([r.paper for r in rows], dtype="float64"),
            "ours": pd.Series([r.ours for r in rows], dtype="float64"),
            "unit": [r.unit for r in rows],
            "abs_diff": pd.Series([r.ours - r.paper for r in rows], dtype="float64"),
            "rel_diff": pd.Series([(r.ours - r.paper) / abs(r.paper) if r.paper != 0 else np.nan for r in rows], dtype="float64"),
            "rel_diff_defined": pd.Series([r.paper != 0 for r in rows], dtype="bool"),  # NaN where the paper's value is 0
            "note": [r.note for r in rows],
        }
    )
    units = {c: "" for c in frame.columns} | {
        "paper": "see unit",
        "ours": "see unit",
        "abs_diff": "see unit",
        "rel_diff": "1",
        "rel_diff_defined": "bool",
    }
    return Table(frame, units, "numbers of the papers this stage reproduces")


def leaf_params(actuator: Actuator) -> cf.LeafParams:
    return cf.LeafParams(
        L0=actuator.leaf.L0,
        E=actuator.leaf.E,
        I=actuator.leaf.I,
        k_e=actuator.extension_spring.k_e,
        F_e0=actuator.extension_spring.F_e0,
        a=actuator.a,
        e=actuator.e,
    )


def cam_params(actuator: Actuator) -> cf.CamParams:
    return cf.CamParams(R=actuator.cam.R, r=actuator.cam.r, k_c=actuator.cam.k_c)


def actuator_values(actuator: Actuator) -> dict[str, float]:
    """The actuator's parameters by their symbol, SI (the calibration's parameter names)."""
    return {
        "L0": actuator.leaf.L0, "E": actuator.leaf.E, "I": actuator.leaf.I,
        "k_e": actuator.extension_spring.k_e, "F_e0": actuator.extension_spring.F_e0,
        "a": actuator.a, "e": actuator.e,
        "R": actuator.cam.R, "r": actuator.cam.r, "k_c": actuator.cam.k_c,
    }  # fmt: skip


TARGET_UNITS = {"k_a_origin_qm_zero": "Nm/rad", "q_m0": "1", "stiffness_log_slope": "1", "q_eq_at_qm_zero": "rad", "lever_size": "m"}


def calibrated_params(calibration_output: StageOutput) -> tuple[cf.LeafParams, cf.CamParams]:
    """Leaf and cam parameters as the calibration stage resolved them (spec values or fitted)."""
    frame = calibration_output.tables["parameters"].frame
    v = dict(zip(frame["parameter"], frame["value"].astype(float), strict=True))
    return (
        cf.LeafParams(L0=v["L0"], E=v["E"], I=v["I"], k_e=v["k_e"], F_e0=v["F_e0"], a=v["a"], e=v["e"]),
        cf.CamParams(R=v["R"], r=v["r"], k_c=v["k_c"]),
    )


def calibration(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Actuator parameters for every later stage: the spec's, with unknowns fitted to reported targets."""
    values = actuator_values(spec.actuator)
    setup = spec.calibration
    if setup is None:
        rows = [(n, v, "spec", np.nan, np.nan) for n, v in values.items()]
        return StageOutput(
            tables={"parameters": _parameter_table(rows), "targets": _target_table([], {})},
            metrics=[Metric(n, v, CALIBRATION_PARAMETERS[n], "actuator parameter (from the spec)") for n, v in values.items()],
            notes=["No calibration: every actuator parameter is the spec's value."],
        )
    result = cal.calibrate(
        values,
        [cal.Unknown(u.name, u.lower, u.upper, u.initial) for u in setup.unknowns],
        [cal.Target(t.name, t.wanted, t.weight) for t in setup.targets],
        model=setup.model,
        met_tolerance=setup.tolerance,
        plausible_length=setup.plausible_length,
        progress=progress("calibration (least squares)"),
    )
    bounds = {u.name: (u.lower, u.upper) for u in setup.unknowns}
    rows = [
        (n, result.values.get(n, v), "calibrated" if n in result.values else "spec", *bounds.get(n, (np.nan, np.nan)))
        for n, v in values.items()
    ]
    sources = {t.name: t.source for t in setup.targets}
    metrics = [Metric(n, float(r[1]), CALIBRATION_PARAMETERS[n], f"actuator parameter ({r[2]})") for n, r in zip(values, rows, strict=True)]
    metrics += [
        Metric("calibration_cost", result.cost, "1", "half the sum of squared weighted relative residuals"),
        Metric("calibration_targets_met", float(result.targets_met), "bool", f"every target within {setup.tolerance:g} relative"),
        Metric("calibration_plausible", float(result.plausible), "bool", "every fitted length within the plausible size"),
    ]
    metrics += [Metric(f"target_{t.name}", t.achieved, TARGET_UNITS[t.name], f"achieved (wanted {t.wanted:g})") for t in result.targets]
    fitted = ", ".join(f"{n} = {v:.4g} {CALIBRATION_PARAMETERS[n]}" for n, v in result.values.items())
    notes = [
        f"Calibrated with the {setup.model} model: {fitted} ({result.n_evaluations} model evaluations; optimiser: {result.message})."
        + (" The exact model here uses the 'pull_in' extension-spring reading and no imperfection torque." if setup.model == "exact" else ""),
        "Targets "
        + ("are met together" if result.targets_met else "cannot all be met")
        + (
            " with physically plausible geometry."
            if result.plausible
            else ", but only with implausible geometry (a fitted length beyond the plausible size): "
            "the reported figures are not mutually consistent for a compact mechanism."
        ),
    ]
    return StageOutput(
        tables={
            "parameters": _parameter_table(rows),
            "targets": _target_table(list(result.targets), sources, setup.tolerance),
            "reproduction": reproduction_table(
                [
                    PaperValue(
                        f"Braun 2018, {sources[t.name] or t.name}",
                        f"calibration target {t.name}",
                        t.wanted,
                        t.achieved,
                        TARGET_UNITS[t.name],
                        f"fitted: {setup.model} model, {', '.join(result.values)} calibrated to it",
                    )
                    for t in result.targets
                ]
            ),
        },
        metrics=metrics,
        notes=notes,
    )


def _parameter_table(rows) -> Table:
    frame = pd.DataFrame(rows, columns=["parameter", "value", "source", "lower", "upper"])
    frame["unit"] = [CALIBRATION_PARAMETERS[n] for n in frame["parameter"]]
    frame = frame[["parameter", "value", "unit", "source", "lower", "upper"]].astype(
        {"value": "float64", "lower": "float64", "upper": "float64"}
    )
    units = {"parameter": "", "value": "see unit", "unit": "", "source": "spec|calibrated", "lower": "see unit", "upper": "see unit"}
    return Table(frame, units, "actuator parameters used downstream; lower/upper only for calibrated ones (NaN otherwise)")


def _target_table(targets, sources, tolerance: float = 0.1) -> Table:
    frame = pd.DataFrame(
        {
            "target": pd.Series([t.name for t in targets], dtype="object"),
            "wanted": pd.Series([t.wanted for t in targets], dtype="float64"),
            "achieved": pd.Series([t.achieved for t in targets], dtype="float64"),
            "weight": pd.Series([t.weight for t in targets], dtype="float64"),
            "residual": pd.Series([t.residual for t in targets], dtype="float64"),
            "met": pd.Series([abs(t.achieved - t.wanted) <= tolerance * (abs(t.wanted) or 1.0) for t in targets], dtype="bool"),
            "source": pd.Series([sources.get(t.name, "") for t in targets], dtype="object"),
        }
    )
    units = {
        "target": "",
        "wanted": "target's unit",
        "achieved": "target's unit",
        "weight": "1",
        "residual": "1",
        "met": "bool",
        "source": "",
    }
    return Table(frame, units, "calibration targets: wanted, achieved, weighted relative residual")


def analytic(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Analytic PNSA model (Braun 2018, Sections III-IV): closed-form stiffness, C.1-C.5, minimal model."""
    settings = spec.analytic
    p, c = calibrated_params(inputs["calibration"])
    given = settings.minimal
    minimal = pnsa.MinimalCoefficients(given.k_0, given.k_1, given.k_3, None) if given else None
    model = pnsa.analyse(
        p,
        c,
        q_m=np.linspace(0.0, settings.q_m_max, settings.q_m_points),
        curves_q_m=np.array(settings.q_m_curves),
        curves_q=np.linspace(-settings.q_max, settings.q_max, settings.q_points),
        minimal=minimal,
    )
    progress("analytic model")(1, 1)
    return StageOutput(
        tables=_analytic_tables(model),
        metrics=_analytic_metrics(model),
        notes=_analytic_notes(model),
    )


def _analytic_tables(m: pnsa.AnalyticPNSA) -> dict[str, Table]:
    n = m.q_m.size
    stiffness = pd.DataFrame(
        {
            "q_m": m.q_m,
            "k_I1": m.k_I1,
            "k_I3": m.k_I3,
            "k_II1": np.full(n, m.k_II1),
            "k_II3": np.full(n, m.k_II3),
            "k_a0": m.k_a0,
            "dk_a0_dq_m": m.dk_a0_dq_m,
            "k_a3": m.k_I3 + m.k_II3,
            "q_eq": m.q_eq,
            "has_nontrivial": m.has_nontrivial,
        }
    )
    stiffness_units = {
        "q_m": "1",
        "k_I1": "Nm/rad",
        "k_I3": "Nm/rad^3",
        "k_II1": "Nm/rad",
        "k_II3": "Nm/rad^3",
        "k_a0": "Nm/rad",
        "dk_a0_dq_m": "Nm/rad",
        "k_a3": "Nm/rad^3",
        "q_eq": "rad",
        "has_nontrivial": "bool",
    }
    qq, ss = np.meshgrid(m.curves_q, m.curves_q_m)
    f_II = np.broadcast_to(m.curves_f_II, qq.shape)
    curves = pd.DataFrame(
        {"q_m": ss.ravel(), "q": qq.ravel(), "f_I": m.curves_f_I.ravel(), "f_II": f_II.ravel(), "f_a": (m.curves_f_I + f_II).ravel()}
    )
    curves_units = {"q_m": "1", "q": "rad", "f_I": "Nm", "f_II": "Nm", "f_a": "Nm"}
    modes = pnsa.minimal_modes(m.minimal, m.q_m)
    minimal = pd.DataFrame(modes)
    minimal_units = {"q_m": "1", "mode": "", "q_eq": "rad", "k_origin": "Nm/rad", "k_eq": "Nm/rad", "q_m0": "1"}
    rows = [
        PaperValue(
            "Braun 2018, C.5",
            "minimum stiffness at the origin k_a(0, q_m=0)",
            -1.9,
            float(m.k_a0[0]),
            "Nm/rad",
            "closed forms (23)+(27) with the lever arms a, e from the calibration stage",
        ),
    ]
    if m.q_m0 is not None:
        rows.append(
            PaperValue(
                "Braun 2018, Sec. V-B",
                "mode switch q_m0 (analytic, C.3)",
                0.6,
                m.q_m0,
                "1",
                "the paper reports equilibrium control for q_m in [0, 0.6]",
            )
        )
    return {
        "stiffness": Table(stiffness, stiffness_units, "closed-form stiffness terms at the origin over the slider range"),
        "curves": Table(curves, curves_units, "small-deflection torque-deflection family (22), (26)"),
        "minimal": Table(minimal, minimal_units, "minimal PNSA model modes over the slider range (Section III)"),
        "reproduction": reproduction_table(rows),
    }


def _analytic_metrics(m: pnsa.AnalyticPNSA) -> list[Metric]:
    below = m.q_m < m.q_m0 if m.q_m0 is not None else np.zeros_like(m.q_m, dtype=bool)
    rel = lambda x, ref: float(np.max(np.abs(x - ref) / np.maximum(np.abs(ref), 1e-12)))  # noqa: E731
    metrics = [
        Metric("k_II1", m.k_II1, "Nm/rad", "cam stiffness at the origin (27)"),
        Metric("k_II3", m.k_II3, "Nm/rad^3", "cam cubic coefficient (26)"),
        Metric("k_I1_min", float(m.k_I1[0]), "Nm/rad", "leaf-spring stiffness at q_m = 0 (23)"),
        Metric("k_total_min", float(m.k_a0[0]), "Nm/rad", "k_a(0, 0): minimum stiffness at the origin (C.5)"),
        Metric("k_total_max", float(m.k_a0[-1]), "Nm/rad", "k_a(0, q_m_max) at the largest tabulated slider position"),
        Metric("has_negative_stiffness", float(m.q_m0 is not None), "bool", "C.3 holds: the origin loses stability below q_m0"),
        Metric("C1_max_abs_torque_at_origin", float(np.max(np.abs(m.f_a_origin))), "Nm", "max over q_m of |f_a(0, q_m)| (C.1)"),
        Metric("C2_min_dk_dq_m", float(np.min(m.dk_a0_dq_m)), "Nm/rad", "min over q_m of (28); C.2 asks > 0"),
        Metric("C2_slope_rel_error", rel(m.dk_a0_dq_m, m.dk_a0_dq_m_numeric), "1", "(28) vs central difference of (23)"),
        Metric("k_a0_rel_error_numeric", rel(m.k_a0, m.k_a0_numeric), "1", "k_I1 + k_II1 vs -df_a/dq at 0 by central difference"),
        *(
            [Metric("C4_max_k_a3_below_q_m0", float(np.max((m.k_I3 + m.k_II3)[below])), "Nm/rad^3", "max of k_I3 + k_II3 for q_m < q_m0; C.4 asks < 0")]
            if below.any()
            else []
        ),
        Metric("minimal_k_0", m.minimal.k_0, "Nm/rad", "minimal model k_0"),
        Metric("minimal_k_1", m.minimal.k_1, "Nm/rad", "minimal model k_1"),
        Metric("minimal_k_3", m.minimal.k_3, "Nm/rad^3", "minimal model k_3"),
    ]
    if m.q_m0 is not None:
        metrics.append(Metric("q_m0_analytic", m.q_m0, "1", "bifurcation slider position, C.3 closed form"))
    if m.q_m0 is not None and m.q_m0_numeric is not None:
        metrics.append(Metric("q_m0_numeric_abs_error", abs(m.q_m0 - m.q_m0_numeric), "1", "C.3 vs Brent root of k_a(0, q_m)"))
    if m.has_nontrivial[0]:
        metrics.append(Metric("q_eq_cubic_at_q_m_0", float(m.q_eq[0]), "rad", "nontrivial equilibrium of the cubic model at q_m = 0"))
    return metrics


def _analytic_notes(m: pnsa.AnalyticPNSA) -> list[str]:
    notes = [
        f"k_a(0, q_m) runs from {m.k_a0[0]:.3g} Nm/rad at q_m = 0 to {m.k_a0[-1]:.3g} Nm/rad at q_m = {m.q_m[-1]:.3g} "
        "(C.5 claims [-1.9, inf) for the prototype)."
    ]
    if m.q_m0 is None:
        notes.append("The origin is stable for every slider position: this design has no negative-stiffness mode (C.3 fails).")
    else:
        notes.append(f"The origin loses stability below q_m0 = {m.q_m0:.4f} (C.3).")
    if m.minimal.expanded_at is not None:
        notes.append(
            f"Minimal model reduced from the prototype at q_m = {m.minimal.expanded_at:.4f}: k_0 = {m.minimal.k_0:.4g}, "
            f"k_1 = {m.minimal.k_1:.4g}, k_3 = {m.minimal.k_3:.4g}."
        )
    return notes


# ----------------------------------------------------------------------------------------------
# Exact mechanism models (Braun 2018, Sec. IV-A, IV-B)


def mechanism(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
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
        p, c, q_m_max=m.q_m_max, settings=tuple(m.datasheet_settings), q_max=m.q_max, n_q=m.q_points, progress=progress("datasheet"),
        model=model,
        equilibria_set=eq if m.unilateral else None,  # the same equilibria, not solved a second time
    )
    tables = {
        "curves": _mechanism_curves(family, p, c),
        "cam": _cam_table(cam_state(q, c)),
        "stiffness": _mechanism_stiffness(g, k_exact, k_neg_exact, p, c),
        "equilibria": _equilibria_table(eq, sweep, m.unilateral),
        "datasheet": _datasheet_table(sheet),
        "datasheet_curves": _datasheet_curves(sheet),
    }
    metrics = _mechanism_metrics(family, eq, sweep, sheet, p, c, k_exact)
    tables["reproduction"] = reproduction_table(
        [
            PaperValue("Braun 2018, C.5", "minimum stiffness at the origin k_a(0, 0), exact model", -1.9, sheet.k_total_min, "Nm/rad"),
            *(
                [PaperValue("Braun 2018, Sec. V-B", "mode switch q_m0, exact model", 0.6, eq.q_m0_exact, "1")]
                if eq.q_m0_exact is not None
                else []
            ),
            PaperValue(
                "Braun 2018, Fig. 8(b)",
                "largest equilibrium flexion (static, exact model)",
                float(np.radians(60.0)),
                eq.q_eq_max,
                "rad",
                "the paper reports knee flexion up to 60 deg",
            ),
            PaperValue("Braun 2018, C.6", "motor force at the origin, max over q_m", 0.0, sheet.motor_force_at_origin_max, "N"),
        ]
    )
    return StageOutput(tables=tables, metrics=metrics, notes=_mechanism_notes(eq, sweep, sheet, p))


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
    static = pd.DataFrame(
        {"q_m": eq.q_m, "q_eq": eq.q_star, "stiffness": eq.k_a, "stable": eq.stable, "branch": _branch(eq.q_star, eq.at_stop),
         "sweep": "static", "step": -1, "jumped": False}
    )  # fmt: skip
    direction = np.where(sweep.direction > 0, "up", "down")
    swept = pd.DataFrame(
        {"q_m": sweep.q_m, "q_eq": sweep.q, "stiffness": sweep.k_a,
         # stable: restoring there, or held by the unilateral stop at the origin; a joint that ran to the range end is not
         "stable": ((sweep.k_a > 0) | (unilateral & (np.abs(sweep.q) < 1e-9))) & ~sweep.hit_range_end,
         "branch": _branch(sweep.q, np.zeros(sweep.q.size, bool)), "sweep": direction, "step": np.arange(sweep.q.size),
         "jumped": sweep.jumped}
    )  # fmt: skip
    frame = pd.concat([static, swept], ignore_index=True)
    units = {
        "q_m": "1",
        "q_eq": "rad",
        "stiffness": "Nm/rad",
        "stable": "bool",
        "branch": "origin|positive|negative",
        "sweep": "static|down|up",
        "step": "1",
        "jumped": "bool",
    }
    return Table(frame, units, "equilibria of the exact composite model; quasi-static slider sweeps down then up")


def _datasheet_table(s) -> Table:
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
        ("largest stable equilibrium deflection (unilateral joint)", s.q_eq_max, "rad"),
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


# ----------------------------------------------------------------------------------------------
# Actuator dynamics (Braun 2018, Secs. II, III, V)


def torque_map_from(mechanism_output: StageOutput) -> models.TorqueMap:
    """The exact composite torque and motor force of the mechanism stage as an interpolated map."""
    frame = mechanism_output.tables["curves"].frame
    rows = frame[(frame["model"] == "exact") & (frame["mechanism"] == "composite")]
    q, q_m = np.unique(rows["q"].to_numpy()), np.unique(rows["q_m"].to_numpy())
    grid = rows.pivot(index="q", columns="q_m", values="torque").loc[q, q_m].to_numpy()
    force = rows.pivot(index="q", columns="q_m", values="motor_force").loc[q, q_m].to_numpy()
    return models.TorqueMap(q, q_m, grid, motor_force=force)


def dynamics(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Step responses of VSA, SEA and PNSA, SEA stability limits, and the knee tasks on the exact PNSA."""
    d = spec.dynamics
    L0 = calibrated_params(inputs["calibration"])[0].L0  # the leaf length the torque map was computed with
    tmap = torque_map_from(inputs["mechanism"])
    stop = knee.JointStop(0.0, d.stop_restitution) if spec.mechanism.unilateral else None  # Section III: q >= 0
    st = d.step
    profile = lambda m: knee.SliderProfile(tuple(m.levels), tuple(m.holds), tuple(m.ramps))  # noqa: E731
    swing_params = knee.SwingParams(m=d.swing.mass, l=d.swing.com_distance, thigh_angle=d.swing.thigh_angle, b=d.swing.damping, L0=L0,
                                    efficiency=d.efficiency, profile=profile(d.swing.slider))  # fmt: skip
    steps = [
        step.vsa_step(models.VSAParams(st.alpha, st.beta, st.k_0, st.k_1), st.q_d, st.k_d, st.t_end, d.samples),
        step.sea_step(models.SEAParams(st.alpha, st.beta, st.k_0), st.q_d, st.k_d, st.t_end, d.samples),
        step.pnsa_map_step(tmap, st.alpha, st.beta, st.q_m_start, st.q_m_end, st.t_end,
                            q0=tol.DYN_PNSA_STEP_Q0, J=swing_params.inertia, n=d.samples),
    ]
    progress("step responses")(1, 1)
    sea = sea_stability.sea_stability_table(d.sea_grid.alpha, d.sea_grid.beta, d.sea_grid.k_0, progress=progress("SEA stability grid"))
    stance = knee.simulate_stance(
        tmap,
        knee.StanceParams(m=d.stance.mass, l=d.stance.com_distance, M_ext=d.stance.extra_moment, b=d.stance.damping, L0=L0,
                          efficiency=d.efficiency, profile=profile(d.stance.slider)),
        n=d.samples, progress=progress("stance task"), stop=stop,
    )  # fmt: skip
    swing = knee.simulate_swing(tmap, swing_params, n=d.samples, progress=progress("swing task"), stop=stop)
    km = power.knee_metrics(stance, swing.series, sea)
    step_frame = pd.concat([pd.DataFrame(step_columns(r)) for r in steps], ignore_index=True)
    task_frame = pd.concat([pd.DataFrame(task_columns(stance)), pd.DataFrame(task_columns(swing.series))], ignore_index=True)
    sea_frame = pd.DataFrame(sea_stability_columns(sea))
    tables = {
        "step": Table(
            step_frame,
            {
                "actuator": "vsa|sea|pnsa",
                "t": "s",
                "q": "rad",
                "q_m": "1 (pnsa) or rad (vsa, sea motor)",
                "equilibrium": "rad",
                "stiffness": "1/s^2 (vsa, sea) or Nm/rad (pnsa)",
                "equilibrium_found": "bool",
            },
            "step responses to a desired equilibrium and stiffness (9), (14) and a PNSA slider step",
        ),
        "sea_stability": Table(
            sea_frame,
            {
                "alpha": "1/s",
                "beta": "1/s",
                "k0": "1/s^2",
                "case": "free|contact",
                "k_max_computed": "1/s^2",
                "k_max_printed": "1/s^2",
                "rel_error": "1",
            },
            "largest stable SEA desired stiffness: eigenvalues vs the printed (15), (16)",
        ),
        "tasks": Table(
            task_frame,
            {
                "task": "stance|swing",
                "t": "s",
                "q_m": "1",
                "q": "rad",
                "stiffness_estimate": "Nm/rad",
                "stiffness_valid": "bool",
                "motor_force": "N",
                "power": "W",
                "torque": "Nm",
                "power_mechanical": "W",
                "at_stop": "bool",
                "stop_torque": "Nm",
            },
            "knee tasks on the exact PNSA; power is electrical through the drive efficiency; at_stop: resting on the "
            "joint stop at q = 0 (mechanism.unilateral), which then carries stop_torque",
        ),
    }
    free = (st.alpha, st.beta, st.k_0)
    tables["reproduction"] = reproduction_table(
        [
            PaperValue(
                "Braun 2018, (15)",
                "largest stable SEA stiffness, free motion",
                float(sea_bound_free(*free)),
                sea_stability.k_max_free(*free),
                "1/s^2",
                f"eigenvalues at alpha={st.alpha:g}, beta={st.beta:g}, k0={st.k_0:g}",
            ),
            PaperValue(
                "Braun 2018, (16)",
                "largest stable SEA stiffness, passive contact",
                float(sea_bound_contact(*free)),
                sea_stability.k_max_contact(*free),
                "1/s^2",
                "passivity of the port impedance",
            ),
            PaperValue(
                "Braun 2018, Fig. 8(b)",
                "largest knee flexion in the swing task",
                float(np.radians(60.0)),
                km.swing_max_flexion,
                "rad",
                "loads and slider speed not given: shape, not the paper's number",
            ),
            PaperValue("Braun 2018, Fig. 7(d)", "peak electrical power, stance", 3.0, km.stance_peak_power, "W", "loads not given"),
            PaperValue("Braun 2018, Fig. 8(d)", "peak electrical power, swing", 15.0, km.swing_peak_power, "W", "loads not given"),
        ]
    )
    metrics = [
        Metric("swing_max_flexion", km.swing_max_flexion, "rad", "largest knee angle in the swing task"),
        Metric("stance_max_deflection", km.stance_max_deflection, "rad", "largest |q| in the stance task"),
        Metric("sea_bound_max_rel_error_free", km.sea_bound_max_rel_error_free, "1", "computed vs (15) over the grid"),
        Metric("sea_bound_max_rel_error_contact", km.sea_bound_max_rel_error_contact, "1", "computed vs (16) over the grid"),
        Metric("stance_peak_power", km.stance_peak_power, "W", "largest |electrical power| in the stance task"),
        Metric("swing_peak_power", km.swing_peak_power, "W", "largest |electrical power| in the swing task"),
        Metric("swing_left_origin", float(swing.left_origin), "bool", "the knee flexed through the bifurcation"),
        Metric("swing_returned", float(swing.returned), "bool", "the knee came back to the origin"),
    ]
    if stop is not None:
        for name, r in (("stance", stance), ("swing", swing.series)):
            metrics.append(Metric(f"{name}_stop_impacts", float(r.impacts), "1", "impacts on the joint stop at q = 0"))
            metrics.append(Metric(f"{name}_stop_torque_max", float(np.max(r.stop_torque)), "Nm", "largest moment the stop carried"))
    if swing.left_origin:
        metrics.append(Metric("swing_q_m_leave", swing.q_m_leave, "1", "slider position when the knee left the origin"))
    if swing.returned:
        metrics.append(Metric("swing_q_m_return", swing.q_m_return, "1", "slider position when the knee returned"))
        metrics.append(Metric("swing_hysteresis", swing.hysteresis, "1", "return minus leave slider position"))
    notes = [
        f"Stance: load {d.stance.mass:g} kg at {d.stance.com_distance:g} m plus {d.stance.extra_moment:g} Nm; swing: shank {d.swing.mass:g} kg at "
        f"{d.swing.com_distance:g} m, thigh {np.degrees(d.swing.thigh_angle):.0f} deg forward. The paper gives none of these: compare shapes. "
        f"The PNSA slider step drives the swing shank (J = {swing_params.inertia:.3g} kg m^2).",
        (
            f"The knee has a stop at q = 0 (mechanism.unilateral; restitution {d.stop_restitution:g}): swing {swing.series.impacts} "
            f"impact(s), stance {stance.impacts}."
            if stop is not None
            else "No joint stop (mechanism.unilateral: false): the knee may hyperextend (q < 0)."
        ),
        "The printed SEA bounds agree with the eigenvalue computation to "
        f"{max(km.sea_bound_max_rel_error_free, km.sea_bound_max_rel_error_contact):.1e} (relative, whole grid).",
    ]
    return StageOutput(tables=tables, metrics=metrics, notes=notes)


# ----------------------------------------------------------------------------------------------
# Spring-trajectory co-design (Schmit & Okada 2012)


def codesign_robot(spec: Spec):
    from pnsa_cli.robot.model import Robot

    try:
        return Robot.from_urdf_string(spec.robot.urdf_xml, ee_frame=spec.robot.end_effector)
    except ValueError as exc:
        raise NumericsError(f"robot.urdf: {exc}") from None


def codesign(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Table 2 designs (none, linear, nonlinear x initial, optimal), the lambda sweep (Fig. 6), Fig. 7."""
    from pnsa_cli.robot.ik import inverse_kinematics
    from pnsa_cli.trajectory import designs
    from pnsa_cli.trajectory.hermite_traj import StopWindow

    cd, task = spec.codesign, spec.task
    robot = codesign_robot(spec)
    labels = [f"task.waypoints.{i} ({w.name})" for i, w in enumerate(task.waypoints)]
    q_bar = inverse_kinematics(robot, np.array([w.position for w in task.waypoints]), elbow=task.elbow, names=labels)
    windows = [StopWindow(t1=w.t[0], t2=w.t[1], q_bar=q_bar[i], name=w.name) for i, w in enumerate(task.waypoints)]
    q_min, q_max = _spring_range(cd, robot)
    v_max = _velocity_limit(cd, robot)
    comp = designs.compare_designs(
        robot, windows, task.period, q_min, q_max, n_t=cd.time_intervals, n_spring=cd.spring_intervals,
        lam_nonlinear=cd.lambda_nonlinear, n_gauss=cd.gauss_points, maxiter=cd.max_iterations, ftol=cd.tolerance,
        progress=progress("outer optimisation (multi-start SQP)"),
        periodic=task.periodic, v_max=v_max,
    )  # fmt: skip
    j = _joint_index(cd.sweep_joint, robot, "codesign.sweep_joint")
    nl_cost = designs.design_cost(comp, robot, "nonlinear")
    X_opt = comp.get("optimal", "nonlinear").X
    sweep = designs.lambda_sweep(nl_cost, X_opt, lambdas=cd.lambda_sweep or [cd.lambda_nonlinear], joint=j)
    constrained, co = None, None
    if cd.stiffness_constraint is not None:
        sc_ = cd.stiffness_constraint
        jc = _joint_index(sc_.joint, robot, "codesign.stiffness_constraint.joint")
        names = [w.name for w in task.waypoints]
        points = [q_bar[names.index(n), jc] for n in sc_.at_waypoints]
        constrained = designs.constrained_spring(nl_cost, X_opt, points, k_min=sc_.k_min, joint=jc)
        if sc_.co_optimise:
            co = designs.cooptimised_constrained_spring(
                comp, robot, windows, points, k_min=sc_.k_min, joint=jc, periodic=task.periodic,
                maxiter=cd.max_iterations, ftol=cd.tolerance, progress=progress("Fig. 7 spring, trajectory co-optimised"),
            )  # fmt: skip
    from pnsa_cli.trajectory.paper_example import TABLE2

    paper = TABLE2 if cd.compare_with_table2 else None  # only the paper's own task has Table 2 to compare with
    tables = _codesign_tables(comp, robot, sweep, constrained, co, windows, task, paper, cd.velocity_limit)
    metrics = _codesign_metrics(comp, robot, windows, task, constrained, co)
    rows = [
        PaperValue(
            "Schmit 2012, Table 2",
            f"mean |u{i + 1}|, {r.design} spring, {r.trajectory} trajectory",
            paper[(r.trajectory, r.design)][i],
            float(r.mean_abs_u[i]),
            "Nm",
            "fitted (arm masses)" if (r.trajectory, r.design) == ("initial", "none") else "prediction",
        )
        for r in comp.results
        for i in range(robot.n)
        if paper is not None
    ]
    tables["reproduction"] = reproduction_table(rows)
    notes = _codesign_notes(comp, robot, cd, q_min, q_max)
    return StageOutput(tables=tables, metrics=metrics, notes=notes)


def _joint_index(joint: int, robot, field: str) -> int:
    if not 1 <= joint <= robot.n:
        raise NumericsError(f"{field}: joint {joint} does not exist (the robot has joints 1..{robot.n})")
    return joint - 1


def _velocity_limit(cd, robot) -> np.ndarray | None:
    """(n,) joint speed bounds [rad/s] of (3), or None (codesign.velocity_limit: none)."""
    from pnsa_cli.spec import resolve_velocity_limit

    v_max, problem = resolve_velocity_limit(cd.velocity_limit, robot)
    if problem:  # validation reports it first; a stage called directly on a spec says the same
        raise NumericsError(f"codesign.velocity_limit: {problem}")
    return v_max


def _spring_range(cd, robot) -> tuple[np.ndarray, np.ndarray]:
    if cd.spring_range == "joint_limits":
        return np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    if len(cd.spring_range) != robot.n:
        raise NumericsError(f"codesign.spring_range: needs {robot.n} pairs, one per joint (got {len(cd.spring_range)})")
    pairs = np.asarray(cd.spring_range, float)
    return pairs[:, 0], pairs[:, 1]


def _codesign_tables(comp, robot, sweep, constrained, co, windows, task, paper, velocity_source) -> dict[str, Table]:
    traj, springs, nodes, table2 = [], [], [], []
    for r in comp.results:
        n_s = r.t.size
        for i in range(robot.n):
            traj.append(pd.DataFrame({
                "design": r.design, "trajectory": r.trajectory, "t": r.t, "joint": i + 1, "q": r.q[:, i], "qd": r.qd[:, i],
                "qdd": r.qdd[:, i], "u0": r.u0[:, i], "w": r.w[:, i] if r.w.size else np.zeros(n_s), "u": r.u[:, i],
            }))  # fmt: skip
            springs.append(pd.DataFrame({
                "design": r.design, "trajectory": r.trajectory, "joint": i + 1, "q": r.q_profile[i], "w": r.w_profile[i],
                "stiffness": r.stiffness_profile[i],
            }))  # fmt: skip
            table2.append(
                {
                    "design": r.design,
                    "trajectory": r.trajectory,
                    "joint": i + 1,
                    "mean_abs_u": float(r.mean_abs_u[i]),
                    "paper_mean_abs_u": np.nan if paper is None else paper[(r.trajectory, r.design)][i],
                    "has_paper_value": paper is not None,
                    "peak_speed": float(r.peak_speed[i]),
                }
            )
        X = np.asarray(r.X, float).reshape(robot.n, -1)
        for i in range(robot.n):
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "X",
                        "joint": i + 1,
                        "index": np.arange(X.shape[1]),
                        "value": X[i],
                    }
                )
            )
        Y = np.asarray(r.Y, float).reshape(robot.n, -1) if np.size(r.Y) else np.zeros((robot.n, 0))
        for i in range(robot.n):
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "Y",
                        "joint": i + 1,
                        "index": np.arange(Y.shape[1]),
                        "value": Y[i],
                    }
                )
            )
    lam = pd.concat(
        [pd.DataFrame({"lambda": l, "q": sweep.q_profile, "w": sweep.w_profile[k], "stiffness": sweep.stiffness_profile[k],
                       "C11": sweep.C11[k], "curvature": sweep.curvature[k], "joint": sweep.joint + 1})
         for k, l in enumerate(sweep.lambdas)], ignore_index=True,
    )  # fmt: skip
    tables = {
        "trajectory": Table(
            pd.concat(traj, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": "initial|optimal",
                "t": "s",
                "joint": "1",
                "q": "rad",
                "qd": "rad/s",
                "qdd": "rad/s^2",
                "u0": "Nm",
                "w": "Nm",
                "u": "Nm",
            },
            "joint trajectories and torques: u0 (12) without springs, w the spring torque, u = u0 - w (13)",
        ),
        "springs": Table(
            pd.concat(springs, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": "initial|optimal",
                "joint": "1",
                "q": "rad",
                "w": "Nm",
                "stiffness": "Nm/rad",
            },
            "spring torque profiles w_i(q_i) and stiffness -dw/dq",
        ),
        "nodes": Table(
            pd.concat(nodes, ignore_index=True),
            {
                "design": "",
                "trajectory": "",
                "vector": "X|Y",
                "joint": "1",
                "index": "1",
                "value": "rad, rad (v dt) for X; Nm for Y",
            },
            "trajectory nodes X (32) and spring nodes Y (25) of each design",
        ),
        "table2": Table(
            pd.DataFrame(table2),
            {
                "design": "",
                "trajectory": "",
                "joint": "1",
                "mean_abs_u": "Nm",
                "paper_mean_abs_u": "Nm",
                "has_paper_value": "bool",
                "peak_speed": "rad/s",
            },
            "Table 2: mean |u_i| per design, beside the paper's, and the exact peak joint speed (limits.parquet has its bound)",
        ),
        "lambda_sweep": Table(
            lam,
            {
                "lambda": "s rad^4",
                "q": "rad",
                "w": "Nm",
                "stiffness": "Nm/rad",
                "C11": "N^2 m^2 s",
                "curvature": "N^2 m^2 rad^-4",
                "joint": "1",
            },
            "Fig. 6: the spring of codesign.sweep_joint for several lambda",
        ),
    }
    if constrained is not None:
        versions = [("fixed", constrained)] + ([("co-optimised", co[0])] if co is not None else [])
        tables["constrained_spring"] = Table(
            pd.concat(
                [
                    pd.DataFrame({"trajectory": kind, "q": c.q_profile, "w": c.w_profile, "stiffness": c.stiffness_profile,
                                  "w_unconstrained": c.w_unconstrained})
                    for kind, c in versions
                ],
                ignore_index=True,
            ),  # fmt: skip
            {"trajectory": "fixed|co-optimised", "q": "rad", "w": "Nm", "stiffness": "Nm/rad", "w_unconstrained": "Nm"},
            "Fig. 7: spring with stiffness lower bounds, on the unconstrained optimum's trajectory (fixed) and, if asked, "
            "on a trajectory co-optimised with it; w_unconstrained is the unconstrained spring on the same trajectory",
        )
        tables["stiffness_points"] = Table(
            pd.concat(
                [
                    pd.DataFrame(
                        {
                            "trajectory": kind,
                            "q": c.points,
                            "k_min": c.k_min,
                            "stiffness": c.stiffness_at_points,
                            "stiffness_unconstrained": c.unconstrained_stiffness_at_points,
                            "active": c.active,
                            "w": np.interp(c.points, c.q_profile, c.w_profile),
                        }
                    )
                    for kind, c in versions
                ],
                ignore_index=True,
            ),
            {
                "trajectory": "fixed|co-optimised",
                "q": "rad",
                "k_min": "Nm/rad",
                "stiffness": "Nm/rad",
                "stiffness_unconstrained": "Nm/rad",
                "active": "bool",
                "w": "Nm",
            },
            "Fig. 7: the constrained points, active or not",
        )
    waypoints = pd.DataFrame(
        [{"name": w.name, "t1": w.t[0], "t2": w.t[1], "x": w.position[0], "y": w.position[1], "z": w.position[2]} for w in task.waypoints]
    )
    tables["waypoints"] = Table(waypoints, {"name": "", "t1": "s", "t2": "s", "x": "m", "y": "m", "z": "m"}, "Table 1: stop windows")
    source = "none" if comp.v_max is None else ("urdf" if velocity_source == "urdf" else "spec")
    tables["limits"] = Table(
        pd.DataFrame(
            {
                "joint": np.arange(1, robot.n + 1),
                "name": list(robot.joint_names),
                "q_min": comp.q_min,
                "q_max": comp.q_max,
                "v_max": np.full(robot.n, np.inf) if comp.v_max is None else comp.v_max,
                "v_max_source": source,
            }
        ),
        {"joint": "1", "name": "", "q_min": "rad", "q_max": "rad", "v_max": "rad/s", "v_max_source": "urdf|spec|none"},
        "Bounds (3) of the optimised trajectories: joint range (= spring range) and speed; v_max is inf, not NaN, "
        "for every row of source none (no speed bound)",
    )
    paths = []
    for r in comp.results:
        xyz = robot.forward_kinematics(r.q)
        paths.append(
            pd.DataFrame({"design": r.design, "trajectory": r.trajectory, "t": r.t, "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]})
        )
    tables["path"] = Table(
        pd.concat(paths, ignore_index=True),
        {"design": "", "trajectory": "", "t": "s", "x": "m", "y": "m", "z": "m"},
        "end-effector path (Fig. 4)",
    )
    return tables


def _stop_violation(r, robot, windows) -> float:
    worst = 0.0
    for w in windows:
        inside = (r.t >= w.t1 - 1e-12) & (r.t <= w.t2 + 1e-12)
        if not inside.any():
            continue
        target = robot.forward_kinematics(w.q_bar[None, :])[0]
        xyz = robot.forward_kinematics(r.q[inside])
        worst = max(worst, float(np.max(np.linalg.norm(xyz - target, axis=1))))
    return worst


def _codesign_metrics(comp, robot, windows, task, constrained, co) -> list[Metric]:
    metrics = []
    for r in comp.results:
        metrics.append(Metric(f"cost_{r.design}_{r.trajectory}", r.C11, "N^2 m^2 s", "C of (11), without the penalty"))
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_{r.design}_{r.trajectory}", float(r.mean_abs_u[i]), "Nm", "(1/T) int |u_i| dt"))
        if r.trajectory == "optimal":
            metrics.append(Metric(f"multistart_spread_{r.design}", r.spread, "N^2 m^2 s", "max - min final cost over the starts"))
            metrics.append(Metric(f"converged_{r.design}", float(r.converged), "bool", "SQP reported success"))
            metrics.append(Metric(f"peak_speed_{r.design}", float(np.max(r.peak_speed)), "rad/s", "largest |qd_i(t)| of the optimum"))
            if comp.v_max is not None:
                use = float(np.max(r.peak_speed / comp.v_max))
                metrics.append(Metric(f"speed_limit_use_{r.design}", use, "1", "max_i peak |qd_i| / its velocity limit (3); 1 = at the limit"))
    metrics.append(
        Metric(
            "max_stop_violation",
            max(_stop_violation(r, robot, windows) for r in comp.results),
            "m",
            "largest end-effector distance from a waypoint inside its window",
        )
    )
    metrics.append(
        Metric(
            "saving_nonlinear_optimal",
            1 - comp.get("optimal", "nonlinear").C11 / comp.get("initial", "none").C11,
            "1",
            "relative cost saving of the co-designed nonlinear spring",
        )
    )
    if constrained is not None:
        metrics += _constrained_metrics(constrained, "fixed", "on the fixed trajectory")
    if co is not None:
        c, opt = co
        metrics += _constrained_metrics(c, "cooptimised", "trajectory co-optimised")
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_constrained_cooptimised", float(c.mean_abs_u[i]), "Nm", "(1/T) int |u_i| dt"))
        metrics.append(Metric("converged_constrained_cooptimised", float(opt.converged), "bool", "SQP reported success"))
        metrics.append(
            Metric("peak_speed_constrained_cooptimised", float(np.max(opt.peak_speed)), "rad/s", "largest |qd_i(t)| of that trajectory")
        )
        if comp.v_max is not None:
            metrics.append(
                Metric(
                    "speed_limit_use_constrained_cooptimised", float(np.max(opt.peak_speed / comp.v_max)), "1", "max_i peak |qd_i| / its limit (3)"
                )
            )
    return metrics


def _constrained_metrics(c, kind: str, where: str) -> list[Metric]:
    """Metrics of one Fig. 7 spring (kind: fixed | cooptimised); the fixed one keeps the paper's names."""
    tail = "" if kind == "fixed" else "_cooptimised"
    return [
        Metric(f"active_stiffness_constraints{tail}", float(np.sum(c.active)), "1", f"Fig. 7: active bounds, {where}"),
        Metric(
            f"constrained_min_stiffness_margin{tail}",
            float(np.min(c.stiffness_at_points - c.k_min)),
            "Nm/rad",
            f"smallest stiffness minus bound at the points (>= 0), {where}",
        ),
        Metric(f"cost_constrained_{kind}", c.C11, "N^2 m^2 s", f"C of (11) with the Fig. 7 spring, {where}"),
        Metric(f"objective_constrained_{kind}", c.C, "N^2 m^2 s", f"C of (60) with the curvature penalty, {where}"),
    ]


def _codesign_notes(comp, robot, cd, q_min, q_max) -> list[str]:
    rng = ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in zip(q_min, q_max, strict=True))
    src = "the URDF joint limits" if cd.spring_range == "joint_limits" else "the spec"
    best = comp.get("optimal", "nonlinear")
    if comp.v_max is None:
        speed = "No joint velocity limit (codesign.velocity_limit: none)."
    else:
        vsrc = "the URDF" if cd.velocity_limit == "urdf" else "the spec"
        speed = (
            f"Joint velocity limits (3) from {vsrc}: {', '.join(f'{v:.3g}' for v in comp.v_max)} rad/s, imposed on the optimised "
            "trajectories for all t (Bernstein control points of qd); the initial trajectory is the task's, as given."
        )
    return [
        f"Spring ranges from {src}: {rng} rad; the same ranges bound the trajectory, so C*(X) stays smooth (fixed spring nodes).",
        speed,
        f"N_t = {cd.time_intervals}, N = {cd.spring_intervals}, lambda = {cd.lambda_nonlinear:g} s rad^4; the linear design is the exact "
        "lambda -> infinity limit (affine least squares).",
        f"Co-designed nonlinear springs: C = {best.C11:.4g} N^2 m^2 s against {comp.get('initial', 'none').C11:.4g} without springs on the "
        f"initial trajectory; multi-start spread {best.spread:.3g}.",
    ]


# ----------------------------------------------------------------------------------------------
# Noncircular cable spools (Schmit & Okada 2012, Sec. 6)


def spring_nodes(codesign_output: StageOutput, design: str, trajectory: str, joint: int):
    """(Y_i, q_min, q_max, N) of one co-designed spring, from the nodes and springs tables."""
    nodes = codesign_output.tables["nodes"].frame
    sel = nodes[(nodes.design == design) & (nodes.trajectory == trajectory) & (nodes.vector == "Y") & (nodes.joint == joint)]
    y = sel.sort_values("index")["value"].to_numpy()
    prof = codesign_output.tables["springs"].frame
    prof = prof[(prof.design == design) & (prof.trajectory == trajectory) & (prof.joint == joint)]
    return y, float(prof.q.min()), float(prof.q.max()), y.size // 2 - 1


def spool(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Both spools of every joint's antagonistic pair, their forward check and CAD outlines."""
    from pnsa_cli.spool import cad
    from pnsa_cli.spool.pair import check_pair, shift_constant, synthesize_pair
    from pnsa_cli.spool.synthesis import spring_for_max_radius
    from pnsa_cli.springs.hermite import hermite_interpolate

    sp, up = spec.spool, inputs["codesign"]
    robot = codesign_robot(spec)
    if len(sp.joints) != robot.n:
        raise NumericsError(f"spool.joints: needs {robot.n} entries, one per joint (got {len(sp.joints)})")
    traj = up.tables["trajectory"].frame
    traj = traj[(traj.design == sp.design) & (traj.trajectory == sp.trajectory)]
    profiles, validation, metrics, files, notes = [], [], [], {}, []
    tick = progress("spools")
    for i, (name, settings) in enumerate(zip(robot.joint_names, sp.joints, strict=True)):
        y, spring_lo, spring_hi, n_int = spring_nodes(up, sp.design, sp.trajectory, i + 1)
        q_lo, q_hi = spring_lo, spring_hi
        if sp.range == "trajectory":
            visited = traj[traj.joint == i + 1].q
            q_lo, q_hi = max(q_lo, float(visited.min()) - sp.range_margin), min(q_hi, float(visited.max()) + sp.range_margin)
        w_of = lambda q, y=y, a=spring_lo, b=spring_hi, n=n_int: hermite_interpolate(y, q, a, b, n)  # noqa: E731
        q = np.linspace(q_lo, q_hi, sp.points)
        w = w_of(q)
        n = settings.reduction_ratio
        c = shift_constant(w, margin=settings.shift_margin)
        spring = spring_for_max_radius(
            n * q,
            (c - w) / n,
            settings.anchor_distance,
            settings.max_radius,
            joint=name,
            x_0=settings.pre_extension,
            gear=n,
            n_points=sp.outline_points,
        )
        pair = synthesize_pair(q, w, spring, n=n, joint=name, c=c, n_points=sp.outline_points)
        q_check = np.linspace(q_lo, q_hi, sp.check_points)
        check = check_pair(pair, q_check, w_of(q_check))
        peak = float(np.max(np.abs(check.w_target)))
        for label, s in (("variable", pair.spool1), ("constant", pair.spool2)):
            profiles.append(
                pd.DataFrame(
                    {
                        "joint": name,
                        "spool": label,
                        "phi": s.phi,
                        "radius": s.radius,
                        "x": s.x,
                        "y": s.y,
                        "elongation": s.elongation,
                        "force": s.force,
                    }
                )
            )
            files[f"{name}_{label}.dxf"] = cad.dxf_text(cad.spool_dxf(s.outline_x, s.outline_y, units="mm")).encode()
            files[f"{name}_{label}.svg"] = cad.spool_svg(s.outline_x, s.outline_y, units="mm").encode()
        validation.append(
            pd.DataFrame(
                {
                    "joint": name,
                    "q": check.q,
                    "target_torque": check.w_target,
                    "realised_torque": check.w_realised,
                    "energy_torque": check.w_energy,
                }
            )
        )
        radii = np.concatenate([np.hypot(s.outline_x, s.outline_y) for s in (pair.spool1, pair.spool2)])
        metrics += [
            Metric(f"max_radius_{name}", float(radii.max()), "m", "largest radius of the pair's outlines"),
            Metric(
                f"min_radius_{name}", float(np.min([pair.spool1.radius.min(), pair.spool2.radius.min()])), "m", "smallest contact radius"
            ),
            Metric(f"torque_error_max_{name}", check.max_rel_error, "1", "max |realised - target| / peak |target| (forward model)"),
            Metric(f"torque_error_rms_{name}", check.rms_rel_error, "1", "RMS error relative to the peak"),
            Metric(
                f"spring_elongation_max_{name}",
                float(max(pair.spool1.elongation.max(), pair.spool2.elongation.max())),
                "m",
                "largest extension of the linear spring beyond its pre-extension",
            ),
            Metric(f"spring_stiffness_{name}", spring.k_s, "N/m", "linear spring chosen for the target size"),
            Metric(f"shift_{name}", c, "Nm", "constant torque of the counter spool (S13)"),
        ]
        notes.append(
            f"{name}: q in [{q_lo:.3f}, {q_hi:.3f}] rad, n = {n:g}, k_s = {spring.k_s:.4g} N/m, pre-extension "
            f"{settings.pre_extension * 1e3:.0f} mm; radius {radii.min() * 1e3:.1f}-{radii.max() * 1e3:.1f} mm; forward torque "
            f"error {100 * check.max_rel_error:.3g} % of the {peak:.3g} Nm peak."
        )
        tick(i + 1, robot.n)
    tables = {
        "profiles": Table(
            pd.concat(profiles, ignore_index=True),
            {"joint": "", "spool": "variable|constant", "phi": "rad", "radius": "m", "x": "m", "y": "m", "elongation": "m", "force": "N"},
            "spool contact curves: polar angle, radius, body-frame point, spring extension and force",
        ),
        "validation": Table(
            pd.concat(validation, ignore_index=True),
            {"joint": "", "q": "rad", "target_torque": "Nm", "realised_torque": "Nm", "energy_torque": "Nm"},
            "forward check: the pair's torque from the cable geometry against the designed spring",
        ),
    }
    return StageOutput(tables=tables, metrics=metrics, notes=notes, files=files)
