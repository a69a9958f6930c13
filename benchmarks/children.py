"""Whole-process figures of a command: wall and CPU seconds and peak resident memory.

Linux carries a process's peak resident size (``ru_maxrss``) across fork and exec, so a
command started directly by a benchmark that has already grown to hundreds of MB reads
at least that size, whatever it used itself. Each command is therefore started by a
small launcher interpreter, which forks it from its own few MB, reaps it with ``wait4``
and writes the figures of that one process to a pipe.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass

_LAUNCHER = """\
import json, os, sys, time
report = int(sys.argv[1])
start = time.perf_counter()
pid = os.fork()
if pid == 0:
    os.close(report)
    try:
        os.execv(sys.argv[2], sys.argv[2:])
    finally:
        os._exit(127)
_, status, usage = os.wait4(pid, 0)
figures = {
    "exit": os.waitstatus_to_exitcode(status),
    "wall": time.perf_counter() - start,
    "cpu": usage.ru_utime + usage.ru_stime,
    "max_rss_mb": usage.ru_maxrss / 1024,
}
os.write(report, json.dumps(figures).encode())
"""


@dataclass
class Child:
    """A command started by :func:`start`: its launcher process and the pipe of its
    figures."""

    launcher: subprocess.Popen
    report: int

    def figures(self) -> dict:
        """exit, wall and cpu seconds and max_rss_mb of the command, once its launcher
        has been reaped (:meth:`wait`, or ``os.wait4`` on ``launcher.pid``)."""
        with os.fdopen(self.report, "rb") as pipe:
            return json.loads(pipe.read())

    def wait(self) -> dict:
        """Wait for the command; its :meth:`figures`."""
        self.launcher.wait()
        return self.figures()


def start(command: list, **popen) -> Child:
    """Start ``command`` (its first word an absolute path) through the launcher;
    ``popen``: the keyword arguments of subprocess.Popen (stdout, stderr, env...)."""
    read, write = os.pipe()
    launcher = subprocess.Popen(
        [sys.executable, "-S", "-c", _LAUNCHER, str(write), *map(str, command)],
        pass_fds=(write,),
        **popen,
    )
    os.close(write)
    return Child(launcher, read)


__all__ = ["Child", "start"]
