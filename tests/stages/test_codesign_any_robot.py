"""Co-design for any serial robot (issue 14), end to end through the codesign and spool stages at reduced
resolution: a 1-joint pendulum in joint space, a 7-joint arm from Cartesian waypoints with springs on two
joints, and the robot's limits and names as the spec gives them."""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.robot.model import Robot
from tests.conftest import REPO
from tests.stages.test_checks import check, stage_outputs

ROBOTS = REPO / "specs" / "robots"


def _spec(urdf: str, waypoints: list, period: float, n_t: int, **robot) -> dict:
    return {
        "name": "any-robot",
        "robot": {"urdf": str(ROBOTS / urdf), "end_effector": "end_effector", **robot},
        "task": {"period": period, "periodic": True, "waypoints": waypoints},
        "codesign": {"time_intervals": n_t, "spring_intervals": 4, "max_iterations": 20, "lambda_sweep": [0.2]},
    }


@pytest.fixture(scope="module")
def pendulum():
    data = _spec(
        "pendulum.urdf",
        [
            {"name": "low", "t": [0.0, 0.5], "joints": [-0.5]},
            {"name": "high", "t": [1.5, 2.0], "joints": {"pivot": 0.6}},
            {"name": "back", "t": [3.0, 3.0], "joints": [-0.5]},
        ],
        3.0,
        12,
        transmission={"pivot": 10.0},
    )
    data["codesign"]["spring_range"] = [[-1.0, 1.0]]
    data["spool"] = {"points": 61, "outline_points": 181, "check_points": 101,
                     "joints": [{"anchor_distance": 0.15, "max_radius": 0.05, "pre_extension": 0.2, "sized": "pair"}]}  # fmt: skip
    return stage_outputs(data)


def test_a_one_joint_robot_runs_end_to_end(pendulum):
    cd = pendulum["codesign"]
    t2 = cd.tables["table2"].frame
    assert set(t2.joint) == {1} and len(t2) == 6
    cost = {m.name: m.value for m in cd.metrics}
    assert cost["cost_nonlinear_optimal"] < cost["cost_none_optimal"] < cost["cost_none_initial"]
    # joint-space waypoints are held exactly, by list or by name
    tr = cd.tables["trajectory"].frame
    opt = tr[(tr.design == "nonlinear") & (tr.trajectory == "optimal")]
    assert np.allclose(opt[(opt.t >= 1.5) & (opt.t <= 2.0)].q, 0.6, atol=1e-12)
    # the transmission: torques at the motor are the joint's divided by the ratio
    np.testing.assert_allclose(opt.u_motor, opt.u / 10.0, rtol=1e-15)
    limits = cd.tables["limits"].frame
    assert limits.transmission.tolist() == [10.0] and limits.sprung.tolist() == [True]
    assert check(pendulum, "spool", "torque_error").status == "pass"
    assert set(pendulum["spool"].tables["profiles"].frame.joint) == {"pivot"}


@pytest.mark.slow
def test_a_seven_joint_arm_with_springs_on_two_joints():
    robot = Robot.from_urdf_file(ROBOTS / "panda.urdf", "end_effector")
    # reachable targets by construction: forward kinematics of two configurations within the limits
    q_a = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    q_b = np.array([0.5, 0.1, 0.0, -1.6, 0.0, 1.8, 0.8])
    p_a, p_b = robot.forward_kinematics(np.stack([q_a, q_b]))
    data = _spec(
        "panda.urdf",
        [
            {"name": "a", "t": [0.0, 0.5], "position": p_a.tolist()},
            {"name": "b", "t": [2.0, 2.5], "position": p_b.tolist()},
            {"name": "a-again", "t": [4.0, 4.0], "position": p_a.tolist()},
        ],
        4.0,
        8,
        springs=["joint2", "joint4"],
        velocity_limit="none",
    )
    data["task"]["initial_guess"] = q_a.tolist()
    data["codesign"]["sweep_joint"] = 2
    out = stage_outputs(data)
    cd = out["codesign"]
    tr = cd.tables["trajectory"].frame
    nl = tr[(tr.design == "nonlinear") & (tr.trajectory == "optimal")]
    unsprung = [1, 3, 5, 6, 7]
    assert (nl[nl.joint.isin(unsprung)].w == 0.0).all()  # no spring on the other five joints
    assert set(cd.tables["springs"].frame.joint) == {2, 4}
    y = cd.tables["nodes"].frame
    assert set(y[y.vector == "Y"].joint) == {2, 4}
    # the waypoints are the numeric IK's (7 joints: redundant), held within their windows to 1e-6 m
    assert {m.name: m.value for m in cd.metrics}["max_stop_violation"] < 1e-6
    assert check(out, "codesign", "effort_limit").status == "pass"  # the Panda's 87 / 12 N m are far above this slow motion
    cost = {m.name: m.value for m in cd.metrics}
    assert cost["cost_nonlinear_optimal"] <= cost["cost_none_optimal"] + 1e-9


