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


def linear_solve(A, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for a dense ndarray or a scipy.sparse matrix ``A``."""
    if sp.issparse(A):
        if A.shape[0] <= DENSE_SOLVE_MAX:
            # LU without the rcond check: the FE tangents are ill-conditioned by nature
            # (EA ~ 1e7 beside rotary inertia ~ 1e-12); Newton recomputes the residual, so
            # the warning scipy.linalg.solve would print at every step says nothing useful.
            return scipy.linalg.lu_solve(scipy.linalg.lu_factor(A.toarray(), check_finite=False),
                                         b, check_finite=False)
        return _BandLU(A).solve(b)
    return scipy.linalg.solve(A, b, check_finite=False)


def factorize(A):
    """Return a callable ``solve(b)`` for repeated solves with the same matrix."""
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        return _BandLU(A).solve
    lu_piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)
    return lambda b: scipy.linalg.lu_solve(lu_piv, b, check_finite=False)


def solve_and_slogdet(A, b: np.ndarray):
    """(x, (sign, log|det A|)) of A x = b from a single LU factorisation, dense or sparse."""
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        lu = _BandLU(A)
        return lu.solve(b), lu.slogdet()
    lu, piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)
    diag = np.diag(lu)
    swaps = np.count_nonzero(piv != np.arange(piv.size))
    sign = np.prod(np.sign(diag)) * (-1.0) ** swaps
    return (scipy.linalg.lu_solve((lu, piv), b, check_finite=False),
            (float(sign), float(np.sum(np.log(np.abs(diag))))))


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
