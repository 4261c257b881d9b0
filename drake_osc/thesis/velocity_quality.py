"""Thesis Figs. 3.5–3.8 and 4.3–4.8: the quality of the velocity estimates,
observed vs backward-difference (filtered).

    drake-osc experiment velocity_quality [--quick] [--out DIR]

Runs the observer-controller (ch3_oc) and the robust one (ch4_roc) on the
circle at 0.1, 0.5 and 1 Hz with a backward-difference velocity computed
beside the loop from the same encoder samples, and measures both estimates
against the simulation's TRUE velocity (which the thesis could not): RMS
error, ripple above 20 Hz and lag per joint, and the pseudo-velocity error
(3.65). Claims checked: the observed velocity is less noisy than the filtered
one (Remark 5) and has no delay (Remark 6).
"""

import numpy as np

from drake_osc.thesis.report import fmt, joint_table, write_results
from drake_osc.thesis.runs import RunSpec, after, run_specs
from drake_osc.thesis.verdicts import (CONFIRMED, LATE_MS, NOT_LATE_MS,
                                            delay_claim)
from drake_osc.math import signals as analysis

VELOCITY_FREQUENCIES_HZ = (0.1, 0.5, 1.0)
NOISE_BAND_HZ = 20.0  # above the circle's harmonics: "ripple"
MIN_LAG_AMPLITUDE = 0.005  # rad/s at f0; a joint that hardly moves has no lag


