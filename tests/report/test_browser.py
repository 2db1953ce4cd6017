"""Every report and diff page of the paper runs, and of one sweep, in a real browser (issue 17, "Done when").

Headless Chromium (Debian's `chromium`, which `make browser` installs) loads each page from disk at a
1280 px wide viewport and the test asserts: no console errors, every image loaded (naturalWidth > 0),
every link of the table of contents lands on a rendered element, no element wider than the viewport,
and no request leaves the page (only file: and data: URLs). Skipped, with the reason, where chromium
is not installed.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import urlparse

import pandas as pd
import pytest

from pnsa_cli.report import build, html
from pnsa_cli.report.build import reproduction_documents, reproduction_rows
from pnsa_cli.tracking import store
from tests.conftest import SPECS, run_main
from tests.report.browser import Browser, find_chromium

CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (`make browser` installs Debian's chromium)")

WIDTH = 1280
SCROLL_PADDING_PX = 16  # the pages' scroll-padding-top (.6em), so a heading does not touch the window's edge


@pytest.fixture(scope="module")
def browser():
    with Browser(CHROMIUM) as b:
        yield b


@pytest.fixture(scope="module")
def pages(paper_small, braun_pair, tmp_path_factory) -> dict[str, Path]:
    """Name -> HTML file: both paper reports, the reproduction page, diff pages (same design, different
    designs), and a sweep's report and its points' reports where the sweep writes them."""
    out = paper_small.out
    found = {"report braun": paper_small.braun / "report.html", "report schmit": paper_small.schmit / "report.html"}
    md, page = reproduction_documents(reproduction_rows([paper_small.braun, paper_small.schmit]), [], page_dir=out)
    store.write_text(out / "reproduction.html", page)
    found["reproduction"] = out / "reproduction.html"
    root = tmp_path_factory.mktemp("browser-pages")
    for name, (a, b) in {"diff same design": braun_pair, "diff different designs": (paper_small.braun, paper_small.schmit)}.items():
        target = root / f"{name.replace(' ', '-')}.html"
        r = run_main("diff", a, b, "--out", out, "--html", target)
        assert r.code == 0, r.stderr
        found[name] = target
    sweeps = root / "sweep-runs"  # every point a run (--runs): the sweep's page links their pages
    r = run_main("sweep", "--runs", SPECS / "small.yaml", "--grid", "actuator.cam.k_c=18000,24000", "--out", sweeps, "--workers", "1")
    assert r.code == 0, r.stderr
    lean = root / "sweep-rows"  # the default: points are rows, the --best design a run
    r = run_main("sweep", SPECS / "small.yaml", "--grid", "actuator.cam.k_c=18000,24000", "--out", lean, "--workers", "1",
                 "--best", "analytic.k_total_min=min")
    assert r.code == 0, r.stderr
    for folder in (sweeps, lean):
        for report in sorted((folder / "sweeps").glob("*/report.html")):  # the sweep's own page
            found[f"sweep {folder.name} {report.parent.name}"] = report
    points = sorted(p for p in sweeps.glob("*/report.html"))
    assert len(points) == 2 and len(list(lean.glob("*/report.html"))) == 1
    for report in [*points, *lean.glob("*/report.html")]:
        found[f"sweep point {report.parent.name}"] = report
    return found


def _problems(facts: dict) -> list[str]:
    problems = [f"console error: {e}" for e in facts["console_errors"]]
    problems += [f"image {i['alt']!r} did not load" for i in facts["images"] if not i["complete"] or i["naturalWidth"] <= 0]
    for link in facts["toc"]:
        if not link["found"]:
            problems.append(f"TOC link #{link['id']} has no target")
        elif link["height"] <= 0 or link["width"] <= 0:
            problems.append(f"TOC link #{link['id']} lands on an element that is not rendered")
        elif not -2 <= link["top"] <= SCROLL_PADDING_PX and not link["atEnd"]:
            problems.append(f"TOC link #{link['id']} scrolls its target to {link['top']:.0f} px, not to the top")
    if facts["scrollWidth"] > facts["viewport"]:
        problems.append(f"the page scrolls sideways: {facts['scrollWidth']} px wide at a {facts['viewport']} px viewport")
    problems += [f"wider than the viewport: {w}" for w in facts["wide"]]
    problems += [f"request leaves the page: {u[:80]}" for u in facts["requests"] if urlparse(u).scheme not in ("file", "data")]
    return problems


def test_every_page_renders_cleanly_in_chromium(browser, pages):
    assert {"report braun", "report schmit", "reproduction", "diff same design", "diff different designs"} <= set(pages)
    problems = {}
    for name, path in pages.items():
        facts = browser.render(path, width=WIDTH)
        assert facts["viewport"] == WIDTH
        found = _problems(facts)
        if name.startswith(("report", "diff")):
            if not facts["toc"]:
                found.append("no table of contents")
            if name != "diff different designs" and not facts["images"]:
                found.append("no figures")
        if found:
            problems[name] = found
    assert not problems, problems


def test_the_checks_see_a_page_that_breaks_them(browser, tmp_path):
    """The same checks on a page with each defect: a broken image, a dangling TOC link, a too-wide element,
    a console error and an outside request (blocked by the offline profile, still requested)."""
    bad = tmp_path / "bad.html"
    bad.write_text(
        "<!doctype html><html><body><nav class='toc'><a href='#nowhere'>x</a></nav>"
        "<img alt='broken' src='data:image/png;base64,AAAA'><div style='width:2000px'>wide</div>"
        "<script>console.error('boom')</script><img alt='remote' src='http://127.0.0.1:9/x.png'></body></html>"
    )
    problems = _problems(browser.render(bad, width=WIDTH))
    text = "\n".join(problems)
    for needle in ("console error", "image 'broken' did not load", "TOC link #nowhere has no target", "scrolls sideways",
                   "wider than the viewport: div", "request leaves the page: http://127.0.0.1:9/x.png"):
        assert needle in text, (needle, problems)


# Per element: the characters after which its text moves to a new line. A break is between words when the
# character before it is `_`, `.` or white space (the <wbr> after `_` and `.` splits the text nodes there).
LINE_BREAKS = r"""
(() => [...document.querySelectorAll('.card .k, td code')].map(el => {
  const walker = document.createTreeWalker(el, NodeFilter.SHOW_TEXT);
  const chars = [];
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    for (let i = 0; i < node.length; i++) {
      const range = document.createRange(); range.setStart(node, i); range.setEnd(node, i + 1);
      const rects = range.getClientRects();
      if (rects.length) chars.push({c: node.data[i], top: rects[0].top});
    }
  }
  const after = [];
  for (let i = 1; i < chars.length; i++) if (chars[i].top > chars[i - 1].top + 2) after.push(i);
  return {text: el.textContent, lines: after.length + 1, breaks: after.map(i => [el.textContent.slice(0, i), chars[i - 1].c])};
}))()
"""


def test_metric_cards_and_check_names_never_break_mid_word_in_chromium(browser, tmp_path):
    """Regression (issue 22): at 1280 px `codesign.saving_nonlinear_optim|al` broke inside a word. Measured: every line
    break in a card's name and in a check name comes after `_` or `.`, and some of them do wrap (the test sees wrapping)."""
    names = ["multistart_abandoned_nonlinear", "saving_nonlinear_optimal", "mean_abs_u2_none_optimal", "cost_nonlinear_optimal",
             "stiffness_constraint_met_at_every_waypoint"]
    metrics = pd.DataFrame({"stage": "codesign", "metric": names, "value": 0.9858, "unit": "N^2 m^2 s", "description": "d"})
    cards = build._summary_cards(metrics, ["codesign"], {"codesign": names})
    message = "a long message that takes the table's width, so that the check column is as narrow as its content lets it be " * 3
    checks = pd.DataFrame({"stage": "codesign", "check": names, "status": "pass", "value": 1.0, "limit": 1.0, "unit": "1", "message": message})
    body = f"<h1>cards</h1>{cards}<h2>checks</h2>{html.checks_table(checks)}"
    target = tmp_path / "names.html"
    target.write_text(html.page("names", html.toc("names", []), body))
    facts = browser.render(target, width=WIDTH, measure=LINE_BREAKS)
    measured = facts["measured"]
    assert len(measured) == 2 * len(names)
    mid_word = [(m["text"], before) for m in measured for before, c in m["breaks"] if c not in "_. "]
    assert not mid_word, mid_word
    assert any(m["lines"] > 1 for m in measured)  # the layout does wrap names: the check above is not vacuous
