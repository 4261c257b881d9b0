"""`drake-osc sweep` and its engine: grid and seeds, a LocalCluster sweep and
its resume, failed runs as rows, loopback only, bad input."""

import csv
import json
import os
import subprocess
import sys

import psutil
import pytest

from drake_osc.run import engine as E
from drake_osc.run import sweep as S
from drake_osc.run.scenario import ScenarioError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "drake_osc.cli", *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


# ---------------------------------------------------------------------------
# Parsing (no simulation).
# ---------------------------------------------------------------------------

def test_grid_values_split_at_top_level_commas_only():
    assert S.split_values("1, 2.5,3") == ["1", "2.5", "3"]
    assert S.split_values("[1, 2], {a: 3, b: 4}, 'x,y'") == [
        "[1, 2]", "{a: 3, b: 4}", "'x,y'"]
    assert S.parse_grid(["a.b=1,2", "c=[1, 2],[3, 4]"]) == [
        ("a.b", ["1", "2"]), ("c", ["[1, 2]", "[3, 4]"])]
    for bad in (["novalue"], ["=1,2"], ["a=1,,2"], ["a=1", "a=2"]):
        with pytest.raises(ScenarioError, match="--grid"):
            S.parse_grid(bad)


def test_seeds_are_a_half_open_range():
    assert S.parse_seeds("0:4") == range(0, 4)
    assert S.parse_seeds("2007:2010") == range(2007, 2010)
    for bad in ("4", "3:1", "2:2", "-1:3", "a:b", ":", ""):
        with pytest.raises(ScenarioError, match="--seeds"):
            S.parse_seeds(bad)


def test_rows_flatten_metrics_and_csv_has_every_column():
    assert S.flatten({"a": {"b": [1, 2]}, "c": "x", "d": [[1, 2]]}) == {
        "a.b[0]": 1, "a.b[1]": 2, "c": "x", "d[0][0]": 1, "d[0][1]": 2}
    run = S.SweepRun(0, {"station.payload.mass_kg": 1.5}, "yaml", "abc")
    row = S.make_row(run, {"metrics": {"status": "ok", "message": "",
                                       "max_abs_position_error_mm": [1, 2, 3]},
                           "summary": {"worker": "h:1", "task_time_s": 0.5}})
    assert row["run_id"] == "abc" and row["status"] == "ok"
    assert row["station.payload.mass_kg"] == 1.5
    assert row["max_abs_position_error_mm[2]"] == 3
    text = S.csv_text([row, {"run_id": "d", "status": "error", "message": "boom"}])
    rows = list(csv.DictReader(text.splitlines()))
    assert rows[1]["status"] == "error" and rows[1]["max_abs_position_error_mm[2]"] == ""
    assert S.row_value("1.5") == 1.5 and S.row_value("[1, 2]") == "[1, 2]"
    assert S.row_value("!Hold {}") == "!Hold {}"


@pytest.mark.parametrize("address", ["tcp://10.1.2.3:8786", "tls://host.example:1"])
def test_scheduler_addresses_tcp_and_tls_are_accepted(address):
    assert E.check_scheduler_address(address) == address


@pytest.mark.parametrize("address", ["http://h:8786", "inproc://x", "h:8786",
                                     "tcp://h", "tcp://:8786", "ws://h:1"])
def test_other_scheduler_addresses_are_refused(address):
    with pytest.raises(ScenarioError, match="--scheduler"):
        E.check_scheduler_address(address)


# ---------------------------------------------------------------------------
# The command line.
# ---------------------------------------------------------------------------

BAD_SWEEPS = [
    (["--grid", "station.no_such_key=1,2"], "--grid station.no_such_key=1"),
    (["--grid", "duration_s=1,abc"], "--grid duration_s=abc"),
    (["--grid", "controller.k_i=[1, 2]"], "controller.k_i"),
    (["--seeds", "4"], "--seeds '4'"),
    (["--seeds", "0:4", "--seed-key", "station.nope"], "--seed-key station.nope"),
    (["--scheduler", "http://127.0.0.1:8786"], "--scheduler"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "--workers"),
    (["--workers", "0"], "--workers 0"),
    (["--duration", "-1"], "--duration"),
]


