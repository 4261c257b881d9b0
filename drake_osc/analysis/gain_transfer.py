"""A scenario's gains carried to another robot: iso-rate motion gains and
iso-margin force-loop gains.

The thesis chose its gains on the PUMA by raising them "until the robot
started to vibrate" (Sec. 3.4, (3.62)): each sits at some fraction of a
limit. On another arm the same numbers sit at another fraction; a smaller
operational-space inertia makes the same gain faster. The rule keeps the
fractions, in two parts.

1. Motion (every stack with the law (3.8)/(4.4): k_s, k_nd). In the error
   dynamics Λ η̇_p = −(k_s + k_nd) η_p (3.32) the fastest mode of a block b
   (translation, rotation) has the rate (k_s + k_nd)/λ_b, λ_b the smallest
   eigenvalue of that 3×3 block of Λ at the start pose (the controller's
   model at the encoders' q(0)); one tick of command delay bounds that rate.
   Iso-rate:

       r_b = λ_b,robot / λ_b,ref,    (k_s + k_nd)_robot = r_b (k_s + k_nd)_ref

   with k_s (a rate: e = x_d − x decays at k_s) kept and k_nd taking the
   change; where r_b (k_s + k_nd) < k_s (k_nd would turn negative: the
   thesis' stability needs k_nd > 0) both scale by r_b. Measured cause
   (docs/RESULTS.md, UR5e): ch4_roc on the UR5e held still at q5 = −60°
   gives NaN torques within 61 ms with the thesis' gains; with the
   rotational k_nd lowered so that (k_s + k_nd)/λ equals the PUMA's it
   runs. The filtered law (6.9) multiplies its gains by Λ already and the
   observer's k and k_i are not moved by this part.

2. Force loop (ch. 8/9 stacks): g_robot = g_ref · L_robot / L_ref for each
   gain the force-loop analysis (drake_osc.analysis.force_loop) bounds, L
   its stability limit on the task linearized at each robot's start pose,
   the robot's with its part-1 gains:
     * K_pf, K_if (force_k_p, force_k_i) and K_d (damping_gain_per_s): the
       gain at which its mode's spectral radius reaches 1
       (force_loop.stability_limit);
     * k_φ, the observer's orientation gain k[3:] of (8.10): the six-axis
       wrist mode's lower limit (orientation_observer_gain_limit).
   Where a limit is missing on either robot the gain is kept, with a note.

Every other gain keeps the reference's value. SI units.
"""

import dataclasses as dc
import math

import numpy as np

from drake_osc.analysis.force_loop import (GAIN_LABELS, MARGIN_GAINS,
                                           force_loop_parameters,
                                           orientation_observer_gain_limit,
                                           stability_limit, start_state)

# Part 2's gains: ForceMotionController field -> its label.
FORCE_LOOP_GAINS = {**GAIN_LABELS, "k": "k_φ"}
BLOCKS = ("translation", "rotation")


@dc.dataclass(frozen=True)
class GainTransfer:
    """transfer_gains' result. reference, robot: the two station.robot
    values; inertia: {robot: (λ_translation, λ_rotation) [kg, kg m²]};
    motion_ratios: (r_translation, r_rotation); limits: {field: (L_ref,
    L_robot)} and factors: {field: L_robot / L_ref, 1 where kept} of part
    2; values: {controller field: its value on the robot}; notes: one
    sentence per gain kept for want of a limit or scaled with k_s."""
    reference: str
    robot: str
    inertia: dict
    motion_ratios: tuple
    limits: dict
    factors: dict
    values: dict
    notes: tuple

    def overrides(self):
        """The --set KEY=VALUE strings that give the scenario the robot's
        gains (4 significant digits)."""
        lines = []
        for field, value in self.values.items():
            text = (f"{float(value):.4g}" if np.ndim(value) == 0 else
                    "[" + ",".join(f"{v:.4g}" for v in value) + "]")
            lines.append(f"controller.{field}={text}")
        return lines


def block_inertia_floor(station):
    """(λ_t, λ_r): the smallest eigenvalue of Λ's translational and
    rotational 3×3 blocks at a StationConfig's start pose, as the
    controller's model sees it (force_loop.start_state)."""
    _, _, state = start_state(station)
    Lambda = np.array(state.Lambda)
    return tuple(float(np.linalg.eigvalsh(Lambda[i:i + 3, i:i + 3])[0])
                 for i in (0, 3))


def iso_rate_gains(k_s, k_nd, ratios):
    """(k_s, k_nd, scaled_k_s) of part 1 for the block ratios (r_t, r_r):
    per block k_s + k_nd scaled by r, k_s kept, or both scaled where k_nd
    would be negative; scaled_k_s: the blocks where k_s was scaled."""
    k_s = np.array(k_s, dtype=float)
    k_nd = np.array(k_nd, dtype=float)
    scaled = []
    for block, ratio in zip(BLOCKS, ratios):
        rows = slice(0, 3) if block == "translation" else slice(3, 6)
        total = ratio * (k_s[rows] + k_nd[rows])
        if np.all(total >= k_s[rows]):
            k_nd[rows] = total - k_s[rows]
        else:
            k_s[rows] *= ratio
            k_nd[rows] *= ratio
            scaled.append(block)
    return k_s, k_nd, scaled


