"""The design spec: pydantic v2 models per section, validated once, SI units in every field.

A spec is YAML on disk (`tracking.store.read_spec_file` reads it safely); `parse(data)` turns the
plain dict into a `Spec` or raises `SpecError` listing every problem at once, one per field path,
e.g. ``actuator.cam.k_c: must be > 0 N/m (got -5)``. `apply_overrides` handles ``--set a.b=value``.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator
from pydantic.fields import FieldInfo

from pnsa_cli.errors import SpecError

STAGE_NAMES = ("calibration", "analytic", "mechanism", "dynamics", "codesign", "spool")

# Names of the calibration targets (pnsa_cli.mechanisms.calibration.TARGETS; a test keeps them equal)
CALIBRATION_TARGETS = ("k_a_origin_qm_zero", "q_m0", "stiffness_log_slope", "q_eq_at_qm_zero", "lever_size")
CALIBRATION_PARAMETERS = {"a": "m", "e": "m", "L0": "m", "E": "Pa", "I": "m^4", "k_e": "N/m", "F_e0": "N", "R": "m", "r": "m", "k_c": "N/m"}


def quantity(unit: str, description: str, default: Any = ..., **constraints: Any) -> Any:
    """A numeric spec field whose description ends with its SI unit, e.g. ``[N/m]``."""
    return Field(default, description=f"{description} [{unit}]", json_schema_extra={"unit": unit}, **constraints)


def count(description: str, default: Any = ..., **constraints: Any) -> Any:
    """An integer spec field (a number of points, intervals, iterations): dimensionless, unit [1]."""
    return quantity("1", description, default, **constraints)


class Section(BaseModel):
    """Every spec section rejects unknown keys, non-finite numbers, and booleans where a number is due."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, frozen=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        # YAML reads yes/no/on/off/true as booleans, and pydantic would take them as 1.0 and 0.0.
        if isinstance(value, bool) and info.field_name is not None:
            annotation = cls.model_fields[info.field_name].annotation
            if annotation in (float, int):
                want = "an integer" if annotation is int else "a number"
                raise ValueError(f"must be {want}{_unit(cls.model_fields[info.field_name])} (got {value!r})")
        return value


class LeafSpring(Section):
    """The variable-length leaf spring of the positive-stiffness mechanism (Braun 2018, Fig. 5)."""

    L0: float = quantity("m", "Total (effective) length of the leaf spring, Fig. 5(b)", gt=0, le=2.0)
    E: float = quantity("Pa", "Young's modulus of the leaf material", gt=1e6, le=2e12)
    I: float = quantity("m^4", "Total area moment of inertia of the leaf stack", gt=0, le=1e-4)


class ExtensionSpring(Section):
    """The extension springs at the leaf's free end (Braun 2018, Fig. 5(a), green)."""

    k_e: float = quantity("N/m", "Stiffness of the extension springs", ge=0, le=1e7)
    F_e0: float = quantity("N", "Pretension force of the extension springs", ge=0, le=1e5)


class Cam(Section):
    """The eccentric circular cam and roller follower of the negative-stiffness mechanism (Fig. 6)."""

    R: float = quantity("m", "Cam radius", gt=0, le=1.0)
    r: float = quantity("m", "Cam follower (roller) radius", gt=0, le=1.0)
    k_c: float = quantity("N/m", "Stiffness of the compression spring", gt=0, le=1e8)


class Actuator(Section):
    """The prototype positive-negative stiffness actuator of Braun 2018, Section IV."""

    leaf: LeafSpring
    extension_spring: ExtensionSpring
    cam: Cam
    a: float = quantity("m", "Lever arm OA of the output link, Fig. 5(a) (not given in the paper)", gt=0, le=1.0)
    e: float = quantity("m", "Connector length AB, Fig. 5(a) (not given in the paper)", ge=0, le=1.0)


class MinimalModel(Section):
    """Coefficients of the minimal PNSA f_a = -(k_0 + k_1 q_m) q + k_3 q^3 (Braun 2018, Section III)."""

    k_0: float = quantity("Nm/rad", "Stiffness at q_m = 0 (negative for a PNSA)")
    k_1: float = quantity("Nm/rad", "Slider gain of the stiffness", gt=0)
    k_3: float = quantity("Nm/rad^3", "Cubic coefficient (negative: softening)")


