"""End to end: calibration, analytic, mechanism and dynamics stages of Braun 2018 on the pipeline.

Issues 3 (mechanism, calibration, datasheet) and 6 (dynamics) list the outputs these tests prove. The
spec is tests/specs/braun_small.yaml: the paper spec (specs/paper/braun2018-pnsa.yaml) with the same
actuator, calibration targets and bounds, loads and slider motions, on smaller grids (q: 61 points
over [-1, 1] rad, h = 1/30 rad; 7 slider positions 0, 0.15, ..., 0.9). It runs ONCE per session, shared
with the report tests (tests/conftest.py `paper_small`, ~30 s on a loaded 2-core machine, most of it
figures); its second run checks the cache.

Expected numbers come from the paper (C.5: k_a(0, 0) = -1.9 Nm/rad; C.6: zero motor force at the
origin; the printed SEA bounds (15), (16)) or from independent computations on the stored tables
(central differences, sign changes, sums of the mechanism tables, the geometry of the fitted lengths).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from pnsa_cli.pipeline.load import load_spec
from pnsa_cli.tracking import store
from tests.conftest import StoredRun

SPEC = Path(__file__).resolve().parents[1] / "specs" / "braun_small.yaml"
H = 2.0 / 60.0  # deflection step of the mechanism grid in braun_small.yaml [rad]


class BraunRun:
    def __init__(self, out: Path, first, second):
        self.out, self.first, self.second = out, first, second
        self.dir = first.run_dir

    def table(self, stage: str, name: str):
        return store.read_table(self.dir / stage / f"{name}.parquet").frame

    def metrics(self, stage: str) -> dict[str, float]:
        info = json.loads((self.dir / stage / "stage.json").read_text())
        return {m["name"]: m["value"] for m in info["metrics"]}

    def manifest(self, summary) -> dict:
        return json.loads((summary.run_dir / "manifest.json").read_text())


@pytest.fixture(scope="module")
def run(paper_small) -> BraunRun:
    """The session's run of braun_small.yaml and its rerun (tests/conftest.py `paper_small`)."""
    first, second = StoredRun(paper_small.braun), StoredRun(paper_small.braun_rerun)
    assert first.status == second.status == "complete"
    return BraunRun(paper_small.out, first, second)


# ----------------------------------------------------------------------------------------------
# Tables, columns and units (issue 3 and issue 6 Outputs lists)

# (stage, table) -> {documented column: documented unit, or None where the issue gives no unit}
DOCUMENTED = {
    ("mechanism", "curves"): {"model": None, "mechanism": None, "q_m": None, "q": "rad", "torque": "Nm",
                              "stiffness": "Nm/rad", "motor_force": "N", "converged": None},
    ("mechanism", "stiffness"): {"q_m": None, "model": None, "k_positive": "Nm/rad", "k_negative": "Nm/rad",
                                 "k_total": "Nm/rad"},
    ("mechanism", "equilibria"): {"q_m": None, "q_eq": "rad", "stable": None, "branch": None, "sweep": None},
    # issue 3 names one mechanism/calibration table; the pipeline has a calibration stage with two tables
    ("calibration", "parameters"): {"parameter": None, "value": None, "unit": None, "lower": None, "upper": None},
    ("calibration", "targets"): {"target": None, "wanted": None, "achieved": None},
    ("dynamics", "step"): {"actuator": None, "t": "s", "q": "rad", "q_m": None, "equilibrium": "rad",
                           "stiffness": None},
    ("dynamics", "sea_stability"): {"alpha": None, "beta": None, "k0": None, "case": None, "k_max_computed": None,
                                    "k_max_printed": None},
    ("dynamics", "tasks"): {"task": None, "t": "s", "q_m": None, "q": "rad", "stiffness_estimate": "Nm/rad",
                            "motor_force": "N", "power": "W", "at_stop": "bool", "stop_torque": "Nm"},
}


