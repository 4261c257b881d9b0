"""The adaptive loops of chapters 5-7 (drake_osc.run.adaptive): configuration,
wiring, and closed-loop friction compensation on the simulated PUMA 560; the
runner's friction metrics.

The closed-loop runs use the exact rigid-body model (uncertainty off) and the
Stribeck truth friction (preset "thesis", Table 5.2, with stiction), the
thesis' gains and K_ad, 10 s of the 0.2 Hz circle (the start ramp is over by
~4 s), errors over the last 3 s (2/3 of a circle). After ~6 s of adaptation
the compensated loops' max errors are 5-20x smaller than their twins'.
ch5_no_compensation serves as the twin of ch. 5 and ch. 7: with the adapter
disabled the two are the same simulation (same gains (5.55) = (7.45)).
Logging at 10 ms keeps the metrics cheap.
"""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

from drake_osc.thesis.presets import (FILTERED_K, FILTERED_K_AD, THESIS_K_AD,
                                     thesis_adaptive_observer_controller,
                                     thesis_filtered_adaptive_controller)
from drake_osc.run.adaptive import (
    AdaptiveObserverController,
    FilteredAdaptiveController,
    add_adaptive_observer_controller,
    add_filtered_adaptive_controller,
)
from drake_osc.systems.filtered_controller import FilteredVelocityAdaptiveController
from drake_osc.systems.friction_adapter import FrictionAdapter
from drake_osc.systems.reference_source import REFERENCE_PORTS, TaskReferenceSource
from drake_osc.run.registry import controller_kinds
from drake_osc.run.runner import run, theta_hat_variation
from drake_osc.run.scenario import (
    Scenario,
    ScenarioError,
    build_closed_loop,
    load_scenario,
)

SCENARIOS = {"ch5_adaptive": "observed", "ch5_no_compensation": "observed",
             "ch6_adaptive": "filtered", "ch6_no_compensation": "filtered",
             "ch7_adaptive": "desired", "ch7_no_compensation": "desired"}
DURATION = 10.0
WINDOW_START = 7.0
SHORT_RUN = [f"duration_s={DURATION}", f"metrics.error_window_s=[{WINDOW_START}, -1]",
             "station.uncertainty.random_relative=0.0", "log_period_s=0.01"]


# --- configuration --------------------------------------------------------------

def test_the_scenario_registry_knows_both_loops():
    assert controller_kinds()[AdaptiveObserverController] is \
        add_adaptive_observer_controller
    assert controller_kinds()[FilteredAdaptiveController] is \
        add_filtered_adaptive_controller


@pytest.mark.parametrize("name,law", SCENARIOS.items())
def test_scenarios_hold_the_thesis_setups(name, law):
    scenario = load_scenario(name)
    controller = scenario.controller
    assert controller.friction.law == law
    assert controller.friction.enabled == name.endswith("_adaptive")
    assert controller.friction.decay == 1.0                  # Secs. 5.5, 6.4, 7.5
    assert controller.friction.theta_hat_initial == [0.0] * 18
    assert scenario.trajectory.frequency_hz == 0.2           # (5.54), (6.18), (7.44)
    assert scenario.trajectory.amplitude_m == 0.05 and scenario.trajectory.axes == "xyz"
    assert scenario.station.friction.preset == "thesis"
    assert scenario.station.uncertainty.random_relative == 0.1
    assert scenario.station.uncertainty.seed == 2007
    assert scenario.station.payload.mass_kg == 0.0
    if law == "filtered":
        expected = thesis_filtered_adaptive_controller(
            enabled=controller.friction.enabled)
        assert scenario.duration_s == 90.0
    else:
        expected = thesis_adaptive_observer_controller(
            law, enabled=controller.friction.enabled)
        assert scenario.duration_s == 120.0
    assert controller == expected                           # (5.55)/(6.19)/(7.45)
    assert controller.friction.K_ad == {"observed": [500.0], "desired": [100.0],
                                        "filtered": [100.0]}[law]
    assert controller.friction.K_ad == [
        FILTERED_K_AD if law == "filtered" else THESIS_K_AD[law]]


def _adaptive(**fields):
    return dc.replace(thesis_adaptive_observer_controller("observed"), **fields)


def _filtered(**fields):
    return dc.replace(thesis_filtered_adaptive_controller(), **fields)


