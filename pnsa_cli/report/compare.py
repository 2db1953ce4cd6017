"""The diff page of two runs: are they the same design, the spec fields and metrics that differ, and their
figures overlaid (A dashed, B solid), drawn by the very figure functions of their reports from the stored tables.

Like a report, the page is one self-contained HTML file (figures embedded, no scripts, no requests).
"""

from __future__ import annotations

import importlib
import io
import os
from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from pnsa_cli.report.html import TocEntry, anchor, details, esc, fmt, full, ident, page, png_figure, toc, verdict_word
from pnsa_cli.tracking import store
from pnsa_cli.tracking.diff import RunDiff, format_relative, spec_change

RELATIVE_CHANGE = "relative change = (B − A) / |A|: signed, relative to run A; ±inf where A is 0; new / gone where one run lacks the metric"


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def overlay_figures(run_a: Path, run_b: Path, stage: str, module: str) -> tuple[dict[str, bytes], list[str], list[str]]:
    """One stage's figures of both runs overlaid: {name: PNG}, and the figures only A or only B has."""
    out_a, _ = store.load_stage_folder(run_a / stage)
    out_b, _ = store.load_stage_folder(run_b / stage)
    mod = importlib.import_module(module)
    drawn = mod.overlay(out_a, out_b, (run_a.name, run_b.name))
    try:
        return {name: _png(fig) for name, fig in drawn.figures.items()}, drawn.only_a, drawn.only_b
    finally:
        for fig in drawn.figures.values():
            plt.close(fig)


def _relative_link(target: Path, page_dir: Path) -> str:
    return Path(os.path.relpath(target, page_dir)).as_posix()


def _spec_table(diff: RunDiff) -> str:
    rows = diff.spec if diff.design.same else diff.spec[diff.spec.section_in_both]
    if not len(rows):
        return "<p>No spec field differs" + ("" if diff.design.same else " within the sections both specs have") + ".</p>"
    body = "".join(
        f"<tr><td><code class='id'>{ident(r.path)}</code></td><td>{esc(r.unit)}</td><td>{esc(r.a)}</td><td>{esc(r.b)}</td>"
        f"<td class='num'>{esc(spec_change(r.a, r.b))}</td></tr>"
        for r in rows.itertuples()
    )
    head = "<tr><th>spec field</th><th>unit</th><th>A</th><th>B</th><th>relative change</th></tr>"
    more = len(diff.spec) - len(rows)
    tail = f"<p class='meta'>{more} more field(s) of sections only one spec has are not listed.</p>" if more else ""
    return f"<div class='scroll'><table><thead>{head}</thead><tbody>{body}</tbody></table></div>{tail}"


def _metric_rows(frame: pd.DataFrame) -> str:
    body = []
    for r in frame.itertuples():
        cls = " class='changed'" if r.differs else ""
        cells = [f"<td><code class='id'>{ident(r.metric)}</code></td>", f"<td>{esc(r.unit)}</td>"]
        for v in (r.a, r.b, r.change):
            cells.append(f"<td class='num' title='{esc(full(v))}'>{esc(fmt(v))}</td>")
        cells.append(f"<td class='num' title='{esc(full(r.rel_change))}'>{esc(format_relative(r.rel_change, r.status))}</td>")
        body.append(f"<tr{cls}>{''.join(cells)}</tr>")
    head = "<tr><th>metric</th><th>unit</th><th>A</th><th>B</th><th>B − A</th><th>relative change</th></tr>"
    return f"<div class='scroll'><table><thead>{head}</thead><tbody>{''.join(body)}</tbody></table></div>"


