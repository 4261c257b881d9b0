"""The `drake-osc` command.

    drake-osc list
    drake-osc run NAME|FILE.yaml [--duration S] [--out DIR] [--set key=value ...]
                                 [--robot ROBOT] [--plot] [--html] [--meshcat]
                                 [--realtime]
                                 [--meshcat-host HOST]
    drake-osc experiment NAME [--quick] [--out DIR] [--plot] [--jobs N]
                              [--scheduler tcp://HOST:PORT]
    drake-osc reproduce [--quick] [--out DIR] [--only NAME ...] [--jobs N] [--seeds N]
                        [--scheduler tcp://HOST:PORT]
                        [--no-plots] [--report-only] [--readme docs/RESULTS.md]
    drake-osc graph NAME|FILE.yaml [--out FILE.svg] [--max-depth N] [--set ...]
    drake-osc plot RUN_DIR [--out DIR]
    drake-osc replay RUN_DIR [--out FILE.html]
    drake-osc bench [--quick] [--repeats N] [--duration S] [--only LABEL ...]
                    [--out DIR] [--readme docs/RESULTS.md] [--from bench.json]
    drake-osc sweep NAME|FILE.yaml [--grid KEY=V1,V2,... ...] [--seeds A:B]
                    [--seed-key KEY] [--duration S] [--set ...] [--out DIR]
                    [--scheduler tcp://HOST:PORT] [--workers N] [--keep-logs]
    drake-osc stability NAME|FILE.yaml [--set ...] [--arm-axes AXES]
                        [--observer-model MODEL] [--plant exact|drake]
                        [--sliding-direction DEG] [--recommend] [--margin M]
    drake-osc gains NAME|FILE.yaml --robot ROBOT [--set ...]

`run` writes DIR/metrics.json, DIR/log.npz and DIR/scenario.yaml (the resolved
scenario, overrides applied: `run DIR/scenario.yaml` repeats the run); --plot
adds the thesis-style figures that apply (drake_osc.viz.plotting), --html a
self-contained 3D replay DIR/replay.html (drake_osc.viz.replay); --meshcat
shows the run live in Meshcat while it simulates (drake_osc.run.live_view),
--realtime paces it at real time. `plot` and `replay` do the same for an
existing run directory (e.g. an experiment's runs/<label>/). `stability`
prints the linear analysis of a ch. 8/9 scenario's force loop
(drake_osc.analysis.force_loop): spectral radius per tick, dominant mode and
gain margins in force/motion and damping control, and a line `unstable:
spectral radius X > 1 in <mode>` per unstable mode (exit code 0 either way).
`gains` prints a scenario's gains carried from its robot to ROBOT by the
iso-rate/iso-margin rule (drake_osc.analysis.gain_transfer), with the --set
overrides that apply them.

Bad input (unknown scenario, missing file, unknown or mistyped key, bad value,
`graph` without Graphviz) prints one line on stderr and exits with code 2. A run
that diverges is a result: metrics.json says status "unstable", the exit code
is 0, the log is kept. `reproduce` exits with 1 if an experiment raised.
"""

import argparse
import math
import os
import shlex
import signal
import sys

from drake_osc.thesis import NAMES as EXPERIMENT_NAMES

EXIT_BAD_INPUT = 2
EXIT_EXPERIMENT_FAILED = 1


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):
        print(f"drake-osc: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def _add_overrides(parser):
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario field, e.g. "
                             "station.payload.mass_kg=1.5 (repeatable)")


