"""Why the ch. 5 friction adaptation disturbs the ch. 9 contact, and a remedy.

ch9_adaptive is ch8_oc_damping plus the friction adaptation (5.53) feeding
f̂ = J⁻ᵀ W_j(q̂̇) θ̂ into the observer (9.2) and the motion law (9.5). This
study runs one variant per hypothesis, each a change of ch9_adaptive (or
ch8_oc_damping, the reference) made with the scenario's `key=value`
overrides or, where no configuration expresses it, by a different wiring of
the friction adapter (the `gate` and `f_hat_to` of a Variant: the loop is
built with attach_friction_variant in place of
wiring.attach_observer_friction_adapter), and prints one row per variant:

    in contact %, mean, std, min [N]   the true normal contact force from
                                       1 s after the impact to the end
                                       (metrics.contact_force_figures)
    losses, to approach                contact losses; switch returns to the
                                       approach after the impact
    vis, c+s [N m s/rad, N m]          θ̂'s viscous sum and Coulomb + static
                                       sum over the six joints at the end,
                                       and the truth's (Table 5.2)
    corr                               correlation of τ̂_f with the true
                                       friction torque (cheat.friction_torque),
                                       joints 1–3 averaged, same window
    drift [N m/s]                      |Δθ̂| of the Coulomb + static blocks
                                       over the last 2 s, per second
    x̃_z rms [µm]                       the observer's position error along
                                       the force-controlled axis, same window

The judging rule, fixed before any remedy was run (the contact targets for
ch9_adaptive, 15 s run, from 1 s after the impact): in contact ≥ 95 %,
|mean + 10 N| ≤ 1.5 N, std ≤ 5 N, min ≥ −44 N; all four. The last column
says whether a row meets them (rows of shorter runs are screening only).

Run:  python examples/ch9_adaptation_in_contact.py --duration 8
      python examples/ch9_adaptation_in_contact.py --only thesis motion_subspace
      python examples/ch9_adaptation_in_contact.py --only fixed_truth \
          fixed_truth_viscous fixed_truth_dry desired_standstill \
          --set "controller.k=[108,108,108,64,64,64]"   # k_φ above the limit

Which joint's dry friction compensation breaks the contact: the rows
fixed_truth_dry_joint1 ... 6 compensate every joint's true viscous friction
(fixed_truth_viscous, which holds the contact) and the true Coulomb +
static friction of joint j only. The rule (joint_finding), fixed before
these rows ran: joint j's dry compensation breaks the contact when its
row's in-contact fraction, averaged over the replicates, is below
contact_convergence.HOLDS_CONTACT_FRACTION (95 %); "a nearly still joint
breaks it" is measured when at least one joint breaks it and every joint
that does is stuck (true |q̇_j| < STILL_RAD_S) in contact more often than
the median joint of fixed_truth_viscous; no verdict when fixed_truth_viscous
itself is below 95 %. Every row also prints the joints' stuck fractions.

    python examples/ch9_adaptation_in_contact.py --replicates 3 \
        --only fixed_truth_viscous fixed_truth_dry_joint1 ... _joint6 \
        --set "controller.k=[108,108,108,64,64,64]" --rows A.json

or the variants split over processes, each writing its --rows, and then
`python examples/ch9_adaptation_in_contact.py --join A.json B.json`.

The remedy the rows led to is the scenario ch9_adaptive_desired_sign
(its comments say why each of its changes).

Does a ramped sign help (desired_standstill_ramp against
desired_standstill, the sign columns' step at the band's edge replaced by
a ramp of RAMP_RAD_S)? The rule (ramp_finding), fixed before its judged
rows ran: over the same replicates, the ramp helps when its means meet at
least as many of the four targets as the step's and its mean in-contact
fraction is higher and its mean std lower.

    python examples/ch9_adaptation_in_contact.py --replicates 3 \
        --duration 15 --only desired_standstill desired_standstill_ramp \
        --set "controller.k=[108,108,108,64,64,64]"

Does the step act through the blamed joint (BLAMED_JOINT, 3)? Rows
fixed_truth_dry_joint3_band and _ramp compensate every joint's true viscous
friction and joint 3's true Coulomb + static with the sign at q̇_d and the
band, stepped or ramped. The rule (blamed_joint_finding), fixed before
they ran, on the replicates' mean in contact against
contact_convergence.HOLDS_CONTACT_FRACTION: the band holds → "the step does
not break it"; only the ramp holds → "the step breaks it, the ramp restores
it"; neither → "neither restores it".

    python examples/ch9_adaptation_in_contact.py --replicates 3 \
        --duration 8 --only fixed_truth_dry_joint3_band \
        fixed_truth_dry_joint3_ramp \
        --set "controller.k=[108,108,108,64,64,64]"
"""

