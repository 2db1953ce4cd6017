"""Everything pnsa reads from or writes to disk goes through this module.

Specs (safe YAML), Parquet tables with per-column units in the schema metadata, JSON manifests,
figures, reports and CAD files, and the content-addressed stage cache. Every write is atomic: a file
is written beside its target and renamed into place, a folder is built under a temporary name and
renamed when complete, so an interrupted process never leaves something that looks finished.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from pnsa_cli.errors import SpecError, StoreError
from pnsa_cli.results import CHECKS_TABLE, Check, Metric, StageOutput, Table, checks_table

MAX_SPEC_BYTES = 1_000_000
_UMASK = os.umask(0)
os.umask(_UMASK)  # read once: mkstemp makes 0600 files, run files should follow the user's umask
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


def _csv_row_lines(path: Path) -> list[int]:
    """The 1-based line number of a CSV's header and of each data row, as pandas reads it (comment="#"): lines that are
    blank or start with # are not rows, so a file with a commented preamble has its rows further down."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        return [k for k, line in enumerate(fh, 1) if line.strip() and not line.startswith("#")]


def read_recording(path: Path, field: str) -> dict[str, list[float]]:
    """The columns of a recorded motion (CSV with a header row, or Parquet), as numbers; a SpecError at `field` naming
    the file, the column and the row (1-based data rows; for a CSV also its line, one more than the row when the
    header is the first line) of the first bad value. A cell reading NaN, NA or null is not a number, not empty."""
    if not path.is_file():
        raise SpecError([(field, f"no such file: {path}")])
    if path.stat().st_size > MAX_RECORDING_BYTES:
        raise SpecError([(field, f"{path} is larger than {MAX_RECORDING_BYTES // 1_000_000} MB")])
    csv = path.suffix.lower() not in (".parquet", ".pq")
    try:
        frame = pd.read_csv(path, dtype=str, skipinitialspace=True, comment="#", keep_default_na=False) if csv else pq.read_table(path).to_pandas()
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
    task = data.get("task")
    recording = task.get("trajectory") if isinstance(task, dict) else None
    if isinstance(recording, dict) and isinstance(recording.get("file"), str) and recording.get("columns") is None:
        path = Path(recording["file"])
        path = path if path.is_absolute() else base_dir / path
        recording = {**recording, "columns": read_recording(path, "task.trajectory.file")}
        data = {**data, "task": {**task, "trajectory": recording}}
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


def _atomic_write_bytes(path: Path, payload: bytes) -> None:
    try:
        _atomic_write_bytes_raw(path, payload)
    except OSError as exc:
        raise StoreError(f"cannot write {path}: {exc.strerror or exc}") from None


def _atomic_write_bytes_raw(path: Path, payload: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)
    try:
        with os.fdopen(fd, "wb") as fh:
            # No fsync: the rename already guarantees that a killed process leaves either the old
            # file or the whole new one; surviving power loss is not worth 4 ms per file here.
            fh.write(payload)
        os.replace(tmp, path)
    except BaseException:
        with _suppress():
            os.unlink(tmp)
        raise


@contextmanager
def _suppress() -> Iterator[None]:
    try:
        yield
    except OSError:
        pass


def write_text(path: str | Path, text: str) -> None:
    _atomic_write_bytes(Path(path), text.encode("utf-8"))


def write_bytes(path: str | Path, payload: bytes) -> None:
    _atomic_write_bytes(Path(path), payload)


def append_json_line(path: str | Path, data: Any) -> None:
    """Append one JSON object as a line (a log read back by read_json_lines). Not atomic by rename: a
    process killed mid-write leaves at most a torn last line, which read_json_lines skips (and the next
    line appended starts on a line of its own)."""
    path = Path(path)
    line = (json.dumps(data, separators=(",", ":"), default=_json_default) + "\n").encode("utf-8")
    try:
        try:
            fh = open(path, "ab+")
        except FileNotFoundError:  # the first line of a log in a folder not made yet
            path.parent.mkdir(parents=True, exist_ok=True)
            fh = open(path, "ab+")
        with fh:
            if fh.tell() > 0:
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":
                    line = b"\n" + line  # after a torn line
            fh.write(line)
    except OSError as exc:
        raise StoreError(f"cannot write {path}: {exc.strerror or exc}") from None


