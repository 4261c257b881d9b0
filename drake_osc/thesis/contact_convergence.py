"""Issue 12, items 1–2, for the corrected ch. 8 force controller: is the
contact simulation converged, and does the force chatter (and why)?

    drake-osc experiment contact_convergence [--quick] [--out DIR]

Convergence study. The contact scenarios ch8_oc_damping, ch8_bd_damping and
ch9_adaptive, each run for the impact plus one full circle (DURATION_S), at
the plant steps STEPS_MS (station.plant_time_step_s; each divides the 1 ms
control period) for point and for hydroelastic contact
(station.surface.contact_model) with the station's default discrete contact
approximation (DEFAULT_APPROXIMATION, read from StationConfig), and each
other approximation of station.builder.CONTACT_APPROXIMATIONS
(OTHER_APPROXIMATIONS) at OTHER_STEPS_MS. Every run passes its contact
model, approximation and step as overrides. Per run (run_figures), from the
true contact force logged at the plant step (metrics.contact_force_log):
force mean, standard deviation, min and max, the fraction and time in
contact and the contact losses, all from metrics.SETTLED_AFTER_IMPACT_S
after the impact (metrics.contact_force_figures: the run metrics' own
figures, metrics.in_contact the one definition of contact), the settle
time and the max |e_x|, |e_y| in the first 0.5 s of contact (the thesis' "at
impact"), and the cost in wall seconds per simulated second. A configuration
is *converged at h* when halving h changes each figure by less than 10 % of
the finer run's value or by less than its absolute floor (0.5 N, 1 ms, 0.1
mm, one contact loss), whichever is larger (figures_converged).

Chatter. The default configuration (CHATTER_SCENARIO, point contact, the
default approximation, the scenario's own plant step) with the tip–surface
friction coefficient station.surface.friction_coefficient swept over
FRICTION_SWEEP at FRICTION_STEPS_MS, and one run without joint friction: per
run the figures above, the tangential/normal force ratio against the
effective friction coefficient (at the cone: sliding; inside: sticking), and
all of them per sliding direction of the circle (direction_bins). The
"Cause" paragraph (chatter_cause) is a sequence of sentences, each chosen by
a rule on these figures (a configuration *holds the contact* when it is in
contact at least HOLDS_CONTACT_FRACTION of the time): whether the default
configuration chatters, and whether the approximation, tip friction, the
sliding direction, the plant step and the contact model change that.
Figures: force against the sliding direction for each μ, and the
convergence figures against the plant step.

A step the configuration cannot run (the JR3's axial spring of the contact
scenarios is explicit: h < 0.32 ms) is recorded as "not runnable" with the
reason, and its halving is not converged.

Replicates. A contact run is chaotic: a 2 µm change of the surface height
moves every single-run figure by more than the rule above allows. So the
default configuration of each scenario (point contact, the default
approximation and μ) also runs REPLICATES times at its plant step h and at
h/2, the surface moved by surface_replicate_overrides, and its halving is
judged on the replicates' means (replicated_rows,
figures_converged_over_replicates: converged when the means differ by less
than the rule allows or by less than REPLICATE_Z standard errors of their
difference). The claims hold both verdicts.

Quick: ch8_oc_damping only, 0.25 and 0.125 ms, point and hydroelastic, μ 0
and 0.2, one more replicate of the point contact at both steps, 2 s (the
impact and 0.4 s of force statistics): a smoke test of the whole pipeline
and of the rules, not a convergence result.
"""

import inspect
import os

import numpy as np

from drake_osc.thesis.report import write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, run_specs
from drake_osc.run import metrics as M
from drake_osc.run.force_motion import desired_force_W
from drake_osc.run.scenario import ScenarioError, load_scenario
from drake_osc.math import signals
from drake_osc.station.builder import (CONTACT_APPROXIMATIONS, StationConfig,
                                       SurfaceConfig)

SCENARIOS = ("ch8_oc_damping", "ch8_bd_damping", "ch9_adaptive")
CONTACT_MODELS = ("point", "hydroelastic")
DEFAULT_APPROXIMATION = StationConfig().discrete_contact_approximation
OTHER_APPROXIMATIONS = tuple(a for a in CONTACT_APPROXIMATIONS
                             if a != DEFAULT_APPROXIMATION)
STEPS_MS = (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)
QUICK_STEPS_MS = (0.25, 0.125)
OTHER_STEPS_MS = (0.25, 0.125)
CHATTER_SCENARIO = "ch8_oc_damping"
DEFAULT_MU = SurfaceConfig().friction_coefficient
FRICTION_SWEEP = (0.0, 0.05, 0.1, 0.2, 0.4)
# the μ sweep at the chatter scenario's own plant step and its half
FRICTION_STEPS_MS = (0.0625, 0.03125)
# Replicates of the default configuration (point contact, the default
# approximation and μ) of each scenario at its plant step h and at h/2, the
# surface moved by surface_replicate_overrides; replicate 0 is the ladder's
# run. The claim "converged over replicates" is judged on them
# (figures_converged_over_replicates), fixed before their runs.
REPLICATES = 5
QUICK_REPLICATES = 2
# Impact at ~0.58 s; force statistics from 1 s after it; the circle is 5 s.
DURATION_S = 6.6
QUICK_DURATION_S = 2.0
IMPACT_ERROR_WINDOW_S = 0.5  # as contact_tables
DIRECTION_BINS = 12  # 30° sectors of the sliding direction
# In contact, |f_t|/|f_z| at or above this share of μ_eff: at the friction
# cone (sliding); below it: inside the cone (sticking).
SLIDING_RATIO = 0.95
# The bands of the force ripple's RMS (run_figures' force_band_rms_N) [Hz]:
# the circle and the slow loop below 20 Hz; 20–30 Hz brackets the wrist
# observer mode of the analysis (drake-osc stability ch8_oc_damping
# --arm-axes all: 26.4 Hz); 30–60 Hz the force loop's contact mode (~56 Hz);
# then up to the 1 kHz control rate's Nyquist frequency (500 Hz), and above
# it up to the 0.25 ms plant step's (2 kHz).
FORCE_BANDS_HZ = (0.5, 20.0, 30.0, 60.0, 500.0, 2000.0)
# the figures' (direction, f_z) series: one sample per this period [s]
SERIES_PERIOD_S = 5e-3

