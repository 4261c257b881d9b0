"""Generate reference dynamics for the PUMA 560 from the Robotics Toolbox for Python.

This script writes ``tests/data/puma560_rtb_reference.json`` next to itself.
The tests compare our Drake model against that JSON, so they never need the
toolbox installed. Only rerun the script when the reference has to change.

What it computes
----------------
The model is ``roboticstoolbox.models.DH.Puma560()`` from
``roboticstoolbox-python`` 1.5.0 (standard DH, Corke & Armstrong-Helouvry
1994 parameters, pedestal included: d1 = 26.45 in = 0.67183 m, d3 = 0.15005 m,
gravity [0, 0, -9.81] m/s^2). Friction is removed with
``robot.nofriction(True, True)`` (Coulomb and viscous). M and g are the same
with or without friction, and the script checks that.

For each configuration (the named poses qz, qr, qs, qn, then random poses)
it stores:

* ``M``           = robot.inertia(q), a 6x6 matrix. It includes the reflected
                    motor (armature) inertia G_j^2 * Jm_j on the diagonal.
* ``gravload``    = robot.gravload(q), the joint torque that holds the arm
                    still against gravity (minus the gravity generalized force).
* ``coriolis_qd`` = robot.coriolis(q, qd) @ qd, the velocity-product torque.
* ``rne``         = robot_nofriction.rne(q, qd, qdd), the full inverse
                    dynamics, which equals M @ qdd + coriolis_qd + gravload.

The random poses come from ``numpy.random.default_rng(SEED)``. Each pose is
drawn inside the joint limits (with a margin) and away from singularities:
|q5| >= 15 deg and the geometric Jacobian's smallest singular value is at
least ``MIN_SIGMA``. Every configuration, named or random, also gets a joint
velocity qd and acceleration qdd from the same generator, with magnitudes in
[0.5, 1.5] rad/s and [0.5, 2.0] rad/s^2 and random signs.

Floats are written with ``repr`` precision, which is Python's ``json`` default.

How to rerun
------------
Use a separate virtual environment that has the toolbox. Do not install it
into the project's environment::

    python3 -m venv /path/to/venv-with-rtb
    /path/to/venv-with-rtb/bin/pip install roboticstoolbox-python==1.5.0
    /path/to/venv-with-rtb/bin/python tests/data/make_rtb_reference.py

Run it from the repository root (any working directory works, because the
output path is taken from this file's location).
"""

from __future__ import annotations

import json
import math
from importlib.metadata import version
from pathlib import Path

import numpy as np
import roboticstoolbox as rtb

SEED = 560
N_RANDOM = 6
LIMIT_MARGIN = 0.10  # fraction of each joint's range kept clear at both ends
MIN_ABS_Q5 = math.radians(15.0)  # wrist singularity at q5 = 0
MIN_SIGMA = 0.05  # smallest singular value of the 6x6 base-frame Jacobian
QD_RANGE = (0.5, 1.5)  # rad/s
QDD_RANGE = (0.5, 2.0)  # rad/s^2

OUTPUT = Path(__file__).resolve().parent / "puma560_rtb_reference.json"


def signed_uniform(rng: np.random.Generator, lo: float, hi: float, n: int) -> np.ndarray:
    """Return n values with magnitudes uniform in [lo, hi] and random signs."""
    return rng.uniform(lo, hi, n) * rng.choice([-1.0, 1.0], n)


def is_well_conditioned(robot: rtb.DHRobot, q: np.ndarray) -> bool:
    """Return True if q is clear of the wrist and arm singularities."""
    if abs(q[4]) < MIN_ABS_Q5:
        return False
    sigma = np.linalg.svd(robot.jacob0(q), compute_uv=False)
    return bool(sigma.min() >= MIN_SIGMA)


def random_configuration(robot: rtb.DHRobot, rng: np.random.Generator) -> np.ndarray:
    """Draw joint angles inside the joint limits, away from singularities."""
    lo, hi = robot.qlim
    span = hi - lo
    while True:
        q = rng.uniform(lo + LIMIT_MARGIN * span, hi - LIMIT_MARGIN * span)
        if is_well_conditioned(robot, q):
            return q


