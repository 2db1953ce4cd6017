"""A design study: Optuna's ask/tell over spec values, each trial a sweep point on the sweep's executors.

A *study* searches a box of spec values (`--param path=lo:hi[:log]`) for the design that minimises (or
maximises) one metric. Optuna's sampler (TPE, CMA-ES or random) proposes a trial; the trial is a sweep
point (`executors.run_point`, computed in memory: its metrics, checks and verdict) run on the executor a
sweep would use (in-process, a process pool, Dask), at most one trial per worker in flight; its result
is told back, and the next trial is asked for only then, so the sampler always knows every finished trial.

The verdict is the constraint. A trial whose design is infeasible (a check failed) is infeasible to
Optuna: before it is told, the trial gets the constraint `verdict` (`Trial.set_constraint`, which in
Optuna 5 replaced the samplers' `constraints_func`), the sum over its failed checks of how far each is
beyond its limit, relative to the limit (1 for a check without a number), and 0 for a design that is not
infeasible. TPE ranks infeasible trials by it and `study.best_trial` skips them; Optuna's CMA-ES does not
use constraints, so there an infeasible trial is told as failed and CMA-ES samples again in its place.
The failed checks' messages are the trial's `reason` (its row and its Optuna user attributes).

The study folder is a sweep folder (``<out>/sweeps/<id>/``, `pnsa sweeps` lists it, `pnsa rm` and `gc`
treat it as one) whose sweep.json says ``"kind": "study"``:

    sweep.json      definition (spec, parameters, objective, sampler), status, trial counts, attempts
    journal.log     Optuna's journal storage: every ask and tell (what the study resumes from)
    points.jsonl    one line per finished trial, appended as it finishes: its result, its values, its stage keys
    sweep.parquet   one row per finished trial, the columns of a sweep's table (`point` is the trial number)
    importances.json, figures/, selection.json, report.html   written when the study ends

A new study's first trial is the spec's own design, when its values of every parameter lie inside their ranges
(`--no-start` leaves it to the sampler).

Resume: the same command finds the folder (same name, spec data, parameters, objective, sampler and
seed). A trial logged in points.jsonl is finished and never runs again, even if the kill came before
Optuna was told (it is told from the log); a trial that was running when the process died is failed in
the journal and its values asked again first, so the study still counts `--trials` finished trials. With
changed code (a logged trial's stage keys differ) or --force, a new folder starts, the old one stays.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import socket
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.pipeline import graph, load
from pnsa_cli.report.sweep_page import write_sweep_page
from pnsa_cli.spec import Spec, lookup_field
from pnsa_cli.sweep import folders
from pnsa_cli.sweep.executors import PointResult, PointTask, run_point
from pnsa_cli.sweep.names import Catalogue, check_names
from pnsa_cli.sweep.select import Objective, Selection, select_best
from pnsa_cli.sweep.sweep import expected_keys, override_item, points_table
from pnsa_cli.tolerances import STUDY_IMPORTANCE_MIN_TRIALS, SWEEP_TABLE_FLUSH_S
from pnsa_cli.tracking import runs, store

KIND = "study"
JOURNAL = "journal.log"
IMPORTANCES = "importances.json"
SAMPLERS = ("tpe", "cmaes", "random")
CONSTRAINT_ATTR = "pnsa_constraint"  # the violation as a user attribute too (CMA-ES trials have no constraint)
RESUMABLE = ("running", "interrupted", "crashed", "stopped")


# ----------------------------------------------------------------------------------------------
# Definition


@dataclass(frozen=True)
class Param:
    """One searched spec field: its dotted path and bounds (log: sampled on a log scale; integer: an int field)."""

    path: str
    low: float
    high: float
    log: bool = False
    integer: bool = False

    def text(self) -> str:
        return f"{self.path}={_num(self.low)}:{_num(self.high)}" + (":log" if self.log else "")

    def to_json(self) -> dict[str, Any]:
        return {"path": self.path, "low": self.low, "high": self.high, "log": self.log, "integer": self.integer}

    def distribution(self) -> Any:
        from optuna.distributions import FloatDistribution, IntDistribution

        if self.integer:
            return IntDistribution(int(self.low), int(self.high), log=self.log)
        return FloatDistribution(self.low, self.high, log=self.log)


def _num(x: float) -> str:
    return f"{x:.12g}"


def parse_param(text: str) -> Param:
    """``path=lo:hi`` or ``path=lo:hi:log``; an integer spec field is searched over integers. SpecError naming --param."""
    where = f"--param {text}"
    if "=" not in text:
        raise SpecError([("--param", f"expected path=lo:hi or path=lo:hi:log, got {text!r}")])
    path, _, rng = (t.strip() for t in text.partition("="))
    parts = [p.strip() for p in rng.split(":")]
    log = len(parts) == 3 and parts[2] == "log"
    if len(parts) not in (2, 3) or (len(parts) == 3 and not log):
        raise SpecError([(where, "a range is lo:hi or lo:hi:log")])
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise SpecError([(where, f"bounds must be numbers (got {parts[0]!r}, {parts[1]!r})")]) from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise SpecError([(where, "bounds must be finite")])
    if not low < high:
        raise SpecError([(where, f"needs lo < hi (got {parts[0]} and {parts[1]})")])
    if log and low <= 0:
        raise SpecError([(where, f"a log range needs lo > 0 (got {parts[0]})")])
    info = lookup_field(Spec, path.split("."))
    if info is None:
        raise SpecError([(where, f"{path} is not a spec field")])
    integer = _is_int_field(info.annotation)
    if integer and not (low.is_integer() and high.is_integer()):
        raise SpecError([(where, f"{path} is an integer field: its bounds must be integers")])
    if not integer and not _is_float_field(info.annotation):
        raise SpecError([(where, f"{path} is not a number field")])
    return Param(path, low, high, log, integer)


def _args(annotation: Any) -> tuple[Any, ...]:
    return tuple(getattr(annotation, "__args__", None) or (annotation,))


def _is_int_field(annotation: Any) -> bool:
    return int in _args(annotation) and float not in _args(annotation)


def _is_float_field(annotation: Any) -> bool:
    return float in _args(annotation)


@dataclass(frozen=True)
class StudyDefinition:
    """What to search: the base spec data (with --set applied), the parameters' box, the objective and the sampler."""

    name: str
    base: dict[str, Any]
    params: tuple[Param, ...]
    objective: str  # a metric name, as --best takes it (stage.metric, or bare when one stage writes it)
    direction: str = "minimize"  # | "maximize"
    sampler: str = "tpe"
    seed: int | None = None
    spec_source: str = ""
    spec_dir: str = "."
    registry: str = "pnsa_cli.pipeline.graph:STAGES"
    overrides: tuple[str, ...] = ()
    start_from_spec: bool = True  # the first trial is the spec's own design (when it lies inside the box)

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.params)

    @property
    def goal(self) -> str:
        return "min" if self.direction == "minimize" else "max"


