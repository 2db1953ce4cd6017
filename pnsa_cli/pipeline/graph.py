"""The stage registry: one visible list of stages, their inputs and outputs, and their cache keys.

A stage's cache key hashes its name, its code (the stage function, its figure function and the
numeric modules it names), the spec values it reads, and the keys of the stages it needs. Changing
one spec value therefore reruns exactly the stages that read it and those downstream of them.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import json
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from pnsa_cli import __version__
from pnsa_cli.pipeline import stages
from pnsa_cli.report import figures
from pnsa_cli.spec import Spec, section_values
from pnsa_cli.tracking.store import StageOutput

ProgressFactory = Callable[[str], Callable[[int, int], None]]


@dataclass(frozen=True)
class Stage:
    """One step of the pipeline.

    name      -- stage name, also the folder of its tables in a run
    run       -- function (spec, upstream outputs by stage name, progress factory) -> StageOutput
    figures   -- function (output, spec) -> {figure name: matplotlib Figure}
    section   -- the spec section that selects this stage when `stages:` is not given
    reads     -- spec paths whose resolved values enter the cache key
    needs     -- stages whose outputs this one consumes
    tables    -- the tables it produces (checked after it runs)
    code      -- numeric modules (or packages) whose source enters the cache key, with the stage's own
                 adapter and figure modules
    key_metrics -- metrics `pnsa runs` shows
    """

    name: str
    run: Callable[[Spec, dict[str, StageOutput], ProgressFactory], StageOutput]
    figures: Callable[[StageOutput, Spec], dict[str, Any]]
    section: str
    reads: tuple[str, ...]
    needs: tuple[str, ...]
    tables: tuple[str, ...]
    code: tuple[str, ...]
    key_metrics: tuple[str, ...] = ()


STAGES: list[Stage] = [
    Stage(
        name="calibration",
        run=stages.calibration,
        figures=figures.calibration_figures,
        section="actuator",
        reads=("actuator", "calibration"),
        needs=(),
        tables=("parameters", "targets"),
        code=("pnsa_cli.mechanisms",),
        key_metrics=("a", "e"),
    ),
    Stage(
        name="analytic",
        run=stages.analytic,
        figures=figures.analytic_figures,
        section="analytic",
        reads=("analytic",),
        needs=("calibration",),
        tables=("stiffness", "curves", "minimal", "reproduction"),
        code=("pnsa_cli.mechanisms.closed_form", "pnsa_cli.mechanisms.actuators", "pnsa_cli.mechanisms.pnsa"),
        key_metrics=("k_total_min", "q_m0_analytic"),
    ),
    Stage(
        name="mechanism",
        run=stages.mechanism,
        figures=figures.mechanism_figures,
        section="mechanism",
        reads=("mechanism",),
        needs=("calibration",),
        tables=("curves", "cam", "stiffness", "equilibria", "datasheet", "datasheet_curves", "reproduction"),
        code=("pnsa_cli.mechanisms",),
        key_metrics=("q_m0_exact", "q_eq_max"),
    ),
    Stage(
        name="dynamics",
        run=stages.dynamics,
        figures=figures.dynamics_figures,
        section="dynamics",
        reads=("dynamics",),
        needs=("calibration", "mechanism"),
        tables=("step", "sea_stability", "tasks", "reproduction"),
        code=("pnsa_cli.dynamics", "pnsa_cli.mechanisms.actuators"),
        key_metrics=("swing_max_flexion", "stance_peak_power"),
    ),
    Stage(
        name="codesign",
        run=stages.codesign,
        figures=figures.codesign_figures,
        section="codesign",
        reads=("robot", "task", "codesign"),
        needs=(),
        tables=("trajectory", "springs", "nodes", "table2", "lambda_sweep", "waypoints", "path", "limits", "reproduction"),
        # spec.py: resolve_velocity_limit turns codesign.velocity_limit into the bounds the stage uses
        code=("pnsa_cli.springs", "pnsa_cli.robot", "pnsa_cli.trajectory", "pnsa_cli.spec"),
        key_metrics=("cost_nonlinear_optimal", "saving_nonlinear_optimal"),
    ),
    Stage(
        name="spool",
        run=stages.spool,
        figures=figures.spool_figures,
        section="spool",
        reads=("spool", "robot"),
        needs=("codesign",),
        tables=("profiles", "validation"),
        code=("pnsa_cli.spool", "pnsa_cli.springs.hermite"),
        key_metrics=(),
    ),
]

BY_NAME = {s.name: s for s in STAGES}


def select(spec: Spec) -> list[Stage]:
    """The stages a spec asks for, with everything they need, in registry (dependency) order."""
    wanted = set(spec.stages) if spec.stages is not None else {s.name for s in STAGES if getattr(spec, s.section) is not None}
    frontier = list(wanted)
    while frontier:
        for need in BY_NAME[frontier.pop()].needs:
            if need not in wanted:
                wanted.add(need)
                frontier.append(need)
    return [s for s in STAGES if s.name in wanted]


@cache
def _module_source(module: str) -> str:
    mod = importlib.import_module(module)
    path = Path(inspect.getfile(mod))
    files = sorted(path.parent.glob("*.py")) if path.name == "__init__.py" else [path]
    return "\n".join(f.read_text(encoding="utf-8") for f in files)


@cache
def code_hash(stage_name: str) -> str:
    stage = BY_NAME[stage_name]
    h = hashlib.sha256(__version__.encode())
    # The whole adapter and figure modules, not only the two functions: the helpers they call count too.
    # tolerances.py holds the numerics' grid sizes and solver tolerances: a change there must rerun too
    for module in (stage.run.__module__, stage.figures.__module__, "pnsa_cli.tolerances", "pnsa_cli.errors", *stage.code):
        h.update(_module_source(module).encode())
    return h.hexdigest()[:16]


def key_inputs(stage: Stage, spec: Spec, upstream_keys: dict[str, str]) -> dict[str, Any]:
    """Everything a stage's key is made of, kept in the manifest so `--explain` can say what changed."""
    return {
        "stage": stage.name,
        "code": code_hash(stage.name),
        "reads": section_values(spec, stage.reads),
        "upstream": {n: upstream_keys[n] for n in stage.needs},
    }


def cache_key(inputs: dict[str, Any]) -> str:
    blob = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:20]
