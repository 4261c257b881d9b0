"""An arm's rigid-body model as arrays, read once from a finalized
MultibodyPlant, for the compiled terms of kernels.serial_chain.

    SerialChain.from_plant(plant, frame_E)   the arrays (or UnsupportedChain)
    chain.plant_terms(q)                     (p_WE, R_WE, J_spatial, A, g)
    chain.velocity_terms(qdot)               (C(q, q̇)q̇, J̇q̇ of E) at the last q

What it reads, at the plant's default parameters (the controllers' model has
no other): each body's spatial inertia, each joint's frames on parent and
child, each revolute axis, each actuator's reflected rotor inertia, the
gravity field, and E's pose in its body. What it supports: a tree of
revolute and weld joints from the world (an arm, its sensor and tool
welded on); any other joint type is UnsupportedChain, and the caller
(math.opspace.OperationalSpaceModel) keeps Drake's calls.
"""

import numpy as np
from pydrake.multibody.tree import JointIndex

from drake_osc.kernels import serial_chain as kernels

_REVOLUTE, _WELD = "revolute", "weld"


def _put(row, at, values):
    """row[at:] = values, flattened row-major (a 3×3 as 9 entries)."""
    values = np.asarray(values, dtype=float).ravel()
    row[at:at + values.size] = values


class UnsupportedChain(ValueError):
    """The plant holds a joint the compiled terms do not model."""


class SerialChain:
    """kernels.serial_chain's packed arrays of one arm (bodies, all but the
    world, in topological order; joint k's velocity index k) and its
    kinematics at the last plant_terms(q), as a plant context holds its
    positions."""

    def __init__(self, body, topology, tip, body_E):
        self.body, self.topology, self.tip = body, topology, tip
        self.body_E = int(body_E)
        self.num_velocities = topology.shape[1] - kernels.SUPPORTS
        self._kinematics = np.zeros((body.shape[0],
                                     kernels.KINEMATICS_WIDTH))
        for array in (body, topology, tip):
            array.setflags(write=False)

    @classmethod
    def from_plant(cls, plant, frame_E):
        """The arrays of `plant` (finalized; revolute and weld joints only,
        else UnsupportedChain naming the joint) with E = frame_E."""
        context = plant.CreateDefaultContext()
        world = plant.world_body().index()
        inboard = {}
        for index in range(plant.num_joints()):
            joint = plant.get_joint(JointIndex(index))
            if joint.type_name() not in (_REVOLUTE, _WELD):
                raise UnsupportedChain(
                    f"joint {joint.name()!r} is a {joint.type_name()} joint; "
                    "the compiled terms model revolute and weld joints only")
            inboard[joint.child_body().index()] = joint
        order, depth = [], {world: 0}
        pending = sorted(inboard)
        while pending:  # a parent before its children
            ready = [b for b in pending
                     if inboard[b].parent_body().index() in depth]
            if not ready:
                raise UnsupportedChain("the joints do not form a tree from "
                                       "the world")
            for b in ready:
                depth[b] = depth[inboard[b].parent_body().index()] + 1
                order.append(b)
            pending = [b for b in pending if b not in depth]
        position = {b: i for i, b in enumerate(order)}
        n, nv = len(order), plant.num_velocities()
        body = np.zeros((n, kernels.BODY_WIDTH))
        topology = np.full((n, kernels.SUPPORTS + nv), -1, dtype=np.int64)
        topology[:, kernels.SUPPORTS:] = 0
        supports = topology[:, kernels.SUPPORTS:]
        for i, b in enumerate(order):
            joint, row = inboard[b], body[i]
            parent = joint.parent_body().index()
            X_PF = joint.frame_on_parent().CalcPoseInBodyFrame(context)
            X_MB = joint.frame_on_child().CalcPoseInBodyFrame(context).inverse()
            if joint.type_name() == _WELD:
                X_PF = X_PF.multiply(joint.X_FM())
            else:
                axis = np.asarray(joint.revolute_axis(), dtype=float)
                _put(row, kernels.AXIS_F, axis / np.linalg.norm(axis))
                topology[i, kernels.DOF] = joint.velocity_start()
                supports[i, joint.velocity_start()] = 1
            if parent != world:
                topology[i, kernels.PARENT] = position[parent]
                supports[i] |= supports[position[parent]]
            _put(row, kernels.R_PF, X_PF.rotation().matrix())
            _put(row, kernels.P_PF, X_PF.translation())
            _put(row, kernels.R_MB, X_MB.rotation().matrix())
            _put(row, kernels.P_MB, X_MB.translation())
            M_BBo_B = plant.get_body(b).CalcSpatialInertiaInBodyFrame(context)
            com = M_BBo_B.get_com()
            row[kernels.MASS] = M_BBo_B.get_mass()
            _put(row, kernels.COM_B, com)
            _put(row, kernels.I_CM_B, M_BBo_B.Shift(com)
                 .CalcRotationalInertia().CopyToFullMatrix3())
        tip = np.zeros(kernels.REFLECTED + nv)
        X_BE = frame_E.CalcPoseInBodyFrame(context)
        _put(tip, kernels.R_BE, X_BE.rotation().matrix())
        _put(tip, kernels.P_BE, X_BE.translation())
        _put(tip, kernels.GRAVITY_W, plant.gravity_field().gravity_vector())
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(index)
            tip[kernels.REFLECTED + actuator.joint().velocity_start()] += (
                actuator.calc_reflected_inertia(context))
        return cls(body, topology, tip, position[frame_E.body().index()])

    def kernel_arguments(self):
        """(body, topology, tip, body_E, kinematics): the arguments of the
        kernels at the last plant_terms' q (kernels.fused's ..._with_terms)."""
        return (self.body, self.topology, self.tip, self.body_E,
                self._kinematics)

    def another(self):
        """The same arm with kinematics of its own (as a second context)."""
        return SerialChain(self.body, self.topology, self.tip, self.body_E)

    def set_positions(self, q):
        """The kinematics at q [rad], for velocity_terms."""
        kernels.chain_kinematics(q, self.body, self.topology, self._kinematics)

    def plant_terms(self, q):
        """(p_WE, R_WE, J_spatial ([J_ω; J_v]), A, g) at q [rad] (views of
        one new array), the kinematics kept for velocity_terms."""
        nv = self.num_velocities
        out = kernels.chain_plant_terms(q, self.body, self.topology, self.tip,
                                        self.body_E, self._kinematics)
        end_J = 12 + 6 * nv
        return (out[:3], out[3:12].reshape(3, 3),
                out[12:end_J].reshape(6, nv),
                out[end_J:end_J + nv * nv].reshape(nv, nv),
                out[end_J + nv * nv:])

    def velocity_terms(self, qdot):
        """(C(q, q̇)q̇ [N m], [α_E; a_E] at q̈ = 0) at the last plant_terms'
        q, q̇ [rad/s] (views of one new array)."""
        out = kernels.chain_velocity_terms(qdot, self.body, self.topology,
                                           self.tip, self.body_E,
                                           self._kinematics)
        return out[:self.num_velocities], out[self.num_velocities:]

    def velocity_terms_at(self, qdots):
        """velocity_terms at each row of qdots (k × nv), one compiled call:
        a (k × (nv + 6)) array, row i [C q̇; α_E; a_E] at qdots[i]."""
        return kernels.chain_velocity_terms_at(
            qdots, self.body, self.topology, self.tip, self.body_E,
            self._kinematics)
