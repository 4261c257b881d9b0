"""The linear analysis of the ch. 8 force loop (drake_osc.analysis.force_loop):
closed forms of the sampled model, the linear controller against the
repository's laws, the sampled loop against a time integration, the
feed-forward sign, the margins, the `stability` command, and one closed-loop
check of the predicted K_pf limit in the simulation."""

import dataclasses as dc
import math
import re

import numpy as np
import pytest

from drake_osc.thesis.presets import (CH8_OC_K, CH8_OC_K_I, CH8_OC_K_ND,
                                      CH8_OC_K_S, CH8_SIGMA_F, CH8_SIGMA_M,
                                      force_motion_controller)
from drake_osc import cli
from drake_osc.analysis import force_loop as FL
from drake_osc.run import runner
from drake_osc.run.scenario import load_scenario
from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.math.trajectories import OperationalReference
from drake_osc.station.builder import DEFAULT_INITIAL_Q, make_control_plant
from drake_osc.systems import force_motion as FM
from drake_osc.systems.impact import DAMPING, FORCE_MOTION
from drake_osc.systems.velocity_estimators import (BackwardDifferenceVelocity,
                                                   observer_estimation_error,
                                                   observer_step)

T = 1e-3
SCENARIO = "ch8_oc_damping"


def _option(sign):
    """The name the controller of this tree uses for a feed-forward sign
    (cancel_contact or minus_f_sensor, ...)."""
    return next(name for name in FM.SENSOR_FEEDFORWARDS
                if FL.FEEDFORWARD_SIGNS[name] == sign)


def corrected_overrides():
    """--set items that make a scenario run the corrected controller, where
    the tree's defaults are not already it (cancelling feed-forward, total
    observer force, lagged contact)."""
    if force_motion_controller().sensor_feedforward == "cancel_contact":
        return []
    return [f"controller.sensor_feedforward={_option(-1.0)}",
            "controller.observer_force=total",
            "station.discrete_contact_approximation=lagged"]


@pytest.fixture(scope="module")
def thesis_task():
    """The ForceLoopParameters of ch8_oc_damping (the corrected controller)."""
    return FL.force_loop_parameters(load_scenario(SCENARIO,
                                                  corrected_overrides()))


# The thesis' ch. 8 task, (8.45) and Sec. 8.4 (f_d 10 N): the controller's
# part of ForceLoopParameters, which takes it explicitly.
THESIS_TASK = dict(k_s=CH8_OC_K_S, k_nd=CH8_OC_K_ND, k_i=CH8_OC_K_I,
                   k=CH8_OC_K, sigma_F=CH8_SIGMA_F, sigma_M=CH8_SIGMA_M,
                   desired_force_N=10.0)


def _mass(m, **changes):
    """A single mass m [kg] along the force axis: no motion gains, a rigid
    sensor without a tool, no contact unless changed."""
    values = dict(THESIS_TASK, Lambda_hat=m * np.eye(6), arm_axes="force_axis",
                  sensor_stiffness_N_per_m=None, tool_mass_kg=0.0,
                  contact_stiffness_N_per_m=0.0, contact_damping_N_s_per_m=0.0,
                  k_s=[0.0] * 6, k_nd=[0.0] * 6, k_i=[0.0] * 6,
                  observer_model="ideal")
    values.update(changes)
    return FL.ForceLoopParameters.make(**values)


# --- the sampled model: closed forms -----------------------------------------

def test_zero_order_hold_of_an_oscillator_is_the_rotation():
    omega, t = 700.0, 1e-3
    A = np.array([[0.0, 1.0], [-omega**2, 0.0]])
    Phi, Gamma = FL.zero_order_hold(A, np.array([[0.0], [1.0]]), t)
    c, s = math.cos(omega * t), math.sin(omega * t)
    np.testing.assert_allclose(Phi, [[c, s / omega], [-omega * s, c]],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Gamma[:, 0], [(1 - c) / omega**2, s / omega],
                               rtol=1e-10)


def test_damping_of_a_free_mass_without_delay_is_the_euler_pole():
    """u = −σ̄ m K_d v acting at once: v_{k+1} = (1 − σ̄ K_d T) v_k."""
    params = _mass(12.0, command_delay_s=1e-12, damping_gain_per_s=100.0)
    poles = np.sort(np.abs(np.linalg.eigvals(FL.closed_loop(params,
                                                            "damping").A)))
    np.testing.assert_allclose(poles, [0.0, 1.0 - 0.9 * 100.0 * T, 1.0],
                               atol=1e-9)


