"""Is a contact scenario converged in the plant step? The halving rule.

Runs one scenario at the plant steps h, h/2, h/4, ... (--steps-ms, each
dividing the control period) and prints, per step, the contact figures of
the true contact force at the plant rate from 1 s after the impact
(contact_convergence.run_figures), then, per halving, whether every figure
changed by less than 10 % of the finer run's value or its absolute floor
(0.5 N, 1 ms, 0.1 mm, one contact loss): the rule of the contact_convergence
experiment (figures_converged), fixed there before any run of this script.

With --replicates N (N >= 2) each step runs N replicates whose surface is
raised by 2 µm steps (contact_convergence.surface_replicate_overrides); the
rows are then the replicates' mean and range, and each halving is judged on
the means too (figures_converged_over_replicates: converged when the step's
effect is within the rule above or within 2 standard errors of the
replicates' chaos). Both verdicts are printed, and, per step, the RMS of
the force ripple in the bands of contact_convergence.FORCE_BANDS_HZ: where
in the spectrum the plant step acts.

Run:  python examples/plant_step_halving.py ch9_adaptive_desired_sign
      python examples/plant_step_halving.py ch8_oc_damping --replicates 3 \\
          --steps-ms 0.125 0.0625 0.03125 --jobs 2 --out out/halving
      python examples/plant_step_halving.py my_task.yaml --duration 4 \\
          --steps-ms 0.25 0.125
"""

import argparse
import contextlib
import tempfile

import numpy as np

from drake_osc.thesis import contact_convergence as C
from drake_osc.thesis.runs import RunSpec, on_engine, run_specs
from drake_osc.run.engine import Engine
from drake_osc.run.scenario import load_scenario

SHOWN = ("fraction_in_contact", "contact_losses", "force_mean_N",
         "force_std_N", "force_min_N", "force_max_N")


def run(name, steps_ms=(0.25, 0.125, 0.0625), duration_s=C.DURATION_S,
        overrides=(), replicates=1, out_dir=None, jobs=1):
    """{step_ms: [figures per replicate]} of `name`, and per halving
    (coarse_ms, fine_ms, converged, failed figure names) by the single-run
    rule on replicate 0 (figures_converged) and, with replicates >= 2, by
    the replicated rule (figures_converged_over_replicates; else None).
    Runs are written to (and reused from) out_dir/runs/; jobs > 1 runs them
    on a LocalCluster of that many workers."""
    configured = load_scenario(name, list(overrides))  # --set included
    specs = {step: [RunSpec(f"{step:g}ms_r{k}", name, list(overrides) + [
        f"duration_s={duration_s!r}",
        f"station.plant_time_step_s={step * 1e-3!r}",
        *C.surface_replicate_overrides(configured, k)])
        for k in range(replicates)] for step in steps_ms}
    with contextlib.ExitStack() as stack:
        if out_dir is None:
            out_dir = stack.enter_context(tempfile.TemporaryDirectory())
        if jobs > 1:
            engine = stack.enter_context(Engine(workers=jobs))
            stack.enter_context(on_engine(engine))
        results = run_specs([s for row in specs.values() for s in row],
                            out_dir, quick=False, progress=print)
        runs = {step: [C.run_figures(results[s.label]) for s in row]
                for step, row in specs.items()}
    verdicts = []
    for a, b in zip(steps_ms, steps_ms[1:]):
        single = C.figures_converged(runs[a][0], runs[b][0])
        replicated = (C.figures_converged_over_replicates(runs[a], runs[b])
                      if replicates >= 2 else None)
        verdicts.append((a, b, single, replicated))
    return runs, verdicts


def _value(figures_list, key):
    values = [f.get(key) for f in figures_list]
    if any(v is None for v in values):
        return "—"
    show = (C.percent if key == "fraction_in_contact"
            else lambda v: f"{v:.4g}")
    if len(values) == 1:
        return show(values[0])
    return (f"{show(float(np.mean(values)))} "
            f"[{show(min(values))}, {show(max(values))}]")


def _band_mean(figures_list, band):
    values = [f["force_band_rms_N"][band] for f in figures_list
              if "force_band_rms_N" in f]
    return f"{np.mean(values):.2f}" if values else "—"


def _verdict(verdict):
    converged, failed = verdict
    return "converged" if converged else (
        "not converged (" + ", ".join(failed) + ")")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="a scenario name or a .yaml file")
    parser.add_argument("--duration", type=float, default=C.DURATION_S,
                        help="simulated seconds per run (default "
                             f"{C.DURATION_S:g}: the impact and one circle)")
    parser.add_argument("--steps-ms", type=float, nargs="+",
                        default=[0.25, 0.125, 0.0625],
                        help="the plant steps [ms], coarse to fine")
    parser.add_argument("--replicates", type=int, default=1,
                        help="runs per step, the surface raised by "
                             f"{C.REPLICATE_STEP_M * 1e6:g} µm steps "
                             "(default 1)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="parallel runs on a LocalCluster (default 1)")
    parser.add_argument("--out", default=None,
                        help="keep (and reuse) the runs in OUT/runs/")
    parser.add_argument("--set", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field")
    args = parser.parse_args()
    if args.replicates < 1:
        parser.error(f"--replicates {args.replicates}: must be >= 1")
    runs, verdicts = run(args.scenario, args.steps_ms, args.duration,
                         args.set, args.replicates, args.out, args.jobs)
    print("step [ms] | " + " | ".join(SHOWN) + " | status")
    for step, figures in runs.items():
        print(f"{step:g} | " + " | ".join(_value(figures, key)
                                         for key in SHOWN)
              + " | " + ", ".join(sorted({f["status"] for f in figures})))
    print()
    print("where the step acts: the ripple of f_z by band [N rms], "
          "mean over the replicates")
    bands = C.band_names()
    print("step [ms] | " + " | ".join(bands))
    for step, figures in runs.items():
        print(f"{step:g} | " + " | ".join(_band_mean(figures, band)
                                         for band in bands))
    for coarse, fine, single, replicated in verdicts:
        line = f"{coarse:g} -> {fine:g} ms: {_verdict(single)} (replicate 0)"
        if replicated is not None:
            line += f"; over replicates: {_verdict(replicated)}"
        print(line)


if __name__ == "__main__":
    main()
