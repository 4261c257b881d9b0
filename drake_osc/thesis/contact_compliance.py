"""Issue 12, item 3, for the corrected ch. 8 force controller: does each
compliance of a real set-up change the contact?

    drake-osc experiment contact_compliance [--quick] [--out DIR]

ch8_oc_damping (point contact, the station's default discrete contact
approximation, contact_convergence.DEFAULT_APPROXIMATION) for the impact and
one circle (contact_convergence.DURATION_S) at the plant steps STEPS_MS, once
per variant of the station (VARIANTS): the station's contact defaults (the
tip's μ that of the surface; the 1e7 N/m Hertz contact; the JR3's axial
spring), a soft tip on a rigid sensor (SOFT_TIP_CONTACT: the SDF tip's μ
and Drake's default tip stiffness on a 1e6 N/m surface, no sensor spring),
the defaults with one element changed (a rigid sensor; a 1e6 N/m contact; no
tip friction) and the defaults with compliant joint drives on joints 1–3
(station.joint_drives, DRIVE_STIFFNESSES: two guesses of the order of an
industrial arm's gear-train stiffness; no measured PUMA 560 drive stiffness
was available here, so the drives stay rigid by default and this sweep is
the evidence whether they matter). ch8_bd_damping and ch9_adaptive
(OTHER_SCENARIOS) run the defaults and the softest drives only.

Every run at every step of STEPS_MS, and every variant judged alike by
rules fixed before the runs (compliance_judgements): at the scenario's own
plant step (contact_convergence.plant_step_ms, 0.0625 ms; the row's "judged")
whether the run holds the contact (contact_convergence.holds_contact: in
contact at least HOLDS_CONTACT_FRACTION of the time from
metrics.SETTLED_AFTER_IMPACT_S after the impact, at the plant rate), whether
that verdict differs from the defaults' on the same scenario, and whether
it survives halving the step (h → h/2); per step, whether h → h/2 is
converged by the halving rule (contact_convergence.figures_converged). The
claims (compliance_claims) and the findings' sentences
(compliance_sentences) are those judgements.

Quick: the defaults and the soft tip, 0.0625 ms, 2 s (no halving: a smoke
test).
"""

from drake_osc.thesis import contact_convergence as C
from drake_osc.thesis.report import write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, run_specs
from drake_osc.run import metrics as M

SCENARIO = "ch8_oc_damping"
# the other contact scenarios: the defaults and the softest drives only
OTHER_SCENARIOS = ("ch8_bd_damping", "ch9_adaptive")
STEPS_MS = (0.25, 0.125, 0.0625, 0.03125)
QUICK_STEPS_MS = (0.0625,)
QUICK_DURATION_S = 2.0
DRIVE_STIFFNESSES = (1e5, 3e4)  # N m/rad, joints 1–3
DRIVE_DAMPING = 20.0  # N m s/rad: ζ ≈ 0.03–0.05 of the drive modes

# A soft tip on a rigid sensor, as scenario overrides: the SDF's tip (μ 1.0
# against the surface's 0.2, i.e. 1/3 at the contact, and Drake's default
# tip stiffness in series with a 1e6 N/m surface: about 5.6e5 N/m) and no
# axial spring in the sensor: the station's earlier, softer contact.
SOFT_TIP_CONTACT = (
    "station.surface.stiffness_N_per_m=1e6",
    "station.surface.tip_point_stiffness_N_per_m=null",
    "station.surface.tip_friction_coefficient=1.0",
    "station.force_sensor.axial_stiffness_N_per_m=null",
    "station.force_sensor.axial_damping_N_s_per_m=0.0",
)


def _drives(stiffness):
    k, c = [stiffness] * 3 + [0.0] * 3, [DRIVE_DAMPING] * 3 + [0.0] * 3
    return (f"station.joint_drives.stiffness_Nm_per_rad={k}",
            f"station.joint_drives.damping_Nm_s_per_rad={c}")


