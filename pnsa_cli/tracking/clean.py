"""Clean-up of a runs folder: which runs, sweeps and cache entries `pnsa rm` and `pnsa gc` remove.

Everything is planned first (what goes, why, how many bytes), so `--dry-run` shows exactly what a
real call does; `carry_out` then removes through the store, which renames each folder to a hidden
``.trash-*`` before deleting it, so nothing half-removed ever looks like a run or a cache entry.

The rules, in the order they protect things:
- A run being built (a ``.tmp-*`` folder whose process is alive, or whose process cannot be checked
  from here) is never touched, nor are the points of a sweep still in progress.
- While any run is in progress no cache entry is removed: it may be about to use one.
- A sweep and its points go together (`gc --keep-last/--older-than`, `rm SWEEP`). Removing single
  points (`rm POINT`) keeps the sweep and marks those points ``removed`` in its sweep.parquet (their
  metrics stay there as the record); rerunning the sweep computes them again.
- Cache entries go only when no remaining run (published or in progress) refers to them: `rm` removes
  those the removed runs used, `gc` every unreferenced one, and figures drawn by an older figure
  module (a run copies its figures, so only future runs could use them, and they draw anew).
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.tracking import runs, store

IDLE_S = 3600.0  # a .tmp-* folder that records no process and has not changed for an hour is abandoned


@dataclass
class Item:
    """One thing to remove."""

    kind: str  # run | point | sweep | abandoned | cache | figures | leftover
    path: Path
    label: str
    why: str
    bytes: int = 0
    root: Path | None = None  # the folder it must lie inside (--out or --cache)


@dataclass
class Plan:
    items: list[Item] = field(default_factory=list)
    sweep_updates: dict[Path, list[str]] = field(default_factory=dict)  # sweep kept -> ids of its points removed
    kept: list[str] = field(default_factory=list)  # what was protected, and why (one line each)

    @property
    def bytes(self) -> int:
        return sum(i.bytes for i in self.items)

    def of(self, *kinds: str) -> list[Item]:
        return [i for i in self.items if i.kind in kinds]


@dataclass
class Folder:
    """What a runs folder holds, read once."""

    out: Path
    cache: store.Cache
    runs: list[tuple[Path, dict[str, Any]]]
    building: list[tuple[Path, dict[str, Any] | None, bool | None, float]]  # tmp folder, manifest, alive, idle seconds
    sweeps: list[tuple[Path, dict[str, Any]]]
    sweep_points: dict[Path, set[str]]  # sweep folder -> run ids its table names

    def running(self) -> list[tuple[Path, dict[str, Any] | None, bool | None, float]]:
        return [b for b in self.building if not is_abandoned(b)]

    def sweep_in_progress(self, info: dict[str, Any], sweep_dir: Path) -> bool:
        if info.get("status") != "running":
            return False
        alive = runs.process_alive(info.get("pid"), info.get("host"), (info.get("attempts") or [{}])[-1].get("started"))
        if alive is None:  # made before sweeps recorded their process, or on another host
            return time.time() - store.newest_mtime(sweep_dir) < IDLE_S
        return alive


def is_abandoned(building: tuple[Path, dict[str, Any] | None, bool | None, float]) -> bool:
    _, manifest, alive, idle = building
    if alive is not None:
        return not alive
    records_process = manifest is not None and "pid" in manifest
    return not records_process and idle > IDLE_S  # no process to ask: judged by whether it still changes


def read_folder(out: Path, cache_dir: Path | None = None) -> Folder:
    building = []
    for tmp in store.list_tmp_run_dirs(out):
        manifest = None
        if (tmp / "manifest.json").is_file():
            try:
                manifest = store.read_json(tmp / "manifest.json")
            except StoreError:
                manifest = None
        alive = runs.process_alive(manifest.get("pid"), manifest.get("host"), manifest.get("started")) if manifest else None
        building.append((tmp, manifest, alive, time.time() - store.newest_mtime(tmp)))
    sweeps = runs.all_sweeps(out)
    points = {d: sweep_table_run_ids(d) for d, _ in sweeps}
    return Folder(out, store.Cache(cache_dir or out / ".cache"), runs.all_runs(out), building, sweeps, points)


def sweep_table_run_ids(sweep_dir: Path) -> set[str]:
    path = sweep_dir / runs.SWEEP_TABLE
    if not path.is_file():
        return set()
    try:
        frame = store.read_table(path).frame
    except StoreError:
        return set()
    if "run_id" not in frame.columns:
        return set()
    return {str(r) for r in frame["run_id"] if isinstance(r, str) and r}


def _sweep_of(manifest: dict[str, Any]) -> str | None:
    sweep = manifest.get("sweep")
    return sweep.get("id") if isinstance(sweep, dict) else None


def points_of(folder: Folder, sweep_dir: Path) -> list[tuple[Path, dict[str, Any]]]:
    """The point runs of a sweep: those its table names and those that name it (unflushed, superseded)."""
    named = folder.sweep_points.get(sweep_dir, set())
    return [(d, m) for d, m in folder.runs if runs.is_point(m) and (d.name in named or _sweep_of(m) == sweep_dir.name)]


def _run_item(kind: str, d: Path, why: str, out: Path) -> Item:
    return Item(kind, d, d.name, why, store.tree_size(d), out)


# ----------------------------------------------------------------------------------------------
# What a RUN argument of `pnsa rm` means


def resolve_target(ref: str, out: Path) -> tuple[str, Path]:
    """("run", folder) or ("sweep", folder) from a run reference or a sweep id, prefix or path."""
    path = Path(ref)
    if (path / runs.SWEEP_FILE).is_file() and not (path / "manifest.json").is_file():
        return "sweep", path
    sweeps = [d for d, _ in runs.all_sweeps(out)]
    exact = [d for d in sweeps if d.name == ref]
    if exact:
        return "sweep", exact[0]
    try:
        return "run", runs.resolve(ref, out)
    except SpecError:
        raise
    except StoreError as exc:
        prefixed = [d for d in sweeps if d.name.startswith(ref)] if not re.fullmatch(r"latest(~\d+)?", ref) else []
        if len(prefixed) == 1:
            return "sweep", prefixed[0]
        if len(prefixed) > 1:
            shown = ", ".join(d.name for d in prefixed[:5]) + (f" and {len(prefixed) - 5} more" if len(prefixed) > 5 else "")
            raise SpecError([(ref, f"ambiguous, matches {len(prefixed)} sweeps: {shown} (give more of the id)")]) from None
        if "no such run" in str(exc):
            raise StoreError(f"{ref}: no such run or sweep in {out} (give a path, an id, a unique prefix, latest or latest~N)") from None
        raise


# ----------------------------------------------------------------------------------------------
# Plans


def plan_rm(out: Path, refs: list[str], cache_dir: Path | None = None) -> Plan:
    """Remove the named runs and sweeps (a sweep with its points), then the cache entries only they used."""
    folder = read_folder(out, cache_dir)
    plan = Plan()
    gone_runs: dict[Path, Item] = {}
    gone_sweeps: set[Path] = set()
    for ref in refs:
        tmp = Path(ref)
        if tmp.name.startswith(".tmp-") and tmp.is_dir():
            building = next((b for b in folder.building if b[0].resolve() == tmp.resolve()), None)
            if building is not None and not is_abandoned(building):
                raise StoreError(f"{ref}: still running{_pid_text(building[1])}; it is never removed while it runs")
            if building is not None:
                plan.items.append(Item("abandoned", building[0], building[0].name, "named; its process is gone", store.tree_size(building[0]), out))
                continue
        kind, path = resolve_target(ref, out)
        if kind == "sweep":
            if path in gone_sweeps:
                continue
            info = next((i for d, i in folder.sweeps if d == path), {})
            if folder.sweep_in_progress(info, path):
                raise StoreError(f"{ref}: sweep {path.name} is still running{_pid_text(info)}; it is never removed while it runs")
            gone_sweeps.add(path)
            plan.items.append(Item("sweep", path, path.name, "named", store.tree_size(path), out))
            for d, _ in points_of(folder, path):
                gone_runs.setdefault(d, _run_item("point", d, f"a point of sweep {path.name}", out))
        else:
            gone_runs.setdefault(path, _run_item("point" if runs.is_point(runs.load_manifest(path)) else "run", path, "named", out))
    plan.items.extend(gone_runs.values())
    _sweep_updates(folder, plan, set(gone_runs), gone_sweeps)
    removed = set(gone_runs) | {i.path for i in plan.of("abandoned")}
    used_by_removed = {k for d, m in folder.runs if d in gone_runs for k in _keys(m)}
    used_by_removed |= {k for b in folder.building if b[0] in removed and b[1] for k in _keys(b[1])}
    _cache_items(folder, plan, removed, only=used_by_removed)
    return plan


def plan_gc(
    out: Path,
    keep_last: int | None = None,
    older_than: float | None = None,
    cache_dir: Path | None = None,
    figure_key: Callable[[str, str], str | None] | None = None,
    now: datetime | None = None,
    age_label: str | None = None,
) -> Plan:
    """What `pnsa gc` removes.

    Always: abandoned .tmp-* run folders, sweep points no sweep refers to any more (their sweep was
    removed, or a rerun superseded them), leftovers of killed removals, unreferenced cache entries
    and stale figures. With --keep-last N and/or --older-than AGE also runs and sweeps: those older
    than AGE and not among the N latest (runs as `latest`..`latest~N-1` count them, sweeps as
    `pnsa sweeps` lists them); a sweep goes with its points.
    figure_key(stage, key) -> the current figure key of an entry (None: unknown stage, keep its figures).
    age_label: --older-than as the user wrote it, for the reasons printed.
    """
    if keep_last is not None and keep_last < 0:
        raise SpecError([("--keep-last", f"must be >= 0 (got {keep_last})")])
    folder = read_folder(out, cache_dir)
    now = now or runs.utc_now()
    plan = Plan()
    cutoff = now.timestamp() - older_than if older_than is not None else None
    selective = keep_last is not None or cutoff is not None

    def expired(started: datetime | None, rank: int, what: str) -> str | None:
        """Why a run or sweep goes (None: it stays); rank 0 is the latest."""
        if not selective:
            return None
        if keep_last is not None and rank < keep_last:
            return None
        if cutoff is not None and (started is None or started.timestamp() >= cutoff):
            return None
        reasons = []
        if cutoff is not None:
            reasons.append(f"older than {age_label or _age_text(older_than)}")
        if keep_last is not None:
            reasons.append(f"not among the {keep_last} latest {what}")
        return ", ".join(reasons)

    for b in folder.building:
        tmp, manifest, alive, idle = b
        if is_abandoned(b):
            why = "its process is gone" if alive is False else f"records no process and unchanged for {_age_text(idle)}"
            plan.items.append(Item("abandoned", tmp, tmp.name, why, store.tree_size(tmp), out))
        else:
            plan.kept.append(f"{tmp.name}: in progress{_pid_text(manifest)}, kept")

    gone_runs: dict[Path, Item] = {}
    gone_sweeps: set[Path] = set()
    listed = [(d, m) for d, m in folder.runs if not runs.is_point(m)]
    for rank, (d, m) in enumerate(reversed(listed)):
        why = expired(runs.started_at(m), rank, "runs")
        if why:
            gone_runs[d] = _run_item("run", d, why, out)
    for rank, (d, info) in enumerate(reversed(folder.sweeps)):
        if folder.sweep_in_progress(info, d):
            plan.kept.append(f"sweep {d.name}: in progress{_pid_text(info)}, kept with its points")
            continue
        why = expired(runs.started_at(info), rank, "sweeps")
        if why:
            gone_sweeps.add(d)
            plan.items.append(Item("sweep", d, d.name, why, store.tree_size(d), out))
            for p, _ in points_of(folder, d):
                gone_runs.setdefault(p, _run_item("point", p, f"a point of sweep {d.name}", out))

    # points nothing refers to: their sweep is gone, or a rerun of it made newer runs of the same points
    sweeps_by_id = {d.name: (d, info) for d, info in folder.sweeps}
    named = set().union(*folder.sweep_points.values()) if folder.sweep_points else set()
    any_sweep_running = any(folder.sweep_in_progress(i, d) for d, i in folder.sweeps)
    for d, m in folder.runs:
        if not runs.is_point(m) or d in gone_runs or d.name in named:
            continue
        sid = _sweep_of(m)
        if sid is None:
            if not any_sweep_running:  # an older point that names no sweep: orphaned unless a sweep may still list it
                gone_runs[d] = _run_item("point", d, "a sweep point no sweep refers to", out)
            continue
        if sid not in sweeps_by_id:
            gone_runs[d] = _run_item("point", d, f"a point of sweep {sid}, which is gone", out)
        else:
            sweep_dir, info = sweeps_by_id[sid]
            if info.get("status") in ("complete", "failed") and not folder.sweep_in_progress(info, sweep_dir):
                gone_runs[d] = _run_item("point", d, f"superseded by a newer run of the same point of sweep {sid}", out)
    plan.items.extend(gone_runs.values())
    _sweep_updates(folder, plan, set(gone_runs), gone_sweeps)

    for root, depth in ((out, 1), (runs.sweeps_root(out), 1), (folder.cache.root, 2)):
        for d in store.leftover_dirs(root, depth):
            plan.items.append(Item("leftover", d, d.name, "left by an interrupted removal", store.tree_size(d), root))
    removed = set(gone_runs) | {i.path for i in plan.of("abandoned")}
    _cache_items(folder, plan, removed, only=None, figure_key=figure_key)
    return plan


def _keys(manifest: dict[str, Any]) -> set[tuple[str, str]]:
    return {(name, s["key"]) for name, s in manifest.get("stages", {}).items() if isinstance(s, dict) and s.get("key")}


def _cache_items(folder: Folder, plan: Plan, removed: set[Path], only: set[tuple[str, str]] | None,
                 figure_key: Callable[[str, str], str | None] | None = None) -> None:
    """Cache entries no remaining run refers to (only those in `only`, when given) and stale figures."""
    running = [b for b in folder.running() if b[0] not in removed]
    if running:
        plan.kept.append(f"cache: every entry kept while {len(running)} run(s) are in progress (they may be about to use one)")
        return
    kept = {k for d, m in folder.runs if d not in removed for k in _keys(m)}
    kept |= {k for b in folder.building if b[0] not in removed and b[1] for k in _keys(b[1])}
    for stage, key, path in folder.cache.entries():
        if (stage, key) in kept:
            if figure_key is not None:
                current = figure_key(stage, key)
                for fkey, fpath in folder.cache.figure_dirs(stage, key):
                    if current is not None and fkey != current:
                        plan.items.append(Item("figures", fpath, f"{stage}/{key}/{fpath.name}", "drawn by an older figure module",
                                               store.tree_size(fpath), folder.cache.root))
            continue
        if only is not None and (stage, key) not in only:
            continue
        plan.items.append(Item("cache", path, f"{stage}/{key}", "no remaining run refers to it", store.tree_size(path), folder.cache.root))
    if only is None:
        for stage_dir in (p for p in (folder.cache.root.iterdir() if folder.cache.root.is_dir() else []) if p.is_dir() and not p.name.startswith(".")):
            for tmp in (p for p in stage_dir.iterdir() if p.is_dir() and p.name.startswith(".tmp-")):
                idle = time.time() - store.newest_mtime(tmp)
                if idle > IDLE_S:  # a cache entry is written in seconds: an hour-old one was abandoned
                    plan.items.append(Item("leftover", tmp, f"{stage_dir.name}/{tmp.name}", "an abandoned cache write",
                                           store.tree_size(tmp), folder.cache.root))


def _sweep_updates(folder: Folder, plan: Plan, gone_runs: set[Path], gone_sweeps: set[Path]) -> None:
    for d, _ in folder.sweeps:
        if d in gone_sweeps:
            continue
        ids = sorted(r.name for r in gone_runs if r.name in folder.sweep_points.get(d, set()))
        if ids:
            plan.sweep_updates[d] = ids


def _pid_text(manifest: dict[str, Any] | None) -> str:
    if not manifest or "pid" not in manifest:
        return ""
    return f" (pid {manifest['pid']} on {manifest.get('host', '?')})"


def _age_text(seconds: float | None) -> str:
    if seconds is None:
        return ""
    for unit, n in (("w", 7 * 86400), ("d", 86400), ("h", 3600), ("m", 60)):
        if seconds >= n:
            value = seconds / n
            return f"{value:.0f}{unit}" if abs(value - round(value)) < 0.05 else f"{value:.1f}{unit}"
    return f"{seconds:.0f}s"


# ----------------------------------------------------------------------------------------------
# Carrying a plan out


def carry_out(plan: Plan) -> list[str]:
    """Remove everything the plan lists (runs first, then sweeps' tables, then the cache); return notes
    on sweeps that lost points. A folder already gone is skipped (another gc got there first)."""
    order = {"abandoned": 0, "point": 1, "run": 1, "sweep": 2, "leftover": 3, "cache": 4, "figures": 5}
    for item in sorted(plan.items, key=lambda i: order[i.kind]):
        if item.path.exists():
            store.remove_dir(item.path, item.root or item.path.parent)
    notes = []
    for sweep_dir, ids in plan.sweep_updates.items():
        notes.append(mark_points_removed(sweep_dir, ids))
    return notes


def mark_points_removed(sweep_dir: Path, run_ids: list[str]) -> str:
    """Mark points whose runs were removed as ``removed`` in the sweep's table (their metrics stay)."""
    path = sweep_dir / runs.SWEEP_TABLE
    table = store.read_table(path)
    frame = table.frame.copy()
    hit = frame["run_id"].isin(run_ids)
    frame.loc[hit, "status"] = "removed"
    meta = store.table_metadata(path)
    store.write_table(path, store.Table(frame, table.units, table.description), **{k[len("pnsa."):]: v for k, v in meta.items()
                                                                                    if k not in ("pnsa.units", "pnsa.joint_units", "pnsa.description")})
    info = store.read_json(sweep_dir / runs.SWEEP_FILE)
    info["removed"] = int((frame["status"] == "removed").sum())
    points = sorted(int(p) for p in frame.loc[hit, "point"])
    best = (info.get("selection") or {}).get("run_id")
    store.write_json(sweep_dir / runs.SWEEP_FILE, info)
    which = ", ".join(map(str, points))
    extra = " (its best point among them)" if best in run_ids else ""
    return (f"sweep {sweep_dir.name}: point{'s' if len(points) > 1 else ''} {which} marked removed in sweep.parquet{extra}; "
            "rerunning the sweep computes them again")
