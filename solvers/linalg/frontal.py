"""Nested LU of a sparse matrix by fronts: the mixed finite-element harmonic balance at a
cost linear in the number of elements.

The unknowns fall into groups of one sparsity pattern (all harmonics of one node, the
resultants of one element, the border of a continuation), planned once per pattern
(:func:`plan_fronts`). With y the unknowns whose own block of A is diagonal (the
resultants of the mixed form) and I an interior (a group of the others whose
neighbourhood, after y is eliminated, is a clique: the inner nodes of one element), a
front F = I + B holds I, its neighbours B in the separator s (the element's ends and the
border) and the y coupled to I:

    F_front = A_FF - A_Fy D^-1 A_yF,     S_ss = A_ss + sum (F_BB - F_BI F_II^-1 F_IB),

where A_ss counts once the entries between separator unknowns and F_BB holds only the
front's share of the y-elimination. Eliminating I creates no fill beyond B, so every
product is dense within one front and S_ss has the pattern of the separator's graph:
block-tridiagonal along a beam (its element ends, the levels of a level structure of
that graph) plus the border, factorised block by block (solvers.linalg.blocktridiagonal).
Exact: det A = det D prod det F_II det S_ss. A front costs a
fixed number of dense products (at order 4 and H = 30: 606 unknowns, the y-elimination a
GEMM of 606 x 364 x 606), so the factorisation grows like the number of elements, where
a dense Schur complement of all nodes grew like its cube (benchmarks/bench_hb_scaling.py).
One step of iterative refinement with A restores the digits the elimination of the stiff
axial and shear resultants (EA / Le ~ 1e10 against bending ~ 1) costs.
"""

from __future__ import annotations

import functools
import zlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from physics.errors import BadInput
from solvers._linalg_kernels import add_separator_block, add_separator_entries, front_blocks
from solvers.linalg.blocktridiagonal import BlockTridiagonalLU, BorderedLU
from solvers.linalg.lu import DenseLU
from solvers.linalg.patterns import exact_cached
from solvers.linalg.threads import map_in_threads

#: The separator is factorised by blocks when that costs less than this share of the
#: flops of its dense LU (at 4 elements of order 4, H = 30, the dense LU of its 364
#: unknowns).
BLOCK_GAIN = 0.5


@dataclass(frozen=True)
class Front:
    """One front: the unknowns ``rows`` (indices of A), its interior first
    (``n_interior``), then its boundary, at places ``boundary`` of the separator; ``ys``
    the eliminated unknowns it condenses."""

    rows: np.ndarray
    n_interior: int
    ys: np.ndarray
    boundary: np.ndarray


@dataclass(frozen=True)
class FrontalPlan:
    """The fronts of a pattern and its separator: ``separator`` (indices of A in their
    order), ``position`` (index of A -> its place in the separator, -1 elsewhere) and,
    for every place, its ``level`` among the diagonal blocks of the separator (-1: the
    dense part, the border or the whole separator when it is factorised dense) and its
    ``offset`` within that block or the dense part; ``sizes`` the blocks' sizes (none
    when the separator is factorised dense)."""

    fronts: tuple
    separator: np.ndarray
    position: np.ndarray
    level: np.ndarray
    offset: np.ndarray
    sizes: np.ndarray


