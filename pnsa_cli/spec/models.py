"""The design spec's sections: pydantic v2 models, SI units in every field, physical ranges.

Every numeric field is a `quantity` whose description ends with its unit (``[N/m]``), so the JSON
Schema an editor reads, the error messages and the sweep tables all know it.
"""

from __future__ import annotations

import math
import warnings
from typing import Annotated, Literal

from pydantic import Field, model_validator

from pnsa_cli import tolerances as tol
from pnsa_cli.papers import schmit2012
from pnsa_cli.spec.actuator_sections import Actuator, Analytic, Calibration, Dynamics, Mechanism, ShaftBore
from pnsa_cli.spec.base import Section, count, quantity
from pnsa_cli.spec.task_section import NamedTask, Task


class JointFriction(Section):
    """Joint friction at the gearbox output, which the drive must overcome: Coulomb and viscous."""

    coulomb: float = quantity("Nm", "Coulomb friction torque at the joint (N for a prismatic joint)", 0.0, ge=0, le=1e4)
    viscous: float = quantity("N m s/rad", "Viscous friction at the joint (N s/m for a prismatic joint)", 0.0, ge=0, le=1e4)


class DriveSpec(Section):
    """One joint's electric drive: a DC motor behind a gearbox (pnsa_cli/robot/drivetrain.py)."""

    ratio: float = quantity("1", "Gear ratio n: motor rad per joint rad (rad/m for a prismatic joint)", gt=0, le=1e5)
    torque_constant: float = quantity("Nm/A", "Motor torque constant k_t (= back-EMF constant, V s/rad)", gt=0, le=100)
    resistance: float = quantity("Ohm", "Winding resistance R (terminal, at the operating temperature)", ge=0, le=1e4)
    rotor_inertia: float = quantity("kg m^2", "Rotor inertia J_m at the motor shaft (n^2 J_m at the joint)", 0.0, ge=0, le=10)
    friction: JointFriction = Field(default_factory=JointFriction, description="Joint friction the drive overcomes")
    efficiency: float = quantity("1", "Gearbox efficiency (its losses oppose the power flow)", 1.0, gt=0, le=1)
    regenerative: bool = Field(True, description="The supply takes power back while the joint brakes the motor")
    continuous_torque: float | None = quantity("Nm", "The motor's rated continuous torque at its shaft (data sheet)", None, gt=0, le=1e4)


class RobotModel(Section):
    """The robot, from a URDF file (Schmit & Okada 2012, Fig. 2 for the paper's arm)."""

    urdf: str = Field(description="URDF file, relative to the spec file's folder", min_length=1, max_length=4096)
    urdf_xml: str | None = Field(
        None, description="Contents of the URDF, filled in when the spec is loaded (part of the cache key)", max_length=5_000_000
    )
    end_effector: str = Field("end_effector", description="Name of the end-effector frame in the URDF", min_length=1, max_length=200)
    springs: Literal["all"] | list[Annotated[str, Field(min_length=1, max_length=200)]] = Field(
        "all", description="The joints (URDF names) that carry a parallel spring; the others have none (w = 0)", max_length=100
    )
    effort_limit: Literal["urdf"] | list[float] | dict[str, float] = Field(
        "urdf",
        description="Largest actuator effort per joint [N m, or N for a prismatic joint]: the URDF's <limit effort>, one "
        "value per joint in URDF order, or joint name -> value (the others keep the URDF's)",
    )
    velocity_limit: Literal["urdf", "none"] | list[float] | dict[str, float] = Field(
        "urdf",
        description="Joint speed bound of the optimised trajectories, (3) [rad/s, or m/s for a prismatic joint]: the "
        "URDF's <limit velocity>, none, one value per joint in URDF order, or joint name -> value",
    )
    transmission: list[float] | dict[str, float] | None = Field(
        None,
        description="Reduction ratio motor/joint per joint [1] (motor angle = ratio x joint angle; torques at the motor "
        "are the joint's divided by it): one per joint, or joint name -> ratio; default 1",
    )
    ik: Literal["auto", "closed_form", "numeric"] = Field(
        "auto",
        description="Inverse kinematics of Cartesian waypoints: the yaw-pitch-pitch closed form where the arm fits it "
        "(auto), or the numeric damped least squares on Pinocchio for any serial chain",
    )
    drives: dict[str, DriveSpec] | None = Field(
        None,
        description="Each joint's drive, by URDF joint name, or one entry `all` for every joint (named joints override it): "
        "the energy in J per cycle, currents and the motor rating of every design, and codesign.objective: joule",
        max_length=101,
    )

    @model_validator(mode="after")
    def _positive(self) -> RobotModel:
        what = {"effort_limit": "an effort in (0, 1e6] N m (or N)", "velocity_limit": "a speed in (0, 1e6] rad/s (or m/s)",
                "transmission": "a ratio in (0, 1e6]"}  # fmt: skip
        for field, want in what.items():
            value = getattr(self, field)
            items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
            for k, v in items:
                if not (math.isfinite(v) and 0 < v <= 1e6):
                    raise ValueError(f"{field}.{k}: must be {want} (got {v:g})")
        return self

    @model_validator(mode="after")
    def _well_formed(self) -> RobotModel:
        if self.urdf_xml is not None:
            import xml.etree.ElementTree as ET

            try:
                root = ET.fromstring(self.urdf_xml)
            except ET.ParseError as exc:
                raise ValueError(f"urdf: not well-formed XML ({exc})") from None
            if root.tag != "robot":
                raise ValueError(f"urdf: the root element is <{root.tag}>, a URDF needs <robot>")
        return self


