"""MuJoCo, compiling the same URDF with its own importer, against pnsa's model of a design.

Inverse dynamics: MuJoCo's mj_inverse against Pinocchio's RNEA (12) on every shipped robot and a chain with
a prismatic joint.  Closed loop: a design's feedforward u = u0 - w (13) with its springs must make
MuJoCo's robot follow the planned motion (the pendulum and a co-designed Mini Cheetah leg open loop; the
open-loop unstable paper arm with a PD loop), need the predicted torque and cost C (11); closed forms
check the pieces (a spring that cancels gravity leaves a coasting pendulum, joint damping is b qd,
Coulomb friction holds below its level).  Perturbations and the Monte Carlo sampler are checked too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.robot.drivetrain import Drive, reflected_inertia, reflected_inertia_torque
from pnsa_cli.robot.model import Robot
from pnsa_cli.simulation.mujoco_sim import (
    MujocoRobot,
    PeriodicReference,
    Perturbation,
    PerturbationRanges,
    hermite_spring,
    mujoco_urdf,
)
from pnsa_cli.springs.cost import SpringGrid, spring_torque
from pnsa_cli.springs.hermite import hermite_interpolate
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.designs import compare_designs, spring_options
from pnsa_cli.trajectory.hermite_traj import StopWindow, evaluate, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.paper_example import table1_windows

REPO = Path(__file__).resolve().parents[2]
ROBOTS = REPO / "specs" / "robots"
MIXED = (REPO / "tests" / "robot" / "data" / "mixed4.urdf").read_text()  # revolute, skew, prismatic, revolute
URDFS = {p.name: p.read_text() for p in sorted(ROBOTS.glob("*.urdf"))} | {"mixed4.urdf (prismatic)": MIXED}
PENDULUM = URDFS["pendulum.urdf"]
M_ROD, C_ROD, I_ROD = 1.0, 0.25, 1.0 * 0.5**2 / 3 + 1.0 * 0.01**2 / 4  # specs/robots/README.md: mass, COM, pivot inertia
G = 9.81


def rel_err(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


def states(robot: Robot, seed: int, count: int):
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.q_lower, -3.0), np.minimum(robot.q_upper, 3.0)
    return rng.uniform(lo, hi, (count, robot.n)), rng.uniform(-2, 2, (count, robot.n)), rng.uniform(-3, 3, (count, robot.n))


# ------------------------------------------------------------------------------------------------ inverse dynamics


@pytest.mark.parametrize("name", list(URDFS))
def test_mujoco_inverse_dynamics_equals_pinocchio_rnea(name):
    robot = Robot.from_urdf_string(URDFS[name])
    sim = MujocoRobot(URDFS[name], robot.joint_names)
    q, qd, qdd = states(robot, 0, 8)
    mj, pin = sim.inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd)
    for s in range(q.shape[0]):
        assert rel_err(mj[s], pin[s]) < 1e-6
    # gravity alone: the static torques the springs are designed against
    z = np.zeros_like(q)
    assert rel_err(sim.inverse_dynamics(q, z, z), robot.inverse_dynamics(q, z, z)) < 1e-6


def test_mujoco_balances_the_cheetah_thigh_and_its_inertia_is_given_back():
    """The thigh's published CAD inertia breaks A + B >= C (specs/robots carries it balanced, and pnsa's own URDF
    check refuses the published one); MuJoCo's balanced one misses the hip torque by ~1 %, so the simulator,
    which may be handed any URDF, gives the URDF's tensor back after compiling."""
    import re

    published = '<inertia ixx="0.001983" ixy="0.000245" ixz="1.3e-05" iyy="0.002103" iyz="1.5e-06" izz="0.000408"/>'
    xml = re.sub(r"<inertia [^>]*/>", published, URDFS["mini-cheetah-leg.urdf"], count=1)
    robot = Robot(pin.buildModelFromXML(xml))  # past pnsa's URDF check, which refuses this tensor
    assert MujocoRobot(xml, robot.joint_names).rebalanced_bodies == ("thigh",)
    raw = mujoco.MjModel.from_xml_string(mujoco_urdf(xml))  # the compiler alone, inertia balanced
    data = mujoco.MjData(raw)
    q, qd, qdd = states(robot, 1, 4)
    worst = 0.0
    for s in range(4):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[s], qd[s], qdd[s]
        mujoco.mj_inverse(raw, data)
        worst = max(worst, rel_err(data.qfrc_inverse, robot.inverse_dynamics(q[s], qd[s], qdd[s])[0]))
    assert worst > 1e-3
    with pytest.raises(ValueError, match=r"inertia must satisfy A \+ B >= C"):
        mujoco.MjModel.from_xml_string(mujoco_urdf(xml).replace('balanceinertia="true"', 'balanceinertia="false"'))


