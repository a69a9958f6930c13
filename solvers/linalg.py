"""One place that branches on dense (modal) versus sparse (finite-element) matrices."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def linear_solve(A, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for a dense ndarray or a scipy.sparse matrix ``A``."""
    if sp.issparse(A):
        return spla.spsolve(sp.csc_matrix(A), b)
    return scipy.linalg.solve(A, b, check_finite=False)


def factorize(A):
    """Return a callable ``solve(b)`` for repeated solves with the same matrix."""
    if sp.issparse(A):
        lu = spla.splu(sp.csc_matrix(A))
        return lu.solve
    lu_piv = scipy.linalg.lu_factor(A, check_finite=False)
    return lambda b: scipy.linalg.lu_solve(lu_piv, b, check_finite=False)


def combine(*terms):
    """Sum of ``coefficient * matrix`` pairs, keeping sparse matrices sparse."""
    total = None
    for coefficient, matrix in terms:
        term = coefficient * matrix
        total = term if total is None else total + term
    return total


def to_dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)
