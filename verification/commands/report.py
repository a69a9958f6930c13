"""(not yet available) report."""
from __future__ import annotations


def add_args(p):
    pass


def run(args) -> int:
    raise ValueError("'report' is not available yet")
