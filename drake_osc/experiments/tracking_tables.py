"""Thesis Tables 3.1, 3.2, 4.1 and 4.2: tracking errors, observer vs backward
difference.

    drake-osc experiment tracking_tables [--quick] [--out DIR]

Runs the observer-controller (OC, ch. 3), the robust observer-controller
(ROC, ch. 4) and the backward-difference controller (BD) on the thesis'
circle, with parametric uncertainty and with a 1.5 kg payload, and compares
the max |e| per axis with the tables (common.thesis.THESIS_TRACKING).

Claims checked: OC's maxima are 1.4–3.5× (3.1) and 2.6–9.5× (3.2) smaller
than BD's; ROC's 1.7–4.7× (4.1) and 2.8–12.7× (4.2); ROC better than OC under
both uncertainties.
"""

import numpy as np

from drake_osc.common.thesis import THESIS_TRACKING, TRACKING_TABLES
from drake_osc.experiments.report import AXES, fmt, ratio_range, write_results
from drake_osc.experiments.runs import RunSpec, errors_row, quick_overrides, run_specs

TABLE_TITLES = {
    "3.1": "Table 3.1: observer-controller, parametric uncertainty",
    "3.2": "Table 3.2: observer-controller, payload 1.5 kg",
    "4.1": "Table 4.1: robust observer-controller, parametric uncertainty",
    "4.2": "Table 4.2: robust observer-controller, payload 1.5 kg",
}


def run(out_dir, *, quick=False, progress=None):
    """Tables 3.1, 3.2, 4.1, 4.2: max |e| per axis, observer vs backward difference.

    Claims checked: OC's maxima are 1.4–3.5× (3.1) and 2.6–9.5× (3.2) smaller than
    BD's; ROC's 1.7–4.7× (4.1) and 2.8–12.7× (4.2); ROC better than OC. A ratio
    claim is "confirmed" when the observer controller is better on every axis
    (ratio > 1); the measured ratio range is reported next to the thesis'.
    """
    overrides = quick_overrides(quick, 14.0, 10.0)
    specs = [RunSpec(f"{table}_{row}", scenario, overrides)
             for table, rows in TRACKING_TABLES.items()
             for row, scenario in rows.items()]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines = [f"# Tracking errors, thesis Tables 3.1–4.2{' (quick runs)' if quick else ''}",
             "", "Max |e| per axis over each run's error window "
             "(metrics.error_window_s), from the true pose; the thesis measured "
             "with encoders (our encoder-based maxima are in each run's "
             "metrics.json).", ""]
    summary = {"quick": quick, "tables": {}}
    for table, rows in TRACKING_TABLES.items():
        lines += [f"## {TABLE_TITLES[table]}", "",
                  "| row | " + " | ".join(AXES) + " | status |",
                  "|---|" + "---|" * (len(AXES) + 1)]
        ours = {}
        for row in rows:
            metrics = results[f"{table}_{row}"].metrics
            ours[row] = errors_row(metrics)
            lines.append(f"| {row} thesis | {fmt(THESIS_TRACKING[table][row])} | |")
            lines.append(f"| {row} sim | {fmt(ours[row], 3)} | {metrics['status']} |")
        observer_row = [r for r in rows if r != "BD"][0]
        thesis_lo, thesis_hi, _ = ratio_range(THESIS_TRACKING[table][observer_row],
                                              THESIS_TRACKING[table]["BD"])
        lo, hi, ratios = ratio_range(ours[observer_row], ours["BD"])
        confirmed = bool(np.all(ratios > 1.0))
        lines += ["", f"BD / {observer_row} ratio: thesis {thesis_lo:.1f}–"
                  f"{thesis_hi:.1f}×, simulation {lo:.2f}–{hi:.2f}× "
                  f"(per axis: {', '.join(f'{r:.2f}' for r in ratios)}) → "
                  f"**{'confirmed' if confirmed else 'not confirmed'}** "
                  f"({observer_row} smaller on "
                  f"{int(np.sum(ratios > 1))}/6 axes).", ""]
        summary["tables"][table] = {
            "thesis": THESIS_TRACKING[table], "simulation": ours,
            "ratio_thesis": [thesis_lo, thesis_hi],
            "ratio_simulation": ratios.tolist(), "confirmed": confirmed}
    for uncertainty, (t3, t4) in {"parametric uncertainty": ("3.1", "4.1"),
                                  "payload": ("3.2", "4.2")}.items():
        oc = np.asarray(summary["tables"][t3]["simulation"]["OC"])
        roc = np.asarray(summary["tables"][t4]["simulation"]["ROC"])
        better = int(np.sum(roc < oc))
        lines.append(f"ROC better than OC under {uncertainty} (thesis: yes): "
                     f"ROC smaller on {better}/6 axes → "
                     f"**{'confirmed' if better == 6 else 'not confirmed'}**.")
        summary[f"roc_better_than_oc_{uncertainty.split()[0]}"] = better == 6
    write_results(out_dir, lines, summary)
    return summary
