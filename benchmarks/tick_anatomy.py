"""Where the fast path's compiled tick spends its time, measured inside the
simulator, and what a call costs there against the same call alone.

    .venv/bin/python benchmarks/tick_anatomy.py [--scenario ch4_roc] [--duration 2]

Builds the scenario with controller.fused=true as `drake-osc run` does, at
its own plant step, advances it 0.3 s (the kernels compiled or loaded),
then, over `duration` simulated seconds, times each part of the tick with
time.perf_counter: the plant's terms (OperationalSpaceModel.plant_terms: one
compiled call, or Drake's 5 with dynamics "drake"), the reference, the two
compiled calls of kernels.fused (the first, the begin, computes the Psi
terms' velocity products too when the model's terms are compiled; on
Drake's calls they are velocity_terms, timed as its own part), and the whole
compiled tick (less the probes below). The same run also times, inside
every tick, two fixed calls (a numpy 6×6 product and a 3-argument kernel,
kernels.observer.rate) and the tick's begin made a second time at once with
the same arguments; afterwards it times the same calls alone in a loop.
Each timer adds about a microsecond to what it wraps. Prints one JSON
document of µs per tick (or per call).
"""

import argparse
import json
import time

import numpy as np

from drake_osc.kernels import fused as fused_kernels
from drake_osc.kernels import observer as observer_kernels
from drake_osc.run import benchmark
from drake_osc.run.scenario import load_scenario
from drake_osc.systems import fused_controller


class Timers:
    """Wall time per label, of wrapped functions."""

    def __init__(self):
        self.seconds = {}

    def wrap(self, owner, name, label):
        function = getattr(owner, name)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.seconds[label] = (self.seconds.get(label, 0.0)
                                       + time.perf_counter() - start)
        setattr(owner, name, timed)


class KernelNamespace:
    """kernels.fused as the fused controller sees it, with timed entries."""

    def __init__(self, timers, probes):
        for name in dir(fused_kernels):
            if not name.startswith("_"):
                setattr(self, name, getattr(fused_kernels, name))
        matrix, vector = np.eye(6) + 0.1, np.ones(6)

        def probed(begin):
            def probed_begin(*args):
                start = time.perf_counter()
                result = begin(*args)
                first = time.perf_counter()
                begin(*args)
                again = time.perf_counter()
                matrix @ vector
                product = time.perf_counter()
                observer_kernels.rate(matrix, vector, vector)
                call = time.perf_counter()
                for label, seconds in (
                        ("begin, first call", first - start),
                        ("begin, again at once", again - first),
                        ("numpy 6x6 @ 6-vector", product - again),
                        ("3-argument kernel call", call - product)):
                    probes[label] = probes.get(label, 0.0) + seconds
                probes["begin"] = begin, args
                return result
            return probed_begin
        # The begin the tick calls: with the Psi terms when the model's
        # terms are compiled, without them on Drake's calls.
        for name in ("observer_tick_begin", "observer_tick_begin_with_terms"):
            setattr(self, name, probed(getattr(fused_kernels, name)))
        timers.wrap(self, "observer_tick_end", "observer_tick_end")


def alone_us(function, *args, repeats=20000):
    function(*args)
    start = time.perf_counter()
    for _ in range(repeats):
        function(*args)
    return 1e6 * (time.perf_counter() - start) / repeats


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ch4_roc",
                        help="an observer-based scenario (a ch. 8/9 contact "
                             "one too: its force law's kernel is inside "
                             "'the compiled tick')")
    parser.add_argument("--duration", type=float, default=2.0)
    options = parser.parse_args()
    timers, probes = Timers(), {}
    fused_controller.kernels = KernelNamespace(timers, probes)
    # The scenario's own plant step (the contact scenarios' 0.0625 ms).
    stack = benchmark.Stack(
        "anatomy", options.scenario,
        load_scenario(options.scenario).station.plant_time_step_s,
        benchmark.FUSED)
    simulator, period = benchmark._simulator(stack, options.duration + 0.3)
    simulator.AdvanceTo(0.3)
    controller = next(system for system in simulator.get_system().GetSystems()
                      if isinstance(system,
                                    fused_controller.FusedTaskSpaceController))
    timers.wrap(controller._model, "plant_terms", "plant_terms")
    timers.wrap(controller._model, "velocity_terms",
                "velocity_terms (all of a tick)")
    timers.wrap(controller._trajectory, "pose_and_derivatives", "reference")
    timers.wrap(controller, "_compiled", "the compiled tick, all of it")
    timers.seconds.clear()
    probes.clear()
    start = time.perf_counter()
    simulator.AdvanceTo(0.3 + options.duration)
    ticks = options.duration / period
    begin, args = probes.pop("begin")
    # The tick without the probes' three extra calls.
    timers.seconds["the compiled tick, all of it"] -= sum(
        probes[label] for label in ("begin, again at once",
                                    "numpy 6x6 @ 6-vector",
                                    "3-argument kernel call"))
    matrix, vector = np.eye(6) + 0.1, np.ones(6)
    print(json.dumps({
        "scenario": options.scenario,
        "dynamics": controller._model.dynamics,
        "us_per_tick": 1e6 * (time.perf_counter() - start) / ticks,
        "in_the_loop_us": {label: round(1e6 * seconds / ticks, 1)
                           for label, seconds in {**timers.seconds,
                                                  **probes}.items()},
        "alone_us": {
            "begin": round(alone_us(begin, *args), 1),
            "numpy 6x6 @ 6-vector": round(alone_us(np.matmul, matrix, vector), 1),
            "3-argument kernel call": round(alone_us(
                observer_kernels.rate, matrix, vector, vector), 1)},
    }, indent=2))


if __name__ == "__main__":
    main()
