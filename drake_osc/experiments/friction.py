"""The thesis' friction experiments, chapters 5-7, reproduced.

    drake-osc experiment friction_ch5|friction_ch6|friction_ch7 [--quick] [--out DIR]

Each runs its chapter's adaptive scenario and its "no compensation" twin (same
wiring, the adapter disabled) and writes DIR/results.md, DIR/results.json and
DIR/runs/<label>/{metrics.json, log.npz}, as drake_osc.experiments.thesis_tables does:

* Tables 5.1/5.3, 6.2/6.1, 7.1/7.3: max |e| per axis with and without
  compensation at the end of the run (each scenario's error window, the last
  10 s = two circles), thesis vs simulation, and the claim "compensation makes
  the max errors 2-5x (ch. 5), 3-5x (ch. 6), 1.3-4.7x (ch. 7) smaller";
* Tables 5.2, 6.3, 7.2: the identified coefficients per joint, thesis vs
  θ̂ vs the TRUE coefficients of the simulated robot (whose friction is the
  "thesis" preset, i.e. Table 5.2 itself);
* what the hardware could not measure: θ̂ against the truth, the RMS of
  τ̂_f − τ_f per joint against the RMS of τ_f, and the smoothness of θ̂(t)
  (runner.THETA_HAT_SMOOTHNESS_MEASURE).

friction_ch7 also runs ch5_adaptive and ch6_adaptive (and ch7_adaptive at
ch. 5's K_ad = 500, a control run) for the cross-chapter claims of Sec. 6.5
and 7.6: the observer-based adaptive controllers (ch. 5, 7) beat the
filtered-velocity one (ch. 6), and ch. 7 adapts more smoothly than ch. 5.

Every number in a report comes from the runs of that command; the thesis'
published values (THESIS_*) are labelled as such. `--quick` shortens every run
to QUICK_DURATION_S (for CI); its numbers are not the ones to compare.
"""

import numpy as np

from drake_osc.station import puma560 as P
from drake_osc.experiments.thesis_tables import (
    AXES,
    RunSpec,
    _errors_row,
    _fmt,
    _joint_table,
    _quick_overrides,
    _ratio_range,
    _write_report,
    run_specs,
)
from drake_osc.loops.runner import THETA_HAT_SMOOTHNESS_MEASURE, theta_hat_variation

QUICK_DURATION_S = 20.0
QUICK_WINDOW_START_S = 10.0
# Figs. 5.1/5.2 and 7.1/7.2 show the adaptation "when the robot just starts to
# move": the smoothness claim is measured over [0, INITIAL_WINDOW_S].
INITIAL_WINDOW_S = 20.0
JOINTS = ["J1", "J2", "J3", "J4", "J5", "J6"]

# Published maxima [mm, mm, mm, deg, deg, deg].
THESIS_FRICTION_TRACKING = {
    "5.1": [0.37, 0.44, 0.27, 0.06, 0.04, 0.06],   # ch. 5, with compensation
    "5.3": [1.84, 1.58, 1.30, 0.11, 0.09, 0.19],   # ch. 5, without
    "6.1": [1.88, 1.73, 1.90, 0.18, 0.18, 0.19],   # ch. 6, without
    "6.2": [0.65, 0.47, 0.40, 0.09, 0.04, 0.07],   # ch. 6, with
    "7.1": [0.45, 0.62, 0.37, 0.04, 0.04, 0.11],   # ch. 7, with
    "7.3": [2.14, 1.59, 1.51, 0.08, 0.07, 0.14],   # ch. 7, without
}
# Published identified coefficients per joint: tau_vis [N m s/rad], tau_cou,
# tau_sti [N m]. Table 5.2 is puma560.THESIS_* (the truth preset "thesis").
THESIS_IDENTIFIED = {
    "5.2": {"viscous": P.THESIS_VISCOUS.tolist(),
            "coulomb": P.THESIS_COULOMB.tolist(),
            "static": P.THESIS_STATIC.tolist()},
    "6.3": {"viscous": [0.2, 0.4, 0.6, 0.01, 0.01, 0.01],
            "coulomb": [4.0, 5.3, 3.0, 0.8, 0.4, 0.5],
            "static": [4.0, 5.0, 2.0, 0.8, 0.5, 0.6]},
    "7.2": {"viscous": [0.2, 0.5, 1.3, 0.3, 0.1, 0.1],
            "coulomb": [3.5, 4.8, 2.3, 0.8, 0.2, 0.5],
            "static": [3.5, 4.7, 2.0, 0.7, 0.2, 0.5]},
}
BLOCKS = (("viscous", "viscous_Nms_per_rad", "τ_vis [N m s/rad]"),
          ("coulomb", "coulomb_Nm", "τ_cou [N m]"),
          ("static", "static_Nm", "τ_sti [N m]"))

