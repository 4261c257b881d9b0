"""A user's own contact task, built in a script: a straight wipe on a tilted
surface, the tool turned to the surface normal, pressing with a force that
ramps from 5 N to 15 N.

No thesis circle and no scenario file: the task-space front end
(drake_osc.run.front_end: opspace, the waypoint reference, the velocity
observer) and the ch. 8 force/motion systems wired by hand,

    front end ── opspace, X_WEd, xdot_d, xddot_d, x̂̇, x̃ ──────────────────┐
    TrajectorySource(force profile) ─────────── f_d_W ────────────────────┤
    station ── F_S ────────► ImpactDampingSwitch ── mode, blend ──────────┤
                             (f_d_W too: |f_d| for the switch's rest test)
                                        ParallelForceMotionController ◄───┘
                                          └ actuation ─► station,
                                            F_observer ─► the observer

The tool tip starts `gap_mm` above a surface tilted by `tilt_deg` about W's x
axis (so the wipe along x stays in the surface). Over the first 0.5 s the
tool turns by the tilt, so its z axis (the force-controlled axis, σ_F =
diag(1, 1, 0.1) in the tool frame) is the surface's inward normal; the
controller's approach moves it along f_d until the F/T sensor feels the
surface; force/motion control takes over through the sigmoid (8.49)–(8.51)
(no damping control: ForceMotionController's default); then it presses with
f_d = −F(t) n, F ramping from 5 N to 15 N while the tip wipes 100 mm.

It prints the contact figures along the normal (impact, settling, force
error during the ramp, out-of-contact fraction, and over the last second the
mean force error and the fraction in contact, at the plant step) and the
wipe's tracking.

Run:  python examples/tilted_wipe.py --tilt-deg 10 --duration 5

Three options separate the causes of a bouncing contact:
      --orientation-observer-gain 64              (the wrist observer mode)
      --friction-preset none --orientation-observer-gain 64   (joint friction)
      --force-range-n 10 20                       (the pressing force)
and one tries a remedy for the joint friction at the default force:
      --friction-compensation --orientation-observer-gain 64
(ch. 9's adaptation, as ch9_adaptive_desired_sign configures it with its
wrist observer gain). `--friction-study` judges it by a rule fixed before
its runs (friction_finding); at 5cadc1e, `python examples/tilted_wipe.py
--friction-study --duration 5` printed "Friction compensation
(compensated_wrist_gain_64) does not hold the 5 -> 15 N ramp: off the
surface 65.5 % of the ramp against thesis_gains's 67.0 % (less)" (the
wrist gain alone: 64.5 %; over the last second all three held). It is not
the adaptation's convergence: the diagnostic row with θ̂ fixed at the truth
arm's parameters (`--friction-study --only
true_friction_compensated_wrist_gain_64`, at 5b66046) is off the surface
60.0 % of the ramp (without joint friction: 2.3 %). Our best explanation,
not measured further: the compensation's sign is the desired velocity's,
zero in its standstill band, and along the normal the joints are nearly
still, so the stiction there, which a 5 N set-point does not overcome, is
left uncompensated.
64 /s is above the limit `drake-osc stability ch8_oc_damping` prints; the
truth arm without joint friction needs it, since at the thesis' 32 /s the
wrist observer mode is held only by that friction.
"""

import argparse
import dataclasses

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource

from drake_osc.common import validation
from drake_osc.thesis import presets as thesis
from drake_osc.run.front_end import (VelocitySourceConfig,
                                       add_task_space_front_end,
                                       connect_task_space_controller,
                                       measured_start, nominal_model)
from drake_osc.run.metrics import contact_force_figures, in_contact
from drake_osc.run.wiring import attach_observer_friction_adapter
from drake_osc.math.trajectories import (ForceProfile, Waypoints,
                                         force_profile_trajectory)
from drake_osc.station.builder import (CONTACT_PLANT_TIME_STEP_S,
                                       StationConfig, SurfaceConfig,
                                       make_station)
from drake_osc.systems.force_motion import (ParallelForceMotionController,
                                            sensor_pose_in_tool_frame)
from drake_osc.systems.impact import ImpactDampingSwitch

TIME_STEP = 1e-3  # the controllers' period [s]
TURN_END_S = 0.5  # the tool is turned to the normal by then
WIPE_START_S, WIPE_END_S = 1.5, 4.5
WIPE_LENGTH_M = 0.10
FORCE_START_N, FORCE_END_N = 5.0, 15.0
# --friction-compensation: ch. 9's adaptation as diagrams/
# ch9_adaptive_desired_sign.yaml configures it (its header gives the evidence
# for each choice): ch. 7's law, the sign at the desired velocity with a
# standstill band and a ramp.
FRICTION_COMPENSATION = thesis.adaptation_config(
    law="desired", sign_velocity="desired", sign_standstill_rad_s=0.02,
    sign_ramp_rad_s=0.05, K_ad=[500.0], decay=1.0)
