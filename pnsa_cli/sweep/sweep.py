"""A design sweep: one spec run at every point of a grid, recorded in a sweep folder.

`prepare` builds every point's spec data (the point's values set, then the files the spec names,
such as robot.urdf, read in as `pnsa run` does) and validates all of them with ``parse`` before
anything runs, reporting every problem at once with the point index, in the `pnsa validate` style;
it also checks the names `--best`, `--where` and `--metric` use against what the stages write
(pnsa_cli/sweep/names.py). `run_sweep` runs the points on an executor and keeps the sweep folder
``<out>/sweeps/<UTC time>_<name>_<hash>/`` current. By default a point is computed in memory and
keeps only its row (and its line in points.jsonl), so a sweep pays for numerics, not for storage;
with ``point_runs`` (`pnsa sweep --runs`, or per-point figures) every point is an ordinary run with
its own folder, manifest, report and cache entries. With --best, the chosen point is run once more as
an ordinary run, so the design picked has its report (and figures) whichever way the points ran.

    sweep.json      definition (spec, grid), status, point count, done / failed / cached / reused, attempts
    sweep.parquet   one row per point: swept values, status, verdict, run id, error, the reason an
                    infeasible design fails, every scalar metric (``stage.metric``) and every check
                    status (``check.stage.check``) of the stages that completed
    points.jsonl    the result of every point computed without a run folder, with its stage keys,
                    appended as it finishes (what reuses it)
    figures/        the chosen metrics against each swept group, heat maps over pairs
    selection.json  the chosen point when a `--best` objective was given
    report.html     one self-contained page: grid, selection, points, figures

Running a sweep again finds the latest sweep folder of the same name and definition (spec data and
grid). A point is *reused* when a run of that very point, or its line in points.jsonl (the same
stage cache keys, so the same spec values and code), completed for that sweep, or failed in the
numerics after the stages before ran with those keys: nothing runs for it. An unfinished sweep
(Ctrl-C, SIGKILL, a crash) resumes in its folder, the points that had finished reused. A finished one whose completed points are all
current is reused in place ("unchanged and complete", or with the points `pnsa rm` removed run
again); if the code changed since, the sweep starts a new folder, and the old one stays as the
record of what the old code gave.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.pipeline import graph, load
from pnsa_cli.report.sweep_page import write_sweep_page
from pnsa_cli.spec import Spec, lookup_field, parse
from pnsa_cli.sweep import folders
from pnsa_cli.sweep.executors import PointResult, PointTask, point_result
from pnsa_cli.sweep.figures import sweep_figures, varying_metrics
from pnsa_cli.sweep.grid import Grid
from pnsa_cli.sweep.names import VERDICT, Catalogue, Resolved, check_column, check_names, metric_column
from pnsa_cli.sweep.select import Constraint, Objective, Selection, select_best
from pnsa_cli.tolerances import SWEEP_TABLE_FLUSH_S
from pnsa_cli.tracking import runs, store

RESERVED = ("point", "status", VERDICT, "cached", "reused", "run_id", "error", "reason", "seconds")


@dataclass(frozen=True)
class SweepDefinition:
    """What to sweep: the base spec data (with any --set applied), the grid, and an optional selection.

    overrides   -- the --set path=value items already in `base`, recorded in every point's manifest
    metrics     -- the metrics to plot (--metric); default: the stages' key metrics and those named by
                   --best and --where
    any_verdict -- --best may pick an infeasible design (by default it picks among the others)
    """

    name: str
    base: dict[str, Any]
    grid: Grid
    spec_source: str = ""
    objective: Objective | None = None
    constraints: tuple[Constraint, ...] = ()
    spec_dir: str = "."  # folder the spec's relative file references (robot.urdf) are read from
    registry: str = "pnsa_cli.pipeline.graph:STAGES"  # where the points' stages come from (tests name doubles)
    overrides: tuple[str, ...] = ()
    metrics: tuple[str, ...] | None = None
    any_verdict: bool = False


@dataclass(frozen=True)
class PreparedSweep:
    """A definition whose points have all been validated: their spec data, in point order."""

    definition: SweepDefinition
    points: tuple[dict[str, Any], ...]  # {path: value} per point
    data: tuple[dict[str, Any], ...]  # spec data per point
    digest: str
    stages: tuple[str, ...] = ()  # every stage some point runs, in registry order
    names: dict[str, Resolved] = field(default_factory=dict)  # --best / --where / --metric names, checked before any point ran


@dataclass
class SweepCounts:
    total: int
    done: int = 0  # completed runs
    failed: int = 0
    cached: int = 0  # completed runs whose every stage was a cache hit
    reused: int = 0  # completed points taken from an earlier run of the same point: nothing ran

    @property
    def finished(self) -> int:
        return self.done + self.failed


@dataclass
class SweepResult:
    sweep_dir: Path
    sweep_id: str
    status: str  # complete | failed (some point failed)
    counts: SweepCounts
    table: pd.DataFrame
    units: dict[str, str]
    resumed: bool
    selection: Selection | None = None
    figures: list[str] = field(default_factory=list)
    unchanged: bool = False  # a finished sweep found complete and current: nothing ran
    reused_folder: bool = False  # a finished sweep's folder taken up again (its failed points rerun)


def _ranges(indices: list[int]) -> str:
    parts, start = [], None
    for k, i in enumerate(indices):
        if start is None:
            start = i
        if k + 1 == len(indices) or indices[k + 1] != i + 1:
            parts.append(f"{start}" if start == i else f"{start}-{i}")
            start = None
    return ", ".join(parts)


def prepare(definition: SweepDefinition, cache_dir: Path | None = None) -> PreparedSweep:
    """Every point's spec data, validated, and the sweep's names checked; one SpecError for all problems.

    A problem shared by several points is one line, ``points 0-19: path: message``; one point's is
    ``point 3: path: message`` (the message is what `pnsa validate` prints for that spec). Then the
    names --best, --where and --metric use, against what the points' stages write (cache_dir: the
    cache whose entries name what the stages wrote before).
    """
    points = definition.grid.points()
    registry = graph.resolve_registry(definition.registry)
    data, problems, selected = [], {}, set()
    for i, point in enumerate(points):
        try:
            d = load.point_data(definition.base, Path(definition.spec_dir), point)
            selected |= {s.name for s in graph.select(load.validate(d, registry), registry)}
        except SpecError as exc:
            for line in exc.lines():
                problems.setdefault(line, []).append(i)
            d = {}
        data.append(d)
    if problems:
        lines = []
        for line, idx in problems.items():
            where = f"point {idx[0]}" if len(idx) == 1 else f"points {_ranges(idx)}"
            lines.append((where, line))
        raise SpecError(lines)
    stages = tuple(s for s in registry if s.name in selected)
    catalogue = Catalogue.declared(stages, definition.grid.paths, cache_dir)
    names = check_names(catalogue, named_in(definition))
    return PreparedSweep(definition, tuple(points), tuple(data), digest(definition), tuple(s.name for s in stages), names)


def named_in(definition: SweepDefinition) -> list[tuple[str, str]]:
    """(option, name) of every name the definition uses."""
    named = [("--best", definition.objective.metric)] if definition.objective else []
    named += [("--where", c.name) for c in definition.constraints]
    named += [("--metric", m) for m in definition.metrics or ()]
    return named


def digest(definition: SweepDefinition) -> str:
    """Hash of what the sweep computes: base spec data and grid (not the selection, not the name)."""
    blob = json.dumps({"base": definition.base, "grid": definition.grid.to_json()}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def param_unit(path: str) -> str:
    info = lookup_field(Spec, path.split("."))
    extra = info.json_schema_extra if info is not None and isinstance(info.json_schema_extra, dict) else {}
    return str(extra.get("unit", ""))


def _column_values(values: list[Any]) -> tuple[pd.Series, str]:
    """A swept parameter as a Parquet-friendly column: numbers as float64/int64, else text (lists as JSON)."""
    if all(isinstance(v, bool) for v in values):
        return pd.Series(values, dtype="bool"), "bool"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pd.Series(values, dtype="int64"), ""
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return pd.Series([float(v) for v in values], dtype="float64"), ""
    return pd.Series([v if isinstance(v, str) else json.dumps(v) for v in values], dtype="object"), ""


def _reason(result: PointResult | None) -> str:
    """Why a point's design is infeasible (its failed checks), or why its run failed."""
    if result is None:
        return ""
    failed = [f"{stage}.{check}: {message}" for stage, check, status, message in result.checks if status == "fail"]
    if result.status != "complete":
        return "; ".join([f"run failed: {result.error or 'unknown error'}"] + failed)
    return "; ".join(failed)


