"""The velocity sources beside the observer: KalmanVelocity (steady-state Kalman
filter, constant acceleration per joint) and LevantDifferentiator (Levant's
second-order robust exact differentiator), which see only the encoder
samples, and ModelBasedKalmanVelocity (nominal dynamics + applied force,
friction unmodelled). Layers: (a) ports and feedthrough, (b) one tick against
the formula written out here, (c) a sinusoid through the PUMA's encoder
quantization with a bound derived here,
(d) a 2 s closed loop of ch4_roc with each kind of front_end.VELOCITY_SOURCES."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_osc.run import runner
from drake_osc.run.scenario import load_scenario
from drake_osc.run.front_end import VELOCITY_SOURCES
from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.station import puma560
from drake_osc.station.builder import DEFAULT_INITIAL_Q, make_control_plant
from drake_osc.station.sensors import quantize
from drake_osc.systems.kalman_velocity import KalmanVelocity
from drake_osc.systems.levant_differentiator import LevantDifferentiator
from drake_osc.systems.model_based_kalman import ModelBasedKalmanVelocity

T = 1e-3
Q0 = np.array(DEFAULT_INITIAL_Q)
COUNTS = np.abs(puma560.ENCODER_COUNTS_PER_DEGREE) * 180.0 / np.pi  # 1/rad
DELTA = 1.0 / COUNTS  # one count [rad]
S = np.arange(18, dtype=float).reshape(3, 6) * 1e-3 + np.concatenate(
    [Q0, np.zeros(12)]).reshape(3, 6)  # a generic state [q; q̇; q̈]
Q_K = Q0 + np.array([3.0, -2.0, 1.0, 4.0, -5.0, 2.0]) * 1e-4  # a sample


def kalman():
    return KalmanVelocity(time_step=T, counts_per_radian=COUNTS)


def levant(lipschitz=200.0):
    return LevantDifferentiator(time_step=T, lipschitz=lipschitz)


@pytest.fixture(scope="module")
def opspace_state():
    plant, handles = make_control_plant()
    return OperationalSpaceModel(plant, handles.tool_tip_frame).evaluate(Q_K)


def _context(system, opspace_state, s=S):
    context = system.CreateDefaultContext()
    system.get_input_port_q_measured().FixValue(context, Q_K)
    system.get_input_port_opspace().FixValue(context, opspace_state)
    context.SetDiscreteState(system.state_index(), s.ravel())
    return context


# (a) ports and feedthrough ------------------------------------------------
@pytest.mark.parametrize("make, q_feedthrough", [(kalman, True),
                                                 (levant, False)])
def test_ports_and_feedthrough(make, q_feedthrough):
    system = make()
    inputs = [system.get_input_port(i).get_name()
              for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name()
               for i in range(system.num_output_ports())]
    assert inputs == ["q_measured", "opspace"]
    assert outputs == ["qdot_hat", "xdot_hat", "x_tilde"]
    q = system.GetInputPort("q_measured").get_index()
    opspace = system.GetInputPort("opspace").get_index()
    qdot = system.GetOutputPort("qdot_hat").get_index()
    xdot = system.GetOutputPort("xdot_hat").get_index()
    x_tilde = system.GetOutputPort("x_tilde").get_index()
    assert system.HasDirectFeedthrough(q, qdot) == q_feedthrough
    assert not system.HasDirectFeedthrough(opspace, qdot)
    assert system.HasDirectFeedthrough(opspace, xdot)  # J(q_k)
    assert not system.HasDirectFeedthrough(q, x_tilde)
    assert not system.HasDirectFeedthrough(opspace, x_tilde)


@pytest.mark.parametrize("make, kwargs, match", [
    (KalmanVelocity, dict(time_step=T, counts_per_radian=COUNTS[:5]),
     r"KalmanVelocity\.counts_per_radian = .* has 5 values: allowed 6"),
    (KalmanVelocity, dict(time_step=T, counts_per_radian=COUNTS,
                          acceleration_scale=-1.0),
     r"KalmanVelocity\.acceleration_scale\[0\] = -1\.0"),
    (KalmanVelocity, dict(time_step=T, counts_per_radian=COUNTS,
                          acceleration_time=float("nan")),
     r"KalmanVelocity\.acceleration_time = nan: allowed one finite number > 0"),
    (KalmanVelocity, dict(time_step=T, counts_per_radian=COUNTS,
                          noise_std_counts=-0.5),
     r"KalmanVelocity\.noise_std_counts = -0\.5"),
    (LevantDifferentiator, dict(time_step=T, lipschitz=0.0),
     r"LevantDifferentiator\.lipschitz\[0\] = 0\.0"),
    (LevantDifferentiator, dict(time_step=0.0),
     r"LevantDifferentiator\.time_step = 0\.0: allowed one finite number > 0"),
])
def test_rejects_bad_parameters(make, kwargs, match):
    with pytest.raises(ValueError, match=match):
        make(**kwargs)


# (b) one tick against the written-out formula ------------------------------
def _riccati_limit_gain(A, C, Qw, r, steps=3000):
    """The Kalman gain of the time-varying Riccati recursion, run to its
    limit: K = PCᵀ/(CPCᵀ + r), P ← A(P − KCP)Aᵀ + Q, from P = diag(r, 1, …)."""
    P = np.diag([r] + [10.0 ** i for i in range(A.shape[0] - 1)])
    for _ in range(steps):
        K = P @ C.T / (C @ P @ C.T + r)
        P = A @ (P - K @ C @ P) @ A.T + Qw
    return K.ravel()


def test_kalman_gain_solves_the_filter_riccati_equation():
    system = kalman()
    a, tau = 2.0, 0.01
    q = a * a / tau  # white-jerk spectral density, the tuning rule
    A = np.array([[1, T, T * T / 2], [0, 1, T], [0, 0, 1]])
    C = np.array([[1.0, 0, 0]])
    Qw = q * np.array([[T**5 / 20, T**4 / 8, T**3 / 6],
                       [T**4 / 8, T**3 / 3, T**2 / 2],
                       [T**3 / 6, T**2 / 2, T]])
    for j in range(6):
        r = DELTA[j] ** 2 / 12
        assert system.measurement_variance()[j] == pytest.approx(r, rel=1e-12)
        np.testing.assert_allclose(system.gain()[:, j],
                                   _riccati_limit_gain(A, C, Qw, r), rtol=1e-6)


def test_kalman_one_tick(opspace_state):
    system = kalman()
    context = _context(system, opspace_state)
    K = system.gain()
    q_prior, qd_prior, qdd_prior = S
    innovation = Q_K - q_prior
    q_post = q_prior + K[0] * innovation
    qd_post = qd_prior + K[1] * innovation
    qdd_post = qdd_prior + K[2] * innovation
    np.testing.assert_allclose(
        system.GetOutputPort("qdot_hat").Eval(context), qd_post, rtol=1e-12)
    np.testing.assert_allclose(
        system.GetOutputPort("xdot_hat").Eval(context),
        opspace_state.J @ qd_post, rtol=1e-12)
    np.testing.assert_array_equal(
        system.GetOutputPort("x_tilde").Eval(context), np.zeros(6))
    next_state = system.EvalUniquePeriodicDiscreteUpdate(context).value()
    np.testing.assert_allclose(next_state, np.concatenate([
        q_post + T * qd_post + T * T / 2 * qdd_post, qd_post + T * qdd_post,
        qdd_post]), rtol=1e-12, atol=1e-15)


def test_levant_one_tick(opspace_state):
    L = np.array([200.0, 300.0, 400.0, 500.0, 600.0, 700.0])
    system = levant(L)
    context = _context(system, opspace_state)
    z0, z1, z2 = S
    np.testing.assert_array_equal(
        system.GetOutputPort("qdot_hat").Eval(context), z1)
    np.testing.assert_allclose(system.GetOutputPort("xdot_hat").Eval(context),
                               opspace_state.J @ z1, rtol=1e-12)
    e = z0 - Q_K
    v0 = -2.0 * L ** (1 / 3) * np.abs(e) ** (2 / 3) * np.sign(e) + z1
    v1 = (-1.5 * L ** 0.5 * np.abs(z1 - v0) ** 0.5 * np.sign(z1 - v0) + z2)
    v2 = -1.1 * L * np.sign(z2 - v1)
    next_state = system.EvalUniquePeriodicDiscreteUpdate(context).value()
    np.testing.assert_allclose(next_state, np.concatenate([
        z0 + T * v0 + T * T / 2 * z2, z1 + T * v1, z2 + T * v2]), rtol=1e-12)


def test_initial_state_is_at_rest_at_the_measurement():
    for system in (kalman(), levant()):
        context = system.CreateDefaultContext()
        system.get_input_port_q_measured().FixValue(context, Q_K)
        simulator = Simulator(system, context)
        simulator.Initialize()  # runs the initialization event, no update
        np.testing.assert_array_equal(
            simulator.get_context().get_discrete_state(
                system.state_index()).value(),
            np.concatenate([Q_K, np.zeros(12)]))


# (c) a sinusoid through the PUMA's encoders --------------------------------
AMPLITUDE, FREQUENCY = 0.1, 0.5  # rad, Hz: q̇ up to 0.31 rad/s
DURATION, SETTLE = 4.0, 1.0  # s; the error is checked after SETTLE


def _run_on_sinusoid(system):
    """(estimate, truth), (6, n) over t ≥ SETTLE, of q_j(t) = q0_j +
    A sin(ωt) rounded to the PUMA's counts, stepped tick by tick."""
    w = 2 * np.pi * FREQUENCY
    t = np.arange(int(round(DURATION / T))) * T
    q = quantize(Q0[:, None] + AMPLITUDE * np.sin(w * t), COUNTS[:, None])
    s = system.initial_state(q[:, 0])
    estimate = np.empty_like(q)
    for k in range(t.size):
        estimate[:, k] = system.estimate(s, q[:, k])
        s = system.step(s, q[:, k])
    keep = t >= SETTLE
    truth = AMPLITUDE * w * np.cos(w * t)
    return estimate[:, keep], np.broadcast_to(truth[keep], (6, keep.sum()))


