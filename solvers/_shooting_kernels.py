"""Numba kernels of the Gauss-Legendre shooting step (solvers.shooting).

Small dense linear algebra done here, without BLAS/LAPACK calls: on a shared machine
the thread pool of OpenBLAS turns each tiny LAPACK solve into milliseconds of waiting,
and Python overhead would dominate anyway. Shapes: s stages, n degrees of freedom;
Ks, Cs, Ms are (s, n, n) stacks of dr/dq, dr/dv, dr/da at the stages.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def factor_newton_matrix(Ks, Cs, Ms, h, a, a2):
    """LU factors (with row pivots) of W_ij = h^2 (a^2)_ij K_i + h a_ij C_i + delta_ij M_i,
    the Newton matrix of the stage equations (solvers.shooting, Eq. GL)."""
    s, n = Ks.shape[0], Ks.shape[1]
    W = np.zeros((s * n, s * n))
    for i in range(s):
        for j in range(s):
            ca2 = a2[i, j] * h * h
            ca = a[i, j] * h
            for r in range(n):
                for c in range(n):
                    W[i * n + r, j * n + c] = ca2 * Ks[i, r, c] + ca * Cs[i, r, c]
            if i == j:
                for r in range(n):
                    for c in range(n):
                        W[i * n + r, j * n + c] += Ms[i, r, c]
    return lu_factor(W)


@njit(cache=True, error_model="numpy")
def lu_factor(W):
    """Gaussian elimination with partial pivoting: (LU, piv), LAPACK getrf layout."""
    m = W.shape[0]
    LU = W.copy()
    piv = np.empty(m, dtype=np.int64)
    for k in range(m):
        p = k
        for i in range(k + 1, m):
            if abs(LU[i, k]) > abs(LU[p, k]):
                p = i
        piv[k] = p
        if p != k:
            for j in range(m):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
        pivot = LU[k, k]
        for i in range(k + 1, m):
            LU[i, k] /= pivot
            factor = LU[i, k]
            for j in range(k + 1, m):
                LU[i, j] -= factor * LU[k, j]
    return LU, piv


@njit(cache=True, error_model="numpy")
def lu_solve(LU, piv, B):
    """Solve W X = B from the factors of :func:`lu_factor`; B is (m,) or (m, k)."""
    X = B.copy().reshape(B.shape[0], -1)
    m, k_cols = X.shape
    for k in range(m):
        p = piv[k]
        if p != k:
            for j in range(k_cols):
                X[k, j], X[p, j] = X[p, j], X[k, j]
    for i in range(m):
        for k in range(i):
            factor = LU[i, k]
            for j in range(k_cols):
                X[i, j] -= factor * X[k, j]
    for i in range(m - 1, -1, -1):
        for k in range(i + 1, m):
            factor = LU[i, k]
            for j in range(k_cols):
                X[i, j] -= factor * X[k, j]
        for j in range(k_cols):
            X[i, j] /= LU[i, i]
    return X


@njit(cache=True, error_model="numpy")
def sensitivity_rhs(Ks, Cs, A, v0, h, c, a, a2, dG_dlam, dh_dlam):
    """dG/d(q0, v0, lam) of the stage equations, (s n, 2 n + 1).

    dG_i/dq0 = K_i, dG_i/dv0 = c_i h K_i + C_i, and
    dG_i/dlam = dG_dlam_i + dh_dlam (K_i (c_i v0 + 2 h (a^2 A)_i) + C_i (a A)_i)
    (the second term: the step size depends on lam when lam is Omega).
    """
    s, n = A.shape
    B = np.zeros((s * n, 2 * n + 1))
    dQ_dh = np.empty(n)
    dV_dh = np.empty(n)
    for i in range(s):
        for col in range(n):
            dQ_dh[col] = c[i] * v0[col]
            dV_dh[col] = 0.0
            for j in range(s):
                dQ_dh[col] += 2.0 * h * a2[i, j] * A[j, col]
                dV_dh[col] += a[i, j] * A[j, col]
        for r in range(n):
            row = i * n + r
            acc = 0.0
            for col in range(n):
                B[row, col] = Ks[i, r, col]
                B[row, n + col] = c[i] * h * Ks[i, r, col] + Cs[i, r, col]
                acc += Ks[i, r, col] * dQ_dh[col] + Cs[i, r, col] * dV_dh[col]
            B[row, 2 * n] = dG_dlam[i, r] + dh_dlam * acc
    return B


@njit(cache=True, error_model="numpy")
def step_matrix(dA, A, v0, h, b, ba, dh_dlam):
    """d(q1, v1)/d(q0, v0, lam, mu), (2n, 2n + 1 + k), from the stage sensitivities dA
    ((s n, 2 n + 1 + k); mu: k further parameters that do not change the step size):
    q1 = q0 + h v0 + h^2 sum_j (b a)_j A_j, v1 = v0 + h sum_j b_j A_j."""
    s, n = A.shape
    m = dA.shape[1]
    E = np.zeros((2 * n, m))
    for j in range(s):
        for r in range(n):
            for col in range(m):
                E[r, col] += h * h * ba[j] * dA[j * n + r, col]
                E[n + r, col] += h * b[j] * dA[j * n + r, col]
    for r in range(n):
        bA = 0.0
        baA = 0.0
        for j in range(s):
            bA += b[j] * A[j, r]
            baA += ba[j] * A[j, r]
        E[r, r] += 1.0
        E[r, n + r] += h
        E[n + r, n + r] += 1.0
        E[r, 2 * n] += (v0[r] + 2.0 * h * baA) * dh_dlam
        E[n + r, 2 * n] += bA * dh_dlam
    return E


@njit(cache=True, error_model="numpy")
def propagate(E, Z):
    """[Phi | P] <- [E_y Phi | E_y P + E_lam]: chain rule through one step (P: one column
    per parameter)."""
    n2 = Z.shape[0]
    out = np.zeros_like(Z)
    for r in range(n2):
        for k in range(n2):
            e = E[r, k]
            if e != 0.0:
                for col in range(Z.shape[1]):
                    out[r, col] += e * Z[k, col]
        for col in range(n2, Z.shape[1]):
            out[r, col] += E[r, col]
    return out