@pytest.mark.parametrize("config,match", [
    (AdaptiveObserverController(), r"controller\.k_nd is missing: 6 gains"),
    (FilteredAdaptiveController(), r"controller\.k is missing"),
    (_adaptive(friction=None), r"controller\.friction = None; allowed"),
    (_adaptive(k_s=[1.0] * 5),
     r"controller\.k_s = \[1.0, 1.0, 1.0, 1.0, 1.0\] has 5 values: allowed 6"),
    (_adaptive(integrator="rk5"),
     r"controller\.integrator = 'rk5': allowed 'rk4', 'euler'"),
    (_adaptive(friction=thesis_filtered_adaptive_controller().friction),
     r"controller.friction.law = 'filtered' is not allowed in "
     r"!AdaptiveObserverController"),
    (_filtered(friction=thesis_adaptive_observer_controller(
        "observed").friction), r"controller.friction.law = 'observed'"),
    (_filtered(k=0.0),
     r"controller\.k = 0.0: allowed one finite number > 0"),
    (_filtered(K_f=[30.0] * 6),
     r"controller.friction.K_f = .* differs from controller.K_f"),
    (_filtered(K_f=[30.0] * 5),
     r"controller\.K_f = \[30.0(, 30.0){4}\] has 5 values: allowed 6"),
    (_filtered(filter_cutoff_hz=600.0),
     r"controller\.filter_cutoff_hz = 600.0: allowed one finite number > 0 "
     r"and < 500"),
])
def test_bad_configs_name_the_field(config, match):
    with pytest.raises(ValueError, match=match):
        config.validate()


def test_friction_errors_carry_the_yaml_path():
    config = thesis_adaptive_observer_controller("observed")
    config.friction.K_ad = [1.0, 2.0]
    with pytest.raises(ValueError, match=r"^controller.friction: "
                                         r"FrictionAdaptationConfig\.K_ad = "
                                         r"\[1.0, 2.0\] has 2 values"):
        config.validate()


def test_yaml_is_strict_and_overrides_reach_the_adapter():
    with pytest.raises(RuntimeError, match="K_adapt"):
        yaml_load_typed(schema=AdaptiveObserverController,
                        data="friction: {K_adapt: [1]}")
    config = yaml_load_typed(schema=AdaptiveObserverController,
                             data="friction: {law: desired, K_ad: [100]}")
    assert config.friction.law == "desired" and config.k_s is None  # no default
    scenario = load_scenario("ch7_adaptive", ["controller.friction.K_ad=[500]"])
    assert scenario.controller.friction.K_ad == [500.0]
    with pytest.raises(ScenarioError, match="differs from controller.K_f"):
        load_scenario("ch6_adaptive",
                      ["controller.K_f=[30, 30, 30, 30, 30, 30]"]).validate()


# --- wiring ---------------------------------------------------------------------

def _source(loop, system_name, input_name):
    """(system name, output port name) that feeds system_name.input_name."""
    system = loop.systems[system_name]
    port = system.GetInputPort(input_name)
    source, index = loop.diagram.connection_map()[(system, port.get_index())]
    return source.get_name(), source.get_output_port(index).get_name()


