"""The designs issue 22 found broken, run end to end through the CLI (no figures), each verdict re-derived from
its own tables (tests/rederive.py): a telescoping (revolute + prismatic) leg, a SCARA with codesign, spool and
emulation, and a 6-joint arm with springs on two joints and the stiffness constraint on one of them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from pnsa_cli.robot.model import Robot
from pnsa_cli.tracking import store
from tests.conftest import REPO, run_main
from tests.rederive import rederive

SPECS = REPO / "tests" / "specs"


def _run(spec: str, out: Path) -> Path:
    r = run_main("run", SPECS / spec, "--out", out, "-q", "--no-figures")
    assert r.code == 0, r.stderr
    return Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())


def _manifest(run: Path) -> dict:
    return json.loads((run / "manifest.json").read_text())


def _checks(run: Path, stage: str) -> dict[str, str]:
    frame = pd.read_parquet(run / stage / "checks.parquet")
    return dict(zip(frame.check, frame.status, strict=True))


@pytest.fixture(scope="module")
def leg(tmp_path_factory) -> Path:
    return _run("telescoping_leg.yaml", tmp_path_factory.mktemp("leg"))


def test_telescoping_leg_runs_and_its_verdict_is_its_tables(leg):
    m = _manifest(leg)
    assert m["status"] == "complete" and m["verdict"]["status"] == "feasible"
    assert rederive(leg) == []


def test_telescoping_leg_prismatic_joint_is_in_metres_and_newtons(leg):
    """Regression (issue 22: a prismatic joint came out in rad, Nm and Nm/rad, and its figures in 'degrees')."""
    schema = pq.read_schema(leg / "codesign" / "trajectory.parquet")
    per_joint = json.loads(schema.metadata[b"pnsa.joint_units"])
    assert per_joint["q"] == {"1": "rad", "2": "m"} and per_joint["u"] == {"1": "Nm", "2": "N"} and per_joint["qdd"]["2"] == "m/s^2"
    springs = store.read_table(leg / "codesign" / "springs.parquet")
    assert springs.joint_units["stiffness"] == {"1": "Nm/rad", "2": "N/m"}
    for name in ("stiffness_points", "constrained_spring", "lambda_sweep"):  # the prismatic joint's own tables
        t = store.read_table(leg / "codesign" / f"{name}.parquet")
        assert t.units["q"] == "m" and t.units["w"] == "N", name
    metrics = pd.read_parquet(leg / "metrics.parquet").set_index("metric")
    assert metrics.loc["mean_abs_u1_nonlinear_optimal", "unit"] == "Nm" and metrics.loc["mean_abs_u2_nonlinear_optimal", "unit"] == "N"
    assert metrics.loc["peak_linear_speed_nonlinear", "unit"] == "m/s" and metrics.loc["peak_speed_nonlinear", "unit"] == "rad/s"
    assert metrics.loc["shift_telescope", "unit"] == "N" and metrics.loc["shift_hip", "unit"] == "Nm"
    notes = json.loads((leg / "spool" / "stage.json").read_text())["notes"]
    telescope = next(n for n in notes if n.startswith("telescope:"))
    assert " m, n = 20 rad/m" in telescope and " N peak" in telescope and " rad" not in telescope.split(" m, ")[0]
    validation = store.read_table(leg / "spool" / "validation.parquet")
    assert validation.joint_units["q"] == {"hip": "rad", "telescope": "m"}


@pytest.mark.slow  # codesign, spool and the exact PNSA map of the emulation: ~10 s
def test_scara_codesign_spool_emulation_and_its_tool_yaw(tmp_path):
    """Regression (issue 22): a SCARA's reachable tool yaw was refused ('give a position target instead'), and on a
    SCARA the programmable law's clipped slider spike passed its checks. The yaw waypoint is now met, and every
    check, the emulation's per-law slider limits among them, is what the tables show."""
    run = _run("scara_small.yaml", tmp_path)
    assert _manifest(run)["status"] == "complete"
    assert rederive(run) == []
    robot = Robot.from_urdf_file(REPO / "specs" / "robots" / "scara.urdf")
    traj = pd.read_parquet(run / "codesign" / "trajectory.parquet")
    opt = traj[(traj.design == "nonlinear") & (traj.trajectory == "optimal")]
    q = np.column_stack([opt[opt.joint == j].sort_values("t").q.to_numpy() for j in range(1, 5)])
    t = opt[opt.joint == 1].sort_values("t").t.to_numpy()
    at = np.flatnonzero((t >= 0.75 - 1e-12) & (t <= 1.0 + 1e-12))  # the pick window
    p, R = robot.frame_pose(q[at])
    assert np.abs(p - np.array([0.45, -0.15, 0.08])).max() < 1e-6  # IK tolerance 1e-9 m; the Hermite window holds q exactly
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    assert np.abs(yaw - 0.5).max() < 1e-6
    em = _checks(run, "emulation")
    assert {"programmable_slider_speed_limit", "programmable_slider_force_limit", "programmable_converged"} <= set(em)
    sched = pd.read_parquet(run / "emulation" / "schedule.parquet")
    law = sched[sched.schedule == "programmable"]
    assert law.slider_speed.abs().max() <= 0.1 * (1 + 1e-6)  # limits.slider_speed, at every sample of the law
    assert law.q_m.between(0.0, 0.95).all()


