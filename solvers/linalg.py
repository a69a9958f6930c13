"""One place that branches on dense (modal) versus sparse (finite-element) matrices."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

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


def _cached_ordering(A) -> np.ndarray:
    """:func:`_band_ordering` of A, cached by its sparsity pattern (shape, nnz and the
    CSC column pointers: a stale hit could only cost fill, never accuracy, since any
    symmetric permutation is a valid ordering)."""
    key = (A.shape, A.nnz, hash(A.indptr.tobytes()))
    if key not in _ORDERINGS:
        if len(_ORDERINGS) >= ORDERING_CACHE:
            _ORDERINGS.pop(next(iter(_ORDERINGS)))
        _ORDERINGS[key] = _band_ordering(A)
    return _ORDERINGS[key]


class _BandLU:
    """Sparse LU (SuperLU) of P A P^T in the banded order P of :func:`_band_ordering`."""

    def __init__(self, A):
        A = sp.csc_matrix(A)
        self.perm = _cached_ordering(A)
        self.lu = spla.splu(A[self.perm][:, self.perm].tocsc(), permc_spec="NATURAL")

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.empty_like(np.asarray(b, dtype=float))
        x[self.perm] = self.lu.solve(np.asarray(b, dtype=float)[self.perm])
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

    def solve(self, b: np.ndarray) -> np.ndarray:
        return scipy.linalg.lu_solve((self.lu, self.piv), b, check_finite=False)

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

    Up to DENSE_SCHUR_MAX unknowns the product is summed group by group: the eliminated
    unknowns whose rows of A_yr share one pattern (the resultants of one finite element)
    couple the same unknowns, so each group adds one dense block product (BLAS), about
    ten times faster than the sparse product of the whole."""
    if A_rr.shape[0] > DENSE_SCHUR_MAX:
        return (A_rr - A_ry @ sp.diags(1.0 / d) @ A_yr).tocsr()
    A_ry, A_yr = sp.csc_matrix(A_ry), sp.csr_matrix(A_yr)
    S, dense_ry, dense_yr = A_rr.toarray(), A_ry.toarray(), A_yr.toarray() / d[:, None]
    for ys in _pattern_groups(A_yr):
        cols = A_yr.indices[A_yr.indptr[ys[0]]:A_yr.indptr[ys[0] + 1]]
        rows = np.unique(np.concatenate([A_ry.indices[A_ry.indptr[j]:A_ry.indptr[j + 1]]
                                         for j in ys]))
        S[np.ix_(rows, cols)] -= dense_ry[np.ix_(rows, ys)] @ dense_yr[np.ix_(ys, cols)]
    return S if np.count_nonzero(S) >= DENSE_FILL * S.size else sp.csr_matrix(S)


def _pattern_groups(A) -> list:
    """Row indices of a CSR matrix grouped by identical column patterns."""
    groups: dict = {}
    for i in range(A.shape[0]):
        key = A.indices[A.indptr[i]:A.indptr[i + 1]].tobytes()
        groups.setdefault(key, []).append(i)
    return [np.array(g) for g in groups.values()]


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
    solves took 221)."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        y = np.asarray(eliminate, dtype=np.int64)
        keep = np.ones(A.shape[0], dtype=bool)
        keep[y] = False
        self.r, self.y = np.flatnonzero(keep), y
        rows_y, rows_r = A[y], A[self.r]
        A_yy = rows_y[:, y]
        self.d = A_yy.diagonal()
        if np.any(self.d == 0.0) or abs(A_yy - sp.diags(self.d)).max() != 0.0:
            raise ValueError("eliminate must index unknowns whose block of A is diagonal "
                             "with a nonzero diagonal")
        self.A_ry, self.A_yr = rows_r[:, y], rows_y[:, self.r]
        self.inner = factorization(schur_complement(rows_r[:, self.r], self.A_ry, self.d,
                                                    self.A_yr))

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        x = self._solve(b)
        return x + self._solve(b - self.A @ x)

    def _solve(self, b: np.ndarray) -> np.ndarray:
        b_y = b[self.y] / self.d
        x = np.empty_like(b)
        x[self.r] = self.inner.solve(b[self.r] - self.A_ry @ b_y)
        x[self.y] = b_y - (self.A_yr @ x[self.r]) / self.d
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


def to_dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)
