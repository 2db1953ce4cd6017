"""Run identity and provenance: ids, manifests, and resolving what a user means by a RUN argument."""

from __future__ import annotations

import hashlib
import json
import platform
import re
import subprocess
import sys
from datetime import UTC, datetime
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from pnsa_cli import __version__
from pnsa_cli.errors import StoreError
from pnsa_cli.tracking import store

KEY_PACKAGES = ("numpy", "scipy", "cvxpy", "osqp", "pandas", "pyarrow", "matplotlib", "pydantic", "pin", "ezdxf")
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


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


def resolve(ref: str, out: Path) -> Path:
    """A run folder from a path, an id, a unique id prefix, `latest` or `latest~N`."""
    path = Path(ref)
    if (path / "manifest.json").is_file():
        return path
    runs = all_runs(out)
    if not runs:
        raise StoreError(f"no runs in {out}")
    m = re.fullmatch(r"latest(?:~(\d+))?", ref)
    if m:
        back = int(m.group(1) or 0)
        if back >= len(runs):
            raise StoreError(f"{ref}: only {len(runs)} run(s) in {out}")
        return runs[-1 - back][0]
    exact = [d for d, man in runs if d.name == ref or man.get("run_id") == ref]
    if exact:
        return exact[0]
    prefixed = [d for d, _ in runs if d.name.startswith(ref)]
    if len(prefixed) == 1:
        return prefixed[0]
    if len(prefixed) > 1:
        raise StoreError(f"{ref}: ambiguous, matches {len(prefixed)} runs ({', '.join(p.name for p in prefixed[:3])}, ...)")
    raise StoreError(f"{ref}: no such run in {out} (give a path, an id, a unique prefix, latest or latest~N)")


def previous_run(out: Path, spec_name: str) -> tuple[Path, dict[str, Any]] | None:
    """The latest complete run of a spec of this name, for `--explain`."""
    for d, man in reversed(all_runs(out)):
        if man.get("spec_name") == spec_name and man.get("status") == "complete":
            return d, man
    return None
