"""URDF text of the Schmit & Okada 2012 three-DOF yaw-pitch-pitch arm (Fig. 2), built from named parameters.

Schmit & Okada 2012, Section 5 and Fig. 2: joint 1 rotates the whole arm about the vertical z axis
(base yaw), joints 2 and 3 are parallel pitch joints; l_i is the length of link i and h_i the distance
from the origin of frame i to the centre of mass of link i.  The paper prints neither lengths, masses
nor inertias; the values used for the paper example are chosen in ``specs/robots/README.md`` and the
masses are fitted to Table 2 by :func:`pnsa_cli.trajectory.paper_example.fit_schmit_arm`.

Conventions of the generated model (all SI, radians):
- gravity along -z (Pinocchio's default),
- joint 1 (``yaw``) axis +z through the base origin; link 1 is a vertical column of height l_1,
- joints 2 (``shoulder``) and 3 (``elbow``) have axis -y in their frames, so a positive angle lifts
  the distal link; at q = 0 links 2 and 3 point horizontally along +x,
- the frame ``end_effector`` sits at the tip of link 3 (distance l_3 from joint 3).
Every link is modelled as a solid cylinder (radius ``r_i``) whose centre of mass is on the link axis
at distance h_i from the joint, so each inertia is positive definite by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmParameters:
    """Geometry and mass properties of the yaw-pitch-pitch arm.

    Parameters
    ----------
    l1, l2, l3 : link lengths [m] (l1 = height of the shoulder axis above the base origin).
    h1, h2, h3 : distance from joint i to the centre of mass of link i along the link [m].
    m1, m2, m3 : link masses [kg].
    r1, r2, r3 : radii of the solid cylinders used for the inertia tensors [m].
    q_lower, q_upper : joint limits [rad], length-3 sequences.
    """

    l1: float
    l2: float
    l3: float
    h1: float
    h2: float
    h3: float
    m1: float
    m2: float
    m3: float
    r1: float
    r2: float
    r3: float
    q_lower: tuple[float, float, float]
    q_upper: tuple[float, float, float]

    def check(self) -> None:
        """Raise ValueError unless every length, mass and radius is positive and each COM lies on its link."""
        for name in ("l1", "l2", "l3", "m1", "m2", "m3", "r1", "r2", "r3"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"arm parameter {name} = {getattr(self, name)} must be positive")
        for h, l, name in ((self.h1, self.l1, "h1"), (self.h2, self.l2, "h2"), (self.h3, self.l3, "h3")):
            if not 0.0 <= h <= l:
                raise ValueError(f"centre of mass {name} = {h} m lies outside its link of length {l} m")
        for lo, hi in zip(self.q_lower, self.q_upper, strict=False):
            if not lo < hi:
                raise ValueError(f"joint limits [{lo}, {hi}] rad are empty")


def cylinder_inertia_about_com(m: float, r: float, length: float, axis: int) -> np.ndarray:
    """Inertia tensor [kg m^2] of a solid cylinder of mass m, radius r and given length about its COM.

    ``axis`` is 0, 1 or 2 for a cylinder along x, y or z:
    I_axis = m r^2 / 2, I_transverse = m (3 r^2 + length^2) / 12.
    """
    i_ax = 0.5 * m * r**2
    i_tr = m * (3.0 * r**2 + length**2) / 12.0
    diag = np.full(3, i_tr)
    diag[axis] = i_ax
    return np.diag(diag)


def _inertial_xml(m: float, com: tuple[float, float, float], inertia: np.ndarray) -> str:
    i = inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{com[0]:.9g} {com[1]:.9g} {com[2]:.9g}" rpy="0 0 0"/>\n'
        f'      <mass value="{m:.9g}"/>\n'
        f'      <inertia ixx="{i[0, 0]:.9g}" ixy="{i[0, 1]:.9g}" ixz="{i[0, 2]:.9g}" '
        f'iyy="{i[1, 1]:.9g}" iyz="{i[1, 2]:.9g}" izz="{i[2, 2]:.9g}"/>\n'
        "    </inertial>\n"
    )


def schmit_arm_urdf(p: ArmParameters, name: str = "schmit2012_arm") -> str:
    """Return the URDF XML text of the arm described by ``p`` (see the module docstring for frames)."""
    p.check()
    links = [
        ("link1", p.m1, (0.0, 0.0, p.h1), cylinder_inertia_about_com(p.m1, p.r1, p.l1, axis=2)),
        ("link2", p.m2, (p.h2, 0.0, 0.0), cylinder_inertia_about_com(p.m2, p.r2, p.l2, axis=0)),
        ("link3", p.m3, (p.h3, 0.0, 0.0), cylinder_inertia_about_com(p.m3, p.r3, p.l3, axis=0)),
    ]
    joints = [
        ("yaw", "base_link", "link1", (0.0, 0.0, 0.0), "0 0 1"),
        ("shoulder", "link1", "link2", (0.0, 0.0, p.l1), "0 -1 0"),
        ("elbow", "link2", "link3", (p.l2, 0.0, 0.0), "0 -1 0"),
    ]
    out = [f'<?xml version="1.0"?>\n<robot name="{name}">\n', '  <link name="base_link"/>\n']
    for lname, m, com, inertia in links:
        out.append(f'  <link name="{lname}">\n{_inertial_xml(m, com, inertia)}  </link>\n')
    out.append('  <link name="end_effector"/>\n')
    for k, (jname, parent, child, xyz, axis) in enumerate(joints):
        out.append(
            f'  <joint name="{jname}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{xyz[0]:.9g} {xyz[1]:.9g} {xyz[2]:.9g}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{p.q_lower[k]:.9g}" upper="{p.q_upper[k]:.9g}" effort="1000" velocity="10"/>\n'
            "  </joint>\n"
        )
    out.append(
        '  <joint name="tool" type="fixed">\n    <parent link="link3"/>\n    <child link="end_effector"/>\n'
        f'    <origin xyz="{p.l3:.9g} 0 0" rpy="0 0 0"/>\n  </joint>\n'
    )
    out.append("</robot>\n")
    return "".join(out)