@pytest.mark.parametrize("args,expected", BAD_SWEEPS)
def test_bad_sweep_input_exits_2_with_one_line_before_running(args, expected,
                                                              tmp_path):
    out = tmp_path / "sweep"
    result = _cli("sweep", "ch4_roc", "--out", str(out), *args)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drake-osc: error: "), \
        result.stderr
    assert expected in lines[0]
    assert not out.exists()  # nothing ran, nothing written


def test_local_cluster_sweep_of_4_runs_then_resume(tmp_path):
    """The sweep's check: 4 runs x 0.5 s on the LocalCluster, then again."""
    out = tmp_path / "roc"
    args = ("sweep", "ch4_roc", "--seeds", "0:4", "--duration", "0.5",
            "--out", str(out))
    first = _cli(*args)
    assert first.returncode == 0, first.stderr
    assert first.stdout.strip() == str(out / "results.csv")
    assert "4 runs, 4 simulated, 0 reused, 0 not ok" in first.stderr
    assert "|" in first.stderr and "4/4" in first.stderr  # the progress bar
    data = json.loads((out / "results.json").read_text())
    rows = data["rows"]
    assert [r["station.uncertainty.seed"] for r in rows] == [0, 1, 2, 3]
    assert [r["status"] for r in rows] == ["ok"] * 4
    assert len({r["run_id"] for r in rows}) == 4
    assert all(r["sim_time_s"] == pytest.approx(0.5) for r in rows)
    assert data["sweep"]["engine"].startswith("LocalCluster")
    with open(out / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert [r["status"] for r in table] == ["ok"] * 4
    assert "max_abs_position_error_mm[0]" in table[0]
    stored = {p: os.path.getmtime(out / "runs" / p) for p in os.listdir(out / "runs")}
    assert len(stored) == 4 and not any(os.path.isdir(out / "runs" / p)
                                        for p in stored)  # no logs kept

    second = _cli(*args)
    assert second.returncode == 0, second.stderr
    assert "4 runs, 0 simulated, 4 reused, 0 not ok" in second.stderr
    assert "LocalCluster" not in second.stderr  # no cluster started
    assert {p: os.path.getmtime(out / "runs" / p)
            for p in os.listdir(out / "runs")} == stored
    again = json.loads((out / "results.json").read_text())
    assert [r["max_abs_position_error_mm[0]"] for r in again["rows"]] == \
        [r["max_abs_position_error_mm[0]"] for r in rows]


# ---------------------------------------------------------------------------
# The engine, in this process.
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def engine():
    with E.Engine(workers=2) as started:
        yield started


def _listening(process):
    for conn in process.net_connections(kind="inet"):
        if conn.status == psutil.CONN_LISTEN:
            yield conn.laddr.ip


def test_the_embedded_cluster_listens_on_loopback_only(engine):
    info = engine.client.scheduler_info()
    addresses = [engine.client.scheduler.address]
    for address, worker in info["workers"].items():
        addresses += [address, worker.get("nanny") or "tcp://127.0.0.1:0"]
    assert len(info["workers"]) == 2
    assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses
    assert "127.0.0.1" in (engine.client.dashboard_link or "127.0.0.1")
    me = psutil.Process()
    ips = [ip for p in [me] + me.children(recursive=True) for ip in _listening(p)]
    assert ips, "no listening socket found"
    assert set(ips) == {"127.0.0.1"}, ips


def test_failed_and_unstable_runs_are_rows_and_only_finished_ones_are_reused(
        engine, tmp_path):
    runs = S.resolve_runs(
        "reference_ideal", duration=1.0,
        grid=[("controller.natural_frequency_hz", ["10", "300"])],
        overrides=["controller.damping_ratio=5",
                   "station.torque_limit_Nm=[1e4, 1e4, 1e4, 1e4, 1e4, 1e4]"])
    broken = "description: not a scenario\nno_such_field: 1\n"
    runs.append(S.SweepRun(2, {"controller.natural_frequency_hz": "broken"},
                           broken, S.run_id_of(broken)))
    header = S.run_sweep(runs, tmp_path, engine=engine, name="reference_ideal",
                         progress=False)
    assert (header["runs"], header["simulated"], header["reused"],
            header["failed"]) == (3, 3, 0, 2)
    rows = json.loads((tmp_path / "results.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["ok", "unstable", "error"]
    assert "joint speed" in rows[1]["message"]
    assert rows[2]["message"].startswith(
        "ScenarioError: no_such_field: unknown field of Scenario")
    # Again: the ok and the unstable runs are reused, the error is retried.
    header = S.run_sweep(runs, tmp_path, engine=engine, name="reference_ideal",
                         progress=False)
    assert (header["simulated"], header["reused"]) == (1, 2)
    # Each row names the commit its run was made at; a stored run of other
    # code (another source hash) is simulated again.
    from drake_osc.common import provenance

    rows = json.loads((tmp_path / "results.json").read_text())["rows"]
    assert {r["git_commit"] for r in rows} == {
        provenance.provenance()["git_commit"]}
    cached = tmp_path / "runs" / f"{runs[0].run_id}.json"
    record = json.loads(cached.read_text())
    record["summary"]["provenance"]["source_hash"] = "0" * 64
    cached.write_text(json.dumps(record))
    header = S.run_sweep(runs, tmp_path, engine=engine, name="reference_ideal",
                         progress=False)
    assert (header["simulated"], header["reused"]) == (2, 1)


def test_keep_logs_writes_each_runs_directory(engine, tmp_path):
    runs = S.resolve_runs("reference_ideal", duration=0.2, seeds=range(2),
                          seed_key="station.encoders.seed")
    records = {}
    S.run_sweep(runs, tmp_path, engine=engine, name="reference_ideal",
                keep_logs=True, progress=False, records=records)
    for run in runs:
        log_dir = tmp_path / "runs" / run.run_id
        assert (log_dir / "log.npz").is_file() and (log_dir / "metrics.json").is_file()
        assert (log_dir / "scenario.yaml").read_text() == run.scenario_yaml
        assert records[run.run_id]["summary"]["log_dir"] == str(log_dir)


def test_reproduce_jobs_runs_the_experiments_on_the_engine(tmp_path, monkeypatch):
    """The experiments run in the engine's worker processes: these two exist
    only in this process's registry, so the workers report them unknown."""
    from drake_osc.thesis import registry, reproduce

    def fake(out_dir, *, quick=False, progress=None):
        """Never runs here."""

    monkeypatch.setattr(registry, "EXPERIMENTS", {"fake_a": fake, "fake_b": fake})
    summary = reproduce.reproduce(str(tmp_path), quick=True, jobs=2, plots=False)
    assert [(e["name"], e["status"], e["message"]) for e in
            summary["experiments"]] == [("fake_a", "error", "not registered"),
                                        ("fake_b", "error", "not registered")]


def test_reproduce_seeds_must_be_positive():
    result = _cli("reproduce", "--quick", "--seeds", "0", "--only", "gain_vibration")
    assert result.returncode == 2
    assert result.stderr.strip() == "drake-osc: error: --seeds 0: must be >= 1"


def test_the_scaling_block_is_the_stored_document():
    """docs/RESULTS.md's Scaling block is readme_lines of the stored measurement
    (tests/data/sweep_scaling.json), not typed; its projection is the
    stated arithmetic."""
    import importlib.util

    from drake_osc.common.files import marked_block

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    spec = importlib.util.spec_from_file_location(
        "sweep_scaling", os.path.join(root, "benchmarks", "sweep_scaling.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with open(os.path.join(root, "tests", "data", "sweep_scaling.json"),
              encoding="utf-8") as f:
        data = json.load(f)
    with open(os.path.join(root, "docs", "RESULTS.md"), encoding="utf-8") as f:
        _, block, _ = marked_block(f.read(), module.README_BEGIN,
                                   module.README_END)
    assert block.strip("\n").splitlines() == module.readme_lines(data)
    made_up = {"cpus": 2, "load_average_before": [0.0] * 3,
               "load_average_after": [0.0] * 3,
               "overhead": {"tasks": 10, "workers": 2, "per_task_ms": 0.0},
               "sweeps": [{"workers": 1, "runs": 8, "duration_s": 10.0,
                           "cluster_start_s": 1.0, "sweep_wall_s": 80.0,
                           "runs_per_minute": 6.0, "mean_task_cpu_s": 1.0}]}
    lines = module.readme_lines(made_up)
    # 0.1 s of CPU per simulated second: 1000 runs of 10 s = 1000 s.
    assert "0.10 s of CPU per simulated second" in " ".join(lines)
    assert any(line.startswith("| 10 s simulated | 17 min | 17 min |")
               for line in lines), lines
