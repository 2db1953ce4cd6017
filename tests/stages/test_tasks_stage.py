"""The tasks stage end to end (issue 24): two tasks, one with a payload, one recorded, share their springs; every
number of its verdict and tables re-derived from the tables beside it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from tests.conftest import run_main

SPEC = Path(__file__).resolve().parents[1] / "specs" / "two_tasks_small.yaml"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("tasks") / "runs"
    r = run_main("run", SPEC, "--out", out, "-q", "--no-figures")
    assert r.code == 0, r.stderr
    return Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())


def _t(run_dir: Path, name: str) -> pd.DataFrame:
    return pd.read_parquet(run_dir / "tasks" / f"{name}.parquet")


def test_each_task_costs_what_its_trajectory_table_integrates(run_dir):
    costs, traj = _t(run_dir, "tasks"), _t(run_dir, "trajectory")
    assert sorted(costs.task.unique()) == ["carry", "recorded"] and sorted(costs.design.unique()) == ["linear", "nonlinear"]
    for r in costs.itertuples():
        sel = traj[(traj.task == r.task) & (traj.design == r.design)]
        assert 0.5 * float((sel.weight * sel.u**2).sum()) == pytest.approx(r.C_shared, rel=1e-9)
        assert r.compromise == pytest.approx(r.C_shared / r.C_own - 1.0, rel=1e-12)
        assert r.saving_shared == pytest.approx(1.0 - r.C_shared / r.C_no_spring, rel=1e-12)
    # a recorded task's own springs are the best for its given motion: sharing can only cost it
    rec = costs[costs.task == "recorded"]
    assert (rec.compromise > 0).all()
    # the recorded task's motion is the file's spline, the same for its own and the shared springs
    rec_traj = traj[traj.task == "recorded"]
    lin, nl = (rec_traj[rec_traj.design == d].sort_values(["joint", "t"]) for d in ("linear", "nonlinear"))
    np.testing.assert_array_equal(lin.q.to_numpy(), nl.q.to_numpy())


def test_the_ranges_table_is_what_each_task_visits(run_dir):
    ranges, traj = _t(run_dir, "ranges"), _t(run_dir, "trajectory")
    for r in ranges.itertuples():
        sel = traj[(traj.task == r.task) & (traj.design == "nonlinear") & (traj.joint == r.joint)]
        assert r.q_min == pytest.approx(sel.q.min(), abs=1e-12) and r.q_max == pytest.approx(sel.q.max(), abs=1e-12)


def test_the_shared_spring_is_the_one_the_trajectories_feel(run_dir):
    """w in the trajectory table of every task is the shared spring's profile at its q (springs table, interpolated)."""
    springs, traj = _t(run_dir, "springs"), _t(run_dir, "trajectory")
    for j in (1, 2):
        sp = springs[(springs.spring == "shared") & (springs.design == "nonlinear") & (springs.joint == j)].sort_values("q")
        sel = traj[(traj.design == "nonlinear") & (traj.joint == j)]
        w = np.interp(sel.q, sp.q, sp.w)
        assert np.max(np.abs(w - sel.w)) <= 5e-3 * np.max(np.abs(sp.w))  # the profile's 400-point grid, linearly interpolated


def test_the_effort_check_re_derives_with_the_payload_in_the_dynamics(run_dir):
    checks, traj = _t(run_dir, "checks"), _t(run_dir, "trajectory")
    effort = {1: 120.0, 2: 60.0}  # specs/robots/two-link-arm.urdf
    sel = traj[traj.design == "nonlinear"]
    use = max(float(sel[sel.joint == j].u.abs().max()) / e for j, e in effort.items())
    row = checks.set_index("check").loc["effort_limit"]
    assert row.value == pytest.approx(use, rel=1e-9) and row.status == ("pass" if use <= 1 else "fail")
    # the payload is in u0 while it is carried: the carry task's shoulder torque jumps at the pick's end (t = 0.25 s)
    carry = traj[(traj.task == "carry") & (traj.design == "nonlinear") & (traj.joint == 1)].sort_values("t")
    before, after = carry[carry.t < 0.25].u0.iloc[-1], carry[carry.t > 0.25].u0.iloc[0]
    assert abs(after - before) > 1.0  # N m: 2 kg at ~0.7 m is ~14 N m of gravity torque


def test_task_and_tasks_together_or_a_task_off_the_grid_are_spec_errors(tmp_path):
    data = yaml.safe_load(SPEC.read_text())
    data["robot"]["urdf"] = str((SPEC.parent / data["robot"]["urdf"]).resolve())
    data["tasks"][1]["trajectory"]["file"] = str((SPEC.parent / data["tasks"][1]["trajectory"]["file"]).resolve())
    both = {**data, "task": data["tasks"][0]}
    both["task"] = {k: v for k, v in both["task"].items() if k not in ("name", "weight")}
    (tmp_path / "both.yaml").write_text(yaml.safe_dump(both))
    r = run_main("validate", tmp_path / "both.yaml")
    assert r.code == 2 and any(line.startswith("tasks: give one task") for line in r.err_lines), r.stderr
    off = yaml.safe_load(yaml.safe_dump(data))
    off["tasks"][0]["waypoints"][1]["t"] = [1.1, 1.25]
    (tmp_path / "off.yaml").write_text(yaml.safe_dump(off))
    r = run_main("validate", tmp_path / "off.yaml")
    assert r.code == 2 and r.err_lines[0].startswith("tasks.0.waypoints.1.t: window edge 1.1 s is not a node time"), r.stderr


def test_the_tasks_figures_are_readable(run_dir):
    """Both figures of the stage pass the figure checks every paper figure passes (labels with units, a key for
    every curve, nothing off the canvas), alone and overlaid on themselves."""
    import matplotlib.pyplot as plt

    from pnsa_cli.report.figures import tasks as figures
    from pnsa_cli.tracking import store
    from tests.report import figcheck

    out, _ = store.load_stage_folder(run_dir / "tasks")
    drawn = figures.draw(out)
    assert set(drawn) == {"tasks_springs", "tasks_costs"}
    for name, fig in {**drawn, **figures.overlay(out, out).figures}.items():
        width, height = fig.get_size_inches()
        assert not figcheck.all_problems(fig, width, height, None), name
        plt.close(fig)
