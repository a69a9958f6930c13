"""Static condensation of unknowns with a diagonal block (the resultants of the mixed
finite-element form): the Schur complement of the others (the condensed Hill matrices of
solvers.hb; the Newton solves condense inside the fronts of solvers.linalg.frontal).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solvers._linalg_kernels import dense_schur
from solvers.linalg.patterns import by_pattern, exact_cached, pattern_groups
from solvers.linalg.substructures import plan_substructures, with_substructures

#: Schur complements of at most this many unknowns are formed densely, one group of
#: eliminated unknowns at a time (a 2000 x 2000 array is 32 MB) ...
DENSE_SCHUR_MAX = 4000
#: ... and kept dense when at least this share of their entries is nonzero: the
#: 4-element, order-4 FE beam (H = 30) fills 45 % and its dense LU is about 3x faster than
#: the banded sparse LU of the uncondensed matrix; 16 linear elements fill 12 %.
DENSE_FILL = 0.2


def schur_complement(A_rr, A_ry, d: np.ndarray, A_yr):
    """A_rr - A_ry diag(d)^-1 A_yr: the matrix left after eliminating unknowns y whose
    own block is the diagonal diag(d); sparse in, a dense ndarray or CSR out (DENSE_FILL).

    Up to DENSE_SCHUR_MAX unknowns the product is summed group by group in a numba kernel
    (solvers._linalg_kernels.dense_schur): the eliminated unknowns whose rows of A_yr
    share one pattern (the resultants of one finite element) couple the same unknowns,
    so each group adds one dense block product (BLAS). Above, the same block products
    are summed into a sparse matrix (:func:`_sparse_schur`)."""
    A_rr, A_ry, A_yr = sp.csr_matrix(A_rr), sp.csc_matrix(A_ry), sp.csr_matrix(A_yr)
    A_yr.sort_indices()
    group_ptr, group_ys = _cached_groups(A_yr)
    if A_rr.shape[0] > DENSE_SCHUR_MAX:
        return _sparse_schur(A_rr, A_ry, d, A_yr, group_ptr, group_ys)
    S = dense_schur(
        A_rr.indptr,
        A_rr.indices,
        A_rr.data,
        A_ry.indptr,
        A_ry.indices,
        A_ry.data,
        A_yr.indptr,
        A_yr.indices,
        A_yr.data,
        1.0 / d,
        group_ptr,
        group_ys,
        A_rr.shape[0],
    )
    if np.count_nonzero(S) < DENSE_FILL * S.size:
        return sp.csr_matrix(S)
    plan = exact_cached(
        _SUBSTRUCTURES,
        (A_rr, A_ry, A_yr),
        lambda: plan_substructures(_schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys)),
    )
    return with_substructures(S, plan)


def _sparse_schur(A_rr, A_ry, d, A_yr, group_ptr, group_ys):
    """:func:`schur_complement` as CSR, one dense block product per group of eliminated
    unknowns (A_yr CSR with sorted indices, whose rows in a group share their columns;
    A_ry CSC): a cost linear in the number of groups (the elements), where scipy's
    sparse product of the whole blocks grew faster than the mesh
    (benchmarks/bench_hb_scaling.py)."""
    heads, tails, values = [A_rr.tocoo().row], [A_rr.tocoo().col], [A_rr.tocoo().data]
    for g in range(group_ptr.size - 1):
        ys = group_ys[group_ptr[g] : group_ptr[g + 1]]
        cols = A_yr.indices[A_yr.indptr[ys[0]] : A_yr.indptr[ys[0] + 1]]
        C = np.stack([A_yr.data[A_yr.indptr[i] : A_yr.indptr[i + 1]] for i in ys]) / d[ys][:, None]
        R = A_ry[:, ys]
        rows = np.unique(R.indices)
        B = np.zeros((rows.size, ys.size))
        B[np.searchsorted(rows, R.indices), np.repeat(np.arange(ys.size), np.diff(R.indptr))] = (
            R.data
        )
        heads.append(np.repeat(rows, cols.size))
        tails.append(np.tile(cols, rows.size))
        values.append(-(B @ C).ravel())
    return sp.csr_matrix(
        (np.concatenate(values), (np.concatenate(heads), np.concatenate(tails))), shape=A_rr.shape
    )


_GROUPS: dict = {}


def _cached_groups(A) -> tuple:
    """:func:`pattern_groups` of a CSR matrix by its pattern (any grouping gives the
    exact Schur complement)."""
    return by_pattern(_GROUPS, A, pattern_groups)


def _schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys):
    """Sparsity pattern of A_rr - A_ry D^-1 A_yr (of :func:`schur_complement`: A_rr and
    A_yr CSR, A_ry CSC, with A_yr's row groups) from the stored entries, whatever their
    values: a plan is cached by pattern, and an entry that is zero at one state (the
    lateral-axial coupling on the straight solution) is not at the next. Summed by the
    Schur kernel on ones with D = -I, whose terms are all positive and cannot cancel:
    20-30 ms where scipy's sparse product of the patterns took 0.64 s (3 el. p = 4,
    H = 30)."""
    ones = [np.ones(M.nnz) for M in (A_rr, A_ry, A_yr)]
    S = dense_schur(
        A_rr.indptr,
        A_rr.indices,
        ones[0],
        A_ry.indptr,
        A_ry.indices,
        ones[1],
        A_yr.indptr,
        A_yr.indices,
        ones[2],
        -np.ones(A_yr.shape[0]),
        group_ptr,
        group_ys,
        A_rr.shape[0],
    )
    return sp.csr_matrix(S != 0.0)


_SUBSTRUCTURES: dict = {}


__all__ = ["DENSE_FILL", "DENSE_SCHUR_MAX", "schur_complement"]
