"""Numba kernels of the static condensation in solvers.linalg (``_CondensedLU``).

The harmonic-balance Jacobian of the mixed FE beam holds ~40 % of its entries (dense
harmonic blocks): slicing it into blocks with scipy's fancy indexing and forming the Schur
complement through dense copies of whole blocks cost more than the LU itself. These loops
touch every stored entry once and leave the flops to one BLAS product per group of
eliminated unknowns.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def split_counts(indptr, indices, pos_r, pos_y):
    """Stored entries per row of the blocks rr, ry (rows r) and yr (rows y) of a CSR
    matrix, for :func:`split_fill`; pos_r / pos_y map an index to its place among the
    kept / eliminated unknowns (-1 elsewhere)."""
    n_r = np.count_nonzero(pos_r >= 0)
    n_y = np.count_nonzero(pos_y >= 0)
    rr, ry, yr = (np.zeros(n_r + 1, np.int64), np.zeros(n_r + 1, np.int64),
                  np.zeros(n_y + 1, np.int64))
    for i in range(indptr.size - 1):
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            if pos_r[i] >= 0:
                if pos_r[j] >= 0:
                    rr[pos_r[i] + 1] += 1
                else:
                    ry[pos_r[i] + 1] += 1
            elif pos_r[j] >= 0:
                yr[pos_y[i] + 1] += 1
    return np.cumsum(rr), np.cumsum(ry), np.cumsum(yr)


@njit(cache=True, nogil=True)
def split_sources(indptr, indices, pos_r, pos_y, rr_ptr, ry_ptr, yr_ptr):
    """Where the blocks rr, ry, yr of a CSR matrix come from: their CSR column indices on
    the row pointers of :func:`split_counts` and the positions of their entries in the
    matrix's data array, the position of each diagonal entry of the block yy (-1 when
    missing) and the positions of its off-diagonal entries (which condensation needs to
    be zero). A pattern's sources serve every matrix of that pattern: the blocks of one
    are then gathers of its data."""
    n_y = yr_ptr.size - 1
    rr_i, rr_src = np.empty(rr_ptr[-1], np.int64), np.empty(rr_ptr[-1], np.int64)
    ry_i, ry_src = np.empty(ry_ptr[-1], np.int64), np.empty(ry_ptr[-1], np.int64)
    yr_i, yr_src = np.empty(yr_ptr[-1], np.int64), np.empty(yr_ptr[-1], np.int64)
    d_src = np.full(n_y, -1, np.int64)
    off_src = np.empty(indptr[-1], np.int64)
    n_off = 0
    fill_rr, fill_ry, fill_yr = rr_ptr[:-1].copy(), ry_ptr[:-1].copy(), yr_ptr[:-1].copy()
    for i in range(indptr.size - 1):
        a, b = pos_r[i], pos_y[i]
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            if a >= 0 and pos_r[j] >= 0:
                rr_i[fill_rr[a]], rr_src[fill_rr[a]] = pos_r[j], e
                fill_rr[a] += 1
            elif a >= 0:
                ry_i[fill_ry[a]], ry_src[fill_ry[a]] = pos_y[j], e
                fill_ry[a] += 1
            elif pos_r[j] >= 0:
                yr_i[fill_yr[b]], yr_src[fill_yr[b]] = pos_r[j], e
                fill_yr[b] += 1
            elif j == i:
                d_src[b] = e
            else:
                off_src[n_off] = e
                n_off += 1
    return rr_i, rr_src, ry_i, ry_src, yr_i, yr_src, d_src, off_src[:n_off]


@njit(cache=True, nogil=True)
def dense_schur(rr_ptr, rr_i, rr_d, ry_col_ptr, ry_rows, ry_d, yr_ptr, yr_i, yr_d, d_inv,
                group_ptr, group_ys, n_r):
    """S = A_rr - A_ry diag(d_inv) A_yr as a dense (n_r, n_r) array: A_rr and A_yr in CSR,
    A_ry in CSC (ry_col_ptr, ry_rows). Each group of eliminated unknowns adds one dense
    product B C over the union of its rows and columns (any grouping is exact; unknowns
    of one pattern in one group keep the products dense)."""
    S = np.zeros((n_r, n_r))
    for i in range(n_r):
        for e in range(rr_ptr[i], rr_ptr[i + 1]):
            S[i, rr_i[e]] += rr_d[e]
    row_at = np.full(n_r, -1, np.int64)
    col_at = np.full(n_r, -1, np.int64)
    rows = np.empty(n_r, np.int64)
    cols = np.empty(n_r, np.int64)
    for g in range(group_ptr.size - 1):
        ys = group_ys[group_ptr[g]:group_ptr[g + 1]]
        n_rows = n_cols = 0
        for y in ys:
            for e in range(ry_col_ptr[y], ry_col_ptr[y + 1]):
                if row_at[ry_rows[e]] < 0:
                    row_at[ry_rows[e]] = n_rows
                    rows[n_rows] = ry_rows[e]
                    n_rows += 1
            for e in range(yr_ptr[y], yr_ptr[y + 1]):
                if col_at[yr_i[e]] < 0:
                    col_at[yr_i[e]] = n_cols
                    cols[n_cols] = yr_i[e]
                    n_cols += 1
        B = np.zeros((n_rows, ys.size))
        C = np.zeros((ys.size, n_cols))
        for k in range(ys.size):
            y = ys[k]
            for e in range(ry_col_ptr[y], ry_col_ptr[y + 1]):
                B[row_at[ry_rows[e]], k] = ry_d[e]
            for e in range(yr_ptr[y], yr_ptr[y + 1]):
                C[k, col_at[yr_i[e]]] = yr_d[e] * d_inv[y]
        P = B @ C
        for a in range(n_rows):
            for c in range(n_cols):
                S[rows[a], cols[c]] -= P[a, c]
        row_at[rows[:n_rows]] = -1
        col_at[cols[:n_cols]] = -1
    return S


@njit(cache=True, nogil=True)
def bordered_pattern(indptr, indices):
    """CSR pointers and (int32) indices of [[A, column], [row^T]] for the (n, n) pattern
    of A: every row gains its border entry last, then the dense row (n + 1 entries)."""
    n = indptr.size - 1
    out_ptr = np.empty(n + 2, np.int32)
    out_i = np.empty(indptr[-1] + 2 * n + 1, np.int32)
    out_ptr[0] = 0
    k = 0
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            out_i[k] = indices[e]
            k += 1
        out_i[k] = n
        k += 1
        out_ptr[i + 1] = k
    for j in range(n + 1):
        out_i[k] = j
        k += 1
    out_ptr[n + 1] = k
    return out_ptr, out_i


@njit(cache=True, nogil=True)
def bordered_data(indptr, data, column, row):
    """The data array of [[A, column], [row^T]] in the order of :func:`bordered_pattern`."""
    n = indptr.size - 1
    out = np.empty(indptr[-1] + 2 * n + 1)
    k = 0
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            out[k] = data[e]
            k += 1
        out[k] = column[i]
        k += 1
    out[k:] = row
    return out
