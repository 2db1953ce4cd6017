"""The emulation stage's verdict (issue 15): whether the PNSA delivers the co-designed spring (residual, the exact
map's own check, a continuous schedule on a stable branch), the slider's force and speed limits for every row that
moves it, and whether the programmable law converged and is not worse. A helper of stages/emulation.py; each check
reads the facts of one emulation (the stage's _Facts), and tests/rederive.py re-derives them from the stage's tables."""

from __future__ import annotations

from typing import Any

import numpy as np

from pnsa_cli.emulation.energy import CycleSummary, TaskEvaluation
from pnsa_cli.emulation.maps import ExactComposite
from pnsa_cli.emulation.schedule import SpringSchedule
from pnsa_cli.results import Check
from pnsa_cli.tolerances import EMU_EXACT_CHECK_POINTS, EMU_EXACT_CHECK_RTOL, EMU_LIMIT_RTOL

CO_OPTION = "cooptimised"  # the emulation stage's row of the co-optimised law and trajectory (emulation.co_optimise)


def objective(summary: CycleSummary, weight: float) -> float:
    """The programmable law's objective on the exact map: C (11) + mu E_s [N^2 m^2 s] (exact positive part)."""
    return summary.C11 + weight * summary.slider_energy


def _pct(x: float, ref: float) -> str:
    return f"{100 * (x - ref) / abs(ref):+.0f} %" if ref != 0 else "n/a"


def _exact_check(exact: ExactComposite, s: Any, schedule: SpringSchedule, laws: dict[str, TaskEvaluation]) -> tuple[float, float]:
    """(a) Largest difference between the reported PNSA torque and a fresh exact solve (no warm start) at
    EMU_EXACT_CHECK_POINTS samples of each law drawn at random; (b) largest miss |tau_j(q_j, table(q_j)) - w(q_j)|
    of the interpolated schedule table at as many random joint angles where the table reaches w (its nodes
    on both sides reachable and the interval resolved), by fresh exact solves. Both relative to the joint
    torque scale of the table [1]."""
    rng = np.random.default_rng(20181)
    scale = max(schedule.torque_scale, np.finfo(float).tiny)
    worst = 0.0
    for ev in laws.values():
        idx = rng.choice(ev.t.size, size=min(EMU_EXACT_CHECK_POINTS, ev.t.size), replace=False)
        p = exact.evaluate(ev.q[idx], ev.q_m[idx])
        err = np.where(p.converged, np.abs(s.transmission.joint_torque(p.f_a) - ev.tau_j[idx]), np.inf) / scale
        worst = max(worst, float(np.max(err)))
    sc = schedule
    good = sc.resolved & sc.reachable[:-1] & sc.reachable[1:]
    table = 0.0
    if good.any():
        k = rng.choice(np.flatnonzero(good), size=EMU_EXACT_CHECK_POINTS)
        q_j = sc.q_j[k] + rng.random(k.size) * (sc.q_j[k + 1] - sc.q_j[k])
        p = exact.evaluate(s.transmission.pnsa_angle(q_j), sc.q_m_at(q_j))
        err = np.where(p.converged, np.abs(s.transmission.joint_torque(p.f_a) - s.w(q_j)), np.inf) / scale
        table = float(np.max(err))
    return worst, table


def _share(x: float) -> str:
    """A share of the cycle as a readable percentage (a small nonzero share is not '0%')."""
    return "under 1%" if 0.0 < x < 0.01 else f"{x:.0%}"


def _intervals(x: np.ndarray, mask: np.ndarray) -> str:
    """'a..b, c..d' of the runs of True in mask along x (x ascending)."""
    out, i = [], 0
    while i < mask.size:
        if mask[i]:
            j = i
            while j + 1 < mask.size and mask[j + 1]:
                j += 1
            out.append(f"{x[i]:.3f}..{x[j]:.3f}" if j > i else f"{x[i]:.3f}")
            i = j + 1
        else:
            i += 1
    return ", ".join(out[:4]) + (f" (+{len(out) - 4} more)" if len(out) > 4 else "")


