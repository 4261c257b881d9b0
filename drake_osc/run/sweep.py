"""Sweeps: one scenario over a grid of values and a range of seeds, on Dask.

    drake-osc sweep SCENARIO [--grid KEY=V1,V2,... ...] [--seeds A:B]
                    [--seed-key station.uncertainty.seed] [--duration S]
                    [--set KEY=VALUE ...] [--out DIR] [--scheduler tcp://...]
                    [--workers N] [--keep-logs]

Every combination of the --grid values (the cartesian product, in the order
given; any scenario field, values in YAML, commas inside [...] or {...} do not
split) times every seed A ... B-1 of `--seed-key` (default the uncertainty
draw) is one run. Each is resolved before anything runs (load_scenario, the
same strict checks as `drake-osc run`): bad input is an error before the
first simulation. A run is identified by the SHA-256 of its resolved scenario
YAML (run_id, 16 hex digits).

Runs execute on a drake_osc.run.engine.Engine (an embedded LocalCluster,
or --scheduler). A task carries the resolved scenario as YAML text and
returns the metrics (json_ready) and a small summary (worker, task wall and
CPU time); no
Drake object crosses a process. Logs are not sent back: with --keep-logs the
worker writes DIR/runs/<run_id>/{metrics.json, log.npz, scenario.yaml} on its
own disk (this machine's, for the LocalCluster), otherwise it keeps none.

Outputs, written atomically (temporary file + os.replace) as runs finish:

  DIR/runs/<run_id>.json   each finished run: its scenario YAML, metrics and
                           summary (the resume store);
  DIR/results.json         {"sweep": what was swept and how it went,
                           "rows": [one flat row per finished run]};
  DIR/results.csv          the same rows, one column per swept key and per
                           metric (nested metrics flattened: a.b, a[0]).

A run that diverges is a row with status "unstable", one that raises (or
whose worker dies) a row with status "error" and the message; neither stops
the sweep. Run again into the same DIR, finished runs (status ok or
unstable, with their log if --keep-logs) are read from DIR/runs/ and not
simulated again; "error" runs are retried. The key is the resolved scenario
only: after changing drake_osc's code, sweep into a new DIR.
"""

import csv
import dataclasses as dc
import datetime
import hashlib
import io
import itertools
import json
import os
import socket
import time

import yaml

from drake_osc.common.files import write_atomically
from drake_osc.common.provenance import provenance, source_hash
from drake_osc.run.engine import TaskNotStarted, progress_bar

DEFAULT_SEED_KEY = "station.uncertainty.seed"
FINISHED = ("ok", "unstable")
WRITE_INTERVAL_S = 2.0
RESULTS_JSON = "results.json"
RESULTS_CSV = "results.csv"
BASE_COLUMNS = ("run_id", "status", "message")


