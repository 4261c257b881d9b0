"""Is a contact scenario converged in the plant step? The halving rule.

Runs one scenario at the plant steps h, h/2, h/4, ... (--steps-ms, each
dividing the control period) and prints, per step, the contact figures of
the true contact force at the plant rate from 1 s after the impact
(contact_convergence.run_figures), then, per halving, whether every figure
changed by less than 10 % of the finer run's value or its absolute floor
(0.5 N, 1 ms, 0.1 mm, one contact loss): the rule of the contact_convergence
experiment (figures_converged), fixed there before any run of this script.

Run:  python examples/plant_step_halving.py ch9_adaptive_desired_sign
      python examples/plant_step_halving.py my_task.yaml --duration 4 \\
          --steps-ms 0.25 0.125
"""

import argparse

from drake_osc.experiments import contact_convergence as C
from drake_osc.loops.runner import run as run_scenario
from drake_osc.loops.scenario import load_scenario

SHOWN = ("fraction_in_contact", "contact_losses", "force_mean_N",
         "force_std_N", "force_min_N", "force_max_N")


def run(name, steps_ms=(0.25, 0.125, 0.0625), duration_s=C.DURATION_S,
        overrides=()):
    """[(step_ms, figures)] of `name` at each plant step, and [(coarse_ms,
    fine_ms, converged, failed figure names)] per halving."""
    runs = []
    for step in steps_ms:
        scenario = load_scenario(name, list(overrides) + [
            f"duration_s={duration_s!r}",
            f"station.plant_time_step_s={step * 1e-3!r}"])
        runs.append((step, C.run_figures(run_scenario(scenario,
                                                      name=f"{step} ms"))))
    verdicts = [(a, b, *C.figures_converged(fa, fb))
                for (a, fa), (b, fb) in zip(runs, runs[1:])]
    return runs, verdicts


def _value(figures, key):
    value = figures.get(key)
    if value is None:
        return "—"
    if key == "fraction_in_contact":
        return C.percent(value)
    return f"{value:.4g}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="a scenario name or a .yaml file")
    parser.add_argument("--duration", type=float, default=C.DURATION_S,
                        help="simulated seconds per run (default "
                             f"{C.DURATION_S:g}: the impact and one circle)")
    parser.add_argument("--steps-ms", type=float, nargs="+",
                        default=[0.25, 0.125, 0.0625],
                        help="the plant steps [ms], coarse to fine")
    parser.add_argument("--set", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field")
    args = parser.parse_args()
    runs, verdicts = run(args.scenario, args.steps_ms, args.duration, args.set)
    print("step [ms] | " + " | ".join(SHOWN) + " | status")
    for step, figures in runs:
        print(f"{step:g} | " + " | ".join(_value(figures, key)
                                         for key in SHOWN)
              + f" | {figures['status']}")
    for coarse, fine, converged, failed in verdicts:
        print(f"{coarse:g} -> {fine:g} ms: "
              + ("converged" if converged else
                 "not converged (" + ", ".join(failed) + ")"))


if __name__ == "__main__":
    main()
