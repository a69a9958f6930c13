"""Numba kernel of the harmonic-balance Jacobian assembly (solvers.hb, Eq. HB3).

Each Jacobian entry is a Galerkin entry of one sampled tangent entry: two DFT bins of its
spectrum table combined by the product formulas of cos / sin, times the derivative factor
of its column slot. The numpy form of the same gathers builds four temporaries of the
size of the Jacobian per term; this loop reads each bin once (3-4x faster at 1.8e6
entries, the 4-element order-4 FE beam at H = 30).
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def accumulate_galerkin(out, table, p, kl, i1, w1, i2, w2, slot_factor, slot, factor):
    """out[j] += factor slot_factor[slot[j]] (table[p[j], i1[kl[j]]] w1[kl[j]]
    + table[p[j], i2[kl[j]]] w2[kl[j]]) for every entry j (solvers.hb FourierBasis
    galerkin_entries, with the column factor of G D or G D^2)."""
    for j in range(out.size):
        row = p[j]
        e = kl[j]
        value = table[row, i1[e]] * w1[e] + table[row, i2[e]] * w2[e]
        out[j] += factor * slot_factor[slot[j]] * value
