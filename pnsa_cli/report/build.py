"""Reports built from stored results: one self-contained HTML page per run, and the reproduction table.

Everything here reads what the run folder holds (through the store), so a report can be rebuilt from
a run alone, offline: figures are embedded as base64 PNG (see report/html.py for the page's parts).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from pnsa_cli.papers import designs
from pnsa_cli.report.html import (
    TocEntry,
    anchor,
    checks_table,
    details,
    esc,
    fmt,
    full,
    ident,
    page,
    png_figure,
    table,
    toc,
    verdict_banner,
)
from pnsa_cli.tracking import store
from pnsa_cli.tracking.diff import spec_unit, summarise_files

__all__ = ["fmt", "markdown_table", "report_html", "reproduction_documents", "reproduction_rows", "run_checks"]

# Columns a table carries for machines, not readers: shown through the columns they qualify instead.
_REPRODUCTION_HEADERS = {"abs_diff": "ours − paper", "rel_diff": "relative", "paper": "paper", "ours": "ours"}


def markdown_table(frame: pd.DataFrame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(fmt(v).replace("|", "\\|") for v in row) + " |")
    return "\n".join(lines)


_markdown_table = markdown_table  # the name earlier callers import


def run_checks(run_dir: Path, stages: Sequence[str]) -> pd.DataFrame:
    """Every stage's verdict checks of a run (empty where a stage wrote none, or for runs made before checks)."""
    frames = []
    for name in stages:
        path = run_dir / name / "checks.parquet"
        if path.is_file():
            frames.append(store.read_table(path).frame)
    cols = ["stage", "check", "status", "value", "limit", "unit", "message"]
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True)[cols] if frames else pd.DataFrame({c: [] for c in cols})


def _relative_text(row: pd.Series) -> str:
    """The reproduction's relative difference, or '—' where it is undefined (the paper's value is 0)."""
    defined = bool(row["rel_diff_defined"]) if "rel_diff_defined" in row.index else pd.notna(row["rel_diff"])
    return f"{100 * row['rel_diff']:+.3g} %" if defined and pd.notna(row["rel_diff"]) else "—"


def _tolerance_text(row: pd.Series) -> str:
    """The tolerance a prediction is held to: relative to |paper| in percent, or absolute where the paper's value is 0."""
    if "tolerance" not in row.index or pd.isna(row["tolerance"]):
        return "—"
    if str(row.get("verdict", "")) in ("fitted", "shape only"):
        return "—"  # not held to a tolerance: fitted to agree, or only the shape is compared
    defined = bool(row["rel_diff_defined"]) if "rel_diff_defined" in row.index else True
    return f"±{100 * row['tolerance']:.3g} %" if defined else f"±{fmt(row['tolerance'])} {row['unit']}".rstrip()


_REPRODUCTION_COLUMNS = ("source", "quantity", "paper", "ours", "unit", "abs_diff", "rel_diff", "verdict", "tolerance", "run", "note")
_REPRODUCTION_CELLS = {"rel_diff": _relative_text, "tolerance": _tolerance_text}


def _reproduction_html(frame: pd.DataFrame, judged: bool = True) -> str:
    """The reproduction rows; judged=False (not the paper's design) leaves out the verdict and its tolerance."""
    hide = ("rel_diff_defined",) if judged else ("rel_diff_defined", "verdict", "tolerance")
    return table(frame, headers=_REPRODUCTION_HEADERS, hide=hide, cells=_REPRODUCTION_CELLS)


