"""A spool pair that a machinist could make: the fixture of the part, solid and manufacture tests."""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.spool.pair import shift_constant, synthesize_pair
from pnsa_cli.spool.part import Bore, SpoolPart
from pnsa_cli.spool.synthesis import LinearSpring


def part_profile(q):
    # the pair tests' smooth sign-changing profile w(q) = 2 sin(2q) - 0.5 q [Nm] on [-1, 1] rad
    return 2.0 * np.sin(2.0 * q) - 0.5 * q


@pytest.fixture(scope="session")
def made_pair():
    """Both spools of a joint sized for a 1 mm cable on a 3 mm D-shaft.

    The counter spool's shift margin 1.0 (S13) keeps spool 1's smallest moment arm at 7 mm (the pair
    tests' 0.1 gives 1.2 mm, no room for a bore); spring 300 N/m, 100 N preload, anchor at 150 mm,
    n = 2: spool 1 spans 7.0-23.6 mm (smallest radius of curvature 13.7 mm), spool 2 13.8-16.2 mm.
    """
    q = np.linspace(-1.0, 1.0, 81)
    w = part_profile(q)
    return synthesize_pair(q, w, LinearSpring(300.0, 100.0, 0.15), n=2.0, joint="elbow", c=shift_constant(w, 1.0))


@pytest.fixture(scope="session")
def made_part():
    """1 mm cable (every other size derived from it) on a 3 mm bore with the standard 0.3 mm D-flat."""
    return SpoolPart(cable_diameter=1e-3, bore=Bore(3e-3))
