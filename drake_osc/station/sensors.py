"""What the controllers get of the simulated robot: encoders and a wrist F/T sensor.

Plus one truth system for metrics: the contact force the tool really exerts.

Sign conventions, used everywhere in drake_osc (thesis (2.16)):
  * ``F_S`` (the F/T reading, sensor frame S = the tool's measuring face) is the
    wrench [f; τ] that the tool exerts on the sensor, moments about S's origin.
    Untared, at rest and out of contact, it is the tool's weight (f_z < 0 with the
    tool pointing down... in S, the weight's direction). Tared at rest, it is the
    wrench the environment exerts on the tool, plus the tool's inertial forces
    when it accelerates: the thesis' f_sensor.
  * ``f_contact`` = −f_sensor (expressed in W) is the force the robot exerts on the
    environment: pressing down on a table gives f_contact_z < 0, so the thesis'
    desired force f_d = −10 N along Z means pressing with 10 N.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem


_FORCE_FIRST = np.array([3, 4, 5, 0, 1, 2])


def counts_per_radian(counts_per_degree):
    """c = |counts per degree| · 180/π, per joint: the encoders' resolution
    in counts per radian (station.encoders.counts_per_degree)."""
    return np.abs(np.asarray(counts_per_degree, dtype=float)) * 180.0 / np.pi


def quantize(q, counts_per_radian):
    """q_measured = round(q · c) / c: an encoder of c counts per radian.

    Rounds to the nearest count (an incremental encoder zeroed at an index pulse
    has no half-count bias), so |q_measured − q| ≤ 1/(2c).
    """
    return np.round(q * counts_per_radian) / counts_per_radian


def _tick_rng(seed, tick):
    """A generator that depends only on (seed, tick): reruns give the same noise."""
    return np.random.default_rng([int(seed), int(tick)])


class Encoders(LeafSystem):
    """Quantized joint encoders (with optional white noise in counts).

        q_measured = round((q + n) · c) / c,    n ~ N(0, (σ_counts / c)²) per tick

    with c the counts per radian of each joint (the PUMA's: 173.92 … 106.51 counts
    per degree, drake_osc.station.puma560). The output is a pure function of the plant's
    state at the current time (no delay of its own); noise is drawn afresh every
    `noise_period` seconds from a generator seeded by (seed, tick index), so a
    run is repeatable.

    .. pydrake_system::
        name: Encoders
        input_ports:
        - state
        output_ports:
        - q_measured
    """

    def __init__(self, counts_per_degree, *, noise_std_counts=0.0, seed=0,
                 noise_period=1e-3):
        super().__init__()
        counts_per_degree = np.asarray(counts_per_degree, dtype=float)
        if counts_per_degree.ndim != 1 or np.any(counts_per_degree <= 0):
            raise ValueError(
                f"encoders.counts_per_degree = {counts_per_degree.tolist()}: "
                "expected one positive number per joint")
        if not noise_std_counts >= 0.0:
            raise ValueError(
                f"encoders.noise_std_counts = {noise_std_counts}: must be >= 0")
        self._n = counts_per_degree.size
        self._counts_per_radian = counts_per_radian(counts_per_degree)
        self._noise_std = noise_std_counts / self._counts_per_radian
        self._noisy = bool(np.any(self._noise_std > 0))
        self._seed = seed
        self._noise_period = noise_period
        self._state_port = self.DeclareVectorInputPort("state", 2 * self._n)
        self._q_port = self.DeclareVectorOutputPort(
            "q_measured", self._n, self._CalcMeasured)

    def get_input_port_state(self):
        return self._state_port

    def get_output_port_q_measured(self):
        return self._q_port

    def counts_per_radian(self):
        return self._counts_per_radian.copy()

    def _CalcMeasured(self, context, output):
        q = self._state_port.Eval(context)[: self._n]
        if self._noisy:
            tick = int(np.floor(context.get_time() / self._noise_period + 1e-9))
            q = q + self._noise_std * _tick_rng(self._seed, tick).standard_normal(
                self._n)
        output.SetFromVector(quantize(q, self._counts_per_radian))


class ForceTorqueSensor(LeafSystem):
    """A JR3-like six-axis wrist sensor at the measuring joint between sensor
    body and tool (a weld, or the sensor's axially compliant prismatic joint).

        F_S = −F_Tool_Jc − F_tare + n,            n ~ N(0, diag(σ_f², σ_τ²))
        y⁺  = y + α (F_S − y),  α = 1 − exp(−2π f_c h)   (optional low-pass)

    where F_Tool_Jc is Drake's reaction wrench on the joint's child (the tool)
    at the joint frame (= the measuring face S), expressed in S, the axial
    spring and damper of a compliant sensor included; its negative is the
    wrench the tool exerts on the sensor, weight and inertial forces included,
    as a real JR3 reads them. F_tare is a constant bias subtracted from the reading
    (the tool's static weight at the starting pose, when tared). Wrenches here are
    [force; torque] (the reaction port's SpatialForce is [τ; f]).

    Timing: unfiltered, the output is a function of the plant's state at the
    current time; with a cutoff f_c > 0 the output is the filter state, updated
    every `time_step` h (the plant step), so it lags by one plant step.

    .. pydrake_system::
        name: ForceTorqueSensor
        input_ports:
        - reaction_forces
        output_ports:
        - F_S
    """

    def __init__(self, *, joint_index, time_step, tare_wrench=None,
                 noise_std_force=0.0, noise_std_torque=0.0, cutoff_hz=0.0,
                 seed=0):
        super().__init__()
        for name, value in (("noise_std_force_N", noise_std_force),
                            ("noise_std_torque_Nm", noise_std_torque),
                            ("cutoff_hz", cutoff_hz)):
            if not value >= 0.0:
                raise ValueError(f"force_sensor.{name} = {value}: must be >= 0")
        if cutoff_hz > 0 and cutoff_hz * time_step > 0.5:
            raise ValueError(
                f"force_sensor.cutoff_hz = {cutoff_hz}: must be below the Nyquist "
                f"frequency {0.5 / time_step} Hz of the plant step")
        self._joint = int(joint_index)
        self._tare = (np.zeros(6) if tare_wrench is None
                      else np.asarray(tare_wrench, dtype=float))
        self._noise_std = np.r_[np.full(3, noise_std_force),
                                np.full(3, noise_std_torque)]
        self._noisy = bool(np.any(self._noise_std > 0))
        self._seed = seed
        self._time_step = time_step
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        if cutoff_hz > 0:
            self._alpha = 1.0 - np.exp(-2.0 * np.pi * cutoff_hz * time_step)
            self._filter_state = self.DeclareDiscreteState(6)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=time_step, offset_sec=0.0, update=self._UpdateFilter)
            self._output_port = self.DeclareStateOutputPort(
                "F_S", self._filter_state)
        else:
            self._alpha = None
            self._output_port = self.DeclareVectorOutputPort(
                "F_S", 6, self._CalcReading)

    def get_input_port_reaction_forces(self):
        return self._reaction_port

    def get_output_port_F_S(self):
        return self._output_port

    def tare_wrench(self):
        return self._tare.copy()

    def _reading(self, context):
        F_C = self._reaction_port.Eval(context)[self._joint]
        # SpatialForce coefficients are [τ; f]: the wrench [f; τ] reversed
        # in halves.
        wrench = -F_C.get_coeffs()[_FORCE_FIRST] - self._tare
        if self._noisy:
            tick = int(np.floor(context.get_time() / self._time_step + 1e-9))
            wrench = wrench + self._noise_std * _tick_rng(
                self._seed, tick).standard_normal(6)
        return wrench

    def _CalcReading(self, context, output):
        output.SetFromVector(self._reading(context))

    def _UpdateFilter(self, context, discrete_state):
        y = context.get_discrete_state(self._filter_state).get_value()
        discrete_state.set_value(
            self._filter_state, y + self._alpha * (self._reading(context) - y))


def static_tool_wrench(plant, context, handles):
    """The F/T reading of the tool (and payload) held still: its weight in S.

        f_S = R_SW (m g_W),   τ_S = p_SC × f_S

    with m and C the total mass and centre of mass of the bodies beyond the
    sensor; this is what a JR3 is tared to at rest.
    """
    mass, p_SC = handles.mass_beyond_sensor(context)
    X_WS = handles.tool_body.EvalPoseInWorld(context)
    f_S = X_WS.rotation().inverse().multiply(
        mass * plant.gravity_field().gravity_vector())
    return np.r_[f_S, np.cross(p_SC, f_S)]


class ToolContactForce(LeafSystem):
    """Truth port: the force the tool exerts on the environment, in W.

        f_contact_W = −Σ (contact forces on the tool body)

    Summed over the point contacts in the plant's ContactResults and over its
    hydroelastic contacts with one of `tool_geometry_ids` (the tool's
    collision geometries; F_Ac_W acts on the body of the surface's geometry
    M); for metrics and plots only (the controllers see the F/T sensor, never
    this).

    .. pydrake_system::
        name: ToolContactForce
        input_ports:
        - contact_results
        output_ports:
        - f_contact_W
    """

    def __init__(self, tool_body_index, tool_geometry_ids=()):
        super().__init__()
        self._tool = tool_body_index
        self._tool_geometries = set(tool_geometry_ids)
        self._results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._force_port = self.DeclareVectorOutputPort(
            "f_contact_W", BasicVector(3), self._CalcForce)

    def get_input_port_contact_results(self):
        return self._results_port

    def get_output_port_f_contact_W(self):
        return self._force_port

    def _CalcForce(self, context, output):
        results = self._results_port.Eval(context)
        f_on_tool = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if info.bodyB_index() == self._tool:
                f_on_tool += info.contact_force()
            elif info.bodyA_index() == self._tool:
                f_on_tool -= info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            if surface.id_M() in self._tool_geometries:
                f_on_tool += info.F_Ac_W().translational()
            elif surface.id_N() in self._tool_geometries:
                f_on_tool -= info.F_Ac_W().translational()
        output.SetFromVector(-f_on_tool)
