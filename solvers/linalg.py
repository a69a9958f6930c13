"""One place that branches on dense (modal) versus sparse (finite-element) matrices."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from solvers._linalg_kernels import bordered_csr, dense_schur, split_counts, split_fill

#: Below this size a sparse system is solved densely: LAPACK on a 48 x 48 matrix costs
#: about 40 us, SuperLU with the CSC conversion about 100 us (benchmarks/bench_fem.py).
DENSE_SOLVE_MAX = 400
#: A row with more entries than this many times the median is "dense" (the border of a
#: continuation's bordered system) and is ordered last, outside the band.
DENSE_ROW_FACTOR = 20


def _band_ordering(A) -> np.ndarray:
    """Symmetric reverse Cuthill-McKee ordering of the pattern of A + A^T with its dense
    rows last. The harmonic-balance Jacobians are block-banded in the DOF-major order
    but not quite (the mixed finite-element form numbers its resultants after the nodes),
    and SuperLU's own orderings misjudge the saddle-point blocks of the mixed form:
    minimum degree on A^T + A expects diagonal pivots and factorises the 4-element,
    order-4 mixed Jacobian (H = 30) 2x slower than this banded order, COLAMD 4x (while
    on the displacement form all three are within 20 %)."""
    pattern = (abs(A) + abs(A.T)).tocsr()
    degree = np.diff(pattern.indptr)
    dense = degree > DENSE_ROW_FACTOR * max(1.0, float(np.median(degree)))
    if not dense.any():
        return csgraph.reverse_cuthill_mckee(pattern, symmetric_mode=True)
    sparse_rows = np.flatnonzero(~dense)
    inner = pattern[sparse_rows][:, sparse_rows]
    order = sparse_rows[csgraph.reverse_cuthill_mckee(inner, symmetric_mode=True)]
    return np.concatenate([order, np.flatnonzero(dense)])


_ORDERINGS: dict = {}
#: Orderings kept: a continuation alternates between a few patterns (the Jacobian, the
#: bordered system); an ordering costs as much as a factorisation.
ORDERING_CACHE = 8


def _by_pattern(store: dict, A, build):
    """build(A), cached in ``store`` by A's sparsity pattern (shape, nnz and the
    compressed pointers), at most ORDERING_CACHE of them. For what only steers the work
    (an ordering, a grouping): a stale hit could cost speed, never accuracy."""
    key = (A.shape, A.nnz, hash(A.indptr.tobytes()))
    if key not in store:
        if len(store) >= ORDERING_CACHE:
            store.pop(next(iter(store)))
        store[key] = build(A)
    return store[key]


def _cached_ordering(A) -> np.ndarray:
    """:func:`_band_ordering` of a CSC matrix A by its pattern (any symmetric permutation
    is a valid ordering)."""
    return _by_pattern(_ORDERINGS, A, _band_ordering)


class _BandLU:
    """Sparse LU (SuperLU) of P A P^T in the banded order P of :func:`_band_ordering`."""

    def __init__(self, A):
        A = sp.csc_matrix(A)
        self.perm = _cached_ordering(A)
        self.lu = spla.splu(A[self.perm][:, self.perm].tocsc(), permc_spec="NATURAL")

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        x = np.empty_like(np.asarray(b, dtype=float))
        x[self.perm] = self.lu.solve(np.asarray(b, dtype=float)[self.perm],
                                     trans="T" if transposed else "N")
        return x

    def slogdet(self):
        """(sign, log|det A|): the symmetric permutation leaves the determinant as it is."""
        diag = self.lu.U.diagonal()
        sign = (np.prod(np.sign(diag)) * _permutation_sign(self.lu.perm_r)
                * _permutation_sign(self.lu.perm_c))
        return float(sign), float(np.sum(np.log(np.abs(diag))))


class _DenseLU:
    """LAPACK LU without the rcond check: the FE tangents are ill-conditioned by nature
    (EA ~ 1e7 beside rotary inertia ~ 1e-12); Newton recomputes the residual, so the
    warning scipy.linalg.solve would print at every step says nothing useful."""

    def __init__(self, A):
        self.lu, self.piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        return scipy.linalg.lu_solve((self.lu, self.piv), b, trans=int(transposed),
                                     check_finite=False)

    def slogdet(self):
        diag = np.diag(self.lu)
        swaps = np.count_nonzero(self.piv != np.arange(self.piv.size))
        sign = np.prod(np.sign(diag)) * (-1.0) ** swaps
        return float(sign), float(np.sum(np.log(np.abs(diag))))


#: Schur complements of at most this many unknowns are formed densely, one group of
#: eliminated unknowns at a time (a 2000 x 2000 array is 32 MB) ...
DENSE_SCHUR_MAX = 4000
#: ... and kept dense when at least this share of their entries is nonzero: the
#: 4-element, order-4 FE beam (H = 30) fills 45 % and its dense LU takes 36 ms against
#: 115 ms for the banded sparse LU of the uncondensed matrix; 16 linear elements fill 12 %.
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
    return S if np.count_nonzero(S) >= DENSE_FILL * S.size else sp.csr_matrix(S)


_GROUPS: dict = {}


def _cached_groups(A) -> tuple:
    """:func:`_pattern_groups` of a CSR matrix by its pattern (any grouping gives the
    exact Schur complement)."""
    return _by_pattern(_GROUPS, A, _pattern_groups)


def _pattern_groups(A) -> tuple:
    """Rows of a CSR matrix grouped by identical column patterns, as (pointer, rows)
    arrays."""
    groups: dict = {}
    for i in range(A.shape[0]):
        groups.setdefault(A.indices[A.indptr[i]:A.indptr[i + 1]].tobytes(), []).append(i)
    rows = list(groups.values())
    return (np.cumsum([0] + [len(g) for g in rows]).astype(np.int64),
            np.concatenate(rows).astype(np.int64))


class _CondensedLU:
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
    solves took 221). The blocks are cut from A in one pass over its entries
    (solvers._linalg_kernels.split_fill)."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        y = np.asarray(eliminate, dtype=np.int64)
        pos_r, pos_y = np.full(A.shape[0], -1, np.int64), np.full(A.shape[0], -1, np.int64)
        pos_y[y] = np.arange(y.size)
        self.r, self.y = np.flatnonzero(pos_y < 0), y
        pos_r[self.r] = np.arange(self.r.size)
        ptr = split_counts(A.indptr, A.indices, pos_r, pos_y)
        rr_i, rr_d, ry_i, ry_d, yr_i, yr_d, self.d, off = split_fill(
            A.indptr, A.indices, A.data, pos_r, pos_y, *ptr)
        if np.any(self.d == 0.0) or off != 0.0:
            raise ValueError("eliminate must index unknowns whose block of A is diagonal "
                             "with a nonzero diagonal")
        n_r, n_y = self.r.size, y.size
        A_rr = sp.csr_matrix((rr_d, rr_i, ptr[0]), shape=(n_r, n_r))
        self.A_ry = sp.csr_matrix((ry_d, ry_i, ptr[1]), shape=(n_r, n_y))
        self.A_yr = sp.csr_matrix((yr_d, yr_i, ptr[2]), shape=(n_y, n_r))
        self.inner = factorization(schur_complement(A_rr, self.A_ry, self.d, self.A_yr))

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed`` (A^T condenses the same way, with the
        transposed Schur complement)."""
        b = np.asarray(b, dtype=float)
        x = self._solve(b, transposed)
        return x + self._solve(b - (self.A.T if transposed else self.A) @ x, transposed)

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