class Analytic(Section):
    """Settings of the analytic (small-deflection) PNSA stage (Braun 2018, Sections III-IV)."""

    q_m_points: int = count("Slider positions in the stiffness table over [0, q_m_max]", 101, ge=3, le=100_001)
    q_m_max: float = quantity("1", "Largest slider position tabulated (the stiffness diverges at 1)", 0.95, gt=0, lt=1)
    q_max: float = quantity("rad", "Half-range of output deflection in the torque curves", 0.5, gt=0, le=math.pi / 2)
    q_points: int = count("Deflection points per torque curve", 121, ge=3, le=100_001)
    q_m_curves: list[Annotated[float, Field(ge=0, lt=1)]] = Field(
        default_factory=lambda: [0.0, 0.2, 0.4, 0.6, 0.8],
        description="Slider positions of the torque-deflection family [1]",
        min_length=1,
        max_length=50,
    )
    minimal: MinimalModel | None = Field(
        None,
        description="Minimal-model coefficients; when omitted they are derived from the prototype's analytic "
        "model at its bifurcation point (normal form: k_1 = dk_a/dq_m, k_0 = -k_1 q_m0, k_3 = k_I3 + k_II3)",
    )


class Unknown(Section):
    """A parameter of the actuator the paper does not give, to be calibrated within bounds."""

    name: Literal[tuple(CALIBRATION_PARAMETERS)] = Field(description="Actuator parameter (a = OA, e = AB, ...)")  # type: ignore[valid-type]
    lower: float = quantity("SI unit of the parameter", "Lower bound")
    upper: float = quantity("SI unit of the parameter", "Upper bound")
    initial: float = quantity("SI unit of the parameter", "Starting value of the least-squares fit")

    @model_validator(mode="after")
    def _ordered(self) -> Unknown:
        if not self.lower < self.upper:
            raise ValueError(f"lower ({self.lower:g}) must be < upper ({self.upper:g})")
        if not self.lower <= self.initial <= self.upper:
            raise ValueError(f"initial ({self.initial:g}) must lie within [lower, upper]")
        return self


class CalibrationTarget(Section):
    """A number the paper reports about the prototype, which the calibrated design should reproduce."""

    name: Literal[CALIBRATION_TARGETS] = Field(  # type: ignore[valid-type]
        description="k_a_origin_qm_zero [Nm/rad] (C.5), q_m0 [1] (Sec. V-B), stiffness_log_slope [1] (Sec. V-A, "
        "(1 - q_m)^-3 means -3), q_eq_at_qm_zero [rad] (Fig. 8 flexion), lever_size [m] (a + e, compactness)"
    )
    wanted: float = quantity("unit of the target", "Value the design should reach")
    weight: float = quantity("1", "Weight of the relative residual in the least squares", 1.0, ge=0, le=1e6)
    source: str = Field("", description="Where the paper reports it, shown in the report", max_length=200)


class Calibration(Section):
    """Least-squares calibration of actuator parameters the paper leaves out (Braun 2018: a and e)."""

    model: Literal["analytic", "exact"] = Field("exact", description="Model the targets are evaluated with")
    unknowns: list[Unknown] = Field(description="Parameters to fit", min_length=1, max_length=10)
    targets: list[CalibrationTarget] = Field(description="Reported numbers to reproduce", min_length=1, max_length=20)
    tolerance: float = quantity("1", "Relative tolerance for a target to count as met", 0.1, gt=0, le=1)
    plausible_length: float | None = quantity(
        "m", "Largest plausible value of a length unknown (default 2 L0): beyond it the fit is flagged implausible", None, gt=0, le=10
    )

    @model_validator(mode="after")
    def _distinct(self) -> Calibration:
        names = [u.name for u in self.unknowns]
        if len(set(names)) != len(names):
            raise ValueError("each parameter may be listed once")
        return self


class Mechanism(Section):
    """Exact large-deflection models of the PNSA's two mechanisms (Braun 2018, Sec. IV-A, IV-B)."""

    q_max: float = quantity("rad", "Half-range of output deflection of the torque family", 1.0, gt=0, le=1.5)
    q_points: int = count("Deflection points of the torque family", 121, ge=11, le=2001)
    q_m_max: float = quantity("1", "Largest slider position modelled (no active leaf is left at 1)", 0.9, gt=0, le=0.95)
    q_m_points: int = count("Slider positions of the torque family over [0, q_m_max]", 11, ge=2, le=201)
    stiffness_points: int = count("Slider positions of the exact stiffness-at-origin table", 91, ge=3, le=2001)
    sweep_points: int = count("Slider steps of the quasi-static down/up sweep", 37, ge=3, le=2001)
    unilateral: bool = Field(True, description="Joint stop at q = 0 (q >= 0, Section III)")
    imperfection_torque: float = quantity("Nm", "Small constant torque that breaks the symmetry (Section III)", 0.0, ge=-10, le=10)
    fe_reading: Literal["pull_in", "printed"] = Field(
        "pull_in",
        description="Extension-spring elongation: 'pull_in' (leaf length drawn through the slider, conservative) or "
        "'printed' (F_e of (21) as printed); see docs/paper-notes.md",
    )
    datasheet_settings: list[Annotated[float, Field(ge=0, le=0.95)]] = Field(
        default_factory=lambda: [0.0, 0.3, 0.6, 0.9],
        description="Slider positions of the datasheet curves [1]",
        min_length=1,
        max_length=20,
    )