def _parser():
    parser = _ArgumentParser(prog="drake-osc", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("list", help="list the scenarios in diagrams/")
    run = commands.add_parser("run", help="simulate one scenario")
    run.add_argument("scenario", help="a scenario name (see `list`) or a .yaml file")
    run.add_argument("--duration", type=float, default=None,
                     help="simulated seconds (default: the scenario's)")
    run.add_argument("--out", default=None,
                     help="output directory (default: out/NAME)")
    _add_overrides(run)
    run.add_argument("--robot", default=None, metavar="ROBOT",
                     help="carry the scenario to this station.robot, a name "
                          "or a description file: station.robot, its gains "
                          "(the iso-rate/iso-margin rule), its start pose "
                          "(initial_q_rad null) and an enabled surface "
                          "(height_m, center_xy_m null: placed from the "
                          "robot) are replaced "
                          "(drake_osc.analysis.gain_transfer); --set then "
                          "applies to the carried scenario")
    run.add_argument("--plot", action="store_true",
                     help="also write the figures that apply (PNG)")
    run.add_argument("--html", action="store_true",
                     help="also write replay.html, a self-contained 3D replay")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat (its URL on stderr)")
    run.add_argument("--meshcat-host", default=None, metavar="HOST",
                     help="the live view's host (implies --meshcat; default "
                          "localhost: this machine only)")
    run.add_argument("--realtime", action="store_true",
                     help="pace the simulation at real time")
    experiment = commands.add_parser(
        "experiment", help="reproduce one of the thesis' experiments",
        epilog="experiments: " + ", ".join(EXPERIMENT_NAMES))
    experiment.add_argument("name", help="one of the experiments below")
    experiment.add_argument("--quick", action="store_true",
                            help="short runs (smoke test; not for comparison)")
    experiment.add_argument("--out", default=None,
                            help="output directory (default: out/experiments/NAME)")
    experiment.add_argument("--plot", action="store_true",
                            help="also plot every run (runs/<label>/*.png)")
    _add_engine_options(experiment, "its runs on a LocalCluster of N "
                                    "processes (default 1: in this process)")
    reproduce = commands.add_parser(
        "reproduce", help="run every experiment and write one report")
    reproduce.add_argument("--quick", action="store_true",
                           help="each experiment's short runs (smoke test)")
    reproduce.add_argument("--out", default=None,
                           help="output directory (default: out/reproduce, or "
                                "out/reproduce_quick with --quick)")
    reproduce.add_argument("--only", action="append", default=[],
                           metavar="NAME", help="run only this experiment "
                                                "(repeatable)")
    reproduce.add_argument("--jobs", type=int, default=1,
                           help="experiments run in parallel processes "
                                "(default 1)")
    reproduce.add_argument("--scheduler", default=None, metavar="ADDRESS",
                           help="an existing Dask scheduler, tcp:// or tls:// "
                                "(default: --jobs' LocalCluster)")
    reproduce.add_argument("--seeds", type=int, default=1, metavar="N",
                           help="also judge the tracking and friction claims "
                                "over N robots (uncertainty seeds 2007 ... "
                                "2007+N-1; default 1: the experiments' own)")
    reproduce.add_argument("--no-plots", action="store_true",
                           help="skip the figures of the runs")
    reproduce.add_argument("--readme", default=None, metavar="FILE.md",
                           help="also write the results tables of this file "
                                "(docs/RESULTS.md; between its results "
                                "markers) from DIR/reproduce.json")
    reproduce.add_argument("--report-only", action="store_true",
                           help="rewrite DIR/results.md from DIR's outputs, "
                                "run nothing")
    graph = commands.add_parser(
        "graph", help="draw a scenario's closed-loop diagram (Graphviz)")
    graph.add_argument("scenario", help="a scenario name (see `list`) or a .yaml file")
    graph.add_argument("--out", default=None,
                       help="output file, .svg/.png/.pdf via `dot`, or .dot "
                            "(default: out/NAME/diagram.svg)")
    graph.add_argument("--max-depth", type=int, default=2,
                       help="levels of nested diagrams to expand (default 2)")
    _add_overrides(graph)
    plot = commands.add_parser("plot", help="plot an existing run directory")
    plot.add_argument("run_dir", help="a directory with metrics.json and log.npz")
    plot.add_argument("--out", default=None,
                      help="where to write the PNGs (default: RUN_DIR)")
    replay = commands.add_parser(
        "replay", help="write the 3D replay of an existing run directory")
    replay.add_argument("run_dir", help="a directory with metrics.json and log.npz")
    replay.add_argument("--out", default=None,
                        help="output HTML file (default: RUN_DIR/replay.html)")
    _add_sweep_parser(commands)
    _add_stability_parser(commands)
    gains = commands.add_parser(
        "gains", help="a scenario's gains carried to another robot "
                      "(drake_osc.analysis.gain_transfer)")
    gains.add_argument("scenario",
                       help="a scenario name (see `list`) or a .yaml file")
    gains.add_argument("--robot", required=True,
                       help="the station.robot to carry them to: a name or "
                            "a robot description file")
    _add_overrides(gains)
    return parser


def _add_stability_parser(commands):
    stability = commands.add_parser(
        "stability", help="the linear stability analysis of a ch. 8/9 "
                          "scenario's force loop (drake_osc.analysis.force_loop)")
    stability.add_argument("scenario",
                           help="a scenario name (see `list`) or a .yaml file")
    _add_overrides(stability)
    stability.add_argument("--arm-axes", default="translation",
                           choices=("translation", "force_axis", "all"),
                           help="the arm's modelled axes (default translation: "
                                "the three translations, orientation held)")
    stability.add_argument("--observer-model", default="dynamic",
                           choices=("dynamic", "ideal"),
                           help="the observer's own dynamics (default), or its "
                                "velocity taken as the true one")
    stability.add_argument("--plant", default="exact", choices=("exact", "drake"),
                           help="the plant between ticks: exact (default) or "
                                "as Drake's discrete solver steps it")
    stability.add_argument("--sliding-direction", type=float, default=None,
                           metavar="DEG",
                           help="add the tip's sliding friction, the tool "
                                "sliding along this direction in W's xy plane")
    stability.add_argument("--recommend", action="store_true",
                           help="also print the gains with --margin on each")
    stability.add_argument("--margin", type=float, default=2.0,
                           help="the margin --recommend asks for (default 2)")
    stability.add_argument("--robot", default=None, metavar="ROBOT",
                           help="analyse the scenario carried to this robot, "
                                "as `run --robot` runs it")


def _add_engine_options(parser, jobs_help):
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help=jobs_help)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler, tcp:// or tls:// "
                             "(the sweep's engine, drake_osc.run.engine)")


