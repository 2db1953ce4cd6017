"""The `pnsa` typer app, its consoles and shared options, and `main`: pnsa errors become exit codes.

Bad specs get one line per problem and exit code 2; other pnsa errors one line and exit code 1;
never a traceback (set PNSA_DEBUG=1 to see one for an unexpected error). The commands live in the
modules beside this one (run, runs, diff, sweep); `pnsa_cli.cli` imports them all.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from pnsa_cli import __version__
from pnsa_cli.errors import PnsaError, SpecError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="pnsa: design pipeline for positive-negative stiffness actuators and nonlinear robot springs.",
)
# Off a terminal (pipes, CI logs) rich would wrap tables at 80 columns; give them room instead.
_WIDTH = None if sys.stdout.isatty() else int(os.environ.get("COLUMNS", "200"))
out_console = Console(soft_wrap=True, width=_WIDTH)
err_console = Console(stderr=True, soft_wrap=True, width=_WIDTH)

OutOpt = Annotated[Path, typer.Option("--out", help="Runs folder")]
SetOpt = Annotated[list[str] | None, typer.Option("--set", help="Override a spec value: path=value (repeatable)")]


@app.callback(invoke_without_command=True)
def _version(version: Annotated[bool, typer.Option("--version", help="Show the version and exit")] = False) -> None:
    if version:
        out_console.print(f"pnsa {__version__}")
        raise typer.Exit()


def _terminate(signum, frame):  # noqa: ANN001
    raise KeyboardInterrupt(f"signal {signum}")


def main() -> None:
    signal.signal(signal.SIGTERM, _terminate)
    try:
        code = app(standalone_mode=False)
        if code == 130:  # typer turns Ctrl-C (and our SIGTERM handler) into Exit(130)
            err_console.print("interrupted", markup=False)
        if isinstance(code, int) and code:
            sys.exit(code)
    except SpecError as exc:
        for line in exc.lines():
            err_console.print(line, markup=False, highlight=False)
        for note in getattr(exc, "__notes__", []):  # e.g. where a sweep stopped by a bad name left its points
            err_console.print(note, markup=False, highlight=False)
        sys.exit(2)
    except PnsaError as exc:
        err_console.print(f"error: {exc}", markup=False, highlight=False)
        for note in getattr(exc, "__notes__", []):
            err_console.print(note, markup=False, highlight=False)
        sys.exit(1)
    except (KeyboardInterrupt, typer.Abort):
        # with standalone_mode=False click re-raises Ctrl-C (and our SIGTERM handler's) as Abort
        err_console.print("interrupted", markup=False)
        sys.exit(130)
    except typer.Exit as exc:
        if exc.exit_code == 130:
            err_console.print("interrupted", markup=False)
        sys.exit(exc.exit_code)
    except Exception as exc:  # noqa: BLE001 - last line of defence: one line, never a traceback
        # usage errors: typer raises its own vendored click's exceptions, so test by behaviour
        if callable(getattr(exc, "show", None)) and isinstance(getattr(exc, "exit_code", None), int):
            exc.show()
            sys.exit(exc.exit_code)
        if os.environ.get("PNSA_DEBUG"):
            raise
        where = getattr(exc, "pnsa_traceback", None)
        tail = f"the traceback is in {where}" if where is not None else "run it again with PNSA_DEBUG=1 for the traceback"
        err_console.print(f"internal error (a bug in pnsa): {type(exc).__name__}: {exc}; {tail}", markup=False, highlight=False)
        sys.exit(1)