def test_one_tick_of_delay_gives_the_delayed_damping_poles():
    """v_{k+1} = v_k − a v_{k−1}, a = σ̄ K_d T: z² − z + a = 0, and the
    position's integrator z = 1."""
    for K_d in (100.0, 400.0):
        a = 0.9 * K_d * T
        expected = np.roots([1.0, -1.0, a])
        poles = np.linalg.eigvals(FL.closed_loop(
            _mass(12.0, damping_gain_per_s=K_d), "damping").A)
        np.testing.assert_allclose(np.sort_complex(poles),
                                   np.sort_complex(np.r_[expected, 1.0]),
                                   atol=1e-9)
    # a > 1/4: complex, |z| = √a; a > 1: unstable
    assert FL.spectral_radius(_mass(12.0, damping_gain_per_s=1200.0),
                              "damping") == pytest.approx(math.sqrt(1.08))


def test_a_mass_on_the_contact_spring_samples_to_its_continuous_poles():
    m, k, c = 10.0, 1e7, 50.0
    params = _mass(m, contact_stiffness_N_per_m=k, contact_damping_N_s_per_m=c,
                   damping_gain_per_s=0.0)
    poles = np.linalg.eigvals(FL.closed_loop(params, "damping").A)
    omega = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    s = complex(-zeta * omega, omega * math.sqrt(1 - zeta**2))
    pole = poles[np.argmax(poles.imag)]
    assert pole == pytest.approx(np.exp(s * T), abs=1e-10)
    mode = FL.pole_mode(pole, T)
    assert mode.damping_ratio == pytest.approx(zeta, rel=1e-6)
    assert mode.frequency_hz == pytest.approx(omega * math.sqrt(1 - zeta**2)
                                              / (2 * math.pi), rel=1e-9)


def test_drakes_step_damps_an_implicit_spring_by_its_closed_form():
    """Semi-implicit Euler with the stiffness implicit: |λ| = 1/√(1 + ω²h²)."""
    m, k, h = 10.0, 1e7, 2.5e-4
    params = _mass(m, contact_stiffness_N_per_m=k, plant_time_step_s=h)
    F, _ = FL.drake_step(params)
    assert FL.spectral_radius_of(F) == pytest.approx(
        1.0 / math.sqrt(1.0 + k / m * h * h), rel=1e-12)


def test_the_sampled_loop_is_the_time_integration_of_the_plant(thesis_task):
    """w_{k+1} = A_cl w_k against the continuous plant integrated by RK4 in
    100 steps per tick (RK4 error ~1e-6 on the 1.2 kHz tool mode), the
    controller model sampling it and its command
    applied after the delay (a full tick and half of one)."""
    rng = np.random.default_rng(3)
    for mode, delay in (("force_motion", T), ("damping", 0.5 * T)):
        params = thesis_task.replace(command_delay_s=delay)
        plant = FL.continuous_plant(params)
        controller = FL.controller_model(params, mode)
        A_cl = FL.closed_loop(params, mode).A
        n = plant.B.shape[1]
        p = rng.normal(size=plant.A.shape[0]) * 1e-6
        c, d = np.zeros(controller.A.shape[0]), np.zeros(n)
        w = np.concatenate([p, d, c])
        steps, dt = 100, T / 100

        def f(x, u):
            return plant.A @ x + plant.B @ u

        for _ in range(40):
            m = np.concatenate([plant.C_x @ p, plant.C_v @ p,
                                plant.C_s @ p + plant.D_s @ d])
            u = controller.C @ c + controller.D @ m
            c = controller.A @ c + controller.B @ m
            for j in range(steps):
                held = d if (j + 0.5) * dt < delay else u
                k1 = f(p, held)
                k2 = f(p + dt / 2 * k1, held)
                k3 = f(p + dt / 2 * k2, held)
                k4 = f(p + dt * k3, held)
                p = p + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            d = u
            w = A_cl @ w
        assert np.max(np.abs(np.concatenate([p, d, c]) - w)) < 1e-5 * np.max(
            np.abs(w))


# --- the linear controller is the repository's law ---------------------------

