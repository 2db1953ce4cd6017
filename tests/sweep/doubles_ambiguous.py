"""A registry of tests/sweep/doubles.py where two stages write a metric `a`, one under a name its
source does not show: the bare name `a` is found ambiguous only once a point has run.

Its own module, so that the other doubles' names stay readable from their source.
"""

from __future__ import annotations

import dataclasses

from pnsa_cli.results import Metric
from tests.sweep.doubles import STAGES as JUDGED
from tests.sweep.doubles import judged_analytic

REGISTRY = "tests.sweep.doubles_ambiguous:STAGES"


def analytic_writing_a(spec, inputs, progress):
    """The judged analytic stage, also writing the lever arm as `a` (the calibration writes `a` too)."""
    output = judged_analytic(spec, inputs, progress)
    name = "a"  # a variable: pnsa_cli/sweep/names.py cannot read it, so `a` is unknown until the stage has run
    output.metrics.append(Metric(name, spec.actuator.a, "m", "the lever arm, again"))
    return output


STAGES = tuple(dataclasses.replace(s, run=analytic_writing_a, reads=(*s.reads, "actuator.a")) if s.name == "analytic" else s for s in JUDGED)
