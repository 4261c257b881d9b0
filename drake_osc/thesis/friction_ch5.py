"""Thesis ch. 5, Tables 5.1-5.3: the adaptive observer-controller, whose
friction adaptation uses the observed velocity (5.53), gains (5.55), K_ad = 500.

    drake-osc experiment friction_ch5 [--quick] [--out DIR]

Claim checked (Sec. 5.5.1): with compensation the max errors are 2-5x smaller
(ch5_adaptive vs ch5_no_compensation, Tables 5.1 vs 5.3). Also reported: θ̂
against Table 5.2, which is the simulated robot's true friction, and what the
hardware could not measure (friction_chapters).
"""

from drake_osc.thesis.friction_chapters import run_chapter


def run(out_dir, *, quick=False, progress=None):
    """Tables 5.1-5.3: ch5_adaptive vs ch5_no_compensation; the claim "2-5x
    smaller with compensation"; θ̂ against Table 5.2 and the truth."""
    return run_chapter("ch5", out_dir, quick=quick, progress=progress)