def plan_fronts(A, y: np.ndarray) -> FrontalPlan:
    """The :class:`FrontalPlan` of the CSR matrix A with the eliminated unknowns y, from
    its stored pattern whatever the values (an entry zero at one state is not at the
    next)."""
    n = A.shape[0]
    eliminated = np.zeros(n, dtype=bool)
    eliminated[y] = True
    ptr, members, group_of = _groups(A, eliminated)
    Q = _quotient(A, ptr, members, group_of)
    is_y = eliminated[members[ptr[:-1]]]
    r_groups, y_groups = np.flatnonzero(~is_y), np.flatnonzero(is_y)
    Q_rr, Q_ry = Q[r_groups][:, r_groups], Q[r_groups][:, y_groups]
    C = ((Q_rr + Q_ry @ Q_ry.T) != 0).tocsr()  # after eliminating y
    sizes = np.diff(ptr)[r_groups]
    interiors = _interiors(C, sizes)
    taken = np.zeros(r_groups.size, dtype=bool)
    taken[interiors] = True
    order, group_levels = _separator_order(C, np.flatnonzero(~taken))
    groups_rows = [members[ptr[g] : ptr[g + 1]] for g in r_groups]
    separator = np.concatenate([groups_rows[g] for g in order] + [np.zeros(0, np.int64)]).astype(
        np.int64
    )
    position = np.full(n, -1, np.int64)
    position[separator] = np.arange(separator.size)
    level, offset, level_sizes = _blocks(np.repeat(group_levels, sizes[order]))
    y_rows = [members[ptr[g] : ptr[g + 1]] for g in y_groups]
    fronts, assigned = [], np.zeros(y_groups.size, dtype=bool)
    for g in interiors:
        near = np.setdiff1d(C.indices[C.indptr[g] : C.indptr[g + 1]], [g])
        ys = Q_ry.indices[Q_ry.indptr[g] : Q_ry.indptr[g + 1]]
        assigned[ys] = True
        fronts.append(
            _front(
                groups_rows[g], [groups_rows[h] for h in near], [y_rows[k] for k in ys], position
            )
        )
    Q_yr = Q_ry.T.tocsr()
    for k in np.flatnonzero(~assigned):  # y coupled to the separator only
        near = Q_yr.indices[Q_yr.indptr[k] : Q_yr.indptr[k + 1]]
        fronts.append(
            _front(np.zeros(0, np.int64), [groups_rows[h] for h in near], [y_rows[k]], position)
        )
    return FrontalPlan(tuple(fronts), separator, position, level, offset, level_sizes)


def _front(interior, boundary_groups, y_groups, position) -> Front:
    boundary = np.concatenate(boundary_groups + [np.zeros(0, np.int64)]).astype(np.int64)
    rows = np.concatenate([interior, boundary]).astype(np.int64)
    ys = np.concatenate(y_groups + [np.zeros(0, np.int64)]).astype(np.int64)
    return Front(rows, int(interior.size), ys, position[boundary])


def _groups(A, eliminated) -> tuple:
    """Unknowns grouped by their row pattern (sorted; of an eliminated unknown only its
    columns outside the eliminated ones, whose block is diagonal): (pointer, members,
    group of each unknown)."""
    if not A.has_sorted_indices:
        A = sp.csr_matrix((np.ones(A.nnz, dtype=bool), A.indices, A.indptr), shape=A.shape)
        A.sort_indices()
    keys: dict = {}
    for i in range(A.shape[0]):
        cols = A.indices[A.indptr[i] : A.indptr[i + 1]]
        if eliminated[i]:
            cols = cols[~eliminated[cols]]
        keys.setdefault((bool(eliminated[i]), cols.tobytes()), []).append(i)
    rows = list(keys.values())
    ptr = np.cumsum([0] + [len(g) for g in rows]).astype(np.int64)
    members = np.concatenate(rows).astype(np.int64)
    group_of = np.empty(A.shape[0], np.int64)
    group_of[members] = np.repeat(np.arange(len(rows)), np.diff(ptr))
    return ptr, members, group_of


def _quotient(A, ptr, members, group_of):
    """The symmetric adjacency of the groups (CSR, diagonal included), from one row of
    each: members of a group share their row pattern."""
    n_groups = ptr.size - 1
    heads, tails = [], []
    for g in range(n_groups):
        i = members[ptr[g]]
        hit = np.unique(group_of[A.indices[A.indptr[i] : A.indptr[i + 1]]])
        heads.append(np.full(hit.size, g))
        tails.append(hit)
    heads, tails = (
        np.concatenate(heads + [np.arange(n_groups)]),
        np.concatenate(tails + [np.arange(n_groups)]),
    )
    Q = sp.csr_matrix((np.ones(heads.size), (heads, tails)), shape=(n_groups, n_groups))
    return ((Q + Q.T) != 0).astype(float).tocsr()


def _interiors(C, sizes) -> list:
    """Groups whose closed neighbourhood in C is a clique (eliminating them creates no
    fill), pairwise not adjacent, taken largest first."""
    blocked = np.zeros(C.shape[0], dtype=bool)
    taken = []
    for g in np.argsort(-sizes, kind="stable"):
        near = C.indices[C.indptr[g] : C.indptr[g + 1]]
        if not blocked[g] and C[near][:, near].nnz == near.size**2:
            taken.append(int(g))
            blocked[near] = True
    return taken


