"""Generated recording files (issue 24, task.trajectory): a valid one validates, one defect is one line that finds it.

Hypothesis draws a recording CSV for the telescoping leg (hip: revolute, [-1, 1] rad; telescope: prismatic, [0, 0.15] m):
a clock column t [s] (0 to T) or cycle [%] (0 to 100), increasing; both joint columns inside the URDF limits, in
radians or degrees (task.trajectory.angles); optional <joint>_torque columns; sometimes a commented preamble and blank
lines, as exported recordings have (the knee example's file has one). Then ONE defect at a drawn row and column:
a non-numeric cell, an empty cell, NaN/inf, a time that does not increase, a joint value beyond its limit, a column
that names no joint, no time column, a cycle beyond 100 %. `pnsa validate` must
- exit 2 with exactly one line on stderr and no traceback;
- start that line with the spec field (task.trajectory...) and name the file;
- for a value defect name the column and the 1-based data row, and where it gives a CSV line, the file's real line
  (the header's line plus the row, past comments and blank lines).
A valid file validates with exit 0.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import REPO, run_main

URDF = REPO / "specs" / "robots" / "telescoping-leg.urdf"
JOINTS = ("hip", "telescope")
LIMITS = {"hip": (-1.0, 1.0), "telescope": (0.0, 0.15)}  # rad, m (the URDF's)
SETTINGS = settings(max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
PER_DEFECT = settings(SETTINGS, max_examples=4)  # every defect kind, 4 files each (32 in all)
DEFECTS = ("text", "empty", "nonfinite", "time_not_increasing", "beyond_limit", "unknown_column", "no_time_column", "cycle_beyond_100")


@dataclass
class Recording:
    """A recording as cells: header names and rows of text, with the preamble lines the file starts with."""

    header: list[str]
    rows: list[list[str]]
    period: float
    angles: str
    preamble: list[str] = field(default_factory=list)
    blank_after: int | None = None  # a blank line after this data row (0-based), if any

    def text(self) -> str:
        lines = [*self.preamble, ",".join(self.header)]
        for k, row in enumerate(self.rows):
            lines.append(",".join(row))
            if k == self.blank_after:
                lines.append("")
        return "\n".join(lines) + "\n"

    def line_of(self, row: int) -> int:
        """The 1-based line of data row `row` (0-based) in text()."""
        return len(self.preamble) + 1 + row + 1 + (1 if self.blank_after is not None and row > self.blank_after else 0)

    def col(self, name: str) -> int:
        return self.header.index(name)


@st.composite
def recordings(draw) -> Recording:
    M = draw(st.integers(5, 30))
    T = draw(st.sampled_from([0.5, 1.0, 1.1, 2.0, 3.0]))
    clock = draw(st.sampled_from(["t", "cycle"]))
    angles = draw(st.sampled_from(["rad", "deg"]))
    end = T if clock == "t" else 100.0
    jitter = draw(st.lists(st.floats(-0.3, 0.3), min_size=M, max_size=M))
    times = [0.0] + [end * (k + jitter[k]) / (M - 1) for k in range(1, M - 1)] + [end]
    torques = draw(st.lists(st.sampled_from(JOINTS), unique=True, max_size=2))
    header = [clock, *JOINTS, *(f"{j}_torque" for j in torques)]
    header = [header[0], *draw(st.permutations(header[1:]))]  # the order of the other columns does not matter to pnsa
    rows = []
    for k in range(M):
        cells = {clock: repr(times[k])}
        for j in JOINTS:
            lo, hi = LIMITS[j]
            v = draw(st.floats(lo, hi, allow_nan=False))
            cells[j] = repr(math.degrees(v) * (1 - 1e-9) if angles == "deg" and j == "hip" else v)
        for j in torques:
            cells[f"{j}_torque"] = repr(draw(st.floats(-50.0, 50.0, allow_nan=False)))
        rows.append([cells[h] for h in header])
    preamble = draw(st.sampled_from([[], ["# exported by a gait lab", "# units: see the spec"], ["#"]]))
    blank = draw(st.none() | st.integers(0, M - 2))
    return Recording(header, rows, T, angles, preamble, blank)


@dataclass(frozen=True)
class Defect:
    kind: str
    column: str | None  # the column the message must name (None: a whole-file defect)
    row: int | None  # the 0-based data row the message must name


@st.composite
def defective(draw, kind: str) -> tuple[Recording, Defect]:
    rec = draw(recordings())
    M = len(rec.rows)
    clock = rec.header[0]
    if kind in ("text", "empty", "nonfinite"):
        name = draw(st.sampled_from(rec.header))
        r = draw(st.integers(0, M - 1))
        token = {
            "text": st.sampled_from(["abc", "1.2.3", "--1", "0x1F", "n/a", "1..0", "one", "?", "1 2", "NA", "null"]),
            "empty": st.sampled_from(["", " ", "  "]),
            "nonfinite": st.sampled_from(["NaN", "nan", "inf", "-inf", "Infinity", "1e400", "-1e999"]),
        }[kind]
        rec.rows[r][rec.col(name)] = draw(token)
        return rec, Defect(kind, name, r)
    if kind == "time_not_increasing":
        r = draw(st.integers(1, M - 1))
        back = draw(st.sampled_from([0.0, 0.5, 1.0]))  # the same time as the row before, or earlier
        prev = float(rec.rows[r - 1][0])
        rec.rows[r][0] = repr(prev - back * prev)
        return rec, Defect(kind, clock, r)
    if kind == "beyond_limit":
        name = draw(st.sampled_from(JOINTS))
        r = draw(st.integers(0, M - 1))
        lo, hi = LIMITS[name]
        excess = draw(st.floats(0.01, 2.0)) * (hi - lo)
        v = hi + excess if draw(st.booleans()) else lo - excess
        rec.rows[r][rec.col(name)] = repr(math.degrees(v) if rec.angles == "deg" and name == "hip" else v)
        return rec, Defect(kind, name, r)
    if kind == "unknown_column":
        bogus = draw(st.sampled_from(["knee", "hip_angle", "telescope_force", "Hip", "time", "elbow_torque"]))
        if draw(st.booleans()):  # rename a joint or torque column, or add one more
            rec.header[draw(st.integers(1, len(rec.header) - 1))] = bogus
        else:
            rec.header.append(bogus)
            for row in rec.rows:
                row.append("0.0")
        return rec, Defect(kind, bogus, None)
    if kind == "no_time_column":
        if draw(st.booleans()):
            rec.header[0] = draw(st.sampled_from(["time", "T", "seconds", "frame"]))
        else:
            rec.header.pop(0)
            for row in rec.rows:
                row.pop(0)
        return rec, Defect(kind, None, None)
    # cycle_beyond_100: the clock in percent of the cycle, its last sample past 100 %
    rec.header[0] = "cycle"
    for row in rec.rows:
        row[0] = repr(float(row[0]) * (100.0 / rec.period if clock == "t" else 1.0))
    rec.rows[-1][0] = repr(100.0 + draw(st.floats(0.01, 50.0)))
    return rec, Defect(kind, "cycle", M - 1)


SPEC = """name: recording-property
robot:
  urdf: {urdf}
  end_effector: end_effector
