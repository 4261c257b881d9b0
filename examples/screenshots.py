"""The README's screenshots: the live view and the replay, in headless Chromium.

Runs the ch. 8 contact task (ch8_oc_damping: the approach, the impact, then
pressing with 10 N while the tool circles) with the live view of
drake_osc.run.live_view on a localhost Meshcat, as `drake-osc run
ch8_oc_damping --meshcat` does, and screenshots the live page at the run's
end (the arm, the contact force as Drake's ContactVisualizer draws it, the
desired path in green, the tool tip's trail in orange). Then it writes the
run's self-contained replay.html (drake_osc.viz.replay, as `drake-osc run ...
--html`) and screenshots it, offline, at the same time. Chromium is driven by drake_osc.viz.browser
(Debian's `chromium`: apt-get install chromium).

Run:  python examples/screenshots.py [--duration 7.5] [--out examples/figures]
      writes OUT/live_view.png and OUT/replay.png
"""

import argparse
import os
import tempfile
import time

from drake_osc.run.live_view import start_meshcat
from drake_osc.run.runner import run as run_scenario
from drake_osc.run.scenario import load_scenario
from drake_osc.viz.browser import HeadlessChromium, show_animation_time
from drake_osc.viz.replay import write_replay_html

SCENARIO = "ch8_oc_damping"
FIGURES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "figures")
SIZE = (1000, 700)


def _shoot(url, path, *, offline, replay_time=None):
    """Loads `url`, waits until it has drawn, writes the PNG; returns the
    page's JavaScript errors."""
    with HeadlessChromium(width=SIZE[0], height=SIZE[1],
                          offline=offline) as browser:
        browser.load(url)
        browser.wait_frames(10)
        if replay_time is not None:
            show_animation_time(browser, replay_time)
        else:  # the live page receives the scene over its websocket
            time.sleep(1.0)
            browser.wait_frames(10)
        browser.screenshot(path)
        return browser.errors + [f"blocked {url}" for url in browser.blocked]


def run(*, duration=7.5, out_dir=FIGURES):
    """Writes out_dir/live_view.png and out_dir/replay.png; returns
    {"live_view": path, "replay": path, "errors": [...]}."""
    scenario = load_scenario(SCENARIO, [f"duration_s={duration!r}"])
    meshcat = start_meshcat(port=0)  # localhost, an ephemeral port
    result = run_scenario(scenario, name=SCENARIO, meshcat=meshcat)
    os.makedirs(out_dir, exist_ok=True)
    live = os.path.join(out_dir, "live_view.png")
    errors = _shoot(meshcat.web_url(), live, offline=False)
    replay = os.path.join(out_dir, "replay.png")
    with tempfile.TemporaryDirectory() as tmp:
        page, _ = write_replay_html(result, os.path.join(tmp, "replay.html"))
        errors += _shoot("file://" + os.path.abspath(page), replay,
                         offline=True, replay_time=scenario.duration_s)
    return {"live_view": live, "replay": replay, "errors": errors}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=7.5,
                        help="simulated seconds of the run (default 7.5: one "
                             "circle drawn, the tool pressing)")
    parser.add_argument("--out", default=FIGURES,
                        help="where to write the PNGs (default examples/figures)")
    args = parser.parse_args()
    shots = run(duration=args.duration, out_dir=args.out)
    for error in shots["errors"]:
        print(f"page error: {error}")
    print(shots["live_view"])
    print(shots["replay"])
    return 1 if shots["errors"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
