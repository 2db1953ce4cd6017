"""Figures a reader can read (issue 17): every figure of the paper runs passes the visual checks of
tests/report/figcheck.py at its size, alone and overlaid with a second run; and each defect issue 17
lists has a regression test named after it, on the real tables or on tables built here to show it.
"""

from __future__ import annotations

import importlib

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from pnsa_cli.papers import braun2018
from pnsa_cli.report.figures import analytic, codesign, mechanism
from pnsa_cli.report.figures.common import SINGLE, draw_single, zoom_if_wide
from pnsa_cli.results import Metric, StageOutput, Table
from tests.report import figcheck

STAGES = {"braun": ("calibration", "analytic", "mechanism", "dynamics"), "schmit": ("task", "codesign", "spool")}

# The paper figure each reproduced figure names in its title.
PAPER_FIGURES = {
    "fig5c_positive_mechanism": "Fig. 5(c)",
    "fig6c_cam_mechanism": "Fig. 6(c)",
    "fig7_stance": "Fig. 7",
    "fig8_swing": "Fig. 8",
    "fig3_trajectories": "Fig. 3",
    "fig4_path": "Fig. 4",
    "fig5_springs_torques": "Fig. 5",
    "fig6_lambda": "Fig. 6",
    "fig7_constrained": "Fig. 7",
    "table2": "Table 2",
    "spool_yaw": "Fig. 9",
    "spool_shoulder": "Fig. 10",
    "spool_elbow": "Fig. 11",
    "calibration_targets": "Braun 2018",
    "analytic_stiffness": "C.5",
    "stiffness_at_origin": "C.5",
}

EXPECTED = {
    "calibration": {"calibration_targets"},
    "analytic": {"analytic_stiffness", "analytic_curves", "analytic_modes"},
    "mechanism": {"fig5c_positive_mechanism", "fig6c_cam_mechanism", "composite_family", "stiffness_at_origin", "bifurcation",
                  "motor_force", "datasheet"},
    "dynamics": {"step_responses", "sea_stability", "fig7_stance", "fig8_swing"},
    "task": {"task_waypoints"},
    "codesign": {"fig3_trajectories", "fig4_path", "fig5_springs_torques", "fig6_lambda", "fig7_constrained", "table2"},
    "spool": {"spool_yaw", "spool_shoulder", "spool_elbow"},
}


def _module(stage: str):
    return importlib.import_module(f"pnsa_cli.report.figures.{stage}")


def _outputs(paper_small, which: str):
    run = paper_small.braun if which == "braun" else paper_small.schmit
    return {stage: paper_small.stage(run, stage) for stage in STAGES[which]}


@pytest.fixture(scope="module")
def braun(paper_small):
    return _outputs(paper_small, "braun")


@pytest.fixture(scope="module")
def schmit(paper_small):
    return _outputs(paper_small, "schmit")


@pytest.fixture(scope="module")
def braun_b(braun_pair, paper_small):
    return {stage: paper_small.stage(braun_pair[1], stage) for stage in STAGES["braun"]}


@pytest.mark.parametrize("which", ["braun", "schmit"])
def test_every_figure_of_the_paper_runs_is_readable(which, request):
    outputs = request.getfixturevalue(which)
    problems = {}
    for stage, out in outputs.items():
        figs = _module(stage).draw(out)
        assert set(figs) == EXPECTED[stage], stage
        for name, fig in figs.items():
            width, height = fig.get_size_inches()
            found = figcheck.all_problems(fig, width, height, PAPER_FIGURES.get(name))
            if found:
                problems[name] = found
            plt.close(fig)
    assert not problems, problems


