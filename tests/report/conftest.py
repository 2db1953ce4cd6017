"""The report tests' fixtures on top of tests/conftest.py's `paper_small` (the two paper specs at reduced
resolution, made once for every xdist worker): a perturbed copy of the Braun run, for overlays."""

from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.tracking import store
from tests.conftest import shared_root


def perturbed_copy(run: Path, target: Path, scale: float = 1.15) -> Path:
    """A copy of a run whose float table columns are scaled: a second run of the same design for overlays.

    Scaling every float column keeps each table's structure (levels, flags, joints), so the overlay of the
    two shows both runs' curves in every figure, apart by `scale`, which is what the overlay tests look for.
    """
    if target.exists():
        return target
    tmp = target.parent / f".tmp-{target.name}"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(run, tmp, ignore=shutil.ignore_patterns("report.html", "figures"))
    for path in tmp.glob("*/*.parquet"):
        if path.stem in ("checks", "reproduction"):
            continue
        table = store.read_table(path)
        frame = table.frame.copy()
        for col in frame.columns:
            if frame[col].dtype.kind == "f" and col not in ("q_m", "q", "t", "lambda", "joint"):
                frame[col] = frame[col] * scale
        store.write_table(path, type(table)(frame, table.units, table.description))
    man = store.read_json(tmp / "manifest.json")
    man["run_id"] = target.name
    store.write_json(tmp / "manifest.json", man)
    metrics = store.read_table(tmp / "metrics.parquet")
    frame = metrics.frame.copy()
    frame["value"] = np.where(frame["metric"].str.contains("k_"), frame["value"] * scale, frame["value"])
    store.write_table(tmp / "metrics.parquet", type(metrics)(frame, metrics.units, metrics.description))
    os.rename(tmp, target)
    return target


@pytest.fixture(scope="session")
def braun_pair(paper_small, tmp_path_factory) -> tuple[Path, Path]:
    """The Braun run and a perturbed copy of it (same design, every curve moved)."""
    root = shared_root(tmp_path_factory) / "paper-small"
    with open(root / ".lock-pair", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        b = perturbed_copy(paper_small.braun, paper_small.out / f"{paper_small.braun.name}-perturbed")
    return paper_small.braun, b
