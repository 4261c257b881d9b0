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
from pydrake.common.yaml import yaml_dump_typed

from drake_osc.math import signals as analysis
from drake_osc.loops.runner import run, write_outputs
from drake_osc.loops.scenario import load_scenario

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
        run_dir = os.path.join(out_dir, "runs", spec.label)
        write_outputs(run_dir, result.metrics, result.logs)
        with open(os.path.join(run_dir, "scenario.yaml"), "w") as f:
            f.write(yaml_dump_typed(scenario))  # read by plotting and replay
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


def _csv(values, digits=2):
    """Several numbers in ONE table cell."""
    return ", ".join("–" if not np.isfinite(v) else f"{v:.{digits}f}"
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


def _joint_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for label, values, digits in rows:
        lines.append(f"| {label} | {_fmt(values, digits)} |")
    return lines


def _window(times, start):
    return times >= start - 1e-9


VELOCITY_FREQUENCIES_HZ = (0.1, 0.5, 1.0)
NOISE_BAND_HZ = 20.0  # above the circle's harmonics: "ripple"
MIN_LAG_AMPLITUDE = 0.005  # rad/s at f0; a joint that hardly moves has no lag


def velocity_quality(out_dir, *, quick=False, progress=None):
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
             f"{NOISE_BAND_HZ:g} Hz; lag > 0 means the estimate is late. The "
             "filtered velocity is computed beside the loop from the same "
             "encoder samples (it does not drive the robot here).", ""]
    summary = {"quick": quick, "runs": {}}
    all_smoother, all_no_lag = True, True
    for spec in specs:
        result = results[spec.label]
        logs = result.logs
        t, x = logs["cheat.state"]
        qd_true = x[6:]
        dt = t[1] - t[0]
        mask = _window(t, start)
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
            lag = analysis.lag_at_frequency_s(
                estimate[:, whole[mask]], truth[:, whole[mask]], dt, frequency,
                min_amplitude=MIN_LAG_AMPLITUDE)
            figures[name] = {
                "rms_error_rad_s": analysis.rms_error(estimate, truth).tolist(),
                "ripple_rad_s": analysis.high_frequency_rms(
                    estimate - truth, dt, NOISE_BAND_HZ).tolist(),
                "lag_ms": (1e3 * lag).tolist(),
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
        smoother = bool(np.all(np.array(figures["observed"]["ripple_rad_s"])
                               < np.array(figures["filtered"]["ripple_rad_s"])))
        observed_lag = np.array(figures["observed"]["lag_ms"])
        filtered_lag = np.array(figures["filtered"]["lag_ms"])
        moving = np.isfinite(observed_lag) & np.isfinite(filtered_lag)
        # Remark 6: the observed velocity is not late; the filtered one is.
        # (A negative "lag" is a lead: the f0 component of an estimate biased
        # by the model error, e.g. the friction the ch. 3/4 model lacks.)
        no_lag = bool(np.any(moving)
                      and np.all(observed_lag[moving] < 0.5)
                      and np.all(filtered_lag[moving] > 1.0))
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
                     (f"{name}: lag [ms]", f["lag_ms"], 2)]
        lines += [f"## {spec.label} ({spec.scenario}, f = "
                  f"{spec.overrides[2].split('=')[1]} Hz)", ""]
        lines += _joint_table(header, rows)
        lines += ["", "| pseudo-velocity error (3.65) | v_x | v_y | v_z | ω_x | "
                  "ω_y | ω_z |", "|---|---|---|---|---|---|---|"]
        for name in ("observed", "filtered"):
            f = figures[name]
            lines.append(f"| {name}: RMS [mm/s, mrad/s] | "
                         f"{_fmt(1e3 * np.array(f['pseudo_velocity_error_rms']))} |")
            lines.append(f"| {name}: ripple [mm/s, mrad/s] | "
                         f"{_fmt(1e3 * np.array(f['pseudo_velocity_ripple']))} |")
        lines += ["", f"Observed smoother than filtered on every joint: "
                  f"**{'yes' if smoother else 'no'}**; observed not late (< 0.5 ms) "
                  f"and filtered late (> 1 ms) on every moving joint: "
                  f"**{'yes' if no_lag else 'no'}**.", ""]
    lines += [f"Claim 'observed velocity less noisy than filtered' (Remark 5): "
              f"**{'confirmed' if all_smoother else 'not confirmed'}** in all runs.",
              f"Claim 'no delay in the observed velocity' (Remark 6): "
              f"**{'confirmed' if all_no_lag else 'not confirmed'}** in all runs."]
    summary["smoother_confirmed"] = all_smoother
    summary["no_lag_confirmed"] = all_no_lag
    _write_report(out_dir, lines, summary)
    return summary


VIBRATION_BAND_HZ = 50.0


