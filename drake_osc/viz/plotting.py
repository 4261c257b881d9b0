"""Thesis-style figures of a run (matplotlib, Agg backend, PNG).

    paths = plot_run(source, out_dir)

`source` is a runner.RunResult (what `runner.run` returns) or a run directory
(metrics.json + log.npz, as `drake-osc run` and the experiments write them,
plus scenario.yaml when the run saved its resolved scenario). Each figure
function takes a RunData and a file path, writes one PNG and returns the path,
or returns None when the run has no data for that figure:

  tracking_errors.png                  e_x … e_φz vs t in mm and ° (Figs. 3.2/3.3,
      4.1/4.2); needs cheat.state and the task trajectory, else it plots the
      logged controller.tracking_error (from the encoder angles).
  velocities_observed_vs_filtered.png  the observer's q̂̇ and the filtered q̇ from
      the same encoder samples (Figs. 3.5/3.6, 4.3–4.8), whole run and a zoom;
      needs observer.qdot_hat and a *.qdot_filtered.
  pseudo_velocity_errors.png           ẋ_d − x̂̇ (3.65) (Figs. 3.7/3.8); needs a
      *.xdot_hat and the task trajectory.
  velocity_estimate_errors.png         q̂̇ − q̇ against the TRUE velocity (no
      thesis figure: the hardware had no q̇); needs cheat.state and a
      *.qdot_hat / *.qdot_filtered.
  friction_coefficients.png            θ̂(t), the true θ dashed (Figs. 5.2/5.4);
      needs a *.theta_hat with 18 rows (viscous, Coulomb, static × 6 joints).
  contact_force.png                    f_z vs t and a zoom on the impact (Figs.
      8.1/8.4); needs cheat.f_contact_W with contact (and F_S for the
      sensor's estimate).

Units on the axes as in the thesis: mm and degrees for the pose errors, mm/s
and °/s for operational velocities, rad/s for joint velocities, N for forces.
The figures read the log and nothing else of the run: the desired trajectory
and force are the ones the run recorded (runner.recorded_reference: the
reference.* keys of log.npz); the loop is never built again. A log without
them (not written by runner.run) falls back to what the run logged
(controller.tracking_error), or the figure is skipped.

Long series are drawn as a min/max envelope (at most MAX_POINTS points per
line), which keeps ripple visible and the PNGs cheap; zoom panels are drawn at
full resolution.
"""

import dataclasses as dc
import functools
import json
import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

MAX_POINTS = 4000
DPI = 110
POSE_AXES = ("e_x", "e_y", "e_z", "e_φx", "e_φy", "e_φz")
VELOCITY_AXES = ("v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z")
JOINTS = tuple(f"joint {i}" for i in range(1, 7))
RIPPLE_BAND_HZ = 20.0  # as thesis.velocity_quality
FRICTION_GROUPS = (("viscous", "viscous_Nms_per_rad", "N·m·s/rad"),
                   ("Coulomb", "coulomb_Nm", "N·m"),
                   ("static", "static_Nm", "N·m"))
VELOCITY_SOURCES = (  # (log key, label) of the joint-velocity estimates
    ("observer.qdot_hat", "observer q̂̇"),
    ("bd_monitor.qdot_filtered", "backward difference + Butterworth"),
    ("backward_difference.qdot_filtered", "backward difference + Butterworth"))
XDOT_SOURCES = (("observer.xdot_hat", "observer x̂̇"),
                ("bd_monitor.xdot_hat", "filtered"),
                ("backward_difference.xdot_hat", "filtered"))


@dc.dataclass
class RunData:
    """What the figures read: a run's metrics and logs, and what is known of its
    task. logs: {name: (times [N], data [n, N])}, as runner.RunResult.logs.

    trajectory: the task (pose_and_derivatives(t)), or None when unknown;
    control_plant, tool_tip_frame, tool_body: the nominal kinematics (the
    controllers' plant; the truth plant has the same kinematics);
    scenario: the resolved scenario when known; name: a label for titles;
    published_max: the published max |e| per axis for this exact scenario
    (mm, mm, mm, °, °, °) or None; notes: why something was left out.
    """
    metrics: dict
    logs: dict
    trajectory: object = None
    control_plant: object = None
    tool_tip_frame: object = None
    tool_body: object = None
    scenario: object = None
    name: str = "run"
    published_max: list = None
    notes: list = dc.field(default_factory=list)

    def has(self, key):
        return key in self.logs and self.logs[key][0].size > 1


