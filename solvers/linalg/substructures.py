"""Substructures of a dense matrix with a sparse pattern: independent groups of unknowns
whose elimination creates no fill (the harmonics of the nodes inside one finite element,
the element's resultants already condensed out), planned once from the pattern and
carried by the matrix (:class:`SubstructuredArray`) to its factorisation
(solvers.linalg.lu.SubstructuredLU).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.linalg.patterns import pattern_groups, stored

#: A dense Schur complement is factorised by substructures (solvers.linalg.lu.SubstructuredLU)
#: when that costs less than this share of the flops of its dense LU.
SUBSTRUCTURE_GAIN = 0.5


@dataclass(frozen=True)
class Substructures:
    """Independent groups of unknowns (``interiors``) whose closed neighbourhood in the
    matrix graph is a clique, each with the positions of its neighbours within the
    remaining unknowns (``boundaries``, ``separator``)."""

    interiors: tuple
    boundaries: tuple
    separator: np.ndarray


def plan_substructures(pattern) -> Substructures | None:
    """The substructures of a matrix from its sparsity pattern, or None when eliminating
    them would not save SUBSTRUCTURE_GAIN of the dense LU's flops.

    Unknowns with the same closed neighbourhood are grouped (all harmonics of the nodes
    inside one finite element, the element's own resultants already condensed out). A
    group whose neighbourhood is a clique is simplicial: eliminating it creates no fill,
    and its Schur update touches only its neighbours. Groups are taken largest first,
    none adjacent to one already taken, so their eliminations are independent; the
    element ends (and the border of a bordered system) form the separator."""
    pattern = stored(pattern)
    pattern = sp.csr_matrix((pattern + pattern.T + sp.identity(pattern.shape[0])) != 0)
    pattern.sort_indices()
    ptr, rows = pattern_groups(pattern)
    n_groups, n = ptr.size - 1, pattern.shape[0]
    group_of = np.empty(n, np.int64)
    for g in range(n_groups):
        group_of[rows[ptr[g] : ptr[g + 1]]] = g
    adjacent = np.zeros((n_groups, n_groups), dtype=bool)
    for g in range(n_groups):
        first = rows[ptr[g]]  # a group's rows share one pattern
        adjacent[
            g, group_of[pattern.indices[pattern.indptr[first] : pattern.indptr[first + 1]]]
        ] = True
    taken, blocked = [], np.zeros(n_groups, dtype=bool)
    for g in np.argsort(-np.diff(ptr), kind="stable"):
        near = np.flatnonzero(adjacent[g])
        if not blocked[g] and adjacent[np.ix_(near, near)].all():
            taken.append(g)
            blocked[near] = True
    interior = np.zeros(n, dtype=bool)
    for g in taken:
        interior[rows[ptr[g] : ptr[g + 1]]] = True
    separator = np.flatnonzero(~interior)
    position = np.full(n, -1, np.int64)
    position[separator] = np.arange(separator.size)
    is_taken = np.zeros(n_groups, dtype=bool)
    is_taken[taken] = True
    interiors, boundaries = [], []
    for g in taken:
        interiors.append(np.sort(rows[ptr[g] : ptr[g + 1]]))
        near = np.flatnonzero(adjacent[g] & ~is_taken)
        boundaries.append(
            np.sort(
                position[
                    np.concatenate(
                        [rows[ptr[h] : ptr[h + 1]] for h in near] or [np.zeros(0, np.int64)]
                    )
                ]
            )
        )
    flops = (
        sum(
            i.size**3 / 1.5 + 2 * i.size * b.size * (i.size + b.size)
            for i, b in zip(interiors, boundaries)
        )
        + separator.size**3 / 1.5
    )
    if not taken or flops > SUBSTRUCTURE_GAIN * n**3 / 1.5:
        return None
    return Substructures(tuple(interiors), tuple(boundaries), separator)


class SubstructuredArray(np.ndarray):
    """A dense matrix that carries the :class:`Substructures` of its sparsity pattern
    (``substructures``, None: unknown) to :func:`factorization`. Views and the results of
    arithmetic carry none: a plan is valid only for its own pattern (see
    :func:`with_substructures`)."""

    substructures = None

    def __array_finalize__(self, obj):
        self.substructures = None


def with_substructures(A: np.ndarray, plan) -> np.ndarray:
    """A as a :class:`SubstructuredArray` with ``plan`` (a plan, None, or a matrix whose
    plan to take: valid when A's pattern is within that matrix's, as for
    Q = J0 + sigma J1 + sigma^2 J2 of Hill's problem, whose matrices share one pattern)."""
    if isinstance(plan, np.ndarray):
        plan = getattr(plan, "substructures", None)
    out = np.asarray(A).view(SubstructuredArray)
    out.substructures = plan
    return out


__all__ = [
    "SUBSTRUCTURE_GAIN",
    "SubstructuredArray",
    "Substructures",
    "plan_substructures",
    "with_substructures",
]