import argparse
import contextlib
import dataclasses
import json
import typing
from unittest import mock

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import MatrixGain

from drake_osc.thesis import contact_convergence as C
from drake_osc.run import force_motion as force_motion_loop
from drake_osc.run import wiring
from drake_osc.run.runner import run as run_scenario
from drake_osc.run.scenario import load_scenario
from drake_osc.systems.impact import APPROACH, DAMPING, FORCE_MOTION

SCENARIO = "ch9_adaptive"
REFERENCE_SCENARIO = "ch8_oc_damping"
# The contact targets (the judging rule, see the module docstring).
TARGETS = {"fraction_in_contact": 0.95, "mean_error_N": 1.5, "std_N": 5.0,
           "min_N": -44.0}
DRIFT_WINDOW_S = 2.0
GATES = ("not_damping", "force_motion", "until_impact")
F_HAT_CONSUMERS = ("observer", "controller")


@dataclasses.dataclass(frozen=True)
class Variant:
    """One row: `overrides` of `scenario`, and the adapter's wiring.

    gate: None (adapt at every tick), "not_damping" (hold θ̂ while the
      switch is in damping), "force_motion" (adapt only in force/motion
      mode), "until_impact" (adapt until the switch first leaves the
      approach, then hold θ̂ for good).
    f_hat_to: which of "observer" (9.2) and "controller" (9.5) get f̂.
    theta_hat_initial_truth: start θ̂ at the truth (Table 5.2): True, or
      the blocks of it to take ("viscous", "coulomb", "static"; the others
      0).
    dry_truth_joints: with theta_hat_initial_truth True, the joints
      (1-based) whose Coulomb and static blocks start at the truth; the
      other joints' are 0 (every joint's viscous block is the truth). Empty:
      every joint's.
    true_velocity: the adapter's velocity input is the truth plant's joint
      velocity (cheat.state), not q̂̇: with the adaptation off, f̂ is then
      the exact model friction J⁻ᵀ W_j(q̇) θ (a diagnostic, not a controller).
    """
    name: str
    what: str
    overrides: tuple = ()
    scenario: str = SCENARIO
    gate: typing.Optional[str] = None
    f_hat_to: tuple = F_HAT_CONSUMERS
    theta_hat_initial_truth: typing.Union[bool, tuple] = False
    true_velocity: bool = False
    dry_truth_joints: tuple = ()

    def needs_own_wiring(self):
        return (self.gate is not None or self.true_velocity
                or tuple(self.f_hat_to) != F_HAT_CONSUMERS)


