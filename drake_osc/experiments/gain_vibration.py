"""Thesis §3.5.2: the gains claim, the backward-difference controller with the
observer-controller's gains (3.62) vibrates.

    drake-osc experiment gain_vibration [--quick] [--out DIR]

Runs OC with its gains (3.62), BD with its own (3.63) and BD with (3.62), and
measures the vibration (RMS of the applied joint torque above 50 Hz) per
joint. Claim checked: BD at (3.62) vibrates (or diverges) where OC does not.
"""

import numpy as np

from drake_osc.common.thesis import OC_K_ND, OC_K_S
from drake_osc.experiments.report import csv, fmt, write_results
from drake_osc.experiments.runs import RunSpec, after, run_specs
from drake_osc.math import signals as analysis

VIBRATION_BAND_HZ = 50.0


def run(out_dir, *, quick=False, progress=None):
    """The gain claim of §3.5.2: BD with the observer's gains (3.62) vibrates.

    Runs OC with (3.62), BD with (3.63) and BD with (3.62); vibration is the RMS
    of the applied joint torque above 50 Hz after the start-up transient
    (N m, per joint). Claim confirmed when BD at (3.62) has at least 3× OC's
    vibration on the majority of joints (or diverges) while OC's is small.
    """
    duration, start = (6.0, 3.0) if quick else (20.0, 10.0)
    base = [f"duration_s={duration}", f"metrics.error_window_s=[{start}, -1]"]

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
    ratio = vibration["BD_3.62"] / np.maximum(vibration["OC_3.62"], 1e-12)
    confirmed = bool(np.sum(ratio >= 3.0) >= 4)
    lines += ["", f"BD(3.62) / OC(3.62) vibration per joint: "
              f"{', '.join('diverged' if not np.isfinite(r) else f'{r:.1f}' for r in ratio)}"
              f" → claim **{'confirmed' if confirmed else 'not confirmed'}**."]
    summary = {"quick": quick, "vibration_Nm": {k: v.tolist() for k, v in
                                                vibration.items()},
               "ratio_bd_to_oc": ratio.tolist(), "confirmed": confirmed}
    write_results(out_dir, lines, summary)
    return summary
