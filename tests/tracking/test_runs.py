"""RUN references via runs.resolve and `pnsa show`.

Issue 2: RUN arguments accept "a path, an id, a unique id prefix, `latest` and `latest~N`".
"""

from __future__ import annotations

import json
import os

import pytest

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.tracking import runs
from tests.conftest import run_main


@pytest.fixture(scope="module")
def ordered(paper_runs):
    """The session's runs in start order (each started in its own second, see conftest.after_second_of)."""
    listed = [d for d, _ in runs.all_runs(paper_runs.out)]
    assert listed == [paper_runs.base, paper_runs.rerun, paper_runs.kc, paper_runs.forced]
    return listed


def _shortest_unique_prefix(name, others):
    for n in range(1, len(name) + 1):
        if not any(o.startswith(name[:n]) for o in others):
            return name[:n]
    return name


def test_latest_and_latest_n(paper_runs, ordered):
    out = paper_runs.out
    assert runs.resolve("latest", out) == ordered[-1]
    assert runs.resolve("latest~0", out) == ordered[-1]
    assert runs.resolve("latest~1", out) == ordered[-2]
    assert runs.resolve("latest~3", out) == ordered[0]
    with pytest.raises(StoreError, match=r"^latest~4: only 4 run\(s\) in "):
        runs.resolve("latest~4", out)


def test_path_id_and_prefix(paper_runs, ordered, monkeypatch):
    out = paper_runs.out
    target = paper_runs.kc
    assert runs.resolve(str(target), out) == target  # absolute path
    monkeypatch.chdir(out.parent)
    assert runs.resolve(os.path.join(out.name, target.name), out).resolve() == target  # relative path
    assert runs.resolve(target.name, out) == target  # id
    others = [d.name for d in ordered if d != target]
    prefix = _shortest_unique_prefix(target.name, others)
    assert len(prefix) < len(target.name)
    assert runs.resolve(prefix, out) == target  # unique prefix


def test_ambiguous_prefix_and_unknown_run(paper_runs, ordered):
    out = paper_runs.out
    common = os.path.commonprefix([d.name for d in ordered])
    with pytest.raises(SpecError) as info:  # a usage error: exit 2
        runs.resolve(common, out)
    assert info.value.lines() == [f"{common}: ambiguous, matches 4 runs: {', '.join(d.name for d in ordered)} (give more of the id)"]
    with pytest.raises(StoreError, match=r"^nosuchrun: no such run in .* \(give a path, an id, a unique prefix"):
        runs.resolve("nosuchrun", out)


def test_no_runs(tmp_path):
    with pytest.raises(StoreError, match=r"^no runs in "):
        runs.resolve("latest", tmp_path / "empty")


def test_show_resolves_references_and_errors_exit_1(paper_runs, ordered):
    out = paper_runs.out
    r = run_main("show", "latest~1", "--out", out)
    assert r.code == 0 and r.out_lines[0].startswith(ordered[-2].name)
    m = json.loads((ordered[-2] / "manifest.json").read_text())
    assert f"  spec_hash    {m['spec_hash']}" in r.out_lines
    assert "  status       complete" in r.out_lines
    bad = run_main("show", "latest~9", "--out", out)
    assert bad.code == 1 and bad.err_lines == [f"error: latest~9: only 4 run(s) in {out}"]
    amb = run_main("show", "2", "--out", out)
    assert amb.code == 2 and amb.err_lines[0].startswith("2: ambiguous, matches 4 runs: ")
    # an empty reference (an empty run_id cell of a sweep table) names no run, not every run nor the current folder
    for ref in ("", " "):
        empty = run_main("diff", ref, ordered[0].name, "--out", out)
        assert empty.code == 2 and empty.err_lines == [
            "run: empty run reference: give a run id, a unique prefix of one, latest[~N] or a run folder"], empty.stderr


def test_runs_table_lists_every_run_with_key_metrics(paper_runs, ordered):
    r = run_main("runs", "--out", paper_runs.out, "--wide", width=240)
    assert r.code == 0
    rows = [line for line in r.out_lines if any(line.startswith(d.name + " ") for d in ordered)]
    assert len(rows) == 4
    for line in rows:
        assert line.split()[1] == "small-pnsa"
        assert "analytic.k_total_min=" in line and "analytic.q_m0_analytic=" in line
    kc = next(line for line in rows if line.startswith(paper_runs.kc.name))
    assert kc.split()[2] == "actuator.cam.k_c=25000"  # the run made with --set says so
