"""Faults are results and nothing is lost: a signal mid-run, a second writer,
a failure at initialization, a resumed experiment, atomic files."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_osc.common.files import (LOCK_NAME, OutputError, claim_output_dir,
                                    write_atomically)
from drake_osc.common import provenance
from drake_osc.thesis import reproduce, runs
from drake_osc.run import runner
from drake_osc.run.runner import read_outputs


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
    (RuntimeError("solver failed to converge"), True, "error"),
    (TypeError("a bug"), True, "error"),
])
def test_a_failure_at_initialization_is_a_result(error, at_initialization,
                                                  status):
    outcome, message, t_end, _, _ = runner.simulate(
        _Loop(_Raises(error, at_initialization=at_initialization)), 1.0)
    assert outcome == status
    assert message.startswith("at initialization: ")
    assert str(error) in message and t_end == 0.0


def test_a_solver_failure_of_the_real_loop_at_t0_is_an_error_with_its_log(
        tmp_path, monkeypatch):
    """The station's plant fails at its first step (as a contact solver that
    cannot converge would) on a state that has not diverged: "error", not
    "unstable" (an exception is no evidence of instability), and the run is
    a result with its (empty) log."""
    from drake_osc.run.scenario import load_scenario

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
    assert result.metrics["status"] == "error"
    assert "discrete solver failed" in result.metrics["message"]
    metrics, logs = read_outputs(str(tmp_path))
    assert metrics["status"] == "error" and "q_measured" in logs


def test_an_exception_on_a_diverged_state_is_unstable(tmp_path, monkeypatch):
    """The same failure once the divergence monitor finds the state diverged
    (here: a joint speed far beyond its limit) is "unstable", and the message
    gives both the monitor's reason and the exception."""
    from drake_osc.run.scenario import load_scenario

    scenario = load_scenario("ch4_roc", ["duration_s=0.5"])
    loop = runner.build(scenario)
    original = runner.Simulator

    class DivergingSimulator(original):
        def AdvanceTo(self, t):
            context = self.get_mutable_context()
            plant = loop.parts.station.plant
            plant_context = plant.GetMyMutableContextFromRoot(context)
            plant.SetVelocities(plant_context,
                                [10.0 * runner.MAX_JOINT_SPEED] * 6)
            raise RuntimeError("discrete solver failed")

    monkeypatch.setattr(runner, "Simulator", DivergingSimulator)
    result = runner.run_loop(loop, scenario, name="ch4_roc",
                             out_dir=str(tmp_path))
    assert result.metrics["status"] == "unstable"
    message = result.metrics["message"]
    assert "joint speed" in message and "discrete solver failed" in message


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
    # A run made by other code (another source hash) is simulated again.
    record = provenance.read_provenance(str(tmp_path / "runs" / "a"))
    assert record == provenance.provenance()
    provenance.write_provenance(str(tmp_path / "runs" / "a"),
                                dict(record, source_hash="0" * 64))
    runs.run_specs(specs, str(tmp_path), quick=True)
    assert calls == ["ch4_roc", "ch3_bd", "ch3_bd", "ch4_roc"], \
        "a run of other code is not reused"
    assert provenance.same_code(str(tmp_path / "runs" / "a"))
    commits = reproduce.run_commits(str(tmp_path))
    assert sum(commits.values()) == 2 and len(commits) == 1