# The rules of the sentences (chatter_cause) and claims (study_claims), and of
# the other contact experiments (contact_compliance, impact_map,
# contact_tables), fixed before any run:
# a run holds the contact when it is in contact (metrics.in_contact) at least
# this fraction of the time from metrics.SETTLED_AFTER_IMPACT_S after the
# impact (metrics.contact_force_figures' fraction_in_contact).
HOLDS_CONTACT_FRACTION = 0.95
# the tip slides throughout when at least this fraction of its in-contact
# samples is at the friction cone
SLIDING_THROUGHOUT_FRACTION = 0.95
# the contact depends on the sliding direction when the worst and the best
# 30° sector's fractions out of contact differ by at least this much
DIRECTION_SPREAD = 0.10
# friction drives the chatter when without it (μ = 0) the time out of
# contact and the force std are at most this share of μ = DEFAULT_MU's
FRICTION_DRIVES_SHARE = 0.5

RELATIVE_TOLERANCE = 0.10
# figure -> absolute floor of the convergence rule (0.5 N, 1 ms,
# 0.1 mm; one contact loss for the count)
ABSOLUTE_TOLERANCES = {
    "force_mean_N": 0.5, "force_std_N": 0.5, "force_min_N": 0.5,
    "force_max_N": 0.5, "time_in_contact_s": 1e-3, "contact_losses": 1.0,
    "settle_time_s": 1e-3, "impact_error_x_mm": 0.1, "impact_error_y_mm": 0.1,
}


# The replicated halving rule (figures_converged_over_replicates), fixed
# before any of its runs: a contact run is chaotic (a 2 µm change of the
# surface height moves every single-run figure), so a figure's halving is
# also judged on its mean over replicates (surface_replicate_overrides):
# converged when the two means differ by less than the rule above allows or
# by less than REPLICATE_Z standard errors of their difference (ddof 1),
# i.e. when the step's effect is not told apart from the run's own chaos.
REPLICATE_STEP_M = 2e-6  # 2 µm: the impact moves by ~0.2 ms
REPLICATE_Z = 2.0


def surface_replicate_overrides(scenario, replicate, step_m=REPLICATE_STEP_M):
    """The overrides of replicate k of `scenario` (a name, file or
    Scenario): the surface raised by step_m × (0, 1, −1, 2, −2, ...)[k]
    (k = 0: as configured, no override). The impact makes a contact run
    chaotic, so a figure is judged over replicates whose impact differs by a
    fraction of a tick."""
    if replicate == 0:
        return ()
    shift = (replicate + 1) // 2 * (1 if replicate % 2 else -1)
    if not hasattr(scenario, "station"):
        scenario = load_scenario(scenario)
    height = scenario.station.placed_surface().height_m
    return (f"station.surface.height_m={height + shift * step_m!r}",)


def figures_converged_over_replicates(coarse_runs, fine_runs,
                                      tolerances=ABSOLUTE_TOLERANCES,
                                      relative=RELATIVE_TOLERANCE,
                                      z=REPLICATE_Z):
    """(converged, [names of the figures that are not]) of two lists of
    replicate figures ({name: value}, run_figures) at h and h/2: per figure,
    |mean_h − mean_h/2| < max(relative |mean_h/2|, absolute,
    z sqrt(s_h²/n_h + s_h/2²/n_h/2)) with the sample variances s² (ddof 1).
    A figure None (never settled) in every replicate of both steps matches;
    None in some only does not. Not converged: a run that is not "ok" or
    fewer than two replicates at a step."""
    runs = list(coarse_runs) + list(fine_runs)
    if any(r.get("status", "ok") != "ok" for r in runs):
        return False, ["status"]
    if min(len(coarse_runs), len(fine_runs)) < 2:
        return False, ["replicates"]
    failed = []
    for name, absolute in tolerances.items():
        values = [[r.get(name) for r in side] for side in (coarse_runs,
                                                            fine_runs)]
        flat = [v for side in values for v in side]
        if all(v is None for v in flat):  # never settled, at both steps
            continue
        if any(v is None for v in flat):
            failed.append(name)
            continue
        a, b = (np.asarray(side, dtype=float) for side in values)
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            failed.append(name)
            continue
        noise = z * np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
        if not abs(a.mean() - b.mean()) < max(relative * abs(b.mean()),
                                              absolute, noise):
            failed.append(name)
    return not failed, failed


def plant_step_ms(scenario):
    """The plant step [ms] a scenario (diagrams/NAME.yaml) ships with."""
    return round(load_scenario(scenario).station.plant_time_step_s * 1e3, 9)


def holds_contact(figures):
    """Whether a run's figures (run_figures) hold the contact: in contact
    at least HOLDS_CONTACT_FRACTION of the time from
    metrics.SETTLED_AFTER_IMPACT_S after the impact. False for a run that
    never touched the surface; None (no verdict) for one that failed, was
    not run or is too short for the window."""
    if not figures or figures.get("status", "ok") != "ok":
        return None
    if figures.get("contact") is False:
        return False
    if figures.get("fraction_in_contact") is None:
        return None
    return figures["fraction_in_contact"] >= HOLDS_CONTACT_FRACTION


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
                  for t in times]).reshape(-1, 2).T
    angle = np.rad2deg(np.arctan2(v[1], v[0]))
    angle[np.hypot(v[0], v[1]) < 1e-9] = np.nan
    return angle


def direction_bins(direction_deg, f_W, mu_eff, bins=DIRECTION_BINS):
    """Per sector of the sliding direction (bins equal sectors from −180°):
    the samples' fraction out of contact (metrics.in_contact), force std and
    min along z [N], the median tangential/normal ratio |f_t|/|f_z| in
    contact and the fraction of in-contact samples at the friction cone
    (ratio ≥ SLIDING_RATIO μ_eff: sliding; below: sticking). f_W: 3 × N,
    direction_deg: N."""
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
            float(np.mean(ratio >= SLIDING_RATIO * mu_eff)) if mu_eff > 0
            else 1.0)
    return figures


