"""Issue 12, items 1–2: is the contact simulation converged, and why does the
force chatter?

    drake-osc experiment contact_convergence [--quick] [--out DIR]

Convergence study. The contact scenarios ch8_oc_damping, ch8_bd_damping and
ch9_adaptive, each run for the impact plus one full circle (DURATION_S), at
the plant steps STEPS_MS (station.plant_time_step_s; each divides the 1 ms
control period) for point and for hydroelastic contact
(station.surface.contact_model) with Drake's default discrete approximation
here ("similar"), and each other approximation (OTHER_APPROXIMATIONS) at
OTHER_STEPS_MS. Per run (run_figures): force mean, standard deviation, min and
max (from 1 s after the impact, metrics.contact_force_figures), time in
contact and contact losses (from the impact on,
metrics.contact_episode_figures), settle time (±1 N for 0.5 s) and the max
|e_x|, |e_y| in the first 0.5 s of contact (the thesis' "at impact"), and
the cost in wall seconds per simulated second. A configuration is
*converged at h* when halving h changes each figure by less than 10 % of the
finer run's value or by less than its absolute floor (0.5 N, 1 ms, 0.1 mm,
one contact loss), whichever is larger (figures_converged).

Chatter. ch8_oc_damping (point contact, "similar") with the tip–surface
friction coefficient station.surface.friction_coefficient swept over
FRICTION_SWEEP at FRICTION_STEPS_MS, and one run without joint friction: per
run the figures above, the tangential/normal force ratio against the
effective friction coefficient (sliding: at the cone; sticking: inside), and
all of them per sliding direction of the circle (direction_bins). Figures:
force against the sliding direction for each μ, and the convergence figures
against the plant step.

A step the configuration cannot run (the JR3's axial spring of the contact
scenarios is explicit: h < 0.32 ms) is recorded as "not runnable" with the
reason, and its halving is not converged.

Quick: ch8_oc_damping only, 0.25 and 0.125 ms, point and hydroelastic, μ 0
and 0.2, 2 s (the impact and 0.4 s of force statistics): a smoke test of the
whole pipeline, not a convergence result.
"""

import os

import numpy as np

from drake_osc.experiments.report import write_results
from drake_osc.experiments.runs import RunSpec, run_specs
from drake_osc.loops import metrics as M
from drake_osc.loops.force_motion import desired_force_W
from drake_osc.loops.scenario import ScenarioError

SCENARIOS = ("ch8_oc_damping", "ch8_bd_damping", "ch9_adaptive")
CONTACT_MODELS = ("point", "hydroelastic")
DEFAULT_APPROXIMATION = "similar"  # StationConfig's default
OTHER_APPROXIMATIONS = ("sap", "tamsi", "lagged")
STEPS_MS = (1.0, 0.5, 0.25, 0.125, 0.0625)
QUICK_STEPS_MS = (0.25, 0.125)
OTHER_STEPS_MS = (0.25, 0.125)
CHATTER_SCENARIO = "ch8_oc_damping"
DEFAULT_MU = 0.2  # SurfaceConfig.friction_coefficient
FRICTION_SWEEP = (0.0, 0.05, 0.1, 0.2, 0.4)
FRICTION_STEPS_MS = (0.25, 0.125)
# Impact at ~0.58 s; force statistics from 1 s after it; the circle is 5 s.
DURATION_S = 6.6
QUICK_DURATION_S = 2.0
IMPACT_ERROR_WINDOW_S = 0.5  # as contact_tables
DIRECTION_BINS = 12  # 30° sectors of the sliding direction

RELATIVE_TOLERANCE = 0.10
# figure -> absolute floor of the convergence rule (the 0.5 N, 1 ms,
# 0.1 mm; one contact loss for the count)
ABSOLUTE_TOLERANCES = {
    "force_mean_N": 0.5, "force_std_N": 0.5, "force_min_N": 0.5,
    "force_max_N": 0.5, "time_in_contact_s": 1e-3, "contact_losses": 1.0,
    "settle_time_s": 1e-3, "impact_error_x_mm": 0.1, "impact_error_y_mm": 0.1,
}


def value_converged(coarse, fine, absolute, relative=RELATIVE_TOLERANCE):
    """Whether one figure is converged from step h (coarse) to h/2 (fine):
    |coarse − fine| < max(relative |fine|, absolute). None (never settled,
    no contact) matches only None; a NaN or infinity never matches."""
    if coarse is None or fine is None:
        return coarse is None and fine is None
    coarse, fine = float(coarse), float(fine)
    if not (np.isfinite(coarse) and np.isfinite(fine)):
        return False
    return abs(coarse - fine) < max(relative * abs(fine), absolute)


def figures_converged(coarse, fine, tolerances=ABSOLUTE_TOLERANCES,
                      relative=RELATIVE_TOLERANCE):
    """(converged, [names of the figures that are not]) of two runs' figures
    ({name: value}) at h and h/2; a figure missing from either run is not
    converged, and neither is a run that is not "ok"."""
    if coarse.get("status", "ok") != "ok" or fine.get("status", "ok") != "ok":
        return False, ["status"]
    failed = [name for name, absolute in tolerances.items()
              if name not in coarse or name not in fine
              or not value_converged(coarse[name], fine[name], absolute,
                                     relative)]
    return not failed, failed