@dataclass(frozen=True)
class PreparedStudy:
    definition: StudyDefinition
    digest: str
    column: str  # the sweep.parquet column of the objective (stage-qualified)
    stages: tuple[str, ...]


def digest(definition: StudyDefinition) -> str:
    """Hash of what the study searches: spec data, parameters, objective, direction, sampler and seed."""
    blob = json.dumps({"kind": KIND, "base": definition.base, "params": [p.to_json() for p in definition.params],
                       "objective": definition.objective, "direction": definition.direction, "sampler": definition.sampler,
                       "seed": definition.seed, "start": definition.start_from_spec}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def prepare(definition: StudyDefinition, cache_dir: Path | None = None) -> PreparedStudy:
    """Check the study before any trial runs; one SpecError with every problem.

    The spec is validated with every parameter at its lower bound, then at its upper bound (a bound the
    spec refuses is a line naming the option), and the objective must be a metric the stages write.
    """
    if not definition.params:
        raise SpecError([("--param", "give at least one --param path=lo:hi[:log]")])
    seen = [p.path for p in definition.params]
    twice = sorted({p for p in seen if seen.count(p) > 1})
    if twice:
        raise SpecError([("--param", f"{', '.join(twice)} given more than once")])
    if definition.sampler not in SAMPLERS:
        raise SpecError([("--sampler", f"must be one of {', '.join(SAMPLERS)} (got {definition.sampler!r})")])
    registry = graph.resolve_registry(definition.registry)
    problems: dict[str, None] = {}
    selected: set[str] = set()
    for end in ("low", "high"):
        point = {p.path: _value(p, getattr(p, end)) for p in definition.params}
        try:
            d = load.point_data(definition.base, Path(definition.spec_dir), point)
            selected |= {s.name for s in graph.select(load.validate(d, registry), registry)}
        except SpecError as exc:
            for line in exc.lines():
                problems.setdefault(f"--param (every parameter at its {'lower' if end == 'low' else 'upper'} bound): {line}", None)
    if problems:
        raise SpecError([("", line) for line in problems])
    stages = tuple(s for s in registry if s.name in selected)
    catalogue = Catalogue.declared(stages, definition.paths, cache_dir)
    resolved = check_names(catalogue, [("--objective", definition.objective)])[definition.objective]
    if resolved.kind != "metric":
        raise SpecError([("--objective", f"{definition.objective}: must name a metric (stage.metric), not a {resolved.kind}")])
    return PreparedStudy(definition, digest(definition), resolved.column, tuple(s.name for s in stages))


def _value(p: Param, x: float) -> int | float:
    return int(round(x)) if p.integer else float(x)


# ----------------------------------------------------------------------------------------------
# The constraint


def violation(result: PointResult) -> float:
    """How far a trial's design is from feasible: 0 unless a check failed; else the sum over the failed checks of
    |value - limit| / |limit| (the relative distance beyond the bound, whichever side the check bounds), or 1
    for a failed check without a number."""
    if result.verdict != "infeasible":
        return 0.0
    numbers = {(s, c): (v, lim) for s, c, v, lim in result.check_values}
    total = 0.0
    for stage, check, status, _ in result.checks:
        if status != "fail":
            continue
        v, lim = numbers.get((stage, check), (math.nan, math.nan))
        if math.isfinite(v) and math.isfinite(lim) and lim != 0:
            total += max(abs(v - lim) / abs(lim), 1e-9)
        else:
            total += 1.0
    return max(total, 1e-9)  # infeasible is never 0 to Optuna


def make_sampler(kind: str, seed: int | None, workers: int) -> Any:
    import optuna

    if kind == "tpe":
        # multivariate: the parameters of a PNSA act together (a stiffer cam wants a longer leaf); constant liar:
        # with several trials in flight, the running ones count as bad so the workers do not sample one spot
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=workers > 1)
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.RandomSampler(seed=seed)


