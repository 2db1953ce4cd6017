"""A full disk and read-only folders give one clear line and exit 1, never a traceback (issue 7).

The full disk is a real 200 kB tmpfs when the tests run as root (mount -t tmpfs -o size=200k), else
skipped; the same failure is also injected everywhere by making the store's atomic write raise
OSError(ENOSPC) on its n-th call. Either way the runs folder and cache keep their invariants.
"""

from __future__ import annotations

import errno
import shutil
import subprocess
from pathlib import Path

import pytest

from pnsa_cli.tracking import store
from tests.conftest import run_main
from tests.robustness.conftest import FAST_SPEC, cache_problems, run_dir_of, runs_folder_problems


def _mount(path: Path, options: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    try:
        proc = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return proc.returncode == 0


def _umount(path: Path) -> None:
    subprocess.run(["umount", str(path)], capture_output=True, timeout=10)


@pytest.fixture
def tmpfs(tmp_path):
    mounted = []

    def make(name: str, options: str) -> Path:
        path = tmp_path / name
        if not _mount(path, options):
            pytest.skip("cannot mount a tmpfs here (needs root)")
        mounted.append(path)
        return path

    yield make
    for path in reversed(mounted):
        _umount(path)


def assert_one_clean_line(r, *needles: str) -> None:
    assert r.code == 1, (r.code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr
    lines = [line for line in r.err_lines if not line.startswith("run folder (status failed): ")]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.err_lines
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.fixture
def full_disk_run(tmpfs):
    disk = tmpfs("full", "size=200k")  # the analytic stage's tables and figures need ~600 kB
    out = disk / "runs"
    return out, run_main("run", FAST_SPEC, "--out", out, "-q")


def test_full_disk_leaves_no_complete_looking_run_and_a_clean_cache(full_disk_run):
    out, r = full_disk_run
    assert r.code == 1 and "Traceback" not in r.stderr
    assert runs_folder_problems(out) == []
    assert cache_problems(out / ".cache") == []
    assert not [d for d in out.iterdir() if not d.name.startswith(".") and
                store.read_json(d / "manifest.json").get("status") == "complete"]  # fmt: skip


def test_full_disk_is_one_clear_line(full_disk_run):
    _, r = full_disk_run
    assert_one_clean_line(r, "No space left on device", "/full/")


def test_read_only_runs_folder_is_one_clear_line(tmpfs, tmp_path):
    ro = tmpfs("ro", "ro,size=64k")
    for extra in ((), ("--cache", tmp_path / "cache")):
        r = run_main("run", FAST_SPEC, "--out", ro, "-q", *extra)
        assert_one_clean_line(r, f"cannot create a run folder in {ro}", "Read-only file system")
    assert list(ro.iterdir()) == []


def test_read_only_cache_is_one_clear_line(tmpfs, tmp_path):
    ro = tmpfs("rocache", "ro,size=64k")
    out = tmp_path / "runs"
    r = run_main("run", FAST_SPEC, "--out", out, "-q", "--cache", ro)
    assert runs_folder_problems(out) == []
    assert_one_clean_line(r, "Read-only file system", str(ro))


def _count_writes(monkeypatch) -> list[Path]:
    calls: list[Path] = []
    real = store._atomic_write_bytes_raw
    monkeypatch.setattr(
        store, "_atomic_write_bytes_raw", lambda path, payload: (calls.append(path), real(path, payload))[1]
    )
    return calls


def _writes_of_a_cached_run(tmp_path, fast_cache, monkeypatch) -> int:
    cache = tmp_path / "cache"
    shutil.copytree(fast_cache, cache)
    with monkeypatch.context() as m:
        calls = _count_writes(m)
        run_dir_of(run_main("run", FAST_SPEC, "--out", tmp_path / "count", "-q", "--cache", cache))
    return len(calls)


def _enospc_on_call(monkeypatch, n: int) -> None:
    # the raw OS-level writer: the store's own error handling above it must turn ENOSPC into one line
    real = store._atomic_write_bytes_raw
    count = [0]

    def write(path, payload):
        count[0] += 1
        if count[0] >= n:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, payload)

    monkeypatch.setattr(store, "_atomic_write_bytes_raw", write)


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.6, 0.99])
def test_disk_full_at_any_write_keeps_runs_and_cache_consistent(tmp_path, fast_cache, monkeypatch, fraction):
    """ENOSPC from the n-th write of a (cache-hit) run, n spread over all its writes."""
    total = _writes_of_a_cached_run(tmp_path, fast_cache, monkeypatch)
    cache = tmp_path / "cache"
    out = tmp_path / "runs"
    _enospc_on_call(monkeypatch, 1 + int(fraction * (total - 1)))
    r = run_main("run", FAST_SPEC, "--out", out, "-q", "--cache", cache)
    assert r.code == 1 and "Traceback" not in r.stderr, r.stderr
    assert runs_folder_problems(out) == [] and cache_problems(cache) == []
    monkeypatch.undo()
    assert run_dir_of(run_main("run", FAST_SPEC, "--out", out, "-q", "--cache", cache))  # space is back: it runs


@pytest.mark.parametrize(
    "fraction",
    [
        0.0,
        0.3,
        0.99,
    ],
)
def test_disk_full_at_any_write_is_one_clear_line(tmp_path, fast_cache, monkeypatch, fraction):
    total = _writes_of_a_cached_run(tmp_path, fast_cache, monkeypatch)
    _enospc_on_call(monkeypatch, 1 + int(fraction * (total - 1)))
    r = run_main("run", FAST_SPEC, "--out", tmp_path / "runs", "-q", "--cache", tmp_path / "cache")
    assert_one_clean_line(r, "No space left on device")
