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


def calibration_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Calibration targets: wanted against achieved (no figure when nothing was calibrated)."""
    tg = out.tables["targets"].frame
    if tg.empty:
        return {}
    fig, ax = _figure(6.4, 0.6 + 0.5 * len(tg))
    y = np.arange(len(tg))
    rel = np.where(tg.wanted != 0, (tg.achieved - tg.wanted) / tg.wanted.abs().where(tg.wanted != 0, 1.0), tg.achieved)
    ax.barh(y, 100 * rel, color=np.where(tg.met, "tab:green", "tab:red"))
    ax.set_yticks(y, [f"{n}\n(wanted {w:.3g})" for n, w in zip(tg.target, tg.wanted, strict=True)])
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("achieved - wanted [% of wanted]")
    ax.set_title("Calibration of unstated geometry against reported figures (Braun 2018)")
    return {"calibration_targets": fig}


def _family_axes(ax, frame, model, mechanism, ls, label_prefix, cmap=plt.cm.viridis, label=True):
    sel = frame[(frame.model == model) & (frame.mechanism == mechanism)]
    levels = sorted(sel.q_m.unique())
    for i, (s, grp) in enumerate(sel.groupby("q_m", sort=True)):
        color = cmap(i / max(1, len(levels) - 1))
        ax.plot(
            np.degrees(grp.q),
            grp.torque,
            color=color,
            ls=ls,
            lw=1.4 if ls == "-" else 1.0,
            label=f"{label_prefix}$q_m$ = {s:.2f}" if label else None,
        )


def mechanism_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Figs. 5(c), 6(c)-like curves, composite family, stiffness at the origin, bifurcation, motor force."""
    cv = out.tables["curves"].frame
    figs: dict[str, Figure] = {}
    q_lim = 40.0  # the analytic (small-deflection) curves are drawn only where they are meant to hold

    fig, ax = _figure()
    _family_axes(ax, cv, "exact", "positive", "-", "exact ")
    near = cv[np.degrees(cv.q.abs()) <= q_lim]
    _family_axes(ax, near, "analytic", "positive", "--", "", label=False)
    ax.plot([], [], "k--", label="analytic (22), |q| <= 40 deg")
    ax.set_xlabel("output deflection q [deg]")
    ax.set_ylabel(r"torque $f_I$ [Nm]")
    ax.set_title("Fig. 5(c): positive-stiffness mechanism, exact (solid) vs analytic (dashed)")
    ax.legend(fontsize=7, ncol=2)
    figs["fig5c_positive_mechanism"] = fig

    cam = out.tables["cam"].frame
    fig, ax = _figure()
    ax.plot(np.degrees(cam.q), cam.f_II, "k-", label=r"exact, $-dV/dq$ (energy-consistent)")
    ax.plot(np.degrees(cam.q), cam.f_II_printed, color="tab:orange", ls=":", label=r"printed moment $\frac{1}{2}k_c c^2 \sin 2\theta_2$")
    an = cv[(cv.model == "analytic") & (cv.mechanism == "negative") & (cv.q_m == cv.q_m.min()) & (np.degrees(cv.q.abs()) <= q_lim)]
    ax.plot(np.degrees(an.q), an.torque, "k--", label="analytic (26)")
    ax.set_xlabel("output deflection q [deg]")
    ax.set_ylabel(r"torque $f_{II}$ [Nm]")
    ax.set_title("Fig. 6(c): negative-stiffness cam mechanism")
    ax.legend(fontsize=8)
    figs["fig6c_cam_mechanism"] = fig

    fig, ax = _figure()
    _family_axes(ax, cv, "exact", "composite", "-", "")
    ax.axhline(0, color="0.4", lw=0.8)
    ax.set_xlabel("output deflection q [deg]")
    ax.set_ylabel(r"actuator torque $f_a = f_I + f_{II}$ [Nm]")
    ax.set_title("Composite PNSA torque-deflection family (exact models)")
    ax.legend(fontsize=7, ncol=2)
    figs["composite_family"] = fig

    st = out.tables["stiffness"].frame
    fig, ax = _figure()
    for model, ls in (("exact", "-"), ("analytic", "--")):
        sel = st[st.model == model]
        ax.plot(sel.q_m, sel.k_total, color="k", ls=ls, label=f"$k_a(0, q_m)$ {model}")
        ax.plot(sel.q_m, sel.k_positive, color="tab:blue", ls=ls, lw=0.9, label=f"leaf spring {model}")
    ax.axhline(0, color="0.4", lw=0.8)
    ax.axhline(-1.9, color="tab:red", ls=":", label="C.5: minimum -1.9 Nm/rad")
    metrics = {m.name: m.value for m in out.metrics}
    if "q_m0_exact" in metrics:
        ax.axvline(metrics["q_m0_exact"], color="tab:green", ls=":", label=f"exact $q_{{m0}}$ = {metrics['q_m0_exact']:.3f}")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel(r"slider position $q_m$ [-]")
    ax.set_ylabel("stiffness at the origin [Nm/rad] (symlog)")
    ax.set_title("Stiffness at the origin against slider position (C.5 range)")
    ax.legend(fontsize=7)
    figs["stiffness_at_origin"] = fig

    eq = out.tables["equilibria"].frame
    fig, ax = _figure()
    static = eq[eq.sweep == "static"]
    for stable, style in (
        (True, dict(ls="none", marker="o", ms=3, color="k", label="stable")),
        (False, dict(ls="none", marker="o", ms=3, mfc="none", color="0.5", label="unstable")),
    ):
        sel = static[static.stable == stable]
        ax.plot(sel.q_m, np.degrees(sel.q_eq), **style)
    for name, color in (("down", "tab:blue"), ("up", "tab:red")):
        sel = eq[eq.sweep == name].sort_values("step")
        ax.plot(sel.q_m, np.degrees(sel.q_eq), color=color, lw=1.5, label=f"quasi-static sweep {name}")
    ax.set_xlabel(r"slider position $q_m$ [-]")
    ax.set_ylabel("equilibrium deflection q* [deg]")
    ax.set_title("Bifurcation diagram and mode-switch hysteresis (Sec. III, V-B)")
    ax.legend(fontsize=8)
    figs["bifurcation"] = fig

    fig, ax = _figure()
    sel = cv[(cv.model == "exact") & (cv.mechanism == "positive")]
    for i, (s, grp) in enumerate(sel.groupby("q_m", sort=True)):
        ax.plot(np.degrees(grp.q), grp.motor_force, color=plt.cm.viridis(i / max(1, sel.q_m.nunique() - 1)), label=f"$q_m$ = {s:.2f}")
    ax.set_xlabel("output deflection q [deg]")
    ax.set_ylabel(r"static slider force $F_m$ (21) [N]")
    ax.set_title("Motor force to hold a deflection (zero at q = 0, C.6)")
    ax.legend(fontsize=7, ncol=2)
    figs["motor_force"] = fig

    dc = out.tables["datasheet_curves"].frame
    ds = out.tables["datasheet"].frame
    fig = Figure(figsize=(12.8, 4.0), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3, width_ratios=[1, 1, 0.9])
    for i, (s, grp) in enumerate(dc.groupby("q_m", sort=True)):
        color = plt.cm.plasma(i / max(1, dc.q_m.nunique() - 1))
        ax1.plot(np.degrees(grp.q), grp.torque, color=color, label=f"$q_m$ = {s:.2f}")
        ax2.plot(np.degrees(grp.q), grp.hold_force, color=color)
    ax1.set(xlabel="deflection q [deg]", ylabel="torque [Nm]", title="Torque-deflection at slider settings")
    ax2.set(xlabel="deflection q [deg]", ylabel="holding slider force [N]", title="Motor force to hold")
    ax1.legend(fontsize=7)
    text = "\n".join(f"{r.quantity}: {r.value:.4g} {'' if r.unit == '1' else r.unit}".rstrip() for r in ds.itertuples() if r.available)
    fig.suptitle("PNSA datasheet (after Grioli et al. 2015)")
    ax3.axis("off")  # a text panel inside the layout, so nothing falls outside the saved figure
    ax3.text(0.0, 0.5, text, transform=ax3.transAxes, fontsize=7, va="center")
    figs["datasheet"] = fig
    return figs


