"""The live view: watch a closed loop in Meshcat while it simulates.

    meshcat = start_meshcat()                      # localhost only
    print(meshcat.web_url())
    result = runner.run(scenario, name="ch8", meshcat=meshcat,
                        realtime_rate=1.0)         # or build_closed_loop(
                                                   #   scenario, meshcat=meshcat)

`drake-osc run NAME --meshcat [--realtime] [--meshcat-host HOST]` does the same
from the command line (open_live_view, keep_open). add_live_view() adds to the
closed loop's builder, all fed by the station's own output ports:

- Drake's MeshcatVisualizer of the station's SceneGraph (query_object), in the
  illustration role: the PUMA 560's visual geometry, the F/T sensor, the tool,
  the payload and the surface, as the models declare them;
- Drake's ContactVisualizer of the truth plant's contact results
  (contact_results): the tool tip's contact force as an arrow;
- a TaskPathView of the task: the desired path (the tool tip's reference
  positions over the run, a line), the desired point now (a sphere) and the
  tool tip's trail (a line through its true past positions, cheat.state).

Each of them only publishes (no state, no output port), so the simulation, its
log and its metrics are the same with or without the live view
(tests/test_live_view.py compares them). Meshcat listens on localhost unless
told another host; the browser page is served by the Meshcat server of this
process and needs no network.
"""

import collections
import ipaddress
import logging
import sys

import numpy as np
from pydrake.geometry import (Meshcat, MeshcatParams, MeshcatVisualizer,
                              MeshcatVisualizerParams, Rgba, Role, Sphere)
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import LeafSystem

LOCAL_HOSTS = ("localhost",)
PUBLISH_PERIOD_S = 1.0 / 32.0  # exact in binary, as Drake's defaults
PATH_PREFIX = "/task"
DESIRED_RGBA = Rgba(0.1, 0.7, 0.2, 1.0)
TRAIL_RGBA = Rgba(0.9, 0.45, 0.0, 1.0)
# 10 N is a 200 mm double arrow centred at the contact point (half of it
# below the surface, seen through it; the other half inside the probe).
CONTACT_FORCE_SCALE_N_PER_M = 50.0
CONTACT_FORCE_RADIUS_M = 0.004
CONTACT_FORCE_RGBA = Rgba(0.9, 0.1, 0.1, 1.0)  # as the replay's arrow


def start_meshcat(host="localhost", port=None, *, show_stats_plot=True):
    """A Meshcat server on `host` (localhost by default: reachable from this
    machine only; "*" listens on every interface) and `port` (None: the first
    free one from 7000; 0: an ephemeral one). Drake's own "listening" log line
    is silenced: the caller says where it is (meshcat.web_url())."""
    params = MeshcatParams()
    params.host = host
    if port is not None:
        params.port = port
    params.show_stats_plot = show_stats_plot
    logger = logging.getLogger("drake")  # pydrake logs through Python logging
    previous = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat(params)
    finally:
        logger.setLevel(previous)


# The camera: from the front left, the pedestal beside the table (not seen
# through it), the tool and its 50 mm circle in view.
CAMERA_POSITION_M = (0.12, -0.88, 0.92)
CAMERA_TARGET_M = (0.50, -0.12, 0.55)


def set_camera(meshcat):
    """Points meshcat's camera at the arm, the table and the tool."""
    meshcat.SetCameraPose(np.array(CAMERA_POSITION_M),
                          np.array(CAMERA_TARGET_M))


def is_local_host(host):
    """Whether a Meshcat on `host` is reachable from this machine only
    (localhost or a loopback address)."""
    if host in LOCAL_HOSTS:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def open_live_view(host="localhost", *, say):
    """Starts the live view's Meshcat on `host` and says (`say(text)`) its URL
    and, for a host other than localhost, that other machines can reach it.
    Returns the Meshcat."""
    meshcat = start_meshcat(host)
    say(f"live view (Meshcat): {meshcat.web_url()}")
    note = host_note(host)
    if note:
        say(note)
    return meshcat


def host_note(host):
    """What to say of a Meshcat on `host`: None for localhost, else that
    other machines can reach it."""
    if is_local_host(host):
        return None
    return (f"Meshcat listens on host {host!r}, not only on localhost: other "
            "machines that reach this one can open the live view")


def keep_open(meshcat, *, say, stdin=None):
    """After a run: with an interactive terminal, keeps `meshcat` (and so the
    browser's live connection) open until Enter; otherwise returns at once."""
    stdin = sys.stdin if stdin is None else stdin
    if not (hasattr(stdin, "isatty") and stdin.isatty()):
        return
    say(f"the live view stays at {meshcat.web_url()}; press Enter to close it")
    try:
        stdin.readline()
    except (KeyboardInterrupt, EOFError):
        pass


def desired_path_points(trajectory, duration, *, samples_per_s=50.0,
                        max_samples=2000):
    """3 × N tool-tip positions of `trajectory` over [0, duration]."""
    count = int(min(max(2, duration * samples_per_s + 1), max_samples))
    times = np.linspace(0.0, duration, count)
    return np.column_stack([trajectory.pose_and_derivatives(t)[0]
                            for t in times])