def emulation_checks(f: Any, tolerance: float, limits) -> list[Check]:
    """The emulation's verdict: the spring is met, the schedule is continuous and exact, its branch is stable,
    the slider within the drive's limits, and the optimised law no worse than the emulation (issue 15)."""
    s, sc, law = f.setup, f.schedule, f.setup.law
    res = np.abs(f.emu.tau_j - f.target)
    miss = res > tolerance
    k = int(np.argmax(res))
    share = float(law.weights @ miss) / law.period
    checks = [Check(
        "emulation_residual", "fail" if miss.any() else "pass",
        f"the PNSA misses w by up to {res[k]:.3g} Nm (at q_j = {law.q_j[k]:.3f} rad, t = {law.t[k]:.3f} s); beyond the "
        f"{tolerance:g} Nm tolerance for {_share(share)} of the cycle" if miss.any()
        else f"the PNSA delivers w within {res[k]:.2g} Nm over the whole cycle (tolerance {tolerance:g} Nm)",
        float(res[k]), float(tolerance), "Nm",
    )]  # fmt: skip
    worst = max(f.exact_error, f.table_error)
    checks.append(Check(
        "exact_torque", "pass" if worst <= EMU_EXACT_CHECK_RTOL else "fail",
        f"fresh exact solves at random points agree with the reported PNSA torques to {f.exact_error:.1e} and, between the "
        f"table's nodes where it reaches w, with w to {f.table_error:.1e} of the {sc.torque_scale:.3g} Nm torque scale",
        worst, EMU_EXACT_CHECK_RTOL, "1",
    ))  # fmt: skip
    lo, hi = s.q_range
    mid = 0.5 * (sc.q_j[:-1] + sc.q_j[1:])
    bad = ~sc.resolved & (sc.q_j[1:] > lo) & (sc.q_j[:-1] < hi)
    jump = float(np.max(np.abs(np.diff(sc.q_m))[bad])) if bad.any() else 0.0
    checks.append(Check(
        "schedule_continuous", "fail" if bad.any() else "pass",
        f"the schedule q_m(q_j) misses its tolerances near q_j = {_intervals(mid, bad)} rad (a branch jump or a fold: the "
        f"slider would have to move by up to {jump:.3g} across one table interval; the slider's speed and energy here "
        "leave that jump out)" if bad.any()
        else f"the schedule q_m(q_j) is continuous and meets its table tolerances on all {sc.resolved.size} intervals",
        jump, float("nan"), "1",
    ))  # fmt: skip
    unstable = ~f.emu.stable
    share_u = float(law.weights @ unstable) / law.period
    checks.append(Check(
        "stable_branch", "warn" if unstable.any() else "pass",
        f"the PNSA's stiffness at a fixed slider, n_t^2 k_a, is negative for {_share(share_u)} of the cycle (min "
        f"{np.min(f.emu.k_joint):.3g} Nm/rad): the joint relies on the slider's position loop there" if unstable.any()
        else f"the PNSA's own equilibrium is stable along the whole schedule (n_t^2 k_a >= {np.min(f.emu.k_joint):.3g} Nm/rad)",
        float(np.min(f.emu.k_joint)), 0.0, "Nm/rad",
    ))  # fmt: skip
    # every PNSA row's own slider limits, on its own samples (the schedule table's rows of that law)
    for o in [o for o in f.options if o in ROW_CHECKS]:
        for name, limit, unit, attr, what in _limits(limits):
            v = float(getattr(f.summaries[o], attr))
            ok = _within(v, limit)
            checks.append(Check(
                LIMIT_PREFIX[o] + name, "pass" if ok else "fail",
                f"the slider's peak {what} {ROW_WHAT[o]} is {v:.3g} {unit}, {'within' if ok else 'beyond'} the drive's {limit:g} {unit}",
                v, float(limit), unit,
            ))  # fmt: skip
    checks.append(_programmable_check(f))
    checks.append(_programmable_converged(f))
    if f.co is not None:
        checks += _cooptimised_checks(f)
    return checks


def _cooptimised_checks(f: Any) -> list[Check]:
    """The co-optimisation converged within its bounds, and its design is no worse for the whole robot than the
    slider law on the co-design's trajectory (C (11) of every joint + mu E_s, on the exact map)."""
    r = f.co.result
    ok = r.success and r.violation <= 1e-8
    out = [Check(
        "cooptimise_converged", "pass" if ok else "warn",
        f"the co-optimisation of the slider law and the trajectory converged in {r.iterations} iterations (J {r.start_value:.4g} -> "
        f"{r.final_value:.4g} N^2 m^2 s on its grid)" if ok
        else f"the co-optimisation stopped early ({r.message}; bounds violated by {r.violation:.2g}): its row is an upper bound",
        float(r.iterations), float("nan"), "1",
    )]  # fmt: skip
    J_p = f.robot_C11("programmable") + f.weight * f.summaries["programmable"].slider_energy
    J_c = f.robot_C11(CO_OPTION) + f.weight * f.summaries[CO_OPTION].slider_energy
    out.append(Check(
        "cooptimised_not_worse", "pass" if J_c <= J_p * (1.0 + 1e-9) else "warn",
        f"whole robot, C (11) + mu E_s: {J_c:.4g} co-optimised against {J_p:.4g} N^2 m^2 s with the law alone on the "
        f"co-design's trajectory ({_pct(J_c, J_p)})" + ("" if J_c <= J_p * (1.0 + 1e-9) else
        "; optimised on the spline map and the co-design's grid, it is worse on the exact map and the report grid"),
        J_c, J_p, "N^2 m^2 s",
    ))  # fmt: skip
    return out