def dynamics_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Step responses, the SEA stability map against (15), and Fig. 7-, Fig. 8-like knee tasks."""
    figs: dict[str, Figure] = {}
    sp = out.tables["step"].frame
    fig = Figure(figsize=(9.6, 4.0), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for name, color in (("vsa", "tab:blue"), ("sea", "tab:orange"), ("pnsa", "tab:green")):
        sel = sp[sp.actuator == name]
        ax1.plot(sel.t, np.degrees(sel.q), color=color, label=f"{name.upper()} output q")
        ax1.plot(sel.t, np.degrees(sel.equilibrium), color=color, ls="--", lw=0.9)
        ax2.plot(sel.t, sel.stiffness, color=color, label=name.upper())
    ax1.set(xlabel="time [s]", ylabel="angle [deg] (dashed: equilibrium)", title="Equilibrium step")
    ax2.set(xlabel="time [s]", ylabel="stiffness (VSA, SEA per unit inertia [1/s^2]; PNSA [Nm/rad])", title="Stiffness")
    ax1.legend(fontsize=8)
    fig.suptitle("Step responses: VSA (9), SEA (14), PNSA slider step through the bifurcation")
    figs["step_responses"] = fig

    sea = out.tables["sea_stability"].frame
    fig, ax = _figure()
    for case, marker in (("free", "o"), ("contact", "s")):
        sel = sea[sea.case == case]
        ax.loglog(sel.k_max_printed, sel.k_max_computed, marker, mfc="none", label=f"{case}: (15)" if case == "free" else f"{case}: (16)")
    lims = [sea[["k_max_printed", "k_max_computed"]].min().min(), sea[["k_max_printed", "k_max_computed"]].max().max()]
    ax.plot(lims, lims, "k-", lw=0.8, label="computed = printed")
    ax.set_xlabel(r"printed bound on $k_d^*$ [1/s$^2$]")
    ax.set_ylabel(r"largest stable $k_d^*$ from eigenvalues/passivity [1/s$^2$]")
    ax.set_title("SEA stability limits vs the printed bounds (15), (16)")
    ax.legend(fontsize=8)
    figs["sea_stability"] = fig

    tk = out.tables["tasks"].frame
    for task, title, name in (
        ("stance", "Fig. 7 analogue: stabilisation (stance) task", "fig7_stance"),
        ("swing", "Fig. 8 analogue: swing task", "fig8_swing"),
    ):
        sel = tk[tk.task == task]
        fig = Figure(figsize=(9.6, 6.0), layout="constrained")
        axes = fig.subplots(2, 2)
        axes[0, 0].plot(sel.t, np.degrees(sel.q), "k")
        axes[0, 0].set(xlabel="time [s]", ylabel="joint angle q [deg]")
        axes[0, 1].plot(sel.t, sel.q_m, "tab:blue")
        axes[0, 1].set(xlabel="time [s]", ylabel=r"slider $q_m$ [-]")
        if task == "stance":
            valid = sel[sel.stiffness_valid]
            axes[1, 0].plot(valid.t, valid.stiffness_estimate, "tab:green")
            axes[1, 0].set(xlabel="time [s]", ylabel="stiffness estimate M/q [Nm/rad]")
        else:
            axes[1, 0].plot(sel.t, sel.torque, "tab:green")
            axes[1, 0].set(xlabel="time [s]", ylabel="actuator torque [Nm]")
        axes[1, 1].plot(sel.t, sel.power, "tab:red", label="electrical")
        axes[1, 1].plot(sel.t, sel.power_mechanical, "tab:red", ls=":", label="mechanical at the slider")
        axes[1, 1].set(xlabel="time [s]", ylabel="motor power [W]")
        axes[1, 1].legend(fontsize=8)
        fig.suptitle(title)
        figs[name] = fig
    return figs


_DESIGN_COLORS = {"none": "tab:gray", "linear": "tab:blue", "nonlinear": "tab:red"}


def codesign_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Figs. 3-7 of Schmit & Okada 2012 and Table 2 as bars."""
    figs: dict[str, Figure] = {}
    tr = out.tables["trajectory"].frame
    wp = out.tables["waypoints"].frame
    joints = sorted(tr.joint.unique())

    fig = Figure(figsize=(9.6, 2.4 * len(joints)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(joints), 1, sharex=True))
    for ax, j in zip(axes, joints, strict=True):
        for w in wp.itertuples():
            ax.axvspan(w.t1, max(w.t2, w.t1 + 0.05), color="0.85")
        sel = tr[(tr.joint == j) & (tr.design == "none") & (tr.trajectory == "initial")]
        ax.plot(sel.t, np.degrees(sel.q), "k--", label="initial")
        for d in ("none", "linear", "nonlinear"):
            sel = tr[(tr.joint == j) & (tr.design == d) & (tr.trajectory == "optimal")]
            ax.plot(sel.t, np.degrees(sel.q), color=_DESIGN_COLORS[d], label=f"optimal, {d} spring")
        ax.set_ylabel(f"$q_{j}$ [deg]")
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=7, ncol=4)
    fig.suptitle("Fig. 3: joint trajectories (grey: stop windows of Table 1)")
    figs["fig3_trajectories"] = fig

    path = out.tables["path"].frame
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    sel = path[(path.design == "none") & (path.trajectory == "initial")]
    ax.plot(sel.x, sel.y, sel.z, "k--", lw=1, label="initial")
    sel = path[(path.design == "nonlinear") & (path.trajectory == "optimal")]
    ax.plot(sel.x, sel.y, sel.z, color="tab:red", lw=1.5, label="optimal (nonlinear springs)")
    ax.scatter(wp.x, wp.y, wp.z, color="k", s=20)
    for w in wp.itertuples():
        ax.text(w.x, w.y, w.z, f" {w.name}", fontsize=8)
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="Fig. 4: end-effector path")
    ax.legend(fontsize=8)
    figs["fig4_path"] = fig

    sp = out.tables["springs"].frame
    nodes = out.tables["nodes"].frame
    fig = Figure(figsize=(9.6, 2.6 * len(joints)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(joints), 2))
    for row, j in zip(axes, joints, strict=True):
        sel = sp[(sp.joint == j) & (sp.design == "nonlinear") & (sp.trajectory == "optimal")]
        row[0].plot(np.degrees(sel.q), -sel.w, color="tab:red")
        y_rows = nodes[(nodes.vector == "Y") & (nodes.joint == j) & (nodes.design == "nonlinear") & (nodes.trajectory == "optimal")]
        n_nodes = len(y_rows) // 2  # Y holds (f_j, s_j dq) per node (25)
        for qn in np.linspace(sel.q.min(), sel.q.max(), max(2, n_nodes)):
            row[0].axvline(np.degrees(qn), color="0.6", ls="--", lw=0.7)
        row[0].set(xlabel=f"$q_{j}$ [deg]", ylabel=f"restoring torque $-w_{j}$ [Nm]")
        tsel = tr[(tr.joint == j) & (tr.design == "nonlinear") & (tr.trajectory == "optimal")]
        row[1].plot(tsel.t, tsel.w, color="tab:red", label="spring w")
        row[1].plot(tsel.t, tsel.u, color="tab:blue", label="actuator u")
        row[1].plot(tsel.t, tsel.u0, color="k", lw=0.8, label="total u0 = u + w")
        row[1].set(xlabel="time [s]", ylabel=f"joint {j} torque [Nm]")
    axes[0, 1].legend(fontsize=7)
    fig.suptitle("Fig. 5: spring restoring torques (dashed: nodes) and joint torque decomposition")
    figs["fig5_springs_torques"] = fig

    lam = out.tables["lambda_sweep"].frame
    fig, ax = _figure()
    for i, (value, grp) in enumerate(lam.groupby("lambda", sort=True)):
        ax.plot(np.degrees(grp.q), -grp.w, color=plt.cm.viridis(i / max(1, lam["lambda"].nunique() - 1)), label=f"$\\lambda$ = {value:g}")
    ax.set(
        xlabel=f"$q_{int(lam.joint.iloc[0])}$ [deg]",
        ylabel="restoring torque -w [Nm]",
        title="Fig. 6: nonlinearity tuned by the curvature penalty",
    )
    ax.legend(fontsize=8)
    figs["fig6_lambda"] = fig

    if "constrained_spring" in out.tables:
        cs_all = out.tables["constrained_spring"].frame
        pts_all = out.tables["stiffness_points"].frame
        kinds = [k for k in ("fixed", "co-optimised") if (cs_all.trajectory == k).any()]
        fig = Figure(figsize=(6.4 * len(kinds), 4.0), layout="constrained")
        axes = np.atleast_1d(fig.subplots(1, len(kinds), sharey=True))
        for ax, kind in zip(axes, kinds, strict=True):
            cs, pts = cs_all[cs_all.trajectory == kind], pts_all[pts_all.trajectory == kind]
            ax.plot(np.degrees(cs.q), -cs.w_unconstrained, color="0.6", label="unconstrained")
            ax.plot(np.degrees(cs.q), -cs.w, color="k", label="with stiffness bounds")
            span = 0.08 * (cs.q.max() - cs.q.min())
            for p in pts.itertuples():
                qq = np.array([p.q - span, p.q + span])
                style = dict(color="tab:red", ls="-.") if p.active else dict(color="tab:blue", ls=":")
                ax.plot(np.degrees(qq), -(p.w - p.stiffness * (qq - p.q)) * 1.0, **style)
            ax.plot([], [], color="tab:red", ls="-.", label="active constraint (tangent)")
            ax.plot([], [], color="tab:blue", ls=":", label="inactive constraint (tangent)")
            title = (
                "Fig. 7: spring with local stiffness constraints"
                if kind == "fixed"
                else "Beyond Fig. 7: trajectory co-optimised with the bounds"
            )
            ax.set(xlabel="q [deg]", ylabel="restoring torque -w [Nm]", title=title)
            ax.legend(fontsize=8)
        figs["fig7_constrained"] = fig

    t2 = out.tables["table2"].frame
    fig = Figure(figsize=(9.6, 3.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(joints)))
    labels = [f"{d}\n{t}" for t in ("initial", "optimal") for d in ("none", "linear", "nonlinear")]
    for ax, j in zip(axes, joints, strict=True):
        sel = (
            t2[t2.joint == j]
            .set_index(["trajectory", "design"])
            .loc[[(t, d) for t in ("initial", "optimal") for d in ("none", "linear", "nonlinear")]]
        )
        x = np.arange(len(sel))
        ax.bar(x - 0.2, sel.mean_abs_u, 0.4, label="pnsa", color="tab:red")
        if sel.has_paper_value.all():
            ax.bar(x + 0.2, sel.paper_mean_abs_u, 0.4, label="Schmit 2012", color="0.6")
        ax.set_xticks(x, labels, fontsize=6)
        ax.set_ylabel(f"mean |u{j}| [Nm]")
    axes[0].legend(fontsize=7)
    fig.suptitle("Table 2: mean absolute actuator torque per design")
    figs["table2"] = fig
    return figs