MOTION = "controller.friction.error_subspace=motion"
FROZEN = "controller.friction.enabled=false"
DESIRED_LAW = ("controller.friction.law=desired",)
DESIRED_SIGN = ("controller.friction.sign_velocity=desired",)
# The standstill band of the sign columns [rad/s]: twice the observed
# velocity's noise at rest (~ k x one count, 0.01 rad/s; module doc of
# drake_osc.systems.friction_adapter), fixed before the variants ran.
STANDSTILL_RAD_S = 0.02
STANDSTILL = (f"controller.friction.sign_standstill_rad_s={STANDSTILL_RAD_S}",)
# The ramp of the sign columns above the band [rad/s] (sign_ramp_rad_s): the
# Coulomb and Stribeck compensation reverses over 0.02-0.07 rad/s of q̇_d
# instead of stepping at 0.02 rad/s. 2.5x the band; the one value screened (replicates
# 0 and 1 of desired_standstill_ramp, 15 s) before the rule below was fixed.
RAMP_RAD_S = 0.05
RAMP = (f"controller.friction.sign_ramp_rad_s={RAMP_RAD_S}",)
# The joint whose dry compensation alone broke the contact in the per-joint
# rows (joint_finding, last stop's note: 76 % in contact); the step/ramp rows
# below take it.
BLAMED_JOINT = 3
# A joint is stuck while its true speed is below this [rad/s] (the observed
# velocity's noise at rest; joint_finding's rule).
STILL_RAD_S = 0.01
VARIANTS = (
    Variant("ch8", "ch8_oc_damping: no friction adaptation",
            scenario=REFERENCE_SCENARIO),
    Variant("thesis", "ch9_adaptive as printed: (5.53), K_ad = 500"),
    Variant("off_zero", "adaptation off, θ̂ = 0 (f̂ = 0: ch. 8 with the "
            "adapter wired)", (FROZEN,)),
    Variant("fixed_truth", "adaptation off, θ̂ = the true θ", (FROZEN,),
            theta_hat_initial_truth=True),
    Variant("truth_start", "(5.53) from θ̂(0) = the true θ",
            theta_hat_initial_truth=True),
    Variant("truth_start_motion", "motion-subspace D_q from θ̂(0) = the "
            "true θ", (MOTION,), theta_hat_initial_truth=True),
    Variant("fixed_truth_true_velocity", "adaptation off, θ̂ = the true θ, "
            "f̂ from the TRUE joint velocity (diagnostic)", (FROZEN,),
            theta_hat_initial_truth=True, true_velocity=True),
    Variant("fixed_truth_observer_only", "adaptation off, θ̂ = the true θ, "
            "f̂ in the observer only (the arm uncompensated, as ch. 8)",
            (FROZEN,), theta_hat_initial_truth=True, f_hat_to=("observer",)),
    Variant("fixed_truth_motion_law_only", "adaptation off, θ̂ = the true "
            "θ, f̂ in the motion law only (the observer as ch. 8's)",
            (FROZEN,), theta_hat_initial_truth=True,
            f_hat_to=("controller",)),
    Variant("K_ad_50", "(5.53), K_ad = 50", ("controller.friction.K_ad=[50]",)),
    Variant("motion_subspace", "D_q → J⁻¹ S_M J D_q: the force axis' "
            "component removed", (MOTION,)),
    Variant("hold_in_damping", "(5.53), θ̂ held while in damping",
            gate="not_damping"),
    Variant("force_motion_only", "(5.53) only in force/motion mode",
            gate="force_motion"),
    Variant("frozen_at_impact", "(5.53) until the impact, θ̂ held after",
            gate="until_impact"),
    Variant("f_hat_observer_only", "(5.53), f̂ in the observer only",
            f_hat_to=("observer",)),
    Variant("f_hat_motion_law_only", "(5.53), f̂ in the motion law only",
            f_hat_to=("controller",)),
    Variant("motion_subspace_hold", "motion-subspace D_q, θ̂ held in damping",
            (MOTION,), gate="not_damping"),
    Variant("fixed_truth_viscous", "adaptation off, θ̂ = the true viscous "
            "block only (Coulomb and static 0)", (FROZEN,),
            theta_hat_initial_truth=("viscous",)),
    Variant("fixed_truth_dry", "adaptation off, θ̂ = the true Coulomb and "
            "static blocks only (viscous 0)", (FROZEN,),
            theta_hat_initial_truth=("coulomb", "static")),
    Variant("fixed_truth_desired_sign", "adaptation off, θ̂ = the true θ, "
            "the sign columns at q̇_d", (FROZEN,) + DESIRED_SIGN,
            theta_hat_initial_truth=True),
    Variant("fixed_truth_standstill", "adaptation off, θ̂ = the true θ, "
            "the sign columns at q̇̂, 0 within the standstill band",
            (FROZEN,) + STANDSTILL, theta_hat_initial_truth=True),
    Variant("fixed_truth_desired_standstill", "adaptation off, θ̂ = the "
            "true θ, the sign columns at q̇_d, 0 within the band",
            (FROZEN,) + DESIRED_SIGN + STANDSTILL,
            theta_hat_initial_truth=True),
    *(Variant(f"fixed_truth_dry_joint{j}", "adaptation off, θ̂ = the true "
              f"viscous block and joint {j}'s true Coulomb and static",
              (FROZEN,), theta_hat_initial_truth=True, dry_truth_joints=(j,))
      for j in range(1, 7)),
    *(Variant(f"fixed_truth_dry_joint{BLAMED_JOINT}_{shape}", "adaptation "
              f"off, θ̂ = the true viscous block and joint {BLAMED_JOINT}'s "
              "true Coulomb and static, the sign columns at q̇_d, 0 within "
              "the band" + (", ramped above it" if extra else ""),
              (FROZEN,) + DESIRED_SIGN + STANDSTILL + extra,
              theta_hat_initial_truth=True, dry_truth_joints=(BLAMED_JOINT,))
      for shape, extra in (("band", ()), ("ramp", RAMP))),
    Variant("standstill", "(5.53), the sign columns 0 within the band",
            STANDSTILL),
    Variant("desired_standstill", "(7.43), the sign columns at q̇_d, 0 "
            "within the band", DESIRED_LAW + DESIRED_SIGN + STANDSTILL),
    Variant("desired_standstill_ramp", "(7.43), the sign columns at q̇_d, "
            "0 within the band, ramped to ±1 above it",
            DESIRED_LAW + DESIRED_SIGN + STANDSTILL + RAMP),
)


