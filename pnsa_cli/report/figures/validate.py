"""Figures of the validate stage (issue 25): how much of the predicted saving survives the perturbations, and the
nominal simulation's tracking error over a cycle (the co-designed robot in MuJoCo, Schmit & Okada 2012 (11), (13))."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import Canvas, FigureDef, Style, coordinate_axis, draw_overlay, draw_single, figure_legend, joint_unit
from pnsa_cli.results import StageOutput

_DESIGN_COLORS = {"none": "tab:gray", "linear": "tab:blue", "nonlinear": "tab:red"}
_PERTURBATIONS = (("link_mass", "link mass change [1]"), ("spring_scale", "spring curve change [1]"),
                  ("damping", "joint damping (mean) [N m s/rad]"), ("friction", "Coulomb friction (mean) [Nm]"))  # fmt: skip


def _kept(summary: pd.DataFrame) -> pd.DataFrame | None:
    """Per sample: the perturbation and the share of the predicted saving (nonlinear over none) the simulation keeps."""
    if not {"none", "nonlinear"} <= set(summary.design):
        return None
    none = summary[summary.design == "none"].set_index("sample")
    nl = summary[summary.design == "nonlinear"].set_index("sample")
    predicted = float(none.predicted_C.iloc[0] - nl.predicted_C.iloc[0])
    out = nl[[k for k, _ in _PERTURBATIONS]].copy()
    out["kept"] = (none.simulated_C - nl.simulated_C) / predicted
    return out


def _saving_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(9.6, 6.0), layout="constrained")
    return Canvas(fig, fig.subplots(2, 2, sharey=True).ravel())


def _saving_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    summary = out.tables["summary"].frame
    kept = _kept(summary)
    for ax, (col, _) in zip(canvas.axes, _PERTURBATIONS, strict=True):
        if kept is not None:
            nominal = kept.index == 0
            ax.plot(kept[col][~nominal], kept.kept[~nominal], "o", color="tab:red", ms=5,
                    **style.markers(label=style.label("a perturbed sample")))  # fmt: skip
            ax.plot(kept[col][nominal], kept.kept[nominal], "*", color="k", ms=11, **style.markers(label=style.label("nominal")))
        else:  # without both designs: each design's simulated over predicted C
            for d, grp in summary.groupby("design"):
                ax.plot(grp[col], grp.simulated_C / grp.predicted_C, "o", color=_DESIGN_COLORS[d], ms=5,
                        **style.markers(label=style.label(f"{d} spring")))  # fmt: skip
    canvas.ctx["kept"] = kept is not None


def _saving_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    limit = next((c.limit for c in outs[-1].checks if c.name == "saving_retained"), None)
    for ax, (_, label) in zip(canvas.axes, _PERTURBATIONS, strict=True):
        ax.set_xlabel(label)
        if limit is not None:
            ax.axhline(limit, color="0.4", ls="--", lw=0.9, label="limits.saving_retained")
        ax.axhline(1.0, color="0.7", ls=":", lw=0.9, label="the predicted saving")
    what = "share of the predicted C (11) saving kept [1]" if canvas.ctx.get("kept") else "simulated C (11) / predicted [1]"
    canvas.axes[0].set_ylabel(what)
    canvas.axes[2].set_ylabel(what)
    handles, labels = canvas.axes[0].get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("The nonlinear springs' saving in MuJoCo, against each perturbation (closed loop, last cycle)")


def _tracking_make(outs: Sequence[StageOutput]) -> Canvas:
    joints = sorted({int(j) for o in outs for j in o.tables["tracking"].frame.joint.unique()})
    fig = Figure(figsize=(9.6, 2.0 * len(joints) + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(joints), 1, sharex=True))
    return Canvas(fig, dict(zip(joints, axes, strict=True)))


def _tracking_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    table = out.tables["tracking"]
    tr = table.frame
    for j, ax in canvas.axes.items():
        scale = coordinate_axis(joint_unit(table, "error", j))[0]
        for d, grp in tr[tr.joint == j].groupby("design"):
            ax.plot(grp.t, scale * grp.error, color=_DESIGN_COLORS[d], ls=style.ls, lw=1.2, label=style.label(f"{d} spring"))


def _tracking_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    table = outs[-1].tables["tracking"]
    axes = list(canvas.axes.items())
    for j, ax in axes:
        shown = coordinate_axis(joint_unit(table, "error", j))[1]
        ax.set_ylabel(f"joint {j} error [{shown}]")
        ax.axhline(0.0, color="0.7", lw=0.6)
    axes[-1][1].set_xlabel("time in the last cycle [s]")
    handles, labels = axes[0][1].get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("Tracking error of the nominal robot in MuJoCo: simulated minus planned joint coordinate")


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    return [
        FigureDef("validate_saving", _saving_make, _saving_plot, _saving_finish),
        FigureDef("validate_tracking", _tracking_make, _tracking_plot, _tracking_finish),
    ]


def draw(out: StageOutput) -> dict[str, Figure]:
    """The saving against each perturbation, and the nominal tracking error over a cycle."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
