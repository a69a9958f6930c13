"""The factorisations without condensation: dense LU (LAPACK) and banded sparse LU
(SuperLU), each an object with ``solve(b, transposed=False)`` and ``slogdet()``;
solvers.linalg.factorization chooses between them and the frontal LU
(solvers.linalg.frontal).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from solvers.linalg.patterns import by_pattern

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


def _cached_ordering(A) -> np.ndarray:
    """:func:`_band_ordering` of a CSC matrix A by its pattern (any symmetric permutation
    is a valid ordering)."""
    return by_pattern(_ORDERINGS, A, _band_ordering)


class BandLU:
    """Sparse LU (SuperLU) of P A P^T in the banded order P of :func:`_band_ordering`;
    numpy.linalg.LinAlgError, like a dense LU's, for a matrix SuperLU finds singular."""

    def __init__(self, A):
        A = sp.csc_matrix(A)
        self.perm = _cached_ordering(A)
        try:
            self.lu = spla.splu(A[self.perm][:, self.perm].tocsc(), permc_spec="NATURAL")
        except RuntimeError as err:  # SuperLU: "Factor is exactly singular"
            raise np.linalg.LinAlgError(f"sparse LU failed: {err}") from err

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        x = np.empty_like(np.asarray(b, dtype=float))
        x[self.perm] = self.lu.solve(
            np.asarray(b, dtype=float)[self.perm], trans="T" if transposed else "N"
        )
        return x

    def slogdet(self):
        """(sign, log|det A|): the symmetric permutation leaves the determinant as it is."""
        diag = self.lu.U.diagonal()
        sign = (
            np.prod(np.sign(diag))
            * _permutation_sign(self.lu.perm_r)
            * _permutation_sign(self.lu.perm_c)
        )
        return float(sign), float(np.sum(np.log(np.abs(diag))))


class DenseLU:
    """LAPACK LU without the rcond check: the FE tangents are ill-conditioned by nature
    (EA ~ 1e7 beside rotary inertia ~ 1e-12); Newton recomputes the residual, so the
    warning scipy.linalg.solve would print at every step says nothing useful."""

    def __init__(self, A):
        self.lu, self.piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)
        (self._getrs,) = scipy.linalg.get_lapack_funcs(("getrs",), (self.lu,))

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``: LAPACK's getrs called directly (the
        frontal solves make thousands of these calls on small blocks, where
        scipy.linalg.lu_solve's checks cost as much as the solve), lu_solve for a right
        side of another type or an empty one (no columns), which getrs refuses."""
        b = np.asarray(b)
        if b.dtype != self.lu.dtype or b.size == 0:
            return scipy.linalg.lu_solve(
                (self.lu, self.piv), b, trans=int(transposed), check_finite=False
            )
        x, info = self._getrs(self.lu, self.piv, b, trans=int(transposed))
        if info < 0:
            raise ValueError(f"getrs: illegal argument {-info}")
        return x

    def slogdet(self):
        diag = np.diag(self.lu)
        swaps = np.count_nonzero(self.piv != np.arange(self.piv.size))
        sign = np.prod(np.sign(diag)) * (-1.0) ** swaps
        return float(sign), float(np.sum(np.log(np.abs(diag))))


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


def to_dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)


def plain_factorization(A):
    """The factorisation of A without condensation: banded sparse LU above
    DENSE_SOLVE_MAX, else dense LU."""
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        return BandLU(A)
    return DenseLU(A)


__all__ = [
    "BandLU",
    "DENSE_SOLVE_MAX",
    "DenseLU",
    "plain_factorization",
    "to_dense",
]