class AdaptationGate(LeafSystem):
    """gate = 1 while the friction adapter may adapt, from the impact
    switch's mode (a Variant's `gate` rule):

        not_damping: mode ≠ damping;  force_motion: mode = force/motion;
        until_impact: mode = approach and never left it before.

    State: left_approach (1), set at each tick once mode ≠ approach. The
    gate is direct feedthrough of `mode` (the switch's state): the adapter's
    update at t_k sees the mode of t_k."""

    def __init__(self, rule, *, time_step):
        super().__init__()
        if rule not in GATES:
            raise ValueError(f"gate = {rule!r}: allowed {GATES}")
        self._rule = rule
        self._mode = self.DeclareVectorInputPort("mode", 1)
        self._left = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=time_step, offset_sec=0.0, update=self._Update)
        self.DeclareVectorOutputPort("gate", 1, self._Calc)

    def _mode_value(self, context):
        return round(float(self._mode.Eval(context)[0]))

    def _Update(self, context, discrete_state):
        left = context.get_discrete_state(self._left).get_value()[0]
        discrete_state.set_value(self._left, [float(
            left > 0.5 or self._mode_value(context) != APPROACH)])

    def _Calc(self, context, output: BasicVector):
        mode = self._mode_value(context)
        if self._rule == "not_damping":
            open_ = mode != DAMPING
        elif self._rule == "force_motion":
            open_ = mode == FORCE_MOTION
        else:
            open_ = (mode == APPROACH and context.get_discrete_state(
                self._left).get_value()[0] < 0.5)
        output.SetFromVector([float(open_)])


def attach_friction_variant(variant):
    """An attach_observer_friction_adapter for `variant`: the library's
    wiring but for the gate (the adapter's `adapt` input fed by an
    AdaptationGate of the impact switch's mode) and the consumers of f̂."""
    def attach(builder, parts, systems, friction):
        friction = wiring.with_controller_motion_axes(friction,
                                                      systems["controller"])
        systems = wiring.add_friction_adapter(
            builder, systems, parts, friction,
            adapt_input=variant.gate is not None, f_hat_to=variant.f_hat_to)
        adapter = systems["friction_adapter"]
        station = parts.station.diagram
        builder.Connect(station.GetOutputPort("q_measured"),
                        adapter.get_input_port_q_measured())
        if variant.true_velocity:
            n = parts.control_plant.num_positions()
            velocity = builder.AddNamedSystem("true_joint_velocity", MatrixGain(
                np.hstack([np.zeros((n, n)), np.eye(n)])))
            builder.Connect(station.GetOutputPort("cheat.state"),
                            velocity.get_input_port())
            builder.Connect(velocity.get_output_port(),
                            adapter.get_input_port_qdot_hat())
        else:
            builder.Connect(systems["observer"].get_output_port_qdot_hat(),
                            adapter.get_input_port_qdot_hat())
        if variant.gate is not None:
            gate = builder.AddNamedSystem("adaptation_gate", AdaptationGate(
                variant.gate, time_step=parts.control_period()))
            builder.Connect(systems["impact_switch"].get_output_port_mode(),
                            gate.get_input_port(0))
            builder.Connect(gate.get_output_port(0),
                            adapter.get_input_port_adapt())
        return systems
    return attach


def true_theta(scenario):
    """θ = [τ_vis; τ_cou; τ_sti] (5.14) of the scenario's truth plant."""
    station = scenario.station
    params = station.friction.resolve(station.robot_description())
    return np.concatenate([params.viscous, params.coulomb, params.static])


NO_DAMPING = "controller.damping_enabled=false"


def scenario_of(variant, duration, extra=()):
    overrides = list(variant.overrides) + [f"duration_s={duration!r}"]
    overrides += list(extra)
    if variant.theta_hat_initial_truth:
        theta = true_theta(load_scenario(variant.scenario)).reshape(3, -1)
        blocks = variant.theta_hat_initial_truth
        if blocks is not True:
            theta = theta * np.array([[block in blocks] for block in
                                      ("viscous", "coulomb", "static")])
        if variant.dry_truth_joints:
            joints = np.isin(np.arange(1, theta.shape[1] + 1),
                             variant.dry_truth_joints)
            theta[1:] = theta[1:] * joints
        theta = theta.reshape(-1)
        overrides.append("controller.friction.theta_hat_initial="
                         f"{[float(x) for x in theta]}")
    return load_scenario(variant.scenario, overrides)


