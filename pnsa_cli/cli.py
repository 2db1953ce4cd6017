"""The `pnsa` command line: run, validate, schema, runs, show, diff, reproduce.

Bad specs get one line per problem and exit code 2; other pnsa errors one line and exit code 1;
never a traceback (set PNSA_DEBUG=1 to see one for an unexpected error).
"""

from __future__ import annotations

import json
import os
import signal
import sys
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table as RichTable

from pnsa_cli import __version__
from pnsa_cli.errors import PnsaError, SpecError
from pnsa_cli.spec import Spec, apply_overrides, json_schema, parse

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="pnsa: design pipeline for positive-negative stiffness actuators and nonlinear robot springs.",
)
# Off a terminal (pipes, CI logs) rich would wrap tables at 80 columns; give them room instead.
_WIDTH = None if sys.stdout.isatty() else int(os.environ.get("COLUMNS", "200"))
out_console = Console(soft_wrap=True, width=_WIDTH)
err_console = Console(stderr=True, soft_wrap=True, width=_WIDTH)

OutOpt = Annotated[Path, typer.Option("--out", help="Runs folder")]
SetOpt = Annotated[list[str] | None, typer.Option("--set", help="Override a spec value: path=value (repeatable)")]


def load_spec(path: Path, overrides: list[str] | None) -> Spec:
    from pnsa_cli.tracking.store import attach_referenced_files, read_spec_file

    data = read_spec_file(path)
    if overrides:
        data = apply_overrides(data, overrides)
    return parse(attach_referenced_files(data, path.parent))


@app.command()
def validate(spec: Path, set_: SetOpt = None) -> None:
    """Check a spec without running it."""
    parsed = load_spec(spec, set_)
    from pnsa_cli.pipeline import graph

    stages = ", ".join(s.name for s in graph.select(parsed)) or "none"
    out_console.print(f"{spec}: valid spec '{parsed.name}' (stages: {stages})")


@app.command()
def schema() -> None:
    """Print the spec's JSON Schema (commit it as specs/schema.json for editor completion)."""
    sys.stdout.write(json.dumps(json_schema(), indent=2) + "\n")


