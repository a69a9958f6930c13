"""One place that branches on dense (modal) versus sparse (finite-element) matrices."""
from __future__ import annotations

import threading
import zlib
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from solvers._linalg_kernels import (bordered_data, bordered_pattern, dense_schur, split_counts,
                                     split_sources)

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
#: Orderings kept: a continuation alternates between a few patterns (the Jacobian, the
#: bordered system); an ordering costs as much as a factorisation.
ORDERING_CACHE = 8


def _by_pattern(store: dict, A, build):
    """build(A), cached in ``store`` by A's sparsity pattern (shape, nnz and the
    compressed pointers), at most ORDERING_CACHE of them. For what only steers the work
    (an ordering, a grouping): a stale hit could cost speed, never accuracy."""
    return _cached(store, (A.shape, A.nnz, hash(A.indptr.tobytes())), lambda: build(A))


#: The caches are shared by the threads of a process (analysis.frc_hb runs Hill's
#: method beside the continuation).
_CACHE_LOCK = threading.RLock()


def _cached(store: dict, key, build):
    """build(), cached in ``store`` under ``key``, at most ORDERING_CACHE entries (the
    oldest goes first)."""
    with _CACHE_LOCK:
        if key not in store:
            if len(store) >= ORDERING_CACHE:
                store.pop(next(iter(store)))
            store[key] = build()
        return store[key]


def _cached_ordering(A) -> np.ndarray:
    """:func:`_band_ordering` of a CSC matrix A by its pattern (any symmetric permutation
    is a valid ordering)."""
    return _by_pattern(_ORDERINGS, A, _band_ordering)


class _BandLU:
    """Sparse LU (SuperLU) of P A P^T in the banded order P of :func:`_band_ordering`."""

    def __init__(self, A):
        A = sp.csc_matrix(A)
        self.perm = _cached_ordering(A)
        self.lu = spla.splu(A[self.perm][:, self.perm].tocsc(), permc_spec="NATURAL")

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        x = np.empty_like(np.asarray(b, dtype=float))
        x[self.perm] = self.lu.solve(np.asarray(b, dtype=float)[self.perm],
                                     trans="T" if transposed else "N")
        return x

    def slogdet(self):
        """(sign, log|det A|): the symmetric permutation leaves the determinant as it is."""
        diag = self.lu.U.diagonal()
        sign = (np.prod(np.sign(diag)) * _permutation_sign(self.lu.perm_r)
                * _permutation_sign(self.lu.perm_c))
        return float(sign), float(np.sum(np.log(np.abs(diag))))


class _DenseLU:
    """LAPACK LU without the rcond check: the FE tangents are ill-conditioned by nature
    (EA ~ 1e7 beside rotary inertia ~ 1e-12); Newton recomputes the residual, so the
    warning scipy.linalg.solve would print at every step says nothing useful."""

    def __init__(self, A):
        self.lu, self.piv = scipy.linalg.lu_factor(to_dense(A), check_finite=False)

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        return scipy.linalg.lu_solve((self.lu, self.piv), b, trans=int(transposed),
                                     check_finite=False)

    def slogdet(self):
        diag = np.diag(self.lu)
        swaps = np.count_nonzero(self.piv != np.arange(self.piv.size))
        sign = np.prod(np.sign(diag)) * (-1.0) ** swaps
        return float(sign), float(np.sum(np.log(np.abs(diag))))


#: Schur complements of at most this many unknowns are formed densely, one group of
#: eliminated unknowns at a time (a 2000 x 2000 array is 32 MB) ...
DENSE_SCHUR_MAX = 4000
#: ... and kept dense when at least this share of their entries is nonzero: the
#: 4-element, order-4 FE beam (H = 30) fills 45 % and its dense LU takes 36 ms against
#: 115 ms for the banded sparse LU of the uncondensed matrix; 16 linear elements fill 12 %.
DENSE_FILL = 0.2


