"""Issue 20, item 3: the contact approximations' gliding, and the map of the
friction–pitch coupling.

    drake-osc experiment contact_modes [--quick] [--out DIR]

A. The gliding of `similar`. Drake documents that its `similar` and `sap`
approximations "glide" in sliding contact by an amount of the order of the
time step, and that `lagged` does not. In the solver's normal law (Drake's
SapHuntCrossleyConstraint) the step's normal impulse is

    lagged:  f = k (x₀ − h v_n)(1 − d v_n)₊
    similar: f = k (x₀ − h z)(1 − d z)₊,   z = v_n − μ ‖v_t‖

(x₀ the penetration at the step's start, v_n the separation speed and v_t
the slip velocity at its end, k and d the point contact's stiffness and
Hunt–Crossley dissipation): with `similar` a sliding tip carries the force
of a penetration deeper by μ h ‖v_t‖ than the one it has, i.e. it rides
that much higher than the contact law puts it for its force. Runs:
ch8_oc_damping (the scenario as shipped) with
station.discrete_contact_approximation ∈ GLIDE_APPROXIMATIONS, the Coulomb
coefficient station.surface.friction_coefficient ∈ GLIDE_MUS and the plant
step ∈ GLIDE_STEPS_MS, GLIDE_DURATION_S each. The tip is probed at every
plant step (TipContactProbe: the tip–surface signed distance from the scene
graph, and the plant's own contact results; build_probed_loop adds it to
the scenario's loop), and per run, from SETTLED_AFTER_IMPACT_S after the
impact (glide_figures):
  * the fraction of plant steps in contact (metrics.in_contact, the one
    definition, on the plant-rate contact force);
  * the lift: over the in-contact steps, the mean of
        lift = f / (k (1 − d v_n)) − (x₀ − h v_n),
    how much higher the tip ends the step than the physical (and `lagged`)
    contact law puts it for the force f it carries; the prediction μ h ‖v_t‖
    with the measured slip speed (the same steps), and their ratio;
  * the share of in-contact steps that end with the tip above the surface
    (x₀ − h v_n < 0) while it still pushes: the glide seen without any
    contact law;
  * the tip's mean height above the surface while out of contact (signed
    distance), against the same μ h v_t.
The rules (GLIDE_RATIO_RANGE, LAGGED_LIFT_SHARE, HOP_RATIO_RANGE,
CONTACT_FRACTION_MARGIN) are fixed here, before the runs.

B. The friction–pitch coupling. With `lagged`: ch8_oc_damping with μ ∈
COUPLING_MUS for COUPLING_DURATION_S (the impact and one circle), and at
VARIANT_MU the variants VARIANTS (what the controller's configuration can
change). Per run (coupling_figures), from SETTLED_AFTER_IMPACT_S after the
impact: the in-contact fraction, contact losses, force mean / std / min, the
same per sector of the sliding direction of the circle
(contact_convergence.direction_bins), the dominant frequency of f_z (above
FREQUENCY_FLOOR_HZ; over the steady window and over the worst sector's
longest stretch) and of the rotational command controller.F_command[3:]
(its most active axis). The linear model (analysis.force_loop,
arm_axes="all", with the tip's sliding friction in each sector's central
direction; model_by_direction): the spectral radius and dominant mode of
the force/motion loop per sector, compared with the simulation: whether its
ranking of the sectors follows the simulated one (rank correlation ≥
MODEL_RANK_CORRELATION; on the out-of-contact fraction where a sector loses
contact, else on the force's std), and whether its mode's frequency at the
worst sector is the simulated one (within FREQUENCY_MATCH).

Post hoc (added after the first full run; the rules above unchanged): the
windows hold two regimes of the impact switch (systems.impact): force/motion
control, and the impact phase's approach–damping hops (a lost contact
returns the switch to the approach). mode_figures splits each run's window
by the switch's mode (its 1 ms log held over the plant steps: the first
time in force/motion control, per mode the share, in-contact fraction and
contact losses per second); force_motion_figures repeats study B's figures
over the force/motion samples only, and the model's verdicts are taken on
them too, labelled post hoc, in the report's text only: a rule chosen
after the data is no claim, so claims() judges the pre-planned all-sample
verdicts alone.

Every sentence of results.md that states a finding is chosen by a rule from
the runs' figures (the *_sentence and *_verdict functions;
tests/thesis/test_contact_modes.py flips each on made-up figures).

Quick (tests, CI): two runs per study of QUICK_DURATION_S, figures from
QUICK_SETTLED_AFTER_IMPACT_S after the impact: the pipeline, not a result.
The probed runs of study A are simulated in this process even inside
runs.on_engine (the engine's tasks run the scenario's own loop, without the
probe); study B's go through runs.run_specs.
"""

import os

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.analysis import force_loop as FL
from drake_osc.common.files import write_atomically
from drake_osc.thesis.contact_convergence import (direction_bins,
                                                       dominant_frequency_hz,
                                                       sliding_direction_deg)
from drake_osc.thesis.report import write_results
from drake_osc.thesis.runs import (FAST_PATH, RunSpec, previous_result,
                                   run_specs)
from drake_osc.run import metrics as M
from drake_osc.run import runner
from drake_osc.run.progress import SimulationProgress
from drake_osc.run.scenario import (ScenarioError, build_closed_loop,
                                      load_scenario)
from drake_osc.systems.impact import FORCE_MOTION, MODE_NAMES

SCENARIO = "ch8_oc_damping"

# -- study A: the gliding ------------------------------------------------------
GLIDE_APPROXIMATIONS = ("similar", "lagged")
GLIDE_MUS = (0.1, 0.2, 0.4)
GLIDE_STEPS_MS = (0.25, 0.125)
GLIDE_DURATION_S = 3.0  # impact at ~0.58 s, figures over the last ~1.4 s
QUICK_GLIDE = {"approximations": GLIDE_APPROXIMATIONS, "mus": (0.4,),
               "steps_ms": (0.25,)}

# -- study B: the coupling map -------------------------------------------------
COUPLING_APPROXIMATION = "lagged"
COUPLING_MUS = (0.0, 0.1, 0.2, 0.4, 0.6)
COUPLING_DURATION_S = 7.0  # the impact, 1 s to settle, one 5 s circle
VARIANT_MU = 0.4
# name -> (what it changes, overrides). The first was asked for (the wrist's
# motion gains doubled); the second
# was picked with the linear model before any run (doubling k_s, k_nd of
# the wrist leaves its spectral radius at every direction within 0.002;
# doubling the wrist's observer gain k damps the friction-free wrist mode).
VARIANTS = {
    "wrist_gains_x2": (
        "k_s, k_nd of the rotational axes doubled",
        ["controller.k_nd=[120,120,120,70,70,70]",
         "controller.k_s=[97,97,97,60,60,60]"]),
    "wrist_observer_k_x2": (
        "the observer's gain k of the rotational axes doubled",
        ["controller.k=[108,108,108,64,64,64]"]),
}
QUICK_COUPLING_MUS = (0.0, 0.4)

QUICK_DURATION_S = 1.0
SETTLED_AFTER_IMPACT_S = M.SETTLED_AFTER_IMPACT_S
QUICK_SETTLED_AFTER_IMPACT_S = 0.2
DIRECTION_BINS = 12  # 30° sectors of the sliding direction
FREQUENCY_FLOOR_HZ = 5.0  # above the circle's 0.2 Hz and its harmonics
MIN_STRETCH_S = 0.1  # a sector's stretch shorter than this has no frequency

# -- the judging rules, fixed before the runs ----------------------------------
# "lift ≈ μ h v_t": the measured lift within a factor 2 of the prediction
# (the documented effect is an order of magnitude, O(h), not an identity;
# the dissipation factor (1 + d μ v_t) and the soft norm of v_t move it by a
# few per cent; a factor 2 tells "this is the glide" from "it is not").
GLIDE_RATIO_RANGE = (0.5, 2.0)
# "lagged's ≈ 0": its lift below 10 % of similar's at the same (μ, h).
LAGGED_LIFT_SHARE = 0.10
# The hop while out of contact "is the glide" when its mean height is within
# the same factor 2 of μ h v_t.
HOP_RATIO_RANGE = GLIDE_RATIO_RANGE
# A lift, a height or a ratio needs this many plant steps to be judged
# (50 ms at 0.25 ms): fewer in-contact steps give no figure (NaN).
MIN_CONTACT_STEPS = 200
# Two in-contact fractions differ when they differ by more than 5 points
# (0.05); a run "keeps contact" when in contact ≥ 1 − 0.05 of the time.
CONTACT_FRACTION_MARGIN = 0.05
# A sector "loses contact" when it is out of contact ≥ 5 % of its samples.
LOSS_SECTOR_FRACTION = 0.05
# The model ranks the sectors as the simulation does when the rank
# (Spearman) correlation of its spectral radius with the simulated figure
# over the 12 sectors is ≥ 0.5 (a clear positive association; 12 points).
MODEL_RANK_CORRELATION = 0.5
# The model's mode "is" the simulated vibration when its frequency is within
# 25 % of the simulated dominant frequency (the model is linearized at the
# start pose; contact loss and joint friction are not in it).
FREQUENCY_MATCH = 0.25
# A variant changes the contact when its in-contact fraction moves by more
# than CONTACT_FRACTION_MARGIN, or (both keeping contact) its force std by
# more than 20 %.
VARIANT_STD_CHANGE = 0.20

