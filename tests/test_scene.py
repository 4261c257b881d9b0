"""What the models look like: visual geometry on every link, contact geometry
only where the contact is, and a surface that no link passes through."""

import os

import numpy as np
import pytest
from pydrake.geometry import Box, Cylinder, Role, Sphere
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.visualization import ModelVisualizer

from drake_osc.common.resources import models_dir
from drake_osc.run.reference_ideal import solve_ik
from drake_osc.run.scenario import (build_closed_loop, load_scenario,
                                      scenario_names)
from drake_osc.station.builder import StationConfig, make_station
from drake_osc.station.models import LINK_VISUALS, make_parser
from drake_osc.viz.replay import make_meshcat

PUMA_SDF = os.path.join(models_dir(), "puma560.sdf")
SURFACE_SCENARIOS = [name for name in scenario_names()
                     if load_scenario(name).station.surface.enabled]


def _geometries(plant, scene_graph, body, role):
    inspector = scene_graph.model_inspector()
    frame = plant.GetBodyFrameIdIfExists(body.index())
    if frame is None:
        return []
    return [inspector.GetName(g) for g in inspector.GetGeometries(frame, role)]


def test_every_puma_link_has_visuals_and_no_collision_geometry():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    (arm,) = make_parser(plant).AddModels(PUMA_SDF)
    plant.Finalize()
    bodies = [plant.get_body(index) for index in plant.GetBodyIndices(arm)]
    assert [b.name() for b in bodies] == list(LINK_VISUALS)
    for body in bodies:
        names = _geometries(plant, scene_graph, body, Role.kIllustration)
        assert sorted(names) == sorted(
            f"puma560::{v[0]}" for v in LINK_VISUALS[body.name()]), body.name()
        assert _geometries(plant, scene_graph, body, Role.kProximity) == [], \
            body.name()


def test_contact_geometry_only_at_the_tool_tip_and_the_surface():
    config = StationConfig()
    config.surface.enabled = True
    config.payload.mass_kg = 1.5
    station = make_station(config)
    plant = station.plant
    scene_graph = station.diagram.GetSubsystemByName("scene_graph")
    inspector = scene_graph.model_inspector()
    proximity = sorted(
        (plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name(),
         inspector.GetName(g))
        for g in inspector.GetAllGeometryIds(Role.kProximity))
    assert proximity == [("tool", "end_effector::tip"), ("world", "surface")]
    handles = station.handles
    for body in (handles.ft_sensor_body, handles.tool_body, handles.payload_body):
        assert _geometries(plant, scene_graph, body, Role.kIllustration), \
            body.name()


def test_model_visualizer_shows_the_arm_from_the_sdf_alone():
    meshcat = make_meshcat()
    visualizer = ModelVisualizer(meshcat=meshcat)
    visualizer.AddModels(PUMA_SDF)
    visualizer.Run(loop_once=True)
    for link, visuals in LINK_VISUALS.items():
        for visual in visuals:
            path = f"/drake/illustration/puma560/{link}/puma560/{visual[0]}"
            assert meshcat.HasPath(path), path


# ---------------------------------------------------------------------------
# The surface is clear of the robot.
# ---------------------------------------------------------------------------

def _oriented_box(shape, X_WG):
    """(centre, axes (columns), half extents) of a box that holds `shape` at
    X_WG: exact for a box, the bounding box of a cylinder or sphere."""
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
    elif isinstance(shape, Cylinder):
        half = np.array([shape.radius(), shape.radius(), shape.length() / 2])
    elif isinstance(shape, Sphere):
        half = np.full(3, shape.radius())
    else:
        raise TypeError(f"no bound for {type(shape).__name__}")
    return X_WG.translation(), X_WG.rotation().matrix(), half


def box_separation(a, b):
    """A lower bound on the distance between two oriented boxes (separating
    axis test over the 15 axes): > 0 when they are apart, <= 0 when they
    touch or overlap."""
    (c_a, R_a, h_a), (c_b, R_b, h_b) = a, b
    crosses = np.cross(R_a.T[:, None, :], R_b.T[None, :, :]).reshape(9, 3)
    axes = np.vstack([R_a.T, R_b.T, crosses])
    norms = np.linalg.norm(axes, axis=1)
    axes = axes[norms > 1e-9] / norms[norms > 1e-9, None]
    r_a = np.abs(axes @ R_a) @ h_a
    r_b = np.abs(axes @ R_b) @ h_b
    return float(np.max(np.abs(axes @ (c_b - c_a)) - r_a - r_b))


