"""`pnsa runs` and `pnsa show` on a folder of judged runs, a sweep and an old run (issues 13 and 17).

What they must say: per run a short unique id (never cut, `--wide` for the whole id), the spec, what
--set changed, the verdict and the stage-qualified key metrics, at 120 columns without cutting any
of them; `--spec`, `--since`, `--points`; `latest` is the last run that is not a sweep point; `show`
gives the verdict and every check that did not pass. Verdicts come from tests/sweep/doubles.py:
k_c = 15000 N/m infeasible, 20000 feasible, 30000 warnings (its docstring derives them).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from pnsa_cli.tracking import runs, store
from tests.conftest import SMALL_SPEC, after_second_of, run_main
from tests.sweep.doubles import REGISTRY


def _run(out, *args):
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--no-figures", "--registry", REGISTRY, *args)
    assert r.code == 0, r.stderr
    return out / r.out_lines[-1].rsplit("/", 1)[1]


def make_old(run_dir):
    """A run as pnsa wrote it before verdicts, checks and recorded overrides."""
    man = runs.load_manifest(run_dir)
    for key in ("verdict", "overrides", "sweep", "pid", "host"):
        man.pop(key, None)
    store.write_json(run_dir / "manifest.json", man)
    for stage in man["stages"]:
        info = store.read_json(run_dir / stage / "stage.json")
        info["checks"] = []
        store.write_json(run_dir / stage / "stage.json", info)


@pytest.fixture(scope="module")
def judged(tmp_path_factory):
    """old (k_c = 22000, no verdict), infeasible, feasible, warnings runs, then a 2-point sweep."""
    import time

    out = tmp_path_factory.mktemp("judged") / "runs"
    t0 = time.time()
    old = _run(out, "--set", "actuator.cam.k_c=22000")
    make_old(old)
    after_second_of(t0)
    infeasible = _run(out, "--set", "actuator.cam.k_c=15000")
    feasible = _run(out, "--set", "actuator.cam.k_c=20000", "--set", "analytic.q_m_curves=[0.0, 0.4]")
    warned = _run(out, "--set", "actuator.cam.k_c=30000")
    after_second_of(time.time())
    r = run_main("sweep", "--runs", SMALL_SPEC, "--grid", "actuator.cam.k_c=21000,23000", "--workers", "1", "--out", out, "-q",
                 "--no-sweep-figures", "--registry", REGISTRY)
    assert r.code == 0, r.stderr
    return {"out": out, "old": old, "infeasible": infeasible, "feasible": feasible, "warned": warned}


def rows_of(result, ids):
    """Each run's row (its first line and the lines its cells wrap onto), joined by spaces, by id as shown."""
    blocks, current = {}, None
    for line in result.out_lines:
        if not line.startswith(" "):
            current = line.split(" ", 1)[0]
            blocks[current] = []
        if current is not None:
            blocks[current].append(line)
    return {i: " ".join(" ".join(blocks[i]).split()) for i in ids}


def test_runs_table_columns(judged):
    out = judged["out"]
    r = run_main("runs", "--out", out)
    assert r.code == 0, r.stderr
    names = [judged[k].name for k in ("old", "infeasible", "feasible", "warned")]
    shorts = runs.short_ids([d.name for d, _ in runs.all_runs(out)])
    rows = rows_of(r, [shorts[n] for n in names])
    old, inf, ok, warn = (rows[shorts[n]] for n in names)
    assert inf.split()[1] == "small-pnsa"
    assert re.search(r"\binfeasible\b", inf) and re.search(r"\bfeasible\b", ok) and re.search(r"\bwarnings\b", warn)
    assert "actuator.cam.k_c=15000" in inf and "actuator.cam.k_c=30000" in warn
    assert "actuator.cam.k_c=20000" in ok and "analytic.q_m_curves=[0.0,0.4]" in r.stdout  # a list override, as given
    assert old.split()[2:4] == ["—", "—"]  # an old run: its overrides and verdict are unknown, not "none"
    # metrics are stage-qualified: calibration and mechanism both write `a`, analytic and mechanism `k_total_min`
    assert "analytic.k_total_min=" in inf and "calibration.a=" in inf
    assert not re.search(r"(?<![.\w])k_total_min=", r.stdout)


