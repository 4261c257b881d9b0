"""What the friction experiments of chapters 5-7 share (friction_ch5,
friction_ch6, friction_ch7).

Each chapter runs its adaptive scenario and its "no compensation" twin (same
wiring, the adapter disabled) and reports:

* Tables 5.1/5.3, 6.2/6.1, 7.1/7.3: max |e| per axis with and without
  compensation at the end of the run (each scenario's error window, the last
  10 s = two circles), thesis vs simulation, and the claim "compensation makes
  the max errors 2-5x (ch. 5), 3-5x (ch. 6), 1.3-4.7x (ch. 7) smaller"
  (thesis.presets.THESIS_FRICTION_TRACKING, THESIS_COMPENSATION_RATIO);
* Tables 5.2, 6.3, 7.2: the identified coefficients per joint, thesis
  (thesis.presets.THESIS_IDENTIFIED) vs θ̂ vs the TRUE coefficients of the
  simulated robot (whose friction is the "thesis" preset, i.e. Table 5.2
  itself);
* what the hardware could not measure: θ̂ against the truth, the RMS of
  τ̂_f − τ_f per joint against the RMS of τ_f, and the smoothness of θ̂(t)
  (runner.THETA_HAT_SMOOTHNESS_MEASURE).

`--quick` shortens every run to QUICK_DURATION_S (for CI); its numbers are
not the ones to compare.
"""

import numpy as np

from drake_osc.thesis.presets import (
    THESIS_COMPENSATION_RATIO,
    THESIS_FRICTION_TRACKING,
    THESIS_IDENTIFIED,
)
from drake_osc.thesis.report import (
    AXES,
    fmt,
    joint_table,
    ratio_range,
    write_results,
)
from drake_osc.thesis.runs import (FAST_PATH, RunSpec, errors_row,
                                   quick_overrides, run_specs)
from drake_osc.thesis.verdicts import (
    Comparison,
    comparison_entry,
    comparison_outcome,
    outcome_text,
)
from drake_osc.run.runner import THETA_HAT_SMOOTHNESS_MEASURE, theta_hat_variation

QUICK_DURATION_S = 20.0
QUICK_WINDOW_START_S = 10.0
# Figs. 5.1/5.2 and 7.1/7.2 show the adaptation "when the robot just starts to
# move": the smoothness claim is measured over [0, INITIAL_WINDOW_S].
INITIAL_WINDOW_S = 20.0
JOINTS = ["J1", "J2", "J3", "J4", "J5", "J6"]
# The three blocks of θ̂ (and of the friction metrics): (THESIS_IDENTIFIED
# key, metrics key, label).
BLOCKS = (("viscous", "viscous_Nms_per_rad", "τ_vis [N m s/rad]"),
          ("coulomb", "coulomb_Nm", "τ_cou [N m]"),
          ("static", "static_Nm", "τ_sti [N m]"))

# Per chapter: its scenarios (adaptive, and the adapter disabled), the
# thesis' tables of thesis.presets it is compared with, its claim's range
# (thesis.presets.THESIS_COMPENSATION_RATIO) and section.
CHAPTERS = {
    "ch5": dict(title="Chapter 5: adaptive observer-controller, observed "
                      "velocity (5.53)",
                adaptive="ch5_adaptive", none="ch5_no_compensation",
                with_table="5.1", without_table="5.3", identified="5.2",
                claim=THESIS_COMPENSATION_RATIO["5.5.1"], section="Sec. 5.5.1"),
    "ch6": dict(title="Chapter 6: adaptive controller, filtered velocity (6.5), "
                      "(6.9)",
                adaptive="ch6_adaptive", none="ch6_no_compensation",
                with_table="6.2", without_table="6.1", identified="6.3",
                claim=THESIS_COMPENSATION_RATIO["6.4.2"], section="Sec. 6.4.2"),
    "ch7": dict(title="Chapter 7: adaptive observer-controller, observed and "
                      "desired velocity (7.43)",
                adaptive="ch7_adaptive", none="ch7_no_compensation",
                with_table="7.1", without_table="7.3", identified="7.2",
                claim=THESIS_COMPENSATION_RATIO["7.5.1"], section="Sec. 7.5.1"),
}