@pytest.mark.parametrize(("stage", "table"), sorted(DOCUMENTED))
def test_documented_tables_have_their_columns_and_a_unit_per_column(run, stage, table):
    path = run.dir / stage / f"{table}.parquet"
    schema = pq.read_schema(path)  # read the file itself, not through the store
    units = {f.name: (f.metadata or {}).get(b"unit") for f in schema}
    assert set(DOCUMENTED[(stage, table)]) <= set(units), f"missing columns in {stage}/{table}"
    for col, unit in units.items():
        assert unit is not None, f"{stage}/{table}.{col} has no unit metadata"
    for col, unit in DOCUMENTED[(stage, table)].items():
        if unit is not None:
            assert units[col].decode() == unit, f"{stage}/{table}.{col}"
    frame = pq.read_table(path).to_pandas()
    assert len(frame) > 0
    for col in frame.columns:  # every numeric (non-flag) column states a physical unit or "1"
        if frame[col].dtype.kind == "f":
            assert units[col].decode().strip(), f"{stage}/{table}.{col} is numeric with an empty unit"


def test_every_stage_of_the_spec_ran_and_every_figure_is_png_and_svg(run):
    assert [s["stage"] for s in run.first.stages] == ["calibration", "analytic", "mechanism", "dynamics"]
    wanted = {
        "mechanism": ["fig5c_positive_mechanism", "fig6c_cam_mechanism", "composite_family", "stiffness_at_origin",
                      "bifurcation", "motor_force"],
        "dynamics": ["fig7_stance", "fig8_swing", "step_responses", "sea_stability"],
    }
    for stage, names in wanted.items():
        for name in names:
            png = run.dir / stage / "figures" / f"{name}.png"
            svg = run.dir / stage / "figures" / f"{name}.svg"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
            assert ET.parse(svg).getroot().tag.endswith("svg"), svg


# ----------------------------------------------------------------------------------------------
# Calibration (issue 3: "Calibration of what the paper leaves out")


def test_calibration_reaches_C5_within_the_spec_tolerance_and_flags_the_long_connector(run):
    m = run.metrics("calibration")
    spec = load_spec(SPEC, None)
    tol = spec.calibration.tolerance  # 0.1 relative (the spec's default)
    # C.5: k_a(0, q_m = 0) = -1.9 Nm/rad
    assert abs(m["target_k_a_origin_qm_zero"] - (-1.9)) <= tol * 1.9
    targets = run.table("calibration", "targets").set_index("target")
    for name, row in targets.iterrows():  # the table's "met" is the spec tolerance applied to its own numbers
        assert bool(row.met) == (abs(row.achieved - row.wanted) <= tol * abs(row.wanted)), name
    assert m["calibration_targets_met"] == float(targets.met.all())
    # plausibility: a fitted length beyond 2 L0 (calibration.py's default) is implausible
    params = run.table("calibration", "parameters").set_index("parameter")
    L0, e = params.value["L0"], params.value["e"]
    assert params.source["a"] == params.source["e"] == "calibrated"
    assert e > 2 * L0  # the fit needs a connector longer than twice the leaf (0.43 m against 0.154 m)
    assert m["calibration_plausible"] == 0.0
    # every downstream stage uses the fitted values
    mech = run.metrics("mechanism")
    assert mech["a"] == params.value["a"] and mech["e"] == params.value["e"]


def test_exact_stiffness_at_q_m_zero_is_the_calibration_target(run):
    achieved = run.table("calibration", "targets").set_index("target").achieved["k_a_origin_qm_zero"]
    k = run.table("mechanism", "stiffness")
    k0 = k[(k.model == "exact") & (k.q_m == 0.0)].k_total.item()
    # same exact model, same fitted parameters: equal to rounding
    assert k0 == pytest.approx(achieved, rel=1e-9, abs=1e-12)
    assert run.metrics("mechanism")["k_total_min"] == pytest.approx(achieved, rel=1e-9)
    # independent: central difference of the exact composite curve at q = 0, q_m = 0; k_a = -df_a/dq.
    # The error is k_a3 h^2 ~ 10 Nm/rad^3 * 1e-3 rad^2 = 1e-2 Nm/rad, so 3e-2 is a real bound.
    c = run.table("mechanism", "curves")
    comp = c[(c.model == "exact") & (c.mechanism == "composite") & (c.q_m == 0.0)].sort_values("q")
    i0 = int(np.argmin(np.abs(comp.q.to_numpy())))
    f, q = comp.torque.to_numpy(), comp.q.to_numpy()
    assert -(f[i0 + 1] - f[i0 - 1]) / (q[i0 + 1] - q[i0 - 1]) == pytest.approx(k0, abs=3e-2)


