"""Robot.with_payload (issue 24): a rigid payload fixed to the end-effector frame, held to two independent models.

u0 (12) of the robot carrying the payload must equal pin.rnea of
(a) the URDF with one more link, `payload`, hung on the end-effector link by a fixed joint and carrying the payload's
    <inertial> (origin = its centre of mass, its full inertia tensor), loaded the ordinary way: Pinocchio's URDF
    parser merges the fixed link into the last moving body, an algorithm with_payload does not use;
(b) the bare model with the payload appended by pinocchio.Model.appendBodyToJoint on the frame's parent joint at the
    frame's placement.
The end-effector frame is turned (a rotated fixed joint) so that a payload mis-placed in the parent joint's axes, or
with its inertia not rotated, shows; the centre of mass is off every axis and the inertia is a full tensor. A third,
closed-form check: at rest, the payload adds -J_c(q)^T m g to u0, J_c the translational Jacobian of its centre of mass.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pnsa_cli.robot.model import Robot

REPO = Path(__file__).resolve().parents[2]
ROBOTS = {
    "arm": "specs/robots/schmit2012-arm.urdf",  # 3 revolute
    "telescoping-leg": "specs/robots/telescoping-leg.urdf",  # revolute, then prismatic carrying the end effector
    "scara": "specs/robots/scara.urdf",  # revolute, revolute, prismatic, revolute
}
FRAME_RPY = (0.4, -0.3, 0.7)  # the end-effector frame's turn relative to the last link [rad]
MASS = 1.7  # kg
COM = np.array([0.05, -0.08, 0.12])  # m, in the end-effector frame, off every axis


def _inertia() -> np.ndarray:
    """A full rigid-body inertia [kg m^2] about the COM in the end-effector frame's axes: principal moments that meet the
    triangle inequality, turned by a rotation about no coordinate axis."""
    R = pin.rpy.rpyToMatrix(0.3, 0.9, -0.5)
    return R @ np.diag([0.012, 0.02, 0.025]) @ R.T


def _sixvector(I: np.ndarray) -> list[float]:
    return [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]  # with_payload's order [ixx, iyy, izz, ixy, ixz, iyz]


def _turned_urdf(path: str) -> tuple[ET.Element, str]:
    """The URDF's tree with the end-effector's fixed joint turned by FRAME_RPY, and the end-effector link's name."""
    root = ET.fromstring((REPO / path).read_text())
    ee = next(j for j in root.iter("joint") if j.find("child").get("link") == "end_effector")
    assert ee.get("type") == "fixed"
    ee.find("origin").set("rpy", " ".join(repr(float(a)) for a in FRAME_RPY))
    return root, "end_effector"


def _with_payload_link(root: ET.Element, ee_link: str, I: np.ndarray) -> str:
    """(a): the URDF text with link `payload` (the payload's <inertial>) fixed to the end-effector link."""
    root = ET.fromstring(ET.tostring(root))
    link = ET.SubElement(root, "link", name="payload")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(c)) for c in COM), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(MASS))
    ET.SubElement(inertial, "inertia", **{k: repr(float(v)) for k, v in zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), _sixvector(I), strict=True)})
    joint = ET.SubElement(root, "joint", name="payload_mount", type="fixed")
    ET.SubElement(joint, "parent", link=ee_link)
    ET.SubElement(joint, "child", link="payload")
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    return ET.tostring(root, encoding="unicode")


def _appended(bare: Robot, I: np.ndarray) -> pin.Model:
    """(b): the bare model with the payload appended to the frame's parent joint at the frame's placement."""
    model = bare.model.copy()
    frame = model.frames[bare.ee_frame_id]
    model.appendBodyToJoint(frame.parentJoint, pin.Inertia(MASS, COM, I), frame.placement)
    return model


def _samples(robot: Robot, S: int, seed: int):
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.q_lower, robot.q_upper, (S, robot.n))
    qd, qdd = rng.uniform(-2.0, 2.0, (2, S, robot.n))
    return q, qd, qdd


def _rnea(model: pin.Model, q, qd, qdd) -> np.ndarray:
    data = model.createData()
    return np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def case(request):
    root, ee_link = _turned_urdf(ROBOTS[request.param])
    bare = Robot.from_urdf_string(ET.tostring(root, encoding="unicode"))
    I = _inertia()
    return request.param, root, ee_link, bare, bare.with_payload(MASS, COM, _sixvector(I)), I


def test_the_end_effector_frame_is_turned_so_the_rotation_is_exercised(case):
    _, _, _, bare, _, _ = case
    R = bare.model.frames[bare.ee_frame_id].placement.rotation
    assert np.abs(R - np.eye(3)).max() > 0.3


def test_payload_u0_equals_rnea_of_the_urdf_with_a_payload_link(case):
    name, root, ee_link, bare, loaded, I = case
    reference = Robot.from_urdf_string(_with_payload_link(root, ee_link, I))
    assert reference.n == bare.n
    q, qd, qdd = _samples(bare, 12, seed=11)
    u_ref = _rnea(reference.model, q, qd, qdd)
    u = loaded.inverse_dynamics(q, qd, qdd)
    scale = np.abs(u_ref).max()
    assert np.abs(u - u_ref).max() <= 1e-10 * scale, (name, np.abs(u - u_ref).max() / scale)
    # the payload is felt: 1.7 kg at the tip moves u0 by a good fraction of itself on these robots
    assert np.abs(u - bare.inverse_dynamics(q, qd, qdd)).max() > 0.05 * scale


def test_payload_u0_and_derivatives_equal_a_body_appended_to_the_frames_joint(case):
    name, _, _, bare, loaded, I = case
    model = _appended(bare, I)
    q, qd, qdd = _samples(bare, 12, seed=12)
    u_ref = _rnea(model, q, qd, qdd)
    d = loaded.inverse_dynamics_derivatives(q, qd, qdd)
    scale = np.abs(u_ref).max()
    assert np.abs(d.u0 - u_ref).max() <= 1e-10 * scale, name
    data = model.createData()
    for s in range(len(q)):
        dq, dv, da = (np.array(m) for m in pin.computeRNEADerivatives(model, data, q[s], qd[s], qdd[s]))
        da = np.triu(da) + np.triu(da, 1).T  # Pinocchio fills the upper triangle of the mass matrix
        for got, ref in ((d.du0_dq[s], dq), (d.du0_dqd[s], dv), (d.du0_dqdd[s], da)):
            assert np.abs(got - ref).max() <= 1e-10 * max(np.abs(ref).max(), 1e-300), name


def test_static_payload_torque_is_minus_J_com_transpose_times_its_weight(case):
    """At rest the payload's share of u0 is the virtual work of its weight m g at its centre of mass:
    du0 = -J_c(q)^T m g, J_c = J_v - [R c]_x J_w (J of the end-effector frame in world-aligned axes)."""
    name, _, _, bare, loaded, _ = case
    q, _, _ = _samples(bare, 6, seed=13)
    zero = np.zeros_like(q)
    du = loaded.inverse_dynamics(q, zero, zero) - bare.inverse_dynamics(q, zero, zero)
    g = np.array(bare.model.gravity.linear)
    for s in range(len(q)):
        _, R, J = bare.frame_jacobian(q[s])
        r = R @ COM
        Jc = J[:3] - np.cross(r[:, None], J[3:], axis=0)  # v_c = v + w x r = v - r x w
        ref = -Jc.T @ (MASS * g)
        assert du[s] == pytest.approx(ref, rel=1e-10, abs=1e-10 * np.abs(ref).max()), name