def test_continuous_joints_and_a_joint_order_given_by_name():
    xml = MIXED.replace('<joint name="j1" type="revolute">', '<joint name="j1" type="continuous">').replace(
        '<joint name="j4" type="revolute">', '<joint name="j4" type="continuous">'
    )
    robot = Robot.from_urdf_string(xml)
    q, qd, qdd = states(robot, 2, 5)
    q[:, 0] *= 5.0  # angles beyond ±π: an unbounded joint
    q[:, 3] = -4.0 * q[:, 3]
    assert rel_err(MujocoRobot(xml, robot.joint_names).inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd)) < 1e-6
    order = [2, 0, 3, 1]
    permuted = MujocoRobot(xml, [robot.joint_names[k] for k in order])
    assert permuted.joint_types == ("slide", "hinge", "hinge", "hinge")
    tau = permuted.inverse_dynamics(q[:, order], qd[:, order], qdd[:, order])
    assert rel_err(tau, robot.inverse_dynamics(q, qd, qdd)[:, order]) < 1e-6


def test_a_massless_link_and_meshes_without_files_load_with_the_same_dynamics():
    """A link without <inertial> (MuJoCo refuses massless moving bodies) and geometry whose meshes do not exist."""
    xml = re.sub(r'(<link name="l1">)\s*<inertial>.*?</inertial>', r"\1", MIXED, flags=re.S)
    mesh = ('<visual><geometry><mesh filename="package://nowhere/l2.stl"/></geometry></visual>'
            '<collision><geometry><mesh filename="package://nowhere/l2.stl"/></geometry></collision>')  # fmt: skip
    xml = xml.replace('<link name="l2">', f'<link name="l2">{mesh}')
    robot = Robot.from_urdf_string(xml)
    sim = MujocoRobot(xml, robot.joint_names)
    assert "l1" in sim.massless_links
    q, qd, qdd = states(robot, 3, 5)
    assert rel_err(sim.inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd)) < 1e-6


def test_the_armature_is_the_reflected_rotor_inertia_of_the_drives():
    xml = URDFS["schmit2012-arm.urdf"]
    robot = Robot.from_urdf_string(xml)
    drives = [Drive(ratio=r, torque_constant=0.05, resistance=0.5, rotor_inertia=J) for r, J in ((100.0, 3e-6), (160.0, 1.2e-5), (120.0, 8e-6))]
    sim = MujocoRobot(xml, robot.joint_names, armature=reflected_inertia(drives))
    q, qd, qdd = states(robot, 4, 5)
    expected = robot.inverse_dynamics(q, qd, qdd) + reflected_inertia_torque(drives, qdd)
    assert rel_err(sim.inverse_dynamics(q, qd, qdd), expected) < 1e-6


def test_a_joint_list_that_is_not_the_urdfs_is_refused():
    with pytest.raises(ValueError, match=r"MuJoCo's model has joints \['pivot'\].*the robot \['hinge'\]"):
        MujocoRobot(PENDULUM, ["hinge"])
    with pytest.raises(ValueError, match="payload body 'box' is not a link of the URDF"):
        MujocoRobot(PENDULUM, ["pivot"], payload_body="box")


def pendulum_with_payload(mass: float, inertia: float = 1e-4) -> str:
    payload = (f'<link name="payload"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/>'
               f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial></link>'
               '<joint name="grip" type="fixed"><parent link="rod"/><child link="payload"/><origin xyz="0.02 0 -0.5" rpy="0 0 0"/></joint>')  # fmt: skip
    return PENDULUM.replace("</robot>", payload + "</robot>")