def paper_design(spec: dict[str, Any], stage: str) -> str | None:
    """None where this stage's design is its paper's (so its reproduction rows reproduce the paper), else why not.

    The rule (pnsa_cli/papers/designs.py): Braun 2018's stages need the prototype's actuator (leaf, extension
    spring, cam of Figs. 5(b), 6); the codesign stage needs `codesign.compare_with_table2` (the paper's arm and task).
    """
    if stage in designs.BRAUN2018_STAGES:
        differs = []
        for path, number in designs.BRAUN2018_ACTUATOR.items():
            value = _lookup(spec, path)
            if not isinstance(value, int | float) or isinstance(value, bool) or abs(value - number.value) > 1e-9 * abs(number.value):
                differs.append(f"{path} is {_spec_value(value, number.unit)[0] if value != '' else 'not given'}, "
                               f"the prototype's {_spec_value(number.value, number.unit)[0]} ({number.source})")
        if differs:
            return "the actuator is not Braun 2018's prototype: " + "; ".join(differs[:3]) + (f"; and {len(differs) - 3} more" if len(differs) > 3 else "")
        return None
    if stage == "codesign" and not _lookup(spec, "codesign.compare_with_table2"):
        return "codesign.compare_with_table2 is off: the robot and task are not said to be Schmit & Okada 2012's arm and Table 1"
    return None


def _spec_value(value: Any, unit: str = "") -> tuple[str, str]:
    """A spec value as short text (and its full form for a title): numbers as written, lists and mappings compact."""
    if isinstance(value, float):
        text = f"{value:g}"
    elif isinstance(value, dict | list):
        text = json.dumps(value, separators=(", ", ": "))
    else:
        text = str(value)
    shown = text if len(text) <= 90 else text[:87] + "…"
    return (f"{shown} {unit}".strip() if unit and not isinstance(value, dict | list) else shown), text


def _lookup(spec: dict[str, Any], path: str) -> Any:
    """The spec's value at a dotted path (a leaf, a list or a whole section), '' where there is none."""
    value: Any = spec
    for part in path.split("."):
        if not isinstance(value, dict) or part not in value:
            return ""
        value = value[part]
    return value


def _calibration_start(spec: dict[str, Any], name: str, spec_value: Any, start_text: str, unit: str) -> str:
    """Where a calibrated parameter's fit started, as the calibration chooses it: the unknown's `initial`,
    else the spec's value of the field, else the middle of the unknown's bounds."""
    unknowns = (spec.get("calibration") or {}).get("unknowns") or []
    unknown = next((u for u in unknowns if isinstance(u, dict) and u.get("name") == name), {})
    if unknown.get("initial") is not None:
        return f"calibrated, from the starting value {_spec_value(unknown['initial'], unit)[0]} (calibration.unknowns)"
    if spec_value is not None and spec_value != "":
        return f"calibrated, from the spec's starting value {start_text}"
    if unknown.get("lower") is not None and unknown.get("upper") is not None:
        return f"calibrated, from the middle of its bounds {_spec_value(unknown['lower'])[0]}-{_spec_value(unknown['upper'], unit)[0]}"
    return "calibrated"


def _choices_html(run_dir: Path, notes: dict[str, str], spec: dict[str, Any]) -> str:
    """The notes' fields with the value the models used: a calibrated parameter's fitted value, beside its starting value."""
    params = pd.DataFrame()
    path = run_dir / "calibration" / "parameters.parquet"
    if path.is_file():
        params = store.read_table(path).frame.set_index("parameter")
    rows = []
    for field, reason in notes.items():
        unit = spec_unit(field)
        spec_value = _lookup(spec, field)
        name = field.rsplit(".", 1)[-1]
        calibrated = field.startswith("actuator.") and name in params.index and params.loc[name, "source"] == "calibrated"
        start_text, start_full = _spec_value(spec_value, unit)
        if calibrated:
            used = float(params.loc[name, "value"])
            used_unit = str(params.loc[name, "unit"])
            used_cell = f"<td class='num' title='{esc(full(used))}'>{esc(fmt(used))} {esc(used_unit)}</td>"
            source = _calibration_start(spec, name, spec_value, start_text, used_unit)
        else:
            used_cell = f"<td title='{esc(start_full)}'>{esc(start_text)}</td>"
            source = "the spec"
        rows.append(f"<tr><td><code class='id'>{ident(field)}</code></td>{used_cell}<td>{esc(source)}</td><td>{esc(reason)}</td></tr>")
    head = "<tr><th>field</th><th>value the models used</th><th>from</th><th>reason</th></tr>"
    return f"<div class='scroll'><table><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table></div>"


