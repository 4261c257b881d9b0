"""What a run reports: tracking errors, velocity-estimate errors, friction, force.

All functions take the logged signals (a dict name -> (times, data[n, N])) and
return plain numbers; units are in the key names (mm, deg, N, rad/s).

Tracking errors follow the thesis: e = x_d − x (3.1), position part (3.55),
orientation part (3.58). `max_abs_position_error_mm` uses the TRUE pose (from
the truth plant's joint angles); `..._encoder_...` uses the encoder angles, the
only pose the thesis' hardware could measure.
"""

import numpy as np

from drake_osc.math.opspace import orientation_error


def window_mask(times, window, duration):
    """Samples with t0 <= t <= t1 (t1 < 0: the end of the run)."""
    t0, t1 = window
    t1 = duration if t1 < 0 else t1
    return (times >= t0 - 1e-9) & (times <= t1 + 1e-9)


def effective_error_window(window, end_s):
    """(window, note): the error window a run ending at end_s [s] is judged
    over. [t0, t1] as configured, note None; when t0 >= end_s (e.g. a run
    shortened by --duration) the run's second half [end_s / 2, −1] and a
    note saying so (the program adjusts a value: it says which)."""
    window = [float(v) for v in window]
    if window[0] < end_s:
        return window, None
    return [end_s / 2, -1.0], (
        f"configured window {window} starts after the run's end; using the "
        "second half of the run")


# A run whose J(q) of the true pose reaches this 2-norm condition number is
# reported as status "near_singular" (J⁻¹ then turns a task-space error a
# hundred times larger along one direction than along another; the robots'
# start poses have 7.9 (PUMA) and 8.6 (UR5e); math.opspace refuses 1e4). J
# mixes m and rad (translation rows in m, rotation rows dimensionless), so
# the number depends on that choice of units, as the refusal's does.
NEAR_SINGULAR_CONDITION_NUMBER = 100.0
# condition_number_peak looks at the joint samples this far apart [s].
CONDITION_NUMBER_PERIOD_S = 0.01


def condition_number_peak(model, times, q_samples,
                          period_s=CONDITION_NUMBER_PERIOD_S):
    """(peak, t, joints): the largest cond(J(q)) over the joint samples
    period_s apart (and the last), its time [s] and the joints (1-based)
    of the motion J nearly loses there (opspace.singular_motion_joints);
    model an OperationalSpaceModel. (nan, nan, []) without samples."""
    from drake_osc.math.opspace import (condition_number_of,
                                        singular_motion_joints)

    stride = (max(1, round(period_s / (times[1] - times[0])))
              if times.size > 1 else 1)
    indices = sorted(set(range(0, times.size, stride)) | {times.size - 1}) \
        if times.size else []
    if not indices:
        return float("nan"), float("nan"), []
    jacobians = [model.jacobian(q_samples[:, i]) for i in indices]
    conditions = [condition_number_of(J) for J in jacobians]
    worst = int(np.argmax(conditions))
    return (float(conditions[worst]), float(times[indices[worst]]),
            [j + 1 for j in singular_motion_joints(jacobians[worst])])


def near_singular_message(peak, t, joints):
    """The status message of a run that came near a singularity."""
    return (f"cond(J) reached {peak:.3g} at t = {t:.3f} s (above "
            f"{NEAR_SINGULAR_CONDITION_NUMBER:g}): near a singularity, the "
            "motion of joints " + ", ".join(str(j) for j in joints)
            + " nearly lost")


def tracking_errors(plant, frame_E, trajectory, times, q_samples):
    """e(t) = [p_d − p; e_ori] (6 × N) for joint samples q (6 × N)."""
    context = plant.CreateDefaultContext()
    errors = np.empty((6, times.size))
    for k, t in enumerate(times):
        plant.SetPositions(context, q_samples[:, k])
        X_WE = frame_E.CalcPoseInWorld(context)
        p_d, R_d, _, _ = trajectory.pose_and_derivatives(t)
        errors[:3, k] = p_d - X_WE.translation()
        errors[3:, k] = orientation_error(X_WE.rotation().matrix(), R_d)
    return errors