@pytest.fixture(scope="module")
def start_pose():
    plant, handles = make_control_plant()
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    q0 = np.array(DEFAULT_INITIAL_Q)
    return model, q0, model.evaluate(q0), FM.sensor_pose_in_tool_frame(handles)


def _law_parameters(params):
    optional = ({"damping_law": params.damping_law} if "damping_law" in {
        f.name for f in dc.fields(FM.ForceMotionParameters)} else {})
    return FM.ForceMotionParameters.make(**{
        **force_motion_controller().law_values(), **optional,
        "k_s": params.k_s, "k_nd": params.k_nd, "k_i": params.k_i,
        "sigma_F": params.sigma_F, "sigma_M": params.sigma_M,
        "force_k_p": params.force_k_p,
        "force_k_i": params.force_k_i, "force_integral_limit_Ns": 1e9,
        "damping_gain_per_s": params.damping_gain_per_s,
        "sensor_feedforward": _option(params.sensor_feedforward_sign),
        "observer_force": "total"})


def _damping_laws():
    """The damping laws of this tree's controller ("literal" only before the
    option existed)."""
    return getattr(FM, "DAMPING_LAWS", ("literal",))


@pytest.mark.parametrize("damping_law", _damping_laws())
@pytest.mark.parametrize("source, integrator", [
    ("observer", "euler"), ("observer", "rk4"), ("backward_difference", "euler")])
@pytest.mark.parametrize("mode_name, mode", [("force_motion", FORCE_MOTION),
                                             ("damping", DAMPING)])
def test_linear_controller_is_the_law_to_first_order(start_pose, source,
                                                     integrator, mode_name,
                                                     mode, damping_law):
    """30 ticks of small random ξ (1 µm) and F/T readings (10 mN) through
    parallel_force_motion_law + observer_step + force_integral_step (or the
    BackwardDifferenceVelocity system), minus the zero-input run, against
    the ControllerModel with every axis modelled. f_d = 0 keeps the
    reference run at rest; the gains are raised so every term shows; the
    gravity compensation p̂(q) is taken out (the model leaves out gravity,
    which it cancels)."""
    model, q0, state0, X_TS = start_pose
    params = FL.ForceLoopParameters.make(
        **THESIS_TASK, filter_cutoff_hz=100.0,
        Lambda_hat=state0.Lambda, R_WT=state0.R_WE, arm_axes="all",
        velocity_source=source, observer_integrator=integrator,
        damping_law=damping_law, force_k_p=[0.3] * 3 + [0.0] * 3,
        force_k_i=[50.0] * 3 + [0.0] * 3)
    controller = FL.controller_model(params, mode_name)
    law = _law_parameters(params)
    rng = np.random.default_rng(11)
    ticks = 30
    xi = rng.normal(size=(ticks, 6)) * 1e-6
    s = rng.normal(size=ticks) * 1e-2
    a = FL.contact_direction(params)
    R_ST = X_TS.rotation().matrix().T
    reference = OperationalReference(state0.p_WE.copy(), state0.R_WE.copy(),
                                     np.zeros(6), np.zeros(6))

    def run(scale):
        q_hat, y, integral = q0.copy(), np.zeros(6), np.zeros(6)
        if source == "backward_difference":
            bd = BackwardDifferenceVelocity(time_step=T, cutoff_hz=100.0)
            context = bd.CreateDefaultContext()
            context.SetDiscreteState(bd.q_previous_state_index(), q0)
        forces = []
        for k in range(ticks):
            q = q0 + scale * (state0.J_inv @ xi[k])
            state = model.evaluate(q)
            if source == "observer":
                x_tilde = observer_estimation_error(state, q_hat, "linearized")
                xdot_hat = y + params.k * x_tilde
            else:
                bd.get_input_port_q_measured().FixValue(context, q)
                bd.get_input_port_opspace().FixValue(context, state)
                x_tilde = np.zeros(6)
                xdot_hat = bd.get_output_port_xdot_hat().Eval(context).copy()
                context.SetDiscreteState(
                    bd.EvalUniquePeriodicDiscreteUpdate(context))
            f_sensor_W = a[:3] * scale * s[k]
            F_S = np.concatenate([R_ST @ (state.R_WE.T @ f_sensor_W),
                                  np.zeros(3)])
            command = FM.parallel_force_motion_law(
                state, reference, xdot_hat, x_tilde, np.zeros(6), F_S, mode,
                1.0, integral, 0.0, law, X_TS, np.zeros(6))
            # the command less p̂(q), which the truth's own gravity cancels
            forces.append(command.F - state.p)
            integral = FM.force_integral_step(integral, command.e_force_T, mode,
                                              law, T)
            if source == "observer":
                q_hat, y = observer_step(
                    state, q_hat, y, command.F_observer, np.zeros(6), params.k,
                    params.k_i, T, integrator=integrator, kind="linearized",
                    x_tilde=x_tilde)
        return np.array(forces)

    from_law = run(1.0) - run(0.0)
    c = np.zeros(controller.A.shape[0])
    linear = []
    for k in range(ticks):
        m = np.concatenate([xi[k], np.zeros(6), [s[k]]])
        linear.append(controller.C @ c + controller.D @ m)
        c = controller.A @ c + controller.B @ m
    assert np.max(np.abs(from_law)) > 0.1  # [N]: the terms are exercised
    np.testing.assert_allclose(np.array(linear), from_law, rtol=0,
                               atol=2e-5 * np.max(np.abs(from_law)))


