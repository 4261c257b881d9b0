"""Scenarios: strict YAML into dataclasses, and the closed loop they describe.

A scenario (diagrams/NAME.yaml) names the simulated robot (StationConfig), the
task trajectory, one controller and how to measure the run. Loading is strict
and reads the file once: `load_scenario` rejects unknown or mistyped keys,
and `build_closed_loop(scenario)` checks the values (`Scenario.validate()`)
before it wires station, controller and loggers in one DiagramBuilder; both
raise with a message that names the field.

The controller is a tagged union: `controller: !ReferenceIdeal {...}` etc., one
of the kinds of drake_osc.run.registry; the trajectory too:
`trajectory: !Circle {...}` (the default for an untagged mapping),
`!Waypoints {...}`, `!Hold {}` (drake_osc.math.trajectories), read in the
scenario's `task_frame` (W by default; TaskFrame: e.g. a tilted surface's
frame, in which a force/motion controller's desired force is given too).
"""

import dataclasses as dc
import glob
import os

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.common import validation
from drake_osc.common.resources import diagrams_dir
from drake_osc.common.typed_yaml import (YamlInputError, load_typed,
                                        parse_yaml_text, parse_yaml_value,
                                        read_yaml_file)
from drake_osc.run.metrics import PLANT_RATE_CONTACT_LOG
from drake_osc.run.reference_ideal import ReferenceIdeal
from drake_osc.run.registry import add_function_of, controller_config_type
from drake_osc.run.front_end import FrontEndError, task_space_setup
from drake_osc.run.wiring import LoopParts
from drake_osc.math.trajectories import (Circle, TaskFrame,
                                         trajectory_config_type)
from drake_osc.station.builder import StationConfig, build_station


# The longest run a scenario may ask for [s]: 27 simulated hours, far beyond
# any experiment here; longer values would only run for days or overflow.
MAX_DURATION_S = 1.0e5


class ScenarioError(ValueError):
    """A scenario that cannot be loaded or built; the message names the cause."""


@dc.dataclass
class MetricsConfig:
    """error_window_s: [t0, t1] over which max tracking errors are taken (t1 < 0
    means the end of the run); the thesis' tables are steady-state maxima."""
    error_window_s: list[float] = dc.field(default_factory=lambda: [5.0, -1.0])


@dc.dataclass
class Scenario:
    """One experiment: the simulated robot, the task, the controller.

    task_frame: the frame P the trajectory (and a force/motion controller's
    desired force) is given in, and the reference's turn into it
    (drake_osc.math.trajectories.TaskFrame); W by default."""
    description: str = ""
    duration_s: float = 10.0
    station: StationConfig = dc.field(default_factory=StationConfig)
    trajectory: trajectory_config_type() = dc.field(default_factory=Circle)
    task_frame: TaskFrame = dc.field(default_factory=TaskFrame)
    controller: controller_config_type() = dc.field(
        default_factory=ReferenceIdeal)
    metrics: MetricsConfig = dc.field(default_factory=MetricsConfig)
    log_period_s: float = 1e-3

    def validate(self):
        try:
            validation.finite_real("duration_s", self.duration_s, above=0.0,
                                   at_most=MAX_DURATION_S, units="s")

            window = validation.real_vector("metrics.error_window_s",
                                            self.metrics.error_window_s, 2,
                                            units="s")
            if window[1] >= 0 and window[1] <= window[0]:
                raise ScenarioError(
                    f"metrics.error_window_s = {list(window)}: expected [t0, t1] "
                    "with t1 > t0 (or t1 < 0 for the end of the run)")
            self.station.validate()
            validation.finite_real("log_period_s", self.log_period_s,
                                   at_least=self.station.plant_time_step_s,
                                   units="s, from the plant step to the duration")
            validation.finite_real(
                "duration_s", self.duration_s, at_least=self.log_period_s,
                units="s, at least log_period_s (>= the plant step): a run "
                      "logs one sample at least")
            self.trajectory.validate()
            self.task_frame.validate()
            self.controller.validate()
            self._check_gap_reachable()
        except ScenarioError:
            raise
        except ValueError as e:
            raise ScenarioError(str(e)) from e


    def _check_gap_reachable(self):
        """A surface placed gap_m below the start tip must be within the
        force/motion approach's travel (approach_max_travel_m)."""
        travel = getattr(self.controller, "approach_max_travel_m", None)
        surface = self.station.surface
        if (travel is not None and surface.enabled
                and surface.height_m is None
                and surface.gap_m >= travel):
            raise ScenarioError(
                f"station.surface.gap_m = {surface.gap_m!r}: the approach "
                f"travels at most controller.approach_max_travel_m = "
                f"{travel!r} m; allowed a gap below it")


# A force axis this far from the surface's normal is worth a word [deg].
FORCE_AXIS_TILT_NOTE_DEG = 1.0


