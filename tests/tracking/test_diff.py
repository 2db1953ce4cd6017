"""`pnsa diff`: the design header, spec fields first, exactly the metrics that moved (stage-qualified), the signed
relative change (B - A)/|A| with inf/new/gone, escaping of user text, --all, --check, the formats, and --plots.

The expected set of moved metrics is computed here from the two metrics.parquet files read with
pyarrow, with the CLI's documented defaults (rtol 1e-9, atol 1e-12). Runs with metrics only one side
has are copies of real runs whose metrics tables are edited here.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import shutil
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from pnsa_cli.results import Table
from pnsa_cli.tracking import store
from pnsa_cli.tracking.diff import diff_runs, format_relative, relative_change
from tests.conftest import SMALL_SPEC, run_main

RTOL, ATOL = 1e-9, 1e-12


def metrics(run_dir) -> dict[str, float]:
    t = pq.read_table(run_dir / "metrics.parquet").to_pydict()
    return {f"{s}.{m}": v for s, m, v in zip(t["stage"], t["metric"], t["value"], strict=True)}


def moved(a: dict, b: dict) -> set[str]:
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
    r = run_main("diff", a or paper_runs.base.name, b or paper_runs.kc.name, "--out", paper_runs.out, "--format", "json", *extra)
    assert r.code in (0, 1), r.stderr
    return r, json.loads(r.stdout)


def test_diff_shows_exactly_the_metrics_that_moved_stage_qualified(paper_runs, expected):
    a, b, changed = expected
    # k_c enters k_II1 (27) and everything built on it, but not the leaf-spring terms
    assert "analytic.k_II1" in changed and "analytic.k_total_min" in changed
    assert "analytic.k_I1_min" not in changed
    assert 0 < len(changed) < len(a)
    r, payload = diff_json(paper_runs)
    assert r.code == 0  # no --check
    assert {row["metric"] for row in payload["metrics"]} == changed
    for row in payload["metrics"]:
        key = row["metric"]
        assert key == f"{row['stage']}.{row['name']}"
        assert row["a"] == pytest.approx(a[key], abs=1e-10) and row["b"] == pytest.approx(b[key], abs=1e-10)
        assert row["differs"] is True and row["status"] == "changed"
    assert payload["a"] == paper_runs.base.name and payload["b"] == paper_runs.kc.name
    assert payload["design"]["same"] is True


def test_diff_json_keeps_full_float_precision_and_signs_the_relative_change(paper_runs, expected):
    a, b, _ = expected
    _, payload = diff_json(paper_runs)
    for row in payload["metrics"]:
        key = row["metric"]
        assert (row["a"], row["b"]) == (a[key], b[key]), key
        assert row["change"] == b[key] - a[key], key
        assert row["rel_change"] == (b[key] - a[key]) / abs(a[key]), key  # (B - A)/|A|, signed


def test_diff_shows_the_one_spec_field_with_its_unit(paper_runs):
    _, payload = diff_json(paper_runs)
    assert payload["spec"] == [{"path": "actuator.cam.k_c", "unit": "N/m", "a": "21900.0", "b": "25000.0"}]


def test_table_output_says_same_design_lists_spec_fields_first_and_shows_plus_14_percent(paper_runs, expected):
    a, _, changed = expected
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out)
    assert r.code == 0
    lines = r.out_lines
    assert lines[0].startswith(f"A  {paper_runs.base.name}  spec 'small-pnsa', stages calibration, analytic, verdict ")
    assert lines[1].startswith(f"B  {paper_runs.kc.name}  spec 'small-pnsa'")
    assert lines[2] == "same design: 'small-pnsa', same sections (actuator, analytic)"
    spec_at = next(i for i, line in enumerate(lines) if "actuator.cam.k_c" in line)
    metric_at = next(i for i, line in enumerate(lines) if "analytic.k_II1" in line)
    assert spec_at < metric_at  # spec fields first
    assert re.search(r"actuator\.cam\.k_c\s*│\s*N/m\s*│\s*21900\.0\s*│\s*25000\.0\s*│\s*\+14\.2 %", lines[spec_at])
    # k_II1 is proportional to k_c (27): its relative change is -(25000 - 21900)/21900 = -14.2 %
    assert re.search(r"analytic\.k_II1\s*│\s*Nm/rad\s*│.*│\s*-14\.2 %\s*│", lines[metric_at])
    assert lines[-1] == f"{len(changed)} of {len(a)} metrics differ (rtol=1e-09, atol=1e-12)"


def test_diff_all_lists_every_metric(paper_runs, expected):
    a, b, changed = expected
    _, payload = diff_json(paper_runs, "--all")
    assert {r["metric"] for r in payload["metrics"]} == set(a) | set(b)
    assert {r["metric"] for r in payload["metrics"] if r["differs"]} == changed
    _, default = diff_json(paper_runs, "--only-changed")
    assert {r["metric"] for r in default["metrics"]} == changed


def test_tolerances_decide_what_differs(paper_runs, expected):
    a, b, changed = expected
    rel = {k: abs(b[k] - a[k]) / max(abs(a[k]), abs(b[k])) for k in changed}  # (all of a and b are finite)
    everything = {k: abs(b[k] - a[k]) / max(abs(a[k]), abs(b[k])) if a[k] != b[k] else 0.0 for k in a}
    values = sorted(set(rel.values()))
    i = len(values) // 2
    cut = float(np.sqrt(values[i - 1] * values[i]))  # strictly between two observed relative differences
    _, payload = diff_json(paper_runs, "--rtol", repr(cut), "--atol", "0")
    # with atol 0 a round-off-level metric (e.g. q_m0_numeric_abs_error ~ 1e-16) may count as well: compare all
    assert {r["metric"] for r in payload["metrics"]} == {k for k, v in everything.items() if v > cut}


def test_negative_tolerance_is_a_usage_error(paper_runs):
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--rtol", "-1")
    assert r.code == 2 and r.err_lines == ["--rtol/--atol: tolerances must be finite and >= 0 (got rtol=-1, atol=1e-12)"]


def test_check_exit_codes(paper_runs):
    differ = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--check")
    assert differ.code == 1
    same = run_main("diff", paper_runs.base.name, paper_runs.rerun.name, "--out", paper_runs.out, "--check")
    assert same.code == 0, same.stdout
    assert "spec: identical" in same.out_lines
    assert same.out_lines[-1] == f"0 of {len(metrics(paper_runs.base))} metrics differ (rtol=1e-09, atol=1e-12)"
    forced = run_main("diff", paper_runs.base.name, paper_runs.forced.name, "--out", paper_runs.out, "--check")
    assert forced.code == 0  # recomputing the same spec gives the same numbers


def test_csv_format_parses(paper_runs, expected):
    _, _, changed = expected
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert list(rows[0]) == ["metric", "stage", "name", "unit", "a", "b", "change", "rel_change", "status", "differs"]
    assert {row["metric"] for row in rows} == changed
    for row in rows:
        a, b = float(row["a"]), float(row["b"])
        assert b - a == pytest.approx(float(row["change"])) and (b - a) / abs(a) == pytest.approx(float(row["rel_change"]))


def test_md_format_parses(paper_runs, expected):
    _, _, changed = expected
    r = run_main("diff", "latest~3", "latest~1", "--out", paper_runs.out, "--format", "md")  # base vs kc
    lines = r.stdout.splitlines()
    assert lines[0] == f"# {paper_runs.base.name} vs {paper_runs.kc.name}"
    assert lines[2] == "same design: 'small-pnsa', same sections (actuator, analytic)"
    metrics_at = lines.index(f"## Metrics: {paper_runs.base.name} vs {paper_runs.kc.name}")
    table = [line for line in lines[metrics_at:] if line.startswith("|")]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    assert header == ["metric", "unit", "a", "b", "change", "rel_change", "status"]
    body = [[c.strip() for c in line.strip("|").split("|")] for line in table[2:]]
    assert {row[0] for row in body} == changed
    assert any(row[0] == "analytic.k_II1" and row[5] == "-14.2 %" for row in body)
    spec_at = lines.index("## Spec values that differ")
    assert spec_at < metrics_at and "| actuator.cam.k_c | N/m | 21900.0 | 25000.0 |" in lines[spec_at:metrics_at]


# ----------------------------------------------------------------------------------------------
# The relative change and its missing sides


def test_relative_change_is_signed_and_relative_to_a():
    assert relative_change(21900.0, 25000.0) == pytest.approx(0.14155, rel=1e-4)
    assert relative_change(-2.0, -1.0) == 0.5  # |A| in the denominator: a less negative B is an increase
    assert relative_change(2.0, 1.0) == -0.5
    assert relative_change(0.0, 3.0) == math.inf and relative_change(0.0, -3.0) == -math.inf and relative_change(0.0, 0.0) == 0.0
    assert math.isnan(relative_change(math.nan, 1.0))
    assert format_relative(0.14155) == "+14.2 %" and format_relative(-0.5) == "-50 %" and format_relative(math.inf) == "+inf"
    assert format_relative(math.nan, "new") == "new" and format_relative(math.nan, "gone") == "gone" and format_relative(math.nan) == "—"


def _edit_metrics(run, edit):
    table = store.read_table(run / "metrics.parquet")
    frame = edit(table.frame.copy())
    store.write_table(run / "metrics.parquet", Table(frame.reset_index(drop=True), table.units, table.description))


def test_a_metric_on_one_side_only_is_new_or_gone_never_zero(tmp_path, paper_runs):
    """Issue 17: when one side was missing and the other 0, `rel` showed 0."""
    a = shutil.copytree(paper_runs.base, tmp_path / "runs" / "A")
    b = shutil.copytree(paper_runs.base, tmp_path / "runs" / "B")
    _edit_metrics(a, lambda f: f[f.metric != "C1_max_abs_torque_at_origin"])  # 0 in B, absent in A
    _edit_metrics(b, lambda f: f[f.metric != "k_II1"])
    _edit_metrics(b, lambda f: f.assign(value=np.where(f.metric == "q_m0_numeric_abs_error", 1e-3, f.value)))
    _edit_metrics(a, lambda f: f.assign(value=np.where(f.metric == "q_m0_numeric_abs_error", 0.0, f.value)))
    result = diff_runs(a, b, RTOL, ATOL).metrics.set_index("metric")
    assert metrics(b)["analytic.C1_max_abs_torque_at_origin"] == 0.0
    new, gone, inf = (result.loc[k] for k in ("analytic.C1_max_abs_torque_at_origin", "analytic.k_II1", "analytic.q_m0_numeric_abs_error"))
    assert (new.status, gone.status, inf.status) == ("new", "gone", "changed")
    assert math.isnan(new.rel_change) and math.isnan(gone.rel_change) and inf.rel_change == math.inf
    r = run_main("diff", a, b, "--out", tmp_path / "runs")
    line = {ln.split("│")[1].strip(): ln for ln in r.out_lines if ln.count("│") > 5}
    assert line["analytic.C1_max_abs_torque_at_origin"].rstrip(" │").endswith("new")
    assert line["analytic.k_II1"].rstrip(" │").endswith("gone")
    assert line["analytic.q_m0_numeric_abs_error"].rstrip(" │").endswith("+inf")
    _, payload = diff_json(paper_runs, a=str(a), b=str(b))
    rows = {row["metric"]: row for row in payload["metrics"]}
    assert rows["analytic.q_m0_numeric_abs_error"]["rel_change"] == "+inf"  # JSON has no infinity
    assert rows["analytic.k_II1"]["rel_change"] is None and rows["analytic.k_II1"]["b"] is None


# ----------------------------------------------------------------------------------------------
# User text, designs, plots


def test_spec_text_with_brackets_survives_the_terminal_table(tmp_path, paper_runs):
    """Issue 17: rich markup swallowed '[q_min, q_max]' in the spec diff."""
    out = tmp_path / "runs"
    text = "The paper never defines [q_min, q_max] of each spring; [bold]not bold[/bold]"
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--cache", paper_runs.cache, "--set", f"description={text}")
    assert r.code == 0, r.stderr
    (run_b,) = [p for p in out.iterdir() if not p.name.startswith(".")]
    r = run_main("diff", paper_runs.base, run_b, "--out", out)
    assert r.code == 0
    assert any("[q_min, q_max]" in line and "[bold]not bold[/bold]" in line for line in r.out_lines), r.stdout


def test_different_designs_say_so_and_summarise_the_stages_only_one_ran(tmp_path, paper_runs):
    runs_dir = tmp_path / "runs"
    a = shutil.copytree(paper_runs.base, runs_dir / "A")
    b = shutil.copytree(paper_runs.base, runs_dir / "B")
    spec = store.parse_spec_text((b / "spec.yaml").read_text())
    spec["name"], spec["analytic"], spec["spool"] = "other-design", None, {"design": "nonlinear"}
    (b / "spec.yaml").write_text(store.dump_yaml(spec))
    man = store.read_json(b / "manifest.json")
    man["stages"] = {"spool": man["stages"]["analytic"]}
    store.write_json(b / "manifest.json", man)
    _edit_metrics(b, lambda f: f.assign(stage="spool"))
    r = run_main("diff", a, b, "--out", runs_dir)
    assert r.code == 0
    assert "different designs: names 'small-pnsa' and 'other-design'; sections only in A: analytic; sections only in B: spool" in r.out_lines
    n = len(metrics(a))
    per_stage = {s: sum(k.startswith(f"{s}.") for k in metrics(a)) for s in ("calibration", "analytic")}
    assert (f"stages only A ran: calibration ({per_stage['calibration']} metrics), analytic ({per_stage['analytic']} metrics) "
            "(--all lists their metrics as gone)") in r.out_lines
    assert f"stages only B ran: spool ({n} metrics) (--all lists their metrics as new)" in r.out_lines
    assert r.out_lines[-1] == f"{2 * n} of {2 * n} metrics differ (rtol=1e-09, atol=1e-12); {2 * n} of them of stages only one run ran"
    assert not any("analytic.k_II1" in line for line in r.out_lines)  # the 2n new/gone rows are summarised, not listed
    listed = run_main("diff", a, b, "--out", runs_dir, "--all").out_lines
    metric_rows = [ln.split("│")[1].strip() for ln in listed if ln.count("│") == 7]  # the metrics table has 6 columns
    assert sum(m.startswith(("analytic.", "calibration.")) for m in metric_rows) == n


def test_plots_write_a_self_contained_page_with_every_common_figure_overlaid(paper_runs):
    r = run_main("diff", paper_runs.base.name, paper_runs.kc.name, "--out", paper_runs.out, "--plots")
    assert r.code == 0, r.stderr
    page_path = paper_runs.out / "diffs" / f"{paper_runs.base.name}_vs_{paper_runs.kc.name}.html"
    assert r.out_lines[-1] == f"wrote {page_path}"
    page = page_path.read_text()
    assert "<script" not in page.lower() and "http" not in re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page).lower()
    for run in (paper_runs.base, paper_runs.kc):  # both reports linked, relative to the page
        assert f"<a href='../{run.name}/report.html'>report</a>" in page
    for name in ("analytic_stiffness", "analytic_curves", "analytic_modes"):
        assert f"<figure id='overlay-analytic-{name}'><img alt='{name}' src='data:image/png;base64," in page
        assert f"<a href='#overlay-analytic-{name}'>" in page  # in the table of contents
    assert "same design: &#x27;small-pnsa&#x27;" in page and "<code class='id'>actuator.<wbr>cam.<wbr>k_<wbr>c</code>" in page and "+14.2 %" in page
    assert "relative change = (B − A) / |A|" in page


def test_plots_of_runs_without_common_stages_name_what_is_missing(tmp_path, paper_runs):
    runs_dir = tmp_path / "runs"
    b = shutil.copytree(paper_runs.base, runs_dir / "B")
    man = store.read_json(b / "manifest.json")
    man["stages"] = {"spool": man["stages"]["analytic"]}
    store.write_json(b / "manifest.json", man)
    target = tmp_path / "page.html"
    r = run_main("diff", paper_runs.base, b, "--out", runs_dir, "--html", target, "--format", "json")
    assert r.code == 0 and json.loads(r.stdout)["stages_only_in_a"] == ["calibration", "analytic"]
    assert r.err_lines == [f"wrote {target}"]  # stdout stays JSON
    page = target.read_text()
    assert "<li>only run A ran: calibration, analytic</li>" in page and "<li>only run B ran: spool</li>" in page
    assert "The two runs have no stage in common: nothing to overlay." in page


def test_folded_description_shows_no_literal_newline_in_diffs(tmp_path):
    """Regression (issue 22): a folded `description: >` ends with a newline, which `pnsa diff` showed as a literal
    `\\n` (its repr) in the terminal table, the JSON and the diff page. The text is shown with its white space
    normalised; a difference in white space only is still shown, exactly."""
    text = SMALL_SPEC.read_text()
    start = text.index("description: >")
    end = text.index("actuator:", start)
    folded = text[:start] + "description: >\n  A short design,\n  folded over two lines.\n" + text[end:]
    spec = tmp_path / "folded.yaml"
    spec.write_text(folded)
    out = tmp_path / "runs"
    for extra in ((), ("--set", "description=An edited description.")):
        r = run_main("run", spec, "--out", out, "-q", "--no-figures", *extra)
        assert r.code == 0, r.stderr
        time.sleep(1.05)  # a run id per second
    assert store.parse_spec_text(spec.read_text())["description"].endswith("\n")  # the YAML does end with one
    table = run_main("diff", "latest~1", "latest", "--out", out)
    (row,) = [line for line in table.out_lines if line.startswith("│ description")]
    assert "'A short design, folded over two lines.'" in row and "'An edited description.'" in row and "\\n" not in row
    payload = json.loads(run_main("diff", "latest~1", "latest", "--out", out, "--format", "json").stdout)
    (field,) = payload["spec"]
    assert (field["a"], field["b"]) == ("'A short design, folded over two lines.'", "'An edited description.'")
    page = tmp_path / "diff.html"
    assert run_main("diff", "latest~1", "latest", "--out", out, "--html", page).code == 0
    assert "\\n" not in page.read_text() and "A short design, folded over two lines." in page.read_text()
    # texts that differ only in white space are not shown as equal: their reprs, newline and all
    r = run_main("run", spec, "--out", out, "-q", "--no-figures", "--set", "description=A short design, folded over two lines.")
    assert r.code == 0, r.stderr
    payload = json.loads(run_main("diff", "latest~2", "latest", "--out", out, "--format", "json").stdout)
    (field,) = payload["spec"]
    assert field["a"] == repr("A short design, folded over two lines.\n") and field["b"] == repr("A short design, folded over two lines.")