def test_perturbed_masses_payload_and_damping_in_the_inverse_dynamics():
    robot = Robot.from_urdf_string(pendulum_with_payload(0.4))
    sim = MujocoRobot(pendulum_with_payload(0.4), robot.joint_names, payload_body="payload")
    q, qd, qdd = states(robot, 5, 6)
    u0 = robot.inverse_dynamics(q, qd, qdd)
    # u0 is linear in the dynamic parameters: every mass and inertia 10 % up is 10 % more torque
    assert rel_err(sim.inverse_dynamics(q, qd, qdd, Perturbation(link_mass=0.1, payload_mass=0.1)), 1.1 * u0) < 1e-9
    lighter = Robot.from_urdf_string(pendulum_with_payload(0.2, 0.5e-4)).inverse_dynamics(q, qd, qdd)  # mass and inertia halved
    assert rel_err(sim.inverse_dynamics(q, qd, qdd, Perturbation(payload_mass=-0.5)), lighter) < 1e-6
    assert rel_err(sim.inverse_dynamics(q, qd, qdd, Perturbation(damping=0.3)), u0 + 0.3 * qd) < 1e-9
    m = sim.perturbed_model(Perturbation(link_mass=0.2, friction=(0.05,)))
    rod, load = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in ("rod", "payload"))
    assert m.body_mass[rod] == pytest.approx(1.2 * sim.model.body_mass[rod], rel=1e-15)
    assert m.body_mass[load] == sim.model.body_mass[load]  # the payload is perturbed on its own
    assert m.dof_frictionloss[sim.dof_adr].tolist() == [0.05]
    with pytest.raises(ValueError, match="a payload perturbation needs the payload body"):
        MujocoRobot(PENDULUM, ["pivot"]).perturbed_model(Perturbation(payload_mass=0.1))


# ------------------------------------------------------------------------------------------------ inputs


def test_hermite_spring_is_the_designs_interpolant_and_holds_its_end_values_outside():
    y = np.random.default_rng(6).normal(size=2 * 7)
    w = hermite_spring(y, -0.7, 1.3, 6)
    x = np.linspace(-0.7, 1.3, 301)
    assert [w(float(v)) for v in x] == pytest.approx(hermite_interpolate(y, x, -0.7, 1.3, 6), rel=1e-12, abs=1e-12)
    assert w(-2.0) == pytest.approx(w(-0.7), abs=0) and w(5.0) == pytest.approx(w(1.3), abs=0)


@dataclass(frozen=True)
class Design:
    """A design and what it predicts: report-grid samples, springs, and the exact u(t) = u0 - w (13)."""

    xml: str
    robot: Robot
    T: float
    n_t: int
    X: np.ndarray
    Y: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    n_spring: int
    samples: object  # t, q, qd, qdd, u, C11 on the report grid

    def reference(self) -> PeriodicReference:
        return PeriodicReference.from_design(self.samples, self.T, self.n_t)

    def springs(self):
        return [hermite_spring(self.Y[i], self.q_min[i], self.q_max[i], self.n_spring) for i in range(self.robot.n)]

    def u(self, t) -> np.ndarray:
        q, qd, qdd = evaluate(self.X, self.robot.n, time_grid(self.T, self.n_t, 1), np.mod(t, self.T))
        w = spring_torque(self.Y.ravel(), q, SpringGrid(self.q_min, self.q_max, self.n_spring))
        # (12), (13)
        return self.robot.inverse_dynamics(q, qd, qdd) - w


def initial_design(xml: str, robot: Robot, windows, T: float, n_t: int, q_min, q_max, n_spring: int) -> Design:
    """The initial trajectory through the windows with its optimal nonlinear springs (Table 2's first row kind)."""
    grid = time_grid(T, n_t, 4)
    X = initial_trajectory(windows, grid)
    rep = TrajectoryCost(robot, grid, spring_options("nonlinear", q_min, q_max, n_spring, 0.2)).report(X, n_min_intervals=8 * n_t)
    return Design(xml, robot, T, n_t, X, rep.Y, np.asarray(q_min, float), np.asarray(q_max, float), n_spring, rep)


@pytest.fixture(scope="module")
def pendulum():
    """Swing from -1 rad to 1 rad and back in 2 s, resting an eighth of the period at each end."""
    robot = Robot.from_urdf_string(PENDULUM)
    T = 2.0
    windows = [StopWindow(0.0, T / 8, np.array([-1.0]), "left"), StopWindow(T / 2, T / 2 + T / 8, np.array([1.0]), "right"),
               StopWindow(T, T, np.array([-1.0]), "left again")]  # fmt: skip
    return initial_design(PENDULUM, robot, windows, T, 16, [-1.2], [1.2], 8)


