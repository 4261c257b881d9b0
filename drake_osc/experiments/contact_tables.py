"""Thesis ch. 8–9, contact with a hard surface: Tables 8.1, 8.2, 9.1, Fig. 8.3.

    drake-osc experiment contact_tables [--quick] [--out DIR]

Runs the parallel force/motion controllers pressing on a hard surface: the
observer-controller with and without damping control (ch. 8), the
backward-difference one with damping (ch. 8) and the adaptive one (ch. 9),
and compares the contact force and the tracking errors at impact with the
thesis' (common.thesis.THESIS_CONTACT). Claims checked: without damping
control the robot is unstable (Fig. 8.3); the observed velocity gives smaller
impact errors and a smaller force swing than the filtered one (Tables 8.1 vs
8.2); the ch. 9 adaptive controller has smaller impact errors than ch. 8's
(Table 9.1 vs 8.1).
"""

import numpy as np

from drake_osc.common.thesis import THESIS_CONTACT
from drake_osc.experiments.report import csv, write_results
from drake_osc.experiments.runs import RunSpec, run_specs
from drake_osc.loops import metrics as M
from drake_osc.loops.scenario import scenario_names

CONTACT_RUNS = {  # scenario -> its column of common.thesis.THESIS_CONTACT
    "ch8_oc_damping": "Table 8.1",
    "ch8_oc_no_damping": "Fig. 8.3",
    "ch8_bd_damping": "Table 8.2",
    "ch9_adaptive": "Table 9.1",
}
IMPACT_ERROR_WINDOW_S = 0.5  # "at the moment of impact": its first 0.5 s


def run(out_dir, *, quick=False, progress=None):
    """Ch. 8–9 contact with a hard surface: Tables 8.1, 8.2, 9.1, Fig. 8.3.

    For each run: the contact force (force the tool exerts on the surface, W,
    true) — mean, min, max from 1 s after impact, impact peak (first 100 ms),
    settling within ±1 N for 0.5 s — and the max tracking errors (true pose)
    in the first 0.5 s of contact ("at impact", the thesis' tables) and over
    the last half of the run (steady state). Runs whose scenario is not
    present (ch9_adaptive before ch. 9 lands) are listed as missing.
    """
    names = [name for name in CONTACT_RUNS if name in scenario_names()]
    duration = 6.0 if quick else None
    specs = [RunSpec(name, name, [f"duration_s={duration}"] if duration else [])
             for name in names]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines = [f"# Contact with a hard surface, ch. 8–9{' (quick runs)' if quick else ''}",
             "", "Contact force = force the tool exerts on the surface along Z "
             "(pressing: negative; desired −10 N), from the simulation's true "
             "contact; the thesis plotted its F/T reading. Impact errors: max "
             f"|e| in the first {IMPACT_ERROR_WINDOW_S} s of contact; steady: "
             "max |e| over the last half of the run.", "",
             "| run | source | status | mean [N] | max [N] | min [N] | impact peak [N] "
             "| settle ±1 N [s] | e_x, e_y at impact [mm] | e_φx,y,z at impact [°] "
             "| steady e_x, e_y [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = {"quick": quick, "runs": {}}
    for name, table in CONTACT_RUNS.items():
        thesis = THESIS_CONTACT[table]
        if "mean" in thesis:
            lines.append(
                f"| {name} | thesis {thesis['table']} | | {thesis['mean']:.1f} | "
                f"{thesis['range'][0]:.0f} | {thesis['range'][1]:.0f} | | | "
                f"{csv(thesis['impact_errors'][:2])} | "
                f"{csv(thesis['impact_errors'][2:])} | |")
        else:
            lines.append(f"| {name} | thesis {thesis['table']} | "
                         f"{thesis['claim']} | | | | | | | | |")
        if name not in results:
            lines.append(f"| {name} | sim | missing | | | | | | | | |")
            continue
        result = results[name]
        m = result.metrics
        figures = {k: m.get(k) for k in ("force_mean_N", "force_max_N",
                                         "force_min_N", "force_impact_peak_N",
                                         "settle_time_s", "impact_time_s")}
        impact_errors = steady_errors = [np.nan] * 6
        t, x = result.logs["cheat.state"]
        if m.get("impact_time_s") is not None and t.size:
            parts = result.loop.parts
            errors = M.tracking_errors(parts.control_plant,
                                       parts.handles.tool_tip_frame,
                                       parts.trajectory, t, x[:6])
            t0 = m["impact_time_s"]
            impact = (t >= t0) & (t <= t0 + IMPACT_ERROR_WINDOW_S)
            steady = t >= t[-1] / 2
            impact_errors = sum(M.max_abs_errors(errors, impact), [])
            steady_errors = sum(M.max_abs_errors(errors, steady), [])
        figures["impact_errors_mm_deg"] = impact_errors
        figures["steady_errors_mm_deg"] = steady_errors
        figures["status"] = m["status"]
        summary["runs"][name] = figures

        def number(key):
            value = figures.get(key)
            return "–" if value is None else f"{value:.1f}"
        lines.append(
            f"| {name} | sim | {m['status']} | {number('force_mean_N')} | "
            f"{number('force_max_N')} | {number('force_min_N')} | "
            f"{number('force_impact_peak_N')} | "
            f"{'never' if figures['settle_time_s'] is None else number('settle_time_s')}"
            f" | {csv(np.array(impact_errors)[[0, 1]])} | "
            f"{csv(np.array(impact_errors)[3:])} | "
            f"{csv(np.array(steady_errors)[[0, 1]])} |")
    claims = []
    runs = summary["runs"]
    if "ch8_oc_no_damping" in runs:
        unstable = runs["ch8_oc_no_damping"]["status"] == "unstable"
        claims.append(("without damping control the robot is unstable (Fig. 8.3)",
                       unstable))
    if "ch8_oc_damping" in runs and "ch8_bd_damping" in runs:
        oc, bd = runs["ch8_oc_damping"], runs["ch8_bd_damping"]
        oc_e, bd_e = np.array(oc["impact_errors_mm_deg"]), np.array(
            bd["impact_errors_mm_deg"])
        claims.append(("observed velocity: smaller impact errors than filtered "
                       "(Tables 8.1 vs 8.2)",
                       bool(np.all(oc_e[[0, 1]] < bd_e[[0, 1]]))))
        span = lambda r: (r["force_max_N"] or 0) - (r["force_min_N"] or 0)  # noqa
        claims.append(("observed velocity: smaller force swing than filtered",
                       bool(span(oc) < span(bd))))
    if "ch9_adaptive" in runs and "ch8_oc_damping" in runs:
        ad, oc = runs["ch9_adaptive"], runs["ch8_oc_damping"]
        claims.append(("ch. 9 adaptive: smaller impact errors than ch. 8 "
                       "(Table 9.1 vs 8.1)", bool(np.all(
                           np.array(ad["impact_errors_mm_deg"])[[0, 1]]
                           < np.array(oc["impact_errors_mm_deg"])[[0, 1]]))))
    lines += ["", "| claim | confirmed |", "|---|---|"]
    lines += [f"| {text} | **{'yes' if ok else 'no'}** |" for text, ok in claims]
    summary["claims"] = [{"claim": text, "confirmed": ok} for text, ok in claims]
    write_results(out_dir, lines, summary)
    return summary
