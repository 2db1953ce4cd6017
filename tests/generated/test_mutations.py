"""Generated designs mutated into invalid ones (issue 22, item 2): bad input never runs, and says why in pnsa's words.

A valid design from tests/generated/strategies.py gets one defect, in its URDF (a link's mass NaN, negative or
infinite; an inertia that is not positive definite, breaks the triangle inequality or has a negative moment; a
revolute joint without <limit>; a zero axis; a branch, so the robot is a tree; a floating joint; a mimic joint) or
in its spec (a field that contradicts the robot or the task). For every one, `pnsa validate` and `pnsa run`:
- exit 2 with exactly one line on stderr and nothing on stdout;
- that line names the URDF file (its own name, arm-<defect>.urdf, so the spec field `robot.urdf` does not count), the
  link or joint, and the field (mass, inertia, limit, axis, ...); a spec defect's line starts with its field path;
- none of urdfdom's C++ lines ("Error:   Inertial: mass [nan] is not a float", "at line 380 in .../link.cpp"):
  urdfdom writes them to the process's file descriptor 2 directly, so the streams are captured at the descriptor
  (pytest's capfd) besides what pnsa's consoles print, and a fresh interpreter confirms it for a few;
- no run folder (nor its hidden temporary folder) is left in --out.
"""

from __future__ import annotations

import math
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from tests.conftest import run_main, run_subprocess
from tests.generated.strategies import Body, Design, Joint, RobotDraw, designs

URDFDOM = re.compile(r"^\s*Error:|at line \d+ in |urdf_parser|Could not parse|is not a float")
# a base design every mutation starts from: valid, small, codesign only, and clear of the failures already reported
BASE = designs(min_joints=2, max_joints=3, max_waypoints=3, stage_sets=(("codesign",),), co_optimise=False,
               avoid=frozenset({"nonperiodic", "still", "all_fixed", "partial_constraint"}))  # fmt: skip
MUTATION_SETTINGS = settings(max_examples=2, phases=(Phase.generate,), deadline=None, derandomize=True, database=None,
                             suppress_health_check=list(HealthCheck), print_blob=False)  # fmt: skip


@dataclass(frozen=True)
class Mutation:
    """One defect: apply(design, data) -> (mutated design, the link or joint it names, words naming the field)."""

    name: str
    apply: Callable
    in_urdf: bool = True


def _moving_links(robot: RobotDraw) -> list[str]:
    return [j.child for j in robot.movable]


def _set_mass(value: float):
    def apply(d: Design, data):
        link = data.draw(st.sampled_from(_moving_links(d.robot)))
        inertia = d.robot.body(link).written()[1]  # the link's own moments, written as they were: only the mass changes
        return _with_robot(d, d.robot.with_body(link, mass=value, inertia=inertia)), link, ("mass",)

    return apply


def _set_inertia(make):
    def apply(d: Design, data):
        link = data.draw(st.sampled_from(_moving_links(d.robot)))
        body = d.robot.body(link)
        return _with_robot(d, d.robot.with_body(link, inertia=make(body))), link, ("inertia", "ixx", "iyy", "izz", "ixy")

    return apply


def _no_limit(d: Design, data):
    names = [j.name for j in d.robot.movable]
    joint = data.draw(st.sampled_from(names))
    robot = d.robot.with_joint(joint, kind="revolute", lower=-1.0, upper=1.0, limit=False)
    return _with_robot(d, robot), joint, ("limit",)


def _zero_axis(d: Design, data):
    joint = data.draw(st.sampled_from([j.name for j in d.robot.movable]))
    return _with_robot(d, d.robot.with_joint(joint, axis=(0.0, 0.0, 0.0))), joint, ("axis",)


def _branch(d: Design, data):
    """A second movable joint on a link that already carries the chain's next joint: a tree."""
    joints = list(d.robot.joints)
    k = data.draw(st.integers(0, len(d.robot.movable) - 1))
    parent = d.robot.movable[k].parent
    joints.append(Joint("branch", "revolute", parent, "branch_link", (0.1, 0.0, 0.0), axis=(0.0, 0.0, 1.0), lower=-1.0, upper=1.0))
    bodies = (*d.robot.bodies, Body("branch_link", 0.2, (0.05, 0.0, 0.0), box=(0.1, 0.02, 0.02)))
    robot = RobotDraw(bodies, tuple(joints), (*d.robot.link_order, len(bodies) - 1))
    return _with_robot(d, robot), "branch", ("chain", "tree", "branch")


def _floating(d: Design, data):
    first = d.robot.movable[0].name
    return _with_robot(d, d.robot.with_joint(first, kind="floating")), first, ("floating",)


