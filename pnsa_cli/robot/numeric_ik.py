"""Numeric inverse kinematics of a serial robot's end-effector frame: damped least squares on Pinocchio.

Schmit & Okada 2012 stop the end effector at Cartesian waypoints (Table 1, constraints (7)-(10) act on
the joint values q-bar of each waypoint); for an arm without a closed form, q-bar comes from here.

Targets (all in the base frame)
- ``position``: p_d [m]; the residual is r = p(q) - p_d with the position rows of the frame Jacobian
  in LOCAL_WORLD_ALIGNED axes.
- ``pose``: p_d and an orientation R_d, given as a unit quaternion [x, y, z, w] (scalar last) or as
  URDF roll-pitch-yaw [rad]: R_d = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, then y, then z). The
  orientation residual is ell * log3(R_d^T R(q)), the rotation vector from the target orientation to the
  current one (its norm is the angle between them [rad]); its Jacobian is ell * Jlog3(R_d^T R) J_w,local
  with J_w,local = R^T J_w the angular rows in the end-effector frame. ell is the arm's reach [m/rad],
  so an orientation error weighs like the tip displacement it causes.

Solver (one attempt from a start q0)
Levenberg-Marquardt (Levenberg 1944, Marquardt 1963) with Nielsen's damping update (Madsen, Nielsen
& Tingleff 2004, *Methods for non-linear least squares problems*, Alg. 3.16): step
h = -(J^T J + mu I)^-1 J^T r (where that matrix is singular to rounding, the same step as the least-squares solution
of [J; sqrt(mu) I] h = [-r; 0]), gain ratio rho = actual / predicted decrease of |r|^2 / 2; rho > 0 accepts
and lowers mu by max(1/3, 1 - (2 rho - 1)^3), otherwise mu grows by nu = 2, 4, 8, ...
Joint limits by projection: the iterate never leaves the URDF box [q_lower, q_upper]; a joint that sits
on a bound and whose descent direction points outward is frozen for that step, and the step is clipped
to the box (a projected Levenberg-Marquardt method).

Redundancy: nearest to a reference q_ref (the previous waypoint's solution)
The first attempt starts at q_ref itself. Once an attempt meets the target, it is moved to the locally
nearest solution to q_ref by SQP on min |q - q_ref|^2 / 2 subject to FK(q) = target and the limits
(Nocedal & Wright, *Numerical Optimization*, 2nd ed., Ch. 18): each step solves the quadratic model
with the Hessian of the Lagrangian, I + sum_i nu_i d^2 r_i/dq^2 (the curvature term by central
differences of J, lifted on the tangent space where it is not positive enough), and J h = -r; joints on
a bound are handled by a small active set. Newton with minimum-norm steps q <- q - J^+ r takes the
stepped point back onto the target, and a step is kept only if it brings q nearer to q_ref (halved
otherwise). The limit satisfies the first-order (KKT) conditions of min |q - q_ref|_2 subject to
FK(q) = target within the limits, and convergence is quadratic near it (with the identity as Hessian
it oscillated: the solution set is curved). Without redundancy the step is zero and nothing moves.
Distances are Euclidean in joint coordinates, radians and metres alike. A revolute angle is moved by
whole turns (2 pi k, which changes no frame) to its representative nearest q_ref within the limits.

Restarts: besides the attempt from q_ref, ROBOT_NIK_RESTARTS seeds drawn uniformly within the limits
(q_ref +- pi for a continuous joint) from a fixed generator seed are always tried, each with the same
refinement; of all attempts that reach the target, the one nearest to q_ref is taken (ties: the
earliest within ROBOT_NIK_SAME_ROOT, the reference start first). They run even when the reference
start succeeds, because
Levenberg-Marquardt from q_ref need not land on the nearest branch: on the paper arm, from p4's
solution it reaches p5 on the reach-backwards branch 5.5 rad away, while the closed form's branch is
2.3 rad away. If no attempt reaches the target, NumericsError names the waypoint and how far the
best attempt stops from it [m, rad].

A pose target on a robot whose Jacobian has a generic rank below 6 (fewer than 6 joints, or joints that
cannot orient the tool freely: a SCARA turns its tool about one axis only) is solved like any other: the
residual's 6 rows are then consistent only for orientations the joints can give the tool at that position
(a SCARA's yaw), which the solver reaches exactly; any other orientation is unreachable, and the error says
that the end effector lacks the motions to take it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.model import Robot
from pnsa_cli.tolerances import (
    ROBOT_NIK_ACCEPT_ANG,
    ROBOT_NIK_ACCEPT_POS,
    ROBOT_NIK_DAMPING_TAU,
    ROBOT_NIK_HESSIAN_STEP,
    ROBOT_NIK_MAX_DAMPING,
    ROBOT_NIK_MAXITER,
    ROBOT_NIK_MIN_REACH,
    ROBOT_NIK_MIN_STEP_FRACTION,
    ROBOT_NIK_NULL_MAXITER,
    ROBOT_NIK_NULL_TOL,
    ROBOT_NIK_NULL_TRUST,
    ROBOT_NIK_PROJECT_MAXITER,
    ROBOT_NIK_RANK_RTOL,
    ROBOT_NIK_RANK_SAMPLES,
    ROBOT_NIK_RESTARTS,
    ROBOT_NIK_SAME_ROOT,
    ROBOT_NIK_SEED,
    ROBOT_NIK_SQP_MIN_CURVATURE,
    ROBOT_NIK_STOP_ANG,
    ROBOT_NIK_STOP_POS,
    ROBOT_NIK_XTOL,
    ROBOT_QUAT_NORM_TOL,
)

# ----------------------------------------------------------------------------- targets


def quaternion_to_rotation(quaternion: Sequence[float]) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion [x, y, z, w] (scalar last, as in ROS and scipy).

    Raises ValueError if the four numbers are not finite or their norm is off 1 by more than
    ROBOT_QUAT_NORM_TOL (rounding of typed values is normalised away, a typo is not).
    """
    qv = np.asarray(quaternion, dtype=float)
    if qv.shape != (4,) or not np.all(np.isfinite(qv)):
        raise ValueError(f"quaternion must be 4 finite numbers [x, y, z, w], got {quaternion!r}")
    norm = float(np.linalg.norm(qv))
    if abs(norm - 1.0) > ROBOT_QUAT_NORM_TOL:
        raise ValueError(f"quaternion [x, y, z, w] must have unit norm, got norm {norm:.6g}")
    x, y, z, w = qv / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rpy_to_rotation(rpy: Sequence[float]) -> np.ndarray:
    """Rotation matrix (3, 3) of URDF roll-pitch-yaw [rad]: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    a = np.asarray(rpy, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"roll-pitch-yaw must be 3 finite angles [rad], got {rpy!r}")
    (cr, cp, cy), (sr, sp, sy) = np.cos(a), np.sin(a)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@dataclass(frozen=True)
class IKTarget:
    """One waypoint for the end-effector frame, in the base frame.

    position : (3,) [m]; rotation : (3, 3) target orientation (columns = frame axes) or None for a
    position-only target; name : used in error messages.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    name: str = "waypoint"

    @property
    def kind(self) -> str:
        """'position' or 'pose'."""
        return "position" if self.rotation is None else "pose"