def build_table(
    prepared: PreparedSweep, results: dict[int, PointResult]
) -> tuple[pd.DataFrame, dict[str, str], list[str]]:
    """The sweep table (one row per point, pending ones included), its units, and its metric columns.

    A failed point has the metrics and checks of the stages that completed before the failure.
    """
    n = len(prepared.points)
    return points_table(prepared.definition.grid.paths, list(range(n)), list(prepared.points), [results.get(i) for i in range(n)])


def points_table(
    paths: tuple[str, ...] | list[str], indices: list[int], points: list[dict[str, Any]], ordered: list[PointResult | None]
) -> tuple[pd.DataFrame, dict[str, str], list[str]]:
    """One row per point: its index, its values of `paths`, how it went (None: pending), every metric and check.

    What a sweep's table and a study's (pnsa_cli/sweep/study.py, one row per trial) are both made of.
    """
    n = len(indices)
    cols: dict[str, Any] = {"point": pd.Series(indices, dtype="int64")}
    units = {"point": "", "status": "", VERDICT: "feasible|warnings|infeasible", "cached": "bool", "reused": "bool",
             "run_id": "", "error": "", "reason": "", "seconds": "s"}
    for path in paths:
        series, kind = _column_values([p[path] for p in points])
        cols[path] = series
        units[path] = param_unit(path) or kind
    cols["status"] = pd.Series([r.status if r else "pending" for r in ordered], dtype="object")
    cols[VERDICT] = pd.Series([(r.verdict or "") if r else "" for r in ordered], dtype="object")
    cols["cached"] = pd.Series([bool(r and r.cached) for r in ordered], dtype="bool")
    cols["reused"] = pd.Series([bool(r and r.reused) for r in ordered], dtype="bool")
    cols["run_id"] = pd.Series([(r.run_id or "") if r else "" for r in ordered], dtype="object")
    cols["error"] = pd.Series([(r.error or "") if r else "" for r in ordered], dtype="object")
    cols["reason"] = pd.Series([_reason(r) for r in ordered], dtype="object")
    cols["seconds"] = pd.Series([r.seconds if r else float("nan") for r in ordered], dtype="float64")
    taken = set(cols)
    seen: dict[tuple[str, str], str] = {}
    checks: dict[tuple[str, str], None] = {}
    for r in ordered:
        for stage, metric, _, unit in r.metrics if r else ():
            seen.setdefault((stage, metric), unit)
        for stage, check, _, _ in r.checks if r else ():
            checks.setdefault((stage, check), None)
    # stage-qualified metric columns; "metric." in front only should one equal a swept spec path
    names = {k: metric_column(*k) if metric_column(*k) not in taken else f"metric.{metric_column(*k)}" for k in seen}
    values = {c: [float("nan")] * n for c in names.values()}
    statuses = {check_column(*k): [""] * n for k in checks}
    for i, r in enumerate(ordered):
        for stage, metric, value, _ in r.metrics if r else ():
            values[names[(stage, metric)]][i] = value
        for stage, check, status, _ in r.checks if r else ():
            statuses[check_column(stage, check)][i] = status
    for key, col in names.items():
        cols[col] = pd.Series(values[col], dtype="float64")
        units[col] = seen[key]
    for col, vals in statuses.items():
        cols[col] = pd.Series(vals, dtype="object")
        units[col] = "pass|warn|fail"
    return pd.DataFrame(cols), units, list(names.values())