def _force_loop_limits(scenario):
    """{field: L} of part 2 on one robot (None where the analysis has none)."""
    params = force_loop_parameters(scenario)
    limits = {gain: stability_limit(params, gain) for gain in MARGIN_GAINS}
    k_phi = orientation_observer_gain_limit(params)
    limits["k"] = (None if k_phi is None or not np.all(k_phi > 0)
                   else float(k_phi[0]))
    return limits


def _with_controller(scenario, station, values):
    controller = dc.replace(scenario.controller, **values)
    return dc.replace(scenario, station=station, controller=controller)


def _target_station(station, robot):
    """The StationConfig with `robot`, at that robot's own start pose (the
    scenario's, when it is the same robot), validated."""
    target = dc.replace(station, robot=robot, initial_q_rad=(
        station.initial_q_rad if robot == station.robot else None))
    target.validate()
    return target


def transfer_gains(scenario, robot):
    """The GainTransfer of a loaded Scenario's controller gains from its
    station.robot (the reference) to `robot` (a station.robot value: a
    built-in name or a description file): the module docstring's rule, on
    the same scenario with station.robot replaced, at that robot's own
    start pose (_target_station)."""
    from drake_osc.run.force_motion import ForceMotionController

    reference = scenario.station.robot
    target_station = _target_station(scenario.station, robot)
    inertia = {reference: block_inertia_floor(scenario.station),
               robot: block_inertia_floor(target_station)}
    ratios = tuple(new / old for new, old in zip(inertia[robot],
                                                 inertia[reference]))
    controller = scenario.controller
    values, notes = {}, []
    if getattr(controller, "k_s", None) is not None and \
            getattr(controller, "k_nd", None) is not None:
        k_s, k_nd, scaled = iso_rate_gains(controller.k_s, controller.k_nd,
                                           ratios)
        values.update(k_s=k_s.tolist(), k_nd=k_nd.tolist())
        notes += [f"k_s ({block}): scaled with k_nd, which would otherwise "
                  "be negative" for block in scaled]
    limits, factors = {}, {}
    if isinstance(controller, ForceMotionController):
        ref = _force_loop_limits(scenario)
        new = _force_loop_limits(_with_controller(scenario, target_station,
                                                  values))
        for field, label in FORCE_LOOP_GAINS.items():
            current = getattr(controller, field)
            if current is None:  # k with the backward difference
                continue
            limits[field] = (ref[field], new[field])
            usable = all(v is not None and math.isfinite(v)
                         for v in limits[field])
            factors[field] = new[field] / ref[field] if usable else 1.0
            if not usable:
                missing = reference if ref[field] is None or not \
                    math.isfinite(ref[field]) else robot
                notes.append(f"{label}: kept, no stability limit on {missing}")
            value = np.array(current, dtype=float)
            if field == "k":
                value[3:] *= factors[field]
            else:
                value = value * factors[field]
            values[field] = value.tolist() if np.ndim(value) else float(value)
    return GainTransfer(reference, robot, inertia, ratios, limits, factors,
                        values, tuple(notes))


def transfer_lines(transfer, name=""):
    """The `drake-osc gains` report."""
    ref, robot = transfer.reference, transfer.robot
    lines = [f"gains of {name or 'the scenario'} carried from {ref} to "
             f"{robot}:"]
    lam_ref, lam_new = transfer.inertia[ref], transfer.inertia[robot]
    if "k_nd" in transfer.values:
        lines.append("  motion, iso-rate ((k_s + k_nd)/λ per block, λ the "
                     "smallest eigenvalue of Λ's block at the start pose):")
        for i, block in enumerate(BLOCKS):
            lines.append(f"    {block}: λ {lam_ref[i]:.4g} on {ref}, "
                         f"{lam_new[i]:.4g} on {robot}: k_s + k_nd ×"
                         f"{transfer.motion_ratios[i]:.4g}")
    else:
        lines.append("  motion: no k_s, k_nd in this controller (kept)")
    if transfer.limits:
        lines.append("  force loop, iso-margin (each gain at the same "
                     "fraction of its stability limit):")
    for field, (old, new) in transfer.limits.items():
        value = transfer.values[field]
        shown = value[3] if field == "k" else (
            value[2] if np.ndim(value) else value)

        def text(limit):
            return "none" if limit is None else f"{limit:.4g}"
        lines.append(f"    {FORCE_LOOP_GAINS[field]}: limit {text(old)} on "
                     f"{ref}, {text(new)} on {robot}: ×"
                     f"{transfer.factors[field]:.4g} -> {shown:.4g}")
    lines += [f"  {note}" for note in transfer.notes]
    lines.append("  as overrides: " + (" ".join(
        f"--set {o}" for o in transfer.overrides()) or "none (the same gains)"))
    return lines


def scenario_on_robot(scenario, robot):
    """(the Scenario carried to `robot`, its GainTransfer): station.robot
    replaced, the start pose the robot's own (_target_station), an
    enabled surface placed from the robot (height_m, center_xy_m None: gap_m
    below its start tool tip) and the gains of transfer_gains. What `drake-osc
    run NAME --robot ROBOT` runs."""
    transfer = transfer_gains(scenario, robot)
    surface = scenario.station.surface
    if surface.enabled:
        surface = dc.replace(surface, height_m=None, center_xy_m=None)
    station = dc.replace(_target_station(scenario.station, robot),
                         surface=surface)
    carried = _with_controller(scenario, station, transfer.values)
    carried.validate()
    return carried, transfer
