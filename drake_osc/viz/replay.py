"""A run's 3D replay as one self-contained HTML file (Meshcat, offline).

    write_replay_html(source, "out/run/replay.html")

`source` is a runner.RunResult or a run directory (metrics.json + log.npz, and
scenario.yaml if the run saved one). The replay is drawn from the run's LOG,
after the simulation: a visualization-only diagram (a MultibodyPlant of the same
PUMA + F/T sensor + tool (+ payload) kinematics, the surface, SceneGraph,
MeshcatVisualizer and a ContactForceArrow) is posed at the logged true joint
angles (cheat.state) frame by frame inside a Meshcat recording, and
Meshcat.StaticHtml() writes the page. Why from the log: any run directory can
be replayed later, offline, without simulating again. To watch a run while it
simulates, use the live view instead (drake_osc.run.live_view, `drake-osc
run --meshcat`), which puts Drake's visualizers in the closed loop.
ContactForceArrow is an ordinary LeafSystem and also works inside a live
diagram (connect the station's cheat.state and cheat.f_contact_W).

Everything drawn is the models' own visual geometry: the PUMA 560's links
(models/puma560.sdf), the F/T sensor and the tool (models/ft_sensor_tool.sdf),
the payload and the table-like surface as the station adds them
(station.robot.add_robot, station.builder.add_surface). The surface is
translucent so that the force arrow, which points from the tool tip along the
force the tool exerts on the surface (into it when pressing), stays visible.
The camera is the live view's (live_view.set_camera).

Offline: StaticHtml() inlines meshcat's JavaScript and the scene, so the page
loads no network resource (`network_resources(html)` checks the HTML for
src/href/url() that point to http(s); tests/test_replay_graph.py runs it). The
inlined three.js still contains a few URL strings that are never loaded by
this page (an XML namespace, WebXR help links and the WebXR controller-model
CDN, used only inside a VR session); `inert_url_mentions(html)` lists them.
The Meshcat object runs a local websocket server on an ephemeral localhost port
while the file is written (no display, no network), and is closed afterwards.
"""

import html
import html.parser
import json
import os
import re

