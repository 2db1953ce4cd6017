"""Ctrl-C, SIGTERM and SIGKILL of a real `pnsa run` process (issue 7, "Interruption and concurrency").

Afterwards: every published run folder is complete or says status failed (an interrupted process
leaves at most a hidden ``.tmp-*`` folder, which `pnsa runs` reports as incomplete and never lists as a
run); the cache holds only complete entries; and the next run of the same spec succeeds, reuses exactly
the entries that were complete and gives the same tables as an uninterrupted run.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from pnsa_cli.tracking import store
from tests.conftest import REPO, run_main
from tests.robustness.conftest import (
    ALL_SPEC,
    FAST_SPEC,
    cache_entries,
    cache_problems,
    cli_env,
    finish,
    run_dir_of,
    runs_folder_problems,
    start_run,
)

# Reproduce a failure with PNSA_KILL_SEED=<seed printed in the assertion message>.
SEED = int(os.environ.get("PNSA_KILL_SEED", random.SystemRandom().randrange(2**32)))

# How an interrupted run may end: exit 130 (main() prints "interrupted" and exits 130), or killed by SIGINT,
# which a shell reports as 130 too (128 + 2). The second was seen about once in ten signalled runs: the process
# printed "interrupted" (main() had caught the KeyboardInterrupt) and then ended by SIGINT, with no traceback.
# CPython does that after any exit once a KeyboardInterrupt has left code run through PyRun_String (pythonrun.c
# sets _Py_UnhandledKeyboardInterrupt, Py_RunMain checks it last); that is our explanation, not a confirmed one
# (a signal during the imports of pinocchio, matplotlib and scipy alone did not reproduce it).
INTERRUPTED = (130, -signal.SIGINT)


def _wait_for_run_folder(out, proc, timeout=60.0) -> bool:
    """Until the child has reserved its (temporary) run folder, i.e. it is inside run_spec."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if out.is_dir() and list(out.glob(".tmp-*")):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def _published(out):
    return sorted(p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")) if out.is_dir() else []


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_signal_inside_a_stage(tmp_path, sig):
    out = tmp_path / "runs"
    proc = start_run(FAST_SPEC, out)
    assert _wait_for_run_folder(out, proc), finish(proc).stderr
    time.sleep(0.2)  # inside calibration or the analytic stage (~2 s on a cold cache)
    proc.send_signal(sig)
    r = finish(proc)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr
    assert runs_folder_problems(out) == []
    assert cache_problems(out / ".cache") == []
    if r.code == 0:
        pytest.skip("the run finished before the signal arrived (machine much faster than expected)")
    if sig == signal.SIGKILL:
        assert r.code == -signal.SIGKILL
        assert _published(out) == []  # nothing that looks like a run
        (tmp,) = out.glob(".tmp-*")
        listing = run_main("runs", "--out", out)
        assert (f"1 unfinished run folder whose process is gone (interrupted, never published; `pnsa gc` removes them): {tmp.name}"
                in listing.out_lines)
    else:
        # SIGINT is Ctrl-C; main() turns SIGTERM into the same KeyboardInterrupt: exit 130, "interrupted"
        assert r.code in INTERRUPTED, (r.code, r.stderr)
        assert r.err_lines[-1] == "interrupted", r.stderr
        (run,) = _published(out)
        man = store.read_json(run / "manifest.json")
        assert man["status"] == "failed" and man["error"]["type"] == "KeyboardInterrupt"
        assert man["error"]["stage"] in ("calibration", "analytic")
        assert not list(out.glob(".tmp-*"))
    complete = set(cache_entries(out / ".cache"))
    after = run_main("run", FAST_SPEC, "--out", out, "-q")
    man = store.read_json(run_dir_of(after) / "manifest.json")
    assert man["status"] == "complete"
    assert {s: e["cache"] for s, e in man["stages"].items()} == {
        s: "hit" if (s, e["key"]) in complete else "miss" for s, e in man["stages"].items()
    }
    assert runs_folder_problems(out) == [] and cache_problems(out / ".cache") == []


@pytest.mark.slow
def test_signals_at_random_points_then_resume(tmp_path, example_run):
    """SIGINT, SIGTERM, SIGKILL at random times of three runs of one spec sharing a runs folder and cache."""
    rng = random.Random(SEED)
    out = tmp_path / "runs"
    log = []
    # later runs reuse what earlier ones completed, so they get further: let their signals come later
    for sig, latest in ((signal.SIGINT, 4.0), (signal.SIGTERM, 8.0), (signal.SIGKILL, 12.0)):
        proc = start_run(ALL_SPEC, out)
        delay = rng.uniform(0.3, latest)
        try:
            proc.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            proc.send_signal(sig)
        r = finish(proc)
        log.append((sig.name, round(delay, 2), r.code))
        where = f"seed {SEED}, (signal, delay s, exit code) so far {log}"
        assert r.code in (0, -sig, *INTERRUPTED), (where, r.stderr)
        assert "internal error" not in r.stderr, (where, r.stderr)
        assert runs_folder_problems(out) == [], where
        assert cache_problems(out / ".cache") == [], where
    complete = set(cache_entries(out / ".cache"))
    after = run_main("run", ALL_SPEC, "--out", out, "-q")
    run = run_dir_of(after)
    man = store.read_json(run / "manifest.json")
    where = f"seed {SEED}, {log}"
    assert man["status"] == "complete", where
    assert {s: e["cache"] for s, e in man["stages"].items()} == {
        s: "hit" if (s, e["key"]) in complete else "miss" for s, e in man["stages"].items()
    }, where
    # resumed across killed processes, the tables equal those of one uninterrupted run
    assert man["tables"] == store.read_json(example_run / "manifest.json")["tables"], where
    assert run_main("diff", example_run, run, "--check", "--out", out).code == 0
    assert runs_folder_problems(out) == [] and cache_problems(out / ".cache") == []


def test_ctrl_c_while_pnsa_is_still_starting_is_not_a_traceback(tmp_path):
    # Deterministic stand-in for an early Ctrl-C: the console script (pnsa_cli.entry) imports pnsa_cli.cli, and a SIGINT
    # is delivered to the process while `rich` is being imported.
    code = textwrap.dedent(
        f"""
        import importlib.abc, os, signal, sys

        class CtrlC(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name == "rich":
                    sys.meta_path.remove(self)
                    os.kill(os.getpid(), signal.SIGINT)
                return None

        sys.meta_path.insert(0, CtrlC())
        sys.argv = ["pnsa", "validate", {str(FAST_SPEC)!r}]
        from pnsa_cli.entry import main  # the console script's target
        sys.exit(main())
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=cli_env(), capture_output=True, text=True, timeout=60
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    assert (proc.returncode, proc.stderr.strip().splitlines()[-1:]) == (130, ["interrupted"])