def test_runs_at_120_columns_cuts_no_id_and_no_metric(judged):
    out = judged["out"]
    r = run_main("runs", "--out", out, width=120)
    assert r.code == 0 and max(len(line) for line in r.stdout.splitlines()) <= 120
    shorts = runs.short_ids([d.name for d, _ in runs.all_runs(out)])
    tokens = set(r.stdout.split())
    for key in ("old", "infeasible", "feasible", "warned"):
        d = judged[key]
        assert shorts[d.name] in tokens  # whole, on its line
        m = store.read_metrics(d / "metrics.parquet")
        a = m[(m.stage == "analytic") & (m.metric == "k_total_min")].value.iloc[0]
        assert f"analytic.k_total_min={a:.4g}" in tokens  # a metric wraps as a whole, never folded inside
    wide = run_main("runs", "--out", out, "--wide", width=160)
    assert all(judged[k].name in wide.stdout.split() for k in ("old", "infeasible", "feasible", "warned"))


def test_short_ids_are_unique_prefixes_that_show_accepts(judged):
    out = judged["out"]
    everything = [d.name for d, _ in runs.all_runs(out)]
    shorts = runs.short_ids(everything)
    assert len(set(shorts.values())) == len(everything)
    for name, short in shorts.items():
        assert name.startswith(short) and len(short) < len(name)
        assert runs.resolve(short, out).name == name


def test_short_id_of_an_id_another_extends_is_the_whole_id():
    shorts = runs.short_ids(["20261214T214705Z_a_1", "20261214T214705Z_a_1_2", "20261215T000000Z_b"])
    assert shorts["20261214T214705Z_a_1"] == "20261214T214705Z_a_1"
    assert shorts["20261215T000000Z_b"] == "20261215T0000"  # never shorter than the start minute


def test_points_are_hidden_unless_asked(judged):
    out = judged["out"]
    points = [d for d, m in runs.all_runs(out) if runs.is_point(m)]
    assert len(points) == 2
    shorts = runs.short_ids([d.name for d, _ in runs.all_runs(out)])
    r = run_main("runs", "--out", out)
    assert not any(shorts[p.name] in r.stdout.split() for p in points)
    assert "2 sweep points not shown (--points lists them" in r.stdout
    with_points = run_main("runs", "--out", out, "--points")
    assert all(shorts[p.name] in with_points.stdout.split() for p in points) and "(point)" in with_points.stdout
    assert "actuator.cam.k_c=21000" in with_points.stdout  # a point's overrides are its swept values


def test_latest_skips_sweep_points(judged):
    out = judged["out"]
    assert runs.resolve("latest", out) == judged["warned"]  # the sweep ran after it
    assert runs.resolve("latest~1", out) == judged["feasible"]
    assert runs.resolve("latest~3", out) == judged["old"]
    r = run_main("show", "latest~4", "--out", out)
    assert r.code == 1 and r.err_lines == [f"error: latest~4: only 4 run(s) in {out} besides sweep points"]


def test_spec_and_since_filters(judged, tmp_path):
    out = judged["out"]
    assert "small-pnsa" in run_main("runs", "--out", out, "--spec", "small-*").stdout
    none = run_main("runs", "--out", out, "--spec", "arm*")
    assert none.code == 0 and f"no runs in {out} match" in none.stdout and "small-pnsa" not in none.stdout
    recent = run_main("runs", "--out", out, "--since", "1h")
    assert recent.code == 0 and "small-pnsa" in recent.stdout
    future = run_main("runs", "--out", out, "--since", "2999-01-01")
    assert "small-pnsa" not in future.stdout and "match" in future.stdout
    # every run started at or after the one given is listed, earlier ones are not
    started = runs.load_manifest(judged["infeasible"])["started"]
    since = run_main("runs", "--out", out, "--since", started.rstrip("Z") + "+00:00", "--wide")
    assert judged["infeasible"].name in since.stdout and judged["old"].name not in since.stdout
    bad = run_main("runs", "--out", out, "--since", "yesterday")
    assert bad.code == 2 and bad.err_lines == [
        "--since: expected a duration (2h, 7d) or an ISO date such as 2026-01-31 (got 'yesterday')"
    ]


