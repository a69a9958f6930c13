"""(not yet available) frc."""
from __future__ import annotations


def add_args(p):
    pass


def run(args) -> int:
    raise ValueError("'frc' is not available yet")
