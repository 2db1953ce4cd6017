"""The bad-spec corpus (tests/bad_specs) through the real `pnsa validate` and `pnsa run` entry points.

Each case is ``tests/bad_specs/<name>.yaml`` with ``<name>.expected``: a ``#`` line saying what is wrong,
then the exact stderr lines (``{spec}`` = the file's path, ``{dir}`` = its folder; a line ending in
`` ...`` is matched as a prefix). The expected lines follow the bounds, units and messages declared in
pnsa_cli/spec.py and tracking/store.py (read_spec_file, parse_spec_text) and the requirement of issue 7:
exit code 2, one line per problem with its field path or the reason, no traceback, and for `run`
nothing written at all (no run folder, no cache).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pnsa_cli import spec as spec_mod
from pnsa_cli.tracking import store
from tests.conftest import REPO, run_main, run_subprocess

CORPUS = REPO / "tests" / "bad_specs"

# Known bugs: the case shows them, the lead fixes them (then the xfail turns into a failure: drop it).
_NESTED_VALIDATOR_PATH = (
    "spec.py _message (value_error branch, `if ': ' in text and not path`): a model validator of a nested section "
    "reports '<sub-path>: <message>' and only a top-level error gets its head split into the path, so the line reads "
    "'{got}' instead of starting with the full field path '{want}'"
)
_LOC_FILTER = (
    "spec.py _message line ~464 drops every location part named 'literal' or starting with 'function-' (meant for "
    "pydantic's own tags), including user keys: "
)
KNOWN_BUGS = {
    "key-named-literal": _LOC_FILTER + "a top-level key `literal` leaves an empty location and `loc[-1]` raises "
    "IndexError -> 'internal error', exit 1",
    "key-named-function": _LOC_FILTER + "`actuator.cam.function-after` is reported as 'actuator.cam: unknown field' "
    "with a wrong did-you-mean, not at its own path",
    "control-character": "store.py parse_spec_text line 132: `_UniqueKeyLoader(text)` is created outside the try, and "
    "PyYAML's Reader rejects non-printable characters in its constructor, so a BEL (or ESC, ...) gives 'internal "
    "error: ReaderError: ...' on two lines with exit 1 instead of one '<file>: unacceptable character' line, exit 2",
    "complex-key": "store.py _UniqueKeyLoader.construct_mapping: `if key in keys` with a list key (YAML complex key "
    "'? [a, b]') raises TypeError: unhashable type: 'list' -> 'internal error', exit 1; PyYAML's own check "
    "('found unhashable key', with line and column) never runs because the duplicate check comes first",
    "newline-in-key": "spec.py _message (extra_forbidden) and cross_checks (notes): the unknown key is printed raw, so "
    "a key containing a newline splits the problem over two lines ('leaf' / 'L0: unknown field ...'); the path "
    "part should be escaped (e.g. repr) to keep one line per problem",
    "codesign-overlapping-windows": _NESTED_VALIDATOR_PATH.format(
        got="task: waypoints.1.t: ...", want="task.waypoints.1.t"
    ),
    "codesign-window-after-period": _NESTED_VALIDATOR_PATH.format(
        got="task: waypoints.4.t: ...", want="task.waypoints.4.t"
    ),
    "codesign-unordered-window": _NESTED_VALIDATOR_PATH.format(
        got="task.waypoints.2: t: ...", want="task.waypoints.2.t"
    ),
    "codesign-spring-range-reversed": _NESTED_VALIDATOR_PATH.format(
        got="codesign: spring_range.0: ...", want="codesign.spring_range.0"
    ),
    "codesign-unreachable-waypoint": "spec.py relations(): no reachability check of task.waypoints.*.position; "
    "`pnsa validate` says valid (exit 0) and `pnsa run` fails in the codesign stage with exit 1 ('task.waypoints.1 "
    "(p2) at (5, 5, 5) m is unreachable: distance 8.382 m from the shoulder is outside the reachable range "
    "[0, 1.6] m') after creating a failed run folder; the IK check should run at validation: exit 2, nothing written",
}

# TODO(lead): the codesign/robot/task/spool sections are not merged yet; their cases run as soon as
# spec.Spec has a `codesign` field, and are skipped (pending) until then.
PENDING_PREFIXES = ("codesign-", "spool-")
CODESIGN_MERGED = "codesign" in spec_mod.Spec.model_fields


def _cases() -> list[str]:
    return sorted(p.stem for p in CORPUS.glob("*.yaml"))


def _params():
    params = []
    for name in _cases():
        marks = []
        if name.startswith(PENDING_PREFIXES) and not CODESIGN_MERGED:
            marks.append(pytest.mark.skip(reason="pending: codesign section not merged (TODO lead)"))
        if name in KNOWN_BUGS:
            marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_BUGS[name]))
        params.append(pytest.param(name, marks=marks, id=name))
    return params


def expected_lines(name: str) -> list[str]:
    path = CORPUS / f"{name}.yaml"
    text = (CORPUS / f"{name}.expected").read_text(encoding="utf-8")
    return [
        line.replace("{spec}", str(path)).replace("{dir}", str(path.parent))
        for line in text.splitlines()
        if line and not line.startswith("#")
    ]


def assert_lines(got: list[str], want: list[str]) -> None:
    assert len(got) == len(want), (got, want)
    for g, w in zip(got, want, strict=True):
        if w.endswith(" ..."):
            assert g.startswith(w[:-4]), (g, w)
        else:
            assert g == w


def test_corpus_is_large_and_every_case_has_its_expected_lines():
    names = _cases()
    assert len(names) >= 40, len(names)
    for name in names:
        assert (CORPUS / f"{name}.expected").is_file(), name
        assert expected_lines(name), name
        first = (CORPUS / f"{name}.expected").read_text().splitlines()[0]
        assert first.startswith("# "), f"{name}.expected must start with a comment saying what is wrong"
    assert not [p.name for p in CORPUS.iterdir() if p.suffix not in (".yaml", ".expected")]


@pytest.mark.parametrize("name", _params())
def test_validate_rejects_with_exactly_the_expected_lines(name):
    r = run_main("validate", CORPUS / f"{name}.yaml")
    assert r.code == 2, (r.code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert r.stdout == ""
    assert_lines(r.err_lines, expected_lines(name))


@pytest.mark.parametrize("name", _params())
def test_run_rejects_and_writes_nothing(tmp_path, name):
    out = tmp_path / "runs"
    r = run_main("run", CORPUS / f"{name}.yaml", "--out", out, "-q", "--cache", tmp_path / "cache")
    assert r.code == 2, (r.code, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert_lines(r.err_lines, expected_lines(name))
    assert not out.exists() and not (tmp_path / "cache").exists()  # no run folder, nothing in the cache


@pytest.mark.slow
@pytest.mark.parametrize("name", ["python-object-apply", "three-mistakes"])
def test_real_process_rejects_with_the_same_lines(tmp_path, name):
    """A fresh interpreter through `python -m pnsa_cli.cli run` (the console script's `main`)."""
    out = tmp_path / "runs"
    r = run_subprocess("run", CORPUS / f"{name}.yaml", "--out", out, "-q", timeout=60)
    assert r.code == 2 and "Traceback" not in r.stderr, (r.code, r.stderr)
    assert_lines(r.err_lines, expected_lines(name))
    assert "pwned" not in r.stdout  # the os.system tag was never constructed
    assert not out.exists()


@pytest.mark.parametrize("command", ["validate", "run"])
def test_fifty_megabyte_file_is_refused_before_reading_it_whole(tmp_path, command):
    path = tmp_path / "huge.yaml"
    with path.open("w") as fh:
        fh.write("name: huge\ndescription: '")
        chunk = "x" * 1_000_000
        for _ in range(50):
            fh.write(chunk)
        fh.write("'\n")
    size = path.stat().st_size
    assert size > 50_000_000
    out = tmp_path / "runs"
    r = run_main(command, path, *(["--out", out] if command == "run" else []))
    assert (r.code, r.err_lines) == (
        2,
        [f"{path}: spec file is {size} bytes, more than the {store.MAX_SPEC_BYTES} allowed"],
    )
    assert "Traceback" not in r.stderr and not out.exists()


def test_bad_override_on_a_good_spec_writes_nothing(tmp_path):
    """--set is validated like the file: a value outside the mechanism's range, nothing runs."""
    out = tmp_path / "runs"
    spec = Path(__file__).parent / "specs" / "mech.yaml"
    r = run_main("run", spec, "--out", out, "-q", "--set", "mechanism.q_m_max=1.0", "--set", "actuator.leaf.L0=-1")
    assert r.code == 2
    assert r.err_lines == ["actuator.leaf.L0: must be > 0 m (got -1)", "mechanism.q_m_max: must be <= 0.95 (got 1.0)"]
    assert not out.exists()