def max_abs_errors(errors, mask):
    """Per-axis max |e| in mm and degrees over the masked samples."""
    if not np.any(mask):
        return None, None
    window = np.abs(errors[:, mask])
    return (window[:3].max(axis=1) * 1e3).tolist(), \
        np.rad2deg(window[3:].max(axis=1)).tolist()


def rms(values, mask, axis=1):
    """Root mean square over the masked samples, per row (inf where a
    diverged run's samples overflow their square: no warning)."""
    with np.errstate(over="ignore"):
        return np.sqrt(np.mean(values[:, mask] ** 2, axis=axis)).tolist()


IMPACT_WINDOW_S = 0.1  # the impact: the first 100 ms of contact
SETTLE_HOLD_S = 0.5  # "settled": within the band for this long
# In contact: the true normal contact force exceeds this [N]. The one
# definition of "in contact"/"out of contact" of every result (run metrics,
# experiments, plots, examples): far above the solver's residual forces in free
# flight (0) and far below the task's 10 N.
CONTACT_THRESHOLD_N = 0.5
# The contact figures are judged from this long after the impact [s] (the
# thesis' "maintained around" figures).
SETTLED_AFTER_IMPACT_S = 1.0
# The log of the true contact force at every plant step (a run with a
# surface has it): what the contact figures are computed from.
PLANT_RATE_CONTACT_LOG = "cheat.f_contact_W.plant_rate"
# The desired force f_d in W (3 x N) [N] at the log's times, of a run whose
# controller has one (runner.recorded_reference): what the figures draw.
DESIRED_FORCE_LOG = "reference.f_d_W"


# The impact switch's mode log (systems.impact's APPROACH, DAMPING,
# FORCE_MOTION at the control rate): the composed loop's ImpactDampingSwitch
# logs it, the fast path's controller (systems.fused_force_motion) its own.
SWITCH_MODE_LOGS = ("impact_switch.mode", "controller.mode")


def switch_mode_log(logs):
    """(times, 1 × N modes) of the impact switch, from whichever loop ran
    (SWITCH_MODE_LOGS), or None when the run has no switch."""
    return next((logs[key] for key in SWITCH_MODE_LOGS if key in logs), None)


def contact_force_log(logs):
    """(times, f_contact_W 6 × N) at the plant rate when logged, else the
    control-rate log cheat.f_contact_W."""
    return logs.get(PLANT_RATE_CONTACT_LOG, logs.get("cheat.f_contact_W"))


def contact_normal(scenario):
    """n: the outward normal in W of the scenario's surface (W's z on a flat
    one), along which the contact figures and plots take the force."""
    from drake_osc.station.builder import surface_normal

    return surface_normal(scenario.station.surface)


def desired_force_along(scenario, times, axis):
    """axis · f_d(t) [N] at `times`: the controller's desired force in W, its
    profile or constant read in the task frame (a controller config with a
    desired_force_W(times, R_WP) method), or zeros for a controller without
    one."""
    desired_force_W = getattr(scenario.controller, "desired_force_W", None)
    times = np.asarray(times, dtype=float)
    if desired_force_W is None:
        return np.zeros(times.size)
    return np.asarray(axis, dtype=float) @ desired_force_W(
        times, scenario.task_frame.rotation_or_none())


def in_contact(f_normal):
    """True where |f_n| > CONTACT_THRESHOLD_N (f_n: the true contact force
    along the surface normal, any sign convention)."""
    return np.abs(np.asarray(f_normal)) > CONTACT_THRESHOLD_N