# ---------------------------------------------------------------------------
# Loading.
# ---------------------------------------------------------------------------

def load_logs(path):
    """{name: (times, data)} from a log.npz written by runner.write_outputs."""
    from drake_osc.run.runner import read_outputs

    return read_outputs(os.path.dirname(path) or ".")[1]


def _kinematics():
    from drake_osc.station.builder import make_control_plant

    plant, handles = make_control_plant()
    return plant, handles


# Published max |e| to draw beside a run's tracking errors: functions
# (scenario, scenario name) -> (6 values [mm ×3, ° ×3], label) or None, asked
# in order (register_published_maxima; the thesis harness adds its tables:
# drake_osc.thesis.presets.register_tracking_maxima).
PUBLISHED_MAXIMA = []


def register_published_maxima(lookup):
    """Adds `lookup` (scenario, name) -> (values, label) | None to the
    published maxima the tracking figure draws dashed (once per function)."""
    if lookup not in PUBLISHED_MAXIMA:
        PUBLISHED_MAXIMA.append(lookup)


def published_maxima(scenario, name):
    """(values, label) of the first registered lookup that knows this run."""
    for lookup in PUBLISHED_MAXIMA:
        found = lookup(scenario, name)
        if found is not None:
            return found
    return None


def from_result(result, name=None):
    """RunData of a runner.RunResult: its logs, with the recorded reference."""
    parts = result.loop.parts
    name = name or result.metrics.get("scenario", "run")
    data = RunData(dict(result.metrics), result.logs,
                   trajectory=_recorded_reference(result.logs),
                   control_plant=parts.control_plant,
                   tool_tip_frame=parts.handles.tool_tip_frame,
                   tool_body=parts.handles.tool_body, scenario=parts.scenario,
                   name=name)
    _attach_published(data)
    return data


def _attach_published(data):
    found = published_maxima(data.scenario, data.metrics.get("scenario"))
    if found is not None:
        data.published_max, label = found
        data.notes.append(f"dashed: the published max |e| ({label})")


def _recorded_reference(logs):
    """The task reference the run followed, as its log recorded it
    (runner.recorded_reference), or None in a log without it."""
    from drake_osc.math.trajectories import RecordedTrajectory

    return RecordedTrajectory(logs) if RecordedTrajectory.in_logs(logs) else None


def from_run_dir(run_dir):
    """RunData of a run directory: metrics.json, log.npz (with the reference
    the run followed) and, when there, scenario.yaml. Nothing is built or
    simulated again."""
    from drake_osc.run.scenario import ScenarioError, load_scenario

    with open(os.path.join(run_dir, "metrics.json")) as f:
        metrics = json.load(f)
    logs = load_logs(os.path.join(run_dir, "log.npz"))
    plant, handles = _kinematics()
    name = metrics.get("scenario") or os.path.basename(os.path.normpath(run_dir))
    data = RunData(metrics, logs, trajectory=_recorded_reference(logs),
                   control_plant=plant, tool_tip_frame=handles.tool_tip_frame,
                   tool_body=handles.tool_body, name=name)
    if data.trajectory is None:
        data.notes.append("the log holds no recorded reference (reference.*): "
                          "figures that need x_d use the logged controller "
                          "error or are skipped")
    scenario_file = os.path.join(run_dir, "scenario.yaml")
    if os.path.isfile(scenario_file):
        try:
            data.scenario = load_scenario(scenario_file)
            _attach_published(data)
        except ScenarioError as e:
            data.notes.append(f"scenario.yaml not read: {e}")
    return data


def run_data(source, name=None):
    """RunData of a RunResult, a RunData, or a run directory."""
    if isinstance(source, RunData):
        return source
    if isinstance(source, (str, os.PathLike)):
        data = from_run_dir(os.fspath(source))
        if name:
            data.name = name
        return data
    return from_result(source, name)


# ---------------------------------------------------------------------------
# Helpers.
# ---------------------------------------------------------------------------