def override_item(path: str, value: Any) -> str:
    """A point's value as a `--set` item (what `pnsa run --set` would have been given for it)."""
    return f"{path}={value if isinstance(value, str) else json.dumps(value)}"


def _write_table(sweep_dir: Path, table: pd.DataFrame, units: dict[str, str], sweep_id: str) -> None:
    store.write_table(
        sweep_dir / runs.SWEEP_TABLE,
        store.Table(table, units, "one row per sweep point: swept values, status, verdict, run id, error, metrics, checks"),
        sweep_id=sweep_id,
    )


def expected_keys(data: dict[str, Any], registry: graph.Registry) -> dict[str, str]:
    """The cache key of every stage a point runs: what a run of it must have used to stand for it."""
    spec = parse(data)
    keys: dict[str, str] = {}
    for stage in graph.select(spec, registry):
        keys[stage.name] = graph.cache_key(graph.key_inputs(stage, spec, keys))
    return keys


def current_points(prepared: PreparedSweep, out: Path, sweep_id: str) -> dict[int, Path]:
    """Point index -> a run of that point of this sweep that stands for it: completed with the current
    stage keys, or failed in the numerics (NumericsError: the same inputs and code fail the same way)
    after the stages before it ran with the current keys. A run stopped by Ctrl-C, a disk error or a
    lost worker is not reused: that point runs again. The run of the `--best` design is an ordinary run
    (kind "run"), yet it names its sweep and point too, and stands for that point."""
    registry = graph.resolve_registry(prepared.definition.registry)
    found: dict[int, Path] = {}
    wanted: dict[int, dict[str, str]] = {}
    for d, man in reversed(runs.all_runs(out)):  # the newest run of a point stands for it
        sweep = man.get("sweep")
        if not isinstance(sweep, dict) or sweep.get("id") != sweep_id:
            continue
        i = sweep.get("point")
        if not isinstance(i, int) or not 0 <= i < len(prepared.data) or i in found:
            continue
        if i not in wanted:
            wanted[i] = expected_keys(prepared.data[i], registry)
        stages = man.get("stages", {})
        if man.get("status") == "complete":
            current = {n: s.get("key") for n, s in stages.items()} == wanted[i]
        else:
            failed = (man.get("error") or {}).get("type") == "NumericsError"
            done = [n for n, s in stages.items() if s.get("status") == "complete"]
            order = list(wanted[i])
            current = (failed and done == order[: len(done)] and len(done) < len(order)
                       and all(stages[n].get("key") == wanted[i][n] for n in done)
                       and stages.get(order[len(done)], {}).get("status") == "failed")
        if current:
            found[i] = d
    return found


