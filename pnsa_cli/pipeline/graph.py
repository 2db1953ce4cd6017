"""The stage registry: one visible list of stages, what a spec selects from it, and the cache keys.

A stage's cache key hashes its name, its code (its own module and every module of pnsa_cli it imports,
transitively, read from the source: numerics, tolerances, paper values, shared stage helpers; not the
spec's models, errors, result containers or figures), the resolved spec values it reads, and the keys of
the stages it needs. It does not hash its neighbours' code, its figure module
or the spec module's prose. Changing one spec value therefore reruns exactly the stages that read it
and those downstream; editing one stage's module reruns that stage and those downstream.

Figures have a key of their own: the stage's key and the source of its figure module. Editing a
figure module redraws the figures from the cached tables and recomputes nothing.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from collections.abc import Sequence
from functools import cache
from typing import Any

from pnsa_cli import __version__
from pnsa_cli.errors import SpecError
from pnsa_cli.pipeline import code
from pnsa_cli.results import CHECKS_TABLE
from pnsa_cli.spec import Spec, section_values
from pnsa_cli.spec.share import share
from pnsa_cli.stages import analytic, calibration, codesign, dynamics, emulation, mechanism, spool, task, tasks, validate
from pnsa_cli.stages.common import Stage

# The registry, in dependency order: a stage comes after every stage it needs.
STAGES: tuple[Stage, ...] = (
    calibration.STAGE,
    analytic.STAGE,
    mechanism.STAGE,
    dynamics.STAGE,
    task.STAGE,
    codesign.STAGE,
    tasks.STAGE,
    spool.STAGE,
    emulation.STAGE,
    validate.STAGE,
)

Registry = Sequence[Stage]


def resolve_registry(ref: str) -> Registry:
    """A registry named as ``module:attribute`` (the default ``pnsa_cli.pipeline.graph:STAGES``).

    Sweep points run in worker processes and are sent there as plain data, so they name their
    registry instead of carrying it; tests name a registry of stage doubles this way.
    """
    module, _, attr = ref.partition(":")
    registry = getattr(importlib.import_module(module), attr)
    if not all(isinstance(s, Stage) for s in registry):
        raise TypeError(f"{ref} is not a sequence of Stage")
    return tuple(registry)


def registry_option(ref: str) -> Registry:
    """resolve_registry for a command-line option: a bad name is a usage error naming the option."""
    try:
        return resolve_registry(ref)
    except (ImportError, AttributeError, TypeError, ValueError) as exc:
        raise SpecError([("--registry", f"{ref!r} names no list of stages ({exc})")]) from None


def by_name(registry: Registry = STAGES) -> dict[str, Stage]:
    return {s.name: s for s in registry}


def select(spec: Spec, registry: Registry = STAGES) -> list[Stage]:
    """The stages a spec asks for, with everything they need, in registry (dependency) order."""
    return [s for s in registry if s.name in selected_names(spec.stages, lambda section: getattr(spec, section, None), registry)]


def warnings(spec: Spec, overrides: list[str], registry: Registry = STAGES) -> list[str]:
    """What the selected stages want the user to know before they run (`Stage.warn`)."""
    return [line for s in select(spec, registry) if s.warn is not None for line in s.warn(spec, overrides)]


def selected_names(stages: list[str] | None, section: Any, registry: Registry = STAGES) -> set[str]:
    """Names of the stages `stages:` asks for (or whose section is present), closed over `needs`.

    section(name) -> the section's value or None; works on a parsed Spec and on raw spec data alike.
    """
    table = by_name(registry)
    wanted = {n for n in stages if n in table} if stages is not None else {s.name for s in registry if section(s.section) is not None}
    frontier = list(wanted)
    while frontier:
        for need in table[frontier.pop()].needs:
            if need not in wanted:
                wanted.add(need)
                frontier.append(need)
    return wanted


def produced_tables(stage: Stage) -> tuple[str, ...]:
    """The tables a stage writes: its own, and the verdict checks every stage has."""
    return (*stage.tables, CHECKS_TABLE)


def stage_code(stage: Stage) -> tuple[str, ...]:
    """The modules a stage runs and its key hashes: its module's import closure (pipeline/code.py)."""
    return code.closure(stage.run.__module__)


@cache
def _module_source(module: str) -> str:
    return code.source_path(module).read_text(encoding="utf-8")


@cache
def _hash_sources(modules: tuple[str, ...]) -> str:
    h = hashlib.sha256(__version__.encode())
    for module in modules:
        h.update(module.encode())
        h.update(_module_source(module).encode())
    return h.hexdigest()[:16]


def code_hash(stage: Stage) -> str:
    """Hash of the stage's own module and of every module it runs (its import closure)."""
    return _hash_sources(stage_code(stage))


def figure_hash(stage: Stage) -> str:
    return _hash_sources((stage.figures, "pnsa_cli.report.figures.common"))


def run_stage(stage: Stage, spec: Spec, inputs: dict[str, Any], progress: Any) -> Any:
    """A stage's output: its run on its share of the spec (the values its `reads` names, spec/share.py) and the outputs
    of the stages it needs."""
    return stage.run(share(spec, stage.reads, stage.name), {n: inputs[n] for n in stage.needs}, progress)


def draw_figures(stage: Stage, output: Any) -> dict[str, Any]:
    """{name: matplotlib Figure} of a stage's output, from its figure module's `draw`."""
    return importlib.import_module(stage.figures).draw(output)


def key_inputs(stage: Stage, spec: Spec, upstream_keys: dict[str, str]) -> dict[str, Any]:
    """Everything a stage's key is made of, kept in the manifest so `--explain` can say what changed."""
    return {
        "stage": stage.name,
        "code": code_hash(stage),
        "reads": section_values(spec, stage.reads),
        "upstream": {n: upstream_keys[n] for n in stage.needs},
    }


def cache_key(inputs: dict[str, Any]) -> str:
    blob = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def figure_key(stage: Stage, key: str) -> str:
    """Key of a stage's figures: its cache key and its figure module's source."""
    return hashlib.sha256(f"{key}:{figure_hash(stage)}".encode()).hexdigest()[:16]
