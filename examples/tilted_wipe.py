"""A user's own contact task, built in a script: a straight wipe on a tilted
surface, the tool turned to the surface normal, pressing with a force that
ramps from 5 N to 15 N.

No thesis circle and no scenario file: the diagram is wired system by system
with the reference ports that any planner could drive,

    TaskReferenceSource(WaypointsTrajectory) ── X_WEd, xdot_d, xddot_d ──┐
    TrajectorySource(force profile) ─────────── f_d_W ────────────────────┤
    station ── q_measured ─► OperationalSpaceDynamics ─► VelocityObserver ┤
            ── F_S ────────► ImpactDampingSwitch ── mode, blend ──────────┤
                             (f_d_W too: |f_d| for the switch's rest test)
                                        ParallelForceMotionController ◄───┘
                                          └ actuation ─► station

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
64 /s is above the limit `drake-osc stability ch8_oc_damping` prints; the
truth arm without joint friction needs it, since at the thesis' 32 /s the
wrist observer mode is held only by that friction.
"""

import argparse

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource

from drake_osc.common import thesis, validation
from drake_osc.loops.force_motion import ForceMotionController
from drake_osc.loops.metrics import contact_force_figures, in_contact
from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.math.trajectories import (ForceProfile, Waypoints,
                                         WaypointsTrajectory,
                                         force_profile_trajectory)
from drake_osc.station.builder import (CONTACT_PLANT_TIME_STEP_S,
                                       StationConfig, SurfaceConfig,
                                       make_control_plant, make_station)
from drake_osc.station.sensors import counts_per_radian, quantize
from drake_osc.systems.force_motion import (ParallelForceMotionController,
                                            sensor_pose_in_tool_frame)
from drake_osc.systems.impact import ImpactDampingSwitch
from drake_osc.systems.opspace_dynamics import OperationalSpaceDynamics
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                connect_reference)
from drake_osc.systems.velocity_estimators import VelocityObserver

TIME_STEP = 1e-3  # the controllers' period [s]
TURN_END_S = 0.5  # the tool is turned to the normal by then
WIPE_START_S, WIPE_END_S = 1.5, 4.5
WIPE_LENGTH_M = 0.10
FORCE_START_N, FORCE_END_N = 5.0, 15.0


def surface_normal(tilt_deg):
    """n: the tilted surface's outward normal in W (tilt about W's x)."""
    tilt = np.deg2rad(tilt_deg)
    return np.array([0.0, -np.sin(tilt), np.cos(tilt)])


