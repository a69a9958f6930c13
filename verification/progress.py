"""Progress of long work, shown the way the terminal can take it: a tqdm bar when stderr is
a terminal, else a few plain log records (start, about every tenth of the work, end) on the
``beamcheck.progress`` logger, so that a file or a pipe gets lines, not carriage-return
frames."""

from __future__ import annotations

import logging
import sys
import time

log = logging.getLogger("beamcheck.progress")

#: Without a known total, a plain line every this many units or seconds, whichever first.
PLAIN_EVERY_UNITS = 50
PLAIN_EVERY_SECONDS = 30.0


def on_terminal() -> bool:
    """Whether stderr is an interactive terminal (where a bar can redraw itself)."""
    return sys.stderr.isatty()


class PlainProgress:
    """The tqdm calls beamcheck uses (``update``, ``close``, ``n``, ``total``), written as
    log records: one at the start, one per tenth of ``total`` (or every
    PLAIN_EVERY_UNITS units / PLAIN_EVERY_SECONDS without a total) and one at the end."""

    def __init__(
        self, total: float | None = None, desc: str = "", unit: str = "it", initial: float = 0
    ):
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.start = self.last_time = time.perf_counter()
        self.last_n = initial
        self.closed = False
        log.info("%s: started%s", desc, f" ({total:g} {unit})" if total else "")

    def update(self, n: float = 1) -> None:
        self.n += n
        now = time.perf_counter()
        if self.total:
            due = int(10 * self.n / self.total) > int(10 * self.last_n / self.total)
        else:
            due = (
                self.n - self.last_n >= PLAIN_EVERY_UNITS
                or now - self.last_time >= PLAIN_EVERY_SECONDS
            )
        if due and not (self.total and self.n >= self.total):
            done = f"{100 * self.n / self.total:.0f} %" if self.total else f"{self.n:g} {self.unit}"
            log.info("%s: %s after %.1f s", self.desc, done, now - self.start)
            self.last_n, self.last_time = self.n, now

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            log.info(
                "%s: done, %g %s in %.1f s",
                self.desc,
                self.n,
                self.unit,
                time.perf_counter() - self.start,
            )


def progress_bar(
    total: float | None = None,
    desc: str = "",
    unit: str = "it",
    initial: float = 0,
    disable: bool = False,
    **tqdm_options,
):
    """A tqdm bar on stderr when it is a terminal, else a :class:`PlainProgress`;
    ``disable``: neither (a bar that shows nothing). tqdm is imported only for a bar (its
    import reads the installed packages' metadata)."""
    if not disable and not on_terminal():
        return PlainProgress(total, desc, unit, initial)
    from tqdm import tqdm

    if disable:
        return tqdm(total=total, disable=True)
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        initial=initial,
        file=sys.stderr,
        dynamic_ncols=True,
        mininterval=0.5,
        **tqdm_options,
    )


__all__ = ["PlainProgress", "on_terminal", "progress_bar"]
