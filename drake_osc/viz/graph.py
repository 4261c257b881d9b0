"""Pictures of a scenario's closed-loop diagram (Graphviz).

    drake-osc graph NAME|FILE.yaml [--out FILE.svg] [--max-depth N] [--set k=v ...]

builds the closed loop exactly as `drake-osc run` does (scenario.build_closed_loop)
and renders `diagram.GetGraphvizString(max_depth=...)` with Graphviz's `dot`:
max_depth=2 shows the station's and the controllers' systems and every port
connection between them. A `.dot` output file gets the Graphviz text itself
(no `dot` needed); any other suffix is passed to `dot -T<suffix>` (svg, png,
pdf).
"""

import os
import shutil
import subprocess

INSTALL_HINT = ("Graphviz's `dot` program is not on PATH; install it with "
                "`apt-get install graphviz` (Debian/Ubuntu), `brew install "
                "graphviz` (macOS), or write the text with --out FILE.dot")


class GraphvizMissing(RuntimeError):
    """`dot` is not installed; the message says how to install it."""


def graphviz_text(diagram, max_depth=2):
    """The Graphviz source of a Drake diagram, `max_depth` levels deep."""
    return diagram.GetGraphvizString(max_depth=max_depth)


def render(dot_text, path, *, dot=None, timeout=120):
    """Writes dot_text to `path`: as text for .dot, else via `dot -T<suffix>`.
    Raises GraphvizMissing when `dot` is needed and missing."""
    suffix = os.path.splitext(path)[1].lstrip(".").lower() or "svg"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    if suffix in ("dot", "gv"):
        with open(path, "w") as f:
            f.write(dot_text)
        return path
    dot = dot or shutil.which("dot")
    if dot is None:
        raise GraphvizMissing(INSTALL_HINT)
    result = subprocess.run([dot, f"-T{suffix}", "-o", path], input=dot_text,
                            check=False, text=True, capture_output=True,
                            timeout=timeout)
    if result.returncode != 0:
        message = result.stderr.strip().splitlines()
        raise RuntimeError(f"dot -T{suffix} failed: "
                           f"{message[0] if message else result.returncode}")
    return path


def write_scenario_graph(scenario, path, *, max_depth=2):
    """Builds the scenario's closed loop and writes its diagram to `path`."""
    from drake_osc.run.scenario import build_closed_loop

    suffix = os.path.splitext(path)[1].lower()
    if suffix not in (".dot", ".gv") and shutil.which("dot") is None:
        raise GraphvizMissing(INSTALL_HINT)  # before the (slower) build
    loop = build_closed_loop(scenario)
    return render(graphviz_text(loop.diagram, max_depth), path)