def _scene(loop):
    """(plant, inspector, the robot's visuals, the surface's visuals)."""
    station = loop.parts.station
    plant = station.plant
    inspector = station.diagram.GetSubsystemByName(
        "scene_graph").model_inspector()
    robot, surface = [], []
    for g in inspector.GetAllGeometryIds(Role.kIllustration):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        if body.index() == plant.world_body().index():
            surface.append(g)
        elif inspector.GetName(g) != "end_effector::tip":  # touches it
            robot.append((body, g))
    return plant, inspector, robot, surface


def _clearance(plant, context, inspector, robot, surface):
    """(smallest separation [m], robot geometry name) over the pairs."""
    surface_boxes = [_oriented_box(inspector.GetShape(g),
                                   inspector.GetPoseInFrame(g))
                     for g in surface]
    worst = (np.inf, None)
    for body, g in robot:
        X_WG = body.EvalPoseInWorld(context).multiply(inspector.GetPoseInFrame(g))
        box = _oriented_box(inspector.GetShape(g), X_WG)
        for other in surface_boxes:
            worst = min(worst, (box_separation(box, other), inspector.GetName(g)))
    return worst


def _task_configurations(loop, *, period=0.25, span=5.5):
    """Joint angles along the task: IK of the desired tool pose, and of it
    pressed onto the surface (1 mm into it along its normal n, which may be
    tilted), every `period` over the first `span` seconds (the approach and
    one period of the 0.2 Hz circle, which then repeats)."""
    parts = loop.parts
    X_W_surface = parts.station.X_W_surface
    n = X_W_surface.rotation().matrix()[:, 2]
    centre = X_W_surface.translation()
    q = np.asarray(parts.q0_measured, float)
    configurations = [parts.scenario.station.initial_q()]
    end = min(span, parts.scenario.duration_s)
    for t in np.arange(0.0, end + 1e-9, period):
        p_d, R_d = parts.trajectory.pose_and_derivatives(t)[:2]
        depth = max(n @ (p_d - centre) + 1e-3, 0.0)
        for p in (p_d, p_d - depth * n):
            q = solve_ik(parts.model, q, p, R_d)
            configurations.append(q)
    return configurations


@pytest.mark.parametrize("name", SURFACE_SCENARIOS)
def test_no_link_passes_through_the_surface_along_the_task(name):
    loop = build_closed_loop(load_scenario(name))
    plant, inspector, robot, surface = _scene(loop)
    assert len(surface) == 5  # the slab and its four legs
    context = plant.CreateDefaultContext()
    worst = (np.inf, None)
    arm = loop.parts.station.handles.arm  # the sensor may add the tool's DoF
    for q in _task_configurations(loop):
        plant.SetPositions(context, arm, q)
        worst = min(worst, _clearance(plant, context, inspector, robot, surface))
    # Clear: the nearest is the probe, 4 mm above the surface when its tip
    # ball (not checked: it is the contact) is 1 mm into it.
    assert worst[0] > 0.0, worst


def test_the_old_one_metre_slab_would_cut_the_pedestal():
    """The check sees an overlap: the 1 m x 1 m slab the surface was before."""
    scenario = load_scenario(SURFACE_SCENARIOS[0],
                             ["station.surface.size_m=[1.0, 1.0, 0.05]"])
    loop = build_closed_loop(scenario)
    plant, inspector, robot, surface = _scene(loop)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, loop.parts.station.handles.arm,
                       scenario.station.initial_q())
    separation, geometry = _clearance(plant, context, inspector, robot, surface)
    assert separation < 0 and geometry == "puma560::pedestal"


def test_box_separation():
    eye = np.eye(3)
    unit = np.full(3, 0.5)
    assert box_separation((np.zeros(3), eye, unit),
                          (np.array([2.0, 0, 0]), eye, unit)) == pytest.approx(1.0)
    assert box_separation((np.zeros(3), eye, unit),
                          (np.array([0.5, 0.5, 0]), eye, unit)) < 0
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    turned = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    # A cube turned by 45 deg about z reaches 0.7071 along x: it touches.
    assert box_separation((np.zeros(3), eye, unit),
                          (np.array([1.2071, 0, 0]), turned, unit)) == \
        pytest.approx(0.0, abs=1e-4)

