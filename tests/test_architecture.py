"""The shape of the package, from its import graph: layers, no cycles, numerics that import only numerics,
and stages whose cache keys hash the code they really import (pipeline/code.py, read again here).

`make lint` checks the layers with import-linter too; these tests keep `make test` honest on its own and
see every import, also those inside functions (import-linter does too, but a lazy import is easy to miss).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import pnsa_cli

ROOT = Path(pnsa_cli.__file__).resolve().parent

# Top to bottom: a module may import its own layer and the layers below it, never one above.
LAYERS: dict[str, tuple[str, ...]] = {
    "face": ("pnsa_cli.cli", "pnsa_cli.entry"),
    "pipeline": ("pnsa_cli.pipeline", "pnsa_cli.sweep"),
    "stages": ("pnsa_cli.stages",),
    "report": ("pnsa_cli.report",),
    "store": ("pnsa_cli.tracking",),
    "spec": ("pnsa_cli.spec",),
    "numerics": (
        "pnsa_cli.mechanisms", "pnsa_cli.springs", "pnsa_cli.robot", "pnsa_cli.trajectory", "pnsa_cli.spool",
        "pnsa_cli.dynamics", "pnsa_cli.emulation", "pnsa_cli.simulation",
    ),
    "base": ("pnsa_cli.results", "pnsa_cli.errors", "pnsa_cli.tolerances", "pnsa_cli.papers", "pnsa_cli.units", "pnsa_cli"),
}  # fmt: skip
ORDER = list(LAYERS)
# Numerics see only numerics and the plain base modules (no pandas-backed result types)
NUMERICS_MAY_IMPORT = ("pnsa_cli.errors", "pnsa_cli.tolerances", "pnsa_cli.papers", "pnsa_cli.units")
NUMERICS_FORBIDDEN_EXTERNAL = ("pandas", "pydantic", "yaml", "rich", "typer", "pyarrow", "matplotlib")


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(ROOT.rglob("*.py")) if "__pycache__" not in p.parts}


def imports_of(path: Path, modules: dict[str, Path] = MODULES) -> tuple[set[str], set[str]]:
    """(pnsa_cli modules, external top-level packages) that a file imports anywhere in it."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    internal, external = set(), set()
    here = module_name(path) if path.is_relative_to(ROOT) else ""
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        for name in names:
            if name == "pnsa_cli" or name.startswith("pnsa_cli."):
                while name not in modules and "." in name:  # `import pnsa_cli.x.y.attr` -> the module
                    name = name.rpartition(".")[0]
                internal.add(name)
            else:
                external.add(name.split(".")[0])
    return internal, external


GRAPH = {name: imports_of(path)[0] - {name} for name, path in MODULES.items()}


def layer_of(module: str) -> str | None:
    best, found = -1, None
    for layer, prefixes in LAYERS.items():
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, found = len(prefix), layer
    return found


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of the graph as a list of modules (first = last), or None."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if colour.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if colour.get(nxt) is None:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(graph):
        if node not in colour:
            found = visit(node)
            if found:
                return found
    return None


def test_every_module_is_in_a_layer():
    unclassified = sorted(m for m in MODULES if layer_of(m) is None)
    assert not unclassified, f"classify these in LAYERS (and in pyproject's import-linter layers): {unclassified}"


def test_no_layer_imports_a_layer_above_it():
    bad = []
    for module, deps in GRAPH.items():
        mine = ORDER.index(layer_of(module))
        for dep in deps:
            if ORDER.index(layer_of(dep)) < mine:
                bad.append(f"{module} ({layer_of(module)}) imports {dep} ({layer_of(dep)})")
    assert not bad, bad


def test_no_import_cycle():
    cycle = find_cycle(GRAPH)
    assert cycle is None, " -> ".join(cycle)