def run_variant(variant, duration, replicate=0, out_dir=None, *, damping=True,
                overrides=()):
    """Simulates replicate `replicate` of `variant` for `duration` s (and
    writes the run to out_dir, if given); damping=False: without the damping
    control on impact (controller.damping_enabled = false, the switch goes
    from the approach to force/motion control through the sigmoid);
    `overrides`: more `key=value` changes, after the variant's own. Returns
    its RunResult."""
    extra = (C.surface_replicate_overrides(variant.scenario, replicate)
             + tuple(overrides))
    if not damping:
        extra += (NO_DAMPING,)
    scenario = scenario_of(variant, duration, extra)
    wiring_context = (mock.patch.object(
        force_motion_loop, "attach_observer_friction_adapter",
        attach_friction_variant(variant)) if variant.needs_own_wiring()
        else contextlib.nullcontext())
    with wiring_context:
        return run_scenario(scenario, name=variant.name, out_dir=out_dir)


def meets_targets(row):
    """The judging rule (TARGETS) on one row's contact figures."""
    return bool(row["in_contact"] is not None and _targets_met(row) == 4)


def row_figures(variant, result):
    """The row of one run (see the module docstring)."""
    metrics, logs = result.metrics, result.logs
    row = {"variant": variant.name, "what": variant.what,
           "status": metrics["status"],
           "in_contact": metrics.get("fraction_in_contact"),
           "mean": metrics.get("force_mean_N"),
           "std": metrics.get("force_std_N"),
           "min": metrics.get("force_min_N"),
           "losses": metrics.get("contact_losses")}
    t_impact = metrics.get("impact_time_s")
    t_mode, mode = logs["impact_switch.mode"]
    after = t_mode >= (t_impact if t_impact is not None else np.inf)
    entering = np.flatnonzero(np.diff(mode[0]) != 0) + 1
    row["to_approach"] = int(np.sum(after[entering]
                                    & (mode[0, entering] == APPROACH)))
    true = metrics["friction_theta_true"]
    row["vis_true"] = float(np.sum(true["viscous_Nms_per_rad"]))
    row["cs_true"] = float(np.sum(true["coulomb_Nm"]) + np.sum(true["static_Nm"]))
    t_x, x_tilde = logs["observer.x_tilde"]
    window = t_x >= (t_impact + 1.0 if t_impact is not None else np.inf)
    t_state, state = logs["cheat.state"]
    in_window = t_state >= (t_impact + 1.0 if t_impact is not None
                            else np.inf)
    n_joints = state.shape[0] // 2
    row["stuck"] = ([float(x) for x in np.mean(np.abs(
        state[n_joints:, in_window]) < STILL_RAD_S, axis=1)]
        if np.any(in_window) else None)
    row["x_tilde_z_rms_um"] = (float(1e6 * np.sqrt(np.mean(
        x_tilde[2, window] ** 2))) if np.any(window) else None)
    for key in ("vis", "cs", "corr", "drift"):
        row[key] = None
    if "friction_adapter.theta_hat" in logs:
        t_theta, theta = logs["friction_adapter.theta_hat"]
        n = theta.shape[0] // 3
        row["vis"] = float(np.sum(theta[:n, -1]))
        row["cs"] = float(np.sum(theta[n:, -1]))
        back = np.searchsorted(t_theta, t_theta[-1] - DRIFT_WINDOW_S)
        row["drift"] = float(np.sum(np.abs(theta[n:, -1] - theta[n:, back]))
                             / max(t_theta[-1] - t_theta[back], 1e-9))
        t_tau, tau_hat = logs["friction_adapter.tau_f_hat"]
        _, tau_true = logs["cheat.friction_torque"]
        k = min(tau_hat.shape[1], tau_true.shape[1])
        mask = window[:k]
        if np.count_nonzero(mask) > 2:
            row["corr"] = float(np.mean([np.corrcoef(
                tau_hat[j, :k][mask], tau_true[j, :k][mask])[0, 1]
                for j in range(3)]))
    row["meets_targets"] = meets_targets(row)
    return row