PROBE_LOG = "probe.tip_contact.plant_rate"
# The probe's output, by row.
PROBE_FIELDS = ("phi_m", "in_pair", "depth_m", "separation_speed_m_per_s",
                "slip_speed_m_per_s", "normal_force_N")
PHI, IN_PAIR, DEPTH, V_N, V_T, F_N = range(len(PROBE_FIELDS))


class TipContactProbe(LeafSystem):
    """Truth probe of the tool tip against the surface (this experiment's
    figures only; no controller sees it).

        φ = signed distance tip sphere – surface at the current state [m]
        and, when the plant's ContactResults hold the tip–surface point pair:
        x₀ (its penetration depth) [m], v_n (separation speed, > 0 apart)
        [m/s], ‖v_t‖ (slip speed) [m/s], f_n (|normal force|) [N]

    Output [φ, in_pair (1 or 0), x₀, v_n, ‖v_t‖, f_n] (PROBE_FIELDS; zeros
    but φ without the pair). No state: computed from its inputs where it is
    evaluated. The plant's discrete step makes the contact results at t_k
    those of the step from the state at t_k (its force, the end-of-step
    velocities), which is also what the station's cheat.f_contact_W reports.

    .. pydrake_system::
        name: TipContactProbe
        input_ports:
        - contact_results
        - query_object
        output_ports:
        - tip_contact
    """

    def __init__(self, plant, tool_body):
        super().__init__()
        self._tool = tool_body.index()
        tips = plant.GetCollisionGeometriesForBody(tool_body)
        surfaces = plant.GetCollisionGeometriesForBody(plant.world_body())
        if len(tips) != 1 or len(surfaces) != 1:
            raise ValueError(
                f"TipContactProbe: needs one collision geometry on the tool "
                f"and one on the world (the surface); found {len(tips)} and "
                f"{len(surfaces)}")
        self._tip, self._surface = tips[0], surfaces[0]
        self._results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._query_port = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject()))
        self._output_port = self.DeclareVectorOutputPort(
            "tip_contact", BasicVector(len(PROBE_FIELDS)), self._Calc)

    def get_input_port_contact_results(self):
        return self._results_port

    def get_input_port_query_object(self):
        return self._query_port

    def get_output_port_tip_contact(self):
        return self._output_port

    def _Calc(self, context, output):
        query = self._query_port.Eval(context)
        value = np.zeros(len(PROBE_FIELDS))
        value[PHI] = query.ComputeSignedDistancePairClosestPoints(
            self._tip, self._surface).distance
        results = self._results_port.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if self._tool in (info.bodyA_index(), info.bodyB_index()):
                pair = info.point_pair()
                value[IN_PAIR] = 1.0
                value[DEPTH] = pair.depth
                value[V_N] = info.separation_speed()
                value[V_T] = info.slip_speed()
                value[F_N] = abs(float(info.contact_force() @ pair.nhat_BA_W))
        output.SetFromVector(value)


def build_probed_loop(scenario):
    """The closed loop of scenario.build_closed_loop plus a TipContactProbe
    logged at the plant step as PROBE_LOG."""
    if not scenario.station.surface.enabled or \
            scenario.station.surface.contact_model != "point":
        raise ScenarioError(
            "contact_modes: the tip probe needs station.surface.enabled = true "
            "and station.surface.contact_model = point")

    def add_probe(builder, parts, systems):
        station = parts.station
        probe = builder.AddNamedSystem(
            "probe", TipContactProbe(station.plant, station.handles.tool_body))
        builder.Connect(station.diagram.GetOutputPort("contact_results"),
                        probe.get_input_port_contact_results())
        builder.Connect(station.diagram.GetOutputPort("query_object"),
                        probe.get_input_port_query_object())
        logger = LogVectorOutput(probe.get_output_port_tip_contact(), builder,
                                 scenario.station.plant_time_step_s)
        logger.set_name(f"log[{PROBE_LOG}]")
        return {PROBE_LOG: logger}

    try:
        return build_closed_loop(scenario, add_probes=add_probe)
    except ScenarioError:
        raise
    except (RuntimeError, ValueError, ArithmeticError) as e:
        raise ScenarioError(" ".join(str(e).split())) from e


def run_probed(spec, out_dir, *, progress=None):
    """Runs one RunSpec with build_probed_loop, as runs.run_specs runs one
    (outputs in out_dir/runs/<label>/; a finished run of the same scenario
    that holds PROBE_LOG is reused); returns its RunResult."""
    scenario = load_scenario(spec.scenario, spec.overrides)
    run_dir = os.path.join(out_dir, "runs", spec.label)
    result = previous_result(run_dir, scenario)
    if result is not None and PROBE_LOG in result.logs:
        if progress:
            progress(f"{spec.label}: reused (finished, scenario unchanged)")
        return result
    if progress:
        progress(f"{spec.label}: {spec.scenario} {' '.join(spec.overrides)}")
    loop = build_probed_loop(scenario)
    bar = SimulationProgress(scenario.duration_s, label=spec.label)
    try:
        result = runner.run_loop(loop, scenario, name=spec.scenario,
                                 progress=bar)
    finally:
        bar.close()
    runner.write_outputs(run_dir, result.metrics, result.logs)
    write_atomically(os.path.join(run_dir, "scenario.yaml"),
                     lambda f: f.write(yaml_dump_typed(scenario)))
    if result.metrics["status"] == "interrupted":
        raise runner.RunInterrupted(f"{spec.label}: {result.metrics['message']}")
    return result


# -- study A: figures ------------------------------------------------------------

def contact_law(surface):
    """(k [N/m], d [s/m]) of the point contact of a SurfaceConfig: the tip's
    and the surface's point stiffness in series, their shared Hunt–Crossley
    dissipation (analysis.force_loop.contact_stiffness)."""
    k, _ = FL.contact_stiffness(surface, 1.0)
    return k, surface.dissipation_s_per_m


def _mean(values):
    values = np.asarray(values, dtype=float)
    return float(np.mean(values)) if values.size else float("nan")


def _ratio(measured, predicted):
    if not (np.isfinite(measured) and np.isfinite(predicted)) or predicted <= 0:
        return float("nan")
    return float(measured / predicted)


def glide_figures(times, probe, f_normal, *, mu, h, k, d, t_from):
    """Study A's figures of one run (module doc) over the samples t ≥
    t_from: probe (PROBE_FIELDS × N) and f_normal (N, the plant-rate contact
    force along the normal) at the plant-rate times; μ, h [s], k [N/m], d
    [s/m] of the run. Lifts and heights in µm, speeds in mm/s; NaN where
    fewer than MIN_CONTACT_STEPS steps are in contact (lift, ratio) or out of
    contact (height)."""
    window = times >= t_from - 1e-9
    touching = M.in_contact(f_normal)
    steps = int(window.sum())
    figures = {"steps": steps,
               "fraction_in_contact": (float(np.mean(touching[window]))
                                       if steps else float("nan"))}
    v_n, damping = probe[V_N], 1.0 - d * probe[V_N]
    used = window & touching & (probe[IN_PAIR] > 0.5) & (damping > 0)
    end_depth = probe[DEPTH] - h * v_n
    lift = probe[F_N] / (k * np.where(damping > 0, damping, 1.0)) - end_depth
    predicted = mu * h * probe[V_T]
    enough = used.sum() >= MIN_CONTACT_STEPS
    figures.update({
        "contact_steps": int(used.sum()),
        "force_in_contact_N": _mean(probe[F_N, used]),
        "slip_speed_mm_s": _mean(probe[V_T, used]) * 1e3,
        "lift_um": _mean(lift[used]) * 1e6 if enough else float("nan"),
        "predicted_lift_um": (_mean(predicted[used]) * 1e6 if enough
                              else float("nan")),
        "share_pushing_from_above": (float(np.mean(end_depth[used] < 0.0))
                                     if enough else float("nan"))})
    figures["lift_ratio"] = _ratio(figures["lift_um"],
                                   figures["predicted_lift_um"])
    apart = window & ~touching
    figures["out_of_contact_steps"] = int(apart.sum())
    figures["height_out_of_contact_um"] = (
        _mean(probe[PHI, apart]) * 1e6 if apart.sum() >= MIN_CONTACT_STEPS
        else float("nan"))
    figures["height_ratio"] = _ratio(figures["height_out_of_contact_um"],
                                     figures["predicted_lift_um"])
    return figures


