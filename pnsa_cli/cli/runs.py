"""`pnsa runs` and `pnsa show`: what is in a runs folder, and one run in detail."""

from __future__ import annotations

import json
import math
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Annotated, Any

import typer
import yaml
from rich import box
from rich.table import Table as RichTable
from rich.text import Text

from pnsa_cli.cli.app import OutOpt, app, out_console

NO_VERDICT = "—"  # runs made before pnsa recorded verdicts
VERDICT_STYLE = {"feasible": "green", "warnings": "yellow", "infeasible": "red"}


def value_text(value: Any) -> str:
    """A metric or check value, 4 significant digits (show gives the full precision)."""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def override_text(overrides: list[str] | None) -> str:
    """The manifest's `--set` items (a sweep point's values among them), one token each."""
    if overrides is None:
        return NO_VERDICT  # the manifest predates recorded overrides: unknown, not "none"
    return " ".join(_compact(str(item)) for item in overrides)


def _compact(item: str) -> str:
    """path=value with a list or mapping value in compact JSON: an entry holds no space, so a table
    wraps between entries, never inside one ("a=[0.0, 0.4]" -> "a=[0.0,0.4]")."""
    path, eq, raw = item.partition("=")
    if not eq or " " not in raw:
        return item
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        return item
    return f"{path}={json.dumps(value, separators=(',', ':'))}" if isinstance(value, list | dict) else item


def key_metrics(run_dir: Path) -> list[str]:
    """`stage.metric=value` of the key metrics every stage declares (stage-qualified: two stages may
    write a metric of the same name, e.g. analytic.k_total_min and mechanism.k_total_min)."""
    from pnsa_cli.pipeline import graph
    from pnsa_cli.tracking import store

    if not (run_dir / "metrics.parquet").is_file():
        return []
    frame = store.read_metrics(run_dir / "metrics.parquet")
    wanted = {(s.name, k): i for i, (s, k) in enumerate((s, k) for s in graph.STAGES for k in s.key_metrics)}
    rows = sorted((wanted[(r.stage, r.metric)], f"{r.stage}.{r.metric}={value_text(r.value)}")
                  for r in frame.itertuples() if (r.stage, r.metric) in wanted)
    return [text for _, text in rows]


@app.command("runs")
def list_runs(
    out: OutOpt = Path("runs"),
    spec: Annotated[str | None, typer.Option("--spec", help="Only runs of this spec name (wildcards * and ? allowed)")] = None,
    since: Annotated[str | None, typer.Option("--since", help="Only runs started since: 2h, 7d, or an ISO date/time (UTC)")] = None,
    points: Annotated[bool, typer.Option("--points", help="Also list the points of sweeps")] = False,
    wide: Annotated[bool, typer.Option("--wide", help="Full run ids (default: the shortest unique prefix)")] = False,
) -> None:
    """Table of runs: id, spec, what --set or a sweep point changed, verdict (or where it failed), key metrics."""
    from pnsa_cli.tracking import clean, runs

    everything = runs.all_runs(out)
    shorts = runs.short_ids([d.name for d, _ in everything])
    start = runs.parse_since(since) if since is not None else None
    shown, hidden_points = [], 0
    for run_dir, man in everything:
        if runs.is_point(man) and not points:
            hidden_points += 1
            continue
        if spec is not None and not fnmatchcase(str(man.get("spec_name", "")), spec):
            continue
        started = runs.started_at(man)
        if start is not None and (started is None or started < start):
            continue
        shown.append((run_dir, man))

    # A failed run says where in the verdict column: its checks are only those of the stages before.
    # No start-time column: an id begins with its UTC start time (20261214T2147 is 14 Dec, 21:47).
    headers = ("id", "spec", "overrides", "verdict", "key metrics")
    rows = []
    for run_dir, man in shown:
        verdict = runs.run_verdict(run_dir, man)
        v = verdict["status"] if verdict else NO_VERDICT
        if man.get("status") == "failed":
            v = f"failed ({(man.get('error') or {}).get('stage') or 'setup'})"
        elif man.get("status") != "complete":
            v = str(man.get("status"))
        rows.append((
            run_dir.name if wide else shorts[run_dir.name],
            str(man.get("spec_name", "")) + (" (point)" if runs.is_point(man) else ""),
            override_text(man.get("overrides")),
            v,
            "  ".join(key_metrics(run_dir)),
        ))
    # An id is never cut: it is what every other command takes. Overrides and metrics wrap between
    # entries, never inside one, while the width allows: each gets at least its longest entry, the
    # metrics first (they are what the table is read for), the overrides what is left.
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(headers)]
    longest_override = max([9] + [len(w) for r in rows for w in r[2].split()])
    longest_metric = max([11] + [len(w) for r in rows for w in r[4].split()])
    room = (out_console.width or 120) - widths[0] - widths[1] - widths[3] - 3 * 4  # 3 characters between columns
    metric_width = max(12, min(longest_metric, room - 9))
    override_width = max(9, min(widths[2], room - metric_width))
    table = RichTable(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False)
    table.add_column("id", no_wrap=True)
    table.add_column("spec", no_wrap=True)
    table.add_column("overrides", min_width=min(longest_override, override_width), max_width=override_width, overflow="fold")
    table.add_column("verdict", no_wrap=True)
    table.add_column("key metrics", min_width=metric_width, overflow="fold")
    for cells in rows:
        # Text, not markup: a spec name or an override value may hold brackets
        style = "red" if cells[3].startswith("failed") else VERDICT_STYLE.get(cells[3], "")
        table.add_row(*map(Text, cells[:3]), Text(cells[3], style=style), Text(cells[4]))
    out_console.print(table)
    notes = []
    if not shown:
        notes.append(f"no runs in {out}" + (" match" if everything and (spec or since) else ""))
    if hidden_points:
        notes.append(f"{runs_text(hidden_points, 'sweep point')} not shown (--points lists them, `pnsa sweeps` their sweeps)")
    folder = clean.read_folder(out) if out.is_dir() else None
    if folder is not None:
        for tmp, manifest, alive, _ in folder.building:
            if clean.is_abandoned((tmp, manifest, alive, _)):
                continue
            pid = f" (pid {manifest['pid']})" if manifest and "pid" in manifest else ""
            notes.append(f"in progress: {tmp.name}{pid}")
        abandoned = [b[0].name for b in folder.building if clean.is_abandoned(b)]
        if abandoned:
            notes.append(f"{runs_text(len(abandoned), 'unfinished run folder')} whose process is gone (interrupted, never published;"
                         f" `pnsa gc` removes them): {', '.join(abandoned[:3])}{' ...' if len(abandoned) > 3 else ''}")
    for note in notes:
        out_console.print(note, markup=False, highlight=False)


