"""Swap the velocity source of a scenario: observer vs backward difference.

Takes an existing observer-controller scenario (default ch3_oc) and runs it
twice, changing only where the controller's velocity comes from:

  observer              the model-based observer (3.3)–(3.4), as in the file;
  backward_difference   (3.64) + a 100 Hz Butterworth, with the gains the
                        thesis used for it, (3.63) (or, with --same-gains, the
                        observer's (3.62): §3.5.2 says that vibrates).

Two ways to derive a variant, both shown: `load_scenario(name, overrides)`
with the `drake-osc run --set` syntax, and `dataclasses.replace` on the loaded
config. Then it compares what only a simulation can measure:
velocity_rms_error, the RMS of q̂̇ − q̇ against the TRUE joint velocity (rad/s,
per joint), and the max tracking errors.

Run:  python examples/swap_velocity_source.py --duration 6
"""

import argparse
import dataclasses

from drake_osc.thesis.presets import BD_K_ND, BD_K_S
from drake_osc.run.runner import run as run_scenario
from drake_osc.run.scenario import load_scenario


def variants(scenario, duration, *, same_gains=False):
    """{label: Scenario}: the file as is, and with the other velocity source."""
    common = [f"duration_s={duration!r}",
              f"metrics.error_window_s=[{duration / 2!r}, -1]"]
    # Way 1: overrides, exactly like `drake-osc run NAME --set key=value`.
    observer = load_scenario(scenario, common + [
        "controller.velocity_source=observer"])
    # Way 2: a modified copy of the loaded dataclass (validated when built).
    gains = {} if same_gains else {"k_nd": list(BD_K_ND), "k_s": list(BD_K_S)}
    backward = dataclasses.replace(observer, controller=dataclasses.replace(
        observer.controller, velocity_source="backward_difference", **gains))
    backward.validate()
    return {"observer": observer, "backward_difference": backward}


def run(*, scenario="ch3_oc", duration=6.0, same_gains=False):
    """Runs both variants; returns {label: metrics} (runner metrics dicts)."""
    results = {}
    for label, variant in variants(scenario, duration,
                                   same_gains=same_gains).items():
        results[label] = run_scenario(variant, name=f"{scenario}[{label}]").metrics
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ch3_oc",
                        help="an ObserverController scenario (default ch3_oc)")
    parser.add_argument("--duration", type=float, default=6.0,
                        help="simulated seconds (measured over the second half)")
    parser.add_argument("--same-gains", action="store_true",
                        help="keep the observer's gains (3.62) for the "
                             "backward difference")
    args = parser.parse_args()
    results = run(scenario=args.scenario, duration=args.duration,
                  same_gains=args.same_gains)
    print(f"{'source':22s} {'status':9s} RMS(q̂̇ − q̇) per joint [mrad/s]"
          f"{'':10s} max |e| [mm]")
    for label, m in results.items():
        rms = " ".join(f"{1e3 * v:6.2f}" for v in m.get("velocity_rms_error", []))
        errors = " ".join(f"{v:.3f}" for v in m.get("max_abs_position_error_mm")
                          or [])
        print(f"{label:22s} {m['status']:9s} {rms}   {errors}")


if __name__ == "__main__":
    main()
