"""Comparing two runs: are they the same design, which spec fields differ, and how every metric moved.

The relative change of a metric is signed and relative to run A: (B - A) / |A|. So k_c 21900 -> 25000 is
+14.2 %, and a metric that halves is -50 %. Where A is 0 and B is not, it is +inf or -inf; where a
metric exists in only one run, there is no relative change and its status says `new` (only in B) or
`gone` (only in A). A metric is `changed` when A and B differ beyond the tolerances
|B - A| > atol + rtol * max(|A|, |B|), `equal` otherwise (two NaN values are equal).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from pnsa_cli.errors import StoreError
from pnsa_cli.spec import Spec
from pnsa_cli.spec.messages import lookup_field
from pnsa_cli.tracking import store

# Top-level spec keys that say what a design is made of; name, description, stages and notes do not, nor
# limits, which judge a design (every resolved spec has them, with defaults). Their fields still diff.
_NOT_SECTIONS = ("name", "description", "stages", "notes", "limits")


def is_file_content(path: str, value: Any) -> bool:
    """Whether a spec field carries a file's contents (robot.urdf_xml, read when the spec is loaded)."""
    return path.endswith("urdf_xml") and isinstance(value, str)


def file_summary(text: str) -> str:
    """A file's contents for display: its length and the first 12 hex digits of its sha256."""
    return f"<{len(text)} characters, sha256 {hashlib.sha256(text.encode()).hexdigest()[:12]}>"


def summarise_files(flat: dict[str, Any]) -> dict[str, Any]:
    """Replace file contents carried in a spec (robot.urdf_xml) by their length and hash, for display."""
    return {k: (file_summary(v) if is_file_content(k, v) else v) for k, v in flat.items()}


def shown_value(value: Any) -> str:
    """A spec value as the diff shows it: its repr, with a text's white space normalised first. A folded YAML
    block (`description: >`) ends with a newline, which the repr would show as a literal `\\n`."""
    if isinstance(value, str):
        return repr(" ".join(value.split()))
    return repr(value)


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


def spec_unit(path: str) -> str:
    """The SI unit of a spec field (from its model), '' where it has none or the path is not a model field."""
    info = lookup_field(Spec, path.split("."))
    extra = info.json_schema_extra if info is not None and isinstance(info.json_schema_extra, dict) else {}
    unit = extra.get("unit", "")
    return "" if unit == "1" else str(unit)


def sections(spec: dict[str, Any]) -> list[str]:
    """The sections a resolved spec holds (present, not null), in spec order."""
    return [k for k, v in spec.items() if k not in _NOT_SECTIONS and v is not None]


@dataclass(frozen=True)
class Design:
    """Whether two specs describe the same design: the same `name` and the same sections."""

    name_a: str
    name_b: str
    sections_a: tuple[str, ...]
    sections_b: tuple[str, ...]

    @property
    def same(self) -> bool:
        return self.name_a == self.name_b and set(self.sections_a) == set(self.sections_b)

    @property
    def common_sections(self) -> list[str]:
        return [s for s in self.sections_a if s in self.sections_b]

    def summary(self) -> str:
        """One line: 'same design: ...' or 'different designs: ...' with the reasons."""
        if self.same:
            return f"same design: '{self.name_a}', same sections ({', '.join(self.sections_a) or 'none'})"
        reasons = []
        if self.name_a != self.name_b:
            reasons.append(f"names '{self.name_a}' and '{self.name_b}'")
        only_a = [s for s in self.sections_a if s not in self.sections_b]
        only_b = [s for s in self.sections_b if s not in self.sections_a]
        if only_a:
            reasons.append(f"sections only in A: {', '.join(only_a)}")
        if only_b:
            reasons.append(f"sections only in B: {', '.join(only_b)}")
        return "different designs: " + "; ".join(reasons)


@dataclass
class RunDiff:
    """Two runs compared.

    metrics -- one row per metric of either run: metric (stage-qualified, ``mechanism.k_total_min``), stage,
               name, unit, a, b, change (B - A), rel_change ((B - A) / |A|; NaN for new/gone), status
               (equal | changed | new | gone), differs (status is not equal)
    spec    -- one row per differing spec field: path, unit, a, b (repr of each value, `<absent>` where missing),
               section_in_both (the field's section is in both specs)
    """

    design: Design
    metrics: pd.DataFrame
    spec: pd.DataFrame
    stages_a: list[str]
    stages_b: list[str]

    @property
    def any_metric_differs(self) -> bool:
        return bool(self.metrics["differs"].any())

    @property
    def common_stages(self) -> list[str]:
        return [s for s in self.stages_a if s in self.stages_b]

    def shown_metrics(self, everything: bool) -> pd.DataFrame:
        """The metrics to show: all, or (default) those that changed, appeared or went within the stages both runs ran."""
        if everything:
            return self.metrics
        common = self.metrics["stage"].isin(self.common_stages)
        return self.metrics[self.metrics["differs"] & common]


