"""The design spec: pydantic v2 models per section, validated once, SI units in every field.

A spec is YAML on disk (`tracking.store.read_spec_file` reads it safely); `parse(data)` turns the
plain dict into a `Spec` or raises `SpecError` listing every problem at once, one per field path,
e.g. ``actuator.cam.k_c: must be > 0 N/m (got -5)``. Parsing is pure and cheap: it checks fields and
the relations between sections that need no numerics. The checks that do (a URDF to load, inverse
kinematics) belong to the stages (`Stage.check`), and `pipeline.load.validate` runs both.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from pnsa_cli.errors import SpecError
from pnsa_cli.spec.actuator_sections import (
    ACTUATOR_PATHS,
    CALIBRATION_PARAMETERS,
    CALIBRATION_TARGETS,
    Actuator,
    Analytic,
    Calibration,
    CalibrationTarget,
    Cam,
    Dynamics,
    ExtensionSpring,
    LeafSpring,
    Mechanism,
    MinimalModel,
    SeaGrid,
    SliderMotion,
    Stance,
    Step,
    Swing,
    Unknown,
)
from pnsa_cli.spec.base import Section, count, quantity
from pnsa_cli.spec.messages import lookup_field, merge_union_branches, message, path_part
from pnsa_cli.spec.models import (
    Codesign,
    Emulation,
    EmulationTransmission,
    JointMotor,
    Limits,
    RobotModel,
    Spec,
    Spool,
    SpoolJoint,
    StiffnessConstraint,
)
from pnsa_cli.spec.overrides import apply_overrides, apply_overrides_partly, json_schema, resolved_dict, section_values, set_value
from pnsa_cli.spec.task_section import Payload, Pose, RecordedTrajectory, Task, Waypoint


def note_problems(data: dict[str, Any]) -> list[tuple[str, str]]:
    """`notes:` keys that name no spec field, found on the raw data so they are reported together
    with the field problems (pydantic runs model validators only once every field is valid)."""
    problems: list[tuple[str, str]] = []
    notes = data.get("notes")
    if isinstance(notes, dict):
        for path in notes:
            if not isinstance(path, str) or lookup_field(Spec, path.split(".")) is None:
                problems.append(
                    (
                        "notes",
                        f"{path_part(path)!r} is not a spec field" if not str(path).isprintable() else f"'{path}' is not a spec field",
                    )
                )
    return problems


def lever_problems(data: dict[str, Any]) -> list[tuple[str, str]]:
    """actuator.a and actuator.e may be left out only when the calibration fits them; found on the raw
    data, so a missing lever arm is reported together with the field problems."""
    actuator, calibration = data.get("actuator"), data.get("calibration")
    if not isinstance(actuator, dict):
        return []
    unknowns = calibration.get("unknowns") if isinstance(calibration, dict) else None
    fitted = {u.get("name") for u in unknowns if isinstance(u, dict)} if isinstance(unknowns, list) else set()
    return [
        (f"actuator.{name}", "required field is missing" + ("" if calibration is None else f" (not calibrated: no calibration.unknowns entry '{name}')"))
        for name in ("a", "e")
        if actuator.get(name) is None and name not in fitted
    ]


def parse_model(data: Any) -> tuple[Spec | None, list[tuple[str, str]]]:
    """(the Spec, or None if a field is invalid; every problem found, one per field path)."""
    if not isinstance(data, dict):
        return None, [("", f"a spec must be a mapping of sections, got {type(data).__name__}")]
    problems = note_problems(data) + lever_problems(data)
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        return None, problems + merge_union_branches([message(e, Spec) for e in exc.errors(include_url=False)])
    return spec, problems + relations(spec)


def parse(data: Any) -> Spec:
    """Validate a plain dict as a Spec; raise SpecError with every problem, one per field path."""
    spec, problems = parse_model(data)
    if problems or spec is None:
        raise SpecError(unique(problems))
    return spec


def unique(problems: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The problems without repeats, in the order first found."""
    return sorted(set(problems), key=problems.index)


def window_edges_off_grid(spec: Spec) -> list[tuple[str, str]]:
    """Stop-window and payload-window edges that are not trajectory node times (multiples of period / N_t), one per
    waypoint or payload: the trajectory holds a window exactly only between nodes, and u0 jumps where a payload
    changes hands, which the quadrature integrates exactly only at a node."""
    if spec.codesign is None or spec.task is None:
        return []
    dt = spec.task.period / spec.codesign.time_intervals

    def off(edge: float) -> bool:
        return abs(edge / dt - round(edge / dt)) > 1e-9 * max(1.0, edge / dt)

    problems = []
    for i, w in enumerate(spec.task.waypoints or ()):
        if any(off(edge) for edge in w.t):
            edge = next(e for e in w.t if off(e))
            problems.append((f"task.waypoints.{i}.t", f"window edge {edge:g} s is not a node time (a multiple of period / "
                             f"codesign.time_intervals = {dt:g} s)"))  # fmt: skip
    for i, (p, (t0, t1)) in enumerate(zip(spec.task.payloads, spec.task.payload_windows(), strict=True)):
        if p.t is not None and (off(t0) or off(t1)):
            edge = t0 if off(t0) else t1
            problems.append((f"task.payloads.{i}.t", f"window edge {edge:g} s is not a node time (a multiple of period / "
                             f"codesign.time_intervals = {dt:g} s)"))  # fmt: skip
    return problems


