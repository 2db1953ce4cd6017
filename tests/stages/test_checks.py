"""Verdict checks (issue 13): every check's pass, warn and fail from small specs, with the numbers it names.

The stages run in this process on the parsed spec (no run folder): `stage_outputs` feeds each selected
stage its upstream outputs as the runner does. A check that cannot fail is a defect, so every check here
is driven to each status it can take by a change of the spec that a designer could make; the two checks
that only verify the numerics (velocity limits imposed by the optimiser, a convex cut outline) are driven
to fail through their builders with the inputs that would break them.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from pnsa_cli.pipeline import graph
from pnsa_cli.pipeline.load import point_data, validate
from pnsa_cli.pipeline.runner import verdict
from tests.conftest import REPO

SPECS = REPO / "tests" / "specs"


def _data(name: str) -> dict:
    return yaml.safe_load((SPECS / name).read_text())


def stage_outputs(data: dict, changes: dict | None = None) -> dict:
    """{stage: StageOutput} of the spec data with the dotted-path changes, every selected stage run in order."""
    for path, value in (changes or {}).items():
        node = data
        *parents, leaf = path.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    spec = validate(point_data(data, SPECS))
    outputs = {}
    for stage in graph.select(spec):
        outputs[stage.name] = graph.run_stage(stage, spec, outputs, lambda d: lambda a, b: None)
    return outputs


def check(outputs: dict, stage: str, name: str):
    found = [c for c in outputs[stage].checks if c.name == name]
    assert len(found) == 1, [c.name for c in outputs[stage].checks]
    return found[0]


# ----------------------------------------------------------------------------------------------
# The Braun stages

# tests/specs/braun_small.yaml without the calibration: a = 0.0873 m, e = 0.425 m, the paper fit's geometry
PAPER_FIT = {"calibration": None, "actuator.a": 0.0873, "actuator.e": 0.425}


@pytest.fixture(scope="module")
def paper_fit():
    return stage_outputs(_data("braun_small.yaml"), PAPER_FIT)


@pytest.fixture(scope="module")
def short_leaf():
    """Issue 13's design: L0 = 0.09 m, a = 0.03 m, e = 0.02 m, no calibration."""
    return stage_outputs(_data("braun_small.yaml"), {"calibration": None, "actuator.leaf.L0": 0.09, "actuator.a": 0.03, "actuator.e": 0.02})


@pytest.fixture(scope="module")
def calibrated():
    return stage_outputs(_data("braun_small.yaml"), {"stages": ["calibration"]})


def test_calibration_meets_its_targets_with_implausible_geometry(calibrated):
    met = check(calibrated, "calibration", "targets_met")
    assert met.status == "pass" and met.value <= met.limit == 0.1
    plausible = check(calibrated, "calibration", "geometry_plausible")
    # e = 0.425 m against 2 L0 = 0.154 m: warn, naming the length and its ratio to L0
    assert plausible.status == "warn" and plausible.value == pytest.approx(0.425, rel=0.02) and plausible.limit == pytest.approx(0.154)
    assert "e = 42" in plausible.message and "5.5 x L0" in plausible.message
    assert verdict({"calibration": [c.__dict__ for c in calibrated["calibration"].checks]})["status"] == "warnings"


def test_calibration_checks_pass_and_fail():
    data = _data("braun_small.yaml")
    loose = stage_outputs(copy.deepcopy(data), {"stages": ["calibration"], "calibration.plausible_length": 0.5})
    assert check(loose, "calibration", "geometry_plausible").status == "pass"
    # k_a(0, 0) = -10 Nm/rad cannot be reached within these bounds of a and e: the fit stops short of it
    data["calibration"]["targets"] = [{"name": "k_a_origin_qm_zero", "wanted": -10.0}]
    data["calibration"]["unknowns"] = [{"name": "a", "lower": 0.02, "upper": 0.04}]
    data["calibration"]["model"] = "analytic"
    missed = stage_outputs(data, {"stages": ["calibration"]})
    c = check(missed, "calibration", "targets_met")
    assert c.status == "fail" and c.value > c.limit and "k_a_origin_qm_zero reaches" in c.message and "against -10" in c.message


