"""What every stage shares: the `Stage` entry of the registry, and the helpers several stages use.

A stage is a thin adapter: it reads its spec section, hands plain floats and arrays to the
numerics, and returns a `StageOutput` (tables with units, metrics, notes, verdict checks). It reads
and writes no files, prints nothing and catches nothing; the runner does that.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import pandas as pd

from pnsa_cli.errors import DesignInfeasible
from pnsa_cli.papers import PaperNumber
from pnsa_cli.results import StageOutput, Table

if TYPE_CHECKING:
    from pnsa_cli.spec import Spec

ProgressFactory = Callable[[str], Callable[[int, int], None]]
T = TypeVar("T")


@dataclass(frozen=True)
class Stage:
    """One step of the pipeline, as the registry (pipeline/graph.py) lists it.

    name        -- stage name, also the folder of its tables in a run
    run         -- (spec, upstream outputs by stage name, progress factory) -> StageOutput
    figures     -- its figure module (report/figures/<name>.py), whose draw(output) -> {name: Figure}
                   draws from the output's tables alone; named, not imported, so that loading
                   the registry (every `pnsa` command) does not load matplotlib
    section     -- the spec section that selects this stage when `stages:` is not given
    reads       -- spec paths whose resolved values enter the cache key
    needs       -- stages whose outputs this one consumes
    tables      -- the tables it produces (checked after it runs)
    requires    -- spec sections besides its own that must be present when it runs
    check       -- optional (spec) -> [(field path, message)]: feasibility checks too costly for the
                   pure parse (a URDF to load, inverse kinematics), run by `validate` and `run`
    warn        -- optional (spec, --set overrides) -> [line]: what the user should know before the
                   run although the spec is valid (a value the stage will not use as given)
    key_metrics -- metrics `pnsa runs` shows
    """

    name: str
    run: Callable[[Spec, dict[str, StageOutput], ProgressFactory], StageOutput]
    figures: str
    section: str
    reads: tuple[str, ...]
    needs: tuple[str, ...]
    tables: tuple[str, ...]
    requires: tuple[str, ...] = ()
    check: Callable[[Spec], list[tuple[str, str]]] | None = None
    warn: Callable[[Spec, list[str]], list[str]] | None = None
    key_metrics: tuple[str, ...] = ()


def design_outcome(compute: Callable[[], T]) -> tuple[T | None, str | None]:
    """(result, None), or (None, why) when the design itself makes the computation impossible (DesignInfeasible:
    a load no slider position holds, a spool no spring can size). The one place a stage turns such an outcome
    into what its verdict reports; every other error still stops the run."""
    try:
        return compute(), None
    except DesignInfeasible as exc:
        return None, str(exc)


REPRODUCTION_KINDS = ("prediction", "fitted", "shape")


@dataclass(frozen=True)
class PaperValue:
    """One number of a paper that a stage reproduces.

    kind: "prediction" (computed, then compared: reproduced within `tolerance`, else differs), "fitted"
    (the calibration made it match, so agreement proves nothing), or "shape" (the paper gives too little
    to expect its number, e.g. unstated loads: compare the curve's shape). tolerance: relative to |paper|,
    or absolute in the value's unit where the paper's value is 0.
    """

    source: str  # "Braun 2018, C.5"
    quantity: str
    paper: float
    ours: float
    unit: str
    note: str = ""
    kind: str = "prediction"
    tolerance: float = 0.05

    def __post_init__(self) -> None:
        if self.kind not in REPRODUCTION_KINDS:
            raise ValueError(f"PaperValue.kind must be one of {REPRODUCTION_KINDS}, got {self.kind!r}")

    @classmethod
    def of(cls, number: PaperNumber, ours: float, note: str = "", quantity: str | None = None, kind: str = "prediction",
           tolerance: float = 0.05) -> PaperValue:
        """Our value beside a number of pnsa_cli.papers (its value, unit and source)."""
        return cls(number.source, quantity or number.quantity, number.value, ours, number.unit, note, kind, tolerance)

    @property
    def verdict(self) -> str:
        """reproduced | differs (predictions), fitted, or shape only."""
        if self.kind == "fitted":
            return "fitted"
        if self.kind == "shape":
            return "shape only"
        off = abs(self.ours - self.paper) / abs(self.paper) if self.paper != 0 else abs(self.ours - self.paper)
        return "reproduced" if off <= self.tolerance else "differs"


def reproduction_table(rows: list[PaperValue]) -> Table:
    """The rows a stage contributes to runs/reproduction.md: the paper's value, ours, the difference."""
    frame = pd.DataFrame(
        {
            "source": [r.source for r in rows],
            "quantity": [r.quantity for r in rows],
            "paper": pd.Series([r.paper for r in rows], dtype="float64"),
            "ours": pd.Series([r.ours for r in rows], dtype="float64"),
            "unit": [r.unit for r in rows],
            "abs_diff": pd.Series([r.ours - r.paper for r in rows], dtype="float64"),
            "rel_diff": pd.Series([(r.ours - r.paper) / abs(r.paper) if r.paper != 0 else np.nan for r in rows], dtype="float64"),
            "rel_diff_defined": pd.Series([r.paper != 0 for r in rows], dtype="bool"),  # NaN where the paper's value is 0
            "tolerance": pd.Series([r.tolerance for r in rows], dtype="float64"),
            "verdict": pd.Series([r.verdict for r in rows], dtype="str"),
            "note": [r.note for r in rows],
        }
    )
    units = {c: "" for c in frame.columns} | {
        "paper": "see unit",
        "ours": "see unit",
        "abs_diff": "see unit",
        "rel_diff": "1",
        "rel_diff_defined": "bool",
        "tolerance": "1 (relative), or the value's unit where the paper's value is 0",
        "verdict": "reproduced|differs|fitted|shape only",
    }
    return Table(frame, units, "numbers of the papers this stage reproduces")
