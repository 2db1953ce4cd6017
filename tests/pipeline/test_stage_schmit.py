"""End to end: the co-design and spool stages of Schmit & Okada 2012 on the pipeline.

Issues 4 (co-design, Table 2, Fig. 7) and 5 (spools: 1 % forward torque error, DXF read back) list what
these tests prove. The spec is tests/specs/schmit_small.yaml: the paper spec with the same robot, task
(Table 1), spring resolution N = 6, lambda = 0.2 and the Fig. 7 stiffness bound, but N_t = 20 (every
window edge still a node), a 40-iteration SQP cap, three lambdas and coarser spool outlines. It runs ONCE
per session, shared with the report tests (tests/conftest.py `paper_small`, ~25 s on a loaded 2-core machine),
then once more for the cache.

Expected numbers: Table 2 of the paper (tests/reference/schmit2012_table2.csv) for the fitted
initial/no-spring row; otherwise independent computations on the stored tables (the Table 1 positions
against the end-effector path, finite differences of the spring profile, the validation table, the DXF
files read back with ezdxf).
"""

from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import ezdxf
import numpy as np
import pytest

from pnsa_cli.spool import cad
from pnsa_cli.tracking import store
from tests.conftest import StoredRun

pytestmark = pytest.mark.slow  # ~40 s for the module on a loaded machine

TESTS = Path(__file__).resolve().parents[1]
TABLE2 = TESTS / "reference" / "schmit2012_table2.csv"
DESIGNS = ("none", "linear", "nonlinear")
TRAJECTORIES = ("initial", "optimal")


class SchmitRun:
    def __init__(self, first, second):
        self.first, self.second, self.dir = first, second, first.run_dir

    def table(self, stage: str, name: str):
        return store.read_table(self.dir / stage / f"{name}.parquet").frame

    def metrics(self, stage: str) -> dict[str, float]:
        info = json.loads((self.dir / stage / "stage.json").read_text())
        return {m["name"]: m["value"] for m in info["metrics"]}

    def manifest(self, summary) -> dict:
        return json.loads((summary.run_dir / "manifest.json").read_text())


@pytest.fixture(scope="module")
def run(paper_small) -> SchmitRun:
    """The session's run of schmit_small.yaml and its rerun (tests/conftest.py `paper_small`)."""
    first, second = StoredRun(paper_small.schmit), StoredRun(paper_small.schmit_rerun)
    assert first.status == second.status == "complete"
    return SchmitRun(first, second)


def paper_table2() -> dict[tuple[str, str], list[float]]:
    with TABLE2.open() as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        return {(r["trajectory"], r["design"]): [float(r["u1_Nm"]), float(r["u2_Nm"]), float(r["u3_Nm"])] for r in rows}


# ----------------------------------------------------------------------------------------------
# Co-design (issue 4)


def test_codesign_tables_have_the_documented_columns_and_units(run):
    documented = {
        "trajectory": {"design": None, "trajectory": None, "t": "s", "joint": None, "q": "rad", "qd": "rad/s",
                       "qdd": "rad/s^2", "u0": "Nm", "w": "Nm", "u": "Nm", "u_motor": "Nm at the motor", "w_motor": "Nm at the motor",
                       "weight": "s"},
        "springs": {"design": None, "trajectory": None, "joint": None, "q": "rad", "w": "Nm", "stiffness": "Nm/rad",
                    "w_motor": "Nm at the motor"},
        "nodes": {"design": None, "trajectory": None, "vector": None, "value": None},
        "table2": {"design": None, "trajectory": None, "joint": None, "mean_abs_u": "Nm", "paper_mean_abs_u": "Nm",
                   "peak_speed": "rad/s", "peak_abs_u": "Nm"},
        # the paper arm's joints are all revolute: every column has the one unit (a prismatic joint's are m, N, ...)
        "limits": {"joint": None, "q_min": "rad", "q_max": "rad", "v_max": "rad/s",
                   "v_max_source": None, "sprung": "bool", "effort_max": "Nm", "transmission": "1"},
    }
    for name, cols in documented.items():
        t = store.read_table(run.dir / "codesign" / f"{name}.parquet")
        assert set(cols) <= set(t.frame.columns), name
        assert set(t.frame.columns) == set(t.units), name  # a unit entry for every column
        for c, unit in cols.items():
            if unit is not None:
                assert t.units[c] == unit, (name, c)
    traj = run.table("codesign", "trajectory")
    # u = u0 - w (13), row by row
    np.testing.assert_allclose(traj.u, traj.u0 - traj.w, rtol=0, atol=1e-12 * np.max(np.abs(traj.u0)))
    # the quadrature weights integrate over one period: they sum to T for every design and joint
    np.testing.assert_allclose(traj.groupby(["design", "trajectory", "joint"]).weight.sum(), 20.0, rtol=1e-12)  # Table 1: T = 20 s


