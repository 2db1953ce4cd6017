"""Rigid-body dynamics of a fixed-base serial robot: inverse dynamics (12), its derivatives and kinematics.

Schmit & Okada 2012, eq. (1): A(q) qdd + B(q, qd) = u + w(q); eq. (12): the no-spring actuator torque
u0 = A(q) qdd + B(q, qd), computed here by Pinocchio's recursive Newton-Euler algorithm (RNEA) over a
whole time grid.  The derivatives du0/dq, du0/dqd, du0/dqdd (= A(q)) come from
``pin.computeRNEADerivatives`` and feed the exact gradient of C*(X) (Section 4.4).  Because u0 is linear
in the dynamic parameters, ``torque_regressor`` returns Pinocchio's joint-torque regressor, u0 = Y(q, qd, qdd) pi.

The paper writes (1) for n joints; any serial chain of 1-DOF joints is accepted here:
- ``revolute`` joints (coordinate in rad, generalised force in N m),
- ``prismatic`` joints (m, N),
- ``continuous`` joints: Pinocchio parses them as unbounded revolute joints with two coordinates
  (cos q, sin q).  They are rebuilt as revolute joints with the angle q itself as coordinate and limits
  (-inf, inf), so every joint has one coordinate (nq == nv == n) and every q, qd, qdd array in pnsa has
  one column per joint.  Their dynamics are unchanged (same motion subspace); a spring range for them
  must come from elsewhere than the URDF.
Branched trees, floating or planar bases and mimic (coupled) joints are rejected with a ValueError
naming the joint.  The end-effector frame must ride on the last joint of the chain.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pnsa_cli.robot.urdf_check import urdf_problems

# Pinocchio joint model short names of the 1-DOF joints a URDF can hold, by pnsa joint type.
_REVOLUTE = {"JointModelRX": "x", "JointModelRY": "y", "JointModelRZ": "z", "JointModelRevoluteUnaligned": None}
_PRISMATIC = {"JointModelPX": "x", "JointModelPY": "y", "JointModelPZ": "z", "JointModelPrismaticUnaligned": None}
_CONTINUOUS = {
    "JointModelRUBX": "x",
    "JointModelRUBY": "y",
    "JointModelRUBZ": "z",
    "JointModelRevoluteUnboundedUnaligned": None,
}
# What a URDF joint type that is not a 1-DOF joint becomes in Pinocchio, for the error message.
_NOT_1DOF = {
    "JointModelFreeFlyer": "a floating joint (6 DOF: a free base)",
    "JointModelPlanar": "a planar joint (3 DOF: a base sliding on a plane)",
    "JointModelSpherical": "a spherical joint (3 DOF)",
    "JointModelSphericalZYX": "a spherical joint (3 DOF)",
    "JointModelTranslation": "a translation joint (3 DOF)",
}
_UNITS = {
    "revolute": ("rad", "rad/s", "N m"),
    "continuous": ("rad", "rad/s", "N m"),
    "prismatic": ("m", "m/s", "N"),
}


@dataclass(frozen=True)
class RneaDerivatives:
    """u0 (12) and its partial derivatives on a grid of S samples of an n-joint robot.

    u0 : (S, n) [N m] (None when not asked for); du0_dq : (S, n, n) [N m/rad], du0_dq[s, i, j] = d u0_i / d q_j;
    du0_dqd : (S, n, n) [N m s/rad]; du0_dqdd : (S, n, n) = mass matrix A(q) [kg m^2], symmetric.
    """

    u0: np.ndarray | None
    du0_dq: np.ndarray
    du0_dqd: np.ndarray
    du0_dqdd: np.ndarray


def _as_grid(a: np.ndarray, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (S, {n}) or ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def _joint_axis(jm: pin.JointModel) -> np.ndarray:
    """Unit axis (3,) of a 1-DOF joint in its joint frame, read from its motion subspace S (6 x 1)."""
    jd = jm.createData()
    q0 = np.zeros(jm.nq)
    if jm.nq == 2:  # unbounded revolute: coordinates (cos q, sin q), q = 0 is (1, 0)
        q0[0] = 1.0
    jm.calc(jd, q0)
    s = np.array(jd.S).reshape(6)
    ax = s[3:] if np.linalg.norm(s[3:]) > 0.0 else s[:3]
    return ax / np.linalg.norm(ax)


def _joint_kind(model: pin.Model, j: int) -> str:
    """'revolute', 'continuous' or 'prismatic' for joint j; ValueError naming it for anything else."""
    short = model.joints[j].shortname()
    if short in _REVOLUTE:
        return "revolute"
    if short in _PRISMATIC:
        return "prismatic"
    if short in _CONTINUOUS:
        return "continuous"
    what = _NOT_1DOF.get(short, f"a {short} joint")
    hint = (
        "; pnsa models fixed-base robots: attach the base link to the world with a fixed joint"
        if short in ("JointModelFreeFlyer", "JointModelPlanar")
        else ""
    )
    raise ValueError(
        f"joint {model.names[j]!r} is {what}; only 1-DOF revolute, continuous and prismatic joints are supported{hint}"
    )


def _with_angle_coordinates(model: pin.Model) -> pin.Model:
    """The same chain with each continuous joint (coordinates cos q, sin q) replaced by a revolute joint
    about the same axis whose coordinate is the angle q, limits (-inf, inf); everything else copied.

    Joint, body and frame indices are unchanged; only the configuration vector loses one entry per
    continuous joint, so nq == nv afterwards.
    """
    out = pin.Model()
    out.name = model.name
    out.gravity = model.gravity
    lower_q, upper_q = [], []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        short = jm.shortname()
        if short in _CONTINUOUS:
            axis = _CONTINUOUS[short]
            if axis is None:
                new = pin.JointModelRevoluteUnaligned(_joint_axis(jm))
            else:
                new = {"x": pin.JointModelRX, "y": pin.JointModelRY, "z": pin.JointModelRZ}[axis]()
            lower_q.append(np.array([-np.inf]))
            upper_q.append(np.array([np.inf]))
        else:
            new = jm
            sl = slice(jm.idx_q, jm.idx_q + jm.nq)
            lower_q.append(np.array(model.lowerPositionLimit[sl]))
            upper_q.append(np.array(model.upperPositionLimit[sl]))
        jid = out.addJoint(int(model.parents[j]), new, model.jointPlacements[j], model.names[j])
        out.appendBodyToJoint(jid, model.inertias[j], pin.SE3.Identity())
    for f in list(model.frames)[1:]:
        # the inertia of every body is already in model.inertias: do not add it a second time
        out.addFrame(pin.Frame(f), False)
    out.lowerPositionLimit = np.concatenate(lower_q)
    out.upperPositionLimit = np.concatenate(upper_q)
    # per-velocity quantities keep their order (nv and idx_v are the same in both models)
    for name in (
        "lowerEffortLimit", "upperEffortLimit", "effortLimit", "lowerVelocityLimit", "upperVelocityLimit",
        "velocityLimit", "armature", "damping", "friction", "lowerDryFrictionLimit", "upperDryFrictionLimit",
        "rotorInertia", "rotorGearRatio",
    ):  # fmt: skip
        if hasattr(model, name):
            setattr(out, name, np.array(getattr(model, name), dtype=float))
    return out


def _check_serial_chain(model: pin.Model, ee_frame: str) -> None:
    """ValueError unless joints 1..n form one chain (each joint's parent is the previous one) that ends
    at the body carrying the end-effector frame."""
    for j in range(1, model.njoints):
        parent = int(model.parents[j])
        if parent != j - 1:
            on = "the base" if parent == 0 else f"joint {model.names[parent]!r}"
            also = [model.names[c] for c in range(1, model.njoints) if int(model.parents[c]) == parent and c != j]
            raise ValueError(
                f"the URDF is a tree, not a serial chain: joints {also[0]!r} and {model.names[j]!r} both hang on {on}; "
                "pnsa needs one serial chain from the base to the end effector (make the other branch's joints fixed "
                "or remove them)"
            )
    fid = model.getFrameId(ee_frame)
    carrier = int(model.frames[fid].parentJoint)
    if carrier != model.njoints - 1:
        beyond = [model.names[j] for j in range(carrier + 1, model.njoints)]
        raise ValueError(
            f"end-effector frame {ee_frame!r} is carried by "
            f"{'the base' if carrier == 0 else repr(model.names[carrier])}, so joints {beyond} do not move it; "
            "put the end effector on the last link of the chain"
        )


class FrameMissing(ValueError):
    """The URDF loads, but has no frame of the end effector's name."""


class UrdfError(ValueError):
    """A URDF that describes no possible robot: one line per problem (urdf_check.urdf_problems)."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


@contextmanager
def _quiet_native_stderr() -> Iterator[None]:
    """Swallow what C++ code writes to the process's stderr (file descriptor 2) meanwhile.

    urdfdom reports through console_bridge straight to fd 2 ("Error: Could not parse inertial element"),
    out of Python's reach; pnsa states the problems in its own words (urdf_check) and wants none of those
    raw lines in a user's terminal. An anonymous temporary file takes them (a pipe could fill and block)."""
    try:
        saved = os.dup(2)
    except OSError:  # no stderr to redirect
        yield
        return
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


def _build_model(xml: str) -> pin.Model:
    """Pinocchio's model of a URDF text that urdf_check found possible; ValueError if the parser still refuses it."""
    problems = urdf_problems(xml)
    if problems:
        raise UrdfError(problems)
    with _quiet_native_stderr():
        try:
            return pin.buildModelFromXML(xml)
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError depending on the failure
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ValueError(f"the URDF parser refuses it ({reason})") from exc


class Robot:
    """A Pinocchio model of a fixed-base serial robot with an end-effector frame, prepared for repeated
    grid evaluations.

    Attributes
    ----------
    n : number of joints (movable URDF joints of the chain; fixed joints do not count).
    joint_names : tuple of the URDF joint names, in coordinate order (base to tip).
    joint_types : tuple of 'revolute', 'continuous' or 'prismatic' per joint.
    position_units, velocity_units, effort_units : per joint ('rad', 'rad/s', 'N m') for revolute and
        continuous joints, ('m', 'm/s', 'N') for prismatic ones.
    q_lower, q_upper : (n,) joint limits from the URDF [rad or m]; -inf/inf for continuous joints.
    v_max : (n,) joint velocity limits from the URDF [rad/s or m/s] (pinocchio's velocityLimit; a joint
        whose <limit> has no usable velocity gives 0 or inf here).
    effort_max : (n,) URDF effort limits [N m or N] (pinocchio's effortLimit; inf where the URDF gives none).
    ee_frame : name of the end-effector frame.
    """

    def __init__(self, model: pin.Model, ee_frame: str = "end_effector"):
        if model.nv == 0:
            raise ValueError("robot has no movable joint")
        kinds = tuple(_joint_kind(model, j) for j in range(1, model.njoints))
        if not model.existFrame(ee_frame):
            raise FrameMissing(f"has no frame named {ee_frame!r}; frames: {[f.name for f in model.frames]}")
        _check_serial_chain(model, ee_frame)
        if "continuous" in kinds:
            model = _with_angle_coordinates(model)
        if model.nq != model.nv or any(model.joints[j].nq != 1 for j in range(1, model.njoints)):
            raise ValueError(f"robot has nq={model.nq} != nv={model.nv}; every joint must have one coordinate")
        self.model = model
        self.data = model.createData()
        self.n = int(model.nv)
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        self.joint_types = kinds
        self.position_units = tuple(_UNITS[k][0] for k in kinds)
        self.velocity_units = tuple(_UNITS[k][1] for k in kinds)
        self.effort_units = tuple(_UNITS[k][2] for k in kinds)
        self.q_lower = np.array(model.lowerPositionLimit, dtype=float).copy()
        self.q_upper = np.array(model.upperPositionLimit, dtype=float).copy()
        self.v_max = np.array(model.velocityLimit, dtype=float).copy()
        self.effort_max = np.array(model.effortLimit, dtype=float).copy()
        self.ee_frame = ee_frame
        self.ee_frame_id = model.getFrameId(ee_frame)
        self.torque_scale: np.ndarray | None = None  # see `scaled`

    def with_armature(self, armature) -> Robot:
        """The same robot with a reflected rotor inertia n^2 J_m (n,) [kg m^2 or kg] on each joint's diagonal of A(q):
        its inverse dynamics (12) then include n^2 J_m qdd (Pinocchio's armature, as MuJoCo's dof_armature)."""
        import copy

        out = copy.copy(self)
        out.model = self.model.copy()
        out.model.armature = np.broadcast_to(np.asarray(armature, float), (self.n,)).copy()
        out.data = out.model.createData()
        return out

    def with_payload(self, mass: float, com, inertia=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)) -> Robot:
        """The same robot carrying a rigid payload fixed to the end-effector frame: mass [kg], its centre of mass com (3,)
        [m] in the end-effector frame, and its inertia about that centre [ixx, iyy, izz, ixy, ixz, iyz] [kg m^2] in the
        end-effector frame's axes. The payload's spatial inertia is added to the body of the joint that carries the
        frame, so the inverse dynamics (12) and their derivatives carry it exactly (a body appended at that frame)."""
        import copy

        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in inertia)
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        payload = pin.Inertia(float(mass), np.asarray(com, float).reshape(3), I)
        frame = self.model.frames[self.ee_frame_id]
        out = copy.copy(self)
        out.model = self.model.copy()
        out.model.inertias[frame.parentJoint] = out.model.inertias[frame.parentJoint] + frame.placement.act(payload)
        out.data = out.model.createData()
        return out

    def scaled(self, scale) -> Robot:
        """The same robot whose generalised forces are reported multiplied per joint by scale (n,) > 0 [1]: what a cost
        weighting each joint's term of (11) by scale_i^2 sees (the joule objective: scale_i^2 = 2 R_i / (k_t,i n_i)^2).
        Kinematics are unchanged; u0 (12) and its derivatives are scaled row by row."""
        import copy

        c = np.broadcast_to(np.asarray(scale, float), (self.n,)).copy()
        if not np.all(np.isfinite(c) & (c > 0)):
            raise ValueError(f"torque scale must be finite and > 0 per joint, got {c}")
        out = copy.copy(self)
        out.data = self.model.createData()
        out.torque_scale = c if self.torque_scale is None else c * self.torque_scale
        return out

    def unscaled(self) -> Robot:
        """The same robot reporting its generalised forces as they are (undoes `scaled`; the armature stays)."""
        import copy

        out = copy.copy(self)
        out.data = self.model.createData()
        out.torque_scale = None
        return out

    # ------------------------------------------------------------------ loading
    @classmethod
    def from_urdf_string(cls, xml: str, ee_frame: str = "end_effector") -> Robot:
        """Build from URDF XML text; UrdfError (a ValueError) listing what makes it impossible, or ValueError
        saying why the parser refuses it."""
        model = _build_model(xml)
        if model.nv == 0:
            raise ValueError("URDF text loads but has no movable joint")
        return cls(model, ee_frame)

    @classmethod
    def from_urdf_file(cls, path: str | Path, ee_frame: str = "end_effector") -> Robot:
        """Build from a URDF file; raise ValueError naming the file if it is missing or does not parse."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"URDF file {path} does not exist")
        try:
            return cls.from_urdf_string(path.read_text(encoding="utf-8", errors="replace"), ee_frame)
        except UrdfError:
            raise
        except ValueError as exc:
            raise ValueError(f"URDF file {path}: {exc}") from exc

    # ------------------------------------------------------------------ dynamics
    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """u0 (12) = A(q) qdd + B(q, qd) [N m] at each of S samples; inputs (S, n) [rad, rad/s, rad/s^2]."""
        q, qd, qdd = (_as_grid(a, self.n, nm) for a, nm in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        if not (q.shape == qd.shape == qdd.shape):
            raise ValueError("q, qd, qdd must have the same shape")
        u0 = np.empty_like(q)
        model, data, rnea = self.model, self.data, pin.rnea
        for s in range(q.shape[0]):
            # (12)
            u0[s] = rnea(model, data, q[s], qd[s], qdd[s])
        return u0 if self.torque_scale is None else u0 * self.torque_scale

    def inverse_dynamics_derivatives(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, torque: bool = True) -> RneaDerivatives:
        """u0 (12) and its exact partial derivatives w.r.t. q, qd, qdd at each sample (see RneaDerivatives).

        torque=False leaves u0 out (None): copying Pinocchio's tau out of its data costs about a third of a
        derivative call, and the Hessian's finite differences need only the derivatives."""
        q, qd, qdd = (_as_grid(a, self.n, nm) for a, nm in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        if not (q.shape == qd.shape == qdd.shape):
            raise ValueError("q, qd, qdd must have the same shape")
        S, n = q.shape
        model, data, derivatives = self.model, self.data, pin.computeRNEADerivatives  # locals: the loop is per sample
        # the three matrices Pinocchio returns are views of its data, overwritten by the next call: copy each
        P = np.empty((S, 3, n, n))
        if torque:
            u0 = np.empty((S, n))
            for s in range(S):
                P[s] = derivatives(model, data, q[s], qd[s], qdd[s])
                u0[s] = data.tau
        else:
            u0 = None
            for s, (x, y, z) in enumerate(zip(q, qd, qdd, strict=True)):
                P[s] = derivatives(model, data, x, y, z)
        # Pinocchio fills only the upper triangle of the mass matrix: mirror it
        da = P[:, 2]
        da = np.where(np.triu(np.ones((n, n), dtype=bool)), da, np.transpose(da, (0, 2, 1)))
        if self.torque_scale is not None:  # row i of every derivative is joint i's torque: scaled like it
            c = self.torque_scale
            return RneaDerivatives(u0=None if u0 is None else u0 * c, du0_dq=P[:, 0] * c[:, None], du0_dqd=P[:, 1] * c[:, None],
                                   du0_dqdd=da * c[:, None])  # fmt: skip
        return RneaDerivatives(u0=u0, du0_dq=P[:, 0], du0_dqd=P[:, 1], du0_dqdd=da)

    def torque_regressor(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint-torque regressor (S, n, 10 n_bodies): u0[s] = Y[s] @ pi (see dynamic_parameters)."""
        q, qd, qdd = (_as_grid(a, self.n, nm) for a, nm in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        out = []
        for s in range(q.shape[0]):
            out.append(np.array(pin.computeJointTorqueRegressor(self.model, self.data, q[s], qd[s], qdd[s])))
        return np.stack(out)

    def dynamic_parameters(self) -> np.ndarray:
        """Stacked Pinocchio dynamic parameters of each moving body: [m, m c_xyz, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]
        per body (inertia about the joint frame origin) [kg, kg m, kg m^2]."""
        return np.concatenate(
            [np.array(self.model.inertias[j].toDynamicParameters()) for j in range(1, self.model.njoints)]
        )

    # ------------------------------------------------------------------ kinematics
    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """End-effector frame position (S, 3) [m] in the base frame for joint angles q (S, n) [rad]."""
        q = _as_grid(q, self.n, "q")
        p = np.empty((q.shape[0], 3))
        for s in range(q.shape[0]):
            pin.framesForwardKinematics(self.model, self.data, q[s])
            p[s] = self.data.oMf[self.ee_frame_id].translation
        return p

    def joint_origins(self, q: np.ndarray) -> np.ndarray:
        """Positions (S, n + 1, 3) [m] of every joint origin followed by the end-effector, for drawing the arm."""
        q = _as_grid(q, self.n, "q")
        out = np.empty((q.shape[0], self.n + 1, 3))
        for s in range(q.shape[0]):
            pin.framesForwardKinematics(self.model, self.data, q[s])
            for j in range(1, self.model.njoints):
                out[s, j - 1] = self.data.oMi[j].translation
            out[s, self.n] = self.data.oMf[self.ee_frame_id].translation
        return out

    def position_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d p_ee / d q, (3, n) [m/rad] at one configuration q (n,), in the base frame orientation."""
        q = _as_grid(q, self.n, "q")[0]
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.ee_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array(J).reshape(6, self.n)[:3, :]

    def frame_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector frame placement in the base frame for joint values q (S, n) [rad or m]:
        positions (S, 3) [m] and rotation matrices (S, 3, 3) (columns = frame axes in base coordinates)."""
        q = _as_grid(q, self.n, "q")
        p = np.empty((q.shape[0], 3))
        R = np.empty((q.shape[0], 3, 3))
        for s in range(q.shape[0]):
            pin.framesForwardKinematics(self.model, self.data, q[s])
            M = self.data.oMf[self.ee_frame_id]
            p[s] = M.translation
            R[s] = M.rotation
        return p, R

    def frame_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At one configuration q (n,): end-effector position (3,) [m], rotation (3, 3) and the 6 x n frame
        Jacobian in LOCAL_WORLD_ALIGNED axes: rows 0-2 the velocity of the frame origin [m/s per joint unit],
        rows 3-5 the angular velocity [rad/s per joint unit], both in base-frame coordinates."""
        q = _as_grid(q, self.n, "q")[0]
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        M = self.data.oMf[self.ee_frame_id]
        J = pin.getFrameJacobian(self.model, self.data, self.ee_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        # a one-joint Jacobian comes back from Eigen as a flat vector
        return np.array(M.translation), np.array(M.rotation), np.array(J).reshape(6, self.n)

    def within_limits(self, q: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Boolean (S,) whether each sample lies inside the URDF joint limits (shrunk by margin [rad])."""
        q = _as_grid(q, self.n, "q")
        return np.all((q >= self.q_lower + margin) & (q <= self.q_upper - margin), axis=1)