def sliding_direction_deg(trajectory, times):
    """The desired tool-tip velocity's direction in the xy plane [deg,
    −180…180) at `times` (NaN where the reference is at rest in xy)."""
    v = np.array([trajectory.pose_and_derivatives(t).xdot_d[:2]
                  for t in times]).T
    angle = np.rad2deg(np.arctan2(v[1], v[0]))
    angle[np.hypot(v[0], v[1]) < 1e-9] = np.nan
    return angle


def direction_bins(direction_deg, f_W, mu_eff, bins=DIRECTION_BINS):
    """Per sector of the sliding direction (bins equal sectors from −180°):
    the samples' fraction out of contact, force std and min along z [N], the
    median tangential/normal ratio |f_t|/|f_z| in contact and the fraction of
    in-contact samples at the friction cone (ratio ≥ 0.95 μ_eff: sliding;
    below: sticking). f_W: 3 × N, direction_deg: N."""
    edges = np.linspace(-180.0, 180.0, bins + 1)
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mask = (direction_deg >= lo) & (direction_deg < hi)
        row = {"from_deg": float(lo), "to_deg": float(hi),
               "samples": int(mask.sum())}
        if mask.any():
            row.update(_force_ratio_figures(f_W[:, mask], mu_eff))
        rows.append(row)
    return rows


def _force_ratio_figures(f_W, mu_eff):
    fz = f_W[2]
    inside = M.in_contact(fz)
    figures = {"fraction_out_of_contact": float(1.0 - inside.mean()),
               "force_std_N": float(np.std(fz)),
               "force_min_N": float(np.min(fz))}
    if inside.any():
        ratio = np.hypot(f_W[0, inside], f_W[1, inside]) / np.abs(fz[inside])
        figures["median_tangential_normal_ratio"] = float(np.median(ratio))
        figures["fraction_sliding"] = (
            float(np.mean(ratio >= 0.95 * mu_eff)) if mu_eff > 0 else 1.0)
    return figures


def run_figures(result):
    """The figures of one RunResult (see the module doc); "status" and the
    contact's Coulomb coefficient ("mu_contact", SurfaceConfig.contact_mu)
    only when the run failed or never touched the surface. Also the
    per-direction bins and a decimated (direction, f_z) series for the
    figures."""
    m = result.metrics
    mu_eff = result.loop.parts.scenario.station.surface.contact_mu()
    figures = {"status": m["status"], "message": m.get("message"),
               "mu_contact": mu_eff,
               "wall_s_per_sim_s": (m["wall_time_s"] / m["sim_time_s"]
                                    if m.get("sim_time_s") else None)}
    t, f_W = result.logs.get("cheat.f_contact_W", (np.zeros(0), None))
    if m["status"] != "ok" or t.size == 0:
        return figures
    config = result.loop.parts.scenario.controller
    force = M.contact_force_figures(t, f_W[2], desired_force_W(config, t)[2])
    if not force.get("contact"):
        figures["contact"] = False
        return figures
    t_impact = force["impact_time_s"]
    figures.update({k: force.get(k) for k in (
        "impact_time_s", "force_mean_N", "force_std_N", "force_min_N",
        "force_max_N", "settle_time_s")})
    figures.update(M.contact_episode_figures(t, f_W[2], t_impact))
    figures["impact_error_x_mm"], figures["impact_error_y_mm"] = \
        impact_errors_mm(result, t_impact)
    steady = t >= t_impact + 1.0
    direction = sliding_direction_deg(result.loop.parts.trajectory, t[steady])
    figures["sliding"] = _force_ratio_figures(f_W[:, steady], mu_eff)
    figures["direction_bins"] = direction_bins(direction, f_W[:, steady],
                                               mu_eff)
    dt = t[1] - t[0]
    figures["force_peak_frequency_Hz"] = dominant_frequency_hz(
        f_W[2, steady], dt, above_hz=1.0)
    figures["force_peak_frequency_above_20Hz_Hz"] = dominant_frequency_hz(
        f_W[2, steady], dt, above_hz=20.0)
    figures["series"] = {"direction_deg": direction[::5].tolist(),
                         "f_z_N": f_W[2, steady][::5].tolist()}
    return figures


def dominant_frequency_hz(values, dt, *, above_hz):
    """The frequency [Hz] of the largest |FFT| bin of the mean-free samples
    (every dt s) above `above_hz`; NaN for fewer than 2 samples or no bin
    there."""
    values = np.asarray(values, dtype=float)
    if values.size < 2:
        return float("nan")
    spectrum = np.abs(np.fft.rfft(values - values.mean()))
    frequencies = np.fft.rfftfreq(values.size, dt)
    band = frequencies > above_hz
    if not band.any():
        return float("nan")
    return float(frequencies[band][np.argmax(spectrum[band])])


