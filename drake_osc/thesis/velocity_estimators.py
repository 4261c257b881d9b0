"""Issue 15: every velocity source on the same runs, against the true velocity.

    drake-osc experiment velocity_estimators [--quick] [--out DIR]

The sources are the kinds of run.front_end.VELOCITY_SOURCES: the ch. 4
model-based observer, the backward difference + 100 Hz Butterworth, the
steady-state Kalman filter on a constant-acceleration model
(systems.kalman_velocity), Levant's second-order differentiator
(systems.levant_differentiator) and the model-based Kalman filter
(systems.model_based_kalman, nominal dynamics + applied force, friction
unmodelled), and the ch. 5 observer ("observer_ch5": the same observer with
the friction estimate f̂ of a FrictionAdapter, law "observed" (5.53), K_ad =
500, θ̂(0) = 0, in (5.2); the thesis' own answer to the friction bias).

Open loop: the robust observer-controller (ch4_roc) tracks the circle once
per case; every source is then fed the SAME logged encoder samples (and the
sources that integrate the dynamics the same logged force command) in a
replay diagram (a zero-order hold of the logged q_measured and F_command,
OperationalSpaceDynamics, the sources wired by front_end.add_velocity_source,
exactly as in a loop), so every estimator sees identical data; observer_ch5
is replayed with its own adapter (fed the same q_measured, opspace and its
own q̂̇, as run.wiring.attach_observer_friction_adapter wires it), so its f̂
is adapted on the same samples from θ̂(0) = 0. Closed loop: ch4_roc with each
source driving the controller, its gains unchanged; for observer_ch5 the
ch. 5 loop (!AdaptiveObserverController with ch4_roc's gains and trajectory:
f̂ enters the observer (5.2) AND the controller (5.24), so its tracking
errors also carry the friction compensation). Cases: the circle at 0.5 and
0.1 Hz under ±10 % parametric error (seed 2007), with 1 count of encoder
noise at 0.5 Hz, and with the 1.5 kg payload (the *_payload scenarios'
station.payload.mass_kg) at 0.5 and 0.1 Hz. Per
source and joint: RMS error against the true velocity, bias (mean error),
lag at the task frequency (from the phase of its f0 component over whole
periods; judged only where the joint moves at least 5 mrad/s at f0 and the
estimate's error there is below 10 % of that motion, math.signals.judged_lag,
both amplitudes reported; "–" elsewhere, or with less than a period), ripple (RMS of the error above 20 Hz), and the measured cost in
µs per tick (pydrake, one system stepped alone: output + discrete update,
the shared opspace evaluation not included; observer_ch5: observer +
adapter).

The thesis' Remarks 5 ("less noisy") and 6 ("no delay") are judged for the
thesis' observers (ch. 3/4 and ch. 5) against each alternative, open loop,
in every case (remark_claims, thesis.verdicts' three levels, the
weakest case deciding): Remark 5, the observer's ripple below the
alternative's on every joint (the thesis states no size: range 1–∞);
Remark 6 by verdicts.delay_claim, the rule velocity_quality uses too: on
every judged joint the observer less late than the alternative (direction),
not late itself (signed lag < 0.5 ms: a lead is no delay) and the
alternative late (> 1 ms) (magnitude). Baseline: the station applies each
command one control period after its sample, so an observer integrating its
own tick's command leads an exact model's motion by that period.
"""

import dataclasses as dc
import os
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_osc.thesis.report import csv, write_results
from drake_osc.thesis.runs import RunSpec, after, errors_row, run_specs
from drake_osc.thesis.verdicts import (CONFIRMED, NOT_CONFIRMED,
                                            LATE_MS, NOT_LATE_MS, delay_claim,
                                            ratio_claim, weakest)
from drake_osc.run.scenario import load_scenario
from drake_osc.run.front_end import (VELOCITY_SOURCES, add_opspace,
                                       add_velocity_source,
                                       velocity_source_config)
from drake_osc.math import signals as analysis
from drake_osc.thesis.presets import thesis_adaptation_config
from drake_osc.systems.friction_adapter import FrictionAdapter

