"""Figures for people: stage tables in, matplotlib Figures out (never saved here).

Axes carry units; angles are shown in degrees where readers expect them; a figure that reproduces
one of the papers' names it in its title.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from pnsa_cli.tracking.store import StageOutput  # noqa: E402

plt.rcParams.update({"figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9})


def _figure(width: float = 6.4, height: float = 4.0) -> tuple[Figure, plt.Axes]:
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.add_subplot()


def analytic_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Stiffness at the origin against q_m, the torque-deflection family, and the minimal-model modes."""
    st = out.tables["stiffness"].frame
    figs: dict[str, Figure] = {}

    fig, ax = _figure()
    ax.plot(st.q_m, st.k_a0, color="k", lw=2, label=r"$k_a(0, q_m) = k_{I1} + k_{II1}$")
    ax.plot(st.q_m, st.k_I1, color="tab:blue", lw=1, ls="--", label=r"$k_{I1}(q_m)$ leaf spring (23)")
    ax.plot(st.q_m, st.k_II1, color="tab:red", lw=1, ls="--", label=r"$k_{II1}$ cam (27)")
    ax.axhline(0.0, color="0.4", lw=0.8)
    neg = st.k_a0 < 0
    ax.fill_between(st.q_m, st.k_a0.min(), 0, where=neg, color="tab:red", alpha=0.08, label="negative stiffness")
    metrics = {m.name: m.value for m in out.metrics}
    if "q_m0_analytic" in metrics:
        ax.axvline(metrics["q_m0_analytic"], color="tab:green", ls=":", label=f"$q_{{m0}}$ = {metrics['q_m0_analytic']:.3f}")
    ax.set_yscale("symlog", linthresh=max(1.0, float(np.abs(st.k_a0).min())))
    ax.set_xlabel(r"slider position $q_m$ [-]")
    ax.set_ylabel("stiffness at the origin [Nm/rad] (symlog)")
    ax.set_title("Stiffness at the origin vs slider position (Braun 2018, C.3, C.5)")
    ax.legend(loc="upper left")
    figs["analytic_stiffness"] = fig

    cv = out.tables["curves"].frame
    fig, ax = _figure()
    for i, (s, grp) in enumerate(cv.groupby("q_m", sort=True)):
        color = plt.cm.viridis(i / max(1, cv.q_m.nunique() - 1))
        ax.plot(np.degrees(grp.q), grp.f_a, color=color, label=f"$q_m$ = {s:.2f}")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("output deflection q [deg]")
    ax.set_ylabel(r"actuator torque $f_a$ [Nm]")
    ax.set_title("Small-deflection torque-deflection family, f_I (22) + f_II (26)")
    ax.legend(title="slider", fontsize=8)
    figs["analytic_curves"] = fig

    mn = out.tables["minimal"].frame
    fig, ax = _figure()
    two = mn["mode"] == "equilibrium"
    ax.plot(mn.q_m, np.zeros(len(mn)), color="0.6", ls="--", label="origin, unstable (mode II)")
    ax.plot(mn.q_m[~two], np.zeros(int((~two).sum())), color="k", lw=2, label="origin, stable (mode I)")
    ax.plot(mn.q_m[two], np.degrees(mn.q_eq[two]), color="tab:blue", lw=2, label=r"$q^*_{\pm}$ stable (mode II)")
    ax.plot(mn.q_m[two], -np.degrees(mn.q_eq[two]), color="tab:blue", lw=2)
    proto = st[st.has_nontrivial]
    ax.plot(proto.q_m, np.degrees(proto.q_eq), color="tab:orange", ls="-.", label="prototype cubic (22)+(26)")
    ax.plot(proto.q_m, -np.degrees(proto.q_eq), color="tab:orange", ls="-.")
    ax.set_xlabel(r"slider position $q_m$ [-]")
    ax.set_ylabel("equilibrium deflection [deg]")
    ax.set_title("Minimal PNSA: the two modes and the bifurcation (Braun 2018, Sec. III)")
    ax.legend(fontsize=8)
    figs["analytic_modes"] = fig
    return figs