def test_no_spring_design_does_not_depend_on_which_joints_carry_springs():
    """Regression (issue 22): runs of the paper arm that differed only in robot.springs gave no-spring metrics
    that differed by up to 3e-7 relative (mean |u1|, 4e-5 %). The multi-start also started the no-spring design
    from the sprung designs' optima: every start reached the same optimum to rounding, and whichever rounding
    favoured won. It now starts only from the initial trajectory, so every no-spring number is the same, bit for
    bit: metrics, Table 2 rows, trajectory, nodes and path. tests/specs/schmit_small.yaml, codesign only (no
    lambda sweep beyond lambda_nonlinear, no Fig. 7: they do not touch the no-spring design)."""
    import yaml
    from pandas.testing import assert_frame_equal

    from tests.conftest import SPECS

    data = yaml.safe_load((SPECS / "schmit_small.yaml").read_text())
    runs = {}
    for springs in ("all", ["yaw", "shoulder"]):
        changes = {"stages": ["codesign"], "robot.springs": springs, "codesign.stiffness_constraint": None,
                   "codesign.lambda_sweep": [0.2]}  # fmt: skip
        runs[str(springs)] = stage_outputs(yaml.safe_load(yaml.safe_dump(data)), changes)["codesign"]
    every, two = runs.values()
    none = lambda name: "_none" in name  # noqa: E731 - cost_none_*, mean_abs_u*_none_*, peak_speed_none, multistart_*_none, ...
    got = [{m.name: m.value for m in out.metrics if none(m.name)} for out in (every, two)]
    assert len(got[0]) >= 12 and got[0] == got[1]  # ==: bit for bit
    assert every.tables["limits"].frame.sprung.tolist() == [True, True, True]  # the runs did differ in their springs
    assert two.tables["limits"].frame.sprung.tolist() == [True, True, False]
    for table in ("table2", "trajectory", "nodes", "path"):
        a, b = (out.tables[table].frame for out in (every, two))
        a, b = (f[f.design == "none"].reset_index(drop=True) for f in (a, b))
        assert len(a)
        assert_frame_equal(a, b, check_exact=True)
    sprung = [next(m.value for m in out.metrics if m.name == "cost_nonlinear_optimal") for out in (every, two)]
    assert sprung[0] != sprung[1]  # while the sprung designs do change with the springs


def _ik_note(path, *overrides: str) -> str:
    from pnsa_cli.pipeline.load import load_spec
    from pnsa_cli.stages.task import resolve

    # registry (): no stage checks at load (this IK may leave the example's spring ranges, which codesign's check refuses)
    setup, _, problems = resolve(load_spec(path, list(overrides), registry=()))
    assert not problems, problems
    return "; ".join(setup.ik_rules)


def test_ik_note_is_one_true_sentence_per_rule():
    """Regression (issue 22): the waypoints' IK note repeated the numeric IK's sentence and contradicted itself about
    its start ("the first the one nearest to the zero configuration ...; ... the first the one nearest to the given
    initial guess"): each waypoint was solved alone from the previous one's joints, which the rule called "the given
    initial guess". Now one sentence per rule, saying what the first waypoint started from, or nothing where the
    first waypoint is given in joint space."""
    ur5e = REPO / "specs" / "examples" / "ur5e-pick-place.yaml"  # numeric IK, pose waypoints, task.initial_guess given
    note = _ik_note(ur5e, "task.initial_guess=null")
    assert note.count("numeric IK") == 1 and note.count("the first the one nearest to") == 1
    assert "the first the one nearest to the zero configuration clipped into the limits (task.initial_guess is not given)" in note
    note = _ik_note(ur5e)
    assert note.count("numeric IK") == 1 and "the first the one nearest to task.initial_guess" in note
    assert "zero configuration" not in note
    assert "repeats an earlier one's" in note  # home-again is home's pose: it takes home's joint values
    # the first waypoint given in joint space: every IK start is the previous waypoint's joints, none the guess
    import yaml

    waypoints = yaml.safe_load(ur5e.read_text())["task"]["waypoints"]
    for k in (0, 3):
        waypoints[k] = {"name": waypoints[k]["name"], "t": waypoints[k]["t"], "joints": [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]}
    note = _ik_note(ur5e, "task.waypoints=" + yaml.safe_dump(waypoints, default_flow_style=True).strip())
    assert note.startswith("joint-space waypoints as given; numeric IK") and note.count("numeric IK") == 1
    assert "the first the one nearest" not in note and "initial_guess" not in note
    # the closed form (the paper arm) needs no start: a given guess is said to be unused
    arm = REPO / "tests" / "specs" / "schmit_small.yaml"
    assert _ik_note(arm).startswith("closed form") and "initial_guess" not in _ik_note(arm)
    assert "task.initial_guess is not used (the closed form needs no start)" in _ik_note(arm, "task.initial_guess=[0.0, 0.3, -0.6]")