def test_the_reference_is_the_design_between_breakpoints_and_repeats(pendulum):
    ref = pendulum.reference()
    t = np.random.default_rng(7).uniform(0, pendulum.T, 200)
    q, qd, qdd = evaluate(pendulum.X, 1, time_grid(pendulum.T, pendulum.n_t, 1), t)
    rq, rqd, ru = ref.sample(t)
    assert rel_err(rq, q) < 1e-12 and rel_err(rqd, qd) < 1e-12  # cubic pieces: exact
    assert rel_err(ru, pendulum.u(t)) < 1e-6
    for later, now in zip(ref.sample(t + 3 * pendulum.T), (rq, rqd, ru), strict=True):  # periodic
        assert rel_err(later, now) < 1e-12
    # a step's held torque: the mean over the step, across a breakpoint (t = 0.25 s, qdd jumps) too
    x, wg = np.polynomial.legendre.leggauss(8)
    for a, b in ((0.2495, 0.2505), (1.1, 1.4), (-0.3, 0.1)):
        exact = sum(0.5 * (hi - lo) * (wg @ pendulum.u(0.5 * (hi - lo) * (x + 1) + lo)) for lo, hi in _split(a, b, pendulum.T / pendulum.n_t))
        assert ref.mean_u([a], [b])[0] == pytest.approx(exact / (b - a), rel=1e-6)


def _split(a: float, b: float, h: float):
    """[a, b] cut at the multiples of h."""
    cuts = [a, *[k * h for k in range(int(np.floor(a / h)) + 1, int(np.ceil(b / h)))], b]
    return list(zip(cuts[:-1], cuts[1:], strict=True))


def test_a_smooth_reference_needs_no_breakpoints():
    T = 1.5
    t = np.arange(150) * T / 150
    om = 2 * np.pi / T
    ref = PeriodicReference(T, t, np.sin(om * t), om * np.cos(om * t), np.cos(2 * om * t), -(om**2) * np.sin(om * t))
    s = np.linspace(-T, 2 * T, 97)
    q, qd, u = ref.sample(s)
    assert q[:, 0] == pytest.approx(np.sin(om * s), abs=1e-7) and u[:, 0] == pytest.approx(np.cos(2 * om * s), abs=1e-5)
    assert qd[:, 0] == pytest.approx(om * np.cos(om * s), abs=1e-6)


# ------------------------------------------------------------------------------------------------ closed loop


def gravity_cancelling_spring(q: float) -> float:
    """The pendulum's static torque m g c sin q (12): a spring giving it leaves no net torque anywhere."""
    return M_ROD * G * C_ROD * np.sin(q)


def test_a_spring_that_cancels_gravity_leaves_the_pendulum_coasting():
    """No motor torque, the spring cancels gravity at every integrator stage: q(t) = q0 + ω t exactly."""
    sim = MujocoRobot(PENDULUM, ["pivot"])
    t = np.linspace(0, 1, 10, endpoint=False)
    still = PeriodicReference(1.0, t, np.zeros(10), np.zeros(10), np.zeros(10))
    res = sim.simulate(still, [gravity_cancelling_spring], cycles=1, q0=[0.3], qd0=[2.0])
    assert res.q[:, 0] == pytest.approx(0.3 + 2.0 * res.t, abs=1e-9)
    assert res.w[:, 0] == pytest.approx(M_ROD * G * C_ROD * np.sin(0.3 + 2.0 * res.t), abs=1e-8)
    # without the spring the pendulum falls back: the spring torque is really applied
    assert np.max(np.abs(sim.simulate(still, None, cycles=1, q0=[0.3], qd0=[2.0]).q[:, 0] - (0.3 + 2.0 * res.t))) > 0.1