def test_analytic_negative_stiffness_and_softening(paper_fit):
    assert check(paper_fit, "analytic", "negative_stiffness_range").status == "pass"
    c4 = check(paper_fit, "analytic", "softening_below_q_m0")
    assert c4.status == "warn" and c4.value > 0 and "C.4 fails" in c4.message  # the prototype's (26) hardens near q_m0
    # a strong leaf tension: the origin is stable at every slider position (C.3 fails)
    stiff = stage_outputs(_data("braun_small.yaml"), {**PAPER_FIT, "actuator.extension_spring.F_e0": 400.0, "stages": ["analytic"]})
    c3 = check(stiff, "analytic", "negative_stiffness_range")
    assert c3.status == "warn" and c3.value > 0 and "C.3 fails" in c3.message
    assert check(stiff, "analytic", "softening_below_q_m0").status == "pass"


def test_analytic_softening_passes_for_a_cam_that_softens_enough():
    # a stiffer cam spring and a shorter lever: the cam's softening k_II3 < 0 dominates below q_m0 (= 0.997 here)
    out = stage_outputs(_data("braun_small.yaml"), {**PAPER_FIT, "actuator.a": 0.02, "actuator.cam.k_c": 60000.0, "stages": ["analytic"]})
    c4 = check(out, "analytic", "softening_below_q_m0")
    assert c4.status == "pass" and c4.value < 0


def test_mechanism_stable_equilibrium(paper_fit, short_leaf):
    ok = check(paper_fit, "mechanism", "stable_equilibrium_everywhere")
    assert ok.status == "pass" and ok.value == 0
    bad = check(short_leaf, "mechanism", "stable_equilibrium_everywhere")
    # issue 13: no stable equilibrium within the range below q_m = 0.163 (grid of 19 settings up to 0.9: 0.15 is the last)
    assert bad.status == "fail" and "q_m in [0, 0.15]" in bad.message and bad.value == 4
    eq = short_leaf["mechanism"].tables["equilibria"].frame
    beyond = eq[eq.beyond_range]
    assert len(beyond) and beyond.q_eq.isna().all() and not beyond.stable.any()
    assert eq[~eq.beyond_range].q_eq.abs().max() < 1.0 - 1e-6  # the range edge is never written as an equilibrium


def test_dynamics_leaving_the_range_is_a_design_outcome(paper_fit, short_leaf):
    assert check(paper_fit, "dynamics", "step_within_range").status == "pass"
    assert check(paper_fit, "dynamics", "swing_returns").status == "pass"
    step = check(short_leaf, "dynamics", "step_within_range")
    assert step.status == "fail" and 0 < step.value < 3.0 and "at t = " in step.message
    frame = short_leaf["dynamics"].tables["step"].frame
    pnsa = frame[frame.actuator == "pnsa"]
    assert not pnsa.in_range.iloc[-1] and pnsa[~pnsa.in_range].q.isna().all()
    assert pnsa[pnsa.in_range].t.max() <= step.value + 1e-12
    assert check(short_leaf, "dynamics", "swing_returns").status == "warn"


def test_a_stance_load_no_posture_holds_is_a_failed_check_and_the_stage_completes():
    """Regression (issue 22: such a spec exited 1 with a message naming no field). 10 kg at 0.5 m (m g l = 49 Nm/rad)
    on the knee without its stop: no slider position of the paper actuator holds it at q_m = 0.58. The stance
    task fails stance_posture naming the fields that would change it; the swing task still runs and is judged;
    the stance numbers are left out rather than written as NaN or as some edge value."""
    out = stage_outputs(_data("braun_small.yaml"), {**PAPER_FIT, "mechanism.unilateral": False, "dynamics.stance.mass": 10.0,
                                                    "dynamics.stance.com_distance": 0.5, "stages": ["dynamics"]})  # fmt: skip
    c = check(out, "dynamics", "stance_posture")
    assert c.status == "fail" and "dynamics.stance.slider.levels[0]" in c.message and "dynamics.stance.mass" in c.message
    assert check(out, "dynamics", "swing_within_range").status == "pass"
    names = {m.name for m in out["dynamics"].metrics}
    assert "swing_max_flexion" in names and not {n for n in names if n.startswith("stance_")}
    tasks = out["dynamics"].tables["tasks"].frame
    assert set(tasks.task) == {"swing"}
    assert verdict({"dynamics": [c.__dict__ | {"name": c.name} for c in out["dynamics"].checks]})["status"] == "infeasible"


