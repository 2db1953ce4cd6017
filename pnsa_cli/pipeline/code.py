"""The code a stage runs, read from its imports: what its cache key hashes (issue 23: derived, not hand-kept).

A stage module's import closure within pnsa_cli, every import counted (also those inside functions, which
is how the heavy numerics are loaded lazily), minus what a key leaves out on purpose: the spec's models and
prose (the key has the resolved values), the error classes, the result containers, the figures (they have
keys of their own) and package __init__ files (docstrings). Found by parsing the source, so a module that
is only imported lazily enters the key without being imported to compute it.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pnsa_cli

ROOT = Path(pnsa_cli.__file__).resolve().parent
# what a key does not hash: spec models and prose, errors, result containers, figures, the package itself
NOT_HASHED = ("pnsa_cli.spec", "pnsa_cli.errors", "pnsa_cli.results", "pnsa_cli.report")


def _name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    return {_name(p): p for p in sorted(ROOT.rglob("*.py")) if "__pycache__" not in p.parts}


@cache
def source_path(module: str) -> Path:
    """The source file of a pnsa_cli module, or of a module elsewhere (a stage double of the tests, a user's stage)."""
    found = modules().get(module)
    if found is not None:
        return found
    import importlib.util

    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(f"no source for module {module!r}")
    return Path(spec.origin)


@cache
def imports(module: str) -> frozenset[str]:
    """The pnsa_cli modules a module imports anywhere in its source."""
    mods = modules()
    path = source_path(module)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
        else:
            continue
        for name in names:
            if name == "pnsa_cli" or name.startswith("pnsa_cli."):
                while name not in mods and "." in name:  # `import pnsa_cli.x.y.attr`: the module
                    name = name.rpartition(".")[0]
                found.add(name)
    found.discard(module)
    return frozenset(found)


def hashed(module: str) -> bool:
    return module != "pnsa_cli" and not any(module == p or module.startswith(p + ".") for p in NOT_HASHED)


@cache
def closure(module: str) -> tuple[str, ...]:
    """The module and every pnsa_cli module it runs, transitively, that a cache key hashes (sorted)."""
    seen, todo = {module}, [module]
    while todo:
        for dep in imports(todo.pop()):
            if dep not in seen and hashed(dep):
                seen.add(dep)
                todo.append(dep)
    return tuple(sorted(m for m in seen if m == module or source_path(m).name != "__init__.py"))
