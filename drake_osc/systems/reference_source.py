"""The task reference on ports: any trajectory as x_d(t), ẋ_d(t), ẍ_d(t).

    X_WEd   = (R_WEd(t), p_WEd(t))                 the desired tool pose in W
    xdot_d  = [v_d(t); ω_d(t)]                      in W, translation first
    xddot_d = [a_d(t); α_d(t)]                      in W, translation first

(the thesis' order [x y z φx φy φz], that of every task-space vector in
drake_osc; Drake's SpatialVelocity puts ω first). These are the reference
input ports of every task-space controller (systems.task_space_controller)
and of the friction adapter's "desired" and "filtered" laws; a user's planner,
waypoint path or teleoperation system can feed them instead.
"""

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.math.trajectories import OperationalReference

REFERENCE_PORTS = ("X_WEd", "xdot_d", "xddot_d")


def reference_from_ports(X_WEd, xdot_d, xddot_d):
    """The OperationalReference of the three reference port values."""
    return OperationalReference(X_WEd.translation(), X_WEd.rotation().matrix(),
                                xdot_d, xddot_d)


class TaskReferenceSource(LeafSystem):
    """x_d(t) of a trajectory: X_WEd, xdot_d, xddot_d at the context's time.

        (p_WEd, R_WEd, ẋ_d, ẍ_d) = trajectory.pose_and_derivatives(t)

    .. pydrake_system::
        name: TaskReferenceSource
        output_ports:
        - X_WEd
        - xdot_d
        - xddot_d

    `trajectory`: any object with pose_and_derivatives(t) ->
    OperationalReference (drake_osc.math.trajectories: Circle, Waypoints,
    Hold, or a user's own). Timing: no state; the outputs are the trajectory at
    the current time, evaluated once per time (a cache entry the three ports
    share), so a controller updating at t_k reads x_d(t_k).
    """

    def __init__(self, trajectory):
        super().__init__()
        if not callable(getattr(trajectory, "pose_and_derivatives", None)):
            raise ValueError(
                "TaskReferenceSource: trajectory must have a method "
                "pose_and_derivatives(t) -> OperationalReference(p_WEd, R_WEd, "
                "xdot_d, xddot_d), e.g. drake_osc.math.trajectories."
                f"CircleTrajectory; got {type(trajectory).__name__}")
        self._trajectory = trajectory
        self._reference = self.DeclareCacheEntry(
            "x_d(t)", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=self._CalcReference), {self.time_ticket()})
        ticket = {self._reference.ticket()}
        self._X_port = self.DeclareAbstractOutputPort(
            "X_WEd", alloc=lambda: AbstractValue.Make(RigidTransform()),
            calc=self._CalcPose, prerequisites_of_calc=ticket)
        self._xdot_port = self.DeclareVectorOutputPort(
            "xdot_d", 6, self._CalcTwist, prerequisites_of_calc=ticket)
        self._xddot_port = self.DeclareVectorOutputPort(
            "xddot_d", 6, self._CalcAcceleration, prerequisites_of_calc=ticket)

    def trajectory(self):
        return self._trajectory

    def get_output_port_X_WEd(self):
        return self._X_port

    def get_output_port_xdot_d(self):
        return self._xdot_port

    def get_output_port_xddot_d(self):
        return self._xddot_port

    def _CalcReference(self, context, value):
        value.set_value(self._trajectory.pose_and_derivatives(context.get_time()))

    def _CalcPose(self, context, output):
        reference = self._reference.Eval(context)
        output.set_value(RigidTransform(RotationMatrix(reference.R_WEd),
                                        reference.p_WEd))

    def _CalcTwist(self, context, output):
        output.SetFromVector(self._reference.Eval(context).xdot_d)

    def _CalcAcceleration(self, context, output):
        output.SetFromVector(self._reference.Eval(context).xddot_d)


def connect_reference(builder, source, system):
    """Connects the three reference outputs of `source` (a TaskReferenceSource,
    or any system with X_WEd, xdot_d, xddot_d outputs) to the inputs of
    `system` of the same names that it has."""
    for name in REFERENCE_PORTS:
        if system.HasInputPort(name):
            builder.Connect(source.GetOutputPort(name), system.GetInputPort(name))


def fix_reference_inputs(system, context, reference):
    """Fixes the reference inputs (X_WEd, xdot_d, xddot_d, those `system` has)
    in `context` to an OperationalReference: for unit tests of one system,
    e.g. fix_reference_inputs(controller, context,
    trajectory.pose_and_derivatives(t))."""
    values = {"X_WEd": RigidTransform(RotationMatrix(reference.R_WEd),
                                      reference.p_WEd),
              "xdot_d": reference.xdot_d, "xddot_d": reference.xddot_d}
    for name, value in values.items():
        if system.HasInputPort(name):
            system.GetInputPort(name).FixValue(context, value)
