"""Figure of the task stage: the task as the robot must hold it, before anything is optimised.

Schmit & Okada 2012, Table 1: each waypoint's stop window [t1, t2] at its joint values q-bar (the inverse
kinematics' solution, or as given), drawn per joint inside the URDF's joint range. What a designer checks here
is that the IK put the arm where they meant (an elbow up where they wanted it down shows at once) and how far
each joint travels between windows; the trajectory between them is the co-design's to plan.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import Canvas, FigureDef, Style, coordinate_axis, draw_overlay, draw_single, joint_unit
from pnsa_cli.results import StageOutput


def _joints(outs: Sequence[StageOutput]) -> list[int]:
    return sorted({int(j) for o in outs for j in o.tables["joints"].frame.joint})


def _make(outs: Sequence[StageOutput]) -> Canvas:
    joints = _joints(outs)
    fig = Figure(figsize=(9.6, 1.7 * len(joints) + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(joints), 1, sharex=True))
    return Canvas(fig, dict(zip(joints, axes, strict=True)))


def _payload_spans(canvas: Canvas, out: StageOutput) -> None:
    pl = out.tables["payloads"].frame if "payloads" in out.tables else None
    if pl is None or not len(pl):
        return
    for ax in canvas.axes.values():
        for p in pl.itertuples():
            ax.axvspan(p.t0, p.t1, color="tab:green", alpha=0.12, zorder=0, label=f"payload carried ({p.name}, {p.mass:g} kg)")


def _plot_recording(canvas: Canvas, out: StageOutput, style: Style) -> None:
    rec = out.tables["recording"]
    joints = out.tables["joints"].frame.set_index("joint")
    for j, ax in canvas.axes.items():
        scale = coordinate_axis(joint_unit(rec, "q", j))[0]
        r = rec.frame[rec.frame.joint == j].sort_values("t")
        column = bool(r.column.iloc[0]) if len(r) else False
        ax.plot(r.t, scale * r.q, "o-" if column else "-", color="tab:blue" if column else "0.5", ms=2.5, lw=0.8, ls=style.ls,
                label=style.label("recorded samples" if column else "held at task.trajectory.fixed (no column)"))  # fmt: skip
        row = joints.loc[j]
        if bool(row.bounded):
            for edge in (row.q_lower, row.q_upper):
                ax.axhline(scale * float(edge), color="tab:red", lw=0.8, ls="--", label=style.label("URDF joint range"))
        canvas.ctx.setdefault("names", {})[j] = (str(row["name"]), str(row["type"]), bool(row.sprung))
    canvas.ctx["recorded"] = True


def _plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    if not style.overlay:
        _payload_spans(canvas, out)
    if "recording" in out.tables and len(out.tables["recording"].frame):
        _plot_recording(canvas, out, style)
        return
    wq = out.tables["waypoint_joints"]
    wp = out.tables["waypoints"].frame.reset_index(drop=True)
    joints = out.tables["joints"].frame.set_index("joint")
    for j, ax in canvas.axes.items():
        if j not in joints.index:
            continue
        scale = coordinate_axis(joint_unit(wq, "q", j))[0]
        rows = wq.frame[wq.frame.joint == j].sort_values("index")
        q = scale * rows.q.to_numpy(float)
        t1, t2 = wp.t1.to_numpy(float), wp.t2.to_numpy(float)
        # the order of the windows, end of one to the start of the next: not the trajectory, which the co-design plans
        ax.plot(np.column_stack([t1, t2]).ravel(), np.repeat(q, 2), color="0.55", ls=style.ls if style.overlay else ":", lw=0.9,
                label=style.label("from window to window (order only; the co-design plans the motion)"))  # fmt: skip
        for k in range(len(wp)):
            rest = bool(wp.stop.iloc[k])
            width = max(t2[k] - t1[k], 0.0)
            if width > 0:
                ax.plot([t1[k], t2[k]], [q[k], q[k]], color="tab:blue" if rest else "tab:orange", lw=4, ls=style.ls, solid_capstyle="butt",
                        label=style.label("stop window (at rest)" if rest else "window passed through"))  # fmt: skip
            else:
                ax.plot([t1[k]], [q[k]], "o", color="tab:blue" if rest else "tab:orange", ms=6,
                        **style.markers(label=style.label("waypoint at one instant, at rest" if rest else "via point")))  # fmt: skip
            if not style.overlay:
                ax.annotate(str(wp.name.iloc[k]), (0.5 * (t1[k] + t2[k]), q[k]), textcoords="offset points", xytext=(0, 5),
                            ha="center", fontsize=7)  # fmt: skip
        row = joints.loc[j]
        if bool(row.bounded):
            for edge in (row.q_lower, row.q_upper):
                ax.axhline(scale * float(edge), color="tab:red", lw=0.8, ls="--", label=style.label("URDF joint range"))
        canvas.ctx.setdefault("names", {})[j] = (str(row["name"]), str(row["type"]), bool(row.sprung))


def _finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    wq = outs[-1].tables["waypoint_joints"]
    items = list(canvas.axes.items())
    for j, ax in items:
        name, kind, sprung = canvas.ctx.get("names", {}).get(j, (f"joint {j}", "", False))
        shown = coordinate_axis(joint_unit(wq, "q", j))[1]
        ax.set_ylabel(f"{name}\n({kind}{', sprung' if sprung else ''}) [{shown}]", fontsize=8)
    items[-1][1].set_xlabel("time in the cycle [s]")
    seen: dict[str, object] = {}
    for _, ax in items:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    canvas.fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center", ncol=2, frameon=False)
    canvas.fig.suptitle("The task: the recorded motion per joint (task.trajectory)" if canvas.ctx.get("recorded")
                        else "The task (Schmit & Okada 2012, Table 1): the waypoints' joint values in their stop windows")  # fmt: skip


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    return [FigureDef("task_waypoints", _make, _plot, _finish)]


def draw(out: StageOutput) -> dict[str, Figure]:
    """The waypoints' joint values over their windows, per joint, inside the URDF's range."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