def run_overrides(quick):
    """The overrides of every run of the friction experiments: the fast path;
    quick runs last QUICK_DURATION_S, errors over t >= QUICK_WINDOW_START_S."""
    return FAST_PATH + quick_overrides(quick, QUICK_DURATION_S,
                                       QUICK_WINDOW_START_S)


def verdict(confirmed):
    """The bold verdict of a claim, as the reports write it."""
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


def steady_smoothness(metrics):
    """Excess total variation per second of θ̂ over the run's error window
    (the runner's theta_hat_smoothness metrics), as an 18-vector
    (BLOCKS order), or None."""
    block = metrics.get("theta_hat_smoothness", {}).get("excess_variation_per_s")
    if block is None:
        return None
    return np.concatenate([block[key] for _, key, _ in BLOCKS])


def block_sums(values18):
    """An 18-vector (BLOCKS order, six joints each) summed per block."""
    values = np.asarray(values18, dtype=float).reshape(3, -1)
    return values.sum(axis=1)


def tracking_comparison(chapter):
    """The chapter's claim "with compensation the max errors are lo-hi x
    smaller" as a verdicts.Comparison between its runs "adaptive" and
    "no_compensation" (the range: the thesis' stated one)."""
    spec = CHAPTERS[chapter]
    return Comparison(f"{chapter}_tracking", f"{spec['section']}: compensation "
                      f"makes the max errors {spec['claim'][0]:g}–"
                      f"{spec['claim'][1]:g}× smaller", "adaptive",
                      "no_compensation", tuple(spec["claim"]), spec["section"])


def tracking_section(chapter, results):
    """(lines, summary) of the tables with and without compensation and
    their claim (tracking_comparison, three levels) from results
    {"adaptive", "no_compensation"}, each with .metrics."""
    spec = CHAPTERS[chapter]
    adaptive = results["adaptive"].metrics
    none = results["no_compensation"].metrics
    ours_with, ours_without = errors_row(adaptive), errors_row(none)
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
             f"{fmt(thesis_with)} | |",
             f"| with compensation, sim | {fmt(ours_with, 3)} | "
             f"{adaptive['status']} |",
             f"| without, thesis (Table {spec['without_table']}) | "
             f"{fmt(thesis_without)} | |",
             f"| without, sim | {fmt(ours_without, 3)} | {none['status']} |"]
    thesis_lo, thesis_hi, thesis_ratios = ratio_range(thesis_with, thesis_without)
    claim = tracking_comparison(chapter)
    claim_lo, claim_hi = claim.range
    outcome = comparison_outcome(claim, {"adaptive": adaptive,
                                         "no_compensation": none})
    lines += ["", f"Claim ({spec['section']}): with compensation the max errors "
              f"are {claim_lo:g}–{claim_hi:g}× smaller (the thesis' own tables: "
              f"{thesis_lo:.2f}–{thesis_hi:.2f}×). Simulation: "
              f"{outcome_text(outcome, claim_lo, claim_hi)}.", ""]
    summary = {"thesis_with": thesis_with, "thesis_without": thesis_without,
               "simulation_with": ours_with, "simulation_without": ours_without,
               "ratio_thesis": thesis_ratios.tolist(),
               "ratio_simulation": outcome.ratios, "claim_range": [claim_lo,
                                                                   claim_hi],
               "axes_inside_claim_range": outcome.axes_inside,
               "verdict": outcome.level, "confirmed": outcome.confirmed,
               "claim": comparison_entry(claim, outcome)}
    return lines, summary


# Above this exp(−τ_dec q̇²) at the task's fastest joint speed, the Coulomb
# and Stribeck columns of W_j are called nearly collinear (a rule fixed here,
# not from the runs).
COLLINEAR_STRIBECK_FACTOR = 0.9


