"""Linear algebra of the solvers: one place that branches on dense (modal) versus sparse
(finite-element) matrices.

- :mod:`solvers.linalg.solve`: :func:`factorization` (the factorisation that suits a
  matrix), :func:`linear_solve`, :func:`factorize`, :func:`chord_solver`,
  :func:`combine`;
- :mod:`solvers.linalg.lu`: the factorisations (dense LU, banded sparse LU);
- :mod:`solvers.linalg.frontal`: the LU by fronts of the mixed finite-element Jacobian
  (its resultants condensed inside each element), at a cost linear in the mesh, with
  its separator factorised block by block by :mod:`solvers.linalg.blocktridiagonal` and
  its fronts eliminated side by side by the threads of :mod:`solvers.linalg.threads`;
- :mod:`solvers.linalg.patterns`: the caches keyed by sparsity patterns,
  :func:`bordered_matrix` and :func:`without_stored_zeros`;
- :mod:`solvers.linalg.buffers`: large work arrays reused once nothing refers to them.
"""

from solvers.linalg.lu import DENSE_SOLVE_MAX, to_dense
from solvers.linalg.patterns import bordered_matrix, read_only, without_stored_zeros
from solvers.linalg.solve import chord_solver, combine, factorization, factorize, linear_solve

__all__ = [
    "DENSE_SOLVE_MAX",
    "bordered_matrix",
    "chord_solver",
    "combine",
    "factorization",
    "factorize",
    "linear_solve",
    "read_only",
    "to_dense",
    "without_stored_zeros",
]