@pytest.mark.parametrize("module", [m for m in MODULES if layer_of(m) == "numerics"])
def test_numerics_import_only_numerics(module):
    internal, external = imports_of(MODULES[module])
    bad = sorted(d for d in internal if layer_of(d) != "numerics" and not any(d == m or d.startswith(m + ".") for m in NUMERICS_MAY_IMPORT))
    bad += sorted(e for e in external if e in NUMERICS_FORBIDDEN_EXTERNAL)
    assert not bad, bad


def test_the_scans_see_what_they_look_for(tmp_path):
    """Not vacuous: the import scan, the layer rule and the cycle finder each catch a planted case."""
    sample = tmp_path / "x.py"
    sample.write_text("import pandas as pd\nfrom pnsa_cli.tracking import store\n\ndef f():\n    from pnsa_cli.cli import app\n")
    internal, external = imports_of(sample)
    assert internal == {"pnsa_cli.tracking.store", "pnsa_cli.cli.app"} and external == {"pandas"}
    assert ORDER.index(layer_of("pnsa_cli.cli.app")) < ORDER.index(layer_of("pnsa_cli.mechanisms.cam"))
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


# ----------------------------------------------------------------------------------------------
# Stage code declarations (what enters a stage's cache key)

NOT_HASHED = ("pnsa_cli.spec", "pnsa_cli.errors", "pnsa_cli.results", "pnsa_cli.report", "pnsa_cli")


def _hashed(module: str) -> bool:
    return not any(module == p or (p != "pnsa_cli" and module.startswith(p + ".")) for p in NOT_HASHED)


def code_closure(start: str) -> set[str]:
    """Modules a stage module runs: its imports, transitively, minus what its key deliberately leaves out
    (the spec's models and prose: the key has the resolved values; errors; result containers; figures) and
    package __init__ files (docstrings)."""
    seen, todo = set(), [start]
    while todo:
        for dep in GRAPH[todo.pop()]:
            if dep not in seen and _hashed(dep):
                seen.add(dep)
                todo.append(dep)
    return {m for m in seen if MODULES[m].name != "__init__.py"}


def _stages():
    from pnsa_cli.pipeline import graph

    return list(graph.STAGES)


@pytest.mark.parametrize("stage", _stages(), ids=lambda s: s.name)
def test_a_stage_key_hashes_exactly_the_code_it_imports(stage):
    """The key's code (pipeline/code.py, issue 23: derived, no longer a hand-kept list) against this file's own
    scan of the import graph: two readings of the source must name the same modules."""
    from pnsa_cli.pipeline import graph

    derived = {m for m in graph.stage_code(stage) if m != stage.run.__module__}
    assert derived == code_closure(stage.run.__module__), stage.name


def test_the_derived_code_sees_a_lazy_import():
    """The numerics a stage imports inside a function (build123d's solids, ~4 s to import) are in its key."""
    from pnsa_cli.pipeline import graph

    spool = next(s for s in _stages() if s.name == "spool")
    assert "pnsa_cli.spool.solid" in graph.stage_code(spool) and "pnsa_cli.spool.solid" in code_closure("pnsa_cli.stages.parts")


def test_stages_read_each_other_only_through_the_task_stages_typed_result():
    """Issue 23: a stage imports no other stage's module (it reads the outputs handed to it), except the task stage's,
    whose TaskSetup every stage that moves the robot reads; the robot and task are resolved there alone."""
    stage_modules = {s.run.__module__ for s in _stages()}
    for s in _stages():
        internal, _ = imports_of(MODULES[s.run.__module__])
        others = (internal & stage_modules) - {s.run.__module__, "pnsa_cli.stages.task"}
        assert not others, f"{s.name} imports the stage module(s) {sorted(others)}"
    defines_ik = [m for m, p in MODULES.items() if m.startswith("pnsa_cli.stages") and "waypoint_ik(" in p.read_text(encoding="utf-8")]
    assert defines_ik == ["pnsa_cli.stages.task"]