def contact_force_figures(times, f_contact_z, desired_z, *, settle_band=1.0):
    """Contact force summary along z (N): impact peak, settling, mean/min/max.

    impact: the first sample in contact (in_contact); impact peak: the force
    of largest magnitude in the IMPACT_WINDOW_S after it; settle time: from
    the impact to the first time the force stays within `settle_band` of f_d
    for SETTLE_HOLD_S (None if it never does); mean/min/max/std: over the
    samples from SETTLED_AFTER_IMPACT_S after the impact (the thesis'
    "maintained around" figures), with contact_episode_figures over them.
    desired_z: f_d along the same axis, a number or one per sample.
    """
    touching = np.flatnonzero(in_contact(f_contact_z))
    if touching.size == 0:
        return {"contact": False}
    k_impact = touching[0]
    t_impact = times[k_impact]
    impact = (times >= t_impact) & (times <= t_impact + IMPACT_WINDOW_S)
    peak = f_contact_z[impact][np.argmax(np.abs(f_contact_z[impact]))]
    inside = np.abs(f_contact_z - desired_z) <= settle_band
    dt = times[1] - times[0] if times.size > 1 else 1.0
    hold = max(int(round(SETTLE_HOLD_S / dt)), 1)
    settle_time = None
    run = 0
    for k in range(k_impact, times.size):
        run = run + 1 if inside[k] else 0
        if run >= hold:
            settle_time = float(times[k - hold + 1] - t_impact)
            break
    t_from = t_impact + SETTLED_AFTER_IMPACT_S
    after_mask = times >= t_from - 1e-9
    after = f_contact_z[after_mask]
    figures = {"contact": True, "impact_time_s": float(t_impact),
               "force_impact_peak_N": float(peak), "settle_time_s": settle_time,
               "fraction_within_1N_after_impact": float(np.mean(
                   inside[k_impact:]))}
    if after.size:
        error = after - np.broadcast_to(desired_z, f_contact_z.shape)[after_mask]
        figures.update(force_mean_N=float(np.mean(after)),
                       force_min_N=float(np.min(after)),
                       force_max_N=float(np.max(after)),
                       force_std_N=float(np.std(after)),
                       force_mean_error_N=float(np.mean(error)))
        figures.update(contact_episode_figures(times, f_contact_z, t_from))
    return figures


def contact_episode_figures(times, f_contact_z, t_from):
    """Contact and its losses along z (N) over the samples with t >= t_from:
    time_in_contact_s (samples in_contact, times the sample period),
    fraction_in_contact, and contact_losses (in-contact samples followed by
    an out-of-contact one: the tool leaving the surface). Empty window:
    zeros."""
    window = times >= t_from - 1e-9
    inside = in_contact(np.asarray(f_contact_z)[window])
    if inside.size == 0:
        return {"time_in_contact_s": 0.0, "fraction_in_contact": 0.0,
                "contact_losses": 0}
    dt = times[1] - times[0] if times.size > 1 else 0.0
    return {"time_in_contact_s": float(inside.sum() * dt),
            "fraction_in_contact": float(inside.mean()),
            "contact_losses": int(np.sum(inside[:-1] & ~inside[1:]))}


def contact_flights(times, f_contact_z, t_from, *, peak_window_s=0.01):
    """The flights along z (N) that start at t >= t_from: each maximal run of
    samples out of contact (in_contact) that follows one in contact, as
    {"start_s", "duration_s" (samples times the sample period),
    "reimpact_peak_N": the force of largest magnitude in the peak_window_s
    after the flight ends (None when the run ends in flight)}, in time
    order. They are contact_episode_figures' contact_losses, except that a
    flight starting on the window's first sample counts here only."""
    times = np.asarray(times, dtype=float)
    force = np.asarray(f_contact_z, dtype=float)
    inside = in_contact(force)
    dt = times[1] - times[0] if times.size > 1 else 0.0
    leaves = np.flatnonzero(inside[:-1] & ~inside[1:]) + 1
    returns = np.flatnonzero(~inside[:-1] & inside[1:]) + 1
    flights = []
    for k in leaves[times[leaves] >= t_from - 1e-9]:
        later = returns[returns > k]
        end = int(later[0]) if later.size else times.size
        peak = None
        if later.size:
            window = (times >= times[end]) & (times < times[end] + peak_window_s)
            values = force[window]
            peak = float(values[np.argmax(np.abs(values))])
        flights.append({"start_s": float(times[k]),
                        "duration_s": float((end - k) * dt),
                        "reimpact_peak_N": peak})
    return flights

