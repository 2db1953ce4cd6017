"""The spool numerics import only numerics and their own package, and neither print nor open files."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

import pnsa_cli.spool

SPOOL = Path(pnsa_cli.spool.__file__).parent
ALLOWED_PNSA = ("pnsa_cli.spool", "pnsa_cli.errors", "pnsa_cli.tolerances")
ALLOWED_THIRD_PARTY = {"numpy", "scipy", "ezdxf", "build123d", "OCP"}
# the cam plate's profile (24) comes from the cam's own module, not a copy of it
CAM = ("pnsa_cli.mechanisms.cam", "pnsa_cli.mechanisms.closed_form")
CAM_USERS = {"part.py", "solid.py"}
# the B-rep kernel is imported by solid.py alone (~3.7 s): the checks and profiles stay numpy
CAD_ONLY = {"ezdxf": {"cad.py"}, "build123d": {"solid.py"}, "OCP": {"solid.py"}}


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
                ok = name.startswith(ALLOWED_PNSA) or (path.name in CAM_USERS and name in CAM)
                assert ok, f"{path.name} imports {name}"
            elif top in CAD_ONLY:
                assert path.name in CAD_ONLY[top], f"{path.name} imports {top} (only {', '.join(sorted(CAD_ONLY[top]))} may)"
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