def _engine_of(args):
    """The Engine of --jobs / --scheduler (checked here, before anything is
    simulated), or None for --jobs 1 without a scheduler."""
    from drake_osc.run.engine import Engine
    from drake_osc.run.scenario import ScenarioError

    if args.jobs < 1:
        raise ScenarioError(f"--jobs {args.jobs}: must be >= 1")
    if args.scheduler is not None:
        if args.jobs != 1:
            raise ScenarioError("--jobs applies to the embedded LocalCluster "
                                "only (the scheduler's cluster has its own "
                                "workers)")
        return Engine(scheduler=args.scheduler)
    return Engine(workers=args.jobs) if args.jobs > 1 else None


def _add_sweep_parser(commands):
    bench = commands.add_parser(
        "bench", help="wall time per control tick of every loop, against "
                      "Drake's C++ inverse-dynamics loop (drake_osc.run.benchmark)")
    bench.add_argument("--quick", action="store_true",
                       help="0.2 s, one repeat: a smoke run, no timing claims")
    bench.add_argument("--repeats", type=int, default=None,
                       help="interleaved repeats (>= 3; default 3)")
    bench.add_argument("--duration", type=float, default=None,
                       help="simulated seconds per repeat (default 3)")
    bench.add_argument("--only", action="append", default=[], metavar="LABEL",
                       help="benchmark only these stacks (repeatable; their "
                            "references are added)")
    bench.add_argument("--out", default=None,
                       help="output directory (default: out/bench)")
    bench.add_argument("--readme", default=None, metavar="FILE.md",
                       help="also write the table into this file's bench "
                            "section (docs/RESULTS.md; between its markers)")
    bench.add_argument("--from", dest="from_json", default=None,
                       metavar="bench.json",
                       help="run nothing: print (and with --readme write) an "
                            "existing result")
    sweep = commands.add_parser(
        "sweep", help="one scenario over a grid of values and seeds, on Dask "
                      "(drake_osc.run.sweep)")
    sweep.add_argument("scenario", help="a scenario name (see `list`) or a .yaml file")
    sweep.add_argument("--grid", action="append", default=[],
                       metavar="KEY=V1,V2,...",
                       help="values of a scenario field (repeatable: the "
                            "cartesian product)")
    sweep.add_argument("--seeds", default=None, metavar="A:B",
                       help="seeds A ... B-1 of --seed-key")
    sweep.add_argument("--seed-key", default=None, metavar="KEY",
                       help="the seeded field --seeds sets (default "
                            "station.uncertainty.seed)")
    sweep.add_argument("--duration", type=float, default=None,
                       help="simulated seconds of every run (default: the "
                            "scenario's)")
    _add_overrides(sweep)
    sweep.add_argument("--out", default=None,
                       help="output directory (default: out/sweeps/NAME)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="an existing Dask scheduler, tcp:// or tls:// "
                            "(default: a LocalCluster on 127.0.0.1)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="LocalCluster worker processes (default: the cores)")
    sweep.add_argument("--keep-logs", action="store_true",
                       help="workers write DIR/runs/<run_id>/ (log.npz, "
                            "metrics.json, scenario.yaml) on their disk")


def _sweep(args):
    from drake_osc.run.engine import Engine
    from drake_osc.run.scenario import ScenarioError
    from drake_osc.run.sweep import (DEFAULT_SEED_KEY, parse_grid, parse_seeds,
                                       resolve_runs, run_sweep)

    engine = Engine(workers=args.workers, scheduler=args.scheduler)  # checks both
    grid = parse_grid(args.grid)
    seeds = None if args.seeds is None else parse_seeds(args.seeds)
    if args.seed_key is not None and seeds is None:
        raise ScenarioError("--seed-key needs --seeds A:B")
    runs = resolve_runs(args.scenario, grid=grid, seeds=seeds,
                        seed_key=args.seed_key or DEFAULT_SEED_KEY,
                        duration=args.duration, overrides=args.set)
    name = _scenario_label(args.scenario)
    out_dir = args.out or os.path.join("out", "sweeps", name)
    header = {"grid": dict(grid), "overrides": list(args.set),
              "duration_s": args.duration,
              "seeds": None if seeds is None else [seeds.start, seeds.stop],
              "seed_key": None if seeds is None else
              (args.seed_key or DEFAULT_SEED_KEY)}
    from drake_osc.common.files import claim_output_dir

    try:
        with claim_output_dir(out_dir), _StopOnSignals() as stop:
            header = run_sweep(runs, out_dir, engine=engine, name=name,
                               keep_logs=args.keep_logs, header=header, say=_say)
    except KeyboardInterrupt:  # the rows so far are written (run_sweep)
        _say(f"sweep {name} interrupted; the finished runs are in {out_dir}, "
             "run the same command again to resume")
        return 130
    finally:
        engine.close()
    if stop.received is not None or not header["complete"]:
        _say(f"sweep {name} interrupted by {stop.name}: "
             f"{header['simulated'] - header.get('interrupted', 0)} runs "
             f"finished, {header.get('interrupted', 0)} interrupted, "
             f"{header.get('not_started', 0)} not started; {header['reused']} "
             f"reused; the finished runs are in {out_dir}, the same command "
             "resumes from them")
        return stop.exit_code()
    _say(f"sweep {name}: {header['runs']} runs, {header['simulated']} simulated, "
         f"{header['reused']} reused, {header['failed']} not ok, in "
         f"{header['wall_time_s']:.1f} s")
    print(os.path.join(out_dir, "results.csv"))
    return 0


def _say(text):
    print(f"drake-osc: {text}", file=sys.stderr, flush=True)


def _experiment(args):
    from drake_osc.common.files import claim_output_dir
    from drake_osc.thesis.registry import EXPERIMENTS
    from drake_osc.thesis.reproduce import plot_experiment
    from drake_osc.run.scenario import ScenarioError

    if args.name not in EXPERIMENTS:
        raise ScenarioError(f"unknown experiment {args.name!r}; known: "
                            f"{', '.join(EXPERIMENTS)}")
    engine = _engine_of(args)
    out_dir = args.out or os.path.join("out", "experiments", args.name)
    from drake_osc.run.runner import RunInterrupted

    with claim_output_dir(out_dir), _StopOnSignals() as stop:
        try:
            if engine is None:
                EXPERIMENTS[args.name](out_dir, quick=args.quick,
                                       progress=_say)
            else:
                from drake_osc.thesis.runs import on_engine

                with engine, on_engine(engine):
                    EXPERIMENTS[args.name](out_dir, quick=args.quick,
                                           progress=_say)
        except RunInterrupted as e:
            _say(f"experiment {args.name} interrupted by {stop.name} ({e}); "
                 f"the finished runs are in {os.path.join(out_dir, 'runs')}, "
                 "the same command resumes from them")
            return stop.exit_code()
        if args.plot:
            _, notes = plot_experiment(out_dir, progress=_say)
            for note in notes:
                _say(note)
    print(os.path.join(out_dir, "results.md"))
    return 0


def _scenario_label(name_or_file):
    label = os.path.splitext(os.path.basename(name_or_file))[0]
    if label == "scenario":  # a run's saved out/NAME/scenario.yaml
        parent = os.path.basename(os.path.dirname(os.path.abspath(name_or_file)))
        label = parent or label
    return label


def save_scenario(scenario, out_dir):
    """Writes the resolved scenario to out_dir/scenario.yaml (strict-loadable:
    `drake-osc run out_dir/scenario.yaml` repeats the run), atomically."""
    from pydrake.common.yaml import yaml_dump_typed

    from drake_osc.common.files import write_atomically

    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "scenario.yaml")
    text = yaml_dump_typed(scenario)
    write_atomically(path, lambda f: f.write(text))
    return path