def logged_points(prepared: PreparedSweep, sweep_dir: Path) -> dict[int, PointResult]:
    """Point index -> the logged result (points.jsonl) of a point computed without a run folder that
    stands for it: completed with the current stage keys, or failed in the numerics (NumericsError)
    with the current keys of every stage up to the one that failed. The newest such line wins."""
    registry = graph.resolve_registry(prepared.definition.registry)
    found: dict[int, PointResult] = {}
    wanted: dict[int, dict[str, str]] = {}
    for line in reversed(store.read_json_lines(sweep_dir / runs.SWEEP_POINTS_LOG)):
        try:
            r = PointResult.from_json(line)
        except (TypeError, ValueError, KeyError):
            continue  # not a point's line
        i = r.index
        if not isinstance(i, int) or not 0 <= i < len(prepared.data) or i in found or not r.keys:
            continue
        if i not in wanted:
            wanted[i] = expected_keys(prepared.data[i], registry)
        if r.status == "complete":
            current = r.keys == wanted[i]
        else:
            current = r.error_type == "NumericsError" and all(wanted[i].get(n) == k for n, k in r.keys.items())
        if current:
            found[i] = dataclasses.replace(r, reused=True, seconds=0.0)
    return found


def _completed_points(sweep_dir: Path) -> set[int]:
    """Points a sweep's table records as complete (not those `pnsa rm` marked removed)."""
    try:
        frame = store.read_table(sweep_dir / runs.SWEEP_TABLE).frame
    except StoreError:
        return set()
    return {int(p) for p, status in zip(frame["point"], frame["status"], strict=True) if status == "complete"}