def relations(spec: Spec) -> list[tuple[str, str]]:
    """Problems between sections of an otherwise valid spec that need no numerics (cheap)."""
    problems: list[tuple[str, str]] = []
    if spec.actuator is not None:
        fitted = {u.name: (i, u) for i, u in enumerate(spec.calibration.unknowns)} if spec.calibration is not None else {}
        values = spec.actuator.values()
        for name, (i, u) in fitted.items():
            if u.initial is None and values[name] is not None and not u.lower <= values[name] <= u.upper:
                problems.append(
                    (
                        f"calibration.unknowns.{i}.initial",
                        f"required field is missing: the fit would start from {ACTUATOR_PATHS[name]} = {values[name]:g}, "
                        f"outside [lower, upper] = [{u.lower:g}, {u.upper:g}]",
                    )
                )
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
        problems += window_edges_off_grid(spec)
        problems += _recorded_task_problems(spec)
        sc = spec.codesign.stiffness_constraint
        names = [w.name for w in spec.task.waypoints or ()]
        if sc is not None:
            for name in sc.at_waypoints:
                if name not in names:
                    problems.append(("codesign.stiffness_constraint.at_waypoints", f"'{name}' is not a waypoint (have {', '.join(names)})"))
        if len(set(names)) != len(names):
            problems.append(("task.waypoints", "waypoint names must be distinct"))
    if spec.tasks is not None:
        if spec.task is not None:
            problems.append(("tasks", "give one task (task:) or several (tasks:), not both"))
        names = [t.name for t in spec.tasks]
        if len(set(names)) != len(names):
            problems.append(("tasks", f"task names must be distinct (got {', '.join(names)})"))
        if spec.codesign is not None:
            for k, t in enumerate(spec.tasks):
                probe = spec.model_copy(update={"task": t})
                problems += [(p.replace("task.", f"tasks.{k}.", 1), m) for p, m in window_edges_off_grid(probe)]
                problems += [(p.replace("task.", f"tasks.{k}.", 1), m) for p, m in _recorded_task_problems(probe)
                             if p.startswith("task.") or p.startswith("codesign.")]  # fmt: skip
            if spec.codesign.stiffness_constraint is not None:
                problems.append(("codesign.stiffness_constraint", "bounds one task's spring at its waypoints; the tasks stage "
                                 "shares the springs over several"))  # fmt: skip
    if spec.validate is not None and spec.task is not None:
        if spec.task.payloads:
            problems.append(("validate", "the MuJoCo validation does not carry task.payloads yet (its robot would run empty); "
                             "validate the design without them, or leave validate out"))  # fmt: skip
        tr = spec.task.trajectory
        measured = [c for c in (tr.columns or {}) if c.endswith("_torque")] if tr is not None else []
        if measured:
            problems.append(("validate", f"the recording's measured torques ({', '.join(measured)}) are not the URDF's dynamics, "
                             "which MuJoCo would simulate; validate a recording without torque columns"))  # fmt: skip
    if spec.task is not None:
        spans = sorted(zip(spec.task.payload_windows(), range(len(spec.task.payloads)), strict=True))
        for (a, _), (b, j) in zip(spans, spans[1:], strict=False):
            if b[0] < a[1]:
                problems.append((f"task.payloads.{j}", f"carried during [{b[0]:g}, {b[1]:g}] s while another payload is, until "
                                 f"{a[1]:g} s: one payload at a time (merge them into one body)"))  # fmt: skip
    return problems


def _recorded_task_problems(spec: Spec) -> list[tuple[str, str]]:
    """What a recorded trajectory rules out: the outer loop's own options (there is none: the motion is given)."""
    if not spec.task.recorded:
        return [(f"{section}.trajectory", "given is a recorded task's trajectory; this task has waypoints (optimal or initial)")
                for section in ("spool", "emulation", "validate")
                if getattr(spec, section, None) is not None and getattr(spec, section).trajectory == "given"]  # fmt: skip
    problems = []
    cd = spec.codesign
    if cd.compare_with_table2:
        problems.append(("codesign.compare_with_table2", "Table 2 is the paper's waypoint task, not a recorded motion"))
    if cd.stiffness_constraint is not None:
        problems.append(("codesign.stiffness_constraint", "bounds the stiffness at waypoints; a recorded task has none"))
    for section in ("spool", "emulation", "validate"):
        value = getattr(spec, section, None)
        if value is not None and value.trajectory == "initial":
            problems.append((f"{section}.trajectory", "a recorded task has one trajectory, the given one: optimal (the default) "
                             "or given names it"))  # fmt: skip
    if spec.emulation is not None and spec.emulation.co_optimise:
        problems.append(("emulation.co_optimise", "optimises the trajectory with the slider law; a recorded task's motion is given"))
    return problems



__all__ = [
    "ACTUATOR_PATHS", "CALIBRATION_PARAMETERS", "CALIBRATION_TARGETS", "Actuator", "Analytic", "Calibration", "CalibrationTarget", "Cam",
    "Codesign", "Dynamics", "Emulation", "EmulationTransmission", "ExtensionSpring", "JointMotor", "LeafSpring", "Limits", "Mechanism",
    "MinimalModel", "Payload", "Pose", "RecordedTrajectory", "RobotModel", "SeaGrid",
    "Section", "SliderMotion", "Spec", "Spool", "SpoolJoint", "Stance", "Step", "StiffnessConstraint", "Swing", "Task",
    "Unknown", "Waypoint", "apply_overrides", "apply_overrides_partly", "count", "json_schema", "lever_problems", "lookup_field",
    "note_problems", "parse", "parse_model",
    "quantity", "relations", "resolved_dict", "section_values", "set_value", "unique", "window_edges_off_grid",
]  # fmt: skip
