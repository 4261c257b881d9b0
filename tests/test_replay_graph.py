"""The 3D replay (self-contained Meshcat HTML) and the diagram pictures."""

import base64
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import require_program
from drake_osc.viz import replay
from drake_osc.run.scenario import load_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "drake_osc.cli", *args],
                          check=False, capture_output=True, text=True, cwd=ROOT,
                          timeout=600, env=env)


def _commands(page):
    """The msgpack commands StaticHtml embeds (as base64 data: URLs)."""
    return [base64.b64decode(b) for b in re.findall(
        r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)', page)]


def test_network_resources_finds_remote_loads_only():
    assert replay.network_resources(
        '<html><script>var a = "https://example.com/x.js";</script>'
        '<a>https://text.example</a></html>') == []
    remote = replay.network_resources(
        '<script src="https://cdn.example/x.js"></script>'
        '<link rel="stylesheet" href="//cdn.example/s.css">'
        '<img src="data:image/png;base64,AAAA">'
        '<style>body { background: url(http://example.com/b.png) }</style>')
    assert len(remote) == 3


def test_run_html_writes_one_self_contained_page(tmp_path):
    out = tmp_path / "run"
    result = _cli("run", "ch3_oc", "--duration", "0.3", "--out", str(out),
                  "--set", "station.surface.enabled=true",
                  "--set", "station.surface.height_m=0.45", "--html")
    assert result.returncode == 0, result.stderr
    pages = [p for p in os.listdir(out) if p.endswith(".html")]
    assert pages == ["replay.html"]
    page = (out / "replay.html").read_text(encoding="utf-8")
    assert replay.network_resources(page) == []
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=\s*"
                         r"[\"']?(https?:)?//", page, re.IGNORECASE)
    assert "<title>drake_osc replay: ch3_oc</title>" in page
    commands = b"".join(_commands(page))
    for path in (b"/drake/visualizer/puma560/link2", b"tool", b"surface",
                 b"/contact_force/shaft"):
        assert path in commands, path
    assert b"set_animation" in commands


def test_contact_force_arrow_is_keyed_in_the_recording():
    from drake_osc.station.builder import make_control_plant

    meshcat = replay.make_meshcat()
    plant, robot = make_control_plant()
    arrow = replay.ContactForceArrow(meshcat, plant, robot.tool_tip_frame,
                                     scale_m_per_N=0.01)
    context = arrow.CreateDefaultContext()
    arrow.get_input_port_state().FixValue(context, np.zeros(12))
    meshcat.StartRecording(frames_per_second=10.0,
                           set_visualizations_while_recording=False)
    for t, f_z in ((0.0, 0.0), (0.1, -20.0)):
        context.SetTime(t)
        arrow.get_input_port_f_contact_W().FixValue(context, [0.0, 0.0, f_z])
        arrow.ForcedPublish(context)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    animation = [c for c in _commands(meshcat.StaticHtml())
                 if b"set_animation" in c]
    assert len(animation) == 1
    for token in (b"/contact_force", b"visible", b"scale"):
        assert token in animation[0]
    assert arrow.num_input_ports() == 2 and arrow.num_output_ports() == 0


def test_replay_surface_matches_the_station():
    """The replay draws the slab where the station's contact geometry is."""
    from pydrake.geometry import Role

    from drake_osc.station.builder import make_station

    config = load_scenario("ch3_oc", ["station.surface.enabled=true",
                                      "station.surface.height_m=0.4",
                                      "station.surface.roll_deg=5"]).station

    def surface_pose(scene_graph, role):
        inspector = scene_graph.model_inspector()
        (g,) = [g for g in inspector.GetAllGeometryIds(role)
                if inspector.GetName(g) == "surface"]
        return inspector.GetPoseInFrame(g)

    station = make_station(config)
    contact = surface_pose(
        station.diagram.GetSubsystemByName("scene_graph"), Role.kProximity)
    diagram, _, _ = replay.build_replay_scene(config, replay.make_meshcat())
    drawn = surface_pose(diagram.GetSubsystemByName("scene_graph"),
                         Role.kIllustration)
    assert drawn.IsNearlyEqualTo(contact, 1e-12)
    # The station's X_W_surface is the top face of that slab.
    assert station.X_W_surface.multiply([0, 0, -config.surface.size_m[2] / 2]) \
        == pytest.approx(contact.translation(), abs=1e-12)


def test_replay_of_a_run_directory(tmp_path):
    out = tmp_path / "run"
    assert _cli("run", "reference_ideal", "--duration", "0.2", "--out", str(out)
                ).returncode == 0
    result = _cli("replay", str(out), "--out", str(tmp_path / "r.html"))
    assert result.returncode == 0, result.stderr
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert replay.network_resources(page) == []


def test_graph_writes_an_svg(tmp_path):
    require_program("dot", install="apt-get install graphviz")
    path = tmp_path / "ch3_oc.svg"
    result = _cli("graph", "ch3_oc", "--out", str(path))
    assert result.returncode == 0, result.stderr
    text = path.read_text()
    assert "<svg" in text
    for system in ("observer", "controller", "opspace", "truth_plant"):
        assert system in text, system


def test_graph_as_dot_text_needs_no_graphviz(tmp_path):
    path = tmp_path / "ch3_bd.dot"
    result = _cli("graph", "ch3_bd", "--out", str(path), "--max-depth", "1")
    assert result.returncode == 0, result.stderr
    assert path.read_text().lstrip().startswith("digraph")


def test_graph_without_dot_exits_2_with_the_install_hint(tmp_path):
    env = dict(os.environ, PATH=str(tmp_path))  # no `dot` anywhere on PATH
    result = _cli("graph", "ch3_oc", "--out", str(tmp_path / "x.svg"), env=env)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "apt-get install graphviz" in lines[0]
    assert not (tmp_path / "x.svg").exists()
