"""What two station choices cost a contact run: Drake's sampled plant output
ports, and the true contact force logged at every plant step.

    .venv/bin/python benchmarks/contact_step_costs.py [--scenario ch8_oc_damping]
        [--duration 3] [--repeats 2]

Runs the scenario on the fast path (controller.fused=true) for `duration`
simulated seconds in four variants, each `repeats` times interleaved in this
one process after a warm-up run, and prints one JSON document of wall
seconds (the median over repeats) and each variant's metrics that show
whether the dynamics changed:

  * "live": the station as shipped (MultibodyPlantConfig
    use_sampled_output_ports=False, the contact force logged at the plant
    step);
  * "sampled": use_sampled_output_ports=True (Drake's default: the contact
    results and reaction forces of the last step, not recomputed);
  * "tick_log": the plant-rate contact log at the control period instead
    (the dynamics are the same; only the contact figures' sampling moves);
  * "sampled_tick_log": both.

The variants are made by wrapping station.builder.MultibodyPlantConfig and
run.scenario.LogVectorOutput for the run; the library is not changed.
"""

import argparse
import contextlib
import json
import statistics
import time

from drake_osc.run import scenario as scenario_module
from drake_osc.run.runner import run
from drake_osc.run.scenario import load_scenario
from drake_osc.station import builder

VARIANTS = ("live", "sampled", "tick_log", "sampled_tick_log")
SHOWN = ("status", "impact_time_s", "fraction_in_contact", "force_mean_N",
         "max_abs_position_error_mm")


@contextlib.contextmanager
def variant(name, control_period_s):
    """The station choices of `name` (VARIANTS), for the runs inside."""
    config, log = builder.MultibodyPlantConfig, scenario_module.LogVectorOutput

    def plant_config(**fields):
        fields["use_sampled_output_ports"] = name.startswith("sampled")
        return config(**fields)

    def logger(port, diagram_builder, period):
        if name.endswith("tick_log"):
            period = max(period, control_period_s)
        return log(port, diagram_builder, period)

    builder.MultibodyPlantConfig = plant_config
    scenario_module.LogVectorOutput = logger
    try:
        yield
    finally:
        builder.MultibodyPlantConfig = config
        scenario_module.LogVectorOutput = log


def run_variants(name, duration, repeats):
    """{variant: {"wall_s": median, metrics of SHOWN}}."""
    overrides = ["controller.fused=true"]
    period = load_scenario(name).station.control_period_s
    run(load_scenario(name, overrides + ["duration_s=0.05"]), name=name)
    walls = {v: [] for v in VARIANTS}
    shown = {}
    for _ in range(repeats):
        for v in VARIANTS:
            with variant(v, period):
                start = time.perf_counter()
                metrics = run(load_scenario(
                    name, overrides + [f"duration_s={duration!r}"]),
                    name=name).metrics
                walls[v].append(time.perf_counter() - start)
            shown[v] = {key: metrics.get(key) for key in SHOWN}
    return {v: {"wall_s": round(statistics.median(walls[v]), 2), **shown[v]}
            for v in VARIANTS}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="ch8_oc_damping")
    parser.add_argument("--duration", type=float, default=3.0,
                        help="simulated seconds per run (default 3)")
    parser.add_argument("--repeats", type=int, default=2,
                        help="interleaved repeats per variant (default 2)")
    args = parser.parse_args(argv)
    print(json.dumps({"scenario": args.scenario, "duration_s": args.duration,
                      "repeats": args.repeats,
                      "variants": run_variants(args.scenario, args.duration,
                                               args.repeats)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
