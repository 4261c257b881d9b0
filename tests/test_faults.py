"""Faults are results and nothing is lost: a signal mid-run, a second writer,
a failure at initialization, a resumed experiment, atomic files."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_osc.common.files import (LOCK_NAME, OutputError, claim_output_dir,
                                    write_atomically)
from drake_osc.experiments import runs
from drake_osc.loops import runner
from drake_osc.loops.runner import read_outputs


def _start_run(out_dir, *extra, duration=30.0):
    return subprocess.Popen(
        [sys.executable, "-m", "drake_osc.cli", "run", "ch4_roc", "--duration",
         str(duration), "--out", str(out_dir), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_progress(process, min_time_s=0.05, timeout_s=120.0):
    """Reads the child's stderr until a progress line reports t >= min_time_s."""
    start = time.monotonic()
    lines = []
    while time.monotonic() - start < timeout_s:
        line = process.stderr.readline()
        if not line:
            break
        lines.append(line)
        if " t = " in line:
            t = float(line.split(" t = ")[1].split(" /")[0])
            if t >= min_time_s:
                return lines
    raise AssertionError("no progress from the run:\n" + "".join(lines))


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130),
                                          (signal.SIGTERM, 143)])
def test_a_signal_mid_run_writes_an_interrupted_run(tmp_path, signum, code):
    out = tmp_path / "run"
    process = _start_run(out)
    _wait_for_progress(process, min_time_s=0.05)
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode == code, err
    assert "Traceback" not in err
    assert "interrupted" in err.strip().splitlines()[-1]
    metrics, logs = read_outputs(str(out))
    assert metrics["status"] == "interrupted"
    assert 0.05 <= metrics["sim_time_s"] < 30.0
    assert metrics["message"].startswith("stopped by SIG")
    times, q = logs["q_measured"]
    assert times.size > 40 and q.shape == (6, times.size)
    assert times[-1] <= metrics["sim_time_s"] + 1e-9
    assert not (out / LOCK_NAME).exists()


def test_a_second_run_into_a_held_directory_is_refused(tmp_path):
    out = tmp_path / "run"
    first = _start_run(out)
    try:
        _wait_for_progress(first)
        second = subprocess.run(
            [sys.executable, "-m", "drake_osc.cli", "run", "ch4_roc",
             "--duration", "0.2", "--out", str(out)],
            capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and f"in use by drake-osc process {first.pid}" \
            in lines[0]
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    assert first.returncode == 130
    assert read_outputs(str(out))[0]["scenario"] == "ch4_roc"


def test_a_dead_process_claim_is_taken_over(tmp_path):
    finished = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True, check=True)
    (tmp_path / LOCK_NAME).write_text(finished.stdout.strip())
    with claim_output_dir(str(tmp_path)) as claim:
        assert (tmp_path / LOCK_NAME).read_text() == str(os.getpid())
        with pytest.raises(OutputError, match="in use"):
            # A live holder (a child that sleeps) is not taken over.
            child = subprocess.Popen([sys.executable, "-c",
                                      "import time; time.sleep(30)"])
            try:
                other = tmp_path / "other"
                other.mkdir()
                (other / LOCK_NAME).write_text(str(child.pid))
                claim_output_dir(str(other))
            finally:
                child.kill()
                child.wait()
    assert claim.directory == str(tmp_path)
    assert not (tmp_path / LOCK_NAME).exists()


class _Raises(LeafSystem):
    """Raises `error` in its initialization event (or in its periodic update)."""

    def __init__(self, error, *, at_initialization):
        super().__init__()
        self.DeclareDiscreteState(1)
        event = (self.DeclareInitializationDiscreteUpdateEvent
                 if at_initialization else
                 lambda update: self.DeclarePeriodicDiscreteUpdateEvent(
                     period_sec=1e-3, offset_sec=0.05, update=update))

        def fail(context, state):
            raise error

        event(fail)


class _Loop:
    def __init__(self, system):
        builder = DiagramBuilder()
        builder.AddSystem(system)
        self.diagram = builder.Build()