# The run's contact figures (metrics.contact_force_figures) kept per run.
FORCE_FIGURES = ("impact_time_s", "force_impact_peak_N", "force_mean_N",
                 "force_std_N", "force_min_N", "force_max_N",
                 "force_mean_error_N", "settle_time_s", "fraction_in_contact",
                 "time_in_contact_s", "contact_losses")


def run_figures(result):
    """The figures of one RunResult (see the module doc), from the true
    contact force at the plant step (metrics.contact_force_log); "status"
    and the contact's Coulomb coefficient ("mu_contact",
    SurfaceConfig.contact_mu) always, "contact": False when the run never
    touched the surface. Also the per-direction bins and a decimated
    (direction, f_z) series for the figures."""
    m = result.metrics
    mu_eff = result.loop.parts.scenario.station.surface.contact_mu()
    figures = {"status": m["status"], "message": m.get("message"),
               "mu_contact": mu_eff,
               "wall_s_per_sim_s": (m["wall_time_s"] / m["sim_time_s"]
                                    if m.get("sim_time_s") else None)}
    t, f_W = M.contact_force_log(result.logs) or (np.zeros(0), None)
    if m["status"] != "ok" or t.size == 0:
        return figures
    config = result.loop.parts.scenario.controller
    force = M.contact_force_figures(t, f_W[2], desired_force_W(config, t)[2])
    figures["contact"] = bool(force.get("contact"))
    if not figures["contact"]:
        return figures
    t_impact = force["impact_time_s"]
    figures.update({k: force[k] for k in FORCE_FIGURES if k in force})
    figures["impact_error_x_mm"], figures["impact_error_y_mm"] = \
        impact_errors_mm(result, t_impact)
    steady = t >= t_impact + M.SETTLED_AFTER_IMPACT_S - 1e-9
    if not steady.any():
        return figures
    direction = sliding_direction_deg(result.loop.parts.trajectory, t[steady])
    figures["sliding"] = _force_ratio_figures(f_W[:, steady], mu_eff)
    figures["direction_bins"] = direction_bins(direction, f_W[:, steady],
                                               mu_eff)
    dt = t[1] - t[0]
    figures["force_peak_frequency_Hz"] = dominant_frequency_hz(
        f_W[2, steady], dt, above_hz=1.0)
    figures["force_peak_frequency_above_20Hz_Hz"] = dominant_frequency_hz(
        f_W[2, steady], dt, above_hz=20.0)
    figures["force_band_rms_N"] = dict(zip(
        band_names(), signals.band_rms(f_W[2, steady], dt,
                                       FORCE_BANDS_HZ)[0].tolist()))
    stride = max(1, int(round(SERIES_PERIOD_S / dt)))
    figures["series"] = {"direction_deg": direction[::stride].tolist(),
                         "f_z_N": f_W[2, steady][::stride].tolist()}
    return figures



def band_names(edges_hz=FORCE_BANDS_HZ):
    """The labels of the bands of `edges_hz`: "lo–hi Hz"."""
    return [f"{lo:g}–{hi:g} Hz" for lo, hi in zip(edges_hz[:-1], edges_hz[1:])]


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
    """A run key's directory name: (scenario, model, approximation, step,
    μ, joint friction[, replicate])."""
    scenario, model, approximation, step_ms, mu, joint_friction = key[:6]
    label = f"{scenario}__{model}_{approximation}_{step_ms * 1e3:g}us"
    if mu != DEFAULT_MU:
        label += f"_mu{mu:g}"
    if joint_friction != "thesis":
        label += f"_jointfriction_{joint_friction}"
    if len(key) > 6 and key[6]:
        label += f"_r{key[6]}"
    return label


def _spec(key, duration):
    scenario, model, approximation, step_ms, mu, joint_friction = key[:6]
    overrides = FAST_PATH + [
        f"duration_s={duration}",
        f"station.plant_time_step_s={step_ms * 1e-3:.10g}",
        f"station.surface.contact_model={model}",
        f"station.discrete_contact_approximation={approximation}"]
    if mu != DEFAULT_MU:
        overrides.append(f"station.surface.friction_coefficient={mu:g}")
    if joint_friction != "thesis":
        overrides.append(f"station.friction.preset={joint_friction}")
    if len(key) > 6:
        overrides += surface_replicate_overrides(scenario, key[6])
    return RunSpec(_label(key), scenario, overrides)