CHEAT_TRUE_FRICTION = "cheat_true_friction"


def surface_normal(tilt_deg):
    """n: the tilted surface's outward normal in W (tilt about W's x)."""
    tilt = np.deg2rad(tilt_deg)
    return np.array([0.0, -np.sin(tilt), np.cos(tilt)])


def build(*, tilt_deg=10.0, gap_mm=5.0, friction_preset="thesis",
          orientation_observer_gain=None,
          force_range_N=(FORCE_START_N, FORCE_END_N),
          friction_compensation=False):
    """The closed loop; returns (diagram, loggers, task) with task the
    quantities the figures need (normal, start position, force profile).
    friction_preset: the truth arm's joint friction (station.friction.preset);
    orientation_observer_gain: the observer's k on the three orientation
    axes [1/s] (None: the thesis' (8.45)); force_range_N: the pressing
    force's ramp, (start, end) [N], each > 0; friction_compensation: the
    ch. 9 friction adaptation of ch9_adaptive_desired_sign
    (FRICTION_COMPENSATION) feeding f̂ to the observer and the controller
    (True), or CHEAT_TRUE_FRICTION: the same compensation with θ̂ fixed at
    the truth arm's friction parameters (a diagnostic only a simulation
    can run: what perfect parameters would buy)."""
    force_start, force_end = validation.real_vector(
        "force_range_N", force_range_N, 2, above=0.0, units="N")
    station_config = StationConfig(plant_time_step_s=CONTACT_PLANT_TIME_STEP_S)
    station_config.friction.preset = friction_preset
    # The JR3's axial compliance, as in the shipped contact scenarios.
    station_config.force_sensor.axial_stiffness_N_per_m = 2.0e7
    station_config.force_sensor.axial_damping_N_s_per_m = 126.0
    station_config.validate()
    # The surface is placed from where the encoders say the tool starts.
    _, start = measured_start(station_config,
                              nominal_model(station_config)[2])
    n = surface_normal(tilt_deg)
    center = start.p_WE - 1e-3 * gap_mm * n  # the tip is gap_mm above it
    station_config.surface = SurfaceConfig(
        enabled=True, roll_deg=tilt_deg, center_xy_m=center[:2].tolist(),
        height_m=float(center[2]))

    # The task: turn to the normal, hold, wipe along x; press harder and harder.
    path = Waypoints(
        times_s=[TURN_END_S, WIPE_START_S, WIPE_END_S],
        offsets_m=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [WIPE_LENGTH_M, 0.0, 0.0]],
        rpy_offsets_deg=[[tilt_deg, 0.0, 0.0]] * 3)
    force = ForceProfile(
        times_s=[WIPE_START_S, WIPE_END_S],
        values_N=[(-force_start * n).tolist(), (-force_end * n).tolist()])
    # No damping control on impact (ForceMotionController's default; its
    # docstring gives the evidence): the approach hands over to force/motion
    # control through the sigmoid.
    config = thesis.force_motion_controller(
        desired_force_P=force, integrator="euler")
    config.validate()
    k = list(thesis.CH8_OC_K)
    if orientation_observer_gain is not None:
        k[3:] = [float(orientation_observer_gain)] * 3

    builder = DiagramBuilder()
    station = make_station(station_config, builder=builder)
    front = add_task_space_front_end(
        builder, station, trajectory=path, velocity=VelocitySourceConfig(
            kind="observer", k=k, k_i=list(thesis.CH8_OC_K_I),
            integrator="euler"))
    switch = builder.AddNamedSystem("impact_switch", ImpactDampingSwitch(
        time_step=TIME_STEP, config=config.impact,
        damping_enabled=config.damping_enabled))
    controller = builder.AddNamedSystem(
        "controller", ParallelForceMotionController(
            time_step=TIME_STEP, parameters=config.law_parameters(),
            X_TS=sensor_pose_in_tool_frame(front.setup.handles)))
    connect_task_space_controller(builder, front, controller,
                                  observer_force="F_observer")
    desired_force = builder.AddNamedSystem(
        "desired_force", TrajectorySource(force_profile_trajectory(force)))
    for system in (controller, switch):  # both follow the force profile
        builder.Connect(desired_force.get_output_port(),
                        system.get_input_port_f_d_W())
        builder.Connect(front.output("F_S"), system.get_input_port_F_S())
    builder.Connect(switch.get_output_port_mode(), controller.get_input_port_mode())
    builder.Connect(switch.get_output_port_blend(),
                    controller.get_input_port_blend())
    if friction_compensation:
        compensation = FRICTION_COMPENSATION
        if friction_compensation == CHEAT_TRUE_FRICTION:
            true = station.friction_parameters
            compensation = dataclasses.replace(
                compensation, enabled=False, theta_hat_initial=[
                    *true.viscous, *true.coulomb, *true.static])
        attach_observer_friction_adapter(
            builder, front.setup, {**front.systems, "controller": controller,
                                   "logged_outputs": {}}, compensation)

    loggers = {
        "f_contact_W": LogVectorOutput(
            station.diagram.GetOutputPort("cheat.f_contact_W"), builder,
            station_config.plant_time_step_s),
        "tracking_error": LogVectorOutput(
            controller.get_output_port_tracking_error(), builder, TIME_STEP),
        "mode": LogVectorOutput(switch.get_output_port_mode(), builder,
                                TIME_STEP),
        "f_d_W": LogVectorOutput(desired_force.get_output_port(), builder,
                                 TIME_STEP),
    }
    diagram = builder.Build()
    diagram.set_name("tilted_wipe")
    return diagram, loggers, {"normal": n, "force": force}