import numpy as np
from pydrake.geometry import (
    Cylinder,
    MeshcatCone,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_osc.run.live_view import ToolTipDrawing, set_camera, start_meshcat
from drake_osc.station.builder import add_surface

FRAMES_PER_SECOND = 30.0
ARROW_SCALE_M_PER_N = 0.004  # 10 N is a 40 mm arrow (plus its head)
ARROW_RGBA = Rgba(0.9, 0.1, 0.1, 1.0)
CONTACT_THRESHOLD_N = 0.5


class ContactForceArrow(ToolTipDrawing):
    """Draws a force as an arrow at the tool tip in Meshcat.

        tail = p_WT(q) (the tool tip, forward kinematics of `plant`),
        direction = f/|f|,  length = scale · |f|  (hidden when |f| < threshold)

    .. pydrake_system::
        name: ContactForceArrow
        input_ports:
        - state
        - f_contact_W
        output_ports: []

    state: the arm's [q; v] (the station's cheat.state); f_contact_W: the force
    the tool exerts on the environment, in W [N]. Publishes every
    `publish_period` and on ForcedPublish; each publish keys the arrow's pose,
    length and visibility at the context's time, so inside a Meshcat recording
    (Meshcat.StartRecording) it becomes part of the animation. Draws nothing
    else and has no state; `plant` (a finalized plant with the tool tip frame,
    e.g. station.make_control_plant()) is only used for kinematics
    (live_view.ToolTipDrawing).
    """

    def __init__(self, meshcat, plant, tool_tip_frame, *, path="/contact_force",
                 scale_m_per_N=ARROW_SCALE_M_PER_N,
                 threshold_N=CONTACT_THRESHOLD_N, radius_m=0.004,
                 publish_period=1.0 / FRAMES_PER_SECOND, rgba=ARROW_RGBA):
        if not scale_m_per_N > 0:
            raise ValueError(f"ContactForceArrow: scale_m_per_N = {scale_m_per_N}"
                             " must be > 0 [m/N]")
        super().__init__(meshcat, plant, tool_tip_frame, publish_period)
        self._path = path
        self._scale = float(scale_m_per_N)
        self._threshold = float(threshold_N)
        self._head_length = 4.0 * radius_m
        self._force_port = self.DeclareVectorInputPort("f_contact_W", 3)
        meshcat.SetObject(f"{path}/shaft", Cylinder(radius_m, 1.0), rgba)
        meshcat.SetObject(f"{path}/head",
                          MeshcatCone(self._head_length, 2 * radius_m,
                                      2 * radius_m), rgba)
        meshcat.SetProperty(path, "visible", False)

    def get_input_port_f_contact_W(self):
        return self._force_port

    def _Publish(self, context):
        t = context.get_time()
        f = self._force_port.Eval(context)
        magnitude = float(np.linalg.norm(f))
        visible = magnitude >= self._threshold
        self._meshcat.SetProperty(self._path, "visible", visible, t)
        if not visible:
            return
        p_WT = self.tool_tip_position(context)
        R_WA = RotationMatrix.MakeFromOneVector(f / magnitude, 2)
        length = self._scale * magnitude
        m = self._meshcat
        m.SetTransform(self._path, RigidTransform(R_WA, p_WT), t)
        m.SetTransform(f"{self._path}/shaft",
                       RigidTransform([0.0, 0.0, length / 2]), t)
        m.SetProperty(f"{self._path}/shaft", "scale", [1.0, 1.0, length], t)
        # The cone's apex is at its origin, its base at +z: turn it over and
        # put the apex at the arrow's end.
        m.SetTransform(f"{self._path}/head", RigidTransform(
            RollPitchYaw(np.pi, 0.0, 0.0), [0.0, 0.0, length + self._head_length]),
            t)


def build_replay_scene(station_config, meshcat, *,
                       arrow_scale_m_per_N=ARROW_SCALE_M_PER_N):
    """(diagram, plant, arrow): the visualization-only diagram of a station.

    Same kinematics and visual geometry as the truth plant (the parametric
    uncertainty changes inertias only): the robot, its payload, the surface
    if enabled."""
    from drake_osc.station.robot import add_robot

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    plant.set_name("replay_plant")
    payload = station_config.payload
    handles = add_robot(plant, station_config.robot_description(),
                        payload_mass=payload.mass_kg,
                        payload_p_TC=payload.p_TC_m)
    if station_config.surface.enabled:
        add_surface(plant, station_config.placed_surface(), collision=False)
    plant.Finalize()
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.publish_period = 1.0 / FRAMES_PER_SECOND
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    arrow = builder.AddNamedSystem("contact_force_arrow", ContactForceArrow(
        meshcat, plant, handles.tool_tip_frame,
        scale_m_per_N=arrow_scale_m_per_N))
    builder.ExportInput(arrow.get_input_port_f_contact_W(), "f_contact_W")
    diagram = builder.Build()
    diagram.set_name("replay")
    return diagram, plant, arrow


def _replay_inputs(source):
    """(station_config, logs, name, notes) of a RunResult or a run directory."""
    notes = []
    if isinstance(source, (str, os.PathLike)):
        from drake_osc.viz.plotting import load_logs
        from drake_osc.run.scenario import load_scenario, scenario_names

        run_dir = os.fspath(source)
        with open(os.path.join(run_dir, "metrics.json")) as f:
            metrics = json.load(f)
        logs = load_logs(os.path.join(run_dir, "log.npz"))
        scenario_file = os.path.join(run_dir, "scenario.yaml")
        name = metrics.get("scenario", os.path.basename(run_dir))
        if os.path.isfile(scenario_file):
            station = load_scenario(scenario_file).station
        elif name in scenario_names():
            station = load_scenario(name).station
            notes.append(f"geometry of diagrams/{name}.yaml (the run saved no "
                         "scenario.yaml; overrides of the surface or payload "
                         "are not shown)")
        else:
            from drake_osc.station.builder import StationConfig

            station = StationConfig()
            notes.append("default station geometry (scenario unknown)")
        return station, logs, name, notes
    return (source.loop.parts.scenario.station, source.logs,
            source.metrics.get("scenario", "run"), notes)


def record_replay(meshcat, station_config, logs, *,
                  frames_per_second=FRAMES_PER_SECOND,
                  arrow_scale_m_per_N=ARROW_SCALE_M_PER_N):
    """Records the logged run into `meshcat`'s animation; returns the number of
    frames. Frames at k / frames_per_second, each posed at the latest logged
    sample (the log period is 1 ms)."""
    times, x = logs["cheat.state"]
    # A diverged ("unstable") run is replayed up to its last finite state.
    finite = np.flatnonzero(np.all(np.isfinite(x), axis=0))
    if finite.size == 0:
        raise ValueError("the run logged no finite cheat.state sample: nothing "
                         "to replay")
    times, x = times[:finite[-1] + 1], x[:, :finite[-1] + 1]
    t_f, f = logs.get("cheat.f_contact_W", (times, np.zeros((3, times.size))))
    diagram, plant, arrow = build_replay_scene(
        station_config, meshcat, arrow_scale_m_per_N=arrow_scale_m_per_N)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    arrow_context = arrow.GetMyContextFromRoot(context)
    force_port = diagram.GetInputPort("f_contact_W")
    n = plant.num_positions()
    frame_times = np.arange(times[0], times[-1] + 1e-9, 1.0 / frames_per_second)
    meshcat.StartRecording(frames_per_second=frames_per_second,
                           set_visualizations_while_recording=False)
    for t in frame_times:
        k = min(int(np.searchsorted(times, t + 1e-9)) - 1, times.size - 1)
        k = max(k, 0)
        kf = max(min(int(np.searchsorted(t_f, t + 1e-9)) - 1, t_f.size - 1), 0)
        context.SetTime(float(t))
        plant.SetPositions(plant_context, x[:n, k])
        arrow.get_input_port_state().FixValue(
            arrow_context, np.concatenate([x[:n, k], np.zeros(n)]))
        force_port.FixValue(context, f[:, kf])
        diagram.ForcedPublish(context)
    meshcat.StopRecording()
    recording = meshcat.get_mutable_recording()
    recording.set_autoplay(True)
    meshcat.PublishRecording()
    return frame_times.size


def make_meshcat():
    """A Meshcat on an ephemeral localhost port (nothing else listens; safe
    to run several at once, and in CI)."""
    return start_meshcat(port=0, show_stats_plot=False)


def replay_html(source, *, frames_per_second=FRAMES_PER_SECOND,
                arrow_scale_m_per_N=ARROW_SCALE_M_PER_N):
    """(html, notes): the self-contained replay page of a RunResult or run dir."""
    station, logs, name, notes = _replay_inputs(source)
    meshcat = make_meshcat()
    try:
        record_replay(meshcat, station, logs, frames_per_second=frames_per_second,
                      arrow_scale_m_per_N=arrow_scale_m_per_N)
        set_camera(meshcat)
        page = meshcat.StaticHtml()
    finally:
        del meshcat
    title = f"drake_osc replay: {name}"
    page = re.sub(r"<title>[^<]*</title>", f"<title>{html.escape(title)}</title>",
                  page, count=1)
    return page, notes


def write_replay_html(source, path, **options):
    """Writes the replay page to `path`; returns (path, notes). Raises
    ValueError if the page would load a network resource."""
    page, notes = replay_html(source, **options)
    remote = network_resources(page)
    if remote:
        raise ValueError(f"the Meshcat page references network resources: "
                         f"{remote[:3]}")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(page)
    return path, notes


# ---------------------------------------------------------------------------
# Offline checks.
# ---------------------------------------------------------------------------

_REMOTE = re.compile(r"^\s*(https?:)?//", re.IGNORECASE)
_CSS_URL = re.compile(r"url\(\s*['\"]?\s*((?:https?:)?//[^)'\"]+)", re.IGNORECASE)
_CSS_IMPORT = re.compile(r"@import\s+['\"]((?:https?:)?//[^'\"]+)", re.IGNORECASE)
_URL_TEXT = re.compile(r"https?://[^\s\"'<>)\\]+", re.IGNORECASE)


class _ResourceParser(html.parser.HTMLParser):
    ATTRIBUTES = ("src", "href", "data", "poster", "srcset", "action",
                  "background")

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.remote = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if value is None:
                continue
            if name in self.ATTRIBUTES and _REMOTE.match(value):
                self.remote.append(f"<{tag} {name}={value}>")
            if name == "style":
                self.remote += _CSS_URL.findall(value)
        self._in_style = tag == "style"

    def handle_endtag(self, tag):
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.remote += _CSS_URL.findall(data) + _CSS_IMPORT.findall(data)


def network_resources(page):
    """What the page would fetch from the network when opened: src/href (and
    similar) attributes and CSS url()/@import pointing to http(s) or
    protocol-relative URLs. [] for a self-contained page."""
    parser = _ResourceParser()
    parser.feed(page)
    parser.close()
    return parser.remote


def inert_url_mentions(page):
    """Every http(s) URL text in the page (inlined scripts included), for the
    record: in Meshcat's page none of them is fetched at load time."""
    return sorted(set(_URL_TEXT.findall(page)))