def _summary_cards(metrics: pd.DataFrame, stages: Sequence[str], key_metrics: Mapping[str, Sequence[str]]) -> str:
    cards = []
    for stage in stages:
        for name in key_metrics.get(stage, ()):
            row = metrics[(metrics.stage == stage) & (metrics.metric == name)]
            if not len(row):
                continue
            r = row.iloc[0]
            unit = "" if r.unit in ("1", "bool") else r.unit
            title = f"{stage}.{name} = {full(r.value)} {r.unit}: {r.description}"
            cards.append(
                f"<div class='card' title='{esc(title)}'><div class='k'>{ident(stage + '.' + name)}</div>"
                f"<div><span class='v'>{esc(fmt(r.value))}</span><span class='u'>{esc(unit)}</span></div></div>"
            )
    return f"<div class='cards'>{''.join(cards)}</div>" if cards else ""


def _datasheet_html(frame: pd.DataFrame) -> str:
    """The datasheet after Grioli et al. 2015: quantity, value, unit ('not available' where it is not)."""
    return table(
        frame,
        hide=("available",),
        cells={"value": lambda r: fmt(r["value"]) if bool(r["available"]) else "not available"},
    )


def _targets_html(frame: pd.DataFrame) -> str:
    return table(frame, headers={"residual": "weighted relative residual"})


def _comparison_html(frame: pd.DataFrame) -> str:
    """The emulation's options side by side: effort (11), torques, energies, slider peaks, verdict. Left out of the
    page (kept in the table): the trajectory column (the heading says which row has its own) and the joint motor's
    energy (total minus slider), so that the verdict stays in view at 1280 px."""
    return table(frame, hide=("description", "joint", "trajectory", "joint_energy", "slider_work_net", "peak_slider_power"),
                 headers={"C11": "C (11) [N^2 m^2 s]", "C11_robot": "C (11), every joint [N^2 m^2 s]", "objective": "C + mu E_s [N^2 m^2 s]",
                          "mean_abs_u": "mean |u| [Nm]",
                          "peak_abs_u": "peak |u| [Nm]", "slider_energy": "slider energy [J]", "joint_energy": "joint motor energy [J]",
                          "total_energy": "total energy [J]", "peak_slider_speed": "peak slider speed [m/s]",
                          "peak_slider_force": "peak slider force [N]"})  # fmt: skip


_STAGE_TABLES = {
    # stage -> [(table, heading, renderer)]: the tables a reader wants to see, not only have listed
    "calibration": [("parameters", "Parameters the models used", table), ("targets", "Calibration targets", _targets_html)],
    "mechanism": [("datasheet", "Datasheet (after Grioli et al. 2015)", _datasheet_html)],
    "emulation": [("comparison", "Comparison per cycle (on the co-design's trajectory, or its own where co-optimised)", _comparison_html)],
}


