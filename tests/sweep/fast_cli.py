"""`python tests/sweep/fast_cli.py ARGS`: the pnsa CLI with the sweep commands and the figure-free
analytic stage of tests/sweep/conftest.py, for tests that need a real process to kill."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pnsa_cli import sweep_cli  # noqa: E402
from tests.sweep.conftest import install_fast_stage  # noqa: E402

if __name__ == "__main__":
    install_fast_stage()
    sweep_cli.main()
