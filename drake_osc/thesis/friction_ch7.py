"""Thesis ch. 7, Tables 7.1-7.3, and the cross-chapter claims of Secs. 6.5
and 7.6 (Figs. 5.1 vs 7.1).

    drake-osc experiment friction_ch7 [--quick] [--out DIR]

Runs ch7_adaptive (the adaptive observer-controller with the observed and
desired velocity (7.43)) and ch7_no_compensation, and writes the report of
friction_chapters: Tables 7.1/7.3 and the claim "1.3-4.7x smaller with
compensation" (Sec. 7.5.1), θ̂ against Table 7.2 and the truth. It also runs
ch5_adaptive, ch6_adaptive and ch7_adaptive at ch. 5's K_ad = 500 (a control
run) for the claims that the observer-based adaptive controllers (ch. 5, 7)
beat the filtered-velocity one (ch. 6), and that ch. 7 adapts more smoothly
than ch. 5.
"""

import numpy as np

from drake_osc.thesis.presets import THESIS_FRICTION_TRACKING
from drake_osc.thesis.friction_chapters import (
    INITIAL_WINDOW_S,
    JOINTS,
    block_sums,
    chapter_report,
    chapter_specs,
    initial_smoothness,
    run_overrides,
    steady_smoothness,
    verdict,
)
from drake_osc.thesis.report import (AXES, csv, fmt, joint_table,
                                          ratio_range, write_results)
from drake_osc.thesis.runs import RunSpec, errors_row, run_specs
from drake_osc.thesis.verdicts import (Comparison, comparison_entry,
                                            comparison_outcome, outcome_text)
from drake_osc.run.runner import THETA_HAT_SMOOTHNESS_MEASURE


# The runs each chapter's "beats ch. 6" claim compares (labels of run()),
# and the thesis' tables of the same rows.
BEATS_RUNS = {"ch5": "ch5_adaptive", "ch6": "ch6_adaptive", "ch7": "adaptive"}
BEATS_TABLES = {"ch5": "5.1", "ch6": "6.2", "ch7": "7.1"}
BEATS_MIN_AXES = 4


def run_list(quick):
    """The RunSpecs of the experiment: ch. 7's "adaptive" and
    "no_compensation", then ch5_adaptive, ch6_adaptive and the control run
    ch7_adaptive_K_ad_500."""
    overrides = run_overrides(quick)
    return chapter_specs("ch7", quick) + [
        RunSpec("ch5_adaptive", "ch5_adaptive", overrides),
        RunSpec("ch6_adaptive", "ch6_adaptive", overrides),
        RunSpec("ch7_adaptive_K_ad_500", "ch7_adaptive",
                overrides + ["controller.friction.K_ad=[500]"])]


def beats_comparisons():
    """"ch. 5 / ch. 7 beat ch. 6" (Secs. 6.5, 7.6) as verdicts.Comparisons:
    smaller on >= 4 of 6 axes, the range the thesis' own table ratios."""
    return [Comparison(
        f"{chapter}_beats_ch6", f"{chapter} beats ch6 (smaller max errors on "
        f"≥ {BEATS_MIN_AXES}/6 axes, Secs. 6.5, 7.6)", BEATS_RUNS[chapter],
        BEATS_RUNS["ch6"], tuple(ratio_range(
            THESIS_FRICTION_TRACKING[BEATS_TABLES[chapter]],
            THESIS_FRICTION_TRACKING[BEATS_TABLES["ch6"]])[:2]),
        f"the ratios of Tables {BEATS_TABLES['ch6']} and {BEATS_TABLES[chapter]}",
        BEATS_MIN_AXES) for chapter in ("ch5", "ch7")]


def smoother(candidate, reference):
    """(smoother, reason): True when every block sum of θ̂'s excess
    variation (block_sums) of `candidate` is below `reference`'s; False,
    with the reason, when either is missing (None, NaN) or one block is not
    smaller."""
    if candidate is None or reference is None:
        return False, "a run has no θ̂ log"
    a, b = np.asarray(candidate, dtype=float), np.asarray(reference, dtype=float)
    if a.shape != b.shape or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return False, "missing values"
    smaller = int(np.sum(a < b))
    return smaller == a.size, f"smaller in {smaller}/{a.size} blocks"


