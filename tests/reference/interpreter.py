"""A new interpreter for the checks that need one: what the process imports and collects,
or what a process with no other thread may do (fork a child)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def fresh_interpreter(code: str, env: dict | None = None) -> str:
    """What ``code`` prints, run in a new interpreter from the project's root (so that the
    imports, the threads and the collector of the test process do not count), with the
    test process's environment or ``env``."""
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=Path(__file__).parents[2],
        env=env,
    ).stdout
