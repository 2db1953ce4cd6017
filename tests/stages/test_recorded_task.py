"""A recorded motion as the task, end to end through `pnsa run` (issue 24), at reduced co-design resolution.

Two specs:
* the knee gait cycle of specs/examples (Bovi et al. 2011: flexion in degrees, the knee moment per kg of body mass with
  the opposite sign convention, a # preamble), its measured torque replacing the inverse dynamics;
* the Mini Cheetah's 2-joint leg (hip and knee pitch) moving through a recording written here in degrees, run twice:
  carrying a 2 kg payload at its foot during [0.8, 2.0] s (node times), and bare.
What the tables must hold, each against a number computed here from the file, the spec or the robot:
- the run completes; codesign/table2 has Table 2's three designs, each on the trajectory "given";
- task/recording and task/payloads hold the file's and the spec's values in SI and the URDF's signs (degrees to
  radians, the torque times -1 and times the body mass);
- the trajectory table's u0 of the measured joint is the recording's torque spline: at the samples it is off the
  recorded torque by the fit's own reported RMS (codesign/recording_fit), and it is the same smoothing spline that
  fit_samples makes of task/recording's torque on the co-design's grid;
- with the payload, u0 inside the window exceeds the bare run's by the payload's share of the inverse dynamics, and
  nothing outside it; at a sample it is, in sign and size, the static torque of Robot.with_payload (a slow motion: the
  payload's weight dominates its inertia);
- every limit-type verdict check re-derives from the tables (tests/rederive.py).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pnsa_cli.robot.model import Robot
from pnsa_cli.trajectory.hermite_traj import time_grid
from pnsa_cli.trajectory.recorded import fit_samples
from pnsa_cli.trajectory.task_dynamics import TimeSpline
from tests.conftest import REPO, run_main
from tests.rederive import rederive

KNEE_CSV = REPO / "specs" / "examples" / "data" / "knee-gait-bovi2011.csv"
BODY_MASS = 68.5  # kg, the example's
LEG_URDF = REPO / "specs" / "robots" / "mini-cheetah-leg.urdf"
LEG_T, LEG_NT = 4.0, 20  # s; Delta t = 0.2 s, so [0.8, 2.0] s are node times
PAYLOAD = {"name": "box", "t": [0.8, 2.0], "mass": 2.0, "com": [0.02, 0.01, -0.03], "inertia": [0.004, 0.005, 0.003, 0.0004, -0.0003, 0.0002]}


def _knee_spec(folder: Path) -> Path:
    spec = {
        "name": "knee-recorded-small",
        "robot": {"urdf": str(REPO / "specs" / "robots" / "knee.urdf"), "end_effector": "end_effector"},
        "task": {"period": 1.1, "body_mass": BODY_MASS,
                 "trajectory": {"file": str(KNEE_CSV), "angles": "deg", "scale": {"knee_torque": -1.0}}},
        "codesign": {"time_intervals": 25, "gauss_points": 3, "spring_intervals": 6, "lambda_nonlinear": 0.001},
    }  # fmt: skip
    path = folder / "knee.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return path


KNEE_DRIVE = {"ratio": 50.0, "torque_constant": 0.1, "resistance": 0.2, "rotor_inertia": 1.0e-4, "efficiency": 0.9, "continuous_torque": 1.0}


def _knee_drive_spec(folder: Path, objective: str) -> Path:
    """The knee with an electric drive (a 50:1 gearbox, its rotor's n^2 J_m = 0.25 kg m^2 at the knee) and an objective."""
    spec = yaml.safe_load(_knee_spec(folder).read_text())
    spec["name"] = f"knee-drive-{objective}"
    spec["robot"]["drives"] = {"knee": KNEE_DRIVE}
    spec["codesign"]["objective"] = objective
    path = folder / f"knee-{objective}.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return path


def _leg_recording(folder: Path) -> Path:
    """A slow gait-like swing of the leg [deg], every 0.05 s over the 4 s cycle, with a # preamble."""
    t = np.linspace(0.0, LEG_T, 81)
    w = 2 * np.pi / LEG_T
    hip = np.degrees(0.3 * np.sin(w * t))
    knee = np.degrees(1.2 + 0.4 * np.sin(w * t + 0.7))
    lines = ["# a recorded swing of the leg, degrees", "t,hip,knee", *(f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(t, hip, knee, strict=True))]
    path = folder / "leg-swing.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _leg_spec(folder: Path, payload: bool) -> Path:
    spec = {
        "name": f"leg-recorded-{'payload' if payload else 'bare'}",
        "robot": {"urdf": str(LEG_URDF), "end_effector": "end_effector"},
        "task": {"period": LEG_T, "trajectory": {"file": "leg-swing.csv", "angles": "deg"}, **({"payloads": [PAYLOAD]} if payload else {})},
        "codesign": {"time_intervals": LEG_NT, "gauss_points": 3, "spring_intervals": 4, "lambda_nonlinear": 0.01},
    }  # fmt: skip
    path = folder / f"leg-{'payload' if payload else 'bare'}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def _run(spec: Path, out: Path) -> Path:
    r = run_main("run", spec, "--out", out, "-q", "--no-figures")
    assert r.code == 0, r.stderr
    return Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recorded")
    _leg_recording(folder)
    out = folder / "runs"
    return {
        "knee": _run(_knee_spec(folder), out),
        "payload": _run(_leg_spec(folder, True), out),
        "bare": _run(_leg_spec(folder, False), out),
    }


def _table(run: Path, stage: str, name: str) -> pd.DataFrame:
    return pd.read_parquet(run / stage / f"{name}.parquet")


def _knee_file() -> pd.DataFrame:
    return pd.read_csv(KNEE_CSV, comment="#", skipinitialspace=True)


@pytest.mark.parametrize("name", ["knee", "payload", "bare"])
def test_the_run_completes_with_table2s_three_designs_on_the_given_motion(runs, name):
    run = runs[name]
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["status"] == "complete"
    assert {s: e["status"] for s, e in manifest["stages"].items()} == {"task": "complete", "codesign": "complete"}
    t2 = _table(run, "codesign", "table2")
    assert set(t2.trajectory) == {"given"}
    assert sorted(t2.design.unique()) == ["linear", "none", "nonlinear"]
    assert len(t2) == 3 * t2.joint.nunique()
    # the springs take torque off the given motion: C (11) none > linear > nonlinear (the metrics)
    costs = {r.metric: r.value for r in pd.read_parquet(run / "metrics.parquet").itertuples()}
    assert costs["cost_none_given"] > costs["cost_linear_given"] > costs["cost_nonlinear_given"]


@pytest.mark.parametrize("name", ["knee", "payload", "bare"])
def test_the_verdict_checks_rederive_from_the_tables(runs, name):
    checks = _table(runs[name], "codesign", "checks")
    assert {"effort_limit", "velocity_limit", "joint_range"} <= set(checks.check)  # the limit checks are there to re-derive
    assert rederive(runs[name]) == []


def test_the_knee_recording_is_tabled_in_SI_and_the_urdfs_signs(runs):
    f = _knee_file()
    rec = _table(runs["knee"], "task", "recording").sort_values("t")
    np.testing.assert_allclose(rec.t.to_numpy(), f.cycle.to_numpy() / 100.0 * 1.1, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(rec.q.to_numpy(), np.radians(f.knee.to_numpy()), rtol=1e-14)
    np.testing.assert_allclose(rec.torque.to_numpy(), -BODY_MASS * f.knee_torque.to_numpy(), rtol=1e-14)
    assert rec.column.all()
    assert _table(runs["knee"], "task", "payloads").empty


def test_the_measured_knee_torque_is_u0_and_is_off_the_recording_by_the_fits_rms(runs):
    run = runs["knee"]
    rec = _table(run, "task", "recording").sort_values("t")
    fit = _table(run, "codesign", "recording_fit").iloc[0]
    assert bool(fit.torque_measured)
    traj = _table(run, "codesign", "trajectory")
    t_rec, tau = rec.t.to_numpy(), rec.torque.to_numpy()
    for design, g in traj.groupby("design"):
        g = g.sort_values("t")
        # u0 between the report grid's samples, at the recording's times (linear interpolation on a ~0.3 ms grid)
        u0_at = np.interp(t_rec, g.t.to_numpy(), g.u0.to_numpy())
        resid = u0_at - tau
        rms = float(np.sqrt(np.mean(resid**2)))
        # interpolating the report grid (and holding its first and last sample to t = 0 and T) moves the RMS by 2 %
        assert rms == pytest.approx(fit.torque_rms, rel=0.05), design
        assert np.abs(resid).max() <= 1.05 * fit.torque_max_abs, design
        assert fit.torque_rms < 0.01 * np.abs(tau).max()  # and the spline is close to the data: < 1 % of the peak moment
    # the very spline: fit_samples of task/recording's torque on the co-design's grid (T, N_t, Gauss points of the spec)
    grid = time_grid(1.1, 25, 3)
    spline = TimeSpline(1.1, 25, fit_samples(t_rec, tau, grid, periodic=True).nodes)
    g = traj[traj.design == "none"]
    np.testing.assert_allclose(g.u0.to_numpy(), spline(g.t.to_numpy())[:, 0], rtol=1e-10, atol=1e-10 * np.abs(tau).max())
    # the motion's fit too: q of the trajectory at the samples is off the recording by the fit's reported RMS
    q_at = np.interp(t_rec, g.t.to_numpy(), g.q.to_numpy())
    assert float(np.sqrt(np.mean((q_at - rec.q.to_numpy()) ** 2))) == pytest.approx(fit.rms, rel=0.05)


def test_the_leg_recording_and_payload_are_tabled_in_SI(runs):
    run = runs["payload"]
    rec = _table(run, "task", "recording")
    t = np.linspace(0.0, LEG_T, 81)
    w = 2 * np.pi / LEG_T
    for joint, q in ((1, 0.3 * np.sin(w * t)), (2, 1.2 + 0.4 * np.sin(w * t + 0.7))):
        sel = rec[rec.joint == joint].sort_values("t")
        np.testing.assert_allclose(sel.t.to_numpy(), t, rtol=1e-15)
        np.testing.assert_allclose(sel.q.to_numpy(), q, rtol=1e-12, atol=1e-14)  # degrees in the file, radians here
        assert sel.torque.isna().all()  # no torque column: the inverse dynamics give it
    p = _table(run, "task", "payloads")
    assert len(p) == 1
    row = p.iloc[0]
    assert row["name"] == "box" and (row.t0, row.t1, row.mass) == (0.8, 2.0, 2.0)
    assert [row.com_x, row.com_y, row.com_z] == PAYLOAD["com"]
    assert [row[k] for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")] == PAYLOAD["inertia"]


@pytest.fixture(scope="module")
def leg_u0(runs):
    """The no-spring design's trajectory table of both leg runs, joint by joint: (t, q, qd, qdd, u0 with, u0 without)."""
    out = {}
    for name in ("payload", "bare"):
        traj = _table(runs[name], "codesign", "trajectory")
        traj = traj[traj.design == "none"].sort_values(["joint", "t"])
        out[name] = {c: traj[c].to_numpy().reshape(2, -1).T for c in ("t", "q", "qd", "qdd", "u0")}
    np.testing.assert_array_equal(out["payload"]["t"], out["bare"]["t"])
    np.testing.assert_array_equal(out["payload"]["q"], out["bare"]["q"])  # the same recording, the same fit
    return out["payload"], out["bare"]


def test_the_payload_adds_its_inverse_dynamics_inside_its_window_and_nothing_outside(leg_u0):
    loaded, bare = leg_u0
    t = loaded["t"][:, 0]
    inside = (t >= 0.8) & (t <= 2.0)
    assert inside.sum() > 50 and (~inside).sum() > 50
    du = loaded["u0"] - bare["u0"]
    np.testing.assert_array_equal(du[~inside], 0.0)
    robot = Robot.from_urdf_file(LEG_URDF)
    heavy = robot.with_payload(PAYLOAD["mass"], PAYLOAD["com"], PAYLOAD["inertia"])
    q, qd, qdd = (loaded[c][inside] for c in ("q", "qd", "qdd"))
    expected = heavy.inverse_dynamics(q, qd, qdd) - robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(du[inside], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_the_payloads_share_is_its_static_weight_torque_in_sign_and_size(leg_u0):
    """At a sample in the window, the effort the payload adds is Robot.with_payload's static torque at that q: the
    motion is slow (4 s), so its weight (2 kg x 9.81 m/s^2 at 0.38 m) outweighs its inertia."""
    loaded, bare = leg_u0
    t = loaded["t"][:, 0]
    k = int(np.argmin(np.abs(t - 1.4)))  # mid-window
    robot = Robot.from_urdf_file(LEG_URDF)
    heavy = robot.with_payload(PAYLOAD["mass"], PAYLOAD["com"], PAYLOAD["inertia"])
    q, zero = loaded["q"][k], np.zeros(2)
    static = heavy.inverse_dynamics(q, zero, zero)[0] - robot.inverse_dynamics(q, zero, zero)[0]
    du = loaded["u0"][k] - bare["u0"][k]
    assert np.all(np.abs(static) > 0.5)  # N m: a weight's torque on both joints, not a rounding
    assert np.all(np.sign(du) == np.sign(static)), (du, static)
    np.testing.assert_allclose(du, static, rtol=0.10)
    # and the effort grows by it: |u0| with the payload is |u0| bare plus the weight's torque, where both push one way
    same_way = np.sign(bare["u0"][k]) == np.sign(static)
    assert np.all(np.abs(loaded["u0"][k][same_way]) > np.abs(bare["u0"][k][same_way]) + 0.9 * np.abs(static[same_way]))


def test_the_payload_moves_the_springs(runs):
    springs = {n: _table(runs[n], "codesign", "springs") for n in ("payload", "bare")}
    a, b = (s[s.design == "nonlinear"].sort_values(["joint", "q"]).w.to_numpy() for s in (springs["payload"], springs["bare"]))
    assert np.abs(a - b).max() > 0.1 * np.abs(b).max()


def test_the_knee_recording_file_is_what_the_paper_lists():
    """The example's data (Bovi et al. 2011, every 2 % of the cycle): 51 rows, 0 to 100 %, flexion within the URDF's
    knee range [-0.1, 1.3] rad."""
    f = _knee_file()
    assert list(f.columns) == ["cycle", "knee", "knee_torque"]
    assert len(f) == 51 and f.cycle.iloc[0] == 0.0 and f.cycle.iloc[-1] == 100.0
    assert np.all(np.diff(f.cycle) == 2.0)
    q = np.radians(f.knee)
    assert q.min() >= -0.1 and q.max() <= 1.3
    assert math.isclose(float(f.knee.iloc[0]), float(f.knee.iloc[-1]), abs_tol=1.0)  # a cycle: it ends where it began


@pytest.fixture(scope="module")
def drive_runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recorded-drives")
    return {o: _run(_knee_drive_spec(folder, o), folder / "runs") for o in ("effort", "joule")}


def test_regression_a_recorded_task_with_drives_completes_and_its_checks_rederive(drive_runs):
    """Regression (issue 24): stages/drives.py counted the energy saving from the ("initial", "none") design, which a
    recorded task does not have: every recorded spec with robot.drives ended in an internal error (KeyError)."""
    for run in drive_runs.values():
        drive = _table(run, "codesign", "drive")
        assert set(drive.trajectory) == {"given"} and len(drive) == 3
        assert "motor_rating" in set(_table(run, "codesign", "checks").check)
        assert rederive(run) == []


def test_regression_the_rotor_adds_to_the_measured_torque_under_the_joule_objective(drive_runs):
    """Regression (issue 24): under codesign.objective joule the rotors' n^2 J_m qdd are in the dynamics, but a measured
    joint's u0 stayed the recorded torque; the drive table then took the rotor's torque off a u that never had it, and
    the no-spring design on the same motion cost 1.3 J of copper instead of 2.5 J. Without springs the design and its
    drive do not depend on the objective, so every number of its drive row must agree between the two runs."""
    tables = {o: _table(r, "codesign", "trajectory") for o, r in drive_runs.items()}
    none = {o: t[t.design == "none"].sort_values("t") for o, t in tables.items()}
    rotor = KNEE_DRIVE["ratio"] ** 2 * KNEE_DRIVE["rotor_inertia"]  # n^2 J_m [kg m^2]
    np.testing.assert_array_equal(none["joule"].qdd.to_numpy(), none["effort"].qdd.to_numpy())
    np.testing.assert_allclose(none["joule"].u0.to_numpy(), none["effort"].u0.to_numpy() + rotor * none["effort"].qdd.to_numpy(),
                               rtol=1e-12, atol=1e-12 * none["joule"].u0.abs().max())  # fmt: skip
    assert (rotor * none["effort"].qdd.abs()).max() > 0.5 * none["effort"].u0.abs().max()  # the rotor matters here
    drives = {o: _table(r, "codesign", "drive").set_index("design") for o, r in drive_runs.items()}
    cols = ["energy", "energy_regen", "energy_no_regen", "joule_energy", "joint_work", "peak_current", "rms_current", "rms_motor_torque"]
    np.testing.assert_allclose(drives["joule"].loc["none", cols].to_numpy(float), drives["effort"].loc["none", cols].to_numpy(float), rtol=1e-9)
    # and the joule objective's springs spend less copper than the effort objective's (what it minimises)
    assert drives["joule"].loc["nonlinear", "joule_energy"] < drives["effort"].loc["nonlinear", "joule_energy"]