def _duration_override(duration):
    from drake_osc.run.scenario import ScenarioError

    if duration is None:
        return []
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"--duration {duration!r}: allowed one finite number "
                            "> 0 [s]")
    return [f"duration_s={duration!r}"]


class _StopOnSignals:
    """While active, SIGINT and SIGTERM ask the running simulation to stop at
    its next step (runner.request_stop) instead of killing the process; the
    run is then written with status "interrupted"."""

    SIGNALS = {signal.SIGINT: ("SIGINT", 130), signal.SIGTERM: ("SIGTERM", 143)}

    def __init__(self):
        self.received = None

    def __enter__(self):
        from drake_osc.run import runner

        self.received = None
        self._previous = {}

        def handler(signum, frame):
            name, _ = self.SIGNALS[signum]
            self.received = signum
            runner.request_stop(f"stopped by {name}")

        for signum in self.SIGNALS:
            self._previous[signum] = signal.signal(signum, handler)
        return self

    def __exit__(self, *exc):
        from drake_osc.run import runner

        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        runner.clear_stop()

    def exit_code(self):
        return self.SIGNALS.get(self.received, ("", 130))[1]

    @property
    def name(self):
        """The signal received ("SIGINT" where none was: a stop request of
        the program itself)."""
        return self.SIGNALS.get(self.received, ("SIGINT", 130))[0]


