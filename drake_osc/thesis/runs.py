"""Running an experiment's scenarios, shared by every experiment module.

An experiment lists its runs as RunSpecs (a label, a scenario, overrides);
run_specs runs them and writes each run's outputs to
out_dir/runs/<label>/ (metrics.json, log.npz, scenario.yaml), which the
report (`drake-osc reproduce`), plotting and replay read. The helpers below
read what every experiment reads of a run: the quick-mode overrides, a time
window of a log, the max tracking errors of its metrics.
"""

import contextlib
import dataclasses as dc
import json
import os
import tempfile

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from drake_osc.common.files import write_atomically
from drake_osc.common.provenance import PROVENANCE, same_code
from drake_osc.run import runner
from drake_osc.run.engine import TaskNotStarted
from drake_osc.run.progress import SimulationProgress
from drake_osc.run.scenario import load_scenario


@dc.dataclass
class RunSpec:
    """One run of an experiment: a scenario and its overrides."""
    label: str
    scenario: str
    overrides: list = dc.field(default_factory=list)


# The fast path (systems.fused_controller, systems.fused_force_motion) for
# the experiments whose subject is not the composition of systems (all but
# velocity_quality and velocity_estimators, which study the velocity
# sources): the same metrics (tests/test_fused.py; contact_tables' quick
# runs equal the composed ones bit for bit, measured on one machine)
# in less time: about 0.6 of the composed tick in free motion (the bench);
# in contact, where the plant's contact solve is most of the tick, whole
# runs gain little (ch8_oc_damping, 4 s, four runs of each: 9.95 s composed,
# 9.62 s fused).
FAST_PATH = ["controller.fused=true"]


def quick_overrides(quick, duration, window_start):
    """The overrides of a quick run: `duration` s, errors measured over
    t >= window_start s; none for a full run (the scenario's own)."""
    if not quick:
        return []
    return [f"duration_s={duration}", f"metrics.error_window_s=[{window_start}, -1]"]


def previous_result(run_dir, scenario):
    """The RunResult of run_dir if it holds a finished run of exactly
    `scenario` (same resolved scenario.yaml, status other than
    "interrupted") made by this code (common.provenance.same_code: the
    package's source hash), rebuilt without simulating (its loop built
    anew); else None."""
    if not same_code(run_dir):
        return None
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


_ENGINE = []  # the engine of on_engine, innermost last


@contextlib.contextmanager
def on_engine(engine):
    """While active, run_specs simulates the runs it does not reuse as tasks
    of `engine` (a drake_osc.run.engine.Engine: a LocalCluster or an
    existing Dask scheduler, the sweep's), in parallel, instead of one after
    the other in this process: `drake-osc experiment NAME --jobs N` or
    `--scheduler ADDRESS`. Each task carries the resolved scenario as YAML
    and returns the run's metrics and log (simulate_run_task); this process
    writes them to out_dir/runs/<label>/ as a serial run does, so the
    experiment reads the same files either way."""
    _ENGINE.append(engine)
    try:
        yield engine
    finally:
        _ENGINE.pop()


def simulate_run_task(scenario_yaml, name):
    """One run on an engine's worker: {"metrics.json", "log.npz"} as bytes
    (runner.run writing into a temporary directory of the worker)."""
    from drake_osc.run.scenario import scenario_from_yaml

    scenario = scenario_from_yaml(scenario_yaml)
    with tempfile.TemporaryDirectory(prefix="drake_osc_run_") as directory:
        runner.run(scenario, name=name, out_dir=directory)
        files = {}
        for filename in ("metrics.json", "log.npz", PROVENANCE):
            with open(os.path.join(directory, filename), "rb") as f:
                files[filename] = f.read()
    return files


def _run_on_engine(engine, pending, out_dir, progress):
    """Simulates the (spec, scenario) pairs `pending` as tasks of `engine`
    and writes each run's outputs; a task that fails raises here (a run
    that fails while simulating is a result, status "unstable"/"error").
    After a stop request (the engine's, engine module doc) the runs it
    interrupted are written as such and the ones it kept from starting are
    not; then runner.RunInterrupted says how many of each."""
    if progress:
        progress(f"{len(pending)} run(s) on {engine.description}")
    tasks = [(yaml_dump_typed(scenario), spec.scenario)
             for spec, scenario in pending]
    interrupted, not_started = [], []
    for index, files, error in engine.map(simulate_run_task, tasks,
                                          key_prefix="experiment-run"):
        spec, scenario = pending[index]
        if isinstance(error, TaskNotStarted):
            not_started.append(spec.label)
            continue
        if error is not None:
            raise RuntimeError(f"{spec.label}: the engine's task failed "
                               f"({type(error).__name__}: {error})")
        if json.loads(files["metrics.json"]).get("status") == "interrupted":
            interrupted.append(spec.label)
        run_dir = os.path.join(out_dir, "runs", spec.label)
        os.makedirs(run_dir, exist_ok=True)
        for filename, data in files.items():
            write_atomically(os.path.join(run_dir, filename),
                             lambda f, data=data: f.write(data), mode="wb")
        write_atomically(os.path.join(run_dir, "scenario.yaml"),
                         lambda f, text=tasks[index][0]: f.write(text))
        if progress:
            progress(f"{spec.label}: done on the engine")
    if interrupted or not_started:
        raise runner.RunInterrupted(
            f"{len(interrupted)} run(s) interrupted ({', '.join(interrupted)}),"
            f" {len(not_started)} not started; "
            f"{len(pending) - len(interrupted) - len(not_started)} finished")


def run_specs(specs, out_dir, *, quick, progress=None):
    """Runs each spec; returns {label: RunResult}; writes each run's outputs.

    A run whose directory already holds its finished results (same resolved
    scenario) is not simulated again (previous_result). A run stopped by a
    stop request raises runner.RunInterrupted once its outputs are written.
    Inside on_engine(engine), the runs not reused are simulated as the
    engine's tasks, then read back like reused ones."""
    if _ENGINE:
        pending = []
        for spec in specs:
            scenario = load_scenario(spec.scenario, spec.overrides)
            if previous_result(os.path.join(out_dir, "runs", spec.label),
                               scenario) is None:
                pending.append((spec, scenario))
        if pending:
            _run_on_engine(_ENGINE[-1], pending, out_dir, progress)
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
        reason = runner.stop_requested()
        if reason is not None:  # the schedule ends: this run does not start
            raise runner.RunInterrupted(f"{spec.label}: not started ({reason})")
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