CHAPTERS = {
    "ch5": dict(title="Chapter 5: adaptive observer-controller, observed "
                      "velocity (5.53)",
                adaptive="ch5_adaptive", none="ch5_no_compensation",
                with_table="5.1", without_table="5.3", identified="5.2",
                claim=(2.0, 5.0), section="Sec. 5.5.1"),
    "ch6": dict(title="Chapter 6: adaptive controller, filtered velocity (6.5), "
                      "(6.9)",
                adaptive="ch6_adaptive", none="ch6_no_compensation",
                with_table="6.2", without_table="6.1", identified="6.3",
                claim=(3.0, 5.0), section="Sec. 6.4.2"),
    "ch7": dict(title="Chapter 7: adaptive observer-controller, observed and "
                      "desired velocity (7.43)",
                adaptive="ch7_adaptive", none="ch7_no_compensation",
                with_table="7.1", without_table="7.3", identified="7.2",
                claim=(1.3, 4.7), section="Sec. 7.5.1"),
}


def _overrides(quick):
    return _quick_overrides(quick, QUICK_DURATION_S, QUICK_WINDOW_START_S)


def _verdict(confirmed):
    return "**confirmed**" if confirmed else "**not confirmed**"


def _theta_hat_log(result):
    key = result.loop.systems.get("friction_parameter_estimate")
    return result.logs[key] if key else (np.zeros(0), np.zeros((18, 0)))


def initial_smoothness(result, until_s=INITIAL_WINDOW_S):
    """Excess total variation per second of θ̂ over [0, until_s]
    (THETA_HAT_SMOOTHNESS_MEASURE), as an 18-vector, or None."""
    t, theta = _theta_hat_log(result)
    if t.size < 2:
        return None
    _, excess = theta_hat_variation(t, theta, t <= until_s + 1e-9)
    return excess


def _steady_smoothness(metrics):
    block = metrics.get("theta_hat_smoothness", {}).get("excess_variation_per_s")
    if block is None:
        return None
    return np.concatenate([block[key] for _, key, _ in BLOCKS])


def _block_sums(values18):
    values = np.asarray(values18, dtype=float).reshape(3, -1)
    return values.sum(axis=1)


