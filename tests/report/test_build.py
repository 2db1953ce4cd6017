"""The run report (one self-contained HTML page) and `pnsa reproduce`'s reproduction.md / .html.

Expected content from issue 2 (report.html "one self-contained page with the figures, the metrics and
the spec, readable offline"; reproduction.md has, per reproduced number, "the source, the paper's
value, ours, the difference, and the run it came from") and issue 17 (a table of contents with an
anchor per stage and figure, the verdict banner at the top, key metrics rounded to 4 significant
digits with the full value on hover, choices showing the values the models used, internal columns
hidden, reproduction run ids linking to their reports). Verdicts (issue 13) are tested on copies of
a real run whose manifest and checks tables are written here.
"""

from __future__ import annotations

import base64
import html
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from pnsa_cli.pipeline import graph
from pnsa_cli.report import build
from pnsa_cli.report import html as page_html
from pnsa_cli.results import Check, Table, checks_table
from pnsa_cli.tracking import store
from tests.conftest import REPO, SMALL_SPEC, SPECS, run_main

IMG = re.compile(r"<img\b[^>]*\bsrc=(['\"])(.*?)\1", re.S)
KEY_METRICS = {s.name: s.key_metrics for s in graph.STAGES}


class Page(HTMLParser):
    """The parts of a page the tests look at: ids, TOC links, elements inside <details>, table cells."""

    def __init__(self, text: str):
        super().__init__()
        self.ids: list[str] = []
        self.toc_links: list[str] = []
        self.in_details: set[str] = set()
        self._stack: list[tuple[str, dict]] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
            if any(t == "details" and "open" not in d for t, d in self._stack):
                self.in_details.add(a["id"])
        if tag == "a" and any(t == "nav" for t, _ in self._stack) and a.get("href", "").startswith("#"):
            self.toc_links.append(a["href"][1:])
        if tag not in ("img", "meta", "br"):
            self._stack.append((tag, a))

    def handle_endtag(self, tag):
        while self._stack:
            if self._stack.pop()[0] == tag:
                break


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
    for needle in ('src="http', "src='http", 'href="http', "href='http", "<script", "<link", "@import", "url(", "@font-face"):
        assert needle not in lowered, needle
    figures = sorted(run_dir.glob("*/figures/*.png"))
    sources = [m.group(2) for m in IMG.finditer(page)]
    assert len(sources) == len(figures) and len(list((run_dir / "analytic" / "figures").glob("*.png"))) == 3
    embedded = set()
    for src in sources:
        assert src.startswith("data:image/png;base64,"), src[:40]
        embedded.add(base64.b64decode(src.split(",", 1)[1], validate=True))
    assert embedded == {p.read_bytes() for p in figures}  # the very figures of the run, not re-rendered ones


def test_report_has_a_toc_with_an_anchor_per_stage_and_figure(report):
    run_dir, page = report
    parsed = Page(page)
    assert len(parsed.ids) == len(set(parsed.ids)), "duplicate ids"
    assert parsed.toc_links and set(parsed.toc_links) <= set(parsed.ids)  # every TOC link has its target
    assert not set(parsed.toc_links) & parsed.in_details  # ... and none hides in a closed <details>
    for stage in store.read_json(run_dir / "manifest.json")["stages"]:
        assert f"stage-{stage}" in parsed.toc_links
        for fig in (run_dir / stage / "figures").glob("*.png"):
            assert f"fig-{stage}-{fig.stem}" in parsed.toc_links, fig.stem
    assert "nav.toc{position:sticky" in page


def test_report_has_metrics_spec_and_choices(report):
    run_dir, page = report
    assert f"<title>pnsa {run_dir.name}</title>" in page
    for name, value in _metrics(run_dir).items():
        # rounded to 4 significant digits, the full value on hover
        assert f"<td>{name}</td><td class='num' title='{value!r}'>{build.fmt(value)}</td>" in page, name
    spec_text = (run_dir / "spec.yaml").read_text()
    assert "<pre>" + html.escape(spec_text) + "</pre>" in page
    # small.yaml calibrates nothing: the choice shown is the spec's own value, with its unit
    assert "<tr><td><code class='id'>actuator.<wbr>a</code></td><td title='0.0286'>0.0286 m</td><td>the spec</td>" in page
    assert "Paper values reproduced" in page and "Braun 2018, C.5" in page
    assert "run status <span class='s-complete'>complete</span>" in page