def model_description(robot: rtb.DHRobot) -> dict:
    """Return the DH table and the link dynamic parameters read from the model."""
    links = []
    for j, link in enumerate(robot.links):
        links.append(
            {
                "joint": j + 1,
                "theta_offset": float(link.offset),
                "d": float(link.d),
                "a": float(link.a),
                "alpha": float(link.alpha),
                "qlim": [float(x) for x in link.qlim],
                "mass": float(link.m),
                "com": [float(x) for x in link.r],
                "inertia_about_com": np.asarray(link.I, dtype=float).tolist(),
                "Jm": float(link.Jm),
                "G": float(link.G),
                "armature_G2Jm": float(link.G**2 * link.Jm),
                "B": float(link.B),
                "Tc": [float(x) for x in link.Tc],
            }
        )
    return {
        "name": robot.name,
        "convention": "standard DH" if not robot.mdh else "modified DH",
        "gravity": [float(x) for x in robot.gravity],
        "base": np.asarray(robot.base.A, dtype=float).tolist(),
        "tool": np.asarray(robot.tool.A, dtype=float).tolist(),
        "masses": [float(link.m) for link in robot.links],
        "links": links,
        "notes": (
            "com is the centre of mass in the link frame [x, y, z] (m). "
            "inertia_about_com is the 3x3 tensor about the centre of mass in "
            "the link frame (kg m^2). Jm is the motor inertia (motor side), G "
            "the gear ratio, B and Tc the motor-side viscous and Coulomb "
            "friction [Tc+, Tc-]. B and Tc are listed for completeness but are "
            "zeroed (nofriction) for every number in this file."
        ),
    }


def dynamics_at(robot, robot_nf, name, q, qd, qdd) -> dict:
    """Compute M, gravload, coriolis_qd and rne at one state, with self-checks."""
    M = robot_nf.inertia(q)
    g = robot_nf.gravload(q)
    c = robot_nf.coriolis(q, qd) @ qd
    tau = robot_nf.rne(q, qd, qdd)

    # Friction does not change M or g (both are evaluated at qd = 0).
    assert np.allclose(M, robot.inertia(q), rtol=0, atol=1e-12), name
    assert np.allclose(g, robot.gravload(q), rtol=0, atol=1e-12), name
    # M is symmetric positive definite.
    assert np.allclose(M, M.T, rtol=0, atol=1e-12), name
    assert np.linalg.eigvalsh(M).min() > 0, name
    # Inverse dynamics equals the sum of its parts.
    assert np.allclose(tau, M @ qdd + c + g, rtol=0, atol=1e-9), name
    # The C and pure-Python RNE agree.
    assert np.allclose(tau, robot_nf.rne_python(q, qd, qdd), rtol=0, atol=1e-9), name

    return {
        "name": name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "qdd": qdd.tolist(),
        "M": M.tolist(),
        "gravload": g.tolist(),
        "coriolis_qd": c.tolist(),
        "rne": tau.tolist(),
    }


def main() -> None:
    robot = rtb.models.DH.Puma560()
    robot_nf = robot.nofriction(True, True)
    rng = np.random.default_rng(SEED)

    states = []
    for name in ("qz", "qr", "qs", "qn"):
        q = np.array(getattr(robot, name), dtype=float)
        states.append((name, q))
    for k in range(N_RANDOM):
        states.append((f"random{k}", random_configuration(robot, rng)))

    configurations = []
    for name, q in states:
        qd = signed_uniform(rng, *QD_RANGE, robot.n)
        qdd = signed_uniform(rng, *QDD_RANGE, robot.n)
        configurations.append(dynamics_at(robot, robot_nf, name, q, qd, qdd))

    rtb_version = version("roboticstoolbox-python")
    d1 = float(robot.links[0].d)
    gravity = [float(x) for x in robot.gravity]
    source = (
        f"roboticstoolbox-python {rtb_version} "
        f"(spatialmath-python {version('spatialmath-python')}, numpy {np.__version__}), "
        f"model roboticstoolbox.models.DH.Puma560(); standard DH; "
        f"d1 = {d1!r} m (26.45 in, pedestal included); gravity = {gravity}; "
        "friction removed with nofriction(True, True); M includes armature "
        "G^2*Jm on the diagonal; gravload is the torque that holds the arm "
        "static; rne = M qdd + coriolis_qd + gravload; "
        f"random states from numpy.random.default_rng({SEED}); "
        "generated by tests/data/make_rtb_reference.py"
    )

    data = {
        "source": source,
        "model": model_description(robot),
        "configurations": configurations,
    }
    OUTPUT.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {len(configurations)} configurations to {OUTPUT}")


if __name__ == "__main__":
    main()