def test_joint_damping_is_b_qd_and_coulomb_friction_holds_below_its_level():
    sim = MujocoRobot(PENDULUM, ["pivot"])
    t = np.linspace(0, 1, 10, endpoint=False)
    springs = [gravity_cancelling_spring]
    # damping b: coasting at ω decays as ω exp(-b t / I)
    still = PeriodicReference(1.0, t, np.zeros(10), np.zeros(10), np.zeros(10))
    res = sim.simulate(still, springs, cycles=1, q0=[0.0], qd0=[2.0], perturbation=Perturbation(damping=0.02))
    assert res.qd[:, 0] == pytest.approx(2.0 * np.exp(-0.02 * res.t / I_ROD), rel=1e-7)
    # Coulomb friction 0.2 N m: a 0.1 N m push barely creeps (MuJoCo's friction is a soft constraint), 0.5 N m accelerates at (0.5 - 0.2)/I
    for push, qdd in ((0.1, 0.0), (0.5, 0.3 / I_ROD)):
        ref = PeriodicReference(1.0, t, np.zeros(10), np.zeros(10), np.full(10, push))
        res = sim.simulate(ref, springs, cycles=1, perturbation=Perturbation(friction=0.2))
        late = res.t > 0.2
        assert np.mean(res.qdd[late, 0]) == pytest.approx(qdd, abs=0.01 * 0.5 / I_ROD)


def test_feedforward_alone_makes_the_pendulum_follow_its_design(pendulum):
    ref = pendulum.reference()
    res = MujocoRobot(PENDULUM, ["pivot"]).simulate(ref, pendulum.springs(), cycles=1, dt=1e-3)
    assert res.dt == 1e-3 and res.steps_per_cycle == 2000
    assert res.peak_error_all[0] < 1e-3
    assert res.C_last_cycle == pytest.approx(pendulum.samples.C11, rel=0.01)
    assert rel_err(res.u, pendulum.u(res.t + 0.5 * res.dt)) < 0.01
    # what is left is the integrator's: second order in the step
    finer = MujocoRobot(PENDULUM, ["pivot"]).simulate(ref, pendulum.springs(), cycles=1, dt=5e-4)
    assert 2.5 < res.peak_error[0] / finer.peak_error[0] < 6


def test_the_feedforward_check_fails_when_the_springs_are_missing(pendulum):
    res = MujocoRobot(PENDULUM, ["pivot"]).simulate(pendulum.reference(), None, cycles=1)
    assert res.peak_error_all[0] > 0.1


@pytest.fixture(scope="module")
def cheetah():
    """The Mini Cheetah leg's swing, co-designed (trajectory and nonlinear springs, Table 2's optimal row)."""
    xml = URDFS["mini-cheetah-leg.urdf"]
    robot = Robot.from_urdf_string(xml)
    T, n_t, N = 0.5, 8, 6
    windows = [StopWindow(0.0, 0.0, np.array([-0.4, 1.6]), "lift-off"), StopWindow(T / 2, T / 2, np.array([0.5, 0.8]), "reach", rest=False),
               StopWindow(T, T, np.array([-0.4, 1.6]), "touch-down")]  # fmt: skip
    q_min, q_max = np.array([-1.0, 0.4]), np.array([1.0, 2.2])
    comparison = compare_designs(robot, windows, T, q_min, q_max, n_t=n_t, n_spring=N, lam_nonlinear=0.2, n_gauss=4)
    d = comparison.get("optimal", "nonlinear")
    return Design(xml, robot, T, n_t, d.X, d.Y, q_min, q_max, N, d)


def test_feedforward_alone_makes_the_codesigned_cheetah_leg_follow_its_design(cheetah):
    """Two coupled joints, the thigh's restored inertia, and springs that carry nearly all of the torque."""
    res = MujocoRobot(cheetah.xml, cheetah.robot.joint_names).simulate(cheetah.reference(), cheetah.springs(), cycles=1, dt=5e-4)
    assert np.max(res.peak_error_all) < 1e-3
    assert res.C_last_cycle == pytest.approx(cheetah.samples.C11, rel=0.01)
    assert rel_err(res.u, cheetah.u(res.t + 0.5 * res.dt)) < 0.01
    assert np.max(np.abs(res.w)) > 10 * np.max(np.abs(res.u))  # the springs do the work


def test_a_pd_loop_holds_the_open_loop_unstable_paper_arm_on_its_design():
    """The arm lifted against gravity drifts away open loop (a 1e-6 rad offset grows ~40x per second); with PD it
    follows the design, and the torque it needs is the predicted one."""
    xml = URDFS["schmit2012-arm.urdf"]
    robot = Robot.from_urdf_string(xml)
    design = initial_design(xml, robot, table1_windows(robot), 20.0, 20, robot.q_lower, robot.q_upper, 10)
    res = MujocoRobot(xml, robot.joint_names).simulate(design.reference(), design.springs(), kp=100.0, kd=10.0, cycles=1, dt=2e-3)
    assert np.max(res.peak_error_all) < 1e-3
    assert rel_err(res.u, design.u(res.t + 0.5 * res.dt)) < 0.01
    assert np.max(np.abs(res.u_fb)) < 0.01 * np.max(np.abs(res.u))
    assert res.C_last_cycle == pytest.approx(design.samples.C11, rel=0.01)