def _tracking_section(chapter, results):
    spec = CHAPTERS[chapter]
    adaptive = results["adaptive"].metrics
    none = results["no_compensation"].metrics
    ours_with, ours_without = _errors_row(adaptive), _errors_row(none)
    thesis_with = THESIS_FRICTION_TRACKING[spec["with_table"]]
    thesis_without = THESIS_FRICTION_TRACKING[spec["without_table"]]
    window = adaptive.get("error_window_s", [None, None])
    lines = [f"## Tables {spec['with_table']} and {spec['without_table']}: max "
             "tracking errors with and without compensation", "",
             f"Max |e| per axis over t ∈ [{window[0]}, {window[1]}] s (the end "
             "of the run), from the true pose.", "",
             "| row | " + " | ".join(AXES) + " | status |",
             "|---|" + "---|" * (len(AXES) + 1),
             f"| with compensation, thesis (Table {spec['with_table']}) | "
             f"{_fmt(thesis_with)} | |",
             f"| with compensation, sim | {_fmt(ours_with, 3)} | "
             f"{adaptive['status']} |",
             f"| without, thesis (Table {spec['without_table']}) | "
             f"{_fmt(thesis_without)} | |",
             f"| without, sim | {_fmt(ours_without, 3)} | {none['status']} |"]
    thesis_lo, thesis_hi, thesis_ratios = _ratio_range(thesis_with, thesis_without)
    lo, hi, ratios = _ratio_range(ours_with, ours_without)
    claim_lo, claim_hi = spec["claim"]
    finite = np.isfinite(ratios)
    confirmed = bool(np.all(finite) and np.all(ratios > 1.0))
    in_range = int(np.sum(finite & (ratios >= claim_lo) & (ratios <= claim_hi)))
    lines += ["", f"Claim ({spec['section']}): with compensation the max errors "
              f"are {claim_lo:g}–{claim_hi:g}× smaller (the thesis' own tables: "
              f"{thesis_lo:.2f}–{thesis_hi:.2f}×). Simulation: "
              f"{lo:.2f}–{hi:.2f}× (per axis: "
              f"{', '.join(f'{r:.2f}' for r in ratios)}) → {_verdict(confirmed)} "
              f"(compensation smaller on {int(np.sum(ratios > 1.0))}/6 axes; "
              f"ratio inside {claim_lo:g}–{claim_hi:g}× on {in_range}/6 axes).",
              ""]
    summary = {"thesis_with": thesis_with, "thesis_without": thesis_without,
               "simulation_with": ours_with, "simulation_without": ours_without,
               "ratio_thesis": thesis_ratios.tolist(),
               "ratio_simulation": ratios.tolist(), "claim_range": [claim_lo,
                                                                    claim_hi],
               "axes_inside_claim_range": in_range, "confirmed": confirmed}
    return lines, summary


def _identification_section(chapter, results):
    spec = CHAPTERS[chapter]
    metrics = results["adaptive"].metrics
    true = metrics["friction_theta_true"]
    theta_hat = metrics.get("friction_theta_hat")
    table = spec["identified"]
    thesis = THESIS_IDENTIFIED[table]
    lines = [f"## Table {table}: identified friction coefficients per joint", ""]
    if theta_hat is None:
        return lines + [f"No θ̂ ({metrics['status']}).", ""], {}
    lines += [f"θ̂ at t = {theta_hat['time_s']:.1f} s. The simulated robot's "
              "friction is the preset \"thesis\" (Table 5.2, τ_dec = 1): the "
              "TRUE coefficients, which the hardware never knew.", ""]
    rows = []
    for block, key, label in BLOCKS:
        rows += [(f"{label} thesis (Table {table})", thesis[block], 2),
                 (f"{label} θ̂ sim", theta_hat[key], 2),
                 (f"{label} true", true[key], 2)]
    lines += _joint_table(["coefficient", *JOINTS], rows)
    # At the task's speeds exp(-τ_dec q̇²) ≈ 1: only τ_cou + τ_sti is
    # identifiable (friction_adaptation module doc).
    dry_hat = np.add(theta_hat["coulomb_Nm"], theta_hat["static_Nm"])
    dry_true = np.add(true["coulomb_Nm"], true["static_Nm"])
    dry_thesis = np.add(thesis["coulomb"], thesis["static"])
    lines += ["", "At the task's joint speeds (|q̇| ≤ 0.22 rad/s, exp(−τ_dec q̇²) "
              "> 0.95; see the speeds below) the Coulomb and Stribeck columns of "
              "W_j are nearly collinear, so only their sum is identifiable:", ""]
    lines += _joint_table(["τ_cou + τ_sti [N m]", *JOINTS], [
        (f"thesis (Table {table})", dry_thesis, 2), ("θ̂ sim", dry_hat, 2),
        ("true", dry_true, 2)])
    if chapter == "ch6":
        lines += ["", "Ch. 6 adapts no stiction column (Remark 11): θ̂_sti stays "
                  "at θ̂(0) = 0 although Table 6.3 lists values."]
    summary = {"thesis": thesis, "theta_hat": theta_hat, "theta_true": true,
               "dry_sum_theta_hat": dry_hat.tolist(),
               "dry_sum_true": dry_true.tolist(),
               "dry_sum_thesis": dry_thesis.tolist()}
    return lines + [""], summary


