"""Picking a design from a sweep: `--best metric=min|max` among points meeting `--where` constraints.

Constraints use a tiny grammar, parsed here and never evaluated as Python::

    constraint := name op number ( "and" name op number )*
    op         := "<" | "<=" | ">" | ">=" | "==" | "!="
    name       := a metric column or swept path (letters, digits, _ and .)
    number     := decimal literal, optional exponent (1e-3, -0.5, 2)

A name is a column of sweep.parquet: a metric (bare, e.g. ``q_m0_analytic``, or ``stage.metric``)
or a swept spec path. A point whose value is missing or NaN fails every constraint on it; only
points whose run completed are candidates.
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pnsa_cli.errors import SpecError

OPS = {"<=": operator.le, ">=": operator.ge, "==": operator.eq, "!=": operator.ne, "<": operator.lt, ">": operator.gt}
_TOKEN = re.compile(
    r"\s*(?:(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(?![A-Za-z0-9_.])"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_.]*)|(?P<op><=|>=|==|!=|<|>))"
)


@dataclass(frozen=True)
class Objective:
    """Minimise or maximise one column."""

    metric: str
    goal: str  # "min" | "max"

    def text(self) -> str:
        return f"{self.metric}={self.goal}"


@dataclass(frozen=True)
class Constraint:
    """name op value, e.g. q_m0_analytic > 0.4."""

    name: str
    op: str
    value: float

    def text(self) -> str:
        return f"{self.name} {self.op} {self.value:g}"


@dataclass(frozen=True)
class Selection:
    """The chosen point, or None when no candidate meets the constraints.

    candidates -- completed points; feasible -- those meeting every constraint.
    row        -- the chosen point's sweep.parquet row (swept values, run id, metrics).
    """

    objective: Objective
    constraints: tuple[Constraint, ...]
    candidates: int
    feasible: int
    point: int | None
    run_id: str | None
    value: float | None
    row: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        return {
            "best": self.objective.text(),
            "where": [c.text() for c in self.constraints],
            "candidates": self.candidates,
            "feasible": self.feasible,
            "point": self.point,
            "run_id": self.run_id,
            "value": self.value,
            "row": self.row,
        }


def parse_best(text: str) -> Objective:
    """``metric=min`` or ``metric=max``."""
    if "=" not in text:
        raise SpecError([("--best", f"expected metric=min or metric=max, got {text!r}")])
    name, goal = (t.strip() for t in text.split("=", 1))
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", name):
        raise SpecError([("--best", f"not a metric name: {name!r}")])
    if goal not in ("min", "max"):
        raise SpecError([("--best", f"goal must be min or max (got {goal!r})")])
    return Objective(name, goal)


def parse_where(text: str) -> tuple[Constraint, ...]:
    """Constraints ``name op number [and name op number ...]``; anything else is a SpecError."""
    tokens: list[tuple[str, str]] = []
    pos, text_s = 0, text.strip()
    while pos < len(text_s):
        m = _TOKEN.match(text_s, pos)
        if not m or m.end() == pos:
            raise SpecError(
                [("--where", f"cannot read {text_s[pos:]!r} in {text!r} (expected name op number [and ...])")]
            )
        kind = m.lastgroup
        value = m.group(kind)
        if kind == "name" and value.lower() == "and":
            kind = "and"
        tokens.append((kind, value))
        pos = m.end()
        while pos < len(text_s) and text_s[pos].isspace():
            pos += 1
    if not tokens:
        raise SpecError([("--where", "empty constraint")])
    constraints = []
    i = 0
    while True:
        chunk = tokens[i : i + 3]
        if [k for k, _ in chunk] != ["name", "op", "num"]:
            got = " ".join(v for _, v in chunk) or "nothing"
            raise SpecError([("--where", f"expected name op number, got {got!r} in {text!r}")])
        value = float(chunk[2][1])
        if not math.isfinite(value):
            raise SpecError([("--where", f"the number in {text!r} must be finite")])
        constraints.append(Constraint(chunk[0][1], chunk[1][1], value))
        i += 3
        if i == len(tokens):
            return tuple(constraints)
        if tokens[i][0] != "and":
            raise SpecError(
                [("--where", f"expected 'and' after {chunk[0][1]} {chunk[1][1]} {chunk[2][1]}, got {tokens[i][1]!r}")]
            )
        i += 1
        if i == len(tokens):
            raise SpecError([("--where", f"{text!r} ends with 'and'")])


def resolve_column(name: str, columns: Sequence[str]) -> str:
    """The column a name means: itself, or the unique ``<stage>.<name>`` column."""
    if name in columns:
        return name
    suffixed = [c for c in columns if c.endswith("." + name)]
    if len(suffixed) == 1:
        return suffixed[0]
    if len(suffixed) > 1:
        raise SpecError([(name, f"ambiguous, matches {', '.join(suffixed)}")])
    import difflib

    close = difflib.get_close_matches(name, list(columns), n=1, cutoff=0.6)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise SpecError([(name, f"not a metric or swept value of this sweep{hint}")])


def check_names(objective: Objective | None, constraints: Sequence[Constraint], columns: Sequence[str]) -> None:
    """Raise one SpecError listing every name that is not a column."""
    problems = []
    for name in ([objective.metric] if objective else []) + [c.name for c in constraints]:
        try:
            resolve_column(name, columns)
        except SpecError as exc:
            problems.extend((f"--best/--where {p}", m) for p, m in exc.problems)
    if problems:
        raise SpecError(problems)


def _numeric(series: pd.Series) -> np.ndarray:
    return pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)


def select_best(frame: pd.DataFrame, objective: Objective, constraints: Sequence[Constraint] = ()) -> Selection:
    """The completed point with the smallest (min) or largest (max) objective meeting every constraint.

    Ties go to the lowest point index; NaN objective values are never chosen.
    """
    check_names(objective, constraints, list(frame.columns))
    ok = (frame["status"] == "complete").to_numpy()
    candidates = int(ok.sum())
    feasible = ok.copy()
    for c in constraints:
        values = _numeric(frame[resolve_column(c.name, list(frame.columns))])
        with np.errstate(invalid="ignore"):
            feasible &= np.isfinite(values) & OPS[c.op](values, c.value)
    target = _numeric(frame[resolve_column(objective.metric, list(frame.columns))])
    usable = feasible & np.isfinite(target)
    if not usable.any():
        return Selection(objective, tuple(constraints), candidates, int(feasible.sum()), None, None, None, {})
    score = np.where(usable, target if objective.goal == "min" else -target, np.inf)
    k = int(np.argmin(score))  # first index among ties
    row = {c: _plain(v) for c, v in frame.iloc[k].items()}
    return Selection(
        objective,
        tuple(constraints),
        candidates,
        int(feasible.sum()),
        int(frame["point"].iloc[k]),
        str(frame["run_id"].iloc[k]),
        float(target[k]),
        row,
    )


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
