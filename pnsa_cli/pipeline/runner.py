"""The runner: stages in dependency order, the cache, the run folder, progress and the manifest.

A run is assembled in ``<out>/.tmp-<id>-xxxx`` and renamed to ``<out>/<id>`` once it is complete or
has failed (manifest status says which); an interrupted process leaves only the hidden temporary
folder, which is never listed as a run. Cache entries are written the same way, so the cache only
ever holds complete entries.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from pnsa_cli.errors import PnsaError, StoreError
from pnsa_cli.pipeline import graph
from pnsa_cli.report import build
from pnsa_cli.results import Metric, StageOutput
from pnsa_cli.spec import Spec, resolved_dict
from pnsa_cli.stages.common import Stage
from pnsa_cli.tracking import runs, store
from pnsa_cli.tracking.diff import file_summary, flatten, is_file_content


@dataclass
class RunSummary:
    run_dir: Path
    run_id: str
    status: str
    stages: list[dict[str, Any]] = field(default_factory=list)
    explanations: list[tuple[str, str]] = field(default_factory=list)
    error: str | None = None
    warnings: list[str] = field(default_factory=list)
    verdict: dict[str, Any] = field(default_factory=dict)


def default_cache(out: Path) -> Path:
    return out / ".cache"


class _Bars:
    """Progress callbacks for the stages, and the bars they drive.

    A callback's total is a budget, not a promise: the calibration's least squares may converge after
    53 of 200 evaluations. `settle` (called when a stage ends) therefore ends every bar still open at
    what it reached, so it shows 100 % and its timer stops; `stop` (a failure or Ctrl-C) freezes the
    open bars and says why they stopped, instead of leaving them looking unfinished or still running.
    """

    def __init__(self, bar: Progress | None):
        self.bar = bar
        self.tasks: dict[str, Any] = {}

    def __call__(self, description: str) -> Callable[[int, int], None]:
        if self.bar is None:
            return lambda done, total: None
        bar = self.bar

        def update(done: int, total: int) -> None:
            if description not in self.tasks:
                self.tasks[description] = bar.add_task(f"  {description}", total=total)
            bar.update(self.tasks[description], completed=done, total=total)

        return update

    def _open(self) -> list[Any]:
        if self.bar is None:
            return []
        by_id = {t.id: t for t in self.bar.tasks}
        return [by_id[i] for i in self.tasks.values() if i in by_id and not by_id[i].finished]

    def settle(self, keep: str = "pipeline") -> None:
        for task in self._open():
            if task.description.strip() != keep:
                done = task.completed if task.completed > 0 else 1  # a bar that never moved still ends full
                self.bar.update(task.id, completed=done, total=done)

    def stop(self, reason: str) -> None:
        for task in self._open():
            self.bar.update(task.id, description=f"{task.description} (stopped: {reason})")
            self.bar.stop_task(task.id)


@contextmanager
def _progress(console: Console | None) -> Iterator[_Bars]:
    """A factory of progress callbacks: factory(description) -> callback(done, total); see _Bars."""
    if console is None:
        yield _Bars(None)
        return
    bar = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    )
    bars = _Bars(bar)
    with bar:
        try:
            yield bars
        except BaseException as exc:
            bars.stop("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed")
            raise


def _shown(path: str, value: Any) -> str:
    """A spec value in an explanation: its repr, or for a file's contents (robot.urdf_xml) its length and hash."""
    return file_summary(value) if is_file_content(path, value) else repr(value)


