"""Figures of a design study: the optimisation history, the parameter importances, parallel coordinates.

Input is the study's table (one row per finished trial, the columns of a sweep table), its parameters and
objective column, and the importances Optuna computed (pnsa_cli/sweep/study.py); output is matplotlib
Figures, never saved here. Infeasible designs are grey throughout; the best trial (the one --best runs)
is red. Axes carry units from the spec schema and the metrics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib import colormaps  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

GREY = "0.72"
BEST = "tab:red"


def _label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name, "")
    return f"{name} [{unit}]" if unit and unit not in ("1", "bool") else name


def _groups(table: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks of the completed trials with a finite objective: not infeasible, infeasible; and the objective."""
    value = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float) if column in table else np.full(len(table), np.nan)
    ok = (table["status"] == "complete").to_numpy() & np.isfinite(value)
    bad = table["verdict"].astype(str).to_numpy() == "infeasible"
    return ok & ~bad, ok & bad, value


def history(table: pd.DataFrame, units: dict[str, str], column: str, direction: str, best: int | None) -> Figure:
    """Objective against trial number, the best so far among the designs that are not infeasible."""
    fig = Figure(figsize=(7.2, 4.0), layout="constrained")
    ax = fig.add_subplot()
    good, bad, value = _groups(table, column)
    n = table["point"].to_numpy()
    ax.plot(n[bad], value[bad], "x", color=GREY, ms=5, label="infeasible design (its objective)")
    ax.plot(n[good], value[good], "o", color="tab:blue", ms=4, label="trial (not infeasible)")
    if good.any():
        order = np.argsort(n[good])
        v = value[good][order]
        running = np.minimum.accumulate(v) if direction == "minimize" else np.maximum.accumulate(v)
        ax.step(n[good][order], running, where="post", color="k", lw=1.4, label="best so far")
    if best is not None and (n == best).any():
        k = int(np.flatnonzero(n == best)[0])
        ax.plot([n[k]], [value[k]], "*", color=BEST, ms=14, mec="k", mew=0.6, label=f"best: trial {best}", zorder=5)
    failed = int((table["status"] != "complete").sum())
    ax.set_xlabel("trial [1]")
    ax.set_ylabel(_label(column, units))
    clipped = 0
    if good.any():  # the axis follows the designs that count; infeasible ones far off it are counted, not drawn
        lo, hi = float(value[good].min()), float(value[good].max())
        span = max(hi - lo, 0.1 * abs(hi), 1e-12)
        bottom, top = lo - 0.6 * span, hi + 1.2 * span
        clipped = int(((value[bad] < bottom) | (value[bad] > top)).sum())
        ax.set_ylim(bottom, top)
    goal = "minimised" if direction == "minimize" else "maximised"
    off = [f"{failed} failed trials"] if failed else []
    off += [f"{clipped} infeasible designs beyond the axis"] if clipped else []
    ax.set_title(f"Optimisation history: {column} {goal}" + (f"\n({' and '.join(off)} not drawn)" if off else ""), fontsize=10)
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right center", fontsize=8)
    return fig


def importances(imp: dict[str, Any]) -> Figure:
    """Optuna's parameter importances (PED-ANOVA over the feasible trials), largest first."""
    values = imp.get("importances") or {}
    fig = Figure(figsize=(7.2, 0.45 * max(len(values), 2) + 1.3), layout="constrained")
    ax = fig.add_subplot()
    names = sorted(values, key=lambda k: values[k])
    ax.barh(range(len(names)), [values[k] for k in names], color="tab:blue", label="importance")
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_xlabel("importance [1] (shares of the objective's variation, summing to 1)")
    ax.set_title(f"Parameter importances: {imp.get('evaluator', '')} over {imp.get('trials', 0)} feasible trials", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return fig


def _position(values: np.ndarray, low: float, high: float, log: bool) -> np.ndarray:
    if log:
        return (np.log(values) - math.log(low)) / (math.log(high) - math.log(low))
    return (values - low) / (high - low)


def parallel(table: pd.DataFrame, units: dict[str, str], params: Sequence[Any], column: str, direction: str, best: int | None) -> Figure:
    """One vertical axis per parameter (its search range, bottom to top) and a line per trial through its values,
    coloured by the objective; infeasible designs grey, the best trial red."""
    fig = Figure(figsize=(max(7.2, 1.25 * len(params) + 2.5), 4.6), layout="constrained")
    ax = fig.add_subplot()
    good, bad, value = _groups(table, column)
    x = np.arange(len(params))
    pos = np.vstack([_position(pd.to_numeric(table[p.path], errors="coerce").to_numpy(dtype=float), p.low, p.high, p.log)
                     for p in params]) if len(table) else np.zeros((len(params), 0))  # fmt: skip
    for k in np.flatnonzero(bad):
        ax.plot(x, pos[:, k], color=GREY, lw=0.7, alpha=0.6, zorder=1)
    cmap = colormaps["viridis_r" if direction == "minimize" else "viridis"]
    norm = Normalize(*(np.nanmin(value[good]), np.nanmax(value[good])) if good.any() else (0.0, 1.0))
    for k in np.flatnonzero(good)[np.argsort(value[good])[::-1 if direction == "minimize" else 1]]:  # the best on top
        ax.plot(x, pos[:, k], color=cmap(norm(value[k])), lw=1.0, alpha=0.9, zorder=2)
    n = table["point"].to_numpy()
    if best is not None and (n == best).any():
        k = int(np.flatnonzero(n == best)[0])
        ax.plot(x, pos[:, k], color=BEST, lw=2.6, zorder=4)
    for i, p in enumerate(params):
        ax.axvline(i, color="k", lw=0.8, zorder=0)
        ax.text(i, -0.04, f"{p.low:.4g}", ha="center", va="top", fontsize=7)
        ax.text(i, 1.04, f"{p.high:.4g}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, [_label(p.path, units).replace(" [", "\n[") for p in params], fontsize=7, rotation=30, ha="right")
    ax.set_xlim(-0.3, len(params) - 0.7)
    ax.set_ylim(-0.12, 1.12)
    ax.set_yticks([0, 0.5, 1], ["lower bound", "middle", "upper bound"], fontsize=8)
    ax.set_ylabel("position in the search range [1]\n(log scale for :log ranges)")
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    bar = fig.colorbar(sm, ax=ax, pad=0.01)
    bar.set_label(_label(column, units), fontsize=8)
    keys = [Line2D([], [], color=GREY, lw=1, label="infeasible design"), Line2D([], [], color=BEST, lw=2.6, label=f"best: trial {best}")]
    ax.legend(handles=keys if best is not None else keys[:1], loc="upper center", bbox_to_anchor=(0.5, -0.32), ncols=2, fontsize=8)
    ax.set_title(f"Parallel coordinates: {len(table)} finished trials, coloured by {column}", fontsize=10)
    return fig


def study_figures(table: pd.DataFrame, units: dict[str, str], params: Sequence[Any], column: str, direction: str,
                  best: int | None, imp: dict[str, Any]) -> dict[str, Callable[[], Figure]]:
    """name -> a function drawing that figure (drawn one at a time, each closed after saving)."""
    out: dict[str, Callable[[], Figure]] = {}
    if not len(table):
        return out
    out["history"] = partial(history, table, units, column, direction, best)
    if imp.get("importances"):
        out["importances"] = partial(importances, imp)
    out["parallel_coordinates"] = partial(parallel, table, units, params, column, direction, best)
    return out
