"""The names a sweep's `--best`, `--where` and `--metric` may use, and what each one means.

A sweep table's columns are the swept spec paths, ``verdict``, one ``stage.metric`` column per
metric (stage-qualified: analytic and mechanism both write ``k_total_min``) and one
``check.stage.check`` column per check (pass | warn | fail). A bare metric name is accepted when
exactly one stage writes it; one that two stages write is a usage error naming both.

Names are checked twice. Before any point runs, against what the stages are known to write (a
`Catalogue.declared`): the names in the ``Metric(...)`` and ``Check(...)`` calls of each stage's
module, read from its source (literal names exactly, f-string names as patterns), and the names in
the cache entries the stage has already written. That catches a misspelling and a shared bare name
in well under a second. A stage that builds some names from variables (the calibration writes one
metric per actuator parameter) cannot be listed completely that way: a name that matches nothing
and is close to nothing known is then accepted provisionally, and checked again on the first point
that finishes and on the finished table (`Catalogue.of_table`), where every name is known.
"""

from __future__ import annotations

import ast
import difflib
import importlib
import importlib.util
import inspect
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.tracking import store

VERDICT = "verdict"
VERDICTS = ("feasible", "warnings", "infeasible")
CHECK_STATUSES = ("pass", "warn", "fail")
CHECK_PREFIX = "check."
CACHE_ENTRIES_READ = 5  # per stage: recent entries whose metric names complete what the source shows
_CLOSE = 0.75  # difflib ratio above which an unknown name is taken for a misspelling of a known one


def metric_column(stage: str, metric: str) -> str:
    return f"{stage}.{metric}"


def check_column(stage: str, check: str) -> str:
    return f"{CHECK_PREFIX}{stage}.{check}"


@dataclass
class Names:
    """The names one stage writes: known exactly, as patterns, and whether others may exist."""

    exact: set[str] = field(default_factory=set)
    patterns: list[re.Pattern[str]] = field(default_factory=list)
    open: bool = False  # some names are built from variables the source does not show

    def has(self, name: str) -> bool:
        return name in self.exact or any(p.fullmatch(name) for p in self.patterns)


@dataclass(frozen=True)
class Resolved:
    column: str
    kind: str  # metric | check | param | verdict
    provisional: bool = False  # accepted before the stages ran; checked again on their results


@dataclass
class Catalogue:
    metrics: dict[str, Names]  # by stage, in registry order
    checks: dict[str, Names]
    params: tuple[str, ...]

    # -- building ---------------------------------------------------------------------------

    @classmethod
    def declared(cls, stages: Sequence, params: Sequence[str], cache_root: Path | None = None) -> Catalogue:
        """What the selected stages are known to write, before any of them runs (see the module docstring)."""
        metrics, checks = {}, {}
        for stage in stages:
            m, c = Names(), Names()
            for module in _stage_modules(stage):
                found_m, found_c = _declared_in(module)
                for mine, found in ((m, found_m), (c, found_c)):
                    mine.exact |= found.exact
                    mine.patterns += found.patterns
                    mine.open |= found.open
            if cache_root is not None:
                for name in _cached_metric_names(cache_root, stage.name):
                    m.exact.add(name)
            if not m.exact and not m.patterns:
                m.open = True  # a stage double or a module that builds its metrics elsewhere
            metrics[stage.name], checks[stage.name] = m, c
        return cls(metrics, checks, tuple(params))

    @classmethod
    def of_table(cls, columns: Iterable[str], params: Sequence[str]) -> Catalogue:
        """Every name of a sweep table: nothing is provisional."""
        metrics: dict[str, Names] = {}
        checks: dict[str, Names] = {}
        for col in columns:
            if col in params or "." not in col:
                continue
            if col.startswith(CHECK_PREFIX):
                stage, _, check = col[len(CHECK_PREFIX):].partition(".")
                checks.setdefault(stage, Names()).exact.add(check)
            else:
                stage, _, metric = col.partition(".")
                metrics.setdefault(stage, Names()).exact.add(metric)
        return cls(metrics, checks, tuple(params))

    def add_results(self, metrics: Iterable[tuple[str, str]], checks: Iterable[tuple[str, str]]) -> None:
        """Names a finished point wrote: they are certain (the first point to finish adds its own)."""
        for stage, name in metrics:
            self.metrics.setdefault(stage, Names()).exact.add(name)
        for stage, name in checks:
            self.checks.setdefault(stage, Names()).exact.add(name)

    # -- resolving --------------------------------------------------------------------------

    def resolve(self, name: str) -> Resolved:
        """The column a name means, or SpecError (one problem, path = the name) saying why not."""
        if name == VERDICT:
            return Resolved(VERDICT, "verdict")
        if name in self.params:
            return Resolved(name, "param")
        if name.startswith(CHECK_PREFIX):
            return self._check(name)
        stage, dot, metric = name.partition(".")
        if dot and stage in self.metrics:
            names = self.metrics[stage]
            if names.has(metric):
                return Resolved(metric_column(stage, metric), "metric")
            if names.open and not self._close(metric, [stage]):
                return Resolved(metric_column(stage, metric), "metric", provisional=True)
            raise SpecError([(name, f"not a metric of the {stage} stage{self._hint(metric, [stage])}")])
        if dot:
            hint = self._hint(name, list(self.metrics), qualified_only=True)
            raise SpecError([(name, f"not a swept value or a stage's metric of this sweep{hint or self._param_hint(name)}")])
        writers = [s for s, names in self.metrics.items() if names.has(name)]
        if len(writers) == 1:
            return Resolved(metric_column(writers[0], name), "metric", provisional=any(self.metrics[s].open for s in self.metrics if s != writers[0]))
        if len(writers) > 1:
            both = ", ".join(metric_column(s, name) for s in writers)
            raise SpecError([(name, f"{len(writers)} stages write this metric: {both} (name one)")])
        open_stages = [s for s, names in self.metrics.items() if names.open]
        if open_stages and not self._close(name, list(self.metrics)):
            return Resolved(name, "metric", provisional=True)  # which stage writes it is known once one has run
        raise SpecError([(name, f"not a metric or swept value of this sweep{self._hint(name, list(self.metrics)) or self._param_hint(name)}")])

    def _check(self, name: str) -> Resolved:
        stage, dot, check = name[len(CHECK_PREFIX):].partition(".")
        if not dot or stage not in self.checks:
            known = ", ".join(self.checks) or "none"
            raise SpecError([(name, f"a check column is check.<stage>.<check> of a stage of this sweep ({known})")])
        names = self.checks[stage]
        if names.has(check):
            return Resolved(check_column(stage, check), "check")
        if names.open or not (names.exact or names.patterns):
            # checks are written by the stages as they judge the design; none declared is not none written
            return Resolved(check_column(stage, check), "check", provisional=True)
        close = difflib.get_close_matches(check, sorted(names.exact), n=2, cutoff=0.6)
        hint = f" (did you mean {_or(check_column(stage, c) for c in close)}?)" if close else f" (it has: {', '.join(sorted(names.exact))})"
        raise SpecError([(name, f"not a check of the {stage} stage{hint}")])

    def _known(self, stages: Sequence[str]) -> dict[str, list[str]]:
        """bare name -> the stages that write it exactly."""
        out: dict[str, list[str]] = {}
        for s in stages:
            for n in sorted(self.metrics.get(s, Names()).exact):
                out.setdefault(n, []).append(s)
        return out

    def _close(self, name: str, stages: Sequence[str]) -> list[str]:
        return difflib.get_close_matches(name, list(self._known(stages)), n=3, cutoff=_CLOSE)

    def _hint(self, name: str, stages: Sequence[str], qualified_only: bool = False) -> str:
        known = self._known(stages)
        if qualified_only:
            columns = [metric_column(s, n) for n, ss in known.items() for s in ss]
            close = difflib.get_close_matches(name, columns, n=1, cutoff=0.6)
            return f" (did you mean {_or(close)}?)" if close else ""
        close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)  # the closest name, in every stage that writes it
        return f" (did you mean {_or(metric_column(s, n) for n in close for s in known[n])}?)" if close else ""

    def _param_hint(self, name: str) -> str:
        close = difflib.get_close_matches(name, list(self.params), n=1, cutoff=0.6)
        if close:
            return f" (did you mean '{close[0]}'?)"
        return f" (swept: {', '.join(self.params)})" if "." in name and self.params else ""