def write_text_atomic(path, text):
    """`text` to `path` (its directory made) via common.files.write_atomically."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write_atomically(path, lambda f: f.write(text))
    return path


def write_json_atomic(path, value):
    """JSON of `value` (indent 2, str() for what JSON lacks) to `path`."""
    return write_text_atomic(path, json.dumps(value, indent=2, default=str) + "\n")


def _bad_input(message):
    from drake_osc.run.scenario import ScenarioError

    return ScenarioError(message)


# ---------------------------------------------------------------------------
# The command line's grid and seeds.
# ---------------------------------------------------------------------------

def split_values(text):
    """'1, [1, 2], {a: 3}' -> ['1', '[1, 2]', '{a: 3}']: commas split at the
    top level only (not inside brackets, braces or quotes)."""
    values, depth, quote, current = [], 0, None, []
    for char in text:
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char in "[{(":
            depth += 1
        elif char in "]})":
            depth -= 1
        elif char == "," and depth == 0:
            values.append("".join(current).strip())
            current = []
            continue
        current.append(char)
    values.append("".join(current).strip())
    return values


def parse_grid(items):
    """[(key, [value texts])] of --grid KEY=V1,V2,... items."""
    grid = []
    for item in items:
        key, sep, values_text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise _bad_input(f"--grid {item!r}: expected KEY=V1,V2,...")
        values = split_values(values_text)
        if any(not v for v in values):
            raise _bad_input(f"--grid {item!r}: an empty value")
        if key in dict(grid):
            raise _bad_input(f"--grid {key}: given twice")
        grid.append((key, values))
    return grid


def parse_seeds(text):
    """range(A, B) of --seeds A:B (0 <= A < B)."""
    first, sep, last = (text or "").partition(":")
    try:
        seeds = range(int(first), int(last))
    except ValueError:
        seeds = None
    if not sep or seeds is None or seeds.start < 0 or len(seeds) == 0:
        raise _bad_input(f"--seeds {text!r}: expected A:B, integers with "
                         "0 <= A < B (seeds A ... B-1)")
    return seeds


def row_value(text):
    """A swept value as a row holds it: the YAML scalar (1.5, true, 'a'), or
    the text as given for a list, mapping or tagged value."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    return value if isinstance(value, (int, float, bool, str)) or value is None \
        else text


# ---------------------------------------------------------------------------
# Resolving the runs.
# ---------------------------------------------------------------------------

@dc.dataclass
class SweepRun:
    """One run of a sweep: its swept values and resolved scenario."""
    index: int
    params: dict
    scenario_yaml: str
    run_id: str
    name: str = ""  # the scenario's label in its metrics (default: the sweep's)


def run_id_of(scenario_yaml):
    return hashlib.sha256(scenario_yaml.encode("utf-8")).hexdigest()[:16]


def _load(scenario, overrides, where):
    from drake_osc.run.scenario import ScenarioError, load_scenario

    try:
        loaded = load_scenario(scenario, overrides)
        loaded.validate()  # here, before any run is sent out
        return loaded
    except ScenarioError as e:
        text = str(e)
        if text.startswith("--set "):  # load_scenario names the override
            text = text.split(": ", 1)[-1]
        raise _bad_input(f"{where}: {text}") from e


def resolve_runs(scenario, *, grid=(), seeds=None, seed_key=DEFAULT_SEED_KEY,
                 duration=None, overrides=()):
    """The SweepRuns of the product grid x seeds, each loaded and validated
    (ScenarioError naming the --grid value, seed or combination otherwise)."""
    from pydrake.common.yaml import yaml_dump_typed

    fixed = list(overrides)
    if duration is not None:
        if not duration > 0:
            raise _bad_input(f"--duration {duration}: must be > 0")
        fixed.append(f"duration_s={duration!r}")
    _load(scenario, fixed, "--set")
    keys = [key for key, _ in grid]
    if seeds is not None and seed_key in keys:
        raise _bad_input(f"--seed-key {seed_key}: also a --grid key")
    for key, values in grid:  # each value on its own: the clearest message
        for value in values:
            _load(scenario, fixed + [f"{key}={value}"], f"--grid {key}={value}")
    if seeds is not None:
        _load(scenario, fixed + [f"{seed_key}={seeds.start}"],
              f"--seed-key {seed_key}")
    axes = [[(key, v) for v in values] for key, values in grid]
    if seeds is not None:
        axes.append([(seed_key, str(seed)) for seed in seeds])
    runs = []
    for index, combination in enumerate(itertools.product(*axes)):
        items = [f"{key}={value}" for key, value in combination]
        loaded = _load(scenario, fixed + items, "--grid " + " ".join(items))
        text = yaml_dump_typed(loaded)
        runs.append(SweepRun(index, {k: row_value(v) for k, v in combination},
                             text, run_id_of(text)))
    return runs


# ---------------------------------------------------------------------------
# On a worker.
# ---------------------------------------------------------------------------

