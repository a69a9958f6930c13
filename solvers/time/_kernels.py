"""Numba kernels of the compiled Newmark / generalized-alpha loop (solvers.time.compiled).

The model supplies ``kernel(q, v, a, tau, data, c_q, c_v, c_a, want, r, S)`` (protocol
item 13): it overwrites r with r(q, v, a, tau) and, if ``want``, the band array S
(n, 2 w + 1) with S[i, w + j - i] = (c_q dr/dq + c_v dr/dv + c_a dr/da)[i, j], w the
half-bandwidth. The loop calls it through a first-class function type, so one compiled
(and cached) loop serves every model whose data tuple has the same types.

The factorisation is a band LU with partial pivoting written here rather than LAPACK's
dgbtrf: a LAPACK routine is reachable from numba only through a function address, which
keeps the caller out of numba's on-disk cache, and at these sizes (n = 48, w = 14) the
call overhead would exceed the work.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Return codes of :func:`alpha_chunk`.
DONE, NEWTON_FAILED = 0, 1
#: Threshold of the partial pivoting of :func:`band_factor` (UMFPACK's for its
#: symmetric strategy, which prefers diagonal pivots).
PIVOT_THRESHOLD = 1e-3
#: A reused factorisation is refreshed when a Newton update shrinks by less than this
#: factor (the chord iteration then contracts too slowly to be worth its residuals).
REFRESH_CONTRACTION = 0.2


# --------------------------------------------------------------------------- band LU
@njit(cache=True, nogil=True)
def band_factor(S, W, piv, ext) -> bool:
    """LU with threshold partial pivoting of the band matrix S (n, 2 w + 1), S[i, w + j - i]
    = A[i, j], into W (n, 3 w + 1), the pivot rows piv (n,) and the last nonzero column
    ext (n,) of each row of U; False if A is singular.

    The diagonal stays the pivot unless it is below PIVOT_THRESHOLD times the largest
    entry of its column (threshold pivoting, as in UMFPACK's symmetric strategy): the
    effective tangents are near-symmetric positive definite, for which elimination on
    the diagonal is stable, and keep their diagonal pivots, so that U keeps the width w
    instead of the 2 w that interchanges make (the FE tangents of 48 and 192 unknowns,
    w = 14: no interchange, entries not grown, a third less time than partial pivoting,
    which swaps most rows; a random band matrix with a small diagonal still pivots,
    tests/test_time_compiled.py). W[i, w + j - i] holds U[i, j] for
    j >= i and the multiplier of row i at elimination step j for j < i; as in LAPACK's
    band factorisation the multipliers are not permuted by later interchanges, so
    :func:`band_solve` applies interchange and elimination step by step."""
    n, width = S.shape
    w = (width - 1) // 2
    W[:, :] = 0.0
    W[:, :width] = S
    for i in range(n):
        ext[i] = min(n - 1, i + w)
    for k in range(n):
        last = min(n - 1, k + w)
        p = k
        best = abs(W[k, w])
        for i in range(k + 1, last + 1):
            value = abs(W[i, w + k - i])
            if value > best:
                best, p = value, i
        if best == 0.0 or not np.isfinite(best):
            return False
        if abs(W[k, w]) >= PIVOT_THRESHOLD * best:
            p = k
        piv[k] = p
        if p != k:
            right = max(ext[k], ext[p])
            for j in range(k, right + 1):
                tmp = W[k, w + j - k]
                W[k, w + j - k] = W[p, w + j - p]
                W[p, w + j - p] = tmp
            ext[k] = ext[p] = right
        right = ext[k]
        pivot = W[k, w]
        for i in range(k + 1, last + 1):
            factor = W[i, w + k - i] / pivot
            W[i, w + k - i] = factor
            if factor != 0.0:
                for j in range(k + 1, right + 1):
                    W[i, w + j - i] -= factor * W[k, w + j - k]
                ext[i] = max(ext[i], right)
    return True


@njit(cache=True, nogil=True)
def band_solve(W, piv, ext, b):
    """Overwrite b with A^-1 b from :func:`band_factor`'s W, piv and ext."""
    n = W.shape[0]
    w = (W.shape[1] - 1) // 3
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        for i in range(k + 1, min(n, k + w + 1)):
            b[i] -= W[i, w + k - i] * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, ext[k] + 1):
            acc -= W[k, w + j - k] * b[j]
        b[k] = acc / W[k, w]