def mode_at(times, mode_times, modes):
    """The impact switch's mode at `times` (plant rate) from its log
    (mode_times, modes: the 1 ms log): the last logged mode at or before
    each time (the mode the controller acts in until its next tick)."""
    index = np.searchsorted(mode_times, np.asarray(times) + 1e-9,
                            side="right") - 1
    return np.asarray(modes)[np.clip(index, 0, len(mode_times) - 1)]


def mode_figures(times, f_normal, mode, t_from):
    """Post hoc (module doc): the first time in force/motion control over
    the whole run (None: never), and per mode of the switch (MODE_NAMES)
    over t ≥ t_from: its share of the window, the in-contact fraction and
    the contact losses per second of that mode's samples."""
    window = times >= t_from - 1e-9
    touching = M.in_contact(f_normal)
    dt = times[1] - times[0] if times.size > 1 else 0.0
    first = np.flatnonzero(mode == FORCE_MOTION)
    figures = {"first_force_motion_s": (float(times[first[0]]) if first.size
                                        else None), "modes": {}}
    for value, name in MODE_NAMES.items():
        inside = window & (mode == value)
        if not inside.any():
            continue
        lost = touching[:-1] & ~touching[1:] & inside[:-1] & inside[1:]
        figures["modes"][name] = {
            "share": float(inside.sum() / max(window.sum(), 1)),
            "fraction_in_contact": float(np.mean(touching[inside])),
            "contact_losses_per_s": float(lost.sum() / (inside.sum() * dt))}
    lost = touching[:-1] & ~touching[1:] & window[:-1]
    figures["contact_losses_per_s"] = (float(lost.sum() / (window.sum() * dt))
                                       if window.any() else float("nan"))
    return figures


def _mode_log(result, times):
    """The switch's mode at `times`, or None when the run has no mode log."""
    log = M.switch_mode_log(result.logs)
    if log is None or log[0].size == 0:
        return None
    return mode_at(times, log[0], log[1][0])


def run_glide_figures(result, settle_s):
    """glide_figures of a probed RunResult, from settle_s after its impact
    (and, post hoc, its mode_figures); {"status", "message"} only when it
    failed or never touched."""
    m = result.metrics
    figures = {"status": m["status"], "message": m.get("message")}
    if m["status"] != "ok" or PROBE_LOG not in result.logs:
        return figures
    t, f_W = M.contact_force_log(result.logs)
    touching = np.flatnonzero(M.in_contact(f_W[2]))
    if touching.size == 0:
        figures["contact"] = False
        return figures
    scenario = result.loop.parts.scenario
    surface = scenario.station.surface
    k, d = contact_law(surface)
    t_probe, probe = result.logs[PROBE_LOG]
    if t_probe.size != t.size or not np.allclose(t_probe, t):
        raise ValueError(f"{PROBE_LOG}: not at the contact log's times")
    t_impact = float(t[touching[0]])
    figures.update(impact_time_s=t_impact, mu_contact=surface.contact_mu(),
                   **glide_figures(t, probe, f_W[2], mu=surface.contact_mu(),
                                   h=scenario.station.plant_time_step_s,
                                   k=k, d=d, t_from=t_impact + settle_s))
    mode = _mode_log(result, t)
    if mode is not None:
        figures.update(mode_figures(t, f_W[2], mode, t_impact + settle_s))
    return figures


# -- study A: rules and sentences ------------------------------------------------

def _within(value, bounds):
    return bool(np.isfinite(value) and bounds[0] <= value <= bounds[1])


def _pct(x):
    return "–" if not np.isfinite(x) else f"{100 * x:.0f} %"


def _span(values, fmt="{:.2f}"):
    values = [v for v in values if np.isfinite(v)]
    if not values:
        return "–"
    lo, hi = min(values), max(values)
    return fmt.format(lo) if lo == hi else f"{fmt.format(lo)}–{fmt.format(hi)}"


def glide_verdict(rows):
    """The claim "similar's lift ≈ μ h v_t": (confirmed, sentence). rows:
    [{"approximation", "mu", "step_ms", figures...}]. Confirmed when
    similar's lift/(μ h v_t) is within GLIDE_RATIO_RANGE at every (μ, h)
    (a run without a ratio fails it)."""
    similar = [r for r in rows if r["approximation"] == "similar"]
    if not similar:
        return False, "no `similar` run: no verdict."
    ratios = [r.get("lift_ratio", float("nan")) for r in similar]
    inside = [_within(x, GLIDE_RATIO_RANGE) for x in ratios]
    lifts = _span([r.get("lift_um", float("nan")) for r in similar])
    if all(inside):
        return True, (
            f"`similar` glides as documented: in contact the tip rides "
            f"{lifts} µm above where the contact law puts it for its force, "
            f"{_span(ratios)} × μ h v_t at every (μ, h) (rule: within "
            f"[{GLIDE_RATIO_RANGE[0]:g}, {GLIDE_RATIO_RANGE[1]:g}]).")
    failed = [f"μ {r['mu']:g}, {r['step_ms']:g} ms: "
              + ("no figure" if not np.isfinite(x) else f"{x:.2f}")
              for r, x, ok in zip(similar, ratios, inside) if not ok]
    return False, (
        f"`similar`'s lift is not μ h v_t everywhere: lift/(μ h v_t) is "
        f"outside [{GLIDE_RATIO_RANGE[0]:g}, {GLIDE_RATIO_RANGE[1]:g}] at "
        + "; ".join(failed) + ".")


def _pairs(rows):
    """{(μ, step): {approximation: row}}."""
    pairs = {}
    for r in rows:
        pairs.setdefault((r["mu"], r["step_ms"]), {})[r["approximation"]] = r
    return pairs


def lagged_verdict(rows):
    """The claim "lagged's lift ≈ 0": (confirmed, sentence); confirmed when
    |lagged's lift| < LAGGED_LIFT_SHARE × similar's at every (μ, h) that has
    both runs (and at least one has)."""
    compared, failed, shares = 0, [], []
    for (mu, step), pair in sorted(_pairs(rows).items()):
        if "similar" not in pair or "lagged" not in pair:
            continue
        compared += 1
        similar = pair["similar"].get("lift_um", float("nan"))
        lagged = pair["lagged"].get("lift_um", float("nan"))
        share = (abs(lagged) / similar if np.isfinite(lagged)
                 and np.isfinite(similar) and similar > 0 else float("nan"))
        shares.append(share)
        if not (np.isfinite(share) and share < LAGGED_LIFT_SHARE):
            failed.append(f"μ {mu:g}, {step:g} ms: "
                          + ("no figure" if not np.isfinite(share)
                             else f"{100 * share:.1f} %"))
    if not compared:
        return False, "no (μ, h) with both approximations: no verdict."
    if not failed:
        largest = max(shares)
        return True, (
            "`lagged` does not glide: its lift is below "
            f"{100 * LAGGED_LIFT_SHARE:g} % of `similar`'s at every (μ, h) "
            f"(at most {100 * largest:.2g} %"
            + (": its normal law is the contact law itself)." if largest < 1e-6
               else ").")
            )
    return False, ("`lagged` lifts too: its lift reaches "
                   f"{100 * LAGGED_LIFT_SHARE:g} % of `similar`'s or more at "
                   + "; ".join(failed) + ".")