def report_html(run_dir: Path, key_metrics: Mapping[str, Sequence[str]] | None = None) -> str:
    """The run's report page: verdict, key metrics, choices, per-stage checks, notes, figures and tables, spec.

    key_metrics -- stage -> the metrics its summary card shows (the registry's `Stage.key_metrics`)
    """
    man = store.read_json(run_dir / "manifest.json")
    run_id = man["run_id"]
    spec_text = store.read_text(run_dir / "spec.yaml")
    spec = store.load_run_spec(spec_text) or {}
    stages = list(man.get("stages", {}))
    checks = run_checks(run_dir, stages)
    metrics = store.read_metrics(run_dir / "metrics.parquet") if (run_dir / "metrics.parquet").is_file() else pd.DataFrame(
        columns=["stage", "metric", "value", "unit", "description"]
    )
    entries: list[TocEntry] = []
    parts: list[str] = []

    env = man.get("environment", {})
    git = env.get("git") or {}
    status = man.get("status", "?")
    parts.append(f"<h1 id='top'>pnsa run {esc(run_id)}</h1>")
    seconds = man.get("seconds")
    parts.append(
        "<p class='meta'>"
        f"spec <b>{esc(man.get('spec_name', ''))}</b> · run status <span class='s-{esc(status)}'>{esc(status)}</span> · "
        f"started {esc(man.get('started'))}" + (f" · {esc(fmt(float(seconds), 3))} s" if seconds is not None else "")
        + f" · pnsa {esc(env.get('pnsa'))} · Python {esc(env.get('python'))}"
        + (f" · git {esc(git.get('commit', '')[:10])}{' (dirty)' if git.get('dirty') else ''}" if git else "")
        + "</p>"
    )
    overrides = man.get("overrides") or []
    if overrides:
        parts.append("<p class='meta'>spec file " + esc(man.get("spec_source", "")) + " with "
                     + ", ".join(f"<code>--set {esc(o)}</code>" for o in overrides) + "</p>")
    entries.append(TocEntry("Verdict", "verdict", []))
    parts.append(verdict_banner(man.get("verdict"), checks, status))
    warned = man.get("warnings") or []
    if warned:  # what pnsa said before the run (a spec value the calibration does not use as given, ...)
        parts.append("<div class='note'><b>Before the run, pnsa warned:</b><ul>" + "".join(f"<li>{esc(w)}</li>" for w in warned) + "</ul></div>")
    if spec.get("description"):
        parts.append(f"<p>{esc(spec['description'])}</p>")
    cards = _summary_cards(metrics, stages, key_metrics or {})
    if cards:
        entries.append(TocEntry("Key metrics", "summary", []))
        hint = "<p class='meta'>Rounded to 4 significant digits; hover for the full value and what it is.</p>"
        parts.append(f"<section id='summary'><h2>Key metrics</h2>{cards}{hint}</section>")
    if man.get("figures") is False:
        parts.append(
            "<p class='note'>This run was made without figures (a sweep point, or <code>--no-figures</code>): "
            f"<code>pnsa report {esc(run_id)}</code> draws them from its stored tables.</p>"
        )
    notes = spec.get("notes") or {}
    if notes:
        entries.append(TocEntry("Choices", "choices", []))
        parts.append("<section id='choices'><h2>Choices this spec makes where the papers are silent</h2>" + _choices_html(run_dir, notes, spec) + "</section>")
    stage_rows = [
        {"stage": n, "status": s.get("status"), "cache": s.get("cache", ""), "seconds": s.get("seconds", float("nan")), "why": s.get("explain", "")}
        for n, s in man.get("stages", {}).items()
    ]
    if stage_rows:
        entries.append(TocEntry("Stages", "stages", []))
        parts.append("<section id='stages'><h2>Stages</h2>" + table(pd.DataFrame(stage_rows), cells={"seconds": lambda r: fmt(r["seconds"], 3)}) + "</section>")
    stage_entries: list[TocEntry] = []
    for name in stages:
        section, entry = _stage_section(run_dir, name, checks, metrics, spec)
        if section:
            parts.append(section)
            stage_entries.append(entry)
    entries.extend(stage_entries)
    if man.get("error"):
        err = man["error"]
        entries.append(TocEntry("Error", "error", []))
        parts.append(
            f"<section id='error' class='banner failed'><div class='head'>The run failed</div>"
            f"<p>stage {esc(err.get('stage'))}: {esc(err.get('message', ''))}</p></section>"
        )
    shown = spec
    if isinstance(spec.get("robot"), dict) and isinstance(spec["robot"].get("urdf_xml"), str):
        xml = spec["robot"]["urdf_xml"]
        shown = {**spec, "robot": {**spec["robot"], "urdf_xml": summarise_files({"urdf_xml": xml})["urdf_xml"]}}
    text = spec_text if shown is spec else store.dump_yaml(shown)
    entries.append(TocEntry("Resolved spec", "spec", []))
    parts.append("<section id='spec'><h2>Resolved spec</h2>" + details("spec.yaml (defaults filled)", "<pre>" + esc(text) + "</pre>") + "</section>")
    return page(f"pnsa {run_id}", toc(run_id, entries), "".join(parts))


