"""`pnsa validate`, `schema`, `run`, `report` and `reproduce`: from a spec file to run folders."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from pnsa_cli.cli.app import OutOpt, SetOpt, app, err_console, out_console
from pnsa_cli.errors import PnsaError, SpecError


@app.command()
def validate(spec: Path, set_: SetOpt = None) -> None:
    """Check a spec without running it."""
    from pnsa_cli.pipeline.load import load_spec

    parsed = load_spec(spec, set_)
    from pnsa_cli.pipeline import graph  # after the spec is read: a bad file is reported without loading the stages

    for line in graph.warnings(parsed, set_ or []):
        err_console.print(line, markup=False, highlight=False)
    stages = ", ".join(s.name for s in graph.select(parsed)) or "none"
    out_console.print(f"{spec}: valid spec '{parsed.name}' (stages: {stages})")


@app.command()
def schema() -> None:
    """Print the spec's JSON Schema (commit it as specs/schema.json for editor completion)."""
    from pnsa_cli.pipeline import graph
    from pnsa_cli.spec import json_schema

    sys.stdout.write(json.dumps(json_schema([s.name for s in graph.STAGES]), indent=2) + "\n")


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
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Draw the stages' figures (later: pnsa report RUN)")] = True,
    registry: Annotated[
        str, typer.Option(hidden=True, help="The stage list to run, as module:attribute (stage doubles in tests)")
    ] = "pnsa_cli.pipeline.graph:STAGES",
) -> None:
    """Run a spec: every stage it asks for, cached, into a new run folder."""
    from pnsa_cli.pipeline.load import load_spec_data, validate

    earlier: list[tuple[str, str]] = []  # --set items that cannot be applied: reported with the others' problems
    data = load_spec_data(spec, set_, problems=earlier)  # a bad file is reported before the stages are loaded
    from pnsa_cli.pipeline import graph
    from pnsa_cli.pipeline.runner import run_spec

    stages = graph.registry_option(registry)
    parsed = validate(data, stages, earlier)
    for line in graph.warnings(parsed, set_ or [], stages):
        err_console.print(line, markup=False, highlight=False)
    summary = run_spec(
        parsed,
        out,
        cache_dir=cache,
        force=force,
        name=name,
        console=None if quiet else err_console,
        spec_source=str(spec),
        figures=figures,
        stages=stages,
        overrides=set_ or [],
    )
    for stage in summary.stages:
        line = f"  {stage['stage']:<12} {stage['cache']:<4} {stage['seconds']:8.3f} s"
        out_console.print(line)
        if explain:
            out_console.print(f"    {stage['explain']}")
    out_console.print(verdict_line(summary.verdict), markup=False, highlight=False)
    out_console.print(f"run {summary.run_id}: {summary.status} -> {summary.run_dir}")


def verdict_line(v: dict) -> str:
    """'design: infeasible (mechanism.stable_equilibrium_everywhere)', the run's verdict in one line."""
    named = v.get("failed", []) + v.get("warned", [])
    return f"design: {v.get('status', 'unknown')}" + (f" ({', '.join(named)})" if named else f" ({v.get('checks', 0)} checks pass)")



@app.command()
def reproduce(
    specs_dir: Annotated[Path, typer.Argument(help="Folder of paper specs")] = Path("specs/paper"),
    out: OutOpt = Path("runs"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q")] = False,
) -> None:
    """Run every spec in a folder and write <out>/reproduction.md (and .html) comparing with the papers."""
    from pnsa_cli.pipeline.load import load_spec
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
    md, page = reproduction_documents(reproduction_rows(run_dirs), failures, page_dir=out)  # run ids link to their reports
    store.write_text(out / "reproduction.md", md)
    store.write_text(out / "reproduction.html", page)
    out_console.print(f"wrote {out / 'reproduction.md'} and {out / 'reproduction.html'}")
    if failures:
        raise typer.Exit(1)


@app.command()
def report(run_ref: Annotated[str, typer.Argument(metavar="RUN")], out: OutOpt = Path("runs")) -> None:
    """Draw a run's figures from its stored tables and rebuild its report.html (e.g. for a sweep point)."""
    from pnsa_cli.pipeline.runner import draw_run_figures
    from pnsa_cli.tracking import runs

    run_dir = runs.resolve(run_ref, out)
    drawn = draw_run_figures(run_dir)
    out_console.print(f"{run_dir.name}: figures of {', '.join(drawn) or 'no stage'} drawn -> {run_dir / 'report.html'}", markup=False)
