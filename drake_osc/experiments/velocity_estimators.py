"""Issue 15: every velocity source on the same runs, against the true velocity.

    drake-osc experiment velocity_estimators [--quick] [--out DIR]

The sources are the kinds of loops.wiring.VELOCITY_SOURCES: the ch. 4
model-based observer, the backward difference + 100 Hz Butterworth, the
steady-state Kalman filter on a constant-acceleration model
(systems.kalman_velocity), Levant's second-order differentiator
(systems.levant_differentiator) and the model-based Kalman filter
(systems.model_based_kalman, nominal dynamics + applied force, friction
unmodelled).

Open loop: the robust observer-controller (ch4_roc) tracks the circle once
per case; every source is then fed the SAME logged encoder samples (and the
sources that integrate the dynamics the same logged force command) in a
replay diagram (a zero-order hold of the logged q_measured and F_command,
OperationalSpaceDynamics, the sources wired by wiring.add_velocity_source,
exactly as in a loop), so every estimator sees identical data. Closed loop:
ch4_roc with each source driving the controller, its gains unchanged. Per
source and joint: RMS error against the true velocity, bias (mean error),
lag at the task frequency (from the phase of its f0 component over whole
periods; "–" for a joint moving less than 5 mrad/s at f0, or with less than
a period), ripple (RMS of the error above 20 Hz), and the measured cost in
µs per tick (pydrake, one system stepped alone: output + discrete update,
the shared opspace evaluation not included).
"""

import dataclasses as dc
import os
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_osc.experiments.report import csv, write_results
from drake_osc.experiments.runs import RunSpec, after, errors_row, run_specs
from drake_osc.loops.wiring import (VELOCITY_SOURCES, add_opspace,
                                    add_velocity_source)
from drake_osc.math import signals as analysis

