"""Figures of the codesign stage: Figs. 3-7 of Schmit & Okada 2012 and Table 2 as bars."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from pnsa_cli.report.figures.common import (
    Canvas,
    FigureDef,
    Style,
    draw_overlay,
    draw_single,
    figure_legend,
    key_line,
    level_colors,
    new_figure,
    outside_legend,
)
from pnsa_cli.results import StageOutput
from pnsa_cli.units import display, unit

_DESIGN_COLORS = {"none": "tab:gray", "linear": "tab:blue", "nonlinear": "tab:red"}
_DESIGNS = ("none", "linear", "nonlinear")
_TRAJECTORIES = ("initial", "optimal")


def _co(out: StageOutput) -> str:
    """The co-design's trajectory: optimal (the outer loop's), or given (a recorded motion, no outer loop)."""
    return "given" if set(out.tables["table2"].frame.trajectory) == {"given"} else "optimal"


def _base(out: StageOutput) -> str:
    """The trajectory of the no-spring baseline: the task's initial one, or the given motion itself."""
    return "initial" if _co(out) == "optimal" else "given"


def _joints(outs: Sequence[StageOutput]) -> list[int]:
    return sorted({int(j) for o in outs for j in o.tables["trajectory"].frame.joint.unique()})


def _sprung(outs: Sequence[StageOutput]) -> list[int]:
    """The joints with a spring in every run drawn (an unsprung joint has no spring panel to show)."""
    return sorted(set.intersection(*(set(int(j) for j in o.tables["springs"].frame.joint.unique()) for o in outs)))


def _type(out: StageOutput, j: int) -> str:
    """Joint j's URDF type (revolute, continuous, prismatic), from the limits table."""
    lim = out.tables["limits"].frame
    return str(lim.loc[lim.joint == j, "type"].iloc[0])


def _q(out: StageOutput, j: int, q) -> np.ndarray:
    """Joint coordinates as drawn: degrees for an angle, mm for a length (units.display)."""
    return np.asarray(q, float) * display(_type(out, j))[0]


def _q_label(out: StageOutput, j: int | None, name: str = "q") -> str:
    sub = f"$q_{j}$" if j is not None and name == "q" else name
    return f"{sub} [{display(_type(out, j))[1]}]" if j is not None else f"{name} [deg]"


def _effort(out: StageOutput, j: int) -> str:
    return unit("effort", _type(out, j))


def waypoint_labels(wp: pd.DataFrame, decimals: int = 9) -> list[tuple[str, float, float, float]]:
    """One label per distinct waypoint position: waypoints at the same place are named together.

    Table 1's p5 is p1 again at t = T (the motion is periodic), so "p1 = p5" instead of two overlapping labels.
    """
    groups: dict[tuple[float, float, float], list[str]] = {}
    for w in wp.itertuples():
        groups.setdefault((round(w.x, decimals), round(w.y, decimals), round(w.z, decimals)), []).append(str(w.name))
    return [(" = ".join(names), x, y, z) for (x, y, z), names in groups.items()]


# ----------------------------------------------------------------------------------------------
# Fig. 3: joint trajectories


def _fig3_make(outs: Sequence[StageOutput]) -> Canvas:
    joints = _joints(outs)
    fig = Figure(figsize=(9.6, 2.3 * len(joints) + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(joints), 1, sharex=True))
    return Canvas(fig, dict(zip(joints, axes, strict=True)))


def _fig3_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    tr = out.tables["trajectory"].frame
    if _co(out) == "given":  # one motion for every design: the recording and the spline the springs were designed on
        rec = out.tables["recording_samples"].frame
        for j, ax in canvas.axes.items():
            sel = tr[(tr.joint == j) & (tr.design == "nonlinear") & (tr.trajectory == "given")]
            ax.plot(sel.t, _q(out, j, sel.q), color="tab:red", ls=style.ls, label=style.label("smoothing spline (the designs' motion)"))
            r = rec[rec.joint == j]
            ax.plot(r.t, _q(out, j, r.q), "o", color="k", ms=2.5, **style.markers(label=style.label("recorded samples")))
        canvas.ctx["given"] = True
        return
    for j, ax in canvas.axes.items():
        sel = tr[(tr.joint == j) & (tr.design == "none") & (tr.trajectory == "initial")]
        ax.plot(sel.t, _q(out, j, sel.q), color="k", ls=style.line("--"), lw=style.width(1.3, True), label=style.label("initial"))
        for d in _DESIGNS:
            sel = tr[(tr.joint == j) & (tr.design == d) & (tr.trajectory == "optimal")]
            ax.plot(sel.t, _q(out, j, sel.q), color=_DESIGN_COLORS[d], ls=style.ls, label=style.label(f"optimal, {d} spring"))