def _run(args):
    from drake_osc.common.files import check_output_dir, claim_output_dir
    from drake_osc.run import runner
    from drake_osc.run.progress import SimulationProgress
    from drake_osc.run.scenario import scenario_notes

    overrides = list(args.set) + _duration_override(args.duration)
    scenario = _carried_scenario(args, overrides, say=True)
    name = _scenario_label(args.scenario)
    out_dir = args.out or os.path.join("out", name)
    check_output_dir(out_dir)
    meshcat = None
    if args.meshcat or args.meshcat_host is not None:
        from drake_osc.run.live_view import open_live_view

        meshcat = open_live_view(args.meshcat_host or "localhost", say=_say)
    # bad input found here, before any output
    loop = runner.build(scenario, meshcat=meshcat)
    with claim_output_dir(out_dir), _StopOnSignals() as stop:
        for note in scenario_notes(scenario):  # after all bad input
            _say(f"note: {note}")
        _say(f"running {name} for {scenario.duration_s} s -> {out_dir}")
        save_scenario(scenario, out_dir)
        progress = SimulationProgress(scenario.duration_s, label=name)
        try:
            result = runner.run_loop(loop, scenario, name=name, out_dir=out_dir,
                                     progress=progress,
                                     realtime_rate=1.0 if args.realtime else 0.0)
        finally:
            progress.close()
        m = result.metrics
        summary = (f"status {m['status']}, real-time factor "
                   f"{m['realtime_factor'] or 0:.1f}")
        if m.get("max_abs_position_error_mm"):
            summary += ", max |e| [mm] " + " ".join(
                f"{v:.3f}" for v in m["max_abs_position_error_mm"])
        if m["status"] != "ok":
            summary += f" ({m['message']})"
        _say(summary)
        if m["status"] == "interrupted":
            print(os.path.join(out_dir, "metrics.json"))
            return stop.exit_code()
        if args.plot:
            from drake_osc.thesis.presets import register_tracking_maxima
            from drake_osc.viz.plotting import plot_run

            register_tracking_maxima()  # the thesis' tables, dashed
            paths = plot_run(result, out_dir, name=name)
            _say(f"{len(paths)} figures: "
                 + ", ".join(os.path.basename(p) for p in paths))
        if args.html:
            from drake_osc.viz.replay import write_replay_html

            path, _ = write_replay_html(result,
                                        os.path.join(out_dir, "replay.html"))
            _say(f"3D replay: {path}")
    print(os.path.join(out_dir, "metrics.json"), flush=True)
    if meshcat is not None:
        from drake_osc.run.live_view import keep_open

        keep_open(meshcat, say=_say)
    return 0


