"""Figures of the dynamics stage (Braun 2018, Secs. II, III, V): steps, SEA limits, knee tasks (Figs. 7-8)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import (
    Canvas,
    FigureDef,
    Style,
    draw_overlay,
    draw_single,
    figure_legend,
    key_line,
    legend_if_any,
    new_figure,
)
from pnsa_cli.results import StageOutput

_ACTUATOR_COLORS = {"vsa": "tab:blue", "sea": "tab:orange", "pnsa": "tab:green"}


def _left_range(frame: pd.DataFrame) -> float | None:
    """When a response left the modelled range (the first row the table flags `in_range` false), or None."""
    if "in_range" not in frame.columns or frame.in_range.all():
        return None
    return float(frame.t[~frame.in_range.to_numpy(dtype=bool)].min())


def _in_range(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows of a response inside the modelled range; the rows after it left are not a response to draw."""
    return frame[frame.in_range.to_numpy(dtype=bool)] if "in_range" in frame.columns else frame


def _mark_left(ax, frame: pd.DataFrame, color: str, style: Style, who: str) -> None:
    t_out = _left_range(frame)
    if t_out is not None:
        ax.axvline(t_out, color=color, lw=1.0, ls=style.line(":"), label=style.label(f"{who} leaves the modelled range (t = {t_out:.3g} s)"))


# ----------------------------------------------------------------------------------------------
# Step responses


def _step_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(9.6, 3.9), layout="constrained")
    return Canvas(fig, fig.subplots(1, 3, width_ratios=[1.25, 1, 1], sharex=True))  # one time axis for the three


def _step_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    ax_q, ax_k, ax_p = canvas.axes
    sp = out.tables["step"].frame
    for name, color in _ACTUATOR_COLORS.items():
        sel = _in_range(sp[sp.actuator == name])
        if not len(sel):
            continue
        ax_q.plot(sel.t, np.degrees(sel.q), color=color, ls=style.ls, label=style.label(name.upper()))
        found = sel.equilibrium_found.to_numpy(dtype=bool) if "equilibrium_found" in sel.columns else np.ones(len(sel), bool)
        ax_q.plot(sel.t, np.where(found, np.degrees(sel.equilibrium), np.nan), color=color, ls=style.line("--"), lw=style.width(0.9, True))
        # VSA and SEA stiffness is per unit inertia [1/s^2], the PNSA's a joint stiffness [Nm/rad]: never one axis
        # the VSA line wider, so that where it and the SEA's coincide (same k_d schedule) both show
        (ax_p if name == "pnsa" else ax_k).plot(sel.t, sel.stiffness, color=color, ls=style.ls, lw=2.8 if name == "vsa" else 1.4)
        _mark_left(ax_q, sp[sp.actuator == name], color, style, name.upper())


def _step_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax_q, ax_k, ax_p = canvas.axes
    ax_q.set(xlabel="time [s]", ylabel="angle [deg]", title="Equilibrium step")
    ax_k.set(xlabel="time [s]", ylabel=r"VSA, SEA stiffness $k/J$ [1/s$^2$]", title="VSA, SEA stiffness")
    ax_p.set(xlabel="time [s]", ylabel="PNSA stiffness [Nm/rad]", title="PNSA stiffness")
    overlay = len(outs) > 1
    handles, labels = ax_q.get_legend_handles_labels()
    keys = [(key_line(), "output q"), (key_line(ls="--", lw=0.9), "desired equilibrium")] if not overlay else [
        (key_line(lw=0.9), "thin: desired equilibrium")
    ]
    figure_legend(canvas.fig, handles + [h for h, _ in keys], labels + [t for _, t in keys])
    canvas.fig.suptitle("Step responses: VSA (9), SEA (14), PNSA slider step through the bifurcation")


# ----------------------------------------------------------------------------------------------
# SEA stability limits


def _sea_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    ax, sea = canvas.axes, out.tables["sea_stability"].frame
    for case, marker, eq in (("free", "o", "(15)"), ("contact", "s", "(16)")):
        sel = sea[sea.case == case]
        if len(sel):
            ax.plot(sel.k_max_printed, sel.k_max_computed, **style.markers(ls="none", marker=marker, mfc="none", ms=6),
                    label=style.label(f"{case}: {eq}"))


