"""The open registries (drake_osc.run.registry): a controller kind, a
velocity source and a trajectory defined here, in a test file, are chosen by
their YAML tags in a scenario file and run; registrations are checked."""

import dataclasses as dc
import textwrap

import numpy as np
import pytest

from drake_osc.common import validation
from drake_osc.thesis import presets as thesis
from drake_osc.run import registry, runner
from drake_osc.run.front_end import (VelocitySourceConfig,
                                       add_task_space_front_end,
                                       connect_task_space_controller,
                                       velocity_source_kinds)
from drake_osc.run.scenario import ScenarioError, load_scenario
from drake_osc.math.trajectories import (CircleTrajectory, Circle,
                                         trajectory_config_type)
from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.systems.velocity_estimators import VelocityObserver


@dc.dataclass
class GentleObserverController:
    """The ch. 3 observer-controller with one gain scale (a user's kind)."""
    scale: float = 1.0

    def validate(self):
        validation.finite_real("controller.scale", self.scale, above=0.0,
                               at_most=2.0)


def add_gentle(builder, parts, config):
    front = add_task_space_front_end(
        builder, parts.station, setup=parts,
        velocity=VelocitySourceConfig(kind="doubled_observer",
                                      k=list(thesis.OC_K)))
    controller = builder.AddNamedSystem("controller", ObserverBasedController(
        time_step=parts.control_period(),
        k_s=list(config.scale * np.asarray(thesis.OC_K_S)),
        k_nd=list(config.scale * np.asarray(thesis.OC_K_ND)), k_i=[0.0] * 6))
    connect_task_space_controller(builder, front, controller)
    return {**front.systems, "controller": controller,
            "logged_outputs": {**front.logged_outputs,
                               "controller": ["F_command", "tracking_error"]},
            "velocity_estimate": front.velocity_estimate}


def add_doubled_observer(builder, setup, velocity, name):
    """The observer with twice the configured gain (a user's source)."""
    system = builder.AddNamedSystem(name, VelocityObserver(
        time_step=setup.control_period(), k=[2 * k for k in velocity.k],
        k_i=velocity.k_i))
    return system, ["xdot_hat", "qdot_hat"], "qdot_hat"


@dc.dataclass
class SmallCircle:
    """A Circle of a quarter of the amplitude (a user's trajectory)."""
    amplitude_m: float = 0.02

    def validate(self, field="trajectory"):
        validation.finite_real(f"{field}.amplitude_m", self.amplitude_m,
                               above=0.0, at_most=0.1, units="m")


class SmallCircleTrajectory(CircleTrajectory):
    def __init__(self, config, p_W0, R_W0):
        super().__init__(Circle(amplitude_m=config.amplitude_m), p_W0, R_W0)


@pytest.fixture(scope="module", autouse=True)
def registered():
    registry.register_controller("GentleObserverController",
                                 GentleObserverController, add_gentle)
    registry.register_velocity_source(
        "doubled_observer", add_doubled_observer, force_driven=True,
        validate=lambda velocity, prefix: validation.task_gains(
            f"{prefix}.k", velocity.k))
    registry.register_trajectory("SmallCircle", SmallCircle,
                                 SmallCircleTrajectory)
    yield
    # Leave the registries as the other tests expect them.
    from drake_osc.run import front_end
    from drake_osc.math import trajectories

    registry._CONTROLLERS.pop(GentleObserverController)
    front_end._VELOCITY_SOURCES.pop("doubled_observer")
    trajectories._TRAJECTORIES.pop(SmallCircle)


def _scenario_file(tmp_path, controller_yaml, trajectory_yaml):
    path = tmp_path / "mine.yaml"
    path.write_text(textwrap.dedent(f"""\
        duration_s: 1.0
        trajectory: {trajectory_yaml}
        controller: {controller_yaml}
        metrics:
          error_window_s: [0.5, -1]
        """))
    return str(path)


def test_a_registered_controller_is_chosen_by_its_tag_and_runs(tmp_path):
    scenario = load_scenario(_scenario_file(
        tmp_path, "!GentleObserverController {scale: 0.8}",
        "!SmallCircle {amplitude_m: 0.01}"))
    assert isinstance(scenario.controller, GentleObserverController)
    assert scenario.controller.scale == 0.8
    result = runner.run(scenario, name="mine")
    assert result.metrics["status"] == "ok"
    assert max(result.metrics["max_abs_position_error_mm"]) < 5.0
    assert result.loop.systems["doubled_observer"] is not None
    reference = result.loop.parts.trajectory.pose_and_derivatives(2.5)
    start = result.loop.parts.model.evaluate(result.loop.parts.q0_measured)
    radius = np.linalg.norm(reference.p_WEd - start.p_WE)
    assert 0.0 < radius <= 0.02 + 1e-9  # the 10 mm circle, not the 50 mm


def test_a_registered_kind_is_validated_by_its_own_rule(tmp_path):
    with pytest.raises(ScenarioError, match=r"controller\.scale"):
        load_scenario(_scenario_file(
            tmp_path, "!GentleObserverController {scale: 5.0}",
            "!Hold {}")).validate()


def test_an_unknown_tag_lists_the_registered_ones(tmp_path):
    with pytest.raises(ScenarioError, match="!GentleObserverController"):
        load_scenario(_scenario_file(tmp_path, "!NoSuchController {}",
                                     "!Hold {}"))


def test_a_registered_velocity_source_is_validated_by_its_own_rule():
    from drake_osc.run.front_end import VelocitySourceConfig

    with pytest.raises(ValueError, match=r"velocity\.k is missing"):
        VelocitySourceConfig(kind="doubled_observer").validate()
    VelocitySourceConfig(kind="doubled_observer", k=[1.0] * 6).validate()


def test_the_registries_list_what_was_registered():
    assert GentleObserverController in registry.controller_kinds()
    assert "doubled_observer" in velocity_source_kinds()
    assert SmallCircle in trajectory_config_type().__args__


@dc.dataclass
class NoValidate:
    value: float = 0.0


class NotADataclass:
    def validate(self):
        pass


@pytest.mark.parametrize("call, message", [
    (lambda: registry.register_controller(
        "Gentle", GentleObserverController, add_gentle), "class's name"),
    (lambda: registry.register_controller(
        "GentleObserverController", GentleObserverController, add_gentle),
     "the tag is taken"),
    (lambda: registry.register_controller("NotADataclass", NotADataclass,
                                          add_gentle), "a dataclass type"),
    (lambda: registry.register_controller(
        "NoValidate", NoValidate, add_gentle), "validate"),
    (lambda: registry.register_velocity_source(
        "doubled_observer", add_doubled_observer), "the kind is taken"),
    (lambda: registry.register_trajectory(
        "SmallCircle", SmallCircle, object), "pose_and_derivatives"),
])
def test_bad_registrations_are_refused_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()