# ----------------------------------------------------------------------------------------------
# Mechanism stage (issue 3)


def exact(run, mechanism: str):
    c = run.table("mechanism", "curves")
    return c[(c.model == "exact") & (c.mechanism == mechanism)].sort_values(["q_m", "q"]).reset_index(drop=True)


def test_exact_family_converged_everywhere(run):
    c = run.table("mechanism", "curves")
    assert c[c.model == "exact"].converged.all()
    assert run.metrics("mechanism")["converged_fraction"] == 1.0


def test_composite_torque_is_f_I_plus_f_II_row_by_row(run):
    pos, neg, comp = exact(run, "positive"), exact(run, "negative"), exact(run, "composite")
    assert (pos[["q_m", "q"]].to_numpy() == comp[["q_m", "q"]].to_numpy()).all()
    assert (neg[["q_m", "q"]].to_numpy() == comp[["q_m", "q"]].to_numpy()).all()
    scale = float(np.max(np.abs(comp.torque)))
    # f_a = f_I + f_II (issue 3: "Composite f_a = f_I + f_II"), to floating-point rounding of the sum
    np.testing.assert_allclose(comp.torque, pos.torque + neg.torque, rtol=0, atol=1e-12 * scale)
    k_scale = float(np.max(np.abs(comp.stiffness)))
    np.testing.assert_allclose(comp.stiffness, pos.stiffness + neg.stiffness, rtol=0, atol=1e-12 * k_scale)
    # the negative mechanism is the cam alone: the same f_II for every slider position, equal to the cam table
    cam = run.table("mechanism", "cam").sort_values("q")
    for _, block in neg.groupby("q_m"):
        np.testing.assert_allclose(block.torque.to_numpy(), cam.f_II.to_numpy(), rtol=0, atol=1e-12 * scale)


def test_q_m0_exact_is_the_sign_change_of_the_exact_stiffness_at_the_origin(run):
    m = run.metrics("mechanism")
    k = run.table("mechanism", "stiffness")
    ex = k[k.model == "exact"].sort_values("q_m")
    g, kt = ex.q_m.to_numpy(), ex.k_total.to_numpy()
    j = int(np.flatnonzero(np.diff(np.sign(kt)) > 0)[0])
    root = g[j] - kt[j] * (g[j + 1] - g[j]) / (kt[j + 1] - kt[j])  # linear interpolation, grid step 0.05
    assert m["q_m0_exact"] == pytest.approx(root, abs=5e-3)
    # the same root the calibration aimed at Sec. V-B's 0.6 with
    assert m["q_m0_exact"] == pytest.approx(run.metrics("calibration")["target_q_m0"], rel=1e-9)
    assert abs(m["q_m0_exact"] - 0.6) <= 0.1 * 0.6  # Sec. V-B: mode switch near q_m = 0.6, spec tolerance
    # the exact and analytic bifurcation points differ (the analytic leaf slope (23) is too soft)
    assert m["q_m0_analytic"] > m["q_m0_exact"]