def test_a_swing_past_the_map_tells_one_story(short_leaf):
    """Regression (issue 22: swing_within_range failed 'at q = 1 rad' while swing_returns said 'the knee never leaves
    the origin', and swing_max_flexion reported the map's edge, 1 rad, compared with the paper at -4.5 %)."""
    within, returns = check(short_leaf, "dynamics", "swing_within_range"), check(short_leaf, "dynamics", "swing_returns")
    assert within.status == "fail" and "(q = 1 rad)" in within.message  # the short leaf's knee runs off the map at 1 rad
    assert returns.status == "warn" and "never leaves the origin" not in returns.message
    assert "runs past the modelled deflection (1 rad" in returns.message
    assert "swing_max_flexion" not in {m.name for m in short_leaf["dynamics"].metrics}
    rep = short_leaf["dynamics"].tables["reproduction"].frame
    assert not rep.quantity.str.contains("flexion").any()


@pytest.mark.slow  # the small paper design run twice more through mechanism and dynamics
def test_limits_drive_pass_and_fail(paper_fit):
    """The same design against a roomy and a tight set of limits (values around what it needs)."""
    data = _data("braun_small.yaml")
    need = {c.name: c.value for c in paper_fit["dynamics"].checks}
    assert "drive_power_limit" not in need  # no limit given: not run
    metrics = {m.name: m.value for m in paper_fit["dynamics"].metrics}
    flex, deflection = metrics["swing_max_flexion"], metrics["stance_max_deflection"]
    power = max(metrics["stance_peak_power"], metrics["swing_peak_power"])
    hold = {m.name: m.value for m in paper_fit["mechanism"].metrics}
    for scale, status in ((1.2, "pass"), (0.8, "fail")):
        limits = {"slider_force": None, "drive_power": power * scale, "swing_flexion": flex / scale, "stance_deflection": deflection * scale}
        out = stage_outputs(copy.deepcopy(data), {**PAPER_FIT, "limits": limits})
        for name in ("drive_power_limit", "swing_flexion", "stance_deflection"):
            assert check(out, "dynamics", name).status == status, name
    force = max(np.abs(paper_fit["mechanism"].tables["datasheet_curves"].frame.hold_force))
    for scale, status in ((1.2, "pass"), (0.8, "fail")):
        out = stage_outputs(copy.deepcopy(data), {**PAPER_FIT, "limits": {"slider_force": force * scale}, "stages": ["mechanism"]})
        c = check(out, "mechanism", "slider_force_limit")
        assert c.status == status and c.value == pytest.approx(force)
    assert hold  # the mechanism metrics are there beside the checks


def test_minimal_model_table_says_what_the_modes_are(paper_fit):
    mn = paper_fit["analytic"].tables["minimal"].frame
    k3 = {m.name: m.value for m in paper_fit["analytic"].metrics}["minimal_k_3"]
    assert k3 > 0  # the prototype's reduced cubic hardens: no bounded equilibrium below q_m0
    below = mn.k_origin < 0
    assert (mn["mode"][below] == "unbounded").all() and not mn.stable[below].any() and mn.q_eq[below].isna().all()
    assert (mn["mode"][~below] == "stable_origin").all() and mn.stable[~below].all()


# ----------------------------------------------------------------------------------------------
# The Schmit stages


@pytest.fixture(scope="module")
def arm():
    return stage_outputs(_data("schmit_small.yaml"))