def envelope(times, values, max_points=MAX_POINTS):
    """(t, y) of a long series reduced to its min/max per bin (2 points a bin),
    so that a plot of it looks like the full series, ripple included."""
    times = np.asarray(times)
    values = np.asarray(values)
    n = times.size
    if n <= max_points:
        return times, values
    bins = max_points // 2
    size = int(np.ceil(n / bins))
    pad = bins * size - n
    t = np.concatenate([times, np.full(pad, times[-1])]).reshape(bins, size)
    y = np.concatenate([values, np.full(pad, values[-1])]).reshape(bins, size)
    i_min, i_max = y.argmin(axis=1), y.argmax(axis=1)
    rows = np.arange(bins)
    first = np.minimum(i_min, i_max)
    second = np.maximum(i_min, i_max)
    t_out = np.column_stack([t[rows, first], t[rows, second]]).ravel()
    y_out = np.column_stack([y[rows, first], y[rows, second]]).ravel()
    return t_out, y_out


def _plot(ax, times, values, *args, **kwargs):
    return ax.plot(*envelope(times, values), *args, **kwargs)


def _window(data):
    window = data.metrics.get("error_window_s")
    if window and None not in window:
        return window
    return None


def _shade_window(ax, window):
    if window is not None:
        ax.axvspan(window[0], window[1], color="0.92", zorder=0)


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _layout(fig, *, top=0.9, hspace=0.2, wspace=0.25):
    """Fixed margins (tight_layout would double the cost of each PNG)."""
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=top,
                        hspace=hspace, wspace=wspace)


def _footnote(fig, data, extra=()):
    notes = list(extra) + list(data.notes)
    if notes:
        fig.text(0.01, 0.005, "; ".join(notes), fontsize=7, color="0.35",
                 va="bottom", wrap=True)


def _mask(times, window):
    if window is None:
        return np.ones(times.size, dtype=bool)
    return (times >= window[0] - 1e-9) & (times <= window[1] + 1e-9)


def _masked_rms(values, mask):
    """Per-row RMS over the masked samples (metrics.rms); NaNs when the mask
    selects none."""
    from drake_osc.run import metrics as M

    if not np.any(mask):
        return np.full(values.shape[0], np.nan)
    return np.asarray(M.rms(values, mask))


def _fmt(values, digits=2):
    return ", ".join(f"{v:.{digits}f}" for v in values)


def _desired_velocities(trajectory, times):
    return np.array([trajectory.pose_and_derivatives(t)[2] for t in times]).T


def _true_joint_velocity(data):
    times, x = data.logs["cheat.state"]
    n = x.shape[0] // 2
    return times, x[n:]


def _on_grid(times, values, grid):
    """values (n × N at times) at the samples `grid` (nearest earlier sample)."""
    if times.size == grid.size and np.allclose(times, grid):
        return values
    index = np.clip(np.searchsorted(times, grid + 1e-9) - 1, 0, times.size - 1)
    return values[:, index]


def _velocity_estimates(data):
    """[(key, label, times, qdot_estimate)] of the logged joint-velocity sources."""
    found = []
    for key, label in VELOCITY_SOURCES:
        if data.has(key):
            times, values = data.logs[key]
            found.append((key, label, times, values))
    return found


# ---------------------------------------------------------------------------
# Figures.
# ---------------------------------------------------------------------------

def tracking_errors(data):
    """(times, e [6, N] in m and rad, description) or None: the true tracking
    error when the trajectory is known, else the controller's logged one."""
    from drake_osc.run import metrics as M

    if data.trajectory is not None and data.has("cheat.state"):
        times, x = data.logs["cheat.state"]
        errors = M.tracking_errors(data.control_plant, data.tool_tip_frame,
                                   data.trajectory, times, x[:6])
        return times, errors, "true pose"
    if data.has("controller.tracking_error"):
        times, errors = data.logs["controller.tracking_error"]
        return times, errors, "as the controller measured it (encoder angles)"
    return None