def read_json_lines(path: str | Path) -> list[Any]:
    """The objects of a log written by append_json_line ([] without the file); a torn line is skipped."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc.strerror or exc}") from None
    out = []
    for line in text.splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # the last line of a process killed while appending
    return out


def write_json(path: str | Path, data: Any) -> None:
    write_text(path, json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_json(path: str | Path) -> Any:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None


def read_bytes(path: str | Path) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None


def read_text(path: str | Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None


# ----------------------------------------------------------------------------------------------
# Parquet tables


def table_hash(table: Table) -> str:
    """Content hash of a table's data (column names, dtypes and values; not its metadata)."""
    h = hashlib.sha256()
    frame = table.frame.reset_index(drop=True)
    h.update(json.dumps([[str(c), str(frame[c].dtype)] for c in frame.columns]).encode())
    if len(frame):
        h.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    return h.hexdigest()[:16]


def _arrow_table(table: Table, meta: dict[str, str]) -> pa.Table:
    arrow = pa.Table.from_pandas(table.frame.reset_index(drop=True), preserve_index=False)
    fields = [f.with_metadata({b"unit": table.units[f.name].encode()}) for f in arrow.schema]
    metadata = dict(arrow.schema.metadata or {})
    metadata[b"pnsa.units"] = json.dumps(table.units).encode()
    if table.joint_units:
        metadata[b"pnsa.joint_units"] = json.dumps(table.joint_units).encode()
    metadata[b"pnsa.description"] = table.description.encode()
    for key, value in meta.items():
        metadata[f"pnsa.{key}".encode()] = value.encode()
    return arrow.cast(pa.schema(fields, metadata=metadata))


def write_table(path: str | Path, table: Table, **meta: str) -> None:
    """Write a table as Parquet; each column's unit and the given metadata (run_id, stage) in the schema."""
    sink = io.BytesIO()
    pq.write_table(_arrow_table(table, meta), sink)
    write_bytes(path, sink.getvalue())


def read_table(path: str | Path) -> Table:
    try:
        arrow = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise StoreError(f"cannot read table {path}: {exc}") from None
    meta = arrow.schema.metadata or {}
    units = json.loads(meta.get(b"pnsa.units", b"{}"))
    frame = arrow.to_pandas()
    for col in frame.columns:
        units.setdefault(col, arrow.schema.field(col).metadata.get(b"unit", b"").decode() if arrow.schema.field(col).metadata else "")
    joint_units = json.loads(meta.get(b"pnsa.joint_units", b"{}"))
    return Table(frame, units, meta.get(b"pnsa.description", b"").decode(), joint_units)


def table_metadata(path: str | Path) -> dict[str, str]:
    meta = pq.read_schema(path).metadata or {}
    return {k.decode(): v.decode() for k, v in meta.items() if k.startswith(b"pnsa.")}


def write_metrics(path: str | Path, rows: list[tuple[str, Metric]], run_id: str) -> None:
    frame = pd.DataFrame(
        {
            "stage": [s for s, _ in rows],
            "metric": [m.name for _, m in rows],
            "value": pd.Series([float(m.value) for _, m in rows], dtype="float64"),
            "unit": [m.unit for _, m in rows],
            "description": [m.description for _, m in rows],
        }
    )
    units = {"stage": "", "metric": "", "value": "see unit column", "unit": "", "description": ""}
    write_table(path, Table(frame, units, "one row per scalar result"), run_id=run_id)


def read_metrics(path: str | Path) -> pd.DataFrame:
    return read_table(path).frame


# ----------------------------------------------------------------------------------------------
# Figures and CAD


def save_figure(figure: Any, directory: str | Path, name: str) -> list[str]:
    """Write a matplotlib Figure as PNG and SVG; return the file names written."""
    directory = Path(directory)
    names = []
    for ext, kwargs in (("png", {"dpi": 130}), ("svg", {})):
        buf = io.BytesIO()
        # no bbox_inches="tight": it draws the figure an extra time, and pnsa's figures lay themselves
        # out (constrained layout), so each format is drawn exactly once
        figure.savefig(buf, format=ext, **kwargs)
        write_bytes(directory / f"{name}.{ext}", buf.getvalue())
        names.append(f"{name}.{ext}")
        # the layout is solved once, for the first format: it is in figure fractions and inches, the same at
        # any dpi, and the layout engine otherwise solves it again on every save (a quarter of the time)
        figure.set_layout_engine("none")
    return names


