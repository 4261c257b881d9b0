"""Compiled per-tick kernels: each algorithm's arithmetic as a numpy function
of arrays, compiled by numba.

    @kernel
    def f(arrays...): ...     f(...)          the compiled form (numba.njit)
                              f.py_func(...)  the same function run by numpy

A kernel is written once, in numpy: its source is the readable reference,
and `py_func` runs it as such. tests/test_kernels.py asserts the compiled
form equals it to 1e-12 on every kernel. The LeafSystems call the compiled
kernels, the composed systems and the fast path (systems.fused_controller)
the same ones, so the two stay bit-identical. The controllers' model's own
rigid-body terms (x(q), J, M(q), g(q), C(q, q̇)q̇, J̇q̇) are kernels too
(kernels.serial_chain, over arrays read from the control plant by
math.serial_chain), compared with Drake's calls in tests/test_serial_chain.py.

What numba brings: one call into machine code where the numpy form makes a
dozen small numpy calls of one to two microseconds each on 6-vectors. The
products and the inverse inside the kernels are written out (kernels.linalg)
rather than numba's `@` and np.linalg, which call BLAS/LAPACK.

The compile cache (numba's cache=True): the first process to call a kernel
compiles it (a few seconds for all of them) and writes the machine code to
a cache; the next processes load it (well under a second). numba puts that
cache in the __pycache__ directory beside this package's source when it may
write there (a clone, an editable install); when it may not (a wheel
installed in a read-only site-packages), in the user's cache directory
(~/.cache/numba, or NUMBA_CACHE_DIR when set). tests/test_kernels.py checks
the read-only case. NUMBA_DISABLE_JIT=1 runs every kernel as numpy (slow,
for debugging).
"""

import numba


def kernel(function):
    """numba.njit(function, cache=True): compiled on first call, cached;
    `.py_func` is `function` itself, the numpy reference."""
    return numba.njit(cache=True)(function)
