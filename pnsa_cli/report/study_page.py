"""A design study's report.html: what was searched, the best design (linked to its report), the figures
(optimisation history, parameter importances, parallel coordinates) and every trial with its verdict.

Built from the study folder (sweep.json with ``"kind": "study"``, sweep.parquet, selection.json,
importances.json, figures/*.png) through the store, so it can be rebuilt at any time. Self-contained like
the sweep page: styles inline, figures embedded, the only link the best design's own report beside it.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from pnsa_cli.report.build import fmt
from pnsa_cli.report.html import SWEEP_CSS as _CSS
from pnsa_cli.report.html import sweep_run_link as _run_link
from pnsa_cli.tracking import runs, store

FIGURE_NOTES = {
    "history": "Each completed trial's objective against its number; grey × an infeasible design (a check failed), the line the "
               "best so far among the designs that are not infeasible, the red ★ the best trial, run once more as a tracked run.",
    "importances": "How much of the objective's variation over the feasible trials each parameter explains (Optuna's "
                   "PED-ANOVA evaluator).",
    "parallel_coordinates": "One vertical axis per parameter, its search range from bottom to top; a line per trial through "
                            "its values, coloured by the objective; grey lines are infeasible designs, the red line the best trial.",
}  # fmt: skip


def _num(value: Any) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f"<td class='num' title='{value!r}'>{html.escape(f'{value:.4g}')}</td>"
    if isinstance(value, float):
        return "<td class='num'>—</td>"
    if isinstance(value, int) and not isinstance(value, bool):
        return f"<td class='num'>{value}</td>"
    return f"<td>{html.escape(fmt(value))}</td>"


def study_html(sweep_dir: Path) -> str:
    info = store.read_json(sweep_dir / runs.SWEEP_FILE)
    table = store.read_table(sweep_dir / runs.SWEEP_TABLE)
    frame, units = table.frame, table.units
    selection = store.read_json(sweep_dir / "selection.json") if (sweep_dir / "selection.json").is_file() else None
    imp = store.read_json(sweep_dir / "importances.json") if (sweep_dir / "importances.json").is_file() else {}
    paths = list(info.get("paths", []))
    column = str(info.get("column", ""))
    out = sweep_dir.parent.parent
    sid = str(info.get("sweep_id", sweep_dir.name))
    status = str(info.get("status", ""))
    goal = "minimise" if info.get("direction") == "minimize" else "maximise"
    parts = [f"<h1>pnsa study {html.escape(sid)}</h1>"]
    parts.append(
        f"<p>spec <b>{html.escape(str(info.get('spec_name', '')))}</b> ({html.escape(str(info.get('spec_source', '')))}) · "
        f"{goal} <b>{html.escape(column)}</b>{' [' + html.escape(units.get(column, '')) + ']' if units.get(column) else ''} · "
        f"sampler {html.escape(str(info.get('sampler', '')))}{'' if info.get('seed') is None else ', seed ' + str(info.get('seed'))} · "
        f"status <b class='{html.escape(status)}'>{html.escape(status)}</b> · {info.get('point_count', 0)} of {info.get('trials')} trials: "
        f"{info.get('done', 0)} completed ({info.get('infeasible', 0)} infeasible), {info.get('failed', 0)} failed, "
        f"{info.get('reused', 0)} from earlier attempts · started {html.escape(str(info.get('started', '')))} · "
        f"{fmt(float(info.get('seconds') or 0.0))} s</p>"
    )
    if info.get("overrides"):
        parts.append("<p class='note'>Every trial also sets " + html.escape(" ".join(map(str, info["overrides"]))) + " (--set).</p>")
    parts.append("<p class='note'>A trial is one design: the spec with the parameters' values set, computed like a sweep point "
                 "(its metrics, checks and verdict, no run folder). The verdict is the constraint: an infeasible design (a failed "
                 "check) is infeasible to Optuna, ranked by how far its failed checks are beyond their limits.</p>")

    parts.append("<h2 id='parameters'>Parameters</h2>")
    rows = "".join(f"<tr><td>{html.escape(p['path'])}</td><td>{html.escape(units.get(p['path'], ''))}</td>{_num(float(p['low']))}"
                   f"{_num(float(p['high']))}<td>{'log' if p.get('log') else 'linear'}{', integer' if p.get('integer') else ''}</td></tr>"
                   for p in info.get("params", []))  # fmt: skip
    parts.append("<table><tr><th>parameter</th><th>unit</th><th>lower</th><th>upper</th><th>scale</th></tr>" + rows + "</table>")

    parts.append("<h2 id='best'>Best design</h2>")
    best = None
    if selection is None:
        parts.append("<p class='note'>No trial completed.</p>")
    else:
        best = selection.get("point")
        among = f"among the {selection.get('candidates')} of {selection.get('completed')} completed trials that are not infeasible"
        if best is None:
            parts.append(f"<p class='failed'>No design {html.escape(among)}: every completed trial is infeasible.</p>")
        else:
            row = selection.get("row", {})
            run = _run_link(out, sweep_dir, selection.get("run_id"))
            if selection.get("run_error"):
                run = f"none: its run failed ({html.escape(str(selection['run_error']))})"
            parts.append(f"<p>Trial <b>{best}</b>, {html.escape(among)}: {html.escape(column)} = <b>{html.escape(fmt(selection.get('value')))}</b>"
                         f"{' ' + html.escape(units.get(column, '')) if units.get(column) else ''}, verdict "
                         f"<span class='{html.escape(str(row.get('verdict', '')))}'>{html.escape(str(row.get('verdict') or '—'))}</span>; "
                         f"its report: {run}.</p>")  # fmt: skip
            vals = "".join(f"<tr><td>{html.escape(p)}</td>{_num(row.get(p))}<td>{html.escape(units.get(p, ''))}</td></tr>" for p in paths)
            parts.append("<table><tr><th>parameter</th><th>value</th><th>unit</th></tr>" + vals + "</table>")
            command = " ".join([str(info.get("spec_source") or "SPEC"), *(f"--set {o}" for o in info.get("overrides", [])),
                                *(f"--set {p}={row.get(p)!r}" for p in paths)])  # fmt: skip
            parts.append(f"<p class='note'>The same design by hand: <code>pnsa run {html.escape(command)}</code>.</p>")

    parts.append("<h2 id='figures'>Figures</h2>")
    figures = [n for n in info.get("figures", []) if (sweep_dir / "figures" / f"{n}.png").is_file()]
    if not figures:
        parts.append("<p class='note'>No figures (no trial finished, or the study ran with --no-study-figures).</p>")
    if imp and not imp.get("importances"):
        parts.append(f"<p class='note'>Parameter importances: {html.escape(str(imp.get('note', 'not computed')))}.</p>")
    for name in figures:
        data = base64.b64encode(store.read_bytes(sweep_dir / "figures" / f"{name}.png")).decode()
        parts.append(f"<figure id='{html.escape(name)}'><img alt='{html.escape(name)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{html.escape(name)}: {html.escape(FIGURE_NOTES.get(name, ''))}</figcaption></figure>")

    parts.append("<h2 id='trials'>Trials</h2>")
    parts.append("<p class='note'>Infeasible designs and failed runs are greyed, with their reason; the best trial is highlighted. "
                 "Every metric and check of each trial is in sweep.parquet.</p>")
    head = ["trial", *paths, "status", "verdict", column, "run", "reason"]
    body = []
    for row in frame.to_dict(orient="records"):
        cls = "best" if best is not None and row["point"] == best else (
            "failed" if row["status"] != "complete" else ("infeasible" if row.get("verdict") == "infeasible" else ""))
        verdict = str(row.get("verdict") or "—")
        cells = [_num(int(row["point"])), *(_num(row[p]) for p in paths), f"<td>{html.escape(str(row['status']))}</td>",
                 f"<td class='{html.escape(verdict)}'>{html.escape(verdict)}</td>", _num(float(row[column]) if column in row else math.nan),
                 f"<td>{_run_link(out, sweep_dir, row.get('run_id'))}</td>",
                 f"<td>{html.escape(str(row.get('reason') or row.get('error') or ''))}</td>"]  # fmt: skip
        body.append(f"<tr class='{cls}'>" + "".join(cells) + "</tr>")
    header = "".join(f"<th>{html.escape(h)}{' [' + html.escape(units[h]) + ']' if units.get(h) and h in (*paths, column) else ''}</th>"
                     for h in head)  # fmt: skip
    parts.append(f"<div class='scroll'><table><tr>{header}</tr>{''.join(body)}</table></div>")
    title = html.escape(f"pnsa study {sid}")
    return f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title><style>{_CSS}</style></head><body>{''.join(parts)}</body></html>"


def write_study_page(sweep_dir: Path) -> Path:
    target = sweep_dir / "report.html"
    store.write_text(target, study_html(sweep_dir))
    return target
