"""Sparsity patterns and the caches keyed by them.

A continuation factorises matrices of a few fixed patterns over and over (the Jacobian,
its bordered system): what depends on the pattern only (an ordering, a frontal plan, the
bordered pattern itself) is built once and cached by the pattern, at most
:data:`ORDERING_CACHE` entries per cache, shared by the threads of a process.
"""

from __future__ import annotations

import threading
import zlib

import numpy as np
import scipy.sparse as sp

from solvers._linalg_kernels import bordered_data, bordered_pattern, without_zeros
from solvers.linalg import buffers

#: Entries kept per cache: a continuation alternates between a few patterns (the
#: Jacobian, the bordered system); an ordering costs as much as a factorisation.
ORDERING_CACHE = 8
#: The caches are shared by the threads of a process (analysis.frc_hb runs Hill's
#: method beside the continuation).
_CACHE_LOCK = threading.RLock()


def by_pattern(store: dict, A, build):
    """build(A), cached in ``store`` by A's sparsity pattern (shape, nnz and the
    compressed pointers), at most ORDERING_CACHE of them. For what only steers the work
    (an ordering, a grouping): a stale hit could cost speed, never accuracy."""
    return cached(store, (A.shape, A.nnz, hash(A.indptr.tobytes())), lambda: build(A))


def cached(store: dict, key, build):
    """build(), cached in ``store`` under ``key``, at most ORDERING_CACHE entries (the
    oldest goes first)."""
    with _CACHE_LOCK:
        if key not in store:
            if len(store) >= ORDERING_CACHE:
                store.pop(next(iter(store)))
            store[key] = build()
        return store[key]


def exact_cached(store: dict, key_matrices: tuple, build, extra=()):
    """build(), cached in ``store`` by the exact sparsity patterns of the sparse
    ``key_matrices`` (:func:`pattern_key`; and the hashable ``extra``), at most
    ORDERING_CACHE entries: unlike an ordering, a plan is only valid for its own
    pattern. The cache keeps the index arrays alive that are keyed by their memory."""
    key = tuple(pattern_key(m) for m in key_matrices) + tuple(extra)
    alive = tuple(
        (m.indices, m.indptr)
        for m in key_matrices
        if not (m.indices.flags.writeable or m.indptr.flags.writeable)
    )
    return cached(store, key, lambda: (alive, build()))[1]


def pattern_key(m) -> tuple:
    """A key of the exact pattern of a sparse matrix: the memory of its index arrays
    when both are read-only (views of the read-only arrays of :func:`bordered_matrix`,
    of a condensation split or of the harmonic-balance Jacobian's pattern: nothing can
    write them, and :func:`exact_cached` keeps them alive), else the CRC-32 of their
    contents (1-2 ms for the 2.6e6 entries of the FE Jacobian, 3 el. p = 4, H = 30)."""
    if not (m.indices.flags.writeable or m.indptr.flags.writeable):
        return (m.shape, m.indices.ctypes.data, m.indices.size, m.indptr.ctypes.data, m.indptr.size)
    return (
        m.shape,
        m.nnz,
        zlib.crc32(np.ascontiguousarray(m.indptr).data),
        zlib.crc32(np.ascontiguousarray(m.indices).data),
    )


_BORDERS: dict = {}


def bordered_matrix(A, column: np.ndarray, row: np.ndarray):
    """[[A, column], [row^T]] (row has n + 1 entries); for a sparse A a CSR matrix with
    the pattern of A plus the border whatever the values, on read-only index arrays
    cached by A's exact pattern, so that the orderings, groups and condensation plans
    cached here stay valid (and the plans are found by identity) along a continuation."""
    if not sp.issparse(A):
        n = A.shape[0]
        bordered = np.empty((n + 1, n + 1), dtype=np.result_type(A, column, row))
        bordered[:n, :n], bordered[:n, n], bordered[n] = A, column, row
        return bordered
    A = sp.csr_matrix(A)
    ptr, indices = exact_cached(
        _BORDERS, (A,), lambda: read_only(*bordered_pattern(A.indptr, A.indices))
    )
    data = bordered_data(
        A.indptr,
        A.data,
        np.asarray(column, dtype=float),
        np.asarray(row, dtype=float),
        buffers.empty(A.nnz + 2 * A.shape[0] + 1),
    )
    return sp.csr_matrix((data, indices, ptr), shape=(A.shape[0] + 1, A.shape[0] + 1))


def without_stored_zeros(A):
    """The CSR matrix A without its stored zeros, in arrays of solvers.linalg.buffers
    (one pass over A, no index array of its size)."""
    A = sp.csr_matrix(A)
    n = np.count_nonzero(A.data)
    data, indices = buffers.empty(n), buffers.empty(n, A.indices.dtype)
    indptr = without_zeros(A.indptr, A.indices, A.data, indices, data)
    return sp.csr_matrix((data, indices, indptr), shape=A.shape)


def read_only(*arrays) -> tuple:
    """The arrays, made read-only (index arrays that plans are cached for)."""
    for array in arrays:
        array.flags.writeable = False
    return arrays


__all__ = [
    "ORDERING_CACHE",
    "bordered_matrix",
    "by_pattern",
    "cached",
    "exact_cached",
    "pattern_key",
    "read_only",
    "without_stored_zeros",
]
