"""Large work arrays, reused once nothing refers to them any more.

glibc maps every allocation above its largest mmap threshold (32 MiB) afresh and unmaps
it when freed, so each new array that large faults in all its pages again on first
touch. A Newton step of the FE harmonic balance at 16 elements of order 4 (H = 30)
makes two of them (the Jacobian's data, 117 MB, and its bordered copy), and Hill's
method several more, so page faults take a large share of such a branch's CPU time,
where the arrays of 4 elements stay below the threshold and malloc recycles them.
:func:`empty` hands out an array of a kept set instead when one of the requested size
and type is free: held by this module alone (CPython's reference count says so; a view,
a sparse matrix on it or any name keeps it taken). The analyses that use them (decorated
:func:`released`) let the free ones go when they return, so that a long-lived process
does not hold them after the work.
"""

from __future__ import annotations

import functools
import sys
import threading

import numpy as np

#: Arrays below this size come from numpy directly (malloc recycles them).
POOLED_BYTES = 32 * 2**20
#: The kept arrays, free or taken, hold at most this many bytes when free ones can be
#: let go (the least recently handed out first): the 16-element branch above cycles
#: through about 1.7 GB of them (the Jacobian and its bordered copy; Hill's matrices of
#: both blocks, their shifted sums, their copies without stored zeros).
KEPT_BYTES = 2 * 2**30

_kept: list = []
_lock = threading.Lock()


def empty(n: int, dtype=float) -> np.ndarray:
    """An uninitialised (n,) array of ``dtype``: a free kept one for a large size."""
    dtype = np.dtype(dtype)
    if n * dtype.itemsize < POOLED_BYTES:
        return np.empty(n, dtype)
    with _lock:
        for i in range(len(_kept)):
            if _kept[i].size == n and _kept[i].dtype == dtype and _is_free(i):
                array = _kept.pop(i)
                _kept.append(array)
                return array
        array = np.empty(n, dtype)
        _kept.append(array)
        _let_go(KEPT_BYTES)
        return array


def release() -> None:
    """Let go of every free kept array (the taken ones stay)."""
    with _lock:
        _let_go(0)


def released(function):
    """``function``, calling :func:`release` whenever it returns or raises."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        finally:
            release()

    return wrapper


def _let_go(limit: int) -> None:
    """Drop free kept arrays, least recently handed out first, until the kept ones hold
    at most ``limit`` bytes or none is free (one just handed out is not)."""
    total = sum(a.nbytes for a in _kept)
    i = 0
    while total > limit and i < len(_kept):
        if _is_free(i):
            total -= _kept[i].nbytes
            del _kept[i]
        else:
            i += 1


def _is_free(i: int) -> bool:
    """Whether kept array i is referred to by the list alone (the list's reference and
    getrefcount's argument)."""
    return sys.getrefcount(_kept[i]) == 2


__all__ = ["KEPT_BYTES", "POOLED_BYTES", "empty", "release", "released"]
