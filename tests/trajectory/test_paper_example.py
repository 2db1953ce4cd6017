"""The Section 5 example: Table 1 task, fitted arm masses reproduce Table 2's no-spring initial column."""

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from pnsa_cli.robot.model import Robot
from pnsa_cli.trajectory.cost import TrajectoryCost
from pnsa_cli.trajectory.hermite_traj import time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.paper_example import (
    TABLE1,
    TABLE2_NO_SPRING_INITIAL,
    fit_schmit_arm,
    mean_abs,
    table1_windows,
)

REF = Path(__file__).resolve().parents[1] / "reference"
URDF = Path(__file__).resolve().parents[2] / "specs" / "robots" / "schmit2012-arm.urdf"


def _rows(name):
    with open(REF / name) as fh:
        first = fh.readline()
        assert first.startswith("# source: Schmit & Okada 2012, Table")
        return list(csv.DictReader(fh))


def test_table1_constants_match_reference_csv():
    rows = _rows("schmit2012_table1.csv")
    assert [r["name"] for r in rows] == [n for n, *_ in TABLE1]
    for r, (_, t1, t2, p) in zip(rows, TABLE1, strict=False):
        assert (float(r["t1_s"]), float(r["t2_s"])) == (t1, t2)
        assert np.array([float(r[k]) for k in ("x_cm", "y_cm", "z_cm")]) / 100 == pytest.approx(p, abs=1e-15)


def test_fitted_masses_reproduce_table2_no_spring_initial_column():
    rows = {(r["trajectory"], r["design"]): r for r in _rows("schmit2012_table2.csv")}
    paper = np.array([float(rows["initial", "none"][k]) for k in ("u1_Nm", "u2_Nm", "u3_Nm")])
    assert paper == pytest.approx(TABLE2_NO_SPRING_INITIAL)
    fit = fit_schmit_arm()
    assert fit.achieved == pytest.approx(paper, rel=1e-9)
    p = fit.params
    # physically plausible: positive masses, COM inside each link, cylinder inertias positive definite
    assert min(p.m1, p.m2, p.m3) > 0 and 0 < p.h2 < p.l2 and 0 < p.h3 < p.l3


def test_fit_is_converged_in_the_quadrature():
    # mean |u| has kinks; doubling the report grid moves the fitted masses by < 1e-4 relative
    a, b = fit_schmit_arm(), fit_schmit_arm(n_t=800)
    for m in ("m1", "m2", "m3"):
        assert getattr(a.params, m) == pytest.approx(getattr(b.params, m), rel=1e-4)


def test_shipped_urdf_holds_the_fitted_numbers():
    text = URDF.read_text()
    fit = fit_schmit_arm()
    masses = [float(v) for v in re.findall(r'<mass value="([^"]+)"', text)]
    assert masses == pytest.approx([fit.params.m1, fit.params.m2, fit.params.m3], rel=1e-8)
    robot = Robot.from_urdf_file(URDF)
    # the shipped file, loaded from disk, gives the Table 2 column on an independent quadrature grid
    g = time_grid(20.0, 40, 16)
    X = initial_trajectory(table1_windows(robot), g)
    r = TrajectoryCost(robot, g, None).evaluate(X, gradient=False)
    assert r.mean_abs_u == pytest.approx(TABLE2_NO_SPRING_INITIAL, rel=2e-3)
    assert mean_abs(r.u0, r.weights) == pytest.approx(r.mean_abs_u)


def test_every_waypoint_is_reachable_with_margin():
    robot = Robot.from_urdf_file(URDF)
    W = table1_windows(robot)
    assert len(W) == 5
    assert W[0].q_bar == pytest.approx(W[4].q_bar)
    # inside the joint limits strictly, so the optimiser has room
    for w in W:
        assert np.all(w.q_bar > robot.q_lower) and np.all(w.q_bar < robot.q_upper)