def test_kalman_on_a_quantized_sinusoid_is_within_its_bound():
    # The steady-state filter is linear and time-invariant, q ↦ q̇̂, with
    # impulse response g (measured below by feeding it a unit impulse). With
    # q_k = s_k + n_k, s the sinusoid and n the rounding error, |n_k| ≤ Δ/2
    # (sensors.quantize), after the transient
    #   q̇̂_k − ṡ(t_k) = [(g * s)_k − ṡ(t_k)] + (g * n)_k,
    #   |first| ≤ A |G(e^{jωT}) − jω|       (the model's lag/gain error at ω,
    #                                        G(z) = Σ g_n z^{−n}),
    #   |second| ≤ ‖g‖₁ Δ/2                  (worst case of a bounded input).
    # The constant q0 gives no error (G(1) = 0: a constant has no velocity)
    # and the initial transient decays within SETTLE (poles |z| < 0.9).
    system = kalman()
    w = 2 * np.pi * FREQUENCY
    n = 3000
    s = system.initial_state(np.zeros(6))
    g = np.empty((6, n))
    for k in range(n):
        s_q = np.ones(6) if k == 0 else np.zeros(6)
        g[:, k] = system.estimate(s, s_q)
        s = system.step(s, s_q)
    assert np.all(np.abs(g[:, -100:]) < 1e-12)  # truncation negligible
    G = g @ np.exp(-1j * w * T * np.arange(n))
    assert np.all(np.abs(g.sum(axis=1)) < 1e-9)  # G(1) = 0
    bound = (AMPLITUDE * np.abs(G - 1j * w) + np.abs(g).sum(axis=1) * DELTA / 2)
    estimate, truth = _run_on_sinusoid(system)
    error = np.max(np.abs(estimate - truth), axis=1)
    assert np.all(error <= bound * (1 + 1e-9)), (error, bound)
    # The worst case of the rounding term dominates (‖g‖₁ Δ/2, 0.02-0.04
    # rad/s, 8-13 % of the peak velocity); the bound still says something:
    assert np.all(bound < 0.15 * AMPLITUDE * w), bound


