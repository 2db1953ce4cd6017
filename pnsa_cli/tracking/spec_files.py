"""Reading a spec safely: YAML with unique keys and a bounded expansion (no billion laughs), the files a spec names
(robot.urdf, a recorded task's file) read into its data so stages never touch disk, and the run's own spec.yaml.
Part of the store (tracking/store.py re-exports these): everything pnsa reads from disk goes through the tracking
package."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import yaml

from pnsa_cli.errors import SpecError

MAX_SPEC_BYTES = 1_000_000
MAX_SPEC_NODES = 100_000  # expanded YAML nodes; a real spec has a few hundred


# ----------------------------------------------------------------------------------------------
# Specs


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML loader (no Python tags) that rejects duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:  # type: ignore[override]
        keys: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, "found unhashable key (a list or mapping used as a key)", key_node.start_mark
                ) from None
            if key in keys:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
            keys.add(key)
        return super().construct_mapping(node, deep=deep)


def _expanded_size(node: yaml.Node, limit: int) -> int:
    """Node count of the document once every alias is expanded, computed without expanding it.

    Aliases share composed nodes, so a 600-byte 'billion laughs' file composes to ~100 nodes but
    expands to 9^9; memoising the size per node object counts the expansion in linear time.
    """
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(node, False)]
    while stack:
        current, children_done = stack.pop()
        if id(current) in sizes:
            continue
        if isinstance(current, yaml.SequenceNode):
            children = list(current.value)
        elif isinstance(current, yaml.MappingNode):
            children = [n for pair in current.value for n in pair]
        else:
            children = []
        if children_done or not children:
            total = 1 + sum(sizes.get(id(c), 0) for c in children)
            sizes[id(current)] = min(total, limit + 1)
            open_nodes.discard(id(current))
        elif id(current) in open_nodes:
            return limit + 1  # an alias inside its own anchor: infinite expansion
        else:
            open_nodes.add(id(current))
            stack.append((current, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
    return sizes[id(node)]


def parse_spec_text(text: str, source: str = "spec") -> Any:
    """Parse YAML text safely: no Python tags, no duplicate keys, bounded alias expansion."""
    loader = None
    try:
        loader = _UniqueKeyLoader(text)  # the reader rejects control characters already here
        node = loader.get_single_node()
        if node is None:
            return None
        size = _expanded_size(node, MAX_SPEC_NODES)
        if size > MAX_SPEC_NODES:
            raise SpecError([("", f"{source}: expands to more than {MAX_SPEC_NODES} YAML nodes through anchors and aliases")])
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:
        raise SpecError([("", f"{source}: unacceptable character #x{exc.character:04x} at position {exc.position}")]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = exc.problem or exc.context or "invalid YAML"
        raise SpecError([("", f"{source}: {problem}{where}")]) from None
    except yaml.YAMLError as exc:
        raise SpecError([("", f"{source}: invalid YAML: {exc}")]) from None
    except RecursionError:
        raise SpecError([("", f"{source}: YAML nesting too deep")]) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_spec_file(path: str | Path) -> dict[str, Any]:
    """Read a spec file into a plain dict, or raise SpecError with a one-line reason."""
    p = Path(path)
    if not p.exists():
        raise SpecError([("", f"{p}: no such spec file")])
    if not p.is_file():
        raise SpecError([("", f"{p}: not a file")])
    size = p.stat().st_size
    if size > MAX_SPEC_BYTES:
        raise SpecError([("", f"{p}: spec file is {size} bytes, more than the {MAX_SPEC_BYTES} allowed")])
    raw = p.read_bytes()
    if b"\x00" in raw:
        raise SpecError([("", f"{p}: binary file, not a YAML spec")])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError([("", f"{p}: not UTF-8 text")]) from None
    data = parse_spec_text(text, source=str(p))
    if data is None:
        raise SpecError([("", f"{p}: empty spec")])
    if not isinstance(data, dict):
        raise SpecError([("", f"{p}: a spec must be a mapping of sections, got {type(data).__name__}")])
    return data


MAX_RECORDING_BYTES = 20_000_000


def _comment_lines(path: Path) -> set[int]:
    """0-based indices of a CSV's lines that are comments: those starting with # (a # inside a row is data)."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        return {k for k, line in enumerate(fh) if line.lstrip().startswith("#")}


def _check_csv_header(path: Path, field: str) -> None:
    """The header row names every column once: an empty name (a trailing comma) or a repeated one is a SpecError."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        header = next((line for line in fh if line.strip() and not line.lstrip().startswith("#")), None)
    if header is None:
        raise SpecError([(field, f"{path}: no header row")])
    names = [c.strip() for c in header.rstrip("\r\n").split(",")]
    for k, name in enumerate(names):
        if not name:
            raise SpecError([(field, f"{path.name}, header: column {k + 1} has no name (a trailing comma?)")])
        if names.index(name) != k:
            raise SpecError([(field, f"{path.name}, header: column {name!r} appears twice (columns {names.index(name) + 1} and {k + 1})")])


def _csv_row_lines(path: Path) -> list[int]:
    """The 1-based line number of a CSV's header and of each data row, as pandas reads it (comment="#"): lines that are
    blank or start with # are not rows, so a file with a commented preamble has its rows further down."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        return [k for k, line in enumerate(fh, 1) if line.strip() and not line.lstrip().startswith("#")]


