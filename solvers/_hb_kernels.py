"""Numba kernel of the harmonic-balance Jacobian assembly (solvers.hb, Eq. HB3).

Each Jacobian entry is a Galerkin entry of one sampled tangent entry: two DFT bins of its
spectrum table combined by the product formulas of cos / sin, times the derivative factor
of its column slot. The numpy form of the same gathers builds four temporaries of the
size of the Jacobian per term; this loop reads each bin once (3-4x faster at 1.8e6
entries, the 4-element order-4 FE beam at H = 30).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def accumulate_galerkin(out, table, nonzero, p, kl, i1, w1, i2, w2, slot_factor, slot,
                        factor):
    """out[j] += factor slot_factor[slot[j]] (table[p[j], i1[kl[j]]] w1[kl[j]]
    + table[p[j], i2[kl[j]]] w2[kl[j]]) for every entry j (solvers.hb FourierBasis
    galerkin_entries, with the column factor of G D or G D^2), skipping the entries of
    table rows that are zero (``nonzero[p]`` False: most entries of a lumped mass)."""
    for j in range(out.size):
        row = p[j]
        if not nonzero[row]:
            continue
        e = kl[j]
        value = table[row, i1[e]] * w1[e] + table[row, i2[e]] * w2[e]
        out[j] += factor * slot_factor[slot[j]] * value


@njit(cache=True)
def galerkin_pattern(rows, cols, order, m, row_sub, col_sub):
    """The entries of the Galerkin blocks on a subspace in CSR order, without sorting.

    rows, cols : DOFs of the tangent entries p; order : the entries sorted by (row, col);
    m : coefficients per DOF; row_sub, col_sub : unknown index (DOF-major, dof m + slot)
    -> index in the row / column subspace, or -1 outside it. Returns (p, kl, column,
    row_counts) of every entry (block p, flat entry kl = k m + l, its subspace column)
    ordered by subspace row, then column (rows and slots ascending, entries by column)."""
    counts = np.zeros(max(row_sub.max() + 1, 0), np.int64)
    empty = np.empty(0, np.int64)
    total = _walk_pattern(rows, cols, order, m, row_sub, col_sub, empty, empty, empty,
                          counts, False)
    p_out, kl_out, col_out = (np.empty(total, np.int64), np.empty(total, np.int64),
                              np.empty(total, np.int64))
    _walk_pattern(rows, cols, order, m, row_sub, col_sub, p_out, kl_out, col_out, counts,
                  True)
    return p_out, kl_out, col_out, counts


@njit(cache=True)
def _walk_pattern(rows, cols, order, m, row_sub, col_sub, p_out, kl_out, col_out, counts,
                  fill):
    """The loop of :func:`galerkin_pattern`: counts the entries, or (``fill``) stores
    them and their row counts."""
    t = 0
    start = 0
    while start < order.size:
        i = rows[order[start]]
        stop = start
        while stop < order.size and rows[order[stop]] == i:
            stop += 1
        for k in range(m):
            r = row_sub[i * m + k]
            if r < 0:
                continue
            for q in range(start, stop):
                c = cols[order[q]]
                for l in range(m):
                    s = col_sub[c * m + l]
                    if s < 0:
                        continue
                    if fill:
                        p_out[t], kl_out[t], col_out[t] = order[q], k * m + l, s
                        counts[r] += 1
                    t += 1
        start = stop
    return t
