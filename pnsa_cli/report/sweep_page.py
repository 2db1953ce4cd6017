"""A sweep's report.html: the grid, the selection, every point with its verdict, and the sweep's figures.

Built from what the sweep folder holds (sweep.json, sweep.parquet, selection.json, figures/*.png),
through the store, so it can be rebuilt at any time (`pnsa rm` of a point rebuilds it). The page is
self-contained: styles inline, figures embedded as base64 PNG, no request leaves the file; the only
links are to the points' own report pages beside it in the runs folder (every point's with --runs, the
chosen design's otherwise).
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from pnsa_cli.report import html as html_parts
from pnsa_cli.report.build import fmt
from pnsa_cli.tracking import runs, store

_CSS = html_parts.SWEEP_CSS
FIGURE_NOTE = (
    "A grey cell (heat maps) or a gap (lines) is a point without a value: its run failed (the points table says "
    "why) or the metric is not defined for that design. A grey × marks an infeasible design, whose value is still "
    "drawn; the red ★ is the best point of the selection."
)


def _num(value: Any) -> str:
    """A number rounded for reading, its full precision in the cell's title."""
    if isinstance(value, float) and math.isfinite(value):
        return f"<td class='num' title='{value!r}'>{html.escape(f'{value:.4g}')}</td>"
    if isinstance(value, float):
        return "<td class='num'>—</td>"
    return f"<td>{html.escape(fmt(value))}</td>"


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return f"<td>{value}</td>"
    if isinstance(value, int | float):
        return _num(float(value)) if isinstance(value, float) else f"<td class='num'>{value}</td>"
    return f"<td>{html.escape(str(value))}</td>"