def _collinearity_sentence(result):
    """Whether the Coulomb and Stribeck columns are nearly collinear in this
    run, from its true joint speeds after the ramp and its τ_dec: exp(−τ_dec
    q̇²) at the fastest |q̇| against COLLINEAR_STRIBECK_FACTOR."""
    t, x = result.logs["cheat.state"]
    moving = t >= min(QUICK_WINDOW_START_S, t[-1] / 2) if t.size else t
    parts = getattr(result.loop, "parts", None)
    decay = (parts.scenario.controller.friction.decay if parts is not None
             else result.metrics["friction_theta_true"]["decay_s2_per_rad2"])
    if not np.any(moving):
        return "No joint speeds to judge the Stribeck column by (no log)."
    fastest = float(np.abs(x[6:, moving]).max())
    factor = float(np.exp(-decay * fastest ** 2))
    if factor > COLLINEAR_STRIBECK_FACTOR:
        return (f"At the task's joint speeds (|q̇| ≤ {fastest:.2f} rad/s after "
                f"the ramp, so exp(−τ_dec q̇²) ≥ {factor:.2f} with τ_dec "
                f"{decay:g}) the Coulomb and Stribeck columns of W_j are "
                "nearly collinear, so only their sum is identifiable:")
    return (f"The joints reach |q̇| = {fastest:.2f} rad/s after the ramp "
            f"(exp(−τ_dec q̇²) down to {factor:.2f} with τ_dec {decay:g}): the "
            "Coulomb and Stribeck columns of W_j are distinguishable there; "
            "their sum for comparison:")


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
    lines += joint_table(["coefficient", *JOINTS], rows)
    # At the task's speeds exp(-τ_dec q̇²) ≈ 1: only τ_cou + τ_sti is
    # identifiable (friction_adaptation module doc).
    dry_hat = np.add(theta_hat["coulomb_Nm"], theta_hat["static_Nm"])
    dry_true = np.add(true["coulomb_Nm"], true["static_Nm"])
    dry_thesis = np.add(thesis["coulomb"], thesis["static"])
    lines += ["", _collinearity_sentence(results["adaptive"]), ""]
    lines += joint_table(["τ_cou + τ_sti [N m]", *JOINTS], [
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
    steady = steady_smoothness(metrics)
    for name, values in ((f"[0, {INITIAL_WINDOW_S:g}] s", initial),
                         ("error window", steady)):
        if values is None:
            continue
        for (_, _, label), row in zip(BLOCKS, np.reshape(values, (3, -1)),
                                      strict=True):
            rows.append((f"θ̂ roughness {name}, {label} per s", row, 3))
    lines += joint_table(["figure", *JOINTS], rows)
    summary = {"friction_estimate_rms_error_Nm": rms_error,
               "friction_torque_rms_Nm": rms_true,
               "theta_hat_excess_variation_initial_per_s":
                   None if initial is None else initial.tolist(),
               "theta_hat_excess_variation_steady_per_s":
                   None if steady is None else steady.tolist()}
    return lines + [""], summary


def chapter_report(chapter, results, quick):
    """(lines, summary) of a chapter's report from its "adaptive" and
    "no_compensation" runs: the tracking tables and their claim, the
    identified coefficients, what the thesis could not measure."""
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
    for name, section in (("tracking", tracking_section),
                          ("identification", _identification_section),
                          ("unmeasured", _unmeasurable_section)):
        section_lines, section_summary = section(chapter, results)
        lines += section_lines
        summary[name] = section_summary
    summary["claims"] = [summary["tracking"]["claim"]]
    return lines, summary


def chapter_specs(chapter, quick):
    """The RunSpecs "adaptive" and "no_compensation" of a chapter."""
    spec = CHAPTERS[chapter]
    overrides = run_overrides(quick)
    return [RunSpec("adaptive", spec["adaptive"], overrides),
            RunSpec("no_compensation", spec["none"], overrides)]


def run_chapter(chapter, out_dir, *, quick, progress):
    """Runs a chapter's two scenarios and writes its report; returns the
    summary (friction_ch5, friction_ch6)."""
    results = run_specs(chapter_specs(chapter, quick), out_dir, quick=quick,
                        progress=progress)
    lines, summary = chapter_report(chapter, results, quick)
    write_results(out_dir, lines, summary)
    return summary
