"""Figures of a sweep: the chosen metrics against one swept parameter, and heat maps over two.

Input is the sweep table (one row per point) and the grid; output is matplotlib Figures, never
saved here. One figure per grid group plots each metric (one panel each) against the group's first
parameter, one line per combination of the other groups' values. One figure per pair of groups
shows each metric as a heat map over their first parameters, with any further groups fixed at their
first value (the title says which). Which metrics: what the sweep asks for (pnsa_cli/sweep/sweep.py
`chosen_metrics`), never every metric. Points whose run failed are gaps (lines) or grey cells
(heat maps); an infeasible design is drawn with a grey cross over its value; the best point of the
selection is a red star. Each figure says so in a last line under its title. Axes carry units from
the spec schema and the metrics.
"""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from pnsa_cli.report.figures.common import figure_legend  # noqa: E402
from pnsa_cli.sweep.grid import Grid  # noqa: E402

KEY = "grey cell or gap: no value there (the run failed, or the metric is not defined); grey ×: an infeasible design; red ★: the best point"
MAX_LEGEND_SERIES = 10  # beyond this many lines per panel the legend is dropped (colour still orders them)
PANEL_COLUMNS = 4


def _label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name, "")
    return f"{name} [{unit}]" if unit and unit not in ("1", "bool") else name


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def figure_name(*paths: str) -> str:
    return "__".join(p.replace(".", "_") for p in paths)


def _panels(n: int, title: str) -> tuple[Figure, list[Any]]:
    cols = min(PANEL_COLUMNS, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(3.3 * cols, 2.6 * rows + 0.8), layout="constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(n)]
    fig.suptitle(textwrap.fill(title, 45 * cols), fontsize=10)
    # what the marks mean, under the panels and wrapped to the figure's width (~65 characters a panel at 7 pt)
    fig.supxlabel(textwrap.fill(KEY, 65 * cols), fontsize=7, color="0.3")
    return fig, axes


def _positions(values: Sequence[Any]) -> tuple[np.ndarray, bool]:
    """x positions of a parameter's values: the values if numeric, else their index (categorical)."""
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return np.asarray(values, dtype=float), True
    return np.arange(len(values), dtype=float), False


def _value_key(value: Any) -> str:
    """The same key for a grid value and its sweep-table cell (numbers as floats, lists as JSON text)."""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, int | float | np.integer | np.floating):
        return repr(float(value))
    if isinstance(value, str):
        return value
    return json.dumps(value)