def study(duration=8.0, only=None, replicates=1, progress=None, *,
          damping=True, overrides=()):
    """Runs the variants (all, or the names in `only`) for `duration` s each,
    `replicates` times (contact_convergence.surface_replicate_overrides), with or without the damping
    control on impact, each changed by `overrides` too (run_variant);
    returns their rows (row_figures, with "replicate" and "damping"), in
    VARIANTS order."""
    names = [v.name for v in VARIANTS]
    unknown = set(only or ()) - set(names)
    if unknown:
        raise ValueError(f"unknown variants {sorted(unknown)}; known: "
                         f"{', '.join(names)}")
    rows = []
    for variant in VARIANTS:
        if only and variant.name not in only:
            continue
        for replicate in range(replicates):
            row = row_figures(variant, run_variant(
                variant, duration, replicate, damping=damping,
                overrides=overrides))
            row["replicate"], row["damping"] = replicate, damping
            if not damping:
                row["variant"] += "/nd"
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def run(duration=8.0, only=None, replicates=1, damping=True, overrides=()):
    """The study's rows (study), for a script or a test."""
    return study(duration, only, replicates, damping=damping,
                 overrides=overrides)


def summary_row(rows):
    """Mean and range over the replicates of one variant's rows."""
    def stats(key, scale=1.0):
        values = [r[key] * scale for r in rows if r[key] is not None]
        return (f"{np.mean(values):.1f} [{min(values):.1f}, {max(values):.1f}]"
                if values else "—")
    passed = sum(bool(r["meets_targets"]) for r in rows)
    return (f"{rows[0]['variant']:22s} over {len(rows)}: contact% "
            f"{stats('in_contact', 100)}, std {stats('std')}, min "
            f"{stats('min')}, losses {stats('losses')}; meets the targets "
            f"{passed}/{len(rows)}")


def variant_mean(rows, name, key):
    """The mean of `key` over variant `name`'s rows that have it (per entry,
    for a list-valued key); None when no row has it."""
    values = [r[key] for r in rows if r["variant"] == name
              and r[key] is not None]
    return np.mean(values, axis=0) if values else None


def joint_finding(rows):
    """The per-joint rule of the module doc on the study's rows: None
    unless fixed_truth_viscous and every fixed_truth_dry_joint row ran;
    else {"breaks": [joints whose dry compensation breaks the contact],
    "baseline_in_contact", "baseline_holds" (fixed_truth_viscous' mean;
    the rule needs it to hold),
    "in_contact": {joint: mean fraction}, "stuck": {joint: fraction of
    fixed_truth_viscous}, "stuck_median", "still_joint_measured": bool}."""
    stuck = variant_mean(rows, "fixed_truth_viscous", "stuck")
    contact = {j: variant_mean(rows, f"fixed_truth_dry_joint{j}", "in_contact")
               for j in range(1, 7)}
    if stuck is None or any(v is None for v in contact.values()):
        return None
    baseline = variant_mean(rows, "fixed_truth_viscous", "in_contact")
    breaks = [j for j, value in contact.items()
              if value < C.HOLDS_CONTACT_FRACTION]
    median = float(np.median(stuck))
    return {"breaks": breaks, "baseline_in_contact": float(baseline),
            "baseline_holds": bool(baseline >= C.HOLDS_CONTACT_FRACTION),
            "in_contact": {j: float(v) for j, v in contact.items()},
            "stuck": {j: float(stuck[j - 1]) for j in contact},
            "stuck_median": median,
            "still_joint_measured": bool(
                baseline >= C.HOLDS_CONTACT_FRACTION and breaks
                and all(stuck[j - 1] > median for j in breaks))}


def _targets_met(row):
    """How many of the four targets (TARGETS) a row (or a row of means)
    meets."""
    return sum((row["in_contact"] >= TARGETS["fraction_in_contact"],
                abs(row["mean"] + 10.0) <= TARGETS["mean_error_N"],
                row["std"] <= TARGETS["std_N"],
                row["min"] >= TARGETS["min_N"]))


def blamed_joint_finding(rows):
    """The blamed-joint rule of the module doc: None unless both rows ran;
    else {"band", "ramp": mean in-contact fractions, "verdict": "band
    restores" | "ramp restores" | "neither restores"}."""
    means = {shape: variant_mean(
        rows, f"fixed_truth_dry_joint{BLAMED_JOINT}_{shape}", "in_contact")
        for shape in ("band", "ramp")}
    if any(value is None for value in means.values()):
        return None
    means = {shape: float(value) for shape, value in means.items()}
    holds = {k: v >= C.HOLDS_CONTACT_FRACTION for k, v in means.items()}
    verdict = ("band restores" if holds["band"] else "ramp restores"
               if holds["ramp"] else "neither restores")
    return {**means, "verdict": verdict}