def diff_page(
    run_a: Path,
    run_b: Path,
    diff: RunDiff,
    figure_modules: Mapping[str, str],
    page_dir: Path,
    tolerances: tuple[float, float],
) -> str:
    """The page: header (design, verdicts, links to both reports), spec diff, metrics, overlays per common stage.

    figure_modules -- stage name -> its figure module (the registry's `Stage.figures`)
    page_dir       -- where the page is written, so the links to the runs' reports are relative
    """
    man_a, man_b = store.read_json(run_a / "manifest.json"), store.read_json(run_b / "manifest.json")
    entries = [TocEntry("Runs", "runs", []), TocEntry("Spec", "spec", []), TocEntry("Metrics", "metrics", [])]
    parts = [f"<h1 id='top'>pnsa diff: {esc(run_a.name)} vs {esc(run_b.name)}</h1>"]
    rows = []
    for tag, run, man in (("A", run_a, man_a), ("B", run_b, man_b)):
        link = _relative_link(run / "report.html", page_dir)
        report = f"<a href='{esc(link)}'>report</a>" if (run / "report.html").is_file() else "no report"
        rows.append(
            f"<tr><td>{tag} ({'dashed' if tag == 'A' else 'solid'})</td><td><code>{esc(run.name)}</code></td>"
            f"<td>{esc(man.get('spec_name', ''))}</td><td>{esc(', '.join(man.get('stages', {})))}</td>"
            f"<td>{esc(man.get('status', '?'))}</td><td>{esc(verdict_word(man.get('verdict')))}</td><td>{report}</td></tr>"
        )
    head = "<tr><th>run</th><th>id</th><th>spec</th><th>stages</th><th>status</th><th>verdict</th><th></th></tr>"
    cls = "feasible" if diff.design.same else "warnings"
    parts.append(
        f"<section id='runs'><h2>Runs</h2><div class='scroll'><table><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table></div>"
        f"<div class='banner {cls}'><div class='head'>{esc(diff.design.summary())}</div></div></section>"
    )
    parts.append(f"<section id='spec'><h2>Spec fields that differ</h2>{_spec_table(diff)}</section>")
    rtol, atol = tolerances
    changed = diff.shown_metrics(everything=False)
    unchanged = diff.metrics[~diff.metrics.index.isin(changed.index)]
    only = [s for s in diff.stages_a if s not in diff.stages_b], [s for s in diff.stages_b if s not in diff.stages_a]
    metric_parts = [
        f"<p class='meta'>{int(diff.metrics.differs.sum())} of {len(diff.metrics)} metrics differ "
        f"(|B − A| &gt; atol + rtol·max(|A|, |B|), rtol = {rtol:g}, atol = {atol:g}); {esc(RELATIVE_CHANGE)}.</p>",
        _metric_rows(changed) if len(changed) else "<p>No metric of the stages both runs ran differs.</p>",
    ]
    if len(unchanged):
        metric_parts.append(details(f"Other metrics ({len(unchanged)}: equal, or of a stage only one run ran)", _metric_rows(unchanged)))
    parts.append(f"<section id='metrics'><h2>Metrics</h2>{''.join(metric_parts)}</section>")

    overlay_entries: list[TocEntry] = []
    plots = []
    for stage in diff.common_stages:
        module = figure_modules.get(stage)
        if module is None or not (run_a / stage / "stage.json").is_file() or not (run_b / stage / "stage.json").is_file():
            continue
        pngs, only_a, only_b = overlay_figures(run_a, run_b, stage, module)
        sid = anchor("overlay", stage)
        children = []
        block = [f"<section id='{sid}'><h3>Stage: {esc(stage)}</h3>"]
        for name, png in pngs.items():
            fid = anchor("overlay", stage, name)
            block.append(png_figure(png, name, fid, f"{name}: A dashed, B solid"))
            children.append(TocEntry(name, fid, []))
        for tag, names in (("A", only_a), ("B", only_b)):
            if names:
                block.append(f"<p class='note'>Only run {tag} has: {esc(', '.join(names))} (not overlaid).</p>")
        block.append("</section>")
        plots.append("".join(block))
        overlay_entries.append(TocEntry(stage, sid, children))
    missing = []
    for tag, names in (("A", only[0]), ("B", only[1])):
        if names:
            missing.append(f"<li>only run {tag} ran: {esc(', '.join(names))}</li>")
    missing_html = f"<p>Stages not overlaid:</p><ul>{''.join(missing)}</ul>" if missing else ""
    if not plots:
        plots.append("<p>The two runs have no stage in common: nothing to overlay.</p>")
    entries.append(TocEntry("Figures, overlaid", "overlays", overlay_entries))
    parts.append(f"<section id='overlays'><h2>Figures, overlaid (A dashed, B solid)</h2>{missing_html}{''.join(plots)}</section>")
    return page(f"pnsa diff {run_a.name} {run_b.name}", toc("pnsa diff", entries), "".join(parts))