def _marks(table: pd.DataFrame, best: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Per row: an infeasible design (completed, judged infeasible); the selected best point."""
    done = (table["status"] == "complete").to_numpy()
    verdict = table["verdict"].astype(str).to_numpy() if "verdict" in table.columns else np.full(len(table), "")
    is_best = (table["point"] == best).to_numpy() if best is not None else np.zeros(len(table), dtype=bool)
    return done & (verdict == "infeasible"), is_best


def metric_vs_parameter(
    table: pd.DataFrame, grid: Grid, group: int, metrics: Sequence[str], units: dict[str, str], best: int | None = None
) -> Figure:
    """Each metric (a panel) against the first parameter of one group, one line per other-group combination."""
    g = grid.groups[group]
    x_path = g.params[0].path
    x_values = list(g.params[0].values)
    xs, numeric = _positions(x_values)
    others = [grid.groups[i].params[0].path for i in range(len(grid.groups)) if i != group and grid.groups[i].size > 1]
    zipped = [p.path for p in g.params[1:]]
    title = f"sweep: metrics against {x_path}"
    if zipped:
        title += f" (zipped with {', '.join(zipped)})"
    fig, axes = _panels(len(metrics), title)
    infeasible, is_best = _marks(table, best)
    series_keys = table[others].astype(str).agg(" ".join, axis=1) if others else pd.Series("", index=table.index)
    order = list(dict.fromkeys(series_keys))
    x_index = {_value_key(v): i for i, v in enumerate(x_values)}
    positions = np.array([x_index.get(_value_key(v), -1) for v in table[x_path]])
    ok = (table["status"] == "complete").to_numpy()
    for ax, metric in zip(axes, metrics, strict=True):
        y_all = pd.to_numeric(table[metric], errors="coerce").to_numpy(dtype=float)
        for j, key in enumerate(order):
            rows = (series_keys == key).to_numpy()
            y = np.full(len(x_values), np.nan)
            for pos, val, good in zip(positions[rows], y_all[rows], ok[rows], strict=True):
                if pos >= 0 and good:
                    y[pos] = val
            color = matplotlib.colormaps["viridis"](j / max(1, len(order) - 1)) if len(order) > 1 else "k"
            label = (
                ", ".join(f"{p}={_fmt(v)}" for p, v in zip(others, table.loc[rows, others].iloc[0], strict=True))
                if others
                else None
            )
            ax.plot(xs, y, marker="o", ms=3, lw=1.2, color=color, label=label)
        for flags, style in ((infeasible, {"marker": "x", "s": 40, "color": "0.45", "zorder": 3}),
                             (is_best, {"marker": "*", "s": 140, "color": "red", "edgecolors": "k", "linewidths": 0.5, "zorder": 4})):
            rows = flags & ok & (positions >= 0)
            if rows.any():
                ax.scatter(xs[positions[rows]], y_all[rows], **style)
        ax.set_xlabel(_label(x_path, units))
        ax.set_ylabel(_label(metric, units))
        ax.set_title(metric, fontsize=9)
        if not numeric:
            ax.set_xticks(xs, [_fmt(v) for v in x_values], rotation=30)
    if others and len(order) <= MAX_LEGEND_SERIES:
        # every panel has the same series: one key for the figure, right of the panels, where it covers no point
        figure_legend(fig, *axes[0].get_legend_handles_labels(), fontsize=7)
    return fig


def heat_map(
    table: pd.DataFrame, grid: Grid, group_x: int, group_y: int, metrics: Sequence[str], units: dict[str, str],
    best: int | None = None,
) -> Figure:
    """Each metric (a panel) over the first parameters of two groups; other groups at their first value."""
    px, py = grid.groups[group_x].params[0], grid.groups[group_y].params[0]
    fixed = {
        grid.groups[i].params[0].path: grid.groups[i].params[0].values[0]
        for i in range(len(grid.groups))
        if i not in (group_x, group_y)
    }
    rows = np.ones(len(table), dtype=bool)
    for path, value in fixed.items():
        rows &= table[path].map(_value_key).to_numpy() == _value_key(value)
    sub = table[rows]
    ix = {_value_key(v): i for i, v in enumerate(px.values)}
    iy = {_value_key(v): i for i, v in enumerate(py.values)}
    title = f"sweep: metrics over {px.path} and {py.path}"
    if fixed:
        title += " at " + ", ".join(f"{p}={_fmt(v)}" for p, v in fixed.items())
    fig, axes = _panels(len(metrics), title)
    infeasible, is_best = (flags[rows] for flags in _marks(table, best))
    ok = (sub["status"] == "complete").to_numpy()
    cx = sub[px.path].map(lambda v: ix.get(_value_key(v), -1)).to_numpy()
    cy = sub[py.path].map(lambda v: iy.get(_value_key(v), -1)).to_numpy()
    for ax, metric in zip(axes, metrics, strict=True):
        z = np.full((len(py.values), len(px.values)), np.nan)
        vals = pd.to_numeric(sub[metric], errors="coerce").to_numpy(dtype=float)
        for i, j, v, good in zip(cy, cx, vals, ok, strict=True):
            if i >= 0 and j >= 0 and good:
                z[i, j] = v
        masked = np.ma.masked_invalid(z)
        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.8")
        im = ax.imshow(masked, origin="lower", aspect="auto", cmap=cmap, interpolation="nearest")
        fig.colorbar(im, ax=ax, label=units.get(metric, "") if units.get(metric, "") not in ("", "1") else None)
        for flags, style in ((infeasible, {"marker": "x", "s": 60, "color": "0.35"}),
                             (is_best, {"marker": "*", "s": 160, "color": "red", "edgecolors": "k", "linewidths": 0.5})):
            cells = flags & ok & (cx >= 0) & (cy >= 0)
            if cells.any():
                ax.scatter(cx[cells], cy[cells], **style)
        ax.set_xticks(*_ticks(px.values))
        ax.set_yticks(*_ticks(py.values))
        ax.tick_params(axis="x", labelrotation=30)
        ax.set_xlabel(_label(px.path, units))
        ax.set_ylabel(_label(py.path, units))
        ax.set_title(metric, fontsize=9)
        ax.grid(False)
    return fig


def _ticks(values: Sequence[Any], most: int = 8) -> tuple[list[int], list[str]]:
    step = max(1, math.ceil(len(values) / most))
    idx = list(range(0, len(values), step))
    return idx, [_fmt(values[i]) for i in idx]


def varying_metrics(table: pd.DataFrame, metrics: Sequence[str]) -> list[str]:
    """Metrics that change across the completed points (constant ones make empty-looking panels)."""
    ok = table["status"] == "complete"
    out = []
    for m in metrics:
        v = pd.to_numeric(table.loc[ok, m], errors="coerce").to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        if v.size and np.ptp(v) > 1e-12 * max(1.0, float(np.max(np.abs(v)))):
            out.append(m)
    return out


def sweep_figures(
    table: pd.DataFrame, grid: Grid, metrics: Sequence[str], units: dict[str, str], best: int | None = None
) -> dict[str, Callable[[], Figure]]:
    """Every figure, drawn when called: ``vs_<param>`` per group of 2+ values, ``heatmap_<px>__<py>``
    per pair of such groups (drawing one at a time lets the caller show progress and free each)."""
    if not metrics or not len(table):
        return {}
    figs: dict[str, Callable[[], Figure]] = {}
    varied = [i for i, g in enumerate(grid.groups) if g.size > 1]
    for i in varied:
        figs[f"vs_{figure_name(grid.groups[i].params[0].path)}"] = partial(metric_vs_parameter, table, grid, i, metrics, units, best)
    for a in range(len(varied)):
        for b in range(a + 1, len(varied)):
            i, j = varied[a], varied[b]
            name = f"heatmap_{figure_name(grid.groups[i].params[0].path, grid.groups[j].params[0].path)}"
            figs[name] = partial(heat_map, table, grid, i, j, metrics, units, best)
    return figs
