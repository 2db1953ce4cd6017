"""What every figure module shares: the matplotlib set-up, how one run is styled, and figure definitions.

Figures are for people: axes carry units, angles are shown in degrees where readers expect them,
and a figure that reproduces one of the papers' names it in its title.

Each figure is a `FigureDef`: `make` builds the empty figure and its axes for the runs it will show,
`plot` draws one run's stored tables into those axes in a given `Style`, and `finish` adds what is
drawn once (axis labels, titles, reference lines, legends). A stage's figure module lists its
figures in `figures(outputs)` and composes them in `draw(output) -> {name: Figure}` for one run;
`overlay(a, b)` composes the same functions for two runs, A dashed and B solid, which is what
`pnsa diff --plots` shows. Nothing here saves a figure: the store does.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from pnsa_cli.results import StageOutput, Table  # noqa: E402

plt.rcParams.update({"figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9, "legend.fontsize": 8})

NO_LABEL = "_nolegend_"


def new_figure(width: float = 6.4, height: float = 4.0) -> tuple[Figure, plt.Axes]:
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.add_subplot()


@dataclass(frozen=True)
class Style:
    """How one run is drawn: alone, with each curve's own line style, or as run A or B of an overlay.

    In an overlay the run's line style (A dashed, B solid) replaces the styles that tell curves apart
    in a single-run figure, and such secondary curves are drawn thinner instead; legend entries are
    made once (by run B) because both runs share the colours.
    """

    ls: str = "-"
    overlay: bool = False
    tag: str = ""

    def line(self, own: str = "-") -> str:
        return self.ls if self.overlay else own

    def width(self, own: float, secondary: bool = False) -> float:
        return 0.8 if self.overlay and secondary else own

    def label(self, text: str | None) -> str | None:
        if text is None or (self.overlay and self.tag == "A"):
            return NO_LABEL
        return text

    def key(self, single: str, overlay: str) -> str:
        """A legend text that names a line style: what that style means alone, or in an overlay."""
        return overlay if self.overlay else single

    def markers(self, **own: Any) -> dict[str, Any]:
        """Marker keywords: run A's markers are hollow and lighter, so B's filled ones stay readable on top."""
        if self.overlay and self.tag == "A":
            return {**own, "mfc": "none", "alpha": 0.6}
        return own

    def bar(self, color: Any) -> dict[str, Any]:
        """Bar keywords: run A's bars are dashed outlines, B's (and a single run's) are filled."""
        if self.overlay and self.tag == "A":
            return {"facecolor": "none", "edgecolor": color, "linestyle": "--", "linewidth": 1.2}
        return {"color": color}

    def offset(self, width: float) -> tuple[float, float]:
        """Position offset and width of a bar: side by side in an overlay (A left, B right)."""
        if not self.overlay:
            return 0.0, width
        return (-width / 4, width / 2) if self.tag == "A" else (width / 4, width / 2)


SINGLE = Style()
RUN_A = Style(ls="--", overlay=True, tag="A")
RUN_B = Style(ls="-", overlay=True, tag="B")


@dataclass
class Canvas:
    """A figure under construction: the figure, its axes (any shape a figure needs) and shared context
    (colour scales, levels common to every run shown), so each run's curves get the same colours."""

    fig: Figure
    axes: Any
    ctx: dict[str, Any] = field(default_factory=dict)


def _no_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    return None


@dataclass(frozen=True)
class FigureDef:
    """One figure of a stage: make the empty figure, plot a run into it, finish it once."""

    name: str
    make: Callable[[Sequence[StageOutput]], Canvas]
    plot: Callable[[Canvas, StageOutput, Style], None]
    finish: Callable[[Canvas, Sequence[StageOutput]], None] = _no_finish


def draw_single(defs: Iterable[FigureDef], out: StageOutput) -> dict[str, Figure]:
    """Every figure of one run."""
    figs: dict[str, Figure] = {}
    for d in defs:
        canvas = d.make([out])
        d.plot(canvas, out, SINGLE)
        d.finish(canvas, [out])
        figs[d.name] = canvas.fig
    return figs


@dataclass
class Overlay:
    """The overlay figures of two runs' stage outputs, and the figures only one of them has."""

    figures: dict[str, Figure]
    only_a: list[str]
    only_b: list[str]


def draw_overlay(
    figures: Callable[[Sequence[StageOutput]], list[FigureDef]],
    a: StageOutput,
    b: StageOutput,
    labels: tuple[str, str] = ("A", "B"),
) -> Overlay:
    """Both runs drawn into each figure they have in common: A dashed, B solid, with a key naming them."""
    common = figures([a, b])
    names_a = {d.name for d in figures([a])}
    names_b = {d.name for d in figures([b])}
    shown = {d.name for d in common}
    figs: dict[str, Figure] = {}
    for d in common:
        canvas = d.make([a, b])
        d.plot(canvas, a, RUN_A)
        d.plot(canvas, b, RUN_B)
        d.finish(canvas, [a, b])
        handles = [Line2D([], [], color="0.25", ls=RUN_A.ls), Line2D([], [], color="0.25", ls=RUN_B.ls)]
        canvas.fig.legend(
            handles,
            [f"A (dashed): {labels[0]}", f"B (solid): {labels[1]}"],
            loc="outside lower center",
            ncol=2,
            fontsize=8,
            frameon=False,
        )
        figs[d.name] = canvas.fig
    return Overlay(figs, sorted(names_a - shown), sorted(names_b - shown))


# ----------------------------------------------------------------------------------------------
# Helpers the figure modules share


def metrics_of(out: StageOutput) -> dict[str, float]:
    return {m.name: m.value for m in out.metrics}


def slider_color(q_m: float) -> Any:
    """One colour per slider position, the same in every run (so an overlay's curves pair up)."""
    return plt.cm.viridis(0.92 * min(max(float(q_m), 0.0), 1.0))


def level_colors(values: Iterable[float], cmap: Any = plt.cm.viridis) -> dict[float, Any]:
    """A colour for each distinct value (of every run shown), ordered."""
    levels = sorted(set(float(v) for v in values))
    return {v: cmap(0.92 * i / max(1, len(levels) - 1)) for i, v in enumerate(levels)}


def key_line(**kwargs: Any) -> Line2D:
    """A legend key for a line style (not an artist of the axes, so it never stands for data)."""
    return Line2D([], [], **{"color": "k", **kwargs})


def figure_legend(fig: Figure, handles: Sequence[Any], labels: Sequence[str], **kwargs: Any) -> None:
    """One key for all panels, right of them and centred in height: clear of the suptitle, which a legend at
    the upper right runs into as soon as its entries are long."""
    fig.legend(handles, labels, loc="outside right center", **kwargs)


def outside_legend(ax: plt.Axes, title: str | None = None, keys: Sequence[tuple[Any, str]] = (), **kwargs: Any) -> None:
    """A legend to the right of the axes, where it can cover no curve (constrained layout makes room).

    keys -- extra (handle, text) entries after the axes' labelled artists, e.g. what a line style means
    """
    handles, labels = ax.get_legend_handles_labels()
    handles, labels = handles + [h for h, _ in keys], labels + [t for _, t in keys]
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, title=title, **kwargs)


