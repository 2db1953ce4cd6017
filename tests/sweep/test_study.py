"""`pnsa optimize` in this process: bad options exit 2 with one line each, the constraint Optuna sees, a small study
on the analytic stage (tests/sweep/doubles.py judges its designs: k_a(0, 0) >= 0 fails) whose infeasible trials are
infeasible to Optuna with their reasons kept, and whose rows have a sweep table's columns.

The study folder's journal is read back with Optuna itself, so what is tested is what a resumed study would load.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from pnsa_cli.sweep.executors import PointResult
from pnsa_cli.sweep.study import CONSTRAINT_ATTR, JOURNAL, parse_param, violation
from pnsa_cli.tracking import store
from tests.conftest import SMALL_SPEC, run_main
from tests.sweep.doubles import REGISTRY

PARAMS = ["--param", "actuator.cam.k_c=14000:30000", "--param", "actuator.a=0.02:0.034"]


def _study_dirs(out: Path) -> list[Path]:
    root = out / "sweeps"
    return sorted(root.iterdir()) if root.is_dir() else []


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--objective", "analytic.k_total_min"], "--param: give at least one --param path=lo:hi[:log]"),
        ([*PARAMS], "--objective: name the metric to optimise, stage.metric"),
        ([*PARAMS, "--objective", "analytic.k_total_min", "--trials", "0"], "--trials: must be >= 1 (got 0)"),
        ([*PARAMS, "--objective", "analytic.k_total_min", "--workers", "0"], "--workers: must be >= 1 (got 0)"),
        ([*PARAMS, "--objective", "analytic.k_total_min", "--sampler", "grid"], "--sampler: must be one of tpe, cmaes, random (got 'grid')"),
        ([*PARAMS, "--objective", "analytic.k_total_min", "--timeout", "0"], "--timeout: must be > 0 seconds (got 0)"),
        ([*PARAMS, "--objective", "analytic.k_total_min", "--scheduler", "tcp://x:1", "--dask", "local"],
         "--scheduler: give either --scheduler ADDRESS or --dask local|ADDRESS, not both"),
        (["--param", "actuator.cam.k_c=30000:14000", "--objective", "analytic.k_total_min"],
         "--param actuator.cam.k_c=30000:14000: needs lo < hi (got 30000 and 14000)"),
        (["--param", "actuator.cam.k_c=0:3e4:log", "--objective", "analytic.k_total_min"],
         "--param actuator.cam.k_c=0:3e4:log: a log range needs lo > 0 (got 0)"),
        (["--param", "actuator.cam.kc=1:2", "--objective", "analytic.k_total_min"], "--param actuator.cam.kc=1:2: actuator.cam.kc is not a spec field"),
        (["--param", "actuator.cam.k_c=1:2:3", "--objective", "analytic.k_total_min"], "--param actuator.cam.k_c=1:2:3: a range is lo:hi or lo:hi:log"),
        (["--param", "analytic.q_points=11.5:31", "--objective", "analytic.k_total_min"],
         "--param analytic.q_points=11.5:31: analytic.q_points is an integer field: its bounds must be integers"),
        (["--param", "actuator.cam.k_c=-5:20000", "--objective", "analytic.k_total_min"],
         "--param (every parameter at its lower bound): actuator.cam.k_c: must be > 0 N/m (got -5.0)"),
        ([*PARAMS, "--objective", "analytic.k_totl_min"],
         "--objective analytic.k_totl_min: not a metric of the analytic stage (did you mean 'analytic.k_total_min'?)"),
        ([*PARAMS, "--objective", "verdict"], "--objective: verdict: must name a metric (stage.metric), not a verdict"),
    ],
)
def test_bad_options_exit_2_with_one_line_naming_the_option(tmp_path, args, expected):
    out = tmp_path / "runs"
    res = run_main("optimize", SMALL_SPEC, *args, "--out", out, "-q")
    assert res.code == 2, res.stderr
    assert len(res.err_lines) == 1 and res.err_lines[0].startswith(expected), res.stderr
    assert not out.exists()  # nothing ran, no folder made


def test_an_integer_field_is_searched_over_integers():
    assert parse_param("analytic.q_points=11:31").integer
    p = parse_param("actuator.cam.k_c=1e4:3e4:log")
    assert (p.low, p.high, p.log, p.integer) == (1e4, 3e4, True, False)


def _result(verdict: str, checks, values=()) -> PointResult:
    return PointResult(0, "complete", checks=tuple(checks), check_values=tuple(values), verdict=verdict)


def test_the_constraint_is_zero_unless_infeasible_and_grows_with_the_violation():
    ok = _result("warnings", [("s", "a", "warn", "m")], [("s", "a", 1.0, 2.0)])
    assert violation(ok) == 0.0
    # a limit check 25 % beyond its limit, and one without a number
    bad = _result("infeasible", [("s", "force", "fail", "m"), ("s", "fold", "fail", "m"), ("s", "x", "pass", "m")],
                  [("s", "force", 250.0, 200.0), ("s", "fold", 1.0, math.nan), ("s", "x", 5.0, 1.0)])
    assert violation(bad) == pytest.approx(0.25 + 1.0)
    worse = _result("infeasible", [("s", "force", "fail", "m")], [("s", "force", 400.0, 200.0)])
    slight = _result("infeasible", [("s", "force", "fail", "m")], [("s", "force", 210.0, 200.0)])
    assert violation(worse) == pytest.approx(1.0) and violation(worse) > violation(slight) > 0


def test_infeasible_trials_are_infeasible_to_optuna_with_their_reasons(tmp_path):
    import optuna

    out = tmp_path / "runs"
    res = run_main("optimize", SMALL_SPEC, *PARAMS, "--objective", "analytic.k_total_min", "--trials", "12", "--workers", "1",
                   "--seed", "3", "--sampler", "random", "--no-best", "--no-study-figures", "--out", out, "-q", "--registry", REGISTRY)
    assert res.code == 0, res.stderr
    [d] = _study_dirs(out)
    table = store.read_table(d / "sweep.parquet").frame
    assert len(table) == 12 and sorted(table.point) == list(range(12))
    infeasible = table[table.verdict == "infeasible"]
    assert len(infeasible) and (table.verdict != "infeasible").any()  # the box holds both kinds
    # the reason is the failed check's message, kept in the row
    assert all(r.startswith("analytic.negative_stiffness: k_a(0, 0) = ") for r in infeasible.reason)
    assert (infeasible["analytic.k_total_min"] >= 0).all() and (table.loc[table.verdict != "infeasible", "analytic.k_total_min"] < 0).all()
    study = optuna.load_study(study_name=d.name, storage=store.journal_storage(d / JOURNAL))
    trials = {t.number: t for t in study.get_trials()}
    assert set(trials) == set(table.point)
    for row in table.to_dict(orient="records"):
        t = trials[row["point"]]
        assert t.state == optuna.trial.TrialState.COMPLETE and t.value == row["analytic.k_total_min"]  # told its objective
        c = t.constraints["verdict"]
        if row["verdict"] == "infeasible":
            assert c > 0 and t.user_attrs["reason"] == row["reason"] and t.user_attrs[CONSTRAINT_ATTR] == c
        else:
            assert c == 0 and "reason" not in t.user_attrs
    # Optuna's own best trial skips the infeasible designs, and is the one pnsa's selection picks
    assert trials[study.best_trial.number].constraints["verdict"] == 0
    feasible = table[table.verdict != "infeasible"]
    assert study.best_value == pytest.approx(feasible["analytic.k_total_min"].min())
    info = json.loads((d / "sweep.json").read_text())
    assert info["kind"] == "study" and info["done"] == 12 and info["infeasible"] == len(infeasible)


def test_trials_are_rows_with_a_sweep_tables_columns(tmp_path):
    """The same spec and values as a 2-point sweep: the study's table has exactly the sweep's columns."""
    out = tmp_path / "runs"
    res = run_main("optimize", SMALL_SPEC, "--param", "actuator.cam.k_c=17000:23000", "--objective", "analytic.k_total_min",
                   "--trials", "2", "--workers", "1", "--no-best", "--no-study-figures", "--out", out, "-q")
    assert res.code == 0, res.stderr
    sweep = run_main("sweep", SMALL_SPEC, "--grid", "actuator.cam.k_c=17000,23000", "--workers", "1", "--no-sweep-figures",
                     "--out", tmp_path / "sweep", "-q")
    assert sweep.code == 0, sweep.stderr
    [study_dir] = _study_dirs(out)
    [sweep_dir] = _study_dirs(tmp_path / "sweep")
    a, b = store.read_table(study_dir / "sweep.parquet"), store.read_table(sweep_dir / "sweep.parquet")
    fixed = ["point", "actuator.cam.k_c", "status", "verdict", "cached", "reused", "run_id", "error", "reason", "seconds"]
    assert list(a.frame.columns[:10]) == list(b.frame.columns[:10]) == fixed
    # the metrics and checks are the stages' (a check that lists itself only when it fails may differ between designs)
    common = set(a.frame.columns) & set(b.frame.columns)
    assert len(common) >= 0.9 * len(b.frame.columns) and all(a.units[c] == b.units[c] for c in common)
    assert all(c.startswith(("analytic.", "calibration.", "check.")) for c in set(a.frame.columns) - set(fixed))
    lines = store.read_json_lines(study_dir / "points.jsonl")
    assert [sorted(set(line) - {"params"}) for line in lines] == [sorted(line) for line in store.read_json_lines(sweep_dir / "points.jsonl")]
    assert all(set(line["params"]) == {"actuator.cam.k_c"} for line in lines)
