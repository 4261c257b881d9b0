"""Fixtures shared by the controller-side tests: the nominal model and the
circle; require_program for tests that need a program the system installs;
simulate_with_constant_actuation for the station's tests."""

import os
import shutil

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.station.builder import DEFAULT_INITIAL_Q, make_control_plant
from drake_osc.math.trajectories import Circle, CircleTrajectory

Q0 = np.array(DEFAULT_INITIAL_Q)


@pytest.fixture(scope="module")
def model():
    """The OperationalSpaceModel of the nominal control plant at the tool tip."""
    plant, handles = make_control_plant()
    return OperationalSpaceModel(plant, handles.tool_tip_frame)


@pytest.fixture(scope="module")
def trajectory(model):
    """The default circle (3.51) from the tool's pose at the start pose."""
    start = model.evaluate(Q0)
    return CircleTrajectory(Circle(), start.p_WE, start.R_WE)



# .ci/run installs every program the tests need and sets this, so that a
# missing one fails the test there instead of skipping it.
REQUIRE_PROGRAMS = "DRAKE_OSC_REQUIRE_PROGRAMS"


def require_program(*names, install):
    """The path of the first of `names` on PATH. Without one the test is
    skipped (`install` says how to get it), or fails where
    DRAKE_OSC_REQUIRE_PROGRAMS=1 (CI)."""
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    message = f"{' or '.join(names)} not on PATH ({install})"
    if os.environ.get(REQUIRE_PROGRAMS) == "1":
        pytest.fail(message + f"; {REQUIRE_PROGRAMS}=1 requires it")
    pytest.skip(message)


def simulate_with_constant_actuation(station, u, duration):
    """Simulates `station` (a built Station) for `duration` s with the
    constant actuation `u`; returns (diagram, its context)."""
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    source = builder.AddSystem(ConstantVectorSource(u))
    builder.Connect(source.get_output_port(),
                    station.diagram.GetInputPort("actuation"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    return diagram, simulator.get_context()


def assert_runs_on_the_fast_path(out_dir):
    """Every run an experiment wrote under out_dir/runs/ ran on the fast path
    (thesis.runs.FAST_PATH: its resolved scenario has controller.fused)."""
    from pathlib import Path

    from drake_osc.run.scenario import scenario_from_yaml

    scenarios = sorted(Path(out_dir, "runs").glob("*/scenario.yaml"))
    assert scenarios, f"no runs under {out_dir}"
    for path in scenarios:
        assert scenario_from_yaml(path.read_text()).controller.fused, (
            path.parent.name)
