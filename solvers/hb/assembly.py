"""The exact Jacobian of harmonic balance and Hill's matrices, assembled from the sampled
tangents on subspaces of the coefficients.

With K_j, C_j, M_j the tangents dr/dq, dr/dv, dr/da at the samples (solvers.hb.sampling)
and G[F] the Galerkin matrix of a sampled matrix function F (solvers.hb.basis),

    dR/dX = G[K] + G[C] D + G[M] D^2,                                         # Eq. (HB3)

D the derivative in coefficient space (w k on the 2x2 block of harmonic k) (NLvib-style,
built from the time-domain tangents). Hill's matrices (solvers.hill Eq. H1) are J0 = dR/dX,
J1 = G[C] + 2 G[M] D and J2 = G[M], in the full basis or on a subspace (solvers.hb.subspace).

Structure. Each nonzero (i, j) of the time-domain tangent pattern gives a dense
(2H + 1) x (2H + 1) block coupling the harmonics of DOFs i and j, so a sparse
(finite-element) tangent gives a sparse Jacobian with nnz = nnz(K) (2H + 1)^2 and a
bandwidth (2H + 1) times that of K (DOF-major order); the CSR index arrays are built once
per pattern and reused. Dense (modal) tangents give a dense Jacobian.

Algebraic DOFs. A system may declare DOFs y whose residual rows read r_y = g(q, v) - y,
with y absent from g and from every mass and rate term: the resultants of the mixed
finite-element form (fem.model, ``mixed``). Their harmonics stay unknowns of Newton's
method (so that, as in the mixed-integration-point Newton of Magisano, Leonetti & Garcea
2017, the tangent carries the linearly updated resultants instead of D e(q) recomputed at
a poor iterate), but Hill's problem, posed at a converged orbit, eliminates them: their
rows hold no acceleration and the other rows no rate of y, so with S = J0_yy^{-1}
(diagonal, -I for unit scales)

    J0' = J0_qq - J0_qy S J0_yq,  J1' = J1_qq - J0_qy S J1_yq,  J2' = J2_qq,    # Eq. (HB6)

is the exact Hill problem of the other DOFs, without the infinite eigenvalues of the
massless rows and with fewer unknowns. The blocks are given to solvers.hill uncondensed,
with their algebraic unknowns marked (its Eq. H3): J0' is dense within every element,
and its sparse path solves with the uncondensed matrix by fronts instead.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solvers._hb_kernels import galerkin_pattern
from solvers.hb.basis import FourierBasis, nonzero_rows
from solvers.hb.sampling import Tangents, sample_tangents
from solvers.hb.subspace import CoefficientSpace
from solvers.linalg import read_only

#: The tangents X = K (dr/dq), C (dr/dv), M (dr/da) and the Hill matrices (solvers.hill
#: Eq. H1; J0 is the Jacobian HB3) as sums of factor G[X] D^order over them: (order,
#: factor) per tangent, factor 0 where it takes no part (every matrix is given all three,
#: so that the compiled fill has one signature).
_TANGENTS = ("K", "C", "M")
_HILL_TERMS = {
    "J0": ((0, 1.0), (1, 1.0), (2, 1.0)),
    "J1": ((0, 0.0), (0, 1.0), (1, 2.0)),
    "J2": ((0, 0.0), (0, 0.0), (0, 1.0)),
}


class GalerkinAssembly:
    """Hill's matrices (J0 the Jacobian, Eq. HB3) on the subspaces of a
    :class:`~solvers.hb.subspace.CoefficientSpace`, rows scaled by ``residual_scale``
    and columns by ``dof_scale`` (both (n_dof,)), from a linearisation
    (:meth:`linearise`) that caches every block it gives."""

    def __init__(
        self,
        basis: FourierBasis,
        space: CoefficientSpace,
        residual_scale: np.ndarray,
        dof_scale: np.ndarray,
    ):
        self.basis, self.space = basis, space
        self.residual_scale, self.dof_scale = residual_scale, dof_scale
        # the CSR patterns of the Galerkin blocks of the last tangent pattern (its key)
        self._pattern_key: tuple[bytes, bytes] | None = None
        self._pattern: dict[tuple[str, str], dict] = {}

    def linearise(self, system, states, mirror=None) -> dict:
        """The time-domain tangents of ``system`` at the samples ``states`` = (tau, Q, V,
        A) (half of them evaluated with ``mirror``, solvers.hb.sampling) and the DFT
        tables of their entries, the cache of the blocks assembled from them."""
        tau, Q, V, A = states
        tan = sample_tangents(system, Q, V, A, tau, mirror)
        tables = {name: self.basis.spectrum_table(getattr(tan, name)) for name in _TANGENTS}
        return {
            "tan": tan,
            "tables": tables,
            "nonzero": {name: nonzero_rows(t) for name, t in tables.items()},
        }

    def block(self, entry: dict, rows: str, cols: str, name: str, w: float):
        """Hill's matrix ``name`` (J0, J1, J2: sum of factor G[X] D^order, Eqs. HB3, H1)
        on the ``rows`` and ``cols`` subspaces (keys of the masks), scaled rows and
        columns, computing only the Galerkin entries it holds (a quarter of them for the
        symmetric FE beam); cached with the linearisation ``entry``. Sparse (CSR) for a
        sparse tangent pattern, else dense."""
        if (name, rows, cols) in entry:
            return entry[(name, rows, cols)]
        tan, pat = entry["tan"], self.pattern(entry["tan"], rows, cols)
        terms = [
            (entry["tables"][t], entry["nonzero"][t], order, factor)
            for t, (order, factor) in zip(_TANGENTS, _HILL_TERMS[name])
        ]
        data = self.basis.galerkin_block(
            tan.rows, tan.cols, pat, terms, w, self.residual_scale, self.dof_scale
        )
        if pat["full"] and not tan.sparse:  # every row holds every column, in order
            entry[(name, rows, cols)] = data.reshape(pat["shape"])
        else:
            J = sp.csr_matrix((data, pat["indices"], pat["indptr"]), shape=pat["shape"])
            entry[(name, rows, cols)] = J if tan.sparse else J.toarray()
        return entry[(name, rows, cols)]

    def pattern(self, tan: Tangents, rows: str, cols: str) -> dict:
        """The CSR pattern of the Galerkin blocks on the ``rows`` and ``cols`` subspaces
        (entry (k, l) of block p sits at row rows[p] m + k, column cols[p] m + l,
        DOF-major) and what walks it (solvers._hb_kernels galerkin_fill): the tangent
        entries sorted by (row, column) and the maps of the unknowns to the subspaces.
        Cached per tangent pattern."""
        key = (tan.rows.tobytes(), tan.cols.tobytes())
        if key != self._pattern_key:
            self._pattern = {}
            self._pattern_key = key
        if (rows, cols) not in self._pattern:
            m, r_mask, c_mask = self.basis.m, self.space.masks[rows], self.space.masks[cols]
            row_sub = np.where(r_mask, np.cumsum(r_mask) - 1, -1)  # full -> subspace
            col_sub = np.where(c_mask, np.cumsum(c_mask) - 1, -1)
            order = np.lexsort((tan.cols, tan.rows))
            C, counts = galerkin_pattern(tan.rows, tan.cols, order, m, row_sub, col_sub)
            # read-only: solvers.linalg then finds its plans for them by their memory
            indices, indptr = read_only(
                C.astype(np.int32), np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
            )
            n_cols = int(c_mask.sum())
            self._pattern[(rows, cols)] = {
                "order": order,
                "row_sub": row_sub,
                "col_sub": col_sub,
                "indices": indices,
                "indptr": indptr,
                "shape": (counts.size, n_cols),
                # the CSR data is then the dense matrix, row by row (columns ascend)
                "full": bool(np.all(counts == n_cols)),
            }
        return self._pattern[(rows, cols)]


__all__ = ["GalerkinAssembly"]