def _unmeasurable_section(chapter, results):
    metrics = results["adaptive"].metrics
    if "friction_theta_hat" not in metrics:
        return [], {}
    true = metrics["friction_theta_true"]
    theta_hat = metrics["friction_theta_hat"]
    lines = ["## What the thesis could not measure", "",
             "θ̂ − θ_true relative to θ_true, the true joint speeds (a joint "
             "that hardly moves cannot be identified), the friction-torque "
             "estimate against the true friction torque of the simulated joints "
             "(RMS over the error window), and the roughness of θ̂(t) "
             f"({THETA_HAT_SMOOTHNESS_MEASURE}).", ""]
    rows = []
    for _, key, label in BLOCKS:
        relative = ((np.asarray(theta_hat[key]) - np.asarray(true[key]))
                    / np.asarray(true[key]))
        rows.append((f"{label}: (θ̂ − θ) / θ [%]", 100.0 * relative, 1))
    t, x = results["adaptive"].logs["cheat.state"]
    moving = t >= min(QUICK_WINDOW_START_S, t[-1] / 2) if t.size else t
    if np.any(moving):
        speed = np.abs(x[6:, moving])
        rows += [("max of abs(q̇) [rad/s] (true, after the ramp)",
                  speed.max(axis=1), 3),
                 ("RMS q̇ [rad/s]", np.sqrt(np.mean(speed**2, axis=1)), 3)]
    rms_error = metrics.get("friction_estimate_rms_error_Nm")
    rms_true = metrics.get("friction_torque_rms_Nm")
    if rms_error is not None and rms_true is not None:
        rows += [("RMS τ̂_f − τ_f [N m]", rms_error, 3),
                 ("RMS τ_f [N m]", rms_true, 3),
                 ("RMS error / RMS τ_f [%]",
                  100.0 * np.asarray(rms_error) / np.asarray(rms_true), 1)]
    initial = initial_smoothness(results["adaptive"])
    steady = _steady_smoothness(metrics)
    for name, values in ((f"[0, {INITIAL_WINDOW_S:g}] s", initial),
                         ("error window", steady)):
        if values is None:
            continue
        for (_, _, label), row in zip(BLOCKS, np.reshape(values, (3, -1)),
                                      strict=True):
            rows.append((f"θ̂ roughness {name}, {label} per s", row, 3))
    lines += _joint_table(["figure", *JOINTS], rows)
    summary = {"friction_estimate_rms_error_Nm": rms_error,
               "friction_torque_rms_Nm": rms_true,
               "theta_hat_excess_variation_initial_per_s":
                   None if initial is None else initial.tolist(),
               "theta_hat_excess_variation_steady_per_s":
                   None if steady is None else steady.tolist()}
    return lines + [""], summary


def _chapter_report(chapter, results, quick):
    spec = CHAPTERS[chapter]
    lines = [f"# {spec['title']}{' (quick runs)' if quick else ''}", ""]
    if quick:
        lines += [f"Quick runs ({QUICK_DURATION_S:g} s, errors over t ≥ "
                  f"{QUICK_WINDOW_START_S:g} s): not for comparison with the "
                  "thesis.", ""]
    summary = {"quick": quick, "runs": {
        label: {"scenario": r.metrics["scenario"], "status": r.metrics["status"],
                "message": r.metrics["message"],
                "wall_time_s": r.metrics["wall_time_s"]}
        for label, r in results.items()}}
    for name, section in (("tracking", _tracking_section),
                          ("identification", _identification_section),
                          ("unmeasured", _unmeasurable_section)):
        section_lines, section_summary = section(chapter, results)
        lines += section_lines
        summary[name] = section_summary
    return lines, summary


