"""Unit-test one LeafSystem on its own: the observer-based controller (4.4).

The pattern for any 1 ms system of drake_osc: make the system, make its
context, FIX every input port (the task reference too: fix_reference_inputs
puts x_d(t), ẋ_d(t), ẍ_d(t) of a trajectory on the X_WEd, xdot_d, xddot_d
inputs), set the time, evaluate ONE periodic discrete update, and compare the new state with the equation written out by hand from
independent quantities (here straight from Drake's MultibodyPlant: M(q),
g(q), the Jacobian), not from the library's own helpers.

    e = x_d − x = [p_d − p; ½ (n × n_d + o × o_d + a × a_d)]     (3.1), (3.58)
    F = (k_s + k_nd)(ẋ_d + k_s e − x̂̇) + Λ[ẍ_d + k_s(ẋ_d − x̂̇)]
        + Ψ(x, x̂̇)(ẋ_d + k_s e) + p − k_i x̃                       (4.4)
    Γ = Jᵀ F,   Λ = J⁻ᵀ M J⁻¹,   p = J⁻ᵀ g

With x̂̇ = 0 the Coriolis term Ψ(x, 0)(·) vanishes (Ψ is linear in x̂̇), so the
expected torque needs only M, g and J.

Run:  python examples/unit_test_a_system.py
"""

import argparse

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_osc.thesis.presets import OC_K_ND, OC_K_S, ROC_K_I
from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.systems.opspace_dynamics import opspace_value
from drake_osc.systems.reference_source import fix_reference_inputs
from drake_osc.station.builder import DEFAULT_INITIAL_Q, make_control_plant
from drake_osc.math.trajectories import Circle, CircleTrajectory


def expected_torque(plant, frame_E, q, reference, x_tilde, k_s, k_nd, k_i):
    """(Γ, e) of (4.4) with x̂̇ = 0, from the plant directly."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X_WE = frame_E.CalcPoseInWorld(context)
    p_d, R_d, xd_dot, xd_ddot = reference
    R = X_WE.rotation().matrix()
    e_ori = 0.5 * sum(np.cross(R[:, i], R_d[:, i]) for i in range(3))  # (3.58)
    e = np.concatenate([p_d - X_WE.translation(), e_ori])
    J_wv = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, frame_E, np.zeros(3),
        plant.world_frame(), plant.world_frame())
    J = np.vstack([J_wv[3:], J_wv[:3]])  # Drake's rows are [ω; v]: reorder
    J_inv = np.linalg.inv(J)
    M = plant.CalcMassMatrix(context)
    g = -plant.CalcGravityGeneralizedForces(context)  # holding torque
    Lambda = J_inv.T @ M @ J_inv
    p = J_inv.T @ g
    F = ((k_s + k_nd) * (xd_dot + k_s * e) + Lambda @ (xd_ddot + k_s * xd_dot)
         + p - k_i * x_tilde)
    return J.T @ F, e


def run(*, t=2.0, q_offset_deg=0.5, seed=0):
    """One tick of ObserverBasedController at time t, the arm `q_offset_deg`
    off the start pose; returns the largest |difference| between the
    system and the written-out law (torque [N m], error [m, rad])."""
    plant, robot = make_control_plant()
    model = OperationalSpaceModel(plant, robot.tool_tip_frame)
    q0 = np.asarray(DEFAULT_INITIAL_Q)
    start = model.evaluate(q0)
    trajectory = CircleTrajectory(Circle(frequency_hz=0.1), start.p_WE,
                                  start.R_WE)
    k_s, k_nd, k_i = (np.asarray(v) for v in (OC_K_S, OC_K_ND, ROC_K_I))
    controller = ObserverBasedController(time_step=1e-3, k_s=k_s, k_nd=k_nd,
                                         k_i=k_i)

    # Inputs: a measured configuration, zero observed velocity, some x̃.
    rng = np.random.default_rng(seed)
    q = q0 + np.deg2rad(q_offset_deg) * rng.uniform(-1, 1, 6)
    x_tilde = 1e-4 * rng.uniform(-1, 1, 6)
    context = controller.CreateDefaultContext()
    context.SetTime(t)
    # The reference inputs: the circle at the tick time, x_d(t).
    fix_reference_inputs(controller, context, trajectory.pose_and_derivatives(t))
    controller.get_input_port_opspace().FixValue(
        context, opspace_value(model.evaluate(q)))
    controller.get_input_port_xdot_hat().FixValue(context, np.zeros(6))
    controller.get_input_port_x_tilde().FixValue(context, x_tilde)
    # f_hat (friction compensation) stays unconnected: it counts as zero.

    # One periodic update; the actuation and tracking_error ports are state.
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update)
    Gamma = controller.get_output_port_actuation().Eval(context)
    e = controller.get_output_port_tracking_error().Eval(context)

    Gamma_expected, e_expected = expected_torque(
        plant, robot.tool_tip_frame, q, trajectory.pose_and_derivatives(t),
        x_tilde, k_s, k_nd, k_i)
    return {
        "torque_error_Nm": float(np.max(np.abs(Gamma - Gamma_expected))),
        "torque_scale_Nm": float(np.max(np.abs(Gamma_expected))),
        "tracking_error_error": float(np.max(np.abs(e - e_expected))),
        # From any input, the reference ones included: Γ is latched state.
        "has_direct_feedthrough_to_actuation": any(
            controller.HasDirectFeedthrough(
                i, controller.get_output_port_actuation().get_index())
            for i in range(controller.num_input_ports())),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time", type=float, default=2.0,
                        help="tick time t [s] (the reference x_d(t))")
    parser.add_argument("--offset", type=float, default=0.5,
                        help="joint offsets from the start pose, up to [deg]")
    parser.add_argument("--duration", type=float, default=None,
                        help="accepted for a uniform interface (one tick "
                             "whatever its value)")
    args = parser.parse_args()
    result = run(t=args.time, q_offset_deg=args.offset)
    ok = (result["torque_error_Nm"] <= 1e-9 * max(1.0, result["torque_scale_Nm"])
          and result["tracking_error_error"] <= 1e-12
          and not result["has_direct_feedthrough_to_actuation"])
    for key, value in result.items():
        print(f"{key}: {value}")
    print("PASS" if ok else "FAIL")
    raise SystemExit(0 if ok else 1)


if __name__ == "__main__":
    main()