def runs_text(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


@app.command()
def show(run_ref: Annotated[str, typer.Argument(metavar="RUN")], out: OutOpt = Path("runs")) -> None:
    """One run: manifest, verdict and the checks that did not pass, stage status and metrics."""
    from pnsa_cli.tracking import runs, store

    run_dir = runs.resolve(run_ref, out)
    man = runs.load_manifest(run_dir)
    out_console.print(f"[bold]{man['run_id']}[/bold]  ({run_dir})", highlight=False)
    for key in ("spec_name", "spec_source", "spec_hash", "status", "started", "ended", "seconds"):
        out_console.print(f"  {key:<12} {man.get(key)}", markup=False, highlight=False)
    if "overrides" in man:
        out_console.print(f"  {'overrides':<12} {override_text(man['overrides']) or 'none'}", markup=False, highlight=False)
    sweep = man.get("sweep")
    if isinstance(sweep, dict):
        what = "point" if runs.is_point(man) else "the --best design, an ordinary run of point"
        out_console.print(f"  {'sweep':<12} {what} {sweep.get('point')} of {sweep.get('id')}", markup=False, highlight=False)
    env = man.get("environment", {})
    git = env.get("git") or {}
    out_console.print(f"  {'pnsa':<12} {env.get('pnsa')}  Python {env.get('python')}  {env.get('platform')}", markup=False, highlight=False)
    if git:
        out_console.print(f"  {'git':<12} {git.get('commit')}{' (dirty)' if git.get('dirty') else ''}", markup=False, highlight=False)
    if man.get("error"):
        out_console.print(f"  error in stage {man['error'].get('stage')}: {man['error'].get('message')}", style="red", markup=False, highlight=False)
    verdict = runs.run_verdict(run_dir, man)
    checks = runs.stage_checks(run_dir, man)
    if verdict is None:
        out_console.print(f"  {'verdict':<12} {NO_VERDICT} (no checks recorded: made before pnsa judged designs)", markup=False, highlight=False)
    else:
        partial = " (stages that completed before the failure)" if man.get("status") == "failed" else ""
        out_console.print(f"  {'verdict':<12} {verdict['status']}{partial}", style=VERDICT_STYLE.get(verdict["status"]), markup=False, highlight=False)
    bad = [c for c in checks if c["status"] != "pass"]
    if bad:
        table = RichTable("check", "status", "value", "limit", "unit", "message", title="checks that did not pass", title_justify="left",
                          box=box.SIMPLE_HEAD)
        for c in sorted(bad, key=lambda c: (c["status"] != "fail", c["stage"], c["check"])):
            cells = (f"{c['stage']}.{c['check']}", c["status"], value_text(_num(c["value"])), value_text(_num(c["limit"])), c["unit"], c["message"])
            table.add_row(*map(Text, cells), style=VERDICT_STYLE["infeasible" if c["status"] == "fail" else "warnings"])
        out_console.print(table)
    elif checks:
        out_console.print(f"  every check passed ({len(checks)})", markup=False)
    stages = RichTable("stage", "status", "cache", "seconds", "key")
    for name, s in man.get("stages", {}).items():
        stages.add_row(*map(Text, (name, s.get("status", ""), s.get("cache", ""), f"{s['seconds']:.3f}" if "seconds" in s else "", s.get("key", ""))))
    out_console.print(stages)
    if (run_dir / "metrics.parquet").is_file():
        m = store.read_metrics(run_dir / "metrics.parquet")
        metrics = RichTable("stage", "metric", "value", "unit")
        for r in m.itertuples():
            metrics.add_row(*map(Text, (r.stage, r.metric, f"{r.value:.6g}", r.unit)))
        out_console.print(metrics)


def _num(value: Any) -> Any:
    """A check's value or limit: NaN (JSON null) where the check has no number, shown as empty."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return float(value)