def _quiet_optuna() -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)  # a trial's "finished with value" line is the table's, not the log's
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)


# ----------------------------------------------------------------------------------------------
# Running


@dataclass
class StudyCounts:
    trials: int  # finished trials wanted
    done: int = 0  # finished: completed runs (feasible or not)
    failed: int = 0  # finished: runs that failed (the spec refused the values, or the numerics failed)
    infeasible: int = 0
    reused: int = 0  # finished in an earlier attempt (from points.jsonl)

    @property
    def finished(self) -> int:
        return self.done + self.failed


@dataclass
class StudyResult:
    sweep_dir: Path
    sweep_id: str
    status: str  # complete | stopped (--timeout before --trials finished)
    counts: StudyCounts
    table: pd.DataFrame
    units: dict[str, str]
    resumed: bool
    selection: Selection | None = None
    importances: dict[str, Any] = field(default_factory=dict)
    figures: list[str] = field(default_factory=list)
    unchanged: bool = False


def _logged(sweep_dir: Path) -> dict[int, tuple[PointResult, dict[str, Any]]]:
    """Trial number -> (result, values) of every trial points.jsonl records as finished (the newest line wins)."""
    found: dict[int, tuple[PointResult, dict[str, Any]]] = {}
    for line in store.read_json_lines(sweep_dir / runs.SWEEP_POINTS_LOG):
        if not isinstance(line, dict) or not isinstance(line.get("params"), dict):
            continue
        try:
            r = PointResult.from_json(line)
        except (TypeError, ValueError, KeyError):
            continue  # not a trial's line
        found[r.index] = (r, line["params"])
    return found


