"""Small dense linear algebra for the kernels, written out: products of 6×6
matrices and 6-vectors, the inverse of J (LU with partial pivoting, as
LAPACK's getrf/getri) and solves with the SPD mass matrix (Cholesky).

Why not `@` and np.linalg inside the kernels: numba calls BLAS/LAPACK for
them, and in the 1 ms loop, where the simulator runs between two ticks, a
call into those libraries starts from cold caches; loops over six entries
stay in the kernel's own code. tests/test_kernels.py compares each with
numpy's `@`, np.linalg.inv and np.linalg.solve."""

import numpy as np

from drake_osc.kernels import kernel


@kernel
def matvec(M, x):
    """M x."""
    rows, cols = M.shape
    out = np.zeros(rows)
    for i in range(rows):
        s = 0.0
        for j in range(cols):
            s += M[i, j] * x[j]
        out[i] = s
    return out


@kernel
def matTvec(M, x):
    """Mᵀ x."""
    rows, cols = M.shape
    out = np.zeros(cols)
    for j in range(cols):
        s = 0.0
        for i in range(rows):
            s += M[i, j] * x[i]
        out[j] = s
    return out


@kernel
def matmul(A, B):
    """A B."""
    n, m = A.shape
    p = B.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            a = A[i, k]
            for j in range(p):
                out[i, j] += a * B[k, j]
    return out


@kernel
def inverse(M):
    """M⁻¹ by Gauss–Jordan elimination with partial pivoting; numpy's
    LinAlgError when a pivot is exactly zero (M singular)."""
    n = M.shape[0]
    a = M.astype(np.float64).copy()
    inv = np.eye(n)
    for c in range(n):
        pivot = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[pivot, c]):
                pivot = r
        if a[pivot, c] == 0.0:
            raise np.linalg.LinAlgError("Singular matrix")
        if pivot != c:
            for j in range(n):
                a[c, j], a[pivot, j] = a[pivot, j], a[c, j]
                inv[c, j], inv[pivot, j] = inv[pivot, j], inv[c, j]
        d = 1.0 / a[c, c]
        for j in range(n):
            a[c, j] *= d
            inv[c, j] *= d
        for r in range(n):
            if r != c:
                f = a[r, c]
                if f != 0.0:
                    for j in range(n):
                        a[r, j] -= f * a[c, j]
                        inv[r, j] -= f * inv[c, j]
    return inv


@kernel
def cholesky_solve(A, B):
    """A⁻¹ B for a symmetric positive definite A (the mass matrix), by its
    Cholesky factor L Lᵀ; numpy's LinAlgError when A is not SPD."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    raise np.linalg.LinAlgError("Matrix is not positive definite")
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    X = B.astype(np.float64).copy()
    m = X.shape[1]
    for c in range(m):
        for i in range(n):  # L z = b
            s = X[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):  # Lᵀ x = z
            s = X[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * X[k, c]
            X[i, c] = s / L[i, i]
    return X
