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

import pytest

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