task:
  period: {period}
  trajectory:
    file: {file}
    angles: {angles}
codesign:
  time_intervals: 10
  gauss_points: 3
  spring_intervals: 3
  lambda_nonlinear: 0.1
"""


def _validate(rec: Recording, root: Path):
    folder = Path(tempfile.mkdtemp(dir=root))
    csv = folder / "gait-recording.csv"
    csv.write_text(rec.text(), encoding="utf-8")
    spec = folder / "spec.yaml"
    spec.write_text(SPEC.format(urdf=URDF, period=rec.period, file=csv.name, angles=rec.angles), encoding="utf-8")
    return run_main("validate", spec), csv


@SETTINGS
@given(rec=recordings())
def test_a_valid_recording_validates(tmp_path, rec):
    result, _ = _validate(rec, tmp_path)
    assert result.code == 0, (result.stderr, rec.text())
    assert result.err_lines == []


@pytest.mark.parametrize("kind", DEFECTS)
@PER_DEFECT
@given(data=st.data())
def test_one_defect_is_one_line_naming_field_file_column_and_row(tmp_path, kind, data):
    rec, defect = data.draw(defective(kind))
    result, csv = _validate(rec, tmp_path)
    lines = result.err_lines
    context = (defect, lines, rec.text())
    assert result.code == 2, context
    assert len(lines) == 1, context
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout, context
    line = lines[0]
    assert line.startswith("task.trajectory"), context
    assert csv.name in line, context
    if defect.column is not None:
        assert f"{defect.column!r}" in line, context
    if defect.row is not None:
        assert re.search(rf"\brow {defect.row + 1}\b", line), context
        said = re.search(r"\bline (\d+)\b", line)
        if said:  # a CSV line, where the message gives one, is the file's own
            assert int(said.group(1)) == rec.line_of(defect.row), context
    if defect.kind == "cycle_beyond_100":
        assert "100 %" in line, context
    if defect.kind == "no_time_column":
        assert "time column" in line, context
    if defect.kind == "nonfinite" or (defect.kind == "text" and rec.rows[defect.row][rec.col(defect.column)] in ("NA", "null")):
        assert "is empty" not in line, context  # NaN, NA, null are written there: not an empty cell


def _fixed_recording(preamble: list[str], bad: str) -> Recording:
    rows = [[repr(k / 4), "0.1", "0.05"] for k in range(5)]
    rows[2][1] = bad
    return Recording(["t", "hip", "telescope"], rows, 1.0, "rad", preamble)


def test_regression_the_line_of_a_bad_cell_counts_a_commented_preamble(tmp_path):
    """Regression (issue 24): read_recording said `line row + 2` whatever preceded the header, so with the knee
    example's kind of preamble (# lines) the line it named was off by the comment lines."""
    rec = _fixed_recording(["# lab export", "# two lines of notes"], "abc")
    result, _ = _validate(rec, tmp_path)
    assert result.err_lines == ["task.trajectory.file: gait-recording.csv, column 'hip', row 3 (line 6): 'abc' is not a finite number"]


def test_regression_a_nan_cell_is_not_called_empty(tmp_path):
    """Regression (issue 24): pandas read NaN, NA and null as missing values, so a cell reading NaN was reported
    as `is empty`."""
    result, _ = _validate(_fixed_recording([], "NaN"), tmp_path)
    assert result.err_lines == ["task.trajectory.file: gait-recording.csv, column 'hip', row 3 (line 4): 'NaN' is not a finite number"]
