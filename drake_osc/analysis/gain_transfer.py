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
   model at the encoders' q(0), no payload). That is the block-diagonal
   approximation of the coupled modes (the eigenvalues of Λ⁻¹ diag(k_s +
   k_nd)). Iso-rate:

       r_b = λ_b,robot / λ_b,ref,    (k_s + k_nd)_robot = r_b (k_s + k_nd)_ref

   with k_s (a rate: e = x_d − x decays at k_s) kept and k_nd taking the
   change; where r_b (k_s + k_nd) < k_s (k_nd would turn negative: the
   thesis' stability needs k_nd > 0) both scale by r_b. Measured cause
   (docs/RESULTS.md, UR5e): ch4_roc on the UR5e held still at q5 = −60°
   gives NaN torques within 61 ms with the thesis' gains; with the
   rotational k_nd lowered from 66 to 12.6 it runs, with k_i lowered
   instead it does not. The filtered law (6.9) multiplies its gains by Λ already and the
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
   A gain is kept, with a note saying why, where a limit is missing on
   either robot, where the gain is zero (K_d also with damping control
   off), and where the reference's value is on the unstable side of its
   limit (the rule's premise, a gain some fraction inside its limit, does
   not hold there: the thesis' K_d and k_φ on the PUMA). The reference is
   the scenario's station.robot (the thesis' scenarios: the PUMA, on which
   their gains were tuned).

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
    2 (each limit with the other force gains at the reference's values);
    fractions: {field: (g/L on the reference, g/L on the robot with every
    carried gain)}, the check of the whole carried set; values: {controller
    field: its value on the robot}; notes: one sentence per gain kept (and
    why) or k_s scaled."""
    reference: str
    robot: str
    inertia: dict
    motion_ratios: tuple
    limits: dict
    factors: dict
    fractions: dict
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
    """{field: (L, stable)} of part 2 on one robot: the limit (None where
    the analysis has none) and whether the loop is stable at the gain's
    value (its side of the limit: below an upper limit L of K_pf, K_if,
    K_d; above the lower limit of k_φ)."""
    params = force_loop_parameters(scenario)
    limits = {gain: stability_limit(params, gain) for gain in MARGIN_GAINS}
    k_phi = orientation_observer_gain_limit(params)
    limits["k"] = ((None, False) if k_phi is None or not np.all(k_phi > 0)
                   else (float(k_phi[0]),
                         float(params.k[3]) >= float(k_phi[0])))
    return limits


def _force_axis_value(field, value):
    """The gain the limits are stated for: k's orientation entry, the force
    axis' entry of K_pf and K_if, K_d itself."""
    return (float(value[3]) if field == "k" else
            float(value[2]) if np.ndim(value) else float(value))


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
    limits, factors, fractions = {}, {}, {}
    if isinstance(controller, ForceMotionController):
        ref = _force_loop_limits(scenario)
        new = _force_loop_limits(_with_controller(scenario, target_station,
                                                  values))
        for field, label in FORCE_LOOP_GAINS.items():
            current = getattr(controller, field)
            if current is None:  # k with the backward difference
                continue
            (old_limit, ref_stable), (new_limit, _) = ref[field], new[field]
            limits[field] = (old_limit, new_limit)
            factors[field] = 1.0
            reason = None
            if _force_axis_value(field, current) == 0.0:
                reason = "zero"
            elif field == "damping_gain_per_s" and not \
                    controller.damping_enabled:
                reason = "damping control off"
            elif not all(v is not None and math.isfinite(v)
                         for v in limits[field]):
                missing = reference if old_limit is None or not \
                    math.isfinite(old_limit) else robot
                reason = f"no stability limit on {missing}"
            elif not ref_stable:
                # The rule's premise, a gain some fraction inside its
                # limit, does not hold on the unstable side.
                reason = (f"the {reference}'s value is on the unstable side "
                          f"of its limit")
            else:
                factors[field] = new_limit / old_limit
            if reason is not None:
                notes.append(f"{label}: kept, {reason}")
            value = np.array(current, dtype=float)
            if field == "k":
                value[3:] *= factors[field]
            else:
                value = value * factors[field]
            values[field] = value.tolist() if np.ndim(value) else float(value)
        carried = _force_loop_limits(_with_controller(scenario, target_station,
                                                      values))
        for field in limits:
            old_limit, new_limit = limits[field][0], carried[field][0]
            fractions[field] = tuple(
                None if limit is None or not math.isfinite(limit) else
                _force_axis_value(field, gains) / limit
                for gains, limit in ((getattr(controller, field), old_limit),
                                     (values[field], new_limit)))
    return GainTransfer(reference, robot, inertia, ratios, limits, factors,
                        fractions, values, tuple(notes))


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
        shown = _force_axis_value(field, transfer.values[field])

        def text(value, digits=4):
            return "none" if value is None else f"{value:.{digits}g}"
        before, after = transfer.fractions[field]
        lines.append(f"    {FORCE_LOOP_GAINS[field]}: limit {text(old)} on "
                     f"{ref}, {text(new)} on {robot}: ×"
                     f"{transfer.factors[field]:.4g} -> {shown:.4g} (at "
                     f"{text(before, 3)} of its limit on {ref}, "
                     f"{text(after, 3)} on {robot} with every carried gain)")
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
    carried = dc.replace(
        _with_controller(scenario, station, transfer.values),
        description=(f"{scenario.description} Carried from "
                     f"{transfer.reference} to {robot} "
                     "(drake_osc.analysis.gain_transfer)."))
    carried.validate()
    return carried, transfer
