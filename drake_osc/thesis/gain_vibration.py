"""Thesis §3.5.2: the gains claim, the backward-difference controller with the
observer-controller's gains (3.62) vibrates.

    drake-osc experiment gain_vibration [--quick] [--out DIR]

Runs OC with its gains (3.62), BD with its own (3.63) and BD with (3.62), and
measures the vibration (RMS of the applied joint torque above 50 Hz) per
joint. Claim checked: BD at (3.62) vibrates (or diverges) where OC does not.
"""

import numpy as np

from drake_osc.thesis.presets import OC_K_ND, OC_K_S
from drake_osc.thesis.report import csv, fmt, write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, after, run_specs
from drake_osc.math import signals as analysis

VIBRATION_BAND_HZ = 50.0
VIBRATION_FACTOR = 3.0  # "vibrates": this many times the reference's RMS
MAJORITY_JOINTS = 4  # of 6


def run(out_dir, *, quick=False, progress=None):
    """The gain claim of §3.5.2: BD with the observer's gains (3.62) vibrates.

    Runs OC with (3.62), BD with (3.63) and BD with (3.62); vibration is the RMS
    of the applied joint torque above 50 Hz after the start-up transient
    (N m, per joint). Claim confirmed when BD at (3.62) has at least 3× OC's
    vibration on the majority of joints (or diverges) while OC's is small:
    below 3× the vibration of BD with its own gains (3.63), which the thesis
    ran without vibrating, on the majority of joints (vibration_verdict).
    """
    duration, start = (6.0, 3.0) if quick else (20.0, 10.0)
    base = FAST_PATH + [f"duration_s={duration}",
                        f"metrics.error_window_s=[{start}, -1]"]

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
        mask = after(t, start)
        status = result.metrics["status"]
        if status == "ok" and np.sum(mask) > 100:
            vibration[spec.label] = analysis.high_frequency_rms(
                u[:, mask], t[1] - t[0], VIBRATION_BAND_HZ)
            errors = result.metrics["max_abs_position_error_mm"]
        else:
            vibration[spec.label] = np.full(6, np.inf)
            errors = [np.nan] * 3
        lines.append(f"| {spec.label} | {status} | {fmt(vibration[spec.label], 3)}"
                     f" | {csv(errors, 3)} |")
    statuses = {spec.label: results[spec.label].metrics["status"] for spec in specs}
    verdict = vibration_verdict(vibration, statuses)

    def ratios_text(values):
        return ", ".join("diverged" if not np.isfinite(r) else f"{r:.1f}"
                         for r in values)
    lines += ["", f"BD(3.62) / OC(3.62) vibration per joint: "
              f"{ratios_text(verdict['ratio_bd_to_oc'])} (vibrates: ≥ {VIBRATION_FACTOR:g}× "
              f"on ≥ {MAJORITY_JOINTS} joints, or diverges: "
              f"**{'yes' if verdict['bd_vibrates'] else 'no'}**); OC(3.62) / BD(3.63) "
              f"per joint: {ratios_text(verdict['ratio_oc_to_bd_own_gains'])} (OC's is "
              f"small: < {VIBRATION_FACTOR:g}× BD's with its own gains on ≥ "
              f"{MAJORITY_JOINTS} joints: **{'yes' if verdict['oc_small'] else 'no'}**)"
              f" → claim **{'confirmed' if verdict['confirmed'] else 'not confirmed'}**"
              + (f" ({verdict['reason']})" if verdict["reason"] else "") + "."]
    summary = {"quick": quick, "vibration_Nm": {k: v.tolist() for k, v in
                                                vibration.items()},
               "ratio_bd_to_oc": verdict["ratio_bd_to_oc"],
               # the two halves of the claim (nested: not claims of their own)
               "criteria": {key: verdict[key] for key in (
                   "bd_vibrates", "oc_small", "ratio_oc_to_bd_own_gains", "reason")},
               "confirmed": verdict["confirmed"]}
    write_results(out_dir, lines, summary)
    return summary


def vibration_verdict(vibration, statuses):
    """The §3.5.2 claim from the runs' vibration ({label: per-joint RMS
    above VIBRATION_BAND_HZ [N m], inf for a run that diverged}) and statuses
    ({label: status}, a label absent = a missing run), labels OC_3.62,
    BD_3.63 and BD_3.62:

    bd_vibrates: BD_3.62 diverged ("unstable"), or its vibration is >= 3x
      OC_3.62's on >= 4 joints;
    oc_small: OC_3.62's vibration is < 3x BD_3.63's on >= 4 joints (both
      measured);
    confirmed: both, with OC_3.62 and BD_3.63 "ok". A run missing or failed
      otherwise ("error") leaves the claim not confirmed, with the reason.
    """
    def row(label):
        values = vibration.get(label)
        return np.full(6, np.nan) if values is None else np.asarray(values, float)

    oc, own, bd = row("OC_3.62"), row("BD_3.63"), row("BD_3.62")
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio_bd = bd / np.maximum(oc, 1e-12)
        ratio_oc = oc / np.maximum(own, 1e-12)
    reason = ""
    for label in ("OC_3.62", "BD_3.63", "BD_3.62"):
        status = statuses.get(label)
        if status != "ok" and not (label == "BD_3.62" and status == "unstable"):
            reason = f"{label} {status or 'missing'}"
            break
    bd_vibrates = statuses.get("BD_3.62") == "unstable" or bool(
        np.sum(np.isfinite(oc) & (ratio_bd >= VIBRATION_FACTOR)) >= MAJORITY_JOINTS)
    oc_small = bool(np.sum(np.isfinite(ratio_oc) & (ratio_oc < VIBRATION_FACTOR))
                    >= MAJORITY_JOINTS)
    return {"ratio_bd_to_oc": ratio_bd.tolist(),
            "ratio_oc_to_bd_own_gains": ratio_oc.tolist(),
            "bd_vibrates": bd_vibrates, "oc_small": oc_small,
            "confirmed": bool(not reason and bd_vibrates and oc_small),
            "reason": reason}
