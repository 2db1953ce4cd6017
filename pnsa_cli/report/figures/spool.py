"""Figures of the spool stage (Schmit & Okada 2012, Sec. 6): torque check and spool outlines per joint."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import Canvas, FigureDef, Style, coordinate_axis, draw_overlay, draw_single, joint_unit, legend_if_any
from pnsa_cli.results import StageOutput

_SPOOL_COLORS = {"variable": "tab:blue", "constant": "tab:orange"}


def _make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(9.6, 4.0), layout="constrained")
    return Canvas(fig, fig.subplots(1, 2, width_ratios=[1, 1]))


def _plot(joint: str):
    def plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
        ax1, ax2 = canvas.axes
        pr, va = out.tables["profiles"].frame, out.tables["validation"].frame
        sel = va[va.joint == joint]
        scale = coordinate_axis(joint_unit(out.tables["validation"], "q", joint))[0]
        ax1.plot(scale * sel.q, sel.target_torque, color="k", ls=style.ls, label=style.label("designed spring w"))
        ax1.plot(scale * sel.q, sel.realised_torque, color="tab:red", ls=style.line("--"), lw=style.width(1.5, True),
                 label=style.label("spool pair (forward model)"))
        for spool, color in _SPOOL_COLORS.items():
            s = pr[(pr.joint == joint) & (pr.spool == spool)]
            ax2.plot(1e3 * s.x, 1e3 * s.y, color=color, ls=style.ls, label=style.label(f"{spool}-torque spool contact curve"))

    return plot


def _finish(joint: str, title: str):
    def finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
        ax1, ax2 = canvas.axes
        ax2.plot(0, 0, "k+", ms=8, label="joint axis")
        ax2.set_aspect("equal", adjustable="datalim")
        table = outs[-1].tables["validation"]
        shown = coordinate_axis(joint_unit(table, "q", joint))[1]
        effort = joint_unit(table, "target_torque", joint)
        what = ("joint angle", "spring torque") if effort == "Nm" else ("joint position", "spring force")
        ax1.set(xlabel=f"{what[0]} q [{shown}]", ylabel=f"{what[1]} [{effort}]", title=f"{what[1].split()[1]} profile")
        ax2.set(xlabel="x [mm]", ylabel="y [mm]", title="spool outlines (body frame)")
        legend_if_any(ax1, loc="best")
        legend_if_any(ax2, loc="best")
        canvas.fig.suptitle(title)

    return finish


def _joints(out: StageOutput) -> list[str]:
    return [str(j) for j in out.tables["validation"].frame.joint.unique()]


def stl_mesh(payload: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(triangles (k, 3, 3) [mm], unit normals (k, 3)) of a binary STL's bytes (80-byte header, count, records)."""
    count = int(np.frombuffer(payload, dtype="<u4", count=1, offset=80)[0])
    rec = np.frombuffer(payload, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")], count=count, offset=84)
    return rec["v"].astype(float), rec["n"].astype(float)


def _part_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(9.6, 4.3), layout="constrained")
    axes = [fig.add_subplot(1, 3, k + 1, projection="3d") for k in range(3)]
    return Canvas(fig, axes)


_PART_VIEWS = (("variable", "variable-torque spool"), ("constant", "constant-torque spool"), ("pair", "the pair on one shaft"))


def _part_plot(joint: str):
    def plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        light = np.array([0.4, -0.5, 0.77])
        for ax, (name, _) in zip(canvas.axes, _PART_VIEWS, strict=True):
            tri, normal = stl_mesh(out.files[f"{joint}_{name}.stl"])
            shade = 0.35 + 0.65 * np.clip(normal @ light / np.linalg.norm(light), 0.0, 1.0)  # Lambert, an ambient floor
            base = np.array([0.55, 0.62, 0.72]) if name != "pair" else np.array([0.62, 0.6, 0.55])
            ax.add_collection3d(Poly3DCollection(tri, facecolors=shade[:, None] * base, edgecolors="none"))
            lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
            mid, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
            ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half), zlim=(mid[2] - half, mid[2] + half))
            ax.set_box_aspect((1, 1, 1))

    return plot


def _part_finish(joint: str):
    def finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
        for ax, (_, title) in zip(canvas.axes, _PART_VIEWS, strict=True):
            ax.set(xlabel="x [mm]", ylabel="y [mm]", zlabel="z [mm]", title=title)
            ax.tick_params(labelsize=6)
            ax.view_init(elev=28, azim=-55)
        canvas.fig.suptitle(f"Parts to make for joint {joint}: STEP and STL in the run's spool folder (Schmit 2012, Sec. 6)")

    return finish


def _has_parts(out: StageOutput, joint: str) -> bool:
    return all(f"{joint}_{name}.stl" in out.files for name, _ in _PART_VIEWS)


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    """One figure per joint every run has (in the first run's order), and its parts' preview where they were made."""
    order = _joints(outs[0])
    common = [j for j in order if all(j in _joints(o) for o in outs)]
    defs = []
    for j in common:
        k = order.index(j)
        title = f"Fig. {9 + k}: realisation of the spring of joint {j} (Schmit 2012, Sec. 6)" if k < 3 else f"Spring of joint {j} (Schmit 2012, Sec. 6)"
        defs.append(FigureDef(f"spool_{j}", _make, _plot(j), _finish(j, title)))
    if len(outs) == 1:  # a preview of one run's parts (two runs' solids do not overlay into one picture)
        defs += [FigureDef(f"parts_{j}", _part_make, _part_plot(j), _part_finish(j)) for j in common if _has_parts(outs[0], j)]
    return defs


def draw(out: StageOutput) -> dict[str, Figure]:
    """Figs. 9-11 analogues: target torque and realised torque, and the two spool outlines, per joint."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
