"""Why did the contact break? The longest flights of a run, the force of the
re-impact after each, and the joints whose motion reversed just before.

    python examples/contact_flights.py RUN_DIR [--top 8] [--lead-s 0.3]
    python examples/contact_flights.py SCENARIO [--duration S] [--set K=V]

RUN_DIR is a run's output directory (`drake-osc run SCENARIO --out DIR`, or
an experiment's runs/NAME); a scenario name (or .yaml file) is simulated
first (its duration_s, or --duration). From 1 s after the impact
(metrics.SETTLED_AFTER_IMPACT_S, as the contact figures), the flights
(metrics.contact_flights: out of contact by the one definition,
metrics.in_contact, on the plant-rate contact force) are sorted by
duration; each is printed with its re-impact peak and the joints whose true
velocity (cheat.state), averaged over SMOOTHING_S, changed sign in the
lead_s before it (signals.reversal_times). A flight that recurs once per
period of the task, after the same joints reverse, points at those joints'
friction reversing; a flight after no reversal points elsewhere.
"""

import argparse
import os

import numpy as np

from drake_osc.run import metrics as M
from drake_osc.run import runner
from drake_osc.run.scenario import load_scenario
from drake_osc.math.signals import reversal_times

SMOOTHING_S = 0.02  # averages out the ~25 Hz wrist vibration, not the task


def flights_with_reversals(metrics, logs, *, top=8, lead_s=0.3):
    """The `top` longest flights from SETTLED_AFTER_IMPACT_S after the impact
    (metrics.contact_flights), longest first, each with "reversed_joints":
    the joints (1-based) whose averaged true velocity changed sign in the
    lead_s before the flight started."""
    if metrics.get("impact_time_s") is None:
        raise ValueError("the run has no impact (metrics.impact_time_s): "
                         "no contact to analyse")
    times, f_contact_W = M.contact_force_log(logs)
    flights = M.contact_flights(
        times, f_contact_W[2], metrics["impact_time_s"] + M.SETTLED_AFTER_IMPACT_S)
    t_state, state = logs["cheat.state"]
    n = state.shape[0] // 2
    reversals = [reversal_times(t_state, state[n + j], SMOOTHING_S)
                 for j in range(n)]
    longest = sorted(flights, key=lambda f: -f["duration_s"])[:top]
    for flight in longest:
        start = flight["start_s"]
        flight["reversed_joints"] = [
            j + 1 for j, r in enumerate(reversals)
            if np.any((r <= start) & (r > start - lead_s))]
    return longest


def run(source, *, duration=None, overrides=(), top=8, lead_s=0.3):
    """(metrics, flights_with_reversals) of a run directory, or of a
    scenario (name or .yaml file) simulated for `duration` s (None: its
    own) with `overrides` (key=value)."""
    if os.path.isfile(os.path.join(source, "metrics.json")):
        metrics, logs = runner.read_outputs(source)
    else:
        overrides = list(overrides)
        if duration is not None:
            overrides.append(f"duration_s={duration!r}")
        result = runner.run(load_scenario(source, overrides), name=source)
        metrics, logs = result.metrics, result.logs
    return metrics, flights_with_reversals(metrics, logs, top=top,
                                           lead_s=lead_s)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", help="a run's output directory, or a "
                                       "scenario to simulate")
    parser.add_argument("--duration", type=float,
                        help="a scenario's simulated seconds (default: its "
                             "duration_s)")
    parser.add_argument("--set", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="change the scenario (repeatable)")
    parser.add_argument("--top", type=int, default=8,
                        help="how many of the longest flights (default 8)")
    parser.add_argument("--lead-s", type=float, default=0.3,
                        help="how long before a flight a reversal counts [s]")
    args = parser.parse_args(argv)
    metrics, flights = run(args.source, duration=args.duration,
                           overrides=args.set, top=args.top,
                           lead_s=args.lead_s)
    print(f"{args.source}: {metrics.get('contact_losses')} contact losses, "
          f"min {metrics.get('force_min_N'):.1f} N; the longest flights:")
    for f in flights:
        peak = ("—" if f["reimpact_peak_N"] is None
                else f"{f['reimpact_peak_N']:.1f} N")
        joints = ", ".join(map(str, f["reversed_joints"])) or "none"
        print(f"  at {f['start_s']:.3f} s for {1e3 * f['duration_s']:.1f} ms, "
              f"re-impact {peak}; joints reversed in the {args.lead_s:g} s "
              f"before: {joints}")


if __name__ == "__main__":
    main()