def hop_sentence(rows):
    """What the tip's height out of contact says: for each approximation,
    whether its mean height out of contact is within HOP_RATIO_RANGE of
    μ h v_t at every (μ, h) ("the hop is the glide") or above it at every
    one ("it hops far higher than the glide"), else mixed."""
    parts = []
    for approximation in GLIDE_APPROXIMATIONS:
        group = [r for r in rows if r["approximation"] == approximation]
        ratios = [r.get("height_ratio", float("nan")) for r in group]
        heights = [r.get("height_out_of_contact_um", float("nan"))
                   for r in group]
        finite = [x for x in ratios if np.isfinite(x)]
        if not group:
            continue
        if not finite:
            parts.append(f"`{approximation}` is never out of contact long "
                         "enough to measure a height")
        else:
            where = (f"`{approximation}`'s tip, out of contact, is "
                     f"{_span(heights, '{:.3g}')} µm above the surface, "
                     f"{_span(finite, '{:.3g}')} × μ h v_t")
            if all(_within(x, HOP_RATIO_RANGE) for x in finite):
                parts.append(f"{where}: its hop is the glide")
            elif all(x > HOP_RATIO_RANGE[1] for x in finite):
                parts.append(f"{where}: it hops far higher than the glide (a "
                             "bounce of the loop, not the glide itself)")
            else:
                parts.append(f"{where}: near the glide at some (μ, h), not at "
                             "others")
    return ("; ".join(parts) + ".") if parts else "no height figures."


def contact_fraction_sentence(rows):
    """Which approximation keeps the contact: "`lagged` keeps it longer at
    every (μ, h)" when its in-contact fraction exceeds similar's by more
    than CONTACT_FRACTION_MARGIN at each; the reverse for similar; else
    "no consistent difference"; with both ranges."""
    pairs = [p for p in _pairs(rows).values()
             if "similar" in p and "lagged" in p]
    if not pairs:
        return "no (μ, h) with both approximations."
    lagged = [p["lagged"].get("fraction_in_contact", float("nan"))
              for p in pairs]
    similar = [p["similar"].get("fraction_in_contact", float("nan"))
               for p in pairs]
    ranges = (f"in contact {_span([100 * x for x in lagged], '{:.0f}')} % of "
              f"the steps with `lagged`, {_span([100 * x for x in similar], '{:.0f}')}"
              " % with `similar`")
    if all(np.isfinite(a) and np.isfinite(b) and a > b + CONTACT_FRACTION_MARGIN
           for a, b in zip(lagged, similar)):
        return f"`lagged` keeps the contact at every (μ, h): {ranges}."
    if all(np.isfinite(a) and np.isfinite(b) and b > a + CONTACT_FRACTION_MARGIN
           for a, b in zip(lagged, similar)):
        return f"`similar` keeps the contact at every (μ, h): {ranges}."
    return (f"neither approximation keeps the contact better at every "
            f"(μ, h): {ranges}.")


def impact_phase_sentence(rows):
    """Post hoc: where the window's contact is lost. Per approximation, how
    many runs' impact switch reaches force/motion control
    (first_force_motion_s), and the contact losses per second; "`similar`
    (`lagged`) loses the contact more often at every (μ, h)" when its rate
    is the higher one at each (μ, h) with both runs, else "no consistent
    order"."""
    parts = []
    for approximation in GLIDE_APPROXIMATIONS:
        group = [r for r in rows if r["approximation"] == approximation
                 and "contact_losses_per_s" in r]
        if group:
            reached = sum(r.get("first_force_motion_s") is not None
                          for r in group)
            rates = _span([r["contact_losses_per_s"] for r in group], "{:.0f}")
            parts.append(f"`{approximation}` reaches force/motion control in "
                         f"{reached} of {len(group)} runs and loses the "
                         f"contact {rates} times a second")
    if not parts:
        return "no mode figures."
    pairs = [p for p in _pairs(rows).values() if all(
        a in p and "contact_losses_per_s" in p[a] for a in GLIDE_APPROXIMATIONS)]
    order = "no consistent order between them"
    for first, second in (GLIDE_APPROXIMATIONS, GLIDE_APPROXIMATIONS[::-1]):
        if pairs and all(p[first]["contact_losses_per_s"]
                         > p[second]["contact_losses_per_s"] for p in pairs):
            order = f"`{first}` loses it more often at every (μ, h)"
    return ("Post hoc, per mode of the impact switch (the window holds the "
            "impact phase's approach–damping hops as well as force/motion "
            "control): " + "; ".join(parts) + f": {order}.")


# -- study B: figures ------------------------------------------------------------

def longest_stretch(mask):
    """(start, stop) indices of the longest run of True in mask ((0, 0) if
    none)."""
    mask = np.asarray(mask, dtype=bool)
    best, start = (0, 0), None
    for i, value in enumerate(np.append(mask, False)):
        if value and start is None:
            start = i
        elif not value and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    return best


def worst_and_best(bins):
    """(worst, best) sector of direction_bins' rows with samples: most and
    least out of contact, ties broken by the force's std."""
    rows = [b for b in bins if "fraction_out_of_contact" in b]
    if not rows:
        return None, None
    key = lambda b: (b["fraction_out_of_contact"], b["force_std_N"])  # noqa: E731
    return max(rows, key=key), min(rows, key=key)


def sector_frequency_hz(direction_deg, f_z, dt, sector):
    """The dominant frequency of f_z over the longest stretch of samples in
    `sector` ({"from_deg", "to_deg"}); NaN when shorter than MIN_STRETCH_S."""
    inside = (direction_deg >= sector["from_deg"]) & (
        direction_deg < sector["to_deg"])
    start, stop = longest_stretch(inside)
    if (stop - start) * dt < MIN_STRETCH_S:
        return float("nan")
    return dominant_frequency_hz(f_z[start:stop], dt,
                                 above_hz=FREQUENCY_FLOOR_HZ)


def rotational_command_frequency_hz(times, F_command, t_from):
    """(frequency [Hz], axis 3…5) of the most active rotational axis of
    controller.F_command (largest std over t ≥ t_from): its dominant
    frequency above FREQUENCY_FLOOR_HZ."""
    window = times >= t_from - 1e-9
    if window.sum() < 2:
        return float("nan"), None
    moments = F_command[3:6, window]
    axis = int(np.argmax(np.std(moments, axis=1)))
    dt = times[1] - times[0]
    return dominant_frequency_hz(moments[axis], dt,
                                 above_hz=FREQUENCY_FLOOR_HZ), 3 + axis


def coupling_figures(result, settle_s):
    """Study B's figures of one RunResult (module doc), from settle_s after
    its impact; {"status", "message"} only when it failed or never
    touched."""
    m = result.metrics
    figures = {"status": m["status"], "message": m.get("message")}
    t, f_W = M.contact_force_log(result.logs)
    if m["status"] != "ok" or t.size == 0:
        return figures
    touching = np.flatnonzero(M.in_contact(f_W[2]))
    if touching.size == 0:
        figures["contact"] = False
        return figures
    parts = result.loop.parts
    mu_eff = parts.scenario.station.surface.contact_mu()
    t_impact = float(t[touching[0]])
    t_from = t_impact + settle_s
    steady = t >= t_from - 1e-9
    f_z = f_W[2, steady]
    dt = t[1] - t[0]
    figures.update(impact_time_s=t_impact, mu_contact=mu_eff,
                   **M.contact_episode_figures(t, f_W[2], t_from))
    if not steady.any():
        return figures
    figures.update(force_mean_N=float(np.mean(f_z)),
                   force_std_N=float(np.std(f_z)),
                   force_min_N=float(np.min(f_z)))
    direction = sliding_direction_deg(parts.trajectory, t[steady])
    bins = direction_bins(direction, f_W[:, steady], mu_eff,
                          bins=DIRECTION_BINS)
    worst, best = worst_and_best(bins)
    figures.update(direction_bins=bins, worst_sector=worst, best_sector=best)
    figures["force_frequency_Hz"] = dominant_frequency_hz(
        f_z, dt, above_hz=FREQUENCY_FLOOR_HZ)
    figures["worst_sector_force_frequency_Hz"] = (
        sector_frequency_hz(direction, f_z, dt, worst) if worst
        else float("nan"))
    command = result.logs.get("controller.F_command")
    if command is not None and command[0].size:
        figures["rotational_command_frequency_Hz"], axis = \
            rotational_command_frequency_hz(command[0], command[1], t_from)
        figures["rotational_command_axis"] = axis
    mode = _mode_log(result, t)
    if mode is not None:
        figures.update(mode_figures(t, f_W[2], mode, t_from))
        figures["force_motion"] = force_motion_figures(
            direction, f_W[:, steady], mode[steady], mu_eff, dt)
    figures["series"] = {"direction_deg": direction[::10].tolist(),
                         "f_z_N": f_z[::10].tolist()}
    return figures


