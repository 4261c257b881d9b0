"""The floor of this design's Python controller tick: what the minimum work
of each loop, as its systems are cut today, costs in pydrake, against the
time issue 11's 1.5× target allows it. It counts this design's plant calls
and per-system callbacks: a design with fewer systems, a fused tick or
compiled kernels has a lower floor; it is not a bound on Python loops.

    .venv/bin/python benchmarks/python_floor.py [--duration 2] [--out out/bench_floor]

A loop's controller side cannot cost less than the plant calls its equations
need (x(q), J, A, g once per tick: 5 calls; Ψ(x, a)a: SetVelocities,
CalcBiasTerm, CalcBiasSpatialAcceleration, once per evaluation) plus one
Python dispatch per callback that Drake makes into it. This script measures
each ingredient in isolation (CPU time, the minimum over repeats: what the
call costs on an idle core), counts the plant calls and the controller-side
callbacks of each loop per tick in an instrumented run
(benchmark.timed_callbacks), and compares their sum with the allowance
0.5 × reference_ideal's µs per tick (measured in the same process), i.e. what
a stack may add to the reference and stay within 1.5×. Prints one JSON
document (also written to OUT/floor.json).
"""

import argparse
import json
import os
import time
import timeit

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_osc.run import benchmark, runner
from drake_osc.math import opspace

STATION_SYSTEMS = {"ft_sensor", "joint_friction", "encoders",
                   "tool_contact_force"}
PLANT_CALLS_PER_BIAS = 3
PLANT_CALLS_PER_EVALUATION = 5


def _cpu_us(function, number=2000, repeat=5):
    return 1e6 * min(timeit.repeat(function, number=number, repeat=repeat,
                                   timer=time.process_time)) / number


class _Periodic(LeafSystem):
    """A discrete update that does nothing: the cost of one dispatch."""

    def __init__(self):
        super().__init__()
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._Update)

    def _Update(self, context, discrete_state):
        pass


def dispatch_us(systems=20, seconds=2.0):
    """CPU µs of one Python periodic-update callback (20 no-op systems)."""
    def simulate(count):
        builder = DiagramBuilder()
        for _ in range(count):
            builder.AddSystem(_Periodic())
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        start = time.process_time()
        simulator.AdvanceTo(seconds)
        return time.process_time() - start

    ticks = seconds / 1e-3
    return 1e6 * (min(simulate(systems + 1) for _ in range(3))
                  - min(simulate(1) for _ in range(3))) / (systems * ticks)


def plant_call_us(model, q):
    """CPU µs of the evaluation's 5 plant calls and of one bias term's 3."""
    plant, context = model.plant, model._context
    frame_E, frame_W, zero = model.frame_E, plant.world_frame(), np.zeros(3)
    kV = JacobianWrtVariable.kV
    qdot = np.full(6, 0.1)

    def evaluation():
        plant.SetPositions(context, q)
        frame_E.CalcPoseInWorld(context)
        plant.CalcJacobianSpatialVelocity(context, kV, frame_E, zero, frame_W,
                                          frame_W)
        plant.CalcMassMatrix(context)
        plant.CalcGravityGeneralizedForces(context)

    def bias():
        plant.SetVelocities(context, qdot)
        plant.CalcBiasTerm(context)
        plant.CalcBiasSpatialAcceleration(context, kV, frame_E, zero, frame_W,
                                          frame_W)

    return _cpu_us(evaluation), _cpu_us(bias)


def loop_counts(stack, duration):
    """(bias evaluations per tick, controller-side callbacks per tick)."""
    scenario = benchmark._scenario(stack, duration)
    timer = benchmark.CallbackTimer()
    counts = {"bias": 0}
    original = opspace.OperationalSpaceModel._velocity_products

    def counted(self, state, qdot):
        counts["bias"] += 1
        return original(self, state, qdot)

    opspace.OperationalSpaceModel._velocity_products = counted
    try:
        with benchmark.timed_callbacks(timer):
            loop = runner.build(scenario)
            timer.calls.clear()
            counts["bias"] = 0
            _, _, t_end, _, _ = runner.simulate(loop, duration)
    finally:
        opspace.OperationalSpaceModel._velocity_products = original
    ticks = t_end / scenario.station.control_period_s
    callbacks = sum(n for name, n in timer.calls.items()
                    if name not in STATION_SYSTEMS)
    return counts["bias"] / ticks, callbacks / ticks


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--out", default=os.path.join("out", "bench_floor"))
    args = parser.parse_args()

    reference = {step: benchmark.time_per_tick_us(
        benchmark.Stack("reference", "reference_ideal", step), args.duration)[0]
        for step in (1e-3, 2.5e-4)}
    probe = runner.build(benchmark._scenario(benchmark.STACKS[1], 0.1))
    q = np.asarray(probe.parts.q0_measured) + 0.01
    evaluation_us, bias_us = plant_call_us(probe.parts.model, q)
    dispatch = dispatch_us()
    rows = []
    for stack in benchmark.STACKS:
        if stack.scenario in (None, "reference_ideal"):
            continue
        biases, callbacks = loop_counts(stack, args.duration)
        floor = evaluation_us + biases * bias_us + callbacks * dispatch
        allowance = 0.5 * reference[stack.plant_time_step_s]
        rows.append({"label": stack.label,
                     "bias_evaluations_per_tick": round(biases, 2),
                     "controller_callbacks_per_tick": round(callbacks, 2),
                     "floor_us_per_tick": round(floor, 1),
                     "allowance_us_per_tick": round(allowance, 1),
                     "floor_over_allowance": round(floor / allowance, 2)})
    result = {"reference_ideal_us_per_tick": {f"{k * 1e3:g}ms": round(v, 1)
                                              for k, v in reference.items()},
              "plant_calls_of_one_evaluation_cpu_us": round(evaluation_us, 2),
              "plant_calls_of_one_bias_cpu_us": round(bias_us, 2),
              "python_callback_dispatch_cpu_us": round(dispatch, 2),
              "stacks": rows}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "floor.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