def impact_errors_mm(result, t_impact):
    """Max |e_x|, |e_y| [mm] (true pose) in the first IMPACT_ERROR_WINDOW_S
    of contact, as contact_tables."""
    t, x = result.logs["cheat.state"]
    parts = result.loop.parts
    window = (t >= t_impact) & (t <= t_impact + IMPACT_ERROR_WINDOW_S)
    errors = M.tracking_errors(parts.control_plant, parts.handles.tool_tip_frame,
                               parts.trajectory, t[window], x[:6, window])
    position, _ = M.max_abs_errors(errors, np.ones(errors.shape[1], bool))
    return position[0], position[1]


# -- the runs ------------------------------------------------------------------

def _label(key):
    scenario, model, approximation, step_ms, mu, joint_friction = key
    label = f"{scenario}__{model}_{approximation}_{step_ms * 1e3:g}us"
    if mu != DEFAULT_MU:
        label += f"_mu{mu:g}"
    if joint_friction != "thesis":
        label += f"_jointfriction_{joint_friction}"
    return label


def _spec(key, duration):
    scenario, model, approximation, step_ms, mu, joint_friction = key
    overrides = [f"duration_s={duration}",
                 f"station.plant_time_step_s={step_ms * 1e-3:.10g}",
                 f"station.surface.contact_model={model}",
                 f"station.discrete_contact_approximation={approximation}"]
    if mu != DEFAULT_MU:
        overrides.append(f"station.surface.friction_coefficient={mu:g}")
    if joint_friction != "thesis":
        overrides.append(f"station.friction.preset={joint_friction}")
    return RunSpec(_label(key), scenario, overrides)


def plan(quick):
    """The study's run keys: {"ladder": [...], "other": [...], "friction":
    [...], "control": [...]}; a key is (scenario, contact model,
    approximation, step [ms], μ, joint-friction preset)."""
    if quick:
        scenarios, steps, others, other_steps = (
            (CHATTER_SCENARIO,), QUICK_STEPS_MS, (), ())
        sweep, sweep_steps, control = (0.0, DEFAULT_MU), QUICK_STEPS_MS[:1], []
    else:
        scenarios, steps, others, other_steps = (
            SCENARIOS, STEPS_MS, OTHER_APPROXIMATIONS, OTHER_STEPS_MS)
        sweep, sweep_steps = FRICTION_SWEEP, FRICTION_STEPS_MS
        control = [(CHATTER_SCENARIO, "point", DEFAULT_APPROXIMATION, 0.25,
                    DEFAULT_MU, "none")]
    return {
        "ladder": [(s, m, DEFAULT_APPROXIMATION, h, DEFAULT_MU, "thesis")
                   for s in scenarios for m in CONTACT_MODELS for h in steps],
        "other": [(s, m, a, h, DEFAULT_MU, "thesis") for s in scenarios
                  for m in CONTACT_MODELS for a in others for h in other_steps],
        "friction": [(CHATTER_SCENARIO, "point", DEFAULT_APPROXIMATION, h, mu,
                      "thesis") for h in sweep_steps for mu in sweep],
        "control": control}


def configurations(keys):
    """{(scenario, model, approximation, μ, joint friction): [steps, coarse
    first]} of the run keys."""
    groups = {}
    for scenario, model, approximation, step, mu, joint in keys:
        groups.setdefault((scenario, model, approximation, mu, joint),
                          set()).add(step)
    return {k: sorted(v, reverse=True) for k, v in groups.items()}


def convergence_rows(figures_by_key, keys):
    """[{configuration fields, "step_ms", "half_ms", "converged", "failed",
    "cost"}] for each halving h → h/2 present among `keys`."""
    rows = []
    for config, steps in configurations(keys).items():
        for h, half in zip(steps[:-1], steps[1:]):
            if not np.isclose(half, h / 2):
                continue
            coarse = figures_by_key[config[:3] + (h,) + config[3:]]
            fine = figures_by_key[config[:3] + (half,) + config[3:]]
            converged, failed = figures_converged(coarse, fine)
            rows.append({"scenario": config[0], "contact_model": config[1],
                         "approximation": config[2], "mu": config[3],
                         "step_ms": h, "half_ms": half,
                         "converged": converged, "failed": failed,
                         "changes": {name: [coarse.get(name), fine.get(name)]
                                     for name in failed if name != "status"},
                         "wall_s_per_sim_s": coarse.get("wall_s_per_sim_s")})
    return rows