def legend_if_any(ax: plt.Axes, **kwargs: Any) -> None:
    """A legend only when some artist is labelled: no empty legend boxes."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, **kwargs)


def plot_if(ax: plt.Axes, x: Any, y: Any, *args: Any, **kwargs: Any) -> None:
    """Plot only when there is something to draw, so that no legend entry names a curve that is not there."""
    y = np.asarray(y, dtype=float)
    if y.size and np.isfinite(y).any():
        ax.plot(x, y, *args, **kwargs)


def symmetric_limits(values: Iterable[np.ndarray], margin: float = 0.08) -> tuple[float, float]:
    """±(largest |value|) with a margin: the y range of a torque family that is odd in q."""
    top = max((float(np.nanmax(np.abs(v))) for v in values if np.size(v) and np.isfinite(v).any()), default=1.0)
    top = top if top > 0 else 1.0
    return -(1 + margin) * top, (1 + margin) * top


def zoom_if_wide(ax: plt.Axes, values: np.ndarray, ratio: float = 20.0) -> plt.Axes | None:
    """An inset on the sign change of a stiffness axis whose positive values dwarf its negative ones.

    A linear axis keeps every curve straight where the data are straight (a symlog axis bends each
    curve where it crosses the threshold, kinks that come only from the axis). It stays readable while
    the largest value is at most `ratio` times the most negative one; beyond that, the negative range
    and the sign change are shown again in an inset, on the same linear scale, where nothing is drawn
    (upper left: stiffness grows with q_m).
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size or v.min() >= 0 or v.max() <= ratio * -v.min():
        return None
    top = -1.3 * v.min()
    ins = ax.inset_axes((0.06, 0.42, 0.42, 0.5))
    ins.set_label("zoom")  # an inset repeats its parent's axes and units: no labels of its own
    x_hi = -np.inf
    for line in ax.get_lines():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        style = {"color": line.get_color(), "ls": line.get_linestyle(), "lw": line.get_linewidth()}
        if line.get_transform() != ax.transData:  # axvline / axhline: blended transforms, redraw them as such
            if x.size and np.all(x == x[0]) and np.all(np.isin(y, (0.0, 1.0))):
                ins.axvline(x[0], **style)
            continue
        ins.plot(x, y, **style)
        below = x[np.isfinite(y) & (y <= top)]
        if below.size:
            x_hi = max(x_hi, below.max())
    x_lo = min(np.nanmin(np.asarray(line.get_xdata(), float)) for line in ax.get_lines() if line.get_transform() == ax.transData)
    ins.axhline(0.0, color="0.4", lw=0.8)
    ins.set_xlim(x_lo, x_hi if np.isfinite(x_hi) and x_hi > x_lo else None)
    ins.set_ylim(1.3 * v.min(), top)
    ins.tick_params(labelsize=7)
    ins.set_title("zoom on the sign change", fontsize=7)
    ax.indicate_inset_zoom(ins, edgecolor="0.5")
    return ins


def joint_unit(table: Table, column: str, joint: object) -> str:
    """The unit of ``column`` on the rows of ``joint`` (a long table of joints of several kinds keeps
    per-joint units, pnsa_cli.units.per_joint; otherwise the column's unit holds for every row)."""
    return table.joint_units.get(column, {}).get(str(joint), table.units[column])


def coordinate_axis(unit_si: str) -> tuple[float, str]:
    """(scale, unit) a joint coordinate in ``unit_si`` (rad or m) is drawn in: degrees or millimetres."""
    return (1e3, "mm") if unit_si == "m" else (180.0 / np.pi, "deg")