def _current(prepared: PreparedStudy, logged: dict[int, tuple[PointResult, dict[str, Any]]]) -> bool:
    """Were the logged trials computed by this code? (One completed trial's stage keys against today's.)"""
    d = prepared.definition
    registry = graph.resolve_registry(d.registry)
    for r, params in logged.values():
        if r.status == "complete" and r.keys:
            try:
                data = load.point_data(d.base, Path(d.spec_dir), params)
                return expected_keys(data, registry) == r.keys
            except SpecError:
                return False
    return True


def _in_progress(info: dict[str, Any]) -> bool:
    attempt = (info.get("attempts") or [{}])[-1]
    return info.get("status") == "running" and runs.process_alive(info.get("pid"), info.get("host"), attempt.get("started")) is True


def run_study(
    prepared: PreparedStudy,
    out: Path,
    executor: Any,
    *,
    trials: int,
    timeout: float | None = None,
    storage: Path | None = None,
    cache_dir: Path | None = None,
    force: bool = False,
    best: bool = True,
    figures: bool = True,
    progress: Callable[[StudyCounts, float | None], None] | None = None,
    on_start: Callable[[str, Path, str], None] | None = None,
) -> StudyResult:
    """Run the study until `trials` trials have finished (or `timeout` seconds of this attempt have passed), on an
    entered executor; keep the study folder current; return the outcome.

    best: run the best trial that is not infeasible once more as an ordinary run with its figures.
    progress(counts, best value) after every trial; on_start(kind, folder, id) before anything runs.
    On KeyboardInterrupt (Ctrl-C, SIGTERM) or an error here, the trials in flight are failed in the journal
    (their values asked again first on resume), the folder is marked interrupted / crashed, and the
    exception propagates; the same command resumes the study.
    """
    import optuna
    from optuna.trial import TrialState

    _quiet_optuna()
    d = prepared.definition
    out = Path(out)
    started = runs.utc_now()
    found = next(((p, i) for p, i in reversed(folders.all_sweeps(out))
                  if i.get("kind") == KIND and i.get("digest") == prepared.digest and i.get("name") == d.name
                  and not _in_progress(i)), None)  # fmt: skip
    logged: dict[int, tuple[PointResult, dict[str, Any]]] = {}
    kind = "new"
    if found is not None and not force:
        logged = _logged(found[0])
        if _current(prepared, logged):
            kind = "resumed"
        else:
            logged = {}
    if kind == "new":
        sweep_dir, sid = folders.new_sweep_dir(out, started, d.name, prepared.digest)
        info_before: dict[str, Any] = {}
    else:
        sweep_dir, sid = found[0], found[0].name
        info_before = found[1]
    journal = storage if storage is not None else sweep_dir / JOURNAL
    study = optuna.create_study(study_name=sid, storage=store.journal_storage(journal), direction=d.direction,
                                sampler=make_sampler(d.sampler, d.seed, executor.workers), load_if_exists=True)  # fmt: skip
    counts = StudyCounts(trials=trials)
    results: dict[int, tuple[PointResult, dict[str, Any]]] = {}
    for n, (r, params) in logged.items():
        results[n] = (dataclasses.replace(r, reused=True), params)
    # trials the journal holds as running: their process died. Told from the log when they finished; else failed,
    # and their values asked again first (a trial that never finished has not been tried)
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if t.number in results:
            _tell(study, t.number, results[t.number][0], prepared, optuna.trial.Trial(study, t._trial_id))
        else:
            study.tell(t.number, state=TrialState.FAIL)
            study.enqueue_trial(dict(t.params), skip_if_exists=False)
    if d.start_from_spec and not study.get_trials(deepcopy=False):
        start = _starting_design(d)
        if start is not None:  # the spec's own design first: what the search starts from, and a feasible trial if it is one
            study.enqueue_trial(start)
    for r, _ in results.values():
        _count(counts, r)
    counts.reused = len(results)
    unchanged = kind == "resumed" and counts.finished >= trials and info_before.get("status") == "complete"
    if on_start is not None:
        on_start("unchanged" if unchanged else kind, sweep_dir, sid)
    attempts = list(info_before.get("attempts", []))
    attempt = {"started": runs.iso(started), "ended": None, "status": "running", "executor": executor.describe(),
               "reused": counts.reused, "trials_asked": trials}
    attempts.append(attempt)
    info: dict[str, Any] = {
        "sweep_id": sid, "kind": KIND, "name": d.name, "status": "running", "spec_source": d.spec_source,
        "spec_name": str(d.base.get("name", "")), "digest": prepared.digest,
        "params": [p.to_json() for p in d.params], "paths": list(d.paths), "stages": list(prepared.stages),
        "objective": d.objective, "column": prepared.column, "best": f"{prepared.column}={d.goal}", "direction": d.direction,
        "sampler": d.sampler, "seed": d.seed,
        "journal": str(journal), "trials": trials, "point_count": counts.finished, "point_runs": False,
        "started": info_before.get("started") or runs.iso(started), "ended": None, "seconds": None,
        "overrides": list(d.overrides), "out": str(out), "cache_dir": str(cache_dir) if cache_dir else None,
        "spec": d.base, "attempts": attempts, "pid": os.getpid(), "host": socket.gethostname(),
    }  # fmt: skip
    for key in ("figures", "figures_state", "selection"):
        if key in info_before:
            info[key] = info_before[key]

    def write_info() -> None:
        info.update(point_count=counts.finished, done=counts.done, failed=counts.failed, infeasible=counts.infeasible,
                    reused=counts.reused, cached=0, pending=max(trials - counts.finished, 0))  # fmt: skip
        store.write_json(sweep_dir / folders.SWEEP_FILE, info)

    def flush() -> tuple[pd.DataFrame, dict[str, str], list[str]]:
        order = sorted(results)
        table, units, metric_cols = points_table(d.paths, order, [results[n][1] for n in order], [results[n][0] for n in order])
        store.write_table(sweep_dir / runs.SWEEP_TABLE, store.Table(
            table, units, "one row per finished trial of a study (point = the trial number): its values, status, verdict, "
            "reason, metrics, checks"), sweep_id=sid)  # fmt: skip
        return table, units, metric_cols

    write_info()
    if not unchanged:
        _warm_cache(prepared, Path(cache_dir) if cache_dir else out / ".cache", force)
    dists = {p.path: p.distribution() for p in d.params}
    in_flight: dict[int, tuple[Any, dict[str, Any]]] = {}
    t0 = time.perf_counter()
    best_value: list[float | None] = [_best_value(results, prepared)]
    log = sweep_dir / runs.SWEEP_POINTS_LOG

    def finish(number: int, r: PointResult, params: dict[str, Any], trial: Any) -> None:
        store.append_json_line(log, {**r.to_json(), "params": params})  # first: a logged trial is finished
        _tell(study, number, r, prepared, trial)
        results[number] = (r, params)
        _count(counts, r)
        best_value[0] = _best_value(results, prepared)

    def stopped() -> bool:
        return timeout is not None and time.perf_counter() - t0 >= timeout

    def tasks() -> Iterator[PointTask]:
        while counts.finished + len(in_flight) < trials and not stopped():
            trial = study.ask(dists)
            params = {p.path: _value(p, trial.params[p.path]) for p in d.params}
            try:
                data = load.point_data(d.base, Path(d.spec_dir), params)
                load.validate(data, graph.resolve_registry(d.registry))
            except SpecError as exc:  # values the spec refuses together (a cross-field rule): a failed trial
                finish(trial.number, PointResult(trial.number, "failed", error="; ".join(exc.lines()), error_type="SpecError"),
                       params, trial)  # fmt: skip
                if progress:
                    progress(counts, best_value[0])
                continue
            in_flight[trial.number] = (trial, params)
            yield PointTask(index=trial.number, data=data, out=str(out), name=f"{d.name}-t{trial.number}", spec_source=d.spec_source,
                            cache_dir=str(cache_dir) if cache_dir else None, force=force, registry=d.registry,
                            overrides=(*d.overrides, *(override_item(k, v) for k, v in params.items())), sweep_id=sid)  # fmt: skip

    last_flush = 0.0
    if progress:
        progress(counts, best_value[0])
    try:
        for r in executor.run(tasks(), window=executor.workers):
            trial, params = in_flight.pop(r.index)
            finish(r.index, r, params, trial)
            if time.perf_counter() - last_flush > SWEEP_TABLE_FLUSH_S:
                flush()
                write_info()
                last_flush = time.perf_counter()
            if progress:
                progress(counts, best_value[0])
    except BaseException as exc:
        status = "interrupted" if isinstance(exc, KeyboardInterrupt | SystemExit) else "crashed"
        for number, (_, params) in in_flight.items():  # never finished: asked again first on resume
            try:
                study.tell(number, state=TrialState.FAIL)
                study.enqueue_trial(params, skip_if_exists=False)
            except Exception:  # noqa: BLE001 - the journal says RUNNING then, which resume handles the same way
                pass
        info["status"] = attempt["status"] = status
        info["ended"] = attempt["ended"] = runs.iso(runs.utc_now())
        if status == "crashed":
            attempt["error"] = f"{type(exc).__name__}: {exc}"
        try:
            flush()
            write_info()
        except Exception:  # noqa: BLE001 - the original exception matters more
            pass
        exc.add_note(f"study folder (status {status}, rerun the same command to resume): {sweep_dir}")
        raise

    table, units, metric_cols = flush()
    status = "complete" if counts.finished >= trials else "stopped"
    selection = None
    if best and counts.done:
        selection = select_best(table, Objective(prepared.column, d.goal), (), d.paths)
        previous = info_before.get("selection") or {}
        if selection.point is not None:
            run_id = previous.get("run_id") if previous.get("point") == selection.point else None
            if run_id and (out / run_id / "manifest.json").is_file():  # the best did not change: its run stands
                r, params = results[selection.point]
                results[selection.point] = (dataclasses.replace(r, run_id=run_id, run_dir=str(out / run_id)), params)
                selection = dataclasses.replace(selection, run_id=run_id, row={**selection.row, "run_id": run_id})
            else:
                selection = _run_best(prepared, selection, results, out, cache_dir, force, sid)
            table, units, metric_cols = flush()
        store.write_json(sweep_dir / "selection.json", selection.to_json())
    importances = param_importances(study, prepared)
    store.write_json(sweep_dir / IMPORTANCES, importances)
    fig_names: list[str] = []
    if figures:
        fig_names = _draw(sweep_dir, table, units, prepared, selection, importances, info)
    info["status"] = attempt["status"] = status
    info["ended"] = attempt["ended"] = runs.iso(runs.utc_now())
    attempt["seconds"] = round(time.perf_counter() - t0, 3)
    info["seconds"] = round(sum(a.get("seconds") or 0.0 for a in attempts), 3)
    info["figures"] = fig_names
    info["metrics"] = metric_cols
    info["plotted"] = [prepared.column] if prepared.column in table.columns else []
    info.pop("selection", None)
    if selection is not None:
        info["selection"] = {"point": selection.point, "run_id": selection.run_id, "value": selection.value, "column": selection.column}
    write_info()
    write_sweep_page(sweep_dir)
    return StudyResult(sweep_dir, sid, status, counts, table, units, kind == "resumed", selection, importances, fig_names, unchanged)


