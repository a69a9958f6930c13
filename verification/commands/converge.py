"""(not yet available) converge."""
from __future__ import annotations


def add_args(p):
    pass


def run(args) -> int:
    raise ValueError("'converge' is not available yet")