def explain(stage: Stage, inputs: dict[str, Any], hit: bool, force: bool, previous: dict[str, Any] | None) -> str:
    """Why a stage reruns or is reused, in one line."""
    if force:
        return "reruns: --force"
    if hit:
        return "reused: an identical entry is in the cache"
    if previous is None:
        return "runs: no cache entry and no earlier complete run of this spec to compare with"
    before = previous.get("stages", {}).get(stage.name, {}).get("inputs")
    if before is None:
        return "runs: the earlier run of this spec did not run this stage"
    reasons = []
    if before.get("code") != inputs["code"]:
        reasons.append("its code changed")
    old, new = flatten(before.get("reads", {})), flatten(inputs["reads"])
    changed = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if changed:
        shown = ", ".join(f"{k}: {_shown(k, old.get(k))} -> {_shown(k, new.get(k))}" for k in changed[:4])
        more = f" and {len(changed) - 4} more" if len(changed) > 4 else ""
        reasons.append(f"spec values changed ({shown}{more})")
    ups = [n for n in inputs["upstream"] if before.get("upstream", {}).get(n) != inputs["upstream"][n]]
    if ups:
        reasons.append(f"upstream stage(s) changed: {', '.join(ups)}")
    if not reasons:
        reasons.append("the earlier entry is no longer in the cache")
    return "runs: " + "; ".join(reasons)


def run_spec(
    spec: Spec,
    out: Path,
    *,
    cache_dir: Path | None = None,
    force: bool = False,
    name: str | None = None,
    console: Console | None = None,
    spec_source: str = "",
    stages: graph.Registry = graph.STAGES,
    figures: bool = True,
    kind: str = "run",
    overrides: list[str] | tuple[str, ...] = (),
    sweep: dict[str, Any] | None = None,
) -> RunSummary:
    """Run every stage the spec asks for; return where the run is and how it went.

    stages  -- the registry to select from (tests pass doubles here instead of patching globals)
    figures -- draw each stage's figures (or copy them from the cache); without, the run's report
               says so and `pnsa report RUN` draws them later from the stored tables
    kind    -- "run", or "sweep-point" for a point of a sweep (`pnsa runs` hides those by default)
    overrides -- the `--set path=value` items (or a sweep point's values) that made this spec from its
               file, recorded in the manifest and shown to the stages' warnings
    sweep   -- for a sweep point, {"id": sweep id, "point": index}: lets a rerun of the sweep reuse
               the point and `pnsa gc` keep the points of a sweep still in progress
    """
    cache = store.Cache(cache_dir or default_cache(out))
    resolved = resolved_dict(spec)
    started = runs.utc_now()
    selected = graph.select(spec, stages)
    warnings = graph.warnings(spec, list(overrides), stages)
    previous: list = []  # the last complete run of this spec, read only if a stage must explain a miss
    environment = runs.environment()  # before the folder exists: it asks git, which can take a while
    tmp, run_id = store.reserve_run_dir(out, runs.new_run_id(started, name or spec.name, resolved))
    manifest: dict[str, Any] = {
        "run_id": run_id,
        "spec_name": spec.name,
        "spec_source": spec_source,
        "spec_hash": runs.spec_hash(resolved),
        "status": "running",
        "kind": kind,
        "figures": figures,
        "overrides": list(overrides),
        "warnings": warnings,
        "sweep": sweep,
        # who builds the run: `pnsa gc` never removes a .tmp-* folder whose process is alive
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": runs.iso(started),
        "ended": None,
        "seconds": None,
        "environment": environment,
        "stages": {},
        "tables": {},
    }
    summary = RunSummary(tmp, run_id, "running", warnings=warnings)
    t_run = time.perf_counter()
    current = None
    try:
        store.write_text(tmp / "spec.yaml", store.dump_yaml(resolved))
        store.write_json(tmp / "manifest.json", manifest)
    except StoreError:
        store.remove_tree(tmp)  # a disk problem before any work: nothing is left that looks like a run
        raise
    except BaseException as exc:  # interrupted while setting up: a failed run, as in a stage
        _publish_failed(tmp, out, run_id, manifest, exc, current, started, t_run)
        raise

    outputs: dict[str, StageOutput] = {}
    checks: dict[str, list[dict[str, Any]]] = {}
    keys: dict[str, str] = {}
    needed_later = {n for s in selected for n in s.needs}
    try:
        with _progress(console) as progress:
            overall = progress("pipeline")
            overall(0, len(selected))  # shown from the start, so its timer covers the whole run
            for i, stage in enumerate(selected):
                current = stage.name
                inputs = graph.key_inputs(stage, spec, keys)
                key = graph.cache_key(inputs)
                keys[stage.name] = key
                hit = cache.has(stage.name, key) and not force
                if not hit and not force and not previous:
                    previous.append(runs.previous_run(out, spec.name))
                earlier = previous[0] if previous else None
                why = explain(stage, inputs, hit, force, earlier[1] if earlier else None)
                summary.explanations.append((stage.name, why))
                t0 = time.perf_counter()
                output = None
                if hit:
                    if stage.name in needed_later:
                        output, _ = cache.load(stage.name, key)
                else:
                    output = graph.run_stage(stage, spec, outputs, progress)
                    _check_tables(stage, output)
                    cache.save(stage.name, key, output, replace=force)
                if stage.name in needed_later:
                    outputs[stage.name] = output
                cache.copy_into(stage.name, key, tmp / stage.name, run_id)
                t_numerics = time.perf_counter() - t0
                drawn = None
                if figures:
                    drawn = _stage_figures(stage, key, cache, output, force, tmp / stage.name)
                info = store.read_json(tmp / stage.name / "stage.json")
                entry = {
                    "status": "complete",
                    "cache": "hit" if hit else "miss",
                    "key": key,
                    "seconds": round(time.perf_counter() - t0, 4),
                    "numerics_seconds": round(t_numerics, 4),
                    "figures": drawn,
                    "explain": why,
                    "inputs": inputs,
                }
                manifest["stages"][stage.name] = entry
                manifest["tables"].update({f"{stage.name}/{t}.parquet": h for t, h in info["table_hashes"].items()})
                checks[stage.name] = info.get("checks", [])
                manifest["verdict"] = verdict(checks)
                summary.stages.append({"stage": stage.name, **entry})
                store.write_json(tmp / "manifest.json", manifest)
                progress.settle()
                overall(i + 1, len(selected))
            current = None
            _write_run_metrics(tmp, selected, run_id)
            manifest["verdict"] = verdict(checks)
            manifest.update(_finish(started, t_run, "complete"))
            store.write_json(tmp / "manifest.json", manifest)
            store.write_text(tmp / "report.html", build.report_html(tmp, key_metrics={s.name: s.key_metrics for s in selected}))
    except BaseException as exc:
        done = [s for s in selected if manifest["stages"].get(s.name, {}).get("status") == "complete"]
        try:  # what the stages that finished found stays with the failed run (a failed sweep point keeps it)
            _write_run_metrics(tmp, done, run_id)
        except (OSError, StoreError):
            pass
        manifest["verdict"] = {**verdict(checks), "partial": True}
        _publish_failed(tmp, out, run_id, manifest, exc, current, started, t_run)
        raise
    summary.run_dir, summary.status = store.publish_run_dir(tmp, out, run_id), "complete"
    summary.verdict = manifest["verdict"]
    return summary


