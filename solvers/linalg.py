"""One place that branches on dense (modal) versus sparse (finite-element) matrices."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Below this size a sparse system is solved densely: LAPACK on a 48 x 48 matrix costs
#: about 40 us, SuperLU with the CSC conversion about 100 us (benchmarks/bench_fem.py).
DENSE_SOLVE_MAX = 400
#: Column ordering of SuperLU: on the banded harmonic-balance Jacobians (DOF-major unknowns)
#: minimum degree on A^T + A factorises in 36 ms against 46 ms for COLAMD (16 el., H = 20).
PERMC_SPEC = "MMD_AT_PLUS_A"


def linear_solve(A, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for a dense ndarray or a scipy.sparse matrix ``A``."""
    if sp.issparse(A):
        if A.shape[0] <= DENSE_SOLVE_MAX:
            # LU without the rcond check: the FE tangents are ill-conditioned by nature
            # (EA ~ 1e7 beside rotary inertia ~ 1e-12); Newton recomputes the residual, so
            # the warning scipy.linalg.solve would print at every step says nothing useful.
            return scipy.linalg.lu_solve(scipy.linalg.lu_factor(A.toarray(), check_finite=False),
                                         b, check_finite=False)
        return spla.spsolve(sp.csc_matrix(A), b, permc_spec=PERMC_SPEC)
    return scipy.linalg.solve(A, b, check_finite=False)


def factorize(A):
    """Return a callable ``solve(b)`` for repeated solves with the same matrix."""
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        lu = spla.splu(sp.csc_matrix(A), permc_spec=PERMC_SPEC)
        return lu.solve
    lu_piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)
    return lambda b: scipy.linalg.lu_solve(lu_piv, b, check_finite=False)


def solve_and_slogdet(A, b: np.ndarray):
    """(x, (sign, log|det A|)) of A x = b from a single LU factorisation, dense or sparse."""
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        lu = spla.splu(sp.csc_matrix(A), permc_spec=PERMC_SPEC)
        diag = lu.U.diagonal()
        sign = np.prod(np.sign(diag)) * _permutation_sign(lu.perm_r) * _permutation_sign(lu.perm_c)
        return lu.solve(b), (float(sign), float(np.sum(np.log(np.abs(diag)))))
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