def _check_run_dir(run_dir):
    """ScenarioError unless run_dir holds a readable run (metrics.json and a
    non-empty log.npz)."""
    from drake_osc.run.runner import read_outputs
    from drake_osc.run.scenario import ScenarioError

    if not os.path.isdir(run_dir):
        raise ScenarioError(f"{run_dir}: no such directory; allowed a run "
                            "directory (metrics.json and log.npz, written by "
                            "`drake-osc run` or an experiment)")
    for filename in ("metrics.json", "log.npz"):
        if not os.path.isfile(os.path.join(run_dir, filename)):
            raise ScenarioError(f"{run_dir}: no {filename} (not a run directory "
                                "written by `drake-osc run` or an experiment)")
    try:
        _, logs = read_outputs(run_dir)
    except ValueError as e:
        raise ScenarioError(str(e)) from None
    if not logs or all(times.size == 0 for times, _ in logs.values()):
        raise ScenarioError(f"{os.path.join(run_dir, 'log.npz')}: the log is "
                            "empty (the run stopped before its first sample); "
                            "nothing to show")


def _plot(args):
    from drake_osc.common.files import OutputError, check_output_dir
    from drake_osc.thesis.presets import register_tracking_maxima
    from drake_osc.viz.plotting import plot_run, run_data

    register_tracking_maxima()  # the thesis' tables, dashed
    _check_run_dir(args.run_dir)
    out_dir = args.out or args.run_dir
    check_output_dir(out_dir)
    data = run_data(args.run_dir)
    try:
        paths = plot_run(data, out_dir)
    except OSError as e:
        raise OutputError(f"--out {out_dir}: {e.strerror or e}; allowed a "
                          "writable directory") from None
    for note in data.notes:
        _say(note)
    for path in paths:
        print(path)
    return 0


def _replay(args):
    from drake_osc.common.files import OutputError, check_output_dir
    from drake_osc.viz.replay import write_replay_html

    _check_run_dir(args.run_dir)
    out = args.out or os.path.join(args.run_dir, "replay.html")
    check_output_dir(os.path.dirname(os.path.abspath(out)),
                     option=f"--out {out}: its directory")
    try:
        path, notes = write_replay_html(args.run_dir, out)
    except OSError as e:
        raise OutputError(f"--out {out}: {e.strerror or e}; allowed a file "
                          "in a writable directory") from None
    for note in notes:
        _say(note)
    print(path)
    return 0


def _graph(args):
    from drake_osc.viz.graph import GraphvizMissing, write_scenario_graph
    from drake_osc.run.scenario import ScenarioError, load_scenario

    if args.max_depth < 0:
        raise ScenarioError(f"--max-depth {args.max_depth}: must be >= 0")
    scenario = load_scenario(args.scenario, args.set)
    name = _scenario_label(args.scenario)
    path = args.out or os.path.join("out", name, "diagram.svg")
    try:
        write_scenario_graph(scenario, path, max_depth=args.max_depth)
    except GraphvizMissing as e:
        raise ScenarioError(str(e)) from e
    print(path)
    return 0


def _stability(args):
    from drake_osc.analysis import force_loop
    from drake_osc.run.scenario import ScenarioError

    if not (math.isfinite(args.margin) and args.margin > 1.0):
        raise ScenarioError(f"--margin {args.margin!r}: allowed one finite "
                            "number > 1")
    scenario = _carried_scenario(args, args.set)
    try:
        params = force_loop.force_loop_parameters(
            scenario, arm_axes=args.arm_axes,
            observer_model=args.observer_model,
            plant_discretization=args.plant,
            sliding_direction_deg=args.sliding_direction)
    except ValueError as e:
        raise ScenarioError(f"{args.scenario}: {e}") from None
    analysis = force_loop.analyse_force_loop(params)
    lines = force_loop.report_lines(analysis,
                                    name=_scenario_label(args.scenario))
    lines += force_loop.cross_check_lines(params)
    lines += force_loop.orientation_observer_lines(params)
    if args.recommend:
        lines += force_loop.recommendation_lines(
            force_loop.recommend_force_gains(params, margin=args.margin),
            margin=args.margin)
    lines += force_loop.unstable_lines(analysis)
    print("\n".join(lines), flush=True)
    return 0


