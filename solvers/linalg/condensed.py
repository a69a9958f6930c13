"""Static condensation of unknowns with a diagonal block (the resultants of the mixed
finite-element form): the Schur complement of the others and the condensed LU
(:class:`CondensedLU`) that solves with it.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from physics.errors import BadInput
from solvers._linalg_kernels import dense_schur, split_counts, split_sources
from solvers.linalg.lu import plain_factorization
from solvers.linalg.patterns import by_pattern, exact_cached, pattern_groups, read_only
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
    so each group adds one dense block product (BLAS)."""
    if A_rr.shape[0] > DENSE_SCHUR_MAX:
        return (A_rr - A_ry @ sp.diags(1.0 / d) @ A_yr).tocsr()
    A_rr, A_ry, A_yr = sp.csr_matrix(A_rr), sp.csc_matrix(A_ry), sp.csr_matrix(A_yr)
    group_ptr, group_ys = _cached_groups(A_yr)
    S = dense_schur(A_rr.indptr, A_rr.indices, A_rr.data, A_ry.indptr, A_ry.indices,
                    A_ry.data, A_yr.indptr, A_yr.indices, A_yr.data, 1.0 / d,
                    group_ptr, group_ys, A_rr.shape[0])
    if np.count_nonzero(S) < DENSE_FILL * S.size:
        return sp.csr_matrix(S)
    plan = exact_cached(_SUBSTRUCTURES, (A_rr, A_ry, A_yr), lambda: plan_substructures(
        _schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys)))
    return with_substructures(S, plan)




_GROUPS: dict = {}


def _cached_groups(A) -> tuple:
    """:func:`pattern_groups` of a CSR matrix by its pattern (any grouping gives the
    exact Schur complement)."""
    return by_pattern(_GROUPS, A, pattern_groups)




class CondensedLU:
    """Solve A x = b by eliminating the unknowns y whose block A_yy is diagonal
    (static condensation: the resultants of the mixed finite-element form). With
    D = A_yy and r the other unknowns,

        S x_r = b_r - A_ry D^-1 b_y,   x_y = D^-1 (b_y - A_yr x_r),   det A = det D det S,

    exact, and S has the pattern of A_rr when every y couples only to unknowns that
    already couple with each other (the DOFs of one element): 40 % fewer unknowns for the
    mixed FE harmonic balance. S hides the stiff axial and shear terms (EA / Le ~ 1e10
    against bending ~ 1) that the saddle-point form keeps apart, which costs digits; one
    step of iterative refinement with A restores them (the Newton iteration counts of
    the uncondensed solve, 167 against 164 on the 16-element branch, where unrefined
    solves took 221). The blocks are gathered from A's data by a :class:`_Split` of its
    pattern, cached for the bordered matrices of solvers.linalg.patterns.bordered_matrix."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        split = _split_of(A, np.asarray(eliminate, dtype=np.int64))
        self.r, self.y = split.r, split.y
        data = A.data
        self.d = data[split.d_src]
        if np.any(split.d_src < 0) or np.any(self.d == 0.0) or np.any(data[split.off_src]):
            raise BadInput("eliminate must index unknowns whose block of A is diagonal "
                           "with a nonzero diagonal")
        n_r, n_y = self.r.size, self.y.size
        A_rr = sp.csr_matrix((data[split.rr_src], split.rr_i, split.rr_ptr), shape=(n_r, n_r))
        self.A_ry = sp.csc_matrix((data[split.ry_src], split.ry_rows, split.ry_ptr),
                                  shape=(n_r, n_y))
        self.A_yr = sp.csr_matrix((data[split.yr_src], split.yr_i, split.yr_ptr),
                                  shape=(n_y, n_r))
        self.inner = plain_factorization(schur_complement(A_rr, self.A_ry, self.d, self.A_yr))

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed`` (A^T condenses the same way, with the
        transposed Schur complement)."""
        b = np.asarray(b, dtype=float)
        x = self._solve(b, transposed)
        return x + self._solve(b - (self.A.T if transposed else self.A) @ x, transposed)

    def unrefined_solve(self, b: np.ndarray) -> np.ndarray:
        """A^-1 b without the refinement step: 1e-8 relative instead of 3e-14 on the
        bordered FE Jacobian (3 elements of order 4, H = 30), in 1.8 ms instead of 6.2
        (:func:`chord_solver`)."""
        return self._solve(np.asarray(b, dtype=float), False)

    def _solve(self, b: np.ndarray, transposed: bool) -> np.ndarray:
        into, out_of = (self.A_yr.T, self.A_ry.T) if transposed else (self.A_ry, self.A_yr)
        b_y = b[self.y] / self.d
        x = np.empty_like(b)
        x[self.r] = self.inner.solve(b[self.r] - into @ b_y, transposed)
        x[self.y] = b_y - (out_of @ x[self.r]) / self.d
        return x

    def slogdet(self):
        sign, logdet = self.inner.slogdet()
        return (sign * float(np.prod(np.sign(self.d))),
                logdet + float(np.sum(np.log(np.abs(self.d)))))