def force_motion_figures(direction_deg, f_W, mode, mu_eff, dt):
    """Post hoc (module doc): study B's figures over the window's samples in
    force/motion control only (mode, per sample, from mode_at): their
    number, in-contact fraction, contact losses, force mean / std / min,
    direction_bins and worst / best sector, the dominant frequency of f_z
    over the longest force/motion stretch and over the worst sector's."""
    inside = np.asarray(mode) == FORCE_MOTION
    figures = {"samples": int(inside.sum())}
    if not inside.any():
        return figures
    f_z = f_W[2]
    touching = M.in_contact(f_z)
    lost = touching[:-1] & ~touching[1:] & inside[:-1] & inside[1:]
    bins = direction_bins(direction_deg[inside], f_W[:, inside], mu_eff,
                          bins=DIRECTION_BINS)
    worst, best = worst_and_best(bins)
    start, stop = longest_stretch(inside)
    figures.update(
        fraction_in_contact=float(np.mean(touching[inside])),
        contact_losses=int(lost.sum()),
        force_mean_N=float(np.mean(f_z[inside])),
        force_std_N=float(np.std(f_z[inside])),
        force_min_N=float(np.min(f_z[inside])),
        direction_bins=bins, worst_sector=worst, best_sector=best,
        force_frequency_Hz=(
            dominant_frequency_hz(f_z[start:stop], dt,
                                  above_hz=FREQUENCY_FLOOR_HZ)
            if (stop - start) * dt >= MIN_STRETCH_S else float("nan")),
        worst_sector_force_frequency_Hz=(
            sector_frequency_hz(np.where(inside, direction_deg, np.nan), f_z,
                                dt, worst) if worst else float("nan")))
    return figures


def model_mode(scenario, direction_deg):
    """The linear model's force/motion loop (analysis.force_loop,
    arm_axes="all") with the tip sliding toward direction_deg (None: no
    friction): {"spectral_radius", "frequency_hz", "damping_ratio"} of its
    dominant (largest |z|) pole."""
    params = FL.force_loop_parameters(scenario, arm_axes="all",
                                      sliding_direction_deg=direction_deg)
    poles = np.linalg.eigvals(FL.closed_loop(params, FL.FORCE_MOTION).A)
    dominant = FL.pole_mode(poles[np.argmax(np.abs(poles))],
                            params.control_period_s)
    return {"spectral_radius": float(dominant.magnitude),
            "frequency_hz": float(dominant.frequency_hz),
            "damping_ratio": float(dominant.damping_ratio)}


def model_by_direction(scenario, bins):
    """model_mode at each sector's central direction (the sectors of
    direction_bins), plus the friction-free loop ("no_friction")."""
    rows = []
    for b in bins:
        centre = 0.5 * (b["from_deg"] + b["to_deg"])
        rows.append({"from_deg": b["from_deg"], "to_deg": b["to_deg"],
                     "direction_deg": centre, **model_mode(scenario, centre)})
    return {"sectors": rows, "no_friction": model_mode(scenario, None)}


def rank_correlation(a, b):
    """Spearman's rank correlation of two equal-length sequences (ties get
    their mean rank); NaN when either is constant or shorter than 3."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 3 or a.size != b.size:
        return float("nan")

    def ranks(x):
        order = np.argsort(x, kind="mergesort")
        r = np.empty(x.size)
        r[order] = np.arange(x.size, dtype=float)
        for value in np.unique(x):
            tied = x == value
            r[tied] = r[tied].mean()
        return r
    ra, rb = ranks(a), ranks(b)
    if np.std(ra) == 0 or np.std(rb) == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


# -- study B: rules and sentences ------------------------------------------------

def model_direction_verdict(figures, model):
    """Whether the model ranks the sectors as the simulation does:
    (confirmed or None, figure name, rank correlation, sentence). The
    simulated figure is the out-of-contact fraction when some sector loses
    contact (≥ LOSS_SECTOR_FRACTION), else the force's std; confirmed when
    the rank correlation with the model's spectral radius is ≥
    MODEL_RANK_CORRELATION; None (no verdict) when either is constant."""
    bins = [b for b in figures.get("direction_bins", [])
            if "fraction_out_of_contact" in b]
    by_sector = {(s["from_deg"], s["to_deg"]): s["spectral_radius"]
                 for s in model["sectors"]}
    bins = [b for b in bins if (b["from_deg"], b["to_deg"]) in by_sector]
    if not bins:
        return None, None, float("nan"), "no sectors to compare"
    losing = [b for b in bins
              if b["fraction_out_of_contact"] >= LOSS_SECTOR_FRACTION]
    name = "fraction_out_of_contact" if losing else "force_std_N"
    simulated = [b[name] for b in bins]
    radius = [by_sector[(b["from_deg"], b["to_deg"])] for b in bins]
    r = rank_correlation(radius, simulated)
    what = ("which directions lose contact" if losing
            else "which directions vibrate most (no sector loses contact; "
                 "ranked by the force's std)")
    if not np.isfinite(r):
        return None, name, r, (f"the model cannot rank {what}: its spectral "
                               "radius or the simulated figure is the same "
                               "in every sector")
    confirmed = r >= MODEL_RANK_CORRELATION
    return confirmed, name, r, (
        f"the model {'predicts' if confirmed else 'does not predict'} {what}"
        f" (rank correlation {r:.2f} of its spectral radius with the "
        f"simulation over {len(bins)} sectors; rule ≥ "
        f"{MODEL_RANK_CORRELATION:g})")


def model_frequency_verdict(figures, model):
    """Whether the model's dominant mode at the simulated worst sector has
    the simulated vibration's frequency there: (confirmed or None,
    sentence); within FREQUENCY_MATCH; None without a simulated
    frequency."""
    worst = figures.get("worst_sector")
    simulated = figures.get("worst_sector_force_frequency_Hz", float("nan"))
    if worst is None:
        return None, "no sector"
    sector = next((s for s in model["sectors"]
                   if s["from_deg"] == worst["from_deg"]), None)
    if sector is None or not np.isfinite(simulated):
        return None, ("no simulated frequency in the worst sector (its "
                      "stretch is too short)")
    predicted = sector["frequency_hz"]
    confirmed = bool(abs(simulated - predicted) <= FREQUENCY_MATCH * predicted)
    return confirmed, (
        f"toward {worst['from_deg']:.0f}…{worst['to_deg']:.0f}° the model's "
        f"dominant mode (ρ {sector['spectral_radius']:.4f}, "
        f"{predicted:.0f} Hz) {'is' if confirmed else 'is not'} the "
        f"simulated vibration ({simulated:.0f} Hz; rule within "
        f"{100 * FREQUENCY_MATCH:g} %)")


def friction_trend_sentence(rows, where="With `lagged`"):
    """How friction changes the contact (lagged, rows by μ, μ = 0 first;
    `where` opens the sentence):
    "friction costs contact" when the largest μ's in-contact fraction is
    below μ = 0's by more than CONTACT_FRACTION_MARGIN, "the contact holds"
    when every run keeps contact (≥ 1 − margin), else "friction barely
    changes the contact"; with the fractions and the force's std."""
    rows = [r for r in sorted(rows, key=lambda r: r["mu"])
            if np.isfinite(r.get("fraction_in_contact", float("nan")))]
    if len(rows) < 2:
        return "fewer than two runs in contact: no trend."
    first, last = rows[0], rows[-1]
    listing = ("in contact " + ", ".join(
        _pct(r["fraction_in_contact"]) for r in rows) + " of the time, force "
        "std " + ", ".join(f"{r.get('force_std_N', float('nan')):.1f}"
                           for r in rows) + " N at μ = "
        + ", ".join(f"{r['mu']:g}" for r in rows))
    if last["fraction_in_contact"] < (first["fraction_in_contact"]
                                      - CONTACT_FRACTION_MARGIN):
        return f"{where}, friction costs contact: {listing}."
    if all(r["fraction_in_contact"] >= 1 - CONTACT_FRACTION_MARGIN
           for r in rows):
        return (f"{where} the contact holds at every μ ({listing}); "
                "friction shows in the force's vibration only.")
    return f"{where}, friction barely changes the contact: {listing}."


def direction_sentence(row):
    """The simulated direction dependence of one run: the worst and the
    best sector (out of contact, std, min)."""
    worst, best = row.get("worst_sector"), row.get("best_sector")
    if worst is None:
        return f"μ {row['mu']:g}: no sectors."
    return (
        f"μ {row['mu']:g}: sliding toward {worst['from_deg']:.0f}…"
        f"{worst['to_deg']:.0f}° (0° = +x) the tool is out of contact "
        f"{_pct(worst['fraction_out_of_contact'])} of the time (std "
        f"{worst['force_std_N']:.1f} N, min {worst['force_min_N']:.0f} N), "
        f"toward {best['from_deg']:.0f}…{best['to_deg']:.0f}° "
        f"{_pct(best['fraction_out_of_contact'])} (std "
        f"{best['force_std_N']:.1f} N)")


