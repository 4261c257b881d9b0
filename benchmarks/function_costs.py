"""CPU cost of the per-tick math functions of a checkout, for before/after
comparisons of the 1 ms loop's code.

    .venv/bin/python benchmarks/function_costs.py [ROOT]

ROOT: the repository to import drake_osc from (default: this one), e.g. a
`git worktree add /tmp/before <commit>` of an earlier commit, so that the same
command times old and new code. Each figure is the minimum CPU time over 7
repeats of 1000 calls, in µs, on the ch9_adaptive scenario's start pose
(+0.01 rad per joint) and its circle at t = 0.3 s: what the call costs on an
idle core. observer_step includes a fresh OperationalSpaceModel.evaluate
(nothing cached from a previous call). Prints one JSON line.
"""

import json
import os
import sys
import time
import timeit

ROOT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                       os.path.join(os.path.dirname(__file__), os.pardir))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

import drake_osc  # noqa: E402
try:  # drake_osc.run since a646c25; drake_osc.loops in earlier worktrees
    from drake_osc.run import runner  # noqa: E402
    from drake_osc.run.scenario import load_scenario  # noqa: E402
except ImportError:
    from drake_osc.loops import runner  # noqa: E402
    from drake_osc.loops.scenario import load_scenario  # noqa: E402
from drake_osc.math import opspace  # noqa: E402
from drake_osc.systems import force_motion  # noqa: E402
from drake_osc.systems import velocity_estimators  # noqa: E402
from drake_osc.systems.observer_controller import (  # noqa: E402
    observer_based_control_law)


def cpu_us(function, number=1000):
    return round(1e6 * min(timeit.repeat(function, number=number, repeat=7,
                                         timer=time.process_time)) / number, 1)


def main():
    if not os.path.abspath(drake_osc.__file__).startswith(ROOT):
        raise SystemExit(f"drake_osc imported from {drake_osc.__file__}, "
                         f"not {ROOT}")
    scenario = load_scenario("ch9_adaptive")
    scenario.duration_s = 0.1
    loop = runner.build(scenario)
    model = loop.parts.model
    q = np.asarray(loop.parts.q0_measured) + 0.01
    state = model.evaluate(q)
    reference = loop.parts.trajectory.pose_and_derivatives(0.3)
    k, zero, small = np.full(6, 100.0), np.zeros(6), np.full(6, 0.01)
    controller = loop.systems["controller"]
    params = controller.parameters()
    X_TS = controller._X_TS
    F_d = params.desired_wrench_W()

    def step(integrator):
        return lambda: velocity_estimators.observer_step(
            model.evaluate(q), q, small, small, zero, k, k, 1e-3,
            integrator=integrator)

    print(json.dumps({
        "root": ROOT,
        "evaluate": cpu_us(lambda: model.evaluate(q)),
        "orientation_error": cpu_us(lambda: opspace.orientation_error(
            state.R_WE, reference[1])),
        "bias": cpu_us(lambda: state.bias(small)),
        "observer_step_euler": cpu_us(step("euler")),
        "observer_step_rk4": cpu_us(step("rk4")),
        "observer_based_control_law": cpu_us(
            lambda: observer_based_control_law(state, reference, small, small,
                                               zero, k, k, k)),
        "parallel_force_motion_law": cpu_us(
            lambda: force_motion.parallel_force_motion_law(
                state, reference, small, small, zero, small, 2, 1.0, zero,
                0.001, params, X_TS, F_d)),
    }))


if __name__ == "__main__":
    main()