def plot_tracking_errors(data, path):
    """Figs. 3.2/3.3: the six tracking errors e = x_d − x (3.52) vs time."""
    found = tracking_errors(data)
    if found is None:
        return None
    times, errors, what = found
    scaled = np.vstack([errors[:3] * 1e3, np.rad2deg(errors[3:])])
    window = _window(data)
    mask = _mask(times, window)
    maxima = np.abs(scaled[:, mask]).max(axis=1) if np.any(mask) else \
        np.full(6, np.nan)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    for i in range(6):
        ax = axes[i % 3, i // 3]
        _shade_window(ax, window)
        _plot(ax, times, scaled[i], color="C0", lw=0.8)
        unit = "mm" if i < 3 else "°"
        ax.set_ylabel(f"{POSE_AXES[i]} [{unit}]")
        label = f"max |e| = {maxima[i]:.3f} {unit}"
        if data.published_max is not None:
            bound = data.published_max[i]
            ax.axhline(bound, color="C3", ls="--", lw=0.8)
            ax.axhline(-bound, color="C3", ls="--", lw=0.8)
            label += f" (published {bound:.2f})"
        ax.set_title(label, fontsize=8, loc="right")
        ax.grid(True, lw=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    window_text = (f" over t ∈ [{window[0]:.1f}, {window[1]:.1f}] s (shaded)"
                   if window is not None else "")
    fig.suptitle(f"{data.name}: tracking errors e = x_d − x ({what})\n"
                 f"max |e|{window_text} = {_fmt(maxima[:3], 2)} mm, "
                 f"{_fmt(maxima[3:], 3)}°", fontsize=10)
    _footnote(fig, data)
    _layout(fig)
    return _save(fig, path)


def _zoom_window(times, speed, width=0.5):
    """A `width`-s window late in the run around the largest speed."""
    late = times >= times[-1] - max(4 * width, 0.25 * (times[-1] - times[0]))
    if not np.any(late):
        late = np.ones(times.size, dtype=bool)
    k = np.flatnonzero(late)[np.argmax(speed[late])]
    t0 = max(times[0], min(times[k] - width / 2, times[-1] - width))
    return t0, min(t0 + width, times[-1])


def plot_observed_vs_filtered(data, path):
    """Figs. 3.5/3.6, 4.3–4.8: the observer's joint velocities and the
    backward-difference + Butterworth ones from the same encoder samples."""
    estimates = _velocity_estimates(data)
    observer = [e for e in estimates if e[0] == "observer.qdot_hat"]
    filtered = [e for e in estimates if e[0].endswith("qdot_filtered")]
    if not observer or not filtered:
        return None
    (_, _, t_o, q_o), (_, _, t_f, q_f) = observer[0], filtered[0]
    truth = None
    ripple_text = ""
    if data.has("cheat.state"):
        from drake_osc.math import signals as analysis

        t_x, qd_true = _true_joint_velocity(data)
        truth = (t_x, qd_true)
        window = _window(data) or (t_x[0], t_x[-1])
        mask = _mask(t_o, window)
        if np.sum(mask) > 50:
            dt = t_o[1] - t_o[0]
            true_o = _on_grid(t_x, qd_true, t_o)[:, mask]
            r_o = analysis.high_frequency_rms(q_o[:, mask] - true_o, dt,
                                              RIPPLE_BAND_HZ)
            r_f = analysis.high_frequency_rms(
                _on_grid(t_f, q_f, t_o)[:, mask] - true_o, dt, RIPPLE_BAND_HZ)
            ripple_text = (f"; ripple > {RIPPLE_BAND_HZ:g} Hz (RMS, max over joints) "
                           f"observer {1e3 * r_o.max():.1f}, filtered "
                           f"{1e3 * r_f.max():.1f} mrad/s")
    z0, z1 = _zoom_window(t_o, np.abs(q_o).max(axis=0))
    fig, axes = plt.subplots(6, 2, figsize=(12, 11), sharex="col",
                             gridspec_kw={"width_ratios": (2, 1)})
    for j in range(6):
        for column, ax in enumerate(axes[j]):
            zoom = column == 1
            sel_o = (t_o >= z0) & (t_o <= z1) if zoom else slice(None)
            sel_f = (t_f >= z0) & (t_f <= z1) if zoom else slice(None)
            # Zoom: every sample; whole run: the min/max envelope.
            draw = ax.plot if zoom else functools.partial(_plot, ax)
            draw(t_f[sel_f], q_f[j, sel_f], color="C1", lw=0.7,
                 label="backward difference + Butterworth")
            draw(t_o[sel_o], q_o[j, sel_o], color="C0", lw=0.7, label="observer")
            if truth is not None and zoom:
                sel = (truth[0] >= z0) & (truth[0] <= z1)
                ax.plot(truth[0][sel], truth[1][j, sel], color="k", lw=0.6,
                        ls="--", label="true (simulation)")
            ax.grid(True, lw=0.3)
        axes[j, 0].set_ylabel(f"q̇{j + 1} [rad/s]")
        if j == 0:
            axes[j, 0].axvspan(z0, z1, color="C2", alpha=0.15)
    axes[0, 0].set_title("whole run (zoom window shaded)", fontsize=9)
    axes[0, 1].set_title(f"zoom {z0:.2f}–{z1:.2f} s, every sample", fontsize=9)
    axes[0, 1].legend(fontsize=7, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{data.name}: joint velocities, observer vs filtered "
                 f"backward difference\n{ripple_text.lstrip('; ')}", fontsize=10)
    _footnote(fig, data)
    _layout(fig, top=0.93, hspace=0.25)
    return _save(fig, path)


def plot_pseudo_velocity_errors(data, path):
    """Figs. 3.7/3.8: the pseudo-velocity errors ė = ẋ_d − x̂̇ (3.65) of each
    logged operational velocity estimate."""
    if data.trajectory is None:
        return None
    sources = [(key, label) for key, label in XDOT_SOURCES if data.has(key)]
    if not sources:
        return None
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    summary = []
    for n, (key, label) in enumerate(sources):
        times, xdot_hat = data.logs[key]
        error = _desired_velocities(data.trajectory, times) - xdot_hat
        scaled = np.vstack([error[:3] * 1e3, np.rad2deg(error[3:])])
        window = _window(data)
        mask = _mask(times, window)
        rms = _masked_rms(scaled, mask)
        summary.append(f"{label} RMS {_fmt(rms[:3], 1)} mm/s")
        for i in range(6):
            ax = axes[i % 3, i // 3]
            if n == 0:
                _shade_window(ax, window)
            _plot(ax, times, scaled[i], color=f"C{n}", lw=0.7,
                  label=label, alpha=0.9 if n == 0 else 0.7)
    for i in range(6):
        ax = axes[i % 3, i // 3]
        ax.set_ylabel(f"ė: {VELOCITY_AXES[i]} [{'mm/s' if i < 3 else '°/s'}]")
        ax.grid(True, lw=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{data.name}: pseudo-velocity errors ẋ_d − x̂̇ (3.65)\n"
                 + "; ".join(summary) + " (shaded window)", fontsize=10)
    _footnote(fig, data)
    _layout(fig)
    return _save(fig, path)


def plot_velocity_estimate_errors(data, path):
    """q̂̇ − q̇ against the simulation's TRUE joint velocity, per joint: the
    figure the thesis could not draw (the hardware had no q̇)."""
    estimates = _velocity_estimates(data)
    if not estimates or not data.has("cheat.state"):
        return None
    t_x, qd_true = _true_joint_velocity(data)
    window = _window(data)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    summary = []
    per_joint = [[] for _ in range(6)]
    seen = set()
    for n, (key, label, times, values) in enumerate(estimates):
        if label in seen:
            label = key
        seen.add(label)
        error = values - _on_grid(t_x, qd_true, times)[:values.shape[0]]
        mask = _mask(times, window)
        rms = _masked_rms(error, mask)
        summary.append(f"{label}: RMS ≤ {1e3 * np.nanmax(rms):.1f} mrad/s")
        for j in range(6):
            ax = axes[j % 3, j // 3]
            if n == 0:
                _shade_window(ax, window)
            _plot(ax, times, error[j], color=f"C{n}", lw=0.7, alpha=0.85,
                  label=label)
            per_joint[j].append(f"{1e3 * rms[j]:.1f}")
    for j in range(6):
        ax = axes[j % 3, j // 3]
        ax.set_ylabel(f"q̂̇{j + 1} − q̇{j + 1} [rad/s]")
        ax.set_title("RMS " + " / ".join(per_joint[j]) + " mrad/s", fontsize=8,
                     loc="right")
        ax.grid(True, lw=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper left")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{data.name}: velocity estimate error against the TRUE joint "
                 "velocity (simulation only)\n" + "; ".join(summary), fontsize=10)
    _footnote(fig, data, ["RMS over the shaded window"] if window else [])
    _layout(fig)
    return _save(fig, path)


def _theta_keys(data):
    return [key for key in sorted(data.logs) if key.endswith(".theta_hat")
            and data.logs[key][1].shape[0] == 18 and data.has(key)]


def plot_friction_coefficients(data, path):
    """Figs. 5.2/5.4: identified friction coefficients θ̂(t) = [viscous;
    Coulomb; static] per joint, with the truth plant's values dashed."""
    keys = _theta_keys(data)
    if not keys:
        return None
    key = keys[0]
    times, theta = data.logs[key]
    true = data.metrics.get("friction_theta_true") or {}
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    final = []
    for g, (group, true_key, unit) in enumerate(FRICTION_GROUPS):
        ax = axes[g]
        values = true.get(true_key)
        for j in range(6):
            color = f"C{j}"
            _plot(ax, times, theta[6 * g + j], color=color, lw=1.0,
                  label=f"joint {j + 1}")
            if values is not None:
                ax.axhline(values[j], color=color, ls="--", lw=0.8)
        ax.set_ylabel(f"{group} [{unit}]")
        ax.grid(True, lw=0.3)
        if values is not None:
            error = np.abs(theta[6 * g:6 * g + 6, -1] - np.asarray(values))
            final.append(f"{group} max |θ̂ − θ| = {error.max():.2f} {unit}")
    axes[0].legend(fontsize=7, ncol=6, loc="upper left")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{data.name}: identified joint friction coefficients θ̂ "
                 f"({key}), dashed: the truth plant's θ" +
                 (f"\nat the end: {'; '.join(final)}" if final else ""),
                 fontsize=10)
    _footnote(fig, data, [f"{len(keys)} adapters logged; plotted {key}"]
              if len(keys) > 1 else [])
    _layout(fig)
    return _save(fig, path)


def _contact_axis(data):
    """(n, its name): the scenario's surface normal in W (metrics.
    contact_normal: the axis of the run's contact figures), or W's z when
    the run's scenario is unknown."""
    if data.scenario is None:
        return np.array([0.0, 0.0, 1.0]), "z in W"
    from drake_osc.run.metrics import contact_normal

    n = contact_normal(data.scenario)
    name = ("z in W" if np.allclose(n, [0.0, 0.0, 1.0])
            else "along the surface normal n = [" + ", ".join(
                f"{v:.3f}" for v in n) + "]")
    return n, name


def _desired_force_along(data, times, n):
    """n · f_d(t) at `times`, from the run's recorded desired force
    (metrics.DESIRED_FORCE_LOG: its profile or constant in W), or None
    without one."""
    from drake_osc.run.metrics import DESIRED_FORCE_LOG

    if not data.has(DESIRED_FORCE_LOG):
        return None
    t_d, f_d = data.logs[DESIRED_FORCE_LOG]
    return np.asarray(n, dtype=float) @ _on_grid(t_d, f_d, times)


def _sensor_force_W(data, times):
    """−R_WS f_S (sensors.py: f_contact = −f_sensor in W) at `times`, or None."""
    if not data.has("F_S") or not data.has("cheat.state") or \
            data.control_plant is None:
        return None
    t_s, F_S = data.logs["F_S"]
    t_x, x = data.logs["cheat.state"]
    q = _on_grid(t_x, x[:6], times)
    F = _on_grid(t_s, F_S[:3], times)
    plant = data.control_plant
    context = plant.CreateDefaultContext()
    frame = data.tool_body.body_frame()
    out = np.empty((3, times.size))
    for k in range(times.size):
        plant.SetPositions(context, q[:, k])
        out[:, k] = -frame.CalcPoseInWorld(context).rotation().matrix() @ F[:, k]
    return out


def contact_force_series(data):
    """(t_impact, the axis' name, [(label, times, values, color, width)]) of
    the contact-force figure: the true contact force along the surface
    normal n, the sensor's estimate of it and the desired n·f_d(t), each
    that the run has; None without contact."""
    if not data.has("cheat.f_contact_W"):
        return None
    from drake_osc.run.metrics import in_contact as touching

    times, f = data.logs["cheat.f_contact_W"]
    n, axis_name = _contact_axis(data)
    f_n = n @ f[:3]
    in_contact = np.flatnonzero(touching(f_n))
    if in_contact.size == 0:
        return None
    t_impact = float(data.metrics.get("impact_time_s") or times[in_contact[0]])
    sensor = _sensor_force_W(data, times)
    desired = _desired_force_along(data, times, n)
    series = [("true contact force n·f (cheat.f_contact_W)", times, f_n, "C0",
               1.0)]
    if sensor is not None:
        series.append(("F/T sensor, −n·(R_WS f_S)", times, n @ sensor, "C1",
                       0.7))
    if desired is not None:
        series.append(("desired n·f_d", times, desired, "k", 0.8))
    return t_impact, axis_name, series


def plot_contact_force(data, path, *, zoom_before_s=0.02, zoom_after_s=0.15):
    """Figs. 8.1/8.4: the contact force along the surface normal n (W's z on
    a flat surface) vs time (upper panel) and immediately after the impact
    (lower panel, as the thesis' lower graphs): contact_force_series."""
    found = contact_force_series(data)
    if found is None:
        return None
    t_impact, axis_name, series = found
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(10, 7.5),
                                   gridspec_kw={"height_ratios": (3, 2)})
    t0, t1 = t_impact - zoom_before_s, t_impact + zoom_after_s
    for label, t, y, color, lw in series:
        style = dict(color=color, lw=lw, ls="--" if color == "k" else "-")
        _plot(ax, t, y, label=label, **style)
        sel = (t >= t0) & (t <= t1)
        zoom.plot(t[sel], y[sel], marker="." if color != "k" else None, ms=2,
                  **style)
    for axis in (ax, zoom):
        axis.axvline(t_impact, color="C3", lw=0.6, ls=":")
        axis.set_xlabel("time [s]")
        axis.set_ylabel(f"force on the surface, {axis_name} [N]")
        axis.grid(True, lw=0.3)
    ax.axvspan(t0, t1, color="C3", alpha=0.12)
    ax.legend(fontsize=8, loc="best")
    zoom.set_title(f"after the impact at t = {t_impact:.3f} s (every sample)",
                   fontsize=9)
    m = data.metrics
    figures = []
    if m.get("force_impact_peak_N") is not None:
        figures.append(f"impact peak {m['force_impact_peak_N']:.1f} N")
    if m.get("settle_time_s") is not None:
        figures.append(f"settles in {1e3 * m['settle_time_s']:.0f} ms")
    elif m.get("contact"):
        figures.append("does not settle within ±1 N of f_d")
    if m.get("force_mean_N") is not None:
        figures.append(f"then mean {m['force_mean_N']:.2f} N "
                       f"[{m.get('force_min_N', np.nan):.2f}, "
                       f"{m.get('force_max_N', np.nan):.2f}]")
    fig.suptitle(f"{data.name}: contact force on the surface"
                 + (f"\n{', '.join(figures)}" if figures else ""), fontsize=10)
    _footnote(fig, data, ["the force the tool exerts on the surface: "
                          + "pressing gives n·f < 0"])
    _layout(fig, top=0.9, hspace=0.35)
    return _save(fig, path)


FIGURES = (
    ("tracking_errors.png", plot_tracking_errors),
    ("velocities_observed_vs_filtered.png", plot_observed_vs_filtered),
    ("pseudo_velocity_errors.png", plot_pseudo_velocity_errors),
    ("velocity_estimate_errors.png", plot_velocity_estimate_errors),
    ("friction_coefficients.png", plot_friction_coefficients),
    ("contact_force.png", plot_contact_force),
)


def plot_run(source, out_dir, *, name=None, only=None):
    """Writes every figure that applies to `source` (a RunResult, a RunData or a
    run directory) into out_dir; returns the written paths, in FIGURES order.
    only: a subset of the FIGURES file names."""
    data = run_data(source, name)
    written = []
    for filename, function in FIGURES:
        if only is not None and filename not in only:
            continue
        path = function(data, os.path.join(out_dir, filename))
        if path is not None:
            written.append(path)
    return written