def _mimic(d: Design, data):
    movable = d.robot.movable
    k = data.draw(st.integers(1, len(movable) - 1))
    return _with_robot(d, d.robot.with_joint(movable[k].name, mimic=movable[k - 1].name)), movable[k].name, ("mimic",)


def _with_robot(d: Design, robot: RobotDraw) -> Design:
    return Design(robot, d.spec, d.targets)


URDF_MUTATIONS = [
    Mutation("mass-nan", _set_mass(math.nan)),
    Mutation("mass-negative", _set_mass(-1.0)),
    Mutation("mass-inf", _set_mass(math.inf)),
    # eigenvalues -1, 1, 3 (x 0.01 kg m^2): not positive definite, though every diagonal moment is positive
    Mutation("inertia-indefinite", _set_inertia(lambda b: (0.01, 0.02, 0.0, 0.01, 0.0, 0.01))),
    # positive definite, but ixx + iyy < izz: no rigid body has it
    Mutation("inertia-triangle", _set_inertia(lambda b: (0.01, 0.0, 0.0, 0.01, 0.0, 0.05))),
    Mutation("inertia-negative-izz", _set_inertia(lambda b: (0.01, 0.0, 0.0, 0.01, 0.0, -0.01))),
    Mutation("revolute-without-limit", _no_limit),
    Mutation("zero-axis", _zero_axis),
    Mutation("tree", _branch),
    Mutation("floating-joint", _floating),
    Mutation("mimic-joint", _mimic),
]


# ---- spec defects: (design, data) -> (design, field path the line must start with)


def _spec_copy(d: Design) -> dict:
    return yaml.safe_load(yaml.safe_dump(d.spec))


def _constraint_on_unsprung(d: Design, data):
    spec = _spec_copy(d)
    names = d.robot.names
    spec["robot"]["springs"] = [names[0]]
    spec["codesign"]["sweep_joint"] = 1
    spec["codesign"]["stiffness_constraint"] = {"joint": 2, "k_min": 0.1, "at_waypoints": [spec["task"]["waypoints"][0]["name"]]}
    return Design(d.robot, spec, d.targets), "codesign.stiffness_constraint.joint"


def _spool_count(d: Design, data):
    spec = _spec_copy(d)
    sprung = d.robot.names if spec["robot"].get("springs", "all") == "all" else spec["robot"]["springs"]
    spec.pop("stages", None)
    spec["spool"] = {"joints": [{"anchor_distance": 0.15, "max_radius": 0.05}] * (len(sprung) + 1)}
    return Design(d.robot, spec, d.targets), "spool.joints"


def _beyond_limits(d: Design, data):
    """An inner joint-space waypoint (BASE tasks are periodic, >= 3 waypoints) 0.1 beyond a joint's upper limit."""
    spec = _spec_copy(d)
    lo, hi = d.robot.limits()
    finite = [k for k in range(len(lo)) if math.isfinite(hi[k])]
    assume(finite)
    i = data.draw(st.sampled_from(finite))
    w = spec["task"]["waypoints"][1]
    q = [float(hi[k] + 0.1) if k == i else float(x) for k, x in enumerate(d.targets[1]["q"])]
    spec["task"]["waypoints"][1] = {"name": w["name"], "t": w["t"], "joints": q, **({"stop": w["stop"]} if "stop" in w else {})}
    return Design(d.robot, spec, d.targets), "task.waypoints.1.joints"


def _beyond_spring_range(d: Design, data):
    """A joint-space waypoint inside the URDF limits but outside the explicit spring (and trajectory) range."""
    spec = _spec_copy(d)
    q0 = d.targets[0]["q"]
    lo, hi = d.robot.limits()
    ranges = [[float(a), float(b)] if math.isfinite(a) else [float(q - 1.0), float(q + 1.0)] for a, b, q in zip(lo, hi, q0, strict=True)]
    ranges[0] = [float(q0[0] + 1e-3), float(max(q0[0] + 0.01, ranges[0][1]))]  # the first waypoint lies just below it
    spec["codesign"]["spring_range"] = ranges
    spec["task"]["waypoints"][0] = {"name": "p1", "t": spec["task"]["waypoints"][0]["t"], "joints": [float(x) for x in q0]}
    if spec["task"].get("periodic", True):
        spec["task"]["waypoints"][-1] = {**spec["task"]["waypoints"][0], "name": spec["task"]["waypoints"][-1]["name"],
                                         "t": spec["task"]["waypoints"][-1]["t"]}  # fmt: skip
    return Design(d.robot, spec, d.targets), ("codesign.spring_range", "task.waypoints.0.joints")


def _off_grid(d: Design, data):
    spec = _spec_copy(d)
    w = spec["task"]["waypoints"][1]  # an inner window (BASE tasks are periodic with >= 3 waypoints), >= 1 interval from the next
    dt = spec["task"]["period"] / spec["codesign"]["time_intervals"]
    w["t"] = [w["t"][0] + 0.5 * dt, w["t"][1] + 0.5 * dt]
    return Design(d.robot, spec, d.targets), "task.waypoints.1.t"


