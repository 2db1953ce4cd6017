"""The spec sections of Braun 2018's PNSA: the actuator (Figs. 5-6), its calibration (C.5, Sec. V), the analytic
(Sec. III-IV) and exact (Sec. IV-A/B, (17)-(25)) models, and the dynamics tasks (Secs. II, III, V). Every numeric
field is a `quantity` whose description ends with its SI unit."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from pnsa_cli.papers import braun2018
from pnsa_cli.spec.base import Section, count, quantity

# Names of the calibration targets (pnsa_cli.mechanisms.calibration.TARGETS; a test keeps them equal)
CALIBRATION_TARGETS = ("k_a_origin_qm_zero", "q_m0", "stiffness_log_slope", "q_eq_at_qm_zero", "lever_size")
CALIBRATION_PARAMETERS = {"a": "m", "e": "m", "L0": "m", "E": "Pa", "I": "m^4", "k_e": "N/m", "F_e0": "N", "R": "m", "r": "m", "k_c": "N/m"}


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
    a: float | None = quantity(
        "m", "Lever arm OA of the output link, Fig. 5(a) (not given in the paper); may be left out when calibrated", None, gt=0, le=1.0
    )
    e: float | None = quantity(
        "m", "Connector length AB, Fig. 5(a) (not given in the paper); may be left out when calibrated", None, ge=0, le=1.0
    )

    def values(self) -> dict[str, float | None]:
        """The parameters by their symbol (the calibration's names), SI; a and e are None when left out."""
        return {
            "L0": self.leaf.L0, "E": self.leaf.E, "I": self.leaf.I,
            "k_e": self.extension_spring.k_e, "F_e0": self.extension_spring.F_e0,
            "a": self.a, "e": self.e,
            "R": self.cam.R, "r": self.cam.r, "k_c": self.cam.k_c,
        }  # fmt: skip


#: spec path of each actuator parameter
ACTUATOR_PATHS = {
    "L0": "actuator.leaf.L0", "E": "actuator.leaf.E", "I": "actuator.leaf.I", "k_e": "actuator.extension_spring.k_e",
    "F_e0": "actuator.extension_spring.F_e0", "a": "actuator.a", "e": "actuator.e", "R": "actuator.cam.R",
    "r": "actuator.cam.r", "k_c": "actuator.cam.k_c",
}  # fmt: skip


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
    initial: float | None = quantity(
        "SI unit of the parameter",
        "Starting value of the least-squares fit; default: the actuator section's value of the parameter, else the middle of [lower, upper]",
        None,
    )

    @model_validator(mode="after")
    def _ordered(self) -> Unknown:
        if not self.lower < self.upper:
            raise ValueError(f"lower ({self.lower:g}) must be < upper ({self.upper:g})")
        if self.initial is not None and not self.lower <= self.initial <= self.upper:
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


class ShaftBore(Section):
    """The shaft bore of a part (a spool, the cam plate) and what carries the torque: a D-flat, a keyway, or nothing."""

    diameter: float = quantity("m", "Bore (shaft) diameter", gt=0, le=0.5)
    key: Literal["flat", "keyway", "none"] = Field("flat", description="flat: a D-shaft's flat; keyway: a DIN 6885 slot; none: a press fit or pin")
    depth: float | None = quantity("m", "Depth of the flat below the bore circle (default 0.1 diameter), or of the keyway beyond it "
                                   "(default 0.125 diameter)", None, gt=0, le=0.5)  # fmt: skip
    width: float | None = quantity("m", "Keyway width (default 0.25 diameter)", None, gt=0, le=0.5)


class CamPart(Section):
    """The PNSA's eccentric cam as a plate to cut or print (Braun 2018, (24): a circle of radius R centred 5R/8 from the axis)."""

    thickness: float = quantity("m", "Plate thickness along the shaft", gt=0, le=0.2)
    bore: ShaftBore = Field(description="The output shaft's bore")
    mesh_tolerance: float = quantity("m", "Largest distance of the STL's triangles from the exact surface", 1e-5, gt=0, le=1e-3)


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
    cam_part: CamPart | None = Field(None, description="The cam plate to make (STEP and STL of its solid, (24))")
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

    efficiency: float = quantity(
        "1", "Drive-train efficiency, motor to slider (C.8: 0.9 x 0.9)", braun2018.DRIVE_EFFICIENCY.value, gt=0, le=1
    )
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