def blamed_joint_finding_text(finding):
    """One sentence of blamed_joint_finding's result, from it."""
    shares = (f"band {100 * finding['band']:.1f} %, ramp "
              f"{100 * finding['ramp']:.1f} % in contact")
    return {"band restores": f"Joint {BLAMED_JOINT}'s true dry compensation "
            f"with the sign at q̇_d ({shares}): the band alone holds the "
            "contact, so the step at the band's edge does not break it.",
            "ramp restores": f"Joint {BLAMED_JOINT}'s true dry compensation "
            f"with the sign at q̇_d ({shares}): the step at the band's edge "
            "breaks the contact and the ramp restores it.",
            "neither restores": f"Joint {BLAMED_JOINT}'s true dry "
            f"compensation with the sign at q̇_d ({shares}): neither the "
            "band nor the ramp holds the contact."}[finding["verdict"]]


def ramp_finding(rows, step="desired_standstill",
                 ramp="desired_standstill_ramp"):
    """The ramp rule of the module doc: None unless both variants ran on
    the same replicates; else {"helps": bool, "means": {variant: {figure:
    mean}}, "targets_met": {variant: count}}."""
    figures = ("in_contact", "mean", "std", "min")
    by_variant = {name: [r for r in rows if r["variant"] == name]
                  for name in (step, ramp)}
    replicates = [sorted(r["replicate"] for r in by_variant[name])
                  for name in (step, ramp)]
    if not by_variant[step] or replicates[0] != replicates[1] or any(
            r[f] is None for name in (step, ramp) for r in by_variant[name]
            for f in figures):
        return None
    means = {name: {f: float(np.mean([r[f] for r in by_variant[name]]))
                    for f in figures} for name in (step, ramp)}
    met = {name: _targets_met(means[name]) for name in (step, ramp)}
    return {"helps": bool(met[ramp] >= met[step]
                          and means[ramp]["in_contact"]
                          > means[step]["in_contact"]
                          and means[ramp]["std"] < means[step]["std"]),
            "means": means, "targets_met": met,
            "replicates": len(replicates[0])}


def ramp_finding_text(finding):
    """One sentence of ramp_finding's result, every figure from it."""
    parts = [f"{name}: in contact {100 * m['in_contact']:.1f} %, std "
             f"{m['std']:.2f} N, min {m['min']:.1f} N, "
             f"{finding['targets_met'][name]} of 4 targets"
             for name, m in finding["means"].items()]
    return (f"The sign ramp over {finding['replicates']} replicates ("
            + "; ".join(parts) + "): the ramp "
            + ("helps" if finding["helps"] else "does not help") + ".")


def flip_wrench(scenario):
    """Per joint j, the wrench at the tip [N, N m] of a sign flip of its dry
    friction compensation, at the start pose (the quasi-static map
    F = J⁻ᵀ τ): J⁻ᵀ e_j × 2 (τ_cou,j + τ_sti,j), with the truth's Table 5.2
    levels; rows [force; moment] in W. A 6 × n array."""
    from drake_osc.analysis.force_loop import start_state

    _, _, state = start_state(scenario.station)
    theta = true_theta(scenario).reshape(3, -1)
    return np.asarray(state.J_inv).T * 2.0 * (theta[1] + theta[2])


def joint_finding_text(finding):
    """One paragraph of joint_finding's result, every figure from it."""
    rows = ", ".join(
        f"joint {j}: in contact {100 * finding['in_contact'][j]:.1f} %, "
        f"stuck {100 * finding['stuck'][j]:.0f} %" for j in range(1, 7))
    breaks = finding["breaks"]
    if not finding["baseline_holds"]:
        return (f"Per joint ({rows}): no verdict, since fixed_truth_viscous "
                "itself does not hold the contact (in contact "
                f"{100 * finding['baseline_in_contact']:.1f} %).")
    verdict = (("the dry compensation of joint(s) "
                + ", ".join(map(str, breaks)) + " alone breaks the contact; "
                + ("each of them is stuck more often than the median joint "
                   f"({100 * finding['stuck_median']:.0f} %): a nearly still "
                   "joint breaks it (measured)"
                   if finding["still_joint_measured"] else
                   "not all of them are stuck more often than the median "
                   f"joint ({100 * finding['stuck_median']:.0f} %): 'a nearly"
                   " still joint' is not what the rows show"))
               if breaks else "no single joint's dry compensation breaks the "
               "contact: it takes several together")
    return f"Per joint ({rows}): {verdict}."


def _number(value, spec):
    """`value` in `spec`; "—" when absent, "inf" past 1e6 (a diverged run)."""
    if value is None:
        return "—"
    if not np.isfinite(value) or abs(value) > 1e6:
        return "inf"
    return format(value, spec)