def test_table2_has_18_rows_and_the_fitted_initial_none_row_matches_the_paper(run):
    t2 = run.table("codesign", "table2")
    assert len(t2) == 18  # 3 designs x 2 trajectories x 3 joints
    assert set(zip(t2.design, t2.trajectory, t2.joint, strict=True)) == {
        (d, tr, j) for d in DESIGNS for tr in TRAJECTORIES for j in (1, 2, 3)
    }
    paper = paper_table2()
    for _, r in t2.iterrows():  # the paper column is Table 2 itself
        assert r.paper_mean_abs_u == paper[(r.trajectory, r.design)][r.joint - 1]
    # the arm masses are fitted so this column is the paper's (0.139, 5.16, 1.58 Nm)
    ours = t2[(t2.design == "none") & (t2.trajectory == "initial")].sort_values("joint").mean_abs_u.to_numpy()
    np.testing.assert_allclose(ours, paper[("initial", "none")], rtol=1e-3)
    m = run.metrics("codesign")
    for j in (1, 2, 3):
        for d in DESIGNS:
            for tr in TRAJECTORIES:
                row = t2[(t2.design == d) & (t2.trajectory == tr) & (t2.joint == j)]
                assert m[f"mean_abs_u{j}_{d}_{tr}"] == pytest.approx(row.mean_abs_u.item(), rel=1e-12)


def test_mean_abs_u_is_the_time_average_of_the_trajectory_torque(run):
    traj = run.table("codesign", "trajectory")
    t2 = run.table("codesign", "table2").set_index(["design", "trajectory", "joint"])
    for (d, tr, j), g in traj.groupby(["design", "trajectory", "joint"]):
        g = g.sort_values("t")
        t, u = g.t.to_numpy(), np.abs(g.u.to_numpy())
        # trapezoid on the reporting grid (a |u| with kinks): a few per mille of the stage's quadrature
        mean = np.trapezoid(u, t) / (t[-1] - t[0])
        assert mean == pytest.approx(t2.mean_abs_u[(d, tr, j)], rel=5e-3, abs=1e-4), (d, tr, j)


def test_velocity_limits_bind_on_every_optimised_trajectory(run):
    # (3): the small spec limits the yaw to 3 rad/s, below the free optima's 4.1 (linear) and 4.0
    # (nonlinear) rad/s, so a limit dropped anywhere on the way (compare_designs, multistart, the Fig. 7
    # co-optimisation) shows as a peak above 3
    limits = run.table("codesign", "limits").set_index("joint")
    assert list(limits.v_max) == [3.0, 10.0, 10.0] and set(limits.v_max_source) == {"spec"}
    assert list(limits.name) == list(JOINTS)
    traj = run.table("codesign", "trajectory")
    t2 = run.table("codesign", "table2").set_index(["design", "trajectory", "joint"])
    for (d, tr, j), g in traj.groupby(["design", "trajectory", "joint"]):
        sampled = float(np.max(np.abs(g.qd)))
        peak = float(t2.peak_speed[(d, tr, j)])
        assert sampled <= peak * (1 + 1e-9) + 1e-12, (d, tr, j)  # the exact peak is never below a sample
        assert peak == pytest.approx(sampled, rel=0.02, abs=1e-6), (d, tr, j)  # and the reporting grid finds it
        if tr == "optimal":
            assert peak <= limits.v_max[j] * (1 + 1e-7), (d, j)
    m = run.metrics("codesign")
    for d in ("linear", "nonlinear"):  # their free optima are faster than 3 rad/s: the bound is active
        assert m[f"speed_limit_use_{d}"] == pytest.approx(1.0, abs=0.02)
    assert m["speed_limit_use_constrained_cooptimised"] <= 1 + 1e-7
    # the initial trajectory is the task's, not optimised: between stops each joint follows
    # q_a + (q_b - q_a)(3 s^2 - 2 s^3), whose peak speed is 1.5 |q_b - q_a| / gap at mid-gap (a node);
    # the stop angles come from the IK of the waypoints table, not from the stage's trajectory
    from pnsa_cli.robot.ik import inverse_kinematics
    from pnsa_cli.robot.model import Robot

    robot = Robot.from_urdf_string((TESTS.parent / "specs" / "robots" / "schmit2012-arm.urdf").read_text())
    wp = run.table("codesign", "waypoints")
    q_bar = inverse_kinematics(robot, wp[["x", "y", "z"]].to_numpy(), elbow="up")
    gaps = wp.t1.to_numpy()[1:] - wp.t2.to_numpy()[:-1]
    expected = 1.5 * np.max(np.abs(np.diff(q_bar, axis=0)) / gaps[:, None], axis=0)
    for j in (1, 2, 3):
        assert t2.peak_speed[("none", "initial", j)] == pytest.approx(expected[j - 1], rel=1e-9)


