"""Write the example robots' URDF files of specs/robots/ from the published numbers they come from.

Run from the repository root:  .venv/bin/python specs/robots/build_robots.py
tests/robot/test_example_robots.py checks that every file here equals what this script writes, so edit
the numbers below (each with its source) and rerun; never edit the .urdf files by hand. Sources and
derivations are in specs/robots/README.md. The paper arm (schmit2012-arm.urdf) is not written here:
it comes from pnsa_cli.trajectory.paper_example.fit_schmit_arm.

Conventions: SI units; every <inertial> is about the link's centre of mass with rpy = 0, i.e. the
inertia tensor is written in the link frame's axes; gravity is along -z of the base frame.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


# ----------------------------------------------------------------------------- geometry helpers


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def cylinder_inertia(m: float, r: float, length: float, axis: np.ndarray) -> np.ndarray:
    """Inertia tensor [kg m^2] about the centre of a uniform solid cylinder of mass m, radius r and the
    given length, whose axis is the unit vector ``axis``: m r^2/2 about the axis, m (3 r^2 + L^2)/12 across."""
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    i_ax = 0.5 * m * r**2
    i_tr = m * (3.0 * r**2 + length**2) / 12.0
    return i_tr * (np.eye(3) - np.outer(u, u)) + i_ax * np.outer(u, u)


def balance_inertia(I: np.ndarray) -> np.ndarray:
    """The nearest tensor a rigid body can have, by MuJoCo's `balanceinertia` rule: where the principal
    moments break the triangle inequality I_3 <= I_1 + I_2 (which every body obeys, pnsa_cli/robot/urdf_check.py),
    add the shortfall c = I_3 - I_1 - I_2 to every principal moment (then I_3 + c = I_1 + I_2 + 2c: the
    inequality holds with equality), i.e. c to the diagonal, keeping the principal axes; a tensor that obeys
    it is returned as it is."""
    moments = np.linalg.eigvalsh(I)
    c = moments[2] - moments[0] - moments[1]
    return I if c <= 0.0 else I + c * np.eye(3)


# ----------------------------------------------------------------------------- URDF writer


def _f(x: float) -> str:
    # shortest text that reads back as the same double: pi / 2 in an rpy stays exact; below 1e-15 m or
    # rad it is the rounding residue of cos(pi / 2) in d cos(alpha), written as the 0 it stands for
    x = float(x)
    s = "0" if abs(x) < 1e-15 else repr(x)
    s = s[:-2] if s.endswith(".0") else s
    return "0" if s in ("-0", "0") else s


def _vec(v) -> str:
    return " ".join(_f(float(x)) for x in v)


@dataclass
class Link:
    name: str
    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: np.ndarray | None = None  # about the COM, in link axes


@dataclass
class Joint:
    name: str
    kind: str  # revolute | prismatic | continuous | fixed
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None


@dataclass
class Urdf:
    name: str
    comment: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)

    def text(self) -> str:
        out = ['<?xml version="1.0"?>\n', f"<!-- {self.comment} -->\n",
               "<!-- Written by specs/robots/build_robots.py; do not edit by hand. -->\n",
               f'<robot name="{self.name}">\n']  # fmt: skip
        for ln in self.links:
            if ln.mass == 0.0:
                out.append(f'  <link name="{ln.name}"/>\n')
                continue
            i = ln.inertia
            assert np.allclose(i, i.T) and np.all(np.linalg.eigvalsh(i) > 0), ln.name
            out.append(
                f'  <link name="{ln.name}">\n    <inertial>\n'
                f'      <origin xyz="{_vec(ln.com)}" rpy="0 0 0"/>\n      <mass value="{_f(ln.mass)}"/>\n'
                f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
                f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>\n    </inertial>\n  </link>\n'
            )
        for j in self.joints:
            out.append(f'  <joint name="{j.name}" type="{j.kind}">\n')
            out.append(f'    <parent link="{j.parent}"/>\n    <child link="{j.child}"/>\n')
            out.append(f'    <origin xyz="{_vec(j.xyz)}" rpy="{_vec(j.rpy)}"/>\n')
            if j.kind != "fixed":
                out.append(f'    <axis xyz="{_vec(j.axis)}"/>\n')
                lim = "" if j.lower is None else f'lower="{_f(j.lower)}" upper="{_f(j.upper)}" '
                out.append(f'    <limit {lim}effort="{_f(j.effort)}" velocity="{_f(j.velocity)}"/>\n')
            out.append("  </joint>\n")
        out.append("</robot>\n")
        return "".join(out)


# ----------------------------------------------------------------------------- (a) planar leg: MIT Mini Cheetah


def mini_cheetah_leg() -> Urdf:
    """Hip and knee pitch of one MIT Mini Cheetah leg on a fixed hip (a swing leg on a test stand).

    Numbers from mit-biomimetics/Cheetah-Software, common/include/Dynamics/MiniCheetah.h ("inertia
    parameters of all bodies are determined from CAD"): thigh (hip link) 0.634 kg, COM (0, 0.016, -0.02) m,
    inertia [[1983, 245, 13], [245, 2103, 1.5], [13, 1.5, 408]] 1e-6 kg m^2, knee at (0, 0, -0.209) m;
    shank (knee link) 0.064 kg, COM (0, 0, -0.061) m, inertia diag(6, 248, 245) 1e-6 kg m^2 rotated by
    90 deg about y (= diag(245, 248, 6) 1e-6), length 0.175 m (_kneeLinkLength); joint torque = motor
    torque 3 N m x gear ratio (6 at the hip, 9.33 at the knee). The published thigh tensor is not a rigid
    body's (principal moments 0.408, 1.791, 2.295 1e-3 kg m^2: 2.295 > 0.408 + 1.791), so it is balanced
    (balance_inertia) before it is written.
    """
    thigh_I = balance_inertia(np.array([[1983.0, 245.0, 13.0], [245.0, 2103.0, 1.5], [13.0, 1.5, 408.0]]) * 1e-6)
    ry = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    shank_I = ry @ np.diag([6.0, 248.0, 245.0]) @ ry.T * 1e-6
    u = Urdf("mini_cheetah_leg", "2-DOF planar leg: MIT Mini Cheetah hip and knee pitch, fixed hip (README.md)")
    u.links = [
        Link("hip_housing"),
        Link("thigh", 0.634, (0.0, 0.016, -0.02), thigh_I),
        Link("shank", 0.064, (0.0, 0.0, -0.061), shank_I),
        Link("end_effector"),
    ]
    u.joints = [
        Joint("hip", "revolute", "hip_housing", "thigh", axis=(0, 1, 0), lower=-np.pi / 2, upper=np.pi / 2,
              effort=3.0 * 6.0, velocity=40.0),
        Joint("knee", "revolute", "thigh", "shank", xyz=(0, 0, -0.209), axis=(0, 1, 0), lower=0.2, upper=2.8,
              effort=3.0 * 9.33, velocity=40.0),
        Joint("foot", "fixed", "shank", "end_effector", xyz=(0, 0, -0.175)),
    ]  # fmt: skip
    return u


# ----------------------------------------------------------------------------- (b) 6-DOF arm: UR5e


# Universal Robots, "DH Parameters for calculations of kinematics and dynamics" (UR5e table): standard
# DH, frame i = frame i-1 . Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); link masses [kg] and centres of
# mass [m] in DH frame i.
UR5E_D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
UR5E_A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
UR5E_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
UR5E_MASS = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)
UR5E_COM = ((0, -0.02561, 0.00193), (0.2125, 0, 0.11336), (0.15, 0.0, 0.0265),
            (0, -0.0018, 0.01634), (0, 0.0018, 0.01634), (0, 0, -0.001159))  # fmt: skip
# ros-industrial/universal_robot, ur_description/config/ur5e/joint_limits.yaml (from the UR5e user
# manual and UR's "max. joint torques" article): +-2 pi (elbow +-pi), pi rad/s, 150 / 28 N m.
UR5E_LIMIT = (2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)
UR5E_EFFORT = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
UR5E_VELOCITY = np.pi
# Cylinder radii for the inertias (UR publishes no UR5e inertia): ur_description's shoulder/elbow 0.06 m
# and wrist 0.045 m (physical_parameters.yaml, "manually measured").
UR5E_RADIUS = (0.06, 0.06, 0.06, 0.045, 0.045, 0.045)
UR5E_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")


def ur5e() -> Urdf:
    """UR5e from UR's DH table. URDF link i is the DH frame i-1 turned by joint i (so joint i is its z
    axis); the fixed DH offset Tz(d_i) Tx(a_i) Rx(alpha_i) is the origin of joint i+1 in link i. A COM
    published in DH frame i is c = (a_i, 0, d_i) + Rx(alpha_i) c_DH in link i. Inertia: a uniform solid
    cylinder of the link's mass about that COM, its axis along (a_i, 0, d_i) (the segment from joint i
    to DH frame i), length |(a_i, d_i)|, radius UR5E_RADIUS."""
    u = Urdf("ur5e", "6-DOF arm: UR5e kinematics and masses from Universal Robots' DH table (README.md)")
    u.links = [Link("base_link")]
    for i in range(6):
        seg = np.array([UR5E_A[i], 0.0, UR5E_D[i]])
        com = seg + rot_x(UR5E_ALPHA[i]) @ np.array(UR5E_COM[i], float)
        inertia = cylinder_inertia(UR5E_MASS[i], UR5E_RADIUS[i], float(np.linalg.norm(seg)), seg)
        u.links.append(Link(f"{UR5E_NAMES[i]}_link", UR5E_MASS[i], tuple(com), inertia))
    u.links.append(Link("end_effector"))
    parent = "base_link"
    for i in range(6):
        xyz, rpy = ((0, 0, 0), (0, 0, 0)) if i == 0 else ((UR5E_A[i - 1], 0, UR5E_D[i - 1]), (UR5E_ALPHA[i - 1], 0, 0))
        child = f"{UR5E_NAMES[i]}_link"
        u.joints.append(Joint(f"{UR5E_NAMES[i]}_joint", "revolute", parent, child, xyz=xyz, rpy=rpy,
                              lower=-UR5E_LIMIT[i], upper=UR5E_LIMIT[i], effort=UR5E_EFFORT[i], velocity=UR5E_VELOCITY))  # fmt: skip
        parent = child
    u.joints.append(Joint("flange", "fixed", parent, "end_effector", xyz=(UR5E_A[5], 0, UR5E_D[5]), rpy=(UR5E_ALPHA[5], 0, 0)))
    return u


# ----------------------------------------------------------------------------- (c) 4-DOF arm: paper arm + wrist


def paper_arm_with_wrist() -> Urdf:
    """The paper arm (schmit2012-arm.urdf: yaw, shoulder and elbow pitch, l1 = 0.5 m, l2 = l3 = 0.8 m,
    fitted masses) with a wrist pitch joint at the tip and a 0.15 m, 0.3 kg tool link: position targets
    leave one redundant joint, and springs may be put on the shoulder and elbow only."""
    from xml.etree import ElementTree as ET

    src = ET.parse(HERE / "schmit2012-arm.urdf").getroot()
    u = Urdf("schmit2012_arm_wrist", "4-DOF arm: the Schmit & Okada 2012 arm plus a wrist pitch (README.md)")
    u.links = [Link("base_link")]
    for name in ("link1", "link2", "link3"):
        el = src.find(f"./link[@name='{name}']/inertial")
        m = float(el.find("mass").get("value"))
        com = tuple(float(x) for x in el.find("origin").get("xyz").split())
        a = el.find("inertia").attrib
        inertia = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]], float)
        u.links.append(Link(name, m, com, inertia))
    u.links += [Link("link4", 0.3, (0.075, 0.0, 0.0), cylinder_inertia(0.3, 0.02, 0.15, np.array([1.0, 0, 0]))), Link("end_effector")]
    for el in src.findall("joint"):
        if el.get("type") != "revolute":
            continue
        lim = el.find("limit").attrib
        u.joints.append(Joint(el.get("name"), "revolute", el.find("parent").get("link"), el.find("child").get("link"),
                              xyz=tuple(float(x) for x in el.find("origin").get("xyz").split()),
                              axis=tuple(float(x) for x in el.find("axis").get("xyz").split()),
                              lower=float(lim["lower"]), upper=float(lim["upper"]),
                              effort=float(lim["effort"]), velocity=float(lim["velocity"])))  # fmt: skip
    u.joints.append(Joint("wrist", "revolute", "link3", "link4", xyz=(0.8, 0, 0), axis=(0, -1, 0), lower=-np.pi / 2,
                          upper=np.pi / 2, effort=1000.0, velocity=10.0))  # fmt: skip
    u.joints.append(Joint("tool", "fixed", "link4", "end_effector", xyz=(0.15, 0, 0)))
    return u


# ----------------------------------------------------------------------------- (d) pendulum and 7-DOF chain


def pendulum() -> Urdf:
    """One revolute joint about y carrying a uniform rod (solid cylinder, radius 1 cm) of 1 kg and 0.5 m
    hanging along -z at q = 0: the textbook compound pendulum, I_pivot = m L^2 / 3 + m r^2 / 4."""
    u = Urdf("pendulum", "1-joint pendulum: uniform 1 kg, 0.5 m rod (README.md)")
    u.links = [Link("base_link"), Link("rod", 1.0, (0.0, 0.0, -0.25), cylinder_inertia(1.0, 0.01, 0.5, np.array([0, 0, 1.0]))),
               Link("end_effector")]  # fmt: skip
    u.joints = [
        Joint("pivot", "revolute", "base_link", "rod", axis=(0, 1, 0), lower=-np.pi, upper=np.pi, effort=10.0, velocity=10.0),
        Joint("tip", "fixed", "rod", "end_effector", xyz=(0, 0, -0.5)),
    ]
    return u


# Franka Emika Panda. Kinematics: Franka's published modified (Craig) DH parameters, frame i = frame i-1 .
# Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), flange at d = 0.107 m on joint 7's axis; joint limits
# [rad], speeds [rad/s] and torques [N m] from Franka's "Robot and interface specifications".
PANDA_A = (0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088)
PANDA_D = (0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0)
PANDA_ALPHA = (0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2)
PANDA_FLANGE = 0.107
PANDA_LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
PANDA_VELOCITY = (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100)
PANDA_EFFORT = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
# Dynamics: Gaz, Cognetti, Oliva, Robuffo Giordano & De Luca 2019, "Dynamic identification of the Franka
# Emika Panda robot with retrieval of feasible parameters using penalty-based optimization", IEEE RA-L
# 4(4), Tables (as carried by mujoco_menagerie franka_emika_panda/panda.xml): mass [kg], COM [m] and
# inertia about the COM (ixx, iyy, izz, ixy, ixz, iyz) [kg m^2] in each link's DH frame.
PANDA_MASS = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)
PANDA_COM = ((3.875e-3, 2.081e-3, -4.762e-2), (-3.141e-3, -2.872e-2, 3.495e-3), (2.7518e-2, 3.9252e-2, -6.6502e-2),
             (-5.317e-2, 1.04419e-1, 2.7454e-2), (-1.1953e-2, 4.1065e-2, -3.8437e-2), (6.0149e-2, -1.4117e-2, -1.0517e-2),
             (1.0517e-2, -4.252e-3, 6.1597e-2))  # fmt: skip
PANDA_INERTIA = ((0.70337, 0.70661, 0.0091170, -0.00013900, 0.0067720, 0.019169),
                 (0.0079620, 2.8110e-2, 2.5995e-2, -3.925e-3, 1.0254e-2, 7.04e-4),
                 (3.7242e-2, 3.6155e-2, 1.083e-2, -4.761e-3, -1.1396e-2, -1.2805e-2),
                 (2.5853e-2, 1.9552e-2, 2.8323e-2, 7.796e-3, -1.332e-3, 8.641e-3),
                 (3.5549e-2, 2.9474e-2, 8.627e-3, -2.117e-3, -4.037e-3, 2.29e-4),
                 (1.964e-3, 4.354e-3, 5.433e-3, 1.09e-4, -1.158e-3, 3.41e-4),
                 (1.2516e-2, 1.0027e-2, 4.815e-3, -4.28e-4, -1.196e-3, -7.41e-4))  # fmt: skip


def panda() -> Urdf:
    """Panda without its hand: joint i's origin in link i-1 is Tx(a) Rx(alpha) Tz(d) = xyz
    (a, -d sin alpha, d cos alpha), rpy (alpha, 0, 0); link i's frame is the DH frame i."""
    u = Urdf("panda", "7-DOF arm: Franka Emika Panda, DH from Franka, dynamics from Gaz et al. 2019 (README.md)")
    u.links = [Link("link0")]
    for i in range(7):
        xx, yy, zz, xy, xz, yz = PANDA_INERTIA[i]
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        u.links.append(Link(f"link{i + 1}", PANDA_MASS[i], PANDA_COM[i], inertia))
    u.links.append(Link("end_effector"))
    for i in range(7):
        a, d, al = PANDA_A[i], PANDA_D[i], PANDA_ALPHA[i]
        xyz = (a, -d * np.sin(al), d * np.cos(al))
        u.joints.append(Joint(f"joint{i + 1}", "revolute", f"link{i}", f"link{i + 1}", xyz=xyz, rpy=(al, 0, 0),
                              lower=PANDA_LOWER[i], upper=PANDA_UPPER[i], effort=PANDA_EFFORT[i], velocity=PANDA_VELOCITY[i]))  # fmt: skip
    u.joints.append(Joint("flange", "fixed", "link7", "end_effector", xyz=(0, 0, PANDA_FLANGE)))
    return u