def simulate_task(scenario_yaml, name, log_dir=None):
    """Runs one resolved scenario (YAML text) on a worker; returns
    {"metrics": json-ready metrics, "summary": {worker, task_time_s,
    log_dir}}. Never raises: an exception is status "error"."""
    start, cpu_start = time.perf_counter(), time.process_time()
    summary = {"worker": f"{socket.gethostname()}:{os.getpid()}", "log_dir": None,
               "provenance": provenance()}
    try:
        from drake_osc.run import runner
        from drake_osc.run.scenario import scenario_from_yaml

        scenario = scenario_from_yaml(scenario_yaml)
        result = runner.run(scenario, name=name, out_dir=log_dir)
        if log_dir is not None:
            write_text_atomic(os.path.join(log_dir, "scenario.yaml"), scenario_yaml)
            summary["log_dir"] = log_dir
        metrics = runner.json_ready(result.metrics)
    except Exception as e:  # noqa: BLE001 (a failed run is a row)
        metrics = {"scenario": name, "status": "error",
                   "message": f"{type(e).__name__}: {e}"}
    summary["task_time_s"] = time.perf_counter() - start
    # CPU time of the worker's process: the task's cost on an idle core.
    summary["task_cpu_s"] = time.process_time() - cpu_start
    return {"metrics": metrics, "summary": summary}


# ---------------------------------------------------------------------------
# Rows and files.
# ---------------------------------------------------------------------------

def flatten(value, prefix=""):
    """{"a": {"b": [1, 2]}} -> {"a.b[0]": 1, "a.b[1]": 2}."""
    flat = {}
    if isinstance(value, dict):
        for key, item in value.items():
            flat.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            flat.update(flatten(item, f"{prefix}[{i}]"))
    else:
        flat[prefix] = value
    return flat


def make_row(run, record):
    """The flat row of a run and its task record ({"metrics", "summary"})."""
    metrics = dict(record["metrics"])
    row = {"run_id": run.run_id, "status": metrics.pop("status", "error"),
           "message": metrics.pop("message", "")}
    row.update(run.params)
    summary = record.get("summary") or {}
    row.update({"worker": summary.get("worker"),
                "task_time_s": summary.get("task_time_s"),
                "task_cpu_s": summary.get("task_cpu_s"),
                "log_dir": summary.get("log_dir"),
                "git_commit": (summary.get("provenance") or {}).get(
                    "git_commit")})
    for key, value in flatten(metrics).items():
        row.setdefault(key, value)
    return row


def csv_text(rows):
    """The rows as CSV: the columns in first-seen order; empty cells for
    missing values."""
    columns = list(BASE_COLUMNS)
    for row in rows:
        columns += [key for key in row if key not in columns]
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, restval="",
                            lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return out.getvalue()


def _cache_path(out_dir, run_id):
    return os.path.join(out_dir, "runs", f"{run_id}.json")


def read_finished(out_dir, run, *, keep_logs):
    """The stored record of a finished run (status ok or unstable, and its
    log if keep_logs), or None."""
    try:
        with open(_cache_path(out_dir, run.run_id), encoding="utf-8") as f:
            record = json.load(f)
    except (OSError, json.JSONDecodeError):
        return None
    if record.get("scenario_yaml") != run.scenario_yaml:
        return None
    made_by = ((record.get("summary") or {}).get("provenance") or {})
    if made_by.get("source_hash") != source_hash():  # other code made it
        return None
    if record.get("metrics", {}).get("status") not in FINISHED:
        return None
    if keep_logs and not (record.get("summary") or {}).get("log_dir"):
        return None
    return record


def write_results(out_dir, header, rows):
    """DIR/results.json and DIR/results.csv, each atomically."""
    write_json_atomic(os.path.join(out_dir, RESULTS_JSON),
                      {"sweep": header, "rows": rows})
    write_text_atomic(os.path.join(out_dir, RESULTS_CSV), csv_text(rows))


# ---------------------------------------------------------------------------
# The sweep.
# ---------------------------------------------------------------------------

