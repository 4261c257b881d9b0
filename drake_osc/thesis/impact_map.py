"""Issue 12, item 4, for the corrected ch. 8 force controller: the map of
Fig. 8.3 — is damping control needed, and where?

    drake-osc experiment impact_map [--quick] [--out DIR]

The thesis (Fig. 8.3) shows the ch. 8 robot unstable on impact without
damping control. Here: the guarded approach and the hold of the ch. 8 loop
(trajectory !Hold, so no sliding follows the impact) over the approach speed
(controller.approach_speed_m_per_s, SPEEDS_MM_S) × the surface's point-contact
stiffness (STIFFNESSES_N_PER_M; the tip's own stiffness set to TIP_STIFFNESS
so that the contact's is the surface's), with and without damping control
(controller.damping_enabled=true/false, always passed: the controller's
default is off, the thesis scenarios set it), for the observed velocity
(ch8_oc_damping) and the filtered one (ch8_bd_damping), at the scenarios' own
plant step. Each run lasts until HOLD_AFTER_IMPACT_S after the expected
impact.

Per cell (run_class), from the true contact force at the plant step
(metrics.contact_force_log, metrics.contact_force_figures): the impact time
and peak; the bounces (contact losses in the first
metrics.SETTLED_AFTER_IMPACT_S after the impact); the fraction in contact
and the contact losses after that; the impact switch's false impacts (exits
from the approach before the first contact: an F/T reading above the
switch's threshold in free motion); and the class (classify): "divergence"
(the run is unstable), "no contact", "held" or "held after n bounces" (the
run holds the contact: contact_convergence.holds_contact), "not held (x %
in contact)".

Damping control is *needed* in a cell where without it the run diverges or
does not hold the contact and with it the contact is held, and *harmful*
where it is the other way round (damping_effects). The claim (Fig. 8.3:
damping control is needed somewhere on the map, map_claims) and the
sentences of the report (map_sentences) are computed from the cells.

The runs are local (thesis.runs), like the other experiments': the
sweep engine's rows hold the run metrics, not the switch's log.
Quick: observed velocity, 30 mm/s, 1e6 N/m, with and without damping.
"""

import numpy as np

from drake_osc.thesis import contact_convergence as C
from drake_osc.thesis.report import write_results
from drake_osc.thesis.runs import FAST_PATH, RunSpec, run_specs
from drake_osc.run import metrics as M
from drake_osc.run.force_motion import desired_force_W
from drake_osc.systems.impact import APPROACH

VELOCITY_SCENARIOS = {"observed": "ch8_oc_damping",
                      "filtered": "ch8_bd_damping"}
SPEEDS_MM_S = (5.0, 10.0, 30.0, 100.0)
STIFFNESSES_N_PER_M = (1e4, 1e5, 1e6, 1e7)
TIP_STIFFNESS = 1e9  # k = k_s k_tip / (k_s + k_tip) ≈ k_s within 1 %
# start pose to surface, an upper bound (impact at 0.58 s at 10 mm/s)
APPROACH_GAP_M = 0.006
HOLD_AFTER_IMPACT_S = 1.5
QUICK = {"velocities": ("observed",), "speeds": (30.0,),
         "stiffnesses": (1e6,)}


def classify(status, contact, fraction_in_contact, bounces):
    """The map's class of one run: "divergence" for an unstable run, the
    status for another failure, "no contact", "too short" without a
    settled window, "held" / "held after n bounces" when the contact is
    held (contact_convergence.holds_contact on fraction_in_contact), else
    "not held (x % in contact)"."""
    if status == "unstable":
        return "divergence"
    if status != "ok":
        return status
    if not contact:
        return "no contact"
    held = C.holds_contact({"status": status, "contact": contact,
                            "fraction_in_contact": fraction_in_contact})
    if held is None:
        return "too short"
    if not held:
        return f"not held ({100 * fraction_in_contact:.0f} % in contact)"
    if bounces:
        return f"held after {bounces} bounce{'' if bounces == 1 else 's'}"
    return "held"


def holds(cell):
    """Whether a cell's class is a held contact."""
    return cell["class"].startswith("held")


def duration_s(speed_mm_s):
    """Approach (at most APPROACH_GAP_M at the speed, plus 1 s of margin)
    and the hold after the impact."""
    return round(1.0 + APPROACH_GAP_M / (speed_mm_s * 1e-3)
                 + HOLD_AFTER_IMPACT_S, 3)


def _label(velocity, speed, stiffness, damping):
    return (f"{velocity}_{speed:g}mm_s_k{stiffness:.0e}_"
            f"{'damping' if damping else 'no_damping'}")


def _spec(velocity, speed, stiffness, damping):
    return RunSpec(_label(velocity, speed, stiffness, damping),
                   VELOCITY_SCENARIOS[velocity], [
                       *FAST_PATH, f"duration_s={duration_s(speed)}",
                       "trajectory=!Hold {}",
                       "metrics.error_window_s=[0.0, -1.0]",
                       f"controller.approach_speed_m_per_s={speed * 1e-3:g}",
                       f"controller.damping_enabled={str(damping).lower()}",
                       f"station.surface.stiffness_N_per_m={stiffness:g}",
                       f"station.surface.tip_point_stiffness_N_per_m="
                       f"{TIP_STIFFNESS:g}"])