def position_target(position: Sequence[float], name: str = "waypoint") -> IKTarget:
    """A position-only target p_d [m]."""
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: position must be 3 finite numbers [m], got {position!r}")
    return IKTarget(position=p, rotation=None, name=name)


def pose_target(
    position: Sequence[float],
    *,
    quaternion: Sequence[float] | None = None,
    rpy: Sequence[float] | None = None,
    rotation: np.ndarray | None = None,
    name: str = "waypoint",
) -> IKTarget:
    """A pose target: position [m] and exactly one of quaternion [x, y, z, w], URDF rpy [rad] or a rotation matrix."""
    given = [v is not None for v in (quaternion, rpy, rotation)]
    if sum(given) != 1:
        raise ValueError(f"{name}: a pose needs exactly one of quaternion, rpy or rotation")
    p = position_target(position, name).position
    if quaternion is not None:
        R = quaternion_to_rotation(quaternion)
    elif rpy is not None:
        R = rpy_to_rotation(rpy)
    else:
        R = np.asarray(rotation, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise ValueError(f"{name}: rotation must be a proper 3 x 3 rotation matrix")
    return IKTarget(position=p, rotation=R, name=name)


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class IKSolution:
    """Joint values reaching one target and how well.

    q : (n,) [rad or m, per joint]; position_error [m]; orientation_error [rad] (None for a position
    target); attempts : attempts made (the reference start and the restarts); restart : 0 if the
    solution came from the reference start, k >= 1 for the k-th seeded restart.
    """

    q: np.ndarray
    position_error: float
    orientation_error: float | None
    attempts: int
    restart: int


# ----------------------------------------------------------------------------- robot properties


def reach(robot: Robot) -> float:
    """Sum of the distances between consecutive joint origins and the end effector at q = 0 [m]: an
    upper bound of how far the tip gets from the first joint (prismatic strokes excluded)."""
    q0 = np.clip(np.zeros(robot.n), robot.q_lower, robot.q_upper)
    o = robot.joint_origins(q0)[0]
    return float(max(np.sum(np.linalg.norm(np.diff(o, axis=0), axis=1)), ROBOT_NIK_MIN_REACH))


def _sample_in_limits(robot: Robot, rng: np.random.Generator, centre: np.ndarray) -> np.ndarray:
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, centre - np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, centre + np.pi)
    return rng.uniform(lo, hi)