def scenario_notes(scenario):
    """What the program will adjust or what looks unintended in a valid
    Scenario, one sentence each (the command line prints them on stderr
    before the run): an error window that starts after the run's end
    (metrics.effective_error_window), and a force/motion controller whose
    force axis (the task frame's z) is more than FORCE_AXIS_TILT_NOTE_DEG
    from the enabled surface's normal."""
    from drake_osc.run import metrics
    from drake_osc.run.force_motion import ForceMotionController
    from drake_osc.station.builder import surface_normal

    notes = []
    _, note = metrics.effective_error_window(scenario.metrics.error_window_s,
                                             scenario.duration_s)
    if note is not None:
        notes.append(f"metrics.error_window_s: {note} "
                     f"(duration_s {scenario.duration_s:g})")
    surface = scenario.station.surface
    if isinstance(scenario.controller, ForceMotionController) and \
            surface.enabled:
        normal = surface_normal(surface)
        axis = scenario.task_frame.rotation()[:, 2]
        angle = float(np.degrees(np.arccos(np.clip(normal @ axis, -1, 1))))
        if angle > FORCE_AXIS_TILT_NOTE_DEG:
            notes.append(
                f"task_frame.rpy_deg = {list(scenario.task_frame.rpy_deg)} "
                f"puts the force axis (the task frame's z) {angle:.1f}° from "
                "the surface's normal (station.surface roll_deg "
                f"{surface.roll_deg:g}, pitch_deg {surface.pitch_deg:g}): the "
                "force is controlled along that axis, not the normal")
    return notes


def scenario_names():
    """The scenarios in diagrams/, sorted."""
    return sorted(os.path.splitext(os.path.basename(p))[0]
                  for p in glob.glob(os.path.join(diagrams_dir(), "*.yaml")))


def scenario_path(name_or_file):
    """diagrams/NAME.yaml for a scenario name, or the given .yaml file."""
    if name_or_file.endswith((".yaml", ".yml")):
        if not os.path.isfile(name_or_file):
            raise ScenarioError(f"scenario file not found: {name_or_file}")
        return name_or_file
    path = os.path.join(diagrams_dir(), name_or_file + ".yaml")
    if not os.path.isfile(path):
        raise ScenarioError(
            f"unknown scenario {name_or_file!r}; known: "
            f"{', '.join(scenario_names())}")
    return path


def _apply_override(data, key, value_text):
    """Sets data[a][b]... = YAML(value_text) for key 'a.b...'; only existing keys
    of the file or of the schema may be set (checked by the typed load)."""
    node = data
    parts = key.split(".")
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = {}
            node[part] = child
        if not isinstance(child, dict):
            raise ScenarioError(f"--set {key}: {part!r} is not a mapping")
        node = child
    node[parts[-1]] = parse_yaml_value(value_text, where=key)


def follow_registries():
    """Sets the Scenario schema's `controller` and `trajectory` field types
    to the Unions of the kinds registered now (registry.register_controller,
    trajectories.register_trajectory): what Drake's YAML and check_schema
    read. Every load calls it."""
    for name, field_type in (("controller", controller_config_type()),
                             ("trajectory", trajectory_config_type())):
        Scenario.__annotations__[name] = field_type
        Scenario.__dataclass_fields__[name].type = field_type


def scenario_from_yaml(text):
    """The Scenario of resolved YAML text (as a sweep or reproduce task
    carries it, from yaml_dump_typed), read as load_scenario reads a file."""
    follow_registries()
    try:
        return load_typed(parse_yaml_text(text, "scenario"), Scenario)
    except YamlInputError as e:
        raise ScenarioError(str(e)) from None


def load_scenario(name_or_file, overrides=()):
    """The Scenario of a file (or a name in diagrams/), read once.

    One pass: the file's YAML data (typed_yaml.read_yaml_file), each
    `overrides` item ('key.path=value') set in that data, then one typed walk
    (typed_yaml.load_typed) that builds the Scenario and checks every key and
    type. Every error is a ScenarioError whose one line names the file (and
    line) or the --set item, the field, the value and what is allowed.

    Values (ranges, lengths, what goes with what) are checked once, where
    they are used: build_closed_loop calls Scenario.validate(). Call it
    yourself to check a scenario you do not build (sweep does, before it
    sends its runs out)."""
    path = scenario_path(name_or_file)
    follow_registries()
    try:
        data = read_yaml_file(path)
    except YamlInputError as e:
        raise ScenarioError(str(e) if str(e).startswith(path)
                            else f"{path}: {e}") from None
    return _typed_with_overrides(data, overrides, path)


def with_overrides(scenario, overrides):
    """A copy of a Scenario with `overrides` ('key.path=value', as --set)
    applied, read as load_scenario reads them (every key and type checked):
    what `drake-osc run NAME --robot R --set ...` applies to the carried
    scenario."""
    from pydrake.common.yaml import yaml_dump_typed

    follow_registries()
    data = parse_yaml_text(yaml_dump_typed(scenario), "scenario")
    return _typed_with_overrides(data, overrides, "scenario")


