"""Drivetrain energy and closed-loop validation (issue 25) through the stages: the drive table against the drive
model of the trajectory table, the joule objective against a direct quadrature and in Table 2's order, and the
validate stage's MuJoCo runs against their predictions (nominal) and under perturbations."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pnsa_cli.robot.drivetrain import Drive, drive_energy, joule_weights
from tests.conftest import REPO, run_main
from tests.rederive import rederive
from tests.stages.test_checks import check, stage_outputs

SPECS = REPO / "tests" / "specs"
DRIVE = {"ratio": 50.0, "torque_constant": 0.05, "resistance": 0.8, "rotor_inertia": 2.0e-5, "efficiency": 0.9, "continuous_torque": 0.1}


def _pendulum(changes: dict | None = None, stages=("codesign",)) -> dict:
    data = yaml.safe_load((SPECS / "pendulum_drives.yaml").read_text())
    data["stages"] = list(stages)
    for path, value in (changes or {}).items():
        node = data
        *parents, leaf = path.split(".")
        for p in parents:
            node = node[p]
        node[leaf] = value
    return data


@pytest.fixture(scope="module")
def pendulum_codesign():
    return stage_outputs(_pendulum())["codesign"]


def test_the_drive_table_is_the_drive_model_of_the_trajectory_table(pendulum_codesign):
    """Every design's energy, copper loss and currents again from its trajectory samples and quadrature weights."""
    traj, drive = pendulum_codesign.tables["trajectory"].frame, pendulum_codesign.tables["drive"].frame
    d = Drive(DRIVE["ratio"], DRIVE["torque_constant"], DRIVE["resistance"], DRIVE["rotor_inertia"], efficiency=DRIVE["efficiency"],
              continuous_torque=DRIVE["continuous_torque"])  # fmt: skip
    metrics = {m.name: m.value for m in pendulum_codesign.metrics}
    for (design, trajectory), rows in traj.groupby(["design", "trajectory"]):
        rows = rows.sort_values("t")
        e = drive_energy([d], rows.qd.to_numpy()[:, None], rows.qdd.to_numpy()[:, None], rows.u.to_numpy()[:, None], rows.weight.to_numpy())
        got = drive[(drive.design == design) & (drive.trajectory == trajectory)].iloc[0]
        assert got.energy == pytest.approx(e.total_energy, rel=1e-12) and got.rms_current == pytest.approx(e.rms_current[0], rel=1e-12)
        assert metrics[f"energy_{design}_{trajectory}"] == pytest.approx(e.total_energy, rel=1e-12)
        assert got.mean_power == pytest.approx(e.total_energy / 2.0, rel=1e-12)  # the period is 2 s
    assert check({"codesign": pendulum_codesign}, "codesign", "motor_rating").status in ("pass", "fail")


def test_a_motor_above_its_rating_fails_and_names_it():
    out = stage_outputs(_pendulum({"robot.drives.all.continuous_torque": 1e-3}))
    c = check(out, "codesign", "motor_rating")
    assert c.status == "fail" and "pivot" in c.message and c.value > 1.0