# name -> (what it is, the scenario overrides)
VARIANTS = {
    "defaults": ("the station's contact defaults", ()),
    "soft_tip": ("soft tip, rigid sensor (tip μ 1.0, ~5.6e5 N/m)",
                 SOFT_TIP_CONTACT),
    "rigid_sensor": ("defaults, rigid sensor",
                     ("station.force_sensor.axial_stiffness_N_per_m=null",)),
    "contact_1e6": ("defaults, a 1e6 N/m contact (2e6 + 2e6)",
                    ("station.surface.stiffness_N_per_m=2e6",
                     "station.surface.tip_point_stiffness_N_per_m=2e6")),
    "mu0": ("defaults, no tip friction",
            ("station.surface.friction_coefficient=0.0",)),
    **{f"drives_{k:g}": (f"defaults + compliant drives 1–3, {k:g} N m/rad",
                         _drives(k)) for k in DRIVE_STIFFNESSES},
}
QUICK_VARIANTS = ("defaults", "soft_tip")
FIGURES = ("fraction_in_contact", "force_mean_N", "force_std_N",
           "force_min_N", "contact_losses", "impact_error_x_mm",
           "impact_error_y_mm")


def _label(scenario, variant, step_ms):
    return f"{scenario}__{variant}_{step_ms * 1e3:g}us"


def plan(quick):
    """[(scenario, variant)]: every variant on SCENARIO, and the defaults
    and the softest drives on OTHER_SCENARIOS (none when quick)."""
    if quick:
        return [(SCENARIO, v) for v in QUICK_VARIANTS]
    softest = f"drives_{DRIVE_STIFFNESSES[-1]:g}"
    return ([(SCENARIO, v) for v in VARIANTS]
            + [(s, v) for s in OTHER_SCENARIOS for v in ("defaults", softest)])


def _spec(scenario, variant, step_ms, duration):
    return RunSpec(_label(scenario, variant, step_ms), scenario,
                   [*FAST_PATH, f"duration_s={duration}",
                    f"station.plant_time_step_s={step_ms * 1e-3:.10g}",
                    "station.discrete_contact_approximation="
                    f"{C.DEFAULT_APPROXIMATION}",
                    *VARIANTS[variant][1]])


def judged_steps(scenarios, steps):
    """{scenario: the step [ms] it is judged at}: its own plant step, which
    must be one of `steps` (the same for every variant of it)."""
    judged = {s: C.plant_step_ms(s) for s in scenarios}
    for scenario, step in judged.items():
        if step not in steps:
            raise ValueError(f"{scenario}: its plant step {step:g} ms is not "
                             f"among the steps run ({steps}): add it")
    return judged


def compliance_judgements(rows):
    """The rules on the rows (each {"scenario", "variant", "step_ms",
    "judged", "status", "fraction_in_contact", ...}), for every variant
    alike: {"held": {(scenario, variant): True/False/None at the judged
    step}, "defaults": {scenario: the defaults' verdict}, "changed":
    [(scenario, variant)] whose verdict differs from the defaults' (a
    failed run counts as changed), "halving": {(scenario, variant): (verdict
    at the judged step h, at h/2)} where h/2 was run, "text": {(scenario,
    variant): "at h ms: in contact x %, n contact losses" at the judged
    step}}."""
    by_key = {(r["scenario"], r["variant"], r["step_ms"]): r for r in rows}
    judged = {(r["scenario"], r["variant"]): r for r in rows if r["judged"]}
    held = {k: C.holds_contact(r) for k, r in judged.items()}
    defaults = {s: held[(s, v)] for s, v in held if v == "defaults"}
    changed = [(s, v) for (s, v), h in held.items() if v != "defaults"
               and s in defaults and (h is None or h != defaults[s])]
    halving = {}
    for (s, v), r in judged.items():
        half = by_key.get((s, v, r["step_ms"] / 2))
        if half is not None:
            halving[(s, v)] = (held[(s, v)], C.holds_contact(half))
    text = {k: f"at {r['step_ms']:g} ms: {C.contact_text(r)}"
            for k, r in judged.items()}
    return {"held": held, "defaults": defaults, "changed": changed,
            "halving": halving, "text": text}


