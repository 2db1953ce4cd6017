"""Sweep figures: the plotted numbers are the table's numbers, failed points are gaps, names are stable.

A synthetic sweep table (metric m = 10 x + y over a 3 x 2 grid, an extra zipped parameter, one failed
point) is built here; expected line data and heat-map cells are computed from it directly.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.sweep.figures import heat_map, metric_vs_parameter, sweep_figures, varying_metrics
from pnsa_cli.sweep.grid import Group, Param, make_grid


def synthetic():
    grid = make_grid(
        [
            Group((Param("s.x", (1.0, 2.0, 3.0)), Param("s.z", (10, 20, 30)))),  # x zipped with z
            Group((Param("s.y", (0.1, 0.2)),)),
            Group((Param("s.w", ("a",)),)),  # a one-value group: no figure of its own
        ]
    )
    points = grid.points()
    frame = pd.DataFrame(
        {
            "point": range(len(points)),
            "s.x": [p["s.x"] for p in points],
            "s.z": [p["s.z"] for p in points],
            "s.y": [p["s.y"] for p in points],
            "s.w": [p["s.w"] for p in points],
            "status": ["complete"] * len(points),
        }
    )
    frame["m"] = 10 * frame["s.x"] + frame["s.y"]
    frame["const"] = 1.0
    frame.loc[3, "status"] = "failed"  # x = 2, y = 0.2
    frame.loc[3, "m"] = np.nan
    units = {"s.x": "m", "s.y": "N/m", "m": "Nm/rad"}
    return grid, frame, units


def test_figure_names_one_per_group_and_pair():
    grid, frame, units = synthetic()
    figs = sweep_figures(frame, grid, ["m"], units)
    assert sorted(figs) == ["heatmap_s_x__s_y", "vs_s_x", "vs_s_y"]


def test_lines_carry_the_table_values_and_gaps_for_failures():
    grid, frame, units = synthetic()
    fig = metric_vs_parameter(frame, grid, 0, ["m"], units)
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert len(lines) == 2  # one per value of y
    for line, y in zip(lines, (0.1, 0.2), strict=True):
        np.testing.assert_array_equal(line.get_xdata(), [1.0, 2.0, 3.0])
        expected = 10 * np.array([1.0, 2.0, 3.0]) + y
        if y == 0.2:
            expected[1] = np.nan  # the failed point
        np.testing.assert_array_equal(line.get_ydata(), expected)
    assert ax.get_xlabel() == "s.x [m]" and ax.get_ylabel() == "m [Nm/rad]"
    assert "zipped with s.z" in fig._suptitle.get_text()


def test_heat_map_cells_are_the_table_values():
    grid, frame, units = synthetic()
    fig = heat_map(frame, grid, 0, 1, ["m"], units)
    image = fig.axes[0].images[0].get_array()
    expected = np.array([[10 * x + y for x in (1.0, 2.0, 3.0)] for y in (0.1, 0.2)])
    np.testing.assert_array_equal(image.data[~image.mask], expected[~image.mask])
    assert image.mask.tolist() == [[False, False, False], [False, True, False]]  # failed point grey
    assert "at s.w=a" in fig._suptitle.get_text()


def test_constant_metrics_are_not_plotted_by_default():
    grid, frame, _ = synthetic()
    assert varying_metrics(frame, ["m", "const"]) == ["m"]
    assert sweep_figures(frame, grid, [], {}) == {}


def _offsets(ax):
    """Scatter marks of an axes, by marker colour: the grey crosses and the red star."""
    out = {}
    for coll in ax.collections:
        rgba = tuple(np.round(coll.get_facecolor()[0], 2)) if len(coll.get_facecolor()) else tuple(np.round(coll.get_edgecolor()[0], 2))
        out[rgba] = [tuple(map(float, xy)) for xy in coll.get_offsets()]
    return out


def test_best_point_and_infeasible_designs_are_marked():
    grid, frame, units = synthetic()
    frame["verdict"] = "feasible"
    frame.loc[[1, 3], "verdict"] = "infeasible"  # point 3 also failed: no value, no mark
    line = metric_vs_parameter(frame, grid, 0, ["m"], units, best=4)
    marks = _offsets(line.axes[0])
    red, grey = (1.0, 0.0, 0.0, 1.0), (0.45, 0.45, 0.45, 1.0)
    # point 4 is x = 3, y = 0.1 (m = 30.1); point 1 is x = 1, y = 0.2 (m = 10.2)
    assert marks[red] == [(3.0, 30.1)] and marks[grey] == [(1.0, 10.2)]
    heat = heat_map(frame, grid, 0, 1, ["m"], units, best=4)
    cells = _offsets(heat.axes[0])
    assert cells[red] == [(2.0, 0.0)] and cells[(0.35, 0.35, 0.35, 1.0)] == [(0.0, 1.0)]  # (column, row) of the cells
    assert "grey cell or gap: no value there" in heat._supxlabel.get_text()


def _covering_sweep():
    """A 5 x 6 grid whose lines (one per y) visit every height at every x: a legend inside any panel covers a point."""
    grid = make_grid([Group((Param("s.x", (1.0, 2.0, 3.0, 4.0, 5.0)),)), Group((Param("s.y", (1, 2, 3, 4, 5, 6)),))])
    points = grid.points()
    frame = pd.DataFrame(
        {
            "point": range(len(points)),
            "s.x": [p["s.x"] for p in points],
            "s.y": [p["s.y"] for p in points],
            "status": ["complete"] * len(points),
            "verdict": ["feasible"] * len(points),
        }
    )
    frame["m"] = (frame["s.x"] + frame["s.y"]) % 6  # series j is a saw tooth shifted by j: every (x, m) cell is hit
    frame["n"] = (2 * frame["s.x"] - frame["s.y"]) % 6
    frame.loc[2, "verdict"] = "infeasible"
    return grid, frame


def _plotted_points(fig):
    """Display coordinates of every plotted point: line markers and scatter offsets, of every axes."""
    fig.canvas.draw()
    out = []
    for ax in fig.axes:
        for line in ax.get_lines():
            xy = line.get_xydata()
            out.append(ax.transData.transform(xy[np.isfinite(xy).all(axis=1)]))
        for coll in ax.collections:
            out.append(coll.get_offset_transform().transform(coll.get_offsets()))
    return np.vstack(out)


def _legends(fig):
    return [leg for leg in [*fig.legends, *(ax.get_legend() for ax in fig.axes)] if leg is not None]


def test_sweep_legend_covers_no_point():
    grid, frame = _covering_sweep()
    for group in (0, 1):
        fig = metric_vs_parameter(frame, grid, group, ["m", "n"], {}, best=7)
        points = _plotted_points(fig)
        legends = _legends(fig)
        assert len(legends) == 1  # one key for the panels, which all show the same series
        box = legends[0].get_window_extent()
        inside = (points[:, 0] >= box.x0) & (points[:, 0] <= box.x1) & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1)
        assert not inside.any(), f"the legend covers {int(inside.sum())} plotted points: {points[inside].tolist()}"
        # and it is inside the figure, not cut off
        assert box.x1 <= fig.bbox.x1 + 1 and box.y0 >= fig.bbox.y0 - 1 and box.y1 <= fig.bbox.y1 + 1