@pytest.mark.parametrize("error, at_initialization, status", [
    (RuntimeError("solver failed to converge"), True, "unstable"),
    (TypeError("a bug"), True, "error"),
])
def test_a_failure_at_initialization_is_a_result(error, at_initialization,
                                                  status):
    outcome, message, t_end, _, _ = runner.simulate(
        _Loop(_Raises(error, at_initialization=at_initialization)), 1.0)
    assert outcome == status
    assert message.startswith("at initialization: ")
    assert str(error) in message and t_end == 0.0


def test_a_solver_failure_of_the_real_loop_at_t0_is_unstable_with_its_log(
        tmp_path, monkeypatch):
    """The station's plant fails at its first step (as a contact solver that
    cannot converge would): the run is a result with its (empty) log."""
    from drake_osc.loops.scenario import load_scenario

    scenario = load_scenario("ch4_roc", ["duration_s=0.5"])
    loop = runner.build(scenario)
    plant = loop.parts.station.plant
    original = runner.Simulator

    class FailingSimulator(original):
        def Initialize(self):
            raise RuntimeError(f"{plant.get_name()}: discrete solver failed")

    monkeypatch.setattr(runner, "Simulator", FailingSimulator)
    result = runner.run_loop(loop, scenario, name="ch4_roc",
                             out_dir=str(tmp_path))
    assert result.metrics["status"] == "unstable"
    assert "discrete solver failed" in result.metrics["message"]
    metrics, logs = read_outputs(str(tmp_path))
    assert metrics["status"] == "unstable" and "q_measured" in logs


def test_an_experiment_resumes_from_its_finished_runs(tmp_path, monkeypatch):
    calls = []
    real_run = runner.run

    def counting_run(scenario, **kwargs):
        calls.append(kwargs["name"])
        return real_run(scenario, **kwargs)

    monkeypatch.setattr(runner, "run", counting_run)
    specs = [runs.RunSpec("a", "ch4_roc", ["duration_s=0.2"]),
             runs.RunSpec("b", "ch3_bd", ["duration_s=0.2"])]
    first = runs.run_specs(specs, str(tmp_path), quick=True)
    assert calls == ["ch4_roc", "ch3_bd"]
    notes = []
    again = runs.run_specs(specs, str(tmp_path), quick=True, progress=notes.append)
    assert calls == ["ch4_roc", "ch3_bd"], "finished runs are not simulated again"
    assert all("reused" in note for note in notes)
    for label in ("a", "b"):
        assert again[label].metrics == json.loads(json.dumps(
            runner.json_ready(first[label].metrics)))
        np.testing.assert_array_equal(again[label].logs["q_measured"][1],
                                      first[label].logs["q_measured"][1])
    specs[1] = runs.RunSpec("b", "ch3_bd", ["duration_s=0.3"])
    runs.run_specs(specs, str(tmp_path), quick=True)
    assert calls == ["ch4_roc", "ch3_bd", "ch3_bd"], "a changed scenario runs"


def test_an_interrupted_run_is_not_reused_and_stops_the_experiment(tmp_path):
    specs = [runs.RunSpec("a", "ch4_roc", ["duration_s=0.2"]),
             runs.RunSpec("b", "ch3_bd", ["duration_s=0.2"])]
    runner.request_stop("stopped by a test")
    try:
        with pytest.raises(runner.RunInterrupted, match="a: stopped by a test"):
            runs.run_specs(specs, str(tmp_path), quick=True)
    finally:
        runner.clear_stop()
    assert read_outputs(str(tmp_path / "runs" / "a"))[0]["status"] == "interrupted"
    assert not (tmp_path / "runs" / "b").exists()
    results = runs.run_specs(specs, str(tmp_path), quick=True)
    assert results["a"].metrics["status"] == "ok"


def test_a_failed_write_leaves_the_previous_file_whole(tmp_path):
    path = tmp_path / "metrics.json"
    path.write_text('{"status": "ok"}\n')

    def half_then_fail(f):
        f.write('{"status": ')
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomically(str(path), half_then_fail)
    assert json.loads(path.read_text()) == {"status": "ok"}
    assert os.listdir(tmp_path) == ["metrics.json"]