def _chapter_specs(chapter, quick):
    spec = CHAPTERS[chapter]
    overrides = _overrides(quick)
    return [RunSpec("adaptive", spec["adaptive"], overrides),
            RunSpec("no_compensation", spec["none"], overrides)]


def _run_chapter(chapter, out_dir, *, quick, progress):
    results = run_specs(_chapter_specs(chapter, quick), out_dir, quick=quick,
                        progress=progress)
    lines, summary = _chapter_report(chapter, results, quick)
    return results, lines, summary


def friction_ch5(out_dir, *, quick=False, progress=None):
    """Tables 5.1-5.3: ch5_adaptive vs ch5_no_compensation; the claim "2-5x
    smaller with compensation"; θ̂ against Table 5.2 and the truth."""
    _, lines, summary = _run_chapter("ch5", out_dir, quick=quick,
                                     progress=progress)
    _write_report(out_dir, lines, summary)
    return summary


def friction_ch6(out_dir, *, quick=False, progress=None):
    """Tables 6.1-6.3: ch6_adaptive vs ch6_no_compensation; the claim "3-5x
    smaller with compensation"; θ̂ against Table 6.3 and the truth."""
    _, lines, summary = _run_chapter("ch6", out_dir, quick=quick,
                                     progress=progress)
    _write_report(out_dir, lines, summary)
    return summary


def _beats(better, worse):
    better, worse = np.asarray(better), np.asarray(worse)
    return int(np.sum(better < worse))


