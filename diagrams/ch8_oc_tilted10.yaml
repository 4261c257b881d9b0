# Ch. 8 parallel force/motion control (ch8_oc_damping) on a surface tilted by
# 10 degrees about W's x axis, with the task in the surface's frame.
# Thesis: the task of Sec. 8.4 ((8.42)-(8.45), f_d = -10 N, sigma_F = diag(1,
# 1, 0.1), sigma_M = I, the 50 mm 0.2 Hz circle) as ch8_oc_damping; the
# thesis' table was flat, so the tilt and what follows are drake_osc choices:
# - task_frame: P = the surface's frame (R_WP = Rx(10 deg), the surface's
#   roll_deg): the circle lies in the surface plane, the reference turns the
#   tool by 10 deg over 0.4 s so its z axis (the force-controlled axis of
#   sigma_F, in the tool frame) is the surface's inward normal, and
#   desired_force_P = [0, 0, -10] N is read in P: 10 N along the normal, the
#   approach along it too (drake_osc/math/trajectories.py, TaskFrame).
# - no damping control on impact (damping_enabled: false): the sampled
#   damping loop is unstable in contact (`drake-osc stability
#   ch8_oc_tilted10`: spectral radius 1.0085 per tick in damping), and on
#   this surface its rebound leaves the tool off the surface: 49-57 % in
#   contact with damping, 98 % without (from 1 s after the impact of
#   `drake-osc run ch8_oc_tilted10 --duration 8`, and with
#   `--set controller.damping_enabled=true`).
# - tool_weight_compensation: the F/T reading used by the switch and the
#   force law has the tool's weight change since the tare pose removed, with
#   the control plant's nominal tool (0.50 kg; no payload here)
#   (drake_osc/math/tool_weight.py).
# The surface is centred under the start pose's tool tip (5 mm below it along
# W's z, 4.92 mm along the normal), as in ch8_oc_damping.
# tests/test_tilted_surface.py runs it and checks the force along the normal.
# Plant step 0.0625 ms (station.builder.CONTACT_PLANT_TIME_STEP_S), as
# ch8_oc_damping (its comment: the coarsest step its halving converges at).
description: >-
  Ch. 8 parallel force/motion control on a surface tilted by 10 deg, task frame aligned with the surface, tool weight compensated, no damping control.
duration_s: 10.0
station:
  plant_time_step_s: 6.25e-05
  friction:
    preset: thesis
  force_sensor:
    # The JR3's compliance along the tool axis: k of the order of JR3/ATI
    # catalogue values for sensors of this size (1e7-5e7 N/m, recalled; not
    # checked against a data sheet here), 2 % structural damping
    # (c = 2 zeta sqrt(k m), m = 0.5 kg tool); needs h < 2 sqrt(m/k) = 0.32 ms.
    axial_stiffness_N_per_m: 2.0e7
    axial_damping_N_s_per_m: 126.0
  surface:
    enabled: true
    # Tool-tip height at DEFAULT_INITIAL_Q (0.5074757323 m) minus 5 mm.
    height_m: 0.5024757323
    center_xy_m: [0.596, -0.150]
    roll_deg: 10.0
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.2
  axes: xy
task_frame:
  rpy_deg: [10.0, 0.0, 0.0]
  turn_s: 0.4
metrics:
  error_window_s: [7.5, -1.0]
controller: !ForceMotionController
  velocity_source: observer
  k_nd: [120, 120, 120, 35, 35, 35]
  k: [108, 108, 108, 32, 32, 32]
  k_s: [97, 97, 97, 30, 30, 30]
  k_i: [2000, 2000, 2000, 3000, 3000, 3000]
  integrator: euler
  desired_force_P: {times_s: [0.0], values_N: [[0.0, 0.0, -10.0]]}
  sigma_F: [1.0, 1.0, 0.1]
  sigma_M: [1.0, 1.0, 1.0]
  damping_enabled: false
  tool_weight_compensation:
    payload_mass_kg: 0.0