def _typed_with_overrides(data, overrides, where):
    """The Scenario of YAML data with each override set in it, one typed
    walk; ScenarioError naming the --set item or `where`."""
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"--set {item!r}: expected key=value")
        key, value = (part.strip() for part in item.split("=", 1))
        try:
            _apply_override(data, key, value)
        except YamlInputError as e:
            raise ScenarioError(f"--set {item}: {e}") from None
    try:
        return load_typed(data, Scenario)
    except YamlInputError as e:
        # The first key that does not fit: an --set item's own, or the file's.
        for item in overrides:
            key = item.split("=", 1)[0].strip()
            if str(e).startswith((f"{key}:", f"{key}.", f"{key}[")):
                raise ScenarioError(f"--set {item}: {e}") from None
        raise ScenarioError(f"{where}: {e}") from None


class RowsOfLogger:
    """The rows of another VectorLogSink's log, as a logger of their own:
    FindLog(context) has sample_times() and data() (those rows)."""

    def __init__(self, logger, rows):
        self.logger, self.rows = logger, rows

    def FindLog(self, context):
        return _RowsOfLog(self.logger.FindLog(context), self.rows)


class _RowsOfLog:
    def __init__(self, log, rows):
        self._log, self._rows = log, rows

    def sample_times(self):
        return self._log.sample_times()

    def data(self):
        return self._log.data()[self._rows]

    def num_samples(self):
        return self._log.num_samples()


class ClosedLoop:
    """The built closed loop: the diagram, its parts, and its loggers by name."""

    def __init__(self, diagram, parts, systems, loggers):
        self.diagram = diagram
        self.parts = parts
        self.systems = systems
        self.loggers = loggers


def build_closed_loop(scenario: Scenario, *, meshcat=None,
                      add_probes=None) -> ClosedLoop:
    """Station + controller + loggers, in one named Diagram; with a `meshcat`
    (pydrake.geometry.Meshcat) also the live view (run.live_view), which
    changes no simulated number. add_probes(builder, parts, systems) -> {log
    key: logger}, if given, adds what a study measures besides (systems that
    only read the loop, and their loggers), before the diagram is built."""
    scenario.validate()  # the one check of the values: the parts trust it
    builder = DiagramBuilder()
    station = build_station(scenario.station)
    builder.AddNamedSystem("station", station.diagram)
    try:
        setup = task_space_setup(station, trajectory=scenario.trajectory,
                                 task_frame=scenario.task_frame)
    except FrontEndError as e:
        raise ScenarioError(str(e)) from None
    parts = LoopParts(**vars(setup), scenario=scenario)
    add_controller = add_function_of(scenario.controller)
    systems = add_controller(builder, parts, scenario.controller)

    loggers = {}
    period = scenario.log_period_s
    station_system = station.diagram
    for port_name in ("q_measured", "F_S", "cheat.state", "cheat.friction_torque",
                      "cheat.f_contact_W", "cheat.actuation_applied"):
        logger = LogVectorOutput(station_system.GetOutputPort(port_name), builder,
                                 period)
        logger.set_name(f"log[{port_name}]")
        loggers[port_name] = logger
    if scenario.station.surface.enabled:
        # The true contact force at every plant step: the contact figures
        # (in contact, losses, std, min) are judged at the plant rate, where
        # a lift-off shorter than the log period is seen.
        key = PLANT_RATE_CONTACT_LOG
        logger = LogVectorOutput(station_system.GetOutputPort(
            "cheat.f_contact_W"), builder, scenario.station.plant_time_step_s)
        logger.set_name(f"log[{key}]")
        loggers[key] = logger
    for system_name, port_names in systems.get("logged_outputs", {}).items():
        system = systems[system_name]
        # A system whose outputs are also blocks of one output "logged"
        # (logged_layout(): the fast path's controllers) is logged by one
        # logger, one callback a tick instead of one per output.
        layout = (system.logged_layout() if hasattr(system, "logged_layout")
                  else {})
        packed = None
        for port_name in port_names:
            key = f"{system_name}.{port_name}"
            if port_name in layout:
                if packed is None:
                    packed = LogVectorOutput(system.GetOutputPort("logged"),
                                             builder, period)
                    packed.set_name(f"log[{system_name}.logged]")
                loggers[key] = RowsOfLogger(packed, layout[port_name])
                continue
            logger = LogVectorOutput(system.GetOutputPort(port_name), builder,
                                     period)
            logger.set_name(f"log[{key}]")
            loggers[key] = logger
    if add_probes is not None:
        loggers.update(add_probes(builder, parts, systems))
    if meshcat is not None:
        from drake_osc.run.live_view import add_live_view

        add_live_view(builder, parts, meshcat)
    diagram = builder.Build()
    diagram.set_name("closed_loop")
    return ClosedLoop(diagram, parts, systems, loggers)