def run(out_dir, *, quick=False, progress=None):
    """Figs. 3.5–3.8 and 4.3–4.8: observed vs backward-difference velocities.

    The observer-controller (ch. 3, RK4; ch. 4, Euler) tracks the circle at
    f = 0.1, 0.5, 1.0 Hz while a BackwardDifferenceVelocity computes the
    filtered velocity from the same encoder samples, outside the loop, as the
    thesis did. Per joint, against the TRUE velocity (what the thesis could not
    measure): RMS error, lag, and the RMS of the error above 20 Hz (ripple);
    in operational space, the pseudo-velocity error (3.65) ė = ẋ_d − x̂̇.
    The lag is that of the component at the task frequency (from its phase,
    over whole periods), "–" for a joint moving less than 5 mrad/s at f0.
    Claims: the observed velocity is smoother (less ripple) than the filtered
    one, and has no delay (Remarks 5, 6).
    """
    duration, start = (8.0, 5.0) if quick else (25.0, 10.0)
    specs = [RunSpec(f"{chapter}_f{f:g}", scenario, [
                 f"duration_s={duration}", f"metrics.error_window_s=[{start}, -1]",
                 f"trajectory.frequency_hz={f}",
                 "controller.monitor_backward_difference=true"])
             for chapter, scenario in (("ch3", "ch3_oc"), ("ch4", "ch4_roc"))
             for f in VELOCITY_FREQUENCIES_HZ]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines = [f"# Quality of the velocity estimates{' (quick runs)' if quick else ''}",
             "", "Figs. 3.5–3.8, 4.3–4.8. Errors against the simulation's true "
             f"joint velocity over t ≥ {start} s; ripple = RMS of the error above "
             f"{NOISE_BAND_HZ:g} Hz; lag > 0 means the estimate is late (a "
             "lead is no delay), judged only on joints whose error at the task "
             f"frequency is below {100 * analysis.LAG_MAX_RELATIVE_ERROR:g} % "
             "of their motion there (both amplitudes below). Baseline: the "
             "station applies each command one control period "
             f"({1e3 * results[specs[0].label].loop.parts.scenario.station.command_delay_s:g}"
             " ms) after its sample, so an observer that integrates its own "
             "tick's command leads an exact model's motion by that period. "
             "The filtered velocity is computed beside the loop from the same "
             "encoder samples (it does not drive the robot here).", ""]
    summary = {"quick": quick, "runs": {}}
    all_smoother, all_no_lag = True, True
    for spec in specs:
        result = results[spec.label]
        logs = result.logs
        t, x = logs["cheat.state"]
        qd_true = x[6:]
        dt = t[1] - t[0]
        mask = after(t, start)
        if result.metrics["status"] != "ok" or np.sum(mask) < 100:
            lines += [f"## {spec.label}: {result.metrics['status']} "
                      f"({result.metrics['message']})", ""]
            summary["runs"][spec.label] = {"status": result.metrics["status"]}
            all_smoother = all_no_lag = False
            continue
        observed = logs["observer.qdot_hat"][1][:, mask]
        filtered = logs["bd_monitor.qdot_filtered"][1][:, mask]
        truth = qd_true[:, mask]
        frequency = float(spec.overrides[2].split("=")[1])
        periods = int((t[mask][-1] - t[mask][0]) * frequency)
        whole = mask & (t < t[mask][0] + periods / frequency)  # whole periods
        figures = {}
        for name, estimate in (("observed", observed), ("filtered", filtered)):
            lag = analysis.judged_lag(
                estimate[:, whole[mask]], truth[:, whole[mask]], dt, frequency,
                min_amplitude=MIN_LAG_AMPLITUDE)
            figures[name] = {
                "rms_error_rad_s": analysis.rms_error(estimate, truth).tolist(),
                "ripple_rad_s": analysis.high_frequency_rms(
                    estimate - truth, dt, NOISE_BAND_HZ).tolist(),
                "lag_ms": (1e3 * lag.lag_s).tolist(),
                "f0_truth_amplitude_rad_s": lag.truth_amplitude.tolist(),
                "f0_error_amplitude_rad_s": lag.error_amplitude.tolist(),
            }
        xd_dot = np.array([result.loop.parts.trajectory.pose_and_derivatives(tk)[2]
                           for tk in t[mask]]).T
        for name, key in (("observed", "observer.xdot_hat"),
                          ("filtered", "bd_monitor.xdot_hat")):
            pseudo = xd_dot - logs[key][1][:, mask]  # (3.65)
            figures[name]["pseudo_velocity_error_rms"] = \
                analysis.rms_error(pseudo, 0.0).tolist()
            figures[name]["pseudo_velocity_ripple"] = analysis.high_frequency_rms(
                pseudo, dt, NOISE_BAND_HZ).tolist()
        smoother, no_lag = velocity_verdicts(figures)
        all_smoother &= smoother
        all_no_lag &= no_lag
        summary["runs"][spec.label] = dict(figures, smoother=smoother,
                                           no_lag=no_lag)
        header = ["joint velocity", "J1", "J2", "J3", "J4", "J5", "J6"]
        rows = []
        for name in ("observed", "filtered"):
            f = figures[name]
            rows += [(f"{name}: RMS error [mrad/s]",
                      1e3 * np.array(f["rms_error_rad_s"]), 2),
                     (f"{name}: ripple > {NOISE_BAND_HZ:g} Hz [mrad/s]",
                      1e3 * np.array(f["ripple_rad_s"]), 2),
                     (f"{name}: lag [ms] (judged joints)", f["lag_ms"], 2),
                     (f"{name}: error at f0 [mrad/s]",
                      1e3 * np.array(f["f0_error_amplitude_rad_s"]), 2)]
            if name == "observed":
                rows.insert(0, ("truth at f0 [mrad/s]", 1e3 * np.array(
                    f["f0_truth_amplitude_rad_s"]), 2))
        lines += [f"## {spec.label} ({spec.scenario}, f = "
                  f"{spec.overrides[2].split('=')[1]} Hz)", ""]
        lines += joint_table(header, rows)
        lines += ["", "| pseudo-velocity error (3.65) | v_x | v_y | v_z | ω_x | "
                  "ω_y | ω_z |", "|---|---|---|---|---|---|---|"]
        for name in ("observed", "filtered"):
            f = figures[name]
            lines.append(f"| {name}: RMS [mm/s, mrad/s] | "
                         f"{fmt(1e3 * np.array(f['pseudo_velocity_error_rms']))} |")
            lines.append(f"| {name}: ripple [mm/s, mrad/s] | "
                         f"{fmt(1e3 * np.array(f['pseudo_velocity_ripple']))} |")
        lines += ["", f"Observed smoother than filtered on every joint: "
                  f"**{'yes' if smoother else 'no'}**; observed not late "
                  f"(< {NOT_LATE_MS:g} ms) and filtered late (> {LATE_MS:g} ms) "
                  f"on every judged joint: **{'yes' if no_lag else 'no'}**.", ""]
    lines += [f"Claim 'observed velocity less noisy than filtered' (Remark 5): "
              f"**{'confirmed' if all_smoother else 'not confirmed'}** in all runs.",
              f"Claim 'no delay in the observed velocity' (Remark 6): "
              f"**{'confirmed' if all_no_lag else 'not confirmed'}** in all runs."]
    summary["smoother_confirmed"] = all_smoother
    summary["no_lag_confirmed"] = all_no_lag
    write_results(out_dir, lines, summary)
    return summary




def velocity_verdicts(figures):
    """(smoother, no_lag) of one run from its figures ({"observed": ...,
    "filtered": ...}, each with per-joint "ripple_rad_s" and "lag_ms"):

    smoother: the observed ripple below the filtered one on every joint
      (Remark 5); a missing value (None, NaN) fails it;
    no_lag: verdicts.delay_claim confirmed: on every judged joint (both
      lags finite: judged_lag; at least one) the observed velocity is not
      late (< NOT_LATE_MS) and the filtered one is (> LATE_MS) (Remark 6).
      A negative "lag" is a lead: the f0 component of an estimate biased by
      the model error (e.g. the friction the ch. 3/4 model lacks) is early,
      not late.
    """
    def values(name, key):
        return np.array([np.nan if v is None else v
                         for v in figures[name][key]], dtype=float)

    observed_ripple = values("observed", "ripple_rad_s")
    filtered_ripple = values("filtered", "ripple_rad_s")
    smoother = bool(observed_ripple.size and np.all(np.isfinite(observed_ripple))
                    and np.all(observed_ripple < filtered_ripple))
    no_lag = delay_claim(values("observed", "lag_ms"),
                         values("filtered", "lag_ms")).level == CONFIRMED
    return smoother, no_lag