def test_key_metrics_are_cards_with_units_rounded_and_full_precision_on_hover(report):
    run_dir, page = report
    m = _metrics(run_dir)
    for name in KEY_METRICS["analytic"]:
        value = m[name]
        card = re.search(rf"<div class='card' title='analytic\.{name} = {re.escape(repr(value))} [^']*'>.*?</div></div>", page)
        assert card, name
        assert f"<span class='v'>{build.fmt(value)}</span>" in card.group(0)
    shown = build.fmt(m["k_total_min"])
    assert len(shown.lstrip("-").replace(".", "").lstrip("0")) <= 4  # 4 significant digits
    assert f"<span class='v'>{shown}</span><span class='u'>Nm/rad</span>" in page  # with its unit


def test_reproduction_table_hides_its_flag_and_shows_undefined_differences_as_a_dash(paper_small):
    run = paper_small.braun
    page = (run / "report.html").read_text()
    shown = page[page.index("id='reproduction-mechanism'"):]
    shown = shown[: shown.index("</table>")]
    assert "rel_diff_defined" not in shown and ">True<" not in shown and ">yes<" not in shown
    rows = pq.read_table(run / "mechanism" / "reproduction.parquet").to_pandas()
    assert not rows.rel_diff_defined.all()  # C.6: the paper's motor force at the origin is 0
    undefined = rows[~rows.rel_diff_defined].iloc[0]
    cell = re.search(rf"<td>{re.escape(undefined.source)}</td>.*?</tr>", shown, re.S).group(0)
    assert "<td class='num' title='nan'>—</td>" in cell
    defined = rows[rows.rel_diff_defined].iloc[0]
    cell = re.search(rf"<td>{re.escape(defined.source)}</td>.*?</tr>", shown, re.S).group(0)
    assert f">{100 * defined.rel_diff:+.3g} %</td>" in cell  # signed, in percent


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


LONG_NAMES = ("multistart_abandoned_nonlinear", "saving_nonlinear_optimal", "mean_abs_u2_none_optimal")


def _css_rule(selector: str) -> str:
    found = re.search(r"(?:^|[}\n])" + re.escape(selector) + r"\{([^}]*)\}", page_html.CSS)
    assert found, selector
    return found.group(1)


def test_metric_cards_and_check_names_never_break_mid_word():
    """Regression (issue 22): `codesign.saving_nonlinear_optim|al` broke inside a word at 1280 px. An identifier may
    wrap only after `_` or `.`: a <wbr> there, and neither `overflow-wrap: anywhere` nor `word-break: break-all`."""
    metrics = pd.DataFrame({"stage": "codesign", "metric": list(LONG_NAMES), "value": 1.0, "unit": "1", "description": "d"})
    cards = build._summary_cards(metrics, ["codesign"], {"codesign": LONG_NAMES})
    assert "<div class='k'>codesign.<wbr>multistart_<wbr>abandoned_<wbr>nonlinear</div>" in cards
    checks = pd.DataFrame({"stage": "codesign", "check": list(LONG_NAMES), "status": "pass", "value": 1.0, "limit": 1.0, "unit": "1",
                           "message": "m"})
    rows = page_html.checks_table(checks)
    assert "<td><code class='id'>multistart_<wbr>abandoned_<wbr>nonlinear</code></td>" in rows
    # the only break opportunities inside a name are the <wbr>s: no text run of a name is split otherwise
    for name in LONG_NAMES:
        assert page_html.ident(name).replace("<wbr>", "") == name and page_html.ident(name).count("<wbr>") == name.count("_")
    assert "overflow-wrap:anywhere" not in _css_rule(".card .k")
    id_rule = _css_rule(".id,.card .k")  # the identifier class overrides `code{overflow-wrap:anywhere}`
    assert "overflow-wrap:normal" in id_rule and "word-break:normal" in id_rule
    assert "break-all" not in page_html.CSS
    assert page_html.ident("a<b>_c") == "a&lt;b&gt;_<wbr>c"  # escaped first, so a name cannot inject markup


def test_fmt_rounds_to_four_significant_digits():
    assert build.fmt(float("nan")) == "—" and build.fmt(float("inf")) == "inf"
    assert build.fmt(0.0) == "0" and build.fmt(1.5) == "1.5" and build.fmt(-1.898571) == "-1.899"
    assert build.fmt(27.5037) == "27.5" and build.fmt(21900.0) == "21900" and build.fmt(123456.7) == "123500"
    assert build.fmt(-5.3966e-04) == "-5.397e-04" and build.fmt(2.5e6) == "2.500e+06" and build.fmt(0.0012346) == "0.001235"
    assert build.fmt(True) == "yes" and build.fmt(3) == "3" and build.fmt("x") == "x"
    md = build.markdown_table(pd.DataFrame({"a": ["x|y"], "b": [1.0]}))
    assert md.splitlines() == ["| a | b |", "|---|---|", "| x\\|y | 1 |"]