def test_perturbations_act_on_the_closed_loop(pendulum):
    sim = MujocoRobot(PENDULUM, ["pivot"])
    ref, springs = pendulum.reference(), pendulum.springs()
    base = sim.simulate(ref, springs, 40.0, 1.0, cycles=2)
    no_spring = sim.simulate(ref, springs, 40.0, 1.0, cycles=2, perturbation=Perturbation(spring_scale=-1.0))
    assert np.array_equal(no_spring.q, sim.simulate(ref, None, 40.0, 1.0, cycles=2).q)
    heavy = sim.simulate(ref, springs, 40.0, 1.0, cycles=2, perturbation=Perturbation(link_mass=0.2))
    assert heavy.peak_error[0] > 10 * base.peak_error[0]
    assert heavy.C_last_cycle > base.C_last_cycle
    # damping b compensated in the feedforward (u + b qd): tracked again without feedback
    s = pendulum.samples
    damped = PeriodicReference.from_design(_Samples(s.t, s.q, s.qd, s.qdd, s.u + 0.05 * s.qd), pendulum.T, pendulum.n_t)
    res = sim.simulate(damped, springs, cycles=1, perturbation=Perturbation(damping=0.05))
    assert res.peak_error_all[0] < 1e-3


@dataclass(frozen=True)
class _Samples:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray


def test_a_torque_limit_clips_the_motor_and_counts_the_saturated_steps(pendulum):
    limit = 0.5 * np.max(np.abs(pendulum.samples.u))
    res = MujocoRobot(PENDULUM, ["pivot"]).simulate(pendulum.reference(), pendulum.springs(), 40.0, 1.0, cycles=1, torque_limit=[limit])
    assert np.max(np.abs(res.u)) <= limit
    assert 0 < res.saturated[0] < 1
    assert res.saturated[0] == pytest.approx(np.mean(np.abs(res.u[:, 0]) >= limit * (1 - 1e-12)))


def test_an_unstable_loop_is_reported_not_returned(pendulum, tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(NumericsError, match=r"diverged by t = .* s \(MuJoCo: Nan, Inf or huge value in QACC"):
        MujocoRobot(PENDULUM, ["pivot"]).simulate(pendulum.reference(), pendulum.springs(), kp=1e9, kd=1e6, cycles=1)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and "WARNING" not in capfd.readouterr().err  # said once, in the error
    assert mujoco.get_mju_user_warning() is None and mujoco.get_mjcb_passive() is None  # MuJoCo's globals given back


# ------------------------------------------------------------------------------------------------ perturbations


def test_the_monte_carlo_sampler_is_reproducible_and_stays_in_its_ranges():
    ranges = PerturbationRanges(link_mass=(-0.1, 0.1), damping=(0.0, 0.05), friction=(0.01, 0.02), spring_scale=(-0.05, 0.0), seed=3)
    a, b = ranges.sample(50, n_joints=3), ranges.sample(50, n_joints=3)
    assert a == b and a != PerturbationRanges(link_mass=(-0.1, 0.1), seed=4).sample(50)
    assert all(-0.1 <= p.link_mass <= 0.1 and -0.05 <= p.spring_scale <= 0.0 and p.payload_mass == 0.0 for p in a)
    assert all(len(p.damping) == 3 and all(0.0 <= x <= 0.05 for x in p.damping) for p in a)
    assert all(0.01 <= x <= 0.02 for p in a for x in p.friction)
    assert len({p.link_mass for p in a}) == 50  # drawn, not repeated
    assert isinstance(ranges.sample(1)[0].damping, float)  # one value for every joint


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(link_mass=-1.0), r"link_mass must be > -1"),
        (dict(damping=-0.1), r"damping must be >= 0"),
        (dict(friction=(0.1, float("nan"))), r"friction must be >= 0"),
        (dict(spring_scale=-1.5), r"spring_scale must be >= -1"),
    ],
)
def test_an_unphysical_perturbation_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Perturbation(**kwargs)
    with pytest.raises(ValueError, match="needs low <= high"):
        PerturbationRanges(damping=(0.2, 0.1))