def _fig3_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    wp = outs[-1].tables["waypoints"].frame
    axes = list(canvas.axes.values())
    for j, ax in canvas.axes.items():
        for w in wp.itertuples():
            ax.axvspan(w.t1, max(w.t2, w.t1 + 0.05), color="0.85", zorder=0)
        ax.set_ylabel(_q_label(outs[-1], j))
    axes[-1].set_xlabel("time [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    if len(wp):
        handles.append(Patch(color="0.85"))
        labels.append("stop window (Table 1)")
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("The recorded motion (task.trajectory) and the spline the springs are designed on" if canvas.ctx.get("given")
                        else "Fig. 3: joint trajectories (Schmit 2012)")  # fmt: skip


# ----------------------------------------------------------------------------------------------
# Fig. 4: end-effector path


def _fig4_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(7.6, 5.0), layout="constrained")
    return Canvas(fig, fig.add_subplot(projection="3d"))


def _fig4_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    ax, path = canvas.axes, out.tables["path"].frame
    if _co(out) == "optimal":
        sel = path[(path.design == "none") & (path.trajectory == "initial")]
        ax.plot(sel.x, sel.y, sel.z, color="k", ls=style.line("--"), lw=style.width(1.0, True), label=style.label("initial"))
    sel = path[(path.design == "nonlinear") & (path.trajectory == _co(out))]
    ax.plot(sel.x, sel.y, sel.z, color="tab:red", ls=style.ls, lw=1.5,
            label=style.label("optimal (nonlinear springs)" if _co(out) == "optimal" else "the recorded motion"))  # fmt: skip
    canvas.ctx["given"] = _co(out) == "given"


def _fig4_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax, wp = canvas.axes, outs[-1].tables["waypoints"].frame
    if len(wp):
        ax.scatter(wp.x, wp.y, wp.z, color="k", s=20, label="waypoints (Table 1)")
        for name, x, y, z in waypoint_labels(wp):
            ax.text(x, y, z, f"  {name}", fontsize=8)
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
    handles, labels = ax.get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels)  # beside the 3-D box: inside, it hid the path
    canvas.fig.suptitle("End-effector path of the recorded motion" if canvas.ctx.get("given") else "Fig. 4: end-effector path (Schmit 2012)")


# ----------------------------------------------------------------------------------------------
# Fig. 5: springs and torque decomposition


def _fig5_make(outs: Sequence[StageOutput]) -> Canvas:
    joints = _sprung(outs)
    fig = Figure(figsize=(9.6, 2.5 * len(joints) + 0.4), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(joints), 2))
    return Canvas(fig, dict(zip(joints, axes, strict=True)))


def _fig5_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    sp, tr = out.tables["springs"].frame, out.tables["trajectory"].frame
    nodes = out.tables["nodes"].frame
    co = _co(out)
    for j, row in canvas.axes.items():
        sel = sp[(sp.joint == j) & (sp.design == "nonlinear") & (sp.trajectory == co)]
        row[0].plot(_q(out, j, sel.q), -sel.w, color="tab:red", ls=style.ls)
        y_rows = nodes[(nodes.vector == "Y") & (nodes.joint == j) & (nodes.design == "nonlinear") & (nodes.trajectory == co)]
        n_nodes = len(y_rows) // 2  # Y holds (f_j, s_j dq) per node (25)
        if len(sel) and not style.overlay:
            for qn in np.linspace(sel.q.min(), sel.q.max(), max(2, n_nodes)):
                row[0].axvline(_q(out, j, qn), color="0.6", ls="--", lw=0.7)
        tsel = tr[(tr.joint == j) & (tr.design == "nonlinear") & (tr.trajectory == co)]
        row[1].plot(tsel.t, tsel.w, color="tab:red", ls=style.ls, label=style.label("spring w"))
        row[1].plot(tsel.t, tsel.u, color="tab:blue", ls=style.ls, label=style.label("actuator u"))
        row[1].plot(tsel.t, tsel.u0, color="k", ls=style.ls, lw=0.8, label=style.label("total u0 = u + w"))
        if co == "given" and "recording_samples" in out.tables:
            rec = out.tables["recording_samples"].frame
            r = rec[(rec.joint == j) & np.isfinite(rec.torque)]
            if len(r):
                row[1].plot(r.t, r.torque, "o", color="k", ms=2.5, **style.markers(label=style.label("measured torque (recording)")))


