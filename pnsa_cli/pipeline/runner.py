"""The runner: stages in dependency order, the cache, the run folder, progress and the manifest.

A run is assembled in ``<out>/.tmp-<id>-xxxx`` and renamed to ``<out>/<id>`` once it is complete or
has failed (manifest status says which); an interrupted process leaves only the hidden temporary
folder, which is never listed as a run. Cache entries are written the same way, so the cache only
ever holds complete entries.
"""

from __future__ import annotations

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
from pnsa_cli.spec import Spec, resolved_dict
from pnsa_cli.tracking import runs, store
from pnsa_cli.tracking.diff import flatten
from pnsa_cli.tracking.store import Metric, StageOutput


@dataclass
class RunSummary:
    run_dir: Path
    run_id: str
    status: str
    stages: list[dict[str, Any]] = field(default_factory=list)
    explanations: list[tuple[str, str]] = field(default_factory=list)
    error: str | None = None


def default_cache(out: Path) -> Path:
    return out / ".cache"


@contextmanager
def _progress(console: Console | None) -> Iterator[Callable[[str], Callable[[int, int], None]]]:
    """A factory of progress callbacks: factory(description) -> callback(done, total)."""
    if console is None:
        yield lambda description: (lambda done, total: None)
        return
    bar = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    )
    tasks: dict[str, Any] = {}

    def factory(description: str) -> Callable[[int, int], None]:
        def update(done: int, total: int) -> None:
            if description not in tasks:
                tasks[description] = bar.add_task(f"  {description}", total=total)
            bar.update(tasks[description], completed=done, total=total)

        return update

    with bar:
        yield factory


def explain(stage: graph.Stage, inputs: dict[str, Any], hit: bool, force: bool, previous: dict[str, Any] | None) -> str:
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
        shown = ", ".join(f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in changed[:4])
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
) -> RunSummary:
    """Run every stage the spec asks for; return where the run is and how it went."""
    cache = store.Cache(cache_dir or default_cache(out))
    resolved = resolved_dict(spec)
    started = runs.utc_now()
    selected = graph.select(spec)
    previous: list = []  # the last complete run of this spec, read only if a stage must explain a miss
    tmp, run_id = store.reserve_run_dir(out, runs.new_run_id(started, name or spec.name, resolved))
    manifest: dict[str, Any] = {
        "run_id": run_id,
        "spec_name": spec.name,
        "spec_source": spec_source,
        "spec_hash": runs.spec_hash(resolved),
        "status": "running",
        "started": runs.iso(started),
        "ended": None,
        "seconds": None,
        "environment": runs.environment(),
        "stages": {},
        "tables": {},
    }
    summary = RunSummary(tmp, run_id, "running")
    try:
        store.write_text(tmp / "spec.yaml", store.dump_yaml(resolved))
        store.write_json(tmp / "manifest.json", manifest)
    except StoreError:
        store.remove_tree(tmp)
        raise

    outputs: dict[str, StageOutput] = {}
    keys: dict[str, str] = {}
    needed_later = {n for s in selected for n in s.needs}
    t_run = time.perf_counter()
    current = None
    try:
        with _progress(console) as progress:
            overall = progress("pipeline")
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
                if hit:
                    if stage.name in needed_later:
                        outputs[stage.name], _ = cache.load(stage.name, key)
                else:
                    output = stage.run(spec, {n: outputs[n] for n in stage.needs}, progress)
                    _check_tables(stage, output)
                    figures = stage.figures(output, spec)
                    try:
                        cache.save(stage.name, key, output, figures, replace=force)
                    finally:
                        for fig in figures.values():
                            plt.close(fig)
                    outputs[stage.name] = output
                cache.copy_into(stage.name, key, tmp / stage.name, run_id)
                info = store.read_json(tmp / stage.name / "stage.json")
                entry = {
                    "status": "complete",
                    "cache": "hit" if hit else "miss",
                    "key": key,
                    "seconds": round(time.perf_counter() - t0, 4),
                    "explain": why,
                    "inputs": inputs,
                }
                manifest["stages"][stage.name] = entry
                manifest["tables"].update({f"{stage.name}/{t}.parquet": h for t, h in info["table_hashes"].items()})
                summary.stages.append({"stage": stage.name, **entry})
                store.write_json(tmp / "manifest.json", manifest)
                overall(i + 1, len(selected))
            current = None
            _write_run_metrics(tmp, selected, run_id)
            manifest.update(_finish(started, t_run, "complete"))
            store.write_json(tmp / "manifest.json", manifest)
            store.write_text(tmp / "report.html", build.report_html(tmp))
    except BaseException as exc:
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
            final = store.publish_run_dir(tmp, out, run_id)
            exc.add_note(f"run folder (status failed): {final}")
        except (OSError, StoreError):
            pass
        raise
    summary.run_dir, summary.status = store.publish_run_dir(tmp, out, run_id), "complete"
    return summary


def _finish(started, t_run: float, status: str) -> dict[str, Any]:
    return {"status": status, "ended": runs.iso(runs.utc_now()), "seconds": round(time.perf_counter() - t_run, 4)}


def _check_tables(stage: graph.Stage, output: StageOutput) -> None:
    missing = set(stage.tables) - set(output.tables)
    if missing:
        raise StoreError(f"stage {stage.name} did not produce table(s) {', '.join(sorted(missing))}")


def _write_run_metrics(run_dir: Path, selected: list[graph.Stage], run_id: str) -> None:
    rows: list[tuple[str, Metric]] = []
    for stage in selected:
        output, _ = store.load_stage_folder(run_dir / stage.name)
        rows.extend((stage.name, m) for m in output.metrics)
    store.write_metrics(run_dir / "metrics.parquet", rows, run_id)