class StiffnessConstraint(Section):
    """Lower bounds on one spring's stiffness -dw/dq at the joint angles of some waypoints (Fig. 7)."""

    joint: int = count("Joint number, 1-based (u1, u2, u3 of Table 2)", ge=1, le=100)
    k_min: float = quantity("Nm/rad", "Smallest stiffness allowed at each point (Fig. 7: 0.05)", ge=-1e6, le=1e6)
    at_waypoints: list[str] = Field(description="Waypoint names whose joint angle gets the bound", min_length=1, max_length=100)
    co_optimise: bool = Field(
        False,
        description="Also re-optimise the trajectory with the constrained spring (beyond Fig. 7, which keeps the unconstrained optimum's trajectory)",
    )


class Codesign(Section):
    """Spring-trajectory co-design (Schmit & Okada 2012, Sections 3-5)."""

    time_intervals: int = count("N_t: trajectory Hermite intervals over the period (window edges must be node times)", tol.TRAJ_DEFAULT_NT, ge=2, le=2000)
    gauss_points: int = count("Gauss-Legendre points per interval for the cost integrals", tol.TRAJ_GAUSS_POINTS, ge=2, le=16)
    spring_intervals: int = count("N: Hermite intervals of each spring over its range", tol.TRAJ_DEFAULT_SPRING_N, ge=1, le=200)
    lambda_nonlinear: float = quantity(
        "s rad^4", "Curvature penalty weight lambda_i of the nonlinear springs (Fig. 5: 0.2)", schmit2012.LAMBDA_NONLINEAR.value, ge=0,
        le=1e12,
    )
    spring_range: Literal["joint_limits"] | list[list[float]] = Field(
        "joint_limits", description="Range [q_min, q_max] of each spring [rad]: the URDF joint limits, or one pair per joint"
    )
    max_iterations: int = count("SQP iteration cap of each outer optimisation", tol.TRAJ_SQP_MAXITER, ge=1, le=100_000)
    tolerance: float = quantity("1", "SQP function tolerance", tol.TRAJ_SQP_FTOL, gt=0, le=1)
    lambda_sweep: list[Annotated[float, Field(ge=0, le=1e12)]] = Field(
        default_factory=lambda: list(schmit2012.FIG6_LAMBDAS),
        description="Fig. 6: lambda values for the first sweep joint [s rad^4]",
        max_length=50,
    )
    sweep_joint: int = count("Joint of the lambda sweep and of Fig. 5(a), 1-based", 1, ge=1, le=100)
    stiffness_constraint: StiffnessConstraint | None = Field(None, description="Fig. 7: stiffness lower bounds")
    compare_with_table2: bool = Field(False, description="Add Schmit 2012 Table 2 rows to the reproduction (only for the paper's task)")
    objective: Literal["effort", "joule"] = Field(
        "effort",
        description="What the co-design minimises: effort, Schmit & Okada's C (11) = 1/2 int |u|^2 dt; joule, the drives' copper "
        "loss per cycle sum_i R_i/(k_t,i n_i)^2 int u_i^2 dt with the rotors' reflected inertia n^2 J_m in the dynamics "
        "(needs robot.drives; each joint's spring problem is (60) weighted, so its closed form holds)",
    )

    @model_validator(mode="after")
    def _ranges(self) -> Codesign:
        if isinstance(self.spring_range, list):
            for i, pair in enumerate(self.spring_range):
                if len(pair) != 2 or not all(math.isfinite(v) for v in pair) or not pair[0] < pair[1]:
                    raise ValueError(f"spring_range.{i}: needs [q_min, q_max] with q_min < q_max (got {pair})")
        return self


