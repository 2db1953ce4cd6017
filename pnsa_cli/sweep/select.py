"""Picking a design from a sweep: `--best metric=min|max` among points meeting `--where` constraints.

Constraints use a tiny grammar, parsed here and never evaluated as Python::

    constraint := name op value ( "and" name op value )*
    op         := "<" | "<=" | ">" | ">=" | "==" | "!="
    name       := a metric column, a swept path, verdict or check.<stage>.<check> (letters, digits, _ and .)
    value      := decimal literal, optional exponent (1e-3, -0.5, 2), or a word for verdict
                  (feasible | warnings | infeasible) and check columns (pass | warn | fail), with == or !=

A name means a column of sweep.parquet (pnsa_cli/sweep/names.py): a metric, stage-qualified
(``mechanism.k_total_min``) or bare when a single stage writes it, a swept spec path, ``verdict``
or a check. A point whose value is missing or NaN fails every constraint on it. Candidates are the
points whose run completed and whose design is not infeasible (`any_verdict` includes those too).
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
from pnsa_cli.sweep.names import CHECK_PREFIX, CHECK_STATUSES, VERDICT, VERDICTS, Catalogue, check_names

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
    """name op value, e.g. analytic.q_m0_analytic > 0.4, or verdict == feasible."""

    name: str
    op: str
    value: float | str

    def text(self) -> str:
        return f"{self.name} {self.op} {self.value if isinstance(self.value, str) else format(self.value, 'g')}"


@dataclass(frozen=True)
class Selection:
    """The chosen point, or None when no candidate meets the constraints.

    completed  -- points whose run completed
    infeasible -- of those, designs judged infeasible: left out unless `any_verdict`
    candidates -- completed points taken into account; feasible -- those meeting every constraint
    column     -- the sweep.parquet column the objective named (stage-qualified)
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
    column: str = ""
    completed: int = 0
    infeasible: int = 0
    any_verdict: bool = False
    run_error: str = ""  # why the chosen point has no run (its run, made after a sweep without --runs, failed)

    def to_json(self) -> dict[str, Any]:
        return {
            "best": self.objective.text(),
            "column": self.column,
            "where": [c.text() for c in self.constraints],
            "verdicts": "any" if self.any_verdict else "not infeasible",
            "completed": self.completed,
            "infeasible_left_out": 0 if self.any_verdict else self.infeasible,
            "candidates": self.candidates,
            "feasible": self.feasible,
            "point": self.point,
            "run_id": self.run_id,
            **({"run_error": self.run_error} if self.run_error else {}),
            "value": self.value,
            "row": self.row,
        }

    def among(self) -> str:
        """Which points were considered, in words: what `--best` says about the verdicts."""
        if self.any_verdict:
            return f"among all {self.completed} completed points (--any-verdict)"
        if self.infeasible:
            return (f"among the {self.candidates} of {self.completed} completed points that are not infeasible"
                    f" (--any-verdict includes the {self.infeasible} infeasible)")
        return f"among the {self.candidates} completed points (none infeasible)"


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
    """Constraints ``name op value [and name op value ...]``; anything else is a SpecError."""
    tokens: list[tuple[str, str]] = []
    pos, text_s = 0, text.strip()
    while pos < len(text_s):
        m = _TOKEN.match(text_s, pos)
        if not m or m.end() == pos:
            raise SpecError(
                [("--where", f"cannot read {text_s[pos:]!r} in {text!r} (expected name op value [and ...])")]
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
        kinds = [k for k, _ in chunk]
        if kinds not in (["name", "op", "num"], ["name", "op", "name"]):
            got = " ".join(v for _, v in chunk) or "nothing"
            raise SpecError([("--where", f"expected name op number, got {got!r} in {text!r}")])
        name, op, raw = chunk[0][1], chunk[1][1], chunk[2][1]
        constraints.append(Constraint(name, op, _where_value(name, op, raw, kinds[2] == "num", text)))
        i += 3
        if i == len(tokens):
            return tuple(constraints)
        if tokens[i][0] != "and":
            raise SpecError([("--where", f"expected 'and' after {name} {op} {raw}, got {tokens[i][1]!r}")])
        i += 1
        if i == len(tokens):
            raise SpecError([("--where", f"{text!r} ends with 'and'")])


def _where_value(name: str, op: str, raw: str, number: bool, text: str) -> float | str:
    """A constraint's value: a finite number, or one of the words a verdict or check column holds."""
    words = VERDICTS if name == VERDICT else CHECK_STATUSES if name.startswith(CHECK_PREFIX) else None
    if words is not None:
        if number or raw not in words:
            raise SpecError([("--where", f"{name} is one of {', '.join(words)} (got {raw!r} in {text!r})")])
        if op not in ("==", "!="):
            raise SpecError([("--where", f"{name} compares with == or != (got {op!r} in {text!r})")])
        return raw
    if not number:
        raise SpecError([("--where", f"expected name op number, got {name} {op} {raw!r} in {text!r}")])
    value = float(raw)
    if not math.isfinite(value):
        raise SpecError([("--where", f"the number in {text!r} must be finite")])
    return value


def _numeric(series: pd.Series) -> np.ndarray:
    return pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)


def select_best(
    frame: pd.DataFrame,
    objective: Objective,
    constraints: Sequence[Constraint] = (),
    params: Sequence[str] = (),
    any_verdict: bool = False,
) -> Selection:
    """The completed point with the smallest (min) or largest (max) objective meeting every constraint.

    Infeasible designs are left out unless `any_verdict`. Ties go to the lowest point index; NaN
    objective values are never chosen. Names are resolved against the table's own columns, so every
    problem here is certain (see pnsa_cli/sweep/names.py).
    """
    catalogue = Catalogue.of_table(frame.columns, params)
    named = [("--best", objective.metric)] + [("--where", c.name) for c in constraints]
    columns = {name: r.column for name, r in check_names(catalogue, named).items()}
    ok = (frame["status"] == "complete").to_numpy().copy()  # pandas may hand out a read-only view
    completed = int(ok.sum())
    verdicts = frame[VERDICT].astype(str).to_numpy() if VERDICT in frame.columns else np.full(len(frame), "")
    infeasible = int((ok & (verdicts == "infeasible")).sum())
    if not any_verdict:
        ok &= verdicts != "infeasible"
    candidates = int(ok.sum())
    feasible = ok.copy()
    for c in constraints:
        col = frame[columns[c.name]]
        if isinstance(c.value, str):
            feasible &= OPS[c.op](col.astype(str).to_numpy(), c.value)
            continue
        values = _numeric(col)
        with np.errstate(invalid="ignore"):
            feasible &= np.isfinite(values) & OPS[c.op](values, c.value)
    column = columns[objective.metric]
    target = _numeric(frame[column])
    usable = feasible & np.isfinite(target)
    common = {"column": column, "completed": completed, "infeasible": infeasible, "any_verdict": any_verdict}
    if not usable.any():
        return Selection(objective, tuple(constraints), candidates, int(feasible.sum()), None, None, None, {}, **common)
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
        **common,
    )


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
