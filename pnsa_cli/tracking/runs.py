"""Run identity and provenance: ids, manifests, and resolving what a user means by a RUN argument."""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import socket
import subprocess
import sys
from datetime import UTC, datetime, timedelta
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from pnsa_cli import __version__
from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.tracking import store

KEY_PACKAGES = ("numpy", "scipy", "cvxpy", "osqp", "pandas", "pyarrow", "matplotlib", "pydantic", "pin", "ezdxf")
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")
SHORT_ID_MIN = len("20261214T2147")  # an id starts with its UTC start time: date, T, hours and minutes


def utc_now() -> datetime:
    return datetime.now(UTC)


def iso(t: datetime) -> str:
    """UTC time to the microsecond, so runs started within one second still sort in start order."""
    return t.isoformat(timespec="microseconds").replace("+00:00", "Z")


def spec_hash(resolved: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(resolved, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def safe_name(name: str) -> str:
    """A run-name component that cannot leave the runs folder or hide as a dotfile."""
    cleaned = _SAFE.sub("-", name).strip(".-") or "run"
    return cleaned[:64]


def new_run_id(started: datetime, name: str, resolved: dict[str, Any]) -> str:
    return f"{started:%Y%m%dT%H%M%SZ}_{safe_name(name)}_{spec_hash(resolved)[:8]}"


@cache
def _package_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for pkg in KEY_PACKAGES:
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return versions


def environment() -> dict[str, Any]:
    """What produced a run: pnsa, Python, key packages, platform, git commit and dirty flag."""
    return {
        "pnsa": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "packages": _package_versions(),
        "git": _git_state(),
    }


def _git_state() -> dict[str, Any] | None:
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": bool(dirty)}


def load_manifest(run_dir: Path) -> dict[str, Any]:
    return store.read_json(run_dir / "manifest.json")


def all_runs(out: Path) -> list[tuple[Path, dict[str, Any]]]:
    """Every published run under out, oldest first (by start time, then id)."""
    runs = []
    for d in store.list_run_dirs(out):
        try:
            runs.append((d, load_manifest(d)))
        except StoreError:
            continue
    runs.sort(key=lambda r: (r[1].get("started", ""), r[1].get("run_id", "")))
    return runs


def is_point(manifest: dict[str, Any]) -> bool:
    return manifest.get("kind") == "sweep-point"


def resolve(ref: str, out: Path) -> Path:
    """A run folder from a path, an id, a unique id prefix, `latest` or `latest~N`.

    `latest~N` counts the runs `pnsa runs` lists, not sweep points: after a sweep, `latest` is still
    the run made last with `pnsa run`. A point is reached by its id (or a unique prefix of it).
    An ambiguous prefix is a usage error (SpecError, exit 2) listing the runs it matches; so is an empty
    reference (it would be a prefix of every id, and the path of the current folder).
    """
    if not ref.strip():
        raise SpecError([("run", "empty run reference: give a run id, a unique prefix of one, latest[~N] or a run folder")])
    path = Path(ref)
    if (path / "manifest.json").is_file():
        return path
    everything = all_runs(out)
    if not everything:
        raise StoreError(f"no runs in {out}")
    m = re.fullmatch(r"latest(?:~(\d+))?", ref)
    if m:
        listed = [r for r in everything if not is_point(r[1])]
        back = int(m.group(1) or 0)
        if not listed:
            raise StoreError(f"{ref}: only sweep points in {out} (name a point by its id; `pnsa runs --points` lists them)")
        if back >= len(listed):
            raise StoreError(f"{ref}: only {len(listed)} run(s) in {out}" + (" besides sweep points" if len(listed) < len(everything) else ""))
        return listed[-1 - back][0]
    exact = [d for d, man in everything if d.name == ref or man.get("run_id") == ref]
    if exact:
        return exact[0]
    prefixed = [d for d, _ in everything if d.name.startswith(ref)]
    if len(prefixed) == 1:
        return prefixed[0]
    if len(prefixed) > 1:
        shown = ", ".join(p.name for p in prefixed[:5]) + (f" and {len(prefixed) - 5} more" if len(prefixed) > 5 else "")
        raise SpecError([(ref, f"ambiguous, matches {len(prefixed)} runs: {shown} (give more of the id)")])
    raise StoreError(f"{ref}: no such run in {out} (give a path, an id, a unique prefix, latest or latest~N)")


def short_ids(names: list[str]) -> dict[str, str]:
    """The shortest prefix of each id that no other id starts with (the whole id if another one
    extends it, e.g. ``X`` beside ``X_2``): what `pnsa runs` shows, and what `resolve` accepts."""
    ordered = sorted(set(names))
    out = {}
    for i, name in enumerate(ordered):
        common = 0
        for j in (i - 1, i + 1):  # in sorted order the longest shared prefix is with a neighbour
            if 0 <= j < len(ordered):
                other = ordered[j]
                n = 0
                while n < min(len(name), len(other)) and name[n] == other[n]:
                    n += 1
                common = max(common, n)
        # at least the time to the minute, so a short id still reads as when the run started
        out[name] = name[: max(common + 1, SHORT_ID_MIN)] if common < len(name) else name
    return out


_SINCE = re.compile(r"(?P<n>\d+(?:\.\d+)?)\s*(?P<unit>[smhdw])")
_SECONDS = {"s": 1, "m": 60, "h": 3600, "d": 86400, "w": 7 * 86400}


def parse_age(text: str, option: str) -> float:
    """A duration such as ``90m``, ``2h``, ``7d``, ``1w`` in seconds; anything else is a usage error."""
    m = _SINCE.fullmatch(text.strip())
    if not m:
        raise SpecError([(option, f"expected a duration such as 30m, 2h, 7d or 1w (got {text!r})")])
    return float(m.group("n")) * _SECONDS[m.group("unit")]


def parse_since(text: str, now: datetime | None = None) -> datetime:
    """`--since`: a duration back from now (``2h``, ``7d``) or an ISO date or time (UTC unless it says)."""
    now = now or utc_now()
    if _SINCE.fullmatch(text.strip()):
        return now - timedelta(seconds=parse_age(text, "--since"))
    try:
        t = datetime.fromisoformat(text.strip())
    except ValueError:
        raise SpecError([("--since", f"expected a duration (2h, 7d) or an ISO date such as 2026-01-31 (got {text!r})")]) from None
    return t if t.tzinfo else t.replace(tzinfo=UTC)


def started_at(manifest: dict[str, Any]) -> datetime | None:
    try:
        return datetime.fromisoformat(str(manifest.get("started", "")).replace("Z", "+00:00"))
    except ValueError:
        return None


def verdict_of(checks: list[dict[str, Any]]) -> dict[str, Any] | None:
    """A verdict from check rows (stage, check, status): the manifest's rule; None without any check."""
    if not checks:
        return None
    failed = [f"{c['stage']}.{c['check']}" for c in checks if c["status"] == "fail"]
    warned = [f"{c['stage']}.{c['check']}" for c in checks if c["status"] == "warn"]
    status = "infeasible" if failed else "warnings" if warned else "feasible"
    return {"status": status, "failed": failed, "warned": warned}


def stage_checks(run_dir: Path, manifest: dict[str, Any]) -> list[dict[str, Any]]:
    """Every check of the stages that completed in a run (a failed run keeps those before the failure)."""
    rows = []
    for name, entry in manifest.get("stages", {}).items():
        info_file = run_dir / name / "stage.json"
        if entry.get("status") != "complete" or not info_file.is_file():
            continue
        for c in store.read_json(info_file).get("checks", []):
            rows.append({"stage": name, "check": c["name"], "status": c["status"], "value": c.get("value"),
                         "limit": c.get("limit"), "unit": c.get("unit", ""), "message": c.get("message", "")})
    return rows


def stage_metrics(run_dir: Path, manifest: dict[str, Any]) -> list[tuple[str, str, float, str]]:
    """(stage, metric, value, unit) of the stages that completed in a run, failed or not (a run's
    metrics.parquet holds the same rows once it is complete; a failed one may have none)."""
    rows = []
    for name, entry in manifest.get("stages", {}).items():
        info_file = run_dir / name / "stage.json"
        if entry.get("status") != "complete" or not info_file.is_file():
            continue
        for m in store.read_json(info_file).get("metrics", []):
            rows.append((name, str(m["name"]), float(m["value"]), str(m.get("unit", ""))))
    return rows


def run_verdict(run_dir: Path, manifest: dict[str, Any]) -> dict[str, Any] | None:
    """The run's verdict: the manifest's; for a run made before the runner recorded one, the same rule
    over its stages' checks; None for a run without any check (made before stages had checks, or
    failed before any stage judged the design): "feasible" with nothing checked would claim too much."""
    recorded = manifest.get("verdict")
    if isinstance(recorded, dict):
        return None if recorded.get("checks") == 0 else recorded
    return verdict_of(stage_checks(run_dir, manifest))


def process_alive(pid: Any, host: Any, since: str | None = None) -> bool | None:
    """Is the process that builds a run alive? None when it cannot be told (another host, no pid).

    since: when the run started (ISO). A process that started after it is not the one that built
    the run but a later one given the same pid; where the start time can be read (Linux), that
    counts as gone.
    """
    if not isinstance(pid, int) or host != socket.gethostname():
        return None
    try:
        os.kill(pid, 0)  # signal 0: only asks whether the process exists
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # it exists, under another user
    except OSError:
        return None
    started = _process_start(pid)
    run_started = started_at({"started": since}) if since else None
    # 5 s of slack: the boot time /proc gives is whole seconds, and the clock may have been adjusted since
    if started is not None and run_started is not None and started > run_started.timestamp() + 5.0:
        return False
    return True


def _process_start(pid: int) -> float | None:
    """A process's start time [s since the epoch], from /proc (Linux); None elsewhere."""
    try:
        stat = store.read_text(f"/proc/{pid}/stat")
        boot = next(float(line.split()[1]) for line in store.read_text("/proc/stat").splitlines() if line.startswith("btime "))
    except (StoreError, StopIteration, ValueError, IndexError):
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after the command name, which may hold spaces
    try:
        return boot + float(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22 of stat: start time in clock ticks
    except (IndexError, ValueError, OSError):
        return None


# Sweep folders: ``<out>/sweeps/<id>/`` with sweep.json and sweep.parquet (pnsa_cli/sweep writes them;
# listing them lives here, beside the runs, so clean-up can keep a sweep and its points together).
SWEEPS_DIR = "sweeps"
SWEEP_FILE = "sweep.json"
SWEEP_TABLE = "sweep.parquet"
SWEEP_POINTS_LOG = "points.jsonl"  # one line per point computed without a run folder (what resumes it)


def sweeps_root(out: Path) -> Path:
    return Path(out) / SWEEPS_DIR


def list_sweep_dirs(out: Path) -> list[Path]:
    root = sweeps_root(out)
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".") and (p / SWEEP_FILE).is_file())


def all_sweeps(out: Path) -> list[tuple[Path, dict[str, Any]]]:
    """Every sweep under out with its sweep.json, oldest first; unreadable ones are skipped."""
    found = []
    for d in list_sweep_dirs(out):
        try:
            found.append((d, store.read_json(d / SWEEP_FILE)))
        except StoreError:
            continue
    found.sort(key=lambda s: (s[1].get("started", ""), s[0].name))
    return found


def previous_run(out: Path, spec_name: str) -> tuple[Path, dict[str, Any]] | None:
    """The latest complete run of a spec of this name, for `--explain`."""
    for d, man in reversed(all_runs(out)):
        if man.get("spec_name") == spec_name and man.get("status") == "complete":
            return d, man
    return None