def test_q_eq_max_is_the_largest_stable_static_equilibrium_and_a_root_of_the_exact_torque(run):
    m = run.metrics("mechanism")
    eq = run.table("mechanism", "equilibria")
    static = eq[(eq.sweep == "static") & eq.stable]
    assert m["q_eq_max"] == pytest.approx(float(static.q_eq.abs().max()), rel=1e-12)
    row = static.loc[static.q_eq.abs().idxmax()]
    assert row.q_m < m["q_m0_exact"] and row.stiffness > 0  # off the origin only below q_m0, and stable there
    # independent: f_a(q_eq_max, q_m) = 0 on the exact curve of that slider position (it is a grid q_m),
    # located by the sign change of the tabulated torque (grid step h = 1/30 rad)
    comp = exact(run, "composite")
    block = comp[np.isclose(comp.q_m, row.q_m)]
    q, f = block.q.to_numpy(), block.torque.to_numpy()
    pos = q > 0.05
    s = np.flatnonzero(np.diff(np.sign(f[pos])) != 0)
    roots = [q[pos][i] - f[pos][i] * H / (f[pos][i + 1] - f[pos][i]) for i in s]
    assert min(abs(r - abs(row.q_eq)) for r in roots) < 0.2 * H
    # Fig. 8(b)'s 60 deg is not a static equilibrium of this design (the reproduction row says so)
    assert 0.2 < m["q_eq_max"] < np.radians(60.0)


def test_slope_errors_against_the_closed_forms(run):
    m = run.metrics("mechanism")
    k = run.table("mechanism", "stiffness")
    ex, an = k[k.model == "exact"].sort_values("q_m"), k[k.model == "analytic"].sort_values("q_m")
    # slope_error_positive = max_q_m |exact k_I(0, q_m) / (23) - 1| (datasheet grid); recomputed on the
    # stiffness table's grid it cannot exceed the metric by more than the grids' difference
    rel = np.abs(ex.k_positive.to_numpy() / an.k_positive.to_numpy() - 1.0)
    assert rel.max() == pytest.approx(m["slope_error_positive"], rel=1e-2)
    assert 0.05 < m["slope_error_positive"] < 0.5  # the exact leaf is stiffer (tension stiffening, paper notes)
    # slope_error_negative: exact cam slope at 0 against (27) k_II1 = -10.19 Nm/rad
    cam = run.table("mechanism", "cam").sort_values("q")
    q, f = cam.q.to_numpy(), cam.f_II.to_numpy()
    i0 = int(np.argmin(np.abs(q)))
    k_fd = -(f[i0 + 1] - f[i0 - 1]) / (q[i0 + 1] - q[i0 - 1])  # error 3 k_II3 h^2 ~ 2e-2 Nm/rad
    assert k_fd == pytest.approx(m["k_II1"], abs=3e-2)
    assert m["slope_error_negative"] == pytest.approx(abs(cam.stiffness.to_numpy()[i0] / m["k_II1"] - 1.0), abs=1e-12)
    assert m["slope_error_negative"] < 1e-6


def test_motor_force_at_the_origin_vanishes_C6_and_is_not_just_written_as_zero(run):
    m = run.metrics("mechanism")
    assert abs(m["motor_force_at_origin_max"]) < 1e-9  # C.6: no motor force to hold or change stiffness at q = 0
    pos = exact(run, "positive")
    for q_m, block in pos.groupby("q_m"):
        q, F = block.q.to_numpy(), block.motor_force.to_numpy()
        i0 = int(np.argmin(np.abs(q)))
        assert abs(F[i0]) < 1e-9
        # F_m is even in q, F = c0 + c2 q^2 + c4 q^4 + ...: extrapolating the solved points at h, 2h, 3h
        # to q = 0 (weights 1.5, -0.6, 0.1 cancel q^2 and q^4) gives c0 ~ 0 independently of the value
        # written at q = 0 (measured: at most 0.6 % of F(h), at q_m = 0.9)
        for side in (1, -1):
            F1, F2, F3 = F[i0 + side], F[i0 + 2 * side], F[i0 + 3 * side]
            assert abs(F1) > 1e-3, "motor force identically zero off the origin"
            assert abs(1.5 * F1 - 0.6 * F2 + 0.1 * F3) <= 0.02 * abs(F1), (q_m, side)


def test_hysteresis_sweeps_go_down_then_up(run):
    eq = run.table("mechanism", "equilibria")
    down, up = eq[eq.sweep == "down"].sort_values("step"), eq[eq.sweep == "up"].sort_values("step")
    assert len(down) and len(up)
    assert np.all(np.diff(down.q_m.to_numpy()) <= 0) and np.all(np.diff(up.q_m.to_numpy()) >= 0)
    m = run.metrics("mechanism")
    assert m["mode_switch_down"] <= m["q_m0_exact"] + 0.05  # leaves the origin once it is unstable (sweep step 0.05)
    assert m["mode_switch_hysteresis"] >= 0  # comes back later on the way up (Sec. V-B)