def _stage_section(run_dir: Path, name: str, checks: pd.DataFrame, metrics: pd.DataFrame,
                   spec: dict[str, Any] | None = None) -> tuple[str, TocEntry | None]:
    folder = run_dir / name
    if not (folder / "stage.json").is_file():
        return "", None
    info = store.read_json(folder / "stage.json")
    sid = anchor("stage", name)
    children: list[TocEntry] = []
    parts = [f"<section id='{sid}'><h2>Stage: {esc(name)}</h2>"]
    mine = checks[checks.stage == name] if len(checks) else checks
    if len(mine):
        counts = mine.status.value_counts()
        summary = f"Checks: {counts.get('pass', 0)} pass, {counts.get('warn', 0)} warn, {counts.get('fail', 0)} fail"
        cid = anchor("checks", name)
        parts.append(details(summary, checks_table(mine), open_=bool((mine.status != "pass").any()), id_=cid))
        children.append(TocEntry("checks", cid, []))
    for note in info.get("notes", []):
        parts.append(f"<p class='note'>{esc(note)}</p>")
    tables = info.get("tables", [])
    repro = store.read_table(folder / "reproduction.parquet").frame if "reproduction" in tables else None
    if repro is not None and len(repro):  # a stage that reproduced nothing this run (e.g. not the paper's task) shows none
        rid = anchor("reproduction", name)
        not_paper = paper_design(spec or {}, name)
        if not_paper is None:
            parts.append(f"<h3 id='{rid}'>Paper values reproduced</h3>")
            parts.append(_reproduction_html(repro))
            children.append(TocEntry("paper values", rid, []))
        else:  # the same rows, but they reproduce nothing: no verdict, and the heading says so
            parts.append(f"<h3 id='{rid}'>The paper's values beside this design's (not the paper's design)</h3>")
            parts.append(f"<p class='note'>Not the paper's design ({esc(not_paper)}), so these rows do not reproduce "
                         "the paper: they show its numbers beside this design's, without a verdict.</p>")
            parts.append(_reproduction_html(repro, judged=False))
            children.append(TocEntry("paper's values (not its design)", rid, []))
    for table_name, heading, render in _STAGE_TABLES.get(name, []):
        frame = store.read_table(folder / f"{table_name}.parquet").frame if table_name in tables else None
        if frame is not None and len(frame):
            tid = anchor("table", name, table_name)
            parts.append(f"<h3 id='{tid}'>{esc(heading)}</h3>" + render(frame))
            children.append(TocEntry(f"{heading.split(' (')[0].lower()} (table)", tid, []))
    for fig in info.get("figures", []):
        png = folder / "figures" / f"{fig}.png"
        if png.is_file():
            fid = anchor("fig", name, fig)
            parts.append(png_figure(store.read_bytes(png), fig, fid, f"{fig} · {name}/figures/{fig}.svg"))
            children.append(TocEntry(fig, fid, []))
    mine_metrics = metrics[metrics.stage == name] if len(metrics) else metrics
    if len(mine_metrics):
        parts.append(details(f"Metrics ({len(mine_metrics)})", table(mine_metrics[["metric", "value", "unit", "description"]])))
    listing = []
    for t in tables:
        tab = store.read_table(folder / f"{t}.parquet")
        cols = ", ".join(f"{c} [{tab.units.get(c, '')}]" if tab.units.get(c) else c for c in tab.frame.columns)
        listing.append({"table": f"{name}/{t}.parquet", "rows": len(tab.frame), "columns [unit]": cols, "what": tab.description})
    if listing:
        parts.append(details(f"Tables ({len(listing)})", table(pd.DataFrame(listing))))
    parts.append("</section>")
    return "".join(parts), TocEntry(name, sid, children)


# ----------------------------------------------------------------------------------------------
# Reproduction of the papers


