"""`pnsa optimize`: search a box of spec values for the design that minimises (or maximises) one metric.

    pnsa optimize SPEC --param actuator.cam.k_c=15000:30000 --param actuator.a=0.02:0.04 \\
        --objective analytic.k_total_max --maximize --trials 60 --workers 2
    pnsa optimize SPEC ... --sampler cmaes --seed 1 --timeout 600
    pnsa optimize SPEC ... --dask local          # a Dask LocalCluster;  --scheduler tcp://HOST:8786 for a cluster

Optuna's ask/tell drives sweep points (pnsa_cli/sweep/study.py) on the sweep's executors. Bad options and
bounds the spec refuses print one line each and exit 2 before any trial runs; Ctrl-C marks the study folder
interrupted (exit 130) and the same command resumes it, as it does after SIGKILL; every trial failing is exit 1.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from pnsa_cli.cli.app import app, err_console, out_console
from pnsa_cli.errors import SpecError


def _fmt(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


@app.command("optimize")
def optimize(
    spec: Path,
    param: Annotated[list[str] | None, typer.Option("--param", help="A spec value to search: path=lo:hi or path=lo:hi:log (repeatable)")] = None,
    objective: Annotated[str | None, typer.Option("--objective", help="The metric to minimise, stage.metric (e.g. emulation.slider_energy_emulation)")] = None,
    maximize: Annotated[bool, typer.Option("--maximize", help="Maximise the objective instead")] = False,
    trials: Annotated[int, typer.Option("--trials", help="Finished trials the study has when it ends (a resumed study counts its earlier ones)")] = 50,
    workers: Annotated[int | None, typer.Option(help="Trials in flight (1: in this process; default: CPU count)")] = None,
    sampler: Annotated[str, typer.Option("--sampler", help="tpe (default), cmaes or random")] = "tpe",
    seed: Annotated[int | None, typer.Option("--seed", help="Seed of the sampler")] = None,
    storage: Annotated[Path | None, typer.Option("--storage", help="Optuna journal file (default: journal.log in the study folder)")] = None,
    timeout: Annotated[float | None, typer.Option("--timeout", help="Ask no new trial after this many seconds (the same command goes on)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="Override a spec value for every trial: path=value")] = None,
    scheduler: Annotated[str | None, typer.Option(help="Dask scheduler address, e.g. tcp://host:8786")] = None,
    dask: Annotated[str | None, typer.Option("--dask", help="'local' for a Dask LocalCluster (or a scheduler address)")] = None,
    out: Annotated[Path, typer.Option("--out", help="Runs folder (the study goes into <out>/sweeps/)")] = Path("runs"),
    cache: Annotated[Path | None, typer.Option(help="Cache folder (default: <out>/.cache)")] = None,
    force: Annotated[bool, typer.Option("--force", help="Recompute every stage and start a new study folder")] = False,
    name: Annotated[str | None, typer.Option(help="Study name (default: the spec's)")] = None,
    start: Annotated[bool, typer.Option("--start/--no-start", help="First trial: the spec's own design, when it lies inside the ranges")] = True,
    best: Annotated[bool, typer.Option("--best/--no-best", help="Run the best trial that is not infeasible once more as a tracked run, with figures")] = True,
    study_figures: Annotated[bool, typer.Option("--study-figures/--no-study-figures", help="Draw the history, importances and parallel coordinates")] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar")] = False,
    registry: Annotated[
        str, typer.Option(hidden=True, help="The stage list the trials run, as module:attribute (stage doubles in tests)")
    ] = "pnsa_cli.pipeline.graph:STAGES",
) -> None:
    """Search spec values for the best design with Optuna (TPE, CMA-ES or random) on the sweep's executors: infeasible
    designs are infeasible to Optuna, the study resumes after Ctrl-C or SIGKILL, the best design is run with figures."""
    from pnsa_cli.pipeline import graph
    from pnsa_cli.pipeline.load import read_spec_data
    from pnsa_cli.sweep.executors import make_executor
    from pnsa_cli.sweep.study import SAMPLERS, StudyDefinition, parse_param, prepare, run_study

    problems: list[tuple[str, str]] = []
    if not param:
        problems.append(("--param", "give at least one --param path=lo:hi[:log]"))
    if objective is None:
        problems.append(("--objective", "name the metric to optimise, stage.metric"))
    if trials < 1:
        problems.append(("--trials", f"must be >= 1 (got {trials})"))
    if workers is not None and workers < 1:
        problems.append(("--workers", f"must be >= 1 (got {workers})"))
    if sampler not in SAMPLERS:
        problems.append(("--sampler", f"must be one of {', '.join(SAMPLERS)} (got {sampler!r})"))
    if timeout is not None and not timeout > 0:
        problems.append(("--timeout", f"must be > 0 seconds (got {timeout:g})"))
    if scheduler and dask:
        problems.append(("--scheduler", "give either --scheduler ADDRESS or --dask local|ADDRESS, not both"))
    if storage is not None and storage.is_dir():
        problems.append(("--storage", f"{storage} is a folder: name the journal file"))
    if problems:
        raise SpecError(problems)
    graph.registry_option(registry)
    params = []
    for text in param or []:
        try:
            params.append(parse_param(text))
        except SpecError as exc:
            problems.extend(exc.problems)
    if problems:
        raise SpecError(problems)
    data = read_spec_data(spec, set_)
    definition = StudyDefinition(
        name=name or str(data.get("name") or spec.stem), base=data, params=tuple(params), objective=str(objective),
        direction="maximize" if maximize else "minimize", sampler=sampler, seed=seed, spec_source=str(spec),
        spec_dir=str(spec.parent), registry=registry, overrides=tuple(set_ or []), start_from_spec=start,
    )  # fmt: skip
    prepared = prepare(definition, cache or out / ".cache")  # bounds and the objective checked here, before any trial
    address = scheduler or dask
    n_workers = workers if workers is not None else (2 if address == "local" else min(os.cpu_count() or 1, trials))
    if address is None:
        n_workers = min(n_workers, trials)
    executor = make_executor(n_workers, address)
    kwargs = dict(trials=trials, timeout=timeout, storage=storage, cache_dir=cache, force=force, best=best, figures=study_figures)
    try:
        with executor:
            result = _run_with_progress(run_study, prepared, out, executor, kwargs, None if quiet else err_console)
    except KeyboardInterrupt:
        err_console.print("study interrupted: the same command resumes it (the finished trials are kept)", markup=False)
        raise
    c = result.counts
    if result.unchanged:
        verb = f"unchanged and complete, reused ({c.finished} trials, nothing ran)"
    else:
        verb = ("resumed and finished" if result.resumed else "finished") if result.status == "complete" else \
            f"stopped by --timeout after {c.finished} of {c.trials} trials (the same command goes on)"
    out_console.print(f"study {result.sweep_id}: {verb}; {c.finished} trials: {c.done} completed ({c.infeasible} infeasible), "
                      f"{c.failed} failed" + (f", {c.reused} from earlier attempts" if c.reused and not result.unchanged else "")
                      + f" -> {result.sweep_dir}", markup=False)  # fmt: skip
    s = result.selection
    if s is not None:
        if s.point is None:
            out_console.print(f"best {s.column}={s.objective.goal} {s.among().replace('points', 'trials')}: no trial qualifies", markup=False)
        else:
            values = ", ".join(f"{p}={_fmt(s.row[p])}" for p in definition.paths)
            among = s.among().replace("points", "trials")
            out_console.print(f"best {s.column}={s.objective.goal} {among}: trial {s.point} ({values}) {s.column}={s.value:.6g}, "
                              f"verdict {s.row.get('verdict') or '—'}, run {s.run_id or f'none ({s.run_error})'}", markup=False)  # fmt: skip
    imp = result.importances.get("importances") or {}
    if imp:
        out_console.print("importances (" + result.importances["evaluator"] + "): "
                          + ", ".join(f"{k} {v:.2f}" for k, v in imp.items()), markup=False)  # fmt: skip
    out_console.print(f"report: {result.sweep_dir / 'report.html'}", markup=False)
    if c.finished and not c.done:
        raise typer.Exit(1)  # every trial failed: nothing was optimised


def _run_with_progress(run_study, prepared, out, executor, kwargs, console):
    """run_study under a rich bar: trials finished of the total (completed / infeasible / failed, best so far)."""
    def started(kind, sweep_dir, sid) -> None:
        if kind == "resumed":
            err_console.print(f"study {sid}: resuming in {sweep_dir}", markup=False)

    if console is None:
        return run_study(prepared, out, executor, **kwargs)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[detail]}"),
                   TimeElapsedColumn(), TextColumn("{task.fields[eta]}"), TimeRemainingColumn(), console=console, transient=False)  # fmt: skip
    with bar:
        task = bar.add_task("study", total=kwargs["trials"], detail="", eta="ETA")

        def update(counts, best_value) -> None:
            detail = f"completed {counts.done}  infeasible {counts.infeasible}  failed {counts.failed}"
            detail += f"  best {best_value:.4g}" if best_value is not None else "  best —"
            bar.update(task, completed=min(counts.finished, kwargs["trials"]), detail=detail)

        try:
            return run_study(prepared, out, executor, progress=update, on_start=started, **kwargs)
        except BaseException as exc:
            reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else "stopped by an error"
            for t in bar.tasks:
                if not t.finished:
                    bar.update(t.id, description=f"{t.description} ({reason})", eta="")
                    bar.stop_task(t.id)
            raise