def _warm_cache(prepared: PreparedStudy, cache_dir: Path, force: bool) -> None:
    """Compute once, into the cache, the stages no parameter reaches (their key is the same at both corners of the
    box: the emulation example's codesign), so that every trial reads them instead of computing them again.

    A trial is a sweep point, which writes no cache entry; without this, each trial would repeat its upstream
    stages. Nothing is computed when the entries exist (or no stage is upstream of a searched value)."""
    from pnsa_cli.pipeline.runner import evaluate_spec

    d = prepared.definition
    registry = graph.resolve_registry(d.registry)
    corners = [load.point_data(d.base, Path(d.spec_dir), {p.path: _value(p, getattr(p, end)) for p in d.params}) for end in ("low", "high")]
    low, high = (expected_keys(c, registry) for c in corners)
    fixed = frozenset(n for n, k in low.items() if high.get(n) == k)
    cache = store.Cache(cache_dir)
    missing = {n for n in fixed if force or not cache.has(n, low[n])}
    if not missing:
        return
    spec = load.validate(corners[0], registry).model_copy(update={"stages": sorted(fixed)})  # those stages only (what they need is fixed too)
    evaluate_spec(spec, stages=registry, cache_dir=cache_dir, force=force, save=frozenset(missing))


def _starting_design(d: StudyDefinition) -> dict[str, int | float] | None:
    """The spec's own values of the parameters, when every one is a number inside its range (else None)."""
    start = {}
    for p in d.params:
        v: Any = d.base
        for part in p.path.split("."):
            v = v.get(part) if isinstance(v, dict) else None
        if isinstance(v, bool) or not isinstance(v, int | float) or not p.low <= v <= p.high:
            return None
        start[p.path] = _value(p, float(v))
    return start