class Step(Section):
    """Step responses of the minimal VSA and SEA to a desired equilibrium and stiffness, (9) and (14)."""

    alpha: float = quantity("1/s", "Closed-loop motor bandwidth alpha of (2)", 10.0, gt=0, le=1e4)
    beta: float = quantity("1/s", "Output damping beta of (1)", 2.0, gt=0, le=1e4)
    k_0: float = quantity("1/s^2", "Spring stiffness k_0 per unit output inertia", 10.0, gt=0, le=1e8)
    k_1: float = quantity("1/s^2", "VSA stiffness gain k_1 of (7)", 10.0, gt=0, le=1e8)
    q_d: float = quantity("rad", "Desired equilibrium q_d*", 0.3, ge=-3.2, le=3.2)
    k_d: float = quantity("1/s^2", "Desired stiffness k_d*", 15.0, gt=0, le=1e8)
    t_end: float = quantity("s", "Duration of the responses", 3.0, gt=0, le=1e4)
    q_m_start: float = quantity("1", "PNSA slider position before its step", 0.8, ge=0, le=0.95)
    q_m_end: float = quantity("1", "PNSA slider position after its step (through q_m0)", 0.0, ge=0, le=0.95)


class SeaGrid(Section):
    """Grid over which the computed SEA stability limits are compared with (15) and (16)."""

    alpha: list[Annotated[float, Field(gt=0, le=1e4)]] = Field(
        default_factory=lambda: [2.0, 5.0, 20.0, 50.0], description="[1/s]", min_length=1, max_length=50
    )
    beta: list[Annotated[float, Field(gt=0, le=1e4)]] = Field(
        default_factory=lambda: [0.5, 2.0, 10.0], description="[1/s]", min_length=1, max_length=50
    )
    k_0: list[Annotated[float, Field(gt=0, le=1e8)]] = Field(
        default_factory=lambda: [1.0, 10.0, 100.0], description="[1/s^2]", min_length=1, max_length=50
    )


class SliderMotion(Section):
    """Slider position over time: hold levels[i] for holds[i] s, then a smooth ramp of ramps[i] s."""

    levels: list[Annotated[float, Field(ge=0, le=0.95)]] = Field(description="Slider positions [1]", min_length=1, max_length=20)
    holds: list[Annotated[float, Field(ge=0, le=1e4)]] = Field(description="Hold time at each level [s]", min_length=1, max_length=20)
    ramps: list[Annotated[float, Field(gt=0, le=1e4)]] = Field(description="Duration of each transition [s]", max_length=19)

    @model_validator(mode="after")
    def _lengths(self) -> SliderMotion:
        if len(self.holds) != len(self.levels) or len(self.ramps) != len(self.levels) - 1:
            raise ValueError("needs one hold per level and one ramp per transition (len(ramps) = len(levels) - 1)")
        return self


class Stance(Section):
    """Stabilisation (stance) task of Sec. V-A: inverted-pendulum load and an extra constant moment."""

    mass: float = quantity("kg", "Load mass on top of the joint (not given in the paper)", 0.3, gt=0, le=1e3)
    com_distance: float = quantity("m", "Distance of the load's centre of mass from the joint", 0.1, gt=0, le=10)
    extra_moment: float = quantity("Nm", "Constant moment of the extra weight on the pulley", 0.05, ge=-1e3, le=1e3)
    damping: float = quantity("N m s/rad", "Joint damping", 0.5, ge=0, le=1e4)
    slider: SliderMotion = Field(
        default_factory=lambda: SliderMotion(levels=[0.58, 0.78, 0.58], holds=[1.0, 2.0, 2.0], ramps=[2.0, 2.0]),
        description="Slider motion 0.58 -> 0.78 -> 0.58 (Sec. V-A)",
    )


class Swing(Section):
    """Swing task of Sec. V-B: the shank hinged at the knee, the thigh held forward by the hip."""

    mass: float = quantity("kg", "Shank and foot mass (not given in the paper)", 0.3, gt=0, le=1e3)
    com_distance: float = quantity("m", "Distance of the shank's centre of mass below the knee", 0.15, gt=0, le=10)
    thigh_angle: float = quantity("rad", "Thigh angle forward of vertical, set by the hip spring", 0.3, ge=-1.6, le=1.6)
    damping: float = quantity("N m s/rad", "Joint damping", 0.1, ge=0, le=1e4)
    slider: SliderMotion = Field(
        default_factory=lambda: SliderMotion(levels=[0.78, 0.0, 0.9], holds=[0.3, 0.4, 0.5], ramps=[0.6, 0.8]),
        description="Slider motion 0.78 -> 0 -> high (Sec. V-B; the paper's 1 is capped by mechanism.q_m_max)",
    )