def test_codesign_checks_pass_on_the_small_arm(arm):
    for name in ("effort_limit", "velocity_limit", "joint_range", "stiffness_bounds", "stiffness_bounds_cooptimised", "sqp_converged"):
        assert check(arm, "codesign", name).status == "pass", name
    # the small spec's 3 rad/s yaw bound is nearly used up (0.98 at N_t = 20), never exceeded
    assert 0.9 < check(arm, "codesign", "velocity_limit").value <= 1.0 + 1e-6


def test_codesign_effort_and_convergence_fail():
    data = point_data(_data("schmit_small.yaml"), SPECS)
    peak = None
    out = stage_outputs(copy.deepcopy(data), {"stages": ["codesign"], "codesign.max_iterations": 2, "codesign.stiffness_constraint": None})
    c = check(out, "codesign", "sqp_converged")
    assert c.status == "fail" and c.value >= 1 and "nonlinear (optimal)" in c.message
    t2 = out["codesign"].tables["table2"].frame
    peak = t2[(t2.design == "nonlinear") & (t2.trajectory == "optimal")].peak_abs_u.to_numpy()
    # the same robot with the shoulder's effort limit below what the design needs
    data["robot"]["urdf_xml"] = data["robot"]["urdf_xml"].replace('effort="1000"', f'effort="{0.5 * peak.max():.6g}"')
    out = stage_outputs(data, {"stages": ["codesign"], "codesign.max_iterations": 2, "codesign.stiffness_constraint": None})
    c = check(out, "codesign", "effort_limit")
    assert c.status == "fail" and c.value > 1 and "N m" in c.message


def _revolute_robot(names):
    """What codesign._checks reads of a Robot, for revolute joints in [-1, 1] rad without effort limits."""
    import dataclasses

    n = len(names)
    fields = ["n", "joint_names", "joint_types", "effort_max", "q_lower", "q_upper", "effort_units", "velocity_units", "position_units"]
    return dataclasses.make_dataclass("Robot", fields)(
        n, tuple(names), ("revolute",) * n, np.full(n, np.inf), np.full(n, -1.0), np.full(n, 1.0), ("N m",) * n, ("rad/s",) * n, ("rad",) * n
    )