# --- the thesis task ----------------------------------------------------------

def test_feedforward_names_old_and_new():
    for name, sign in (("cancel_contact", -1.0), ("minus_f_sensor", -1.0),
                       ("none", 0.0), ("double_contact", 1.0),
                       ("plus_f_sensor", 1.0)):
        assert FL.feedforward_sign(name) == sign
    assert FL.observer_force_name("motion") == "motion_only"
    with pytest.raises(ValueError, match="sensor_feedforward = 'plus'"):
        FL.feedforward_sign("plus")


def test_cancelling_the_contact_is_the_only_stable_feedforward(thesis_task):
    """ρ(+1) > ρ(0) > 1 > ρ(−1), for every arm model; the arm constrained to
    the force axis with the true velocity is the first, simpler linear
    model (1.30 / 1.15 / 0.96)."""
    for axes in ("translation", "force_axis"):
        radii = [FL.spectral_radius(thesis_task.replace(
            arm_axes=axes, sensor_feedforward_sign=sign), "force_motion")
            for sign in (1.0, 0.0, -1.0)]
        assert radii[0] > radii[1] > 1.0 > radii[2]
    radii = [FL.spectral_radius(thesis_task.replace(
        arm_axes="force_axis", observer_model="ideal",
        sensor_feedforward_sign=sign), "force_motion")
        for sign in (1.0, 0.0, -1.0)]
    np.testing.assert_allclose(radii, [1.30, 1.15, 0.96], atol=0.01)
    # +1 stays unstable without any force gain
    assert FL.spectral_radius(thesis_task.replace(
        sensor_feedforward_sign=1.0, force_k_p=[0.0] * 6,
        force_k_i=[0.0] * 6), "force_motion") > 1.0


@pytest.mark.parametrize("gain, axes", [("force_k_p", "translation"),
                                        ("force_k_i", "translation"),
                                        ("damping_gain_per_s", "force_axis")])
def test_margins_bracket_the_stability_boundary(thesis_task, gain, axes):
    params = thesis_task.replace(arm_axes=axes)
    mode = FL.MARGIN_GAINS[gain]
    up, down = FL.gain_margin(params, gain)
    assert 1.0 < up < FL.MAX_MARGIN and down == math.inf
    assert FL.spectral_radius(params.scaled(gain, 0.95 * up), mode) < 1.0
    assert FL.spectral_radius(params.scaled(gain, 1.05 * up), mode) > 1.0
    assert FL.spectral_radius(params.scaled(gain, 0.01), mode) < 1.0


