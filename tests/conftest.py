"""Fixtures shared by the controller-side tests: the nominal model and the circle."""

import numpy as np
import pytest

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