def _count(counts: StudyCounts, r: PointResult) -> None:
    if r.status == "complete":
        counts.done += 1
        counts.infeasible += r.verdict == "infeasible"
    else:
        counts.failed += 1


def objective_value(r: PointResult, column: str) -> float:
    """The objective of a trial's result (NaN when its run did not write it)."""
    for stage, metric, value, _ in r.metrics:
        if f"{stage}.{metric}" == column:
            return float(value)
    return math.nan


def _best_value(results: dict[int, tuple[PointResult, dict[str, Any]]], prepared: PreparedStudy) -> float | None:
    """The best objective among the completed trials that are not infeasible (what --best will pick), or None."""
    values = [objective_value(r, prepared.column) for r, _ in results.values() if r.status == "complete" and r.verdict != "infeasible"]
    values = [v for v in values if math.isfinite(v)]
    if not values:
        return None
    return min(values) if prepared.definition.direction == "minimize" else max(values)


def _tell(study: Any, number: int, r: PointResult, prepared: PreparedStudy, trial: Any) -> None:
    """Tell Optuna how a trial went: its objective and constraint, or failed (no value to learn from)."""
    from optuna.trial import TrialState

    value = objective_value(r, prepared.column)
    c = violation(r) if r.status == "complete" else 1.0
    trial.set_user_attr("verdict", r.verdict or "")
    trial.set_user_attr("status", r.status)
    trial.set_user_attr(CONSTRAINT_ATTR, c)
    cmaes = prepared.definition.sampler == "cmaes"
    if r.status == "complete" and not cmaes and "verdict" not in trial.constraints:  # CMA-ES warns on constraints it
        trial.set_constraint("verdict", c)  # does not use; a trial killed between this and its tell has it already
    reason = "; ".join(f"{s}.{k}: {m}" for s, k, st, m in r.checks if st == "fail") if r.status == "complete" else (r.error or "")
    if reason:
        trial.set_user_attr("reason", reason[:2000])
    if r.status != "complete" or not math.isfinite(value) or (cmaes and c > 0):
        study.tell(number, state=TrialState.FAIL)  # CMA-ES has no constraints function: it samples again instead
    else:
        study.tell(number, value)