class SpoolJoint(Section):
    """Cable-spool realisation of one joint's spring (Schmit & Okada 2012, Sec. 6)."""

    reduction_ratio: float = quantity(
        "1", "Spool angle per joint coordinate n (phi = n q): per radian of a revolute joint, or in rad/m per metre of a "
        "prismatic joint", 1.0, gt=0, le=1000,
    )
    anchor_distance: float = quantity("m", "Distance from the spool axis to the linear spring's anchor", 0.15, gt=0, le=10)
    max_radius: float = quantity(
        "m",
        "Largest spool radius: the linear spring is chosen so that the variable-torque spool reaches it (sized: variable), "
        "or so that neither spool exceeds it (sized: pair); the verdict checks both spools against it (paper: 19 to 93 mm)",
        0.05,
        gt=0,
        le=5,
    )
    sized: Literal["variable", "pair"] = Field(
        "variable",
        description="Which spools max_radius sizes: the variable-torque spool only (the constant-torque counter spool may "
        "come out larger, and the verdict then fails), or both spools of the pair",
    )
    pre_extension: float = quantity("m", "Pre-extension of the linear spring at the spool's first angle", 0.2, gt=0, le=10)
    shift_margin: float = quantity(
        "1",
        "Counter-spool torque c = max(w, 0) + margin * max|w|: a larger margin keeps the variable spool's torque away "
        "from zero, which keeps its outline convex",
        2.0,
        gt=0,
        le=100,
    )

    @model_validator(mode="after")
    def _inside_anchor(self) -> SpoolJoint:
        if not self.max_radius < self.anchor_distance:
            raise ValueError(f"max_radius ({self.max_radius:g} m) must be smaller than anchor_distance ({self.anchor_distance:g} m)")
        return self


class Cable(Section):
    """The cable that wraps each spool and pulls its linear spring (Schmit & Okada 2012, Sec. 6)."""

    diameter: float = quantity("m", "Cable diameter: the groove is sized from it and its bottom is the pitch curve offset by half of it",
                               gt=0, le=0.05)  # fmt: skip
    bend_radius: float | None = quantity(
        "m", "Smallest radius the cable may bend to (its data sheet); the cable_bend_radius check uses limits.cable_bend_radius, "
        "else this", None, gt=0, le=1.0,
    )  # fmt: skip
    friction: float = quantity(
        "1", "Friction coefficient of the cable where it turns over the guide at the spring's anchor: about 0.1-0.2 for a steel "
        "cable over a polished eyelet, 0.001-0.005 for a guide pulley on ball bearings (Johnston et al. 2024 find it significant "
        "on non-circular cams)", ge=0, le=1,
    )  # fmt: skip