@dataclass
class Evaluation:
    """A spec's stages computed in memory (`evaluate_spec`): what a sweep point's row needs, nothing stored.

    keys        -- stage -> cache key (the same keys a run of this spec would have)
    stage_cache -- stage -> "hit" | "miss" for the stages that completed
    metrics     -- (stage, metric, value, unit); checks -- (stage, check, status, message)
    check_values -- (stage, check, value, limit) of the same checks (NaN where a check has no number)
    stage_seconds -- stage -> seconds in the stage function (or reading its cache entry)
    current     -- the stage running (after a failure: the stage that failed), None once all completed
    """

    keys: dict[str, str] = field(default_factory=dict)
    stage_cache: dict[str, str] = field(default_factory=dict)
    metrics: list[tuple[str, str, float, str]] = field(default_factory=list)
    checks: list[tuple[str, str, str, str]] = field(default_factory=list)
    check_values: list[tuple[str, str, float, float]] = field(default_factory=list)
    stage_seconds: dict[str, float] = field(default_factory=dict)
    current: str | None = None

    def verdict(self) -> dict[str, Any] | None:
        """The design's verdict over the checks of the stages that completed; None without any check."""
        if not self.checks:
            return None
        by_stage: dict[str, list[dict[str, Any]]] = {}
        for stage, name, status, _ in self.checks:
            by_stage.setdefault(stage, []).append({"name": name, "status": status})
        return verdict(by_stage)


