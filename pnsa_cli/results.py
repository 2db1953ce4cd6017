"""What a stage returns: tables with units, scalar metrics, notes, verdict checks and files.

These are the in-memory result types every layer shares: stages build them, figures and reports
read them, `tracking.store` writes and reads them. They hold data only; nothing here touches disk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from pnsa_cli.errors import StoreError

CHECK_STATUSES = ("pass", "warn", "fail")


@dataclass
class Table:
    """A named result table: a DataFrame, the unit of each column, and one line saying what a row is.

    joint_units: {column: {joint label: unit}} where a long table's rows are joints of different kinds
    (revolute and prismatic, pnsa_cli.units.per_joint); the Parquet schema metadata keeps it beside units."""

    frame: pd.DataFrame
    units: dict[str, str]
    description: str = ""
    joint_units: dict[str, dict[str, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [c for c in self.frame.columns if c not in self.units]
        if missing:
            raise StoreError(f"table columns without a unit: {', '.join(map(str, missing))}")
        stray = [c for c in self.joint_units if c not in self.frame.columns]
        if stray:
            raise StoreError(f"per-joint units for columns the table does not have: {', '.join(map(str, stray))}")


@dataclass(frozen=True)
class Metric:
    """One scalar result of a stage."""

    name: str
    value: float
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Check:
    """One verdict check of a design: does it do its job in this respect?

    name    -- stable snake_case identifier (``stable_equilibrium_everywhere``)
    status  -- "pass", "warn" or "fail"
    message -- one sentence a designer understands, with the numbers and where they occur
    value, limit, unit -- the quantity judged and its bound (NaN where a check has no number)
    """

    name: str
    status: str
    message: str
    value: float = math.nan
    limit: float = math.nan
    unit: str = ""

    def __post_init__(self) -> None:
        if self.status not in CHECK_STATUSES:
            raise ValueError(f"check {self.name}: status must be one of {CHECK_STATUSES}, got {self.status!r}")


@dataclass
class StageOutput:
    """What a stage returns: tables, scalar metrics, report notes, verdict checks and extra files."""

    tables: dict[str, Table] = field(default_factory=dict)
    metrics: list[Metric] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    files: dict[str, bytes] = field(default_factory=dict)  # e.g. CAD exports, written beside the tables
    checks: list[Check] = field(default_factory=list)

    def metric(self, name: str) -> float:
        for m in self.metrics:
            if m.name == name:
                return m.value
        raise KeyError(name)


CHECKS_TABLE = "checks"
CHECK_UNITS = {"stage": "", "check": "", "status": "pass|warn|fail", "value": "see unit", "limit": "see unit", "unit": "", "message": ""}


def checks_table(stage: str, checks: list[Check]) -> Table:
    """A stage's verdict checks as the table `<stage>/checks.parquet` (value and limit NaN where a check has no number)."""
    frame = pd.DataFrame(
        {
            "stage": pd.Series([stage] * len(checks), dtype="str"),
            "check": pd.Series([c.name for c in checks], dtype="str"),
            "status": pd.Series([c.status for c in checks], dtype="str"),
            "value": pd.Series([c.value for c in checks], dtype="float64"),
            "limit": pd.Series([c.limit for c in checks], dtype="float64"),
            "unit": pd.Series([c.unit for c in checks], dtype="str"),
            "message": pd.Series([c.message for c in checks], dtype="str"),
        }
    )
    return Table(frame, dict(CHECK_UNITS), "verdict checks of the design: pass, warn or fail, with the value, its limit and why")