def test_cost_ordering_nonlinear_linear_none_and_optimal_not_worse_than_initial(run):
    m = run.metrics("codesign")
    for tr in TRAJECTORIES:  # Table 2's message: nonlinear springs save most, no spring least
        assert m[f"cost_nonlinear_{tr}"] < m[f"cost_linear_{tr}"] < m[f"cost_none_{tr}"], tr
    for d in DESIGNS:  # co-optimising the trajectory never loses (the initial one is a feasible start)
        assert m[f"cost_{d}_optimal"] <= m[f"cost_{d}_initial"] * (1 + 1e-9), d
    # C of (11) is (1/2) int |u|^2 dt: recompute it from the trajectory table (trapezoid on the report
    # grid, which spans (0, T) at midpoints: measured 2e-4 relative from the stage's Gauss quadrature)
    traj = run.table("codesign", "trajectory")
    for (d, tr), g in traj.groupby(["design", "trajectory"]):
        total = 0.0
        for _, gj in g.groupby("joint"):
            gj = gj.sort_values("t")
            total += 0.5 * np.trapezoid(gj.u.to_numpy() ** 2, gj.t.to_numpy())
        assert total == pytest.approx(m[f"cost_{d}_{tr}"], rel=2e-3), (d, tr)


def test_stop_constraints_hold_at_the_table1_positions(run):
    m = run.metrics("codesign")
    assert m["max_stop_violation"] < 1e-9
    # independent of the IK and of the metric: the stored end-effector path inside each Table 1 window
    # against the spec's waypoint positions
    path, wp = run.table("codesign", "path"), run.table("codesign", "waypoints")
    worst = 0.0
    for _, w in wp.iterrows():
        if w.t1 == w.t2:  # an instant (p5 at t = T): no report sample falls on it; Table 1 repeats p1 there
            assert w[["x", "y", "z"]].tolist() == wp[wp.name == "p1"][["x", "y", "z"]].iloc[0].tolist()
            continue
        inside = path[(path.t >= w.t1 - 1e-12) & (path.t <= w.t2 + 1e-12)]
        assert len(inside) > 0, w["name"]
        d = np.linalg.norm(inside[["x", "y", "z"]].to_numpy() - w[["x", "y", "z"]].to_numpy(float), axis=1)
        worst = max(worst, float(d.max()))
    assert worst < 1e-6  # the IK residual bounds this (waypoints reached to sub-micrometre)