def _or(items: Iterable[str]) -> str:
    quoted = [f"'{i}'" for i in items]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def check_names(catalogue: Catalogue, named: Sequence[tuple[str, str]]) -> dict[str, Resolved]:
    """Resolve every (option, name) at once: one SpecError listing every problem (``--best name: why``)."""
    out, problems = {}, []
    for option, name in named:
        try:
            out[name] = catalogue.resolve(name)
        except SpecError as exc:
            problems.extend((f"{option} {p}", m) for p, m in exc.problems)
    if problems:
        raise SpecError(problems)
    return out


# ----------------------------------------------------------------------------------------------
# What a stage's source says it writes


def _stage_modules(stage) -> list[str]:
    """The stage's own module, by the layout every stage follows pnsa_cli/stages/<name>.py (a stage double in the
    tests wraps that module's run, so its own module writes no names), and the stage helpers they import (e.g.
    stages/codesign_outputs.py, which builds the codesign stage's metrics)."""
    from pnsa_cli.pipeline import code

    mods = [stage.run.__module__]
    own = f"pnsa_cli.stages.{stage.name}"
    if own not in mods and importlib.util.find_spec(own) is not None:
        mods.append(own)
    for m in list(mods):
        if m.startswith("pnsa_cli."):
            mods += [h for h in code.closure(m) if h.startswith("pnsa_cli.stages.") and h not in mods]
    return mods


def _declared_in(module: str) -> tuple[Names, Names]:
    path = inspect.getsourcefile(importlib.import_module(module))
    tree = ast.parse(store.read_text(path)) if path else ast.Module(body=[], type_ignores=[])
    found = {"Metric": Names(), "Check": Names()}
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func.id if isinstance(node.func, ast.Name) else node.func.attr if isinstance(node.func, ast.Attribute) else None
        if func not in found:
            continue
        arg = node.args[0] if node.args else next((k.value for k in node.keywords if k.arg == "name"), None)
        names = found[func]
        if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
            names.exact.add(arg.value)
        elif isinstance(arg, ast.JoinedStr):
            parts = [re.escape(v.value) if isinstance(v, ast.Constant) else ".+?" for v in arg.values]
            names.patterns.append(re.compile("".join(parts)))
        else:
            names.open = True
    return found["Metric"], found["Check"]


def _cached_metric_names(cache_root: Path, stage: str) -> set[str]:
    """Metric names in the stage's most recent cache entries (what it wrote before, e.g. in other runs)."""
    folder = cache_root / stage
    if not folder.is_dir():
        return set()
    entries = sorted((p for p in folder.iterdir() if not p.name.startswith(".") and (p / "stage.json").is_file()),
                     key=lambda p: p.stat().st_mtime, reverse=True)[:CACHE_ENTRIES_READ]
    names: set[str] = set()
    for entry in entries:
        try:
            names |= {str(m["name"]) for m in store.read_json(entry / "stage.json").get("metrics", [])}
        except (KeyError, TypeError, ValueError, StoreError):
            continue
    return names