def false_impacts(switch_times, modes, t_contact):
    """How often the switch left the approach (APPROACH → another mode)
    before the first true contact at t_contact (None: never touched)."""
    modes = np.asarray(modes, dtype=float)
    leaves = np.flatnonzero((modes[:-1] == APPROACH) & (modes[1:] != APPROACH))
    times = np.asarray(switch_times)[leaves + 1]
    return int(np.sum(times < (np.inf if t_contact is None else t_contact)))


def run_class(result):
    """{"status", "contact", "class", "bounces", "fraction_in_contact",
    "contact_losses", "false_impacts", "impact_time_s", "impact_peak_N",
    "force_min_N"} of one run (module doc)."""
    m = result.metrics
    entry = {"status": m["status"]}
    t, f_W = M.contact_force_log(result.logs) or (np.zeros(0), None)
    contact, bounces, fraction, t_impact = False, 0, None, None
    if t.size:
        config = result.loop.parts.scenario.controller
        force = M.contact_force_figures(t, f_W[2],
                                        desired_force_W(config, t)[2])
        contact = force.get("contact", False)
        if contact:
            t_impact = force["impact_time_s"]
            first = (t >= t_impact - 1e-9) & (
                t < t_impact + M.SETTLED_AFTER_IMPACT_S - 1e-9)
            bounces = M.contact_episode_figures(
                t[first], f_W[2][first], t_impact)["contact_losses"]
            fraction = force.get("fraction_in_contact")
            entry.update(impact_time_s=t_impact,
                         impact_peak_N=force["force_impact_peak_N"],
                         force_min_N=float(np.min(f_W[2])),
                         contact_losses=force.get("contact_losses"))
    switch = M.switch_mode_log(result.logs)
    if switch is not None:
        t_s, modes = switch
        entry["false_impacts"] = false_impacts(t_s, modes[0], t_impact)
    entry.update(contact=bool(contact), bounces=int(bounces),
                 fraction_in_contact=fraction,
                 **{"class": classify(m["status"], contact, fraction,
                                      bounces)})
    return entry


def run(out_dir, *, quick=False, progress=None):
    """Fig. 8.3's map: approach speed × surface stiffness, with and without
    damping control, observed and filtered velocity (module doc)."""
    grid = QUICK if quick else {"velocities": tuple(VELOCITY_SCENARIOS),
                                "speeds": SPEEDS_MM_S,
                                "stiffnesses": STIFFNESSES_N_PER_M}
    cells = {}
    for velocity in grid["velocities"]:
        for damping in (True, False):
            for stiffness in grid["stiffnesses"]:
                for speed in grid["speeds"]:
                    spec = _spec(velocity, speed, stiffness, damping)
                    result = run_specs([spec], out_dir, quick=quick,
                                       progress=progress)[spec.label]
                    cells[spec.label] = {
                        "velocity": velocity, "damping": damping,
                        "stiffness_N_per_m": stiffness, "speed_mm_s": speed,
                        **run_class(result)}
                    del result
    sentences = map_sentences(cells)
    summary = {"quick": quick, "cells": cells, "claims": map_claims(cells),
               "sentences": sentences}
    steps = ", ".join(f"{v} {C.plant_step_ms(VELOCITY_SCENARIOS[v]):g} ms"
                      for v in grid["velocities"])
    lines = [f"# Fig. 8.3's map: is damping control needed, and where?"
             f"{' (quick runs)' if quick else ''}", "",
             "Guarded approach at the speed, then hold (no sliding), point "
             "contact of the given stiffness (tip stiffness "
             f"{TIP_STIFFNESS:g} N/m in series), plant step: {steps}. Each "
             "cell: the class (held: in contact ≥ "
             f"{C.percent(C.HOLDS_CONTACT_FRACTION)} from "
             f"{M.SETTLED_AFTER_IMPACT_S:g} s after the impact; bounces: "
             "contact losses before that), the impact peak [N] and the "
             "switch's false impacts (left the approach before any contact), "
             "if any.", ""]
    speeds = grid["speeds"]
    for velocity in grid["velocities"]:
        for damping in (True, False):
            lines += [f"## {velocity} velocity, "
                      f"{'with' if damping else 'without'} damping control",
                      "", "| stiffness [N/m] | " + " | ".join(
                          f"{s:g} mm/s" for s in speeds) + " |",
                      "|---|" + "---|" * len(speeds)]
            for stiffness in grid["stiffnesses"]:
                row = []
                for speed in speeds:
                    c = cells[_label(velocity, speed, stiffness, damping)]
                    peak = c.get("impact_peak_N")
                    row.append(c["class"] + (f", {peak:.0f} N"
                                             if peak is not None else "")
                               + (f", {c['false_impacts']} false impacts"
                                  if c.get("false_impacts") else ""))
                lines.append(f"| {stiffness:.0e} | " + " | ".join(row) + " |")
            lines.append("")
    lines += [" ".join(sentences), ""]
    lines += ["| claim | simulation | confirmed |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |"
              for c in summary["claims"]]
    write_results(out_dir, lines, summary)
    return summary