@pytest.mark.parametrize("kind", ["fixed", "co-optimised"])
def test_stiffness_constraint_active_and_satisfied_at_every_point(run, kind):
    # fixed: Fig. 7 on the unconstrained optimum's trajectory; co-optimised: the spec asks for it too
    m = run.metrics("codesign")
    pts_all = run.table("codesign", "stiffness_points")
    pts = pts_all[pts_all.trajectory == kind]
    suffix = "" if kind == "fixed" else "_cooptimised"
    k_min = 0.05  # Fig. 7 / the spec
    assert len(pts) == 4  # p1-p4
    assert m[f"active_stiffness_constraints{suffix}"] >= 1
    assert m[f"active_stiffness_constraints{suffix}"] == pts.active.sum()
    assert (pts.k_min == k_min).all()
    assert (pts.stiffness >= k_min - 1e-6).all()
    assert m[f"constrained_min_stiffness_margin{suffix}"] >= -1e-6
    # KKT reading: an active bound holds with equality and was violated without it; an inactive one is slack
    act, ina = pts[pts.active], pts[~pts.active]
    np.testing.assert_allclose(act.stiffness, k_min, atol=1e-6)
    assert (act.stiffness_unconstrained < k_min).all()
    assert (ina.stiffness > k_min - 1e-9).all()
    # independent: stiffness = -dw/dq of the constrained profile, by central differences on its 201 points
    cs_all = run.table("codesign", "constrained_spring")
    cs = cs_all[cs_all.trajectory == kind].sort_values("q")
    q, w = cs.q.to_numpy(), cs.w.to_numpy()
    k_fd = -np.gradient(w, q)
    np.testing.assert_allclose(np.interp(pts.q, q, k_fd), pts.stiffness, atol=5e-3)
    np.testing.assert_allclose(np.interp(pts.q, q, cs.stiffness), pts.stiffness, atol=5e-3)


def test_cooptimised_constrained_design_is_reported(run):
    m = run.metrics("codesign")
    # the SQP starts on the fixed trajectory (the unconstrained optimum) and lowers C (60), penalty included
    assert m["objective_constrained_cooptimised"] <= m["objective_constrained_fixed"] * (1 + 1e-12)
    # four stiffness bounds at stops move the design little (paper spec: C (11) +1 %), so its mean |u|
    # stays within 10 % of the unconstrained optimum's; the initial trajectory's differ by 20-70 %
    for i in (1, 2, 3):
        assert m[f"mean_abs_u{i}_constrained_cooptimised"] == pytest.approx(m[f"mean_abs_u{i}_nonlinear_optimal"], rel=0.1)


