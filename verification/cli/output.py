"""How a command writes its result: JSON on stdout with ``--json``, else a summary."""

from __future__ import annotations

import json
import sys

from solvers.results import to_jsonable


def emit(result: dict, as_json: bool, text: str) -> None:
    """Write a command's result: strict JSON on stdout with --json (a missing value is
    null, never NaN), else the human summary."""
    if as_json:
        sys.stdout.write(json.dumps(to_jsonable(result), indent=2, allow_nan=False) + "\n")
    else:
        sys.stdout.write(text.rstrip() + "\n")
