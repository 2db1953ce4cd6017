"""Impossible URDFs are refused in pnsa's words, by element and attribute (issue 22: 'bad input never runs'
holds for URDF content too), and urdfdom's own C++ lines never reach the user.

Each case mutates the valid 4-joint chain tests/robot/data/mixed4.urdf in one place; the valid file and
every example robot pass (test_example_robots_are_possible)."""

from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.robot.model import Robot, UrdfError
from pnsa_cli.robot.urdf_check import urdf_problems
from tests.conftest import REPO, run_subprocess

DATA = Path(__file__).resolve().parent / "data"
MIXED = (DATA / "mixed4.urdf").read_text()
ROBOTS = REPO / "specs" / "robots"


def _first_inertial(xml: str) -> tuple[str, str]:
    """The first link with an <inertial>, and its <mass .../> and <inertia .../> lines."""
    import re

    link = re.search(r'<link name="([^"]+)">\s*<inertial>', xml).group(1)
    return link, re.search(r"<mass [^>]*/>", xml).group(0), re.search(r"<inertia [^>]*/>", xml).group(0)


LINK, MASS, INERTIA = _first_inertial(MIXED)


def _limit_of(joint: str) -> str:
    import re

    block = MIXED[MIXED.index(f'<joint name="{joint}"'):]
    return re.search(r"<limit [^>]*/>", block).group(0)


CASES = [
    ("nan mass", MASS, '<mass value="nan"/>', rf"link '{LINK}' <inertial> <mass value=\"nan\">: must be a finite number \[kg\]"),
    ("inf mass", MASS, '<mass value="inf"/>', rf"link '{LINK}' <inertial> <mass value=\"inf\">: must be a finite number"),
    ("negative mass", MASS, '<mass value="-2"/>', rf"link '{LINK}' <inertial> <mass value=\"-2\">: a mass cannot be negative"),
    ("negative izz", INERTIA, '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="-0.001"/>',
     rf"link '{LINK}' <inertial> <inertia .*>: not positive semi-definite"),
    ("triangle inequality", INERTIA, '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.03"/>',
     rf"link '{LINK}' <inertial> <inertia .*>: principal moments .* break the triangle inequality \(0.03 > 0.01 \+ 0.01\)"),
    ("unparsable inertia", INERTIA, '<inertia ixx="a lot" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>',
     rf"link '{LINK}' <inertial> <inertia ixx=\"a lot\">: must be a finite number \[kg m\^2\]"),
    ("revolute without limit", _limit_of("j1"), "", r"joint 'j1' \(type revolute\): has no <limit lower upper effort velocity>"),
    ("prismatic without velocity", _limit_of("j3"), _limit_of("j3").replace('velocity="', 'speed="'),
     r"joint 'j3' <limit>: velocity is missing \(the URDF standard requires it\) \[m/s\]"),
    ("reversed limits", _limit_of("j1"), '<limit lower="1" upper="-1" effort="10" velocity="5"/>',
     r"joint 'j1' <limit lower=\"1\" upper=\"-1\">: lower is above upper \[rad\]"),
    ("zero axis", '<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>', r"joint '\w+' <axis xyz=\"0 0 0\">: a joint axis cannot be zero"),
    ("nan origin", '<origin xyz="', '<origin xyz="nan 0 ', r"<origin xyz=\"nan 0 .*\">: needs three finite numbers \[m\]"),
    ("floating base", '<joint name="j1" type="revolute">', '<joint name="j1" type="floating">',
     r"joint 'j1' type=\"floating\": pnsa models fixed-base robots"),
    ("unknown parent", '<parent link="bracket"/>', '<parent link="brackett"/>', r"<parent link=\"brackett\">: no link of that name"),
]  # fmt: skip


@pytest.mark.parametrize("name, old, new, message", CASES, ids=[c[0] for c in CASES])
def test_impossible_urdf_is_refused_naming_element_and_attribute(name, old, new, message):
    assert old in MIXED, name
    bad = MIXED.replace(old, new, 1)
    problems = urdf_problems(bad)
    assert len(problems) >= 1 and any(__import__("re").search(message, p) for p in problems), problems
    with pytest.raises(UrdfError) as info:
        Robot.from_urdf_string(bad)
    assert info.value.problems == problems


def test_the_valid_chain_and_every_example_robot_are_possible():
    assert urdf_problems(MIXED) == []
    for path in sorted(ROBOTS.glob("*.urdf")):
        assert urdf_problems(path.read_text()) == [], path.name


def test_a_point_mass_and_a_thin_rod_are_possible():
    """Edge cases that are bodies: zero inertia (a point mass), and a rod (I_axis = 0, I_a = I_b: the triangle
    inequality holds with equality), each with URDF-style 6-digit rounding."""
    point = MIXED.replace(INERTIA, '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>', 1)
    rod = MIXED.replace(INERTIA, '<inertia ixx="0.0208583" ixy="0" ixz="0" iyy="0.0208583" iyz="0" izz="0"/>', 1)
    assert urdf_problems(point) == [] and urdf_problems(rod) == []


def test_inertia_rotation_does_not_change_the_verdict():
    """Semi-definiteness and the triangle inequality are properties of the principal moments: a valid tensor
    rotated stays valid, an impossible one stays impossible."""
    rng = np.random.default_rng(4)
    Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    for moments, ok in (((0.01, 0.02, 0.025), True), ((0.01, 0.01, 0.03), False)):
        I = Q @ np.diag(moments) @ Q.T
        tag = (f'<inertia ixx="{float(I[0, 0])!r}" ixy="{float(I[0, 1])!r}" ixz="{float(I[0, 2])!r}" iyy="{float(I[1, 1])!r}" '
               f'iyz="{float(I[1, 2])!r}" izz="{float(I[2, 2])!r}"/>')  # fmt: skip
        assert (urdf_problems(MIXED.replace(INERTIA, tag, 1)) == []) is ok


@pytest.mark.slow
def test_cli_names_the_file_and_keeps_urdfdom_quiet(tmp_path):
    """Through a real process (urdfdom writes to the process's file descriptor 2, which an in-process runner
    does not see): exit 2, one line per problem naming the spec field, the file, the link and the attribute,
    and none of urdfdom's own lines ('Could not parse inertial element', 'Error:')."""
    spec = (REPO / "specs" / "paper" / "schmit2012-arm.yaml").read_text()
    urdf = (ROBOTS / "schmit2012-arm.urdf").read_text()
    import re

    bad = re.sub(r'<mass value="[^"]*"/>', '<mass value="nan"/>', urdf, count=1)
    (tmp_path / "arm.urdf").write_text(bad)
    (tmp_path / "arm.yaml").write_text(re.sub(r"urdf: \S+", "urdf: arm.urdf", spec, count=1))
    r = run_subprocess("validate", tmp_path / "arm.yaml", timeout=120)
    assert r.code == 2, (r.stdout, r.stderr)
    assert r.err_lines == ["robot.urdf: arm.urdf: link 'link1' <inertial> <mass value=\"nan\">: must be a finite number [kg]"]
    assert "Could not parse" not in r.stderr + r.stdout and "Error:" not in r.stderr + r.stdout