def schur_complement(A_rr, A_ry, d: np.ndarray, A_yr):
    """A_rr - A_ry diag(d)^-1 A_yr: the matrix left after eliminating unknowns y whose
    own block is the diagonal diag(d); sparse in, a dense ndarray or CSR out (DENSE_FILL).

    Up to DENSE_SCHUR_MAX unknowns the product is summed group by group in a numba kernel
    (solvers._linalg_kernels.dense_schur): the eliminated unknowns whose rows of A_yr
    share one pattern (the resultants of one finite element) couple the same unknowns,
    so each group adds one dense block product (BLAS)."""
    if A_rr.shape[0] > DENSE_SCHUR_MAX:
        return (A_rr - A_ry @ sp.diags(1.0 / d) @ A_yr).tocsr()
    A_rr, A_ry, A_yr = sp.csr_matrix(A_rr), sp.csc_matrix(A_ry), sp.csr_matrix(A_yr)
    group_ptr, group_ys = _cached_groups(A_yr)
    S = dense_schur(A_rr.indptr, A_rr.indices, A_rr.data, A_ry.indptr, A_ry.indices,
                    A_ry.data, A_yr.indptr, A_yr.indices, A_yr.data, 1.0 / d,
                    group_ptr, group_ys, A_rr.shape[0])
    if np.count_nonzero(S) < DENSE_FILL * S.size:
        return sp.csr_matrix(S)
    plan = _exact_cached(_SUBSTRUCTURES, (A_rr, A_ry, A_yr), lambda: _substructures(
        _schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys)))
    return with_substructures(S, plan)


_GROUPS: dict = {}


def _cached_groups(A) -> tuple:
    """:func:`_pattern_groups` of a CSR matrix by its pattern (any grouping gives the
    exact Schur complement)."""
    return _by_pattern(_GROUPS, A, _pattern_groups)


def _pattern_groups(A) -> tuple:
    """Rows of a CSR matrix grouped by identical column patterns, as (pointer, rows)
    arrays."""
    groups: dict = {}
    for i in range(A.shape[0]):
        groups.setdefault(A.indices[A.indptr[i]:A.indptr[i + 1]].tobytes(), []).append(i)
    rows = list(groups.values())
    return (np.cumsum([0] + [len(g) for g in rows]).astype(np.int64),
            np.concatenate(rows).astype(np.int64))


class _CondensedLU:
    """Solve A x = b by eliminating the unknowns y whose block A_yy is diagonal
    (static condensation: the resultants of the mixed finite-element form). With
    D = A_yy and r the other unknowns,

        S x_r = b_r - A_ry D^-1 b_y,   x_y = D^-1 (b_y - A_yr x_r),   det A = det D det S,

    exact, and S has the pattern of A_rr when every y couples only to unknowns that
    already couple with each other (the DOFs of one element): 40 % fewer unknowns for the
    mixed FE harmonic balance. S hides the stiff axial and shear terms (EA / Le ~ 1e10
    against bending ~ 1) that the saddle-point form keeps apart, which costs digits; one
    step of iterative refinement with A restores them (the Newton iteration counts of
    the uncondensed solve, 167 against 164 on the 16-element branch, where unrefined
    solves took 221). The blocks are gathered from A's data by a :class:`_Split` of its
    pattern, cached for the bordered matrices of :func:`bordered_matrix`."""

    def __init__(self, A, eliminate):
        A = self.A = sp.csr_matrix(A)
        split = _split_of(A, np.asarray(eliminate, dtype=np.int64))
        self.r, self.y = split.r, split.y
        data = A.data
        self.d = data[split.d_src]
        if np.any(split.d_src < 0) or np.any(self.d == 0.0) or np.any(data[split.off_src]):
            raise ValueError("eliminate must index unknowns whose block of A is diagonal "
                             "with a nonzero diagonal")
        n_r, n_y = self.r.size, self.y.size
        A_rr = sp.csr_matrix((data[split.rr_src], split.rr_i, split.rr_ptr), shape=(n_r, n_r))
        self.A_ry = sp.csc_matrix((data[split.ry_src], split.ry_rows, split.ry_ptr),
                                  shape=(n_r, n_y))
        self.A_yr = sp.csr_matrix((data[split.yr_src], split.yr_i, split.yr_ptr),
                                  shape=(n_y, n_r))
        self.inner = factorization(schur_complement(A_rr, self.A_ry, self.d, self.A_yr))

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed`` (A^T condenses the same way, with the
        transposed Schur complement)."""
        b = np.asarray(b, dtype=float)
        x = self._solve(b, transposed)
        return x + self._solve(b - (self.A.T if transposed else self.A) @ x, transposed)

    def unrefined_solve(self, b: np.ndarray) -> np.ndarray:
        """A^-1 b without the refinement step: 1e-8 relative instead of 3e-14 on the
        bordered FE Jacobian (3 elements of order 4, H = 30), in 1.8 ms instead of 6.2
        (:func:`chord_solver`)."""
        return self._solve(np.asarray(b, dtype=float), False)

    def _solve(self, b: np.ndarray, transposed: bool) -> np.ndarray:
        into, out_of = (self.A_yr.T, self.A_ry.T) if transposed else (self.A_ry, self.A_yr)
        b_y = b[self.y] / self.d
        x = np.empty_like(b)
        x[self.r] = self.inner.solve(b[self.r] - into @ b_y, transposed)
        x[self.y] = b_y - (out_of @ x[self.r]) / self.d
        return x

    def slogdet(self):
        sign, logdet = self.inner.slogdet()
        return (sign * float(np.prod(np.sign(self.d))),
                logdet + float(np.sum(np.log(np.abs(self.d)))))


@dataclass(frozen=True)
class _Split:
    """The blocks rr (CSR), ry (CSC) and yr (CSR) of a CSR pattern for the eliminated
    unknowns y: their (read-only, int32) index arrays and the positions of their entries
    in the matrix's data (solvers._linalg_kernels.split_sources), the positions of the
    diagonal of yy and of its off-diagonal entries."""
    r: np.ndarray
    y: np.ndarray
    rr_ptr: np.ndarray
    rr_i: np.ndarray
    rr_src: np.ndarray
    ry_ptr: np.ndarray
    ry_rows: np.ndarray
    ry_src: np.ndarray
    yr_ptr: np.ndarray
    yr_i: np.ndarray
    yr_src: np.ndarray
    d_src: np.ndarray
    off_src: np.ndarray


def _split(A, y: np.ndarray) -> _Split:
    """The :class:`_Split` of the pattern of the CSR matrix A for the unknowns y."""
    n = A.shape[0]
    pos_r, pos_y = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    pos_y[y] = np.arange(y.size)
    r = np.flatnonzero(pos_y < 0)
    pos_r[r] = np.arange(r.size)
    rr_ptr, ry_ptr, yr_ptr = split_counts(A.indptr, A.indices, pos_r, pos_y)
    rr_i, rr_src, ry_i, ry_src, yr_i, yr_src, d_src, off_src = split_sources(
        A.indptr, A.indices, pos_r, pos_y, rr_ptr, ry_ptr, yr_ptr)
    # ry by columns: the order of its entries in CSC (exact in floats below 2^53)
    by_column = sp.csr_matrix((np.arange(ry_src.size, dtype=float), ry_i, ry_ptr),
                              shape=(r.size, y.size)).tocsc()
    rr_ptr, rr_i, ry_ptr, ry_rows, yr_ptr, yr_i = read_only(*(
        index.astype(np.int32) for index in (rr_ptr, rr_i, by_column.indptr,
                                             by_column.indices, yr_ptr, yr_i)))
    return _Split(r, y, rr_ptr, rr_i, rr_src, ry_ptr, ry_rows,
                  ry_src[by_column.data.astype(np.int64)], yr_ptr, yr_i, yr_src, d_src,
                  off_src)


_SPLITS: dict = {}


def _split_of(A, y: np.ndarray) -> _Split:
    """:func:`_split` of A, cached by A's exact pattern and y."""
    return _exact_cached(_SPLITS, (A,), lambda: _split(A, y), extra=(y.size, zlib.crc32(y)))


