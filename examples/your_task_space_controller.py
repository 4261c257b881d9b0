"""Your own task-space controller on the simulated PUMA, in a few lines.

A TaskSpaceController subclass implements one law, evaluated once per 1 ms
tick; the base class gives it the ports (opspace, the reference, x̂̇) and
latches Γ = JᵀF like the hardware loop. Here, an operational-space PD with
the model's inertia and gravity:

    F = Λ̂ (ẍ_d + K_d (ẋ_d − x̂̇) + K_p e) + p̂,   e = x_d − x (3.1),   Γ = JᵀF

and the velocity x̂̇ of the thesis' observer (3.3)–(3.4), which integrates
the same tick's F. The front end (drake_osc.run.front_end) adds what the
hardware computed from the encoders and the task; one more call connects the
controller.

Run:  python examples/your_task_space_controller.py --duration 10
"""

import argparse
from typing import NamedTuple

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.run.front_end import (VelocitySourceConfig,
                                     add_task_space_front_end,
                                     connect_task_space_controller)
from drake_osc.math.opspace import pose_error
from drake_osc.math.trajectories import Circle
from drake_osc.station.builder import StationConfig, make_station
from drake_osc.systems.task_space_controller import TaskSpaceController


class Command(NamedTuple):
    F: np.ndarray  # task force [N; N m] in W
    Gamma: np.ndarray  # joint torque [N m]
    e: np.ndarray  # x_d − x [m; rad]


class TaskSpacePD(TaskSpaceController):
    """F = Λ̂ (ẍ_d + K_d (ẋ_d − x̂̇) + K_p e) + p̂, Γ = JᵀF, with k_p [1/s²]
    and k_d [1/s] diagonal 6-vectors [x y z φx φy φz]."""

    def __init__(self, *, time_step, k_p, k_d):
        super().__init__(time_step=time_step, F_command_feedthrough=True)
        self._k_p, self._k_d = np.asarray(k_p), np.asarray(k_d)
        self.DeclareCommonOutputPorts()

    def CalcLaw(self, context):
        s, r = self.EvalOpspace(context), self.EvalReference(context)
        e = pose_error(s.p_WE, s.R_WE, r.p_WEd, r.R_WEd)
        xdot_hat = self.get_input_port_xdot_hat().Eval(context)
        F = s.Lambda @ (r.xddot_d + self._k_d * (r.xdot_d - xdot_hat)
                        + self._k_p * e) + s.p
        return Command(F=F, Gamma=s.J.T @ F, e=e)


def build(*, k_p=400.0, k_d=40.0):
    """Returns (diagram, tracking-error logger): the loop around the PUMA."""
    builder = DiagramBuilder()
    station = make_station(StationConfig(), builder=builder)
    front = add_task_space_front_end(
        builder, station, trajectory=Circle(amplitude_m=0.05, frequency_hz=0.1),
        # The observer's gain k [1/s]: the thesis' (3.62).
        velocity=VelocitySourceConfig(kind="observer", k=[200.0] * 3 + [60.0] * 3))
    controller = builder.AddNamedSystem("controller", TaskSpacePD(
        time_step=front.setup.control_period(), k_p=[k_p] * 6, k_d=[k_d] * 6))
    connect_task_space_controller(builder, front, controller)
    error_log = LogVectorOutput(controller.get_output_port_tracking_error(),
                                builder, front.setup.control_period())
    return builder.Build(), error_log


def run(*, duration=10.0, k_p=400.0, k_d=40.0):
    """Simulates; returns max |e| over the second half of the run as
    {"position_mm": [x, y, z], "orientation_deg": [x, y, z]}."""
    diagram, error_log = build(k_p=k_p, k_d=k_d)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    log = error_log.FindLog(simulator.get_context())
    late = log.sample_times() >= duration / 2
    e = np.abs(log.data()[:, late]).max(axis=1)
    return {"position_mm": (1e3 * e[:3]).tolist(),
            "orientation_deg": np.degrees(e[3:]).tolist()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0,
                        help="simulated seconds (default 10)")
    parser.add_argument("--k-p", type=float, default=400.0,
                        help="K_p on every axis [1/s^2] (default 400)")
    parser.add_argument("--k-d", type=float, default=40.0,
                        help="K_d on every axis [1/s] (default 40)")
    args = parser.parse_args(argv)
    errors = run(duration=args.duration, k_p=args.k_p, k_d=args.k_d)
    print("max |e| over the second half: position "
          + ", ".join(f"{v:.3f}" for v in errors["position_mm"])
          + " mm; orientation "
          + ", ".join(f"{v:.3f}" for v in errors["orientation_deg"]) + " deg")


if __name__ == "__main__":
    main()
