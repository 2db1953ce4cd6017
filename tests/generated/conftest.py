"""The fuzz tier of the generated designs: deselected unless PNSA_FUZZ_EXAMPLES=N is set (make fuzz), and a summary
line of how many designs ran and how long they took."""

from __future__ import annotations

import os


def pytest_collection_modifyitems(config, items):
    if os.environ.get("PNSA_FUZZ_EXAMPLES"):
        return
    fuzz = [item for item in items if item.get_closest_marker("fuzz") is not None]
    if fuzz:
        config.hook.pytest_deselected(items=fuzz)
        items[:] = [item for item in items if item.get_closest_marker("fuzz") is None]


def pytest_terminal_summary(terminalreporter):
    from tests.generated.test_designs import TALLY

    for tier, seconds in TALLY.items():
        if seconds:
            terminalreporter.write_line(
                f"generated designs ({tier}): {len(seconds)} run in {sum(seconds):.1f} s "
                f"({sum(seconds) / len(seconds):.2f} s each, slowest {max(seconds):.1f} s)"
            )