#: A dense Schur complement is factorised by substructures (:class:`_SubstructuredLU`)
#: when that costs less than this share of the flops of its dense LU.
SUBSTRUCTURE_GAIN = 0.5


@dataclass(frozen=True)
class _Substructures:
    """Independent groups of unknowns (``interiors``) whose closed neighbourhood in the
    matrix graph is a clique, each with the positions of its neighbours within the
    remaining unknowns (``boundaries``, ``separator``)."""
    interiors: tuple
    boundaries: tuple
    separator: np.ndarray


def _substructures(pattern) -> _Substructures | None:
    """The substructures of a matrix from its sparsity pattern, or None when eliminating
    them would not save SUBSTRUCTURE_GAIN of the dense LU's flops.

    Unknowns with the same closed neighbourhood are grouped (all harmonics of the nodes
    inside one finite element, the element's own resultants already condensed out). A
    group whose neighbourhood is a clique is simplicial: eliminating it creates no fill,
    and its Schur update touches only its neighbours. Groups are taken largest first,
    none adjacent to one already taken, so their eliminations are independent; the
    element ends (and the border of a bordered system) form the separator."""
    pattern = _stored(pattern)
    pattern = sp.csr_matrix((pattern + pattern.T + sp.identity(pattern.shape[0])) != 0)
    pattern.sort_indices()
    ptr, rows = _pattern_groups(pattern)
    n_groups, n = ptr.size - 1, pattern.shape[0]
    group_of = np.empty(n, np.int64)
    for g in range(n_groups):
        group_of[rows[ptr[g]:ptr[g + 1]]] = g
    adjacent = np.zeros((n_groups, n_groups), dtype=bool)
    for g in range(n_groups):
        first = rows[ptr[g]]                    # a group's rows share one pattern
        adjacent[g, group_of[pattern.indices[pattern.indptr[first]:
                                             pattern.indptr[first + 1]]]] = True
    taken, blocked = [], np.zeros(n_groups, dtype=bool)
    for g in np.argsort(-np.diff(ptr), kind="stable"):
        near = np.flatnonzero(adjacent[g])
        if not blocked[g] and adjacent[np.ix_(near, near)].all():
            taken.append(g)
            blocked[near] = True
    interior = np.zeros(n, dtype=bool)
    for g in taken:
        interior[rows[ptr[g]:ptr[g + 1]]] = True
    separator = np.flatnonzero(~interior)
    position = np.full(n, -1, np.int64)
    position[separator] = np.arange(separator.size)
    is_taken = np.zeros(n_groups, dtype=bool)
    is_taken[taken] = True
    interiors, boundaries = [], []
    for g in taken:
        interiors.append(np.sort(rows[ptr[g]:ptr[g + 1]]))
        near = np.flatnonzero(adjacent[g] & ~is_taken)
        boundaries.append(np.sort(position[np.concatenate(
            [rows[ptr[h]:ptr[h + 1]] for h in near] or [np.zeros(0, np.int64)])]))
    flops = sum(i.size**3 / 1.5 + 2 * i.size * b.size * (i.size + b.size)
                for i, b in zip(interiors, boundaries)) + separator.size**3 / 1.5
    if not taken or flops > SUBSTRUCTURE_GAIN * n**3 / 1.5:
        return None
    return _Substructures(tuple(interiors), tuple(boundaries), separator)