# ----------------------------------------------------------------------------------------------
# Verdict banner (issue 13) and the choices of a calibrated design, on copies of a real run


def _copy_run(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _set_verdict(run: Path, status: str | None, checks: dict[str, list[Check]]) -> None:
    man = store.read_json(run / "manifest.json")
    if status is None:
        man.pop("verdict", None)
    else:
        failed = [f"{s}.{c.name}" for s, cs in checks.items() for c in cs if c.status == "fail"]
        warned = [f"{s}.{c.name}" for s, cs in checks.items() for c in cs if c.status == "warn"]
        man["verdict"] = {"status": status, "failed": failed, "warned": warned}
    store.write_json(run / "manifest.json", man)
    for stage, cs in checks.items():
        store.write_table(run / stage / "checks.parquet", checks_table(stage, cs))


STABLE = Check("stable_equilibrium_everywhere", "fail", "No stable equilibrium within ±1 rad for q_m in [0, 0.163].", 0.163, 0.0, "1")
GEOMETRY = Check("geometry_plausible", "warn", "The fitted connector e = 0.425 m is 5.5 × L0, beyond the plausible 2 L0.", 0.425, 0.154, "m")
OK = Check("origin_stiffness_finite", "pass", "k_a(0, q_m) is finite at every slider position.", 1.0, 1.0, "1")


@pytest.mark.parametrize(
    ("status", "checks", "head", "listed"),
    [
        ("feasible", {"analytic": [OK]}, "Design feasible: every check passed (1 check)", []),
        ("warnings", {"analytic": [OK, GEOMETRY]}, "Design works, with warnings", [GEOMETRY]),
        ("infeasible", {"analytic": [STABLE, GEOMETRY, OK]}, "Design infeasible", [STABLE, GEOMETRY]),
        (None, {}, "Verdict unknown", []),
    ],
)
def test_verdict_banner_is_at_the_top_with_every_non_passing_check(tmp_path, paper_runs, status, checks, head, listed):
    run = _copy_run(paper_runs.base, tmp_path / paper_runs.base.name)
    _set_verdict(run, status, checks)
    page = build.report_html(run, KEY_METRICS)
    banner = re.search(r"<section id='verdict' class='banner (\w+)'>(.*?)</section>", page, re.S)
    assert banner and banner.group(1) == (status or "unknown")
    assert page.index("id='verdict'") < page.index("id='summary'") < page.index("id='stage-analytic'")
    assert f"<div class='head'>{html.escape(head)}" in banner.group(2)
    for c in listed:
        assert f"<code class='id'>{page_html.ident('analytic.' + c.name)}</code>: {html.escape(c.message)}" in banner.group(2)
    assert banner.group(2).count("<li>") == len(listed)
    if checks:  # the stage's checks table, failures first, open when something did not pass
        section = page[page.index("id='stage-analytic'"):]
        assert ("<details id='checks-analytic' open>" in section) == bool(listed)
        for c in checks["analytic"]:
            assert f"<td class='s-{c.status}'>{c.status}</td><td><code class='id'>{page_html.ident(c.name)}</code></td>" in section


def test_choices_show_the_calibrated_value_beside_the_starting_value(tmp_path, paper_runs):
    run = _copy_run(paper_runs.base, tmp_path / paper_runs.base.name)
    params = pd.DataFrame({"parameter": ["a", "e"], "value": [0.08731717, 0.4253794], "unit": ["m", "m"], "source": ["calibrated", "spec"],
                           "lower": [0.005, float("nan")], "upper": [0.2, float("nan")]})
    store.write_table(run / "calibration" / "parameters.parquet", Table(params, {c: "" for c in params.columns}))
    page = build.report_html(run, KEY_METRICS)
    assert ("<tr><td><code class='id'>actuator.<wbr>a</code></td><td class='num' title='0.08731717'>0.08732 m</td>"
            "<td>calibrated, from the spec&#x27;s starting value 0.0286 m</td>") in page
    # e is not calibrated here: the models used the spec's value
    assert "<tr><td><code class='id'>actuator.<wbr>e</code></td><td title='0.02'>0.02 m</td><td>the spec</td>" in page
    # a spec that leaves a out and starts the fit at the unknown's initial value (as the paper spec does)
    spec = store.parse_spec_text((run / "spec.yaml").read_text())
    spec["actuator"]["a"] = None
    spec["calibration"] = {"unknowns": [{"name": "a", "lower": 0.005, "upper": 0.2, "initial": 0.03}]}
    (run / "spec.yaml").write_text(store.dump_yaml(spec))
    page = build.report_html(run, KEY_METRICS)
    assert ("<tr><td><code class='id'>actuator.<wbr>a</code></td><td class='num' title='0.08731717'>0.08732 m</td>"
            "<td>calibrated, from the starting value 0.03 m (calibration.unknowns)</td>") in page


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
    assert row["ours"] == build.fmt(k_total_min)  # 4 significant digits
    assert float(row["abs_diff"]) == pytest.approx(k_total_min + 1.9, rel=1e-3)
    assert row["rel_diff"] == f"{100 * (k_total_min + 1.9) / 1.9:+.3g} %"
    assert row["unit"] == "Nm/rad" and row["run"] == f"[{run_dir.name}]({run_dir.name}/report.html)"
    assert {"source", "quantity", "paper", "ours", "unit", "abs_diff", "rel_diff", "verdict", "tolerance", "run", "note"} == set(row)
    stored = pq.read_table(run_dir / "analytic" / "reproduction.parquet").to_pandas().set_index("source").loc["Braun 2018, C.5"]
    # a prediction here (small.yaml calibrates nothing): reproduced within its stated tolerance, or it differs
    assert row["tolerance"] == f"±{100 * stored.tolerance:.3g} %"
    assert row["verdict"] == ("reproduced" if abs(k_total_min + 1.9) / 1.9 <= stored.tolerance else "differs") == stored.verdict
    page = (out / "reproduction.html").read_text()
    assert page.startswith("<!doctype html>") and "<td>Braun 2018, C.5</td>" in page
    assert f"<td><a href='{run_dir.name}/report.html'>{run_dir.name}</a></td>" in page  # a relative link to the run's report
    assert (out / f"{run_dir.name}/report.html").is_file()
    assert 'src="http' not in page and "<script" not in page and "rel_diff_defined" not in page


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


# ----------------------------------------------------------------------------------------------
# "Paper values reproduced" only on the papers' designs (issue 22)


def test_the_paper_specs_are_the_papers_designs():
    """The rule's values (pnsa_cli/papers/designs.py) are the paper specs' own: each stage of a paper spec, and of its
    reduced-resolution test copies, is its paper's design."""
    from pnsa_cli.papers import designs

    for path, stages in ((REPO / "specs/paper/braun2018-pnsa.yaml", designs.BRAUN2018_STAGES), (SPECS / "braun_small.yaml", designs.BRAUN2018_STAGES),
                         (SMALL_SPEC, ("calibration", "analytic")), (REPO / "specs/paper/schmit2012-arm.yaml", ("codesign", "spool")),
                         (SPECS / "schmit_small.yaml", ("codesign", "spool"))):
        spec = store.parse_spec_text(path.read_text())
        for stage in stages:
            assert build.paper_design(spec, stage) is None, (path.name, stage, build.paper_design(spec, stage))
    paper = store.parse_spec_text((REPO / "specs/paper/braun2018-pnsa.yaml").read_text())
    for field, number in designs.BRAUN2018_ACTUATOR.items():
        section, part, name = field.split(".")
        assert paper[section][part][name] == number.value, field


def test_paper_values_reproduced_only_on_the_papers_designs(tmp_path):
    """Regression (issue 22): a design that is not the paper's (here the cam spring changed) showed its stages'
    rows under "Paper values reproduced", with reproduced/differs verdicts. They are labelled the paper's values
    beside this design's, with the reason and without a verdict; the paper's design keeps its section."""
    out = tmp_path / "runs"
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--no-figures", "--set", "actuator.cam.k_c=25000")
    assert r.code == 0, r.stderr
    page = (Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip()) / "report.html").read_text()
    assert "Paper values reproduced" not in page
    for stage in ("analytic",):  # (small.yaml calibrates nothing: its calibration has no rows)
        section = page[page.index(f"id='reproduction-{stage}'"):]
        section = section[: section.index("</table>")]
        assert section.startswith(f"id='reproduction-{stage}'>The paper's values beside this design's (not the paper's design)</h3>")
        assert "actuator.cam.k_c is 25000 N/m, the prototype&#x27;s 21900 N/m (Braun 2018, Fig. 6)" in section
        head = section[section.index("<thead>"):section.index("</thead>")]
        assert "<th>verdict</th>" not in head and "<th>tolerance</th>" not in head and "<th>paper</th>" in head
        assert ">reproduced<" not in section and ">differs<" not in section
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--no-figures")  # the paper's design: the section as before
    assert r.code == 0, r.stderr
    page = (Path(r.out_lines[-1].rsplit(" -> ", 1)[1].strip()) / "report.html").read_text()
    assert page.count("Paper values reproduced</h3>") == 1 and "not the paper's design" not in page
