"""How a sweep scales on this machine: runs per minute on 1 and 2 workers, and
the engine's overhead per task.

    .venv/bin/python benchmarks/sweep_scaling.py [--runs 8] [--duration 10]
                                                 [--scenario ch4_roc]
                                                 [--workers 1,2] [--noop 2000]
                                                 [--out out/bench_sweep]

For each worker count: a fresh LocalCluster (drake_osc.loops.engine.Engine)
runs `--runs` seeds of `--scenario` for `--duration` simulated seconds each
(drake_osc.loops.sweep, into a fresh directory: nothing reused); it reports
the cluster's start-up, the sweep's wall time, runs per minute, the mean
task wall and CPU time (build + simulate + metrics, on the worker: the CPU
time is what a task costs on an idle core, whatever else the machine runs)
and the load average at its end. The overhead per task
is the wall time per task of `--noop` tasks that do nothing, through the same
Engine.map (submit, schedule, return, as_completed), on a 2-worker cluster.
Prints one JSON document (also written to OUT/scaling.json).
"""

import argparse
import json
import os
import shutil
import statistics
import sys
import time

from drake_osc.loops.engine import Engine
from drake_osc.loops.sweep import resolve_runs, run_sweep


def noop(i):
    return i


def measure_sweep(scenario, runs, duration, workers, out_dir):
    shutil.rmtree(out_dir, ignore_errors=True)
    sweep_runs = resolve_runs(scenario, seeds=range(runs), duration=duration)
    start = time.perf_counter()
    engine = Engine(workers=workers).start()
    startup = time.perf_counter() - start
    records = {}
    try:
        header = run_sweep(sweep_runs, out_dir, engine=engine, name=scenario,
                           progress=False, records=records)
    finally:
        engine.close()
    wall = header["wall_time_s"]
    task_times = [r["summary"]["task_time_s"] for r in records.values()]
    task_cpu = [r["summary"]["task_cpu_s"] for r in records.values()]
    sim_wall = [r["metrics"]["wall_time_s"] for r in records.values()]
    return {"workers": workers, "runs": runs, "duration_s": duration,
            "cluster_start_s": startup, "sweep_wall_s": wall,
            "runs_per_minute": 60.0 * runs / wall,
            "mean_task_s": statistics.mean(task_times),
            "mean_task_cpu_s": statistics.mean(task_cpu),
            "load_average_end": os.getloadavg(),
            "mean_simulate_s": statistics.mean(sim_wall),
            "realtime_factor": duration / statistics.mean(sim_wall),
            "not_ok": header["failed"]}


def measure_overhead(n, workers=2):
    with Engine(workers=workers) as engine:
        list(engine.map(noop, [(i,) for i in range(50)]))  # warm up
        start = time.perf_counter()
        done = sum(1 for _, _, error in engine.map(noop, [(i,) for i in range(n)])
                   if error is None)
        wall = time.perf_counter() - start
    return {"tasks": n, "completed": done, "workers": workers, "wall_s": wall,
            "per_task_ms": 1e3 * wall / n}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ch4_roc")
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--noop", type=int, default=2000)
    parser.add_argument("--out", default=os.path.join("out", "bench_sweep"))
    args = parser.parse_args(argv)
    result = {"cpus": os.cpu_count(), "load_average_before": os.getloadavg(),
              "sweeps": [], "overhead": None}
    for workers in (int(w) for w in args.workers.split(",")):
        entry = measure_sweep(args.scenario, args.runs, args.duration, workers,
                              os.path.join(args.out, f"w{workers}"))
        result["sweeps"].append(entry)
        print(json.dumps(entry), file=sys.stderr, flush=True)
    result["overhead"] = measure_overhead(args.noop)
    result["load_average_after"] = os.getloadavg()
    text = json.dumps(result, indent=2)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "scaling.json"), "w") as f:
        f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