def scara() -> Urdf:
    """A 4-axis SCARA (shoulder and elbow about z, a quill sliding along -z, a tool yaw about z) of the size of
    the common 600 mm class: arms 0.325 + 0.275 m, quill stroke 0.18 m. Not a vendor's data sheet (README.md):
    the links are solid aluminium-like cylinders whose masses are chosen, so every inertia is a body's."""
    u = Urdf("scara", "4-axis SCARA: shoulder, elbow, quill (prismatic), tool yaw; chosen numbers (README.md)")
    x = np.array([1.0, 0.0, 0.0])
    z = np.array([0.0, 0.0, 1.0])
    u.links = [
        Link("base_link"),
        Link("arm1", 3.6, (0.1625, 0.0, 0.0), cylinder_inertia(3.6, 0.04, 0.325, x)),
        Link("arm2", 2.4, (0.1375, 0.0, 0.0), cylinder_inertia(2.4, 0.035, 0.275, x)),
        Link("quill", 0.9, (0.0, 0.0, 0.0), cylinder_inertia(0.9, 0.0125, 0.30, z)),
        Link("tool", 0.3, (0.0, 0.0, -0.02), cylinder_inertia(0.3, 0.03, 0.04, z)),
        Link("end_effector"),
    ]
    u.joints = [
        Joint("shoulder", "revolute", "base_link", "arm1", xyz=(0, 0, 0.4), axis=(0, 0, 1), lower=-2.5, upper=2.5, effort=40.0,
              velocity=6.0),
        Joint("elbow", "revolute", "arm1", "arm2", xyz=(0.325, 0, 0), axis=(0, 0, 1), lower=-2.5, upper=2.5, effort=20.0, velocity=8.0),
        Joint("quill", "prismatic", "arm2", "quill", xyz=(0.275, 0, 0), axis=(0, 0, -1), lower=0.0, upper=0.18, effort=150.0,
              velocity=1.2),
        Joint("tool_yaw", "revolute", "quill", "tool", xyz=(0, 0, -0.15), axis=(0, 0, 1), lower=-np.pi, upper=np.pi, effort=5.0,
              velocity=12.0),
        Joint("flange", "fixed", "tool", "end_effector", xyz=(0, 0, -0.05)),
    ]  # fmt: skip
    return u


