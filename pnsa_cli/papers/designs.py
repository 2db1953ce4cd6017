"""The papers' own designs: what a spec must give for its run to be the paper's design.

A stage compares its numbers with the paper's on every run (its `reproduction` table), but they reproduce
the paper only when the design is the paper's; on any other design they are the paper's values beside this
design's. The report tells the two apart with these values (pnsa_cli/report/build.py `paper_design`):

- Braun 2018's stages (calibration, analytic, mechanism, dynamics): the actuator's leaf, extension spring and
  cam are the prototype's, as the captions of Figs. 5(b) and 6 give them. The lever arms a = OA and e = AB are
  not given in the paper (a spec chooses or calibrates them), so they do not decide.
- Schmit & Okada 2012's codesign stage: `codesign.compare_with_table2`, with which a spec says its robot and
  task are the paper's arm and Table 1 (only then does the stage compare with Table 2).

The paper specs (specs/paper/*.yaml) state the same values with their captions; a test holds them equal.
"""

from __future__ import annotations

from pnsa_cli.papers import PaperNumber

#: the prototype PNSA of Braun 2018, Sec. IV: spec field -> the caption's value
BRAUN2018_ACTUATOR = {
    "actuator.leaf.L0": PaperNumber(0.077, "m", "Braun 2018, Fig. 5(b)", "effective length of the leaf spring"),
    "actuator.leaf.E": PaperNumber(200.0e9, "Pa", "Braun 2018, Fig. 5(b)", "Young's modulus (spring steel)"),
    "actuator.leaf.I": PaperNumber(11.6e-12, "m^4", "Braun 2018, Fig. 5(b)", "area moment of inertia of the stack"),
    "actuator.extension_spring.k_e": PaperNumber(1360.0, "N/m", "Braun 2018, Fig. 5(b)", "stiffness of the extension springs"),
    "actuator.extension_spring.F_e0": PaperNumber(70.0, "N", "Braun 2018, Fig. 5(b)", "pretension of the extension springs"),
    "actuator.cam.R": PaperNumber(0.016, "m", "Braun 2018, Fig. 6", "cam radius"),
    "actuator.cam.r": PaperNumber(0.006, "m", "Braun 2018, Fig. 6", "cam follower (roller) radius"),
    "actuator.cam.k_c": PaperNumber(21900.0, "N/m", "Braun 2018, Fig. 6", "stiffness of the compression spring"),
}

#: the stages whose reproduction is Braun 2018's (the others' is Schmit & Okada 2012's codesign)
BRAUN2018_STAGES = ("calibration", "analytic", "mechanism", "dynamics")