# ----------------------------------------------------------------------------------------------
# Stage folders (cache entries and run stage folders share one layout)

FIGURES_DIR = "figures"


def save_stage_folder(directory: Path, output: StageOutput, **meta: str) -> dict[str, str]:
    """Write a stage's tables, checks, metrics, notes and files into a folder; return the tables' content hashes.

    The verdict checks become ``checks.parquet`` beside the stage's own tables (every stage has one).
    """
    directory.mkdir(parents=True, exist_ok=True)
    hashes = {}
    tables = {**output.tables, CHECKS_TABLE: checks_table(meta.get("stage", ""), output.checks)}
    for name, table in tables.items():
        write_table(directory / f"{name}.parquet", table, stage=meta.get("stage", ""), **{k: v for k, v in meta.items() if k != "stage"})
        hashes[name] = table_hash(table)
    write_json(
        directory / "stage.json",
        {
            "metrics": [m.__dict__ for m in output.metrics],
            "notes": output.notes,
            "checks": [c.__dict__ for c in output.checks],
            "tables": sorted(output.tables),
            "table_hashes": hashes,
            "figures": [],
            "files": sorted(output.files),
        },
    )
    for name, payload in output.files.items():
        write_bytes(directory / name, payload)
    return hashes


def save_figures(directory: Path, figures: dict[str, Any]) -> list[str]:
    """Write each matplotlib Figure as PNG and SVG into a folder; return the figure names, sorted."""
    for name, fig in figures.items():
        save_figure(fig, directory, name)
    return sorted(figures)


def _judgement(info: dict[str, Any]) -> tuple[list[Metric], list[Check]]:
    """The metrics and checks a stage.json records."""
    return [Metric(**m) for m in info["metrics"]], [Check(**c) for c in info.get("checks", [])]


def load_stage_folder(directory: Path) -> tuple[StageOutput, dict[str, Any]]:
    info = read_json(directory / "stage.json")
    tables = {name: read_table(directory / f"{name}.parquet") for name in info["tables"]}
    metrics, checks = _judgement(info)
    files = {name: read_bytes(directory / name) for name in info.get("files", [])}
    return StageOutput(tables=tables, metrics=metrics, notes=list(info["notes"]), files=files, checks=checks), info


def set_stage_figures(directory: Path, names: list[str]) -> None:
    """Record in a run's stage.json which figures its figures/ folder holds."""
    info = read_json(directory / "stage.json")
    info["figures"] = sorted(names)
    write_json(directory / "stage.json", info)


# ----------------------------------------------------------------------------------------------
# The content-addressed cache