@pytest.mark.slow  # the UR5e's multi-start co-design at N_t = 12: ~15 s
def test_six_joint_arm_with_springs_on_two_joints_and_the_stiffness_constraint(tmp_path):
    """Regression (issue 22: 'internal error: ValueError: factor blocks differ from the blocks this solver was set
    up with'). The run completes, the Fig. 7 bounds hold on the shoulder, the unsprung joints carry no spring."""
    run = _run("ur5e_constrained.yaml", tmp_path)
    m = _manifest(run)
    assert m["status"] == "complete"
    checks = _checks(run, "codesign")
    assert checks["stiffness_bounds"] == "pass" and checks["effort_limit"] == "pass"
    traj = pd.read_parquet(run / "codesign" / "trajectory.parquet")
    assert (traj[~traj.joint.isin([2, 3])].w == 0.0).all()
    pts = pd.read_parquet(run / "codesign" / "stiffness_points.parquet")
    assert (pts.stiffness >= pts.k_min - 1e-9).all() and pts.active.any()
    assert rederive(run) == []


def test_rederive_sees_a_check_that_passes_beside_its_violation(leg, tmp_path):
    """Not vacuous: the same run with its effort limit check turned to pass while its value says 2x the limit, and
    a spool outline made concave in its table, is reported twice."""
    copy = tmp_path / leg.name
    shutil.copytree(leg, copy)
    path = copy / "codesign" / "checks.parquet"
    t = store.read_table(path)
    frame = t.frame.copy()
    frame.loc[frame.check == "effort_limit", "value"] = 2.0
    store.write_table(path, store.Table(frame, t.units, t.description))
    o = store.read_table(copy / "spool" / "outlines.parquet")
    bent = o.frame.copy()
    k = bent.index[(bent.joint == "hip") & (bent.spool == "variable")][len(bent) // 8]
    bent.loc[k, ["x", "y"]] = 0.0  # a vertex pulled into the axis: the outline turns inward there
    store.write_table(copy / "spool" / "outlines.parquet", store.Table(bent, o.units, o.description))
    problems = rederive(copy)
    assert any(p.startswith("codesign.effort_limit: the check says 2.0") for p in problems), problems
    assert any(p.startswith("spool.outline_convex") for p in problems), problems


@pytest.mark.slow
def test_the_paper_runs_verdicts_are_their_tables(paper_small):
    for run in (paper_small.braun, paper_small.schmit):
        assert rederive(run) == [], run.name