def _overlay_problems(outputs_a, outputs_b) -> dict[str, list[str]]:
    problems = {}
    for stage, a in outputs_a.items():
        drawn = _module(stage).overlay(a, outputs_b[stage], ("run-A", "run-B"))
        assert set(drawn.figures) == EXPECTED[stage] and drawn.only_a == drawn.only_b == []
        for name, fig in drawn.figures.items():
            width, height = fig.get_size_inches()
            found = figcheck.all_problems(fig, width, height, PAPER_FIGURES.get(name))
            styles = {ln.get_linestyle() for ax in fig.axes for ln in ax.get_lines() if np.size(ln.get_xdata()) > 2}
            if name not in ("table2", "calibration_targets", "sea_stability") and not {"--", "-"} <= styles:
                found.append(f"overlay draws no dashed and solid pair of curves (styles {styles})")
            keys = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
            if "A (dashed): run-A" not in keys or "B (solid): run-B" not in keys:
                found.append(f"no key naming the two runs (figure legends: {keys})")
            if found:
                problems[name] = found
            plt.close(fig)
    return problems


def test_every_overlay_of_two_braun_runs_is_readable_and_shows_both(braun, braun_b):
    assert not _overlay_problems(braun, braun_b)


def test_every_overlay_of_the_arm_run_with_itself_is_readable(schmit):
    assert not _overlay_problems(schmit, schmit)


# ----------------------------------------------------------------------------------------------
# The figure checks themselves: each one fails on the defect it is for


def _fig(w=4.0, h=3.0) -> tuple[Figure, plt.Axes]:
    fig = Figure(figsize=(w, h), layout="constrained")
    return fig, fig.add_subplot()


def test_checks_catch_a_title_off_the_canvas():
    fig, ax = _fig()
    ax.plot([0, 1], [0, 1])
    ax.set(xlabel="x [m]", ylabel="y [m]", title="a title much too long to fit above these small axes (Braun 2018)")
    assert any("runs off the canvas" in p for p in figcheck.all_problems(fig, 4.0, 3.0))


def test_checks_catch_a_legend_over_the_data():
    fig, ax = _fig()
    x = np.linspace(0, 1, 200)
    for k in range(6):
        ax.plot(x, 0.5 + 0.02 * k + 0 * x, label=f"curve {k} with a long label")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="t")
    ax.legend(loc="center")
    assert any("legend covers" in p for p in figcheck.all_problems(fig, 4.0, 3.0))


def test_checks_catch_a_legend_over_the_title():
    """The step responses' key, at the upper right, ran into the suptitle once its entries grew long."""
    fig = Figure(figsize=(6, 3), layout="constrained")
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 0], label="a long entry that makes the key wide, wider than the margin")
    ax.set(xlabel="x [m]", ylabel="y [m]")
    fig.suptitle("A suptitle that spans most of the width of this figure")
    fig.legend(loc="outside right upper")
    assert any("lies over the text 'A suptitle" in p for p in figcheck.all_problems(fig, 6, 3))


def test_checks_catch_empty_axes_missing_units_and_entries_for_nothing():
    fig = Figure(figsize=(6, 3), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot([0, 1, 2], [0, 1, 0], label="drawn")
    ax1.plot([], [], label="never drawn")
    ax1.set(xlabel="time", ylabel="y [m]", title="t")
    ax2.set(xlabel="x [m]", ylabel="y [m]")
    problems = figcheck.all_problems(fig, 6, 3)
    assert any("axes 1" in p and "is empty" in p for p in problems)
    assert any("'time' has no unit" in p for p in problems)
    assert any("'never drawn' names a curve with no data" in p for p in problems)


def test_checks_catch_several_curves_without_a_key_and_a_missing_figure_number():
    fig, ax = _fig()
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.plot([0, 1, 2], [1, 0, 1], ls="--")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="positive mechanism")
    problems = figcheck.all_problems(fig, 4, 3, "Fig. 5(c)")
    assert any("without a legend" in p for p in problems) and any("Fig. 5(c)" in p for p in problems)


# ----------------------------------------------------------------------------------------------
# Regressions, one per defect of issue 17's table