def _close(a: float, b: float, rtol: float, atol: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    if math.isnan(a) or math.isnan(b):
        return False
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def relative_change(a: float, b: float) -> float:
    """(B - A) / |A|: signed, relative to A; +-inf where A = 0 and B is not, 0 where both are 0, NaN where either is NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if a == 0:
        return 0.0 if b == 0 else math.copysign(math.inf, b)
    return (b - a) / abs(a)


def _metrics(run: Path) -> pd.DataFrame:
    if (run / "metrics.parquet").is_file():
        return store.read_metrics(run / "metrics.parquet")[["stage", "metric", "value", "unit"]]
    return pd.DataFrame({"stage": [], "metric": [], "value": pd.Series([], dtype="float64"), "unit": []})


def _stages(run: Path) -> list[str]:
    try:
        return list(store.read_json(run / "manifest.json").get("stages", {}))
    except StoreError:  # a run without a readable manifest has no stages to compare
        return []


def metric_rows(run_a: Path, run_b: Path, rtol: float, atol: float) -> pd.DataFrame:
    ma, mb = _metrics(run_a), _metrics(run_b)
    merged = pd.merge(
        ma.rename(columns={"value": "a", "metric": "name"}),
        mb.rename(columns={"value": "b", "metric": "name", "unit": "unit_b"}),
        on=["stage", "name"],
        how="outer",
        indicator=True,
    )
    merged["unit"] = merged["unit"].fillna(merged["unit_b"])
    merged["a"] = merged["a"].astype("float64")
    merged["b"] = merged["b"].astype("float64")
    status, rel, differs = [], [], []
    for a, b, side in zip(merged["a"], merged["b"], merged["_merge"], strict=True):
        if side == "right_only":
            status.append("new")
            rel.append(math.nan)
            differs.append(True)
        elif side == "left_only":
            status.append("gone")
            rel.append(math.nan)
            differs.append(True)
        else:
            same = _close(a, b, rtol, atol)
            status.append("equal" if same else "changed")
            rel.append(relative_change(a, b))
            differs.append(not same)
    merged["metric"] = merged["stage"] + "." + merged["name"]
    merged["change"] = merged["b"] - merged["a"]
    merged["rel_change"] = pd.Series(rel, dtype="float64", index=merged.index)
    merged["status"] = status
    merged["differs"] = differs
    # keep the stages in run order (A's, then those only B ran), metrics in their stage's order
    order = {s: i for i, s in enumerate(dict.fromkeys([*_stages(run_a), *_stages(run_b), *merged["stage"]]))}
    position = {key: i for i, key in enumerate(zip(ma["stage"], ma["metric"], strict=True))}
    position.update({key: len(position) + i for i, key in enumerate(zip(mb["stage"], mb["metric"], strict=True)) if key not in position})
    merged["_order"] = [(order[s], position.get((s, n), 0)) for s, n in zip(merged["stage"], merged["name"], strict=True)]
    merged = merged.sort_values("_order", kind="stable")
    cols = ["metric", "stage", "name", "unit", "a", "b", "change", "rel_change", "status", "differs"]
    return merged[cols].reset_index(drop=True)


def _spec(run: Path) -> dict[str, Any]:
    spec = store.parse_spec_text(store.read_text(run / "spec.yaml")) if (run / "spec.yaml").is_file() else None
    return spec if isinstance(spec, dict) else {}


def diff_runs(run_a: Path, run_b: Path, rtol: float = 1e-9, atol: float = 0.0) -> RunDiff:
    spec_a, spec_b = _spec(run_a), _spec(run_b)
    design = Design(
        str(spec_a.get("name", "")),
        str(spec_b.get("name", "")),
        tuple(sections(spec_a)),
        tuple(sections(spec_b)),
    )
    flat_a, flat_b = summarise_files(flatten(spec_a)), summarise_files(flatten(spec_b))
    common = set(design.common_sections) | set(_NOT_SECTIONS)
    absent = "<absent>"
    rows = []
    for k in sorted(set(flat_a) | set(flat_b), key=lambda p: (p.split(".", 1)[0] not in common, p)):
        if flat_a.get(k, absent) == flat_b.get(k, absent):
            continue
        a = shown_value(flat_a[k]) if k in flat_a else absent
        b = shown_value(flat_b[k]) if k in flat_b else absent
        if a == b:  # texts that differ in white space only: show exactly how
            a, b = repr(flat_a[k]), repr(flat_b[k])
        rows.append({"path": k, "unit": spec_unit(k), "a": a, "b": b, "section_in_both": k.split(".", 1)[0] in common})
    spec = pd.DataFrame(rows, columns=["path", "unit", "a", "b", "section_in_both"])
    return RunDiff(design, metric_rows(run_a, run_b, rtol, atol), spec, _stages(run_a), _stages(run_b))


def spec_change(a: str, b: str) -> str:
    """The relative change of a numeric spec field, as text ('+14.2 %'), or '' for anything else."""
    try:
        va, vb = float(a), float(b)
    except ValueError:
        return ""
    return format_relative(relative_change(va, vb))


def format_relative(rel: float, status: str = "changed") -> str:
    """A relative change for people: '+14.2 %', '-inf', 'new', 'gone', '—' where undefined."""
    if status in ("new", "gone"):
        return status
    if rel is None or (isinstance(rel, float) and math.isnan(rel)):
        return "—"
    if math.isinf(rel):
        return "+inf" if rel > 0 else "-inf"
    pct = 100.0 * rel
    if pct == 0:
        return "0 %"
    return f"{pct:+.3g} %" if abs(pct) >= 1e-3 else f"{pct:+.2e} %"

