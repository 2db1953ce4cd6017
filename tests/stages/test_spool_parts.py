"""Parts to make (issue 26) through the spool stage: a machinist's checks with `spool.cable`, the solids with
`spool.part`, each check driven to fail by a design a builder could bring, and the run's verdict re-derived
from its tables and STL files (tests/rederive.py)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from tests.conftest import REPO, run_main
from tests.rederive import rederive
from tests.stages.test_checks import check, stage_outputs

SPECS = REPO / "tests" / "specs"
CABLE = {"diameter": 0.0015, "bend_radius": 0.005, "friction": 0.002}  # a 1.5 mm steel cable over guide pulleys
PART = {"bore": {"diameter": 0.008, "key": "flat"}}


def _arm(cable=CABLE, part=None, limits=None) -> dict:
    data = yaml.safe_load((SPECS / "schmit_small.yaml").read_text())
    data["spool"]["cable"] = dict(cable)
    if part is not None:
        data["spool"]["part"] = copy.deepcopy(part)
    data["limits"] = limits or {}
    data["stages"] = ["codesign", "spool"]
    return data


@pytest.fixture(scope="module")
def cable_only():
    return stage_outputs(_arm())


def test_a_cable_brings_the_machinists_checks_and_they_pass_on_the_paper_arm(cable_only):
    names = {c.name: c for c in cable_only["spool"].checks}
    for name in ("wrap_convex", "no_self_intersection", "friction_torque_error", "cable_bend_radius"):
        assert names[name].status == "pass", names[name].message
    assert "part_section" not in names and not [f for f in cable_only["spool"].files if f.endswith((".step", ".stl"))]
    fr = cable_only["spool"].tables["friction"].frame
    assert set(fr.joint) == {"yaw", "shoulder", "elbow"} and (fr.clamp_ratio <= 1.0).all()


def test_friction_at_an_eyelet_fails_and_says_where(cable_only):
    """The same spools with the cable over a polished eyelet (mu = 0.15) instead of a pulley: capstan friction moves
    the joint torque by far more than 1 % of its peak (a pulley's mu = 0.002 passes), naming the joint and the angle."""
    out = stage_outputs(_arm(cable={**CABLE, "friction": 0.15}))
    c = check(out, "spool", "friction_torque_error")
    assert c.status == "fail" and c.value > 10 * check(cable_only, "spool", "friction_torque_error").value
    assert c.message.startswith("joint ") and "at q = " in c.message and "with q increasing" in c.message or "with q decreasing" in c.message


def test_a_bend_radius_over_the_tightest_wrap_fails_and_says_where(cable_only):
    tight = check(cable_only, "spool", "cable_bend_radius").value
    out = stage_outputs(_arm(cable={**CABLE, "bend_radius": 1.5 * tight}))
    c = check(out, "spool", "cable_bend_radius")
    assert c.status == "fail" and c.value == pytest.approx(tight) and "spool at phi = " in c.message and " mm (below" in c.message


@pytest.mark.slow  # build123d: ~4 s to import, ~15 s for the arm's six spools and three pairs
def test_the_paper_arm_parts_are_solids_that_match_the_synthesis(tmp_path):
    """Through the CLI: STEP and STL of every spool, the pair assemblies, the section and watertightness checks, a
    wall check that fails on the elbow's anchor pocket at 1 mm (a print's three perimeters, the spools' thinnest
    wall is 0.45 mm there), the preview figure of a joint's parts, and a verdict that is its tables'."""
    from pnsa_cli.report.figures import spool as spool_figures
    from pnsa_cli.tracking import store

    spec = tmp_path / "arm.yaml"
    data = _arm(part=PART, limits={"min_wall": 0.001})
    data["robot"]["urdf"] = str(REPO / "specs" / "robots" / "schmit2012-arm.urdf")
    spec.write_text(yaml.safe_dump(data))
    r = run_main("run", spec, "--out", tmp_path / "runs", "-q", "--no-figures")
    assert r.code == 0, r.stderr
    run = Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip())
    folder = run / "spool"
    for joint in ("yaw", "shoulder", "elbow"):
        for name in ("variable.step", "variable.stl", "constant.step", "constant.stl", "pair.step", "pair.stl"):
            assert (folder / f"{joint}_{name}").stat().st_size > 10_000, (joint, name)
    checks = pd.read_parquet(folder / "checks.parquet").set_index("check")
    assert checks.loc["part_section", "status"] == "pass" and checks.loc["part_section", "value"] < 5e-6  # measured 1.6e-6 m
    assert checks.loc["stl_watertight", "status"] == "pass"
    wall = checks.loc["wall_thickness"]
    assert wall.status == "fail" and wall.message.startswith("elbow") and "anchor pocket" in wall.message and 3e-4 < wall.value < 1e-3
    assert rederive(run) == []
    notes = json.loads((folder / "stage.json").read_text())["notes"]
    assert any(n.startswith("Parts: cable 1.5 mm") for n in notes)
    assert np.isfinite(checks.value).all()
    # the preview, drawn from the stored STL files as `pnsa report` does
    out, _ = store.load_stage_folder(folder)
    figs = spool_figures.draw(out)
    assert {f"parts_{j}" for j in ("yaw", "shoulder", "elbow")} <= set(figs)
    axes = figs["parts_elbow"].axes
    assert len(axes) == 3 and all(len(ax.collections) == 1 for ax in axes) and axes[0].get_xlabel() == "x [mm]"