def test_show_gives_the_verdict_and_every_check_that_did_not_pass(judged):
    out = judged["out"]
    inf = run_main("show", judged["infeasible"].name, "--out", out)
    assert inf.code == 0 and "  verdict      infeasible" in inf.out_lines
    row = next(line for line in inf.out_lines if "analytic.negative_stiffness" in line)
    k = json.loads((judged["infeasible"] / "analytic" / "stage.json").read_text())["metrics"]
    k = next(m["value"] for m in k if m["name"] == "k_total_min")
    # name, status, value, limit, unit and the message with its brackets (printed as text, not markup)
    assert row.split()[:5] == ["analytic.negative_stiffness", "fail", f"{k:.4g}", "0", "Nm/rad"]
    assert f"k_a(0, 0) = {k:.3g} Nm/rad [must be < 0]" in row
    assert "stiffness_margin" not in inf.stdout  # it passed
    warn = run_main("show", judged["warned"].name, "--out", out)
    assert "  verdict      warnings" in warn.out_lines and "analytic.stiffness_margin" in warn.stdout
    assert "  overrides    actuator.cam.k_c=30000" in warn.out_lines
    ok = run_main("show", judged["feasible"].name, "--out", out)
    assert "  verdict      feasible" in ok.out_lines and "  every check passed (3)" in ok.out_lines
    old = run_main("show", judged["old"].name, "--out", out)
    assert "  verdict      — (no checks recorded: made before pnsa judged designs)" in old.out_lines


def test_ambiguous_prefix_is_a_usage_error_listing_the_runs(judged):
    out = judged["out"]
    common = os.path.commonprefix([d.name for d, _ in runs.all_runs(out)])
    r = run_main("show", common, "--out", out)
    assert r.code == 2 and len(r.err_lines) == 1
    assert r.err_lines[0].startswith(f"{common}: ambiguous, matches 6 runs: {judged['old'].name}, ")
    assert r.err_lines[0].endswith(" and 1 more (give more of the id)")


def test_runs_in_progress_and_abandoned_are_told_apart(judged, tmp_path):
    out = tmp_path / "runs"
    shutil.copytree(judged["out"] / judged["feasible"].name, out / judged["feasible"].name)
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        for name, pid in ((".tmp-live", sleeper.pid), (".tmp-dead", _dead_pid())):
            man = runs.load_manifest(judged["feasible"]) | {"status": "running", "pid": pid, "host": runs.socket.gethostname(),
                                                        "started": runs.iso(runs.utc_now())}  # after its process started
            store.write_json(out / name / "manifest.json", man)
        r = run_main("runs", "--out", out)
    finally:
        sleeper.kill()
        sleeper.wait()
    assert f"in progress: .tmp-live (pid {sleeper.pid})" in r.out_lines
    assert "1 unfinished run folder whose process is gone (interrupted, never published; `pnsa gc` removes them): .tmp-dead" in r.out_lines


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid  # reaped: no process has this pid now (until the system reuses it)


def test_best_run_of_a_sweep_is_an_ordinary_run_listed_and_latest(tmp_path):
    """Regression (issue 22): the run `pnsa sweep --best` makes of the chosen design was recorded as a sweep point,
    so `pnsa runs` hid it and `latest` skipped it, though it is an ordinary run (its own folder, report, figures).
    It is listed and counts for `latest`; the points themselves stay hidden; rerunning the sweep reuses it."""
    out = tmp_path / "runs"
    before = _run(out, "--set", "actuator.cam.k_c=20000")  # an earlier ordinary run, that `latest` must no longer be
    after_second_of(runs.started_at(runs.load_manifest(before)).timestamp())
    sweep = ("sweep", SMALL_SPEC, "--grid", "actuator.cam.k_c=21000,23000", "--workers", "1", "--out", out, "-q",
             "--no-sweep-figures", "--registry", REGISTRY, "--best", "analytic.k_total_min=min")
    r = run_main(*sweep)
    assert r.code == 0, r.stderr
    (sweep_dir,) = (out / "sweeps").iterdir()
    chosen = json.loads((sweep_dir / "selection.json").read_text())["run_id"]
    assert chosen and (out / chosen / "report.html").is_file()
    manifest = runs.load_manifest(out / chosen)
    assert manifest["kind"] == "run" and not runs.is_point(manifest)
    assert manifest["sweep"]["id"] == sweep_dir.name  # it still says which sweep and point it is the design of
    listed = run_main("runs", "--out", out, "--wide")
    assert listed.code == 0, listed.stderr
    assert chosen in listed.stdout.split() and before.name in listed.stdout.split()
    assert "sweep points not shown" not in listed.stdout  # the points kept no run folder: nothing is hidden
    assert runs.resolve("latest", out).name == chosen and runs.resolve("latest~1", out) == before
    shown = run_main("show", "latest", "--out", out)
    assert shown.code == 0 and chosen in shown.stdout and "the --best design, an ordinary run of point" in shown.stdout
    # the same sweep again: reused, the chosen design's run stands for its point, no second run
    again = run_main(*sweep)
    assert again.code == 0, again.stderr
    assert sorted(p.name for p in out.iterdir() if (p / "manifest.json").is_file()) == sorted([before.name, chosen])