def _in_progress(info: dict[str, Any]) -> bool:
    """A sweep another live process is running (so it must not be written to from here)."""
    attempt = (info.get("attempts") or [{}])[-1]
    return info.get("status") == "running" and runs.process_alive(info.get("pid"), info.get("host"), attempt.get("started")) is True


def run_sweep(
    prepared: PreparedSweep,
    out: Path,
    executor: Any,
    *,
    cache_dir: Path | None = None,
    force: bool = False,
    progress: Callable[[SweepCounts], None] | None = None,
    figures: bool = True,
    point_figures: bool = False,
    point_runs: bool = False,
    figure_progress: Callable[[int, int], None] | None = None,
    on_start: Callable[[str, Path, str], None] | None = None,
) -> SweepResult:
    """Run every point that needs it on an entered executor; keep the sweep folder current; return the outcome.

    A failed point is recorded and the others go on. On KeyboardInterrupt (Ctrl-C, SIGTERM) or any
    error in this process the folder is marked interrupted / crashed with what finished, and the
    exception propagates; running the same definition again resumes it.
    figure_progress(done, total) follows the sweep's figures as they are drawn.
    point_runs: every point an ordinary run folder (implied by point_figures); by default a point is
    computed in memory and keeps only its row and its line in points.jsonl.
    on_start(kind, folder, text) says where the sweep goes before anything runs ("new", "resumed", "reused").
    """
    definition = prepared.definition
    out = Path(out)
    point_runs = point_runs or point_figures
    started = runs.utc_now()
    found = next(((d, i) for d, i in reversed(folders.all_sweeps(out))
                  if i.get("digest") == prepared.digest and i.get("name") == definition.name and not _in_progress(i)), None)
    reuse: dict[int, Path] = {}  # points an earlier run folder stands for
    logged: dict[int, PointResult] = {}  # points a line of points.jsonl stands for (without --runs)
    kind = "new"
    if found is not None:
        previous_dir, previous = found
        if not force:
            reuse = current_points(prepared, out, previous_dir.name)
            if not point_runs:
                logged = {i: r for i, r in logged_points(prepared, previous_dir).items() if i not in reuse}
        if previous.get("status") in folders.RESUMABLE:
            kind = "resumed"
        elif not force and _completed_points(previous_dir) <= set(reuse) | set(logged):
            kind = "reused"  # finished, and every point it had completed is still current
        else:
            reuse, logged = {}, {}  # finished with older code (or --force): a new folder, the old one stays as it was
    if kind == "new":
        sweep_dir, sid = folders.new_sweep_dir(out, started, definition.name, prepared.digest)
        info_before: dict[str, Any] = {}
    else:
        sweep_dir, sid = found[0], found[0].name
        info_before = found[1]
    attempts = list(info_before.get("attempts", []))
    first_started = info_before.get("started") or runs.iso(started)
    counts = SweepCounts(total=len(prepared.points))
    results: dict[int, PointResult] = {}
    for i, run_dir in sorted(reuse.items()):
        manifest = runs.load_manifest(run_dir)
        if manifest.get("status") == "complete":
            results[i] = point_result(i, run_dir, "complete", 0.0, reused=True)
            counts.done += 1
        else:
            error = manifest.get("error") or {}
            results[i] = point_result(i, run_dir, "failed", 0.0, reused=True, error=error.get("message"), error_type=error.get("type"))
            counts.failed += 1
        counts.reused += 1
    for i, r in sorted(logged.items()):
        results[i] = r
        counts.done += r.status == "complete"
        counts.failed += r.status != "complete"
        counts.reused += 1
    pending = [i for i in range(counts.total) if i not in results]
    unchanged = kind == "reused" and not pending
    if on_start is not None:
        on_start("unchanged" if unchanged else kind, sweep_dir, sid)
    attempt = {"started": runs.iso(started), "ended": None, "status": "running", "executor": executor.describe(),
               "reused": counts.reused}
    attempts.append(attempt)
    info = {
        "sweep_id": sid,
        "name": definition.name,
        "status": "running",
        "spec_source": definition.spec_source,
        "spec_name": str(definition.base.get("name", "")),
        "digest": prepared.digest,
        "grid": definition.grid.to_json(),
        "paths": list(definition.grid.paths),
        "stages": list(prepared.stages),
        "point_count": counts.total,
        "point_runs": point_runs,
        "done": 0,
        "failed": 0,
        "cached": 0,
        "reused": 0,
        "pending": counts.total,
        "started": first_started,
        "ended": None,
        "seconds": None,
        "best": definition.objective.text() if definition.objective else None,
        "where": [c.text() for c in definition.constraints],
        "any_verdict": definition.any_verdict,
        "metrics_asked": list(definition.metrics) if definition.metrics is not None else None,
        "overrides": list(definition.overrides),
        "out": str(out),
        "cache_dir": str(cache_dir) if cache_dir else None,
        "spec": definition.base,
        "attempts": attempts,
        # who runs it: `pnsa gc` keeps a running sweep and its points, a second identical sweep starts its own folder
        "pid": os.getpid(),
        "host": socket.gethostname(),
    }
    for key in ("figures", "figures_state"):
        if key in info_before:
            info[key] = info_before[key]

    def write_info() -> None:
        info.update(done=counts.done, failed=counts.failed, cached=counts.cached, reused=counts.reused,
                    pending=counts.total - counts.finished)
        store.write_json(sweep_dir / folders.SWEEP_FILE, info)

    write_info()
    width = len(str(max(0, counts.total - 1)))

    def task(i: int, run_folder: bool, draw: bool) -> PointTask:
        return PointTask(
            index=i,
            data=prepared.data[i],
            out=str(out),
            name=f"{definition.name}-p{i:0{width}d}",
            spec_source=definition.spec_source,
            cache_dir=str(cache_dir) if cache_dir else None,
            force=force,
            figures=draw,
            run_folder=run_folder,
            registry=definition.registry,
            overrides=(*definition.overrides, *(override_item(p, v) for p, v in prepared.points[i].items())),
            sweep_id=sid,
        )

    tasks = [task(i, point_runs, point_figures) for i in pending]
    log = sweep_dir / runs.SWEEP_POINTS_LOG
    t0 = time.perf_counter()
    last_flush = 0.0
    if progress:
        progress(counts)

    def flush() -> tuple[pd.DataFrame, dict[str, str], list[str]]:
        table, units, metric_cols = build_table(prepared, results)
        _write_table(sweep_dir, table, units, sid)
        return table, units, metric_cols

    provisional = [(o, n) for o, n in named_in(definition) if prepared.names.get(n, Resolved(n, "metric")).provisional]
    try:
        for result in executor.run(tasks):
            results[result.index] = result
            if not point_runs:
                store.append_json_line(log, result.to_json())
            if result.status == "complete":
                counts.done += 1
                counts.cached += int(result.cached)
            else:
                counts.failed += 1
            if provisional and result.status == "complete":
                _recheck_names(prepared, result, provisional)
                provisional = []
            # the table and the counts in sweep.json at most once a second (points.jsonl and the run
            # folders are the record of each point): the parent's work per point stays small beside a point's
            if time.perf_counter() - last_flush > SWEEP_TABLE_FLUSH_S:
                flush()
                write_info()
                last_flush = time.perf_counter()
            if progress:
                progress(counts)
    except BaseException as exc:
        stopped_by_names = isinstance(exc, SpecError)
        status = "interrupted" if isinstance(exc, KeyboardInterrupt | SystemExit) or stopped_by_names else "crashed"
        info["status"] = attempt["status"] = status
        info["ended"] = attempt["ended"] = runs.iso(runs.utc_now())
        if status == "crashed":
            attempt["error"] = f"{type(exc).__name__}: {exc}"
        try:
            flush()
            write_info()
        except Exception:  # noqa: BLE001 - the original exception matters more
            pass
        what = "the points that finished are kept; rerun with a corrected name to go on" if stopped_by_names else "rerun the same command to resume"
        exc.add_note(f"sweep folder (status {status}, {what}): {sweep_dir}")
        raise

    table, units, metric_cols = flush()
    status = "failed" if counts.failed else "complete"
    late_errors: list[tuple[str, str]] = []
    selection = None
    if definition.objective is not None:
        try:
            selection = select_best(table, definition.objective, definition.constraints, definition.grid.paths, definition.any_verdict)
            if selection.point is not None and not selection.run_id:
                chosen = dataclasses.replace(task(selection.point, True, figures), kind="run")  # an ordinary run, not a point
                selection, table = _run_chosen(prepared, selection, chosen, results)
                _write_table(sweep_dir, table, units, sid)
            store.write_json(sweep_dir / "selection.json", selection.to_json())
        except SpecError as exc:
            late_errors.extend(exc.problems)
            store.write_json(sweep_dir / "selection.json", {"best": definition.objective.text(), "error": str(exc)})
    fig_names: list[str] = list(info.get("figures", [])) if unchanged else []
    wanted: list[str] = []
    if not late_errors:
        try:
            wanted = chosen_metrics(prepared, table, metric_cols)
        except SpecError as exc:
            late_errors.extend(exc.problems)
    if figures and not late_errors:
        fig_names = _draw(sweep_dir, table, definition.grid, wanted, units, selection, info, figure_progress)
    info["status"] = attempt["status"] = status
    info["ended"] = attempt["ended"] = runs.iso(runs.utc_now())
    attempt["seconds"] = round(time.perf_counter() - t0, 3)
    info["seconds"] = round(sum(a.get("seconds") or 0.0 for a in attempts), 3)
    info["figures"] = fig_names
    info["metrics"] = metric_cols
    info["plotted"] = wanted
    info.pop("selection", None)
    if selection is not None:
        info["selection"] = {"point": selection.point, "run_id": selection.run_id, "value": selection.value, "column": selection.column}
    write_info()
    write_sweep_page(sweep_dir)
    if late_errors:
        exc = SpecError(late_errors)
        exc.add_note(
            f"sweep folder (status {status}; the points are done, rerun with a corrected name reuses them): {sweep_dir}"
        )
        raise exc
    return SweepResult(sweep_dir, sid, status, counts, table, units, kind == "resumed", selection, fig_names, unchanged, kind == "reused")


