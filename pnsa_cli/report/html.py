"""The pieces every pnsa page shares: number formatting, tables, figures, the verdict banner and the page shell.

Pages are self-contained and work offline: one HTML file with its CSS inline, figures embedded as
base64 PNG, no scripts, no fonts or anything else fetched from elsewhere. Numbers are shown rounded
(4 significant digits) with the full value in the cell's title, so hovering shows every digit.
"""

from __future__ import annotations

import base64
import html
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

CSS = """
*{box-sizing:border-box}
html{scroll-padding-top:.6em}
body{margin:0;font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;color:#1d1d1f;line-height:1.45;background:#fff}
.layout{display:grid;grid-template-columns:15rem minmax(0,1fr);max-width:90rem;margin:0 auto}
nav.toc{position:sticky;top:0;align-self:start;max-height:100vh;overflow-y:auto;padding:1rem .9rem 2rem;font-size:.84rem;
  border-right:1px solid #e4e4e7;background:#fafafa}
nav.toc .title{font-weight:600;margin-bottom:.4rem;overflow-wrap:anywhere}
nav.toc ul{list-style:none;margin:.1rem 0 .3rem;padding-left:.75rem}
nav.toc>ul{padding-left:0}
nav.toc a{color:#2451a6;text-decoration:none;display:block;padding:.08rem 0;overflow-wrap:anywhere}
nav.toc a:hover{text-decoration:underline}
main{padding:.5rem 2rem 4rem;min-width:0}
h1{font-size:1.45rem;margin:.8rem 0 .3rem;overflow-wrap:anywhere}
h2{font-size:1.2rem;border-bottom:1px solid #d4d4d8;padding-bottom:.2rem;margin-top:2.2rem}
h3{font-size:1.02rem;margin-top:1.4rem}
p{max-width:60rem}
.meta{color:#52525b;font-size:.9rem;overflow-wrap:anywhere}
.note{color:#3f3f46}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:.4rem 0;font-size:.86rem}
td,th{border:1px solid #e4e4e7;padding:.22rem .55rem;text-align:left;vertical-align:top;overflow-wrap:break-word}
th{background:#f4f4f5;font-weight:600}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.changed td{background:#fffbea}
pre{background:#f6f6f7;padding:.8rem;white-space:pre-wrap;overflow-wrap:anywhere;font-size:.82rem}
code{font-size:.9em;overflow-wrap:anywhere}
figure{margin:1rem 0 1.6rem}
figure img{display:block;max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.82rem;color:#52525b;margin-top:.25rem}
details{margin:.5rem 0}
details>summary{cursor:pointer;font-weight:600;font-size:.92rem}
.banner{border-radius:6px;padding:.7rem 1rem;margin:1rem 0;border-left:.4rem solid}
.banner .head{font-weight:700;font-size:1.05rem}
.banner ul{margin:.4rem 0 0;padding-left:1.2rem}
.banner.feasible{background:#ecf8ee;border-color:#2e7d32}
.banner.warnings{background:#fff6e0;border-color:#c77700}
.banner.infeasible{background:#fdecec;border-color:#c62828}
.banner.unknown{background:#f2f2f3;border-color:#8e8e93}
.banner.failed{background:#fdecec;border-color:#8b0000}
.cards{display:grid;grid-template-columns:repeat(auto-fill,minmax(12.5rem,1fr));gap:.6rem;margin:.6rem 0}
.card{border:1px solid #e4e4e7;border-radius:6px;padding:.5rem .7rem;min-width:0}
.card .k{font-size:.78rem;color:#52525b}
.id,.card .k{overflow-wrap:normal;word-break:normal}
.card .v{font-size:1.2rem;font-variant-numeric:tabular-nums}
.card .u{font-size:.85rem;color:#52525b;margin-left:.2rem}
.s-pass{color:#1b5e20;font-weight:600}.s-warn{color:#9a5b00;font-weight:600}.s-fail{color:#b71c1c;font-weight:600}
.s-complete{color:#1b5e20;font-weight:600}.s-failed{color:#b71c1c;font-weight:600}
@media (max-width:56rem){.layout{grid-template-columns:1fr}nav.toc{position:static;max-height:none;border-right:0;border-bottom:1px solid #e4e4e7}}
"""


def esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def ident(name: Any) -> str:
    """An identifier (``codesign.multistart_abandoned_nonlinear``) escaped for a page, with a line-break
    opportunity (``<wbr>``) after each ``_`` and ``.``: it wraps between its words, never inside one (the CSS
    class ``id``, and ``.card .k``, turn off the breaking anywhere that long prose in cells needs)."""
    return re.sub(r"([._])", r"\1<wbr>", esc(name))


def anchor(*parts: str) -> str:
    """An element id from name parts (stage and figure names are identifiers already)."""
    return "-".join("".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in p) for p in parts)


def fmt(value: Any, digits: int = 4) -> str:
    """A number for people: `digits` significant digits, fixed notation between 1e-3 and 1e6, '—' for NaN.

    Integers and booleans are shown as they are; everything else as text.
    """
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "—"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v == 0:
            return "0"
        if 1e-3 <= abs(v) < 1e6:
            decimals = digits - 1 - math.floor(math.log10(abs(v)))  # negative: round to tens, hundreds, ...
            text = f"{round(v, decimals):.{max(0, decimals)}f}"
            return text.rstrip("0").rstrip(".") if "." in text else text
        return f"{v:.{digits - 1}e}"
    return str(value)


def full(value: Any) -> str:
    """The exact value, for a title (hover) attribute."""
    if isinstance(value, float | np.floating):
        return repr(float(value))
    return str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


def num_cell(value: Any, text: str | None = None) -> str:
    shown = fmt(value) if text is None else text
    if _is_number(value):
        return f"<td class='num' title='{esc(full(value))}'>{esc(shown)}</td>"
    return f"<td>{esc(shown)}</td>"


def table(frame: pd.DataFrame, headers: dict[str, str] | None = None, hide: Iterable[str] = (),
          cells: dict[str, Any] | None = None, row_class: Any = None) -> str:
    """An HTML table of a frame: numbers rounded (full value on hover), columns renamed or hidden.

    cells     -- column -> function(row) -> cell text, where a column is shown differently (e.g. '—')
    row_class -- function(row) -> CSS class of the row, or None
    """
    headers, cells, hidden = headers or {}, cells or {}, set(hide)
    cols = [c for c in frame.columns if c not in hidden]
    head = "".join(f"<th>{esc(headers.get(c, c))}</th>" for c in cols)
    body = []
    for _, row in frame.iterrows():
        tds = []
        for c in cols:
            if c in cells:
                tds.append(num_cell(row[c], cells[c](row)))
            else:
                tds.append(num_cell(row[c]))
        cls = row_class(row) if row_class else None
        attr = f" class='{esc(cls)}'" if cls else ""
        body.append(f"<tr{attr}>{''.join(tds)}</tr>")
    return f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"


def details(summary: str, body: str, open_: bool = False, id_: str | None = None) -> str:
    ident = f" id='{esc(id_)}'" if id_ else ""
    return f"<details{ident}{' open' if open_ else ''}><summary>{esc(summary)}</summary>{body}</details>"


def png_figure(png: bytes, name: str, id_: str, caption: str | None = None) -> str:
    data = base64.b64encode(png).decode()
    cap = f"<figcaption>{esc(caption if caption is not None else name)}</figcaption>"
    return f"<figure id='{esc(id_)}'><img alt='{esc(name)}' src='data:image/png;base64,{data}'>{cap}</figure>"


@dataclass
class TocEntry:
    """One line of the table of contents, and the entries nested under it."""

    text: str
    target: str
    children: list[TocEntry]


def toc(title: str, entries: Sequence[TocEntry]) -> str:
    def items(es: Sequence[TocEntry]) -> str:
        out = []
        for e in es:
            sub = f"<ul>{items(e.children)}</ul>" if e.children else ""
            out.append(f"<li><a href='#{esc(e.target)}'>{esc(e.text)}</a>{sub}</li>")
        return "".join(out)

    return f"<nav class='toc' aria-label='contents'><div class='title'>{esc(title)}</div><ul>{items(entries)}</ul></nav>"


def page(title: str, nav: str, body: str) -> str:
    head = f"<meta charset='utf-8'><meta name='viewport' content='width=device-width, initial-scale=1'><title>{esc(title)}</title><style>{CSS}</style>"
    return f"<!doctype html><html lang='en'><head>{head}</head><body><div class='layout'>{nav}<main>{body}</main></div></body></html>"


# ----------------------------------------------------------------------------------------------
# Verdicts (issue 13): the manifest's verdict and the checks behind it

VERDICT_HEADS = {
    "feasible": "Design feasible: every check passed",
    "warnings": "Design works, with warnings",
    "infeasible": "Design infeasible",
}