@pytest.mark.parametrize("name", ["ch5_adaptive", "ch7_adaptive"])
def test_observer_loop_wiring(name):
    loop = build_closed_loop(load_scenario(name))  # Build(): no algebraic loop
    systems = loop.systems
    adapter = systems["friction_adapter"]
    assert isinstance(adapter, FrictionAdapter)
    assert adapter.law() == SCENARIOS[name]
    assert adapter.adaptation_gains()[0] == {"ch5_adaptive": 500.0,
                                             "ch7_adaptive": 100.0}[name]
    for system_name in ("opspace", "task_reference", "observer", "controller",
                        "friction_adapter"):
        assert loop.diagram.GetSubsystemByName(system_name) is systems[system_name]
    assert isinstance(systems["task_reference"], TaskReferenceSource)
    # One reference for the controller and (law desired) the adapter's xd_d.
    for port in REFERENCE_PORTS:
        assert _source(loop, "controller", port) == ("task_reference", port)
    assert [p for p in REFERENCE_PORTS if adapter.HasInputPort(p)] == (
        ["xdot_d"] if SCENARIOS[name] == "desired" else [])
    if adapter.HasInputPort("xdot_d"):
        assert _source(loop, "friction_adapter", "xdot_d") == ("task_reference",
                                                               "xdot_d")
    assert _source(loop, "friction_adapter", "q_measured") == ("station",
                                                               "q_measured")
    assert _source(loop, "friction_adapter", "opspace") == ("opspace", "opspace")
    assert _source(loop, "friction_adapter", "qdot_hat") == ("observer",
                                                             "qdot_hat")
    assert _source(loop, "observer", "f_hat") == ("friction_adapter", "f_hat")
    assert _source(loop, "controller", "f_hat") == ("friction_adapter", "f_hat")
    assert _source(loop, "observer", "F_command") == ("controller", "F_command")
    assert systems["velocity_estimate"] == "observer.qdot_hat"
    assert systems["friction_parameter_estimate"] == "friction_adapter.theta_hat"
    assert systems["friction_torque_estimate"] == "friction_adapter.tau_f_hat"
    assert set(systems["logged_outputs"]["friction_adapter"]) >= {"theta_hat",
                                                                 "tau_f_hat"}
    assert "friction_adapter.theta_hat" in loop.loggers
    assert "observer.qdot_hat" in loop.loggers


def test_filtered_loop_wiring():
    loop = build_closed_loop(load_scenario("ch6_adaptive"))
    systems = loop.systems
    controller = systems["controller"]
    adapter = systems["friction_adapter"]
    assert isinstance(controller, FilteredVelocityAdaptiveController)
    assert adapter.law() == "filtered" and "observer" not in systems
    np.testing.assert_array_equal(controller.gains()["K_f"], adapter.config().K_f)
    assert controller.gains()["k"] == FILTERED_K == 50.0
    assert systems["backward_difference"].cutoff_hz() == 100.0
    assert _source(loop, "controller", "xdot_hat") == ("backward_difference",
                                                       "xdot_hat")
    assert _source(loop, "controller", "f_hat") == ("friction_adapter", "f_hat")
    assert _source(loop, "friction_adapter", "qdot_filtered") == (
        "backward_difference", "qdot_filtered")
    # The controller's e, r and the adapter's r (6.4) use one reference.
    for port in REFERENCE_PORTS:
        assert _source(loop, "controller", port) == ("task_reference", port)
    for port in ("X_WEd", "xdot_d"):
        assert _source(loop, "friction_adapter", port) == ("task_reference",
                                                           port)
    assert not adapter.HasInputPort("xddot_d")
    assert _source(loop, "backward_difference", "q_measured") == ("station",
                                                                  "q_measured")
    station = loop.parts.station.diagram
    source, index = loop.diagram.connection_map()[
        (station, station.GetInputPort("actuation").get_index())]
    assert (source.get_name(), source.get_output_port(index).get_name()) == (
        "controller", "actuation")
    assert systems["velocity_estimate"] == "backward_difference.qdot_filtered"
    for key in ("friction_adapter.theta_hat", "friction_adapter.tau_f_hat",
                "controller.filtered_tracking_error"):
        assert key in loop.loggers


def test_disabled_twin_has_the_same_wiring():
    on = build_closed_loop(load_scenario("ch5_adaptive"))
    off = build_closed_loop(load_scenario("ch5_no_compensation"))
    assert set(on.systems) == set(off.systems)
    assert set(on.loggers) == set(off.loggers)


# --- closed loop: compensation reduces the tracking errors -------------------

@pytest.fixture(scope="module")
def short_runs():
    """10 s of each adaptive loop and its twin, exact model, Stribeck truth."""
    names = ["ch5_adaptive", "ch7_adaptive", "ch5_no_compensation",
             "ch6_adaptive", "ch6_no_compensation"]
    return {name: run(load_scenario(name, SHORT_RUN), name=name) for name in names}


def _max_errors(result):
    m = result.metrics
    assert m["status"] == "ok", m["message"]
    return np.array(m["max_abs_position_error_mm"]
                    + m["max_abs_orientation_error_deg"])


@pytest.mark.parametrize("adaptive,twin", [
    ("ch5_adaptive", "ch5_no_compensation"),
    ("ch7_adaptive", "ch5_no_compensation"),
    ("ch6_adaptive", "ch6_no_compensation")])