def friction_ch7(out_dir, *, quick=False, progress=None):
    """Tables 7.1-7.3 (ch7_adaptive vs ch7_no_compensation, "1.3-4.7x"), and
    the cross-chapter claims, with ch5_adaptive, ch6_adaptive and a control
    run ch7_adaptive at K_ad = 500 (ch. 5's gain):

    * "ch. 5 and ch. 7 beat ch. 6" (Secs. 6.5, 7.6): confirmed for a chapter
      when its max errors are smaller than ch. 6's on at least 4 of 6 axes;
    * "ch. 7 adapts more smoothly than ch. 5" (Sec. 7.6, Figs. 5.1 vs 7.1):
      the excess total variation per second of θ̂ over the first
      INITIAL_WINDOW_S, summed over the joints, smaller for ch. 7 in each
      block (viscous, Coulomb, static). The thesis' ch. 7 also has a 5x
      smaller K_ad; the control run separates the gain from the law.
    """
    overrides = _overrides(quick)
    specs = _chapter_specs("ch7", quick) + [
        RunSpec("ch5_adaptive", "ch5_adaptive", overrides),
        RunSpec("ch6_adaptive", "ch6_adaptive", overrides),
        RunSpec("ch7_adaptive_K_ad_500", "ch7_adaptive",
                overrides + ["controller.friction.K_ad=[500]"])]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines, summary = _chapter_report(
        "ch7", {k: results[k] for k in ("adaptive", "no_compensation")}, quick)
    summary["runs"].update({
        label: {"scenario": results[label].metrics["scenario"],
                "status": results[label].metrics["status"],
                "message": results[label].metrics["message"],
                "overrides": spec.overrides,
                "wall_time_s": results[label].metrics["wall_time_s"]}
        for label, spec in ((s.label, s) for s in specs[2:])})

    # Ch. 5 and ch. 7 beat ch. 6.
    rows = {"ch5": _errors_row(results["ch5_adaptive"].metrics),
            "ch6": _errors_row(results["ch6_adaptive"].metrics),
            "ch7": _errors_row(results["adaptive"].metrics)}
    thesis_rows = {"ch5": THESIS_FRICTION_TRACKING["5.1"],
                   "ch6": THESIS_FRICTION_TRACKING["6.2"],
                   "ch7": THESIS_FRICTION_TRACKING["7.1"]}
    lines += ["## Ch. 5 and ch. 7 against ch. 6 (Secs. 6.5, 7.6)", "",
              "Max |e| with compensation at the end of each run (ch5_adaptive, "
              "ch6_adaptive, ch7_adaptive).", "",
              "| row | " + " | ".join(AXES) + " |", "|---|" + "---|" * len(AXES)]
    for chapter in ("ch5", "ch6", "ch7"):
        lines.append(f"| {chapter} thesis | {_fmt(thesis_rows[chapter])} |")
        lines.append(f"| {chapter} sim | {_fmt(rows[chapter], 3)} |")
    control = _errors_row(results["ch7_adaptive_K_ad_500"].metrics)
    lines += [f"| ch7 sim, K_ad = 500 (control run) | {_fmt(control, 3)} |", ""]
    summary["with_compensation_simulation"] = dict(rows, ch7_K_ad_500=control)
    beats = {}
    for chapter in ("ch5", "ch7"):
        ours = _beats(rows[chapter], rows["ch6"])
        thesis = _beats(thesis_rows[chapter], thesis_rows["ch6"])
        confirmed = ours >= 4
        beats[chapter] = {"axes_smaller_sim": ours, "axes_smaller_thesis": thesis,
                          "confirmed": confirmed}
        lines.append(f"Claim '{chapter} beats ch6' (smaller on ≥ 4/6 axes): "
                     f"simulation {ours}/6, thesis' own tables {thesis}/6 → "
                     f"{_verdict(confirmed)}.")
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
        steady = _steady_smoothness(results[label].metrics)
        smooth[name] = {
            "initial": None if initial is None else _block_sums(initial).tolist(),
            "steady": None if steady is None else _block_sums(steady).tolist()}
        for window_name, values in (("initial", initial), ("steady", steady)):
            if values is not None:
                lines.append(f"| {name} | {K_ad} | {window_name} | "
                             f"{_fmt(_block_sums(values), 3)} |")
    lines.append("")
    smoother = {}
    for other in ("ch7_adaptive", "ch7_adaptive_K_ad_500"):
        a, b = smooth[other]["initial"], smooth["ch5_adaptive"]["initial"]
        smoother[other] = bool(a is not None and b is not None
                               and np.all(np.asarray(a) < np.asarray(b)))
    lines += [f"Claim 'ch. 7 adapts more smoothly than ch. 5' (initial window, "
              f"every block smaller): {_verdict(smoother['ch7_adaptive'])} with "
              "the thesis' gains (K_ad 100 vs 500); at the same K_ad = 500: "
              f"{'smoother' if smoother['ch7_adaptive_K_ad_500'] else 'not smoother'}"
              " (the control run: what the desired velocity in the viscous column "
              "does by itself)."]
    summary["smoothness"] = {"measure": THETA_HAT_SMOOTHNESS_MEASURE,
                             "initial_window_s": [0.0, INITIAL_WINDOW_S],
                             "block_sums": smooth,
                             "ch7_smoother_than_ch5": smoother["ch7_adaptive"],
                             "ch7_K_ad_500_smoother_than_ch5":
                                 smoother["ch7_adaptive_K_ad_500"]}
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
        lines += _joint_table(["K_ad = 500", *JOINTS], table_rows)
    summary["identical_twins_note"] = (
        "ch5_no_compensation and ch7_no_compensation are the same simulation "
        "(same gains, trajectory and truth; the disabled adapter gives f_hat = 0)")
    lines += ["", "Note: ch5_no_compensation and ch7_no_compensation are the same "
              "simulation here (same gains (5.55) = (7.45), trajectory and truth; "
              "the disabled adapter gives f̂ = 0); the thesis' Tables 5.3 and 7.3 "
              "are two hardware runs."]
    _write_report(out_dir, lines, summary)
    return summary


FRICTION_EXPERIMENTS = {
    "friction_ch5": friction_ch5,
    "friction_ch6": friction_ch6,
    "friction_ch7": friction_ch7,
}
