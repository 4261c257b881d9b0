"""Thesis ch. 8–9, contact with a hard surface: Tables 8.1, 8.2, 9.1, Fig. 8.3.

    drake-osc experiment contact_tables [--quick] [--out DIR]

Runs the shipped contact scenarios as they are (diagrams/NAME.yaml; only the
duration shortened when quick): the observer-controller with and without
damping control (ch. 8), the backward-difference one with damping (ch. 8)
and the adaptive one (ch. 9). Beside the thesis' published numbers
(thesis.presets.THESIS_CONTACT: the force's mean and range, the errors at
impact) each run's contact figures from the true contact force at the plant
step (the run metrics, metrics.contact_force_figures: fraction in contact,
contact losses, mean, std, min, max from metrics.SETTLED_AFTER_IMPACT_S
after the impact; the impact peak; the settle time) and the max tracking
errors at impact and in steady state.

Claims checked (contact_claims): without damping control the robot is
unstable (Fig. 8.3); the observed velocity gives smaller impact errors and a
smaller force swing than the filtered one (Tables 8.1 vs 8.2); the ch. 9
adaptive controller has smaller impact errors than ch. 8's (Table 9.1 vs
8.1). The findings' sentences (table_sentences) are each chosen by a rule on
the figures: which runs hold the contact (contact_convergence.holds_contact),
where the mean force is closer to f_d and the force range narrower than the
thesis', where the impact errors are smaller than the thesis', and what
damping control changes.
"""

import numpy as np

from drake_osc.thesis.presets import THESIS_CONTACT
from drake_osc.thesis import contact_convergence as C
from drake_osc.thesis.report import csv, write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, run_specs
from drake_osc.run import metrics as M
from drake_osc.run.scenario import load_scenario, scenario_names

CONTACT_RUNS = {  # scenario -> its column of thesis.presets.THESIS_CONTACT
    "ch8_oc_damping": "Table 8.1",
    # Not the thesis' gains: the orientation observer gain of the stability
    # analysis (diagrams/ch8_oc_damping_wrist_gain.yaml says why).
    "ch8_oc_damping_wrist_gain": "Table 8.1",
    "ch8_oc_no_damping": "Fig. 8.3",
    "ch8_bd_damping": "Table 8.2",
    "ch9_adaptive": "Table 9.1",
    # Not the thesis' controller: ch. 9 with the contact remedy of
    # examples/ch9_adaptation_in_contact.py, beside the same table.
    "ch9_adaptive_desired_sign": "Table 9.1",
}
IMPACT_ERROR_WINDOW_S = 0.5  # "at the moment of impact": its first 0.5 s
QUICK_DURATION_S = 4.0  # the impact and ~2.4 s of force statistics
DAMPING_PAIR = ("ch8_oc_damping", "ch8_oc_no_damping")  # with, without


# The run metrics (metrics.contact_force_figures) a table row shows.
FORCE_FIGURES = ("fraction_in_contact", "contact_losses", "force_mean_N",
                 "force_std_N", "force_min_N", "force_max_N",
                 "force_impact_peak_N", "settle_time_s", "impact_time_s")


def run_figures(result):
    """The table's figures of one RunResult: the contact figures of its
    metrics (FORCE_FIGURES), f_d along z, the max errors at impact and in
    steady state [mm, °], the status."""
    m = result.metrics
    figures = {k: m.get(k) for k in FORCE_FIGURES}
    figures["contact"] = m.get("contact")
    figures["desired_force_N"] = float(
        result.loop.parts.scenario.controller.desired_force_P.values_N[-1][2])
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
    return figures


def _number(value, digits=1):
    return "–" if value is None or not np.isfinite(value) else \
        f"{value:.{digits}f}"


def _row(name, figures):
    impact = np.array(figures["impact_errors_mm_deg"], dtype=float)
    steady = np.array(figures["steady_errors_mm_deg"], dtype=float)
    settle = figures["settle_time_s"]
    losses = figures.get("contact_losses")
    return (f"| {name} | sim | {figures['status']} | "
            f"{C.percent(figures.get('fraction_in_contact'))} | "
            f"{'–' if losses is None else losses} | "
            f"{_number(figures.get('force_mean_N'))} | "
            f"{_number(figures.get('force_std_N'))} | "
            f"{_number(figures.get('force_max_N'))} | "
            f"{_number(figures.get('force_min_N'))} | "
            f"{_number(figures.get('force_impact_peak_N'))} | "
            f"{'never' if settle is None else _number(settle)} | "
            f"{csv(impact[[0, 1]])} | {csv(impact[3:])} | "
            f"{csv(steady[[0, 1]])} |")


