"""The kernel layer (drake_osc.kernels): every compiled kernel equals its
numpy form (`py_func`) to 1e-12, on the PUMA's operational-space terms at
the start pose; and a read-only install compiles into the user's cache."""

import contextlib
import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import drake_osc
import drake_osc.kernels
from tests.conftest import Q0

RNG = np.random.default_rng(7)


def _vector(scale=1.0, n=6):
    return scale * RNG.standard_normal(n)


def _rotation(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _cases(state):
    """{kernel name: [argument tuples]}: each kernel at the start pose's J,
    A, g, Λ, p, with velocities and errors of the circle task's size."""
    J, J_inv, A, Lambda, p = state.J, state.J_inv, state.A, state.Lambda, state.p
    J_spatial = np.concatenate([J[3:], J[:3]])
    gains = np.array([30.0, 30.0, 30.0, 20.0, 20.0, 20.0])
    R, R_d = state.R_WE, state.R_WE @ _rotation(0.01)
    p_WE, p_d = state.p_WE, state.p_WE + _vector(1e-3, 3)
    v = [_vector(0.1) for _ in range(10)]
    theta = np.abs(_vector(1.0, 18))
    qdot = np.array([0.3, -0.01, 0.0, 0.02, -0.5, 1e-4])
    b, a = (np.array([0.0675, 0.1349, 0.0675]),
            np.array([1.0, -1.1430, 0.4128]))
    sign_options = [(0.0, 0.0), (0.02, 0.0), (0.02, 0.05)]
    sigma_F, sigma_M = np.array([1.0, 1.0, 0.1]), np.array([1.0, 0.5, 1.0])
    # the switch's defaults (ImpactSwitchConfig.kernel_constants at 1 ms)
    switch = (5.0, 2.0, 0.0488, 5.0, 0.03, 0.1, 1.0, 20.0)
    axes = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # force control along z
    return {
        "operational_space_terms": [(J_spatial, A, state.g)],
        "inverse_task_inertia": [(J, A)],
        "task_bias": [(J_inv, A, v[0], v[1])],
        "orientation_error": [(R, R_d)],
        "pose_error": [(p_WE, R, p_d, R_d)],
        "linearized_estimate": [(J, J_inv, Q0, Q0 + _vector(1e-4), v[0], gains)],
        "held_terms": [(v[0], p, gains, v[1], v[2], gains)],
        "rate": [(state.Lambda_inv(), v[0], v[1])],
        "euler_update": [(Q0, v[0], v[1], v[2], J_inv, 1e-3)],
        "rk4_update": [(Q0, *v[:8], v[8], J_inv, 1e-3)],
        "observer_law_errors": [(p_WE, R, p_d, R_d, v[0], gains)],
        "observer_law_force": [(Lambda, p, J, *v[:8], gains, gains, gains)],
        "filtered_law_errors": [(p_WE, R, p_d, R_d, v[0], v[1], gains)],
        "filtered_law_force": [(Lambda, p, J, *v[:5], 40.0, gains)],
        "standstill_sign": [(qdot, *options) for options in sign_options],
        "regressor_columns": [(v[0], qdot, 20.0, *options)
                              for options in sign_options],
        "regressor_transpose_times": [(v[0], qdot, 20.0, v[1], 0.0, 0.0)],
        "friction_torque": [(theta, v[0], qdot, 20.0, *options)
                            for options in sign_options],
        "finish_step": [(theta, _vector(0.5, 18), qdot, freeze, nonnegative)
                        for freeze in (0.0, 1e-3) for nonnegative in (False, True)],
        "desired_adaptation": [
            (theta, Q0 + _vector(1e-3), Q0, qdot, v[0], qdot, projection,
             np.full(18, 50.0), 20.0, 1e-3, 1e-3, True, 0.0, 0.0)
            for projection in (np.eye(6), J_inv @ np.diag([1, 1, 0, 1, 1, 1.0]) @ J)],
        "filtered_adaptation": [(theta, qdot, qdot, J @ qdot, v[0], v[1], J_inv,
                                 np.full(18, 50.0), gains, 20.0, 1e-3, 1e-3,
                                 True, 0.0, 0.0)],
        "backward_difference_step": [(Q0 + _vector(1e-3), Q0, _vector(0.1, 12),
                                      b, a, 1e-3)],
        "circle_reference": [(t, p_WE, 0.05, 2 * np.pi * 0.2, 1.0, z)
                             for t in (-1.0, 0.0, 0.7) for z in (0.0, 1.0)],
        "linear_first": [(v[0],)],
        "observer_tick_begin": [(J_spatial, A, state.g, p_WE, R, Q0,
                                 Q0 + _vector(1e-4), v[0], gains, p_d, R_d, v[1],
                                 gains)],
        "observer_tick_begin_with_terms": [
            (J_spatial, A, state.g, p_WE, R, Q0, Q0 + _vector(1e-4), v[0], gains,
             p_d, R_d, v[1], gains, *_chain_arguments(state))],
        "backward_difference_tick_begin_with_terms": [
            (J_spatial, A, state.g, p_WE, R, Q0 + _vector(1e-3), Q0,
             _vector(0.1, 12), b, a, 1e-3, p_d, R_d, v[0], gains, filtered,
             *_chain_arguments(state))
            for filtered in (False, True)],
        "observer_tick_end": [(J, J_inv, A, Lambda, p, *v[:10], v[0], v[1], v[2],
                               psi_is_bias, gains, gains, gains, gains, gains,
                               Q0, v[2], 1e-3, euler)
                              for psi_is_bias in (False, True)
                              for euler in (False, True)],
        "observer_stage": [(state.Lambda_inv(), v[0], J_inv, A, v[1], v[2])],
        "stage_velocity": [(v[0], 5e-4, v[1], v[2], J_inv)],
        "spatial_task_bias": [(J_inv, A, v[0], v[1])],
        "psi_velocities": [(J_inv, v[0], v[1])],
        "psi_term": [(J_inv, A, *v[:4], psi_is_bias)
                     for psi_is_bias in (False, True)],
        "backward_difference_tick_begin": [
            (J_spatial, A, state.g, p_WE, R, Q0 + _vector(1e-3), Q0,
             _vector(0.1, 12), b, a, 1e-3, p_d, R_d, v[0], gains, filtered)
            for filtered in (False, True)],
        "observer_law_end": [(J, J_inv, A, Lambda, p, *v[:10], v[0], True,
                              gains, gains, gains)],
        "filtered_law_end": [(J, J_inv, A, Lambda, p, *v[:8], False, 40.0,
                              gains)],
        "elastoplastic_friction_step": [
            (Q0, qdot, Q0 + _vector(1e-5), np.full(6, 2.0), np.full(6, 5.0),
             np.full(6, 3.0), 20.0, np.full(6, 4e4), np.full(6, 30.0))],
        "approach_direction": [(v[0],), (np.zeros(6),)],
        "approach_shift": [(p_d, v[0], v[1], force, 1e-3, 0.01, 2.0)
                           for force in (v[2], np.zeros(6))],
        "rotate_wrench": [(R, v[0])],
        "sensor_wrench_at_tool": [(v[0], R_d, v[1][:3], R)],
        "motion_selected": [(R, sigma_F, sigma_M, v[0])],
        "force_selected": [(R, sigma_F, sigma_M, v[0])],
        "force_motion_force": [
            (v[0], p, Lambda, J, R, v[1], v[2], R_d, v[3][:3], v[4], mode, 0.6,
             v[5], sigma_F, sigma_M, gains, gains, 100.0, full, sign, total)
            for mode in (0, 1, 2) for full in (False, True)
            for sign, total in ((-1.0, True), (1.0, False))],
        "observer_first_stage": [(v[0], J, J_inv, A, p, v[1], v[2], v[3], v[4],
                                  gains, gains, Q0, v[5], 1e-3, euler)
                                 for euler in (False, True)],
        "force_motion_law_end": [
            (J, J_inv, A, Lambda, p, *v[:10], v[0], psi_is_bias, gains,
             gains, gains, R, v[1], R_d, v[2][:3], v[3], mode, 0.6, v[4],
             sigma_F, sigma_M, gains, gains, 100.0, True, -1.0, True)
            for mode in (0, 1, 2) for psi_is_bias in (False, True)],
        "force_motion_observer_tick_end": [
            (J, J_inv, A, Lambda, p, *v[:10], v[0], v[1], v[2], False,
             gains, gains, gains, gains, gains, Q0, v[3], 1e-3, euler, R, v[4],
             R_d, v[5][:3], v[6], mode, 0.6, v[7], sigma_F, sigma_M, gains,
             gains, 100.0, True, -1.0, True)
            for mode in (0, 2) for euler in (False, True)],
        "approach_speed": [(mode, offset, t_a, 0.01, 2.0, 0.05)
                           for mode in (0, 1) for offset in (0.0, 0.06)
                           for t_a in (0.001, 0.1, np.inf)],
        "force_integral_step": [(v[0], 30.0 * v[1], mode, axes, 2.0, 1e-3)
                                for mode in (0, 2)],
        "approach_offset_step": [(offset, mode, t_a, 0.01, 2.0, 0.05, 1e-3)
                                 for mode in (0, 2) for offset in (0.01, 0.0499)
                                 for t_a in (0.001, 0.1)],
        "force_motion_latch": [(v[0], 30.0 * v[1], mode, 0.01, 0.002, axes, 2.0,
                                0.01, 2.0, 0.05, 1e-3) for mode in (0, 1, 2)],
        "sigmoid_weight": [(t, 1.3, 20.0) for t in (-1.0, 0.0, 0.055)],
        "impact_switch_step": [
            (mode, memory, force, 10.0, *switch, damping, 1e-3)
            for mode in (0, 1, 2) for force in (0.5, 8.0, 60.0)
            for memory in (np.zeros(5), np.array([0.2, 0.0295, 0.0995, 0.0,
                                                  1.5]))
            for damping in (False, True)],
        "impact_switch_tick": [(mode, np.array([0.2, 0.0295, 0.0, 0.0, 9.0]),
                                8.0 * v[0], force, *switch, True, 1e-3)
                               for mode in (0, 1, 2) for force in (v[1], -v[1])],
        "matvec": [(J, v[0])],
        "matTvec": [(J, v[0])],
        "matmul": [(J, A)],
        "inverse": [(J,)],
        "cholesky_solve": [(A, J.T)],
        **_chain_cases(state),
    }


def _chain_arguments(state):
    """The PUMA's SerialChain kernel arguments, its kinematics at Q0."""
    from drake_osc.math.serial_chain import SerialChain
    chain = SerialChain.from_plant(state.model.plant, state.model.frame_E)
    chain.plant_terms(Q0)
    return chain.kernel_arguments()


def _chain_cases(state):
    """The kernels on the compiled model's terms (kernels.serial_chain's
    four, psi_velocity_terms, rk4_stages_with_terms) at two poses and joint
    velocities of the circle's size, on the PUMA's packed arrays."""
    from drake_osc.math.serial_chain import SerialChain
    model = state.model
    chain = SerialChain.from_plant(model.plant, model.frame_E)
    arrays = (chain.body, chain.topology)
    cases = {"chain_kinematics": [], "chain_plant_terms": [],
             "chain_velocity_terms": [], "chain_velocity_terms_at": [],
             "psi_velocity_terms": [], "rk4_stages_with_terms": []}
    for q in (Q0, Q0 + _vector(0.5)):
        kinematics = np.zeros_like(chain._kinematics)
        cases["chain_kinematics"].append((q, *arrays, kinematics))
        cases["chain_plant_terms"].append(
            (q, *arrays, chain.tip, chain.body_E, kinematics))
        cases["chain_velocity_terms"].append(
            (_vector(0.5), *arrays, chain.tip, chain.body_E, kinematics))
        cases["chain_velocity_terms_at"].append(
            (RNG.standard_normal((3, 6)), *arrays, chain.tip, chain.body_E,
             kinematics))
        same, other = _vector(0.1), _vector(0.1)
        for v_ref in (same, other):
            cases["psi_velocity_terms"].append(
                (same, v_ref, *(_vector(0.3) for _ in range(3)), *arrays,
                 chain.tip, chain.body_E, kinematics))
        cases["rk4_stages_with_terms"].append(
            (q, *(_vector(0.1) for _ in range(4)), state.Lambda_inv(),
             state.J_inv, state.A, 1e-3, *arrays, chain.tip, chain.body_E,
             kinematics))
    return cases


def _kernels():
    """{name: dispatcher} of every public kernel in drake_osc.kernels (the
    private ones, kernels.serial_chain's 3-vector helpers, are compared
    through the kernels that call them)."""
    found = {}
    for module_info in pkgutil.iter_modules(drake_osc.kernels.__path__):
        module = importlib.import_module(f"drake_osc.kernels.{module_info.name}")
        for name, value in vars(module).items():
            if (hasattr(value, "py_func") and getattr(value, "__module__", None)
                    == module.__name__ and not name.startswith("_")):
                found[name] = value
    return found


def _flatten(result):
    parts = result if isinstance(result, tuple) else (result,)
    return np.concatenate([np.ravel(np.asarray(part, dtype=float))
                           for part in parts])


def test_each_compiled_kernel_equals_its_numpy_form(model):
    """Every kernel of the package, each case: |compiled − numpy| ≤ 1e-12
    of the result's size (a kernel without a case fails here)."""
    kernels = _kernels()
    all_cases = _cases(model.evaluate(Q0))
    assert set(kernels) == set(all_cases)
    for name, cases in all_cases.items():
        for args in cases:
            compiled = _flatten(kernels[name](*args))
            reference = _flatten(kernels[name].py_func(*args))
            scale = max(1.0, float(np.max(np.abs(reference))))
            np.testing.assert_allclose(compiled, reference, rtol=0.0,
                                       atol=1e-12 * scale, err_msg=name)


def test_the_written_out_linear_algebra_equals_numpys(model):
    """kernels.linalg against numpy's `@`, np.linalg.inv and np.linalg.solve
    on the start pose's J and mass matrix (cond(J) ≈ 10, cond(A) ≈ 1e3)."""
    from drake_osc.kernels import linalg
    state = model.evaluate(Q0)
    J, A, x = state.J, state.A, _vector()
    for actual, expected in ((linalg.matvec(J, x), J @ x),
                             (linalg.matTvec(J, x), J.T @ x),
                             (linalg.matmul(J, A), J @ A),
                             (linalg.inverse(J), np.linalg.inv(J)),
                             (linalg.cholesky_solve(A, J.T),
                              np.linalg.solve(A, J.T))):
        np.testing.assert_allclose(actual, expected, rtol=1e-12,
                                   atol=1e-12 * np.abs(expected).max())
    with pytest.raises(np.linalg.LinAlgError):
        linalg.cholesky_solve(-np.eye(6), np.eye(6))


def test_a_singular_jacobian_raises_numpys_linalg_error():
    from drake_osc.kernels.opspace import operational_space_terms
    with pytest.raises(np.linalg.LinAlgError):
        operational_space_terms(np.zeros((6, 6)), np.eye(6), np.zeros(6))


@contextlib.contextmanager
def _read_only(directory):
    """`directory` made read-only for this process's user: by its mode, or,
    for root (who writes anywhere), by a read-only bind mount onto itself."""
    if os.geteuid() != 0:
        paths = [directory, *directory.rglob("*")]
        for path in paths:
            path.chmod(0o555 if path.is_dir() else 0o444)
        try:
            yield
        finally:
            for path in paths:
                path.chmod(0o755 if path.is_dir() else 0o644)
        return
    mounted = subprocess.run(["mount", "--bind", "-o", "ro", str(directory),
                              str(directory)], capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip("root without the right to bind-mount cannot make a "
                    f"read-only directory: {mounted.stderr.strip()}")
    try:
        yield
    finally:
        subprocess.run(["umount", str(directory)], check=True)


def test_a_read_only_install_compiles_into_the_users_cache(tmp_path):
    """The package copied into a directory nobody may write (a wheel in a
    read-only site-packages): the kernels still run, and numba writes their
    machine code under the user's cache directory, not beside the source."""
    site = tmp_path / "site"
    shutil.copytree(Path(drake_osc.__file__).parent, site / "drake_osc",
                    ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    script = ("import numpy as np\n"
              "from drake_osc.kernels.opspace import task_bias\n"
              "print(task_bias(np.eye(6), np.eye(6), np.ones(6), np.ones(6)))\n")
    env = dict(os.environ, PYTHONPATH=str(site), XDG_CACHE_HOME=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("NUMBA_DISABLE_JIT", None)
    with _read_only(site):
        result = subprocess.run([sys.executable, "-c", script], env=env,
                                cwd=tmp_path, capture_output=True, text=True,
                                timeout=300)
    assert result.returncode == 0, result.stderr
    assert "[0. 0. 0. 0. 0. 0.]" in result.stdout
    assert not list(site.rglob("*.nbi")), "a cache was written beside the source"
    assert list((cache / "numba").rglob("*task_bias*.nbi"))