def test_thesis_task_figures(thesis_task):
    """The numbers the issue note quotes (the corrected controller, the
    default model): K_pf's limit ×2.23, K_if's ×11.7; damping control's
    contact mode (~150 Hz) undamped through the delay, unstable with the
    observer whichever the damping law, stable (K_d ×24–26) as Drake's
    implicit contact steps the plant; K_pf's limit ×2.32 at the scenario's
    0.0625 ms and ×2.64 at 0.25 ms: the coarser implicit step adds margin
    (numerical damping), toward the exact ×2.23 as the step shrinks."""
    analysis = FL.analyse_force_loop(thesis_task)
    force = analysis.modes["force_motion"]
    assert force.stable
    assert force.margins["force_k_p"][0] == pytest.approx(2.23, abs=0.02)
    assert force.margins["force_k_i"][0] == pytest.approx(11.7, abs=0.1)
    assert 1.0 < force.quantization_rms_contact_force_N < 5.0
    for law in FL.DAMPING_LAWS:
        params = thesis_task.replace(damping_law=law)
        damping = FL.analyse_mode(params, "damping", margins=False)
        assert 1.0 < damping.spectral_radius < 1.02
        assert 140.0 < damping.dominant.frequency_hz < 170.0
        assert abs(damping.dominant.damping_ratio) < 0.02
        drake = params.replace(plant_discretization="drake")
        assert FL.gain_margin(drake, "damping_gain_per_s")[0] > 20.0
    drake = thesis_task.replace(plant_discretization="drake")
    assert drake.plant_time_step_s == pytest.approx(6.25e-5)
    assert FL.gain_margin(drake, "force_k_p")[0] == pytest.approx(2.32,
                                                                  abs=0.03)
    coarse = drake.replace(plant_time_step_s=2.5e-4)
    assert FL.gain_margin(coarse, "force_k_p")[0] == pytest.approx(2.64,
                                                                   abs=0.03)


def test_recommended_gains_have_the_margin(thesis_task):
    params = thesis_task.replace(arm_axes="force_axis")
    recommendation = FL.recommend_force_gains(params)
    assert not recommendation.met["force_k_p"]
    assert recommendation.met["force_k_i"]
    assert recommendation.gains["force_k_p"] < 0.05
    assert recommendation.gains["force_k_i"] == 2.0
    for up, down in recommendation.margins.values():
        assert up >= 2.0 - 1e-3 and down >= 2.0
    assert any("K_pf" in note for note in recommendation.notes)


def test_scenarios_without_the_force_loop_are_rejected():
    with pytest.raises(ValueError, match="ForceMotionController"):
        FL.force_loop_parameters(load_scenario("ch3_oc"))
    with pytest.raises(ValueError, match=r"station\.surface\.enabled"):
        FL.force_loop_parameters(load_scenario(
            SCENARIO, ["station.surface.enabled=false"]))


# --- the command ----------------------------------------------------------------

def _stability(capsys, *args):
    code = cli.main(["stability", SCENARIO, *args]
                    + [f"--set={item}" for item in corrected_overrides()])
    return code, capsys.readouterr()


def test_stability_command_prints_the_force_loop(capsys):
    code, captured = _stability(capsys)
    assert code == 0, captured.err
    out = captured.out
    for words in ("T 1 ms", "command delay 1 ms", "Λ_zz 14.1", "tool 0.5 kg",
                  "sensor k 2e+07 N/m", "contact k 1e+07 N/m", "σ_Fz 0.1",
                  "K_pf 0.05", "K_if 2", "K_d 100", "feed-forward -1",
                  "velocity source observer", "margins (×up / ×down): K_pf ×"):
        assert words in out, words
    radius = float(re.search(r"force_motion: spectral radius ([0-9.]+)",
                             out).group(1))
    assert radius < 1.0
    assert re.search(r"unstable: spectral radius [0-9.]+ > 1 in damping", out)


def test_stability_command_names_the_unstable_feedforward(capsys):
    code, captured = _stability(
        capsys, f"--set=controller.sensor_feedforward={_option(1.0)}",
        "--recommend")
    assert code == 0
    match = re.search(r"unstable: spectral radius ([0-9.]+) > 1 in force_motion",
                      captured.out)
    assert match and float(match.group(1)) > 1.3
    assert "recommended for ≥ 2× margins" in captured.out


def test_stability_of_a_scenario_without_force_control_is_bad_input(capsys):
    code = cli.main(["stability", "ch3_oc"])
    captured = capsys.readouterr()
    assert code == cli.EXIT_BAD_INPUT
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "ForceMotionController" in lines[0]
    assert captured.out == ""


# --- the simulation -----------------------------------------------------------

