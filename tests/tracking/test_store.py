"""The run folder on disk: layout, manifest, metrics.parquet, Parquet units and run ids, figures.

Expected layout and fields from issue 2 ("Runs") and README.md ("Run folders"); tables are read back
with pyarrow directly, not through pnsa's store, so a bug in the reader cannot hide one in the writer.
"""

from __future__ import annotations

import json
import platform
import re
import xml.etree.ElementTree as ET
from datetime import datetime
from importlib import metadata

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from pnsa_cli import __version__, results
from pnsa_cli import spec as spec_mod
from pnsa_cli.errors import StoreError
from pnsa_cli.pipeline import graph
from pnsa_cli.tracking import store
from tests.conftest import REPO, SMALL_SPEC


def manifest(run_dir):
    return json.loads((run_dir / "manifest.json").read_text())


@pytest.fixture(params=["base", "rerun", "kc"])
def run_dir(request, paper_runs):
    """A computed run, a cache-hit run and a run with an override: all must look the same on disk."""
    return getattr(paper_runs, request.param)


def test_layout(run_dir):
    stages = list(manifest(run_dir)["stages"])
    assert "analytic" in stages
    top = sorted(p.name for p in run_dir.iterdir())
    assert top == sorted(["manifest.json", "metrics.parquet", "report.html", "spec.yaml", *stages])
    for name in stages:
        files = {p.name for p in (run_dir / name).iterdir()}
        tables = {f"{t}.parquet" for t in graph.by_name()[name].tables}
        assert files - {"figures"} == tables | {"stage.json", "checks.parquet"}, name
    stage = sorted(p.name for p in (run_dir / "analytic").iterdir())
    assert stage == [
        "checks.parquet",
        "curves.parquet",
        "figures",
        "minimal.parquet",
        "reproduction.parquet",
        "stage.json",
        "stiffness.parquet",
    ]


def test_manifest_fields(run_dir):
    m = manifest(run_dir)
    assert m["run_id"] == run_dir.name
    assert re.fullmatch(r"\d{8}T\d{6}Z_small-pnsa_[0-9a-f]{8}", m["run_id"])
    assert m["status"] == "complete"
    assert re.fullmatch(r"[0-9a-f]{64}", m["spec_hash"]) and m["run_id"].endswith(m["spec_hash"][:8])
    started = datetime.fromisoformat(m["started"].replace("Z", "+00:00"))
    ended = datetime.fromisoformat(m["ended"].replace("Z", "+00:00"))
    assert started <= ended and m["seconds"] >= 0
    assert m["run_id"].startswith(started.strftime("%Y%m%dT%H%M%SZ"))
    env = m["environment"]
    assert env["pnsa"] == __version__
    assert env["python"] == platform.python_version()
    assert env["platform"] == platform.platform()
    for pkg in ("numpy", "scipy", "pandas", "pyarrow", "pydantic", "matplotlib", "cvxpy"):
        assert env["packages"][pkg] == metadata.version(pkg)
    assert re.fullmatch(r"[0-9a-f]{40}", env["git"]["commit"])  # the tests run in a git checkout
    assert isinstance(env["git"]["dirty"], bool)
    assert "analytic" in m["stages"]
    for stage in m["stages"].values():
        assert stage["status"] == "complete" and stage["cache"] in ("hit", "miss")
        assert isinstance(stage["seconds"], float | int) and stage["seconds"] >= 0
        assert re.fullmatch(r"[0-9a-f]{20}", stage["key"])


def test_manifest_table_hashes_match_the_files(run_dir):
    hashes = manifest(run_dir)["tables"]
    expected = {f"{n}/{t}.parquet" for n in manifest(run_dir)["stages"] for t in graph.produced_tables(graph.by_name()[n])}
    assert set(hashes) == expected
    assert {f"analytic/{t}.parquet" for t in ("curves", "minimal", "reproduction", "stiffness")} <= expected
    for rel, h in hashes.items():
        assert store.table_hash(store.read_table(run_dir / rel)) == h, rel


def test_spec_yaml_is_the_resolved_spec(paper_runs):
    for run_dir, overrides in ((paper_runs.base, []), (paper_runs.kc, ["actuator.cam.k_c=25000"])):
        written = yaml.safe_load((run_dir / "spec.yaml").read_text())
        expected = spec_mod.resolved_dict(
            spec_mod.parse(spec_mod.apply_overrides(yaml.safe_load(SMALL_SPEC.read_text()), overrides))
        )
        assert written == expected
        assert written["analytic"]["minimal"] is None and written["stages"] is None  # defaults filled in
    assert yaml.safe_load((paper_runs.kc / "spec.yaml").read_text())["actuator"]["cam"]["k_c"] == 25000.0


