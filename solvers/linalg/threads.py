"""The threads that eliminate the fronts of a factorisation side by side.

The dense LU and products of a front (solvers.linalg.frontal) run in LAPACK, BLAS and a
numba kernel without the GIL, so the fronts of one factorisation are eliminated by a
pool of threads, one per core the process may use. The pool is shared by every
factorisation of the process (the corrector's and Hill's, from their two threads): a
core that one of them leaves idle works on the other's fronts. ``BEAMCHECK_THREADS``
sets the number of threads (1: every front in the calling thread), for processes that
share their cores (parallel tests, the report's workers, a cluster's).

Every result is that of the serial loop: each front is eliminated alone, and the caller
adds up what they give in the fronts' order. A forked child (a process pool's worker)
starts a pool of its own.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

from physics.errors import BadInput

_pool: tuple[int, ThreadPoolExecutor] | None = None  # its size and itself
_lock = threading.Lock()


def thread_count() -> int:
    """``BEAMCHECK_THREADS`` (an integer >= 1) when set, else the cores the process may
    use."""
    value = os.environ.get("BEAMCHECK_THREADS", "").strip()
    if not value:
        cores = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
        return len(cores) if cores else os.cpu_count() or 1
    if not value.isdigit() or int(value) < 1:
        raise BadInput(f"BEAMCHECK_THREADS must be an integer >= 1, got {value!r}")
    return int(value)


def map_in_threads(function, items) -> list:
    """[function(item) for item in items], the items shared out among the pool's
    threads (in the calling thread for one thread or one item); the first exception
    raised is raised here."""
    items = list(items)
    pool = _shared_pool()
    if pool is None or len(items) < 2:
        return [function(item) for item in items]
    return list(pool.map(function, items))


def _forget_pool() -> None:
    """In a forked child: the parent's threads do not exist there, so its pool would
    queue work that no thread runs; the child makes its own when it needs one."""
    global _pool, _lock
    _pool, _lock = None, threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)


def _shared_pool() -> ThreadPoolExecutor | None:
    """The pool of thread_count() threads (a new one when that number changed), None
    for one thread."""
    global _pool
    n = thread_count()
    with _lock:
        if n == 1:
            return None
        if _pool is None or _pool[0] != n:
            if _pool is not None:
                _pool[1].shutdown(wait=False)
            _pool = (n, ThreadPoolExecutor(n, thread_name_prefix="beamcheck-fronts"))
        return _pool[1]


__all__ = ["map_in_threads", "thread_count"]
