"""Analytic stage: the small-deflection PNSA model (Braun 2018, Sections III-IV, (22)-(28), C.1-C.5).

Closed-form stiffness at the origin over the slider range, the torque-deflection family of (22) and
(26), and the modes of the minimal model.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.mechanisms import pnsa
from pnsa_cli.papers import braun2018
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.actuator import calibrated_params
from pnsa_cli.stages.common import PaperValue, Stage, reproduction_table


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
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
        checks=_checks(model),
    )


def _checks(m: pnsa.AnalyticPNSA) -> list[Check]:
    """C.3 (a negative-stiffness range exists) and C.4 (softening there, so the equilibria stay bounded)."""
    if m.q_m0 is None:
        c3 = Check("negative_stiffness_range", "warn",
                   f"the origin is stable at every slider position (C.3 fails; k_a(0, q_m) >= {np.min(m.k_a0):.3g} Nm/rad): "
                   "this design has no equilibrium-control mode, it is a positive-stiffness actuator",
                   float(np.min(m.k_a0)), 0.0, "Nm/rad")  # fmt: skip
        return [c3, Check("softening_below_q_m0", "pass", "no negative-stiffness range, so nothing needs to soften (C.4)",
                          0.0, 0.0, "Nm/rad^3")]
    c3 = Check("negative_stiffness_range", "pass",
               f"the origin is unstable for q_m < {m.q_m0:.3f} (C.3): k_a(0, 0) = {m.k_a0[0]:.3g} Nm/rad",
               float(m.k_a0[0]), 0.0, "Nm/rad")  # fmt: skip
    below = m.q_m < m.q_m0
    k3 = (m.k_I3 + m.k_II3)[below] if below.any() else np.array([m.minimal.k_3])
    worst = float(np.max(k3))
    if worst < 0:
        c4 = Check("softening_below_q_m0", "pass", f"k_I3 + k_II3 <= {worst:.3g} Nm/rad^3 < 0 for q_m < {m.q_m0:.3f} (C.4): "
                   "the equilibria that leave the origin stay bounded", worst, 0.0, "Nm/rad^3")
    else:
        where = m.q_m[below][(m.k_I3 + m.k_II3)[below] >= 0] if below.any() else np.array([m.q_m0])
        c4 = Check("softening_below_q_m0", "warn",
                   f"k_I3 + k_II3 reaches {worst:+.3g} Nm/rad^3 >= 0 for q_m in [{where.min():.3f}, {where.max():.3f}] (C.4 fails): "
                   "the cubic model has no bounded equilibrium there; the exact model (mechanism stage) decides",
                   worst, 0.0, "Nm/rad^3")  # fmt: skip
    return [c3, c4]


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
    minimal_units = {"q_m": "1", "mode": "|".join(pnsa.MINIMAL_MODES), "stable": "bool", "q_eq": "rad", "k_origin": "Nm/rad",
                     "k_eq": "Nm/rad", "q_m0": "1"}
    rows = [
        PaperValue.of(
            braun2018.K_ORIGIN_MIN,
            float(m.k_a0[0]),
            "closed forms (23)+(27) with the lever arms a, e the calibration fitted to the exact model; (23) omits the "
            "leaf tension's stiffening (docs/paper-notes.md)",
            quantity="minimum stiffness at the origin k_a(0, q_m=0)",
        ),
    ]
    if m.q_m0 is not None:
        rows.append(
            PaperValue.of(
                braun2018.Q_M0,
                m.q_m0,
                "the paper reports equilibrium control for q_m in [0, 0.6]; C.3 inherits (23)'s missing tension stiffening",
                quantity="mode switch q_m0 (analytic, C.3)",
            )
        )
    return {
        "stiffness": Table(stiffness, stiffness_units, "closed-form stiffness terms at the origin over the slider range"),
        "curves": Table(curves, curves_units, "small-deflection torque-deflection family (22), (26)"),
        "minimal": Table(minimal, minimal_units, "minimal PNSA model modes over the slider range (Section III); q_eq and "
                         "k_eq are NaN where the cubic model has no bounded equilibrium (stable false)"),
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
        f"(C.5 claims [{braun2018.K_ORIGIN_MIN.value:g}, inf) for the prototype)."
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


STAGE = Stage(
    name="analytic",
    run=run,
    figures="pnsa_cli.report.figures.analytic",
    section="analytic",
    reads=("analytic",),
    needs=("calibration",),
    tables=("stiffness", "curves", "minimal", "reproduction"),
    key_metrics=("k_total_min", "q_m0_analytic"),
)