# --------------------------------------------------------------------------- Newton
@njit(cache=True, nogil=True)
def converged(update, previous, tol) -> bool:
    """The stopping rule of solvers.time.generalized_alpha ``_converged``: the update, or
    its geometric bound update rho / (1 - rho) with rho = update / previous < 1, within tol."""
    if update <= tol:
        return True
    if not np.isfinite(previous):
        return False
    rho = update / previous
    return rho < 1.0 and update * rho / (1.0 - rho) <= tol


@njit(cache=True, nogil=True)
def _max_abs(x) -> float:
    out = 0.0
    for i in range(x.shape[0]):
        out = max(out, abs(x[i]))
    return out


@njit(cache=True, nogil=True)
def alpha_step(kernel, data, q, v, a, tau, h, par, tol, max_newton, reuse, work, counts):
    """One step of solvers.time.generalized_alpha ``alpha_step`` from (q, v, a) at tau,
    overwriting them when Newton converges. Returns (converged, iterations).

    par = (alpha_m, alpha_f, gamma, beta); work = (q_pred, v_pred, a_new, q_a, v_a, a_a,
    r, S, W, piv, ext, valid): scratch vectors, the band tangent S, its factorisation
    (W, piv, ext) and valid[0], whether W factorises the effective tangent of step h. With ``reuse``
    the factorisation is kept while Newton contracts by at least REFRESH_CONTRACTION per
    update (within the step and into the next steps), else every iteration refactorises
    at the current iterate, as the Python step does."""
    am, af, g, b = par
    q_pred, v_pred, a_new, q_a, v_a, a_a, r, S, W, piv, ext, valid = work
    n = q.shape[0]
    c_q, c_v, c_a = (1.0 - af) * b * h * h, (1.0 - af) * g * h, 1.0 - am
    for i in range(n):
        q_pred[i] = q[i] + h * v[i] + h * h * (0.5 - b) * a[i]
        v_pred[i] = v[i] + h * (1.0 - g) * a[i]
        a_new[i] = a[i]
    tau_a = tau + (1.0 - af) * h
    tol_q = tol * max(1.0, _max_abs(q))
    previous = np.inf
    refresh = not (reuse and valid[0])
    for it in range(1, max_newton + 1):
        for i in range(n):
            q_new = q_pred[i] + b * h * h * a_new[i]
            v_new = v_pred[i] + g * h * a_new[i]
            q_a[i] = (1.0 - af) * q_new + af * q[i]
            v_a[i] = (1.0 - af) * v_new + af * v[i]
            a_a[i] = (1.0 - am) * a_new[i] + am * a[i]
        kernel(q_a, v_a, a_a, tau_a, data, c_q, c_v, c_a, refresh, r, S)
        if not np.isfinite(_max_abs(r)):
            return False, it
        if refresh:
            counts[1] += 1
            valid[0] = band_factor(S, W, piv, ext)
            if not valid[0]:
                return False, it
        band_solve(W, piv, ext, r)  # r is now -da
        update = b * h * h * _max_abs(r)
        for i in range(n):
            a_new[i] -= r[i]
        if converged(update, previous, tol_q):
            for i in range(n):
                q[i] = q_pred[i] + b * h * h * a_new[i]
                v[i] = v_pred[i] + g * h * a_new[i]
                a[i] = a_new[i]
            return True, it
        refresh = not reuse or update > REFRESH_CONTRACTION * previous
        previous = update
    return False, max_newton


@njit(cache=True, nogil=True)
def alpha_chunk(
    kernel,
    data,
    q,
    v,
    a,
    tau0,
    h,
    k_start,
    k_stop,
    par,
    tol,
    max_newton,
    reuse,
    work,
    Q,
    V,
    first_stored,
    counts,
):
    """Steps k_start .. k_stop - 1 of a fixed-step run from tau0 (step k from tau0 + k h),
    advancing (q, v, a) in place and storing the state after step k in column
    k + 1 - first_stored of Q, V (n, n_stored) when k + 1 >= first_stored.

    Returns (status, k): DONE and k_stop, or NEWTON_FAILED and the step k whose Newton
    iteration failed ((q, v, a) then hold the state before it, for the caller to redo
    and halve). counts[0] accumulates the Newton iterations of the completed steps."""
    for k in range(k_start, k_stop):
        ok, iterations = alpha_step(
            kernel, data, q, v, a, tau0 + k * h, h, par, tol, max_newton, reuse, work, counts
        )
        if not ok:
            return NEWTON_FAILED, k
        counts[0] += iterations
        column = k + 1 - first_stored
        if column >= 0:
            Q[:, column] = q
            V[:, column] = v
    return DONE, k_stop