class SubstructuredArray(np.ndarray):
    """A dense matrix that carries the :class:`_Substructures` of its sparsity pattern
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


def _schur_pattern(A_rr, A_ry, A_yr, group_ptr, group_ys):
    """Sparsity pattern of A_rr - A_ry D^-1 A_yr (of :func:`schur_complement`: A_rr and
    A_yr CSR, A_ry CSC, with A_yr's row groups) from the stored entries, whatever their
    values: a plan is cached by pattern, and an entry that is zero at one state (the
    lateral-axial coupling on the straight solution) is not at the next. Summed by the
    Schur kernel on ones with D = -I, whose terms are all positive and cannot cancel:
    20-30 ms where scipy's sparse product of the patterns took 0.64 s (3 el. p = 4,
    H = 30)."""
    ones = [np.ones(M.nnz) for M in (A_rr, A_ry, A_yr)]
    S = dense_schur(A_rr.indptr, A_rr.indices, ones[0], A_ry.indptr, A_ry.indices, ones[1],
                    A_yr.indptr, A_yr.indices, ones[2], -np.ones(A_yr.shape[0]), group_ptr,
                    group_ys, A_rr.shape[0])
    return sp.csr_matrix(S != 0.0)


def _stored(A):
    """The pattern of the stored entries of a sparse matrix, as ones."""
    A = sp.csr_matrix(A)
    return sp.csr_matrix((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape)


_SUBSTRUCTURES: dict = {}


def _exact_cached(store: dict, key_matrices: tuple, build, extra=()):
    """build(), cached in ``store`` by the exact sparsity patterns of the sparse
    ``key_matrices`` (:func:`_pattern_key`; and the hashable ``extra``), at most
    ORDERING_CACHE entries: unlike an ordering, a plan is only valid for its own
    pattern. The cache keeps the index arrays alive that are keyed by their memory."""
    key = tuple(_pattern_key(m) for m in key_matrices) + tuple(extra)
    alive = tuple((m.indices, m.indptr) for m in key_matrices
                  if not (m.indices.flags.writeable or m.indptr.flags.writeable))
    return _cached(store, key, lambda: (alive, build()))[1]


def _pattern_key(m) -> tuple:
    """A key of the exact pattern of a sparse matrix: the memory of its index arrays
    when both are read-only (views of the read-only arrays of :func:`bordered_matrix`,
    of a :class:`_Split` or of the harmonic-balance Jacobian's pattern: nothing can
    write them, and :func:`_exact_cached` keeps them alive), else the CRC-32 of their
    contents (1-2 ms for the 2.6e6 entries of the FE Jacobian, 3 el. p = 4, H = 30)."""
    if not (m.indices.flags.writeable or m.indptr.flags.writeable):
        return (m.shape, m.indices.ctypes.data, m.indices.size, m.indptr.ctypes.data,
                m.indptr.size)
    return (m.shape, m.nnz, zlib.crc32(np.ascontiguousarray(m.indptr)),
            zlib.crc32(np.ascontiguousarray(m.indices)))


class _SubstructuredLU:
    """LU of a dense matrix A by :class:`_Substructures`: with I a substructure, B its
    neighbours in the separator s,

        X_I = A_II^-1 A_IB,   S = A_ss - sum_I A_BI X_I,   det A = det S prod det A_II,

    exact (the substructures couple only through their neighbours). The 4-element, order-4
    FE harmonic balance (H = 30) factorises its 2432 condensed unknowns and the border as
    four blocks of 363-484 and a separator of 364 (the three inner element ends and the
    border)."""

    def __init__(self, A: np.ndarray, plan: _Substructures):
        self.plan, A = plan, np.asarray(A).view(np.ndarray)
        s = plan.separator
        S = A[np.ix_(s, s)]
        self.blocks = []
        for I, B in zip(plan.interiors, plan.boundaries):
            lu = _DenseLU(A[np.ix_(I, I)])
            X = lu.solve(A[np.ix_(I, s[B])])
            A_BI = A[np.ix_(s[B], I)]
            S[np.ix_(B, B)] -= A_BI @ X
            self.blocks.append((lu, X, A_BI))
        self.separator = _DenseLU(S)

    def solve(self, b: np.ndarray, transposed: bool = False) -> np.ndarray:
        """A^-1 b, or A^-T b when ``transposed``."""
        b = np.asarray(b, dtype=float)
        x = np.empty_like(b)
        s = self.plan.separator
        b_s = b[s].copy()
        inner = []
        for I, B, (lu, X, A_BI) in zip(self.plan.interiors, self.plan.boundaries, self.blocks):
            if transposed:
                b_s[B] -= X.T @ b[I]
            else:
                y = lu.solve(b[I])
                b_s[B] -= A_BI @ y
                inner.append(y)
        x[s] = x_s = self.separator.solve(b_s, transposed)
        for k, (I, B, (lu, X, A_BI)) in enumerate(zip(self.plan.interiors, self.plan.boundaries,
                                                       self.blocks)):
            x[I] = (lu.solve(b[I] - A_BI.T @ x_s[B], transposed=True)
                    if transposed else inner[k] - X @ x_s[B])
        return x

    def slogdet(self):
        sign, logdet = self.separator.slogdet()
        for lu, _, _ in self.blocks:
            block_sign, block_logdet = lu.slogdet()
            sign, logdet = sign * block_sign, logdet + block_logdet
        return sign, logdet


def factorization(A, eliminate=None):
    """The factorisation of A that suits it (an object with ``solve(b)`` and
    ``slogdet()``): condensed when ``eliminate`` names unknowns
    with a diagonal block, banded sparse LU above DENSE_SOLVE_MAX, by substructures for a
    :class:`SubstructuredArray` that has them, else dense LU."""
    if eliminate is not None and len(eliminate) and sp.issparse(A):
        return _CondensedLU(A, eliminate)
    if sp.issparse(A) and A.shape[0] > DENSE_SOLVE_MAX:
        return _BandLU(A)
    if getattr(A, "substructures", None) is not None:
        return _SubstructuredLU(A, A.substructures)
    return _DenseLU(A)


def chord_solver(factorization_):
    """The solve of a factorisation for updates that only need to contract (chord
    updates): the condensed LU's without its refinement step, whose relative error (1e-8
    on the FE branch) only perturbs a contraction rate of 0.01 to 0.1, while the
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


_BORDERS: dict = {}


def bordered_matrix(A, column: np.ndarray, row: np.ndarray):
    """[[A, column], [row^T]] (row has n + 1 entries); for a sparse A a CSR matrix with
    the pattern of A plus the border whatever the values, on read-only index arrays
    cached by A's exact pattern, so that the orderings, groups and condensation plans
    cached here stay valid (and the plans are found by identity) along a continuation."""
    if not sp.issparse(A):
        return np.block([[A, column[:, None]], [row[None, :-1], row[-1]]])
    A = sp.csr_matrix(A)
    ptr, indices = _exact_cached(_BORDERS, (A,), lambda: read_only(
        *bordered_pattern(A.indptr, A.indices)))
    data = bordered_data(A.indptr, A.data, np.asarray(column, dtype=float),
                         np.asarray(row, dtype=float))
    return sp.csr_matrix((data, indices, ptr), shape=(A.shape[0] + 1, A.shape[0] + 1))


def read_only(*arrays) -> tuple:
    """The arrays, made read-only (index arrays that plans are cached for)."""
    for array in arrays:
        array.flags.writeable = False
    return arrays


def to_dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)