def test_step_responses_keep_vsa_sea_and_pnsa_stiffness_on_separate_axes(braun):
    fig = _module("dynamics").draw(braun["dynamics"])["step_responses"]
    axes = {ax.get_ylabel(): ax for ax in fig.axes}
    per_inertia = [label for label in axes if "[1/s$^2$]" in label]
    joint = [label for label in axes if "[Nm/rad]" in label]
    assert len(per_inertia) == 1 and len(joint) == 1 and not any("[1/s" in j for j in joint)
    # the PNSA's stiffness values are exactly the step table's pnsa rows, and only they are on the Nm/rad axes
    step = braun["dynamics"].tables["step"].frame
    (line,) = axes[joint[0]].get_lines()
    assert np.array_equal(line.get_ydata(), step[step.actuator == "pnsa"].stiffness.to_numpy())
    assert len(axes[per_inertia[0]].get_lines()) == 2
    assert fig.legends, "the actuators' key"
    assert fig._suptitle.get_text() not in {ax.get_title() for ax in fig.axes}


def test_motor_force_legend_sits_beside_the_curves(braun):
    fig = _module("mechanism").draw(braun["mechanism"])["motor_force"]
    figcheck.render(fig)
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.bbox.x1  # outside the axes: it can cover no curve
    assert not figcheck.legend_problems(fig)


def test_fig5c_limits_follow_the_exact_family_and_clip_the_analytic_curves(braun):
    out = braun["mechanism"]
    fig = _module("mechanism").draw(out)["fig5c_positive_mechanism"]
    cv = out.tables["curves"].frame
    exact = cv[(cv.model == "exact") & (cv.mechanism == "positive")].torque.abs().max()
    analytic_max = cv[(cv.model == "analytic") & (cv.mechanism == "positive") & (np.degrees(cv.q.abs()) <= 40)].torque.abs().max()
    assert analytic_max > 1.5 * exact  # the data that squashed the exact family
    lo, hi = fig.axes[0].get_ylim()
    assert hi == pytest.approx(1.08 * exact) and lo == pytest.approx(-1.08 * exact)
    for line in fig.axes[0].get_lines():
        y = np.asarray(line.get_ydata(), float)
        assert np.nanmax(np.abs(y), initial=0) <= hi + 1e-12, line.get_label()  # nothing drawn beyond the frame


def test_stiffness_axes_are_linear_so_curves_have_no_symlog_kinks(braun):
    for stage, name in (("analytic", "analytic_stiffness"), ("mechanism", "stiffness_at_origin")):
        fig = _module(stage).draw(braun[stage])[name]
        assert [ax.get_yscale() for ax in fig.axes] == ["linear"], name


def _stiffness_output(q_m: np.ndarray, k_a0: np.ndarray) -> StageOutput:
    frame = pd.DataFrame({"q_m": q_m, "k_I1": k_a0 + 10.0, "k_II1": np.full_like(q_m, -10.0), "k_a0": k_a0})
    return StageOutput(tables={"stiffness": Table(frame, {c: "" for c in frame.columns})}, metrics=[Metric("q_m0_analytic", 0.7)])


def test_a_stiffness_range_dwarfing_the_negative_part_gets_a_zoom_on_the_sign_change():
    q_m = np.linspace(0, 0.99, 100)
    k_a0 = -3.0 + 3.0 / 0.7 * q_m + 1e-3 * (1 - q_m) ** -3  # grows like (1 - q_m)^-3 to ~1e3
    figs = {"wide": analytic._stiffness_make([]), "narrow": analytic._stiffness_make([])}
    for kind, canvas in figs.items():
        out = _stiffness_output(q_m, k_a0 if kind == "wide" else np.clip(k_a0, None, 10.0))
        analytic._stiffness_plot(canvas, out, SINGLE)
        analytic._stiffness_finish(canvas, [out])
    wide, narrow = figs["wide"].fig, figs["narrow"].fig
    insets = [ax for ax in figcheck.all_axes(wide) if ax.get_label() == "zoom"]
    assert len(insets) == 1 and not [ax for ax in figcheck.all_axes(narrow) if ax.get_label() == "zoom"]
    lo, hi = insets[0].get_ylim()
    assert lo < -3.0 < 0 < hi < 10  # the negative range and the sign change, not the (1 - q_m)^-3 growth
    assert not figcheck.all_problems(wide, *wide.get_size_inches())