class Cache:
    """Stage results by key under ``root/<stage>/<key>/``; an entry exists only once complete.

    An entry holds the stage's tables, metrics, notes, checks and files. Its figures live beside, in
    ``root/<stage>/<key>/figures-<figure key>/``, published the same way: the figure key hashes the
    figure module too, so a change to a figure redraws it without recomputing the stage.
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    def figures_path(self, stage: str, key: str, figure_key: str) -> Path:
        return self.path(stage, key) / f"figures-{figure_key}"

    def has(self, stage: str, key: str) -> bool:
        return (self.path(stage, key) / "stage.json").is_file()

    def has_figures(self, stage: str, key: str, figure_key: str) -> bool:
        return (self.figures_path(stage, key, figure_key) / "figures.json").is_file()

    def save(self, stage: str, key: str, output: StageOutput, replace: bool = False) -> None:
        """Store a complete entry. An existing entry is kept (equal by construction) unless `replace`
        (--force), which swaps the new one in so that a damaged entry can be repaired."""
        final = self.path(stage, key)
        self._write(final, key, lambda tmp: save_stage_folder(tmp, output, stage=stage), replace)

    def save_figures(self, stage: str, key: str, figure_key: str, figures: dict[str, Any], replace: bool = False) -> None:
        """Store a stage's drawn figures for an existing entry (PNG and SVG, and their names)."""

        def write(tmp: Path) -> None:
            names = save_figures(tmp, figures)
            write_json(tmp / "figures.json", {"figures": names})

        self._write(self.figures_path(stage, key, figure_key), figure_key, write, replace)

    def _write(self, final: Path, key: str, fill: Any, replace: bool) -> None:
        tmp = final.parent / f".tmp-{key}-{uuid.uuid4().hex[:8]}"
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            tmp.mkdir()
            fill(tmp)
            self._publish(tmp, final, key, replace)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            raise StoreError(f"cannot write the cache entry {final}: {exc.strerror or exc}") from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    @staticmethod
    def _publish(tmp: Path, final: Path, key: str, replace: bool) -> None:
        try:
            os.rename(tmp, final)
            return
        except OSError:
            if not final.exists():
                raise
        if replace:  # --force: swap the new entry in (a damaged one gets repaired)
            trash = final.parent / f".old-{key}-{uuid.uuid4().hex[:8]}"
            try:
                os.rename(final, trash)
            except FileNotFoundError:
                pass  # another writer is swapping too
            try:
                os.rename(tmp, final)
            except OSError:
                if not final.exists():
                    raise  # a concurrent writer published first: its entry is as good as ours
            shutil.rmtree(trash, ignore_errors=True)
        shutil.rmtree(tmp, ignore_errors=True)

    def entries(self) -> list[tuple[str, str, Path]]:
        """Every complete entry as (stage, key, folder); hidden folders (being written, removed) excluded."""
        out: list[tuple[str, str, Path]] = []
        if not self.root.is_dir():
            return out
        for stage_dir in sorted(p for p in self.root.iterdir() if p.is_dir() and not p.name.startswith(".")):
            for entry in sorted(p for p in stage_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
                if (entry / "stage.json").is_file():
                    out.append((stage_dir.name, entry.name, entry))
        return out

    def figure_dirs(self, stage: str, key: str) -> list[tuple[str, Path]]:
        """An entry's drawn figures as (figure key, folder)."""
        entry = self.path(stage, key)
        if not entry.is_dir():
            return []
        return sorted((p.name[len("figures-"):], p) for p in entry.iterdir() if p.is_dir() and p.name.startswith("figures-"))

    def load(self, stage: str, key: str) -> tuple[StageOutput, dict[str, Any]]:
        return load_stage_folder(self.path(stage, key))

    def load_judgement(self, stage: str, key: str) -> tuple[list[Metric], list[Check]]:
        """An entry's metrics and checks without its tables (what a sweep point's row needs)."""
        return _judgement(read_json(self.path(stage, key) / "stage.json"))

    def copy_into(self, stage: str, key: str, target: Path, run_id: str) -> None:
        """Materialise a cache entry as a run's stage folder, stamping the run id into each table.

        The tables are rewritten at the Arrow level (the schema's metadata gains the run id; columns,
        units and values are the entry's), never through pandas, and the other files are copied."""
        source = self.path(stage, key)
        try:
            shutil.copytree(source, target, dirs_exist_ok=True, ignore=shutil.ignore_patterns("figures-*", "*.parquet"))
            for table_file in source.glob("*.parquet"):
                arrow = pq.read_table(table_file)
                meta = dict(arrow.schema.metadata or {})
                meta[b"pnsa.stage"], meta[b"pnsa.run_id"] = stage.encode(), run_id.encode()
                sink = io.BytesIO()
                pq.write_table(arrow.replace_schema_metadata(meta), sink)
                write_bytes(target / table_file.name, sink.getvalue())
        except (OSError, pa.ArrowException) as exc:
            raise StoreError(f"cannot copy the cache entry into {target}: {getattr(exc, 'strerror', None) or exc}") from None

    def copy_figures_into(self, stage: str, key: str, figure_key: str, target: Path) -> list[str]:
        """Copy an entry's figures into a run's stage folder (``figures/``); return their names."""
        source = self.figures_path(stage, key, figure_key)
        names = read_json(source / "figures.json")["figures"]
        try:
            shutil.copytree(source, target / FIGURES_DIR, dirs_exist_ok=True, ignore=shutil.ignore_patterns("figures.json"))
        except OSError as exc:
            raise StoreError(f"cannot copy figures into {target}: {exc.strerror or exc}") from None
        set_stage_figures(target, names)
        return names


# ----------------------------------------------------------------------------------------------
# Run folders


def reserve_run_dir(out: Path, run_id: str) -> tuple[Path, str]:
    """Claim a free run id and create its temporary folder ``<out>/.tmp-<id>``.

    The temporary folder is the claim: mkdir is atomic, and a run holds either ``.tmp-<id>`` or
    (after publishing, by an atomic rename) ``<id>`` at every moment, so two processes can never get
    the same id. A taken id gets a suffix: ``<id>_2``, ``<id>_3``, ...
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"cannot create the runs folder {out}: {exc.strerror or exc}") from None
    n = 1
    while True:
        candidate = run_id if n == 1 else f"{run_id}_{n}"
        tmp = out / f".tmp-{candidate}"
        try:
            tmp.mkdir()
        except FileExistsError:
            n += 1
            continue
        except OSError as exc:
            raise StoreError(f"cannot create a run folder in {out}: {exc.strerror or exc}") from None
        if (out / candidate).exists():
            tmp.rmdir()
            n += 1
            continue
        return tmp, candidate


def publish_run_dir(tmp: Path, out: Path, run_id: str) -> Path:
    """Rename a finished (or failed) temporary run folder to its reserved id."""
    target = out / run_id
    try:
        os.rename(tmp, target)
    except OSError as exc:
        raise StoreError(f"cannot move the run into {target}: {exc.strerror or exc}") from None
    return target


def list_run_dirs(out: Path) -> list[Path]:
    if not out.is_dir():
        return []
    return sorted(p for p in out.iterdir() if p.is_dir() and (p / "manifest.json").is_file() and not p.name.startswith("."))


def list_tmp_run_dirs(out: Path) -> list[Path]:
    """The hidden ``.tmp-*`` folders of runs being built (or abandoned by a killed process)."""
    if not out.is_dir():
        return []
    return sorted(p for p in out.iterdir() if p.is_dir() and p.name.startswith(".tmp-"))


def remove_tree(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


# ----------------------------------------------------------------------------------------------
# Removal (`pnsa rm`, `pnsa gc`): sizes, and folders removed so that nothing half-removed looks whole


def tree_size(path: Path) -> int:
    """Bytes of every file under a folder (symbolic links counted as links, never followed)."""
    total = 0
    try:
        for root, dirs, files in os.walk(path):
            for name in files + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
                with _suppress():
                    total += os.lstat(os.path.join(root, name)).st_size
    except OSError:
        pass
    return total


def newest_mtime(path: Path) -> float:
    """When anything directly in a folder last changed (a run rewrites its manifest after each stage)."""
    times = [path.stat().st_mtime]
    with _suppress():
        times += [p.stat().st_mtime for p in path.iterdir()]
    return max(times)


def remove_dir(path: Path, root: Path) -> None:
    """Remove a run, sweep or cache folder that lies inside `root` (--out or --cache), never elsewhere.

    The folder is first renamed to a hidden ``.trash-*`` beside it (atomic), so a reader sees either
    the whole folder or none of it, never a half-removed run or cache entry; then it is deleted.
    """
    target, base = Path(os.path.abspath(path)), Path(os.path.abspath(root))
    if target == base or not target.is_relative_to(base) or path.is_symlink():
        raise StoreError(f"refusing to remove {path}: not a folder inside {root}")
    trash = path.parent / f".trash-{path.name}-{uuid.uuid4().hex[:8]}"
    try:
        os.rename(path, trash)
    except FileNotFoundError:
        return  # already gone (another pnsa gc)
    except OSError as exc:
        raise StoreError(f"cannot remove {path}: {exc.strerror or exc}") from None
    shutil.rmtree(trash, ignore_errors=True)


def leftover_dirs(root: Path, depth: int) -> list[Path]:
    """``.trash-*`` and ``.old-*`` folders a killed removal or cache swap left, down to `depth` levels."""
    found: list[Path] = []
    level = [root] if root.is_dir() else []
    for _ in range(depth):
        nxt = []
        for d in level:
            with _suppress():
                for child in d.iterdir():
                    if child.is_dir() and not child.is_symlink():
                        (found if child.name.startswith((".trash-", ".old-")) else nxt).append(child)
        level = nxt
    return sorted(found)


# ----------------------------------------------------------------------------------------------
# A study's Optuna journal (`pnsa optimize`)


def journal_storage(path: Path) -> Any:
    """Optuna's journal storage in one file (created with its folder when missing): every ask and tell is a line
    appended under the backend's file lock, so a study killed at any moment resumes from what the file says.

    Optuna writes the file itself (its own locked appends); this is the one place pnsa opens it."""
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    except OSError as exc:
        raise StoreError(f"cannot open the study journal {path}: {exc.strerror or exc}") from None