def sweep_html(sweep_dir: Path) -> str:
    info = store.read_json(sweep_dir / runs.SWEEP_FILE)
    table = store.read_table(sweep_dir / runs.SWEEP_TABLE)
    frame, units = table.frame, table.units
    selection = store.read_json(sweep_dir / "selection.json") if (sweep_dir / "selection.json").is_file() else None
    paths = list(info.get("paths", []))
    plotted = [c for c in info.get("plotted", []) if c in frame.columns]
    out = sweep_dir.parent.parent  # <out>/sweeps/<id>: the runs folder, wherever it was named from
    parts = [f"<h1>pnsa sweep {html.escape(info.get('sweep_id', sweep_dir.name))}</h1>"]
    status = str(info.get("status", ""))
    parts.append(
        f"<p>spec <b>{html.escape(str(info.get('spec_name', '')))}</b> ({html.escape(str(info.get('spec_source', '')))}) · "
        f"status <b class='{html.escape(status)}'>{html.escape(status)}</b> · {info.get('point_count')} points: "
        f"{info.get('done', 0)} done, {info.get('failed', 0)} failed, {info.get('cached', 0)} cached, {info.get('reused', 0)} reused"
        + (f", {info['removed']} removed" if info.get("removed") else "")
        + f" · started {html.escape(str(info.get('started', '')))} · {fmt(float(info.get('seconds') or 0.0))} s</p>"
    )
    verdicts = frame.loc[frame["status"] == "complete", "verdict"].astype(str).replace("", "—").value_counts() if "verdict" in frame else {}
    if len(verdicts):
        words = {"warnings": "with warnings"}
        counts = ", ".join(f"<span class='{html.escape(v)}'>{n} {html.escape(words.get(v, v))}</span>" for v, n in verdicts.items())
        parts.append(f"<p>Designs of the completed points: {counts}.</p>")
    if info.get("overrides"):
        parts.append("<p class='note'>Every point also sets " + html.escape(
            " ".join(map(str, info["overrides"]))) + " (--set).</p>")

    parts.append("<h2 id='grid'>Grid</h2>")
    rows = []
    for k, group in enumerate(info.get("grid", [])):
        for path, values in group.items():
            rows.append(f"<tr><td>{k}</td><td>{html.escape(path)}</td><td>{html.escape(units.get(path, ''))}</td>"
                        f"<td>{html.escape(', '.join(fmt(v) for v in values))}</td></tr>")
    parts.append("<p class='note'>Groups are crossed; the parameters of one group change together.</p>"
                 "<table><tr><th>group</th><th>parameter</th><th>unit</th><th>values</th></tr>" + "".join(rows) + "</table>")

    parts.append("<h2 id='selection'>Selection</h2>")
    best = None
    if selection is None:
        parts.append("<p class='note'>No --best objective was given.</p>")
    elif selection.get("error"):
        parts.append(f"<p class='failed'>{html.escape(selection['best'])}: {html.escape(selection['error'])}</p>")
    else:
        best = selection.get("point")
        where = " and ".join(selection.get("where", [])) or "no further constraint"
        among = ("all completed points (--any-verdict)" if selection.get("verdicts") == "any" else
                 f"the {selection.get('candidates')} of {selection.get('completed')} completed points that are not infeasible")
        met = f": {selection.get('feasible')} meet the constraints" if selection.get("where") else ""
        parts.append(f"<p>best <b>{html.escape(selection['best'])}</b> (column {html.escape(selection.get('column', ''))}), "
                     f"where {html.escape(where)}, among {html.escape(among)}{met}.</p>")
        if best is None:
            parts.append("<p class='failed'>No point qualifies.</p>")
        else:
            swept = ", ".join(f"{p} = {fmt(selection['row'].get(p))}" for p in paths)
            run = _run_link(out, sweep_dir, selection.get("run_id"))
            if selection.get("run_error"):
                run = f"none: its run failed ({html.escape(str(selection['run_error']))})"
            parts.append(f"<p>Point <b>{best}</b> ({html.escape(swept)}): {html.escape(selection.get('column', ''))} = "
                         f"{html.escape(fmt(selection.get('value')))}, run {run}.</p>")

    parts.append("<h2 id='points'>Points</h2>")
    parts.append("<p class='note'>Infeasible designs and failed runs are greyed, with their reason; the best point is highlighted. "
                 "The metrics are those the figures show.</p>")
    if info.get("point_runs") is False:
        example = " ".join([*(f"--set {o}" for o in info.get("overrides", [])), *(f"--set {p}={fmt(frame[p].iloc[0])}" for p in paths)])
        parts.append("<p class='note'>The points were computed without run folders (the default; <code>pnsa sweep --runs</code> "
                     "keeps every point as a tracked run): each is its row here, with every metric and check in sweep.parquet. "
                     + ("The chosen design was run as a tracked run (linked). " if selection and selection.get("run_id") else "")
                     + "Any point is a tracked run with one command, e.g. point 0: <code>pnsa run "
                     + html.escape(f"{info.get('spec_source') or 'SPEC'} {example}")
                     + "</code>.</p>")
    head = ["point", *paths, "status", "verdict", *plotted, "run", "reason"]
    body = []
    for row in frame.to_dict(orient="records"):
        cls = "best" if best is not None and row["point"] == best else (
            row["status"] if row["status"] in ("failed", "removed") else ("infeasible" if row.get("verdict") == "infeasible" else ""))
        verdict = str(row.get("verdict") or "—")
        cells = [_cell(row["point"]), *(_cell(row[p]) for p in paths), _cell(row["status"]),
                 f"<td class='{html.escape(verdict)}'>{html.escape(verdict)}</td>", *(_num(float(row[c])) for c in plotted),
                 f"<td>{_run_link(out, sweep_dir, row.get('run_id'))}</td>", _cell(row.get("reason") or row.get("error") or "")]
        body.append(f"<tr class='{cls}'>" + "".join(cells) + "</tr>")
    header = "".join(f"<th>{html.escape(h)}{' [' + html.escape(units[h]) + ']' if units.get(h) and h in plotted else ''}</th>" for h in head)
    parts.append(f"<div class='scroll'><table><tr>{header}</tr>{''.join(body)}</table></div>")

    figures = [n for n in info.get("figures", []) if (sweep_dir / "figures" / f"{n}.png").is_file()]
    parts.append("<h2 id='figures'>Figures</h2>")
    if not figures:
        parts.append("<p class='note'>No figures: none of the chosen metrics varies over the completed points, "
                     "or the sweep ran with --no-sweep-figures.</p>")
    else:
        parts.append(f"<p class='note'>Metrics shown: {html.escape(', '.join(plotted))}.</p>")
    for name in figures:
        data = base64.b64encode(store.read_bytes(sweep_dir / "figures" / f"{name}.png")).decode()
        caption = FIGURE_NOTE if name.startswith("heatmap_") else FIGURE_NOTE.replace("A grey cell (heat maps) or a gap (lines)", "A gap in a line")
        parts.append(f"<figure id='{html.escape(name)}'><img alt='{html.escape(name)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{html.escape(name)}: {html.escape(caption)}</figcaption></figure>")
    title = html.escape(f"pnsa sweep {info.get('sweep_id', sweep_dir.name)}")
    return f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title><style>{_CSS}</style></head><body>{''.join(parts)}</body></html>"


_run_link = html_parts.sweep_run_link


def write_sweep_page(sweep_dir: Path) -> Path:
    """The folder's report.html: a sweep's page, or a study's (`pnsa optimize`, sweep.json kind "study")."""
    if store.read_json(sweep_dir / runs.SWEEP_FILE).get("kind") == "study":
        from pnsa_cli.report.study_page import write_study_page

        return write_study_page(sweep_dir)
    target = sweep_dir / "report.html"
    store.write_text(target, sweep_html(sweep_dir))
    return target