SCENARIO = "ch4_roc"
NOISE_BAND_HZ = 20.0  # above the circle's harmonics: "ripple"
MIN_LAG_AMPLITUDE = 0.005  # rad/s at f0
TIMING_TICKS = 1000
CH5 = "observer_ch5"  # the ch. 5 observer with its friction estimate f̂
SOURCES = VELOCITY_SOURCES + (CH5,)
FORCE_KINDS = ("observer", "model_kalman", CH5)  # those that take F_command
THESIS_OBSERVERS = ("observer", CH5)  # the claimants of Remarks 5-6
ALTERNATIVES = tuple(k for k in SOURCES if k not in THESIS_OBSERVERS)
PAYLOAD = ["station.payload.mass_kg=1.5"]  # diagrams/*_payload.yaml
# (label, frequency [Hz], extra overrides); the quick mode runs QUICK_CASES.
CASES = (("f0.5", 0.5, []), ("f0.1", 0.1, []),
         ("f0.5_noise", 0.5, ["station.encoders.noise_std_counts=1.0"]),
         ("f0.5_payload", 0.5, PAYLOAD), ("f0.1_payload", 0.1, PAYLOAD))
QUICK_CASES = ("f0.5", "f0.5_payload")
CH5_GAINS = ("k_nd", "k", "k_s", "k_i", "integrator", "estimation_error")


def ch5_controller_override():
    """The --set of the closed-loop observer_ch5 run: the ch. 5 loop
    (!AdaptiveObserverController, the thesis' law "observed",
    thesis_adaptation_config) with ch4_roc's own gains, read from the
    scenario (not typed here)."""
    config = load_scenario(SCENARIO).controller
    friction = thesis_adaptation_config("observed")
    fields = ", ".join(
        [f"{name}: {getattr(config, name)!r}".replace("'", "")
         for name in CH5_GAINS]
        + [f"friction: {{law: {friction.law}, K_ad: {friction.K_ad!r}}}"])
    return f"controller=!AdaptiveObserverController {{{fields}}}"


def _hold(t, values):
    """A TrajectorySource holding values[:, k] on [t_k, t_{k+1}), the last
    sample too (a zero-order hold of N breakpoints ends with sample N−2)."""
    dt = t[-1] - t[-2]
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        np.append(t, t[-1] + dt), np.column_stack([values, values[:, -1]])))


@dc.dataclass
class _ReplayStation:
    """What wiring needs of a station: a diagram with a q_measured port."""
    diagram: object