def verdict_banner(verdict: dict[str, Any] | None, checks: pd.DataFrame, run_status: str = "complete", id_: str = "verdict") -> str:
    """The banner at the top of a report: green feasible, amber warnings, red infeasible, grey unknown.

    verdict -- the manifest's `verdict` object, or None for runs made before verdicts existed
    checks  -- every stage's checks (stage, check, status, message, ...), to list the non-passing ones
    """
    if not verdict or verdict.get("status") not in VERDICT_HEADS:
        note = (
            "This run has no verdict in its manifest (it was made before pnsa judged designs, or did not finish): "
            "whether the design does its job is not stated."
        )
        if run_status == "failed":
            note = "The run failed before every stage could judge the design: see the error below."
        return f"<section id='{id_}' class='banner unknown'><div class='head'>Verdict unknown</div><p>{esc(note)}</p></section>"
    status = verdict["status"]
    failed, warned = list(verdict.get("failed", [])), list(verdict.get("warned", []))
    by_name = {f"{r.stage}.{r.check}": r for r in checks.itertuples()} if len(checks) else {}
    items = []
    for name, kind in [(n, "fail") for n in failed] + [(n, "warn") for n in warned]:
        row = by_name.get(name)
        message = row.message if row is not None else "(no message: the check is not in the stage's checks table)"
        items.append(f"<li><span class='s-{kind}'>{kind}</span> <code class='id'>{ident(name)}</code>: {esc(message)}</li>")
    n_checks = len(checks)
    head = VERDICT_HEADS[status] + (f" ({n_checks} check{'s' if n_checks != 1 else ''})" if status == "feasible" and n_checks else "")
    listed = f"<ul>{''.join(items)}</ul>" if items else ""
    partial = "<p>The run failed: these are the checks of the stages that finished.</p>" if verdict.get("partial") else ""
    return f"<section id='{id_}' class='banner {esc(status)}'><div class='head'>{esc(head)}</div>{listed}{partial}</section>"


def verdict_word(verdict: dict[str, Any] | None) -> str:
    return verdict["status"] if verdict and verdict.get("status") in VERDICT_HEADS else "unknown"


CHECK_HEADERS = {"status": "status", "check": "check", "value": "value", "limit": "limit", "unit": "unit", "message": "message"}


def checks_table(checks: pd.DataFrame) -> str:
    """A stage's checks, failures first."""
    order = {"fail": 0, "warn": 1, "pass": 2}
    frame = checks.assign(_o=checks.status.map(order)).sort_values("_o", kind="stable").drop(columns="_o")
    body = []
    for r in frame.itertuples():
        body.append(
            "<tr>"
            f"<td class='s-{esc(r.status)}'>{esc(r.status)}</td><td><code class='id'>{ident(r.check)}</code></td>"
            f"{num_cell(r.value)}{num_cell(r.limit)}<td>{esc(r.unit)}</td><td>{esc(r.message)}</td></tr>"
        )
    head = "".join(f"<th>{h}</th>" for h in CHECK_HEADERS.values())
    return f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"


# The pages of a sweep folder (pnsa_cli/report/sweep_page.py, study_page.py): their styles, and a link to a run's report
SWEEP_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.4em;word-break:break-all}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0;font-size:.85em}td,th{border:1px solid #ddd;padding:.2em .5em;text-align:left;vertical-align:top}
th{background:#f4f4f4}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.infeasible td,tr.failed td,tr.removed td{color:#888;background:#f3f3f3}tr.best td{background:#fff4d6;font-weight:600}
.feasible{color:#070}.warnings{color:#a60}.infeasible{color:#b00}.failed{color:#b00}.note{color:#555}
img{max-width:100%;border:1px solid #eee;margin:.5em 0}figure{margin:1em 0}figcaption{color:#555;font-size:.9em}
.scroll{overflow-x:auto}
"""


def sweep_run_link(out: Path, sweep_dir: Path, run_id: Any) -> str:
    """A link to a point's report, relative to the sweep folder (the page moves with the runs folder)."""
    if not isinstance(run_id, str) or not run_id:
        return "—"
    if not (out / run_id / "report.html").is_file():
        return html.escape(run_id) + " (removed)" if not (out / run_id).is_dir() else html.escape(run_id)
    return f"<a href='../../{html.escape(run_id)}/report.html'>{html.escape(run_id)}</a>"