def _run_best(prepared: PreparedStudy, selection: Selection, results: dict[int, tuple[PointResult, dict[str, Any]]], out: Path,
              cache_dir: Path | None, force: bool, sid: str) -> Selection:
    """The best trial run once more as an ordinary run with figures (its folder, report, `pnsa show`); its row then
    names the run. Should it fail all the same, the selection stays and says why."""
    d = prepared.definition
    n = int(selection.point)
    r, params = results[n]
    data = load.point_data(d.base, Path(d.spec_dir), params)
    task = PointTask(index=n, data=data, out=str(out), name=f"{d.name}-best", spec_source=d.spec_source,
                     cache_dir=str(cache_dir) if cache_dir else None, force=force, figures=True, run_folder=True, registry=d.registry,
                     overrides=(*d.overrides, *(override_item(k, v) for k, v in params.items())), sweep_id=sid, kind="run")  # fmt: skip
    got = run_point(task)
    if got.status != "complete":
        return dataclasses.replace(selection, run_error=got.error or "the run failed")
    results[n] = (dataclasses.replace(r, run_id=got.run_id, run_dir=got.run_dir), params)
    return dataclasses.replace(selection, run_id=got.run_id, row={**selection.row, "run_id": got.run_id})


def param_importances(study: Any, prepared: PreparedStudy) -> dict[str, Any]:
    """Optuna's parameter importances over the completed trials that are not infeasible, by PED-ANOVA
    (Optuna's own, numpy and scipy only; fANOVA would need scikit-learn, which pnsa does not depend on)."""
    import optuna
    from optuna.importance import PedAnovaImportanceEvaluator
    from optuna.trial import TrialState

    usable = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
              if t.user_attrs.get(CONSTRAINT_ATTR, 1.0) <= 0 and all(p in t.params for p in prepared.definition.paths)]  # fmt: skip
    out: dict[str, Any] = {"evaluator": "PedAnovaImportanceEvaluator", "trials": len(usable), "importances": {}}
    if len(prepared.definition.params) < 2:
        out["note"] = "one parameter: nothing to compare"
        return out
    if len(usable) < STUDY_IMPORTANCE_MIN_TRIALS:
        out["note"] = f"{len(usable)} feasible trials, fewer than the {STUDY_IMPORTANCE_MIN_TRIALS} an importance needs"
        return out
    feasible = optuna.create_study(direction=prepared.definition.direction)
    feasible.add_trials(usable)
    try:
        imp = optuna.importance.get_param_importances(feasible, evaluator=PedAnovaImportanceEvaluator(), params=list(prepared.definition.paths))
    except (ValueError, RuntimeError) as exc:
        out["note"] = f"not computed: {exc}"
        return out
    out["importances"] = {k: float(v) for k, v in imp.items()}
    return out