class SpoolPartSpec(Section):
    """The part cut or printed around each synthesised spool: groove, flanges, keyed bore and cable anchor."""

    bore: ShaftBore = Field(description="The shaft bore (every spool of the run; a pair shares one shaft)")
    groove_width: float | None = quantity("m", "Axial groove width (default 1.25 cable diameters)", None, gt=0, le=0.1)
    flange_height: float | None = quantity("m", "Flange height above the groove bottom (default 2 cable diameters)", None, gt=0, le=0.1)
    flange_thickness: float | None = quantity("m", "Axial thickness of each flange (default 1.5 cable diameters)", None, gt=0, le=0.1)
    mesh_tolerance: float = quantity("m", "Largest distance of the STL's triangles from the exact surface", 1e-5, gt=0, le=1e-3)


class Spool(Section):
    """Noncircular cable spools that realise the co-designed springs (Schmit & Okada 2012, Sec. 6)."""

    design: Literal["nonlinear", "linear"] = Field("nonlinear", description="Which co-designed spring to realise")
    trajectory: Literal["optimal", "initial", "given"] = Field(
        "optimal", description="On which trajectory the spring was designed (optimal: the co-designed one; a recorded task's is given)"
    )
    range: Literal["trajectory", "spring"] = Field(
        "trajectory", description="Joint range to realise: the range the trajectory visits (plus margin) or the whole spring range"
    )
    range_margin: float = quantity("rad", "Margin added on both sides of the visited range", 0.05, ge=0, le=1)
    points: int = count("Joint-angle samples of the target torque profile", 181, ge=11, le=20_001)
    outline_points: int = count("Points of each spool outline", 721, ge=31, le=100_001)
    check_points: int = count("Joint angles of the forward check (between the samples)", 1001, ge=11, le=100_001)
    joints: list[SpoolJoint] = Field(description="One entry per sprung joint (robot.springs), in joint order", min_length=1, max_length=100)
    cable: Cable | None = Field(
        None, description="The cable: with it the stage also checks the wrap, the outline, the bend radius and the cable friction "
        "at the anchor's guide (a machinist's checks)",
    )  # fmt: skip
    part: SpoolPartSpec | None = Field(
        None, description="The part around each spool (needs cable): STEP and STL solids of each spool and pair, the wall "
        "thickness check against limits.min_wall, and a rendered preview",
    )  # fmt: skip

    @model_validator(mode="after")
    def _part_needs_cable(self) -> Spool:
        if self.part is not None and self.cable is None:
            raise ValueError("part: needs spool.cable (the groove, anchor and checks are sized from the cable's diameter)")
        return self


class EmulationTransmission(Section):
    """How the PNSA drives the joint: q = ratio (q_j - joint_offset), tau_j = preload + ratio f_a (issue 15)."""

    ratio: float = quantity("1", "PNSA output angle per joint angle n_t (a joint torque is n_t times the PNSA's)", ge=-100, le=100)
    joint_offset: float | Literal["auto"] = Field(
        0.0, description="Joint angle q_j0 [rad] at which the PNSA sits at its origin q = 0; auto: where the spring's "
        "torque equals the preload on the task (where the PNSA's torque vanishes for every slider position, C.6) [rad]",
        json_schema_extra={"unit": "rad"},
    )  # fmt: skip
    preload: float = quantity("Nm", "Constant parallel torque at the joint beside the PNSA (0: the PNSA alone)", 0.0, ge=-1e4, le=1e4)

    @model_validator(mode="after")
    def _nonzero(self) -> EmulationTransmission:
        if self.ratio == 0:
            raise ValueError("ratio: must be nonzero (got 0)")
        if self.joint_offset != "auto" and not -10 <= self.joint_offset <= 10:
            raise ValueError(f"joint_offset: must lie in [-10, 10] rad or be auto (got {self.joint_offset})")
        return self


class JointMotor(Section):
    """The joint motor's electrical model of the comparison's energy: max(u qd, 0) / efficiency + R u^2 / k_t^2."""

    efficiency: float = quantity("1", "Efficiency of the joint drive's positive mechanical work", 0.7, gt=0, le=1)
    resistance: float = quantity("Ohm", "Winding resistance", 1.0, ge=0, le=1e4)
    torque_constant: float = quantity("Nm/A", "Torque constant referred to the joint (through the gear)", 3.0, gt=0, le=1e4)