def _rank(J: np.ndarray) -> int:
    if J.size == 0:
        return 0
    s = np.linalg.svd(J, compute_uv=False)
    return int(np.sum(s > ROBOT_NIK_RANK_RTOL * s[0])) if s[0] > 0 else 0


def end_effector_mobility(robot: Robot) -> tuple[int, int]:
    """Generic ranks (position, pose) of the end-effector Jacobian: how many independent directions the
    tip can move in (<= 3) and how many independent motions the frame has (<= 6), the largest over
    ROBOT_NIK_RANK_SAMPLES seeded configurations within the limits."""
    rng = np.random.default_rng(ROBOT_NIK_SEED)
    best_p = best_x = 0
    for _ in range(ROBOT_NIK_RANK_SAMPLES):
        q = _sample_in_limits(robot, rng, np.zeros(robot.n))
        J = robot.frame_jacobian(q)[2]
        best_p = max(best_p, _rank(J[:3]))
        best_x = max(best_x, _rank(J))
    return best_p, best_x


# ----------------------------------------------------------------------------- the task residual


class _Task:
    """Residual r(q) and Jacobian dr/dq of one target, and its errors in physical units."""

    def __init__(self, robot: Robot, target: IKTarget, ell: float):
        self.model, self.data, self.fid = robot.model, robot.data, robot.ee_frame_id
        self.target = target
        self.ell = ell
        self.pose = target.rotation is not None

    def eval(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(r, J, position error [m], orientation error [rad]; 0 for a position target)."""
        # Robot.frame_jacobian without its input checks: this runs thousands of times per waypoint
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        M = self.data.oMf[self.fid]
        J6 = pin.getFrameJacobian(self.model, self.data, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).reshape(6, -1)
        r_p = M.translation - self.target.position
        pe = math.sqrt(float(r_p @ r_p))
        if not self.pose:
            return r_p, J6[:3], pe, 0.0
        R = M.rotation
        E = self.target.rotation.T @ R
        w = pin.log3(E)
        r = np.concatenate([r_p, self.ell * w])
        J = np.vstack([J6[:3], self.ell * (pin.Jlog3(E) @ (R.T @ J6[3:]))])
        return r, J, pe, math.sqrt(float(w @ w))

    def met(self, pos_err: float, ang_err: float, pos_tol: float, ang_tol: float) -> bool:
        return pos_err <= pos_tol and (not self.pose or ang_err <= ang_tol)


def _free_joints(q: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Joints not pinned on a bound by ``direction`` (the intended change of q)."""
    return ~(((q <= lo) & (direction < 0)) | ((q >= hi) & (direction > 0)))


@dataclass
class _Attempt:
    q: np.ndarray
    pos_err: float
    ang_err: float
    cost: float
    met: bool


def _levenberg_marquardt(task: _Task, q0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> _Attempt:
    """Projected Levenberg-Marquardt from q0 (module docstring); returns the last accepted iterate."""
    n = q0.size
    q = np.clip(q0, lo, hi)
    r, J, pe, ae = task.eval(q)
    F = 0.5 * float(r @ r)
    mu = None
    nu = 2.0
    for _ in range(ROBOT_NIK_MAXITER):
        if task.met(pe, ae, ROBOT_NIK_STOP_POS, ROBOT_NIK_STOP_ANG):
            break
        g = J.T @ r
        free = _free_joints(q, -g, lo, hi)
        if not free.any():
            break
        Jf = J[:, free] if not free.all() else J
        A = Jf.T @ Jf
        diag_max = float(np.max(np.diag(A)))
        if mu is None:
            mu = ROBOT_NIK_DAMPING_TAU * max(diag_max, np.finfo(float).tiny)
        h = np.zeros(n)
        A.flat[:: A.shape[0] + 1] += mu
        try:
            h[free] = -np.linalg.solve(A, g[free])
        except np.linalg.LinAlgError:
            # mu shrinks by up to 3 per accepted step; below the rounding of J^T J it leaves A singular where J has
            # fewer rows than free joints. The same damped step is the least-squares solution of [J; sqrt(mu) I] h =
            # [-r; 0], which needs no inverse (and is the minimum-norm Gauss-Newton step as mu -> 0)
            k = int(free.sum())
            h[free] = np.linalg.lstsq(np.vstack([Jf, math.sqrt(mu) * np.eye(k)]), np.concatenate([-r, np.zeros(k)]), rcond=None)[0]
        q_new = np.clip(q + h, lo, hi)
        h = q_new - q  # the step actually taken, after projection onto the box
        if math.sqrt(float(h @ h)) <= ROBOT_NIK_XTOL * (math.sqrt(float(q @ q)) + ROBOT_NIK_XTOL):
            break
        predicted = -float(g @ h) - 0.5 * float(np.sum((J @ h) ** 2))
        r_new, J_new, pe_new, ae_new = task.eval(q_new)
        F_new = 0.5 * float(r_new @ r_new)
        rho = (F - F_new) / predicted if predicted > 0 else -1.0
        if rho > 0:
            q, r, J, pe, ae, F = q_new, r_new, J_new, pe_new, ae_new, F_new
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
        else:
            mu *= nu
            nu *= 2.0
            if not mu < ROBOT_NIK_MAX_DAMPING * max(diag_max, 1.0):
                break  # every step is rejected: a stalled iteration
    met = task.met(pe, ae, ROBOT_NIK_ACCEPT_POS, ROBOT_NIK_ACCEPT_ANG)
    return _Attempt(q=q, pos_err=pe, ang_err=ae, cost=F, met=met)


def _min_norm_step(J: np.ndarray, r: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Minimum-norm Newton step -J^+ r over the joints not pinned on a bound by it."""
    n = q.size
    free = np.ones(n, dtype=bool)
    h = np.zeros(n)
    for _ in range(n + 1):
        h = np.zeros(n)
        if not free.any():
            return h
        h[free] = -np.linalg.pinv(J[:, free], rcond=ROBOT_NIK_RANK_RTOL) @ r
        pinned = free & ~_free_joints(q, h, lo, hi)
        if not pinned.any():
            return h
        free &= ~pinned
    return h


def _project_onto_target(task: _Task, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> _Attempt | None:
    """Newton with minimum-norm steps from q onto the target, or None if it does not get there."""
    for _ in range(ROBOT_NIK_PROJECT_MAXITER):
        r, J, pe, ae = task.eval(q)
        if task.met(pe, ae, ROBOT_NIK_STOP_POS, ROBOT_NIK_STOP_ANG):
            return _Attempt(q=q, pos_err=pe, ang_err=ae, cost=0.5 * float(r @ r), met=True)
        q = np.clip(q + _min_norm_step(J, r, q, lo, hi), lo, hi)
    r, J, pe, ae = task.eval(q)
    if task.met(pe, ae, ROBOT_NIK_ACCEPT_POS, ROBOT_NIK_ACCEPT_ANG):
        return _Attempt(q=q, pos_err=pe, ang_err=ae, cost=0.5 * float(r @ r), met=True)
    return None


def _constraint_curvature(task: _Task, q: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """sum_i lam_i d^2 r_i / dq^2 (n x n, symmetrised), by central differences of the Jacobian."""
    n = q.size
    C = np.empty((n, n))
    eps = ROBOT_NIK_HESSIAN_STEP
    for k in range(n):
        e = np.zeros(n)
        e[k] = eps
        Jp = task.eval(q + e)[1]
        Jm = task.eval(q - e)[1]
        C[:, k] = lam @ (Jp - Jm) / (2.0 * eps)
    return 0.5 * (C + C.T)


def _least_distance_step(
    J: np.ndarray, r: np.ndarray, d: np.ndarray, W: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Step h of the quadratic model min h^T W h / 2 - d^T h subject to J h = -r and lo <= q + h <= hi
    (d = q_ref - q, W the Hessian of the Lagrangian), and the multipliers of J h = -r.

    Free joints solve the KKT system [W_FF J_F^T; J_F 0] [h_F; nu] = [d_F - W_FB h_B; -r - J_B h_B]
    (least squares when J_F loses rank), the others sit on a bound; a free joint that crosses its
    bound is put on it, a bound joint whose multiplier has the wrong sign is released (one at a time):
    a primal-dual active set on at most 2n + 2 rounds.
    """
    n, m = q.size, r.size
    at_lo = (q <= lo) & (d < 0)
    at_hi = (q >= hi) & (d > 0)
    h = np.zeros(n)
    nu = np.zeros(m)
    for _ in range(2 * n + 2):
        bound = at_lo | at_hi
        free = ~bound
        h = np.where(at_lo, lo - q, np.where(at_hi, hi - q, 0.0))
        k = int(free.sum())
        K = np.zeros((k + m, k + m))
        K[:k, :k] = W[np.ix_(free, free)]
        K[:k, k:] = J[:, free].T
        K[k:, :k] = J[:, free]
        rhs = np.concatenate([d[free] - W[np.ix_(free, bound)] @ h[bound], -r - J[:, bound] @ h[bound]])
        sol = np.linalg.lstsq(K, rhs, rcond=ROBOT_NIK_RANK_RTOL)[0]
        h[free] = sol[:k]
        nu = sol[k:]
        over_lo = free & (q + h < lo)
        over_hi = free & (q + h > hi)
        if over_lo.any() or over_hi.any():
            at_lo |= over_lo
            at_hi |= over_hi
            continue
        g = W @ h - d + J.T @ nu
        wrong = (at_lo & (g < 0)) | (at_hi & (g > 0))
        if not wrong.any():
            break
        i = int(np.argmax(np.where(wrong, np.abs(g), -1.0)))
        at_lo[i] = at_hi[i] = False
    return h, nu


def _safeguarded(W: np.ndarray, J: np.ndarray) -> np.ndarray:
    """W shifted by a multiple of I so that its eigenvalues on the null space of J are at least
    ROBOT_NIK_SQP_MIN_CURVATURE (a step at most 1 / that times the first-order one)."""
    _, s, Vt = np.linalg.svd(J)
    rank = int(np.sum(s > ROBOT_NIK_RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    Z = Vt[rank:].T
    if Z.shape[1] == 0:
        return W
    low = float(np.min(np.linalg.eigvalsh(Z.T @ W @ Z)))
    if low >= ROBOT_NIK_SQP_MIN_CURVATURE:
        return W
    return W + (ROBOT_NIK_SQP_MIN_CURVATURE - low) * np.eye(W.shape[0])


def _toward_reference(task: _Task, att: _Attempt, q_ref: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> _Attempt:
    """Move a solution to the locally nearest one to q_ref (module docstring): SQP on
    min |q - q_ref|^2 / 2 s.t. FK(q) = target within the limits, each step re-projected onto the target
    by Newton and kept only if it brings q nearer to q_ref (halved otherwise)."""
    n = att.q.size
    nu = None
    for _ in range(ROBOT_NIK_NULL_MAXITER):
        q = att.q
        r, J, _, _ = task.eval(q)
        d = q_ref - q
        if nu is None:
            # first-order multipliers: stationarity d = J^T nu in the least-squares sense
            nu = np.linalg.lstsq(J.T, d, rcond=ROBOT_NIK_RANK_RTOL)[0]
        # Hessian of the Lagrangian |q - q_ref|^2 / 2 + nu^T r(q), stationary where q_ref - q = J^T nu
        W = _safeguarded(np.eye(n) + _constraint_curvature(task, q, nu), J)
        h, nu_new = _least_distance_step(J, r, d, W, q, lo, hi)
        size = math.sqrt(float(h @ h))
        if size <= ROBOT_NIK_NULL_TOL:
            break
        beta = 1.0
        moved = False
        while beta >= ROBOT_NIK_MIN_STEP_FRACTION:
            trial = _project_onto_target(task, np.clip(q + beta * h, lo, hi), lo, hi)
            if trial is not None:
                delta = trial.q - q
                # change of |q - q_ref|^2, written so that it does not cancel for a tiny delta
                change = float(delta @ (delta + 2.0 * (q - q_ref)))
                if change < 0.0 or beta * size <= ROBOT_NIK_NULL_TRUST:
                    att, moved = trial, True
                    break
            beta *= 0.5
        if not moved:
            break
        nu = nu_new
    return att


def _nearest_turns(q: np.ndarray, q_ref: np.ndarray, turns: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """q with each revolute angle shifted by the whole turn 2 pi k (which leaves every frame where it is)
    that brings it nearest to q_ref while staying within the limits; prismatic joints unchanged."""
    out = q.copy()
    for i in np.flatnonzero(turns):
        k0 = np.round((q_ref[i] - q[i]) / (2.0 * np.pi))
        cands = [q[i] + 2.0 * np.pi * k for k in (k0 - 1, k0, k0 + 1)]
        cands = [c for c in cands if lo[i] <= c <= hi[i]] or [q[i]]
        out[i] = min(cands, key=lambda c: abs(c - q_ref[i]))
    return out


# ----------------------------------------------------------------------------- solving


def _start_configuration(robot: Robot, q: np.ndarray | None) -> np.ndarray:
    if q is None:
        return np.clip(np.zeros(robot.n), robot.q_lower, robot.q_upper)
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"initial guess must be {robot.n} finite joint values, got shape {q.shape}")
    return np.clip(q, robot.q_lower, robot.q_upper)


def _solve(robot: Robot, target: IKTarget, q_ref: np.ndarray, mobility: tuple[int, int], ell: float) -> IKSolution:
    task = _Task(robot, target, ell)
    lo, hi = robot.q_lower, robot.q_upper
    turns = np.array([k != "prismatic" for k in robot.joint_types])
    rng = np.random.default_rng(ROBOT_NIK_SEED)
    attempts: list[_Attempt] = []
    found: list[tuple[float, int, _Attempt]] = []
    for k in range(ROBOT_NIK_RESTARTS + 1):
        start = q_ref if k == 0 else _sample_in_limits(robot, rng, q_ref)
        att = _levenberg_marquardt(task, start, lo, hi)
        attempts.append(att)
        if att.met:
            att = replace(att, q=_nearest_turns(att.q, q_ref, turns, lo, hi))
            att = _toward_reference(task, att, q_ref, lo, hi)
            att = replace(att, q=_nearest_turns(att.q, q_ref, turns, lo, hi))
            found.append((float(np.linalg.norm(att.q - q_ref)), k, att))
    if found:
        nearest = min(f[0] for f in found)
        # the earliest attempt among those that found the nearest solution (the same root, reached twice)
        _, k, att = next(f for f in found if f[0] <= nearest + ROBOT_NIK_SAME_ROOT)
        return _solution(att, len(attempts), k, task.pose)
    closest = min(attempts, key=lambda a: a.cost)
    x, y, z = target.position
    if task.pose and mobility[1] < 6:
        # a robot that cannot orient freely: say whether the position alone is reachable, and how far the
        # orientation it then has is from the one asked
        try:
            at = _solve(robot, IKTarget(target.position, None, target.name), q_ref, mobility, ell)
        except NumericsError:
            at = None
        if at is not None:
            R = robot.frame_pose(at.q)[1][0]
            off = float(np.linalg.norm(pin.log3(target.rotation.T @ R)))
            raise NumericsError(
                f"{target.name}: the position ({x:.4g}, {y:.4g}, {z:.4g}) m is reachable, but not in this orientation: the "
                f"end effector has only {mobility[1]} independent motions ({robot.n} joints), so it holds only the "
                f"orientations its joints give it there (a SCARA's tool axis stays parallel to its joint axes); the nearest "
                f"solution's orientation is {off:.3g} rad from the one asked: give that orientation, or a position target"
            )
    msg = (
        f"{target.name} at ({x:.4g}, {y:.4g}, {z:.4g}) m is not reachable within the joint limits: the best of "
        f"{len(attempts)} attempts stops {closest.pos_err:.3g} m from it"
    )
    if task.pose:
        msg += f" and {closest.ang_err:.3g} rad from its orientation"
    if mobility[0] < 3:
        msg += f" (the end effector moves in only {mobility[0]} independent directions)"
    raise NumericsError(msg)


def _solution(att: _Attempt, attempts: int, restart: int, pose: bool) -> IKSolution:
    return IKSolution(
        q=att.q.copy(),
        position_error=att.pos_err,
        orientation_error=att.ang_err if pose else None,
        attempts=attempts,
        restart=restart,
    )


def solve_ik(robot: Robot, target: IKTarget, q_ref: np.ndarray | None = None) -> IKSolution:
    """Joint values within the URDF limits putting the end-effector frame on ``target``.

    Tries q_ref (default: the zero configuration clipped into the limits) and the seeded restarts,
    each solution moved to the locally nearest one to q_ref if the robot is redundant for the task, and
    returns the one nearest to q_ref (module docstring).

    Raises NumericsError if no attempt reaches the target (naming it, with the best attempt's distance
    [m] and angle [rad], and, for a pose asked of a robot with fewer than 6 independent motions, that its
    orientation must be one the joints give it).
    """
    mobility = end_effector_mobility(robot)
    return _solve(robot, target, _start_configuration(robot, q_ref), mobility, reach(robot))


def as_targets(targets: Sequence[IKTarget] | np.ndarray, names: Sequence[str] | None = None) -> list[IKTarget]:
    """A list of IKTarget from IKTargets, or from (W, 3) positions [m] labelled by ``names``
    (default 'waypoint 1', 'waypoint 2', ...)."""
    if isinstance(targets, np.ndarray) or (len(targets) and not isinstance(targets[0], IKTarget)):
        pts = np.atleast_2d(np.asarray(targets, dtype=float))
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"waypoint positions must have shape (W, 3), got {pts.shape}")
        labels = list(names) if names is not None else [f"waypoint {k + 1}" for k in range(len(pts))]
        if len(labels) != len(pts):
            raise ValueError(f"{len(labels)} names for {len(pts)} waypoints")
        return [position_target(p, labels[k]) for k, p in enumerate(pts)]
    if names is not None:
        raise ValueError("names are taken from the IKTarget objects; pass names only with a position array")
    return list(targets)


def solve_waypoint_sequence(
    robot: Robot,
    targets: Sequence[IKTarget] | np.ndarray,
    q_init: np.ndarray | None = None,
    names: Sequence[str] | None = None,
) -> list[IKSolution]:
    """Solve waypoints in order, each nearest to the previous one's solution (the first nearest to
    ``q_init``, default the zero configuration clipped into the limits). ``targets`` is a list of
    IKTarget or a (W, 3) array of positions [m] (then ``names`` label them). Raises as solve_ik, for
    the first waypoint that fails."""
    tlist = as_targets(targets, names)
    mobility = end_effector_mobility(robot)
    ell = reach(robot)
    q_ref = _start_configuration(robot, q_init)
    out = []
    for t in tlist:
        sol = _solve(robot, t, q_ref, mobility, ell)
        out.append(sol)
        q_ref = sol.q
    return out


def solve_waypoints(
    robot: Robot,
    targets: Sequence[IKTarget] | np.ndarray,
    q_init: np.ndarray | None = None,
    names: Sequence[str] | None = None,
) -> np.ndarray:
    """Joint values (W, n) [rad or m] of the waypoints, solved in order by solve_waypoint_sequence."""
    return np.stack([s.q for s in solve_waypoint_sequence(robot, targets, q_init, names)])