def _run_chosen(prepared: PreparedSweep, selection: Selection, chosen: PointTask,
                results: dict[int, PointResult]) -> tuple[Selection, pd.DataFrame]:
    """The chosen point of a sweep whose points kept no run folder, run once more as an ordinary run
    (the design picked gets its folder, report and figures); its row then names that run.

    The run computes what the point computed (same spec, same code); should it fail all the same, the
    selection stays, without a run, and says why."""
    from pnsa_cli.sweep.executors import run_point

    got = run_point(chosen)
    i = chosen.index
    if got.status == "complete":
        results[i] = dataclasses.replace(got, reused=results[i].reused, seconds=results[i].seconds,
                                         keys=results[i].keys, stage_seconds=results[i].stage_seconds)
        selection = dataclasses.replace(selection, run_id=got.run_id, row={**selection.row, "run_id": got.run_id})
    else:
        selection = dataclasses.replace(selection, run_error=got.error or "the run failed")
    table, _, _ = build_table(prepared, results)
    return selection, table


def _recheck_names(prepared: PreparedSweep, result: PointResult, named: list[tuple[str, str]]) -> None:
    """Names accepted before any stage ran, against what the first point to finish wrote.

    A name two stages turn out to write, or one the stages that completed do not write and nothing
    else could, is a certain problem: the sweep stops here rather than after every point.
    """
    definition = prepared.definition
    registry = graph.resolve_registry(definition.registry)
    stages = tuple(s for s in registry if s.name in prepared.stages)
    catalogue = Catalogue.declared(stages, definition.grid.paths)
    catalogue.add_results([(s, m) for s, m, _, _ in result.metrics], [(s, c) for s, c, _, _ in result.checks])
    ran = {s for s, _, _, _ in result.metrics}
    for stage in ran:
        catalogue.metrics[stage].open = False  # what it writes for this point is now known
    check_names(catalogue, named)