def test_codesign_figures_and_reproduction_rows(run):
    for name in ("fig3_trajectories", "fig4_path", "fig5_springs_torques", "fig6_lambda", "fig7_constrained"):
        fig = run.dir / "codesign" / "figures"
        assert (fig / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert ET.parse(fig / f"{name}.svg").getroot().tag.endswith("svg"), name
    rep = run.table("codesign", "reproduction")
    assert len(rep) == 18 and (rep.source == "Schmit 2012, Table 2").all()
    assert set(rep.note) == {"fitted (arm masses)", "prediction"}
    assert (rep.note == "fitted (arm masses)").sum() == 3


# ----------------------------------------------------------------------------------------------
# Spools (issue 5)

JOINTS = ("yaw", "shoulder", "elbow")  # joint names of specs/robots/schmit2012-arm.urdf, in order


def test_every_joint_synthesised_with_both_spools(run):
    prof = run.table("spool", "profiles")
    assert set(zip(prof.joint, prof.spool, strict=True)) == {(j, s) for j in JOINTS for s in ("variable", "constant")}
    t = store.read_table(run.dir / "spool" / "profiles.parquet")
    for c, unit in {"phi": "rad", "radius": "m", "x": "m", "y": "m"}.items():
        assert t.units[c] == unit
    # radius is the distance of the contact point from the spool axis
    np.testing.assert_allclose(prof.radius, np.hypot(prof.x, prof.y), rtol=1e-12)
    m = run.metrics("spool")
    for j in JOINTS:
        sel = prof[prof.joint == j]
        assert m[f"min_radius_{j}"] == pytest.approx(sel.radius.min(), rel=1e-12)
        assert m[f"max_radius_{j}"] >= sel.radius.max() - 1e-15


def test_forward_torque_matches_the_target_within_one_percent_of_the_peak(run):
    val = run.table("spool", "validation")
    m = run.metrics("spool")
    for j in JOINTS:
        v = val[val.joint == j]
        peak = float(np.max(np.abs(v.target_torque)))
        err = float(np.max(np.abs(v.realised_torque - v.target_torque))) / peak
        assert err < 0.01, j  # issue 5: within 1 % of the peak torque
        assert m[f"torque_error_max_{j}"] < 0.01, j
        assert m[f"torque_error_max_{j}"] == pytest.approx(err, rel=1e-9, abs=1e-15), j


def test_the_validation_target_is_the_co_designed_spring(run):
    # the spool realises the nonlinear spring of the optimal trajectory: its torque at the checked angles
    sp = run.table("codesign", "springs")
    val = run.table("spool", "validation")
    for i, j in enumerate(JOINTS, start=1):
        s = sp[(sp.design == "nonlinear") & (sp.trajectory == "optimal") & (sp.joint == i)].sort_values("q")
        v = val[val.joint == j]
        scale = float(np.max(np.abs(v.target_torque)))
        # linear interpolation of the stored profile (~600 points) against the Hermite spring itself
        assert np.max(np.abs(np.interp(v.q, s.q, s.w) - v.target_torque)) < 1e-3 * scale, j


def dxf_outline(path: Path):
    doc = ezdxf.readfile(path)  # the CAD reader of issue 5's "Done when"
    assert doc.header["$INSUNITS"] == 4  # millimetres
    return cad.outline_from_dxf(doc)


def test_each_dxf_reads_back_and_its_polyline_is_the_contact_curve_closed_around_the_hub(run):
    """The DXF polyline is the spool outline: the contact curve of profiles.parquet traced in reverse
    (counter-clockwise), then the hub closure. So: its first n points equal the stored contact curve
    reversed within 1e-9 m (mm in the file, read back in m), the remaining points lie on one circle
    strictly inside the contact curve (none when the arc's chord already passes outside the hub), and
    the whole polygon is convex."""
    prof = run.table("spool", "profiles")
    for j in JOINTS:
        for s in ("variable", "constant"):
            x, y = dxf_outline(run.dir / "spool" / f"{j}_{s}.dxf")
            curve = prof[(prof.joint == j) & (prof.spool == s)]
            cx, cy = curve.x.to_numpy()[::-1], curve.y.to_numpy()[::-1]
            n = cx.size
            assert x.size >= n
            assert np.max(np.hypot(x[:n] - cx, y[:n] - cy)) < 1e-9, (j, s)
            if x.size > n:  # hub closure points, where the hub circle reaches the convex hull
                hub = np.hypot(x[n:], y[n:])
                assert np.ptp(hub) < 1e-9 and hub.max() < curve.radius.min(), (j, s)
            # convex and counter-clockwise: every turn of the closed polygon is to the left
            ex, ey = np.roll(x, -1) - x, np.roll(y, -1) - y
            cross = ex * np.roll(ey, -1) - ey * np.roll(ex, -1)
            assert np.all(cross >= -1e-12 * np.max(np.abs(cross))), (j, s)
            svg = ET.parse(run.dir / "spool" / f"{j}_{s}.svg").getroot()
            assert svg.tag.endswith("svg")


def test_spool_figures_exist(run):
    for j in JOINTS:
        fig = run.dir / "spool" / "figures"
        assert (fig / f"spool_{j}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert ET.parse(fig / f"spool_{j}.svg").getroot().tag.endswith("svg")


# ----------------------------------------------------------------------------------------------
# Cache


def test_rerun_of_the_same_spec_is_all_cache_hits_with_identical_tables(run):
    first, second = run.manifest(run.first), run.manifest(run.second)
    assert set(first["stages"]) == set(second["stages"]) == {"task", "codesign", "spool"}
    assert all(s["cache"] == "miss" for s in first["stages"].values())
    assert all(s["cache"] == "hit" for s in second["stages"].values())
    assert second["tables"] == first["tables"]
    for j in JOINTS:  # the CAD files come along with the cached entry, byte for byte
        for s in ("variable", "constant"):
            name = f"{j}_{s}.dxf"
            again, before = run.second.run_dir / "spool" / name, run.first.run_dir / "spool" / name
            assert again.read_bytes() == before.read_bytes()