class Emulation(Section):
    """PNSA as a programmable nonlinear spring (issue 15): a slider schedule that delivers a co-designed spring.

    Needs an actuator (Braun 2018) and a robot task (Schmit & Okada 2012) in one spec.
    """

    joint: str = Field(description="The sprung joint (URDF name) whose parallel spring the PNSA replaces", min_length=1, max_length=200)
    design: Literal["nonlinear", "linear"] = Field("nonlinear", description="Which co-designed spring to deliver")
    trajectory: Literal["optimal", "initial", "given"] = Field(
        "optimal", description="On which trajectory (its time law is the task's; optimal: the co-designed one; a recorded task's is given)"
    )
    transmission: EmulationTransmission = Field(description="From the joint to the PNSA")
    slider_range: list[Annotated[float, Field(ge=0, le=0.95)]] | None = Field(
        None, description="[q_m_min, q_m_max] the slider may use [1]; default [0, mechanism.q_m_max]", min_length=2, max_length=2
    )
    slider_efficiency: float | None = quantity(
        "1", "Slider drive-train efficiency of positive work (default: dynamics.efficiency, else C.8's 0.9 x 0.9)", None, gt=0, le=1
    )
    hold_loss: float = quantity("W/N^2", "Slider drive's holding loss c_h F_m^2 (0: C.8's efficiency-only model)", 0.0, ge=0, le=1e3)
    joint_motor: JointMotor = Field(default_factory=JointMotor, description="Joint motor model (illustrative defaults)")
    tolerance: float = quantity("Nm", "Largest joint-torque miss of the emulated spring the verdict accepts", 0.01, gt=0, le=1e3)
    slider_energy_weight: float = quantity(
        "N m s", "Weight mu of the slider's electrical energy beside the actuator effort (11) in the programmable law "
        "(k_t^2 / (2 R) counts a joule of slider energy like a joule of joint copper loss)", 0.0, ge=0, le=1e9,
    )  # fmt: skip
    schedule_points: int = count("Initial nodes of the schedule table q_m(q_j) (refined where needed)", 33, ge=5, le=2001)
    program_intervals: int = count("Periodic Hermite intervals of the programmable law q_m(t) over the period", 40, ge=2, le=1000)
    co_optimise: bool = Field(
        False, description="Also optimise the robot's trajectory with the slider law (the co-design's grid, windows, ranges "
        "and speed limits; the other joints' springs refitted on the new trajectory): one more comparison row",
    )  # fmt: skip
    co_optimise_iterations: int = count("Iteration cap of that co-optimisation (SLSQP over the trajectory and the law)", 300, ge=1, le=100000)
    map_q_points: int = count("Deflection points of the exact torque map the emulation builds over its range", 97, ge=11, le=2001)
    map_q_m_points: int = count("Slider positions of that map", 10, ge=4, le=201)

    @model_validator(mode="after")
    def _slider_range(self) -> Emulation:
        if self.slider_range is not None and not self.slider_range[0] < self.slider_range[1]:
            raise ValueError(f"slider_range: needs q_m_min < q_m_max (got {self.slider_range})")
        return self