class ToolTipDrawing(LeafSystem):
    """The base of the publish-only systems that draw at the tool tip in
    Meshcat (TaskPathView here, viz.replay.ContactForceArrow).

    It declares the input port `state` (the arm's [q; v], the station's
    cheat.state) and a publish event every `publish_period` and on
    ForcedPublish, both calling the subclass' _Publish(context);
    tool_tip_position(context) is p_WT by forward kinematics of `plant` (a
    finalized plant with `tool_tip_frame`, e.g. the controllers' nominal one:
    the same kinematics) in a context of its own. No state, no outputs.
    """

    def __init__(self, meshcat, plant, tool_tip_frame, publish_period):
        super().__init__()
        if not publish_period > 0:
            raise ValueError(f"{type(self).__name__}: publish_period = "
                             f"{publish_period} must be > 0 [s]")
        self._meshcat = meshcat
        self._plant = plant
        self._frame = tool_tip_frame
        self._plant_context = plant.CreateDefaultContext()
        n = plant.num_positions() + plant.num_velocities()
        self._state_port = self.DeclareVectorInputPort("state", n)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._Publish)
        self.DeclareForcedPublishEvent(self._Publish)

    def get_input_port_state(self):
        return self._state_port

    def tool_tip_position(self, context):
        q = self._state_port.Eval(context)[:self._plant.num_positions()]
        self._plant.SetPositions(self._plant_context, q)
        return self._frame.CalcPoseInWorld(self._plant_context).translation().copy()

    def _Publish(self, context):
        raise NotImplementedError


class TaskPathView(ToolTipDrawing):
    """Draws the task in Meshcat: the desired path, the desired point and the
    tool tip's trail.

    .. pydrake_system::
        name: TaskPathView
        input_ports:
        - state
        output_ports: []

    state: the arm's true [q; v] (ToolTipDrawing). On initialization it
    clears `prefix` and draws the desired path (desired_path_points over
    [0, duration]); every `publish_period` it moves the desired-point marker
    to trajectory(t) and extends the trail by the tool tip's position, keeping
    the last `trail_s` seconds. It changes nothing in the simulation.
    """

    def __init__(self, meshcat, plant, tool_tip_frame, trajectory, duration, *,
                 prefix=PATH_PREFIX, publish_period=PUBLISH_PERIOD_S,
                 trail_s=10.0, line_width=3.0):
        super().__init__(meshcat, plant, tool_tip_frame, publish_period)
        self._trajectory = trajectory
        self._duration = float(duration)
        self._prefix = prefix
        self._line_width = float(line_width)
        self._trail = collections.deque(
            maxlen=max(2, int(round(trail_s / publish_period)) + 1))
        self.DeclareInitializationPublishEvent(self._Initialize)

    def _Initialize(self, context):
        m = self._meshcat
        m.Delete(self._prefix)
        self._trail.clear()
        m.SetLine(f"{self._prefix}/desired_path",
                  desired_path_points(self._trajectory, self._duration),
                  self._line_width, DESIRED_RGBA)
        m.SetObject(f"{self._prefix}/desired_point", Sphere(0.006),
                    DESIRED_RGBA)
        self._Publish(context)

    def _Publish(self, context):
        t = context.get_time()
        p_d = self._trajectory.pose_and_derivatives(t)[0]
        self._meshcat.SetTransform(f"{self._prefix}/desired_point",
                                   RigidTransform(p_d), t)
        self._trail.append(self.tool_tip_position(context))
        if len(self._trail) >= 2:
            self._meshcat.SetLine(f"{self._prefix}/tool_tip_trail",
                                  np.column_stack(self._trail),
                                  self._line_width, TRAIL_RGBA)


def add_live_view(builder, parts, meshcat, *, publish_period=PUBLISH_PERIOD_S):
    """Adds the live view of a closed loop to `builder` (which holds the
    station, parts.station.diagram): "meshcat_visualizer", "contact_visualizer"
    and "task_path_view" (see the module doc). Returns them in a dict."""
    station = parts.station.diagram
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.publish_period = publish_period
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, station.GetOutputPort("query_object"), meshcat, params)
    visualizer.set_name("meshcat_visualizer")
    contact_params = ContactVisualizerParams()
    contact_params.publish_period = publish_period
    contact_params.newtons_per_meter = CONTACT_FORCE_SCALE_N_PER_M
    contact_params.radius = CONTACT_FORCE_RADIUS_M
    contact_params.color = CONTACT_FORCE_RGBA
    contact = ContactVisualizer.AddToBuilder(
        builder, station.GetOutputPort("contact_results"),
        station.GetOutputPort("query_object"), meshcat, contact_params)
    contact.set_name("contact_visualizer")
    set_camera(meshcat)
    view = builder.AddNamedSystem("task_path_view", TaskPathView(
        meshcat, parts.control_plant, parts.handles.tool_tip_frame,
        parts.trajectory, parts.scenario.duration_s,
        publish_period=publish_period))
    builder.Connect(station.GetOutputPort("cheat.state"),
                    view.get_input_port_state())
    return {"meshcat_visualizer": visualizer, "contact_visualizer": contact,
            "task_path_view": view}