SCENARIO = "ch4_roc"
NOISE_BAND_HZ = 20.0  # above the circle's harmonics: "ripple"
MIN_LAG_AMPLITUDE = 0.005  # rad/s at f0
TIMING_TICKS = 1000
FORCE_KINDS = ("observer", "model_kalman")  # the sources that take F_command
# (label, frequency [Hz], extra overrides); the quick mode runs the first.
CASES = (("f0.5", 0.5, []), ("f0.1", 0.1, []),
         ("f0.5_noise", 0.5, ["station.encoders.noise_std_counts=1.0"]))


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
    """({kind: (6, n) joint-velocity estimate}, t) of each source fed the
    logged q_measured (and, for the observer, controller.F_command) of the
    closed-loop RunResult `result`, on the log's sample times."""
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
            builder, parts, kind, config, opspace, force, name=kind)
        systems[kind] = system
        loggers[kind] = LogVectorOutput(
            system.GetOutputPort(estimate.split(".", 1)[1]), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(t[-1])
    context = simulator.get_context()
    estimates = {}
    for kind, logger in loggers.items():
        log = logger.FindLog(context)
        estimates[kind] = log.data()[:, :t.size]
    return estimates, t, systems


def microseconds_per_tick(system, states, qs, F, ticks=TIMING_TICKS):
    """Wall µs per tick of `system` stepped alone with its inputs fixed to
    the logged samples: the joint-velocity output and the discrete update
    (EvalUniquePeriodicDiscreteUpdate), median of 3 passes."""
    context = system.CreateDefaultContext()
    estimate = (system.GetOutputPort("qdot_hat")
                if system.HasOutputPort("qdot_hat")
                else system.GetOutputPort("qdot_filtered"))
    has_F = system.HasInputPort("F_command")
    q_port, opspace_port = (system.get_input_port_q_measured(),
                            system.get_input_port_opspace())
    q_port.FixValue(context, qs[:, 0])
    opspace_port.FixValue(context, states[0])
    if has_F:
        system.get_input_port_F_command().FixValue(context, F[:, 0])
    system.ExecuteInitializationEvents(context)
    passes = []
    for _ in range(3):
        start = time.perf_counter()
        for k in range(ticks):
            q_port.FixValue(context, qs[:, k])
            opspace_port.FixValue(context, states[k])
            if has_F:
                system.get_input_port_F_command().FixValue(context, F[:, k])
            estimate.Eval(context)
            context.SetDiscreteState(
                system.EvalUniquePeriodicDiscreteUpdate(context))
        passes.append((time.perf_counter() - start) / ticks * 1e6)
    return float(np.median(passes))


def estimate_figures(estimate, truth, dt, frequency, whole):
    """RMS error, bias, ripple (rad/s) and lag (ms) per joint of one
    estimate over the window (whole: the sub-mask of whole periods of f0,
    None if the window is shorter than one period)."""
    error = estimate - truth
    if whole is None:
        lag = np.full(6, np.nan)
    else:
        lag = 1e3 * analysis.lag_at_frequency_s(
            estimate[:, whole], truth[:, whole], dt, frequency,
            min_amplitude=MIN_LAG_AMPLITUDE)
    return {"rms_error_rad_s": analysis.rms_error(estimate, truth).tolist(),
            "bias_rad_s": error.mean(axis=1).tolist(),
            "ripple_rad_s": analysis.high_frequency_rms(
                error, dt, NOISE_BAND_HZ).tolist(),
            "lag_ms": lag.tolist()}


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


def run(out_dir, *, quick=False, progress=None):
    """Every velocity source, open loop on the same logged encoder samples
    and closed loop, on ch4_roc (circle at 0.5 and 0.1 Hz, ±10 % parametric
    error, Table 5.2 friction; encoder noise off and, at 0.5 Hz, 1 count).
    Quick: the 0.5 Hz case only, 3 s, window from 1 s."""
    duration, start = (3.0, 1.0) if quick else (25.0, 5.0)
    cases = CASES[:1] if quick else CASES
    specs = [RunSpec(f"{kind}_{label}", SCENARIO, [
                 f"duration_s={duration}", f"metrics.error_window_s=[{start}, -1]",
                 f"trajectory.frequency_hz={f}",
                 f"controller.velocity_source={kind}"] + extra)
             for label, f, extra in cases for kind in VELOCITY_SOURCES]
    results = run_specs(specs, out_dir, quick=quick, progress=progress)
    lines = [f"# Velocity estimators on one truth model"
             f"{' (quick runs)' if quick else ''}", "",
             f"{SCENARIO}, errors against the simulation's true joint velocity "
             f"over t ≥ {start} s, per joint J1…J6 [mrad/s; lag in ms, > 0 "
             f"late; ripple = RMS of the error above {NOISE_BAND_HZ:g} Hz; bias "
             "= mean error]. Open loop: every source fed the same logged "
             "encoder samples of the observer-driven run. Closed loop: the "
             "source drives the ch. 4 controller (its gains unchanged); max "
             "tracking errors over the window. Cost: µs per tick of the "
             "system stepped alone in pydrake (measured on this machine).", ""]
    summary = {"quick": quick, "cases": {}}
    header = ("| case | source | RMS error | bias | ripple | lag [ms] | "
              "µs/tick |")
    open_rows = [header, "|---|---|---|---|---|---|---|"]
    closed_rows = ["| case | source | status | RMS error | ripple | "
                   "max e_x,e_y,e_z [mm] |", "|---|---|---|---|---|---|"]
    for label, frequency, _ in cases:
        base = results[f"observer_{label}"]
        case = {"open_loop": {}, "closed_loop": {}}
        summary["cases"][label] = case
        if base.metrics["status"] != "ok":
            lines += [f"{label}: the observer run is "
                      f"{base.metrics['status']}; no open-loop replay.", ""]
        else:
            estimates, t, systems = replay_estimates(base)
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
            for kind, estimate in estimates.items():
                figures = estimate_figures(estimate[:, mask], truth, dt,
                                           frequency, whole)
                figures["us_per_tick"] = microseconds_per_tick(
                    systems[kind], states, qs, F, ticks)
                case["open_loop"][kind] = figures
                errors[kind] = estimate[:, mask] - truth
                open_rows.append(
                    f"| {label} | {kind} | "
                    f"{csv(1e3 * np.array(figures['rms_error_rad_s']), 1)} | "
                    f"{csv(1e3 * np.array(figures['bias_rad_s']), 1)} | "
                    f"{csv(1e3 * np.array(figures['ripple_rad_s']), 1)} | "
                    f"{csv(figures['lag_ms'], 1)} | "
                    f"{figures['us_per_tick']:.0f} |")
            figure = _figure(os.path.join(out_dir, f"error_{label}.png"),
                             t[mask], errors,
                             f"{SCENARIO} {label}: estimate − truth, open loop")
            case["figure"] = os.path.basename(figure)
        for kind in VELOCITY_SOURCES:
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
                    f"{csv(1e3 * np.array(entry['rms_error_rad_s']), 1)} | "
                    f"{csv(1e3 * np.array(entry['ripple_rad_s']), 1)} | "
                    f"{csv(entry['max_errors'][:3], 2)} |")
            else:
                closed_rows.append(f"| {label} | {kind} | {metrics['status']} "
                                   "| | | |")
            case["closed_loop"][kind] = entry
    lines += ["## Open loop (identical encoder samples)", "",
              "Each numeric cell: J1, …, J6.", ""] + open_rows
    lines += [""] + ranking_and_remarks(summary)
    lines += ["", "## Closed loop (the source drives the controller)", ""]
    lines += closed_rows
    lines += [""] + [f"![{label}]({case['figure']})"
                     for label, case in summary["cases"].items()
                     if "figure" in case]
    write_results(out_dir, lines, summary)
    return summary