def _fig5_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    rows = list(canvas.axes.items())
    for j, row in rows:
        force = "torque" if _effort(outs[-1], j) == "Nm" else "force"
        row[0].set(xlabel=_q_label(outs[-1], j), ylabel=f"restoring {force} $-w_{j}$ [{_effort(outs[-1], j)}]")
        row[1].set(xlabel="time [s]", ylabel=f"joint {j} {force} [{_effort(outs[-1], j)}]")
    handles, labels = rows[0][1][1].get_legend_handles_labels()
    if len(outs) == 1:
        handles.append(key_line(color="0.6", ls="--", lw=0.7))
        labels.append("spring node")
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("Fig. 5: co-designed spring restoring torques and joint torque decomposition (Schmit 2012)")


# ----------------------------------------------------------------------------------------------
# Fig. 6: the lambda sweep


def _fig6_make(outs: Sequence[StageOutput]) -> Canvas:
    canvas = Canvas(*new_figure(7.4, 4.0))
    canvas.ctx["colors"] = level_colors(v for o in outs for v in o.tables["lambda_sweep"].frame["lambda"])
    return canvas


def _fig6_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    lam = out.tables["lambda_sweep"].frame
    j = int(lam.joint.iloc[0]) if len(lam) else None
    lam_unit = out.tables["lambda_sweep"].units["lambda"].replace("^4", "$^4$")
    for value, grp in lam.groupby("lambda", sort=True):
        canvas.axes.plot(_q(out, j, grp.q), -grp.w, color=canvas.ctx["colors"][float(value)], ls=style.ls,
                         label=style.label(f"$\\lambda$ = {value:g} {lam_unit}"))


def _fig6_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    lam = outs[-1].tables["lambda_sweep"].frame
    j = int(lam.joint.iloc[0]) if len(lam) else None
    canvas.axes.set(
        xlabel=_q_label(outs[-1], j),
        ylabel=f"restoring {'torque' if j is None or _effort(outs[-1], j) == 'Nm' else 'force'} -w [{'Nm' if j is None else _effort(outs[-1], j)}]",
        title="Fig. 6: nonlinearity tuned by the curvature penalty (Schmit 2012)",
    )
    outside_legend(canvas.axes, title="curvature penalty")


# ----------------------------------------------------------------------------------------------
# Fig. 7: stiffness-constrained spring


def _kinds(outs: Sequence[StageOutput]) -> list[str]:
    return [k for k in ("fixed", "co-optimised") if all((o.tables["constrained_spring"].frame.trajectory == k).any() for o in outs)]


def _fig7_make(outs: Sequence[StageOutput]) -> Canvas:
    kinds = _kinds(outs)
    fig = Figure(figsize=(3.9 * len(kinds) + 1.8, 4.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(kinds), sharey=True))
    return Canvas(fig, dict(zip(kinds, axes, strict=True)))


def _fig7_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    cs_all = out.tables["constrained_spring"].frame
    pts_all = out.tables["stiffness_points"].frame
    scale = 180.0 / np.pi if out.tables["constrained_spring"].units["q"] == "rad" else 1e3  # deg or mm (units.display)
    for kind, ax in canvas.axes.items():
        cs, pts = cs_all[cs_all.trajectory == kind], pts_all[pts_all.trajectory == kind]
        ax.plot(scale * cs.q, -cs.w_unconstrained, color="0.6", ls=style.ls, label=style.label("unconstrained"))
        ax.plot(scale * cs.q, -cs.w, color="k", ls=style.ls, label=style.label("with stiffness bounds"))
        span = 0.08 * (cs.q.max() - cs.q.min())
        for p in pts.itertuples():
            qq = np.array([p.q - span, p.q + span])
            color, own = ("tab:red", "-.") if p.active else ("tab:blue", ":")
            ax.plot(scale * qq, -(p.w - p.stiffness * (qq - p.q)), color=color, ls=style.line(own), lw=style.width(1.5, True))
            canvas.ctx.setdefault("active", set()).add(bool(p.active))