def _unknown_spring(d: Design, data):
    spec = _spec_copy(d)
    springs = spec["robot"].get("springs", "all")
    spec["robot"]["springs"] = (list(d.robot.names) if springs == "all" else springs) + ["no_such_joint"]
    return Design(d.robot, spec, d.targets), f"robot.springs.{len(spec['robot']['springs']) - 1}"


def _no_end_effector(d: Design, data):
    spec = _spec_copy(d)
    spec["robot"]["end_effector"] = "no_such_frame"
    return Design(d.robot, spec, d.targets), "robot.end_effector"


def _guess_length(d: Design, data):
    spec = _spec_copy(d)
    spec["task"]["initial_guess"] = [0.0] * (len(d.robot.names) + 1)
    w = spec["task"]["waypoints"][1]
    for key in ("joints", "pose"):
        w.pop(key, None)
    w["position"] = [float(x) for x in d.targets[1]["p"]]
    return Design(d.robot, spec, d.targets), "task.initial_guess"


SPEC_MUTATIONS = [
    Mutation("constraint-on-unsprung-joint", _constraint_on_unsprung, False),
    Mutation("spool-joints-count", _spool_count, False),
    Mutation("waypoint-beyond-urdf-limits", _beyond_limits, False),
    Mutation("waypoint-beyond-spring-range", _beyond_spring_range, False),
    Mutation("window-off-grid", _off_grid, False),
    Mutation("unknown-sprung-joint", _unknown_spring, False),
    Mutation("no-end-effector-frame", _no_end_effector, False),
    Mutation("initial-guess-length", _guess_length, False),
]


# ---- the property


def write_mutant(design: Design, folder: Path, urdf_name: str) -> Path:
    """spec.yaml and the URDF (under its own name) in folder."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    (folder / urdf_name).write_text(design.urdf)
    spec = yaml.safe_load(yaml.safe_dump(design.spec))
    spec["robot"]["urdf"] = urdf_name
    (folder / "spec.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    return folder / "spec.yaml"


def assert_refused(command: str, code: int, stdout: str, stderr: str, out: Path, urdf_name: str, mutation: Mutation, named: str, words) -> None:
    lines = [line for line in stderr.splitlines() if line.strip()]
    what = f"pnsa {command} of {mutation.name} (on {named}): exit {code}\nstdout: {stdout}\nstderr:\n{stderr}"
    raw = [line for line in (stdout + "\n" + stderr).splitlines() if URDFDOM.search(line)]
    assert not raw, f"urdfdom's own lines reach the user: {raw}; {what}"
    assert code == 2, what
    assert not stdout.strip(), what
    assert len(lines) == 1, f"want one line for the one problem; {what}"
    line = lines[0]
    if mutation.in_urdf:
        assert urdf_name in line, f"the line does not name the URDF file {urdf_name}; {what}"
        assert re.search(rf"\b{re.escape(named)}\b", line), f"the line does not name {named}; {what}"
        assert any(w in line for w in words), f"the line names none of {words}; {what}"
    else:
        fields = (named,) if isinstance(named, str) else named
        assert line.startswith(tuple(f"{f}:" for f in fields)), f"the line does not start with the field {' or '.join(fields)}; {what}"
    left = [p.name for p in out.iterdir() if p.name != ".cache"] if out.exists() else []
    assert not left, f"pnsa {command} of a bad spec left {left} in --out"


def _check_mutation(mutation: Mutation, design: Design, data, root: Path, capfd, fresh_process: bool = False) -> None:
    result = mutation.apply(design, data)
    mutant, named, words = result if mutation.in_urdf else (*result, ())
    urdf_name = f"arm-{mutation.name}.urdf"
    spec = write_mutant(mutant, root / "design", urdf_name)
    out = root / "runs"
    shutil.rmtree(out, ignore_errors=True)
    for command in ("validate", "run"):
        args = (command, spec) if command == "validate" else (command, spec, "--out", out, "-q", "--no-figures")
        if fresh_process:
            r = run_subprocess(*args, timeout=300)
            stdout, stderr = r.stdout, r.stderr
        else:
            capfd.readouterr()
            r = run_main(*args)
            fd = capfd.readouterr()
            stdout, stderr = r.stdout + fd.out, r.stderr + fd.err
        assert_refused(command, r.code, stdout, stderr, out, urdf_name, mutation, named, words)


@pytest.mark.parametrize("mutation", URDF_MUTATIONS + SPEC_MUTATIONS, ids=lambda m: m.name)
def test_a_mutated_design_is_refused_in_one_line(mutation, tmp_path, capfd):
    @MUTATION_SETTINGS
    @given(BASE, st.data())
    def prop(design, data):
        _check_mutation(mutation, design, data, tmp_path, capfd)

    prop()


@pytest.mark.slow
@pytest.mark.parametrize("mutation", [m for m in URDF_MUTATIONS if m.name in ("mass-nan", "revolute-without-limit")], ids=lambda m: m.name)
def test_a_mutated_urdf_is_refused_by_a_fresh_interpreter(mutation, tmp_path):
    """The real entry point: urdfdom's C++ lines would reach the terminal from here."""

    @settings(max_examples=1, phases=(Phase.generate,), deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck), print_blob=False)  # fmt: skip
    @given(BASE, st.data())
    def prop(design, data):
        _check_mutation(mutation, design, data, tmp_path, None, fresh_process=True)

    prop()