# ----------------------------------------------------------------------------------------------
# Dynamics stage (issue 6)


def test_dynamics_torque_map_reproduces_the_mechanism_curves_at_the_grid_nodes(run):
    from pnsa_cli.stages.actuator import torque_map_from

    mech, _ = store.load_stage_folder(run.dir / "mechanism")
    tmap = torque_map_from(mech)
    comp = exact(run, "composite")
    got = np.asarray(tmap.torque(comp.q.to_numpy(), comp.q_m.to_numpy()), float)
    # an interpolating bicubic spline (s = 0) is exact at its nodes, to rounding
    np.testing.assert_allclose(got, comp.torque.to_numpy(), rtol=0, atol=1e-9 * np.max(np.abs(comp.torque)))
    # and the dynamics stage's own series used that map: the task torque is the map along (q, q_m)
    tasks = run.table("dynamics", "tasks")
    along = np.asarray(tmap.torque(tasks.q.to_numpy(), tasks.q_m.to_numpy()), float)
    assert np.max(np.abs(along - tasks.torque.to_numpy())) < 1e-6 * np.max(np.abs(tasks.torque))


def test_stance_task_ends_near_its_start_posture(run):
    st = run.table("dynamics", "tasks")
    st = st[st.task == "stance"].sort_values("t")
    q = st.q.to_numpy()
    # slider 0.58 -> 0.78 -> 0.58 (Fig. 7(a)): deflected, stiffened near the origin, deflected again
    assert st.q_m.iloc[0] == st.q_m.iloc[-1] == 0.58
    assert np.min(np.abs(q)) < 0.1  # stiffened: close to the origin while q_m = 0.78
    assert abs(q[-1] - q[0]) < 0.05  # back where it started (same static posture, same slider position)
    assert q[0] >= 0.0  # on the allowed side of the unilateral joint (mechanism.unilateral: true)


def test_stance_deflection_metric_and_stiffening(run):
    st = run.table("dynamics", "tasks")
    st = st[st.task == "stance"].sort_values("t")
    m = run.metrics("dynamics")
    assert m["stance_max_deflection"] == pytest.approx(float(np.max(np.abs(st.q))), rel=1e-12)
    at78 = st[np.isclose(st.q_m, 0.78)]
    assert np.min(np.abs(at78.q)) < 0.1 < np.min(np.abs(st.q.iloc[:5]))  # the stiff slider setting pulls it in


def test_swing_task_leaves_the_origin_and_returns(run):
    m = run.metrics("dynamics")
    sw = run.table("dynamics", "tasks")
    sw = sw[sw.task == "swing"].sort_values("t")
    q = sw.q.to_numpy()
    leave = 0.05  # pnsa_cli.tolerances.DYN_SWING_LEAVE_ANGLE [rad]
    assert m["swing_left_origin"] == 1.0 and m["swing_returned"] == 1.0
    assert q[0] < leave and q[-1] < leave  # starts and ends near the origin (q_m = 0.78, then 0.9)
    assert m["swing_max_flexion"] == pytest.approx(float(q.max()), rel=1e-12)
    assert m["swing_max_flexion"] > 0.3  # flexes well past the threshold in the negative-stiffness mode
    # it leaves below the exact bifurcation point and comes back above it: the hysteresis of Sec. V-B
    q_m0 = run.metrics("mechanism")["q_m0_exact"]
    assert m["swing_q_m_leave"] < q_m0 + 0.15 and m["swing_q_m_return"] > m["swing_q_m_leave"]
    assert m["swing_hysteresis"] == pytest.approx(m["swing_q_m_return"] - m["swing_q_m_leave"], abs=1e-12)