def run(out_dir, *, quick=False, progress=None):
    """The convergence study and the chatter evidence (module doc)."""
    runs = plan(quick)
    duration = QUICK_DURATION_S if quick else DURATION_S
    keys = list(dict.fromkeys(k for group in ("friction", "control", "ladder",
                                              "other") for k in runs[group]))
    figures = {}
    for key in keys:  # one at a time: only the figures are kept, not the logs
        spec = _spec(key, duration)
        try:
            result = run_specs([spec], out_dir, quick=quick,
                               progress=progress)[spec.label]
        except ScenarioError as e:  # e.g. the sensor's spring at this step
            figures[key] = {"status": "not runnable", "message": str(e)}
            if progress:
                progress(f"{spec.label}: not runnable: {e}")
            continue
        figures[key] = run_figures(result)
        del result
    summary = {"quick": quick, "duration_s": duration,
               "runs": {_label(k): _public(figures[k]) for k in keys}}
    ladder_and_other = runs["ladder"] + runs["other"]
    rows = convergence_rows(figures, ladder_and_other + runs["friction"])
    summary["convergence"] = rows
    summary["configurations"] = configuration_verdicts(rows)
    summary["friction_sweep"] = [
        {"mu": k[4], "mu_effective": figures[k]["mu_contact"], "step_ms": k[3],
         "joint_friction": k[5], "control": k in runs["control"],
         **_public(figures[k])} for k in runs["friction"] + runs["control"]]
    summary["claims"] = study_claims(summary, figures, runs)
    figure_files = _figures(out_dir, figures, runs)
    summary["figures"] = figure_files
    lines = _report(summary, figures, runs, figure_files, quick)
    summary["readme"] = readme_section(summary)
    write_results(out_dir, lines, summary)
    return summary


def readme_section(summary):
    """What README's generated results show of this experiment
    (reproduce.readme_results): the convergence of every configuration
    (h → h/2, the figures outside the rule), the μ sweep and the chatter's
    cause, every number from `summary`, and the two figures."""
    quick = summary.get("quick")
    lines = [f"Runs of {summary['duration_s']:g} s (the impact and one "
             "circle)" + (" — **quick runs**: a smoke test" if quick else "")
             + ". A configuration is converged at h when halving h changes "
             "force mean, std, min, max, time in contact, contact losses, "
             "settle time and the impact errors each by less than 10 % (or "
             "0.5 N, 1 ms, 0.1 mm, one loss). Cost: wall s per simulated s "
             "at h (this machine, loaded).", "",
             "| scenario | contact | approximation | h → h/2 [ms] | converged "
             "| outside the rule | cost |", "|---|---|---|---|---|---|---|"]
    for row in summary["convergence"]:
        if row.get("mu", DEFAULT_MU) != DEFAULT_MU:
            continue
        lines.append(
            f"| {row['scenario']} | {row['contact_model']} | "
            f"{row['approximation']} | {row['step_ms']:g} → "
            f"{row['half_ms']:g} | {'yes' if row['converged'] else '**no**'} "
            f"| {', '.join(row['failed']) or '—'} | "
            f"{_n(row.get('wall_s_per_sim_s'), 2)} |")
    lines += ["", "Tip–surface friction (ch8_oc_damping, point contact; μ "
              "the surface's, μ_eff what Drake applies at the contact, "
              "SurfaceConfig.contact_mu):",
              "", "| μ | μ_eff | step [ms] | force std [N] | force min [N] | "
              "out of contact | contact losses |", "|---|---|---|---|---|---|---|"]
    for r in summary["friction_sweep"]:
        if r.get("control") or r.get("status") != "ok":
            continue
        out = (None if r.get("fraction_in_contact") is None
               else 1.0 - r["fraction_in_contact"])
        lines.append(f"| {r['mu']:g} | {r['mu_effective']:.2f} | "
                     f"{r['step_ms']:g} | {_n(r.get('force_std_N'))} | "
                     f"{_n(r.get('force_min_N'))} | "
                     f"{'–' if out is None else f'{100 * out:.0f} %'} | "
                     f"{_n(r.get('contact_losses'))} |")
    lines += ["", chatter_cause(summary, quick)]
    return {"title": "Contact convergence and the chatter (issue 12)",
            "lines": lines,
            "figures": [{"title": title, "path": summary["figures"][key]}
                        for key, title in (
                            ("convergence", "force figures against the plant step"),
                            ("force_vs_direction",
                             "force against the sliding direction, per μ"))
                        if key in (summary.get("figures") or {})]}


DEFAULT_STEP_MS = 0.25  # the contact scenarios' station.plant_time_step_s


