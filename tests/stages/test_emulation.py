"""The emulation stage end to end (issue 15), at reduced resolution, on a design that is neither paper's:
the paper PNSA as the parallel spring of an inverted pendulum (0.3 kg at 0.25 m above the pivot, so
the spring that holds it up has positive stiffness, which the PNSA's leaf supplies).

What is checked against an independent computation: C (11) of the passive rows from the trajectory
table itself, the spool row against the codesign stage's own cost, the linear row as the weighted
least-squares optimum (no other affine spring does better), the slider speed against finite
differences of the stored q_m(t), the slider's net work over a closed conservative cycle (zero), and
the auto offset as a zero of the spring.
"""

from __future__ import annotations

import copy

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pnsa_cli.report.figures import emulation as emulation_figures
from pnsa_cli.stages.codesigned import spring_function
from tests.conftest import REPO
from tests.report import figcheck
from tests.stages.test_checks import check, stage_outputs

INVERTED = (REPO / "specs" / "robots" / "pendulum.urdf").read_text().replace(
    'xyz="0 0 -0.25"', 'xyz="0 0 0.25"').replace('<mass value="1"/>', '<mass value="0.3"/>').replace('xyz="0 0 -0.5"', 'xyz="0 0 0.5"')


def _data(urdf) -> dict:
    return {
        "name": "inverted-pendulum-pnsa",
        "stages": ["emulation"],
        "actuator": {
            "leaf": {"L0": 0.077, "E": 200.0e9, "I": 11.6e-12}, "extension_spring": {"k_e": 1360.0, "F_e0": 70.0},
            "cam": {"R": 0.016, "r": 0.006, "k_c": 21900.0}, "a": 0.0873, "e": 0.425,
        },
        "mechanism": {"q_m_max": 0.9},
        "robot": {"urdf": str(urdf), "end_effector": "end_effector"},
        "task": {"period": 3.0, "periodic": True, "waypoints": [
            {"name": "low", "t": [0.0, 0.5], "joints": [-0.35]},
            {"name": "high", "t": [1.5, 2.0], "joints": [0.4]},
            {"name": "back", "t": [3.0, 3.0], "joints": [-0.35]},
        ]},
        "codesign": {"time_intervals": 12, "spring_intervals": 4, "max_iterations": 20, "lambda_sweep": [0.2],
                     "spring_range": [[-1.0, 1.0]]},
        "emulation": {"joint": "pivot", "transmission": {"ratio": 1.0, "joint_offset": "auto"}, "map_q_points": 41,
                      "map_q_m_points": 8, "schedule_points": 17, "program_intervals": 12},
    }  # fmt: skip


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("robot") / "inverted-pendulum.urdf"
    path.write_text(INVERTED)
    return path


@pytest.fixture(scope="module")
def pendulum(urdf):
    return stage_outputs(_data(urdf))


def _rows(out):
    return out["emulation"].tables["comparison"].frame.set_index("option")


def _law(out, label="emulation"):
    s = out["emulation"].tables["schedule"].frame
    return s[s.schedule == label].sort_values("t")


def test_the_pnsa_delivers_the_inverted_pendulums_spring(pendulum):
    for name in ("emulation_residual", "exact_torque", "schedule_continuous", "stable_branch", "programmable_not_worse"):
        assert check(pendulum, "emulation", name).status == "pass", name
    emu = _law(pendulum)
    assert np.max(np.abs(emu.residual)) < 1e-6  # Nm, of a spring that reaches 0.35 Nm
    assert emu.reachable.all() and emu.stable.all()
    assert check(pendulum, "emulation", "exact_torque").value <= 1e-6
    rows = _rows(pendulum)
    assert set(rows.verdict) == {"pass", "reference"}
    # a schedule of the joint angle is a conservative spring: over a closed cycle the slider's net work is nil
    assert abs(rows.loc["emulation", "slider_work_net"]) <= 1e-9 * rows.loc["emulation", "slider_energy"]


def test_passive_rows_are_the_cost_of_their_torques(pendulum):
    cd = pendulum["codesign"].tables["trajectory"].frame
    traj = cd[(cd.design == "nonlinear") & (cd.trajectory == "optimal")].sort_values("t")
    rows = _rows(pendulum)
    # (11) from the trajectory table's own samples and quadrature weights
    assert rows.loc["none", "C11"] == pytest.approx(0.5 * np.sum(traj.weight * traj.u0**2), rel=1e-12)
    assert rows.loc["spool", "C11"] == pytest.approx(0.5 * np.sum(traj.weight * traj.u**2), rel=1e-9)
    cost = {m.name: m.value for m in pendulum["codesign"].metrics}
    assert rows.loc["spool", "C11"] == pytest.approx(cost["cost_nonlinear_optimal"], rel=1e-9)
    # the emulation meets w to 1e-7 Nm, so its C is the spool's
    assert rows.loc["emulation", "C11"] == pytest.approx(rows.loc["spool", "C11"], rel=1e-5)
    # the nonlinear spring minimises C + lambda R with R >= 0 = R of a line: never worse than the best line
    assert rows.loc["spool", "C11"] <= rows.loc["linear", "C11"] < rows.loc["none", "C11"]