class Dynamics(Section):
    """Actuator dynamics (Braun 2018, Secs. II, III, V): steps, SEA stability, knee tasks on the exact PNSA."""

    efficiency: float = quantity("1", "Drive-train efficiency, motor to slider (C.8: 0.9 x 0.9)", 0.81, gt=0, le=1)
    samples: int = count("Output samples per simulated time series", 801, ge=11, le=100_001)
    stop_restitution: float = quantity(
        "1",
        "Restitution of the knee's stop at q = 0 (used when mechanism.unilateral): rebound speed / impact speed, 0 = plastic; "
        "at most 0.9, beyond which a bounce sequence takes thousands of impacts to settle",
        0.0,
        ge=0,
        le=0.9,
    )
    step: Step = Field(default_factory=Step, description="Step responses (9), (14)")
    sea_grid: SeaGrid = Field(default_factory=SeaGrid, description="SEA stability comparison grid")
    stance: Stance = Field(default_factory=Stance, description="Stance task (Fig. 7 analogue)")
    swing: Swing = Field(default_factory=Swing, description="Swing task (Fig. 8 analogue)")


class RobotModel(Section):
    """The robot, from a URDF file (Schmit & Okada 2012, Fig. 2 for the paper's arm)."""

    urdf: str = Field(description="URDF file, relative to the spec file's folder", min_length=1, max_length=4096)
    urdf_xml: str | None = Field(
        None, description="Contents of the URDF, filled in when the spec is loaded (part of the cache key)", max_length=5_000_000
    )
    end_effector: str = Field("end_effector", description="Name of the end-effector frame in the URDF", min_length=1, max_length=200)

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


class Waypoint(Section):
    """A Cartesian position where the end effector must stop during a time window (Table 1, (7)-(10))."""

    name: str = Field(description="Label, e.g. p1", min_length=1, max_length=64)
    t: list[Annotated[float, Field(ge=0, le=1e6)]] = Field(
        description="Stop window [t1, t2], t1 = t2 for a single instant [s]", min_length=2, max_length=2
    )
    position: list[Annotated[float, Field(ge=-1e3, le=1e3)]] = Field(
        description="End-effector position (x, y, z) [m]", min_length=3, max_length=3
    )

    @model_validator(mode="after")
    def _ordered(self) -> Waypoint:
        if self.t[1] < self.t[0]:
            raise ValueError(f"t: window end {self.t[1]:g} s is before its start {self.t[0]:g} s")
        return self


class Task(Section):
    """The repetitive task: a period, stop windows at waypoints, boundary conditions (2)."""

    period: float = quantity("s", "Period T of the motion", gt=0, le=1e5)
    waypoints: list[Waypoint] = Field(description="Stop windows in time order", min_length=1, max_length=100)
    elbow: Literal["up", "down"] = Field("up", description="Inverse-kinematics branch for the waypoints")
    periodic: bool = Field(True, description="q(0) = q(T), qd(0) = qd(T) (boundary conditions (2))")

    @model_validator(mode="after")
    def _windows(self) -> Task:
        previous = None
        for i, w in enumerate(self.waypoints):
            if w.t[1] > self.period + 1e-9:
                raise ValueError(f"waypoints.{i}.t: window ends at {w.t[1]:g} s, after the period {self.period:g} s")
            if previous is not None and w.t[0] < previous[1]:
                raise ValueError(f"waypoints.{i}.t: window starts at {w.t[0]:g} s, before the previous one ends ({previous[1]:g} s)")
            previous = w.t
        if self.waypoints[0].t[0] != 0.0 or abs(self.waypoints[-1].t[1] - self.period) > 1e-9:
            raise ValueError(
                "waypoints: the first window must start at 0 s and the last must end at the period "
                f"({self.period:g} s); the motion is defined between windows only (Table 1 repeats p1 at t = T)"
            )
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

    time_intervals: int = count("N_t: trajectory Hermite intervals over the period (window edges must be node times)", 40, ge=2, le=2000)
    gauss_points: int = count("Gauss-Legendre points per interval for the cost integrals", 4, ge=2, le=16)
    spring_intervals: int = count("N: Hermite intervals of each spring over its range", 6, ge=1, le=200)
    lambda_nonlinear: float = quantity(
        "s rad^4", "Curvature penalty weight lambda_i of the nonlinear springs (Fig. 5: 0.2)", 0.2, ge=0, le=1e12
    )
    spring_range: Literal["joint_limits"] | list[list[float]] = Field(
        "joint_limits", description="Range [q_min, q_max] of each spring [rad]: the URDF joint limits, or one pair per joint"
    )
    velocity_limit: Literal["urdf", "none"] | list[float] = Field(
        "urdf",
        description="Joint speed bound of the optimised trajectories, (3) [rad/s]: the URDF's <limit velocity>, "
        "none, or one value per joint",
    )
    max_iterations: int = count("SQP iteration cap of each outer optimisation", 300, ge=1, le=100_000)
    tolerance: float = quantity("1", "SQP function tolerance", 1e-10, gt=0, le=1)
    lambda_sweep: list[Annotated[float, Field(ge=0, le=1e12)]] = Field(
        default_factory=lambda: [0.02, 0.2, 2.0, 20.0, 200.0],
        description="Fig. 6: lambda values for the first sweep joint [s rad^4]",
        max_length=50,
    )
    sweep_joint: int = count("Joint of the lambda sweep and of Fig. 5(a), 1-based", 1, ge=1, le=100)
    stiffness_constraint: StiffnessConstraint | None = Field(None, description="Fig. 7: stiffness lower bounds")
    compare_with_table2: bool = Field(False, description="Add Schmit 2012 Table 2 rows to the reproduction (only for the paper's task)")

    @model_validator(mode="after")
    def _ranges(self) -> Codesign:
        if isinstance(self.spring_range, list):
            for i, pair in enumerate(self.spring_range):
                if len(pair) != 2 or not all(math.isfinite(v) for v in pair) or not pair[0] < pair[1]:
                    raise ValueError(f"spring_range.{i}: needs [q_min, q_max] with q_min < q_max (got {pair})")
        if isinstance(self.velocity_limit, list):
            for i, v in enumerate(self.velocity_limit):
                if not (math.isfinite(v) and 0 < v <= 1e6):
                    raise ValueError(f"velocity_limit.{i}: must be a speed in (0, 1e6] rad/s (got {v:g})")
        return self