def _sea_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax = canvas.axes
    both = pd.concat([o.tables["sea_stability"].frame[["k_max_printed", "k_max_computed"]] for o in outs])
    lims = [float(both.min().min()), float(both.max().max())]
    ax.plot(lims, lims, "k-", lw=0.8, label="computed = printed")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"printed bound on $k_d^*$ [1/s$^2$]")
    ax.set_ylabel(r"largest stable $k_d^*$ from eigenvalues/passivity [1/s$^2$]")
    canvas.fig.suptitle("SEA stability limits vs the printed bounds (15), (16)")
    ax.legend(loc="upper left")  # the points lie on the diagonal: the upper left stays empty


# ----------------------------------------------------------------------------------------------
# Knee tasks (Figs. 7-8 of Braun 2018)


def _task_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(9.6, 6.0), layout="constrained")
    return Canvas(fig, fig.subplots(2, 2, sharex=True))


def _task_plot(task: str):
    def plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
        axes = canvas.axes
        tk = out.tables["tasks"].frame
        whole = tk[tk.task == task]
        sel = _in_range(whole)
        _mark_left(axes[0, 0], whole, "tab:purple", style, "the knee")
        axes[0, 0].plot(sel.t, np.degrees(sel.q), "k", ls=style.ls)
        axes[0, 1].plot(sel.t, sel.q_m, "tab:blue", ls=style.ls)
        if task == "stance":
            valid = sel.stiffness_valid.to_numpy(dtype=bool)
            axes[1, 0].plot(sel.t, np.where(valid, sel.stiffness_estimate, np.nan), "tab:green", ls=style.ls)
        else:
            axes[1, 0].plot(sel.t, sel.torque, "tab:green", ls=style.ls)
        axes[1, 1].plot(sel.t, sel.power, "tab:red", ls=style.ls, label=style.label("electrical"))
        axes[1, 1].plot(sel.t, sel.power_mechanical, "tab:purple", ls=style.line(":"), lw=style.width(1.5, True),
                        label=style.label("mechanical at the slider"))

    return plot


def _task_finish(task: str, title: str):
    def finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
        axes = canvas.axes
        axes[0, 0].set(ylabel="joint angle q [deg]", title="joint angle")
        axes[0, 1].set(ylabel=r"slider $q_m$ [-]", title="slider position")
        if task == "stance":
            axes[1, 0].set(xlabel="time [s]", ylabel="stiffness estimate M/q [Nm/rad]", title="joint stiffness")
        else:
            axes[1, 0].set(xlabel="time [s]", ylabel="actuator torque [Nm]", title="joint torque")
        axes[1, 1].set(xlabel="time [s]", ylabel="motor power [W]", title="slider drive power")
        legend_if_any(axes[1, 1], loc="best")
        legend_if_any(axes[0, 0], loc="best")  # the time the knee left the modelled range, where it did
        canvas.fig.suptitle(title)

    return finish


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    """The knee tasks' figures only for tasks every run has (a task whose load has no posture has no motion)."""
    ran = set.intersection(*(set(o.tables["tasks"].frame.task.unique()) for o in outs))
    return [
        FigureDef("step_responses", _step_make, _step_plot, _step_finish),
        FigureDef("sea_stability", lambda outs: Canvas(*new_figure(6.4, 4.0)), _sea_plot, _sea_finish),
        *([FigureDef("fig7_stance", _task_make, _task_plot("stance"),
                     _task_finish("stance", "Fig. 7 (Braun 2018) analogue: stabilisation (stance) task"))] if "stance" in ran else []),
        *([FigureDef("fig8_swing", _task_make, _task_plot("swing"),
                     _task_finish("swing", "Fig. 8 (Braun 2018) analogue: swing task"))] if "swing" in ran else []),
    ]  # fmt: skip


def draw(out: StageOutput) -> dict[str, Figure]:
    """Step responses, the SEA stability map against (15), and Fig. 7-, Fig. 8-like knee tasks."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
