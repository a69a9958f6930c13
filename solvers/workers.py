"""The second worker beside a continuation: a process forked from this one where that is
safe, else a thread.

analysis.frc_hb hands Hill's method, the maxima of the observables and the relocation of
the tongue edges to a second worker while it continues a branch. Those tasks run Python
between their compiled kernels (ARPACK's reverse-communication loop, the refinement of
the maxima, a corrector): in a thread of this process they hold the GIL for much of their
time, so the continuation waits for it, and each waits for the other. A forked child has
an interpreter of its own, so the two run on two cores without a shared lock, and it
starts at once: every module imported and every kernel compiled, in the parent's memory
copied on write.

The objects the tasks work on (the harmonic-balance problems) are named when the worker
is made and reach the child with the fork, at the first task (so that the child also has
every kernel the caller has loaded by then). A task takes them as its first argument; its
other arguments and its result travel pickled (unknown vectors, records, branches). A
task must be a module-level function, a function of its arguments alone: the same task
gives the same result in a thread or in a child.

The worker is a thread of this process where the platform does not fork (fork is the
default start method on Linux alone), or when this process runs another thread: a fork
copies only the calling thread, so a lock another thread held would stay held in the
child. ``BEAMCHECK_SIDE`` = ``thread`` keeps the worker a thread (``process``, the
default, still falls back where the fork would not be safe).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import signal
import sys
import threading
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor

from physics.errors import BadInput

SIDE_KINDS = ("process", "thread")

_objects: dict = {}  # token -> the named objects of a worker (a forked child inherits them)
_tokens = itertools.count()


class SideWorker:
    """One worker that runs ``task(objects, *args)`` calls in order beside the caller.

    Parameters
    ----------
    objects : the named objects every task receives first (shared with a thread, copied
        into a forked child at the first task).
    kind : "process" or "thread" (default ``BEAMCHECK_SIDE``, else "process"); "process"
        is a thread where the fork is not safe (module docstring).
    """

    def __init__(self, objects: dict, kind: str | None = None):
        self._kind = _checked_kind(kind)
        self._token = next(_tokens)
        _objects[self._token] = objects
        self._pool: ProcessPoolExecutor | ThreadPoolExecutor | None = None
        self.kind: str | None = None  # "process" or "thread" once the first task came

    def submit(self, task, *args) -> Future:
        """A Future of ``task(objects, *args)``; the first task starts the worker."""
        if self._pool is None:
            self._pool = self._started()
        return self._pool.submit(_call, self._token, task, args)

    def _started(self) -> ProcessPoolExecutor | ThreadPoolExecutor:
        if self._kind != "thread" and fork_is_safe():
            self.kind = "process"
            context = multiprocessing.get_context("fork")
            return ProcessPoolExecutor(1, mp_context=context, initializer=_ignore_interrupt)
        self.kind = "thread"
        return ThreadPoolExecutor(1, thread_name_prefix="beamcheck-side")

    def shutdown(self) -> None:
        """Wait for the running task, drop those not started and release the worker."""
        try:
            if self._pool is not None:
                self._pool.shutdown(wait=True, cancel_futures=True)
        finally:
            _objects.pop(self._token, None)


def _checked_kind(kind: str | None) -> str:
    kind = kind or os.environ.get("BEAMCHECK_SIDE", "").strip() or "process"
    if kind not in SIDE_KINDS:
        raise BadInput(f"kind (BEAMCHECK_SIDE) must be one of {SIDE_KINDS}, got {kind!r}")
    return kind


def fork_is_safe() -> bool:
    """Whether a worker may be a forked child: Linux, and no other thread running."""
    return (
        sys.platform.startswith("linux")
        and "fork" in multiprocessing.get_all_start_methods()
        and threading.active_count() == 1
    )


def _call(token: int, task, args: tuple):
    return task(_objects[token], *args)


def _ignore_interrupt() -> None:
    """In the child: Ctrl-C interrupts the parent, which drops the queued tasks; the
    running one finishes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


__all__ = ["SIDE_KINDS", "SideWorker", "fork_is_safe"]