def run(out_dir, *, quick=False, progress=None):
    """Tables 7.1-7.3 (ch7_adaptive vs ch7_no_compensation, "1.3-4.7x"), and
    the cross-chapter claims, with ch5_adaptive, ch6_adaptive and a control
    run ch7_adaptive at K_ad = 500 (ch. 5's gain):

    * "ch. 5 and ch. 7 beat ch. 6" (Secs. 6.5, 7.6): the direction holds for
      a chapter when its max errors are smaller than ch. 6's on at least 4 of
      6 axes, and it is confirmed (thesis.verdicts) when at least 4
      ratios also lie inside the range of the thesis' own table ratios;
    * "ch. 7 adapts more smoothly than ch. 5" (Sec. 7.6, Figs. 5.1 vs 7.1):
      the excess total variation per second of θ̂ over the first
      INITIAL_WINDOW_S, summed over the joints, smaller for ch. 7 in each
      block (viscous, Coulomb, static). The thesis' ch. 7 also has a 5x
      smaller K_ad, which alone makes θ̂ move 5x less: the claim is about
      the law, so it is confirmed only when the control run (ch. 7's law at
      ch. 5's K_ad = 500) is smoother too; the thesis-gain comparison and
      the control run are each reported (the control a claim of its own).
    """
    specs = run_list(quick)
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines, summary = chapter_report(
        "ch7", {k: results[k] for k in ("adaptive", "no_compensation")}, quick)
    summary["runs"].update({
        label: {"scenario": results[label].metrics["scenario"],
                "status": results[label].metrics["status"],
                "message": results[label].metrics["message"],
                "overrides": spec.overrides,
                "wall_time_s": results[label].metrics["wall_time_s"]}
        for label, spec in ((s.label, s) for s in specs[2:])})

    # Ch. 5 and ch. 7 beat ch. 6.
    rows = {"ch5": errors_row(results["ch5_adaptive"].metrics),
            "ch6": errors_row(results["ch6_adaptive"].metrics),
            "ch7": errors_row(results["adaptive"].metrics)}
    thesis_rows = {"ch5": THESIS_FRICTION_TRACKING["5.1"],
                   "ch6": THESIS_FRICTION_TRACKING["6.2"],
                   "ch7": THESIS_FRICTION_TRACKING["7.1"]}
    lines += ["## Ch. 5 and ch. 7 against ch. 6 (Secs. 6.5, 7.6)", "",
              "Max |e| with compensation at the end of each run (ch5_adaptive, "
              "ch6_adaptive, ch7_adaptive).", "",
              "| row | " + " | ".join(AXES) + " |", "|---|" + "---|" * len(AXES)]
    for chapter in ("ch5", "ch6", "ch7"):
        lines.append(f"| {chapter} thesis | {fmt(thesis_rows[chapter])} |")
        lines.append(f"| {chapter} sim | {fmt(rows[chapter], 3)} |")
    control = errors_row(results["ch7_adaptive_K_ad_500"].metrics)
    lines += [f"| ch7 sim, K_ad = 500 (control run) | {fmt(control, 3)} |", ""]
    summary["with_compensation_simulation"] = dict(rows, ch7_K_ad_500=control)
    beats = {}
    metrics = {label: results[label].metrics for label in BEATS_RUNS.values()}
    for claim in beats_comparisons():
        chapter = claim.id.split("_")[0]
        outcome = comparison_outcome(claim, metrics)
        thesis = int(np.sum(np.asarray(thesis_rows[chapter])
                            < np.asarray(thesis_rows["ch6"])))
        beats[chapter] = {"axes_smaller_sim": outcome.axes_smaller,
                          "axes_smaller_thesis": thesis,
                          "verdict": outcome.level,
                          "confirmed": outcome.confirmed}
        lo, hi = claim.range
        lines.append(f"Claim '{chapter} beats ch6' (smaller on ≥ "
                     f"{claim.min_axes}/6 axes; thesis' own tables: smaller on "
                     f"{thesis}/6, ch6 / {chapter} {lo:.2f}–{hi:.2f}×): "
                     f"{outcome_text(outcome, lo, hi, min_axes=claim.min_axes)}.")
        summary["claims"].append(comparison_entry(claim, outcome))
    summary["beats_ch6"] = beats

    # Ch. 7 adapts more smoothly than ch. 5.
    lines += ["", "## Smoothness of the adaptation: ch. 7 against ch. 5 "
              "(Sec. 7.6, Figs. 5.1 vs 7.1)", "",
              f"θ̂ roughness = {THETA_HAT_SMOOTHNESS_MEASURE}; over "
              f"[0, {INITIAL_WINDOW_S:g}] s (the figures' \"when the robot just "
              "starts to move\") and over the error window, summed over the six "
              "joints per block.", "",
              "| run | K_ad | window | τ_vis [N m s/rad /s] | τ_cou [N m /s] | "
              "τ_sti [N m /s] |", "|---|---|---|---|---|---|"]
    smooth = {}
    for label, K_ad in (("ch5_adaptive", 500), ("adaptive", 100),
                        ("ch7_adaptive_K_ad_500", 500)):
        name = "ch7_adaptive" if label == "adaptive" else label
        initial = initial_smoothness(results[label])
        steady = steady_smoothness(results[label].metrics)
        smooth[name] = {
            "initial": None if initial is None else block_sums(initial).tolist(),
            "steady": None if steady is None else block_sums(steady).tolist()}
        for window_name, values in (("initial", initial), ("steady", steady)):
            if values is not None:
                lines.append(f"| {name} | {K_ad} | {window_name} | "
                             f"{fmt(block_sums(values), 3)} |")
    lines.append("")
    smoothness, reasons = {}, {}
    for other in ("ch7_adaptive", "ch7_adaptive_K_ad_500"):
        smoothness[other], reasons[other] = smoother(
            smooth[other]["initial"], smooth["ch5_adaptive"]["initial"])
    lines += [f"Claim 'ch. 7 adapts more smoothly than ch. 5' (initial window, "
              "every block smaller, with the thesis' gains AND at equal K_ad: "
              "the claim is about the law): "
              f"{verdict(smoothness['ch7_adaptive'] and smoothness['ch7_adaptive_K_ad_500'])}"
              f". With the thesis' gains (K_ad 100 vs 500; {reasons['ch7_adaptive']}): "
              f"{'smoother' if smoothness['ch7_adaptive'] else 'not smoother'}; "
              "at the same K_ad = 500: "
              f"{'smoother' if smoothness['ch7_adaptive_K_ad_500'] else 'not smoother'}"
              f" ({reasons['ch7_adaptive_K_ad_500']}; the control run: what the "
              "desired velocity in the viscous column does by itself)."]
    # The law's claim needs its control run: the gain ratio alone would
    # make the thesis-gain run smoother.
    by_law = bool(smoothness["ch7_adaptive"]
                  and smoothness["ch7_adaptive_K_ad_500"])
    for other, text, confirmed, note in (
            ("ch7_adaptive", "ch. 7 adapts more smoothly than ch. 5 "
             "(Sec. 7.6, Figs. 5.1 vs 7.1; K_ad 100 vs 500; judged with the "
             "control run at equal K_ad)", by_law,
             "; at equal K_ad 500 the control run is "
             + ("smoother too" if smoothness["ch7_adaptive_K_ad_500"]
                else "not smoother: the gain ratio, not the law, explains it")),
            ("ch7_adaptive_K_ad_500", "control run: ch. 7's law alone "
             "(same K_ad = 500) smoother than ch. 5",
             smoothness["ch7_adaptive_K_ad_500"], "")):
        summary["claims"].append({
            "id": f"{other}_smoother_than_ch5", "claim": text, "thesis": "yes",
            "simulation": (
                "θ̂ excess variation per block [vis, cou, sti] "
                f"{csv(smooth[other]['initial'] or [np.nan] * 3, 3)} vs ch5 "
                f"{csv(smooth['ch5_adaptive']['initial'] or [np.nan] * 3, 3)}; "
                f"{reasons[other]}{note}"),
            "confirmed": confirmed})
    smoother_flags = smoothness
    summary["smoothness"] = {"measure": THETA_HAT_SMOOTHNESS_MEASURE,
                             "initial_window_s": [0.0, INITIAL_WINDOW_S],
                             "block_sums": smooth,
                             "ch7_smoother_than_ch5": smoother_flags["ch7_adaptive"],
                             "ch7_K_ad_500_smoother_than_ch5":
                                 smoother_flags["ch7_adaptive_K_ad_500"]}
    control_theta = results["ch7_adaptive_K_ad_500"].metrics.get(
        "friction_theta_hat")
    if control_theta is not None:
        true = results["adaptive"].metrics["friction_theta_true"]
        lines += ["", "θ̂ at the end of the runs with K_ad = 500, observed (ch. 5) "
                  "and desired (ch. 7) viscous column, against the truth:", ""]
        table_rows = []
        for label, metrics in (("ch5_adaptive", results["ch5_adaptive"].metrics),
                               ("ch7_adaptive_K_ad_500",
                                results["ch7_adaptive_K_ad_500"].metrics)):
            theta = metrics.get("friction_theta_hat")
            if theta is None:
                continue
            table_rows += [
                (f"{label}: τ_vis [N m s/rad]", theta["viscous_Nms_per_rad"], 2),
                (f"{label}: τ_cou + τ_sti [N m]",
                 np.add(theta["coulomb_Nm"], theta["static_Nm"]), 2)]
        table_rows += [("true: τ_vis [N m s/rad]", true["viscous_Nms_per_rad"], 2),
                       ("true: τ_cou + τ_sti [N m]",
                        np.add(true["coulomb_Nm"], true["static_Nm"]), 2)]
        lines += joint_table(["K_ad = 500", *JOINTS], table_rows)
    summary["identical_twins_note"] = (
        "ch5_no_compensation and ch7_no_compensation are the same simulation "
        "(same gains, trajectory and truth; the disabled adapter gives f_hat = 0)")
    lines += ["", "Note: ch5_no_compensation and ch7_no_compensation are the same "
              "simulation here (same gains (5.55) = (7.45), trajectory and truth; "
              "the disabled adapter gives f̂ = 0); the thesis' Tables 5.3 and 7.3 "
              "are two hardware runs."]
    write_results(out_dir, lines, summary)
    return summary
