"""Issue 12, item 4: the map of Fig. 8.3, when is damping control needed?

    drake-osc experiment impact_map [--quick] [--out DIR]

The thesis (Fig. 8.3) shows the ch. 8 robot unstable on impact without
damping control. Here: the guarded approach and the hold of the ch. 8 loop
(trajectory !Hold, so no sliding follows the impact) over the approach speed
(controller.approach_speed_m_per_s, SPEEDS_MM_S) × the surface's point-contact
stiffness (STIFFNESSES_N_PER_M; the tip's own stiffness set to TIP_STIFFNESS
so that the contact's is the surface's), with and without damping control
(controller.damping_enabled), for the observed velocity (ch8_oc_damping) and
the filtered one (ch8_bd_damping), at the scenarios' 0.25 ms plant step. Each
run lasts until HOLD_AFTER_IMPACT_S after the expected impact and is
classified (classify): "divergence" (the run is unstable), "bouncing (n)"
(n contact losses after the impact, metrics.contact_episode_figures),
"bounded" (in contact from the impact on), "no contact".

The runs are local (experiments.runs), like the other experiments': the
sweep engine's rows hold the run metrics, which do not count contact losses.
Quick: observed velocity, 100 mm/s, 1e6 N/m, with and without damping.
"""

import numpy as np

from drake_osc.experiments.report import write_results
from drake_osc.experiments.runs import RunSpec, run_specs
from drake_osc.loops import metrics as M
from drake_osc.loops.force_motion import desired_force_W

VELOCITY_SCENARIOS = {"observed": "ch8_oc_damping",
                      "filtered": "ch8_bd_damping"}
SPEEDS_MM_S = (5.0, 10.0, 30.0, 100.0)
STIFFNESSES_N_PER_M = (1e4, 1e5, 1e6, 1e7)
TIP_STIFFNESS = 1e9  # k = k_s k_tip / (k_s + k_tip) ≈ k_s within 1 %
# start pose to surface, an upper bound (impact at 0.58 s at 10 mm/s)
APPROACH_GAP_M = 0.006
HOLD_AFTER_IMPACT_S = 1.5
QUICK = {"velocities": ("observed",), "speeds": (100.0,),
         "stiffnesses": (1e6,)}


def classify(status, contact, contact_losses):
    """The map's class of one run: "divergence" for an unstable run, the
    status for another failure, "no contact", "bouncing (n)" for n ≥ 1
    contact losses after the impact, else "bounded"."""
    if status == "unstable":
        return "divergence"
    if status != "ok":
        return status
    if not contact:
        return "no contact"
    if contact_losses >= 1:
        return f"bouncing ({contact_losses})"
    return "bounded"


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
                       f"duration_s={duration_s(speed)}",
                       "trajectory=!Hold {}",
                       "metrics.error_window_s=[0.0, -1.0]",
                       f"controller.approach_speed_m_per_s={speed * 1e-3:g}",
                       f"controller.damping_enabled={str(damping).lower()}",
                       f"station.surface.stiffness_N_per_m={stiffness:g}",
                       f"station.surface.tip_point_stiffness_N_per_m="
                       f"{TIP_STIFFNESS:g}"])


def run_class(result):
    """{"class", "contact_losses", "impact_peak_N", "force_min_N", "status"}
    of one run."""
    m = result.metrics
    entry = {"status": m["status"]}
    t, f_W = result.logs.get("cheat.f_contact_W", (np.zeros(0), None))
    contact, losses = False, 0
    if t.size:
        config = result.loop.parts.scenario.controller
        force = M.contact_force_figures(t, f_W[2],
                                        desired_force_W(config, t)[2])
        contact = force.get("contact", False)
        if contact:
            losses = M.contact_episode_figures(
                t, f_W[2], force["impact_time_s"])["contact_losses"]
            entry.update(impact_time_s=force["impact_time_s"],
                         impact_peak_N=force["force_impact_peak_N"],
                         force_min_N=float(np.min(f_W[2])))
    entry.update(contact=bool(contact), contact_losses=int(losses),
                 **{"class": classify(m["status"], contact, losses)})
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
    summary = {"quick": quick, "cells": cells, "claims": map_claims(cells)}
    lines = [f"# Fig. 8.3's map: when is damping control needed?"
             f"{' (quick runs)' if quick else ''}", "",
             "Guarded approach at the speed, then hold (no sliding), point "
             "contact of the given stiffness (tip stiffness "
             f"{TIP_STIFFNESS:g} N/m in series), plant step 0.25 ms. Each "
             "cell: the class (bounded / bouncing (contact losses after the "
             "impact) / divergence) and the impact peak [N].", ""]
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
                                             if peak is not None else ""))
                lines.append(f"| {stiffness:.0e} | " + " | ".join(row) + " |")
            lines.append("")
    lines += ["| claim | simulation | confirmed |", "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |"
              for c in summary["claims"]]
    write_results(out_dir, lines, summary)
    return summary


PERSISTENT_LOSSES = 5  # "keeps bouncing": at least this many contact losses
SETTLED_LOSSES = 1  # "settles": at most one hop


def _losses(cell):
    return np.inf if cell["class"] == "divergence" else cell["contact_losses"]


def map_claims(cells):
    """Fig. 8.3's claim on the map: somewhere on it, without damping control
    the impact diverges or keeps bouncing (≥ PERSISTENT_LOSSES contact
    losses) where with it (same velocity source, speed and stiffness) the
    contact settles (ok, ≤ SETTLED_LOSSES). The simulation column lists
    those cells, or says there are none, and counts the cells where damping
    control reduces / increases the contact losses."""
    helped, fewer, more, pairs = [], 0, 0, 0
    for c in cells.values():
        if c["damping"]:
            continue
        with_damping = cells.get(_label(c["velocity"], c["speed_mm_s"],
                                        c["stiffness_N_per_m"], True))
        if with_damping is None:
            continue
        off, on = _losses(c), _losses(with_damping)
        pairs += 1
        fewer += on < off
        more += on > off
        if (off >= PERSISTENT_LOSSES and with_damping["status"] == "ok"
                and on <= SETTLED_LOSSES):
            helped.append(f"{c['velocity']} {c['speed_mm_s']:g} mm/s "
                          f"{c['stiffness_N_per_m']:.0e} N/m: {c['class']} "
                          f"→ {with_damping['class']}")
    counts = (f"damping control: fewer contact losses in {fewer}, more in "
              f"{more} of {pairs} cells")
    return [{"claim": "without damping control the impact diverges or keeps "
                      f"bouncing (≥ {PERSISTENT_LOSSES} contact losses) "
                      "where with it the contact settles (≤ "
                      f"{SETTLED_LOSSES}) (Fig. 8.3)",
             "simulation": ("; ".join(helped) if helped else
                            "no such cell") + f"; {counts}",
             "confirmed": bool(helped)}]