def test_the_joule_objective_is_its_quadrature_and_keeps_table2_order():
    """Schmit & Okada's arm at low resolution with one drive model on every joint: the joule designs' objective is
    sum_i R_i/(k_t,i n_i)^2 int u_i^2 dt of their own trajectory table (u with the rotors' n^2 J_m qdd), and C (11)
    orders Table 2's designs as under the effort objective (none > linear > nonlinear on each trajectory)."""
    data = yaml.safe_load((SPECS / "schmit_small.yaml").read_text())
    data["stages"] = ["codesign"]
    data["robot"]["drives"] = {"all": {"ratio": 100.0, "torque_constant": 0.05, "resistance": 0.5, "rotor_inertia": 1e-5}}
    out = {}
    for objective in ("effort", "joule"):
        data["codesign"]["objective"] = objective
        out[objective] = stage_outputs(copy.deepcopy(data))["codesign"]
    m = {k: {x.name: x.value for x in o.metrics} for k, o in out.items()}
    c = joule_weights([Drive(100.0, 0.05, 0.5, 1e-5)] * 3)
    traj = out["joule"].tables["trajectory"].frame
    for (design, trajectory), rows in traj.groupby(["design", "trajectory"]):
        direct = sum(c[j - 1] * float(g.weight @ g.u**2) for j, g in rows.groupby("joint"))
        assert m["joule"][f"objective_{design}_{trajectory}"] == pytest.approx(direct, rel=1e-9)
    for obj in ("effort", "joule"):
        for trajectory in ("initial", "optimal"):
            C = [m[obj][f"cost_{d}_{trajectory}"] for d in ("none", "linear", "nonlinear")]
            assert C[0] > C[1] > C[2], (obj, trajectory, C)
    # the optimum of what it minimises: the joule design's copper loss is below the effort design's, on that design's drives
    effort_traj = out["effort"].tables["trajectory"].frame
    sel = effort_traj[(effort_traj.design == "nonlinear") & (effort_traj.trajectory == "optimal")]
    rotor = 100.0**2 * 1e-5  # what the effort design's u lacks of the joule objective's dynamics
    loss = sum(c[j - 1] * float(g.weight @ (g.u + rotor * g.qdd) ** 2) for j, g in sel.groupby("joint"))
    assert m["joule"]["objective_nonlinear_optimal"] <= loss * (1 + 1e-6)


def test_joule_needs_drives_with_resistance():
    data = _pendulum({"codesign.objective": "joule"})
    data["robot"]["drives"]["all"]["resistance"] = 0.0
    r_spec = SPECS / "pendulum_drives.yaml"
    from pnsa_cli.errors import SpecError

    with pytest.raises(SpecError, match="resistance 0"):
        stage_outputs(data)
    assert r_spec.is_file()


@pytest.mark.slow  # MuJoCo: two designs x four samples of a 2 s pendulum cycle (~3 s), figures included
def test_validate_the_pendulum_in_mujoco(tmp_path):
    """Nominal: the simulated robot follows the plan (feedforward and PD), needs the predicted torque (C (11) to 1e-6)
    and the predicted energy (1e-5, rotors included); perturbed, the saving is what the summary table says."""
    r = run_main("run", SPECS / "pendulum_drives.yaml", "--out", tmp_path / "runs", "-q")
    assert r.code == 0, r.stderr
    run = Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())
    summary = pd.read_parquet(run / "validate" / "summary.parquet")
    nominal = summary[summary["sample"] == 0]
    np.testing.assert_allclose(nominal.simulated_C, nominal.predicted_C, rtol=1e-6)
    np.testing.assert_allclose(nominal.simulated_energy, nominal.predicted_energy, rtol=1e-5)
    assert (nominal.tracking_peak < 1e-3).all()
    assert len(summary) == 2 * 4 and (summary[summary["sample"] > 0].link_mass.abs() <= 0.1).all()
    checks = pd.read_parquet(run / "validate" / "checks.parquet").set_index("check")
    assert checks.loc["nominal_tracking", "status"] == "pass"
    assert rederive(run) == []
    assert {"validate_saving.png", "validate_tracking.png"} <= {p.name for p in (run / "validate" / "figures").iterdir()}


@pytest.mark.slow
def test_a_saving_that_does_not_survive_fails_the_verdict():
    """The same design built 40-60 % lighter than designed: the spring, sized for the nominal weight, now over-compensates.
    With w close to u0 the saving is (1 + m) int u0 w - int w^2 / 2, about (1 + 2 m) of the predicted one, near zero at
    m = -0.5, and saving_retained fails with the median it found."""
    data = _pendulum({"validate.perturbations": {"samples": 3, "seed": 5, "link_mass": [-0.6, -0.4], "spring": 0.05}},
                     stages=("codesign", "validate"))  # fmt: skip
    out = stage_outputs(data)
    c = check(out, "validate", "saving_retained")
    assert c.status == "fail" and c.value < 0.8 and "in the median of 3 perturbed samples" in c.message