def _no_progress(_description: str) -> Callable[[int, int], None]:
    return lambda done, total: None


def evaluate_spec(
    spec: Spec,
    *,
    stages: graph.Registry = graph.STAGES,
    cache_dir: Path | None = None,
    force: bool = False,
    record: Evaluation | None = None,
    save: frozenset[str] = frozenset(),
) -> Evaluation:
    """Every stage the spec asks for, computed in memory: no run folder and nothing written to the cache
    (but the entries of the stages named in `save`, when they were computed).

    This is a sweep point that keeps only its row of the sweep table (`pnsa sweep` without --runs): its
    metrics, checks and verdict, with the stage keys a run would have. A stage whose entry is already in
    the cache (cache_dir, from an earlier run or a sweep with --runs) is read from there instead, unless
    force. An upstream stage's output is held only until the stages that need it have run.
    Raises what a stage raises; `record`, filled as the stages complete, then says how far it got.
    """
    ev = record if record is not None else Evaluation()
    cache = store.Cache(cache_dir) if cache_dir is not None and (cache_dir.is_dir() or save) else None
    selected = graph.select(spec, stages)
    last_use = {n: i for i, s in enumerate(selected) for n in s.needs}
    outputs: dict[str, StageOutput] = {}
    for i, stage in enumerate(selected):
        ev.current = stage.name
        key = graph.cache_key(graph.key_inputs(stage, spec, ev.keys))
        ev.keys[stage.name] = key
        t0 = time.perf_counter()
        hit = cache is not None and not force and cache.has(stage.name, key)
        if hit and stage.name not in last_use:
            metrics, checks = cache.load_judgement(stage.name, key)
        else:
            if hit:
                output, _ = cache.load(stage.name, key)
            else:
                output = graph.run_stage(stage, spec, outputs, _no_progress)
                _check_tables(stage, output)
                if cache is not None and stage.name in save:
                    cache.save(stage.name, key, output)
            metrics, checks = output.metrics, output.checks
            if stage.name in last_use:
                outputs[stage.name] = output
        ev.stage_seconds[stage.name] = time.perf_counter() - t0
        ev.stage_cache[stage.name] = "hit" if hit else "miss"
        ev.metrics.extend((stage.name, m.name, float(m.value), m.unit) for m in metrics)
        ev.checks.extend((stage.name, c.name, c.status, c.message) for c in checks)
        ev.check_values.extend((stage.name, c.name, float(c.value), float(c.limit)) for c in checks)
        for n in [n for n, last in last_use.items() if last == i]:
            outputs.pop(n, None)  # no later stage needs it
    ev.current = None
    return ev


ERROR_FILE = "error.txt"  # the traceback of a bug, in the failed run's folder


def _publish_failed(tmp: Path, out: Path, run_id: str, manifest: dict[str, Any], exc: BaseException, current: str | None,
                    started, t_run: float) -> None:
    """Record the error in the manifest and publish the run folder with status failed (best effort)."""
    manifest.update(_finish(started, t_run, "failed"))
    manifest["error"] = {
        "stage": current,
        "type": type(exc).__name__,
        "message": str(exc) or type(exc).__name__,
        **({} if isinstance(exc, PnsaError) else {"traceback": traceback.format_exc(limit=20)}),
    }
    if current is not None:
        manifest["stages"][current] = {"status": "failed", "error": manifest["error"]["message"]}
    try:
        store.write_json(tmp / "manifest.json", manifest)
        if not isinstance(exc, PnsaError):  # a bug: its traceback stays in the run folder, for the report a user files
            store.write_text(tmp / ERROR_FILE, manifest["error"]["traceback"])
        final = store.publish_run_dir(tmp, out, run_id)
        if not isinstance(exc, PnsaError):
            exc.pnsa_traceback = final / ERROR_FILE  # type: ignore[attr-defined]  # the CLI names it in its one line
        exc.add_note(f"run folder (status failed): {final}")
    except (OSError, StoreError):
        pass