HEADER = (f"{'variant':22s} {'contact%':>8s} {'mean':>6s} {'std':>5s} "
          f"{'min':>6s} {'loss':>4s} {'→app':>4s} {'vis/true':>10s} "
          f"{'c+s/true':>11s} {'corr':>5s} {'drift':>5s} {'x̃_z':>6s} ok")


def format_row(row):
    contact = (None if row["in_contact"] is None else 100 * row["in_contact"])
    vis = f"{_number(row['vis'], '.2f')}/{row['vis_true']:.1f}"
    cs = f"{_number(row['cs'], '.1f')}/{row['cs_true']:.1f}"
    return (f"{row['variant']:22s} {_number(contact, '8.1f')} "
            f"{_number(row['mean'], '6.2f')} {_number(row['std'], '5.2f')} "
            f"{_number(row['min'], '6.1f')} {_number(row['losses'], '4d')} "
            f"{row['to_approach']:4d} {vis:>10s} {cs:>11s} "
            f"{_number(row['corr'], '5.2f')} {_number(row['drift'], '5.2f')} "
            f"{_number(row['x_tilde_z_rms_um'], '6.0f')} "
            f"{'yes' if row['meets_targets'] else 'no'}"
            + ("" if not row.get("stuck") else "  stuck% " + "/".join(
                f"{100 * x:.0f}" for x in row["stuck"]))
            + ("" if row["status"] == "ok" else f"  [{row['status']}]"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0,
                        help="simulated seconds per variant (default 8)")
    parser.add_argument("--only", nargs="+", metavar="VARIANT",
                        help="run only these variants: "
                             + ", ".join(v.name for v in VARIANTS))
    parser.add_argument("--replicates", type=int, default=1,
                        help="runs per variant, the surface moved by "
                             f"{C.REPLICATE_STEP_M * 1e6:g} µm steps (default 1)")
    parser.add_argument("--damping", choices=("on", "off", "both"),
                        default="on",
                        help="the damping control on impact: as in the "
                             "scenarios (on), without it (off: rows "
                             "'<variant>/nd'), or both")
    parser.add_argument("--set", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="change every variant's scenario, e.g. "
                             "station.friction.preset=none (repeatable)")
    parser.add_argument("--rows", metavar="FILE",
                        help="also write the rows to FILE (JSON)")
    parser.add_argument("--join", nargs="+", metavar="FILE",
                        help="run nothing: print the summaries and the "
                             "per-joint finding of rows written by --rows "
                             "(e.g. the variants split over two processes)")
    args = parser.parse_args()
    if args.join:
        rows = []
        for path in args.join:
            with open(path) as f:
                rows += json.load(f)
        print(HEADER)
        for row in rows:
            print(format_row(row))
        print_summaries(rows)
        return
    print(HEADER, flush=True)
    rows = []
    for damping in {"on": (True,), "off": (False,),
                    "both": (True, False)}[args.damping]:
        rows += study(args.duration, args.only, args.replicates,
                      progress=lambda row: print(format_row(row), flush=True),
                      damping=damping, overrides=args.set)
    if args.rows:
        with open(args.rows, "w") as f:
            json.dump(rows, f, indent=1)
    print_summaries(rows)


def print_summaries(rows):
    """Each variant's summary over its replicates (when it has several),
    then the per-joint finding (when its rows are all there)."""
    names = list(dict.fromkeys(r["variant"] for r in rows))
    if any(sum(r["variant"] == name for r in rows) > 1 for name in names):
        print()
        for name in names:
            print(summary_row([r for r in rows if r["variant"] == name]))
    blamed = blamed_joint_finding(rows)
    if blamed is not None:
        print()
        print(blamed_joint_finding_text(blamed))
    ramp = ramp_finding(rows)
    if ramp is not None:
        print()
        print(ramp_finding_text(ramp))
    finding = joint_finding(rows)
    if finding is not None:
        print()
        print(joint_finding_text(finding))
        wrench = flip_wrench(load_scenario(SCENARIO))
        print("A sign flip of each joint's dry compensation as a wrench at "
              "the tip (start pose, F = J⁻ᵀ τ; f_d is −10 N): " + ", ".join(
                  f"joint {j}: f_z {w[2]:+.1f} N, moment "
                  f"[{w[3]:+.2f}, {w[4]:+.2f}, {w[5]:+.2f}] N m"
                  for j, w in enumerate(wrench.T, start=1)) + ".")


if __name__ == "__main__":
    main()