def friction_free_sentence(row, model):
    """The model without friction against the μ = 0 run's figures `row`:
    the model with all six axes free has an unstable wrist mode when its
    spectral radius ≥ 1; the sentence says whether the simulation keeps
    contact anyway, and whether the simulated f_z vibration
    (row["force_frequency_Hz"]) is the model's mode (within
    FREQUENCY_MATCH)."""
    free = model["no_friction"]
    keeps = row.get("fraction_in_contact", 0.0) >= 1 - CONTACT_FRACTION_MARGIN
    state = ("unstable" if free["spectral_radius"] >= 1.0 else "stable")
    text = (f"Without friction the model's loop is {state} (ρ "
            f"{free['spectral_radius']:.4f}, dominant mode "
            f"{free['frequency_hz']:.0f} Hz); the μ = 0 run is in contact "
            f"{_pct(row.get('fraction_in_contact', float('nan')))} of the time")
    if state == "unstable" and keeps:
        text += (": the simulation holds where the model diverges (the model "
                 "leaves out joint friction and contact loss), so its ρ > 1 "
                 "is not by itself a loss of contact.")
    elif state == "unstable":
        text += ", as the model's unstable mode would have it."
    else:
        text += "."
    simulated = row.get("force_frequency_Hz", float("nan"))
    if np.isfinite(simulated) and free["frequency_hz"] > 0:
        same = (abs(simulated - free["frequency_hz"])
                <= FREQUENCY_MATCH * free["frequency_hz"])
        text += (f" Its f_z vibrates at {simulated:.0f} Hz: "
                 + ("the model's mode (within "
                    f"{100 * FREQUENCY_MATCH:g} %)." if same else
                    "not the model's mode (more than "
                    f"{100 * FREQUENCY_MATCH:g} % away)."))
    return text


def single_run_caveat(glide_rows):
    """How far one run is from the next: the spread of `lagged`'s in-contact
    fraction over study A's runs (same scenario, μ and h changed), which the
    impact phase's outcome dominates; one run per configuration is one
    realisation of it."""
    fractions = [r["fraction_in_contact"] for r in glide_rows
                 if r["approximation"] == "lagged"
                 and np.isfinite(r.get("fraction_in_contact", float("nan")))]
    if len(fractions) < 2:
        return ""
    return (f"One run per configuration: over study A's `lagged` runs the "
            f"in-contact fraction spans {_pct(min(fractions))}–"
            f"{_pct(max(fractions))} (where the impact phase ends decides "
            "most of it), so a variant's difference smaller than that "
            "spread is one realisation, not an effect.")


def variant_sentence(name, description, base, variant, base_model,
                     variant_model):
    """What a variant does at VARIANT_MU (its figures against the base
    run's): "improves" when the in-contact fraction rises by more than
    CONTACT_FRACTION_MARGIN, or both keep contact and the force's std drops
    by more than VARIANT_STD_CHANGE; "worsens" for the reverse; else "no
    material change"; and the model's spectral radius at the base run's
    worst sector, with and without."""
    def get(row, key):
        return row.get(key, float("nan"))
    fb, fv = get(base, "fraction_in_contact"), get(variant, "fraction_in_contact")
    sb, sv = get(base, "force_std_N"), get(variant, "force_std_N")
    if variant.get("status") != "ok":
        verdict = f"fails ({variant.get('status')}: {variant.get('message')})"
    elif not (np.isfinite(fb) and np.isfinite(fv)):
        verdict = "cannot be compared (no contact figures)"
    else:
        both_keep = min(fb, fv) >= 1 - CONTACT_FRACTION_MARGIN
        if fv > fb + CONTACT_FRACTION_MARGIN or (
                both_keep and sv < (1 - VARIANT_STD_CHANGE) * sb):
            verdict = "improves the contact"
        elif fv < fb - CONTACT_FRACTION_MARGIN or (
                both_keep and sv > (1 + VARIANT_STD_CHANGE) * sb):
            verdict = "worsens the contact"
        else:
            verdict = "makes no material change"
    text = (f"{name} ({description}) {verdict}: in contact {_pct(fb)} → "
            f"{_pct(fv)}, force std {sb:.1f} → {sv:.1f} N, min "
            f"{get(base, 'force_min_N'):.0f} → {get(variant, 'force_min_N'):.0f}"
            " N")
    worst = base.get("worst_sector")
    if worst is not None and base_model and variant_model:
        rho = [next((s["spectral_radius"] for s in m["sectors"]
                     if s["from_deg"] == worst["from_deg"]), float("nan"))
               for m in (base_model, variant_model)]
        text += (f"; the model's ρ toward {worst['from_deg']:.0f}…"
                 f"{worst['to_deg']:.0f}° {rho[0]:.4f} → {rho[1]:.4f}")
    return text + "."


# -- the runs --------------------------------------------------------------------

def glide_label(approximation, mu, step_ms):
    return f"glide_{approximation}_mu{mu:g}_{step_ms * 1e3:g}us"


def glide_spec(approximation, mu, step_ms, duration):
    return RunSpec(glide_label(approximation, mu, step_ms), SCENARIO, [
        *FAST_PATH, f"duration_s={duration}",
        f"station.discrete_contact_approximation={approximation}",
        f"station.surface.friction_coefficient={mu:g}",
        f"station.plant_time_step_s={step_ms * 1e-3:.10g}"])


def coupling_label(mu, variant=None):
    return f"coupling_mu{mu:g}" + (f"_{variant}" if variant else "")


def coupling_spec(mu, duration, variant=None):
    overrides = [*FAST_PATH, f"duration_s={duration}",
                 f"station.discrete_contact_approximation="
                 f"{COUPLING_APPROXIMATION}",
                 f"station.surface.friction_coefficient={mu:g}"]
    if variant is not None:
        overrides += VARIANTS[variant][1]
    return RunSpec(coupling_label(mu, variant), SCENARIO, overrides)


def plan(quick):
    """{"glide": [(approximation, μ, step ms)], "coupling": [μ],
    "variants": [name]} of the study."""
    if quick:
        return {"glide": [(a, mu, h) for mu in QUICK_GLIDE["mus"]
                          for h in QUICK_GLIDE["steps_ms"]
                          for a in QUICK_GLIDE["approximations"]],
                "coupling": list(QUICK_COUPLING_MUS), "variants": []}
    return {"glide": [(a, mu, h) for mu in GLIDE_MUS for h in GLIDE_STEPS_MS
                      for a in GLIDE_APPROXIMATIONS],
            "coupling": list(COUPLING_MUS), "variants": list(VARIANTS)}


def _public(figures):
    return {k: v for k, v in figures.items() if k != "series"}


def run(out_dir, *, quick=False, progress=None):
    """Both studies (module doc); writes results.md, results.json and the
    figures; returns the summary."""
    runs = plan(quick)
    settle = QUICK_SETTLED_AFTER_IMPACT_S if quick else SETTLED_AFTER_IMPACT_S
    glide_duration = QUICK_DURATION_S if quick else GLIDE_DURATION_S
    coupling_duration = QUICK_DURATION_S if quick else COUPLING_DURATION_S

    glide_rows = []
    for approximation, mu, step in runs["glide"]:
        spec = glide_spec(approximation, mu, step, glide_duration)
        result = run_probed(spec, out_dir, progress=progress)
        glide_rows.append({"label": spec.label, "approximation": approximation,
                           "mu": mu, "step_ms": step,
                           **run_glide_figures(result, settle)})
        del result

    coupling_rows, series = [], {}
    keys = [(mu, None) for mu in runs["coupling"]] + [
        (VARIANT_MU, v) for v in runs["variants"]]
    for mu, variant in keys:
        spec = coupling_spec(mu, coupling_duration, variant)
        result = run_specs([spec], out_dir, quick=quick,
                           progress=progress)[spec.label]
        figures = coupling_figures(result, settle)
        if "direction_bins" in figures:
            if progress:
                progress(f"{spec.label}: the linear model per sector")
            figures["model"] = model_by_direction(result.loop.parts.scenario,
                                                  figures["direction_bins"])
        series[spec.label] = figures.pop("series", None)
        coupling_rows.append({"label": spec.label, "mu": mu,
                              "variant": variant, **figures})
        del result

    summary = {"quick": quick, "scenario": SCENARIO,
               "settled_after_impact_s": settle,
               "glide": {"duration_s": glide_duration, "runs": glide_rows},
               "coupling": {"duration_s": coupling_duration,
                            "approximation": COUPLING_APPROXIMATION,
                            "runs": [_public(r) for r in coupling_rows]},
               "rules": rules()}
    summary["claims"] = claims(glide_rows, coupling_rows)
    files = _figures(out_dir, glide_rows, coupling_rows, series)
    write_results(out_dir, report_lines(summary, glide_rows, coupling_rows,
                                        files), summary)
    return summary