def run(*, tilt_deg=10.0, gap_mm=5.0, duration=5.0, **options):
    """Simulates the wipe; returns its contact and tracking figures (dict).
    options: build's friction_preset, orientation_observer_gain,
    force_range_N and friction_compensation."""
    diagram, loggers, task = build(tilt_deg=tilt_deg, gap_mm=gap_mm, **options)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    times = logs["f_contact_W"].sample_times()  # at the plant step
    n = task["normal"]
    # Along the inward normal: pressing is positive, like F(t).
    pressing = -n @ logs["f_contact_W"].data()[:3]
    desired = -n @ np.array([force_profile_trajectory(task["force"]).value(t)[
        :3, 0] for t in times]).T
    figures = {key.replace("force_", "normal_force_"): value for key, value
               in contact_force_figures(times, pressing, desired).items()}
    def during_ramp(t):
        return (t >= WIPE_START_S) & (t <= min(WIPE_END_S, duration))

    ramp = during_ramp(times)
    error_times = logs["tracking_error"].sample_times()
    error = logs["tracking_error"].data()[:, during_ramp(error_times)]
    if np.any(ramp):
        figures["normal_force_rms_error_during_ramp_N"] = float(np.sqrt(
            np.mean((pressing[ramp] - desired[ramp]) ** 2)))
        figures["out_of_contact_fraction_during_ramp"] = float(np.mean(
            ~in_contact(pressing[ramp])))
        figures["wipe_max_abs_error_along_x_mm"] = float(
            1e3 * np.max(np.abs(error[0])))
        figures["orientation_max_abs_error_deg"] = float(
            np.rad2deg(np.max(np.abs(error[3:]))))
    last = times >= duration - 1.0 - 1e-9
    figures["last_second_normal_force_mean_error_N"] = float(
        np.mean(pressing[last] - desired[last]))
    figures["last_second_fraction_in_contact"] = float(
        np.mean(in_contact(pressing[last])))
    figures["final_mode"] = int(logs["mode"].data()[0, -1])
    return figures


# The friction-compensation study (--friction-study), its rule fixed before
# its runs: three start gaps as replicates (the contact is chaotic), each
# configuration at the default 5 -> 15 N profile and the thesis' friction.
STUDY_GAPS_MM = (4.9, 5.0, 5.1)
STUDY_CONFIGURATIONS = {
    "thesis_gains": {},
    "wrist_gain_64": {"orientation_observer_gain": 64.0},
    "compensated_wrist_gain_64": {"orientation_observer_gain": 64.0,
                                  "friction_compensation": True},
    # A diagnostic added after the judged rows, not judged: the same
    # compensation with the true parameters, not adapted.
    "true_friction_compensated_wrist_gain_64": {
        "orientation_observer_gain": 64.0,
        "friction_compensation": CHEAT_TRUE_FRICTION},
}
# The contact targets: in contact >= 95 %, mean force within 1.5 N.
HELD_OUT_OF_CONTACT = 0.05
HELD_MEAN_ERROR_N = 1.5
STUDY_FIGURES = ("out_of_contact_fraction_during_ramp",
                 "normal_force_rms_error_during_ramp_N",
                 "last_second_normal_force_mean_error_N",
                 "last_second_fraction_in_contact")


