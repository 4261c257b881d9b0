"""The thesis' experiments, reproduced: each runs its scenarios and writes a report.

    drake-osc experiment NAME [--quick] [--out DIR]

writes DIR/NAME/results.md (the thesis' numbers and ours side by side, each
claim marked confirmed or not with the measured figures), DIR/NAME/results.json
and, per run, DIR/NAME/runs/<run>/metrics.json and log.npz. Every number in a
report comes from the runs of that command; nothing is typed in but the
thesis' own published values (THESIS_*), which are labelled as such.

`--quick` shortens every run (for CI and smoke tests); its numbers are marked
"quick" in the report and are not the ones to compare with the thesis.
"""

import dataclasses as dc
import json
import os

import numpy as np

from drake_osc import analysis
from drake_osc.runner import run, write_outputs
from drake_osc.scenario import load_scenario

AXES = ["e_x [mm]", "e_y [mm]", "e_z [mm]", "e_φx [°]", "e_φy [°]", "e_φz [°]"]

# Published maxima (mm, mm, mm, deg, deg, deg) of the thesis' tables.
THESIS_TRACKING = {
    "3.1": {"OC": [0.68, 0.53, 0.49, 0.08, 0.04, 0.09],
            "BD": [1.02, 0.75, 1.55, 0.20, 0.14, 0.22]},
    "3.2": {"OC": [0.74, 0.53, 0.71, 0.08, 0.04, 0.09],
            "BD": [1.96, 1.40, 3.12, 0.30, 0.38, 0.33]},
    "4.1": {"ROC": [0.57, 0.44, 0.40, 0.04, 0.03, 0.06],
            "BD": [1.02, 0.75, 1.55, 0.20, 0.14, 0.22]},
    "4.2": {"ROC": [0.70, 0.48, 0.67, 0.03, 0.03, 0.07],
            "BD": [1.96, 1.58, 3.12, 0.30, 0.38, 0.33]},
}
TRACKING_TABLES = {  # table -> {row label: scenario}
    "3.1": {"OC": "ch3_oc", "BD": "ch3_bd"},
    "3.2": {"OC": "ch3_oc_payload", "BD": "ch3_bd_payload"},
    "4.1": {"ROC": "ch4_roc", "BD": "ch4_bd"},
    "4.2": {"ROC": "ch4_roc_payload", "BD": "ch4_bd_payload"},
}
TABLE_TITLES = {
    "3.1": "Table 3.1: observer-controller, parametric uncertainty",
    "3.2": "Table 3.2: observer-controller, payload 1.5 kg",
    "4.1": "Table 4.1: robust observer-controller, parametric uncertainty",
    "4.2": "Table 4.2: robust observer-controller, payload 1.5 kg",
}


@dc.dataclass
class RunSpec:
    """One run of an experiment: a scenario and its overrides."""
    label: str
    scenario: str
    overrides: list = dc.field(default_factory=list)


def _quick_overrides(quick, duration, window_start):
    if not quick:
        return []
    return [f"duration_s={duration}", f"metrics.error_window_s=[{window_start}, -1]"]


def run_specs(specs, out_dir, *, quick, progress=None):
    """Runs each spec; returns {label: RunResult}; writes each run's outputs."""
    results = {}
    for spec in specs:
        scenario = load_scenario(spec.scenario, spec.overrides)
        if progress:
            progress(f"{spec.label}: {spec.scenario} {' '.join(spec.overrides)}")
        result = run(scenario, name=spec.scenario)
        write_outputs(os.path.join(out_dir, "runs", spec.label), result.metrics,
                      result.logs)
        results[spec.label] = result
    return results


def _errors_row(metrics):
    if metrics.get("max_abs_position_error_mm") is None:
        return [np.nan] * 6
    return metrics["max_abs_position_error_mm"] + \
        metrics["max_abs_orientation_error_deg"]


def _fmt(values, digits=2):
    return " | ".join("–" if not np.isfinite(v) else f"{v:.{digits}f}"
                      for v in values)


def _ratio_range(better, worse):
    ratios = np.asarray(worse) / np.asarray(better)
    return float(np.min(ratios)), float(np.max(ratios)), ratios


def tracking_tables(out_dir, *, quick=False, progress=None):
    """Tables 3.1, 3.2, 4.1, 4.2: max |e| per axis, observer vs backward difference.

    Claims checked: OC's maxima are 1.4–3.5× (3.1) and 2.6–9.5× (3.2) smaller than
    BD's; ROC's 1.7–4.7× (4.1) and 2.8–12.7× (4.2); ROC better than OC. A ratio
    claim is "confirmed" when the observer controller is better on every axis
    (ratio > 1); the measured ratio range is reported next to the thesis'.
    """
    overrides = _quick_overrides(quick, 14.0, 10.0)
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
            ours[row] = _errors_row(metrics)
            lines.append(f"| {row} thesis | {_fmt(THESIS_TRACKING[table][row])} | |")
            lines.append(f"| {row} sim | {_fmt(ours[row], 3)} | {metrics['status']} |")
        observer_row = [r for r in rows if r != "BD"][0]
        thesis_lo, thesis_hi, _ = _ratio_range(THESIS_TRACKING[table][observer_row],
                                               THESIS_TRACKING[table]["BD"])
        lo, hi, ratios = _ratio_range(ours[observer_row], ours["BD"])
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
    _write_report(out_dir, lines, summary)
    return summary


def _write_report(out_dir, lines, summary):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "results.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(summary, f, indent=2, default=float)
        f.write("\n")


EXPERIMENTS = {
    "tracking_tables": tracking_tables,
}