def plan(quick):
    """The study's run keys: {"ladder": [...], "replicates": [...], "other":
    [...], "friction": [...], "control": [...]}; a key is (scenario, contact
    model, approximation, step [ms], μ, joint-friction preset), a replicate's
    has the replicate number (≥ 1) as a seventh element."""
    if quick:
        scenarios, steps, others, other_steps = (
            (CHATTER_SCENARIO,), QUICK_STEPS_MS, (), ())
        sweep, sweep_steps, control = (0.0, DEFAULT_MU), QUICK_STEPS_MS[:1], []
    else:
        scenarios, steps, others, other_steps = (
            SCENARIOS, STEPS_MS, OTHER_APPROXIMATIONS, OTHER_STEPS_MS)
        sweep, sweep_steps = FRICTION_SWEEP, FRICTION_STEPS_MS
        control = [(CHATTER_SCENARIO, "point", DEFAULT_APPROXIMATION,
                    FRICTION_STEPS_MS[0], DEFAULT_MU, "none")]
    replicates = QUICK_REPLICATES if quick else REPLICATES
    replicated = {s: (steps[:2] if quick else (plant_step_ms(s),
                                               plant_step_ms(s) / 2))
                  for s in scenarios}
    for s, pair in replicated.items():
        if not set(pair) <= set(steps):
            raise ValueError(f"{s}: its plant step and half {pair} ms must "
                             f"be among the ladder's steps {steps}")
    return {
        "ladder": [(s, m, DEFAULT_APPROXIMATION, h, DEFAULT_MU, "thesis")
                   for s in scenarios for m in CONTACT_MODELS for h in steps],
        "replicates": [(s, "point", DEFAULT_APPROXIMATION, h, DEFAULT_MU,
                        "thesis", k) for s, pair in replicated.items()
                       for h in pair for k in range(1, replicates)],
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


def replicated_rows(figures_by_key, replicate_keys):
    """Per scenario of the replicate keys: its default configuration's
    halving h → h/2 judged over the replicates (replicate 0, the ladder's
    run, and the replicate keys): {"scenario", "step_ms", "half_ms",
    "replicates", "converged", "failed", "means": {figure: [at h, at
    h/2]}}."""
    groups = {}
    for key in replicate_keys:
        groups.setdefault(key[0], {}).setdefault(key[3], [key[:6]]).append(
            key)
    rows = []
    for scenario, by_step in groups.items():
        h, half = sorted(by_step, reverse=True)
        runs = [[figures_by_key[k] for k in by_step[step]]
                for step in (h, half)]
        converged, failed = figures_converged_over_replicates(*runs)
        means = {name: [_mean_of(side, name) for side in runs]
                 for name in ("fraction_in_contact", "contact_losses",
                              "force_std_N", "force_min_N")}
        rows.append({"scenario": scenario, "step_ms": h, "half_ms": half,
                     "replicates": min(len(side) for side in runs),
                     "converged": converged, "failed": failed,
                     "means": means})
    return rows


def _mean_of(figures_list, name):
    values = [f.get(name) for f in figures_list]
    if any(v is None for v in values):
        return None
    return float(np.mean(values))


def default_configuration():
    """The configuration the study judges (summary["default"]): the chatter
    scenario as shipped (its plant step and f_d), point contact, the
    station's default approximation and μ."""
    scenario = load_scenario(CHATTER_SCENARIO)
    return {"scenario": CHATTER_SCENARIO, "contact_model": "point",
            "approximation": DEFAULT_APPROXIMATION,
            "step_ms": plant_step_ms(CHATTER_SCENARIO), "mu": DEFAULT_MU,
            "desired_force_N": float(
                scenario.controller.desired_force_P.values_N[-1][2])}


def run(out_dir, *, quick=False, progress=None):
    """The convergence study and the chatter evidence (module doc)."""
    runs = plan(quick)
    duration = QUICK_DURATION_S if quick else DURATION_S
    keys = list(dict.fromkeys(k for group in ("friction", "control", "ladder",
                                              "replicates", "other")
                              for k in runs[group]))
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
               "default": default_configuration(),
               "runs": {_label(k): _public(figures[k]) for k in keys}}
    ladder_and_other = runs["ladder"] + runs["other"]
    rows = convergence_rows(figures, ladder_and_other + runs["friction"])
    summary["convergence"] = rows
    summary["configurations"] = configuration_verdicts(rows)
    summary["replicated_convergence"] = replicated_rows(figures,
                                                        runs["replicates"])
    summary["friction_sweep"] = [
        {"mu": k[4], "mu_effective": figures[k].get("mu_contact"),
         "step_ms": k[3], "joint_friction": k[5],
         "control": k in runs["control"], **_public(figures[k])}
        for k in runs["friction"] + runs["control"]]
    summary["claims"] = study_claims(summary)
    figure_files = _figures(out_dir, figures, runs,
                            summary["default"]["desired_force_N"])
    summary["figures"] = figure_files
    summary["cause"] = chatter_cause(summary, quick)
    lines = _report(summary, figures, runs, figure_files, quick)
    summary["readme"] = readme_section(summary)
    write_results(out_dir, lines, summary)
    return summary


def _window_text(summary):
    """What the runs' force statistics cover, from the runs' impact times."""
    impacts = [r["impact_time_s"] for r in summary["runs"].values()
               if r.get("impact_time_s") is not None]
    if not impacts:
        return "no run touched the surface"
    t_impact = float(np.median(impacts))
    window = summary["duration_s"] - t_impact - M.SETTLED_AFTER_IMPACT_S
    return (f"impact at {t_impact:.2f} s, the runs' median; force figures "
            f"over the {max(window, 0.0):.2f} s from "
            f"{M.SETTLED_AFTER_IMPACT_S:g} s after it")


def _rule_text():
    floors = ABSOLUTE_TOLERANCES
    return (f"by less than {100 * RELATIVE_TOLERANCE:.0f} % of the finer "
            f"run's value or less than {floors['force_mean_N']:g} N / "
            f"{1e3 * floors['settle_time_s']:g} ms / "
            f"{floors['impact_error_x_mm']:g} mm / "
            f"{floors['contact_losses']:g} contact loss, whichever is larger")