def friction_study(*, duration=5.0, tilt_deg=10.0, configurations=None):
    """{configuration: {figure: mean over STUDY_GAPS_MM}} of the
    configurations of STUDY_CONFIGURATIONS (or the names given)."""
    rows = {}
    for name in configurations or STUDY_CONFIGURATIONS:
        runs = [run(tilt_deg=tilt_deg, gap_mm=gap, duration=duration,
                    **STUDY_CONFIGURATIONS[name]) for gap in STUDY_GAPS_MM]
        rows[name] = {figure: float(np.mean([r[figure] for r in runs]))
                      for figure in STUDY_FIGURES}
    return rows


def holds_the_ramp(row):
    """The rule: out of contact <= 5 % of the ramp, and over the last second
    in contact >= 95 % with the mean force within 1.5 N (means over the
    gaps)."""
    return (row["out_of_contact_fraction_during_ramp"] <= HELD_OUT_OF_CONTACT
            and row["last_second_fraction_in_contact"] >= 1 - HELD_OUT_OF_CONTACT
            and abs(row["last_second_normal_force_mean_error_N"])
            <= HELD_MEAN_ERROR_N)


def friction_finding(rows, remedy="compensated_wrist_gain_64",
                     baseline="thesis_gains"):
    """The sentence the study prints: whether `remedy` holds the ramp (by
    holds_the_ramp) and whether it is off the surface less than `baseline`
    over the ramp."""
    off = {name: rows[name]["out_of_contact_fraction_during_ramp"]
           for name in (remedy, baseline)}
    verdict = "holds the 5 -> 15 N ramp" if holds_the_ramp(rows[remedy]) \
        else "does not hold the 5 -> 15 N ramp"
    change = "less" if off[remedy] < off[baseline] else "not less"
    return (f"Friction compensation ({remedy}) {verdict}: off the surface "
            f"{100 * off[remedy]:.1f} % of the ramp against {baseline}'s "
            f"{100 * off[baseline]:.1f} % ({change}), means over gaps "
            + ", ".join(f"{g:g}" for g in STUDY_GAPS_MM) + " mm.")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tilt-deg", type=float, default=10.0,
                        help="surface tilt about W's x axis [deg]")
    parser.add_argument("--gap-mm", type=float, default=5.0,
                        help="tool tip's start above the surface [mm]")
    parser.add_argument("--duration", type=float, default=5.0,
                        help="simulated seconds (the wipe ends at 4.5 s)")
    parser.add_argument("--friction-preset", default="thesis",
                        help="the truth arm's joint friction "
                             "(station.friction.preset; default thesis)")
    parser.add_argument("--orientation-observer-gain", type=float,
                        help="the observer's k on the orientation axes "
                             "[1/s] (default: the thesis' 32)")
    parser.add_argument("--friction-compensation", action="store_true",
                        help="adapt and compensate the joint friction as "
                             "ch9_adaptive_desired_sign (ch. 9)")
    parser.add_argument("--force-range-n", type=float, nargs=2,
                        default=[FORCE_START_N, FORCE_END_N],
                        metavar=("START", "END"),
                        help="the pressing force's ramp [N] (default "
                             f"{FORCE_START_N:g} {FORCE_END_N:g})")
    parser.add_argument("--friction-study", action="store_true",
                        help="run the friction-compensation study "
                             "(STUDY_CONFIGURATIONS over STUDY_GAPS_MM) and "
                             "print its rows and finding")
    parser.add_argument("--only", nargs="+", choices=list(STUDY_CONFIGURATIONS),
                        help="--friction-study: only these configurations")
    args = parser.parse_args(argv)
    if args.friction_study:
        rows = friction_study(duration=args.duration, tilt_deg=args.tilt_deg,
                              configurations=args.only)
        print("| configuration | " + " | ".join(STUDY_FIGURES) + " |")
        print("|---" * (len(STUDY_FIGURES) + 1) + "|")
        for name, row in rows.items():
            print(f"| {name} | " + " | ".join(f"{row[f]:.4g}"
                                               for f in STUDY_FIGURES) + " |")
        if {"compensated_wrist_gain_64", "thesis_gains"} <= set(rows):
            print(friction_finding(rows))
        return
    figures = run(tilt_deg=args.tilt_deg, gap_mm=args.gap_mm,
                  duration=args.duration,
                  friction_preset=args.friction_preset,
                  orientation_observer_gain=args.orientation_observer_gain,
                  force_range_N=tuple(args.force_range_n),
                  friction_compensation=args.friction_compensation)
    for key, value in figures.items():
        print(f"{key}: {value:.4g}" if isinstance(value, float)
              else f"{key}: {value}")


if __name__ == "__main__":
    main()
