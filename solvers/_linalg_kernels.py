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
def _separator_slot(p, q, lp, lq, a, c, n_levels, b, n_inner, k):
    """The index of A[p, q] in the flat storage of the separator of
    solvers.linalg.frontal (``separator_storage``): the diagonal, lower or upper block of
    p's level ``lp`` when p and q are in blocks (levels lp, lq >= 0, at offsets a, c
    within them; -1 when lq is not lp or a neighbour), else the border column, row or
    corner (at the offsets in the border, the places in the blocks). Scalars only: a
    helper called per entry with the storage arrays among its arguments costs many times
    the add itself (numba counts the references of array arguments at every call)."""
    if lp >= 0 and lq >= 0:
        kind = 0 if lq == lp else 1 if lq == lp - 1 else 2 if lq == lp + 1 else -1
        return ((kind * n_levels + lp) * b + a) * b + c if kind >= 0 else -1
    base = 3 * n_levels * b * b
    if lp >= 0:  # the blocks' unknowns come first in the separator
        return base + p * k + c
    if lq >= 0:
        return base + n_inner * k + a * n_inner + q
    return base + 2 * n_inner * k + a * k + c


@njit(cache=True, nogil=True)
def add_separator_entries(
    indptr, indices, data, separator, position, level, offset, store, n_levels, b, n_inner, k
):
    """Add the entries of the CSR matrix A between two separator unknowns (``separator``
    in their order; ``position``: index -> its place there, -1 elsewhere) to ``store``
    (:func:`_separator_slot`)."""
    for p in range(separator.size):
        i, lp, a = separator[p], level[p], offset[p]
        for e in range(indptr[i], indptr[i + 1]):
            q = position[indices[e]]
            if q >= 0:
                slot = _separator_slot(p, q, lp, level[q], a, offset[q], n_levels, b, n_inner, k)
                if slot < 0:
                    raise ValueError("separator entry outside its block tridiagonal")
                store[slot] += data[e]


@njit(cache=True, nogil=True)
def add_separator_block(G, where, level, offset, store, n_levels, b, n_inner, k):
    """Add the dense block G at the separator places ``where`` (rows and columns) to
    ``store`` (:func:`_separator_slot`)."""
    for r in range(where.size):
        p = where[r]
        lp, a = level[p], offset[p]
        for s in range(where.size):
            q = where[s]
            slot = _separator_slot(p, q, lp, level[q], a, offset[q], n_levels, b, n_inner, k)
            if slot < 0:
                raise ValueError("separator entry outside its block tridiagonal")
            store[slot] += G[r, s]
