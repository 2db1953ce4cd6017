"""The run report (one self-contained HTML page) and `pnsa reproduce`'s reproduction.md / .html.

Expected content from issue 2: report.html "one self-contained page with the figures, the metrics and
the spec, readable offline"; reproduction.md has, per reproduced number, "the source, the paper's
value, ours, the difference, and the run it came from", starting with C.5's stiffness range.
"""

from __future__ import annotations

import base64
import html
import re
import shutil

import pyarrow.parquet as pq
import pytest

from pnsa_cli.report import build
from tests.conftest import SMALL_SPEC, run_main

IMG = re.compile(r"<img\b[^>]*\bsrc=(['\"])(.*?)\1", re.S)


def _metrics(run_dir, stage="analytic"):
    t = pq.read_table(run_dir / "metrics.parquet").to_pydict()
    return {m: v for s, m, v in zip(t["stage"], t["metric"], t["value"], strict=True) if s == stage}


@pytest.fixture(params=["base", "rerun"])
def report(request, paper_runs):
    run_dir = getattr(paper_runs, request.param)
    return run_dir, (run_dir / "report.html").read_text(encoding="utf-8")


def test_report_is_self_contained(report):
    run_dir, page = report
    assert page.startswith("<!doctype html>") and page.rstrip().endswith("</html>")
    lowered = page.lower()
    for needle in ('src="http', "src='http", 'href="http', "href='http", "<script", "<link", "@import", "url("):
        assert needle not in lowered, needle
    figures = sorted(run_dir.glob("*/figures/*.png"))
    sources = [m.group(2) for m in IMG.finditer(page)]
    assert len(sources) == len(figures) and len(list((run_dir / "analytic" / "figures").glob("*.png"))) == 3
    embedded = set()
    for src in sources:
        assert src.startswith("data:image/png;base64,"), src[:40]
        embedded.add(base64.b64decode(src.split(",", 1)[1], validate=True))
    assert embedded == {p.read_bytes() for p in figures}  # the very figures of the run, not re-rendered ones


def test_report_has_metrics_spec_and_choices(report):
    run_dir, page = report
    assert f"<title>pnsa {run_dir.name}</title>" in page
    for name in _metrics(run_dir):
        assert f"<td>{name}</td>" in page, name
    spec_text = (run_dir / "spec.yaml").read_text()
    assert "<pre>" + html.escape(spec_text) + "</pre>" in page
    assert '<td>actuator.a</td><td class="num">0.0286</td>' in page  # notes table: field, resolved value
    assert "Paper values reproduced" in page and "Braun 2018, C.5" in page
    assert "class='complete'>complete</b>" in page


def test_report_escapes_spec_text(tmp_path, paper_runs):
    """A description is free text; it must show as text, not run as markup (stage cache key unchanged: a hit)."""
    evil = "<script>alert(1)</script> & <img src=http://x>"
    out = tmp_path / "runs"
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--cache", paper_runs.cache, "--set", f"description={evil}")
    assert r.code == 0, r.stderr
    (run_dir,) = [p for p in out.iterdir() if not p.name.startswith(".")]
    page = (run_dir / "report.html").read_text()
    assert "<script" not in page.lower()
    assert all(src.startswith("data:image/png;base64,") for _, src in IMG.findall(page))  # no injected <img>
    assert html.escape(evil) in page


def test_fmt_and_markdown_table():
    import pandas as pd

    assert build.fmt(float("nan")) == "—"
    assert build.fmt(0.0) == "0" and build.fmt(1.5) == "1.5" and build.fmt(-1.898571) == "-1.89857"
    assert build.fmt(1.23456789e-7) == "1.2346e-07" and build.fmt(2.5e6) == "2.5000e+06"
    md = build._markdown_table(pd.DataFrame({"a": ["x|y"], "b": [1.0]}))
    assert md.splitlines() == ["| a | b |", "|---|---|", "| x\\|y | 1 |"]


# ----------------------------------------------------------------------------------------------
# pnsa reproduce


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory, paper_runs):
    """`pnsa reproduce` over a folder holding the small paper spec (and, separately, a broken one).

    The spec folder is a copy of tests/specs/small.yaml rather than specs/paper/, so the test does not
    grow with every paper spec other stages add; the runs folder starts with the session cache (a hit).
    """
    root = tmp_path_factory.mktemp("reproduce")
    specs = root / "specs"
    specs.mkdir()
    shutil.copy(SMALL_SPEC, specs / "braun2018-small.yaml")
    out = root / "runs"
    out.mkdir()
    shutil.copytree(paper_runs.cache, out / ".cache")
    r = run_main("reproduce", specs, "--out", out, "-q")
    return r, out


def _md_rows(md: str) -> list[dict[str, str]]:
    table = [line for line in md.splitlines() if line.startswith("|")]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    return [dict(zip(header, [c.strip() for c in line.strip("|").split("|")], strict=True)) for line in table[2:]]


def test_reproduce_writes_md_and_html_with_the_c5_row(reproduced):
    r, out = reproduced
    assert r.code == 0, r.stderr
    assert r.out_lines[-1] == f"wrote {out / 'reproduction.md'} and {out / 'reproduction.html'}"
    (run_dir,) = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    md = (out / "reproduction.md").read_text()
    assert md.startswith("# Reproduction of the papers\n")
    rows = _md_rows(md)
    c5 = [row for row in rows if row["source"] == "Braun 2018, C.5"]
    assert len(c5) == 1
    (row,) = c5
    k_total_min = _metrics(run_dir)["k_total_min"]
    assert float(row["paper"]) == -1.9  # Braun 2018, C.5: k_a in [-1.9, inf) Nm/rad
    assert float(row["ours"]) == pytest.approx(k_total_min, rel=1e-5)  # fmt() keeps 6 significant digits
    assert float(row["abs_diff"]) == pytest.approx(k_total_min + 1.9, abs=1e-6)
    assert row["unit"] == "Nm/rad" and row["run"] == run_dir.name
    assert {"source", "quantity", "paper", "ours", "unit", "abs_diff", "rel_diff", "run", "note"} == set(row)
    page = (out / "reproduction.html").read_text()
    assert page.startswith("<!doctype html>") and "<td>Braun 2018, C.5</td>" in page and run_dir.name in page
    assert 'src="http' not in page and "<script" not in page


def test_reproduce_lists_failed_specs_and_exits_1(tmp_path):
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "broken.yaml").write_text("name: broken\nactuator: {cam: {k_c: -5}}\n")
    out = tmp_path / "runs"
    r = run_main("reproduce", specs, "--out", out, "-q")
    assert r.code == 1 and "Traceback" not in r.stderr
    md = (out / "reproduction.md").read_text()
    assert "_No rows: no stage reproduced a paper value._" in md
    assert f"- `{specs / 'broken.yaml'}`: " in md and "actuator.cam.k_c: must be > 0 N/m (got -5)" in md


def test_reproduce_without_specs_is_a_spec_error(tmp_path):
    r = run_main("reproduce", tmp_path, "--out", tmp_path / "runs", "-q")
    assert (r.code, r.err_lines) == (2, [f"{tmp_path}: no *.yaml specs"])
