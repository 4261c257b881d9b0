"""`drake-osc experiment --jobs N / --scheduler ADDRESS` and `drake-osc
reproduce --scheduler ADDRESS` run on the sweep's Dask engine
(drake_osc.run.engine): the same tcp/tls-only check and one-line error,
and an experiment's runs on a LocalCluster give the files a serial run
writes."""

import os
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.thesis import runs
from drake_osc.run.engine import Engine
from drake_osc.run.runner import read_outputs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXPECTED = ("drake-osc: error: --scheduler 'http://10.0.0.5:8786': expected "
            "tcp://HOST:PORT or tls://HOST:PORT (a Dask scheduler)")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "drake_osc.cli", *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


@pytest.mark.parametrize("command", [
    ["reproduce", "--quick", "--only", "gain_vibration"],
    ["experiment", "gain_vibration", "--quick"]])
def test_a_bad_scheduler_address_is_one_line_and_writes_nothing(tmp_path,
                                                                command):
    out = tmp_path / "out"
    result = _cli(*command, "--out", str(out), "--scheduler",
                  "http://10.0.0.5:8786")
    assert result.returncode == 2
    assert result.stderr.strip() == EXPECTED
    assert not out.exists()


@pytest.mark.parametrize("args, expected", [
    (["--jobs", "0"], "drake-osc: error: --jobs 0: must be >= 1"),
    (["--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "drake-osc: error: --jobs applies to the embedded LocalCluster only (the "
     "scheduler's cluster has its own workers)")])
def test_bad_jobs_for_an_experiment_is_one_line(tmp_path, args, expected):
    result = _cli("experiment", "gain_vibration", "--quick", "--out",
                  str(tmp_path / "out"), *args)
    assert result.returncode == 2
    assert result.stderr.strip() == expected
    assert not (tmp_path / "out").exists()


def test_runs_on_a_local_cluster_of_one_worker_equal_the_serial_runs(tmp_path):
    specs = [runs.RunSpec(f"r{k}", "ch4_roc", ["duration_s=0.2",
                                                "metrics.error_window_s=[0.1, -1]",
                                                f"controller.k_i={gains}"])
             for k, gains in enumerate(["[2000, 2000, 2000, 3000, 3000, 3000]",
                                        "[0, 0, 0, 0, 0, 0]"])]
    serial = runs.run_specs(specs, str(tmp_path / "serial"), quick=True)
    said = []
    with Engine(workers=1) as engine, runs.on_engine(engine):
        parallel = runs.run_specs(specs, str(tmp_path / "engine"), quick=True,
                                  progress=said.append)
    assert said[0] == "2 run(s) on LocalCluster, 1 worker(s)"
    for spec in specs:
        assert parallel[spec.label].metrics["status"] == "ok"
        metrics, logs = read_outputs(str(tmp_path / "engine" / "runs" / spec.label))
        _, serial_logs = read_outputs(str(tmp_path / "serial" / "runs" / spec.label))
        assert metrics["max_abs_position_error_mm"] == \
            serial[spec.label].metrics["max_abs_position_error_mm"]
        assert set(logs) == set(serial_logs)
        for name in logs:
            # the same seeded run; a worker process differs from this one in
            # the last bits of a few samples (3e-15 relative, measured), so
            # to 1e-12, not bit for bit
            np.testing.assert_allclose(logs[name][1], serial_logs[name][1],
                                       rtol=1e-12, atol=1e-15)
        assert (tmp_path / "engine" / "runs" / spec.label / "scenario.yaml"
                ).read_text() == (tmp_path / "serial" / "runs" / spec.label /
                                  "scenario.yaml").read_text()
    # a second call inside on_engine simulates nothing (all reused)
    said.clear()
    with Engine(workers=1) as engine, runs.on_engine(engine):
        runs.run_specs(specs, str(tmp_path / "engine"), quick=True,
                       progress=said.append)
    assert all("reused" in s for s in said)


@pytest.mark.parametrize("command", [
    ["experiment", "gain_vibration", "--quick"],
    ["reproduce", "--quick", "--only", "gain_vibration"]])
def test_a_command_runs_on_a_cluster_started_outside_it(tmp_path, command):
    """--scheduler ADDRESS: the command connects to a Dask cluster it did not
    start (here a LocalCluster of this test), runs its runs there and leaves
    the cluster running."""
    from distributed import Client, LocalCluster

    out = tmp_path / "out"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        result = _cli(*command, "--out", str(out), "--scheduler",
                      cluster.scheduler_address)
        assert result.returncode == 0, result.stderr[-2000:]
        assert "1 worker(s)" in result.stderr and \
            cluster.scheduler_address in result.stderr
        with Client(cluster) as client:  # still up, its worker too
            assert len(client.scheduler_info()["workers"]) == 1
    assert any(out.rglob("metrics.json"))