def spool_figures(out: StageOutput, spec) -> dict[str, Figure]:
    """Figs. 9-11 analogues: target torque and realised torque, and the two spool outlines, per joint."""
    figs: dict[str, Figure] = {}
    pr, va = out.tables["profiles"].frame, out.tables["validation"].frame
    for k, joint in enumerate(va.joint.unique()):
        fig = Figure(figsize=(9.6, 4.0), layout="constrained")
        ax1, ax2 = fig.subplots(1, 2)
        sel = va[va.joint == joint]
        ax1.plot(np.degrees(sel.q), sel.target_torque, "k-", label="designed spring w")
        ax1.plot(np.degrees(sel.q), sel.realised_torque, "tab:red", ls="--", label="spool pair (forward model)")
        ax1.set(xlabel="joint angle q [deg]", ylabel="spring torque [Nm]", title="torque profile")
        ax1.legend(fontsize=8)
        for label, color in (("variable", "tab:blue"), ("constant", "tab:orange")):
            s = pr[(pr.joint == joint) & (pr.spool == label)]
            ax2.plot(1e3 * s.x, 1e3 * s.y, color=color, label=f"{label}-torque spool contact curve")
        ax2.plot(0, 0, "k+")
        ax2.set_aspect("equal")
        ax2.set(xlabel="x [mm]", ylabel="y [mm]", title="spool outlines (body frame)")
        ax2.legend(fontsize=8)
        fig.suptitle(f"Fig. {9 + k}: realisation of the spring of joint {joint} (Schmit 2012, Sec. 6)" if k < 3 else f"joint {joint}")
        figs[f"spool_{joint}"] = fig
    return figs
