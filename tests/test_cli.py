"""The `pnsa` command line itself: entry point, help and version, usage errors, `run` options and errors.

Expected behaviour from issue 2 and cli.py's docstring: "Bad specs get one line per problem and exit
code 2; other pnsa errors one line and exit code 1; never a traceback". Usage errors follow click's
convention (exit 2, its "Usage:" message). Spec-level checks are in tests/test_spec.py; runs, diff
and reports in tests/pipeline, tests/tracking and tests/report.
"""

from __future__ import annotations

import json
from importlib import metadata

import pytest

from pnsa_cli import __version__
from pnsa_cli.pipeline import graph
from pnsa_cli.spec import json_schema
from tests.conftest import SMALL_SPEC, run_main

COMMANDS = ("run", "validate", "schema", "runs", "show", "diff", "reproduce", "report", "sweep", "sweeps", "rm", "gc")


def test_console_script_points_at_main():
    (ep,) = [e for e in metadata.entry_points(group="console_scripts") if e.name == "pnsa"]
    assert ep.value == "pnsa_cli.entry:main"  # a thin wrapper that also catches Ctrl-C during imports


def test_module_entry_point_runs_main(cli_subprocess):
    r = cli_subprocess("schema")
    assert r.code == 0 and r.stderr == ""
    assert json.loads(r.stdout) == json_schema([s.name for s in graph.STAGES])


def test_version_and_help():
    r = run_main("--version")
    assert (r.code, r.out_lines) == (0, [f"pnsa {__version__}"])
    h = run_main("--help")
    assert h.code == 0
    for command in COMMANDS:
        assert any(line.split() and command in line.split() for line in h.out_lines), command


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command):
    r = run_main(command, "--help")
    assert r.code == 0 and "Usage:" in r.stdout and "internal error" not in r.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("nosuchcommand",),
        ("run",),
        ("diff", "latest"),
        ("diff", "a", "b", "--format", "xml"),
        ("diff", "a", "b", "--rtol", "tight"),
        ("run", str(SMALL_SPEC), "--bogus-option"),
    ],
    ids=["unknown-command", "missing-spec", "missing-run-b", "bad-choice", "bad-float", "unknown-option"],
)
def test_usage_errors_exit_2_with_usage(args):
    r = run_main(*args)
    assert r.code == 2
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr
    assert "Usage:" in r.stderr or "Error" in r.stderr


def test_no_arguments_prints_help_only():
    r = run_main()
    assert "Usage:" in r.stdout + r.stderr
    assert "internal error" not in r.stderr