def _separator_order(C, groups) -> tuple:
    """The separator's groups ordered by the levels of :func:`_levels` (the diagonal
    blocks of its block-tridiagonal form), followed by the border: groups adjacent to
    more than half of the others; and the level of each (-1 on the border)."""
    S = C[groups][:, groups]
    degree = np.diff(S.indptr) - 1
    border = degree > max(2, (groups.size - 1) // 2)
    inner = np.flatnonzero(~border)
    levels = _levels(S[inner][:, inner])
    order = np.concatenate([inner[np.argsort(levels, kind="stable")], np.flatnonzero(border)])
    return groups[order], np.concatenate([np.sort(levels), np.full(np.count_nonzero(border), -1)])


def _levels(S) -> np.ndarray:
    """The level of every vertex of the symmetric graph S in a level structure rooted at a
    pseudo-peripheral vertex of its component (George & Liu, 1979), the components one
    after the other: every edge joins two vertices of one level or of consecutive
    levels, so S ordered by level is block tridiagonal (along a beam: one element end a
    level)."""
    n_components, component = csgraph.connected_components(S, directed=False)
    degree = np.diff(S.indptr)
    levels, first = np.zeros(S.shape[0], np.int64), 0
    for c in range(n_components):
        members = np.flatnonzero(component == c)
        root, depth = members[np.argmin(degree[members])], -1
        while True:  # restart from a vertex of least degree in the last level
            distance = csgraph.shortest_path(S, directed=False, unweighted=True, indices=root)
            if distance[members].max() <= depth:
                break
            best, depth = distance, distance[members].max()
            last = members[distance[members] == depth]
            root = last[np.argmin(degree[last])]
        levels[members] = first + best[members].astype(np.int64)
        first = int(levels[members].max()) + 1
    return levels


def _blocks(unknown_levels) -> tuple:
    """The separator's (level, offset) of each of its unknowns (``unknown_levels``: the
    level of its group, -1 on the border) and its blocks' sizes, or every unknown in the
    dense part (level -1) when its dense LU costs less than 1 / BLOCK_GAIN times the
    block elimination of solvers.linalg.blocktridiagonal."""
    inner = unknown_levels >= 0
    sizes = np.bincount(unknown_levels[inner]) if inner.any() else np.zeros(0, np.int64)
    n_s, k = unknown_levels.size, np.count_nonzero(~inner)
    b = sizes.astype(float)
    block_flops = (
        np.sum(2.0 * b**3 / 3)
        + np.sum(2.0 * b[:-1] ** 2 * b[1:] + 2.0 * b[1:] ** 2 * b[:-1])
        + np.sum(4.0 * b**2 * k)
        + 2.0 * k**3 / 3
    )
    if sizes.size < 2 or block_flops > BLOCK_GAIN * 2.0 * n_s**3 / 3:
        return np.full(n_s, -1, np.int64), np.arange(n_s, dtype=np.int64), np.zeros(0, np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)])
    level = unknown_levels.copy()
    offset = np.empty(n_s, np.int64)
    offset[inner] = np.arange(inner.sum()) - starts[unknown_levels[inner]]
    offset[~inner] = np.arange(k)
    return level, offset, sizes


_PLANS: dict = {}


def _plan_of(A, y: np.ndarray) -> FrontalPlan:
    """:func:`plan_fronts` of A, cached by A's exact pattern and y."""
    return exact_cached(_PLANS, (A,), lambda: plan_fronts(A, y), extra=(y.size, zlib.crc32(y.data)))


def separator_storage(plan: FrontalPlan) -> tuple:
    """Zeroed storage of the separator of ``plan``, one flat array ``store`` (what the
    kernels add to, solvers._linalg_kernels ``_separator_slot``) and its ``shape``
    (n_levels, b, n_inner, k: b the largest block, k the dense part's size), with its
    views: the (n_levels, b, b) diagonal, lower and upper blocks and the border column
    (n_inner, k), row (k, n_inner) and corner (k, k)."""
    n_levels, n_inner = plan.sizes.size, int(plan.sizes.sum())
    b, k = int(plan.sizes.max(initial=0)), plan.separator.size - n_inner
    store = np.zeros(3 * n_levels * b * b + 2 * n_inner * k + k * k)
    blocks = store[: 3 * n_levels * b * b].reshape(3, n_levels, b, b)
    col, row, corner = np.split(store[blocks.size :], [n_inner * k, 2 * n_inner * k])
    border = (col.reshape(n_inner, k), row.reshape(k, n_inner), corner.reshape(k, k))
    return store, (n_levels, b, n_inner, k), tuple(blocks), border


