"""The thesis' stacks on another arm: their PUMA gains as they are, against
the same gains carried to the arm by drake_osc's rule.

    .venv/bin/python examples/gains_on_another_arm.py [--robot ur5e]
        [--duration 2] [--initial-q-deg Q1 ... Q6] [--only ch4_roc ...]

For each free-motion stack it runs the scenario twice on the robot, on the
fast path (equal to the composed loop): once with `--set station.robot=R`
alone (the thesis' gains), once carried by
drake_osc.analysis.gain_transfer.scenario_on_robot (`drake-osc run NAME
--robot R`: k_s + k_nd per block scaled by the block's smallest Λ
eigenvalue, iso-rate), and prints each run's status and maximum position
error over the second half of the run. The carried gains are the rule's at
the robot's start pose; --initial-q-deg starts both runs at another pose
(the UR5e's wrist at q5 = −60°: `--initial-q-deg 0 -90 90 -90 -60 0`). A
stack the rule leaves as it is (ch6's filtered law) is marked unchanged and
left out of the counts. The same from the command line:

    .venv/bin/drake-osc gains ch4_roc --robot ur5e
    .venv/bin/drake-osc run ch4_roc --robot ur5e --duration 2
"""

import argparse

import numpy as np

from drake_osc.analysis.gain_transfer import scenario_on_robot
from drake_osc.run.runner import run as run_scenario
from drake_osc.run.scenario import load_scenario, with_overrides

FREE_MOTION = ("ch3_oc", "ch3_bd", "ch4_roc", "ch4_bd", "ch5_adaptive",
               "ch6_adaptive", "ch7_adaptive")


def _metrics(scenario, name):
    metrics = run_scenario(scenario, name=name).metrics
    return metrics["status"], max(metrics.get("max_abs_position_error_mm")
                                  or [float("nan")])


def run(*, robot="ur5e", duration=2.0, initial_q_deg=None,
        stacks=FREE_MOTION):
    """[(stack, (thesis status, max |e| mm), (carried status, max |e| mm),
    whether the rule changed the stack's gains)]. The carried gains are the
    rule's at the robot's start pose; initial_q_deg starts both runs
    elsewhere (`drake-osc run NAME --robot R --set station.initial_q_rad=`)."""
    rows = []
    for name in stacks:
        overrides = [f"duration_s={duration!r}", "controller.fused=true"]
        if initial_q_deg is not None:
            q = [float(v) for v in np.radians(initial_q_deg)]
            overrides.append(f"station.initial_q_rad={q}")
        thesis = load_scenario(name, overrides + [f"station.robot={robot}"])
        carried, transfer = scenario_on_robot(load_scenario(name), robot)
        rows.append((name, _metrics(thesis, name),
                     _metrics(with_overrides(carried, overrides), name),
                     any(getattr(thesis.controller, field) != value
                         for field, value in transfer.values.items())))
    return rows


def table_lines(rows, robot):
    """The rows as a markdown table, and a sentence counted from them."""
    lines = [f"| stack on {robot} | thesis' gains | carried gains |",
             "|---|---|---|"]
    for name, thesis, carried, changed in rows:
        lines.append(f"| {name}{'' if changed else ' (unchanged)'} | "
                     + " | ".join(f"{status}, {error:.2f} mm"
                                  if status == "ok" else status
                                  for status, error in (thesis, carried))
                     + " |")
    moved = [(t, c) for _, t, c, changed in rows if changed]
    both_ok = [(t, c) for t, c in moved if t[0] == c[0] == "ok"]
    lower = sum(c[1] < t[1] for t, c in both_ok)
    rescued = sum(t[0] != "ok" and c[0] == "ok" for t, c in moved)
    lines.append(f"\nOf the {len(moved)} stacks whose gains the rule "
                 f"changed: lower maximum error with the carried gains in "
                 f"{lower} of the {len(both_ok)} where both ran ok; ok where "
                 f"the thesis' gains were not in {rescued}.")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="ur5e",
                        help="a station.robot: a name or a description file")
    parser.add_argument("--duration", type=float, default=2.0,
                        help="simulated seconds per run (default 2)")
    parser.add_argument("--initial-q-deg", type=float, nargs=6, default=None,
                        metavar="Q", help="start both runs at this pose [deg]")
    parser.add_argument("--only", action="append", default=None,
                        choices=FREE_MOTION, help="these stacks only")
    args = parser.parse_args(argv)
    rows = run(robot=args.robot, duration=args.duration,
               initial_q_deg=args.initial_q_deg,
               stacks=tuple(args.only or FREE_MOTION))
    print("\n".join(table_lines(rows, args.robot)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