def test_the_linear_row_is_the_best_affine_spring(pendulum):
    cd = pendulum["codesign"].tables["trajectory"].frame
    traj = cd[(cd.design == "nonlinear") & (cd.trajectory == "optimal")]
    m = {x.name: x.value for x in pendulum["emulation"].metrics}
    a, b = m["linear_spring_offset"], m["linear_spring_slope"]

    def C(a, b):
        return 0.5 * np.sum(traj.weight * (traj.u0 - a - b * traj.q) ** 2)

    assert _rows(pendulum).loc["linear", "C11"] == pytest.approx(C(a, b), rel=1e-12)
    for da, db in ((1e-3, 0), (-1e-3, 0), (0, 1e-3), (0, -1e-3)):
        assert C(a + da, b + db) > C(a, b)


def test_slider_speed_is_the_time_derivative_of_the_stored_position(pendulum):
    for label in ("emulation", "programmable"):
        s = _law(pendulum, label)
        t, q_m = s.t.to_numpy(), s.q_m.to_numpy()
        fd = np.gradient(q_m, t)
        inner = slice(5, -5)
        scale = np.max(np.abs(s.q_m_dot))
        # Gauss samples are uneven; a second-order difference is good to a few per cent of the peak speed
        assert np.max(np.abs(fd[inner] - s.q_m_dot.to_numpy()[inner])) <= 0.05 * scale, label
        assert s.slider_speed.to_numpy() == pytest.approx(0.077 * s.q_m_dot.to_numpy(), rel=1e-12)


def test_auto_offset_sits_where_the_spring_vanishes(pendulum):
    m = {x.name: x.value for x in pendulum["emulation"].metrics}
    w = spring_function(pendulum["codesign"], "nonlinear", "optimal", 1)
    assert abs(float(w(np.array([m["joint_offset"]]))[0])) < 1e-10
    # and the PNSA angle is zero there: q = n_t (q_j - q_j0)
    nodes = pendulum["emulation"].tables["nodes"].frame
    assert np.allclose(nodes.q, nodes.q_joint - m["joint_offset"], atol=1e-15)


def test_the_programmable_law_beats_the_spool_in_effort_and_pays_in_slider_energy(pendulum):
    rows = _rows(pendulum)
    assert rows.loc["programmable", "C11"] < 0.5 * rows.loc["spool", "C11"]
    assert rows.loc["programmable", "slider_energy"] > rows.loc["emulation", "slider_energy"]


def test_a_speed_limit_binds_the_programmable_law(urdf, pendulum):
    free = _rows(pendulum).loc["programmable", "peak_slider_speed"]
    limit = 0.5 * free
    assert _rows(pendulum).loc["emulation", "peak_slider_speed"] < limit  # the start is feasible
    out = stage_outputs(_data(urdf), {"limits.slider_speed": limit})
    rows = _rows(out)
    assert rows.loc["programmable", "peak_slider_speed"] <= limit * (1 + 1e-6)
    assert check(out, "emulation", "slider_speed_limit").status == "pass"  # the fixed spring's schedule
    law = check(out, "emulation", "programmable_slider_speed_limit")  # the optimised law's own
    assert law.status == "pass" and law.value == pytest.approx(rows.loc["programmable", "peak_slider_speed"], rel=1e-12)
    assert check(out, "emulation", "programmable_converged").status == "pass"
    assert rows.loc["programmable", "objective"] <= rows.loc["emulation", "objective"]
    assert rows.loc["programmable", "C11"] > _rows(pendulum).loc["programmable", "C11"]  # the bound costs effort


def test_an_unreachable_spring_fails_the_verdict(urdf):
    out = stage_outputs(_data(urdf), {"emulation.transmission.joint_offset": 0.0, "emulation.transmission.preload": 0.3})
    res = check(out, "emulation", "emulation_residual")
    assert res.status == "fail" and res.value > 0.1
    assert _rows(out).loc["emulation", "verdict"] == "fail"