def run_sweep(runs, out_dir, *, engine, name, keep_logs=False, header=None,
              progress=True, say=None, records=None):
    """Runs `runs` (SweepRuns) on `engine` into out_dir; returns the header
    dict of results.json (counts: runs, simulated, reused, failed). Finished
    runs stored in out_dir/runs/ are reused; the engine starts only if there
    is something to simulate (the caller closes it). `records`, a dict if
    given, receives {run_id: {"metrics", "summary", ...}} of every run."""
    out_dir = os.path.abspath(out_dir)
    os.makedirs(os.path.join(out_dir, "runs"), exist_ok=True)
    started = time.perf_counter()
    header = dict(header or {}, scenario=name, out_dir=out_dir,
                  date_utc=datetime.datetime.now(datetime.timezone.utc)
                  .strftime("%Y-%m-%d %H:%M:%S UTC"),
                  engine=engine.description, runs=len(runs), simulated=0,
                  reused=0, failed=0, complete=False)
    records = {} if records is None else records  # run_id -> record
    for run in runs:
        if run.run_id not in records:
            record = read_finished(out_dir, run, keep_logs=keep_logs)
            if record is not None:
                records[run.run_id] = record
    header["reused"] = sum(1 for run in runs if run.run_id in records)
    copies = {}  # run_id -> how many runs of the sweep it is (duplicates)
    for run in runs:
        copies[run.run_id] = copies.get(run.run_id, 0) + 1
    todo = list({run.run_id: run for run in runs
                 if run.run_id not in records}.values())
    if todo:
        engine.start()
        header["engine"] = engine.description
    if say:
        say(f"sweep {name}: {len(runs)} runs, {header['reused']} reused (finished "
            f"earlier in {out_dir}), {len(todo)} to simulate"
            + (f" on {engine.description}" if todo else ""))

    def rows():
        return [make_row(run, records[run.run_id]) for run in runs
                if run.run_id in records]

    def count_failed():
        return sum(1 for run in runs if run.run_id in records
                   and records[run.run_id]["metrics"].get("status") != "ok")

    bar = progress_bar(len(runs), initial=header["reused"],
                       description=f"sweep {name}") if progress else None
    last_write = 0.0
    try:
        arguments = [(run.scenario_yaml, run.name or name,
                      os.path.join(out_dir, "runs", run.run_id) if keep_logs
                      else None) for run in todo]
        for index, value, error in engine.map(simulate_task, arguments,
                                              key_prefix=f"sweep-{name}"):
            run = todo[index]
            if isinstance(error, TaskNotStarted):  # a stop request came first
                header["not_started"] = header.get("not_started", 0) + 1
                continue
            if error is not None:  # the worker died or the task was lost
                value = {"metrics": {"scenario": run.name or name, "status": "error",
                                     "message": f"{type(error).__name__}: {error}"},
                         "summary": {}}
            record = dict(value, run_id=run.run_id, scenario_yaml=run.scenario_yaml)
            records[run.run_id] = record
            if record["metrics"].get("status") in FINISHED:
                write_json_atomic(_cache_path(out_dir, run.run_id), record)
            header["simulated"] += copies[run.run_id]
            if bar is not None:
                bar.update(copies[run.run_id])
                if record["metrics"].get("status") != "ok":
                    bar.set_postfix(not_ok=count_failed(), refresh=False)
            if time.perf_counter() - last_write >= WRITE_INTERVAL_S:
                header["failed"] = count_failed()
                write_results(out_dir, header, rows())
                last_write = time.perf_counter()
        header["interrupted"] = sum(
            1 for run in todo if run.run_id in records
            and records[run.run_id]["metrics"].get("status") == "interrupted")
        header["complete"] = not (header["interrupted"]
                                  or header.get("not_started"))
    finally:
        if bar is not None:
            bar.close()
        header["failed"] = count_failed()
        header["wall_time_s"] = time.perf_counter() - started
        write_results(out_dir, header, rows())
    return header
