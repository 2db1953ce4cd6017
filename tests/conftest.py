"""Shared fixtures for the foundation tests (spec, pipeline, tracking, report, CLI).

`paper_small`: the two paper specs at reduced resolution (tests/specs/braun_small.yaml and schmit_small.yaml,
every stage, with figures; about a minute together, most of it figures), each run twice (the second all cache
hits), made once for the whole session: pytest-xdist runs session fixtures once per worker, so the runs go
into one folder under the session's shared temporary root, guarded by a file lock; the first worker to ask
computes them, the others wait and read the result. The stage tests (tests/pipeline/test_stage_*.py) and the
report tests read them.

Every run goes into a tmp folder (never the repo's runs/). The expensive thing is a cache miss of
the analytic stage (figure rendering, ~1-4 s on a loaded machine), so the runs most tests look at are
made once per session by `paper_runs` and shared; tests that need their own runs folder reuse its
cache (``--cache``/``cache_dir``) so they are cache hits.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPECS = Path(__file__).resolve().parent / "specs"
SMALL_SPEC = SPECS / "small.yaml"  # the paper spec at reduced resolution
PAPER_SPEC = REPO / "specs" / "paper" / "braun2018-pnsa.yaml"


# ----------------------------------------------------------------------------------------------
# The two tiers: `make test` runs everything; `make test-fast` (-m "not slow") leaves out what is slow
# because of what it runs, not what it checks. A test is slow when it is marked so, when it needs one of
# SLOW_FIXTURES (a whole pipeline with figures, a sweep, copies of the package in fresh interpreters), or
# when it is in one of SLOW_MODULES (processes that are signalled or raced, a browser, every figure of the
# paper runs, clusters). Everything else, the numerics against their independent checks at unit scale, the
# spec and its errors, the store, the stages on tiny specs, is the fast tier (`make test-fast`, < 90 s).

SLOW_FIXTURES = frozenset({
    "paper_small",  # both small paper specs, every stage, with figures (~1 min)
    "braun_pair",  # paper_small and a perturbed copy of its Braun run
    "example_run",  # the robustness spec, every stage but calibration
    "package_copies",  # four copies of pnsa_cli, each hashed in a fresh interpreter
    "pnsa20", "judged", "small_sweep",  # sweeps of 20, 6 and 4 points
    "arm",  # the small arm through codesign and spool
    "cooptimised",  # the inverted pendulum's emulation with its trajectory co-optimised (~15 s)
    "paper_runs",  # tests/specs/small.yaml run four times through the CLI, three of them misses with figures
})
SLOW_MODULES = (
    "tests/report/test_browser.py",
    "tests/report/test_figures.py",
    "tests/robustness/test_interrupt.py",
    "tests/robustness/test_concurrency.py",
    "tests/robustness/test_determinism.py",
    "tests/sweep/test_sweep.py",
    "tests/sweep/test_sweep_cli.py",
    "tests/robustness/test_disk.py",
    "tests/sweep/test_verdicts.py",
    "tests/sweep/test_study_cli.py",
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        where = Path(str(item.fspath)).resolve().relative_to(REPO).as_posix()
        if where in SLOW_MODULES or SLOW_FIXTURES.intersection(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@dataclass
class CliResult:
    code: int
    stdout: str
    stderr: str

    @property
    def err_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]

    @property
    def out_lines(self) -> list[str]:
        return [line for line in self.stdout.splitlines() if line.strip()]


def run_main(*args: str | Path, width: int = 200) -> CliResult:
    """Run the real `pnsa_cli.cli.main` in this process (no import cost) and capture what it prints.

    `main()` is what the console script calls: it maps SpecError to exit 2 and other pnsa errors to 1.
    width: the console width the tables are laid out for (a terminal of that many columns).
    """
    from pnsa_cli import cli

    out, err = io.StringIO(), io.StringIO()
    # cli.py fixes the console width at import from COLUMNS (200 off a terminal); pytest-xdist workers may
    # inherit a narrow COLUMNS, and rich then folds run ids across lines. Tests read whole lines: use 200.
    cli.out_console.width = cli.err_console.width = width
    argv = sys.argv
    sys.argv = ["pnsa", *map(str, args)]
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                cli.main()
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = argv
    return CliResult(code, out.getvalue(), err.getvalue())


def run_subprocess(*args: str | Path, timeout: float = 120, cwd: Path = REPO) -> CliResult:
    """`python -m pnsa_cli.cli ARGS` in a fresh interpreter: the real entry point, exit code and streams."""
    env = dict(os.environ, PYTHONPATH=str(REPO), COLUMNS="200")
    env.pop("PNSA_DEBUG", None)
    proc = subprocess.run(
        [sys.executable, "-m", "pnsa_cli.cli", *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture
def cli():
    return run_main


@pytest.fixture
def cli_subprocess():
    return run_subprocess


@dataclass
class PaperRuns:
    """Runs of tests/specs/small.yaml in one runs folder, made once per session.

    base     -- first run (cache miss)
    rerun    -- same spec again (cache hit)
    kc       -- `--set actuator.cam.k_c=25000 --explain` (miss), its CLI output in kc_cli
    forced   -- same spec as base with `--force` (miss)
    """

    out: Path
    base: Path
    rerun: Path
    kc: Path
    forced: Path
    kc_cli: CliResult
    rerun_cli: CliResult

    @property
    def cache(self) -> Path:
        return self.out / ".cache"


def _run_dir_from_output(result: CliResult) -> Path:
    last = [line for line in result.out_lines if line.startswith("run ")]
    assert result.code == 0, result.stderr
    assert last, result.stdout
    return Path(last[-1].rsplit(" -> ", 1)[1].strip())


def after_second_of(t0: float) -> None:
    """Wait until the UTC second has changed since t0, so two runs of one spec get distinct ids.

    (Run ids have one-second resolution; same-second collisions are tested on purpose elsewhere.)
    """
    while int(time.time()) == int(t0):
        time.sleep(0.05)


@pytest.fixture(scope="session")
def paper_runs(tmp_path_factory) -> PaperRuns:
    out = tmp_path_factory.mktemp("paper_runs") / "runs"
    t0 = time.time()
    base = run_main("run", SMALL_SPEC, "--out", out, "-q", "--explain")
    after_second_of(t0)
    t1 = time.time()
    rerun = run_main("run", SMALL_SPEC, "--out", out, "-q", "--explain")
    kc = run_main("run", SMALL_SPEC, "--out", out, "-q", "--explain", "--set", "actuator.cam.k_c=25000")
    after_second_of(t1)
    forced = run_main("run", SMALL_SPEC, "--out", out, "-q", "--force")
    return PaperRuns(
        out=out,
        base=_run_dir_from_output(base),
        rerun=_run_dir_from_output(rerun),
        kc=_run_dir_from_output(kc),
        forced=_run_dir_from_output(forced),
        kc_cli=kc,
        rerun_cli=rerun,
    )


# ----------------------------------------------------------------------------------------------
# The two paper specs at reduced resolution, made once per session for every worker


@dataclass(frozen=True)
class PaperSmall:
    """Run folders in one runs folder (`out`, its cache in out/.cache): each spec's first run (all misses)
    and its rerun (all hits)."""

    out: Path
    braun: Path
    schmit: Path
    braun_rerun: Path
    schmit_rerun: Path

    def stage(self, run: Path, name: str):
        from pnsa_cli.tracking import store

        output, _ = store.load_stage_folder(run / name)
        return output


@dataclass(frozen=True)
class StoredRun:
    """What the stage tests read of a finished run (as `run_spec`'s RunSummary has it), from its folder."""

    run_dir: Path

    @property
    def manifest(self) -> dict:
        return json.loads((self.run_dir / "manifest.json").read_text())

    @property
    def status(self) -> str:
        return self.manifest["status"]

    @property
    def stages(self) -> list[dict]:
        return [{"stage": name, **entry} for name, entry in self.manifest["stages"].items()]


def shared_root(tmp_path_factory) -> Path:
    """The session's temporary root that every xdist worker sees (each worker's own base is below it)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _run(spec: Path, out: Path) -> str:
    r = run_main("run", spec, "--out", out, "-q")
    assert r.code == 0, r.stderr
    return r.out_lines[-1].rsplit(" -> ", 1)[1].strip()


@pytest.fixture(scope="session")
def paper_small(tmp_path_factory) -> PaperSmall:
    root = shared_root(tmp_path_factory) / "paper-small"
    root.mkdir(exist_ok=True)
    done = root / "runs.json"
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not done.is_file():
            out = root / "runs"
            made = {}
            for name in ("braun", "schmit"):
                made[name] = _run(SPECS / f"{name}_small.yaml", out)
                made[f"{name}_rerun"] = _run(SPECS / f"{name}_small.yaml", out)
            done.write_text(json.dumps(made))
        made = json.loads(done.read_text())
    return PaperSmall(root / "runs", **{k: Path(v) for k, v in made.items()})
