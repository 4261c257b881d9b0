"""Thesis ch. 6, Tables 6.1-6.3: adaptive friction compensation with the
filtered (backward-difference) velocity, (6.5) and (6.9).

    drake-osc experiment friction_ch6 [--quick] [--out DIR]

Claim checked (Sec. 6.4.2): ch6_adaptive's max errors are 3-5x smaller than
ch6_no_compensation's (Tables 6.2 vs 6.1). θ̂ is compared with Table 6.3 and
the truth; ch. 6 adapts no stiction column (Remark 11), and the thesis gives
no K_ad for it (thesis.presets.FILTERED_K_AD, assumed).
"""

from drake_osc.thesis.friction_chapters import run_chapter


def run(out_dir, *, quick=False, progress=None):
    """Tables 6.1-6.3: ch6_adaptive vs ch6_no_compensation; the claim "3-5x
    smaller with compensation"; θ̂ against Table 6.3 and the truth."""
    return run_chapter("ch6", out_dir, quick=quick, progress=progress)
