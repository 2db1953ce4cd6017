"""Calibration stage: the actuator parameters every later Braun stage uses (Braun 2018, C.5, Sec. V).

The spec's values, with the unknowns the paper does not give (the lever arms a and e) fitted by
bounded least squares to the figures the paper reports.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.mechanisms import calibration as cal
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import ACTUATOR_PATHS, CALIBRATION_PARAMETERS, Spec
from pnsa_cli.stages.common import PaperValue, Stage, reproduction_table

TARGET_UNITS = {"k_a_origin_qm_zero": "Nm/rad", "q_m0": "1", "stiffness_log_slope": "1", "q_eq_at_qm_zero": "rad", "lever_size": "m"}


def warn(spec: Spec, overrides: list[str]) -> list[str]:
    """Lines to print before the run: spec values the calibration does not use as given.

    A calibrated unknown's value in the actuator section is only the fit's starting value (or not
    used at all when `initial` says otherwise), and a `--set` of another actuator value is followed by
    a refit of the unknowns, which pulls the targets back to where they were.
    """
    if spec.calibration is None or spec.actuator is None:
        return []
    values = spec.actuator.values()
    fitted = {u.name: u for u in spec.calibration.unknowns}
    lines = []
    for name, u in fitted.items():
        v, unit, path = values[name], CALIBRATION_PARAMETERS[name], ACTUATOR_PATHS[name]
        if v is None or (u.initial is not None and u.initial == v):
            continue
        if u.initial is None:
            lines.append(f"warning: {path} = {v:g} {unit} is calibrated: the fit starts from it and the models use the fitted "
                         "value (calibration: null uses it as given)")
        else:
            lines.append(f"warning: {path} = {v:g} {unit} is not used: it is calibrated, starting from calibration.unknowns "
                         f"'{name}' initial = {u.initial:g} {unit} (calibration: null uses it as given)")
    calibrated = {ACTUATOR_PATHS[n] for n in fitted}
    changed = [p for p in (o.split("=", 1)[0].strip() for o in overrides) if p.startswith("actuator.") and p not in calibrated]
    if changed:
        targets = ", ".join(t.name for t in spec.calibration.targets)
        lines.append(f"warning: after --set {', '.join(changed)} the calibration refits {', '.join(fitted)} to its targets ({targets}), "
                     "which undoes much of the change at those targets; calibration: null keeps the spec's values")
    return lines


def start_value(u, values: dict[str, float | None]) -> float:
    """Where the fit of an unknown starts: its `initial`, else the actuator's value, else mid-bounds."""
    if u.initial is not None:
        return u.initial
    return values[u.name] if values[u.name] is not None else 0.5 * (u.lower + u.upper)


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Actuator parameters for every later stage: the spec's, with unknowns fitted to reported targets."""
    values = spec.actuator.values()
    setup = spec.calibration
    if setup is None:
        rows = [(n, v, "spec", np.nan, np.nan) for n, v in values.items()]
        return StageOutput(
            tables={"parameters": _parameter_table(rows), "targets": _target_table([], {})},
            metrics=[Metric(n, v, CALIBRATION_PARAMETERS[n], "actuator parameter (from the spec)") for n, v in values.items()],
            notes=["No calibration: every actuator parameter is the spec's value."],
        )
    start = {u.name: start_value(u, values) for u in setup.unknowns}
    values = {**values, **start}  # a calibrated a or e the spec leaves out starts where the fit does
    result = cal.calibrate(
        values,
        [cal.Unknown(u.name, u.lower, u.upper, start[u.name]) for u in setup.unknowns],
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
        checks=_checks(result, setup, values["L0"]),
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
                        kind="fitted",
                    )
                    for t in result.targets
                ]
            ),
        },
        metrics=metrics,
        notes=notes,
    )


def _checks(result: cal.CalibrationResult, setup, L0: float) -> list[Check]:
    """The fit reaches the paper's figures (fail), with a geometry one could build (warn)."""
    rel = {t.name: abs(t.achieved - t.wanted) / (abs(t.wanted) or 1.0) for t in result.targets if t.weight > 0}
    worst = max(rel, key=rel.get) if rel else None
    missed = [t for t in result.targets if t.weight > 0 and rel[t.name] > setup.tolerance]
    if not missed:
        met = Check("targets_met", "pass", f"every calibration target is met within {setup.tolerance:.0%} "
                    f"(worst: {worst}, {rel[worst]:.2%} off)" if worst else "no weighted target", rel.get(worst, 0.0), setup.tolerance, "1")
    else:
        said = "; ".join(f"{t.name} reaches {t.achieved:.4g} {TARGET_UNITS[t.name]} against {t.wanted:.4g} ({rel[t.name]:.0%} off)" for t in missed)
        met = Check("targets_met", "fail", f"the calibration cannot meet its targets within {setup.tolerance:.0%}: {said}",
                    rel[worst], setup.tolerance, "1")
    lengths = {n: v for n, v in result.values.items() if n in cal.LENGTHS}
    limit = result.plausible_length
    if not lengths:
        plausible = Check("geometry_plausible", "pass", "no length is calibrated", 0.0, limit, "m")
    else:
        longest = max(lengths, key=lengths.get)
        value = lengths[longest]
        if value <= limit:
            plausible = Check("geometry_plausible", "pass", f"the fitted lengths stay within {limit * 1e3:.0f} mm "
                              f"(largest: {longest} = {value * 1e3:.1f} mm)", value, limit, "m")
        else:
            plausible = Check(
                "geometry_plausible", "warn",
                f"the fit needs {longest} = {value * 1e3:.0f} mm ({value / L0:.1f} x L0), beyond the plausible "
                f"{limit * 1e3:.0f} mm: the targets are met only with a mechanism much larger than its leaf",
                value, limit, "m",
            )  # fmt: skip
    return [met, plausible]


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
            "target": pd.Series([t.name for t in targets], dtype="str"),
            "wanted": pd.Series([t.wanted for t in targets], dtype="float64"),
            "achieved": pd.Series([t.achieved for t in targets], dtype="float64"),
            "weight": pd.Series([t.weight for t in targets], dtype="float64"),
            "residual": pd.Series([t.residual for t in targets], dtype="float64"),
            "met": pd.Series([abs(t.achieved - t.wanted) <= tolerance * (abs(t.wanted) or 1.0) for t in targets], dtype="bool"),
            "source": pd.Series([sources.get(t.name, "") for t in targets], dtype="str"),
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


STAGE = Stage(
    name="calibration",
    run=run,
    figures="pnsa_cli.report.figures.calibration",
    section="actuator",
    reads=("actuator", "calibration"),
    needs=(),
    tables=("parameters", "targets"),
    warn=warn,
    key_metrics=("a", "e"),
)