def test_run_with_a_bad_spec_writes_nothing(tmp_path):
    out = tmp_path / "runs"
    r = run_main("run", SMALL_SPEC, "--out", out, "--set", "actuator.cam.k_c=-5")
    assert (r.code, r.err_lines) == (2, ["actuator.cam.k_c: must be > 0 N/m (got -5)"])
    assert not out.exists()


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["actuator.cam.k_c.x=1", "analytic.q_points=many"],  # a path inside a value, and a bad value
         ["actuator.cam.k_c.x: cannot set inside 'k_c', which is not a section", "analytic.q_points: must be an integer (got 'many')"]),
        (["analytic.q_points", "actuator.cam.kc=3"],  # no '=', and an unknown field
         ["--set: expected path=value, got 'analytic.q_points'", "actuator.cam.kc: unknown field (did you mean 'k_c'?)"]),
        (["actuator.cam.k_c=soft", "analytic.q_points=many"],  # two bad values (reported together already)
         ["actuator.cam.k_c: must be a number N/m (got 'soft')", "analytic.q_points: must be an integer (got 'many')"]),
    ],
    ids=["inside-a-value-and-a-bad-value", "no-equals-and-unknown-field", "two-bad-values"],
)
@pytest.mark.parametrize("command", ["run", "validate"])
def test_every_bad_set_override_is_reported_one_line_each(tmp_path, command, overrides, expected):
    """Regression (issue 22): with two bad --set items, one that cannot be applied (a path inside a value, no '=')
    hid the other's problem: only the first was reported. Both are, one line each, exit 2, nothing run."""
    out = tmp_path / "runs"
    sets = [arg for item in overrides for arg in ("--set", item)]
    r = run_main(command, SMALL_SPEC, *sets, *(("--out", out) if command == "run" else ()))
    assert (r.code, r.err_lines) == (2, expected), r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_run_into_an_unusable_folder_is_one_line_exit_1(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    r = run_main("run", SMALL_SPEC, "--out", blocker / "runs", "-q")
    assert r.code == 1 and len(r.err_lines) == 1 and r.err_lines[0].startswith("error: ")
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr


def test_run_name_cannot_escape_the_runs_folder(tmp_path, paper_runs):
    out = tmp_path / "runs"
    r = run_main("run", SMALL_SPEC, "--out", out, "-q", "--cache", paper_runs.cache, "--name", "../../evil name")
    assert r.code == 0, r.stderr
    (run_dir,) = [p for p in out.iterdir() if not p.name.startswith(".")]
    assert run_dir.parent == out
    assert "_evil-name_" in run_dir.name and "/" not in run_dir.name
    assert json.loads((run_dir / "manifest.json").read_text())["stages"]["analytic"]["cache"] == "hit"


def test_runs_on_a_missing_folder_is_an_empty_table(tmp_path):
    r = run_main("runs", "--out", tmp_path / "none")
    assert r.code == 0 and r.stderr == ""
    assert "id" in r.stdout and "spec" in r.stdout


def test_show_and_diff_without_runs_exit_1(tmp_path):
    for args in (("show", "latest"), ("diff", "latest~1", "latest")):
        r = run_main(*args, "--out", tmp_path / "none")
        assert (r.code, r.err_lines) == (1, [f"error: no runs in {tmp_path / 'none'}"])


# ----------------------------------------------------------------------------------------------
# Progress bars end at 100 % or say why they stopped (issue 17), and their timers stop


def _least_squares_then_analytic(spec, inputs, progress):
    """The analytic stage after a solver that stops at 53 of its 200 allowed evaluations (as the
    calibration's least squares does when it converges), or fails at 10 of 100 for k_c = 11111."""
    from pnsa_cli.errors import NumericsError
    from pnsa_cli.stages import analytic

    if spec.actuator.cam.k_c == 11111:
        progress("solver")(10, 100)
        raise NumericsError("the solver diverged (test double)")
    step = progress("solver")
    for done in range(1, 54):
        step(done, 200)
    return analytic.run(spec, inputs, progress)


PROGRESS_STAGES = tuple(
    __import__("dataclasses").replace(s, run=_least_squares_then_analytic, reads=(*s.reads, "actuator.cam.k_c")) if s.name == "analytic" else s
    for s in graph.STAGES
)


def _bar(stderr: str, name: str) -> str:
    return next(line for line in stderr.splitlines() if line.strip().startswith(name))


def test_a_bar_that_finished_early_ends_full_and_its_timer_stops(tmp_path):
    r = run_main("run", SMALL_SPEC, "--out", tmp_path / "runs", "--no-figures", "--registry", "tests.test_cli:PROGRESS_STAGES")
    assert r.code == 0, r.stderr
    solver = _bar(r.stderr, "solver")
    assert "53/53" in solver and "200" not in solver  # full, at what it reached: no bar left at 53/200
    assert "2/2" in _bar(r.stderr, "pipeline")
    from rich.progress import Progress

    from pnsa_cli.pipeline.runner import _Bars

    bars = _Bars(Progress())
    bars("solver")(53, 200)
    bars.settle()
    [task] = bars.bar.tasks
    assert (task.completed, task.total, task.finished) == (53, 53, True)  # finished: the elapsed time is frozen


def test_a_bar_stopped_by_a_failure_says_so(tmp_path):
    r = run_main("run", SMALL_SPEC, "--out", tmp_path / "runs", "--no-figures", "--registry", "tests.test_cli:PROGRESS_STAGES",
                 "--set", "actuator.cam.k_c=11111")
    assert r.code == 1
    assert "10/100" in _bar(r.stderr, "solver (stopped: failed)")
    assert "1/2" in _bar(r.stderr, "pipeline (stopped: failed)")


def test_sweep_bars_cover_the_points_and_then_the_figures(tmp_path):
    r = run_main("sweep", SMALL_SPEC, "--grid", "actuator.cam.k_c=18000,24000", "--workers", "1", "--out", tmp_path / "runs")
    assert r.code == 0, r.stderr
    assert "2/2" in _bar(r.stderr, "sweep ") and "1/1" in _bar(r.stderr, "sweep figures")
