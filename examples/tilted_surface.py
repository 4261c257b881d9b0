"""The ch. 8 force/motion task on a tilted surface, with the task frame
aligned to it: the force along the surface normal at tilts of 0, 10 and 20°.

The scenario is diagrams/ch8_oc_tilted10.yaml (the thesis' circle and
f_d = −10 N, in the frame P of the scenario's `task_frame`, tool weight
compensated) with the tilt replaced:

    --set station.surface.roll_deg=TILT --set 'task_frame.rpy_deg=[TILT, 0, 0]'

The run's own metrics (force_mean_N, ...) are along W's z; this program
projects the truth contact force cheat.f_contact_W on the surface's outward
normal n (from station.surface's roll_deg, pitch_deg), so f_n = n·f_contact
is −10 N at the set-point, and reports, from 1 s after the impact on, its
mean, standard deviation, min and max, the time in contact (|f_n| > 0.5 N)
and the number of contact losses, plus the tangential force's RMS.

Run:     python examples/tilted_surface.py --tilt-deg 0 10 20 --duration 10
Or measure runs made by the command line (each DIR from `drake-osc run
ch8_oc_tilted10 --set ... --out DIR`):
         python examples/tilted_surface.py --from-run DIR [DIR ...]
"""

import argparse
import os

import numpy as np
from pydrake.math import RollPitchYaw

from drake_osc.loops import metrics as M
from drake_osc.loops.force_motion import desired_force_W, task_frame_rotation
from drake_osc.loops.runner import run as run_scenario
from drake_osc.loops.scenario import load_scenario

SCENARIO = "ch8_oc_tilted10"


def tilt_overrides(tilt_deg):
    """The --set items of a surface (and task frame) tilted by tilt_deg about
    W's x axis."""
    return [f"station.surface.roll_deg={tilt_deg}",
            f"task_frame.rpy_deg=[{tilt_deg}, 0, 0]"]


def surface_normal(scenario):
    """n: the outward normal of the scenario's surface, in W (the truth)."""
    surface = scenario.station.surface
    R = RollPitchYaw(np.deg2rad([surface.roll_deg, surface.pitch_deg,
                                 0.0])).ToRotationMatrix().matrix()
    return R[:, 2]


def normal_force_figures(scenario, logs):
    """The contact figures along the surface normal (dict) from a run's logs
    ({name: (times, values)}): normal_force_{mean,std,min,max}_N,
    normal_force_impact_peak_N, impact_time_s, settle_time_s,
    time_in_contact_s / fraction_in_contact / contact_losses (from 1 s after
    the impact), tangential_force_rms_N, set-point normal_force_desired_N."""
    times, f_W = M.contact_force_log(logs)  # at the plant step
    n = surface_normal(scenario)
    f_n = n @ f_W
    desired = n @ desired_force_W(scenario.controller, times,
                                  task_frame_rotation(scenario))
    figures = {"normal_force_desired_N": float(np.mean(desired))}
    force = M.contact_force_figures(times, f_n, desired)
    figures.update({(key.replace("force_", "normal_force_", 1)
                     if key.startswith("force_") else key): value
                    for key, value in force.items()})
    if not force.get("contact"):
        return figures
    t_from = force["impact_time_s"] + M.SETTLED_AFTER_IMPACT_S
    after = times >= t_from
    tangential = f_W[:, after] - np.outer(n, f_n[after])
    figures["tangential_force_rms_N"] = float(np.sqrt(np.mean(
        np.sum(tangential ** 2, axis=0)))) if after.any() else None
    figures["window_s"] = [float(t_from), float(times[-1])]
    return figures


def run(*, tilts_deg=(0.0, 10.0, 20.0), duration=10.0, out_dir=None):
    """Simulates the scenario at each tilt; returns {tilt: figures}, each with
    the run's status."""
    results = {}
    for tilt in tilts_deg:
        scenario = load_scenario(SCENARIO, tilt_overrides(tilt)
                                 + [f"duration_s={duration}"])
        result = run_scenario(
            scenario, name=f"tilt{tilt:g}",
            out_dir=None if out_dir is None else os.path.join(
                out_dir, f"tilt{tilt:g}"))
        figures = {"status": result.metrics["status"]}
        figures.update(normal_force_figures(scenario, result.logs))
        results[tilt] = figures
    return results


def figures_of_run_dir(run_dir):
    """normal_force_figures of a `drake-osc run` output directory (its
    scenario.yaml and log.npz), with the run's status."""
    import json

    scenario = load_scenario(os.path.join(run_dir, "scenario.yaml"))
    with np.load(os.path.join(run_dir, "log.npz")) as data:
        logs = {name: (data[f"{name}.t"], data[name])
                for name in ("cheat.f_contact_W",)}
    with open(os.path.join(run_dir, "metrics.json"), encoding="utf-8") as f:
        status = json.load(f)["status"]
    figures = {"status": status,
               "tilt_deg": float(scenario.station.surface.roll_deg)}
    figures.update(normal_force_figures(scenario, logs))
    return figures


COLUMNS = (("status", "status"), ("normal_force_mean_N", "mean [N]"),
           ("normal_force_std_N", "std [N]"), ("normal_force_min_N", "min [N]"),
           ("normal_force_max_N", "max [N]"),
           ("normal_force_impact_peak_N", "impact peak [N]"),
           ("fraction_in_contact", "in contact"),
           ("time_in_contact_s", "time in contact [s]"),
           ("contact_losses", "losses"),
           ("tangential_force_rms_N", "tangential RMS [N]"))


def table(rows):
    """A Markdown table of {label: figures}."""
    def cell(value):
        if isinstance(value, float):
            return f"{value:.3g}"
        return "—" if value is None else str(value)

    lines = ["| tilt | " + " | ".join(title for _, title in COLUMNS) + " |",
             "|---" * (len(COLUMNS) + 1) + "|"]
    for label, figures in rows.items():
        lines.append(f"| {label} | " + " | ".join(
            cell(figures.get(key)) for key, _ in COLUMNS) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tilt-deg", type=float, nargs="+",
                        default=[0.0, 10.0, 20.0],
                        help="surface tilts about W's x axis [deg]")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="simulated seconds per tilt")
    parser.add_argument("--out", default=None,
                        help="write each run's metrics and log to OUT/tiltT")
    parser.add_argument("--from-run", nargs="+", default=None, metavar="DIR",
                        help="measure existing `drake-osc run` directories "
                        "instead of simulating")
    args = parser.parse_args(argv)
    if args.from_run:
        rows = {}
        for run_dir in args.from_run:
            figures = figures_of_run_dir(run_dir)
            rows[f"{figures['tilt_deg']:g}° ({run_dir})"] = figures
    else:
        rows = {f"{tilt:g}°": figures for tilt, figures in run(
            tilts_deg=args.tilt_deg, duration=args.duration,
            out_dir=args.out).items()}
    print(table(rows))


if __name__ == "__main__":
    main()
