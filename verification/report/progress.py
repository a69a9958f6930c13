"""What ``beamcheck report`` shows while it computes: one progress bar over the sections,
weighted by their expected cost, with the time left; a line per finished section; the
logs in a file instead of on the terminal."""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from pathlib import Path

from tqdm import tqdm

plain = logging.getLogger("beamcheck.progress")

#: a running section counts as at most this share of its expected cost until it finishes
RUNNING_CAP = 0.95


class SectionProgress:
    """A tqdm bar whose units are expected seconds of computation.

    Parameters
    ----------
    expected : section name -> expected cost in seconds (the wall time of its last saved
        record when there is one, else the section's rough cost).
    disable : no bar (for tests and non-terminal use): a log record per finished section
        on the ``beamcheck.progress`` logger instead.

    The bar advances by a section's expected cost when it finishes and, while it runs, by
    its elapsed time (capped at ``RUNNING_CAP`` of the expected cost), so tqdm's rate and
    time left track the work done on both workers; the rate is the average since the start
    (tqdm's moving average had shown 139 hours left after the first second).
    """

    def __init__(self, expected: dict, disable: bool = False):
        self.expected = {name: max(float(cost), 1.0) for name, cost in expected.items()}
        self.running, self.done = {}, 0.0
        self.bar = tqdm(
            total=sum(self.expected.values()),
            file=sys.stderr,
            disable=disable,
            desc="report",
            unit="s",
            dynamic_ncols=True,
            smoothing=0.0,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed} elapsed, "
            "{remaining} left{postfix}",
        )

    def started(self, name: str) -> None:
        self.running[name] = time.perf_counter()
        self.refresh()

    def finished(self, name: str, wall: float, failed: bool = False) -> None:
        self.running.pop(name, None)
        self.done += self.expected[name]
        line = f"{'FAILED' if failed else 'done':6s} {name:28s} {wall:7.1f} s"
        if not self.bar.disable:
            self.bar.write("  " + line, file=sys.stderr)
        else:
            plain.info(
                "report: %s (%.0f %% of the expected work)",
                line,
                100 * self.done / max(self.bar.total, 1.0),
            )
        self.refresh()

    def refresh(self) -> None:
        now = time.perf_counter()
        partial = sum(
            min(now - start, RUNNING_CAP * self.expected[name])
            for name, start in self.running.items()
        )
        self.bar.n = min(self.done + partial, self.bar.total)
        self.bar.set_postfix_str(
            ("running: " + ", ".join(self.running)) if self.running else "", refresh=False
        )
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def _errors_and_progress(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.ERROR or record.name == plain.name


@contextlib.contextmanager
def log_to_file(path: str | Path, level: int = logging.INFO):
    """Send the log records of this process (and of worker processes forked meanwhile) to
    ``path``; the terminal handlers keep only errors and the plain progress lines until
    the block ends."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    root = logging.getLogger()
    handler = logging.FileHandler(path, mode="w")
    handler.setFormatter(
        logging.Formatter("%(asctime)s %(process)d %(levelname)s %(name)s: %(message)s")
    )
    handler.setLevel(level)
    terminal = list(root.handlers)
    for h in terminal:
        h.addFilter(_errors_and_progress)
    old_level = root.level
    root.setLevel(min(level, old_level or level))
    root.addHandler(handler)
    try:
        yield path
    finally:
        root.removeHandler(handler)
        handler.close()
        root.setLevel(old_level)
        for h in terminal:
            h.removeFilter(_errors_and_progress)
