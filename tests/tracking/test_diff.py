"""`pnsa diff`: exactly the metrics that moved and the one spec field, --check, --all, and the output formats.

The expected set of moved metrics is computed here from the two metrics.parquet files read with
pyarrow, with the CLI's documented defaults (rtol 1e-9, atol 1e-12).
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from tests.conftest import run_main

RTOL, ATOL = 1e-9, 1e-12


def metrics(run_dir) -> dict[tuple[str, str], float]:
    t = pq.read_table(run_dir / "metrics.parquet").to_pydict()
    return {(s, m): v for s, m, v in zip(t["stage"], t["metric"], t["value"], strict=True)}


def moved(a: dict, b: dict) -> set[tuple[str, str]]:
    out = set()
    for k in set(a) | set(b):
        va, vb = a.get(k, np.nan), b.get(k, np.nan)
        if np.isnan(va) and np.isnan(vb):
            continue
        if np.isnan(va) or np.isnan(vb) or abs(va - vb) > ATOL + RTOL * max(abs(va), abs(vb)):
            out.add(k)
    return out


@pytest.fixture(scope="module")
def expected(paper_runs):
    a, b = metrics(paper_runs.base), metrics(paper_runs.kc)
    return a, b, moved(a, b)


def diff_json(paper_runs, *extra, a=None, b=None):
    r = run_main(
        "diff", a or paper_runs.base.name, b or paper_runs.kc.name, "--out", paper_runs.out, "--format", "json", *extra
    )
    assert r.code in (0, 1), r.stderr
    return r, json.loads(r.stdout)


def test_diff_shows_exactly_the_metrics_that_moved(paper_runs, expected):
    a, b, changed = expected
    # k_c enters k_II1 (27) and everything built on it, but not the leaf-spring terms
    assert ("analytic", "k_II1") in changed and ("analytic", "k_total_min") in changed
    assert ("analytic", "k_I1_min") not in changed
    assert 0 < len(changed) < len(a)
    r, payload = diff_json(paper_runs)
    assert r.code == 0  # no --check
    got = {(row["stage"], row["metric"]) for row in payload["metrics"]}
    assert got == changed
    for row in payload["metrics"]:
        key = (row["stage"], row["metric"])
        # (to 1e-10 absolute: see test_diff_json_keeps_full_float_precision)
        assert row["a"] == pytest.approx(a[key], abs=1e-10) and row["b"] == pytest.approx(b[key], abs=1e-10)
        assert row["differs"] is True
    assert payload["a"] == paper_runs.base.name and payload["b"] == paper_runs.kc.name


def test_diff_json_keeps_full_float_precision(paper_runs, expected):
    a, b, _ = expected
    _, payload = diff_json(paper_runs)
    for row in payload["metrics"]:
        key = (row["stage"], row["metric"])
        assert (row["a"], row["b"]) == (a[key], b[key]), key
        assert row["abs_diff"] == b[key] - a[key], key


def test_diff_shows_the_one_spec_field(paper_runs):
    _, payload = diff_json(paper_runs)
    assert payload["spec"] == [{"path": "actuator.cam.k_c", "a": "21900.0", "b": "25000.0"}]


def test_diff_all_lists_every_metric(paper_runs, expected):
    a, b, changed = expected
    _, payload = diff_json(paper_runs, "--all")
    assert {(r["stage"], r["metric"]) for r in payload["metrics"]} == set(a) | set(b)
    assert {(r["stage"], r["metric"]) for r in payload["metrics"] if r["differs"]} == changed


def test_tolerances_decide_what_differs(paper_runs, expected):
    a, b, changed = expected
    rel = {k: abs(b[k] - a[k]) / max(abs(a[k]), abs(b[k])) for k in changed}  # (all of a and b are finite)
    everything = {k: abs(b[k] - a[k]) / max(abs(a[k]), abs(b[k])) if a[k] != b[k] else 0.0 for k in a}
    values = sorted(set(rel.values()))
    i = len(values) // 2
    cut = float(np.sqrt(values[i - 1] * values[i]))  # strictly between two observed relative differences
    _, payload = diff_json(paper_runs, "--rtol", repr(cut), "--atol", "0")
    # with atol 0 a round-off-level metric (e.g. q_m0_numeric_abs_error ~ 1e-16) may count as well: compare all
    assert {(r["stage"], r["metric"]) for r in payload["metrics"]} == {k for k, v in everything.items() if v > cut}


def test_check_exit_codes(paper_runs):
    differ = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--check")
    assert differ.code == 1
    same = run_main("diff", paper_runs.base.name, paper_runs.rerun.name, "--out", paper_runs.out, "--check")
    assert same.code == 0, same.stdout
    assert same.out_lines[-2:] == [
        "spec: identical",
        f"0 of {len(metrics(paper_runs.base))} metrics differ (rtol=1e-09, atol=1e-12)",
    ]
    forced = run_main("diff", paper_runs.base.name, paper_runs.forced.name, "--out", paper_runs.out, "--check")
    assert forced.code == 0  # recomputing the same spec gives the same numbers


def test_csv_format_parses(paper_runs, expected):
    _, _, changed = expected
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert list(rows[0]) == ["stage", "metric", "unit", "a", "b", "abs_diff", "rel_diff", "differs"]
    assert {(row["stage"], row["metric"]) for row in rows} == changed
    assert all(float(row["b"]) - float(row["a"]) == pytest.approx(float(row["abs_diff"])) for row in rows)


def test_md_format_parses(paper_runs, expected):
    _, _, changed = expected
    r = run_main("diff", "latest~3", "latest~1", "--out", paper_runs.out, "--format", "md")  # base vs kc
    lines = r.stdout.splitlines()
    assert lines[0] == f"## Metrics: {paper_runs.base.name} vs {paper_runs.kc.name}"
    table = [line for line in lines if line.startswith("|")]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    assert header == ["stage", "metric", "unit", "a", "b", "abs_diff", "rel_diff", "differs"]
    body = [[c.strip() for c in line.strip("|").split("|")] for line in table[2:]]
    metric_rows = [row for row in body if len(row) == len(header)]
    assert {(row[0], row[1]) for row in metric_rows} == changed
    spec_at = lines.index("## Spec values that differ")
    assert "| actuator.cam.k_c | 21900.0 | 25000.0 |" in lines[spec_at:]


def test_table_format_summary_line(paper_runs, expected):
    a, _, changed = expected
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out)
    assert r.code == 0
    assert r.out_lines[-1] == f"{len(changed)} of {len(a)} metrics differ (rtol=1e-09, atol=1e-12)"
    assert any("actuator.cam.k_c" in line and "21900.0" in line and "25000.0" in line for line in r.out_lines)