class SpoolJoint(Section):
    """Cable-spool realisation of one joint's spring (Schmit & Okada 2012, Sec. 6)."""

    reduction_ratio: float = quantity("1", "Spool angle per joint angle n (phi = n q)", 1.0, gt=0, le=100)
    anchor_distance: float = quantity("m", "Distance from the spool axis to the linear spring's anchor", 0.15, gt=0, le=10)
    max_radius: float = quantity("m", "Target largest spool radius; sets the spring stiffness (paper: 19 to 93 mm)", 0.05, gt=0, le=5)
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


class Spool(Section):
    """Noncircular cable spools that realise the co-designed springs (Schmit & Okada 2012, Sec. 6)."""

    design: Literal["nonlinear", "linear"] = Field("nonlinear", description="Which co-designed spring to realise")
    trajectory: Literal["optimal", "initial"] = Field("optimal", description="On which trajectory the spring was designed")
    range: Literal["trajectory", "spring"] = Field(
        "trajectory", description="Joint range to realise: the range the trajectory visits (plus margin) or the whole spring range"
    )
    range_margin: float = quantity("rad", "Margin added on both sides of the visited range", 0.05, ge=0, le=1)
    points: int = count("Joint-angle samples of the target torque profile", 181, ge=11, le=20_001)
    outline_points: int = count("Points of each spool outline", 721, ge=31, le=100_001)
    check_points: int = count("Joint angles of the forward check (between the samples)", 1001, ge=11, le=100_001)
    joints: list[SpoolJoint] = Field(description="One entry per joint, in joint order", min_length=1, max_length=100)


class Spec(Section):
    """A pnsa design: which stages to run and the sections they read."""

    name: str = Field(
        description="Short name of the design, used in run ids",
        min_length=1,
        max_length=64,
        pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
    )
    description: str = Field("", description="Free text shown in the report", max_length=10_000)
    stages: list[Literal[STAGE_NAMES]] | None = Field(  # type: ignore[valid-type]
        None, description="Stages to run (their dependencies are added); default: every stage whose section is present"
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
    codesign: Codesign | None = None
    spool: Spool | None = None


# ----------------------------------------------------------------------------------------------
# Validation with one readable line per problem


def lookup_field(model: type[BaseModel], loc: list[str | int]) -> FieldInfo | None:
    """The FieldInfo at a dotted location of a model, following nested sections, or None."""
    info: FieldInfo | None = None
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(current, type) and issubclass(current, BaseModel)) or part not in current.model_fields:
            return None
        info = current.model_fields[part]
        current = _section_type(info.annotation)
    return info


def _section_type(annotation: Any) -> Any:
    args = getattr(annotation, "__args__", None)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in args or ():
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return annotation


def _unit(info: FieldInfo | None) -> str:
    extra = info.json_schema_extra if info is not None and isinstance(info.json_schema_extra, dict) else {}
    unit = extra.get("unit", "")
    return "" if unit in ("", "1") else f" {unit}"