def rules():
    """The judging rules, as written in results.json."""
    return {"glide_ratio_range": list(GLIDE_RATIO_RANGE),
            "lagged_lift_share": LAGGED_LIFT_SHARE,
            "hop_ratio_range": list(HOP_RATIO_RANGE),
            "min_contact_steps": MIN_CONTACT_STEPS,
            "contact_fraction_margin": CONTACT_FRACTION_MARGIN,
            "loss_sector_fraction": LOSS_SECTOR_FRACTION,
            "model_rank_correlation": MODEL_RANK_CORRELATION,
            "frequency_match": FREQUENCY_MATCH,
            "variant_std_change": VARIANT_STD_CHANGE}


def _base_rows(coupling_rows):
    return [r for r in coupling_rows if r["variant"] is None]


def claims(glide_rows, coupling_rows):
    """The judged claims: [{"claim", "simulation", "confirmed"}]."""
    result = []
    confirmed, text = glide_verdict(glide_rows)
    result.append({"claim": "`similar` lifts a sliding contact by ≈ μ h v_t "
                            f"(ratio within [{GLIDE_RATIO_RANGE[0]:g}, "
                            f"{GLIDE_RATIO_RANGE[1]:g}] at every (μ, h))",
                   "simulation": text, "confirmed": confirmed})
    confirmed, text = lagged_verdict(glide_rows)
    result.append({"claim": "`lagged` does not (its lift < "
                            f"{100 * LAGGED_LIFT_SHARE:g} % of `similar`'s)",
                   "simulation": text, "confirmed": confirmed})
    # The post hoc force/motion-only verdicts (module doc) are the report's
    # text, not claims: their rule came after the data.
    for row in _base_rows(coupling_rows):
        if row["mu"] == 0 or "model" not in row:
            continue
        confirmed, _, _, text = model_direction_verdict(row, row["model"])
        if confirmed is not None:
            result.append({"claim": f"μ {row['mu']:g}: the linear model "
                                    "(all six axes) ranks the sliding "
                                    "directions as the simulation does",
                           "simulation": text, "confirmed": confirmed})
        confirmed, text = model_frequency_verdict(row, row["model"])
        if confirmed is not None:
            result.append({"claim": f"μ {row['mu']:g}: the model's "
                                    "dominant mode at the worst direction "
                                    "is the simulated vibration",
                           "simulation": text, "confirmed": confirmed})
    return result


# -- the report ------------------------------------------------------------------

def _n(value, digits=1):
    return ("–" if value is None or not np.isfinite(value)
            else f"{value:.{digits}f}")


def _first_force_motion(row):
    first = row.get("first_force_motion_s")
    return "never" if first is None else f"{first:.2f}"


def _sector_model(model, sector):
    """"ρ, Hz" of the model at a sector (a direction_bins row), "–" without."""
    if not (sector and model):
        return "–"
    s = next(s for s in model["sectors"] if s["from_deg"] == sector["from_deg"])
    return f"{s['spectral_radius']:.4f}, {s['frequency_hz']:.0f}"


def _coupling_findings(coupling_rows, figures_of, where):
    """Study B's finding sentences over the figures figures_of(row) (all
    samples, or force/motion control only)."""
    base = [{"mu": r["mu"], "variant": None, "status": r["status"],
             **figures_of(r)} for r in _base_rows(coupling_rows)]
    models = {r["mu"]: r.get("model") for r in _base_rows(coupling_rows)}
    lines = ["", friction_trend_sentence(base, where), ""]
    for r in base:
        if r.get("worst_sector") is None:
            continue
        text = direction_sentence(r)
        model = models.get(r["mu"])
        if r["mu"] > 0 and model:
            text += "; " + model_direction_verdict(r, model)[3]
            text += "; " + model_frequency_verdict(r, model)[1]
        lines += [f"- {text}."]
    reference = next((r for r in coupling_rows if r["variant"] is None
                      and r["mu"] == VARIANT_MU), None)
    variants = [r for r in coupling_rows if r["variant"]]
    if reference is not None and variants:
        lines += ["", f"What the controller can do at μ {VARIANT_MU:g} "
                  f"({where[0].lower() + where[1:]}):", ""]
        for r in variants:
            lines.append("- " + variant_sentence(
                r["variant"], VARIANTS[r["variant"]][0],
                {"status": reference["status"], **figures_of(reference)},
                {"status": r["status"], "message": r.get("message"),
                 **figures_of(r)}, reference.get("model"), r.get("model")))
    return lines