def _thesis_row(name, thesis):
    if "mean" not in thesis:
        return (f"| {name} | thesis {thesis['table']} | {thesis['claim']} "
                "| | | | | | | | | | | |")
    return (f"| {name} | thesis {thesis['table']} | | | | "
            f"{thesis['mean']:.1f} | | {thesis['range'][0]:.0f} | "
            f"{thesis['range'][1]:.0f} | | | "
            f"{csv(thesis['impact_errors'][:2])} | "
            f"{csv(thesis['impact_errors'][2:])} | |")


def _claims_lines(claims):
    return (["| claim | simulation | confirmed |", "|---|---|---|"]
            + [f"| {c['claim']} | {c['simulation']} | "
               f"**{'yes' if c['confirmed'] else 'no'}** |" for c in claims])


def _station_text(name):
    """The shipped scenario's contact set-up, read from its station."""
    station = load_scenario(name).station
    surface, sensor = station.surface, station.force_sensor
    tip = surface.tip_point_stiffness_N_per_m
    contact = ("Drake's default tip stiffness in series with "
               f"{surface.stiffness_N_per_m:.1e} N/m" if tip is None else
               f"{1 / (1 / surface.stiffness_N_per_m + 1 / tip):.1e} N/m")
    spring = ("a rigid sensor" if sensor.axial_stiffness_N_per_m is None
              else f"the JR3's axial spring, "
                   f"{sensor.axial_stiffness_N_per_m:.1e} N/m")
    return (f"{surface.contact_model} contact of {contact}, μ "
            f"{surface.contact_mu():.2f} at the contact, {spring}, "
            f"{station.discrete_contact_approximation} approximation, plant "
            f"step {station.plant_time_step_s * 1e3:g} ms")


