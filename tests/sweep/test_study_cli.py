"""`pnsa optimize` as a user runs it: resumed after SIGKILL without repeating a finished trial, on a Dask cluster
over TCP, and a study page (with its best design's report) that opens cleanly in headless Chromium.

Slow tier (tests/conftest.py SLOW_MODULES): processes killed, a cluster, a browser.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pnsa_cli.sweep.study import JOURNAL
from pnsa_cli.tracking import store
from tests.conftest import SMALL_SPEC, run_main
from tests.sweep.test_sweep_cli import kill_once

PARAMS = ["--param", "actuator.cam.k_c=15000:30000", "--param", "actuator.a=0.02:0.034"]


def _study_dirs(out: Path) -> list[Path]:
    root = out / "sweeps"
    return sorted(root.iterdir()) if root.is_dir() else []


def _load(d: Path):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.load_study(study_name=d.name, storage=store.journal_storage(d / JOURNAL))


def test_killed_study_resumes_without_repeating_a_finished_trial(tmp_path):
    import optuna

    out = tmp_path / "runs"
    trials = 40  # ~30 ms each on the small spec's analytic stage: the kill comes mid-way
    args = ["optimize", str(SMALL_SPEC), *PARAMS, "--objective", "analytic.k_total_min", "--trials", str(trials), "--workers", "1",
            "--seed", "0", "--no-best", "--no-study-figures", "--out", str(out), "-q"]

    def logged() -> list:
        return [r for d in _study_dirs(out) for r in store.read_json_lines(d / "points.jsonl")]

    assert kill_once(args, lambda: len(logged()) >= 4, poll_s=0.005)
    before = {r["index"]: r for r in logged()}
    assert 4 <= len(before) < trials
    [d] = _study_dirs(out)
    assert json.loads((d / "sweep.json").read_text())["status"] == "running"  # SIGKILL: nobody could update it
    res = run_main(*args)  # the same command again
    assert res.code == 0, res.stderr
    assert "resumed and finished" in res.stdout
    assert _study_dirs(out) == [d]  # resumed into the same folder
    info = json.loads((d / "sweep.json").read_text())
    assert info["status"] == "complete" and len(info["attempts"]) == 2
    assert info["point_count"] == trials and info["reused"] == len(before)
    lines = logged()
    numbers = [r["index"] for r in lines]
    assert len(numbers) == len(set(numbers)) == trials  # every trial logged once: none ran twice
    assert all(next(r for r in lines if r["index"] == n) == line for n, line in before.items())  # the finished ones untouched
    study = _load(d)
    states = {t.number: t for t in study.get_trials()}
    complete = [t for t in states.values() if t.state == optuna.trial.TrialState.COMPLETE]
    assert sorted(t.number for t in complete) == sorted(numbers)
    for n, line in before.items():  # told before or after the kill: the value of its one run
        metric = {f"{s}.{m}": v for s, m, v, _ in line["metrics"]}
        assert states[n].value == metric["analytic.k_total_min"]
    # a trial the kill cut short is failed in the journal and its values were asked again, first
    for t in states.values():
        if t.state == optuna.trial.TrialState.FAIL:
            assert t.number not in numbers
            assert any(u.params == t.params and u.number > t.number for u in complete)
    table = store.read_table(d / "sweep.parquet").frame
    assert sorted(table.point) == sorted(numbers) and set(table.point[table.reused]) == set(before)


def test_a_study_on_a_dask_scheduler_over_tcp(tmp_path):
    """The scheduler's TCP address, as a cluster's would be given: the trials run on its worker."""
    import logging

    from distributed import LocalCluster

    out = tmp_path / "runs"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        res = run_main("optimize", SMALL_SPEC, *PARAMS, "--objective", "analytic.k_total_min", "--trials", "4", "--scheduler", address,
                       "--seed", "1", "--no-best", "--no-study-figures", "--out", out, "-q")
    assert res.code == 0, res.stderr
    [d] = _study_dirs(out)
    info = json.loads((d / "sweep.json").read_text())
    assert info["attempts"][0]["executor"] == {"kind": "dask", "scheduler": address}
    assert info["done"] == 4 and len(store.read_json_lines(d / "points.jsonl")) == 4
    assert sorted(t.number for t in _load(d).get_trials()) == [0, 1, 2, 3]


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "runs"
    res = run_main("optimize", SMALL_SPEC, *PARAMS, "--objective", "analytic.k_total_min", "--trials", "14", "--workers", "2",
                   "--seed", "2", "--out", out, "-q", "--registry", "tests.sweep.doubles:STAGES")
    assert res.code == 0, res.stderr
    [d] = _study_dirs(out)
    return out, d, res


def test_the_best_design_is_an_ordinary_run_linked_from_the_page(finished_study):
    out, d, res = finished_study
    selection = json.loads((d / "selection.json").read_text())
    run_id = selection["run_id"]
    assert run_id and (out / run_id / "report.html").is_file()
    assert any(p.suffix == ".png" for p in (out / run_id / "analytic" / "figures").iterdir())  # run with its figures
    manifest = json.loads((out / run_id / "manifest.json").read_text())
    assert manifest["kind"] == "run" and manifest["sweep"] == {"id": d.name, "point": selection["point"]}
    table = store.read_table(d / "sweep.parquet").frame
    feasible = table[(table.status == "complete") & (table.verdict != "infeasible")]
    assert selection["value"] == feasible["analytic.k_total_min"].min()
    page = (d / "report.html").read_text()
    assert f"href='../../{run_id}/report.html'" in page
    for fig in ("history", "importances", "parallel_coordinates"):
        assert (d / "figures" / f"{fig}.png").is_file() and f"id='{fig}'" in page
    imp = json.loads((d / "importances.json").read_text())
    assert imp["evaluator"] == "PedAnovaImportanceEvaluator" and set(imp["importances"]) == {"actuator.cam.k_c", "actuator.a"}
    listed = run_main("runs", "--out", out, "--wide")
    assert run_id in listed.stdout  # `pnsa runs` lists it


def test_the_study_page_opens_cleanly_in_chromium(finished_study):
    from tests.report.browser import Browser, find_chromium
    from tests.report.test_browser import WIDTH, _problems

    chromium = find_chromium()
    if chromium is None:
        pytest.skip("chromium is not installed (`make browser` installs Debian's chromium)")
    out, d, _ = finished_study
    run_id = json.loads((d / "selection.json").read_text())["run_id"]
    with Browser(chromium) as b:
        problems = {}
        for name, page in {"study": d / "report.html", "best design": out / run_id / "report.html"}.items():
            facts = b.render(page, width=WIDTH)
            found = _problems(facts)
            if not facts["images"]:
                found.append("no figures")
            if found:
                problems[name] = found
    assert not problems, problems