def test_the_source_hash_is_the_code_the_process_loaded():
    """The hash is taken when the package is loaded, not at the first run
    written: a checkout edited while an experiment runs changes neither what
    the process records nor which of its own runs (an engine worker's) it
    reads back."""
    code = ("import drake_osc.common.provenance as p; "
            "print(p.source_hash.cache_info().currsize, "
            "p.provenance.cache_info().currsize)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                         text=True, check=True, cwd=provenance.REPO_ROOT)
    assert out.stdout.split() == ["1", "1"]
    # A report's header names the same commit as its runs.
    header = reproduce.run_header(quick=True, command="x")
    assert (header["git_commit"], header["git_dirty"]) == (
        provenance.provenance()["git_commit"],
        provenance.provenance()["git_dirty"])


def test_an_interrupted_run_is_not_reused_and_stops_the_experiment(tmp_path):
    specs = [runs.RunSpec("a", "ch4_roc", ["duration_s=0.2"]),
             runs.RunSpec("b", "ch3_bd", ["duration_s=0.2"])]
    # A stop requested before a run starts: it does not start.
    runner.request_stop("stopped by a test")
    try:
        with pytest.raises(runner.RunInterrupted,
                           match=r"a: not started \(stopped by a test\)"):
            runs.run_specs(specs, str(tmp_path), quick=True)
    finally:
        runner.clear_stop()
    assert not (tmp_path / "runs").exists()
    # One that comes while `a` simulates (a stop source answering from its
    # third call): `a` is written as interrupted, `b` never starts.
    calls = []

    def source():
        calls.append(1)
        return "stopped by a test" if len(calls) >= 3 else None

    try:
        with runner.stop_source(source), pytest.raises(
                runner.RunInterrupted, match="a: stopped by a test"):
            runs.run_specs(specs, str(tmp_path), quick=True)
    finally:
        runner.clear_stop()
    metrics = read_outputs(str(tmp_path / "runs" / "a"))[0]
    assert metrics["status"] == "interrupted"
    assert 0.0 < metrics["sim_time_s"] < 0.2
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


# --- interrupts of the commands that run many runs --------

def _start(*args, new_session=False):
    """The command line in a child process (new_session: in a process group
    of its own, as a terminal runs a command)."""
    return subprocess.Popen([sys.executable, "-m", "drake_osc.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=new_session)


def _read_until(process, predicate, timeout_s=300.0):
    """Reads the child's stderr until a line satisfies `predicate`; returns
    the lines read."""
    start, lines = time.monotonic(), []
    while time.monotonic() - start < timeout_s:
        line = process.stderr.readline()
        if not line:
            break
        lines.append(line)
        if predicate(line, lines):
            return lines
    process.kill()
    raise AssertionError("the expected line never came:\n" + "".join(lines))


def _progress_of_run(label):
    """A predicate: a progress line (t >= 0.05 s) of run `label`'s
    simulation."""
    return lambda line, lines: line.startswith(f"drake-osc: [{label}] t = ")


def _a_run_in_its_first_half(line, lines):
    """A predicate: a run still simulating when a signal sent now reaches
    it: a progress line of a run not half done (t < duration/2), or, where
    the workers' progress is not shown (`experiment --jobs`), the first
    run done on the engine (its worker starts the next at once)."""
    match = re.search(r"\] t = ([0-9.]+) / ([0-9.]+) s", line)
    return (match is not None and float(match[1]) < 0.5 * float(match[2])
            or line.endswith(": done on the engine\n"))


def _finish(process, signum):
    process.send_signal(signum)
    out, err = process.communicate(timeout=300)
    return out, err


REPRODUCE = ("reproduce", "--quick", "--only", "tracking_tables", "--only",
             "gain_vibration", "--no-plots")


@pytest.mark.slow
def test_an_interrupted_reproduce_marks_no_error_and_resumes(tmp_path):
    """SIGINT once the second run of the first experiment simulates (3.1_OC,
    then 3.1_BD): exit 130, one last line naming the interrupt, the
    experiment "interrupted", the other "not run", nothing "error"; the
    finished run is reused by the same command."""
    out = tmp_path / "reproduce"
    process = _start(*REPRODUCE, "--out", str(out))
    _read_until(process, _progress_of_run("3.1_BD"))
    _, err = _finish(process, signal.SIGINT)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert "reproduce interrupted by SIGINT" in last and "resumes" in last
    summary = json.loads((out / "reproduce.json").read_text())
    statuses = {e["name"]: e["status"] for e in summary["experiments"]}
    assert statuses == {"tracking_tables": "interrupted",
                        "gain_vibration": "not run"}, statuses
    runs_dir = out / "tracking_tables" / "runs"
    finished, _ = read_outputs(str(runs_dir / "3.1_OC"))
    assert finished["status"] == "ok"
    interrupted, _ = read_outputs(str(runs_dir / "3.1_BD"))
    assert interrupted["status"] == "interrupted"
    again = _start(*REPRODUCE, "--out", str(out))
    lines = _read_until(again, _progress_of_run("3.1_BD"))
    _, err = _finish(again, signal.SIGTERM)
    assert again.returncode == 143, err
    assert any("3.1_OC: reused" in line for line in lines), "".join(lines)
    assert "reproduce interrupted by SIGTERM" in err.strip().splitlines()[-1]


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    ("reproduce", *REPRODUCE[1:], "--jobs", "2"),
    ("experiment", "tracking_tables", "--quick", "--jobs", "2"),
])
def test_an_interrupt_reaches_the_runs_on_the_workers(tmp_path, command):
    """With --jobs the runs are on a LocalCluster's workers, which a
    signal to the command does not reach: SIGTERM while a run simulates
    (in its first half) stops the running runs too ("interrupted", with
    their logs), starts nothing more, and exits 143 with one line; nothing
    is "error"."""
    out = tmp_path / "out"
    process = _start(*command, "--out", str(out))
    _read_until(process, _a_run_in_its_first_half, timeout_s=300)
    started = time.monotonic()
    _, err = _finish(process, signal.SIGTERM)
    assert time.monotonic() - started < 60.0, "the workers did not stop"
    _assert_stopped_with_nothing_lost(process, err, "SIGTERM", out,
                                      command[0] == "reproduce")


def _assert_stopped_with_nothing_lost(process, err, signal_name, out,
                                      reproduce, last_line=None):
    """Exit 130/143 with one last line naming the signal (holding
    `last_line`, by default "interrupted by <signal>") and no traceback;
    some run "interrupted", every run "ok" or "interrupted" and (reproduce)
    no experiment "error"."""
    assert process.returncode == {"SIGINT": 130, "SIGTERM": 143}[signal_name], err
    assert "Traceback" not in err
    assert (last_line or f"interrupted by {signal_name}") in \
        err.strip().splitlines()[-1]
    statuses = [read_outputs(str(path.parent))[0]["status"]
                for path in out.rglob("metrics.json")]
    assert "interrupted" in statuses, statuses
    assert set(statuses) <= {"ok", "interrupted"}, statuses
    if reproduce:
        summary = json.loads((out / "reproduce.json").read_text())
        assert "error" not in {e["status"] for e in summary["experiments"]}


@pytest.mark.slow
def test_a_terminals_ctrl_c_stops_the_runs_on_the_workers(tmp_path):
    """A terminal's Ctrl-C: SIGINT to the command's whole process group,
    its LocalCluster's worker processes too (before they ignored it, a
    worker died in its run, the experiment was "error" and the command
    hung). Exit 130 within a minute, one line, the running run
    "interrupted" with its log, nothing "error"."""
    out = tmp_path / "out"
    process = _start(*REPRODUCE, "--jobs", "2", "--out", str(out),
                     new_session=True)
    _read_until(process, _a_run_in_its_first_half, timeout_s=300)
    started = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)
    try:
        _, err = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        raise AssertionError("the command did not stop within 60 s")
    assert time.monotonic() - started < 60.0
    _assert_stopped_with_nothing_lost(
        process, err, "SIGINT", out, True,
        last_line="reproduce interrupted by SIGINT")


@pytest.mark.slow
def test_an_interrupted_sweep_keeps_its_finished_rows(tmp_path):
    """SIGINT during a sweep on two workers: exit 130, one line; the rows
    written are ok or interrupted (none error), results.json says the sweep
    is not complete, and the same command reuses the finished runs."""
    out = tmp_path / "sweep"
    command = ("sweep", "ch4_roc", "--grid", "station.payload.mass_kg=0,0.5,"
               "1,1.5,2,2.5,3,3.5", "--duration", "10", "--workers", "2",
               "--out", str(out))
    process = _start(*command)
    _read_until(process, lambda line, lines: "to simulate" in line)
    time.sleep(12.0)
    _, err = _finish(process, signal.SIGINT)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    assert "sweep ch4_roc interrupted by SIGINT" in err.strip().splitlines()[-1]
    results = json.loads((out / "results.json").read_text())
    assert results["sweep"]["complete"] is False
    assert {row["status"] for row in results["rows"]} <= {"ok",
                                                          "interrupted"}
