"""The `drake-osc` command.

    drake-osc list
    drake-osc run NAME|FILE.yaml [--duration S] [--out DIR] [--set key=value ...]
    drake-osc experiment NAME [--quick] [--out DIR]

Bad input (unknown scenario, missing file, unknown or mistyped key, bad value)
prints one line on stderr and exits with code 2. A run that diverges is a result:
metrics.json says status "unstable", the exit code is 0, the log is kept.
"""

import argparse
import os
import sys

EXIT_BAD_INPUT = 2


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):
        print(f"drake-osc: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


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
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field, e.g. "
                          "station.payload.mass_kg=1.5 (repeatable)")
    experiment = commands.add_parser(
        "experiment", help="reproduce one of the thesis' experiments")
    experiment.add_argument("name", help="experiment name (see `experiment --help`)")
    experiment.add_argument("--quick", action="store_true",
                            help="short runs (smoke test; not for comparison)")
    experiment.add_argument("--out", default=None,
                            help="output directory (default: out/experiments/NAME)")
    return parser


def _experiment(args):
    from drake_osc.experiments import EXPERIMENTS
    from drake_osc.scenario import ScenarioError

    if args.name not in EXPERIMENTS:
        raise ScenarioError(f"unknown experiment {args.name!r}; known: "
                            f"{', '.join(EXPERIMENTS)}")
    out_dir = args.out or os.path.join("out", "experiments", args.name)
    EXPERIMENTS[args.name](out_dir, quick=args.quick, progress=lambda text: print(
        f"drake-osc: {text}", file=sys.stderr, flush=True))
    print(os.path.join(out_dir, "results.md"))
    return 0


def _scenario_label(name_or_file):
    return os.path.splitext(os.path.basename(name_or_file))[0]


def _run(args):
    from drake_osc.runner import print_progress, run
    from drake_osc.scenario import ScenarioError, load_scenario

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
    m = result.metrics
    summary = f"status {m['status']}, real-time factor {m['realtime_factor']:.1f}"
    if m.get("max_abs_position_error_mm"):
        summary += ", max |e| [mm] " + " ".join(
            f"{v:.3f}" for v in m["max_abs_position_error_mm"])
    if m["status"] != "ok":
        summary += f" ({m['message']})"
    print(f"drake-osc: {summary}", file=sys.stderr)
    print(os.path.join(out_dir, "metrics.json"))
    return 0


def main(argv=None):
    args = _parser().parse_args(argv)
    if args.command == "list":
        from drake_osc.scenario import scenario_names

        print("\n".join(scenario_names()))
        return 0
    from drake_osc.scenario import ScenarioError

    try:
        return _experiment(args) if args.command == "experiment" else _run(args)
    except ScenarioError as e:
        print(f"drake-osc: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