@pytest.mark.parametrize("lipschitz", [200.0, 2000.0])
def test_levant_on_a_quantized_sinusoid_is_within_its_bound(lipschitz):
    # Levant (2003), Theorem 5: if |q⃛| ≤ L (here A ω³ = 3.1 rad/s³ ≤ L) and the
    # samples carry noise |ε| ≤ ε0 = Δ/2 (the rounding), after a finite time
    #   |z1 − q̇| ≤ μ1 L^{1/3} ε0^{2/3} + ν1 L T²
    # with constants μ1, ν1 of the gains λ only, not known in closed form.
    # The test takes μ1 = ν1 = 3 (measured here: μ1 ≈ 1.7-2.1) and checks
    # the law at two L a decade apart (the error's growth as L^{1/3}).
    w = 2 * np.pi * FREQUENCY
    assert AMPLITUDE * w ** 3 <= lipschitz
    estimate, truth = _run_on_sinusoid(levant(lipschitz))
    error = np.max(np.abs(estimate - truth), axis=1)
    bound = 3.0 * (lipschitz ** (1 / 3) * (DELTA / 2) ** (2 / 3)
                    + lipschitz * T * T)
    assert np.all(error <= bound), (error, bound)


# (d) the closed loop, every kind -------------------------------------------
@pytest.mark.parametrize("kind", VELOCITY_SOURCES)
def test_ch4_roc_runs_with_every_velocity_source(kind):
    scenario = load_scenario("ch4_roc", [
        "duration_s=2", f"controller.velocity_source={kind}"])
    result = runner.run(scenario, name=f"roc_{kind}")
    assert result.metrics["status"] == "ok", result.metrics
    assert np.all(np.isfinite(result.metrics["velocity_rms_error"]))
    key = result.loop.systems["velocity_estimate"]
    assert key in result.logs