def _where(cell):
    return (f"{cell['velocity']} {cell['speed_mm_s']:g} mm/s "
            f"{cell['stiffness_N_per_m']:.0e} N/m")


def damping_effects(cells):
    """The cells paired by (velocity, speed, stiffness), with and without
    damping control: {"pairs": [(without, with)], "needed": [...],
    "harmful": [...], "both": [...], "neither": [...], "fewer_bounces",
    "more_bounces", "same_bounces": [...]} (lists of pairs). Needed: without
    damping the run diverges or does not hold the contact, with it the
    contact is held; harmful: the other way round; the bounces are compared
    where both runs touched the surface."""
    effects = {k: [] for k in ("pairs", "needed", "harmful", "both",
                               "neither", "fewer_bounces", "more_bounces",
                               "same_bounces")}
    for off in cells.values():
        if off["damping"]:
            continue
        on = cells.get(_label(off["velocity"], off["speed_mm_s"],
                              off["stiffness_N_per_m"], True))
        if on is None:
            continue
        pair = (off, on)
        effects["pairs"].append(pair)
        effects[{(False, True): "needed", (True, False): "harmful",
                 (True, True): "both", (False, False): "neither"}[
                     (holds(off), holds(on))]].append(pair)
        if off.get("contact") and on.get("contact"):
            effects["fewer_bounces" if on["bounces"] < off["bounces"] else
                    "more_bounces" if on["bounces"] > off["bounces"] else
                    "same_bounces"].append(pair)
    return effects


def _pairs_text(pairs):
    return "; ".join(f"{_where(off)}: {off['class']} → {on['class']}"
                     for off, on in pairs)


def map_claims(cells):
    """Fig. 8.3's claim on the map: somewhere on it damping control is
    needed (damping_effects). The simulation column lists those cells and
    the ones where it is harmful."""
    e = damping_effects(cells)
    n = len(e["pairs"])
    return [{"claim": "without damping control the impact diverges or the "
                      "contact is not held where with it the contact is held "
                      "(Fig. 8.3: damping control is needed)",
             "simulation": (f"needed in {len(e['needed'])} of {n} cells"
                            + (f" ({_pairs_text(e['needed'])})"
                               if e["needed"] else "")
                            + f"; harmful in {len(e['harmful'])}"
                            + (f" ({_pairs_text(e['harmful'])})"
                               if e["harmful"] else "")),
             "confirmed": bool(e["needed"])}]


def map_sentences(cells):
    """The map's findings, each sentence chosen by a rule on the cells:
    where damping control is needed or harmful, how it changes the impact's
    bounces, and whether the switch fired before any contact."""
    e = damping_effects(cells)
    n = len(e["pairs"])
    if not n:
        return []
    arrow = "without → with damping control"
    if e["needed"] and e["harmful"]:
        first = ("It depends on the cell: damping control is needed in "
                 f"{len(e['needed'])} of {n} cells ({arrow}: "
                 f"{_pairs_text(e['needed'])}) and loses the contact in "
                 f"{len(e['harmful'])} ({_pairs_text(e['harmful'])}).")
    elif e["needed"]:
        first = (f"Damping control is needed in {len(e['needed'])} of {n} "
                 f"cells ({arrow}: {_pairs_text(e['needed'])}), and "
                 "harmful in none.")
    elif e["harmful"]:
        first = ("Damping control is needed nowhere on the map, and it "
                 f"loses the contact in {len(e['harmful'])} of {n} cells "
                 f"({arrow}: {_pairs_text(e['harmful'])}).")
    else:
        first = ("Damping control changes nowhere whether the contact is "
                 f"held: held with and without it in {len(e['both'])} of "
                 f"{n} cells, in neither in {len(e['neither'])}.")
    sentences = [first]
    compared = (len(e["fewer_bounces"]) + len(e["more_bounces"])
                + len(e["same_bounces"]))
    if compared:
        sentences.append(
            f"With damping control the impact bounces less in "
            f"{len(e['fewer_bounces'])}, more in {len(e['more_bounces'])} "
            f"and as often in {len(e['same_bounces'])} of {compared} cells "
            f"(contact losses in the first {M.SETTLED_AFTER_IMPACT_S:g} s "
            "after the impact).")
    false = [c for c in cells.values() if c.get("false_impacts")]
    if false:
        sentences.append(
            "The switch left the approach before any contact (an F/T "
            "reading above its threshold in free motion) in "
            + "; ".join(f"{_where(c)} "
                        f"{'with' if c['damping'] else 'without'} damping "
                        f"({c['false_impacts']}×, {c['class']})"
                        for c in false) + ".")
    elif any("false_impacts" in c for c in cells.values()):
        sentences.append("The switch never left the approach before the "
                         "contact.")
    return sentences