def run(out_dir, *, quick=False, progress=None):
    """Ch. 8–9 contact with a hard surface: Tables 8.1, 8.2, 9.1, Fig. 8.3.

    For each shipped contact scenario, as it is: the contact figures of the
    true contact force at the plant step (fraction in contact, contact
    losses, mean, std, min, max from metrics.SETTLED_AFTER_IMPACT_S after
    the impact; impact peak in the first 100 ms; settling within ±1 N for
    0.5 s) and the max tracking errors (true pose) in the first 0.5 s of
    contact ("at impact", the thesis' tables) and over the last half of the
    run (steady state), beside the thesis' numbers. Runs whose scenario is
    not present are listed as missing, and the claims and sentences that
    need them say so (contact_claims, table_sentences).
    """
    names = [name for name in CONTACT_RUNS if name in scenario_names()]
    base = FAST_PATH + ([f"duration_s={QUICK_DURATION_S}"] if quick else [])
    results = run_specs([RunSpec(name, name, base) for name in names],
                        out_dir, quick=quick, progress=progress)
    summary = {"quick": quick, "runs": {}}
    table = ["| run | source | status | in contact | contact losses | mean "
             "[N] | std [N] | max [N] | min [N] | impact peak [N] | settle "
             f"±{C.settle_band_N():g} N for {M.SETTLE_HOLD_S:g} s [s] | "
             "e_x, e_y at impact [mm] | e_φx,y,z at impact [°] | steady "
             "e_x, e_y [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    shown = set()
    for name, column in CONTACT_RUNS.items():
        if column not in shown:  # one thesis row per column
            table.append(_thesis_row(name, THESIS_CONTACT[column]))
            shown.add(column)
        if name not in results:
            table.append(f"| {name} | sim | missing | | | | | | | | | | | |")
            continue
        figures = run_figures(results[name])
        summary["runs"][name] = figures
        table.append(_row(name, figures))
    claims = contact_claims(summary["runs"])
    sentences = table_sentences(summary["runs"])
    by_setup = {}
    for name in names:
        by_setup.setdefault(_station_text(name), []).append(name)
    setups = "; ".join(f"{', '.join(group)}: {setup}"
                       for setup, group in by_setup.items())
    lines = [f"# Contact with a hard surface, ch. 8–9"
             f"{' (quick runs)' if quick else ''}", "",
             "Contact force = force the tool exerts on the surface along Z "
             "(pressing: negative), the simulation's true contact force "
             "logged at the plant step; the thesis plotted its F/T reading. "
             "In contact: |f_z| > "
             f"{M.CONTACT_THRESHOLD_N:g} N; in contact, contact losses, mean, "
             f"std, max, min from {M.SETTLED_AFTER_IMPACT_S:g} s after the "
             "impact"
             + (f" to the end of the {QUICK_DURATION_S:g} s quick run"
                if quick else "") + " (the thesis gives its mean and range)."
             f" Impact errors: max |e| in the first {IMPACT_ERROR_WINDOW_S} s "
             "of contact; steady: max |e| over the last half of the run. "
             f"Set-ups (the shipped scenarios): {setups}.", "", *table, "",
             " ".join(sentences), "", *_claims_lines(claims)]
    summary["claims"] = claims
    summary["sentences"] = sentences
    summary["readme"] = {"title": "contact_tables: Tables 8.1, 8.2, 9.1 "
                                  "beside the thesis",
                         "lines": lines[2:]}
    write_results(out_dir, lines, summary)
    return summary


# -- the findings, one rule per sentence ---------------------------------------

def _split(runs, names, rule):
    """(names where rule(run) is True, where False) among the ok runs of
    `names` for which rule is not None."""
    yes, no = [], []
    for name in names:
        r = runs.get(name)
        if r is None or r.get("status") != "ok":
            continue
        verdict = rule(name, r)
        if verdict is not None:
            (yes if verdict else no).append(name)
    return yes, no


def _thesis(name):
    return THESIS_CONTACT[CONTACT_RUNS[name]]


def _in(names, text):
    return ", ".join(f"{n} ({text(n)})" for n in names)


def _split_sentence(yes, no, subject, yes_text, no_text, detail,
                    pronoun="it"):
    """"subject yes_text in A (..); pronoun no_text in B (..).", or the
    one side ("... in every run compared: ..."); None without runs."""
    if not yes and not no:
        return None
    if yes and not no:
        return f"{subject} {yes_text} in every run compared: {_in(yes, detail)}."
    if no and not yes:
        return f"{subject} {no_text} in every run compared: {_in(no, detail)}."
    return (f"{subject} {yes_text} in {_in(yes, detail)}; {pronoun} "
            f"{no_text} in {_in(no, detail)}.")


def contact_sentence(runs):
    """Which runs hold the contact (contact_convergence.holds_contact)."""
    yes, no = _split(runs, CONTACT_RUNS,
                     lambda name, r: C.holds_contact(r))
    return _split_sentence(
        yes, no, "The contact", "is held (in contact ≥ "
        f"{C.percent(C.HOLDS_CONTACT_FRACTION)})", "is not held",
        lambda n: C.contact_text(runs[n]))


def mean_sentence(runs):
    """Where the mean force is closer to f_d than the thesis' mean."""
    def rule(name, r):
        if "mean" not in _thesis(name) or r.get("force_mean_N") is None:
            return None
        f_d = r["desired_force_N"]
        return abs(r["force_mean_N"] - f_d) < abs(_thesis(name)["mean"] - f_d)
    yes, no = _split(runs, CONTACT_RUNS, rule)
    if not yes and not no:
        return None
    f_d = runs[(yes + no)[0]]["desired_force_N"]
    return _split_sentence(
        yes, no, "The mean force", f"is closer to f_d ({f_d:g} N) than the "
        "thesis'", "is not closer to f_d than the thesis'",
        lambda n: f"{runs[n]['force_mean_N']:.1f} N against "
                  f"{_thesis(n)['mean']:.1f} N")


def range_sentence(runs):
    """Where the force range (max − min) is narrower than the thesis'."""
    def swing(r):
        values = [r.get("force_max_N"), r.get("force_min_N")]
        return None if None in values else values[0] - values[1]

    def rule(name, r):
        if "range" not in _thesis(name) or swing(r) is None:
            return None
        high, low = _thesis(name)["range"]
        return swing(r) < high - low
    yes, no = _split(runs, CONTACT_RUNS, rule)
    return _split_sentence(
        yes, no, "The force range (max − min)", "is narrower than the "
        "thesis'", "is not narrower than the thesis'",
        lambda n: f"{swing(runs[n]):.1f} N against "
                  f"{_thesis(n)['range'][0] - _thesis(n)['range'][1]:.0f} N")


def impact_error_sentence(runs):
    """Where e_x and e_y at impact are both below the thesis' table."""
    def errors(r):
        values = np.asarray(r["impact_errors_mm_deg"], dtype=float)[[0, 1]]
        return values if np.all(np.isfinite(values)) else None

    def rule(name, r):
        if "impact_errors" not in _thesis(name) or errors(r) is None:
            return None
        return bool(np.all(errors(r) < np.asarray(
            _thesis(name)["impact_errors"][:2])))
    yes, no = _split(runs, CONTACT_RUNS, rule)
    return _split_sentence(
        yes, no, "The errors e_x, e_y at impact", "are below the thesis'",
        "are not both below the thesis'",
        lambda n: f"{csv(errors(runs[n]))} mm against "
                  f"{csv(_thesis(n)['impact_errors'][:2])} mm", "they")


def damping_sentence(runs):
    """What switching damping control off changes (Fig. 8.3)."""
    with_name, without_name = DAMPING_PAIR
    if with_name not in runs or without_name not in runs:
        return None
    with_it, without = runs[with_name], runs[without_name]
    if without.get("status") == "unstable":
        return (f"Without damping control ({without_name}) the run diverges, "
                f"as Fig. 8.3; with it ({with_name}): "
                f"{C.contact_text(with_it)}.")
    a, b = C.holds_contact(with_it), C.holds_contact(without)
    if a is None or b is None:
        return (f"Damping control not compared: {with_name} "
                f"{C.contact_text(with_it)}, {without_name} "
                f"{C.contact_text(without)}.")
    text = (f"{without_name} {C.contact_text(without)} against "
            f"{with_name} {C.contact_text(with_it)}")
    if a and b:
        return ("Without damping control the contact is held as with it "
                f"({text}): Fig. 8.3's instability is not reproduced.")
    if b:
        return f"Without damping control the contact is held, with it not ({text})."
    if a:
        return ("Without damping control the contact is not held, with it it "
                f"is ({text}), as Fig. 8.3.")
    return f"Neither holds the contact ({text})."


TABLE_SENTENCES = (contact_sentence, mean_sentence, range_sentence,
                   impact_error_sentence, damping_sentence)


def table_sentences(runs):
    """The findings (TABLE_SENTENCES, each chosen by its rule on the runs'
    figures; a sentence without the runs it needs is left out)."""
    return [s for s in (f(runs) for f in TABLE_SENTENCES) if s]


# -- the claims ------------------------------------------------------------

def _needs(runs, names):
    """The reason the runs `names` cannot be compared (a scenario or run
    missing, a run not "ok"), or None."""
    for name in names:
        if name not in runs:
            return f"{name}: scenario missing (not run)"
        if runs[name].get("status") != "ok":
            return f"{name}: {runs[name].get('status') or 'no status'}"
    return None


def _finite(values):
    values = np.array([np.nan if v is None else v for v in values], dtype=float)
    return values if np.all(np.isfinite(values)) else None


def _smaller_impact_errors(runs, better, worse):
    """(confirmed, text): e_x, e_y at impact of `better` below `worse`'s."""
    reason = _needs(runs, (better, worse))
    if reason:
        return False, f"not compared: {reason}"
    a = _finite(np.asarray(runs[better]["impact_errors_mm_deg"], dtype=float)[[0, 1]])
    b = _finite(np.asarray(runs[worse]["impact_errors_mm_deg"], dtype=float)[[0, 1]])
    if a is None or b is None:
        return False, "not compared: impact errors missing (no impact)"
    return bool(np.all(a < b)), (f"e_x, e_y at impact {csv(a)} mm ({better}) vs "
                                 f"{csv(b)} mm ({worse})")


def contact_claims(runs):
    """The claims of the contact experiment from its runs' figures
    ({scenario: {"status", "impact_errors_mm_deg", "force_max_N",
    "force_min_N", ...}}; a scenario absent = missing). A claim whose runs are
    missing, not "ok" (except the instability claim, which is about the
    status) or without the values it compares is not confirmed, and says why.
    Returns [{"claim", "simulation", "confirmed"}]."""
    claims = []

    def claim(text, confirmed, simulation):
        claims.append({"claim": text, "simulation": simulation,
                       "confirmed": bool(confirmed)})

    name = DAMPING_PAIR[1]
    status = runs[name].get("status") if name in runs else None
    held = ("" if status != "ok" or "fraction_in_contact" not in runs[name]
            else f", {C.contact_text(runs[name])}")
    claim("without damping control the robot is unstable (Fig. 8.3)",
          status == "unstable",
          f"{name}: {status}{held}" if status else
          f"{name}: scenario missing (not run)")
    claim("observed velocity: smaller impact errors than filtered (Tables 8.1 vs "
          "8.2)", *_smaller_impact_errors(runs, "ch8_oc_damping", "ch8_bd_damping"))
    reason = _needs(runs, ("ch8_oc_damping", "ch8_bd_damping"))
    swings = {}
    for key in ("ch8_oc_damping", "ch8_bd_damping"):
        if key in runs:
            values = _finite([runs[key].get("force_max_N"), runs[key].get("force_min_N")])
            swings[key] = None if values is None else float(values[0] - values[1])
    if not reason and None in swings.values():
        reason = "force max/min missing"
    claim("observed velocity: smaller force swing than filtered",
          not reason and swings["ch8_oc_damping"] < swings["ch8_bd_damping"],
          f"not compared: {reason}" if reason else
          f"max − min {swings['ch8_oc_damping']:.1f} N (ch8_oc_damping) vs "
          f"{swings['ch8_bd_damping']:.1f} N (ch8_bd_damping)")
    claim("ch. 9 adaptive: smaller impact errors than ch. 8 (Table 9.1 vs 8.1)",
          *_smaller_impact_errors(runs, "ch9_adaptive", "ch8_oc_damping"))
    return claims
