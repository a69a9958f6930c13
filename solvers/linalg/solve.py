"""Linear solves for dense (modal) and sparse (finite-element) matrices: the one place that
branches on the two, choosing the factorisation that suits a matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solvers.linalg import buffers
from solvers.linalg.frontal import FrontalLU
from solvers.linalg.lu import plain_factorization


def factorization(A, eliminate=None):
    """The factorisation of A that suits it (an object with ``solve(b)`` and
    ``slogdet()``): by fronts with the unknowns ``eliminate`` (whose block is diagonal)
    condensed in them when it names any (solvers.linalg.frontal), else banded sparse LU
    above DENSE_SOLVE_MAX, dense LU otherwise (solvers.linalg.lu)."""
    if eliminate is not None and len(eliminate) and sp.issparse(A):
        return FrontalLU(A, eliminate)
    return plain_factorization(A)


def chord_solver(factorization_):
    """The solve of a factorisation for updates that only need to contract (chord
    updates): the frontal LU's without its refinement step, whose relative error (1e-8
    to 1e-5 on the FE branch) only perturbs a contraction rate of 0.01 to 0.1, while the
    iteration's fixed point stays the exact root; else its solve. Not for a Krylov
    preconditioner that must reach below that error (its round-off floors the residual)."""
    return getattr(factorization_, "unrefined_solve", factorization_.solve)


def linear_solve(A, b: np.ndarray, eliminate=None) -> np.ndarray:
    """Solve ``A x = b`` for a dense ndarray or a scipy.sparse matrix ``A``; ``eliminate``
    (optional indices of unknowns whose block of A is diagonal) is condensed first."""
    return factorization(A, eliminate).solve(b)


def factorize(A, eliminate=None):
    """Return a callable ``solve(b)`` for repeated solves with the same matrix."""
    return factorization(A, eliminate).solve


def _same_pattern(matrices) -> bool:
    first = matrices[0]
    return all(sp.isspmatrix_csr(m) or isinstance(m, sp.csr_array) for m in matrices) and all(
        m.indptr is first.indptr
        or (np.array_equal(m.indptr, first.indptr) and np.array_equal(m.indices, first.indices))
        for m in matrices[1:]
    )


def combine(*terms):
    """Sum of ``coefficient * matrix`` pairs, keeping sparse matrices sparse; CSR matrices
    on one sparsity pattern are summed through their data arrays."""
    matrices = [m for _, m in terms]
    if sp.issparse(matrices[0]) and _same_pattern(matrices):
        first = matrices[0]
        data = np.multiply(first.data, terms[0][0], out=buffers.empty(first.nnz))
        term = buffers.empty(first.nnz)
        for c, m in terms[1:]:
            data += np.multiply(m.data, c, out=term)
        return sp.csr_matrix((data, first.indices, first.indptr), shape=first.shape)
    total = None
    for coefficient, matrix in terms:
        term = coefficient * matrix
        total = term if total is None else total + term
    return total


__all__ = ["chord_solver", "combine", "factorization", "factorize", "linear_solve"]