def test_zoom_is_not_added_when_nothing_is_negative():
    fig, ax = _fig()
    ax.plot([0, 1], [1, 1000])
    assert zoom_if_wide(ax, np.array([1.0, 1000.0])) is None


def _draw_one(module, out: StageOutput, name: str) -> Figure:
    """One figure of a module, from an output holding only the tables that figure reads."""
    return draw_single([d for d in module.figures([out]) if d.name == name], out)[name]


def _minimal_output(modes: list[str], stable: list[bool], q_eq: list[float]) -> StageOutput:
    q_m = np.linspace(0, 0.9, len(modes))
    mn = pd.DataFrame({"q_m": q_m, "mode": modes, "q_eq": q_eq, "k_origin": np.where(stable, 1.0, -1.0), "k_eq": 1.0, "q_m0": 0.5,
                       "stable": stable})
    st = pd.DataFrame({"q_m": q_m, "k_a0": np.where(stable, 1.0, -1.0), "has_nontrivial": False, "q_eq": np.nan})
    return StageOutput(tables={"minimal": Table(mn, {c: "" for c in mn.columns}), "stiffness": Table(st, {c: "" for c in st.columns})})


def test_analytic_modes_draws_exactly_the_modes_the_table_gives():
    modes = ["unbounded"] * 3 + ["bounded_equilibria"] * 3 + ["stable_origin"] * 4
    stable = [False] * 6 + [True] * 4
    q_eq = [np.nan] * 3 + [0.3, 0.2, 0.1] + [0.0] * 4
    out = _minimal_output(modes, stable, q_eq)
    fig = _draw_one(analytic, out, "analytic_modes")
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    q_m = out.tables["minimal"].frame.q_m.to_numpy()
    drawn = lambda label: q_m[np.isfinite(np.asarray(lines[label].get_ydata(), float))]  # noqa: E731
    assert np.array_equal(drawn("origin, stable (mode I)"), q_m[6:])
    assert np.array_equal(drawn("origin, unstable"), q_m[:6])
    assert np.array_equal(drawn(r"$q^*_{\pm}$ stable, bounded (mode II)"), q_m[3:6])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "unstable origin, no bounded\nequilibrium (cubic model)" in labels
    assert not figcheck.label_problems(fig)
    # a table with one mode only: the legend names only that mode
    fig = _draw_one(analytic, _minimal_output(["stable_origin"] * 5, [True] * 5, [0.0] * 5), "analytic_modes")
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["origin, stable (mode I)"]


def test_analytic_modes_of_an_older_table_follow_the_sign_of_the_origin_stiffness(braun):
    mn = braun["analytic"].tables["minimal"].frame
    modes = analytic.minimal_modes(mn.drop(columns=[c for c in ("stable",) if c in mn.columns]).assign(mode="stiffness"))
    assert ((modes["mode"] == "stable_origin") == (mn.k_origin > 0)).all()


def _equilibria_output(beyond: bool) -> StageOutput:
    q = np.linspace(-1.0, 1.0, 21)
    cv = pd.DataFrame({"model": "exact", "mechanism": "positive", "q_m": 0.0, "q": q, "torque": -q, "stiffness": 1.0, "motor_force": 0.0,
                       "motor_force_modelled": True, "converged": True})
    q_m = np.array([0.0, 0.1, 0.2])
    rows = []
    for sweep, steps in (("static", [-1, -1, -1]), ("down", [2, 1, 0]), ("up", [3, 4, 5])):
        for s, qm in zip(steps, q_m if sweep != "down" else q_m[::-1], strict=True):
            far = beyond and qm == 0.0
            rows.append({"q_m": qm, "q_eq": np.nan if far else 0.3, "stiffness": 1.0, "stable": True, "branch": "positive", "sweep": sweep,
                         "step": s, "jumped": False, "beyond_range": far})
    eq = pd.DataFrame(rows)
    return StageOutput(
        tables={"curves": Table(cv, {c: "" for c in cv.columns}), "equilibria": Table(eq, {c: "" for c in eq.columns})},
        metrics=[Metric("mode_switch_down", 0.1), Metric("mode_switch_up", 0.2)],
    )


