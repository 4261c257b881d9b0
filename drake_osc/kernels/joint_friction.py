"""Kernel of the truth side's joint friction, one plant step: the proxy
(bristle) stick–slip model of math.friction.elastoplastic_friction_step
(station.joint_friction.JointFriction steps it at the plant rate)."""

import numpy as np

from drake_osc.kernels import kernel


@kernel
def elastoplastic_friction_step(q, qdot, proxy, viscous, coulomb, static,
                                decay, stiffness, damping):
    """(τ_f, p_next) per joint:

        τ_b = K (q − p) + D q̇,   L = τ_cou + τ_sti exp(−τ_dec q̇²)
        τ_dry = clamp(τ_b, −L, L),   τ_f = τ_vis q̇ + τ_dry
        p_next = q − (τ_dry − D q̇) / K"""
    level = coulomb + static * np.exp(-decay * qdot * qdot)
    tau_bristle = stiffness * (q - proxy) + damping * qdot
    tau_dry = np.minimum(np.maximum(tau_bristle, -level), level)
    return (viscous * qdot + tau_dry,
            q - (tau_dry - damping * qdot) / stiffness)