@app.command()
def run(
    spec: Path,
    out: OutOpt = Path("runs"),
    name: Annotated[str | None, typer.Option(help="Run name used in the id (default: the spec's name)")] = None,
    force: Annotated[bool, typer.Option("--force", help="Recompute every stage, ignoring the cache")] = False,
    explain: Annotated[bool, typer.Option("--explain", help="Say per stage why it reruns or is reused")] = False,
    set_: SetOpt = None,
    cache: Annotated[Path | None, typer.Option(help="Cache folder (default: <out>/.cache)")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display")] = False,
) -> None:
    """Run a spec: every stage it asks for, cached, into a new run folder."""
    from pnsa_cli.pipeline.runner import run_spec

    parsed = load_spec(spec, set_)
    summary = run_spec(
        parsed,
        out,
        cache_dir=cache,
        force=force,
        name=name,
        console=None if quiet else err_console,
        spec_source=str(spec),
    )
    for stage in summary.stages:
        line = f"  {stage['stage']:<12} {stage['cache']:<4} {stage['seconds']:8.3f} s"
        out_console.print(line)
        if explain:
            out_console.print(f"    {stage['explain']}")
    out_console.print(f"run {summary.run_id}: {summary.status} -> {summary.run_dir}")


@app.command("runs")
def list_runs(out: OutOpt = Path("runs")) -> None:
    """Table of runs: id, spec, status, started, duration and key metrics."""
    from pnsa_cli.pipeline import graph
    from pnsa_cli.tracking import runs, store

    table = RichTable("id", "spec", "status", "started", "seconds", "key metrics")
    for run_dir, man in runs.all_runs(out):
        metrics = ""
        if (run_dir / "metrics.parquet").is_file():
            m = store.read_metrics(run_dir / "metrics.parquet")
            keys = {(s.name, k) for s in graph.STAGES for k in s.key_metrics}
            shown = [f"{r.metric}={r.value:.4g}" for r in m.itertuples() if (r.stage, r.metric) in keys]
            metrics = ", ".join(shown)
        table.add_row(
            run_dir.name, man.get("spec_name", ""), man.get("status", ""), man.get("started", ""), f"{man.get('seconds') or 0:.2f}", metrics
        )
    incomplete = [p.name for p in out.glob(".tmp-*")] if out.is_dir() else []
    out_console.print(table)
    if incomplete:
        out_console.print(f"{len(incomplete)} incomplete run folder(s) (interrupted, never published): {', '.join(incomplete[:5])}")


@app.command()
def show(run_ref: Annotated[str, typer.Argument(metavar="RUN")], out: OutOpt = Path("runs")) -> None:
    """One run: manifest, stage status and metrics."""
    from pnsa_cli.tracking import runs, store

    run_dir = runs.resolve(run_ref, out)
    man = runs.load_manifest(run_dir)
    out_console.print(f"[bold]{man['run_id']}[/bold]  ({run_dir})")
    for key in ("spec_name", "spec_source", "spec_hash", "status", "started", "ended", "seconds"):
        out_console.print(f"  {key:<12} {man.get(key)}")
    env = man.get("environment", {})
    git = env.get("git") or {}
    out_console.print(f"  {'pnsa':<12} {env.get('pnsa')}  Python {env.get('python')}  {env.get('platform')}")
    if git:
        out_console.print(f"  {'git':<12} {git.get('commit')}{' (dirty)' if git.get('dirty') else ''}")
    if man.get("error"):
        out_console.print(f"  [red]error in stage {man['error'].get('stage')}: {man['error'].get('message')}[/red]")
    stages = RichTable("stage", "status", "cache", "seconds", "key")
    for name, s in man.get("stages", {}).items():
        stages.add_row(name, s.get("status", ""), s.get("cache", ""), f"{s.get('seconds', 0):.3f}", s.get("key", ""))
    out_console.print(stages)
    if (run_dir / "metrics.parquet").is_file():
        m = store.read_metrics(run_dir / "metrics.parquet")
        metrics = RichTable("stage", "metric", "value", "unit")
        for r in m.itertuples():
            metrics.add_row(r.stage, r.metric, f"{r.value:.6g}", r.unit)
        out_console.print(metrics)


class DiffFormat(StrEnum):
    table = "table"
    csv = "csv"
    json = "json"
    md = "md"


@app.command()
def diff(
    a: Annotated[str, typer.Argument(metavar="A")],
    b: Annotated[str, typer.Argument(metavar="B")],
    out: OutOpt = Path("runs"),
    all_: Annotated[bool, typer.Option("--all", help="Show every metric, not only those that differ")] = False,
    rtol: Annotated[float, typer.Option(help="Relative tolerance for 'differs'")] = 1e-9,
    atol: Annotated[float, typer.Option(help="Absolute tolerance for 'differs' (default ignores round-off noise)")] = 1e-12,
    format_: Annotated[DiffFormat, typer.Option("--format", help="Output format")] = DiffFormat.table,
    check: Annotated[bool, typer.Option("--check", help="Exit 1 when any metric differs beyond tolerance")] = False,
) -> None:
    """Compare two runs: metrics side by side (absolute and relative difference) and differing spec values."""
    from pnsa_cli.report.build import fmt
    from pnsa_cli.tracking import runs
    from pnsa_cli.tracking.diff import diff_runs

    run_a, run_b = runs.resolve(a, out), runs.resolve(b, out)
    result = diff_runs(run_a, run_b, rtol=rtol, atol=atol)
    metrics = result.metrics if all_ else result.metrics[result.metrics["differs"]]
    if format_ is DiffFormat.json:
        payload = {
            "a": run_a.name,
            "b": run_b.name,
            "metrics": [_json_row(r) for r in metrics.to_dict(orient="records")],
            "spec": result.spec.to_dict(orient="records"),
        }
        sys.stdout.write(json.dumps(payload, indent=2) + "\n")
    elif format_ is DiffFormat.csv:
        sys.stdout.write(metrics.to_csv(index=False))
    elif format_ is DiffFormat.md:
        from pnsa_cli.report.build import _markdown_table

        sys.stdout.write(f"## Metrics: {run_a.name} vs {run_b.name}\n\n{_markdown_table(metrics)}\n\n")
        sys.stdout.write(f"## Spec values that differ\n\n{_markdown_table(result.spec)}\n")
    else:
        table = RichTable("stage", "metric", "unit", f"A {run_a.name}", f"B {run_b.name}", "B-A", "rel")
        for r in metrics.itertuples():
            table.add_row(r.stage, r.metric, r.unit, fmt(r.a), fmt(r.b), fmt(r.abs_diff), fmt(r.rel_diff))
        out_console.print(table)
        if len(result.spec):
            spec_table = RichTable("spec field", "A", "B")
            for r in result.spec.itertuples():
                spec_table.add_row(r.path, r.a, r.b)
            out_console.print(spec_table)
        else:
            out_console.print("spec: identical")
        differing = int(result.metrics["differs"].sum())
        out_console.print(f"{differing} of {len(result.metrics)} metrics differ (rtol={rtol:g}, atol={atol:g})")
    if check and result.any_metric_differs:
        raise typer.Exit(1)


def _json_row(row: dict) -> dict:
    """A metrics row as JSON: floats exactly (repr round-trips), NaN as null, numpy scalars as Python."""
    out = {}
    for key, value in row.items():
        value = value.item() if hasattr(value, "item") else value
        out[key] = None if isinstance(value, float) and value != value else value
    return out


@app.command()
def reproduce(
    specs_dir: Annotated[Path, typer.Argument(help="Folder of paper specs")] = Path("specs/paper"),
    out: OutOpt = Path("runs"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q")] = False,
) -> None:
    """Run every spec in a folder and write <out>/reproduction.md (and .html) comparing with the papers."""
    from pnsa_cli.pipeline.runner import run_spec
    from pnsa_cli.report.build import reproduction_documents, reproduction_rows
    from pnsa_cli.tracking import store

    spec_files = sorted(specs_dir.glob("*.yaml"))
    if not spec_files:
        raise SpecError([("", f"{specs_dir}: no *.yaml specs")])
    run_dirs, failures = [], []
    for path in spec_files:
        out_console.print(f"[bold]{path}[/bold]")
        try:
            summary = run_spec(load_spec(path, None), out, console=None if quiet else err_console, spec_source=str(path))
            run_dirs.append(summary.run_dir)
            out_console.print(f"  -> {summary.run_dir}")
        except PnsaError as exc:
            failures.append((str(path), str(exc)))
            err_console.print(f"  failed: {exc}")
    md, page = reproduction_documents(reproduction_rows(run_dirs), failures)
    store.write_text(out / "reproduction.md", md)
    store.write_text(out / "reproduction.html", page)
    out_console.print(f"wrote {out / 'reproduction.md'} and {out / 'reproduction.html'}")
    if failures:
        raise typer.Exit(1)


@app.callback(invoke_without_command=True)
def _version(version: Annotated[bool, typer.Option("--version", help="Show the version and exit")] = False) -> None:
    if version:
        out_console.print(f"pnsa {__version__}")
        raise typer.Exit()


from pnsa_cli.sweep_cli import register as _register_sweeps  # noqa: E402 - adds `pnsa sweep` and `pnsa sweeps`

_register_sweeps(app, load_spec)


def _terminate(signum, frame):  # noqa: ANN001
    raise KeyboardInterrupt(f"signal {signum}")


def main() -> None:
    signal.signal(signal.SIGTERM, _terminate)
    try:
        code = app(standalone_mode=False)
        if code == 130:  # typer turns Ctrl-C (and our SIGTERM handler) into Exit(130)
            err_console.print("interrupted", markup=False)
        if isinstance(code, int) and code:
            sys.exit(code)
    except SpecError as exc:
        for line in exc.lines():
            err_console.print(line, markup=False, highlight=False)
        sys.exit(2)
    except PnsaError as exc:
        err_console.print(f"error: {exc}", markup=False, highlight=False)
        for note in getattr(exc, "__notes__", []):
            err_console.print(note, markup=False, highlight=False)
        sys.exit(1)
    except (KeyboardInterrupt, typer.Abort):
        # with standalone_mode=False click re-raises Ctrl-C (and our SIGTERM handler's) as Abort
        err_console.print("interrupted", markup=False)
        sys.exit(130)
    except typer.Exit as exc:
        if exc.exit_code == 130:
            err_console.print("interrupted", markup=False)
        sys.exit(exc.exit_code)
    except Exception as exc:  # noqa: BLE001 - last line of defence: one line, never a traceback
        # usage errors: typer raises its own vendored click's exceptions, so test by behaviour
        if callable(getattr(exc, "show", None)) and isinstance(getattr(exc, "exit_code", None), int):
            exc.show()
            sys.exit(exc.exit_code)
        if os.environ.get("PNSA_DEBUG"):
            raise
        err_console.print(f"internal error: {type(exc).__name__}: {exc}", markup=False, highlight=False)
        sys.exit(1)


if __name__ == "__main__":
    main()
