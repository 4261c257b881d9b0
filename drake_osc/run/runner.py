"""Runs a scenario: simulate with progress, detect divergence, write the results.

`run(scenario, name=..., out_dir=...)` simulates the closed loop, then writes
`out_dir/metrics.json` (status, timing, tracking errors, velocity-estimate and
friction figures) and `out_dir/log.npz` (every logged signal `NAME` with its
sample times `NAME.t`, and the task reference the run followed,
recorded_reference). A run that diverges is a result: status "unstable", its
log kept up to the divergence.

Divergence: a non-finite state, a joint speed above MAX_JOINT_SPEED, a tool more
than MAX_POSITION_ERROR from its desired position, or a controller that raises
(e.g. at a singular configuration), each checked every CHECK_PERIOD of sim time.
"""

import contextlib
import json
import os
import time
import zipfile

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_osc.run import metrics as M
from drake_osc.common.files import write_atomically, write_json_atomically
from drake_osc.run.scenario import ScenarioError, build_closed_loop
from drake_osc.math.trajectories import RecordedTrajectory, reference_logs

MAX_JOINT_SPEED = 20.0  # rad/s; the PUMA's joints top out around 4 rad/s.
MAX_POSITION_ERROR = 0.2  # m
CHECK_PERIOD = 0.05  # s


class RunResult:
    def __init__(self, metrics, logs, loop):
        self.metrics = metrics
        self.logs = logs
        self.loop = loop


def _divergence(loop, context):
    station = loop.parts.station
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    x = plant.GetPositionsAndVelocities(plant_context)
    if not np.all(np.isfinite(x)):
        return "non-finite state"
    v = x[plant.num_positions():]
    if np.max(np.abs(v)) > MAX_JOINT_SPEED:
        return (f"joint speed {np.max(np.abs(v)):.1f} rad/s exceeds "
                f"{MAX_JOINT_SPEED} rad/s")
    p = station.handles.tool_tip_frame.CalcPoseInWorld(plant_context).translation()
    p_d = loop.parts.trajectory.pose_and_derivatives(context.get_time())[0]
    error = np.linalg.norm(p - p_d)
    if error > MAX_POSITION_ERROR:
        return f"tool {error:.3f} m from its desired position"
    return None


def recorded_reference(loop, times):
    """The loop's task reference at `times` (math.trajectories.reference_logs),
    and the desired force f_d in W ("reference.f_d_W", 3 x N [N]) of a
    controller that has one: what log.npz keeps, so that figures read the
    task instead of building the loop again."""
    logs = reference_logs(loop.parts.trajectory, times)
    scenario = loop.parts.scenario
    desired_force_W = getattr(scenario.controller, "desired_force_W", None)
    if desired_force_W is not None:
        logs[M.DESIRED_FORCE_LOG] = (times, desired_force_W(
            times, scenario.task_frame.rotation_or_none()))
    return logs


def _collect_logs(loop, context):
    logs = {}
    for name, logger in loop.loggers.items():
        log = logger.FindLog(context)
        logs[name] = (np.array(log.sample_times()), np.array(log.data()))
    return logs


# A stop requested by a signal handler (or a caller): the simulation stops at
# the end of the current CHECK_PERIOD chunk and the run is written with status
# "interrupted".
_STOP = {"reason": None}


def request_stop(reason):
    """Asks the running simulation to stop at the end of its current
    CHECK_PERIOD chunk (e.g. from a SIGINT/SIGTERM handler); `reason` goes
    into the run's message."""
    _STOP["reason"] = reason


# Other places a stop request may come from (stop_source): callables
# returning a reason or None, asked between the chunks too.
_STOP_SOURCES = []


def stop_requested():
    """The reason of a pending stop request (request_stop, or a
    stop_source), or None."""
    if _STOP["reason"] is None:
        for source in _STOP_SOURCES:
            reason = source()
            if reason is not None:
                _STOP["reason"] = reason
                break
    return _STOP["reason"]


def clear_stop():
    _STOP["reason"] = None


@contextlib.contextmanager
def stop_source(source):
    """While active, `source()` (a reason, or None) is asked for a stop
    request whenever stop_requested is: e.g. an engine's stop event on a
    worker, which no signal reaches. Keep it cheap (it runs between the
    CHECK_PERIOD chunks)."""
    _STOP_SOURCES.append(source)
    try:
        yield source
    finally:
        _STOP_SOURCES.remove(source)