def _within(value: float, limit: float) -> bool:
    """value <= limit up to EMU_LIMIT_RTOL: the programmable law is optimised onto the speed bound and meets it to
    its constraint tolerance, not to the last bit."""
    return value <= limit * (1.0 + EMU_LIMIT_RTOL)


def _limits(limits) -> list[tuple[str, float, str, str, str]]:
    """(check name, limit, unit, CycleSummary attribute, what) of every slider limit the spec gives."""
    rows = (
        ("slider_force_limit", limits.slider_force, "N", "peak_slider_force", "holding force"),
        ("drive_power_limit", limits.drive_power, "W", "peak_slider_power", "electrical power"),
        ("slider_speed_limit", limits.slider_speed, "m/s", "peak_slider_speed", "speed"),
    )
    return [r for r in rows if r[1] is not None]


# The checks that judge each PNSA row of the comparison (besides its own slider limits, LIMIT_PREFIX + the limit's name)
ROW_CHECKS = {
    "emulation": ("emulation_residual", "exact_torque", "schedule_continuous", "stable_branch"),
    "programmable": ("exact_torque", "programmable_not_worse", "programmable_converged"),
    CO_OPTION: ("cooptimise_converged", "cooptimised_not_worse"),
}
# Each PNSA row's slider limit checks: slider_speed_limit (the fixed spring's schedule), programmable_slider_speed_limit, ...
LIMIT_PREFIX = {"emulation": "", "programmable": "programmable_", CO_OPTION: "cooptimised_"}
ROW_WHAT = {"emulation": "emulating the spring, q_m(q_j),", "programmable": "with its optimised law q_m(t)",
            CO_OPTION: "with the law co-optimised with the trajectory"}  # fmt: skip


def _programmable_converged(f: Any) -> Check:
    """The optimised law's optimiser finished within its bounds (warn: it stopped early, the row is an upper bound)."""
    o = f.opt
    if f.rejected is not None:
        return Check("programmable_converged", "warn",
                     "the law optimised on the spline map was worse on the exact map; the programmable row repeats the emulation",
                     float(o.iterations), float("nan"), "1")  # fmt: skip
    return Check(
        "programmable_converged", "pass" if o.success else "warn",
        f"the programmable law's optimiser converged in {o.iterations} iterations within the slider bounds" if o.success
        else f"the programmable law's optimiser stopped early: {o.message}; its row is an upper bound of what the law can do",
        float(o.iterations), float("nan"), "1",
    )  # fmt: skip


def _programmable_check(f: Any) -> Check:
    """J of the optimised law <= J of the emulation; with mu = 0 and w met everywhere, C <= the spool's."""
    J_e, J_p = objective(f.summaries["emulation"], f.weight), objective(f.summaries["programmable"], f.weight)
    if f.rejected is not None:
        J_r = objective(f.rejected.summary, f.weight)
        return Check("programmable_not_worse", "warn",
                     f"the law optimised on the spline map was worse on the exact map (J = {J_r:.4g} against the emulation's "
                     f"{J_e:.4g} N^2 m^2 s); the programmable row repeats the emulation", J_r, J_e, "N^2 m^2 s")  # fmt: skip
    spool = f.summaries["spool"]
    meets = bool(np.all(f.reachable()))
    if f.weight == 0.0 and meets:
        # the emulation's residual r changes C by at most int |u||r| dt: the budget within which C may exceed the spool's
        r = float(np.max(np.abs(f.emu.tau_j - f.target)))
        budget = r * float(f.setup.law.weights @ np.abs(f.setup.law.u0 - f.target)) + 1e-9 * spool.C11
        ok = J_p <= J_e and f.summaries["programmable"].C11 <= spool.C11 + budget
        return Check("programmable_not_worse", "pass" if ok else "fail",
                     f"optimised law C = {f.summaries['programmable'].C11:.4g}, emulation {J_e:.4g}, spool {spool.C11:.4g} N^2 m^2 s "
                     f"(no slider-energy weight; the emulation meets w everywhere)", J_p, min(J_e, spool.C11 + budget),
                     "N^2 m^2 s")  # fmt: skip
    return Check("programmable_not_worse", "pass" if J_p <= J_e else "fail",
                 f"optimised law J = C + mu E_s = {J_p:.4g} against the emulation's {J_e:.4g} N^2 m^2 s (mu = {f.weight:g} N m s)",
                 J_p, J_e, "N^2 m^2 s")  # fmt: skip
