"""Stage registries for the runner tests: the real stages with an analytic stage that fails on purpose.

Named as ``tests.pipeline.doubles:<NAME>`` with `pnsa run --registry` (or passed as `stages=` to
run_spec), so no test swaps the real registry.
"""

from __future__ import annotations

import dataclasses

from pnsa_cli.errors import NumericsError
from pnsa_cli.pipeline import graph


def boom_numerics(spec, inputs, progress):
    raise NumericsError("leaf spring has no active length left at q_m = 1")


def boom_bug(spec, inputs, progress):
    raise ZeroDivisionError("division by zero on purpose")


def interrupted(spec, inputs, progress):
    raise KeyboardInterrupt("signal 15")  # what main's SIGTERM handler raises


def edited_analytic(spec, inputs, progress):
    """The real analytic stage, run from another module: what editing pnsa_cli/stages/analytic.py looks like
    to the cache (the stage's code hash changes, its numbers do not)."""
    from pnsa_cli.stages import analytic

    return analytic.run(spec, inputs, progress)


def undeclared_read(spec, inputs, progress):
    """The real analytic stage after reading a value outside its `reads` (the calibration's targets)."""
    from pnsa_cli.stages import analytic

    spec.calibration.targets  # noqa: B018 (the read is the point)
    return analytic.run(spec, inputs, progress)


def with_analytic(**changes) -> tuple:
    return tuple(dataclasses.replace(s, **changes) if s.name == "analytic" else s for s in graph.STAGES)


BOOM_NUMERICS = with_analytic(run=boom_numerics)
BOOM_FIGURES = with_analytic(figures="tests.pipeline.boom_figures")
BOOM_BUG = with_analytic(run=boom_bug)
INTERRUPTED = with_analytic(run=interrupted)
EDITED_ANALYTIC = with_analytic(run=edited_analytic)
UNDECLARED_READ = with_analytic(run=undeclared_read)