def factorization(A, eliminate=None):
    """The factorisation of A that suits it (an object with ``solve(b)`` and
    ``slogdet()``): condensed when ``eliminate`` names unknowns
    with a diagonal block, banded sparse LU above DENSE_SOLVE_MAX, else dense LU."""
    if eliminate is not None and len(eliminate) and sp.issparse(A):
        return _CondensedLU(A, eliminate)
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        return _BandLU(A)
    return _DenseLU(A)


def linear_solve(A, b: np.ndarray, eliminate=None) -> np.ndarray:
    """Solve ``A x = b`` for a dense ndarray or a scipy.sparse matrix ``A``; ``eliminate``
    (optional indices of unknowns whose block of A is diagonal) is condensed first."""
    return factorization(A, eliminate).solve(b)


def factorize(A, eliminate=None):
    """Return a callable ``solve(b)`` for repeated solves with the same matrix."""
    return factorization(A, eliminate).solve


def _permutation_sign(perm: np.ndarray) -> float:
    """(-1)^(n - number of cycles) of a permutation."""
    seen = np.zeros(perm.size, dtype=bool)
    transpositions = 0
    for start in range(perm.size):
        length = 0
        j = start
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        transpositions += max(length - 1, 0)
    return -1.0 if transpositions % 2 else 1.0


def _same_pattern(matrices) -> bool:
    first = matrices[0]
    return all(sp.isspmatrix_csr(m) or isinstance(m, sp.csr_array) for m in matrices) and all(
        m.indptr is first.indptr or (np.array_equal(m.indptr, first.indptr)
                                     and np.array_equal(m.indices, first.indices))
        for m in matrices[1:])


def combine(*terms):
    """Sum of ``coefficient * matrix`` pairs, keeping sparse matrices sparse; CSR matrices
    on one sparsity pattern are summed through their data arrays."""
    matrices = [m for _, m in terms]
    if sp.issparse(matrices[0]) and _same_pattern(matrices):
        data = sum(c * m.data for c, m in terms)
        first = matrices[0]
        return sp.csr_matrix((data, first.indices, first.indptr), shape=first.shape)
    total = None
    for coefficient, matrix in terms:
        term = coefficient * matrix
        total = term if total is None else total + term
    return total


def bordered_matrix(A, column: np.ndarray, row: np.ndarray):
    """[[A, column], [row^T]] (row has n + 1 entries); for a sparse A a CSR matrix with
    the pattern of A plus the border whatever the values, so that the orderings and groups
    cached here stay valid along a continuation."""
    if not sp.issparse(A):
        return np.block([[A, column[:, None]], [row[None, :-1], row[-1]]])
    A = sp.csr_matrix(A)
    arrays = bordered_csr(A.indptr, A.indices, A.data, np.asarray(column, dtype=float),
                          np.asarray(row, dtype=float))
    return sp.csr_matrix(arrays[::-1], shape=(A.shape[0] + 1, A.shape[0] + 1))


def to_dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)
