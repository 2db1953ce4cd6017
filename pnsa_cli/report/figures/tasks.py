"""Figures of the tasks stage (issue 24): one set of springs for several tasks.

The shared nonlinear spring of each sprung joint beside every task's own, over the spring range, with the range
each task visits shaded: a task uses the spring only there. And each task's cost (11) without springs, with its
own springs and with the shared ones: the compromise sharing asks of it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import Canvas, FigureDef, Style, coordinate_axis, draw_overlay, draw_single, figure_legend, joint_unit
from pnsa_cli.results import StageOutput

_TASK_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def _sprung(outs: Sequence[StageOutput]) -> list[int]:
    return sorted(set.intersection(*(set(int(j) for j in o.tables["springs"].frame.joint) for o in outs)))


def _springs_make(outs: Sequence[StageOutput]) -> Canvas:
    joints = _sprung(outs)
    fig = Figure(figsize=(9.6, 2.8 * len(joints) + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(joints), 1))
    return Canvas(fig, dict(zip(joints, axes, strict=True)))


def _springs_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    table = out.tables["springs"]
    sp = table.frame[table.frame.design == "nonlinear"]
    ranges = out.tables["ranges"].frame
    tasks = list(dict.fromkeys(t for t in sp.task if t))
    for j, ax in canvas.axes.items():
        scale = coordinate_axis(joint_unit(table, "q", j))[0]
        for k, task in enumerate(tasks):
            color = _TASK_COLORS[k % len(_TASK_COLORS)]
            own = sp[(sp.joint == j) & (sp.spring == "own") & (sp.task == task)]
            ax.plot(scale * own.q, -own.w, color=color, ls=style.line("--"), lw=1.0, label=style.label(f"{task}'s own spring"))
            r = ranges[(ranges.joint == j) & (ranges.task == task)]
            if len(r) and not style.overlay:
                ax.axvspan(scale * float(r.q_min.iloc[0]), scale * float(r.q_max.iloc[0]), color=color, alpha=0.12, zorder=0,
                           label=f"range {task} visits")  # fmt: skip
        shared = sp[(sp.joint == j) & (sp.spring == "shared")]
        ax.plot(scale * shared.q, -shared.w, color="k", ls=style.ls, lw=1.8, label=style.label("shared spring"))


def _springs_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    table = outs[-1].tables["springs"]
    items = list(canvas.axes.items())
    for j, ax in items:
        shown = coordinate_axis(joint_unit(table, "q", j))[1]
        effort = joint_unit(table, "w", j)
        ax.set(xlabel=f"$q_{j}$ [{shown}]", ylabel=f"restoring {'force' if effort == 'N' else 'torque'} $-w_{j}$ [{effort}]")
    seen: dict[str, object] = {}
    for _, ax in items:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    figure_legend(canvas.fig, list(seen.values()), list(seen.keys()))
    canvas.fig.suptitle("One nonlinear spring for several tasks: the shared spring beside each task's own")


def _costs_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(8.4, 4.2), layout="constrained")
    return Canvas(fig, fig.subplots(1, 1))


def _costs_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    t = out.tables["tasks"].frame
    t = t[t.design == "nonlinear"].reset_index(drop=True)
    x = np.arange(len(t))
    pos, width = {"": (-0.27, 0.27), "A": (-0.3, 0.18), "B": (-0.1, 0.18)}[style.tag]
    ax = canvas.axes
    for i, (col, color, label) in enumerate((("C_no_spring", "0.6", "no springs (the task's own motion)"), ("C_own", "tab:blue", "its own springs"),
                                             ("C_shared", "tab:red", "the shared springs"))):  # fmt: skip
        ax.bar(x + pos + i * width, t[col], width * 0.95, **style.bar(color), label=style.label(label))
    canvas.ctx["names"] = list(t.task)
    canvas.ctx["unit"] = out.tables["tasks"].units["C_own"]


def _costs_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax, names = canvas.axes, canvas.ctx.get("names", [])
    ax.set_xticks(np.arange(len(names)), names)
    ax.set(xlabel="task", ylabel=f"C (11) [{canvas.ctx.get('unit', '')}]")
    ax.set_yscale("log")
    handles, labels = ax.get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("Each task's cost (11): without springs, with its own springs, with the springs it shares")


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    return [FigureDef("tasks_springs", _springs_make, _springs_plot, _springs_finish),
            FigureDef("tasks_costs", _costs_make, _costs_plot, _costs_finish)]  # fmt: skip


def draw(out: StageOutput) -> dict[str, Figure]:
    """The shared springs beside each task's own, and each task's cost with them."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
