"""The `drake-osc` command.

    drake-osc list
    drake-osc run NAME|FILE.yaml [--duration S] [--out DIR] [--set key=value ...]
                                 [--plot] [--html]
    drake-osc experiment NAME [--quick] [--out DIR] [--plot]
    drake-osc reproduce [--quick] [--out DIR] [--only NAME ...] [--jobs N]
                        [--no-plots] [--report-only]
    drake-osc graph NAME|FILE.yaml [--out FILE.svg] [--max-depth N] [--set ...]
    drake-osc plot RUN_DIR [--out DIR]
    drake-osc replay RUN_DIR [--out FILE.html]

`run` writes DIR/metrics.json, DIR/log.npz and DIR/scenario.yaml (the resolved
scenario, overrides applied: `run DIR/scenario.yaml` repeats the run); --plot
adds the thesis-style figures that apply (drake_osc.viz.plotting), --html a
self-contained 3D replay DIR/replay.html (drake_osc.viz.replay). `plot` and
`replay` do the same for an existing run directory (e.g. an experiment's
runs/<label>/).

Bad input (unknown scenario, missing file, unknown or mistyped key, bad value,
`graph` without Graphviz) prints one line on stderr and exits with code 2. A run
that diverges is a result: metrics.json says status "unstable", the exit code
is 0, the log is kept. `reproduce` exits with 1 if an experiment raised.
"""

import argparse
import os
import shlex
import sys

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
    run.add_argument("--plot", action="store_true",
                     help="also write the figures that apply (PNG)")
    run.add_argument("--html", action="store_true",
                     help="also write replay.html, a self-contained 3D replay")
    experiment = commands.add_parser(
        "experiment", help="reproduce one of the thesis' experiments")
    experiment.add_argument("name", help="experiment name (see `experiment --help`)")
    experiment.add_argument("--quick", action="store_true",
                            help="short runs (smoke test; not for comparison)")
    experiment.add_argument("--out", default=None,
                            help="output directory (default: out/experiments/NAME)")
    experiment.add_argument("--plot", action="store_true",
                            help="also plot every run (runs/<label>/*.png)")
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
    reproduce.add_argument("--no-plots", action="store_true",
                           help="skip the figures of the runs")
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
    return parser


def _say(text):
    print(f"drake-osc: {text}", file=sys.stderr, flush=True)


def _experiment(args):
    from drake_osc.experiments.registry import EXPERIMENTS
    from drake_osc.experiments.reproduce import plot_experiment
    from drake_osc.loops.scenario import ScenarioError

    if args.name not in EXPERIMENTS:
        raise ScenarioError(f"unknown experiment {args.name!r}; known: "
                            f"{', '.join(EXPERIMENTS)}")
    out_dir = args.out or os.path.join("out", "experiments", args.name)
    EXPERIMENTS[args.name](out_dir, quick=args.quick, progress=_say)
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
    `drake-osc run out_dir/scenario.yaml` repeats the run)."""
    from pydrake.common.yaml import yaml_dump_typed

    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "scenario.yaml")
    with open(path, "w") as f:
        f.write(yaml_dump_typed(scenario))
    return path


def _run(args):
    from drake_osc.loops.runner import print_progress, run
    from drake_osc.loops.scenario import ScenarioError, load_scenario

    overrides = list(args.set)
    if args.duration is not None:
        if not args.duration > 0:
            raise ScenarioError(f"--duration {args.duration}: must be > 0")
        overrides.append(f"duration_s={args.duration!r}")
    scenario = load_scenario(args.scenario, overrides)
    name = _scenario_label(args.scenario)
    out_dir = args.out or os.path.join("out", name)
    print(f"drake-osc: running {name} for {scenario.duration_s} s -> {out_dir}",
          file=sys.stderr)
    result = run(scenario, name=name, out_dir=out_dir, progress=print_progress)
    save_scenario(scenario, out_dir)
    m = result.metrics
    summary = f"status {m['status']}, real-time factor {m['realtime_factor']:.1f}"
    if m.get("max_abs_position_error_mm"):
        summary += ", max |e| [mm] " + " ".join(
            f"{v:.3f}" for v in m["max_abs_position_error_mm"])
    if m["status"] != "ok":
        summary += f" ({m['message']})"
    print(f"drake-osc: {summary}", file=sys.stderr)
    if args.plot:
        from drake_osc.viz.plotting import plot_run

        paths = plot_run(result, out_dir, name=name)
        _say(f"{len(paths)} figures: "
             + ", ".join(os.path.basename(p) for p in paths))
    if args.html:
        from drake_osc.viz.replay import write_replay_html

        path, _ = write_replay_html(result, os.path.join(out_dir, "replay.html"))
        _say(f"3D replay: {path}")
    print(os.path.join(out_dir, "metrics.json"))
    return 0


def _check_run_dir(run_dir):
    from drake_osc.loops.scenario import ScenarioError

    for filename in ("metrics.json", "log.npz"):
        if not os.path.isfile(os.path.join(run_dir, filename)):
            raise ScenarioError(f"{run_dir}: no {filename} (not a run directory "
                                "written by `drake-osc run` or an experiment)")


def _plot(args):
    from drake_osc.viz.plotting import plot_run, run_data

    _check_run_dir(args.run_dir)
    data = run_data(args.run_dir)
    paths = plot_run(data, args.out or args.run_dir)
    for note in data.notes:
        _say(note)
    for path in paths:
        print(path)
    return 0


def _replay(args):
    from drake_osc.viz.replay import write_replay_html

    _check_run_dir(args.run_dir)
    path, notes = write_replay_html(
        args.run_dir, args.out or os.path.join(args.run_dir, "replay.html"))
    for note in notes:
        _say(note)
    print(path)
    return 0


def _graph(args):
    from drake_osc.viz.graph import GraphvizMissing, write_scenario_graph
    from drake_osc.loops.scenario import ScenarioError, load_scenario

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


def _reproduce(args, argv):
    from drake_osc.experiments.reproduce import reproduce, rewrite_report
    from drake_osc.loops.scenario import ScenarioError

    if args.jobs < 1:
        raise ScenarioError(f"--jobs {args.jobs}: must be >= 1")
    out_dir = args.out or os.path.join(
        "out", "reproduce_quick" if args.quick else "reproduce")
    command = shlex.join(["drake-osc"] + list(argv))
    if args.report_only:
        if not os.path.isdir(out_dir):
            raise ScenarioError(f"--report-only: {out_dir} does not exist")
        summary = rewrite_report(out_dir, command=command)
    else:
        summary = reproduce(out_dir, quick=args.quick, only=args.only or None,
                            jobs=args.jobs, plots=not args.no_plots,
                            command=command)
    failed = [e["name"] for e in summary["experiments"] if e["status"] != "ok"]
    wall = summary["header"].get("wall_time_s")
    _say(f"{len(summary['experiments'])} experiments"
         + (f" in {wall:.0f} s" if wall else "")
         + (f"; failed: {', '.join(failed)}" if failed else ""))
    print(os.path.join(out_dir, "results.md"))
    return EXIT_EXPERIMENT_FAILED if failed else 0


COMMANDS = {"experiment": _experiment, "run": _run, "plot": _plot,
            "replay": _replay, "graph": _graph}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser().parse_args(argv)
    if args.command == "list":
        from drake_osc.loops.scenario import scenario_names

        print("\n".join(scenario_names()))
        return 0
    from drake_osc.loops.scenario import ScenarioError

    try:
        if args.command == "reproduce":
            return _reproduce(args, argv)
        return COMMANDS[args.command](args)
    except ScenarioError as e:
        print(f"drake-osc: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