def test_velocity_and_range_checks_fail_on_a_trajectory_beyond_its_bounds():
    """The optimiser imposes (3) and the spring range; the checks verify it: fed a result whose peak speed exceeds
    its bound, and whose elbow leaves the URDF range (a codesign.spring_range wider than the joint limits), they fail."""

    from pnsa_cli.stages import codesign

    class Comp:
        def __init__(self, r, v_max):
            self.results, self.v_max, self._r = [r], v_max, r

        def get(self, trajectory, design):
            return self._r

    class R:
        design, trajectory, converged = "nonlinear", "optimal", True
        u = np.zeros((5, 3))
        q = np.array([[0.0, 0.0, 0.0], [0.0, 0.2, 1.3], [0.0, 0.0, 0.9], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        peak_speed = np.array([1.0, 2.5, 0.5])

    robot = _revolute_robot(("yaw", "shoulder", "elbow"))
    checks = {c.name: c for c in codesign._checks(Comp(R(), np.array([2.0, 2.0, 2.0])), robot, ("nonlinear", "optimal"), None, None)}
    v = checks["velocity_limit"]
    assert v.status == "fail" and v.value == pytest.approx(1.25) and "shoulder 2.5 > 2 rad/s" in v.message
    rng = checks["joint_range"]
    assert rng.status == "fail" and rng.value == pytest.approx(0.3) and "elbow by 0.3 rad" in rng.message
    assert checks["effort_limit"].status == "pass"  # no effort limit in the URDF: nothing to exceed


def test_spool_checks(arm):
    r = check(arm, "spool", "max_radius")
    # sized: variable (the default) bounds the variable spool; the constant counter spool comes out larger
    assert r.status == "fail" and r.value > 1 and "constant spool" in r.message
    assert check(arm, "spool", "outline_convex").status == "pass"
    assert check(arm, "spool", "torque_error").status == "pass"
    data = _data("schmit_small.yaml")
    for j in data["spool"]["joints"]:
        j["sized"] = "pair"
    out = stage_outputs(data, {"limits.cable_bend_radius": 1e-4, "limits.spool_torque_error": 1e-9})
    r = check(out, "spool", "max_radius")
    assert r.status == "pass" and r.value == pytest.approx(1.0, abs=1e-6)  # the larger spool reaches max_radius exactly
    assert check(out, "spool", "cable_bend_radius").status == "pass"
    assert check(out, "spool", "torque_error").status == "fail"  # 1e-9 of the peak is below the polygon's own error
    tight = min(float(np.min(np.hypot(p.x, p.y))) for p in [out["spool"].tables["profiles"].frame])
    out = stage_outputs(_data("schmit_small.yaml"), {"limits.cable_bend_radius": 10 * tight})
    c = check(out, "spool", "cable_bend_radius")
    assert c.status == "fail" and c.value < c.limit


def test_outline_convexity_check_sees_a_dent():
    from pnsa_cli.stages.spool import outline_concavity

    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    x, y = np.cos(t), np.sin(t)
    assert outline_concavity(x, y) <= 0
    x[10], y[10] = 0.5 * x[10], 0.5 * y[10]  # push one vertex inward
    assert outline_concavity(x, y) > 1e-3


def test_verdict_status_from_the_checks():
    p = {"name": "a", "status": "pass"}
    assert verdict({"s": [p]})["status"] == "feasible"
    assert verdict({"s": [p, {"name": "b", "status": "warn"}]}) == {"status": "warnings", "failed": [], "warned": ["s.b"], "checks": 2}
    v = verdict({"s": [{"name": "b", "status": "warn"}], "t": [{"name": "c", "status": "fail"}]})
    assert v["status"] == "infeasible" and v["failed"] == ["t.c"] and v["warned"] == ["s.b"]


def test_an_unconverged_comparison_design_warns_and_the_codesign_fails():
    import dataclasses

    from pnsa_cli.stages import codesign

    def result(design, converged):
        return dataclasses.make_dataclass("R", ["design", "trajectory", "converged", "u", "q", "peak_speed"])(
            design, "optimal", converged, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros(1)
        )

    class Comp:
        def __init__(self, results):
            self.results, self.v_max = results, None

        def get(self, trajectory, design):
            return next(r for r in self.results if r.design == design)

    robot = _revolute_robot(("j",))
    design = ("nonlinear", "optimal")
    status = {
        ok: next(c for c in codesign._checks(Comp([result("none", False), result("nonlinear", ok)]), robot, design, None, None)
                 if c.name == "sqp_converged").status
        for ok in (True, False)
    }  # fmt: skip
    assert status == {True: "warn", False: "fail"}


@pytest.mark.parametrize("unilateral", [True, False])
def test_datasheet_says_unilateral_only_for_a_unilateral_joint(unilateral):
    """Regression (issue 22): the datasheet said "(unilateral joint)" with `mechanism.unilateral: false`, and its
    value was a unilateral joint's, computed apart from the stage's own equilibria. The row names the joint the spec
    has, and its value is the largest |q| of a stable static equilibrium in the equilibria table (either side
    without a stop, q >= 0 with one), the same as the metric q_eq_max."""
    out = stage_outputs(_data("braun_small.yaml"), {**PAPER_FIT, "mechanism.unilateral": unilateral, "stages": ["mechanism"]})
    mech = out["mechanism"]
    sheet = mech.tables["datasheet"].frame
    (row,) = sheet[sheet.quantity.str.startswith("largest stable equilibrium deflection")].itertuples()
    if unilateral:
        assert row.quantity == "largest stable equilibrium deflection (unilateral joint)"
    else:
        assert row.quantity == "largest stable equilibrium deflection |q| (no joint stop: either side)"
        assert "unilateral" not in " ".join(sheet.quantity)
    eq = mech.tables["equilibria"].frame
    static = eq[(eq.sweep == "static") & eq.stable & ~eq.beyond_range]
    assert (static.q_eq >= 0).all() if unilateral else (static.q_eq < 0).any()  # without a stop, both sides are solved
    assert row.value == float(static.q_eq.abs().max()) == mech.metric("q_eq_max")