def test_metrics_parquet_columns_and_types(run_dir):
    schema = pq.read_schema(run_dir / "metrics.parquet")
    assert schema.names[:4] == ["stage", "metric", "value", "unit"]
    assert schema.field("value").type == pa.float64()
    frame = pq.read_table(run_dir / "metrics.parquet").to_pandas()
    stages = list(manifest(run_dir)["stages"])
    assert len(frame) > 0 and set(frame["stage"]) <= set(stages) and "analytic" in set(frame["stage"])
    assert not frame.duplicated(["stage", "metric"]).any()
    assert np.isfinite(frame["value"]).all()
    stage_metrics = {
        (n, m["name"]): m["value"]
        for n in stages
        for m in json.loads((run_dir / n / "stage.json").read_text())["metrics"]
    }
    table = dict(zip(zip(frame["stage"], frame["metric"], strict=True), frame["value"], strict=True))
    assert table == stage_metrics
    assert {"k_total_min", "q_m0_analytic", "k_II1"} <= set(frame[frame["stage"] == "analytic"]["metric"])


def test_every_parquet_column_has_a_unit_and_the_run_id(run_dir):
    files = sorted(run_dir.rglob("*.parquet"))
    assert len(files) == 1 + len(manifest(run_dir)["tables"])
    run_id = manifest(run_dir)["run_id"]
    for path in files:
        schema = pq.read_schema(path)
        meta = schema.metadata
        assert meta[b"pnsa.run_id"].decode() == run_id, path
        units = json.loads(meta[b"pnsa.units"])
        assert set(units) == set(schema.names), path
        for f in schema:
            assert f.metadata is not None and b"unit" in f.metadata, (path, f.name)
            assert f.metadata[b"unit"].decode() == units[f.name]
        if path.parent != run_dir:
            assert meta[b"pnsa.stage"].decode() == path.parent.name


def test_numeric_columns_have_a_nonempty_unit(paper_runs):
    offenders = []
    for path in sorted(paper_runs.base.rglob("*.parquet")):
        for f in pq.read_schema(path):
            if (pa.types.is_floating(f.type) or pa.types.is_integer(f.type)) and not f.metadata[b"unit"]:
                offenders.append(f"{path.parent.name}/{path.name}:{f.name}")
    assert offenders == []


def test_readme_documents_the_table_columns_and_units(run_dir):
    """Every table's columns and units as README.md's run-folder table lists them."""
    readme = (REPO / "README.md").read_text()
    for rel in ("analytic/stiffness.parquet", "analytic/curves.parquet"):
        row = next(line for line in readme.splitlines() if line.startswith(f"| `{rel}`"))
        documented = row.split("|")[2].strip()
        schema = pq.read_schema(run_dir / rel)
        actual = ", ".join(f"{f.name} [{f.metadata[b'unit'].decode()}]" for f in schema)
        assert documented == actual, rel