def ranking_and_remarks(summary):
    """Lines of the open-loop ranking (by the mean over the joints of the RMS
    error) and the thesis' Remarks 5 ("less noisy": the observer's ripple
    below the alternative's on every joint) and 6 ("no delay": the
    observer's |lag| below the alternative's on every joint with a lag; a
    negative lag is a lead, as far from "no delay" as a lag),
    judged against each alternative per case; stored in summary["verdicts"]."""
    lines = ["## Ranking and the thesis' Remarks 5–6, open loop", ""]
    verdicts = summary.setdefault("verdicts", {})
    for label, case in summary["cases"].items():
        figures = case["open_loop"]
        if "observer" not in figures:
            continue
        ranked = sorted(figures, key=lambda k: np.mean(
            figures[k]["rms_error_rad_s"]))
        lines.append(f"{label}: ranking by mean RMS error: " + " < ".join(
            f"{k} ({1e3 * np.mean(figures[k]['rms_error_rad_s']):.1f} mrad/s)"
            for k in ranked) + ".")
        observer = figures["observer"]
        per_case = verdicts.setdefault(label, {"ranking": ranked})
        for other in ranked:
            if other == "observer":
                continue
            ripple = np.array(observer["ripple_rad_s"]) < np.array(
                figures[other]["ripple_rad_s"])
            lag_o = np.array(observer["lag_ms"], dtype=float)
            lag_a = np.array(figures[other]["lag_ms"], dtype=float)
            moving = np.isfinite(lag_o) & np.isfinite(lag_a)
            less_lag = bool(np.any(moving) and np.all(
                np.abs(lag_o[moving]) < np.abs(lag_a[moving])))
            per_case[other] = {"observer_less_noisy": bool(np.all(ripple)),
                               "observer_less_lag": less_lag}
            lines.append(
                f"- vs {other}: Remark 5 (observer less noisy) "
                f"**{'yes' if np.all(ripple) else 'no'}** (observer ripple "
                f"lower on {int(ripple.sum())}/6 joints); Remark 6 (observer "
                f"|lag| smaller) **{'yes' if less_lag else 'no'}** (lags "
                f"observer {csv(lag_o, 1)} ms vs {csv(lag_a, 1)} ms).")
        lines.append("")
    return lines