class Perturbations(Section):
    """How far a built robot may differ from its design: the Monte Carlo ranges of the validate stage."""

    samples: int = count("Monte Carlo samples besides the nominal one", 8, ge=0, le=1000)
    seed: int = count("Seed of the draws (the same seed, the same samples)", 0, ge=0, le=2**31 - 1)
    link_mass: float | list[Annotated[float, Field(gt=-0.95, le=10)]] = Field(
        0.1, description="Relative change of every link's mass and inertia: x draws from [-x, +x], [low, high] from that range "
        "(a robot known to be heavier: [0.05, 0.15]) [1]", json_schema_extra={"unit": "1"},
    )  # fmt: skip
    spring: float | list[Annotated[float, Field(ge=-1, le=10)]] = Field(
        0.05, description="Relative change of every spring's torque curve (a spring constant off its nominal): x draws from "
        "[-x, +x], [low, high] from that range [1]", json_schema_extra={"unit": "1"},
    )  # fmt: skip

    def range_of(self, name: str) -> tuple[float, float]:
        """(low, high) of link_mass or spring: a number x stands for [-x, x]."""
        v = getattr(self, name)
        return (float(v[0]), float(v[1])) if isinstance(v, list) else (-float(v), float(v))
    damping: list[Annotated[float, Field(ge=0, le=1e4)]] = Field(
        default_factory=lambda: [0.0, 0.0], description="Range [low, high] of joint viscous damping [N m s/rad]", min_length=2, max_length=2
    )
    friction: list[Annotated[float, Field(ge=0, le=1e4)]] = Field(
        default_factory=lambda: [0.0, 0.0], description="Range [low, high] of joint Coulomb friction [Nm]", min_length=2, max_length=2
    )

    @model_validator(mode="after")
    def _ordered(self) -> Perturbations:
        for name, most in (("link_mass", 0.9), ("spring", 0.9)):
            v = getattr(self, name)
            if isinstance(v, list) and len(v) != 2:
                raise ValueError(f"{name}: needs one number x (for [-x, x]) or [low, high] (got {len(v)} values)")
            if not isinstance(v, list) and not 0 <= v <= most:
                raise ValueError(f"{name}: a symmetric range x must lie in [0, {most}] (got {v})")
        for name in ("link_mass", "spring", "damping", "friction"):
            lo, hi = self.range_of(name) if name in ("link_mass", "spring") else getattr(self, name)
            if not lo <= hi:
                raise ValueError(f"{name}: needs [low, high] with low <= high (got {[lo, hi]})")
        return self


class Validate(Section):
    """The co-designed robot in MuJoCo (issue 25): feedforward u plus a PD loop tracking the planned motion with the
    designed springs as passive joint torques, over several cycles, nominal and perturbed."""

    designs: list[Literal["none", "linear", "nonlinear"]] = Field(
        default_factory=lambda: ["none", "nonlinear"], description="Table 2 designs to simulate (none is the saving's reference)",
        min_length=1, max_length=3,
    )  # fmt: skip
    trajectory: Literal["optimal", "initial", "given"] = Field(
        "optimal", description="Each design on its optimal trajectory, or the initial one (a recorded task's: given)"
    )
    cycles: int = count("Periods simulated; the last is judged", 3, ge=1, le=100)
    time_step: float | None = quantity(
        "s", "Simulation and control step, shortened to divide the period (default: the period in about 2000 steps, a whole "
        "number per trajectory interval, so that no step straddles a node where u jumps)", None, gt=0, le=0.1,
    )  # fmt: skip
    bandwidth: float | None = quantity(
        "Hz", "PD loop bandwidth: kp_i = A_ii (2 pi f)^2 and kd_i = 2 zeta A_ii 2 pi f with A(q) the mass matrix (the rotors' "
        "n^2 J_m included) at the task's mean posture, unless kp and kd are given; default ten times the task's frequency, 10 / T, and at least 5 Hz",
        None, gt=0, le=1e3,
    )  # fmt: skip
    damping_ratio: float = quantity("1", "zeta of the PD loop", 1.0, gt=0, le=10)
    kp: list[float] | dict[str, float] | None = Field(None, description="PD stiffness per joint [N m/rad, N/m for a prismatic joint]")
    kd: list[float] | dict[str, float] | None = Field(None, description="PD damping per joint [N m s/rad, N s/m for a prismatic joint]")
    perturbations: Perturbations = Field(default_factory=Perturbations, description="Monte Carlo over how the built robot differs")

    @model_validator(mode="after")
    def _gains(self) -> Validate:
        if (self.kp is None) != (self.kd is None):
            raise ValueError("give both kp and kd, or neither (then bandwidth and damping_ratio set them)")
        for name in ("kp", "kd"):
            v = getattr(self, name)
            items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()
            for k, x in items:
                if not (math.isfinite(x) and 0 <= x <= 1e9):
                    raise ValueError(f"{name}.{k}: must be a gain in [0, 1e9] (got {x:g})")
        return self