def test_auto_offset_without_a_zero_is_a_failed_check_naming_the_field(urdf, pendulum):
    """Issue 22 (emulation-auto-offset-outside-the-spring): whether the co-designed spring meets the preload is known
    only after the co-design, so it is the design's outcome (a failed `emulation_realisable`, a complete run), not a
    spec error; the emulation's tables keep their columns and have no rows, and there is no metric and no figure."""
    out = stage_outputs(_data(urdf), {"emulation.transmission.preload": 5.0})["emulation"]
    assert [(c.name, c.status) for c in out.checks] == [("emulation_realisable", "fail")]
    assert "emulation.transmission.joint_offset" in out.checks[0].message and "5 Nm" in out.checks[0].message
    for name, table in out.tables.items():
        assert not len(table.frame), name
        made = pendulum["emulation"].tables[name]
        assert table.frame.dtypes.to_dict() == made.frame.dtypes.to_dict() and table.units == made.units, name
    assert not out.metrics
    assert emulation_figures.draw(out) == {}


@pytest.mark.slow  # every figure drawn twice and checked pixel by pixel
def test_the_emulation_figures_are_readable_alone_and_overlaid(urdf, pendulum):
    other = stage_outputs(copy.deepcopy(_data(urdf)), {"emulation.slider_energy_weight": 0.05})
    figs = emulation_figures.draw(pendulum["emulation"])
    assert set(figs) == {"emulation_torque", "emulation_slider", "emulation_comparison"}
    drawn = emulation_figures.overlay(pendulum["emulation"], other["emulation"], ("mu = 0", "mu = 0.05"))
    problems = {}
    for name, fig in [*figs.items(), *((f"overlay {k}", f) for k, f in drawn.figures.items())]:
        found = figcheck.all_problems(fig, *fig.get_size_inches())
        if found:
            problems[name] = found
        plt.close(fig)
    assert not problems, problems


@pytest.fixture(scope="module")
def cooptimised(urdf):
    return stage_outputs(_data(urdf), {"emulation.co_optimise": True})


def test_co_optimising_the_trajectory_adds_a_row_no_worse_for_the_robot(cooptimised, pendulum):
    rows = _rows(cooptimised)
    assert list(rows.index) == ["none", "linear", "spool", "emulation", "programmable", "cooptimised"]
    assert rows.loc["cooptimised", "trajectory"] == "co-optimised" and set(rows.trajectory[:-1]) == {"co-design"}
    # the fixed-trajectory rows are the same as without co_optimise
    base = _rows(pendulum)
    for o in base.index:
        assert rows.loc[o, "C11"] == pytest.approx(base.loc[o, "C11"], rel=1e-12), o
    # one joint: the robot's C (11) is the joint's
    np.testing.assert_allclose(rows.C11_robot, rows.C11, rtol=1e-12)
    for name in ("cooptimised_not_worse", "cooptimise_converged"):
        assert check(cooptimised, "emulation", name).status == "pass", name
    # no slider-energy weight in this spec: the objective is the robot's C (11)
    assert rows.loc["cooptimised", "C11_robot"] <= rows.loc["programmable", "C11_robot"]
    assert rows.loc["cooptimised", "objective"] == pytest.approx(rows.loc["cooptimised", "C11"], rel=1e-15)
    assert rows.loc["cooptimised", "verdict"] == "pass"
    # its law is stored along its own trajectory, which differs from the co-design's and keeps the task's windows
    co, prog = _law(cooptimised, "cooptimised"), _law(cooptimised, "programmable")
    assert co.t.size == prog.t.size and not np.allclose(co.q_joint, prog.q_joint)
    for t, q in ((0.25, -0.35), (1.75, 0.4)):
        k = int(np.argmin(np.abs(co.t - t)))
        assert co.q_joint.iloc[k] == pytest.approx(q, abs=1e-9)
    # C (11) of the stored row from its own samples (u = u0 - tau_j)
    assert rows.loc["cooptimised", "C11"] == pytest.approx(0.5 * np.sum(co.weight * co.actuator_torque**2), rel=1e-9)
    assert {m.name for m in cooptimised["emulation"].metrics} >= {"C11_cooptimised", "C11_robot_cooptimised", "cooptimise_iterations"}


@pytest.mark.slow  # every figure drawn and checked pixel by pixel
def test_the_figures_show_the_co_optimised_law(cooptimised):
    figs = emulation_figures.draw(cooptimised["emulation"])
    labels = [t.get_text() for t in figs["emulation_slider"].legends[0].get_texts()] if figs["emulation_slider"].legends else [
        line.get_label() for line in figs["emulation_slider"].axes[0].get_lines()]
    assert any("co-optimised" in s for s in labels), labels
    bars = [t.get_text() for t in figs["emulation_comparison"].axes[0].get_xticklabels()]
    assert any("trajectory" in s for s in bars), bars
    problems = {}
    for name, fig in figs.items():
        found = figcheck.all_problems(fig, *fig.get_size_inches())
        if found:
            problems[name] = found
        plt.close(fig)
    assert not problems, problems
