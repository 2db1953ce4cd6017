"""The `pnsa` command line, one module per command group; importing this package registers them all.

    app.py    the typer app, consoles, shared options, main (errors -> exit codes)
    run.py    validate, schema, run, report, reproduce
    runs.py   runs, show
    diff.py   diff
    clean.py  rm, gc
    sweep.py  sweep, sweeps
    optimize.py  optimize (a design study with Optuna on the sweep's executors)
"""

from pnsa_cli.cli import clean, diff, optimize, run, runs, sweep  # noqa: F401 - each module adds its commands to the app
from pnsa_cli.cli.app import app, err_console, main, out_console

__all__ = ["app", "err_console", "main", "out_console"]