def test_compensation_reduces_the_max_tracking_errors(short_runs, adaptive, twin):
    with_f, without = _max_errors(short_runs[adaptive]), _max_errors(short_runs[twin])
    assert np.all(with_f < without), (with_f, without)
    # Position: what joint friction mostly costs here (0.9-3.3 mm without).
    assert np.all(with_f[:3] < 0.5 * without[:3]), (with_f, without)
    # The estimate explains most of the true friction torque on the big joints.
    error = np.asarray(short_runs[adaptive].metrics["friction_estimate_rms_error_Nm"])
    friction = np.asarray(short_runs[adaptive].metrics["friction_torque_rms_Nm"])
    assert np.all(error[:3] < 0.5 * friction[:3]), (error, friction)


def test_metrics_report_theta_hat_against_theta_true(short_runs):
    result = short_runs["ch5_adaptive"]
    m = result.metrics
    true, hat = m["friction_theta_true"], m["friction_theta_hat"]
    for key in ("viscous_Nms_per_rad", "coulomb_Nm", "static_Nm"):
        assert len(true[key]) == 6 and len(hat[key]) == 6
    theta_log = result.logs["friction_adapter.theta_hat"][1]
    np.testing.assert_array_equal(
        np.concatenate([hat["viscous_Nms_per_rad"], hat["coulomb_Nm"],
                        hat["static_Nm"]]), theta_log[:, -1])
    assert hat["time_s"] == pytest.approx(DURATION, abs=0.011)
    assert true["coulomb_Nm"] == [4.9, 4.8, 3.0, 1.0, 0.6, 1.2]  # Table 5.2
    # Joints 1-3 move most: their identifiable dry-friction level
    # τ_cou + τ_sti is within 30 % of the truth after 10 s.
    dry_hat = np.add(hat["coulomb_Nm"], hat["static_Nm"])[:3]
    dry_true = np.add(true["coulomb_Nm"], true["static_Nm"])[:3]
    np.testing.assert_allclose(dry_hat, dry_true, rtol=0.3)
    smoothness = m["theta_hat_smoothness"]
    assert smoothness["measure"].startswith("excess total variation per second")
    assert smoothness["window_s"][0] == pytest.approx(WINDOW_START, abs=0.011)


def test_the_disabled_twin_keeps_theta_hat_zero(short_runs):
    m = short_runs["ch6_no_compensation"].metrics
    for key in ("viscous_Nms_per_rad", "coulomb_Nm", "static_Nm"):
        assert m["friction_theta_hat"][key] == [0.0] * 6
        assert m["theta_hat_smoothness"]["excess_variation_per_s"][key] == [0.0] * 6
    # With f_hat = 0 the estimate's error is the whole friction torque.
    np.testing.assert_allclose(m["friction_estimate_rms_error_Nm"],
                               m["friction_torque_rms_Nm"], rtol=1e-12)
    np.testing.assert_array_equal(
        short_runs["ch6_no_compensation"].logs["friction_adapter.f_hat"][1], 0.0)


def test_theta_hat_variation_is_zero_for_monotone_and_counts_back_and_forth():
    t = np.linspace(0.0, 2.0, 201)
    ramp = np.vstack([3.0 * t, -t])              # monotone: no excess
    total, excess = theta_hat_variation(t, ramp, np.ones_like(t, dtype=bool))
    np.testing.assert_allclose(total, [3.0, 1.0])
    np.testing.assert_allclose(excess, [0.0, 0.0], atol=1e-12)
    zigzag = np.vstack([np.where(np.arange(t.size) % 2, 0.1, 0.0)])
    total, excess = theta_hat_variation(t, zigzag, np.ones_like(t, dtype=bool))
    np.testing.assert_allclose(total, [200 * 0.1 / 2.0])  # 200 steps of 0.1 in 2 s
    np.testing.assert_allclose(excess, total)              # net change 0
    assert theta_hat_variation(t, ramp, t < 0) == (None, None)


def test_a_scenario_object_builds_without_yaml():
    scenario = Scenario(duration_s=0.01,
                        controller=thesis_filtered_adaptive_controller())
    scenario.validate()
    loop = build_closed_loop(scenario)
    assert loop.diagram.GetSubsystemByName("friction_adapter").law() == "filtered"
