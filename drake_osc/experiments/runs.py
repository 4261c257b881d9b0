"""Running an experiment's scenarios, shared by every experiment module.

An experiment lists its runs as RunSpecs (a label, a scenario, overrides);
run_specs runs them and writes each run's outputs to
out_dir/runs/<label>/ (metrics.json, log.npz, scenario.yaml), which the
report (`drake-osc reproduce`), plotting and replay read. The helpers below
read what every experiment reads of a run: the quick-mode overrides, a time
window of a log, the max tracking errors of its metrics.
"""

import dataclasses as dc
import os

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from drake_osc.common.files import write_atomically
from drake_osc.loops import runner
from drake_osc.loops.progress import SimulationProgress
from drake_osc.loops.scenario import load_scenario


@dc.dataclass
class RunSpec:
    """One run of an experiment: a scenario and its overrides."""
    label: str
    scenario: str
    overrides: list = dc.field(default_factory=list)


def quick_overrides(quick, duration, window_start):
    """The overrides of a quick run: `duration` s, errors measured over
    t >= window_start s; none for a full run (the scenario's own)."""
    if not quick:
        return []
    return [f"duration_s={duration}", f"metrics.error_window_s=[{window_start}, -1]"]


def previous_result(run_dir, scenario):
    """The RunResult of run_dir if it holds a finished run of exactly
    `scenario` (same resolved scenario.yaml, status other than
    "interrupted"), rebuilt without simulating (its loop built anew); else
    None."""
    try:
        with open(os.path.join(run_dir, "scenario.yaml")) as f:
            saved = f.read()
        metrics, logs = runner.read_outputs(run_dir)
    except (OSError, ValueError):
        return None
    if saved != yaml_dump_typed(scenario) or metrics.get("status") in (
            None, "interrupted"):
        return None
    return runner.RunResult(metrics, logs, runner.build(scenario))


def run_specs(specs, out_dir, *, quick, progress=None):
    """Runs each spec; returns {label: RunResult}; writes each run's outputs.

    A run whose directory already holds its finished results (same resolved
    scenario) is not simulated again (previous_result). A run stopped by a
    stop request raises runner.RunInterrupted once its outputs are written."""
    results = {}
    for spec in specs:
        scenario = load_scenario(spec.scenario, spec.overrides)
        run_dir = os.path.join(out_dir, "runs", spec.label)
        result = previous_result(run_dir, scenario)
        if result is not None:
            if progress:
                progress(f"{spec.label}: reused (finished, scenario unchanged)")
            results[spec.label] = result
            continue
        if progress:
            progress(f"{spec.label}: {spec.scenario} {' '.join(spec.overrides)}")
        bar = SimulationProgress(scenario.duration_s, label=spec.label)
        try:
            result = runner.run(scenario, name=spec.scenario, progress=bar)
        finally:
            bar.close()
        runner.write_outputs(run_dir, result.metrics, result.logs)
        write_atomically(os.path.join(run_dir, "scenario.yaml"),
                         lambda f: f.write(yaml_dump_typed(scenario)))
        if result.metrics["status"] == "interrupted":
            raise runner.RunInterrupted(
                f"{spec.label}: {result.metrics['message']}")
        results[spec.label] = result
    return results


def errors_row(metrics):
    """A run's max |e| per axis [mm, mm, mm, deg, deg, deg] over its error
    window (metrics.error_window_s), as the thesis' tables give it; NaNs when
    the run has none (it failed)."""
    if metrics.get("max_abs_position_error_mm") is None:
        return [np.nan] * 6
    return metrics["max_abs_position_error_mm"] + \
        metrics["max_abs_orientation_error_deg"]


def after(times, start):
    """The mask of the log samples at t >= start [s] (a window to the end)."""
    return times >= start - 1e-9
