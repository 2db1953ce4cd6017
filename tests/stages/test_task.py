"""The task stage (issue 23): the robot and task resolved once, a typed result that survives its own tables, and the
stages downstream reading it instead of solving the IK again."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.pipeline.load import load_spec
from pnsa_cli.results import StageOutput
from pnsa_cli.stages import task
from pnsa_cli.tracking import store

SPECS = Path(__file__).resolve().parents[1] / "specs"
REPO = SPECS.parents[1]
CASES = {
    "arm": REPO / "specs" / "paper" / "schmit2012-arm.yaml",  # closed-form IK, Cartesian waypoints
    "leg": SPECS / "telescoping_leg.yaml",  # a prismatic joint, a via point
    "scara": SPECS / "scara_small.yaml",  # numeric IK, revolute and prismatic
    "ur5e": SPECS / "ur5e_constrained.yaml",  # six joints, some sprung
}


def _equal(a, b) -> None:
    """Two dataclasses (a TaskSetup and what it holds) equal field by field, arrays bit for bit."""
    assert type(a) is type(b)
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x):
            _equal(x, y)
        elif isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            assert x is not None and y is not None, f.name
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y), err_msg=f.name)
        else:
            assert x == y, f.name


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_setup_reads_back_exactly_from_memory_and_from_its_parquet_files(case, tmp_path):
    spec = load_spec(CASES[case], [])
    out = task.run(spec, {}, lambda d: lambda a, b: None)
    setup, _, problems = task.resolve(spec)
    assert not problems
    _equal(task.TaskSetup.read(out), setup)
    store.save_stage_folder(tmp_path / "task", out)
    stored, _ = store.load_stage_folder(tmp_path / "task")
    _equal(task.TaskSetup.read(stored), setup)
    # every joint quantity carries its unit by joint type (rad or m), in the file's own metadata
    joints = stored.tables["joints"]
    for j, kind in enumerate(setup.types, start=1):
        shown = joints.joint_units.get("q_lower", {}).get(str(j), joints.units["q_lower"])
        assert shown == ("m" if kind == "prismatic" else "rad")


def test_waypoint_joints_are_where_the_targets_are():
    """The IK's joint values put the end effector on each Cartesian target (to the IK's tolerance, 1e-6 m here)."""
    from pnsa_cli.robot.model import Robot

    spec = load_spec(CASES["scara"], [])
    setup, robot, _ = task.resolve(spec)
    assert isinstance(robot, Robot)
    fk = robot.forward_kinematics(setup.q_bar)
    for k, kind in enumerate(setup.kinds):
        if kind == "position":
            assert np.linalg.norm(fk[k] - setup.xyz[k]) < 1e-6, setup.waypoint_names[k]
    assert setup.q_bar.shape == (len(spec.task.waypoints), robot.n)


def test_the_codesign_waypoints_table_is_the_task_stages_without_its_stop_column():
    spec = load_spec(CASES["leg"], [])
    out = task.run(spec, {}, lambda d: lambda a, b: None)
    setup = task.TaskSetup.read(out)
    wp = out.tables["waypoints"].frame
    assert list(wp.columns) == ["name", "kind", "t1", "t2", "stop", "x", "y", "z"]
    assert wp.stop.tolist() == [w.stop for w in spec.task.waypoints] and False in wp.stop.tolist()  # the via point
    assert [w.name for w in setup.windows()] == [w.name for w in spec.task.waypoints]


def _problems(path, *overrides: str) -> list[str]:
    from pnsa_cli.errors import SpecError

    with pytest.raises(SpecError) as err:
        load_spec(path, list(overrides))
    return [p for p, _ in err.value.problems]


def test_task_problems_are_the_task_stages_and_the_codesign_check_does_not_repeat_them():
    """An unknown sprung joint is the task stage's to report (robot.springs.0), once: the codesign check, which also
    resolves the joints, says nothing more about it."""
    found = _problems(CASES["arm"], "robot.springs=[nope]")
    assert [p for p in found if not p.startswith("spool.")] == ["robot.springs.0"]  # (spool.joints: its own, then unsprung)


def test_the_codesign_check_reports_its_own_section_and_the_task_check_does_not():
    assert _problems(CASES["arm"], "codesign.sweep_joint=7") == ["codesign.sweep_joint"]
    assert _problems(CASES["arm"], "codesign.spring_range=[[0, 1]]") == ["codesign.spring_range"]


def test_a_task_output_without_its_stage_is_not_read_silently():
    with pytest.raises(KeyError):
        task.TaskSetup.read(StageOutput(tables={}))