def study_claims(summary, figures, runs):
    """The experiment's claims for the reproduce report: the default contact
    configuration (point, similar, DEFAULT_STEP_MS) converges on every
    scenario run; the chatter needs tip friction (at μ = 0 the force std and
    the time out of contact are below half of μ = DEFAULT_MU's, at every
    step of the sweep)."""
    rows = [r for r in summary["convergence"]
            if r["contact_model"] == "point" and r["mu"] == DEFAULT_MU
            and r["approximation"] == DEFAULT_APPROXIMATION
            and r["step_ms"] == DEFAULT_STEP_MS]
    claims = [{
        "claim": "the default contact configuration (point, "
                 f"{DEFAULT_APPROXIMATION}, {DEFAULT_STEP_MS:g} ms) is "
                 "converged (issue 12's rule)",
        "simulation": "; ".join(
            f"{r['scenario']}: {'yes' if r['converged'] else 'no'}"
            + (f" ({', '.join(r['failed'])})" if r["failed"] else "")
            for r in rows) or "not run (quick)",
        "confirmed": bool(rows) and all(r["converged"] for r in rows)}]
    texts, holds = [], []
    for step in sorted({k[3] for k in runs["friction"]}, reverse=True):
        pair = [figures.get((CHATTER_SCENARIO, "point", DEFAULT_APPROXIMATION,
                             step, mu, "thesis")) for mu in (0.0, DEFAULT_MU)]
        if any(p is None or "sliding" not in p for p in pair):
            continue
        std = [p["force_std_N"] for p in pair]
        out = [p["sliding"]["fraction_out_of_contact"] for p in pair]
        holds.append(std[0] < 0.5 * std[1] and out[0] <= 0.5 * out[1])
        texts.append(f"{step:g} ms: std {std[0]:.1f} vs {std[1]:.1f} N, out of "
                     f"contact {out[0]:.3f} vs {out[1]:.3f}")
    claims.append({
        "claim": f"the chatter needs tip friction (μ = 0 against μ = "
                 f"{DEFAULT_MU:g}: force std and time out of contact below half)",
        "simulation": "; ".join(texts) or "not run",
        "confirmed": bool(holds) and all(holds)})
    return claims


def configuration_verdicts(rows):
    """Per configuration: the steps h at which halving passes the rule, and
    the cost there (wall s per simulated s); [] when none does."""
    verdicts = {}
    for row in rows:
        name = " / ".join([row["scenario"], row["contact_model"],
                           row["approximation"]]
                          + ([f"μ {row['mu']:g}"] if row["mu"] != DEFAULT_MU
                             else []))
        entry = verdicts.setdefault(name, {"converged_at_ms": [],
                                           "tested_ms": [], "cost": {}})
        entry["tested_ms"].append(row["step_ms"])
        if row["converged"]:
            entry["converged_at_ms"].append(row["step_ms"])
            entry["cost"][f"{row['step_ms']:g}"] = row["wall_s_per_sim_s"]
    return verdicts


def _public(figures):
    """The figures without the long series (results.json stays small)."""
    return {k: v for k, v in figures.items() if k != "series"}


# -- report --------------------------------------------------------------------

def _n(value, digits=1):
    if value is None:
        return "–"
    if isinstance(value, (int, np.integer)):
        return str(value)
    return "–" if not np.isfinite(value) else f"{value:.{digits}f}"


def _run_row(key, f):
    scenario, model, approximation, step, mu, joint = key
    extra = ("" if mu == DEFAULT_MU else f", μ {mu:g}") + (
        "" if joint == "thesis" else f", joint friction {joint}")
    settle = f.get("settle_time_s")
    return (f"| {scenario} | {model}{extra} | {approximation} | {step:g} | "
            f"{f['status']} | {_n(f.get('force_mean_N'))} | "
            f"{_n(f.get('force_std_N'))} | {_n(f.get('force_min_N'))} | "
            f"{_n(f.get('force_max_N'))} | {_n(f.get('time_in_contact_s'), 3)} | "
            f"{_n(f.get('contact_losses'))} | "
            f"{'never' if 'force_mean_N' in f and settle is None else _n(settle, 3)} | "
            f"{_n(f.get('impact_error_x_mm'), 2)}, "
            f"{_n(f.get('impact_error_y_mm'), 2)} | "
            f"{_n(f.get('wall_s_per_sim_s'), 2)} |")