def chosen_metrics(prepared: PreparedSweep, table: pd.DataFrame, metric_cols: list[str]) -> list[str]:
    """The metric columns the sweep's figures and page show.

    --metric when given (as asked); else the key metrics of the sweep's stages and the metrics --best
    and --where name, those that vary over the completed points, and never a metric that only
    repeats a swept input (the calibration's `a` when actuator.a is swept and not calibrated).
    """
    definition = prepared.definition
    catalogue = Catalogue.of_table(table.columns, definition.grid.paths)
    if definition.metrics is not None:
        resolved = check_names(catalogue, [("--metric", m) for m in definition.metrics])
        return list(dict.fromkeys(r.column for r in resolved.values() if r.kind == "metric"))
    registry = graph.by_name(graph.resolve_registry(definition.registry))
    wanted = [metric_column(s, k) for s in prepared.stages for k in registry[s].key_metrics]
    named = [n for _, n in named_in(definition)]
    wanted += [r.column for r in check_names(catalogue, [("", n) for n in named]).values() if r.kind == "metric"]
    wanted = [c for c in dict.fromkeys(wanted) if c in metric_cols]
    ok = table["status"] == "complete"
    repeats = set()
    for col in wanted:
        values = pd.to_numeric(table.loc[ok, col], errors="coerce")
        for path in definition.grid.paths:
            swept = pd.to_numeric(table.loc[ok, path], errors="coerce")
            if len(values) and values.notna().all() and swept.notna().all() and (abs(values - swept) <= 1e-12 * abs(swept).clip(lower=1)).all():
                repeats.add(col)
    return [c for c in varying_metrics(table, wanted) if c not in repeats]


