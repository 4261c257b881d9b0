"""One experiment's report, shared by every experiment module: writing
results.md and results.json, and the numbers and tables in them.

Each experiment builds its results.md as a list of Markdown lines and its
results.json as a summary dict, and writes both with write_results.
`drake-osc reproduce` (drake_osc.thesis.reproduce) gathers them into
its own report; this module only formats one experiment's.
"""

import json
import os

import numpy as np

from drake_osc.thesis.verdicts import ratios as verdict_ratios

# The columns of a max-error row (runs.errors_row), as the thesis' tables.
AXES = ["e_x [mm]", "e_y [mm]", "e_z [mm]", "e_φx [°]", "e_φy [°]", "e_φz [°]"]


def write_results(out_dir, lines, summary):
    """Writes out_dir/results.md (the lines) and out_dir/results.json (the
    summary; numpy numbers as floats)."""
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "results.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(summary, f, indent=2, default=float)
        f.write("\n")


def fmt(values, digits=2):
    """Numbers as the cells of a table row ("a | b | c"), "–" for a NaN/inf."""
    return " | ".join("–" if not np.isfinite(v) else f"{v:.{digits}f}"
                      for v in values)


def csv(values, digits=2):
    """Several numbers in ONE table cell."""
    return ", ".join("–" if not np.isfinite(v) else f"{v:.{digits}f}"
                     for v in values)


def ratio_range(better, worse):
    """(min, max, per-axis ratios) of worse / better: how many times smaller
    the better row is. A missing value (NaN, None) or a better value <= 0
    gives a NaN ratio (verdicts.ratios); min and max are over the finite
    ratios (NaN if there are none)."""
    ratios = verdict_ratios(better, worse)
    finite = ratios[np.isfinite(ratios)]
    if finite.size == 0:
        return float("nan"), float("nan"), ratios
    return float(np.min(finite)), float(np.max(finite)), ratios


def joint_table(header, rows):
    """A Markdown table: the header cells, then one line per
    (label, values, digits) row."""
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for label, values, digits in rows:
        lines.append(f"| {label} | {fmt(values, digits)} |")
    return lines
