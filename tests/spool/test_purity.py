"""The spool numerics import only numerics and their own package, and neither print nor open files."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

import pnsa_cli.spool

SPOOL = Path(pnsa_cli.spool.__file__).parent
ALLOWED_PNSA = ("pnsa_cli.spool", "pnsa_cli.errors", "pnsa_cli.tolerances")
ALLOWED_THIRD_PARTY = {"numpy", "scipy", "ezdxf"}


def _modules():
    return sorted(SPOOL.glob("*.py"))


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.name)
def test_imports_are_numerics_only(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        for name in names:
            top = name.split(".")[0]
            if top == "pnsa_cli":
                assert name.startswith(ALLOWED_PNSA), f"{path.name} imports {name}"
            elif top == "ezdxf":
                assert path.name == "cad.py", f"{path.name} imports ezdxf (only cad.py may)"
            else:
                assert top in ALLOWED_THIRD_PARTY or top in sys.stdlib_module_names, f"{path.name} imports {name}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.name)
def test_no_printing_or_file_access(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
            assert name not in {"print", "open", "saveas", "write_text", "write_bytes", "readfile"}, (
                f"{path.name}:{node.lineno} calls {name}"
            )
