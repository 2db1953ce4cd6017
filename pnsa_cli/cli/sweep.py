"""`pnsa sweep` and `pnsa sweeps`: one spec over a grid of values, and the list of sweeps.

    pnsa sweep SPEC --grid actuator.cam.k_c=15000:30000:7 --grid actuator.a=0.02,0.04,0.06 --workers 2
    pnsa sweep SPEC --sweep-file specs/sweeps/pnsa-cam-arm.yaml --best analytic.k_total_min=max --where "verdict == feasible"
    pnsa sweep SPEC ... --dask local            # a Dask LocalCluster;  --scheduler tcp://HOST:8786 for a cluster
    pnsa sweeps                                  # list sweeps

Bad grids, invalid points and unknown or ambiguous metric names print one line per problem (the
point index first) and exit 2 before anything runs; a sweep with a failed point exits 1; Ctrl-C
marks the sweep folder interrupted (exit 130) and the same command resumes it; the same command
after it finished reuses it ("unchanged and complete, reused").
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from pnsa_cli.cli.app import app, err_console, out_console
from pnsa_cli.errors import SpecError


def _definition(
    spec: Path,
    grid: list[str] | None,
    sweep_file: Path | None,
    set_: list[str] | None,
    name: str | None,
    best: str | None,
    where: list[str] | None,
    registry: str,
    metric: list[str] | None = None,
    any_verdict: bool = False,
):
    from pnsa_cli.pipeline.load import read_spec_data
    from pnsa_cli.sweep.grid import make_grid, parse_grid_option, parse_sweep_file
    from pnsa_cli.sweep.select import parse_best, parse_where
    from pnsa_cli.sweep.sweep import SweepDefinition
    from pnsa_cli.tracking import store

    groups = []
    file_best, file_where, file_name = None, (), None
    if sweep_file is not None:
        parsed = parse_sweep_file(store.read_spec_file(sweep_file), source=str(sweep_file))
        groups.extend(parsed.groups)
        file_best, file_where, file_name = parsed.best, parsed.where, parsed.name
    groups.extend(parse_grid_option(g) for g in grid or [])
    grid_obj = make_grid(groups)
    best_text = best if best is not None else file_best
    objective = parse_best(best_text) if best_text else None
    where_texts = list(where) if where else list(file_where)
    constraints = tuple(c for w in where_texts for c in parse_where(w))
    if constraints and objective is None:
        raise SpecError([("--where", "constraints select a design only with --best metric=min|max")])
    data = read_spec_data(spec, set_)
    sweep_name = name or file_name or str(data.get("name") or spec.stem)
    return SweepDefinition(
        name=sweep_name,
        base=data,
        grid=grid_obj,
        spec_source=str(spec),
        objective=objective,
        constraints=constraints,
        spec_dir=str(spec.parent),
        registry=registry,
        overrides=tuple(set_ or []),
        metrics=tuple(metric) if metric else None,
        any_verdict=any_verdict,
    )


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


@app.command("sweep")
def sweep(
    spec: Path,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid",
            help="path=start:stop:count[:log] | path=v1,v2,... | zipped 'path=...;path=...'"
            " (repeatable; groups are crossed)",
        ),
    ] = None,
    sweep_file: Annotated[
        Path | None, typer.Option("--sweep-file", help="Sweep declared in YAML (name, grid, best, where)")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override a spec value for every point: path=value")
    ] = None,
    workers: Annotated[
        int | None, typer.Option(help="Parallel points (1: in this process; default: CPU count)")
    ] = None,
    scheduler: Annotated[str | None, typer.Option(help="Dask scheduler address, e.g. tcp://host:8786")] = None,
    dask: Annotated[
        str | None, typer.Option("--dask", help="'local' for a Dask LocalCluster (or a scheduler address)")
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="Runs folder (the sweep goes into <out>/sweeps/)")] = Path(
        "runs"
    ),
    cache: Annotated[Path | None, typer.Option(help="Cache folder (default: <out>/.cache)")] = None,
    force: Annotated[bool, typer.Option("--force", help="Recompute every stage of every point")] = False,
    name: Annotated[
        str | None, typer.Option(help="Sweep name (default: the sweep file's name or the spec's)")
    ] = None,
    best: Annotated[
        str | None, typer.Option(help="Select a design: metric=min or metric=max, e.g. mechanism.k_total_min=max")
    ] = None,
    where: Annotated[
        list[str] | None,
        typer.Option(help="Constraint for --best: 'name op value and ...', e.g. 'verdict == feasible and analytic.q_m0_analytic > 0.3' (repeatable)"),
    ] = None,
    any_verdict: Annotated[
        bool, typer.Option("--any-verdict", help="--best may pick an infeasible design (default: among the others)")
    ] = False,
    metric: Annotated[
        list[str] | None, typer.Option("--metric", help="Plot these metrics (repeatable; default: the stages' key metrics and those --best/--where name)")
    ] = None,
    figures: Annotated[bool, typer.Option("--figures", help="Also draw every point's stage figures into its run folder (implies --runs)")] = False,
    point_runs: Annotated[
        bool,
        typer.Option("--runs", help="Keep every point as a tracked run (folder, report, cache entries: pnsa show / diff / report "
                     "a point); default: a point keeps only its row of the sweep table, and the --best design is run"),
    ] = False,
    sweep_figures: Annotated[bool, typer.Option("--sweep-figures/--no-sweep-figures", help="Plot the metrics against the swept values")] = True,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="Validate and list the points, run nothing")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar")] = False,
    registry: Annotated[
        str, typer.Option(hidden=True, help="The stage list the points run, as module:attribute (stage doubles in tests)")
    ] = "pnsa_cli.pipeline.graph:STAGES",
) -> None:
    """Run a spec over a grid of values: a sweep folder with one row per point, figures and the selection (--best
    runs the chosen design as a tracked run); --runs keeps every point as a tracked run."""
    from rich.table import Table as RichTable

    from pnsa_cli.pipeline import graph
    from pnsa_cli.sweep.executors import make_executor
    from pnsa_cli.sweep.sweep import prepare, run_sweep

    if scheduler and dask:
        raise SpecError([("--scheduler", "give either --scheduler ADDRESS or --dask local|ADDRESS, not both")])
    if workers is not None and workers < 1:
        raise SpecError([("--workers", f"must be >= 1 (got {workers})")])
    graph.registry_option(registry)
    definition = _definition(spec, grid, sweep_file, set_, name, best, where, registry, metric, any_verdict)
    prepared = prepare(definition, cache or out / ".cache")  # names checked here, before any point runs
    n = len(prepared.points)
    paths = definition.grid.paths
    if dry_run:
        table = RichTable("point", *paths)
        for i, p in enumerate(prepared.points):
            table.add_row(str(i), *(_fmt(p[k]) for k in paths))
        out_console.print(table)
        out_console.print(f"{n} valid point(s) in {len(definition.grid.groups)} group(s); nothing run (--dry-run)")
        return
    address = scheduler or dask
    n_workers = workers if workers is not None else (2 if address == "local" else min(os.cpu_count() or 1, n))
    if address is None:
        n_workers = min(n_workers, n)
    executor = make_executor(n_workers, address)
    try:
        with executor:
            result = _run_with_progress(
                run_sweep, prepared, out, executor, cache, force, sweep_figures, None if quiet else err_console, figures,
                point_runs,
            )
    except KeyboardInterrupt:
        err_console.print(
            "sweep interrupted: the same command resumes it (the points that finished are reused)", markup=False
        )
        raise
    c = result.counts
    if n <= 30:
        from rich.text import Text

        table = RichTable("point", *paths, "status", "verdict", "cache", "run / error")
        for values in result.table.to_dict(orient="records"):
            complete = values["status"] == "complete"
            cache_text = ("reused" if values["reused"] else "hit" if values["cached"] else "miss") if complete else ""
            table.add_row(
                *(Text(t) for t in (str(values["point"]), *(_fmt(values[k]) for k in paths), str(values["status"]),
                                    str(values["verdict"] or "—"), cache_text,
                                    str((values["run_id"] or "—") if complete else values["error"]))),
            )
        out_console.print(table)
    else:
        failed = result.table[result.table["status"] == "failed"]
        for values in failed.to_dict(orient="records"):
            out_console.print(f"  point {values['point']} failed: {values['error']}", markup=False)
    if result.unchanged and not c.failed:
        verb = f"unchanged and complete, reused ({c.total} points, nothing ran)"
    elif result.unchanged:
        verb = (f"unchanged, reused ({c.total} points, nothing ran; {c.failed} failed in the numerics and would fail again:"
                " --force reruns them)")
    else:
        verb = "resumed and finished" if result.resumed else "finished in its earlier folder" if result.reused_folder else "finished"
        verb += f", {c.total} points: {c.done} done, {c.failed} failed, {c.cached} cached" + (f", {c.reused} reused" if c.reused else "")
    out_console.print(f"sweep {result.sweep_id}: {verb} -> {result.sweep_dir}", markup=False)
    if definition.objective is not None and result.selection is not None:
        s = result.selection
        constraint_text = f" where {' and '.join(x.text() for x in s.constraints)}" if s.constraints else ""
        if s.point is None:
            out_console.print(
                f"best {s.column}={s.objective.goal}{constraint_text} {s.among()}: no point qualifies"
                f" ({s.feasible} meet the constraints)",
                markup=False,
            )
        else:
            swept = ", ".join(f"{k}={_fmt(s.row[k])}" for k in paths)
            out_console.print(
                f"best {s.column}={s.objective.goal}{constraint_text} {s.among()}: point {s.point} ({swept})"
                f" {s.column}={s.value:.6g}, verdict {s.row.get('verdict') or '—'}, run {s.run_id or f'none ({s.run_error})'}"
                + (f" ({s.feasible} of {s.candidates} meet the constraints)" if s.constraints else ""),
                markup=False,
            )
    out_console.print(f"report: {result.sweep_dir / 'report.html'}", markup=False)
    if c.failed:
        raise typer.Exit(1)

@app.command("sweeps")
def list_sweeps(out: Annotated[Path, typer.Option("--out", help="Runs folder")] = Path("runs")) -> None:
    """Table of sweeps: id, status, points done / failed / cached, started, duration, selection."""
    from rich.table import Table as RichTable

    from pnsa_cli.sweep import folders

    found = folders.all_sweeps(out)
    table = RichTable(
        "sweep", "status", "points", "done", "failed", "cached", "swept", "started", "seconds", "best"
    )
    for d, info in found:
        sel = info.get("selection") or {}
        best_text = (
            f"{info.get('best')}: point {sel.get('point')}"
            if info.get("best") and sel
            else (info.get("best") or "")
        )
        table.add_row(
            d.name,
            str(info.get("status", "")),
            str(info.get("point_count", "")),
            str(info.get("done", "")),
            str(info.get("failed", "")),
            str(info.get("cached", "")),
            ", ".join(info.get("paths", [])),
            str(info.get("started", ""))[:19],
            f"{info.get('seconds') or 0:.2f}",
            best_text,
        )
    out_console.print(table)
    if not found:
        out_console.print(f"no sweeps in {folders.sweeps_root(out)}")




def _run_with_progress(run_sweep, prepared, out, executor, cache, force, figures, console, point_figures, point_runs):
    """run_sweep under rich bars: points finished of total (done / failed / cached / reused, elapsed,
    ETA), then the sweep's figures as they are drawn. A bar that stops early says why."""
    def started(kind, sweep_dir, sid) -> None:
        if kind in ("resumed", "reused"):  # "unchanged" is said once it is done, on stdout
            err_console.print(f"sweep {sid}: {'resuming' if kind == 'resumed' else 'taking up its finished folder'} in {sweep_dir}", markup=False)

    kwargs = {"cache_dir": cache, "force": force, "figures": figures, "point_figures": point_figures, "point_runs": point_runs}
    if console is None:
        return run_sweep(prepared, out, executor, **kwargs)
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    bar = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[detail]}"),
        TimeElapsedColumn(),
        TextColumn("{task.fields[eta]}"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    )
    with bar:
        task = bar.add_task("sweep", total=len(prepared.points), detail="", eta="ETA")
        drawing: dict[str, object] = {}

        def update(counts) -> None:
            detail = f"done {counts.done}  failed {counts.failed}  cached {counts.cached}"
            bar.update(task, completed=counts.finished, detail=detail + (f"  reused {counts.reused}" if counts.reused else ""))

        def figures_drawn(done: int, total: int) -> None:
            if "task" not in drawing:
                drawing["task"] = bar.add_task("sweep figures", total=max(total, 1), detail="", eta="ETA")
            bar.update(drawing["task"], completed=done if total else 1, total=max(total, 1))

        try:
            return run_sweep(prepared, out, executor, progress=update, figure_progress=figures_drawn, on_start=started, **kwargs)
        except BaseException as exc:
            reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else "stopped by an error"
            for t in bar.tasks:
                if not t.finished:
                    bar.update(t.id, description=f"{t.description} ({reason})", eta="")
                    bar.stop_task(t.id)
            raise
