"""Dynamics stage: VSA, SEA and PNSA responses and the knee tasks (Braun 2018, Secs. II, III, V, (1)-(16)).

Step responses to a desired equilibrium and stiffness, the SEA stability limits against (15)-(16),
and the stance and swing knee tasks on the mechanism stage's exact torque map (with the unilateral
knee's stop at q = 0), with the slider's force and power.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli import tolerances as tol
from pnsa_cli.dynamics import knee, models, power, sea_stability, step
from pnsa_cli.dynamics.tables import sea_stability_columns, step_columns, task_columns
from pnsa_cli.mechanisms.actuators import sea_bound_contact, sea_bound_free
from pnsa_cli.papers import braun2018
from pnsa_cli.results import Check, Metric, StageOutput, Table
from pnsa_cli.spec import Spec
from pnsa_cli.stages.actuator import calibrated_params, torque_map_from
from pnsa_cli.stages.common import PaperValue, Stage, design_outcome, reproduction_table


def run(spec: Spec, inputs: dict[str, StageOutput], progress) -> StageOutput:
    """Step responses of VSA, SEA and PNSA, SEA stability limits, and the knee tasks on the exact PNSA."""
    d = spec.dynamics
    L0 = calibrated_params(inputs["calibration"])[0].L0  # the leaf length the torque map was computed with
    tmap = torque_map_from(inputs["mechanism"])
    stop = knee.JointStop(0.0, d.stop_restitution) if spec.mechanism.unilateral else None  # Section III: q >= 0
    st = d.step
    profile = lambda m: knee.SliderProfile(tuple(m.levels), tuple(m.holds), tuple(m.ramps))  # noqa: E731
    swing_params = knee.SwingParams(m=d.swing.mass, l=d.swing.com_distance, thigh_angle=d.swing.thigh_angle, b=d.swing.damping, L0=L0,
                                    efficiency=d.efficiency, profile=profile(d.swing.slider))  # fmt: skip
    steps = [
        step.vsa_step(models.VSAParams(st.alpha, st.beta, st.k_0, st.k_1), st.q_d, st.k_d, st.t_end, d.samples),
        step.sea_step(models.SEAParams(st.alpha, st.beta, st.k_0), st.q_d, st.k_d, st.t_end, d.samples),
        step.pnsa_map_step(tmap, st.alpha, st.beta, st.q_m_start, st.q_m_end, st.t_end,
                            q0=tol.DYN_PNSA_STEP_Q0, J=swing_params.inertia, n=d.samples),
    ]
    progress("step responses")(1, 1)
    sea = sea_stability.sea_stability_table(d.sea_grid.alpha, d.sea_grid.beta, d.sea_grid.k_0, progress=progress("SEA stability grid"))
    stance_params = knee.StanceParams(m=d.stance.mass, l=d.stance.com_distance, M_ext=d.stance.extra_moment, b=d.stance.damping,
                                      L0=L0, efficiency=d.efficiency, profile=profile(d.stance.slider))  # fmt: skip
    # a task whose load has no stable posture at its first slider position cannot start: a failed check, not a failed run
    stance, stance_why = design_outcome(lambda: knee.simulate_stance(tmap, stance_params, n=d.samples, progress=progress("stance task"),
                                                                     stop=stop))  # fmt: skip
    swing, swing_why = design_outcome(lambda: knee.simulate_swing(tmap, swing_params, n=d.samples, progress=progress("swing task"),
                                                                  stop=stop))  # fmt: skip
    km = power.knee_metrics(stance, None if swing is None else swing.series, sea)
    step_frame = pd.concat([pd.DataFrame(step_columns(r)) for r in steps], ignore_index=True)
    ran = [r for r in (stance, None if swing is None else swing.series) if r is not None]
    task_frame = (pd.concat([pd.DataFrame(task_columns(r)) for r in ran], ignore_index=True) if ran
                  else pd.DataFrame({c: pd.Series(dtype=t) for c, t in TASK_DTYPES.items()}))  # fmt: skip
    sea_frame = pd.DataFrame(sea_stability_columns(sea))
    tables = {
        "step": Table(
            step_frame,
            {
                "actuator": "vsa|sea|pnsa",
                "t": "s",
                "q": "rad",
                "q_m": "1 (pnsa) or rad (vsa, sea motor)",
                "equilibrium": "rad",
                "stiffness": "1/s^2 (vsa, sea) or Nm/rad (pnsa)",
                "equilibrium_found": "bool",
                "in_range": "bool",
            },
            "step responses to a desired equilibrium and stiffness (9), (14) and a PNSA slider step",
        ),
        "sea_stability": Table(
            sea_frame,
            {
                "alpha": "1/s",
                "beta": "1/s",
                "k0": "1/s^2",
                "case": "free|contact",
                "k_max_computed": "1/s^2",
                "k_max_printed": "1/s^2",
                "rel_error": "1",
            },
            "largest stable SEA desired stiffness: eigenvalues vs the printed (15), (16)",
        ),
        "tasks": Table(
            task_frame,
            {
                "task": "stance|swing",
                "t": "s",
                "q_m": "1",
                "q": "rad",
                "stiffness_estimate": "Nm/rad",
                "stiffness_valid": "bool",
                "motor_force": "N",
                "power": "W",
                "torque": "Nm",
                "power_mechanical": "W",
                "at_stop": "bool",
                "stop_torque": "Nm",
                "in_range": "bool",
            },
            "knee tasks on the exact PNSA; power is electrical through the drive efficiency; at_stop: resting on the "
            "joint stop at q = 0 (mechanism.unilateral), which then carries stop_torque",
        ),
    }
    free = (st.alpha, st.beta, st.k_0)
    tables["reproduction"] = reproduction_table(
        [
            PaperValue(
                "Braun 2018, (15)",
                "largest stable SEA stiffness, free motion",
                float(sea_bound_free(*free)),
                sea_stability.k_max_free(*free),
                "1/s^2",
                f"eigenvalues at alpha={st.alpha:g}, beta={st.beta:g}, k0={st.k_0:g}",
                tolerance=1e-9,
            ),
            PaperValue(
                "Braun 2018, (16)",
                "largest stable SEA stiffness, passive contact",
                float(sea_bound_contact(*free)),
                sea_stability.k_max_contact(*free),
                "1/s^2",
                "passivity of the port impedance",
                tolerance=1e-9,
            ),
            # a number the model cannot give (the knee ran past the map, or the task could not start) is left out, not
            # reported as the range's edge
            *([] if not np.isfinite(km.swing_max_flexion) else [PaperValue.of(
                braun2018.MAX_FLEXION,
                km.swing_max_flexion,
                "loads and slider speed not given: shape, not the paper's number",
                quantity="largest knee flexion in the swing task",
                kind="shape",
            )]),
            *([] if stance is None else [PaperValue.of(braun2018.STANCE_PEAK_POWER, km.stance_peak_power, "loads not given",
                                                       quantity="peak electrical power, stance", kind="shape")]),
            *([] if swing is None else [PaperValue.of(braun2018.SWING_PEAK_POWER, km.swing_peak_power, "loads not given",
                                                      quantity="peak electrical power, swing", kind="shape")]),
        ]
    )  # fmt: skip
    candidates = [
        Metric("swing_max_flexion", km.swing_max_flexion, "rad", "largest knee angle in the swing task"),
        Metric("stance_max_deflection", km.stance_max_deflection, "rad", "largest |q| in the stance task"),
        Metric("sea_bound_max_rel_error_free", km.sea_bound_max_rel_error_free, "1", "computed vs (15) over the grid"),
        Metric("sea_bound_max_rel_error_contact", km.sea_bound_max_rel_error_contact, "1", "computed vs (16) over the grid"),
        Metric("stance_peak_power", km.stance_peak_power, "W", "largest |electrical power| in the stance task"),
        Metric("swing_peak_power", km.swing_peak_power, "W", "largest |electrical power| in the swing task"),
    ]
    metrics = [m for m in candidates if np.isfinite(m.value)]  # what the tasks cannot say is not a number in the table
    if swing is not None:
        metrics += [
            Metric("swing_left_origin", float(swing.left_origin), "bool", "the knee flexed through the bifurcation"),
            Metric("swing_returned", float(swing.returned), "bool", "the knee came back to the origin"),
        ]
    if stop is not None:
        for name, r in (("stance", stance), ("swing", None if swing is None else swing.series)):
            if r is None:
                continue
            metrics.append(Metric(f"{name}_stop_impacts", float(r.impacts), "1", "impacts on the joint stop at q = 0"))
            metrics.append(Metric(f"{name}_stop_torque_max", float(np.max(r.stop_torque)), "Nm", "largest moment the stop carried"))
    if swing is not None and swing.left_origin:
        metrics.append(Metric("swing_q_m_leave", swing.q_m_leave, "1", "slider position when the knee left the origin"))
    if swing is not None and swing.returned:
        metrics.append(Metric("swing_q_m_return", swing.q_m_return, "1", "slider position when the knee returned"))
        metrics.append(Metric("swing_hysteresis", swing.hysteresis, "1", "return minus leave slider position"))
    notes = [
        f"Stance: load {d.stance.mass:g} kg at {d.stance.com_distance:g} m plus {d.stance.extra_moment:g} Nm; swing: shank {d.swing.mass:g} kg at "
        f"{d.swing.com_distance:g} m, thigh {np.degrees(d.swing.thigh_angle):.0f} deg forward. The paper gives none of these: compare shapes. "
        f"The PNSA slider step drives the swing shank (J = {swing_params.inertia:.3g} kg m^2).",
        (
            f"The knee has a stop at q = 0 (mechanism.unilateral; restitution {d.stop_restitution:g}): swing "
            f"{'-' if swing is None else swing.series.impacts} impact(s), stance {'-' if stance is None else stance.impacts}."
            if stop is not None
            else "No joint stop (mechanism.unilateral: false): the knee may hyperextend (q < 0)."
        ),
        *[f"The {name} task could not start: {why}" for name, why in (("stance", stance_why), ("swing", swing_why)) if why],
        "The printed SEA bounds agree with the eigenvalue computation to "
        f"{max(km.sea_bound_max_rel_error_free, km.sea_bound_max_rel_error_contact):.1e} (relative, whole grid).",
    ]
    checks = _checks(steps[2], stance, swing, km, tmap, spec.limits, {"stance": stance_why, "swing": swing_why})
    return StageOutput(tables=tables, metrics=metrics, notes=notes, checks=checks)


TASK_DTYPES = {"task": "str", "t": "float64", "q_m": "float64", "q": "float64", "stiffness_estimate": "float64", "stiffness_valid": "bool",
               "motor_force": "float64", "power": "float64", "torque": "float64", "power_mechanical": "float64", "at_stop": "bool",
               "stop_torque": "float64", "in_range": "bool"}  # fmt: skip


def _left(what: str, name: str, r, tmap) -> Check:
    """A response that leaves the torque map's deflection range: a design outcome the verdict fails."""
    lo, hi = tmap.q_range
    if r.left_range_at is None:
        return Check(name, "pass", f"the {what} stays within the modelled deflection [{lo:.3g}, {hi:.3g}] rad", 0.0, 0.0, "s")
    return Check(
        name, "fail",
        f"the {what} leaves the modelled deflection [{lo:.3g}, {hi:.3g}] rad at t = {r.left_range_at:.3g} s "
        f"(q = {r.left_range_q:.3g} rad): the joint runs past what the mechanism stage modelled; the rows after are flagged in_range false",
        float(r.left_range_at), 0.0, "s",
    )  # fmt: skip


