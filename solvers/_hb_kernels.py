"""Numba kernels of the harmonic-balance Jacobian assembly (solvers.hb, Eq. HB3).

Each Jacobian entry is a Galerkin entry of one sampled tangent entry: two DFT bins of its
spectrum table combined by the product formulas of cos / sin, times the derivative factor
of its column slot. The numpy form of the same gathers builds four temporaries of the
size of the Jacobian per term; these loops read each bin once (3-4x faster at 1.8e6
entries, the 4-element order-4 FE beam at H = 30). :func:`galerkin_fill` walks the
block structure itself (as :func:`galerkin_pattern`), so that an entry costs its table
reads and one write: no index arrays of the size of the Jacobian are read.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def accumulate_galerkin(out, table, nonzero, p, kl, i1, w1, i2, w2, slot_factor, slot, factor):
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


@njit(cache=True, nogil=True)
def galerkin_pattern(rows, cols, order, m, row_sub, col_sub):
    """The CSR pattern of the Galerkin blocks on a subspace, without sorting.

    rows, cols : DOFs of the tangent entries p; order : the entries sorted by (row, col);
    m : coefficients per DOF; row_sub, col_sub : unknown index (DOF-major, dof m + slot)
    -> index in the row / column subspace, or -1 outside it. Returns the subspace column
    of every entry (block p, entry (k, l)) and the entry count of every subspace row, in
    CSR order (rows and slots ascending, entries by column), the order in which
    :func:`galerkin_fill` fills them."""
    counts = np.zeros(max(row_sub.max() + 1, 0), np.int64)
    empty = np.empty(0, np.int64)
    total = _walk_pattern(rows, cols, order, m, row_sub, col_sub, empty, counts, False)
    col_out = np.empty(total, np.int64)
    _walk_pattern(rows, cols, order, m, row_sub, col_sub, col_out, counts, True)
    return col_out, counts


@njit(cache=True, nogil=True)
def _walk_pattern(rows, cols, order, m, row_sub, col_sub, col_out, counts, fill):
    """The loop of :func:`galerkin_pattern`: counts the entries, or (``fill``) stores
    their columns and the row counts."""
    groups = _row_groups(rows, order)
    slot_ptr, slots = _retained_slots(col_sub, m)
    t = 0
    for g in range(groups.size - 1):
        i = rows[order[groups[g]]]
        for k in range(m):
            r = row_sub[i * m + k]
            if r < 0:
                continue
            for q in range(groups[g], groups[g + 1]):
                c = cols[order[q]]
                if fill:
                    for j in range(slot_ptr[c], slot_ptr[c + 1]):
                        col_out[t + j - slot_ptr[c]] = col_sub[c * m + slots[j]]
                    counts[r] += slot_ptr[c + 1] - slot_ptr[c]
                t += slot_ptr[c + 1] - slot_ptr[c]
    return t


@njit(cache=True, nogil=True)
def _row_groups(rows, order):
    """Pointers into ``order`` (tangent entries sorted by row) to the first entry of
    every row DOF, and the end."""
    starts = [0]
    for q in range(1, order.size):
        if rows[order[q]] != rows[order[q - 1]]:
            starts.append(q)
    starts.append(order.size)
    return np.array(starts, np.int64)


@njit(cache=True, nogil=True)
def _retained_slots(sub, m):
    """Per DOF, the coefficient slots l that the subspace map ``sub`` (DOF-major) keeps,
    as CSR (pointers, slots)."""
    n_dof = sub.size // m
    ptr = np.zeros(n_dof + 1, np.int64)
    slots = np.empty(sub.size, np.int64)
    for c in range(n_dof):
        n = ptr[c]
        for l in range(m):
            if sub[c * m + l] >= 0:
                slots[n] = l
                n += 1
        ptr[c + 1] = n
    return ptr, slots


@njit(cache=True, nogil=True)
def galerkin_fill(
    rows,
    cols,
    order,
    m,
    row_sub,
    col_sub,
    out,
    tables,
    nonzeros,
    term_orders,
    term_factors,
    i1,
    w1,
    i2,
    w2,
    partner_tables,
    d1w,
    d2w,
    row_scale,
    col_scale,
):
    """The data of a Galerkin matrix sum_t factor_t G[X_t] D^order_t on a subspace, in
    the CSR order of :func:`galerkin_pattern` (same arguments rows ... col_sub), scaled by
    row_scale[DOF of the row] col_scale[DOF of the column], written into ``out`` (its
    entry count; allocated by the caller, see solvers.hb.basis galerkin_block).

    tables, nonzeros : per term, the spectrum table (solvers.hb spectrum_table) of the
    tangent entries and its rows that are not zero; term_orders : 0 (G), 1 (G D: column
    slot l read at its partner slot, times d1w[l] = w d1[l]) or 2 (G D^2: times
    d2w[l] = w^2 d2[l]); term_factors : their factors, 0 for a term left out (the
    caller passes the three tangents K, C, M, so that one signature serves every
    matrix); i1, w1, i2, w2 : the product-formula tables of the basis, and
    ``partner_tables`` the same four read at the partner slot (entry k m + l holds entry
    k m + partner[l]: the tables of order 1). The terms of one row of one block are
    summed over the block's retained column slots, in one pass where all three are there
    with the orders 0, 1, 2 of the Jacobian J0 (every entry of the modal model's), else
    in one pass each; the sums are the same in either."""
    groups = _row_groups(rows, order)
    slot_ptr, slots = _retained_slots(col_sub, m)
    weights = _column_weights(term_orders, term_factors, d1w, d2w)
    plain = (i1, w1, i2, w2)
    fused = term_orders.size == 3 and term_orders[0] == 0 and term_orders[1] == 1
    fused = fused and term_orders[2] == 2
    buffer = np.empty(m)
    t = 0
    for g in range(groups.size - 1):
        i = rows[order[groups[g]]]
        for k in range(m):
            if row_sub[i * m + k] < 0:
                continue
            for q in range(groups[g], groups[g + 1]):
                entry = order[q]
                c = cols[entry]
                first, last = slot_ptr[c], slot_ptr[c + 1]
                every = fused
                for term in range(term_orders.size):
                    every = every and term_factors[term] != 0.0 and nonzeros[term][entry]
                cells = (entry, k * m, slots[first:last])
                if every:
                    _fused_terms(buffer, tables, cells, weights, plain, partner_tables)
                else:
                    _term_by_term(
                        buffer,
                        tables,
                        nonzeros,
                        cells,
                        weights,
                        term_orders,
                        term_factors,
                        plain,
                        partner_tables,
                    )
                scale = row_scale[i] * col_scale[c]
                for j in range(last - first):
                    out[t + j] = buffer[j] * scale
                t += last - first
    return out


@njit(cache=True, nogil=True)
def _column_weights(term_orders, term_factors, d1w, d2w):
    """factor_t times the derivative factor of column slot l of term t's order."""
    weights = np.empty((term_orders.size, d1w.size))
    for term in range(term_orders.size):
        f, o = term_factors[term], term_orders[term]
        for l in range(d1w.size):
            weights[term, l] = f * (d1w[l] if o == 1 else d2w[l] if o == 2 else 1.0)
    return weights


@njit(cache=True, nogil=True)
def _fused_terms(buffer, tables, cells, weights, plain, partner_tables):
    """buffer[j] = the three terms G[K] + G[C] D + G[M] D^2 of the entries (k, slots[j])
    of tangent entry ``entry`` (``cells`` = (entry, k m, slots)), in one pass, added in
    the order of :func:`_term_by_term`; ``plain`` = (i1, w1, i2, w2)."""
    entry, base, slots = cells
    r0, r1, r2 = tables[0][entry], tables[1][entry], tables[2][entry]
    i1, w1, i2, w2 = plain
    p1, pw1, p2, pw2 = partner_tables
    f0, f1, f2 = weights[0], weights[1], weights[2]
    for j in range(slots.size):
        l = slots[j]
        e = base + l
        v = 0.0
        v += f0[l] * (r0[i1[e]] * w1[e] + r0[i2[e]] * w2[e])
        v += f1[l] * (r1[p1[e]] * pw1[e] + r1[p2[e]] * pw2[e])
        v += f2[l] * (r2[i1[e]] * w1[e] + r2[i2[e]] * w2[e])
        buffer[j] = v


@njit(cache=True, nogil=True)
def _term_by_term(
    buffer, tables, nonzeros, cells, weights, term_orders, term_factors, plain, partner_tables
):
    """buffer[j] = the terms of the entries (k, slots[j]) of tangent entry ``entry``
    (``cells`` = (entry, k m, slots)), one pass each, the terms left out or zero on this
    entry skipped; a term of order 1 reads the tables at the partner slot."""
    entry, base, slots = cells
    buffer[: slots.size] = 0.0
    for term in range(term_orders.size):
        if term_factors[term] == 0.0 or not nonzeros[term][entry]:
            continue
        row, f = tables[term][entry], weights[term]
        a1, b1, a2, b2 = partner_tables if term_orders[term] == 1 else plain
        for j in range(slots.size):
            e = base + slots[j]
            buffer[j] += f[slots[j]] * (row[a1[e]] * b1[e] + row[a2[e]] * b2[e])


@njit(cache=True, nogil=True)
def sampled_product(rows, cols, values, X, out):
    """out[rows[p], t] += values[p, t] X[cols[p], t] for every tangent entry p and sample
    t (solvers.hb.sampling apply_sampled): one pass over the sampled values, where the
    numpy form builds two temporaries of their size."""
    for p in range(rows.size):
        i, j = rows[p], cols[p]
        for t in range(X.shape[1]):
            out[i, t] += values[p, t] * X[j, t]
    return out