@dataclass(frozen=True)
class _Split:
    """The blocks rr (CSR), ry (CSC) and yr (CSR) of a CSR pattern for the eliminated
    unknowns y: their (read-only, int32) index arrays and the positions of their entries
    in the matrix's data (solvers._linalg_kernels.split_sources), the positions of the
    diagonal of yy and of its off-diagonal entries."""
    r: np.ndarray
    y: np.ndarray
    rr_ptr: np.ndarray
    rr_i: np.ndarray
    rr_src: np.ndarray
    ry_ptr: np.ndarray
    ry_rows: np.ndarray
    ry_src: np.ndarray
    yr_ptr: np.ndarray
    yr_i: np.ndarray
    yr_src: np.ndarray
    d_src: np.ndarray
    off_src: np.ndarray


def _split(A, y: np.ndarray) -> _Split:
    """The :class:`_Split` of the pattern of the CSR matrix A for the unknowns y."""
    n = A.shape[0]
    pos_r, pos_y = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    pos_y[y] = np.arange(y.size)
    r = np.flatnonzero(pos_y < 0)
    pos_r[r] = np.arange(r.size)
    rr_ptr, ry_ptr, yr_ptr = split_counts(A.indptr, A.indices, pos_r, pos_y)
    rr_i, rr_src, ry_i, ry_src, yr_i, yr_src, d_src, off_src = split_sources(
        A.indptr, A.indices, pos_r, pos_y, rr_ptr, ry_ptr, yr_ptr)
    # ry by columns: the order of its entries in CSC (exact in floats below 2^53)
    by_column = sp.csr_matrix((np.arange(ry_src.size, dtype=float), ry_i, ry_ptr),
                              shape=(r.size, y.size)).tocsc()
    rr_ptr, rr_i, ry_ptr, ry_rows, yr_ptr, yr_i = read_only(*(
        index.astype(np.int32) for index in (rr_ptr, rr_i, by_column.indptr,
                                             by_column.indices, yr_ptr, yr_i)))
    return _Split(r, y, rr_ptr, rr_i, rr_src, ry_ptr, ry_rows,
                  ry_src[by_column.data.astype(np.int64)], yr_ptr, yr_i, yr_src, d_src,
                  off_src)


_SPLITS: dict = {}


def _split_of(A, y: np.ndarray) -> _Split:
    """:func:`_split` of A, cached by A's exact pattern and y."""
    return exact_cached(_SPLITS, (A,), lambda: _split(A, y), extra=(y.size, zlib.crc32(y)))




def _schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys):
    """Sparsity pattern of A_rr - A_ry D^-1 A_yr (of :func:`schur_complement`: A_rr and
    A_yr CSR, A_ry CSC, with A_yr's row groups) from the stored entries, whatever their
    values: a plan is cached by pattern, and an entry that is zero at one state (the
    lateral-axial coupling on the straight solution) is not at the next. Summed by the
    Schur kernel on ones with D = -I, whose terms are all positive and cannot cancel:
    20-30 ms where scipy's sparse product of the patterns took 0.64 s (3 el. p = 4,
    H = 30)."""
    ones = [np.ones(M.nnz) for M in (A_rr, A_ry, A_yr)]
    S = dense_schur(A_rr.indptr, A_rr.indices, ones[0], A_ry.indptr, A_ry.indices, ones[1],
                    A_yr.indptr, A_yr.indices, ones[2], -np.ones(A_yr.shape[0]), group_ptr,
                    group_ys, A_rr.shape[0])
    return sp.csr_matrix(S != 0.0)




_SUBSTRUCTURES: dict = {}


__all__ = ["CondensedLU", "DENSE_FILL", "DENSE_SCHUR_MAX", "schur_complement"]