class FrontalLU:
    """Solve A x = b through the fronts of :func:`plan_fronts`, with the unknowns
    ``eliminate`` (whose block of A is diagonal with a nonzero diagonal) condensed in
    them; ``solve(b, transposed=False)`` (refined once with A), ``unrefined_solve(b)``
    and ``slogdet()``."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        y = np.asarray(eliminate, dtype=np.int64)
        plan = self.plan = _plan_of(A, y)
        store, shape, blocks, border = separator_storage(plan)
        storage = (plan.level, plan.offset, store, *shape)
        add_separator_entries(A.indptr, A.indices, A.data, plan.separator, plan.position, *storage)
        eliminated = map_in_threads(functools.partial(_eliminate_front, A), plan.fronts)
        self.factors = []
        for front, (schur, factors) in zip(plan.fronts, eliminated):
            add_separator_block(schur, front.boundary, *storage)
            self.factors.append(factors)
        inner = BlockTridiagonalLU(*blocks, plan.sizes) if plan.sizes.size else None
        self.separator = BorderedLU(inner, *border)

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``, with one step of iterative refinement."""
        b = np.asarray(b, dtype=float)
        x = self._solve(b, transposed)
        return x + self._solve(b - (self.A.T if transposed else self.A) @ x, transposed)

    def unrefined_solve(self, b: np.ndarray) -> np.ndarray:
        """A^-1 b without the refinement step (solvers.linalg.chord_solver)."""
        return self._solve(np.asarray(b, dtype=float), False)

    def _solve(self, b: np.ndarray, transposed: bool) -> np.ndarray:
        plan = self.plan
        rhs = b[plan.separator].copy()
        forward = []
        for front, (lu, X, F_BI, B, C, d) in zip(plan.fronts, self.factors):
            m, b_y = front.n_interior, b[front.ys]
            f = b[front.rows] - (C.T @ b_y if transposed else B @ (b_y / d))
            shift = f[m:] - b[front.rows[m:]]
            if m:
                if transposed:
                    shift -= X.T @ f[:m]
                else:
                    u = lu.solve(f[:m])
                    shift -= F_BI @ u
                    f[:m] = u
            rhs[front.boundary] += shift
            forward.append(f)
        x = np.empty_like(b)
        x[plan.separator] = x_s = self.separator.solve(rhs, transposed)
        for front, (lu, X, F_BI, B, C, d), f in zip(plan.fronts, self.factors, forward):
            m = front.n_interior
            x_B = x_s[front.boundary]
            if m:
                x[front.rows[:m]] = (
                    lu.solve(f[:m] - F_BI.T @ x_B, True) if transposed else f[:m] - X @ x_B
                )
            x_F = x[front.rows]
            b_y = b[front.ys]
            x[front.ys] = (b_y - B.T @ x_F) / d if transposed else b_y / d - C @ x_F
        return x

    def slogdet(self):
        """(sign, log|det A|) = those of prod d prod det F_II det S_ss."""
        sign, logdet = self.separator.slogdet()
        for lu, _, _, _, _, d in self.factors:
            s, l = lu.slogdet() if lu is not None else (1.0, 0.0)
            sign *= s * float(np.prod(np.sign(d)))
            logdet += l + float(np.sum(np.log(np.abs(d))))
        return sign, logdet


def _eliminate_front(A, front: Front) -> tuple:
    """The elimination of one front's interior (in any thread, solvers.linalg.threads):
    its share of the separator, F_BB - F_BI F_II^-1 F_IB, and its factors (lu of F_II,
    X = F_II^-1 F_IB, F_BI, and the y-elimination's B, C, d)."""
    loc, yloc = np.full(A.shape[0], -1, np.int64), np.full(A.shape[0], -1, np.int64)
    F, B, C, d, bad = front_blocks(
        A.indptr, A.indices, A.data, front.rows, front.n_interior, front.ys, loc, yloc
    )
    if bad:
        raise BadInput(
            "eliminate must index unknowns whose block of A is diagonal with a nonzero diagonal"
        )
    m = front.n_interior
    F_BI = np.ascontiguousarray(F[m:, :m])
    if not m:  # a front without interior: all of it goes to the separator
        return F, (None, None, F_BI, B, C, d)
    lu = DenseLU(F[:m, :m])
    X = lu.solve(F[:m, m:])
    return F[m:, m:] - F_BI @ X, (lu, X, F_BI, B, C, d)


__all__ = ["BLOCK_GAIN", "Front", "FrontalLU", "FrontalPlan", "plan_fronts", "separator_storage"]