def _carried_scenario(args, overrides, *, say=False):
    """The scenario of args.scenario with `overrides`; with args.robot,
    first carried to that robot (gain_transfer.scenario_on_robot: its gains,
    start pose and surface), then the overrides applied to the carried
    scenario (they set the robot's pose, surface, gains as given)."""
    from drake_osc.run.scenario import (ScenarioError, load_scenario,
                                        with_overrides)

    if getattr(args, "robot", None) is None:
        return load_scenario(args.scenario, overrides)
    from drake_osc.analysis.gain_transfer import (scenario_on_robot,
                                                  transfer_lines)
    try:
        carried, transfer = scenario_on_robot(load_scenario(args.scenario),
                                              args.robot)
    except ValueError as e:
        raise ScenarioError(f"--robot {args.robot}: {e}") from None
    if say:
        for line in transfer_lines(transfer, _scenario_label(args.scenario)):
            _say(line)
    return with_overrides(carried, overrides)


def _gains(args):
    from drake_osc.analysis.gain_transfer import transfer_gains, transfer_lines
    from drake_osc.run.scenario import ScenarioError, load_scenario

    scenario = load_scenario(args.scenario, args.set)
    try:
        transfer = transfer_gains(scenario, args.robot)
    except ValueError as e:
        raise ScenarioError(f"{args.scenario} --robot {args.robot}: {e}") \
            from None
    print("\n".join(transfer_lines(transfer,
                                    _scenario_label(args.scenario))),
          flush=True)
    return 0


def _reproduce(args, argv):
    from drake_osc.thesis.reproduce import reproduce, rewrite_report
    from drake_osc.run.scenario import ScenarioError

    _engine_of(args)  # checks --jobs and --scheduler (starts nothing)
    if args.seeds < 1:
        raise ScenarioError(f"--seeds {args.seeds}: must be >= 1")
    if args.readme:
        from drake_osc.thesis.reproduce import check_readme

        try:
            check_readme(args.readme)
        except ValueError as e:
            raise ScenarioError(f"--readme {args.readme}: {e}") from e
    out_dir = args.out or os.path.join(
        "out", "reproduce_quick" if args.quick else "reproduce")
    command = shlex.join(["drake-osc"] + list(argv))
    stop = _StopOnSignals()
    if args.report_only:
        if not os.path.isdir(out_dir):
            raise ScenarioError(f"--report-only {out_dir}: no such directory; "
                                "allowed the directory of a previous reproduce")
        summary = rewrite_report(out_dir, command=command)
    else:
        from drake_osc.common.files import claim_output_dir
        from drake_osc.thesis.registry import EXPERIMENTS

        unknown = [name for name in args.only if name not in EXPERIMENTS]
        if unknown:
            raise ScenarioError(f"--only {unknown[0]}: unknown experiment; "
                                f"allowed {', '.join(EXPERIMENTS)}")
        with claim_output_dir(out_dir), stop:
            summary = reproduce(out_dir, quick=args.quick,
                                only=args.only or None, jobs=args.jobs,
                                plots=not args.no_plots, command=command,
                                seeds=args.seeds, scheduler=args.scheduler)
    from drake_osc.thesis.reproduce import interrupted_names

    interrupted, not_run = interrupted_names(summary)
    if interrupted or not_run:
        finished = [e["name"] for e in summary["experiments"]
                    if e["name"] not in interrupted + not_run]
        _say(f"reproduce interrupted by {stop.name}: {len(finished)} "
             f"experiment(s) finished, {len(interrupted)} interrupted ("
             f"{', '.join(interrupted) or 'none'}), {len(not_run)} not "
             f"started; the report so far is {os.path.join(out_dir, 'results.md')}"
             "; the same command resumes from the finished runs")
        return stop.exit_code()
    if args.readme:
        from drake_osc.thesis.reproduce import write_readme_results

        try:
            _say(f"results tables written to "
                 f"{write_readme_results(args.readme, summary, out_dir)}")
        except (OSError, ValueError) as e:
            raise ScenarioError(f"--readme {args.readme}: {e}") from e
    failed = [e["name"] for e in summary["experiments"] if e["status"] != "ok"]
    wall = summary["header"].get("wall_time_s")
    _say(f"{len(summary['experiments'])} experiments"
         + (f" in {wall:.0f} s" if wall else "")
         + (f"; failed: {', '.join(failed)}" if failed else ""))
    print(os.path.join(out_dir, "results.md"))
    return EXIT_EXPERIMENT_FAILED if failed else 0