def _short(value: Any) -> str:
    """repr of a bad input, bounded: a list or mapping is described, never expanded."""
    if isinstance(value, dict | list | tuple):
        return f"a {type(value).__name__} of {len(value)} item(s)"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _num(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


# pydantic inserts union-member and validator tags into error locations, e.g. "literal['joint_limits']",
# "list[list[float]]", "function-after[_ranges()]"; a user's key never contains brackets like these.
_PYDANTIC_TAG = re.compile(r"[a-z-]+\[.*\]")
_FIELD_PATH = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*")


def _path_part(part: Any) -> str:
    """A path component as one printable token (a key with a newline must not split the line)."""
    text = str(part)
    return text if text.isprintable() else repr(text)


def _message(err: dict[str, Any], model: type[BaseModel]) -> tuple[str, str]:
    loc = [p for p in err["loc"] if not (isinstance(p, str) and _PYDANTIC_TAG.fullmatch(p))]
    path = ".".join(_path_part(p) for p in loc)
    kind = err["type"]
    ctx = err.get("ctx", {}) or {}
    got = err.get("input")
    info = lookup_field(model, loc)
    unit = _unit(info)
    if kind == "extra_forbidden":
        parent = lookup_field(model, loc[:-1]) if len(loc) > 1 else None
        parent_model = _section_type(parent.annotation) if parent is not None else model
        names = list(parent_model.model_fields) if isinstance(parent_model, type) else []
        close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (allowed: {', '.join(names)})"
        return path, f"unknown field{hint}"
    if kind == "missing":
        return path, "required field is missing"
    bounds = {
        "greater_than": (">", "gt"),
        "greater_than_equal": (">=", "ge"),
        "less_than": ("<", "lt"),
        "less_than_equal": ("<=", "le"),
    }
    if kind in bounds:
        op, key = bounds[kind]
        return path, f"must be {op} {_num(ctx.get(key))}{unit} (got {_short(got)})"
    if kind == "finite_number":
        return path, f"must be a finite number (got {_short(got)})"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        want = "an integer" if kind.startswith("int") else "a number"
        return path, f"must be {want}{unit} (got {_short(got)})"
    if kind == "value_error":
        text = str(ctx.get("error", err["msg"]))
        head, _, tail = text.partition(": ")
        if tail and _FIELD_PATH.fullmatch(head):  # a section validator naming one of its own fields
            return (f"{path}.{head}" if path else head), tail
        return path, text
    msg = err["msg"]
    if got is None and "input" in err:  # an explicit null (YAML ~ or an empty value), as for numbers
        return path, f"{msg[0].lower()}{msg[1:]} (got None)"
    return path, f"{msg[0].lower()}{msg[1:]} (got {_short(got)})" if got is not None else msg


def cross_checks(data: dict[str, Any]) -> list[tuple[str, str]]:
    """Problems that involve more than one field, found on the raw data so they are reported together
    with the field problems (pydantic runs model validators only once every field is valid)."""
    problems: list[tuple[str, str]] = []
    misspelled_section = any(k not in Spec.model_fields for k in data)  # its own line says so already
    needs_actuator = [k for k in ("analytic", "mechanism", "dynamics", "calibration") if data.get(k) is not None]
    if needs_actuator and data.get("actuator") is None and not misspelled_section:
        problems.append(("actuator", f"required field is missing (the {needs_actuator[0]} section models this actuator)"))
    for section, needed in (("codesign", ("robot", "task")), ("spool", ("codesign",))):
        if data.get(section) is not None and not misspelled_section:
            problems += [(n, f"required field is missing (the {section} stage needs it)") for n in needed if data.get(n) is None]
    if data.get("dynamics") is not None and data.get("mechanism") is None and not misspelled_section:
        problems.append(("mechanism", "required field is missing (the dynamics stage runs on the exact mechanism's torque map)"))
    notes = data.get("notes")
    if isinstance(notes, dict):
        for path in notes:
            if not isinstance(path, str) or lookup_field(Spec, path.split(".")) is None:
                problems.append(
                    (
                        "notes",
                        f"{_path_part(path)!r} is not a spec field" if not str(path).isprintable() else f"'{path}' is not a spec field",
                    )
                )
    return problems


_SHOULD_BE = re.compile(r"input should be (?P<want>.+) \(got (?P<got>.*)\)")


def _merge_union_branches(problems: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """One line for a value that fits no branch of a union (e.g. 'urdf' | 'none' | a list): pydantic
    reports each branch at the same path; "input should be A (got x)" + "... B (got x)" -> "A, or B"."""
    out: list[tuple[str, str]] = []
    for path, msg in problems:
        m = _SHOULD_BE.fullmatch(msg)
        if out and m and out[-1][0] == path:
            prev = _SHOULD_BE.fullmatch(out[-1][1])
            if prev and prev["got"] == m["got"]:
                out[-1] = (path, f"input should be {prev['want']}, or {m['want']} (got {m['got']})")
                continue
        out.append((path, msg))
    return out


def parse(data: Any) -> Spec:
    """Validate a plain dict as a Spec; raise SpecError with every problem, one per field path."""
    if not isinstance(data, dict):
        raise SpecError([("", f"a spec must be a mapping of sections, got {type(data).__name__}")])
    problems = cross_checks(data)
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        problems += _merge_union_branches([_message(e, Spec) for e in exc.errors(include_url=False)])
        spec = None
    if spec is not None:
        problems += relations(spec)
    if problems:
        raise SpecError(sorted(set(problems), key=problems.index))
    return spec


def resolve_velocity_limit(velocity_limit: Any, robot: Any) -> tuple[Any, str | None]:
    """(v_max (n,) [rad/s] or None, problem or None) of codesign.velocity_limit for a loaded robot."""
    import numpy as np

    if velocity_limit == "none":
        return None, None
    if velocity_limit == "urdf":
        v = np.asarray(robot.v_max, float)
        bad = [robot.joint_names[i] for i in range(robot.n) if not (v[i] > 0 and math.isfinite(v[i]))]
        if bad:
            return None, f"the URDF gives joint(s) {', '.join(bad)} no positive velocity limit; give one value per joint, or none"
        return v, None
    if len(velocity_limit) != robot.n:
        return None, f"needs {robot.n} values, one per joint (got {len(velocity_limit)})"
    return np.asarray(velocity_limit, float), None


def _speed_needed(spec: Spec, q_bar: Any, v_max: Any) -> list[tuple[str, str]]:
    """Stop-to-stop moves the velocity limits (3) make impossible: say which.

    The waypoints are in time order, the first window starts at 0 and the last ends at T, so the
    moves are between consecutive windows. The optimiser bounds the Bernstein points of qd on every
    interval (hermite_traj.velocity_constraint_matrix); from rest to rest over a gap of m intervals of
    dt = T / N_t a joint can then move at most v_max (gap - 2 dt / 3): dt v_max on each interior
    interval and 2/3 of it on the first and the last, whose end slope is zero (tight: a trajectory at
    the bound on every control point reaches it). A larger move has no feasible trajectory.
    """
    dt = spec.task.period / spec.codesign.time_intervals
    windows = list(zip(spec.task.waypoints, q_bar, strict=True))
    problems = []
    for (wa, qa), (wb, qb) in zip(windows, windows[1:], strict=False):
        gap = wb.t[0] - wa.t[1]
        if gap <= 0:  # adjacent windows share a node: parameterize reports any jump
            continue
        reach = gap - 2.0 * dt / 3.0
        for i in range(len(qa)):
            move = abs(float(qb[i] - qa[i]))
            need = move / reach
            if need > v_max[i] * (1 + 1e-9):
                problems.append(
                    (
                        "codesign.velocity_limit",
                        f"joint {i + 1} must move {move:.4g} rad from {wa.name} to {wb.name} in {gap:.4g} s, which needs at least "
                        f"{need:.4g} rad/s at N_t = {spec.codesign.time_intervals} (move / (gap - 2 dt/3)); its limit is {v_max[i]:.4g} rad/s",
                    )
                )
    return problems


def _robot_checks(spec: Spec, edges_on_nodes: bool) -> list[tuple[str, str]]:
    """Load the robot and solve the task's inverse kinematics now, so a bad URDF, an unreachable
    waypoint, limits that do not fit the robot, stop windows the trajectory cannot hold (a jump between
    adjacent windows, periodic ends that differ: the stage's own `parameterize` says so), or a task too
    fast for the velocity limits (3) are spec errors (exit 2) before any run folder exists.
    edges_on_nodes: every window edge is a node time (otherwise that is reported already)."""
    if spec.robot is None or spec.robot.urdf_xml is None:
        return []
    from pnsa_cli.errors import NumericsError
    from pnsa_cli.robot.ik import inverse_kinematics
    from pnsa_cli.robot.model import Robot

    try:
        robot = Robot.from_urdf_string(spec.robot.urdf_xml, ee_frame=spec.robot.end_effector)
    except ValueError as exc:
        return [("robot.urdf", f"does not load: {exc}")]
    problems = []
    q_bar = []
    for i, w in enumerate(spec.task.waypoints):
        try:
            q_bar.append(inverse_kinematics(robot, [w.position], elbow=spec.task.elbow, names=[w.name])[0])
        except (NumericsError, ValueError) as exc:
            problems.append((f"task.waypoints.{i}.position", str(exc)))
    cd = spec.codesign
    if isinstance(cd.spring_range, list) and len(cd.spring_range) != robot.n:
        problems.append(("codesign.spring_range", f"needs {robot.n} pairs, one per joint (got {len(cd.spring_range)})"))
    v_max, problem = resolve_velocity_limit(cd.velocity_limit, robot)
    if problem:
        problems.append(("codesign.velocity_limit", problem))
    if not problems and edges_on_nodes:
        from pnsa_cli.trajectory.hermite_traj import StopWindow, parameterize, time_grid

        windows = [StopWindow(w.t[0], w.t[1], q, w.name) for w, q in zip(spec.task.waypoints, q_bar, strict=True)]
        try:
            parameterize(robot.n, time_grid(spec.task.period, cd.time_intervals, cd.gauss_points), windows, spec.task.periodic)
        except ValueError as exc:
            problems.append(("task.waypoints", str(exc)))
    if v_max is not None and not problems:
        problems += _speed_needed(spec, q_bar, v_max)
    return problems


def relations(spec: Spec) -> list[tuple[str, str]]:
    """Problems between sections of an otherwise valid spec."""
    problems: list[tuple[str, str]] = []
    if spec.robot is not None and spec.robot.urdf_xml is None:
        problems.append(("robot.urdf", "the URDF file was not read (load specs with pnsa, which reads it beside the spec)"))
    if spec.dynamics is not None and spec.mechanism is not None:
        top = spec.mechanism.q_m_max
        for task in ("stance", "swing"):
            levels = getattr(spec.dynamics, task).slider.levels
            if max(levels) > top + 1e-12:
                problems.append((f"dynamics.{task}.slider.levels", f"must stay <= mechanism.q_m_max = {top:g} (got {max(levels):g})"))
        for key in ("q_m_start", "q_m_end"):
            if getattr(spec.dynamics.step, key) > top + 1e-12:
                problems.append((f"dynamics.step.{key}", f"must be <= mechanism.q_m_max = {top:g}"))
    if spec.dynamics is not None and spec.mechanism is not None and spec.mechanism.q_m_points < 4:
        problems.append(
            (
                "mechanism.q_m_points",
                f"must be >= 4 when the dynamics stage runs: its torque map is a bicubic spline in q_m (got {spec.mechanism.q_m_points})",
            )
        )
    if spec.mechanism is not None and max(spec.mechanism.datasheet_settings) > spec.mechanism.q_m_max + 1e-12:
        problems.append(("mechanism.datasheet_settings", f"must stay <= mechanism.q_m_max = {spec.mechanism.q_m_max:g}"))
    if spec.codesign is not None and spec.task is not None:
        dt = spec.task.period / spec.codesign.time_intervals
        n_before = len(problems)
        for i, w in enumerate(spec.task.waypoints):
            for edge in w.t:
                if abs(edge / dt - round(edge / dt)) > 1e-9 * max(1.0, edge / dt):
                    problems.append(
                        (
                            f"task.waypoints.{i}.t",
                            f"window edge {edge:g} s is not a node time (a multiple of period / codesign.time_intervals = {dt:g} s)",
                        )
                    )
                    break
        problems += _robot_checks(spec, edges_on_nodes=len(problems) == n_before)
        sc = spec.codesign.stiffness_constraint
        names = [w.name for w in spec.task.waypoints]
        if sc is not None:
            for name in sc.at_waypoints:
                if name not in names:
                    problems.append(("codesign.stiffness_constraint.at_waypoints", f"'{name}' is not a waypoint (have {', '.join(names)})"))
        if len(set(names)) != len(names):
            problems.append(("task.waypoints", "waypoint names must be distinct"))
    return problems


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``path=value`` overrides (value read as a YAML scalar or flow list) to a copy of data."""
    out = _deep_copy(data)
    problems: list[tuple[str, str]] = []
    for item in overrides:
        if "=" not in item:
            problems.append(("--set", f"expected path=value, got {item!r}"))
            continue
        path, raw = item.split("=", 1)
        path = path.strip()
        if not path or any(not part for part in path.split(".")):
            problems.append(("--set", f"empty field path in {item!r}"))
            continue
        try:
            value = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            value = raw
        node = out
        parts = path.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                problems.append((path, f"cannot set inside '{part}', which is not a section"))
                break
            node = child
        else:
            node[parts[-1]] = value
    if problems:
        raise SpecError(problems)
    return out


def _deep_copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def json_schema() -> dict[str, Any]:
    """JSON Schema of the spec, for editors (`pnsa schema > specs/schema.json`)."""
    schema = Spec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "pnsa design spec"
    return schema


def resolved_dict(spec: Spec) -> dict[str, Any]:
    """The spec with every default filled, as plain JSON-compatible data."""
    return spec.model_dump(mode="json")


def section_values(spec: Spec, paths: tuple[str, ...]) -> dict[str, Any]:
    """The resolved values at the given top-level section paths (what a stage reads)."""
    data = resolved_dict(spec)
    out: dict[str, Any] = {}
    for path in paths:
        node: Any = data
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        out[path] = node
    return out