def _draw(sweep_dir: Path, table: pd.DataFrame, grid: Grid, wanted: list[str], units: dict[str, str],
          selection: Selection | None, info: dict[str, Any], figure_progress: Callable[[int, int], None] | None) -> list[str]:
    """The sweep's figures, one at a time with progress; skipped when what they show has not changed."""
    best = selection.point if selection is not None else None
    state = hashlib.sha256(json.dumps({"metrics": wanted, "best": best, "grid": grid.to_json(),
                                       "table": store.table_hash(store.Table(table, {c: "" for c in table.columns}))},
                                      sort_keys=True, default=str).encode()).hexdigest()[:16]
    names = list(info.get("figures", []))
    if info.get("figures_state") == state and all((sweep_dir / "figures" / f"{n}.png").is_file() for n in names):
        if figure_progress:
            figure_progress(len(names), len(names))
        return names
    names = []
    drawn = sweep_figures(table, grid, wanted, units, best=best)
    total = len(drawn)
    if figure_progress:
        figure_progress(0, total)
    for k, (name, make) in enumerate(drawn.items()):
        fig = make()
        try:
            store.save_figure(fig, sweep_dir / "figures", name)
        finally:
            plt.close(fig)  # a large sweep would otherwise keep every figure alive
        names.append(name)
        if figure_progress:
            figure_progress(k + 1, total)
    info["figures_state"] = state
    return names
