"""Numba kernels of solvers.linalg: the bordered matrices, CSR matrices without their
stored zeros, and the fronts of the frontal LU with its separator.

The harmonic-balance Jacobian of the mixed FE beam holds ~40 % of its entries (dense
harmonic blocks): slicing it into blocks with scipy's fancy indexing cost more than the
LU itself. These loops touch every stored entry once and leave the flops to BLAS.
"""

from __future__ import annotations

import numpy as np
from numba import njit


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
def bordered_data(indptr, data, column, row, out):
    """The data array of [[A, column], [row^T]] in the order of :func:`bordered_pattern`,
    written into ``out`` (nnz(A) + 2 n + 1 entries, allocated by the caller)."""
    n = indptr.size - 1
    k = 0
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            out[k] = data[e]
            k += 1
        out[k] = column[i]
        k += 1
    out[k:] = row
    return out


@njit(cache=True, nogil=True)
def without_zeros(indptr, indices, data, out_indices, out_data):
    """The CSR matrix (indptr, indices, data) without its stored zeros, written into
    out_indices and out_data (as many entries as data has nonzeros); returns its indptr."""
    out_ptr = np.empty_like(indptr)
    out_ptr[0] = 0
    k = 0
    for i in range(indptr.size - 1):
        for e in range(indptr[i], indptr[i + 1]):
            if data[e] != 0.0:
                out_indices[k] = indices[e]
                out_data[k] = data[e]
                k += 1
        out_ptr[i + 1] = k
    return out_ptr


@njit(cache=True, nogil=True)
def front_blocks(indptr, indices, data, rows, n_interior, ys, loc, yloc):
    """The dense blocks of one front of solvers.linalg.frontal (CSR matrix A, with the
    unknowns ``rows``, interior first, and the eliminated unknowns ``ys`` whose block of A
    is diagonal):

        F = A[rows, rows] - A[rows, ys] diag(d)^-1 A[ys, rows],   d = diag A[ys, ys],

    without the entries of A between two boundary unknowns (those go to the separator
    once, not once per front), and B = A[rows, ys], C = diag(d)^-1 A[ys, rows]. ``loc``
    and ``yloc`` are (n,) workspaces of -1, left as they were. ``bad`` is True when a row
    of ys holds a nonzero outside the front and its own diagonal, or a zero diagonal:
    the block of ys is then not diagonal, or ys couples beyond the front."""
    n_f, n_y = rows.size, ys.size
    for a in range(n_f):
        loc[rows[a]] = a
    for b in range(n_y):
        yloc[ys[b]] = b
    F = np.zeros((n_f, n_f))
    B = np.zeros((n_f, n_y))
    C = np.zeros((n_y, n_f))
    d = np.zeros(n_y)
    bad = False
    for a in range(n_f):
        i = rows[a]
        for e in range(indptr[i], indptr[i + 1]):
            c = loc[indices[e]]
            if c >= 0:
                if a < n_interior or c < n_interior:
                    F[a, c] = data[e]
            elif yloc[indices[e]] >= 0:
                B[a, yloc[indices[e]]] = data[e]
    for b in range(n_y):
        y = ys[b]
        for e in range(indptr[y], indptr[y + 1]):
            j = indices[e]
            if j == y:
                d[b] = data[e]
            elif loc[j] >= 0:
                C[b, loc[j]] = data[e]
            elif data[e] != 0.0:
                bad = True
        if d[b] == 0.0:
            bad = True
        else:
            C[b] /= d[b]
    if n_y > 0:
        F -= B @ C
    for a in range(n_f):
        loc[rows[a]] = -1
    for b in range(n_y):
        yloc[ys[b]] = -1
    return F, B, C, d, bad


@njit(cache=True, nogil=True)
def _add_to_separator(p, q, value, n_band, kl, ku, band, border_col, border_row, corner):
    """A[p, q] += value in the storage of solvers.linalg.banded.BorderedBandLU: the band
    (LAPACK dgbtrf layout, kl extra rows on top) for p, q < n_band, else the border
    column, row or corner."""
    if p < n_band and q < n_band:
        if p - q > kl or q - p > ku:
            raise ValueError("separator entry outside its band")
        band[kl + ku + p - q, q] += value
    elif p < n_band:
        border_col[p, q - n_band] += value
    elif q < n_band:
        border_row[p - n_band, q] += value
    else:
        corner[p - n_band, q - n_band] += value


@njit(cache=True, nogil=True)
def add_separator_entries(
    indptr, indices, data, separator, position, n_band, kl, ku, band, border_col, border_row, corner
):
    """Add the entries of the CSR matrix A between two separator unknowns (``separator``
    in their order; ``position``: index -> its place there, -1 elsewhere)."""
    for p in range(separator.size):
        i = separator[p]
        for e in range(indptr[i], indptr[i + 1]):
            q = position[indices[e]]
            if q >= 0:
                _add_to_separator(
                    p, q, data[e], n_band, kl, ku, band, border_col, border_row, corner
                )


@njit(cache=True, nogil=True)
def add_separator_block(G, where, n_band, kl, ku, band, border_col, border_row, corner):
    """Add the dense block G at the separator places ``where`` (rows and columns)."""
    for a in range(where.size):
        for b in range(where.size):
            _add_to_separator(
                where[a], where[b], G[a, b], n_band, kl, ku, band, border_col, border_row, corner
            )
