"""The task's inverse dynamics u0(t) (Schmit & Okada 2012, (12)) when the robot's load changes over the cycle or some
joints' torques are measured rather than modelled (issue 24).

u0 at a sample time t is the RNEA (12) of
- the robot carrying every payload whose window [t0, t1] holds t: a rigid body fixed to the end-effector frame
  (Robot.with_payload), so the dynamics carry it exactly inside its window and not at all outside;
- with, for the joints whose torque a recording gives, that torque instead: u0_i(t) = tau_i(t), the recording's
  smoothed spline, which does not depend on the trajectory nodes (its derivatives are zero); a drive's rotor on such a
  joint (with_armature: the joule objective) still adds its reflected inertia, u0_i = tau_i(t) + n_i^2 J_m,i qdd_i,
  because the recording measured the joint's torque, not the motor's.
The cost (11) then integrates a u0 that jumps where a payload is picked up or put down; the time grid has a node
there (the windows' edges are node times), so each interval's quadrature sees one smooth piece.

`TaskDynamics` answers what TrajectoryCost asks of a robot (u0, its derivatives, the Hessian of lambda^T u0) at the
grid's sample times, and maps Robot.with_armature / scaled over the robots it holds (the joule objective).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import numpy as np

from pnsa_cli.robot.model import RneaDerivatives, Robot
from pnsa_cli.springs.hermite import hermite_basis
from pnsa_cli.trajectory.rnea_hessian import rnea_lagrangian_hessian


@dataclass(frozen=True)
class TimeSpline:
    """k functions of time on [0, T] as cubic Hermite splines of n_t equal intervals (the trajectory's basis (30)-(33)):
    nodes (k, 2(n_t + 1)) holds each one's values and slopes times dt at the nodes."""

    T: float
    n_t: int
    nodes: np.ndarray

    def __call__(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """(S, k) values (or time derivatives) at times t (S,) [s]."""
        return hermite_basis(np.asarray(t, float), 0.0, self.T, self.n_t, derivative) @ self.nodes.T


@dataclass(frozen=True)
class PayloadWindow:
    """A payload carried during [t0, t1] [s]: the robot with it (Robot.with_payload)."""

    t0: float
    t1: float
    robot: Robot

    def holds(self, t: np.ndarray) -> np.ndarray:
        return (t >= self.t0) & (t <= self.t1)


@dataclass(frozen=True)
class TaskDynamics:
    """u0(t, q, qd, qdd): the robot, its payload windows, and measured torques on some joints (see module doc).

    measured: joint indices (0-based) whose u0 is the recording's torque; torques: their TimeSpline (k = len(measured))
    [N m or N]; scale: (n,) factor on every joint's u0 (Robot.scaled), applied to the measured torques too; armature:
    (n,) reflected rotor inertia n^2 J_m [kg m^2 or kg] (with_armature), whose n^2 J_m qdd the measured joints add to
    their recorded torque (the modelled joints carry it in their robots).
    """

    robot: Robot
    payloads: tuple[PayloadWindow, ...] = ()
    measured: tuple[int, ...] = ()
    torques: TimeSpline | None = None
    scale: np.ndarray | None = None
    armature: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def torque_scale(self) -> np.ndarray | None:
        """The factor on every joint's u0 (as Robot.torque_scale)."""
        return self.scale

    def _pieces(self, t: np.ndarray):
        """(robot, sample mask) per piece of the cycle: the bare robot where no payload is carried, else the payload's."""
        rest = np.ones(t.shape, bool)
        out = []
        for p in self.payloads:
            m = p.holds(t) & rest
            rest &= ~m
            out.append((p.robot, m))
        return [(self.robot, rest), *out]

    def _measured_u0(self, t: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        tau = self.torques(t)
        if self.armature is not None:  # the rotor the recording did not see
            idx = list(self.measured)
            tau = tau + self.armature[idx][None, :] * np.asarray(qdd, float)[:, idx]
        if self.scale is not None:
            tau = tau * self.scale[list(self.measured)][None, :]
        return tau

    def inverse_dynamics(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """u0 (12) at samples (S, n) and their times t (S,) [s]."""
        t = np.asarray(t, float)
        u0 = np.empty_like(np.asarray(q, float))
        for robot, m in self._pieces(t):
            if m.any():
                u0[m] = robot.inverse_dynamics(q[m], qd[m], qdd[m])
        if self.measured:
            u0[:, list(self.measured)] = self._measured_u0(t, qdd)
        return u0

    def inverse_dynamics_derivatives(self, t: np.ndarray, q, qd, qdd, torque: bool = True) -> RneaDerivatives:
        t = np.asarray(t, float)
        S, n = np.shape(q)
        out = {k: np.empty((S, n, n)) for k in ("du0_dq", "du0_dqd", "du0_dqdd")}
        u0 = np.empty((S, n)) if torque else None
        for robot, m in self._pieces(t):
            if not m.any():
                continue
            d = robot.inverse_dynamics_derivatives(q[m], qd[m], qdd[m], torque=torque)
            for k in out:
                out[k][m] = getattr(d, k)
            if torque:
                u0[m] = d.u0
        if self.measured:
            idx = list(self.measured)
            for k in out:
                out[k][:, idx, :] = 0.0  # a measured torque does not move with the trajectory
            if self.armature is not None:  # but its rotor's n^2 J_m qdd does
                c = self.armature[idx] * (1.0 if self.scale is None else self.scale[idx])
                out["du0_dqdd"][:, idx, idx] = c[None, :]
            if torque:
                u0[:, idx] = self._measured_u0(t, qdd)
        return RneaDerivatives(u0=u0, **out)

    def lagrangian_hessian(self, t: np.ndarray, q, qd, qdd, lam: np.ndarray, d: RneaDerivatives | None = None) -> np.ndarray:
        """Per-sample Hessian of lambda^T u0 over (q, qd, qdd) (trajectory/rnea_hessian.py), piece by
        piece; the measured joints' rows are constants and contribute nothing."""
        t = np.asarray(t, float)
        lam = np.array(lam, float)
        if self.measured:
            lam[:, list(self.measured)] = 0.0
        S, n = np.shape(q)
        H = np.zeros((S, 3 * n, 3 * n))
        for robot, m in self._pieces(t):
            if m.any():
                H[m] = rnea_lagrangian_hessian(robot, q[m], qd[m], qdd[m], lam[m])
        return H

    # ------------------------------------------------------------------ the same task on a changed robot
    def _map(self, f) -> TaskDynamics:
        return replace(self, robot=f(self.robot), payloads=tuple(replace(p, robot=f(p.robot)) for p in self.payloads))

    def with_armature(self, armature) -> TaskDynamics:
        return replace(self._map(lambda r: r.with_armature(armature)), armature=np.broadcast_to(np.asarray(armature, float), (self.n,)).copy())

    def scaled(self, scale) -> TaskDynamics:
        c = np.broadcast_to(np.asarray(scale, float), (self.n,)).copy()
        out = self._map(lambda r: r.scaled(c))
        return replace(out, scale=c if self.scale is None else c * self.scale)

    def unscaled(self) -> TaskDynamics:
        return replace(self._map(lambda r: r.unscaled()), scale=None)

    def __deepcopy__(self, memo):  # the Pinocchio models are shared, read-only here
        return copy.copy(self)