def _bifurcation(out: StageOutput) -> Figure:
    return _draw_one(mechanism, out, "bifurcation")


def test_equilibria_beyond_the_modelled_range_are_marked_at_its_edge_not_drawn_as_equilibria():
    fig = _bifurcation(_equilibria_output(beyond=True))
    ax = fig.axes[0]
    edge = 57.29577951308232
    marks = [ln for ln in ax.get_lines() if ln.get_label().startswith("beyond modelled range")]
    assert len(marks) == 1 and np.allclose(marks[0].get_ydata(), edge) and set(marks[0].get_xdata()) == {0.0}
    for ln in ax.get_lines():
        if ln in marks or ln.get_transform() != ax.transData:
            continue
        y = np.asarray(ln.get_ydata(), float)
        assert not np.any(np.isclose(y, edge)), ln.get_label()  # no equilibrium drawn at the range's edge


def test_an_older_equilibria_table_with_the_edge_as_q_eq_is_read_as_beyond_range():
    eq = pd.DataFrame({"q_eq": [0.3, 1.0, -1.0, 0.999]})
    assert mechanism.equilibria_beyond(eq, 1.0).tolist() == [False, True, True, False]


def test_bifurcation_says_when_the_sweeps_coincide_and_that_the_hysteresis_is_one_grid_step(braun):
    fig = _module("mechanism").draw(braun["mechanism"])["bifurcation"]
    eq = braun["mechanism"].tables["equilibria"].frame
    down = eq[eq.sweep == "down"].groupby("q_m").q_eq.last()
    up = eq[eq.sweep == "up"].groupby("q_m").q_eq.last()
    both = down.index.intersection(up.index)
    coincide = np.allclose(down[both], up[both], atol=1e-4)
    m = {x.name: x.value for x in braun["mechanism"].metrics}
    step = np.median(np.diff(np.sort(down.index.to_numpy())))
    text = fig._suptitle.get_text() + " " + fig.axes[0].get_title()
    if coincide:
        assert "coincide" in text and "hysteresis" not in fig._suptitle.get_text()
        if np.isclose(m["mode_switch_hysteresis"], step):
            assert "one slider grid step" in text
    else:
        assert "hysteresis" in fig._suptitle.get_text()
    # the synthetic sweeps of _equilibria_output coincide, their switch is one 0.1 step apart
    fig = _bifurcation(_equilibria_output(beyond=False))
    assert "coincide" in fig._suptitle.get_text() and "one slider grid step" in fig.axes[0].get_title()


def test_fig4_names_waypoints_at_the_same_place_together(schmit):
    wp = schmit["codesign"].tables["waypoints"].frame
    labels = [name for name, *_ in codesign.waypoint_labels(wp)]
    assert "p1 = p5" in labels and "p1" not in labels and "p5" not in labels
    fig = _module("codesign").draw(schmit["codesign"])["fig4_path"]
    texts = [t.get_text().strip() for t in fig.axes[0].texts]
    assert sorted(texts) == sorted(labels)


def test_calibration_targets_title_fits(braun):
    fig = _module("calibration").draw(braun["calibration"])["calibration_targets"]
    figcheck.render(fig)
    assert not figcheck.text_problems(fig)
    assert "Braun 2018" in fig._suptitle.get_text()


def test_datasheet_figure_keeps_the_curves_and_leaves_the_numbers_to_the_report(braun):
    fig = _module("mechanism").draw(braun["mechanism"])["datasheet"]
    assert len(fig.axes) == 2 and all(ax.axison for ax in fig.axes)
    assert not [t for ax in fig.axes for t in ax.texts]  # no text panel of numbers


def test_paper_reference_lines_come_from_the_papers_module(braun):
    fig = _module("mechanism").draw(braun["mechanism"])["stiffness_at_origin"]
    c5 = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith(braun2018.K_ORIGIN_MIN.source)]
    assert len(c5) == 1 and np.allclose(c5[0].get_ydata(), braun2018.K_ORIGIN_MIN.value)