def _failure(loop, context, error):
    """(status, message) of an exception raised while simulating: "unstable"
    only when the divergence monitor (_divergence) finds the state it left
    diverged (a solver that gave up on a diverging robot), else "error":
    an exception is not evidence of instability, whatever its type (a bug
    would otherwise confirm the claims that expect a divergence). Either way
    the run is a result with its log."""
    text = f"{type(error).__name__}: {' '.join(str(error).split())}"
    try:
        reason = _divergence(loop, context)
    except Exception:  # noqa: BLE001 (no state to judge: not a divergence)
        reason = None
    if reason is None:
        return "error", text
    return "unstable", f"{reason}, then {text}"


def simulate(loop, duration, *, progress=None, realtime_rate=0.0):
    """Advances the closed loop to `duration`; returns (status, message, t_end,
    wall_time, context). realtime_rate > 0 paces the simulation at that
    multiple of real time (Simulator.set_target_realtime_rate; 0: as fast as
    it goes).

    status "ok"; "unstable" (the divergence monitor's verdict, also on the
    state an exception left, _failure); "error" (any other exception raised
    while initializing or stepping); "interrupted" (request_stop). The context keeps the state and
    the logs reached."""
    simulator = Simulator(loop.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    # A stop request is seen between the CHECK_PERIOD chunks below (no
    # simulator monitor: that would be a Python call at every plant step).
    status, message = "ok", ""
    wall_start = time.perf_counter()
    try:
        simulator.Initialize()
    except Exception as e:  # noqa: BLE001 (every failure is a result)
        status, message = _failure(loop, context, e)
        return status, f"at initialization: {message}", context.get_time(), \
            time.perf_counter() - wall_start, context
    t = 0.0
    while t < duration - 1e-12:
        t = min(t + CHECK_PERIOD, duration)
        try:
            simulator.AdvanceTo(t)
        except Exception as e:  # noqa: BLE001
            status, message = _failure(loop, context, e)
            message = f"at t = {context.get_time():.3f} s: {message}"
            break
        if stop_requested() is not None:
            status = "interrupted"
            message = (f"{_STOP['reason']} at t = {context.get_time():.3f} s "
                       "(log and metrics up to there)")
            break
        reason = _divergence(loop, context)
        if reason is not None:
            status, message = "unstable", f"at t = {t:.3f} s: {reason}"
            break
        if progress is not None:
            progress(t, duration)
    return status, message, context.get_time(), time.perf_counter() - wall_start, \
        context


THETA_HAT_SMOOTHNESS_MEASURE = (
    "excess total variation per second: (sum_k |theta_hat(t_k+1) - theta_hat(t_k)|"
    " - |theta_hat(t1) - theta_hat(t0)|) / (t1 - t0) per parameter over the "
    "window, from the log (sampled at log_period_s); 0 for a monotone "
    "theta_hat(t) whatever its rate; lower is smoother")


def theta_hat_variation(times, theta, mask):
    """(total variation per second, excess total variation per second) of each
    row of theta (n x N) over times[mask]; None, None for < 2 samples.

    excess = total variation - |net change|: the back-and-forth motion of the
    estimate (THETA_HAT_SMOOTHNESS_MEASURE)."""
    t, values = times[mask], theta[:, mask]
    if t.size < 2 or t[-1] <= t[0]:
        return None, None
    span = t[-1] - t[0]
    total = np.sum(np.abs(np.diff(values, axis=1)), axis=1)
    net = np.abs(values[:, -1] - values[:, 0])
    return total / span, (total - net) / span


def _theta_blocks(theta):
    """theta = [tau_vis; tau_cou; tau_sti] (5.14) as the keys of
    friction_theta_true."""
    theta = np.asarray(theta, dtype=float)
    n = theta.size // 3
    return {"viscous_Nms_per_rad": theta[:n].tolist(),
            "coulomb_Nm": theta[n:2 * n].tolist(),
            "static_Nm": theta[2 * n:].tolist()}


def friction_estimate_figures(loop, logs, window, sim_time):
    """The friction adapter's figures, for loops that name their logged
    estimates ("friction_parameter_estimate", "friction_torque_estimate"):

    friction_theta_hat: the final theta_hat (keys as friction_theta_true);
    friction_estimate_rms_error_Nm: per joint RMS of tau_f_hat - tau_f (the
      truth plant's friction torque) over the error window;
    theta_hat_smoothness: THETA_HAT_SMOOTHNESS_MEASURE over the error window
      (and the plain total variation per second), per parameter.
    """
    systems = loop.systems
    t_theta, theta = logs[systems["friction_parameter_estimate"]]
    figures = {}
    if t_theta.size == 0:
        return figures
    theta_hat = _theta_blocks(theta[:, -1])
    friction = getattr(loop.parts.scenario.controller, "friction", None)
    if friction is not None:  # the adapter's configuration
        theta_hat["decay_s2_per_rad2"] = friction.decay
    theta_hat["time_s"] = float(t_theta[-1])
    figures["friction_theta_hat"] = theta_hat
    t_est, tau_hat = logs[systems["friction_torque_estimate"]]
    t_true, tau_true = logs["cheat.friction_torque"]
    k = min(t_est.size, t_true.size)
    if k and np.allclose(t_est[:k], t_true[:k]):  # same log period
        mask = M.window_mask(t_est[:k], window, sim_time)
        if np.any(mask):
            figures["friction_estimate_rms_error_Nm"] = M.rms(
                tau_hat[:, :k] - tau_true[:, :k], mask)
    mask = M.window_mask(t_theta, window, sim_time)
    total, excess = theta_hat_variation(t_theta, theta, mask)
    if total is not None:
        figures["theta_hat_smoothness"] = {
            "measure": THETA_HAT_SMOOTHNESS_MEASURE,
            "window_s": [float(t_theta[mask][0]), float(t_theta[mask][-1])],
            "excess_variation_per_s": _theta_blocks(excess),
            "total_variation_per_s": _theta_blocks(total),
        }
    return figures


def compute_metrics(loop, logs, *, name, sim_time, wall_time, status, message):
    scenario = loop.parts.scenario
    parts = loop.parts
    result = {
        "scenario": name,
        "description": scenario.description,
        "status": status,
        "message": message,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time,
        "realtime_factor": sim_time / wall_time if wall_time > 0 else None,
        "plant_time_step_s": scenario.station.plant_time_step_s,
        "control_period_s": scenario.station.control_period_s,
    }
    times, x = logs["cheat.state"]
    n = parts.control_plant.num_positions()
    if times.size == 0:
        return result
    window, note = M.effective_error_window(scenario.metrics.error_window_s,
                                            sim_time)
    if note is not None:
        result["error_window_note"] = note
    mask = M.window_mask(times, window, sim_time)
    result["error_window_s"] = [
        float(times[mask][0]) if np.any(mask) else None,
        float(times[mask][-1]) if np.any(mask) else None]
    reference = RecordedTrajectory(logs)  # the task at the state's times
    errors = M.tracking_errors(parts.control_plant, parts.handles.tool_tip_frame,
                               reference, times, x[:n])
    pos, ori = M.max_abs_errors(errors, mask)
    result["max_abs_position_error_mm"] = pos
    result["max_abs_orientation_error_deg"] = ori
    peak, t_peak, joints = M.condition_number_peak(parts.model, times, x[:n])
    result["max_condition_number"] = peak
    result["max_condition_number_time_s"] = t_peak
    if status == "ok" and peak > M.NEAR_SINGULAR_CONDITION_NUMBER:
        result["status"] = "near_singular"
        result["message"] = M.near_singular_message(peak, t_peak, joints)
    t_enc, q_enc = logs["q_measured"]
    errors_enc = M.tracking_errors(
        parts.control_plant, parts.handles.tool_tip_frame,
        reference if np.array_equal(t_enc, times) else parts.trajectory,
        t_enc, q_enc)
    pos, ori = M.max_abs_errors(errors_enc, M.window_mask(t_enc, window,
                                                          sim_time))
    result["max_abs_position_error_encoder_mm"] = pos
    result["max_abs_orientation_error_encoder_deg"] = ori
    if "velocity_estimate" in loop.systems:
        key = loop.systems["velocity_estimate"]
        t_v, qd_hat = logs[key]
        qd_true = x[n:, :qd_hat.shape[1]]
        mask_v = M.window_mask(t_v, window, sim_time)
        if np.any(mask_v):
            result["velocity_rms_error"] = M.rms(qd_hat - qd_true, mask_v)
    params = parts.station.friction_parameters
    result["friction_theta_true"] = {
        "viscous_Nms_per_rad": list(params.viscous),
        "coulomb_Nm": list(params.coulomb),
        "static_Nm": list(params.static),
        "decay_s2_per_rad2": params.decay,
    }
    t_f, tau_f = logs["cheat.friction_torque"]
    if np.any(mask):
        result["friction_torque_rms_Nm"] = M.rms(tau_f, mask)
    if "friction_parameter_estimate" in loop.systems:
        result.update(friction_estimate_figures(loop, logs, window, sim_time))
    t_u, u = logs["cheat.actuation_applied"]
    result["max_abs_torque_Nm"] = np.max(np.abs(u), axis=1).tolist()
    if scenario.station.surface.enabled:
        # Along the surface's outward normal n (W's z on a flat surface):
        # f_n = n · f_contact and the desired force's n component.
        t_c, f_c = M.contact_force_log(logs)
        n = M.contact_normal(scenario)
        result.update(M.contact_force_figures(
            t_c, n @ f_c, M.desired_force_along(scenario, t_c, n)))
    return result


def json_ready(value):
    """`value` with numpy scalars as Python numbers and non-finite floats as None
    (what metrics.json holds)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_outputs(out_dir, metrics, logs):
    """out_dir/metrics.json and out_dir/log.npz (every logged signal NAME and
    its sample times NAME.t), each written atomically, and the code that
    made them (common.provenance: out_dir/provenance.json)."""
    from drake_osc.common.provenance import write_provenance

    os.makedirs(out_dir, exist_ok=True)
    write_provenance(out_dir)
    arrays = {}
    for name, (times, data) in logs.items():
        arrays[name] = data
        arrays[name + ".t"] = times
    write_atomically(os.path.join(out_dir, "log.npz"),
                     lambda f: np.savez_compressed(f, **arrays), mode="wb")
    write_json_atomically(os.path.join(out_dir, "metrics.json"),
                          json_ready(metrics))


def read_outputs(out_dir):
    """(metrics, logs) of a run directory written by write_outputs; ValueError
    naming the file when one is missing or unreadable."""
    metrics_path = os.path.join(out_dir, "metrics.json")
    log_path = os.path.join(out_dir, "log.npz")
    try:
        with open(metrics_path) as f:
            metrics = json.load(f)
    except (OSError, ValueError) as e:
        raise ValueError(f"{metrics_path}: not a readable metrics file "
                         f"({type(e).__name__}: {e})") from None
    if not isinstance(metrics, dict):
        raise ValueError(f"{metrics_path}: {type(metrics).__name__}: allowed a "
                         "JSON object of metrics")
    try:
        with np.load(log_path) as npz:
            files = set(npz.files)
            logs = {name: (np.asarray(npz[name + ".t"]), np.asarray(npz[name]))
                    for name in files
                    if not name.endswith(".t") and name + ".t" in files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(f"{log_path}: not a readable log ({type(e).__name__}: "
                         f"{' '.join(str(e).split())})") from None
    return metrics, logs


class RunInterrupted(Exception):
    """A stop request ended a run (its outputs are written, status
    "interrupted"); the work that ran it stops too."""


def build(scenario, *, meshcat=None):
    """The closed loop of a validated scenario (with the live view in
    `meshcat`, if given); a component that rejects a value at build time is
    a ScenarioError (bad input, before simulating)."""
    try:
        return build_closed_loop(scenario, meshcat=meshcat)
    except ScenarioError:
        raise
    except (RuntimeError, ValueError, ArithmeticError) as e:
        raise ScenarioError(" ".join(str(e).split())) from e


def run_loop(loop, scenario, *, name, out_dir=None, progress=None,
             realtime_rate=0.0):
    """Simulates a built loop (build(scenario)), measures; writes
    metrics.json and log.npz if out_dir. A run that diverges, fails or is
    interrupted is a result (metrics["status"])."""
    status, message, sim_time, wall_time, context = simulate(
        loop, scenario.duration_s, progress=progress,
        realtime_rate=realtime_rate)
    logs = _collect_logs(loop, context)
    logs.update(recorded_reference(loop, logs["cheat.state"][0]))
    metrics = compute_metrics(loop, logs, name=name, sim_time=sim_time,
                              wall_time=wall_time, status=status, message=message)
    if out_dir is not None:
        write_outputs(out_dir, metrics, logs)
    return RunResult(metrics, logs, loop)


def run(scenario, *, name, out_dir=None, progress=None, meshcat=None,
        realtime_rate=0.0):
    """Builds, simulates, measures; writes metrics.json and log.npz if out_dir.
    meshcat: show the run live there (run.live_view); realtime_rate: see
    simulate.

    Bad input raises ScenarioError before anything is simulated; a run that
    diverges, fails or is interrupted is a result (metrics["status"])."""
    return run_loop(build(scenario, meshcat=meshcat), scenario, name=name,
                    out_dir=out_dir, progress=progress,
                    realtime_rate=realtime_rate)
