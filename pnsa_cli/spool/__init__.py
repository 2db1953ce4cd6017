"""Noncircular cable spools realising the nonlinear joint springs (Schmit & Okada 2012, Section 6).

synthesis.py - one spool from a positive torque profile and a linear spring, (S1)-(S10)
pair.py      - the antagonistic pair realising a torque of either sign, (S11)-(S13)
forward.py   - torque of a given spool polygon by cable geometry (independent of the synthesis)
cad.py       - DXF document and SVG text of an outline (in memory)
"""

from pnsa_cli.spool.forward import ForwardResult, forward_design, forward_spool
from pnsa_cli.spool.pair import PairCheck, PairDesign, check_pair, shift_constant, synthesize_pair
from pnsa_cli.spool.synthesis import LinearSpring, SpoolDesign, spring_for_max_radius, synthesize_spool

__all__ = [
    "ForwardResult", "LinearSpring", "PairCheck", "PairDesign", "SpoolDesign", "check_pair", "forward_design",
    "forward_spool", "shift_constant", "spring_for_max_radius", "synthesize_pair", "synthesize_spool",
]
