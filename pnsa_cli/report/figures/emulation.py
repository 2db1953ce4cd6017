"""Figures of the emulation stage (issue 15): the PNSA's torque against the co-designed spring with its
reachable band, the slider over the cycle, and the comparison with the passive springs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from pnsa_cli.report.figures.common import Canvas, FigureDef, Style, draw_overlay, draw_single, figure_legend, key_line
from pnsa_cli.results import StageOutput

COLORS = {"emulation": "tab:blue", "programmable": "tab:red", "cooptimised": "tab:purple"}
LAW_NAMES = {"emulation": "PNSA, schedule q_m(q_j)", "programmable": "PNSA, optimised law q_m(t)",
             "cooptimised": "PNSA, law and trajectory co-optimised"}
OPTION_NAMES = {
    "none": "no spring",
    "linear": "linear spring",
    "spool": "spool (w)",
    "emulation": "PNSA q_m(q_j)",
    "programmable": "PNSA q_m(t)",
    "cooptimised": "PNSA q_m(t) + trajectory",
}
BAR_COLORS = {"none": "0.6", "linear": "0.6", "spool": "0.3", **COLORS}


def _joint(out: StageOutput) -> str:
    return str(out.tables["comparison"].frame.joint.iloc[0])


# ------------------------------------------------------------------------------------- torque and band
def _torque_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    return Canvas(fig, fig.subplots(1, 2))


def _torque_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    ax1, ax2 = canvas.axes
    sched, nodes = out.tables["schedule"].frame, out.tables["nodes"].frame
    qd = np.degrees(nodes.q_joint)
    if not style.overlay or style.tag == "B":
        ax1.fill_between(qd, nodes.band_min, nodes.band_max, color="0.85", label=style.label("PNSA torque over the slider range"))
    ax1.plot(qd, nodes.target_torque, color="k", ls=style.ls, lw=1.5, label=style.label("co-designed spring w"))
    emu = sched[sched.schedule == "emulation"].sort_values("q_joint")
    ax1.plot(np.degrees(emu.q_joint), emu.realised_torque, color=COLORS["emulation"], ls=style.line("--"),
             label=style.label(LAW_NAMES["emulation"]))  # fmt: skip
    prog = sched[sched.schedule == "programmable"].sort_values("t")
    ax1.plot(np.degrees(prog.q_joint), prog.realised_torque, color=COLORS["programmable"], ls=style.ls, lw=0.8, alpha=0.8,
             label=style.label(LAW_NAMES["programmable"]))  # fmt: skip
    for label in ("emulation", "programmable"):
        s = sched[sched.schedule == label].sort_values("t")
        ax2.plot(s.t, s.realised_torque, color=COLORS[label], ls=style.ls, lw=1.0)
    s = sched[sched.schedule == "emulation"].sort_values("t")
    ax2.plot(s.t, s.target_torque, color="k", ls=style.ls, lw=1.0)
    ax2.plot(s.t, s.u0, color="0.5", ls=style.line(":"), lw=1.0, label=style.label("torque without a spring u0 (12)"))
    out_of_band = ~s.reachable.to_numpy(bool)
    if out_of_band.any() and (not style.overlay or style.tag == "B"):
        canvas.ctx.setdefault("bands", []).append((s.t.to_numpy(), out_of_band))


def _torque_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax1, ax2 = canvas.axes
    lo, hi = ax2.get_ylim()
    keys = []
    for t, mask in canvas.ctx.get("bands", []):
        ax2.fill_between(t, lo, hi, where=mask, color="tab:orange", alpha=0.15, step="mid", lw=0)
        keys = [(ax2.fill_between([], [], color="tab:orange", alpha=0.15), "w outside the PNSA's band (the PNSA saturates)")]
    ax2.set_ylim(lo, hi)
    ax1.set(xlabel="joint angle q_j [deg]", ylabel="joint torque [Nm]", title="torque against joint angle")
    ax2.set(xlabel="time t [s]", ylabel="joint torque [Nm]", title="over the cycle (same colours)")
    handles, labels = ax1.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    figure_legend(canvas.fig, handles + h2 + [h for h, _ in keys], labels + l2 + [t for _, t in keys], fontsize=8)
    canvas.fig.suptitle(f"PNSA as the spring of joint {_joint(outs[0])}: realised torque and reachable band")


# ---------------------------------------------------------------------------------------------- slider
def _slider_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    return Canvas(fig, fig.subplots(3, 1, sharex=True))


def _slider_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    axes = canvas.axes
    sched = out.tables["schedule"].frame
    for label in [x for x in LAW_NAMES if (sched.schedule == x).any()]:  # the co-optimised law where the spec asks for it
        s = sched[sched.schedule == label].sort_values("t")
        axes[0].plot(s.t, s.q_m, color=COLORS[label], ls=style.ls, label=style.label(LAW_NAMES[label]))
        axes[1].plot(s.t, s.slider_force, color=COLORS[label], ls=style.ls)
        axes[2].plot(s.t, s.slider_power_electrical, color=COLORS[label], ls=style.ls)
        axes[2].plot(s.t, s.slider_power, color=COLORS[label], ls=style.line(":"), lw=style.width(0.8, True))


def _slider_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    axes = canvas.axes
    axes[0].set(ylabel="slider position q_m [1]", title="slider position")
    axes[1].set(ylabel="holding force F_m [N]", title="slider force (21), along +q_m")
    axes[2].set(xlabel="time t [s]", ylabel="slider power [W]", title="slider drive power")
    handles, labels = axes[0].get_legend_handles_labels()
    extra = [] if len(outs) > 1 else [(key_line(ls="-"), "electrical (positive work / efficiency)"),
                                      (key_line(ls=":", lw=0.8), "mechanical F_m L0 dq_m/dt")]  # fmt: skip
    figure_legend(canvas.fig, handles + [h for h, _ in extra], labels + [t for _, t in extra], fontsize=8)
    canvas.fig.suptitle(f"PNSA slider of joint {_joint(outs[0])} over one cycle of the task")


# ------------------------------------------------------------------------------------------ comparison
def _comparison_make(outs: Sequence[StageOutput]) -> Canvas:
    fig = Figure(figsize=(10.0, 4.4), layout="constrained")
    return Canvas(fig, fig.subplots(1, 2))


def _comparison_plot(canvas: Canvas, out: StageOutput, style: Style) -> None:
    ax1, ax2 = canvas.axes
    comp = out.tables["comparison"].frame
    x = np.arange(len(comp))
    dx, wdt = style.offset(0.7)
    for i, o in enumerate(comp.option):
        ax1.bar(x[i] + dx, comp.C11.iloc[i], width=wdt, **style.bar(BAR_COLORS.get(o, "0.5")))
    ax2.bar(x + dx, comp.joint_energy, width=wdt, label=style.label("joint motor"), **style.bar("0.45"))
    ax2.bar(x + dx, comp.slider_energy, bottom=comp.joint_energy, width=wdt, label=style.label("slider drive (positive work)"),
            **style.bar("tab:orange"))  # fmt: skip
    canvas.ctx["names"] = [OPTION_NAMES.get(o, o) for o in comp.option]
    for key, values in (("C11", comp.C11), ("energy", comp.total_energy)):
        canvas.ctx.setdefault(key, []).append((x + dx, values.to_numpy(float), comp.option.to_numpy(str)))


def _clip(ax, bars, unit: str) -> None:
    """A linear axis up to 1.35 x the tallest bar other than 'no spring' (which dwarfs them all): a bar beyond
    the top is cut there and labelled with its value, so the options worth comparing stay readable."""
    others = [v for _, vals, opts in bars for v, o in zip(vals, opts, strict=True) if o != "none"]
    if not others:
        return
    top = 1.35 * max(others)
    ax.set_ylim(0.0, top)
    for xs, vals, _ in bars:
        for x, v in zip(xs, vals, strict=True):
            if v > top:
                ax.text(x, 0.97 * top, f"{v:.3g}\n(cut)", ha="center", va="top", fontsize=7)


def _comparison_finish(canvas: Canvas, outs: Sequence[StageOutput]) -> None:
    ax1, ax2 = canvas.axes
    names = canvas.ctx["names"]
    for ax in (ax1, ax2):
        ax.set_xticks(np.arange(len(names)), names, rotation=20, ha="right")
        ax.set_xlabel("option")
    _clip(ax1, canvas.ctx["C11"], "N^2 m^2 s")
    _clip(ax2, canvas.ctx["energy"], "J")
    ax1.set(ylabel="C (11) [N^2 m^2 s]", title="actuator effort, Schmit & Okada (11)")
    ax2.set(ylabel="electrical energy per cycle [J]", title="energy per cycle (stacked)")
    handles, labels = ax2.get_legend_handles_labels()
    figure_legend(canvas.fig, handles, labels, fontsize=8)
    co = any((out.tables["comparison"].frame.option == "cooptimised").any() for out in outs)
    canvas.fig.suptitle(f"PNSA spring of joint {_joint(outs[0])} against passive springs on the same trajectory"
                        + ("\n(the last option on its own, co-optimised trajectory; this joint's share only)" if co else ""))  # fmt: skip


def figures(outs: Sequence[StageOutput]) -> list[FigureDef]:
    """The three figures, or none where an emulation does not exist (emulation_realisable fails: its tables have no
    rows, and a figure would show numbers that are not there)."""
    if any(not len(out.tables["comparison"].frame) for out in outs):
        return []
    return [
        FigureDef("emulation_torque", _torque_make, _torque_plot, _torque_finish),
        FigureDef("emulation_slider", _slider_make, _slider_plot, _slider_finish),
        FigureDef("emulation_comparison", _comparison_make, _comparison_plot, _comparison_finish),
    ]


def draw(out: StageOutput) -> dict[str, Figure]:
    """Torque and band, slider law, and comparison bars."""
    return draw_single(figures([out]), out)


def overlay(a: StageOutput, b: StageOutput, labels: tuple[str, str] = ("A", "B")):
    return draw_overlay(figures, a, b, labels)
