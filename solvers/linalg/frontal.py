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
block-tridiagonal along a beam (its element ends) plus the border, factorised banded
(solvers.linalg.banded). Exact: det A = det D prod det F_II det S_ss. A front costs a
fixed number of dense products (at order 4 and H = 30: 606 unknowns, the y-elimination a
GEMM of 606 x 364 x 606), so the factorisation grows like the number of elements, where
a dense Schur complement of all nodes grew like its cube (benchmarks/bench_hb_scaling.py).
One step of iterative refinement with A restores the digits the elimination of the stiff
axial and shear resultants (EA / Le ~ 1e10 against bending ~ 1) costs.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from physics.errors import BadInput
from solvers._linalg_kernels import add_separator_block, add_separator_entries, front_blocks
from solvers.linalg.banded import BorderedBandLU
from solvers.linalg.lu import DenseLU
from solvers.linalg.patterns import exact_cached

#: The separator is factorised banded when that costs less than this share of the flops
#: of its dense LU (at 4 elements of order 4, H = 30, the dense LU of its 485 unknowns).
BAND_GAIN = 0.5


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
    order, the last ``n_border`` the dense rows of the border) and the separator's band
    (kl, ku) when it is factorised banded (n_band > 0), else dense (n_band = 0)."""

    fronts: tuple
    separator: np.ndarray
    position: np.ndarray
    n_band: int
    kl: int
    ku: int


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
    separator_groups = _separator_order(C, np.flatnonzero(~taken))
    groups_rows = [members[ptr[g] : ptr[g + 1]] for g in r_groups]
    separator = np.concatenate(
        [groups_rows[g] for g in separator_groups[0]] + [np.zeros(0, np.int64)]
    ).astype(np.int64)
    position = np.full(n, -1, np.int64)
    position[separator] = np.arange(separator.size)
    n_band, kl = _band(C, separator_groups, sizes)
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
    return FrontalPlan(tuple(fronts), separator, position, n_band, kl, kl)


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
    """The separator's groups in a banded order (reverse Cuthill-McKee of their graph)
    followed by the border: groups adjacent to more than half of the others."""
    S = C[groups][:, groups]
    degree = np.diff(S.indptr) - 1
    border = degree > max(2, (groups.size - 1) // 2)
    inner = np.flatnonzero(~border)
    order = (
        inner[csgraph.reverse_cuthill_mckee(S[inner][:, inner], symmetric_mode=True)]
        if inner.size
        else inner
    )
    return groups[np.concatenate([order, np.flatnonzero(border)])], groups[inner].size


def _band(C, separator_groups, sizes) -> tuple:
    """(n_band, kl = ku) of the separator's banded part, or (0, 0) when its dense LU costs
    less than 1 / BAND_GAIN times the banded one."""
    groups, n_inner = separator_groups
    length = sizes[groups]
    start = np.concatenate([[0], np.cumsum(length)])
    n_s, n_band = int(start[-1]), int(start[n_inner])
    place = {int(g): p for p, g in enumerate(groups[:n_inner])}
    width = 0
    for p, g in enumerate(groups[:n_inner]):
        for h in C.indices[C.indptr[g] : C.indptr[g + 1]]:
            q = place.get(int(h))
            if q is not None and q >= p:
                width = max(width, int(start[q + 1] - 1 - start[p]))
    k = n_s - n_band
    band_flops = 2.0 * n_band * width * 2 * width + 8.0 * n_band * width * k + 2.0 * k**3 / 3
    if n_band == 0 or band_flops > BAND_GAIN * 2.0 * n_s**3 / 3:
        return 0, 0
    return n_band, width


_PLANS: dict = {}


def _plan_of(A, y: np.ndarray) -> FrontalPlan:
    """:func:`plan_fronts` of A, cached by A's exact pattern and y."""
    return exact_cached(_PLANS, (A,), lambda: plan_fronts(A, y), extra=(y.size, zlib.crc32(y.data)))


class FrontalLU:
    """Solve A x = b through the fronts of :func:`plan_fronts`, with the unknowns
    ``eliminate`` (whose block of A is diagonal with a nonzero diagonal) condensed in
    them; ``solve(b, transposed=False)`` (refined once with A), ``unrefined_solve(b)``
    and ``slogdet()``."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        y = np.asarray(eliminate, dtype=np.int64)
        plan = self.plan = _plan_of(A, y)
        n_s, n_band, kl = plan.separator.size, plan.n_band, plan.kl
        band = np.zeros((3 * kl + 1, n_band))
        border_col, border_row = np.zeros((n_band, n_s - n_band)), np.zeros((n_s - n_band, n_band))
        corner = np.zeros((n_s - n_band,) * 2)
        storage = (n_band, kl, kl, band, border_col, border_row, corner)
        add_separator_entries(A.indptr, A.indices, A.data, plan.separator, plan.position, *storage)
        loc, yloc = np.full(A.shape[0], -1, np.int64), np.full(A.shape[0], -1, np.int64)
        self.factors = []
        for front in plan.fronts:
            F, B, C, d, bad = front_blocks(
                A.indptr, A.indices, A.data, front.rows, front.n_interior, front.ys, loc, yloc
            )
            if bad:
                raise BadInput(
                    "eliminate must index unknowns whose block of A is diagonal "
                    "with a nonzero diagonal"
                )
            m = front.n_interior
            lu = DenseLU(F[:m, :m]) if m else None
            X = lu.solve(F[:m, m:]) if m else None
            F_BI = np.ascontiguousarray(F[m:, :m])
            add_separator_block(F[m:, m:] - F_BI @ X if m else F, front.boundary, *storage)
            self.factors.append((lu, X, F_BI, B, C, d))
        self.separator = BorderedBandLU(band, kl, kl, border_col, border_row, corner)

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


__all__ = ["BAND_GAIN", "Front", "FrontalLU", "FrontalPlan", "plan_fronts"]