def test_figures_are_png_and_svg(run_dir):
    info = json.loads((run_dir / "analytic" / "stage.json").read_text())
    assert sorted(info["figures"]) == ["analytic_curves", "analytic_modes", "analytic_stiffness"]
    for name in info["figures"]:
        png = (run_dir / "analytic" / "figures" / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
        root = ET.fromstring((run_dir / "analytic" / "figures" / f"{name}.svg").read_bytes())
        assert root.tag == "{http://www.w3.org/2000/svg}svg"


def test_stiffness_table_values_are_the_closed_forms(paper_runs):
    """A sanity anchor on the numbers the store carries: k_a0 = k_I1 + k_II1 row by row (issue 2), and the
    k_total_min metric is the table's first row (q_m = 0)."""
    st = pq.read_table(paper_runs.base / "analytic" / "stiffness.parquet").to_pandas()
    assert np.allclose(st["k_a0"], st["k_I1"] + st["k_II1"], rtol=1e-12, atol=1e-12)
    assert st["q_m"].iloc[0] == 0.0 and len(st) == 41  # tests/specs/small.yaml: q_m_points 41
    metrics = pq.read_table(paper_runs.base / "metrics.parquet").to_pandas()
    metrics = metrics[metrics["stage"] == "analytic"].set_index("metric")["value"]
    assert metrics["k_total_min"] == st["k_a0"].iloc[0]


# ----------------------------------------------------------------------------------------------
# The store's own guarantees


def test_table_requires_a_unit_for_every_column():
    with pytest.raises(StoreError, match="table columns without a unit: b"):
        results.Table(pd.DataFrame({"a": [1.0], "b": [2.0]}), {"a": "m"})


def test_table_round_trip_keeps_units_description_and_metadata(tmp_path):
    table = results.Table(
        pd.DataFrame({"x": [0.0, 1.5], "n": [1, 2], "s": ["a", "b"]}), {"x": "m", "n": "1", "s": ""}, "rows"
    )
    store.write_table(tmp_path / "t.parquet", table, run_id="R1", stage="S")
    back = store.read_table(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(back.frame, table.frame)
    assert back.units == table.units and back.description == "rows"
    assert store.table_metadata(tmp_path / "t.parquet")["pnsa.run_id"] == "R1"
    assert store.table_hash(back) == store.table_hash(table)


def test_cache_has_only_complete_entries(tmp_path):
    cache = store.Cache(tmp_path / "cache")
    out = results.StageOutput(
        tables={"t": results.Table(pd.DataFrame({"x": [1.0]}), {"x": "m"})}, metrics=[results.Metric("m", 1.0, "m")]
    )
    assert not cache.has("s", "k")
    cache.save("s", "k", out)
    assert cache.has("s", "k")
    cache.save("s", "k", out)  # a second writer of the same key (another process) is harmless
    assert sorted(p.name for p in (tmp_path / "cache" / "s").iterdir()) == ["k"]
    loaded, _ = cache.load("s", "k")
    assert loaded.metric("m") == 1.0
    (tmp_path / "cache" / "s" / ".tmp-k2-0000").mkdir()  # an interrupted save
    assert not cache.has("s", "k2")


def test_concurrent_saves_of_one_key_leave_one_complete_entry(tmp_path):
    """Two writers of the same key at once (two `pnsa run` of one spec): both succeed, one entry stays."""
    import threading

    cache = store.Cache(tmp_path / "cache")
    frame = pd.DataFrame({"x": np.linspace(0.0, 1.0, 2000)})
    out = results.StageOutput(
        tables={f"t{i}": results.Table(frame, {"x": "m"}) for i in range(5)}, metrics=[results.Metric("m", 2.0)]
    )
    barrier, errors = threading.Barrier(4), []

    def save():
        barrier.wait()
        try:
            cache.save("s", "k", out)
        except Exception as exc:  # noqa: BLE001 - collected and asserted below
            errors.append(exc)

    threads = [threading.Thread(target=save) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert sorted(p.name for p in (tmp_path / "cache" / "s").iterdir()) == ["k"]
    loaded, info = cache.load("s", "k")
    assert sorted(loaded.tables) == [f"t{i}" for i in range(5)] and loaded.metric("m") == 2.0


def test_run_files_follow_the_umask(paper_runs):
    import os
    import stat

    old = os.umask(0)
    os.umask(old)
    wanted = 0o666 & ~old  # what open(path, "w") would create
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in paper_runs.base.iterdir() if p.is_file()}
    assert modes == dict.fromkeys(modes, wanted)



def test_json_line_log_appends_and_skips_a_torn_last_line(tmp_path):
    """points.jsonl of a sweep: a line per point; a process killed mid-line leaves a torn last line, which is
    skipped, and the next point's line still reads."""
    from pnsa_cli.tracking import store

    log = tmp_path / "sub" / "points.jsonl"
    assert store.read_json_lines(log) == []
    store.append_json_line(log, {"index": 0, "x": 1.5})
    store.append_json_line(log, {"index": 1, "keys": {"a": "k"}})
    with open(log, "a", encoding="utf-8") as fh:
        fh.write('{"index": 2, "x"')  # killed here
    assert store.read_json_lines(log) == [{"index": 0, "x": 1.5}, {"index": 1, "keys": {"a": "k"}}]
    store.append_json_line(log, {"index": 3})
    assert store.read_json_lines(log) == [{"index": 0, "x": 1.5}, {"index": 1, "keys": {"a": "k"}}, {"index": 3}]
