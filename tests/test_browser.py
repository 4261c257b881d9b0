"""The replay page in a real browser: headless Chromium (Debian's `chromium`),
network disabled, renders the scene and logs no JavaScript error."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import require_program
from drake_osc.station.models import LINK_VISUALS
from drake_osc.viz.browser import (CHROMIUM_NAMES, HeadlessChromium,
                                   count_meshes, show_animation_time)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = "apt-get install chromium"


def _pixels(png):
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


@pytest.fixture(scope="module")
def chromium():
    return require_program(*CHROMIUM_NAMES, install=INSTALL)


def test_replay_renders_the_scene_offline(chromium, tmp_path):
    out = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "drake_osc.cli", "run", "ch8_oc_damping",
         "--duration", "2", "--out", str(out), "--html"],
        check=False, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert result.returncode == 0, result.stderr
    with HeadlessChromium(chromium, width=960, height=640) as browser:
        browser.load((out / "replay.html").as_uri())
        browser.wait_frames(5)
        assert browser.evaluate("viewer.animator.duration") == \
            pytest.approx(2.0, abs=0.05)
        # The arm's visuals, the sensor's and the tool's (4), the surface
        # and its legs (5), the force arrow (2).
        arm = sum(len(visuals) for visuals in LINK_VISUALS.values())
        assert count_meshes(browser) >= arm + 4 + 5 + 2
        shots = []
        for t in (0.0, 1.9):
            show_animation_time(browser, t)
            shots.append(browser.screenshot(tmp_path / f"replay_{t}.png"))
        assert browser.errors == []
        assert browser.blocked == []
    first, last = (_pixels(png) for png in shots)
    assert first.shape == (640, 960, 3)
    # Not blank: many colours, a spread of brightness.
    assert first.std() > 10
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 200
    # The scene moved between the two times (the arm, the force arrow).
    changed = np.any(np.abs(first - last) > 8, axis=2)
    assert changed.mean() > 0.001, changed.mean()


def test_the_harness_sees_errors_and_network_requests(chromium):
    """Errors are seen, and every request off the machine is blocked and
    listed: the page's own (an image) and a script's (fetch fails). What the
    harness controls, not navigator.onLine, which the browser reports."""
    page = ("data:text/html,<img src='http://example.invalid/x.png'>"
            "<script>console.error('boom'); undefined_function();</script>")
    with HeadlessChromium(chromium, width=320, height=240) as browser:
        browser.load(page)
        browser.wait_frames(2)
        assert any("boom" in e for e in browser.errors), browser.errors
        assert any("undefined_function" in e for e in browser.errors)
        assert browser.blocked == ["http://example.invalid/x.png"]
        fetched = browser.evaluate(
            "fetch('http://example.invalid/y.json')"
            ".then(() => 'loaded', () => 'failed')")
        assert fetched == "failed"
        assert browser.blocked == ["http://example.invalid/x.png",
                                   "http://example.invalid/y.json"]


def test_the_screenshot_command_shows_the_live_view_and_the_replay(
        chromium, tmp_path):
    """examples/screenshots.py (the README's pictures): the live Meshcat page
    and the replay page both render, with no JavaScript error."""
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "examples", "screenshots.py"),
         "--duration", "1.0", "--out", str(tmp_path)],
        check=False, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    for name in ("live_view.png", "replay.png"):
        pixels = _pixels((tmp_path / name).read_bytes())
        assert pixels.shape == (700, 1000, 3)
        assert pixels.std() > 10, name