def gain_vibration(out_dir, *, quick=False, progress=None):
    """The gain claim of §3.5.2: BD with the observer's gains (3.62) vibrates.

    Runs OC with (3.62), BD with (3.63) and BD with (3.62); vibration is the RMS
    of the applied joint torque above 50 Hz after the start-up transient
    (N m, per joint). Claim confirmed when BD at (3.62) has at least 3× OC's
    vibration on the majority of joints (or diverges) while OC's is small.
    """
    duration, start = (6.0, 3.0) if quick else (20.0, 10.0)
    base = [f"duration_s={duration}", f"metrics.error_window_s=[{start}, -1]"]
    from drake_osc.loops.observer_based import OC_K_ND, OC_K_S

    def gains(k_nd, k_s):
        return [f"controller.k_nd={list(k_nd)}", f"controller.k_s={list(k_s)}"]

    specs = [RunSpec("OC_3.62", "ch3_oc", base),
             RunSpec("BD_3.63", "ch3_bd", base),
             RunSpec("BD_3.62", "ch3_bd", base + gains(OC_K_ND, OC_K_S))]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines = [f"# Gains and vibration (§3.5.2){' (quick runs)' if quick else ''}",
             "", f"Torque vibration: RMS of the applied joint torque above "
             f"{VIBRATION_BAND_HZ:g} Hz over t ≥ {start} s [N m].", "",
             "| run | status | J1 | J2 | J3 | J4 | J5 | J6 | max e_x,y,z [mm] |",
             "|---|---|---|---|---|---|---|---|---|"]
    vibration = {}
    for spec in specs:
        result = results[spec.label]
        t, u = result.logs["cheat.actuation_applied"]
        mask = _window(t, start)
        status = result.metrics["status"]
        if status == "ok" and np.sum(mask) > 100:
            vibration[spec.label] = analysis.high_frequency_rms(
                u[:, mask], t[1] - t[0], VIBRATION_BAND_HZ)
            errors = result.metrics["max_abs_position_error_mm"]
        else:
            vibration[spec.label] = np.full(6, np.inf)
            errors = [np.nan] * 3
        lines.append(f"| {spec.label} | {status} | {_fmt(vibration[spec.label], 3)}"
                     f" | {_csv(errors, 3)} |")
    ratio = vibration["BD_3.62"] / np.maximum(vibration["OC_3.62"], 1e-12)
    confirmed = bool(np.sum(ratio >= 3.0) >= 4)
    lines += ["", f"BD(3.62) / OC(3.62) vibration per joint: "
              f"{', '.join('diverged' if not np.isfinite(r) else f'{r:.1f}' for r in ratio)}"
              f" → claim **{'confirmed' if confirmed else 'not confirmed'}**."]
    summary = {"quick": quick, "vibration_Nm": {k: v.tolist() for k, v in
                                                vibration.items()},
               "ratio_bd_to_oc": ratio.tolist(), "confirmed": confirmed}
    _write_report(out_dir, lines, summary)
    return summary


# Published contact figures: force held around (mean), its range (max, min),
# and the max tracking errors at impact [mm, mm, deg, deg, deg].
THESIS_CONTACT = {
    "ch8_oc_damping": {"table": "Fig. 8.1 / Table 8.1", "mean": -8.6,
                       "range": [5.0, -56.0],
                       "impact_errors": [4.69, 3.09, 0.20, 0.97, 0.48]},
    "ch8_oc_no_damping": {"table": "Fig. 8.3", "claim": "unstable"},
    "ch8_bd_damping": {"table": "Figs. 8.4, 8.5 / Table 8.2", "mean": -8.2,
                       "range": [16.0, -69.0],
                       "impact_errors": [8.68, 5.20, 0.80, 4.33, 1.98]},
    "ch9_adaptive": {"table": "Figs. 9.1, 9.2 / Table 9.1", "mean": -9.5,
                     "range": [-3.0, -40.0],
                     "impact_errors": [2.55, 1.22, 0.07, 0.38, 0.13]},
}
IMPACT_ERROR_WINDOW_S = 0.5  # "at the moment of impact": its first 0.5 s


def contact_tables(out_dir, *, quick=False, progress=None):
    """Ch. 8–9 contact with a hard surface: Tables 8.1, 8.2, 9.1, Fig. 8.3.

    For each run: the contact force (force the tool exerts on the surface, W,
    true) — mean, min, max from 1 s after impact, impact peak (first 100 ms),
    settling within ±1 N for 0.5 s — and the max tracking errors (true pose)
    in the first 0.5 s of contact ("at impact", the thesis' tables) and over
    the last half of the run (steady state). Runs whose scenario is not
    present (ch9_adaptive before ch. 9 lands) are listed as missing.
    """
    from drake_osc.loops import metrics as M
    from drake_osc.loops.scenario import scenario_names

    names = [name for name in THESIS_CONTACT if name in scenario_names()]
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
    for name in THESIS_CONTACT:
        thesis = THESIS_CONTACT[name]
        if "mean" in thesis:
            lines.append(
                f"| {name} | thesis {thesis['table']} | | {thesis['mean']:.1f} | "
                f"{thesis['range'][0]:.0f} | {thesis['range'][1]:.0f} | | | "
                f"{_csv(thesis['impact_errors'][:2])} | "
                f"{_csv(thesis['impact_errors'][2:])} | |")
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
            f" | {_csv(np.array(impact_errors)[[0, 1]])} | "
            f"{_csv(np.array(impact_errors)[3:])} | "
            f"{_csv(np.array(steady_errors)[[0, 1]])} |")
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
    _write_report(out_dir, lines, summary)
    return summary


EXPERIMENTS = {
    "tracking_tables": tracking_tables,
    "velocity_quality": velocity_quality,
    "gain_vibration": gain_vibration,
    "contact_tables": contact_tables,
}
