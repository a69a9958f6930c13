"""(not yet available) study."""
from __future__ import annotations


def add_args(p):
    pass


def run(args) -> int:
    raise ValueError("'study' is not available yet")