# --- ModelBasedKalmanVelocity -------------------------------------------------
A_U = np.array([2.0, 1.5, 3.0, 5.0, 4.0, 6.0])  # unmodelled accelerations [rad/s²]
F_K = np.array([-25.0, 10.0, 55.0, -1.0, -4.0, 0.5])  # a force command [N, N m]


def model_kalman():
    return ModelBasedKalmanVelocity(time_step=T, counts_per_radian=COUNTS,
                                    unmodelled_acceleration=A_U)


def test_model_kalman_ports_and_feedthrough():
    system = model_kalman()
    assert [system.get_input_port(i).get_name()
            for i in range(system.num_input_ports())] == [
        "q_measured", "opspace", "F_command"]
    assert [system.get_output_port(i).get_name()
            for i in range(system.num_output_ports())] == [
        "qdot_hat", "xdot_hat", "x_tilde"]
    q, F = (system.GetInputPort(n).get_index() for n in ("q_measured",
                                                         "F_command"))
    for output in ("qdot_hat", "xdot_hat"):
        j = system.GetOutputPort(output).get_index()
        assert system.HasDirectFeedthrough(q, j)
        # no algebraic loop with the controller that computes F from x̂̇
        assert not system.HasDirectFeedthrough(F, j)


def test_model_kalman_gain_is_the_constant_velocity_riccati_limit():
    system = model_kalman()
    A = np.array([[1.0, T], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    for j in range(6):
        q = A_U[j] ** 2 * 0.01  # white acceleration PSD, the tuning rule
        Qw = q * np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
        r = DELTA[j] ** 2 / 12
        np.testing.assert_allclose(system.gain()[:, j],
                                   _riccati_limit_gain(A, C, Qw, r), rtol=1e-6)


def test_model_kalman_one_tick(opspace_state):
    system = model_kalman()
    s = S[:2]
    context = _context(system, opspace_state, s)
    system.get_input_port_F_command().FixValue(context, F_K)
    K = system.gain()
    innovation = Q_K - s[0]
    q_post, qd_post = s[0] + K[0] * innovation, s[1] + K[1] * innovation
    np.testing.assert_allclose(system.GetOutputPort("qdot_hat").Eval(context),
                               qd_post, rtol=1e-12)
    # The nominal dynamics from the plant itself: M q̈ + C(q, q̇)q̇ = τ_g + τ,
    # τ = JᵀF (Drake's sign of the gravity forces).
    plant, _ = make_control_plant()
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, Q_K)
    plant.SetVelocities(plant_context, qd_post)
    qdd = np.linalg.solve(plant.CalcMassMatrix(plant_context),
                          opspace_state.J.T @ F_K
                          - plant.CalcBiasTerm(plant_context)
                          + plant.CalcGravityGeneralizedForces(plant_context))
    next_state = system.EvalUniquePeriodicDiscreteUpdate(context).value()
    np.testing.assert_allclose(next_state, np.concatenate([
        q_post + T * qd_post + T * T / 2 * qdd, qd_post + T * qdd]),
        rtol=1e-9, atol=1e-12)


def test_model_kalman_on_a_quantized_sinusoid_is_within_its_bound():
    # Each joint follows q(t) = q0 + A sin(ωt), rounded to the PUMA's counts;
    # the force of each tick is the one under which the nominal model's
    # acceleration IS the true one: JᵀF_k = M(q_k)q̈(t_k) + C(q_k, q̇̂_k)q̇̂_k
    # − τ_g(q_k) (q̇̂_k the tick's own estimate, as a controller's F). Then the
    # filter is the linear constant-velocity filter with the known input
    # u_k = q̈(t_k), and per joint, with e⁻ = x − x̂⁻, x = [q, q̇], n_k the
    # rounding error (|n| ≤ Δ/2), w_k = x(t_{k+1}) − A x(t_k) − B u_k the
    # exact residual of holding q̈ over the tick (B = [T²/2, T]):
    #   e⁺_k = (I − KC) e⁻_k − K n_k,   e⁻_{k+1} = A e⁺_k + w_k,
    #   velocity error ε_k = [0 1] e⁺_k = d_k + (h * n)_k,
    # d the response to w and the initial error e⁻_0 = [q(0) − q_0, Aω]
    # (computed here by the same recursion with n = 0), h the response to a
    # unit n_0. So |ε_k − d_k| ≤ ‖h‖₁ Δ/2 at every tick, the transient too.
    from drake_osc.math.opspace import OperationalSpaceModel

    plant, handles = make_control_plant()
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    plant_context = plant.CreateDefaultContext()
    system = model_kalman()
    K = system.gain()
    w = 2 * np.pi * FREQUENCY
    n_ticks = 2000
    t = np.arange(n_ticks + 1) * T
    q_true = Q0[:, None] + AMPLITUDE * np.sin(w * t)
    qd_true = AMPLITUDE * w * np.cos(w * t)
    qdd_true = -AMPLITUDE * w * w * np.sin(w * t)
    q_meas = quantize(q_true, COUNTS[:, None])
    context = system.CreateDefaultContext()
    s = system.initial_state(q_meas[:, 0])
    error = np.empty((6, n_ticks))
    for k in range(n_ticks):
        state = model.evaluate(q_meas[:, k])
        context.SetDiscreteState(system.state_index(), s)
        system.get_input_port_q_measured().FixValue(context, q_meas[:, k])
        system.get_input_port_opspace().FixValue(context, state)
        qd_hat = system.estimate(s, q_meas[:, k])
        plant.SetPositions(plant_context, q_meas[:, k])
        plant.SetVelocities(plant_context, qd_hat)
        tau = (plant.CalcMassMatrix(plant_context) @ np.full(6, qdd_true[k])
               + plant.CalcBiasTerm(plant_context)
               - plant.CalcGravityGeneralizedForces(plant_context))
        system.get_input_port_F_command().FixValue(
            context, np.linalg.solve(state.J.T, tau))
        error[:, k] = qd_true[k] - qd_hat
        s = system.step(s, q_meas[:, k], context)
    A = np.array([[1.0, T], [0.0, 1.0]])
    B = np.array([T * T / 2, T])
    for j in range(6):
        Kj = K[:, j][:, None]
        I_KC = np.eye(2) - Kj @ np.array([[1.0, 0.0]])
        x = np.vstack([q_true[j], qd_true])
        d = np.empty(n_ticks)
        h = np.empty(n_ticks)
        e = np.array([q_true[j, 0] - q_meas[j, 0], qd_true[0]])
        e_h = -Kj.ravel()  # e⁺ after a unit n_0
        for k in range(n_ticks):
            e_post = I_KC @ e
            d[k] = e_post[1]
            h[k] = e_h[1]
            residual = x[:, k + 1] - A @ x[:, k] - B * qdd_true[k]
            e = A @ e_post + residual
            e_h = I_KC @ (A @ e_h)
        assert np.abs(h[-50:]).max() < 1e-12  # ‖h‖₁ converged
        bound = np.abs(h).sum() * DELTA[j] / 2
        deviation = np.abs(error[j] - d).max()
        assert deviation <= bound * (1 + 1e-6) + 1e-9, (j, deviation, bound)
        # After the initial transient, d is the hold residual alone (µrad/s)
        # and the rounding's worst case dominates, as for KalmanVelocity:
        assert np.abs(d[n_ticks // 2:]).max() < 1e-5
        assert bound < 0.2 * AMPLITUDE * w  # 10-16 % here


def test_the_scenario_tuning_reaches_the_kalman_and_levant_sources():
    """controller.velocity_source_tuning sets the rule a, τ of both sources:
    Levant's L = a/τ, and a Kalman gain different from the default's."""
    from drake_osc.run.scenario import build_closed_loop, load_scenario

    def source(kind, *settings):
        scenario = load_scenario("ch4_roc", [
            f"controller.velocity_source={kind}", "duration_s=0.1", *settings])
        return build_closed_loop(scenario).systems[kind]

    tuned = ("controller.velocity_source_tuning.acceleration_scale_rad_s2=4.0",
             "controller.velocity_source_tuning.acceleration_time_s=0.02")
    np.testing.assert_allclose(source("levant", *tuned).lipschitz(),
                               np.full(6, 4.0 / 0.02))
    np.testing.assert_allclose(source("levant").lipschitz(),
                               np.full(6, 2.0 / 0.01))
    default, retuned = source("kalman").gain(), source("kalman", *tuned).gain()
    assert default.shape == retuned.shape == (3, 6)
    assert not np.allclose(default, retuned)