class Limits(Section):
    """What the hardware can take: the bounds the verdict checks judge the design against.

    Every limit is optional; a check whose limit is not given is not run (the verdict says which
    checks ran). Joint efforts and speeds come from the robot (robot.effort_limit, codesign.velocity_limit)
    and spool sizes from spool.joints[].max_radius.
    """

    slider_force: float | None = quantity(
        "N", "Largest force the slider drive can hold or push (mechanism datasheet, knee tasks, emulation)", None, gt=0, le=1e6
    )
    drive_power: float | None = quantity(
        "W", "Largest electrical power of the slider drive (knee tasks, emulation)", None, gt=0, le=1e6
    )
    slider_speed: float | None = quantity(
        "m/s", "Largest slider speed L0 |dq_m/dt| the drive can follow (emulation)", None, gt=0, le=1e3
    )
    swing_flexion: float | None = quantity(
        "rad", "Smallest knee flexion the swing task must reach (Fig. 8: the paper reports up to 60 deg)", None, gt=0, le=math.pi
    )
    stance_deflection: float | None = quantity(
        "rad", "Largest knee deflection the stance task may show while the slider stiffens the joint", None, gt=0, le=math.pi
    )
    spool_torque_error: float = quantity(
        "1", "Largest forward-check torque error of a spool pair, relative to its peak torque: beyond it the spools do not "
        "realise the designed spring", 0.01, gt=0, le=1,
    )
    cable_bend_radius: float | None = quantity(
        "m", "Smallest bend radius of the spool cable: the spool outlines' radius of curvature must not be smaller "
        "(default: spool.cable.bend_radius)", None, gt=0, le=1.0
    )
    saving_retained: float = quantity(
        "1", "Share of the predicted saving of the nonlinear springs over no spring (C (11)) the median simulated sample must "
        "keep (validate stage)", 0.8, ge=0, le=1,
    )  # fmt: skip
    min_wall: float | None = quantity(
        "m", "Thinnest wall a spool part may have between its groove bottom, bore, keyway and anchor pocket (the process's, "
        "e.g. 1.0 mm for FDM printing, 0.5 mm machined aluminium)", None, gt=0, le=0.05,
    )  # fmt: skip


# The validate stage's section is named after the stage; pydantic's deprecated BaseModel.validate classmethod
# has that name too, and a field shadowing it only draws a warning (the instance attribute is the section).
warnings.filterwarnings("ignore", message='Field name "validate" in "Spec" shadows an attribute', category=UserWarning)


class Spec(Section):
    """A pnsa design: which stages to run and the sections they read."""

    name: str = Field(
        description="Short name of the design, used in run ids",
        min_length=1,
        max_length=64,
        pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
    )
    description: str = Field("", description="Free text shown in the report", max_length=10_000)
    stages: list[Annotated[str, Field(min_length=1, max_length=64)]] | None = Field(
        None,
        description="Stages to run (their dependencies are added); default: every stage whose section is present. "
        "The names are the registry's (pipeline/graph.py), checked when the spec is validated",
        max_length=100,
    )
    notes: dict[str, str] = Field(
        default_factory=dict,
        description="Choices the spec makes where the papers are silent: spec field path -> reason (shown in the report)",
    )
    actuator: Actuator | None = None
    calibration: Calibration | None = None
    analytic: Analytic | None = None
    mechanism: Mechanism | None = None
    dynamics: Dynamics | None = None
    robot: RobotModel | None = None
    task: Task | None = None
    tasks: list[NamedTask] | None = Field(
        None, description="Several tasks that one set of springs serves, each with a weight (instead of task; the tasks stage)",
        min_length=2, max_length=20,
    )
    codesign: Codesign | None = None
    spool: Spool | None = None
    emulation: Emulation | None = None
    validate: Validate | None = None
    limits: Limits = Field(default_factory=Limits, description="Hardware bounds the verdict checks use (all optional)")