def verdict(checks: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The design's verdict from every stage's checks: feasible if all pass, warnings if some warn and
    none fails, infeasible if any fails; with the `stage.check` names that failed and warned."""
    failed = [f"{stage}.{c['name']}" for stage, cs in checks.items() for c in cs if c["status"] == "fail"]
    warned = [f"{stage}.{c['name']}" for stage, cs in checks.items() for c in cs if c["status"] == "warn"]
    status = "infeasible" if failed else "warnings" if warned else "feasible"
    return {"status": status, "failed": failed, "warned": warned, "checks": sum(len(cs) for cs in checks.values())}


def _stage_figures(stage: Stage, key: str, cache: store.Cache, output: StageOutput | None, force: bool, target: Path) -> str:
    """The stage's figures into its run folder: copied from the cache, or drawn and cached; 'hit' or 'drawn'."""
    fkey = graph.figure_key(stage, key)
    if cache.has_figures(stage.name, key, fkey) and not force:
        cache.copy_figures_into(stage.name, key, fkey, target)
        return "hit"
    if output is None:
        output, _ = cache.load(stage.name, key)
    drawn = graph.draw_figures(stage, output)
    try:
        cache.save_figures(stage.name, key, fkey, drawn, replace=force)
    finally:
        for fig in drawn.values():
            plt.close(fig)
    cache.copy_figures_into(stage.name, key, fkey, target)
    return "drawn"


def draw_run_figures(run_dir: Path, stages: graph.Registry = graph.STAGES) -> list[str]:
    """Draw every stage's figures of a stored run from its tables (`pnsa report RUN`); rebuild its report.

    Returns the names of the stages whose figures were drawn.
    """
    manifest = runs.load_manifest(run_dir)
    table = graph.by_name(stages)
    done = []
    for name, entry in manifest.get("stages", {}).items():
        folder = run_dir / name
        if entry.get("status") != "complete" or name not in table or not (folder / "stage.json").is_file():
            continue
        output, _ = store.load_stage_folder(folder)
        drawn = graph.draw_figures(table[name], output)
        try:
            names = store.save_figures(folder / store.FIGURES_DIR, drawn)
        finally:
            for fig in drawn.values():
                plt.close(fig)
        store.set_stage_figures(folder, names)
        entry["figures"] = "drawn later"
        done.append(name)
    manifest["figures"] = True
    store.write_json(run_dir / "manifest.json", manifest)
    store.write_text(run_dir / "report.html", build.report_html(run_dir, key_metrics={n: s.key_metrics for n, s in table.items()}))
    return done


def _finish(started, t_run: float, status: str) -> dict[str, Any]:
    return {"status": status, "ended": runs.iso(runs.utc_now()), "seconds": round(time.perf_counter() - t_run, 4)}


def _check_tables(stage: Stage, output: StageOutput) -> None:
    missing = set(stage.tables) - set(output.tables)
    if missing:
        raise StoreError(f"stage {stage.name} did not produce table(s) {', '.join(sorted(missing))}")


def _write_run_metrics(run_dir: Path, selected: list[Stage], run_id: str) -> None:
    rows: list[tuple[str, Metric]] = []
    for stage in selected:
        output, _ = store.load_stage_folder(run_dir / stage.name)
        rows.extend((stage.name, m) for m in output.metrics)
    store.write_metrics(run_dir / "metrics.parquet", rows, run_id)