def _fig7_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    axes = list(canvas.axes.items())
    units = outs[-1].tables["constrained_spring"].units
    linear = units["q"] == "m"
    for kind, ax in axes:
        title = "Fig. 7: spring with local stiffness constraints" if kind == "fixed" else "Beyond Fig. 7: trajectory co-optimised with the bounds"
        ax.set(xlabel=f"q [{'mm' if linear else 'deg'}]", title=title)
    axes[0][1].set_ylabel(f"restoring {'force' if linear else 'torque'} -w [{units['w']}]")
    handles, labels = axes[0][1].get_legend_handles_labels()
    overlay = len(outs) > 1
    for active in sorted(canvas.ctx.get("active", set()), reverse=True):  # a key only for what is drawn
        color, own = ("tab:red", "-.") if active else ("tab:blue", ":")
        handles.append(key_line(color=color, ls="-" if overlay else own, lw=0.8 if overlay else 1.5))
        labels.append(f"{'active' if active else 'inactive'} constraint (tangent)")
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("Stiffness-constrained spring (Schmit 2012, Fig. 7)")


# ----------------------------------------------------------------------------------------------
# Table 2 as bars


_TABLE2_COLUMNS = 4  # bar panels per row: beyond it the design labels of neighbouring panels overlap


def _table2_make(outs: Sequence[StageOutput]) -> Canvas:
    joints = _joints(outs)
    cols = min(len(joints), _TABLE2_COLUMNS)
    rows = -(-len(joints) // cols)
    fig = Figure(figsize=(9.6, 3.5 * rows + 0.3), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax in axes[len(joints):]:
        ax.set_visible(False)
    return Canvas(fig, dict(zip(joints, axes, strict=False)))


def _groups(out: StageOutput) -> list[tuple[str, str]]:
    """Table 2's (trajectory, design) bars: initial and optimal, or the given motion's three designs."""
    return [("given", d) for d in _DESIGNS] if _co(out) == "given" else [(t, d) for t in _TRAJECTORIES for d in _DESIGNS]


def _table2_rows(out: StageOutput, j: int) -> pd.DataFrame:
    t2 = out.tables["table2"].frame
    return t2[t2.joint == j].set_index(["trajectory", "design"]).reindex(_groups(out))


def _table2_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    x = np.arange(len(_groups(out)))
    # single run: pnsa and the paper side by side; overlay: A, B and the paper
    pos, width = {"": (-0.2, 0.4), "A": (-0.27, 0.27), "B": (0.0, 0.27)}[style.tag]
    for j, ax in canvas.axes.items():
        sel = _table2_rows(out, j)
        ax.bar(x + pos, sel.mean_abs_u, width, **style.bar("tab:red"), label=style.label("pnsa"))


def _table2_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    groups = _groups(outs[-1])
    x = np.arange(len(groups))
    pos, width = (0.2, 0.4) if len(outs) == 1 else (0.27, 0.27)
    for j, ax in canvas.axes.items():
        sel = _table2_rows(outs[-1], j)
        if sel.has_paper_value.fillna(False).astype(bool).all():
            ax.bar(x + pos, sel.paper_mean_abs_u, width, color="0.6", label="Schmit 2012, Table 2")
        ax.set_xticks(x, [f"{d}, {t}" for t, d in groups], fontsize=7, rotation=35, ha="right", rotation_mode="anchor")
        ax.set_xlabel("spring design / trajectory")
        ax.set_ylabel(f"mean |u{j}| [{_effort(outs[-1], j)}]")
    first = next(iter(canvas.axes.values()))
    handles, labels = first.get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels)
    canvas.fig.suptitle("Mean absolute actuator torque per spring design on the recorded motion" if _co(outs[-1]) == "given"
                        else "Table 2: mean absolute actuator torque per design (Schmit 2012)")  # fmt: skip


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    defs = [
        FigureDef("fig3_trajectories", _fig3_make, _fig3_plot, _fig3_finish),
        FigureDef("fig4_path", _fig4_make, _fig4_plot, _fig4_finish),
        FigureDef("fig5_springs_torques", _fig5_make, _fig5_plot, _fig5_finish),
        FigureDef("fig6_lambda", _fig6_make, _fig6_plot, _fig6_finish),
    ]
    if all("constrained_spring" in o.tables for o in outs) and _kinds(outs):
        defs.append(FigureDef("fig7_constrained", _fig7_make, _fig7_plot, _fig7_finish))
    defs.append(FigureDef("table2", _table2_make, _table2_plot, _table2_finish))
    return defs


def draw(out: StageOutput) -> dict[str, Figure]:
    """Figs. 3-7 of Schmit & Okada 2012 and Table 2 as bars."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