def _checks(pnsa_step, stance, swing, km, tmap, limits, why: dict[str, str | None]) -> list[Check]:
    """Every response stays on the modelled range (fail); the tasks start, reach their targets and the drive's limits."""
    lo, hi = tmap.q_range
    checks = [_left("PNSA slider step response", "step_within_range", pnsa_step, tmap)]
    for name, r in (("stance", stance), ("swing", None if swing is None else swing.series)):
        if r is None:  # in place of the task's own checks: it has no motion to judge
            checks.append(Check(f"{name}_posture", "fail", f"the {name} task cannot start: {why[name]}", 0.0, 1.0, "bool"))
        else:
            checks.append(_left(f"{name} task", f"{name}_within_range", r, tmap))
    if swing is not None:
        s = swing.series
        if swing.returned:
            checks.append(Check("swing_returns", "pass", f"the knee flexes (leaving at q_m = {swing.q_m_leave:.3g}) and straightens "
                                f"again (back at q_m = {swing.q_m_return:.3g})", 1.0, 1.0, "bool"))
        else:
            # one story with swing_within_range: a knee that ran past the map left the origin on its way out
            why_not = (f"runs past the modelled deflection ({s.left_range_q:.3g} rad at t = {s.left_range_at:.3g} s) before it can come back"
                       if s.left_range_at is not None else
                       "never leaves the origin" if not swing.left_origin else "does not come back to the origin")  # fmt: skip
            checks.append(Check("swing_returns", "warn", f"in the swing task the knee {why_not}: the slider motion does not take it "
                                "through the bifurcation and back (Fig. 8)", 0.0, 1.0, "bool"))
        if limits.swing_flexion is not None:
            if np.isfinite(km.swing_max_flexion):
                ok = km.swing_max_flexion >= limits.swing_flexion
                checks.append(Check("swing_flexion", "pass" if ok else "fail",
                                    f"the swing flexes the knee to {np.degrees(km.swing_max_flexion):.1f} deg "
                                    f"({'at least' if ok else 'short of'} the {np.degrees(limits.swing_flexion):.1f} deg of limits.swing_flexion)",
                                    km.swing_max_flexion, float(limits.swing_flexion), "rad"))  # fmt: skip
            else:
                # the knee passed the map's edge: it flexed at least that far, how much further the model cannot say
                ok = hi >= limits.swing_flexion
                checks.append(Check("swing_flexion", "pass" if ok else "warn",
                                    f"the swing flexes the knee beyond the modelled {np.degrees(hi):.1f} deg (mechanism.q_max), "
                                    + (f"so past the {np.degrees(limits.swing_flexion):.1f} deg of limits.swing_flexion" if ok else
                                       f"which cannot tell whether it reaches the {np.degrees(limits.swing_flexion):.1f} deg of "
                                       "limits.swing_flexion: widen mechanism.q_max"),
                                    float("nan"), float(limits.swing_flexion), "rad"))  # fmt: skip
    if limits.stance_deflection is not None and stance is not None:
        ok = km.stance_max_deflection <= limits.stance_deflection
        checks.append(Check("stance_deflection", "pass" if ok else "fail",
                            f"the stance load deflects the knee by up to {np.degrees(km.stance_max_deflection):.1f} deg "
                            f"({'within' if ok else 'beyond'} the {np.degrees(limits.stance_deflection):.1f} deg of limits.stance_deflection)",
                            km.stance_max_deflection, float(limits.stance_deflection), "rad"))  # fmt: skip
    ran = {name: r for name, r in (("stance", stance), ("swing", None if swing is None else swing.series)) if r is not None}
    if limits.drive_power is not None and ran:
        peaks = {name: float(np.max(np.abs(r.power_electrical[r.in_range]))) for name, r in ran.items()}
        task = max(peaks, key=peaks.get)
        ok = peaks[task] <= limits.drive_power
        checks.append(Check("drive_power_limit", "pass" if ok else "fail",
                            f"the slider drive peaks at {peaks[task]:.3g} W in the {task} task ({'within' if ok else 'beyond'} the "
                            f"{limits.drive_power:g} W of limits.drive_power)", peaks[task], float(limits.drive_power), "W"))  # fmt: skip
    if limits.slider_force is not None and ran:
        forces = {name: float(np.nanmax(np.abs(r.motor_force))) for name, r in ran.items()}
        task = max(forces, key=forces.get)
        ok = forces[task] <= limits.slider_force
        checks.append(Check("slider_force_limit", "pass" if ok else "fail",
                            f"the slider carries up to {forces[task]:.3g} N in the {task} task ({'within' if ok else 'beyond'} the "
                            f"{limits.slider_force:g} N of limits.slider_force)", forces[task], float(limits.slider_force), "N"))  # fmt: skip
    return checks


STAGE = Stage(
    name="dynamics",
    run=run,
    figures="pnsa_cli.report.figures.dynamics",
    section="dynamics",
    reads=("dynamics", "mechanism.unilateral", "limits.swing_flexion", "limits.stance_deflection", "limits.drive_power",
           "limits.slider_force"),
    needs=("calibration", "mechanism"),
    tables=("step", "sea_stability", "tasks", "reproduction"),
    key_metrics=("swing_max_flexion", "stance_peak_power"),
)