def _name(scenario, variant):
    """A variant as the report names it: the scenario for the defaults, the
    variant's description (after the scenario's name off SCENARIO)."""
    if variant == "defaults":
        return scenario
    return (f"{scenario}: " if scenario != SCENARIO else "") + \
        VARIANTS[variant][0]


def _count(n, noun):
    return f"{n} {noun}{'' if n == 1 else 's'}"


def compliance_claims(rows):
    """The sweep's claims, from compliance_judgements: the defaults hold the
    contact on every scenario run; no variant changes the defaults' verdict
    on its scenario; every verdict survives halving the step."""
    j = compliance_judgements(rows)
    claims = [{
        "claim": "with the station's contact defaults the tool holds the "
                 f"contact (in contact ≥ {C.percent(C.HOLDS_CONTACT_FRACTION)} "
                 "at the scenario's plant step)",
        "simulation": "; ".join(f"{s}: {j['text'][(s, 'defaults')]}"
                                for s in j["defaults"]) or "not run",
        "confirmed": bool(j["defaults"]) and all(
            h is True for h in j["defaults"].values())}]
    others = [k for k in j["held"] if k[1] != "defaults"]
    claims.append({
        "claim": "no compliance of the set-up changes whether the contact is "
                 "held (each variant's verdict = the defaults')",
        "simulation": ("changed: " + "; ".join(
            f"{_name(*k)}: {j['text'][k]}" for k in j["changed"])
            if j["changed"] else "none changed")
        + f" ({_count(len(others), 'variant')})",
        "confirmed": bool(others) and not j["changed"]})
    flipped = [k for k, (a, b) in j["halving"].items() if a != b]
    claims.append({
        "claim": "every verdict survives halving the plant step (h → h/2 "
                 "at the judged step)",
        "simulation": (("changed: " + ", ".join(_name(*k) for k in flipped))
                       if flipped else "none changed")
        + f" ({_count(len(j['halving']), 'variant')} halved)",
        "confirmed": bool(j["halving"]) and not flipped})
    return claims


def compliance_sentences(rows):
    """The findings in words, one sentence per judgement, each chosen by
    its rule (compliance_judgements); [] without judged rows."""
    j = compliance_judgements(rows)
    if not j["held"]:
        return []
    hold = [s for s, h in j["defaults"].items() if h]
    lose = [s for s, h in j["defaults"].items() if not h]

    def listing(keys):
        return ", ".join(f"{_name(*k)} ({j['text'][k]})" for k in keys)
    sentences = []
    if j["defaults"]:
        if hold and lose:
            sentences.append(
                "With the station's contact defaults the tool holds the "
                f"contact on {listing([(s, 'defaults') for s in hold])} but "
                f"not on {listing([(s, 'defaults') for s in lose])}.")
        else:
            sentences.append(
                "With the station's contact defaults the tool "
                + ("holds" if hold else "does not hold") + " the contact: "
                + listing([(s, "defaults") for s in j["defaults"]]) + ".")
    others = [k for k in j["held"] if k[1] != "defaults"]
    if others:
        unchanged = [k for k in others if k not in j["changed"]]
        if j["changed"]:
            sentences.append(
                ("These compliances change" if len(j["changed"]) > 1 else
                 "This compliance changes") + " the verdict: "
                + listing(j["changed"]) + (
                    "; the others do not: " + listing(unchanged)
                    if unchanged else "") + ".")
        else:
            sentences.append("No compliance changes the verdict: "
                             + listing(others) + ".")
    if j["halving"]:
        flipped = [k for k, (a, b) in j["halving"].items() if a != b]
        if flipped:
            sentences.append("Halving the plant step changes the verdict of "
                             + ", ".join(_name(*k) for k in flipped)
                             + ": the judged step is not converged there.")
        else:
            sentences.append("Halving the plant step changes no verdict ("
                             f"{_count(len(j['halving']), 'variant')}).")
    return sentences