def report_lines(summary, glide_rows, coupling_rows, files):
    quick = summary["quick"]
    settle = summary["settled_after_impact_s"]
    lines = [f"# Contact approximations and the friction–pitch coupling"
             f"{' (quick runs: the pipeline, not a result)' if quick else ''}",
             "", f"{SCENARIO} as shipped, `--set` only what each row names; "
             f"figures from {settle:g} s after the impact to the end, at the "
             "plant rate (in contact: |f_z| > "
             f"{M.CONTACT_THRESHOLD_N:g} N).", "",
             "## A. The gliding of `similar`", "",
             f"{summary['glide']['duration_s']:g} s runs. Lift: over the "
             "in-contact plant steps, how much higher the tip ends the step "
             "than the contact law f = k x (1 − d v_n) puts it for its force "
             "(from the plant's contact results, k and d of the station's "
             "point contact); μ h v_t with the measured slip speed of the "
             "same steps. 'from above': the share of in-contact steps ending "
             "with the tip above the surface while it pushes (no contact law "
             "needed). Out-of-contact height: the tip's signed distance to "
             "the surface (scene graph), averaged over the out-of-contact "
             "steps.", "",
             "| approximation | μ | h [ms] | status | in contact | v_t [mm/s] "
             "| |f| in contact [N] | lift [µm] | μ h v_t [µm] | ratio "
             "| from above | height out of contact [µm] | ÷ μ h v_t "
             "| force/motion from [s] | losses /s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in glide_rows:
        lines.append(
            f"| {r['approximation']} | {r['mu']:g} | {r['step_ms']:g} | "
            f"{r['status']} | {_pct(r.get('fraction_in_contact', float('nan')))} | "
            f"{_n(r.get('slip_speed_mm_s'))} | "
            f"{_n(r.get('force_in_contact_N'))} | {_n(r.get('lift_um'), 3)} | "
            f"{_n(r.get('predicted_lift_um'), 3)} | "
            f"{_n(r.get('lift_ratio'), 3)} | "
            f"{_pct(r.get('share_pushing_from_above', float('nan')))} | "
            f"{_n(r.get('height_out_of_contact_um'), 2)} | "
            f"{_n(r.get('height_ratio'), 2)} | "
            f"{_first_force_motion(r)} | "
            f"{_n(r.get('contact_losses_per_s'), 0)} |")
    lines += ["", glide_verdict(glide_rows)[1], "",
              lagged_verdict(glide_rows)[1], "",
              contact_fraction_sentence(glide_rows), "",
              hop_sentence(glide_rows), "",
              impact_phase_sentence(glide_rows), ""]

    base = _base_rows(coupling_rows)
    lines += ["## B. The friction–pitch coupling (`lagged`)", "",
              f"{summary['coupling']['duration_s']:g} s runs (the impact and "
              "one circle). Frequencies: the largest FFT bin above "
              f"{FREQUENCY_FLOOR_HZ:g} Hz, of f_z over the window and over the "
              "worst sector's longest stretch, and of the most active axis "
              "of the rotational command controller.F_command[3:] (1 ms "
              "log). Model: analysis.force_loop, all six arm axes, the "
              "tip's friction sliding in the sector's central direction; "
              "ρ = its spectral radius per tick.", "",
              "| run | status | in contact | losses | mean [N] | std [N] | "
              "min [N] | f_z [Hz] | worst sector: out, std, min | f_z there "
              "[Hz] | best sector: out, std | F_rot [Hz] | model ρ, Hz at "
              "worst | model ρ, Hz at best |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in coupling_rows:
        worst, best, model = (r.get("worst_sector"), r.get("best_sector"),
                              r.get("model"))

        lines.append(
            f"| μ {r['mu']:g}{' ' + r['variant'] if r['variant'] else ''} | "
            f"{r['status']} | "
            f"{_pct(r.get('fraction_in_contact', float('nan')))} | "
            f"{r.get('contact_losses', '–')} | {_n(r.get('force_mean_N'))} | "
            f"{_n(r.get('force_std_N'))} | {_n(r.get('force_min_N'), 0)} | "
            f"{_n(r.get('force_frequency_Hz'), 0)} | "
            + (f"{worst['from_deg']:.0f}…{worst['to_deg']:.0f}°: "
               f"{_pct(worst['fraction_out_of_contact'])}, "
               f"{worst['force_std_N']:.1f}, {worst['force_min_N']:.0f}"
               if worst else "–")
            + f" | {_n(r.get('worst_sector_force_frequency_Hz'), 0)} | "
            + (f"{best['from_deg']:.0f}…{best['to_deg']:.0f}°: "
               f"{_pct(best['fraction_out_of_contact'])}, "
               f"{best['force_std_N']:.1f}" if best else "–")
            + f" | {_n(r.get('rotational_command_frequency_Hz'), 0)} | "
            f"{_sector_model(model, worst)} | {_sector_model(model, best)} |")
    lines += _coupling_findings(coupling_rows, lambda r: r, "With `lagged`")
    lines += ["", "Post hoc (added after the first full run, same rules): "
              "the windows above hold the impact phase's approach–damping "
              "hops (after a lost contact the switch returns to the approach) "
              "as well as force/motion control; the same figures over the "
              "samples in force/motion control only:", "",
              "| run | force/motion from [s] | share of window | in contact "
              "| losses | std [N] | min [N] | f_z [Hz] | worst sector: out, "
              "std, min | f_z there [Hz] | best sector: out, std | model ρ, "
              "Hz at worst |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in coupling_rows:
        fm, model = r.get("force_motion", {}), r.get("model")
        worst, best = fm.get("worst_sector"), fm.get("best_sector")
        share = r.get("modes", {}).get("force_motion", {}).get("share",
                                                               float("nan"))
        lines.append(
            f"| μ {r['mu']:g}{' ' + r['variant'] if r['variant'] else ''} | "
            f"{_first_force_motion(r)} | {_pct(share)} | "
            f"{_pct(fm.get('fraction_in_contact', float('nan')))} | "
            f"{fm.get('contact_losses', '–')} | {_n(fm.get('force_std_N'))} | "
            f"{_n(fm.get('force_min_N'), 0)} | "
            f"{_n(fm.get('force_frequency_Hz'), 0)} | "
            + (f"{worst['from_deg']:.0f}…{worst['to_deg']:.0f}°: "
               f"{_pct(worst['fraction_out_of_contact'])}, "
               f"{worst['force_std_N']:.1f}, {worst['force_min_N']:.0f}"
               if worst else "–")
            + f" | {_n(fm.get('worst_sector_force_frequency_Hz'), 0)} | "
            + (f"{best['from_deg']:.0f}…{best['to_deg']:.0f}°: "
               f"{_pct(best['fraction_out_of_contact'])}, "
               f"{best['force_std_N']:.1f}" if best else "–")
            + f" | {_sector_model(model, worst)} |")
    lines += _coupling_findings(coupling_rows,
                                lambda r: r.get("force_motion", {}),
                                "In force/motion control")
    caveat = single_run_caveat(glide_rows)
    if caveat and any(r["variant"] for r in coupling_rows):
        lines += ["", caveat]
    zero = next((r for r in base if r["mu"] == 0 and "model" in r), None)
    if zero is not None and zero.get("force_motion"):
        lines += ["", friction_free_sentence(zero["force_motion"],
                                             zero["model"])]
    if base and any("model" in r for r in base):
        lines += ["", "Model per sector (ρ, dominant mode) and simulated "
                  "out-of-contact fraction, std per sector (all samples; "
                  "f/m: force/motion control only):", "",
                  "| μ | " + " | ".join(
                      f"{b['from_deg']:.0f}…{b['to_deg']:.0f}°"
                      for b in next(r for r in base if "model" in r)
                      ["model"]["sectors"]) + " |",
                  "|---|" + "---|" * DIRECTION_BINS]
        for r in coupling_rows:
            if "model" not in r:
                continue
            cells = []
            bins = {b["from_deg"]: b for b in r["direction_bins"]}
            fm_bins = {b["from_deg"]: b for b in r.get(
                "force_motion", {}).get("direction_bins", [])}
            for s in r["model"]["sectors"]:
                b = bins.get(s["from_deg"], {})
                f = fm_bins.get(s["from_deg"], {})
                cells.append(
                    f"{s['spectral_radius']:.3f} {s['frequency_hz']:.0f} Hz; "
                    f"{_pct(b.get('fraction_out_of_contact', float('nan')))}, "
                    f"{_n(b.get('force_std_N'))} N; f/m "
                    f"{_pct(f.get('fraction_out_of_contact', float('nan')))}, "
                    f"{_n(f.get('force_std_N'))} N")
            lines.append(f"| {r['mu']:g}"
                         f"{' ' + r['variant'] if r['variant'] else ''} | "
                         + " | ".join(cells) + " |")
    lines += ["", "## Claims", "", "| claim | simulation | confirmed |",
              "|---|---|---|"]
    lines += [f"| {c['claim']} | {c['simulation']} | "
              f"**{'yes' if c['confirmed'] else 'no'}** |"
              for c in summary["claims"]]
    lines += ["", "Rules (fixed before the runs; results.json \"rules\"): "
              f"lift ratio within [{GLIDE_RATIO_RANGE[0]:g}, "
              f"{GLIDE_RATIO_RANGE[1]:g}]; lagged's lift < "
              f"{100 * LAGGED_LIFT_SHARE:g} % of similar's; at least "
              f"{MIN_CONTACT_STEPS} in-contact steps; in-contact fractions "
              f"differ by > {CONTACT_FRACTION_MARGIN:g}; a sector loses "
              f"contact when out ≥ {100 * LOSS_SECTOR_FRACTION:g} %; rank "
              f"correlation ≥ {MODEL_RANK_CORRELATION:g}; frequency within "
              f"{100 * FREQUENCY_MATCH:g} %; a variant's std changes by > "
              f"{100 * VARIANT_STD_CHANGE:g} %.", ""]
    lines += [f"![{name}]({path})" for name, path in files.items()]
    return lines


def _figures(out_dir, glide_rows, coupling_rows, series):
    """Writes the figures; returns {name: file name}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = {}
    measured = [r for r in glide_rows if np.isfinite(r.get("lift_um",
                                                           float("nan")))]
    if measured:
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        for approximation, marker in zip(GLIDE_APPROXIMATIONS, "os"):
            group = [r for r in measured if r["approximation"] == approximation]
            ax.plot([r["predicted_lift_um"] for r in group],
                    [r["lift_um"] for r in group], marker, ls="",
                    label=approximation)
        top = max(r["predicted_lift_um"] for r in measured) * 1.2
        ax.plot([0, top], [0, top], "k--", lw=0.7, label="lift = μ h v_t")
        ax.set_xlabel("μ h v_t [µm]")
        ax.set_ylabel("measured lift in contact [µm]")
        ax.set_title(f"{SCENARIO}: the glide of the contact approximations")
        ax.grid(alpha=0.3)
        ax.legend()
        files["glide"] = _save(fig, out_dir, "glide.png")
    shown = [r for r in coupling_rows if series.get(r["label"])]
    if shown:
        fig, axes = plt.subplots(len(shown), 1,
                                 figsize=(9, 1.8 * len(shown)), sharex=True,
                                 sharey=True, squeeze=False)
        for ax, r in zip(axes[:, 0], shown):
            s = series[r["label"]]
            ax.plot(s["direction_deg"], s["f_z_N"], ".", ms=1.5, alpha=0.5)
            ax.axhline(-10.0, color="k", lw=0.6, ls="--")
            ax.set_ylabel(f"μ {r['mu']:g}"
                          + (f"\n{r['variant']}" if r["variant"] else "")
                          + "\nf_z [N]", fontsize=7)
            ax.grid(alpha=0.3)
        axes[0, 0].set_title(f"{SCENARIO}, {COUPLING_APPROXIMATION}: contact "
                             "force against the sliding direction")
        axes[-1, 0].set_xlabel("sliding direction of the desired tip velocity "
                               "[°] (0 = +x)")
        axes[-1, 0].set_xlim(-180, 180)
        files["force_vs_direction"] = _save(fig, out_dir,
                                            "force_vs_direction.png")
    return files


def _save(fig, out_dir, name):
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=100)
    plt.close(fig)
    return name
