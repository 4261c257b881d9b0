"""Thesis Tables 3.1, 3.2, 4.1 and 4.2: tracking errors, observer vs backward
difference.

    drake-osc experiment tracking_tables [--quick] [--out DIR]

Runs the observer-controller (OC, ch. 3), the robust observer-controller
(ROC, ch. 4) and the backward-difference controller (BD) on the thesis'
circle, with parametric uncertainty and with a 1.5 kg payload, and compares
the max |e| per axis with the tables (thesis.presets.THESIS_TRACKING).

Claims checked: OC's maxima are 1.4–3.5× (3.1) and 2.6–9.5× (3.2) smaller
than BD's; ROC's 1.7–4.7× (4.1) and 2.8–12.7× (4.2); ROC better than OC under
both uncertainties.
"""

from drake_osc.thesis.presets import THESIS_TRACKING, TRACKING_TABLES
from drake_osc.thesis.report import AXES, fmt, ratio_range, write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, quick_overrides, run_specs
from drake_osc.thesis.verdicts import (
    Comparison,
    comparison_entry,
    comparison_outcome,
    errors_and_status,
    outcome_text,
)

TABLE_TITLES = {
    "3.1": "Table 3.1: observer-controller, parametric uncertainty",
    "3.2": "Table 3.2: observer-controller, payload 1.5 kg",
    "4.1": "Table 4.1: robust observer-controller, parametric uncertainty",
    "4.2": "Table 4.2: robust observer-controller, payload 1.5 kg",
}
# ROC vs OC, per uncertainty: (the OC table, the ROC table).
ROC_VS_OC = {"parametric uncertainty": ("3.1", "4.1"), "payload": ("3.2", "4.2")}


def run(out_dir, *, quick=False, progress=None):
    """Tables 3.1, 3.2, 4.1, 4.2: max |e| per axis, observer vs backward difference.

    Claims checked: OC's maxima are 1.4–3.5× (3.1) and 2.6–9.5× (3.2) smaller than
    BD's; ROC's 1.7–4.7× (4.1) and 2.8–12.7× (4.2); ROC better than OC. Each
    is judged on three levels (thesis.verdicts): confirmed when the
    better controller is smaller on every axis and every ratio lies inside
    the thesis' own range; "direction confirmed, magnitude outside it" when
    it is smaller on every axis only; else not confirmed.
    """
    results = run_specs(specs(quick), out_dir, quick=quick, progress=progress)
    lines, summary = report({label: r.metrics for label, r in results.items()},
                            quick)
    write_results(out_dir, lines, summary)
    return summary


def specs(quick):
    """The runs "<table>_<row>" of the four tables (RunSpecs)."""
    overrides = FAST_PATH + quick_overrides(quick, 14.0, 10.0)
    return [RunSpec(f"{table}_{row}", scenario, overrides)
            for table, rows in TRACKING_TABLES.items()
            for row, scenario in rows.items()]


def comparisons():
    """The claims of Tables 3.1-4.2 and ROC vs OC as verdicts.Comparisons
    between the run labels "<table>_<row>" (the ranges: the thesis' own
    table ratios)."""
    claims = []
    for table, rows in TRACKING_TABLES.items():
        observer = [r for r in rows if r != "BD"][0]
        claims.append(Comparison(
            f"table_{table}", f"{TABLE_TITLES[table].split(':')[0]}: {observer}'s "
            "max errors smaller than BD's", f"{table}_{observer}", f"{table}_BD",
            ratio_range(THESIS_TRACKING[table][observer],
                        THESIS_TRACKING[table]["BD"])[:2],
            f"the ratios of Table {table}"))
    for uncertainty, (t3, t4) in ROC_VS_OC.items():
        claims.append(Comparison(
            f"roc_better_than_oc_{uncertainty.split()[0]}",
            f"ROC better than OC under {uncertainty}", f"{t4}_ROC", f"{t3}_OC",
            ratio_range(THESIS_TRACKING[t4]["ROC"], THESIS_TRACKING[t3]["OC"])[:2],
            f"the ratios of Tables {t3} and {t4}"))
    return claims


def report(metrics, quick):
    """(lines, summary) of the tables from the runs' metrics
    ({"<table>_<row>": metrics dict}, a missing label a missing run); the
    claims judged by verdicts.comparison_outcome (three levels)."""
    lines = [f"# Tracking errors, thesis Tables 3.1–4.2{' (quick runs)' if quick else ''}",
             "", "Max |e| per axis over each run's error window "
             "(metrics.error_window_s), from the true pose; the thesis measured "
             "with encoders (our encoder-based maxima are in each run's "
             "metrics.json). A ratio claim is confirmed when the observer "
             "controller is smaller on every axis AND every ratio lies inside "
             "the thesis' own range; smaller everywhere but outside the range "
             "is \"direction confirmed, magnitude outside it\".", ""]
    summary = {"quick": quick, "tables": {}, "claims": []}
    claims = {c.id: c for c in comparisons()}
    for table, rows in TRACKING_TABLES.items():
        lines += [f"## {TABLE_TITLES[table]}", "",
                  "| row | " + " | ".join(AXES) + " | status |",
                  "|---|" + "---|" * (len(AXES) + 1)]
        ours = {}
        for row in rows:
            m = metrics.get(f"{table}_{row}")
            ours[row] = errors_and_status(m)[0]
            lines.append(f"| {row} thesis | {fmt(THESIS_TRACKING[table][row])} | |")
            lines.append(f"| {row} sim | {fmt(ours[row], 3)} | "
                         f"{m['status'] if m else 'missing'} |")
        observer_row = [r for r in rows if r != "BD"][0]
        claim = claims[f"table_{table}"]
        outcome = comparison_outcome(claim, metrics)
        thesis_lo, thesis_hi = claim.range
        lines += ["", f"BD / {observer_row} ratio: thesis {thesis_lo:.2f}–"
                  f"{thesis_hi:.2f}×, simulation: "
                  f"{outcome_text(outcome, thesis_lo, thesis_hi)}.", ""]
        summary["tables"][table] = {
            "thesis": THESIS_TRACKING[table], "simulation": ours,
            "ratio_thesis": [thesis_lo, thesis_hi],
            "ratio_simulation": outcome.ratios, "verdict": outcome.level,
            "confirmed": outcome.confirmed}
        summary["claims"].append(comparison_entry(claim, outcome))
    for uncertainty, (t3, t4) in ROC_VS_OC.items():
        claim = claims[f"roc_better_than_oc_{uncertainty.split()[0]}"]
        outcome = comparison_outcome(claim, metrics)
        lo, hi = claim.range
        lines.append(f"ROC better than OC under {uncertainty} (thesis: OC / ROC "
                     f"{lo:.2f}–{hi:.2f}×): {outcome_text(outcome, lo, hi)}.")
        summary[claim.id] = outcome.confirmed
        summary["claims"].append(comparison_entry(claim, outcome))
    return lines, summary
