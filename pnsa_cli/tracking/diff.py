"""Comparing two runs: every metric side by side, and the spec values that differ."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from pnsa_cli.tracking import store


def summarise_files(flat: dict[str, Any]) -> dict[str, Any]:
    """Replace file contents carried in a spec (robot.urdf_xml) by their length and hash, for display."""
    import hashlib

    return {
        k: (f"<{len(v)} characters, sha256 {hashlib.sha256(v.encode()).hexdigest()[:12]}>" if k.endswith("urdf_xml") and isinstance(v, str) else v)
        for k, v in flat.items()
    }


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts as {dotted.path: leaf}; lists stay leaves."""
    if not isinstance(data, dict):
        return {prefix: data} if prefix else {}
    out: dict[str, Any] = {}
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict) and value:
            out.update(flatten(value, path))
        else:
            out[path] = value
    return out


@dataclass
class RunDiff:
    metrics: pd.DataFrame  # stage, metric, unit, a, b, abs_diff, rel_diff, differs
    spec: pd.DataFrame  # path, a, b

    @property
    def any_metric_differs(self) -> bool:
        return bool(self.metrics["differs"].any())


def _close(a: float, b: float, rtol: float, atol: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    if math.isnan(a) or math.isnan(b):
        return False
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def diff_runs(run_a: Path, run_b: Path, rtol: float = 1e-9, atol: float = 0.0) -> RunDiff:
    ma = store.read_metrics(run_a / "metrics.parquet") if (run_a / "metrics.parquet").is_file() else pd.DataFrame(columns=["stage", "metric", "value", "unit"])
    mb = store.read_metrics(run_b / "metrics.parquet") if (run_b / "metrics.parquet").is_file() else pd.DataFrame(columns=["stage", "metric", "value", "unit"])
    merged = pd.merge(
        ma[["stage", "metric", "unit", "value"]].rename(columns={"value": "a"}),
        mb[["stage", "metric", "unit", "value"]].rename(columns={"value": "b", "unit": "unit_b"}),
        on=["stage", "metric"],
        how="outer",
    )
    merged["unit"] = merged["unit"].fillna(merged["unit_b"])
    merged = merged.drop(columns=["unit_b"])
    merged["a"] = merged["a"].astype("float64")
    merged["b"] = merged["b"].astype("float64")
    merged["abs_diff"] = merged["b"] - merged["a"]
    denom = merged[["a", "b"]].abs().max(axis=1)
    merged["rel_diff"] = (merged["abs_diff"].abs() / denom).where(denom > 0, 0.0)
    merged["differs"] = [not _close(a, b, rtol, atol) for a, b in zip(merged["a"], merged["b"], strict=True)]
    spec_a = summarise_files(flatten(store.parse_spec_text(store.read_text(run_a / "spec.yaml")) or {}))
    spec_b = summarise_files(flatten(store.parse_spec_text(store.read_text(run_b / "spec.yaml")) or {}))
    rows = [
        {"path": k, "a": repr(spec_a.get(k, "<absent>")), "b": repr(spec_b.get(k, "<absent>"))}
        for k in sorted(set(spec_a) | set(spec_b))
        if spec_a.get(k, "<absent>") != spec_b.get(k, "<absent>")
    ]
    return RunDiff(merged.reset_index(drop=True), pd.DataFrame(rows, columns=["path", "a", "b"]))