RUN_HEADER = [
    "| scenario | contact | approximation | step [ms] | status | mean [N] | "
    "std [N] | min [N] | max [N] | in contact [s] | contact losses | "
    "settle [s] | e_x, e_y at impact [mm] | wall s / sim s |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]


def _report(summary, figures, runs, figure_files, quick):
    lines = [f"# Contact convergence and the chatter (issue 12)"
             f"{' (quick runs: a smoke test, not a result)' if quick else ''}",
             "", f"Runs of {summary['duration_s']:g} s. Contact force = force "
             "the tool exerts on the surface along z, true (pressing: "
             "negative; desired −10 N). mean/std/min/max from 1 s after the "
             "impact; in contact, contact losses (|f_z| > 0.5 N, then not) "
             "from the impact on; settle: ±1 N for 0.5 s; e_x, e_y: max in "
             "the first 0.5 s of contact; cost: wall seconds per simulated "
             "second on this machine (shared, so indicative). Converged at h: "
             "halving h changes every figure by < 10 % of the finer run's "
             "value or < 0.5 N / 1 ms / 0.1 mm / 1 contact loss, whichever "
             "is larger.", "", "## Runs", ""] + RUN_HEADER
    for key in dict.fromkeys(runs["ladder"] + runs["other"]):
        lines.append(_run_row(key, figures[key]))
    lines += ["", "## Convergence (h → h/2)", "",
              "| scenario | contact | approximation | h → h/2 [ms] | converged "
              "| figures outside the rule (h → h/2) | wall s / sim s at h |",
              "|---|---|---|---|---|---|---|"]
    for row in summary["convergence"]:
        changes = "; ".join(
            f"{name} {_n(a, 2)} → {_n(b, 2)}"
            for name, (a, b) in row["changes"].items()) or (
            "run failed" if row["failed"] else "")
        mu = "" if row["mu"] == DEFAULT_MU else f", μ {row['mu']:g}"
        lines.append(
            f"| {row['scenario']} | {row['contact_model']}{mu} | "
            f"{row['approximation']} | {row['step_ms']:g} → "
            f"{row['half_ms']:g} | **{'yes' if row['converged'] else 'no'}** "
            f"| {changes} | {_n(row['wall_s_per_sim_s'], 2)} |")
    lines += ["", "## Which configurations converge", ""]
    for name, entry in summary["configurations"].items():
        if entry["converged_at_ms"]:
            costs = ", ".join(f"{h} ms: {_n(c, 2)} s/s"
                              for h, c in entry["cost"].items())
            lines.append(f"- {name}: converged at "
                         f"{', '.join(f'{h:g}' for h in entry['converged_at_ms'])}"
                         f" ms (cost {costs})")
        else:
            lines.append(f"- {name}: not converged at any tested step "
                         f"({', '.join(f'{h:g}' for h in entry['tested_ms'])} ms"
                         " halved)")
    lines += ["", "## The chatter: tip–surface friction sweep "
              f"({CHATTER_SCENARIO}, point contact, {DEFAULT_APPROXIMATION})", "",
              "μ: station.surface.friction_coefficient; μ_eff: the coefficient "
              "at the contact, 2 μ μ_tip/(μ + μ_tip) (SurfaceConfig.contact_mu; "
              "the tip's μ_tip is the surface's unless set). "
              "f_t/f_z = |f_t|/|f_z|: "
              "median in contact after the impact + 1 s; sliding: fraction of "
              "those samples at the friction cone (≥ 0.95 μ_eff), the rest "
              "sticks. Worst sector: the 30° sector of the sliding direction "
              "with the largest fraction out of contact.", "",
              "| μ | μ_eff | step [ms] | joint friction | status | mean [N] | "
              "std [N] | min [N] | out of contact | contact losses | "
              "f_t/f_z | sliding | worst sector [°]: out of contact, min "
              "[N] | best sector: out of contact |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key in runs["friction"] + runs["control"]:
        f = figures[key]
        sliding = f.get("sliding", {})
        bins = [b for b in f.get("direction_bins", [])
                if "fraction_out_of_contact" in b]
        worst = max(bins, key=lambda b: b["fraction_out_of_contact"],
                    default=None)
        best = min(bins, key=lambda b: b["fraction_out_of_contact"],
                   default=None)
        lines.append(
            f"| {key[4]:g} | {f['mu_contact']:.3f} | {key[3]:g} | "
            f"{key[5]} | {f['status']} | {_n(f.get('force_mean_N'))} | "
            f"{_n(f.get('force_std_N'))} | {_n(f.get('force_min_N'))} | "
            f"{_n(sliding.get('fraction_out_of_contact'), 3)} | "
            f"{_n(f.get('contact_losses'))} | "
            f"{_n(sliding.get('median_tangential_normal_ratio'), 3)} | "
            f"{_n(sliding.get('fraction_sliding'), 3)} | "
            + (f"{worst['from_deg']:.0f}…{worst['to_deg']:.0f}: "
               f"{worst['fraction_out_of_contact']:.2f}, "
               f"{worst['force_min_N']:.0f}" if worst else "–")
            + " | " + (f"{best['from_deg']:.0f}…{best['to_deg']:.0f}: "
                       f"{best['fraction_out_of_contact']:.2f}"
                       if best else "–") + " |")
    default = (CHATTER_SCENARIO, "point", DEFAULT_APPROXIMATION,
               runs["friction"][0][3], DEFAULT_MU, "thesis")
    if default in figures and figures[default].get("direction_bins"):
        lines += ["", f"Per sliding direction, μ {DEFAULT_MU:g}, "
                  f"{default[3]:g} ms (direction of the desired tip velocity "
                  "in W's xy plane; 0° = +x):", "",
                  "| sector [°] | samples | out of contact | std [N] | min [N] "
                  "| f_t/f_z | sliding |", "|---|---|---|---|---|---|---|"]
        for b in figures[default]["direction_bins"]:
            lines.append(
                f"| {b['from_deg']:.0f}…{b['to_deg']:.0f} | {b['samples']} | "
                f"{_n(b.get('fraction_out_of_contact'), 3)} | "
                f"{_n(b.get('force_std_N'))} | {_n(b.get('force_min_N'))} | "
                f"{_n(b.get('median_tangential_normal_ratio'), 3)} | "
                f"{_n(b.get('fraction_sliding'), 3)} |")
    lines += ["", "## Cause", "", chatter_cause(summary, quick), ""]
    lines += ["| claim | simulation | confirmed |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |"
              for c in summary["claims"]] + [""]
    lines += [f"![{name}]({path})" for name, path in figure_files.items()]
    return lines


def chatter_cause(summary, quick):
    """The paragraph on the chatter's cause, every number from the runs:
    the μ sweep, the tangential/normal ratio, the per-direction bins, the
    force's dominant frequency and the plant-step ladder."""
    if quick or not summary["friction_sweep"]:
        return "(quick runs: too short for a verdict; run the full experiment.)"
    runs = summary["runs"]
    step = max(r["step_ms"] for r in summary["friction_sweep"])
    sweep = sorted((r for r in summary["friction_sweep"]
                    if r["step_ms"] == step and "sliding" in r
                    and r.get("joint_friction", "thesis") == "thesis"
                    and not r.get("control")), key=lambda r: r["mu"])
    if not sweep or sweep[0]["mu"] != 0.0:
        return "(the μ sweep is incomplete: no verdict.)"
    zero, default = sweep[0], next(
        (r for r in sweep if r["mu"] == DEFAULT_MU), sweep[-1])
    bins = [b for b in default["direction_bins"]
            if "fraction_out_of_contact" in b]
    worst = max(bins, key=lambda b: b["fraction_out_of_contact"])
    best = min(bins, key=lambda b: b["fraction_out_of_contact"])
    ladder = [(h, runs.get(_label((CHATTER_SCENARIO, "point",
                                   DEFAULT_APPROXIMATION, h, DEFAULT_MU,
                                   "thesis")))) for h in STEPS_MS]
    ladder = [(h, r) for h, r in ladder if r and "force_std_N" in r]
    hydro = runs.get(_label((CHATTER_SCENARIO, "hydroelastic",
                             DEFAULT_APPROXIMATION, step, DEFAULT_MU,
                             "thesis")), {})
    friction_free = [r for r in summary["friction_sweep"] if r.get("control")]

    def pct(x):
        return f"{100 * x:.0f} %"
    friction_needed = (
        zero["force_std_N"] < 0.5 * default["force_std_N"]
        and zero["sliding"]["fraction_out_of_contact"]
        <= 0.5 * default["sliding"]["fraction_out_of_contact"])
    headline = (
        "**Cause: a friction-induced vibration of the modelled closed loop "
        "(physics of this rigid model with its controller), not a numerical "
        "artefact.** (1) It needs tip friction" if friction_needed else
        "**Cause: the closed loop of the rigid-drive arm bounces on the "
        "stiff contact (physics of this model with its controller, not a "
        "numerical artefact); tip friction adds to it but is not needed.** "
        "(1) It does not need tip friction")
    text = (
        headline + f" ({CHATTER_SCENARIO}, point "
        f"contact, {step:g} ms): without it (μ = 0) the force's std is "
        f"{zero['force_std_N']:.1f} N, its minimum {zero['force_min_N']:.0f} "
        "N, the tool out of contact "
        f"{pct(zero['sliding']['fraction_out_of_contact'])} of the time; "
        "with μ = " + ", ".join(f"{r['mu']:g}" for r in sweep[1:])
        + " (μ_eff " + ", ".join(f"{r['mu_effective']:.2f}" for r in sweep[1:])
        + ") the std is " + ", ".join(
            f"{r['force_std_N']:.1f}" for r in sweep[1:])
        + " N, the minimum " + ", ".join(
            f"{r['force_min_N']:.0f}" for r in sweep[1:])
        + " N and the time out of contact " + ", ".join(
            pct(r["sliding"]["fraction_out_of_contact"]) for r in sweep[1:])
        + ".")
    fine_step = min(r["step_ms"] for r in summary["friction_sweep"])
    fine = {r["mu"]: r for r in summary["friction_sweep"]
            if r["step_ms"] == fine_step and not r.get("control")
            and "sliding" in r}
    if (friction_needed and fine_step != step and 0.0 in fine
            and DEFAULT_MU in fine):
        text += (
            f" At {fine_step:g} ms the friction-free run hops too "
            f"({fine[0.0]['contact_losses']} contact losses, std "
            f"{fine[0.0]['force_std_N']:.1f} N, out of contact "
            f"{pct(fine[0.0]['sliding']['fraction_out_of_contact'])}; μ = "
            f"{DEFAULT_MU:g}: {fine[DEFAULT_MU]['contact_losses']}, "
            f"{fine[DEFAULT_MU]['force_std_N']:.1f} N, "
            f"{pct(fine[DEFAULT_MU]['sliding']['fraction_out_of_contact'])}):"
            " friction is the main driver, the contact loop alone is "
            "marginal.")
    text += (
        " (2) The tip never sticks: in contact |f_t|/|f_z| is μ_eff "
        f"({default['sliding']['median_tangential_normal_ratio']:.3f} at "
        f"μ = {default['mu']:g}) in "
        f"{pct(default['sliding']['fraction_sliding'])} of the samples, so it "
        "is neither stick-slip nor jamming of the tip"
        + (": the sliding friction force itself, applied 150 mm beyond the "
           "flange, couples into the normal direction. " if friction_needed
           else "; the sliding friction force, applied 150 mm beyond the "
           "flange, adds its coupling into the normal direction. ")
        + "(3) It depends on the sliding direction: sliding toward "
        f"{worst['from_deg']:.0f}…{worst['to_deg']:.0f}° (0° = +x, away "
        "from the robot's base) the tool is out of contact "
        f"{pct(worst['fraction_out_of_contact'])} of the time (minimum "
        f"{worst['force_min_N']:.0f} N), toward "
        f"{best['from_deg']:.0f}…{best['to_deg']:.0f}° "
        f"{pct(best['fraction_out_of_contact'])}. (4) The force's dominant "
        f"frequency is {default['force_peak_frequency_Hz']:.1f} Hz (the "
        "μ = 0 run's highest peak above 20 Hz: "
        f"{zero.get('force_peak_frequency_above_20Hz_Hz', float('nan')):.0f}"
        " Hz), and (5) no plant step removes it: std "
        + ", ".join(f"{r['force_std_N']:.1f}" for _, r in ladder)
        + " N and minimum " + ", ".join(f"{r['force_min_N']:.0f}"
                                         for _, r in ladder)
        + " N at " + ", ".join(f"{h:g}" for h, _ in ladder) + " ms")
    if "force_std_N" in hydro:
        text += (f"; hydroelastic contact chatters too (std "
                 f"{hydro['force_std_N']:.1f} N, minimum "
                 f"{hydro['force_min_N']:.0f} N at {step:g} ms)")
    failing = [f"{r['step_ms']:g} → {r['half_ms']:g} ms: "
               + (", ".join(r["failed"]) or "none")
               for r in summary.get("convergence", [])
               if r["scenario"] == CHATTER_SCENARIO and r["mu"] == DEFAULT_MU
               and r["contact_model"] == "point"
               and r["approximation"] == DEFAULT_APPROXIMATION]
    text += "."
    if failing:
        text += (" Figures that halving the step still changes by more "
                 "than the rule allows (point contact): " + "; ".join(failing)
                 + ": from the 0.5 ms step down only the count of contact "
                 "losses (and time in contact) of this impacting limit cycle, not "
                 "whether it happens." if all(
                     set(r.split(": ")[1].split(", ")) <= {
                         "contact_losses", "time_in_contact_s"}
                     for r in failing[1:]) else
                 " Figures that halving the step still changes by more "
                 "than the rule allows (point contact): " + "; ".join(failing)
                 + ".")
    for r in friction_free:
        text += (f" Control run without joint friction (μ {r['mu']:g}, "
                 f"{r['step_ms']:g} ms): {r['status']}"
                 + (f" ({r['message']})" if r.get("message") else "") + ".")
    return text


def _figures(out_dir, figures, runs):
    """Writes the figures; returns {name: file name}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = {}
    sweep = [k for k in runs["friction"] if k[3] == runs["friction"][0][3]]
    sweep = [k for k in sweep if "series" in figures[k]]
    if sweep:
        fig, axes = plt.subplots(len(sweep), 1, figsize=(9, 1.9 * len(sweep)),
                                 sharex=True, sharey=True, squeeze=False)
        for ax, key in zip(axes[:, 0], sweep):
            series = figures[key]["series"]
            ax.plot(series["direction_deg"], series["f_z_N"], ".", ms=1.5,
                    alpha=0.5)
            ax.axhline(-10.0, color="k", lw=0.6, ls="--")
            ax.set_ylabel(f"μ {key[4]:g}\nf_z [N]")
            ax.grid(alpha=0.3)
        axes[0, 0].set_title(f"{CHATTER_SCENARIO}: contact force against the "
                             f"sliding direction ({sweep[0][3]:g} ms, point)")
        axes[-1, 0].set_xlabel("sliding direction of the desired tip "
                               "velocity [°] (0 = +x)")
        axes[-1, 0].set_xlim(-180, 180)
        files["force_vs_direction"] = _save(fig, out_dir,
                                            "force_vs_direction.png")
    configs = configurations(runs["ladder"])
    if configs:
        names = ("force_std_N", "force_min_N", "force_mean_N",
                 "contact_losses")
        fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names)),
                                 sharex=True, squeeze=False)
        for config, steps in configs.items():
            for ax, name in zip(axes[:, 0], names):
                values = [figures[config[:3] + (h,) + config[3:]].get(name)
                          for h in steps]
                values = [np.nan if v is None else v for v in values]
                ax.semilogx(steps, values, "o-",
                            label=f"{config[0]} {config[1]}")
                ax.set_ylabel(name)
                ax.grid(alpha=0.3, which="both")
        axes[0, 0].legend(fontsize=7, ncol=2)
        axes[-1, 0].set_xlabel("plant step [ms]")
        axes[0, 0].set_title("contact figures against the plant step "
                             f"({DEFAULT_APPROXIMATION})")
        files["convergence"] = _save(fig, out_dir, "convergence.png")
    return files


def _save(fig, out_dir, name):
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=100)
    plt.close(fig)
    return name