def test_unilateral_knee_never_hyperextends_and_the_stop_carries_only_compression(run):
    # mechanism.unilateral (default true): the knee tasks have a stop at q = 0 (Section III, q >= 0).
    # Without it the swing of this spec dips to about -0.05 rad on its way back (measured before the stop).
    # (rest and release are checked on closed forms in tests/dynamics/test_knee.py: here the knee never
    # rests, a PNSA has f_a(0, q_m) = 0 and both loads push away from q = 0)
    m = run.metrics("dynamics")
    tasks = run.table("dynamics", "tasks")
    assert tasks.q.min() >= -1e-8  # pnsa_cli.tolerances.DYN_STOP_CONTACT_SLOP
    for name in ("stance", "swing"):
        sel = tasks[tasks.task == name]
        assert m[f"{name}_stop_torque_max"] == pytest.approx(float(sel.stop_torque.max()))
    assert m["swing_stop_impacts"] >= 1  # the returning shank reaches the stop
    sw = tasks[tasks.task == "swing"].sort_values("t")
    hit = sw[(sw.q == 0.0) & (sw.q_m > 0.6)]  # the impact sample on the way back, in the stiff mode
    assert len(hit) >= 1


def test_sea_printed_bounds_match_the_eigenvalue_computation(run):
    m = run.metrics("dynamics")
    sea = run.table("dynamics", "sea_stability")
    assert len(sea) == 2 * 2 * 2 * 2  # alpha x beta x k0 x {free, contact} of braun_small.yaml
    rel = np.abs(sea.k_max_computed - sea.k_max_printed) / np.abs(sea.k_max_printed)
    assert rel.max() < 1e-9
    assert m["sea_bound_max_rel_error_free"] < 1e-9 and m["sea_bound_max_rel_error_contact"] < 1e-9
    worst = max(m["sea_bound_max_rel_error_free"], m["sea_bound_max_rel_error_contact"])
    assert worst == pytest.approx(rel.max(), abs=1e-15)
    # a stability limit exists at every grid point (positive, finite)
    assert np.all(np.isfinite(sea.k_max_computed)) and np.all(sea.k_max_computed > 0)


# ----------------------------------------------------------------------------------------------
# Reproduction rows and the cache


def test_reproduction_rows_exist_with_sources(run):
    expected = {
        "calibration": ["Braun 2018, C.5", "Braun 2018, Sec. V-B", "Braun 2018, Sec. V-A"],
        "analytic": ["Braun 2018, C.5"],
        "mechanism": ["Braun 2018, C.5", "Braun 2018, Sec. V-B", "Braun 2018, Fig. 8(b)", "Braun 2018, C.6"],
        "dynamics": ["Braun 2018, (15)", "Braun 2018, (16)", "Braun 2018, Fig. 8(b)"],
    }
    for stage, sources in expected.items():
        rep = run.table(stage, "reproduction")
        assert (rep.source.str.len() > 0).all() and (rep.quantity.str.len() > 0).all()
        for s in sources:
            assert s in set(rep.source), (stage, s)
        np.testing.assert_allclose(rep.abs_diff, rep.ours - rep.paper, rtol=0, atol=1e-12)
    mech = run.table("mechanism", "reproduction").set_index("source")
    assert mech.ours["Braun 2018, C.5"] == pytest.approx(run.metrics("mechanism")["k_total_min"], rel=1e-12)
    assert mech.ours["Braun 2018, C.6"] == run.metrics("mechanism")["motor_force_at_origin_max"]
    dyn = run.table("dynamics", "reproduction").set_index("source")
    assert dyn.ours["Braun 2018, Fig. 8(b)"] == pytest.approx(run.metrics("dynamics")["swing_max_flexion"], rel=1e-12)


def test_rerun_of_the_same_spec_is_all_cache_hits_with_identical_tables(run):
    first, second = run.manifest(run.first), run.manifest(run.second)
    assert set(second["stages"]) == set(first["stages"]) == {"calibration", "analytic", "mechanism", "dynamics"}
    assert all(s["cache"] == "miss" for s in first["stages"].values())
    assert all(s["cache"] == "hit" for s in second["stages"].values())
    assert second["tables"] == first["tables"]
    assert run.second.run_dir != run.first.run_dir