def telescoping_leg() -> Urdf:
    """A hip pitch joint (about y) and a telescoping shank (prismatic along the thigh's -z): a leg that
    shortens in swing and lengthens in stance. Chosen numbers (README.md), solid cylinders."""
    u = Urdf("telescoping_leg", "2-DOF telescoping leg: hip pitch, prismatic shank; chosen numbers (README.md)")
    z = np.array([0.0, 0.0, 1.0])
    u.links = [
        Link("hip_housing"),
        Link("thigh", 1.2, (0.0, 0.0, -0.15), cylinder_inertia(1.2, 0.03, 0.30, z)),
        Link("shank", 0.6, (0.0, 0.0, -0.125), cylinder_inertia(0.6, 0.02, 0.25, z)),
        Link("end_effector"),
    ]
    u.joints = [
        Joint("hip", "revolute", "hip_housing", "thigh", axis=(0, 1, 0), lower=-1.0, upper=1.0, effort=40.0, velocity=8.0),
        Joint("telescope", "prismatic", "thigh", "shank", xyz=(0, 0, -0.3), axis=(0, 0, -1), lower=0.0, upper=0.15, effort=200.0,
              velocity=1.0),
        Joint("ankle", "fixed", "shank", "end_effector", xyz=(0, 0, -0.25)),
    ]  # fmt: skip
    return u


ROBOTS = {
    "mini-cheetah-leg.urdf": mini_cheetah_leg,
    "ur5e.urdf": ur5e,
    "schmit2012-arm-wrist.urdf": paper_arm_with_wrist,
    "pendulum.urdf": pendulum,
    "panda.urdf": panda,
    "scara.urdf": scara,
    "telescoping-leg.urdf": telescoping_leg,
}


def main() -> int:
    for fname, build in ROBOTS.items():
        (HERE / fname).write_text(build().text(), encoding="utf-8")
        print(f"wrote {HERE / fname}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