def readme_section(summary):
    """What the generated results (docs/RESULTS.md) show of this experiment
    (reproduce.readme_results): the convergence of every configuration
    (h → h/2, the figures outside the rule), the μ sweep and the chatter's
    cause (chatter_cause), every number from `summary`, and the two
    figures."""
    quick = summary.get("quick")
    d = summary["default"]
    lines = [f"Runs of {summary['duration_s']:g} s ({_window_text(summary)})"
             + (" — **quick runs**: a smoke test" if quick else "")
             + ". A configuration is converged at h when halving h changes "
             "force mean, std, min, max, time in contact, contact losses, "
             "settle time and the impact errors each " + _rule_text()
             + ". Cost: wall s per simulated s at h (this machine, shared: "
             "indicative).", "",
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
    replicated = summary.get("replicated_convergence") or []
    if replicated:
        lines += ["", "Over replicates (the surface moved by "
                  f"{REPLICATE_STEP_M * 1e6:g} µm steps; converged when the "
                  "means differ by less than the rule allows or by less than "
                  f"{REPLICATE_Z:g} standard errors of their difference): "
                  + "; ".join(replicated_text(r) for r in replicated) + "."]
    lines += ["", f"Tip–surface friction ({d['scenario']}, "
              f"{d['contact_model']} contact, {d['approximation']}; μ the "
              "surface's, μ_eff what Drake applies at the contact, "
              "SurfaceConfig.contact_mu):",
              "", "| μ | μ_eff | step [ms] | force std [N] | force min [N] | "
              "in contact | contact losses |", "|---|---|---|---|---|---|---|"]
    for r in summary["friction_sweep"]:
        if r.get("control") or r.get("status") != "ok":
            continue
        inside = r.get("fraction_in_contact")
        lines.append(f"| {r['mu']:g} | {r['mu_effective']:.2f} | "
                     f"{r['step_ms']:g} | {_n(r.get('force_std_N'))} | "
                     f"{_n(r.get('force_min_N'))} | "
                     f"{'–' if inside is None else percent(inside)} | "
                     f"{_n(r.get('contact_losses'))} |")
    lines += ["", chatter_cause(summary, quick)]
    return {"title": "Contact convergence and the chatter",
            "lines": lines,
            "figures": [{"title": title, "path": summary["figures"][key]}
                        for key, title in (
                            ("convergence", "force figures against the plant step"),
                            ("force_vs_direction",
                             "force against the sliding direction, per μ"))
                        if key in (summary.get("figures") or {})]}


def study_claims(summary):
    """The experiment's claims for the reproduce report, on the default
    configuration (summary["default"]: point contact, the default
    approximation, the scenario's plant step): it is converged (the halving
    rule, h → h/2) on every scenario run; it holds the contact
    (HOLDS_CONTACT_FRACTION) on every scenario run; tip friction does not
    break the contact (every μ of the sweep, at every step of it, holds it
    on CHATTER_SCENARIO); it is converged over replicates at its own step
    (replicated_rows) on every scenario run."""
    d = summary["default"]
    rows = [r for r in summary["convergence"]
            if r["contact_model"] == d["contact_model"] and r["mu"] == d["mu"]
            and r["approximation"] == d["approximation"]
            and r["step_ms"] == d["step_ms"]]
    where = (f"({d['contact_model']}, {d['approximation']}, "
             f"{d['step_ms']:g} ms)")
    claims = [{
        "claim": f"the default contact configuration {where} is converged "
                 "(the halving rule)",
        "simulation": "; ".join(
            f"{r['scenario']}: {'yes' if r['converged'] else 'no'}"
            + (f" ({', '.join(r['failed'])})" if r["failed"] else "")
            for r in rows) or "not run",
        "confirmed": bool(rows) and all(r["converged"] for r in rows)}]
    held = [(s, _run(summary, scenario=s)) for s in SCENARIOS
            if _run(summary, scenario=s) is not None]
    claims.append({
        "claim": f"the default contact configuration {where} holds the "
                 f"contact (in contact ≥ {percent(HOLDS_CONTACT_FRACTION)} from "
                 f"{M.SETTLED_AFTER_IMPACT_S:g} s after the impact)",
        "simulation": "; ".join(f"{s}: {contact_text(r)}" for s, r in held)
                      or "not run",
        "confirmed": bool(held) and all(holds_contact(r) for _, r in held)})
    texts, holds = [], []
    for step in sorted({r["step_ms"] for r in summary["friction_sweep"]
                        if not r.get("control")}, reverse=True):
        sweep = _sweep(summary, step)
        if not sweep:
            continue
        holds += [holds_contact(r) for r in sweep]
        texts.append(f"{step:g} ms: " + ", ".join(
            f"μ {r['mu']:g} {contact_text(r)}" for r in sweep))
    claims.append({
        "claim": "tip friction does not break the contact (every μ of the "
                 f"sweep holds it on {CHATTER_SCENARIO})",
        "simulation": "; ".join(texts) or "not run",
        "confirmed": bool(holds) and all(h is True for h in holds)})
    replicated = summary.get("replicated_convergence") or []
    claims.append({
        "claim": f"the default contact configuration {where} is converged "
                 "over replicates (h → h/2: the means within the rule or "
                 f"{REPLICATE_Z:g} standard errors of the replicates' chaos)",
        "simulation": "; ".join(replicated_text(r) for r in replicated)
                      or "not run",
        "confirmed": bool(replicated) and all(r["converged"] and
                                              r["step_ms"] == d["step_ms"]
                                              for r in replicated)})
    return claims


def replicated_text(row):
    """One scenario's replicated halving, every figure from `row`."""
    means = row["means"]

    def pair(name, show):
        a, b = means[name]
        return ("–" if a is None or b is None else
                f"{show(a)} → {show(b)}")
    return (f"{row['scenario']} {row['step_ms']:g} → {row['half_ms']:g} ms "
            f"over {row['replicates']} replicates: "
            + ("converged" if row["converged"] else
               "not converged (" + ", ".join(row["failed"]) + ")")
            + f"; in contact {pair('fraction_in_contact', percent)}, "
            f"losses {pair('contact_losses', lambda v: f'{v:.1f}')}, "
            f"std {pair('force_std_N', lambda v: f'{v:.2f} N')}, "
            f"min {pair('force_min_N', lambda v: f'{v:.1f} N')}")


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


def percent(fraction):
    """A fraction as "98.9 %" ("–" for None)."""
    return "–" if fraction is None else f"{100 * fraction:.1f} %"


def settle_band_N():
    """The settle band of metrics.contact_force_figures (its default, the
    one the run metrics use) [N]."""
    return inspect.signature(M.contact_force_figures).parameters[
        "settle_band"].default


def _run_row(key, f):
    scenario, model, approximation, step, mu, joint = key
    extra = ("" if mu == DEFAULT_MU else f", μ {mu:g}") + (
        "" if joint == "thesis" else f", joint friction {joint}")
    settle = f.get("settle_time_s")
    return (f"| {scenario} | {model}{extra} | {approximation} | {step:g} | "
            f"{f['status']} | {_n(f.get('force_mean_N'))} | "
            f"{_n(f.get('force_std_N'))} | {_n(f.get('force_min_N'))} | "
            f"{_n(f.get('force_max_N'))} | {percent(f.get('fraction_in_contact'))} | "
            f"{_n(f.get('contact_losses'))} | "
            f"{'never' if 'force_mean_N' in f and settle is None else _n(settle, 3)} | "
            f"{_n(f.get('impact_error_x_mm'), 2)}, "
            f"{_n(f.get('impact_error_y_mm'), 2)} | "
            f"{_n(f.get('wall_s_per_sim_s'), 2)} |")


RUN_HEADER = [
    "| scenario | contact | approximation | step [ms] | status | mean [N] | "
    "std [N] | min [N] | max [N] | in contact | contact losses | "
    "settle [s] | e_x, e_y at impact [mm] | wall s / sim s |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]


def _report(summary, figures, runs, figure_files, quick):
    d = summary["default"]
    lines = [f"# Contact convergence and the chatter"
             f"{' (quick runs: a smoke test, not a result)' if quick else ''}",
             "", f"Runs of {summary['duration_s']:g} s ({_window_text(summary)}). "
             "Contact force = force the tool exerts on the surface along z, "
             "true, logged at the plant step (pressing: negative; desired "
             f"{d['desired_force_N']:g} N). mean/std/min/max, in contact and "
             f"contact losses (|f_z| > {M.CONTACT_THRESHOLD_N:g} N, then not) "
             f"from {M.SETTLED_AFTER_IMPACT_S:g} s after the impact; settle: "
             f"±{settle_band_N():g} N for {M.SETTLE_HOLD_S:g} s; e_x, e_y: "
             f"max in the first {IMPACT_ERROR_WINDOW_S:g} s of contact; cost: "
             "wall seconds per simulated second on this machine (shared, so "
             "indicative). Converged at h: halving h changes every figure "
             + _rule_text() + ". Holds the contact: in contact ≥ "
             f"{percent(HOLDS_CONTACT_FRACTION)}.", "", "## Runs", ""] + RUN_HEADER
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
              f"({d['scenario']}, {d['contact_model']} contact, "
              f"{d['approximation']})", "",
              "μ: station.surface.friction_coefficient; μ_eff: the coefficient "
              "at the contact, 2 μ μ_tip/(μ + μ_tip) (SurfaceConfig.contact_mu; "
              "the tip's μ_tip is the surface's unless set). "
              "f_t/f_z = |f_t|/|f_z|: "
              f"median in contact from {M.SETTLED_AFTER_IMPACT_S:g} s after "
              "the impact; at the cone: fraction of those samples with "
              f"f_t/f_z ≥ {SLIDING_RATIO:g} μ_eff (sliding), the rest inside "
              "it (sticking). Worst sector: the "
              f"{360 / DIRECTION_BINS:g}° sector of the sliding direction "
              "with the largest fraction out of contact.", "",
              "| μ | μ_eff | step [ms] | joint friction | status | mean [N] | "
              "std [N] | min [N] | in contact | contact losses | "
              "f_t/f_z | at the cone | worst sector [°]: out of contact, min "
              "[N] | best sector: out of contact |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key in runs["friction"] + runs["control"]:
        f = figures[key]
        sliding = f.get("sliding", {})
        worst, best = _extreme_sectors(f)
        lines.append(
            f"| {key[4]:g} | {_n(f.get('mu_contact'), 3)} | {key[3]:g} | "
            f"{key[5]} | {f['status']} | {_n(f.get('force_mean_N'))} | "
            f"{_n(f.get('force_std_N'))} | {_n(f.get('force_min_N'))} | "
            f"{percent(f.get('fraction_in_contact'))} | "
            f"{_n(f.get('contact_losses'))} | "
            f"{_n(sliding.get('median_tangential_normal_ratio'), 3)} | "
            f"{_n(sliding.get('fraction_sliding'), 3)} | "
            + (f"{worst['from_deg']:.0f}…{worst['to_deg']:.0f}: "
               f"{worst['fraction_out_of_contact']:.2f}, "
               f"{worst['force_min_N']:.0f}" if worst else "–")
            + " | " + (f"{best['from_deg']:.0f}…{best['to_deg']:.0f}: "
                       f"{best['fraction_out_of_contact']:.2f}"
                       if best else "–") + " |")
    default = _key(summary, step=runs["friction"][0][3])
    if default in figures and figures[default].get("direction_bins"):
        lines += ["", f"Per sliding direction, μ {DEFAULT_MU:g}, "
                  f"{default[3]:g} ms (direction of the desired tip velocity "
                  "in W's xy plane; 0° = +x):", "",
                  "| sector [°] | samples | out of contact | std [N] | min [N] "
                  "| f_t/f_z | at the cone |", "|---|---|---|---|---|---|---|"]
        for b in figures[default]["direction_bins"]:
            lines.append(
                f"| {b['from_deg']:.0f}…{b['to_deg']:.0f} | {b['samples']} | "
                f"{_n(b.get('fraction_out_of_contact'), 3)} | "
                f"{_n(b.get('force_std_N'))} | {_n(b.get('force_min_N'))} | "
                f"{_n(b.get('median_tangential_normal_ratio'), 3)} | "
                f"{_n(b.get('fraction_sliding'), 3)} |")
    lines += ["", "## Cause", "", summary["cause"], ""]
    lines += ["| claim | simulation | confirmed |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |"
              for c in summary["claims"]] + [""]
    lines += [f"![{name}]({path})" for name, path in figure_files.items()]
    return lines


# -- the cause paragraph: one rule per sentence --------------------------------

def _key(summary, *, scenario=None, model=None, approximation=None, step=None,
         mu=None, joint="thesis"):
    """A run key: the default configuration (summary["default"]) with the
    given fields changed."""
    d = summary["default"]
    return (scenario or d["scenario"], model or d["contact_model"],
            approximation or d["approximation"],
            d["step_ms"] if step is None else step,
            d["mu"] if mu is None else mu, joint)


def _run(summary, **changes):
    """The figures of the run _key(summary, **changes) (None: not run)."""
    return summary["runs"].get(_label(_key(summary, **changes)))


def _judged(summary, **changes):
    """That run's figures when holds_contact can judge them, else None."""
    r = _run(summary, **changes)
    return r if holds_contact(r) is not None else None


def _sweep(summary, step):
    """The μ sweep at `step` (thesis joint friction), by μ."""
    return sorted((r for r in summary["friction_sweep"]
                   if r["step_ms"] == step and not r.get("control")
                   and r.get("joint_friction", "thesis") == "thesis"),
                  key=lambda r: r["mu"])


def contact_text(r):
    """"in contact 98.9 %, 3 contact losses", or why not."""
    if r is None:
        return "not run"
    if r.get("status", "ok") != "ok":
        return r["status"]
    if r.get("contact") is False:
        return "no contact"
    if r.get("fraction_in_contact") is None:
        return "no force statistics (run too short)"
    losses = r.get("contact_losses")
    return (f"in contact {percent(r['fraction_in_contact'])}, {losses} "
            f"contact loss{'' if losses == 1 else 'es'}")


def _out(r):
    return 1.0 - r["fraction_in_contact"]


def _extreme_sectors(figures):
    """(worst, best) sector of the sliding direction: the largest and the
    smallest fraction out of contact (None, None without bins)."""
    bins = [b for b in figures.get("direction_bins", [])
            if "fraction_out_of_contact" in b]
    if not bins:
        return None, None
    return (max(bins, key=lambda b: b["fraction_out_of_contact"]),
            min(bins, key=lambda b: b["fraction_out_of_contact"]))


def verdict_sentence(summary):
    """Headline: whether the default configuration holds the contact."""
    d = summary["default"]
    r = _run(summary)
    where = (f"{d['scenario']} with the default contact configuration "
             f"({d['contact_model']} contact, {d['approximation']}, "
             f"{d['step_ms']:g} ms, μ {d['mu']:g})")
    held = holds_contact(r)
    if held is None:
        return (f"**No verdict:** {where}: {contact_text(r)}.")
    text = (f"{where}: from {M.SETTLED_AFTER_IMPACT_S:g} s after the "
            f"impact {contact_text(r)}, force mean "
            f"{r['force_mean_N']:.1f} N, std {r['force_std_N']:.1f} N, min "
            f"{r['force_min_N']:.0f} N.")
    return ("**It holds the contact: no chatter.** " if held else
            "**It chatters: the contact is not held.** ") + text


def approximation_sentence(summary):
    """Whether Drake's other contact approximations give the same verdict
    at the same step (None: not run)."""
    d = summary["default"]
    default = _judged(summary)
    others = [(a, _judged(summary, approximation=a))
              for a in OTHER_APPROXIMATIONS]
    others = [(a, r) for a, r in others if r is not None]
    if default is None or not others:
        return None
    lose = [(a, r) for a, r in others if not holds_contact(r)]
    keep = [(a, r) for a, r in others if holds_contact(r)]

    def listing(pairs):
        return ", ".join(f"{a} {percent(r['fraction_in_contact'])}"
                         for a, r in pairs)
    mine = (f"{d['approximation']} (the default) "
            f"{percent(default['fraction_in_contact'])}")
    if holds_contact(default):
        if lose:
            return ("The contact approximation decides it: in contact "
                    f"{listing(lose)} against " + ", ".join(
                        ([listing(keep)] if keep else []) + [mine])
                    + f" ({d['step_ms']:g} ms): the contact losses of "
                    + ", ".join(a for a, _ in lose) + " are an artefact of "
                    "the approximation, not of the controller.")
        return (f"Every approximation holds it too: in contact {listing(keep)}"
                f" ({d['step_ms']:g} ms).")
    if keep:
        return (f"The approximation decides it: {listing(keep)} in contact "
                f"where {mine} is not ({d['step_ms']:g} ms); the other "
                f"approximations: {listing(lose) or 'none'}.")
    return (f"No approximation holds it (in contact {listing(lose)}, {mine}, "
            f"{d['step_ms']:g} ms): not an artefact of the contact "
            "approximation.")


def friction_sentence(summary):
    """What tip friction changes: the μ sweep at its coarsest step."""
    sweep_steps = [r["step_ms"] for r in summary["friction_sweep"]
                   if not r.get("control")]
    if not sweep_steps:
        return None
    step = max(sweep_steps)
    sweep = [r for r in _sweep(summary, step) if holds_contact(r) is not None]
    by_mu = {r["mu"]: r for r in sweep}
    if 0.0 not in by_mu or DEFAULT_MU not in by_mu:
        return "(The μ sweep is incomplete: no verdict on tip friction.)"
    zero, default = by_mu[0.0], by_mu[DEFAULT_MU]
    listing = ("in contact " + ", ".join(percent(r["fraction_in_contact"])
                                         for r in sweep)
               + ", force std " + ", ".join(f"{r['force_std_N']:.1f}"
                                            for r in sweep)
               + " N at μ = " + ", ".join(f"{r['mu']:g}" for r in sweep)
               + f" ({step:g} ms)")
    failing = [r for r in sweep if not holds_contact(r)]
    if holds_contact(zero):
        if not failing:
            return f"Tip friction does not break the contact: {listing}."
        return (f"Tip friction breaks the contact: from μ = "
                f"{failing[0]['mu']:g} on it is not held; {listing}.")
    if holds_contact(default):
        return ("Tip friction holds the contact: without it (μ = 0) it is "
                f"lost; {listing}.")
    drives = (_out(zero) <= FRICTION_DRIVES_SHARE * _out(default)
              and zero["force_std_N"]
              <= FRICTION_DRIVES_SHARE * default["force_std_N"])
    if drives:
        return ("Tip friction is the main driver: without it (μ = 0) the "
                "time out of contact and the force std are at most "
                f"{FRICTION_DRIVES_SHARE:g} of μ = {DEFAULT_MU:g}'s; "
                f"{listing}.")
    return ("The chatter does not need tip friction: without it (μ = 0) "
            f"the contact is lost as well; {listing}.")


def sliding_sentence(summary):
    """Whether the tip slides or sticks in contact (the default μ)."""
    r = _judged(summary)
    sliding = (r or {}).get("sliding", {})
    if r is None or not r.get("mu_contact") or \
            "fraction_sliding" not in sliding:
        return None
    ratio = (f"median |f_t|/|f_z| {sliding['median_tangential_normal_ratio']:.3f}"
             f", μ_eff {r['mu_contact']:.3f}")
    if sliding["fraction_sliding"] >= SLIDING_THROUGHOUT_FRACTION:
        return (f"In contact the tip slides at the friction cone ({ratio}) "
                f"in {percent(sliding['fraction_sliding'])} of the samples: no "
                "stick–slip.")
    return (f"In contact the force is inside the friction cone (|f_t|/|f_z| "
            f"< {SLIDING_RATIO:g} μ_eff: sticking) in "
            f"{percent(1 - sliding['fraction_sliding'])} of the samples ({ratio}).")


def direction_sentence(summary):
    """Whether the contact depends on the sliding direction."""
    r = _judged(summary)
    worst, best = _extreme_sectors(r or {})
    sectors = [b for b in (r or {}).get("direction_bins", [])
               if "fraction_out_of_contact" in b]
    if len(sectors) < 2:
        return None
    spread = worst["fraction_out_of_contact"] - best["fraction_out_of_contact"]

    def sector(b):
        return f"{b['from_deg']:.0f}…{b['to_deg']:.0f}°"
    if spread == 0.0:
        return ("It does not depend on the sliding direction: out of contact "
                f"{percent(best['fraction_out_of_contact'])} in each of the "
                f"{len(sectors)} {360 / DIRECTION_BINS:g}° sectors the run "
                "slid in.")
    if spread >= DIRECTION_SPREAD:
        return ("It depends on the sliding direction: sliding toward "
                f"{sector(worst)} (0° = +x) the tool is out of contact "
                f"{percent(worst['fraction_out_of_contact'])} of the time "
                f"(minimum {worst['force_min_N']:.0f} N), toward "
                f"{sector(best)} {percent(best['fraction_out_of_contact'])}.")
    return ("It does not depend on the sliding direction: out of contact "
            f"between {percent(best['fraction_out_of_contact'])} ({sector(best)})"
            f" and {percent(worst['fraction_out_of_contact'])} ({sector(worst)}) "
            f"in every {360 / DIRECTION_BINS:g}° sector.")


def frequency_sentence(summary):
    """The force's dominant frequency: the chatter's, or the ripple's."""
    r = _judged(summary)
    if r is None or not np.isfinite(r.get("force_peak_frequency_Hz") or np.nan):
        return None
    peak = r["force_peak_frequency_Hz"]
    above = r.get("force_peak_frequency_above_20Hz_Hz")
    above = ("" if above is None or not np.isfinite(above) or peak > 20.0
             else f" (above 20 Hz: {above:.0f} Hz)")
    what = ("the remaining force ripple" if holds_contact(r) else
            "the chatter")
    return (f"The dominant frequency of {what} (std {r['force_std_N']:.1f} N)"
            f" is {peak:.1f} Hz{above}.")


def step_sentence(summary):
    """Whether the plant step changes the verdict (the ladder)."""
    ladder = [(h, _judged(summary, step=h)) for h in STEPS_MS]
    ladder = [(h, r) for h, r in ladder if r is not None]
    if len(ladder) < 2:
        return None
    listing = ("in contact " + ", ".join(percent(r["fraction_in_contact"])
                                         for _, r in ladder)
               + ", std " + ", ".join(f"{r['force_std_N']:.1f}"
                                      for _, r in ladder)
               + " N at " + ", ".join(f"{h:g}" for h, _ in ladder) + " ms")
    held = [h for h, r in ladder if holds_contact(r)]
    if len(held) == len(ladder):
        return f"Every plant step holds it: {listing}."
    if not held:
        return f"No plant step removes it: {listing}."
    lost = [h for h, _ in ladder if h not in held]
    return ("The plant step changes the verdict: the contact is held at "
            + ", ".join(f"{h:g}" for h in held) + " ms, not at "
            + ", ".join(f"{h:g}" for h in lost) + f" ms ({listing}).")


def hydroelastic_sentence(summary):
    """Whether hydroelastic contact gives the point contact's verdict."""
    point, hydro = _judged(summary), _judged(summary, model="hydroelastic")
    if point is None or hydro is None:
        return None
    text = (f"in contact {percent(hydro['fraction_in_contact'])}, std "
            f"{hydro['force_std_N']:.1f} N, against point contact's "
            f"{percent(point['fraction_in_contact'])}, "
            f"{point['force_std_N']:.1f} N")
    if holds_contact(point) == holds_contact(hydro):
        return f"Hydroelastic contact gives the same verdict ({text})."
    return (f"Hydroelastic contact gives the other verdict: it "
            f"{'holds' if holds_contact(hydro) else 'loses'} the contact "
            f"({text}).")


def convergence_sentence(summary):
    """Which figures halving the step still changes (point contact)."""
    d = summary["default"]
    rows = [r for r in summary.get("convergence", [])
            if r["scenario"] == d["scenario"] and r["mu"] == d["mu"]
            and r["contact_model"] == d["contact_model"]
            and r["approximation"] == d["approximation"]]
    if not rows:
        return None
    failing = [r for r in rows if not r["converged"]]
    pairs = ", ".join(f"{r['step_ms']:g} → {r['half_ms']:g} ms" for r in rows)
    if not failing:
        return (f"Halving the plant step ({pairs}) changes no figure beyond "
                f"the halving rule ({d['contact_model']} contact).")
    return ("Figures that halving the step still changes by more than the "
            f"rule allows ({d['contact_model']} contact): " + "; ".join(
                f"{r['step_ms']:g} → {r['half_ms']:g} ms: "
                + ", ".join(r["failed"]) for r in failing)
            + ("; converged: " + ", ".join(
                f"{r['step_ms']:g} → {r['half_ms']:g} ms"
                for r in rows if r["converged"])
               if len(failing) < len(rows) else "") + ".")


def joint_friction_sentence(summary):
    """The control run without joint friction against the thesis' joint
    friction at the same step and μ."""
    texts = []
    for r in summary["friction_sweep"]:
        if not r.get("control"):
            continue
        with_it = next((s for s in _sweep(summary, r["step_ms"])
                        if s["mu"] == r["mu"]), None)
        texts.append(f"Without joint friction (μ {r['mu']:g}, "
                     f"{r['step_ms']:g} ms): {contact_text(r)}"
                     + (f" ({r['message']})" if r.get("message") else "")
                     + f"; with it: {contact_text(with_it)}.")
    return " ".join(texts) or None


CAUSE_SENTENCES = (verdict_sentence, approximation_sentence,
                   friction_sentence, sliding_sentence, direction_sentence,
                   frequency_sentence, step_sentence, hydroelastic_sentence,
                   convergence_sentence, joint_friction_sentence)


def chatter_cause(summary, quick):
    """The paragraph on the chatter: the sentences of CAUSE_SENTENCES, each
    chosen by its rule on the figures of `summary` (a sentence whose runs
    are missing is left out); quick runs say that they are a smoke test."""
    sentences = [s for s in (f(summary) for f in CAUSE_SENTENCES) if s]
    prefix = ("(Quick runs: a smoke test of the rules on "
              f"{_window_text(summary)}, not a verdict.) " if quick else "")
    return prefix + " ".join(sentences)


def _figures(out_dir, figures, runs, desired_force_N):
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
            ax.axhline(desired_force_N, color="k", lw=0.6, ls="--")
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
        names = ("fraction_in_contact", "force_std_N", "force_min_N",
                 "force_mean_N", "contact_losses")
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
