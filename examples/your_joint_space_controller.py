"""Your own joint-space controller on the simulated PUMA: a LeafSystem of
its own, on the front end's ports.

    Γ = K_p (q_d − q_m) − K_d q̂̇ + ĝ(q_m)

with q_m the encoders' angles, q̂̇ the thesis' baseline velocity (backward
difference + a 100 Hz Butterworth, (3.64)) and ĝ the nominal model's
gravity torque (the front end's opspace output, computed once a tick). The
torque is latched every 1 ms, as the hardware loop did. q_d is the start
pose plus a step of `step_deg` on every joint.

Run:  python examples/your_joint_space_controller.py --duration 3
"""

import argparse

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.thesis import presets as thesis
from drake_osc.run.front_end import (VelocitySourceConfig,
                                       add_task_space_front_end)
from drake_osc.math.trajectories import Hold
from drake_osc.station.builder import StationConfig, make_station
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value


class JointPDGravity(LeafSystem):
    """Γ⁺ = K_p (q_d − q_m) − K_d q̂̇ + ĝ(q_m), every time_step (k_p [N m/rad],
    k_d [N m s/rad], 6 each). Inputs q_measured, qdot_hat, opspace; output
    actuation (the latched Γ)."""

    def __init__(self, *, time_step, q_d, k_p, k_d):
        super().__init__()
        self._q_d, self._k_p, self._k_d = (np.asarray(v, dtype=float)
                                           for v in (q_d, k_p, k_d))
        self._q = self.DeclareVectorInputPort("q_measured", 6)
        self._qdot = self.DeclareVectorInputPort("qdot_hat", 6)
        self._opspace = self.DeclareAbstractInputPort("opspace",
                                                      opspace_value())
        state = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._Update)
        self.DeclareStateOutputPort("actuation", state)

    def _Update(self, context, discrete_state):
        q, qdot = self._q.Eval(context), self._qdot.Eval(context)
        g = eval_opspace(self._opspace, context, "JointPDGravity").g
        discrete_state.set_value(0, self._k_p * (self._q_d - q)
                                 - self._k_d * qdot + g)


def build(*, step_deg=5.0):
    """Returns (diagram, q_measured logger, q_d): the loop around the PUMA."""
    builder = DiagramBuilder()
    station = make_station(StationConfig(), builder=builder)
    front = add_task_space_front_end(
        builder, station, trajectory=Hold(),
        velocity=VelocitySourceConfig(kind="backward_difference",
                                      filter_cutoff_hz=thesis.BD_CUTOFF_HZ))
    q_d = front.setup.q0_measured + np.radians(step_deg)
    controller = builder.AddNamedSystem("controller", JointPDGravity(
        time_step=front.setup.control_period(), q_d=q_d,
        k_p=[2000, 2000, 1000, 100, 100, 50], k_d=[40, 40, 20, 2, 2, 1]))
    for name in ("q_measured", "qdot_hat", "opspace"):
        builder.Connect(front.output(name), controller.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"),
                    front.input("actuation"))
    q_log = LogVectorOutput(front.output("q_measured"), builder, 1e-3)
    return builder.Build(), q_log, q_d


def run(*, duration=3.0, step_deg=5.0):
    """Simulates the step; returns {"final_error_deg": |q_d − q_m| at the end
    per joint, "overshoot_deg": the largest excursion past q_d per joint}."""
    diagram, q_log, q_d = build(step_deg=step_deg)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    q = q_log.FindLog(simulator.get_context()).data()
    past = (q - q_d[:, None]) * np.sign(step_deg)
    return {"final_error_deg": np.degrees(np.abs(q_d - q[:, -1])).tolist(),
            "overshoot_deg": np.degrees(np.maximum(past.max(axis=1), 0.0)
                                        ).tolist()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0,
                        help="simulated seconds (default 3)")
    parser.add_argument("--step-deg", type=float, default=5.0,
                        help="the step on every joint [deg] (default 5)")
    args = parser.parse_args(argv)
    result = run(duration=args.duration, step_deg=args.step_deg)
    print("final |q_d - q| [deg]: "
          + ", ".join(f"{v:.3f}" for v in result["final_error_deg"]))
    print("overshoot [deg]:       "
          + ", ".join(f"{v:.3f}" for v in result["overshoot_deg"]))


if __name__ == "__main__":
    main()
