"""A stage registry for the sweep and run-management tests: the real stages, with an analytic stage
that fails on purpose and judges its design with two checks, and a calibration stage with one check.

A point whose actuator.cam.k_c equals FAIL_K_C raises NumericsError inside the analytic stage, as a
solver failure would, to test that a failed point is recorded and does not stop the others (the
analytic closed forms never fail for valid specs). The checks give the verdicts their three values
from the small spec's closed forms (a = 0.0286 m): k_a(0, 0) = k_total_min is +1.31 Nm/rad at
k_c = 15000 N/m (no negative stiffness: `fail`, infeasible), -1.01 and -3.34 at 20000 and 25000
(feasible), -5.67 at 30000 (softer than WARN_BELOW: `warn`). The calibration warns when the lever
arm a exceeds LONG_ARM (so a point that fails in the analytic stage still has a check and a verdict
from the stage before). Sweeps name it as
``tests.sweep.doubles:STAGES`` (the points run in worker processes, which import it by that name);
its code hash differs from the real stage's, so its cache entries never mix with real ones.
"""

from __future__ import annotations

import dataclasses

from pnsa_cli.errors import NumericsError
from pnsa_cli.pipeline import graph
from pnsa_cli.results import Check
from pnsa_cli.stages import analytic, calibration

FAIL_K_C = 12345.0  # N/m; the analytic double fails on this value (injected failure)
LONG_ARM = 0.035  # m; the calibration double warns above this lever arm a
WARN_BELOW = -5.0  # Nm/rad; a k_total_min below this warns
REGISTRY = "tests.sweep.doubles:STAGES"


def judged_analytic(spec, inputs, progress):
    if spec.actuator is not None and spec.actuator.cam.k_c == FAIL_K_C:
        raise NumericsError(f"injected test failure at actuator.cam.k_c = {FAIL_K_C:g} N/m")
    output = analytic.run(spec, inputs, progress)
    k = output.metric("k_total_min")
    output.checks = [
        Check("negative_stiffness", "pass" if k < 0 else "fail", f"k_a(0, 0) = {k:.3g} Nm/rad [must be < 0]", k, 0.0, "Nm/rad"),
        Check("stiffness_margin", "warn" if k < WARN_BELOW else "pass", f"k_a(0, 0) = {k:.3g} Nm/rad", k, WARN_BELOW, "Nm/rad"),
    ]
    return output


def judged_calibration(spec, inputs, progress):
    output = calibration.run(spec, inputs, progress)
    a = spec.actuator.a
    output.checks = [Check("lever_arm_compact", "warn" if a > LONG_ARM else "pass", f"a = {a:g} m", a, LONG_ARM, "m")]
    return output


DOUBLES = {"analytic": judged_analytic, "calibration": judged_calibration}
READS = {"analytic": ("actuator.cam.k_c",)}  # what a double reads beyond its stage (a run sees only its reads)
STAGES = tuple(dataclasses.replace(s, run=DOUBLES[s.name], reads=(*s.reads, *READS.get(s.name, ()))) if s.name in DOUBLES else s
               for s in graph.STAGES)  # fmt: skip

