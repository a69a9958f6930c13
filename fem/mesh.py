"""Centreline mesh of the clamped beam and its DOF map.

The undeformed centreline S in [0, 1] is cut into n_el elements whose ends lie on a
:class:`skfem.MeshLine`; an element of order p carries p + 1 nodes, its two ends and p - 1
interior Gauss-Lobatto-Legendre nodes (fem.gll), so the beam has n_el p + 1 nodes numbered
from the clamp (node 0) to the tip (node n_el p), element e holding nodes e p ... e p + p.
Each node carries (u, w, theta); the clamp's three DOFs are removed, so the reduced vector
has n_dof = 3 n_el p entries ordered node by node: DOF 3 (i - 1) + c is component c
(0: u, 1: w, 2: theta) of node i >= 1.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field

import numpy as np
import skfem

from fem.gll import MAX_ORDER, gll_nodes
from physics.errors import BadInput

MAX_ELEMENTS = 4096
U, W, THETA = 0, 1, 2


def _check_n_el(n_el) -> int:
    if (
        isinstance(n_el, bool)
        or not isinstance(n_el, numbers.Integral)
        or not 1 <= n_el <= MAX_ELEMENTS
    ):
        raise BadInput(f"n_el must be an integer in [1, {MAX_ELEMENTS}], got {n_el!r}")
    return int(n_el)


def _check_order(order) -> int:
    if (
        isinstance(order, bool)
        or not isinstance(order, numbers.Integral)
        or not 1 <= order <= MAX_ORDER
    ):
        raise BadInput(f"order must be an integer in [1, {MAX_ORDER}], got {order!r}")
    return int(order)


def _check_grading(grading) -> float:
    if (
        isinstance(grading, bool)
        or not isinstance(grading, numbers.Real)
        or not np.isfinite(grading)
        or grading <= 0
    ):
        raise BadInput(f"grading must be a finite number in (0, inf), got {grading!r}")
    return float(grading)


@dataclass(frozen=True)
class BeamMesh:
    """Mesh of n_el elements of order p (p + 1 GLL nodes each), element ends at
    S_i = (i / n_el)^grading.

    grading = 1 is uniform; grading > 1 refines towards the clamp (S = 0), where the
    curvature of the cantilever is largest.
    """

    n_el: int = 16
    grading: float = 1.0
    order: int = 1
    mesh: skfem.MeshLine = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_el", _check_n_el(self.n_el))
        object.__setattr__(self, "grading", _check_grading(self.grading))
        object.__setattr__(self, "order", _check_order(self.order))
        S = np.linspace(0.0, 1.0, self.n_el + 1) ** self.grading
        object.__setattr__(self, "mesh", skfem.MeshLine(S))

    def refined(self) -> "BeamMesh":
        """Twice as many elements with the same grading law (a new mesh)."""
        return dataclasses.replace(self, n_el=2 * self.n_el)

    @property
    def vertices(self) -> np.ndarray:
        """Element ends (n_el + 1,), increasing from the clamp."""
        return self.mesh.p[0]

    @property
    def Le(self) -> np.ndarray:
        """Element lengths (n_el,)."""
        p = self.mesh.p[0]
        return np.abs(p[self.mesh.t[1]] - p[self.mesh.t[0]])

    @property
    def xi_nodes(self) -> np.ndarray:
        """The p + 1 GLL node positions inside an element, xi in [0, 1]."""
        return gll_nodes(self.order)[0]

    @property
    def n_nodes(self) -> int:
        return self.n_el * self.order + 1

    @property
    def tip_node(self) -> int:
        return self.n_nodes - 1

    @property
    def S(self) -> np.ndarray:
        """Node coordinates (n_nodes,), increasing from the clamp."""
        inner = self.vertices[:-1, None] + self.Le[:, None] * self.xi_nodes[None, :-1]
        return np.concatenate([inner.ravel(), self.vertices[-1:]])

    @property
    def element_nodes(self) -> np.ndarray:
        """(n_el, p + 1) global nodes of each element, from its clamp-side end."""
        return self.order * np.arange(self.n_el)[:, None] + np.arange(self.order + 1)

    @property
    def n_dof(self) -> int:
        return 3 * (self.n_nodes - 1)

    def dof(self, node: int, component: int) -> int:
        """Reduced DOF index of component (U, W or THETA) at node >= 1."""
        if not 1 <= node <= self.tip_node:
            raise BadInput(f"node must lie in [1, {self.tip_node}] (node 0 is clamped), got {node}")
        return 3 * (node - 1) + component

    @property
    def edofs(self) -> np.ndarray:
        """(n_el, 3 (p + 1)) reduced DOFs of each element, -1 for the clamped ones."""
        nodes = self.element_nodes
        full = (3 * nodes[:, :, None] + np.arange(3)).reshape(self.n_el, -1)
        return np.where(full < 3, -1, full - 3).astype(np.int64)


@dataclass(frozen=True)
class CsrPattern:
    """Sparsity of the element couplings and where each element entry lands.

    indptr, indices : CSR structure (sorted, no duplicates, int32 as SciPy stores it, so
    that building a matrix needs no conversion) of an (n_dof, n_dof) matrix;
    element_map : (n_el, n_e, n_e) position in the CSR data of entry (i, j) of element e,
    -1 for clamped rows or columns. Built once with vectorised NumPy (COO -> CSR).
    """

    indptr: np.ndarray
    indices: np.ndarray
    element_map: np.ndarray

    @classmethod
    def from_edofs(cls, edofs: np.ndarray, n_dof: int) -> "CsrPattern":
        n_e = edofs.shape[1]
        rows = np.broadcast_to(edofs[:, :, None], edofs.shape + (n_e,))
        cols = np.broadcast_to(edofs[:, None, :], edofs.shape + (n_e,))
        live = (rows >= 0) & (cols >= 0)
        keys = np.unique(rows[live] * n_dof + cols[live])
        r, c = np.divmod(keys, n_dof)
        indptr = np.searchsorted(r, np.arange(n_dof + 1)).astype(np.int32)
        element_map = np.full(rows.shape, -1, dtype=np.int64)
        element_map[live] = np.searchsorted(keys, rows[live] * n_dof + cols[live])
        return cls(indptr=indptr, indices=c.astype(np.int32), element_map=element_map)

    @property
    def nnz(self) -> int:
        return int(self.indices.shape[0])

    def position(self, row: int, col: int) -> int:
        """Position of entry (row, col) in the CSR data; ValueError if not in the pattern."""
        start, stop = self.indptr[row], self.indptr[row + 1]
        k = start + int(np.searchsorted(self.indices[start:stop], col))
        if k >= stop or self.indices[k] != col:
            raise ValueError(f"entry ({row}, {col}) is not in the sparsity pattern")
        return k