def _draw(sweep_dir: Path, table: pd.DataFrame, units: dict[str, str], prepared: PreparedStudy, selection: Selection | None,
          importances: dict[str, Any], info: dict[str, Any]) -> list[str]:
    """The study's figures (skipped when what they show has not changed)."""
    from pnsa_cli.sweep.study_figures import study_figures

    best = selection.point if selection is not None else None
    state = hashlib.sha256(json.dumps({"best": best, "importances": importances, "params": info["params"],
                                       "table": store.table_hash(store.Table(table, {c: "" for c in table.columns}))},
                                      sort_keys=True, default=str).encode()).hexdigest()[:16]  # fmt: skip
    names = list(info.get("figures", []))
    if info.get("figures_state") == state and names and all((sweep_dir / "figures" / f"{n}.png").is_file() for n in names):
        return names
    names = []
    for name, make in study_figures(table, units, prepared.definition.params, prepared.column, prepared.definition.direction,
                                    best, importances).items():  # fmt: skip
        fig = make()
        try:
            store.save_figure(fig, sweep_dir / "figures", name)
        finally:
            plt.close(fig)
        names.append(name)
    info["figures_state"] = state
    return names


def read_importances(sweep_dir: Path) -> dict[str, Any]:
    try:
        return store.read_json(sweep_dir / IMPORTANCES)
    except StoreError:
        return {}