def read_recording(path: Path, field: str) -> dict[str, list[float]]:
    """The columns of a recorded motion (CSV with a header row, or Parquet), as numbers; a SpecError at `field` naming
    the file, the column and the row (1-based data rows; for a CSV also its line, one more than the row when the
    header is the first line) of the first bad value. A cell reading NaN, NA or null is not a number, not empty."""
    if not path.is_file():
        raise SpecError([(field, f"no such file: {path}")])
    if path.stat().st_size > MAX_RECORDING_BYTES:
        raise SpecError([(field, f"{path} is larger than {MAX_RECORDING_BYTES // 1_000_000} MB")])
    csv = path.suffix.lower() not in (".parquet", ".pq")
    if csv:
        _check_csv_header(path, field)
    comments = _comment_lines(path) if csv else set()
    try:
        frame = (pd.read_csv(path, dtype=str, skipinitialspace=True, skiprows=lambda i: i in comments, keep_default_na=False) if csv
                 else pq.read_table(path).to_pandas())  # fmt: skip
    except Exception as exc:  # pandas' and pyarrow's parse errors are many classes; each is a bad file here
        raise SpecError([(field, f"{path}: cannot read it as {'CSV' if csv else 'Parquet'} ({str(exc).splitlines()[0]})")]) from None
    if frame.empty:
        raise SpecError([(field, f"{path}: no data rows")])
    columns: dict[str, list[float]] = {}
    for name in frame.columns:
        raw = frame[name]
        values = pd.to_numeric(raw, errors="coerce").astype(float)
        bad = ~np.isfinite(values.to_numpy())
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            text = raw.iloc[row]
            lines = _csv_row_lines(path) if csv else []
            where = f"row {row + 1}" + (f" (line {lines[row + 1] if row + 1 < len(lines) else row + 2})" if csv else "")
            empty = text is None or (isinstance(text, float) and np.isnan(text)) or str(text).strip() == ""
            what = "is empty" if empty else f"{str(text)!r} is not a finite number"
            raise SpecError([(field, f"{path.name}, column {name!r}, {where}: {what}")])
        columns[str(name).strip()] = [float(v) for v in values]
    return columns


def attach_referenced_files(data: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    """Read the files a spec names (robot.urdf, task.trajectory.file) into the data, so stages never touch disk.

    The contents become part of the resolved spec, hence of the cache key and of the run's spec.yaml.
    """
    def with_recording(task: Any, field: str) -> Any:
        recording = task.get("trajectory") if isinstance(task, dict) else None
        if isinstance(recording, dict) and isinstance(recording.get("file"), str) and recording.get("columns") is None:
            path = Path(recording["file"])
            path = path if path.is_absolute() else base_dir / path
            return {**task, "trajectory": {**recording, "columns": read_recording(path, field)}}
        return task

    if "task" in data:
        data = {**data, "task": with_recording(data["task"], "task.trajectory.file")}
    if isinstance(data.get("tasks"), list):
        data = {**data, "tasks": [with_recording(t, f"tasks.{k}.trajectory.file") for k, t in enumerate(data["tasks"])]}
    robot = data.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("urdf"), str) and robot.get("urdf_xml") is None:
        path = Path(robot["urdf"])
        path = path if path.is_absolute() else base_dir / path
        if not path.is_file():
            raise SpecError([("robot.urdf", f"no such file: {path}")])
        if path.stat().st_size > 5_000_000:
            raise SpecError([("robot.urdf", f"{path} is larger than 5 MB")])
        try:
            robot = {**robot, "urdf_xml": path.read_text(encoding="utf-8")}
        except (OSError, UnicodeDecodeError) as exc:
            raise SpecError([("robot.urdf", f"cannot read {path}: {exc}")]) from None
        data = {**data, "robot": robot}
    return data


def dump_yaml(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def load_run_spec(text: str) -> Any:
    """A run's spec.yaml, which pnsa wrote itself with dump_yaml from a spec it had already read through
    parse_spec_text: libyaml's safe loader where it is built in (a tenth of the pure-Python loader's time,
    which a sweep point's report pays), the guarded parse where it is not or the text does not load."""
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is not None and "&" not in text:  # no anchors: nothing an alias could expand
        try:
            return yaml.load(text, Loader=loader)  # noqa: S506 - a safe loader
        except yaml.YAMLError:
            pass
    return parse_spec_text(text, source="spec.yaml")


# ----------------------------------------------------------------------------------------------
# Atomic writes