def _contact_after_impact(result):
    """(fraction in contact, std [N]) of the true normal force at the plant
    rate, from 1 s after the impact."""
    times, f = result.logs.get("cheat.f_contact_W.plant_rate",
                               result.logs["cheat.f_contact_W"])
    f_z = f[2]
    touching = np.flatnonzero(np.abs(f_z) > 0.5)
    assert touching.size, "the tool never touched the surface"
    after = times >= times[touching[0]] + 1.0
    return float(np.mean(np.abs(f_z[after]) > 0.5)), float(np.std(f_z[after]))


@pytest.mark.slow
def test_simulated_contact_follows_the_predicted_K_pf_limit(thesis_task):
    """K_pf at half the analysis' limit holds the contact of ch8_oc_damping;
    at twice the limit the contact is lost (2.5 s runs, judged at the plant
    rate from 1 s after the impact). Measured: 0.5× (0.056 /kg): in contact
    100 %, std 3.2 N; 2× (0.22 /kg): in contact 9–10 %, std 35 N, 26–29
    losses."""
    up, _ = FL.gain_margin(thesis_task, "force_k_p")
    K_pf_limit = 0.05 * up
    figures = {}
    for factor in (0.5, 2.0):
        K_pf = factor * K_pf_limit
        scenario = load_scenario(SCENARIO, corrected_overrides() + [
            "duration_s=2.5", "metrics.error_window_s=[1.0, -1.0]",
            f"controller.force_k_p=[{K_pf}, {K_pf}, {K_pf}, 0, 0, 0]"])
        result = runner.run(scenario, name=f"K_pf x{factor}")
        figures[factor] = (result.metrics["status"],
                           *_contact_after_impact(result))
    status, fraction, std = figures[0.5]
    assert status == "ok" and fraction >= 0.9 and std < 10.0, figures
    status, fraction, std = figures[2.0]
    assert status != "ok" or fraction < 0.9, figures


def test_orientation_observer_limit_brackets_the_wrist_mode(thesis_task):
    """Below the limit the six-axis loop is unstable at the wrist's observer
    mode (tens of Hz), above it stable; the translation model has no such
    limit (its orientation is held)."""
    limit = FL.orientation_observer_gain_limit(thesis_task)
    k = np.array(thesis_task.k, dtype=float)
    assert 32.0 < limit[0] < 64.0, limit   # the thesis' k_φ = 32 is below
    six = thesis_task.replace(arm_axes="all")
    for factor, stable in ((0.98, False), (1.02, True)):
        gains = k.copy()
        gains[3:] = limit * factor
        A = FL.closed_loop(six.replace(k=gains), FL.FORCE_MOTION).A
        poles = np.linalg.eigvals(A)
        assert (np.max(np.abs(poles)) < 1.0) == stable, factor
        if not stable:
            worst = FL.pole_mode(poles[np.argmax(np.abs(poles))], T)
            assert 10.0 < worst.frequency_hz < 60.0, worst
    assert FL.orientation_observer_gain_limit(
        thesis_task.replace(velocity_source="backward_difference",
                            filter_cutoff_hz=100.0)) is None


@pytest.mark.slow
def test_simulated_frictionless_arm_follows_the_wrist_observer_limit(
        thesis_task):
    """Without joint friction (station.friction.preset none), ch8_oc_damping
    with the orientation observer gain k_φ at 0.75x the analysis' limit
    diverges; at 1.5x it holds the contact (4 s runs). Measured: 0.75x
    (31.8 /s, ~ the thesis' 32) unstable at ~2.3 s; 1.5x (63.6 /s) ok, in
    contact 99 %."""
    limit = float(FL.orientation_observer_gain_limit(thesis_task)[0])
    figures = {}
    for factor in (0.75, 1.5):
        k_phi = factor * limit
        scenario = load_scenario(SCENARIO, corrected_overrides() + [
            "duration_s=4.0", "metrics.error_window_s=[1.0, -1.0]",
            "station.friction.preset=none",
            f"controller.k=[108, 108, 108, {k_phi}, {k_phi}, {k_phi}]"])
        result = runner.run(scenario, name=f"k_phi x{factor}")
        status = result.metrics["status"]
        figures[factor] = ((status, *_contact_after_impact(result))
                           if status == "ok" else (status,))
    assert figures[0.75][0] != "ok" or figures[0.75][1] < 0.9, figures
    status, fraction, std = figures[1.5]
    assert status == "ok" and fraction >= 0.9 and std < 10.0, figures
