"""Helpers of the robustness tests (issue 7): what a runs folder and a cache must look like after anything.

`runs_folder_problems` and `cache_problems` state the invariants of the store (pnsa_cli/tracking/store.py
and pipeline/runner.py docstrings): a published run folder is complete, or says status failed; an
interrupted run leaves only a hidden ``.tmp-*`` folder, which is never listed as a run; the cache holds
only complete entries (stage.json present, every table it lists readable, with the content hash it
records). `unflagged_nonfinite` is the table rule: no NaN/inf in a numeric column unless the row is flagged.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pnsa_cli import results
from pnsa_cli.errors import StoreError
from pnsa_cli.tracking import runs, store
from tests.conftest import REPO, CliResult, run_main

HERE = Path(__file__).resolve().parent
FAST_SPEC = HERE / "specs" / "fast.yaml"  # calibration (pass-through) + analytic: ~2-4 s cold
MECH_SPEC = HERE / "specs" / "mech.yaml"  # + a small exact mechanism: ~10-15 s cold, to be killed part-way
ALL_SPEC = HERE / "specs" / "all.yaml"  # + dynamics: every stage but the slow calibration fit

# Boolean columns that say "this row's numbers are (not) trustworthy/available"; False flags the row.
VALIDITY_FLAGS = (
    "converged",
    "available",
    "motor_force_modelled",
    "has_nontrivial",
    "stiffness_valid",
    "equilibrium_found",
    "rel_diff_defined",
    "has_paper_value",
    "in_range",
    "wrapped",
    "bounded",
)
# flags that mark a row not applicable when True (the equilibrium left the modelled range)
INVALIDITY_FLAGS = ("beyond_range",)


# ----------------------------------------------------------------------------------------------
# Subprocesses: the real entry point in a fresh interpreter


def cli_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(REPO), COLUMNS="200")
    env.pop("PNSA_DEBUG", None)
    return env


def start_run(spec: Path, out: Path, *extra: str | Path) -> subprocess.Popen:
    """`python -m pnsa_cli.cli run SPEC --out OUT -q EXTRA` as a child we can signal."""
    cmd = [sys.executable, "-m", "pnsa_cli.cli", "run", str(spec), "--out", str(out), "-q", *map(str, extra)]
    return subprocess.Popen(cmd, cwd=REPO, env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc: subprocess.Popen, timeout: float = 180) -> CliResult:
    stdout, stderr = proc.communicate(timeout=timeout)
    return CliResult(proc.returncode, stdout, stderr)


def run_dir_of(result: CliResult) -> Path:
    lines = [line for line in result.out_lines if line.startswith("run ")]
    assert result.code == 0 and lines, (result.code, result.stdout, result.stderr)
    return Path(lines[-1].rsplit(" -> ", 1)[1].strip())


# ----------------------------------------------------------------------------------------------
# Invariants of runs folders and caches


def _table_problems(folder: Path, info: dict, where: str) -> list[str]:
    problems = []
    hashes = info.get("table_hashes", {})
    for name in info.get("tables", []):
        try:
            table = store.read_table(folder / f"{name}.parquet")
        except StoreError as exc:
            problems.append(f"{where}: table {name} unreadable ({exc})")
            continue
        if hashes.get(name) != store.table_hash(table):
            problems.append(
                f"{where}: table {name} content hash {store.table_hash(table)} != recorded {hashes.get(name)}"
            )
    return problems


def cache_entries(cache: Path) -> dict[tuple[str, str], Path]:
    """Every published cache entry (stage, key) -> folder; hidden .tmp-* folders are not entries."""
    if not cache.is_dir():
        return {}
    return {
        (s.name, e.name): e
        for s in sorted(cache.iterdir())
        if s.is_dir()
        for e in sorted(s.iterdir())
        if e.is_dir() and not e.name.startswith(".")
    }


def cache_problems(cache: Path) -> list[str]:
    """An entry is complete: stage.json readable, every table it lists readable with the recorded hash."""
    problems = []
    for (stage, key), entry in cache_entries(cache).items():
        where = f"cache {stage}/{key}"
        try:
            info = store.read_json(entry / "stage.json")
        except StoreError as exc:
            problems.append(f"{where}: no readable stage.json ({exc})")
            continue
        problems += _table_problems(entry, info, where)
    return problems


def runs_folder_problems(out: Path) -> list[str]:
    """Every published run folder is complete (all its files readable and as recorded) or status failed."""
    problems = []
    if not out.is_dir():
        return problems
    for d in sorted(p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")):
        try:
            man = store.read_json(d / "manifest.json")
        except StoreError as exc:
            problems.append(f"{d.name}: published without a readable manifest ({exc})")
            continue
        status = man.get("status")
        if status == "failed":
            if not man.get("error", {}).get("message"):
                problems.append(f"{d.name}: failed without an error message")
            continue
        if status != "complete":
            problems.append(f"{d.name}: published with status {status!r}")
            continue
        if man.get("run_id") != d.name:
            problems.append(f"{d.name}: manifest run_id {man.get('run_id')!r}")
        for f in ("spec.yaml", "metrics.parquet", "report.html"):
            if not (d / f).is_file():
                problems.append(f"{d.name}: complete but {f} is missing")
        recorded = dict(man.get("tables", {}))
        for stage, entry in man.get("stages", {}).items():
            if entry.get("status") != "complete":
                problems.append(f"{d.name}: complete run with stage {stage} {entry.get('status')}")
                continue
            try:
                info = store.read_json(d / stage / "stage.json")
            except StoreError as exc:
                problems.append(f"{d.name}/{stage}: {exc}")
                continue
            problems += _table_problems(d / stage, info, f"{d.name}/{stage}")
            for t, h in info.get("table_hashes", {}).items():
                if recorded.pop(f"{stage}/{t}.parquet", None) != h:
                    problems.append(f"{d.name}: manifest hash of {stage}/{t} differs from its stage.json")
        if recorded:
            problems.append(f"{d.name}: manifest lists tables of no stage: {sorted(recorded)}")
    listed = {p.name for p, _ in runs.all_runs(out)}
    hidden = {p.name for p in out.glob(".tmp-*")}
    if listed & hidden:
        problems.append(f"temporary folders listed as runs: {sorted(listed & hidden)}")
    return problems


# ----------------------------------------------------------------------------------------------
# The table rule


def unflagged_nonfinite(table: results.Table) -> dict[str, list[int]]:
    """Rows (by position) of each numeric column holding NaN/inf without a flag; empty when the table obeys.

    A non-finite value is flagged when, in its row,
      (a) a validity flag column (VALIDITY_FLAGS, boolean) is False, or an invalidity flag (INVALIDITY_FLAGS) True, or
      (b) the table has a kind column -- a text column whose unit enumerates the kinds, e.g.
          ``spec|calibrated`` -- its description documents NaN, and the column is non-finite in *every* row
          of that kind (the value does not exist for that kind of row, rather than having failed in one row).
    """
    frame = table.frame.reset_index(drop=True)
    flags = [c for c in frame.columns if c in VALIDITY_FLAGS and pd.api.types.is_bool_dtype(frame[c])]
    flagged = np.zeros(len(frame), dtype=bool)
    for c in flags:
        flagged |= ~frame[c].to_numpy(dtype=bool)
    for c in (c for c in frame.columns if c in INVALIDITY_FLAGS and pd.api.types.is_bool_dtype(frame[c])):
        flagged |= frame[c].to_numpy(dtype=bool)
    kinds = [
        c
        for c in frame.columns
        if "|" in table.units.get(c, "") and not pd.api.types.is_numeric_dtype(frame[c]) and "NaN" in table.description
    ]
    bad: dict[str, list[int]] = {}
    for c in frame.columns:
        if pd.api.types.is_bool_dtype(frame[c]) or not pd.api.types.is_numeric_dtype(frame[c]):
            continue
        nonfinite = ~np.isfinite(frame[c].to_numpy(dtype=float))
        ok = flagged.copy()
        for k in kinds:
            for value, rows in frame.groupby(k, dropna=False).indices.items():  # noqa: B007
                if nonfinite[rows].all():
                    ok[rows] = True
        rows = np.flatnonzero(nonfinite & ~ok)
        if rows.size:
            bad[str(c)] = rows.tolist()
    return bad


# ----------------------------------------------------------------------------------------------
# Shared example run: every stage but the slow calibration fit, made once per session, without figures


@pytest.fixture(scope="session")
def example_run(tmp_path_factory) -> Path:
    """ALL_SPEC's tables, uninterrupted (no figures: what the tests compare and scan are the tables)."""
    out = tmp_path_factory.mktemp("robust_example") / "runs"
    return run_dir_of(run_main("run", ALL_SPEC, "--out", out, "-q", "--no-figures"))


@pytest.fixture(scope="session")
def fast_cache(tmp_path_factory) -> Path:
    """A cache holding the FAST spec's entries, so tests that need a run but not its computation hit it."""
    out = tmp_path_factory.mktemp("robust_fast") / "runs"
    run_dir_of(run_main("run", FAST_SPEC, "--out", out, "-q"))
    return out / ".cache"