def build(*, tilt_deg=10.0, gap_mm=5.0, friction_preset="thesis",
          orientation_observer_gain=None,
          force_range_N=(FORCE_START_N, FORCE_END_N)):
    """The closed loop; returns (diagram, loggers, task) with task the
    quantities the figures need (normal, start position, force profile).
    friction_preset: the truth arm's joint friction (station.friction.preset);
    orientation_observer_gain: the observer's k on the three orientation
    axes [1/s] (None: the thesis' (8.45)); force_range_N: the pressing
    force's ramp, (start, end) [N], each > 0."""
    force_start, force_end = validation.real_vector(
        "force_range_N", force_range_N, 2, above=0.0, units="N")
    plant, handles = make_control_plant()
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    station_config = StationConfig(plant_time_step_s=CONTACT_PLANT_TIME_STEP_S)
    station_config.friction.preset = friction_preset
    # The JR3's axial compliance, as in the shipped contact scenarios.
    station_config.force_sensor.axial_stiffness_N_per_m = 2.0e7
    station_config.force_sensor.axial_damping_N_s_per_m = 126.0
    station_config.validate()
    # The task starts where the encoders say the tool is, as on the hardware.
    q0 = quantize(np.asarray(station_config.initial_q_rad),
                  counts_per_radian(station_config.encoders.counts_per_degree))
    start = model.evaluate(q0)
    n = surface_normal(tilt_deg)
    center = start.p_WE - 1e-3 * gap_mm * n  # the tip is gap_mm above it
    station_config.surface = SurfaceConfig(
        enabled=True, roll_deg=tilt_deg, center_xy_m=center[:2].tolist(),
        height_m=float(center[2]))

    # The task: turn to the normal, hold, wipe along x; press harder and harder.
    path = WaypointsTrajectory(Waypoints(
        times_s=[TURN_END_S, WIPE_START_S, WIPE_END_S],
        offsets_m=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [WIPE_LENGTH_M, 0.0, 0.0]],
        rpy_offsets_deg=[[tilt_deg, 0.0, 0.0]] * 3), start.p_WE, start.R_WE)
    force = ForceProfile(
        times_s=[WIPE_START_S, WIPE_END_S],
        values_N=[(-force_start * n).tolist(), (-force_end * n).tolist()])
    # No damping control on impact (ForceMotionController's default; its
    # docstring gives the evidence): the approach hands over to force/motion
    # control through the sigmoid.
    config = ForceMotionController(
        desired_force_N=(-force_start * n).tolist(), integrator="euler")
    config.validate()

    builder = DiagramBuilder()
    station = make_station(station_config)
    builder.AddNamedSystem("station", station.diagram)
    opspace = builder.AddNamedSystem("opspace", OperationalSpaceDynamics(model))
    k = list(thesis.CH8_OC_K)
    if orientation_observer_gain is not None:
        k[3:] = [float(orientation_observer_gain)] * 3
    observer = builder.AddNamedSystem("observer", VelocityObserver(
        time_step=TIME_STEP, k=k, k_i=thesis.CH8_OC_K_I, integrator="euler"))
    switch = builder.AddNamedSystem("impact_switch", ImpactDampingSwitch(
        time_step=TIME_STEP, config=config.impact,
        damping_enabled=config.damping_enabled))
    controller = builder.AddNamedSystem(
        "controller", ParallelForceMotionController(
            time_step=TIME_STEP, parameters=config.law_parameters(),
            X_TS=sensor_pose_in_tool_frame(handles)))
    reference = builder.AddNamedSystem("task_reference",
                                       TaskReferenceSource(path))
    desired_force = builder.AddNamedSystem(
        "desired_force", TrajectorySource(force_profile_trajectory(force)))

    q_measured = station.diagram.GetOutputPort("q_measured")
    F_S = station.diagram.GetOutputPort("F_S")
    builder.Connect(q_measured, opspace.get_input_port_q_measured())
    builder.Connect(q_measured, observer.get_input_port_q_measured())
    for system in (observer, controller):
        builder.Connect(opspace.get_output_port_opspace(),
                        system.get_input_port_opspace())
    connect_reference(builder, reference, controller)
    for system in (controller, switch):  # both follow the force profile
        builder.Connect(desired_force.get_output_port(),
                        system.get_input_port_f_d_W())
    builder.Connect(F_S, switch.get_input_port_F_S())
    builder.Connect(F_S, controller.get_input_port_F_S())
    builder.Connect(switch.get_output_port_mode(), controller.get_input_port_mode())
    builder.Connect(switch.get_output_port_blend(),
                    controller.get_input_port_blend())
    builder.Connect(observer.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    builder.Connect(observer.get_output_port_x_tilde(),
                    controller.get_input_port_x_tilde())
    builder.Connect(controller.get_output_port_F_observer(),
                    observer.get_input_port_F_command())
    builder.Connect(controller.get_output_port_actuation(),
                    station.diagram.GetInputPort("actuation"))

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
    options: build's friction_preset, orientation_observer_gain and
    force_range_N."""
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
    parser.add_argument("--force-range-n", type=float, nargs=2,
                        default=[FORCE_START_N, FORCE_END_N],
                        metavar=("START", "END"),
                        help="the pressing force's ramp [N] (default "
                             f"{FORCE_START_N:g} {FORCE_END_N:g})")
    args = parser.parse_args(argv)
    figures = run(tilt_deg=args.tilt_deg, gap_mm=args.gap_mm,
                  duration=args.duration,
                  friction_preset=args.friction_preset,
                  orientation_observer_gain=args.orientation_observer_gain,
                  force_range_N=tuple(args.force_range_n))
    for key, value in figures.items():
        print(f"{key}: {value:.4g}" if isinstance(value, float)
              else f"{key}: {value}")


if __name__ == "__main__":
    main()