def reproduction_rows(run_dirs: list[Path]) -> pd.DataFrame:
    """Every paper value reproduced by the given runs, with the run it came from (and its folder)."""
    frames = []
    for run_dir in run_dirs:
        man = store.read_json(run_dir / "manifest.json")
        for name in man.get("stages", {}):
            path = run_dir / name / "reproduction.parquet"
            if path.is_file():
                frame = store.read_table(path).frame.copy()
                frame["stage"] = name
                frame["run"] = man["run_id"]
                frame["run_dir"] = str(run_dir)
                frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=["source", "quantity", "paper", "ours", "unit", "abs_diff", "rel_diff", "note", "stage", "run", "run_dir"])
    return pd.concat(frames, ignore_index=True)


def _report_link(rows: pd.DataFrame, page_dir: Path | None) -> dict[str, str]:
    """run id -> the run's report.html relative to where the page is written."""
    links: dict[str, str] = {}
    if page_dir is None or "run_dir" not in rows.columns:
        return links
    for run, run_dir in zip(rows["run"], rows["run_dir"], strict=True):
        links[run] = Path(os.path.relpath(Path(run_dir) / "report.html", page_dir)).as_posix()
    return links


def reproduction_documents(rows: pd.DataFrame, failures: list[tuple[str, str]], page_dir: Path | None = None) -> tuple[str, str]:
    """runs/reproduction.md and its HTML twin; with page_dir (where they are written), run ids link to their reports."""
    # verdict and tolerance (issue 13): reproduced or differs against the tolerance, fitted, shape only;
    # runs made before verdicts have neither column
    cols = [c for c in _REPRODUCTION_COLUMNS if c in rows.columns or c not in ("verdict", "tolerance")]
    intro = (
        "Every number of Braun 2018 and Schmit & Okada 2012 that pnsa reproduces: the source in the paper, the "
        "paper's value, ours, the difference, and the run it came from. Written by `make reproduce-paper`."
    )
    links = _report_link(rows, page_dir)
    md_rows = rows.copy()
    if len(md_rows):
        md_rows["rel_diff"] = [_relative_text(r) for _, r in md_rows.iterrows()]
        if "tolerance" in md_rows.columns:
            md_rows["tolerance"] = [_tolerance_text(r) for _, r in md_rows.iterrows()]
        md_rows["run"] = [f"[{r}]({links[r]})" if r in links else r for r in md_rows["run"]]
    md = ["# Reproduction of the papers", "", intro, ""]
    md.append(markdown_table(md_rows[cols]) if len(rows) else "_No rows: no stage reproduced a paper value._")
    if failures:
        md += ["", "## Specs that failed", ""] + [f"- `{spec}`: {err}" for spec, err in failures]
    body = [f"<h1 id='top'>Reproduction of the papers</h1><p>{esc(intro)}</p>"]
    entries = [TocEntry("Reproduced values", "values", [])]
    if len(rows):
        html_rows = rows[cols + (["rel_diff_defined"] if "rel_diff_defined" in rows.columns else [])]
        run_cell = {"run": lambda r: r["run"]}
        rendered = table(html_rows, headers=_REPRODUCTION_HEADERS, hide=("rel_diff_defined",), cells={**_REPRODUCTION_CELLS, **run_cell})
        for run, href in links.items():  # the run cells become links to the runs' reports
            rendered = rendered.replace(f"<td>{esc(run)}</td>", f"<td><a href='{esc(href)}'>{esc(run)}</a></td>")
        body.append(f"<section id='values'><h2>Reproduced values</h2>{rendered}</section>")
    else:
        body.append("<section id='values'><h2>Reproduced values</h2><p>No stage reproduced a paper value.</p></section>")
    if links:
        entries.append(TocEntry("Runs", "runs", []))
        items = "".join(f"<li><a href='{esc(h)}'>{esc(r)}</a></li>" for r, h in links.items())
        body.append(f"<section id='runs'><h2>Runs</h2><ul>{items}</ul></section>")
    if failures:
        entries.append(TocEntry("Specs that failed", "failed", []))
        body.append("<section id='failed'><h2>Specs that failed</h2><ul>" + "".join(f"<li>{esc(s)}: {esc(e)}</li>" for s, e in failures) + "</ul></section>")
    doc = page("pnsa reproduction", toc("Reproduction", entries), "".join(body))
    return "\n".join(md) + "\n", doc