def test_every_base_design_is_accepted(tmp_path, capfd):
    """The mutations start from designs pnsa accepts (so a refusal is the mutation's doing): `pnsa validate` says valid."""

    @MUTATION_SETTINGS
    @given(BASE)
    def prop(design):
        spec = write_mutant(design, tmp_path / "design", "arm.urdf")
        r = run_main("validate", spec)
        fd = capfd.readouterr()
        assert r.code == 0 and "valid spec" in r.stdout, r.stderr + fd.err
        assert not fd.err.strip(), fd.err

    prop()


def test_the_urdfdom_pattern_catches_urdfdoms_lines(capfd):
    """URDFDOM is not vacuous: the lines Pinocchio's URDF parser prints for a NaN mass match it."""
    import pinocchio as pin

    base = RobotDraw((Body("base_link"), Body("link1", math.nan, box=(0.1, 0.1, 0.1)), Body("end_effector")),
                     (Joint("j1", "revolute", "base_link", "link1", lower=-1.0, upper=1.0),
                      Joint("tool", "fixed", "link1", "end_effector")), (0, 1, 2))  # fmt: skip
    capfd.readouterr()
    pin.buildModelFromXML(base.urdf())
    err = capfd.readouterr().err
    assert err.strip() and all(URDFDOM.search(line) for line in err.splitlines() if line.strip()), err


# ---- shrunk failures: tests/generated/regressions/invalid-*/ (README.md says what happens today)

REGRESSIONS = Path(__file__).resolve().parent / "regressions"
# folder -> (in the URDF?, the link, joint or spec field the line must name, words naming the field)
INVALID = {
    "invalid-mass-nan": (True, "forearm", ("mass",)),
    "invalid-mass-negative": (True, "forearm", ("mass",)),
    "invalid-mass-inf": (True, "forearm", ("mass",)),
    "invalid-inertia-indefinite": (True, "forearm", ("inertia",)),
    "invalid-inertia-triangle": (True, "forearm", ("inertia",)),
    "invalid-inertia-negative-izz": (True, "forearm", ("inertia", "izz")),
    "invalid-revolute-without-limit": (True, "elbow", ("limit",)),
    "invalid-zero-axis": (True, "elbow", ("axis",)),
    "invalid-tree": (True, "branch", ("chain", "tree", "branch")),
    "invalid-floating-joint": (True, "shoulder", ("floating",)),
    "invalid-mimic-joint": (True, "elbow", ("mimic",)),
    "invalid-end-effector-frame-missing": (False, ("robot.end_effector",), ()),
    "invalid-waypoint-beyond-spring-range": (False, ("codesign.spring_range", "task.waypoints.0.joints"), ()),
}


def test_every_invalid_regression_is_listed():
    assert sorted(p.name for p in REGRESSIONS.glob("invalid-*")) == sorted(INVALID)


@pytest.mark.parametrize("name", sorted(INVALID))
def test_invalid_regression(name, tmp_path, capfd):
    in_urdf, named, words = INVALID[name]
    # under a name of its own, so that the spec field robot.urdf does not pass for the file's name
    urdf_name = f"arm-{name}.urdf"
    (tmp_path / "design").mkdir()
    (tmp_path / "design" / urdf_name).write_text((REGRESSIONS / name / "robot.urdf").read_text())
    data = yaml.safe_load((REGRESSIONS / name / "spec.yaml").read_text())
    data["robot"]["urdf"] = urdf_name
    spec, out = tmp_path / "design" / "spec.yaml", tmp_path / "runs"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    mutation = Mutation(name, None, in_urdf)
    for command in ("validate", "run"):
        capfd.readouterr()
        args = (command, spec) if command == "validate" else (command, spec, "--out", out, "-q", "--no-figures")
        r = run_main(*args)
        fd = capfd.readouterr()
        assert_refused(command, r.code, r.stdout + fd.out, r.stderr + fd.err, out, urdf_name, mutation, named, words)