def run(out_dir, *, quick=False, progress=None):
    """The compliance sweep (module doc)."""
    steps = QUICK_STEPS_MS if quick else STEPS_MS
    duration = QUICK_DURATION_S if quick else C.DURATION_S
    runs = plan(quick)
    judged = judged_steps(dict.fromkeys(s for s, _ in runs), steps)
    rows = []
    for scenario, variant in runs:
        figures = {}
        for step in steps:
            spec = _spec(scenario, variant, step, duration)
            result = run_specs([spec], out_dir, quick=quick,
                               progress=progress)[spec.label]
            figures[step] = C.run_figures(result)
            del result
        for step in steps:
            f = figures[step]
            half = step / 2
            converged = (C.figures_converged(f, figures[half])
                         if half in figures else None)
            rows.append({
                "scenario": scenario, "variant": variant, "step_ms": step,
                "judged": step == judged[scenario], "status": f["status"],
                "contact": f.get("contact"),
                **{k: f.get(k) for k in FIGURES},
                "wall_s_per_sim_s": f.get("wall_s_per_sim_s"),
                "converged": None if converged is None else converged[0],
                "failed": None if converged is None else converged[1]})
    claims = compliance_claims(rows)
    sentences = compliance_sentences(rows)
    lines = _table(rows, duration, quick) + ["", " ".join(sentences)]
    summary = {"quick": quick, "duration_s": duration, "rows": rows,
               "judged_step_ms": judged, "claims": claims,
               "sentences": sentences,
               "readme": {"title": "contact_compliance: the compliances of "
                                   "a real set-up",
                          "lines": lines}}
    lines = ["# Contact compliance", "", *lines, "",
             "| claim | simulation | confirmed |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |" for c in claims]
    write_results(out_dir, lines, summary)
    return summary


def _table(rows, duration, quick):
    lines = [f"Point contact, {C.DEFAULT_APPROXIMATION}, {duration:g} s"
             + (" (**quick runs**: a smoke test)" if quick else "")
             + "; contact and force figures at the plant step from "
             f"{M.SETTLED_AFTER_IMPACT_S:g} s after the impact; judged (*): "
             "the scenario's own plant step, where a run holds the contact "
             f"when in contact ≥ {C.percent(C.HOLDS_CONTACT_FRACTION)}; "
             "converged: h → h/2 by the halving rule (the figures outside "
             "it).", "",
             "| scenario | variant | h [ms] | status | in contact | mean [N] "
             "| std [N] | min [N] | contact losses | e_x, e_y at impact [mm] "
             "| h → h/2 converged | cost [s/s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def n(value, digits=1):
        return "–" if value is None else f"{value:.{digits}f}"
    for r in rows:
        converged = ("—" if r["converged"] is None else "yes"
                     if r["converged"] else "no: " + ", ".join(r["failed"]))
        lines.append(
            f"| {r['scenario']} | {VARIANTS[r['variant']][0]} | "
            f"{r['step_ms']:g}{' *' if r['judged'] else ''} | "
            f"{r['status']} | {C.percent(r['fraction_in_contact'])} | "
            f"{n(r['force_mean_N'])} | {n(r['force_std_N'])} "
            f"| {n(r['force_min_N'], 0)} | "
            f"{n(r['contact_losses'], 0)} | {n(r['impact_error_x_mm'], 2)}, "
            f"{n(r['impact_error_y_mm'], 2)} | {converged} | "
            f"{n(r['wall_s_per_sim_s'], 2)} |")
    return lines