def replay_estimates(result, kinds=VELOCITY_SOURCES):
    """({kind: (6, n) joint-velocity estimate}, t, {kind: system}) of each
    source fed the logged q_measured (and, for those of FORCE_KINDS,
    controller.F_command) of the closed-loop RunResult `result`, on the log's
    sample times. observer_ch5's system is (observer, friction adapter), and
    its f̂ is in the estimates as "observer_ch5.f_hat"."""
    t, q = result.logs["q_measured"]
    parts = result.loop.parts
    builder = DiagramBuilder()
    station_builder = DiagramBuilder()
    q_source = station_builder.AddNamedSystem("q_log", _hold(t, q))
    station_builder.ExportOutput(q_source.get_output_port(), "q_measured")
    station = builder.AddNamedSystem("replay_station", station_builder.Build())
    parts = dc.replace(parts, station=_ReplayStation(station))
    opspace = add_opspace(builder, parts)
    force = None
    if "controller.F_command" in result.logs:
        t_F, F = result.logs["controller.F_command"]
        force = builder.AddNamedSystem("F_log", _hold(t_F, F)).get_output_port()
    loggers, systems = {}, {}
    period = t[1] - t[0]
    config = parts.scenario.controller
    for kind in kinds:
        if kind in FORCE_KINDS and force is None:
            continue
        _, system, _, estimate = add_velocity_source(
            builder, parts, velocity_source_config(
                config, "observer" if kind == CH5 else kind),
            opspace, force, name=kind)
        systems[kind] = system
        loggers[kind] = LogVectorOutput(
            system.GetOutputPort(estimate.split(".", 1)[1]), builder, period)
        if kind == CH5:
            # wiring.attach_observer_friction_adapter without a controller
            adapter = builder.AddNamedSystem(f"{kind}_friction_adapter",
                                             FrictionAdapter(
                thesis_adaptation_config("observed"),
                time_step=parts.control_period()))
            builder.Connect(station.GetOutputPort("q_measured"),
                            adapter.get_input_port_q_measured())
            builder.Connect(opspace.get_output_port_opspace(),
                            adapter.get_input_port_opspace())
            builder.Connect(system.get_output_port_qdot_hat(),
                            adapter.get_input_port_qdot_hat())
            builder.Connect(adapter.get_output_port_f_hat(),
                            system.get_input_port_f_hat())
            systems[kind] = (system, adapter)
            loggers[f"{kind}.f_hat"] = LogVectorOutput(
                adapter.get_output_port_f_hat(), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(t[-1])
    context = simulator.get_context()
    estimates = {}
    for kind, logger in loggers.items():
        log = logger.FindLog(context)
        estimates[kind] = log.data()[:, :t.size]
    return estimates, t, systems


def microseconds_per_tick(system, inputs, output, ticks=TIMING_TICKS):
    """Wall µs per tick of `system` stepped alone, its input ports fixed per
    tick to the logged samples (inputs: {port name: sequence, one value per
    tick}): the output port `output` and the discrete update
    (EvalUniquePeriodicDiscreteUpdate), median of 3 passes."""
    context = system.CreateDefaultContext()
    ports = {name: system.GetInputPort(name) for name in inputs}
    for name, port in ports.items():
        port.FixValue(context, inputs[name][0])
    estimate = system.GetOutputPort(output)
    system.ExecuteInitializationEvents(context)
    passes = []
    for _ in range(3):
        start = time.perf_counter()
        for k in range(ticks):
            for name, port in ports.items():
                port.FixValue(context, inputs[name][k])
            estimate.Eval(context)
            context.SetDiscreteState(
                system.EvalUniquePeriodicDiscreteUpdate(context))
        passes.append((time.perf_counter() - start) / ticks * 1e6)
    return float(np.median(passes))


def source_cost(kind, system, states, qs, F, estimate, f_hat=None):
    """µs per tick of a source (microseconds_per_tick) on the first ticks of
    the logged samples; observer_ch5: its observer (f̂ fixed to the replay's)
    plus its adapter (q̂̇ fixed to the replay's estimate)."""
    ticks = len(states)
    inputs = {"q_measured": qs.T[:ticks], "opspace": states}
    if kind in FORCE_KINDS:
        inputs["F_command"] = F.T[:ticks]
    if kind != CH5:
        output = ("qdot_hat" if system.HasOutputPort("qdot_hat")
                  else "qdot_filtered")
        return microseconds_per_tick(system, inputs, output, ticks)
    observer, adapter = system
    observer_cost = microseconds_per_tick(
        observer, dict(inputs, f_hat=f_hat.T[:ticks]), "qdot_hat", ticks)
    adapter_cost = microseconds_per_tick(adapter, {
        "q_measured": qs.T[:ticks], "opspace": states,
        "qdot_hat": estimate.T[:ticks]}, "f_hat", ticks)
    return observer_cost + adapter_cost


def estimate_figures(estimate, truth, dt, frequency, whole):
    """RMS error, bias, ripple (rad/s) and lag (ms) per joint of one
    estimate over the window (whole: the sub-mask of whole periods of f0,
    None if the window is shorter than one period)."""
    error = estimate - truth
    nans = np.full(6, np.nan)
    if whole is None:
        lag, truth_amplitude, error_amplitude = nans, nans, nans
    else:
        judged = analysis.judged_lag(
            estimate[:, whole], truth[:, whole], dt, frequency,
            min_amplitude=MIN_LAG_AMPLITUDE)
        lag = 1e3 * judged.lag_s
        truth_amplitude = judged.truth_amplitude
        error_amplitude = judged.error_amplitude
    return {"rms_error_rad_s": analysis.rms_error(estimate, truth).tolist(),
            "bias_rad_s": error.mean(axis=1).tolist(),
            "ripple_rad_s": analysis.high_frequency_rms(
                error, dt, NOISE_BAND_HZ).tolist(),
            "lag_ms": lag.tolist(),
            "f0_truth_amplitude_rad_s": np.asarray(truth_amplitude).tolist(),
            "f0_error_amplitude_rad_s": np.asarray(error_amplitude).tolist()}


def _whole_periods(t, dt, frequency):
    """The mask of the first whole periods of f0 in the window t (samples
    every dt), None if it holds less than one."""
    periods = int(t.size * dt * frequency + 1e-9)
    if periods < 1:
        return None
    return t < t[0] + periods / frequency - 0.5 * dt


def _figure(path, t, errors, title):
    """estimate − truth per source (rows), the six joints in each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(errors), 1, figsize=(9, 2.0 * len(errors)),
                             sharex=True, sharey=True, squeeze=False)
    for ax, (kind, error) in zip(axes[:, 0], errors.items()):
        for j in range(6):
            ax.plot(t, 1e3 * error[j], lw=0.6, label=f"J{j + 1}")
        ax.set_ylabel(f"{kind}\n[mrad/s]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(ncol=6, fontsize=7, loc="upper right")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("t [s]")
    fig.subplots_adjust(left=0.12, right=0.98, bottom=0.08, top=0.93,
                        hspace=0.15)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def specs(quick):
    """The closed-loop runs: every source of SOURCES in every case (quick:
    QUICK_CASES, 3 s, window from 1 s; full: 25 s, window from 5 s)."""
    duration, start = (3.0, 1.0) if quick else (25.0, 5.0)
    cases = [c for c in CASES if c[0] in QUICK_CASES] if quick else CASES
    runs = []
    for label, frequency, extra in cases:
        common = [f"duration_s={duration}",
                  f"metrics.error_window_s=[{start}, -1]",
                  f"trajectory.frequency_hz={frequency}"] + list(extra)
        for kind in SOURCES:
            source = ([ch5_controller_override()] if kind == CH5 else
                      [f"controller.velocity_source={kind}"])
            runs.append(RunSpec(f"{kind}_{label}", SCENARIO, common + source))
    return runs, cases, start


def _mrad(values):
    return 1e3 * np.array(values, dtype=float)


def run(out_dir, *, quick=False, progress=None):
    """Every velocity source, open loop on the same logged encoder samples
    and closed loop, on ch4_roc (circle at 0.5 and 0.1 Hz, ±10 % parametric
    error, Table 5.2 friction; encoder noise off and, at 0.5 Hz, 1 count;
    the 1.5 kg payload at 0.5 and 0.1 Hz). Quick: the 0.5 Hz cases without
    and with payload, 3 s, window from 1 s."""
    run_list, cases, start = specs(quick)
    results = run_specs(run_list, out_dir, quick=quick, progress=progress)
    lines = [f"# Velocity estimators on one truth model"
             f"{' (quick runs)' if quick else ''}", "",
             f"{SCENARIO}, errors against the simulation's true joint velocity "
             f"over t ≥ {start} s, per joint J1…J6 [mrad/s; lag in ms, > 0 "
             f"late; ripple = RMS of the error above {NOISE_BAND_HZ:g} Hz; bias "
             "= mean error]. Open loop: every source fed the same logged "
             "encoder samples (and force command) of the observer-driven run; "
             f"{CH5} is the same observer with the ch. 5 friction estimate f̂ "
             "(law (5.53), θ̂(0) = 0) adapted on those samples. Closed loop: "
             "the source drives the ch. 4 controller (its gains unchanged; "
             f"{CH5}: the ch. 5 loop with ch. 4's gains, f̂ also in the "
             "controller); max tracking errors over the window. Cost: µs per "
             "tick of the system stepped alone in pydrake (measured on this "
             "machine).", ""]
    summary = {"quick": quick, "window_start_s": start, "cases": {}}
    header = ("| case | source | RMS error | bias | ripple | lag [ms] | "
              "µs/tick |")
    open_rows = [header, "|---|---|---|---|---|---|---|"]
    notes = []
    closed_rows = ["| case | source | status | RMS error | ripple | "
                   "max e_x,e_y,e_z [mm] |", "|---|---|---|---|---|---|"]
    for label, frequency, _ in cases:
        base = results[f"observer_{label}"]
        case = {"frequency_hz": frequency, "open_loop": {}, "closed_loop": {}}
        summary["cases"][label] = case
        if base.metrics["status"] != "ok":
            lines += [f"{label}: the observer run is "
                      f"{base.metrics['status']}; no open-loop replay.", ""]
        else:
            estimates, t, systems = replay_estimates(base)
            ch5 = ch5_open_loop(base, results[f"{CH5}_{label}"])
            case["ch5_data"] = ch5["data"]
            dt = t[1] - t[0]
            mask = after(t, start)
            truth = base.logs["cheat.state"][1][6:, mask]
            whole = _whole_periods(t[mask], dt, frequency)
            qs = base.logs["q_measured"][1][:, mask]
            F = base.logs["controller.F_command"][1][:, mask]
            ticks = min(TIMING_TICKS, qs.shape[1])
            states = [base.loop.parts.model.evaluate(qs[:, k])
                      for k in range(ticks)]
            errors = {}
            for kind in SOURCES:
                if kind == CH5:
                    if ch5["estimate"] is None:
                        continue
                    run_t, own_mask = ch5["t"], after(ch5["t"], start)
                    estimate = ch5["estimate"][:, own_mask]
                    own_truth = ch5["truth"][:, own_mask]
                    figures = estimate_figures(
                        estimate, own_truth, dt, frequency,
                        _whole_periods(run_t[own_mask], dt, frequency))
                    figures["us_per_tick"] = ch5["us_per_tick"]
                    figures["data"] = ch5["data"]
                    case["open_loop"][kind] = figures
                    errors[kind] = estimate - own_truth
                    continue
                estimate = estimates[kind][:, mask]
                figures = estimate_figures(estimate, truth, dt, frequency, whole)
                figures["us_per_tick"] = source_cost(
                    kind, systems[kind], states, qs, F, estimate)
                case["open_loop"][kind] = figures
                errors[kind] = estimate - truth
            for kind, figures in case["open_loop"].items():
                open_rows.append(
                    f"| {label} | {_source_label(figures, kind)} | "
                    f"{csv(_mrad(figures['rms_error_rad_s']), 1)} | "
                    f"{csv(_mrad(figures['bias_rad_s']), 1)} | "
                    f"{csv(_mrad(figures['ripple_rad_s']), 1)} | "
                    f"{csv(figures['lag_ms'], 1)} | "
                    f"{figures['us_per_tick']:.0f} |")
            if case["ch5_data"] != "replay":
                notes.append(f"- {label}: {CH5} (own run): {case['ch5_data']}.")
            figure = _figure(os.path.join(out_dir, f"error_{label}.png"),
                             t[mask], errors,
                             f"{SCENARIO} {label}: estimate − truth, open loop")
            case["figure"] = os.path.basename(figure)
        for kind in SOURCES:
            result = results[f"{kind}_{label}"]
            metrics = result.metrics
            entry = {"status": metrics["status"]}
            if metrics["status"] == "ok":
                t, x = result.logs["cheat.state"]
                mask = after(t, start)
                estimate = result.logs[result.loop.systems[
                    "velocity_estimate"]][1][:, mask]
                truth = x[6:, mask]
                entry.update(
                    rms_error_rad_s=analysis.rms_error(estimate, truth).tolist(),
                    ripple_rad_s=analysis.high_frequency_rms(
                        estimate - truth, t[1] - t[0], NOISE_BAND_HZ).tolist(),
                    max_errors=errors_row(metrics))
                closed_rows.append(
                    f"| {label} | {kind} | ok | "
                    f"{csv(_mrad(entry['rms_error_rad_s']), 1)} | "
                    f"{csv(_mrad(entry['ripple_rad_s']), 1)} | "
                    f"{csv(entry['max_errors'][:3], 2)} |")
            else:
                closed_rows.append(f"| {label} | {kind} | {metrics['status']} "
                                   "| | | |")
            case["closed_loop"][kind] = entry
    lines += ["## Open loop (identical encoder samples)", "",
              "Each numeric cell: J1, …, J6.", ""] + open_rows
    lines += [""] + notes if notes else []
    lines += [""] + ranking_and_remarks(summary)
    lines += ["", "## Closed loop (the source drives the controller)", ""]
    lines += closed_rows
    lines += [""] + [f"![{label}]({case['figure']})"
                     for label, case in summary["cases"].items()
                     if "figure" in case]
    summary["readme"] = readme_section(summary)
    write_results(out_dir, lines, summary)
    return summary


def ch5_open_loop(base, own):
    """observer_ch5's "open-loop" estimate of a case: first its replay on
    the observer-driven run `base` (the same samples as every source); if
    that diverges (θ̂ runs away: open loop, f̂ enters the observer only; in
    the ch. 5 loop it also enters the controller, and there θ̂ stays
    bounded), the estimate
    the ch. 5 closed-loop run `own` logged (observer.qdot_hat, against that
    run's own true velocity: NOT the same samples as the others). Returns
    {"data": what it is, "t", "estimate", "truth", "us_per_tick"}."""
    t, truth = base.logs["q_measured"][0], base.logs["cheat.state"][1][6:]
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            estimates, t, systems = replay_estimates(base, kinds=[CH5])
        data = "replay"
        estimate, f_hat = estimates[CH5], estimates[f"{CH5}.f_hat"]
        logs, model = base.logs, base.loop.parts.model
    except (ValueError, RuntimeError) as e:
        data = ("own closed-loop run (the replay of observer + adapter on "
                "the shared samples failed: "
                f"{type(e).__name__}: {' '.join(str(e).split())[:60]})")
        if own.metrics["status"] != "ok":
            return {"data": data + f"; own run {own.metrics['status']}",
                    "t": None, "estimate": None, "truth": None,
                    "us_per_tick": None}
        systems = {CH5: (own.loop.systems["observer"],
                         own.loop.systems["friction_adapter"])}
        logs, model = own.logs, own.loop.parts.model
        t, estimate = logs["observer.qdot_hat"]
        truth = logs["cheat.state"][1][6:]
        f_hat = logs["friction_adapter.f_hat"][1]
    ticks = min(TIMING_TICKS, t.size)
    qs, F = logs["q_measured"][1], logs["controller.F_command"][1]
    states = [model.evaluate(qs[:, k]) for k in range(ticks)]
    cost = source_cost(CH5, systems[CH5], states, qs, F, estimate, f_hat)
    return {"data": data, "t": t, "estimate": estimate, "truth": truth,
            "us_per_tick": cost}


def _source_label(figures, kind):
    """A source's row label; "(own run)" when its open-loop figures are not
    from the shared samples (ch5_open_loop)."""
    return kind + ("" if figures.get("data", "replay") == "replay"
                   else " (own run)")


def _floats(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def ranking(figures):
    """The sources of one case's open-loop figures, by the mean over the
    joints of their RMS error (smallest first)."""
    return sorted(figures, key=lambda k: np.mean(figures[k]["rms_error_rad_s"]))


def remark_outcomes(figures, claimant, other):
    """(Remark 5, Remark 6) RatioOutcomes of `claimant` (a thesis observer)
    against `other` in one case's open-loop figures (module doc)."""
    less_noisy = ratio_claim(figures[claimant]["ripple_rad_s"],
                             figures[other]["ripple_rad_s"], 1.0, np.inf)
    no_delay = delay_claim(figures[claimant]["lag_ms"],
                           figures[other]["lag_ms"])
    return less_noisy, no_delay


def remark_claims(summary):
    """The claims list of Remarks 5-6 for each thesis observer against each
    alternative, over every case with an open-loop replay: the weakest
    case's level (verdicts.weakest), per case the joints where it holds."""
    cases = {label: case["open_loop"] for label, case in summary["cases"].items()
             if case["open_loop"]}
    claims = []
    for claimant in THESIS_OBSERVERS:
        for other in ALTERNATIVES:
            fives, sixes = [], []
            for label, figures in cases.items():
                if claimant in figures and other in figures:
                    five, six = remark_outcomes(figures, claimant, other)
                    fives.append((label, five))
                    sixes.append((label, six))
            ratios5 = [r for _, o in fives for r in o.ratios if np.isfinite(r)]
            text5 = (f"ripple {other} / {claimant} "
                     f"{min(ratios5):.2f}–{max(ratios5):.2f}; lower on "
                     if ratios5 else "no ripple measured; lower on ") + ", ".join(
                f"{o.axes_smaller}/6 ({label})" for label, o in fives)
            own = [label for label in cases
                   if cases[label].get(CH5, {}).get("data", "replay") != "replay"]
            if claimant == CH5 and own:
                text5 = f"{CH5}: its own run in {', '.join(own)}; " + text5
            text6 = f"lag {claimant} vs {other} [ms]: " + "; ".join(
                f"{label} {_lag_range(summary, label, claimant)} vs "
                f"{_lag_range(summary, label, other)}, less late on "
                f"{o.axes_smaller}, not late while {other} is on "
                f"{o.axes_inside} of {6 - _unmeasured(o)} judged joints"
                for label, o in sixes)
            for remark, what, thesis, text, outcomes in (
                    (5, f"less noisy than {other} (ripple > "
                        f"{NOISE_BAND_HZ:g} Hz lower on every joint)",
                     "less noisy (no size stated)", text5, fives),
                    (6, f"no delay, unlike {other} (on every judged joint "
                        f"not late, lag < {NOT_LATE_MS:g} ms, while {other} "
                        f"is, > {LATE_MS:g} ms)",
                     f"no delay (read as: not late, lag < {NOT_LATE_MS:g} ms)",
                     text6, sixes)):
                level = weakest(o.level for _, o in outcomes) if outcomes \
                    else NOT_CONFIRMED
                claims.append({
                    "id": f"remark{remark}_{claimant}_vs_{other}",
                    "claim": f"Remark {remark}: {_observer_name(claimant)} "
                             f"{what}, every case",
                    "thesis": thesis, "simulation": text,
                    "verdict": level, "confirmed": level == CONFIRMED,
                    "per_case": {label: o.as_dict() for label, o in outcomes}})
    return claims


def _unmeasured(outcome):
    return sum(not np.isfinite(r) for r in outcome.ratios)


def _lag_range(summary, label, kind):
    """The signed lag's range over the judged joints [ms] (negative: a
    lead)."""
    lag = _floats(summary["cases"][label]["open_loop"][kind]["lag_ms"])
    lag = lag[np.isfinite(lag)]
    return "–" if lag.size == 0 else f"{lag.min():.2f} … {lag.max():.2f}"


def _observer_name(kind):
    return "the ch. 5 observer (with f̂)" if kind == CH5 else \
        "the ch. 3/4 observer"


def ranking_and_remarks(summary):
    """Lines of the open-loop ranking per case (by the mean over the joints
    of the RMS error) and of the Remarks 5-6 claims (remark_claims), which
    are stored in summary["claims"] (read by reproduce's claims table) and
    the rankings in summary["rankings"]."""
    lines = ["## Ranking and the thesis' Remarks 5–6, open loop", ""]
    summary["rankings"] = {}
    for label, case in summary["cases"].items():
        figures = case["open_loop"]
        if not figures:
            continue
        ranked = ranking(figures)
        summary["rankings"][label] = ranked
        lines.append(f"- {label}: ranking by mean RMS error: " + " < ".join(
            f"{k} ({1e3 * np.mean(figures[k]['rms_error_rad_s']):.1f} mrad/s)"
            for k in ranked) + ".")
    summary["claims"] = remark_claims(summary)
    lines += ["", "| claim | thesis | simulation | verdict |", "|---|---|---|---|"]
    lines += ["| " + " | ".join(str(c[key]).replace("|", "\\|") for key in
                                ("claim", "thesis", "simulation"))
              + f" | **{c['verdict']}** |" for c in summary["claims"]]
    return lines


def readme_section(summary):
    """What the generated results (docs/RESULTS.md) show of this experiment
    (reproduce.readme_results): a title, Markdown lines (a table per case
    and source: mean RMS error, max |bias|, mean ripple, signed lag range, cost,
    closed-loop max position error; then a paragraph of the ranking and the
    Remarks' verdicts, every number from `summary`) and the figures
    (relative to the experiment's directory)."""
    quick = summary.get("quick")
    lines = [f"Every velocity source on the same simulated PUMA 560 (`{SCENARIO}`,"
             " ±10 % parametric error or the 1.5 kg payload, Table 5.2 "
             "friction), against the true joint velocity"
             + (" — **quick runs** (3 s, window from 1 s: a smoke test, not "
                "the numbers to quote)" if quick else "") + ". Open loop: "
             "every source fed the same logged encoder samples; closed loop: "
             "the source drives the ch. 4 controller. Means over the six "
             "joints [mrad/s]; lag (signed, ms: negative is a lead) over the "
             "joints judged at the task frequency (moving, error there below "
             "10 % of the motion); cost per 1 ms tick in pydrake.", "",
             "| case | source | RMS error | max \\|bias\\| | ripple > "
             f"{NOISE_BAND_HZ:g} Hz | lag [ms] | µs/tick | closed loop: "
             "max e_x, e_y, e_z [mm] |", "|---|---|---|---|---|---|---|---|"]
    for label, case in summary["cases"].items():
        for kind in ranking(case["open_loop"]) if case["open_loop"] else SOURCES:
            f = case["open_loop"].get(kind)
            closed = case["closed_loop"].get(kind, {})
            closed_text = (csv(closed["max_errors"][:3], 2)
                           if closed.get("status") == "ok"
                           else closed.get("status", "—"))
            if f is None:
                lines.append(f"| {label} | {kind} | | | | | | {closed_text} |")
                continue
            lines.append(
                f"| {label} | {_source_label(f, kind)} | "
                f"{np.mean(_mrad(f['rms_error_rad_s'])):.1f} | "
                f"{np.max(np.abs(_mrad(f['bias_rad_s']))):.1f} | "
                f"{np.mean(_mrad(f['ripple_rad_s'])):.2f} | "
                f"{_lag_range(summary, label, kind)} | "
                f"{f['us_per_tick']:.0f} | {closed_text} |")
    lines += ["", _paragraph(summary)]
    figures = [{"title": f"estimate − truth per source, {label}",
                "path": case["figure"]}
               for label, case in summary["cases"].items() if "figure" in case]
    return {"title": "Velocity estimators", "lines": lines,
            "figures": figures}


def _paragraph(summary):
    """The quotable paragraph: the ranking per case and the Remarks'
    verdicts, with the numbers."""
    parts = []
    for label, ranked in summary.get("rankings", {}).items():
        figures = summary["cases"][label]["open_loop"]
        parts.append(f"{label}: " + " < ".join(
            f"{k} {1e3 * np.mean(figures[k]['rms_error_rad_s']):.1f}"
            for k in ranked))
    own = [label for label, case in summary["cases"].items()
           if case.get("ch5_data", "replay") != "replay"]
    text = ("On identical encoder samples, the sources rank by mean RMS "
            "velocity error [mrad/s] as " + "; ".join(parts) + "."
            + (f" ({CH5} in {', '.join(own)}: its own ch. 5 closed-loop run's "
               "samples, because its observer + adapter replayed on the shared "
               "samples failed (the case's ch5_data says how).)" if own
               else ""))
    for remark, name in ((5, "less noisy"), (6, "no delay")):
        for claimant in THESIS_OBSERVERS:
            by_level = {}
            for c in summary.get("claims", []):
                if c["id"].startswith(f"remark{remark}_{claimant}_vs_"):
                    other = c["id"].split("_vs_", 1)[1]
                    by_level.setdefault(c["verdict"], []).append(other)
            if by_level:
                text += (f" Remark {remark} (\"{name}\") for "
                         f"{_observer_name(claimant)}: " + "; ".join(
                             f"{level} against {', '.join(others)}"
                             for level, others in by_level.items()) + ".")
    return text + (" (Quick runs.)" if summary.get("quick") else "")