def _bench(args):
    import json

    from drake_osc.common.files import (claim_output_dir, marked_block,
                                        replace_marked_block,
                                        write_json_atomically)
    from drake_osc.run import benchmark
    from drake_osc.run.engine import progress_bar
    from drake_osc.run.scenario import ScenarioError

    if args.readme:  # checked before anything runs
        try:
            with open(args.readme, encoding="utf-8") as f:
                marked_block(f.read(), benchmark.README_BEGIN,
                             benchmark.README_END, what="bench")
        except (OSError, ValueError) as e:
            raise ScenarioError(f"--readme {args.readme}: {e}") from None
    if args.from_json:
        try:
            with open(args.from_json, encoding="utf-8") as f:
                result = json.load(f)
        except (OSError, ValueError) as e:
            raise ScenarioError(f"--from {args.from_json}: {e}") from None
    else:
        stacks = benchmark.select_stacks(args.only)  # checks the labels
        benchmark.bench_options(args.quick, args.repeats, args.duration)
        out_dir = args.out or os.path.join("out", "bench")
        bar = []

        def progress(done, total):
            if not bar:
                bar.append(progress_bar(total, description="bench"))
            bar[0].update(done - bar[0].n)

        with claim_output_dir(out_dir):
            try:
                result = benchmark.run_bench(
                    quick=args.quick, repeats=args.repeats,
                    duration=args.duration, stacks=stacks, progress=progress,
                    command=shlex.join(["drake-osc"] + args.argv))
            finally:
                if bar:
                    bar[0].close()
            path = os.path.join(out_dir, "bench.json")
            write_json_atomically(path, result)
        _say(f"bench: {path}")
    print("\n".join(benchmark.readme_lines(result)))
    if args.readme:
        replace_marked_block(args.readme, benchmark.README_BEGIN,
                             benchmark.README_END, benchmark.readme_lines(result))
        _say(f"bench: wrote its section of {args.readme}")
    return 0


COMMANDS = {"experiment": _experiment, "run": _run, "plot": _plot,
            "replay": _replay, "graph": _graph, "sweep": _sweep,
            "bench": _bench, "stability": _stability, "gains": _gains}


def main(argv=None):
    """The drake-osc command; returns the exit code: 0, 1 (an experiment of
    `reproduce` failed, or an internal error), 2 (bad input: one line on
    stderr, nothing written), 130/143 (stopped by SIGINT/SIGTERM, the work so
    far written)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser().parse_args(argv)
    args.argv = argv
    if args.command == "list":
        from drake_osc.run.scenario import scenario_names

        print("\n".join(scenario_names()))
        return 0
    from drake_osc.common.files import OutputError
    from drake_osc.run.runner import RunInterrupted
    from drake_osc.run.scenario import ScenarioError

    try:
        if args.command == "reproduce":
            return _reproduce(args, argv)
        return COMMANDS[args.command](args)
    except (ScenarioError, OutputError) as e:
        print(f"drake-osc: error: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RunInterrupted as e:
        _say(f"interrupted: {e}")
        return 130
    except Exception as e:  # noqa: BLE001 (one line, not a traceback)
        if os.environ.get("DRAKE_OSC_TRACEBACK"):
            raise
        print(f"drake-osc: internal error: {type(e).__name__}: "
              f"{' '.join(str(e).split())} (DRAKE_OSC_TRACEBACK=1 shows where)",
              file=sys.stderr)
        return EXIT_EXPERIMENT_FAILED


if __name__ == "__main__":
    sys.exit(main())
