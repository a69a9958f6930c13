"""The cross-check over a range of levels: one result per level (sharing the study cache),
and per quantity the difference of the two limits and the combined error bar against the
level; what ``beamcheck crosscheck --levels`` and the report's levels section run."""

from __future__ import annotations

import math
import re

from physics.errors import BadInput
from verification.crosscheck import refine

_NUMBER = r"\s*[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?\s*"


def parse_levels(text: str) -> tuple:
    """The levels (g RMS) of ``"A:B:n"`` (n >= 2 levels evenly spaced from A to B, both
    included, A < B) or of a comma list ``"a,b,c"`` (distinct), every level positive and
    finite; BadInput otherwise."""
    text = str(text).strip()
    if ":" in text:
        match = re.fullmatch(rf"({_NUMBER}):({_NUMBER}):\s*([0-9]+)\s*", text)
        if not match:
            raise BadInput(
                f"--levels must be A:B:n (n an integer >= 2) or a list a,b,c, got {text!r}"
            )
        low, high, count = float(match[1]), float(match[2]), int(match[3])
        if not (0.0 < low < high and math.isfinite(high)) or count < 2:
            raise BadInput(f"--levels A:B:n needs 0 < A < B and n >= 2, got {text!r}")
        return tuple(round(low + (high - low) * i / (count - 1), 12) for i in range(count))
    items = [t.strip() for t in text.split(",")]
    if not all(re.fullmatch(_NUMBER, t) for t in items):
        raise BadInput(f"--levels must be A:B:n or a list of positive levels a,b,c, got {text!r}")
    levels = tuple(float(t) for t in items)
    if any(not (0.0 < v and math.isfinite(v)) for v in levels) or len(set(levels)) != len(levels):
        raise BadInput(f"--levels must be distinct positive finite levels, got {text!r}")
    return levels


def run_cases(
    cases, *, refined: bool = True, budget: float = refine.DEFAULT_BUDGET, runner=None, **kwargs
) -> list:
    """The cross-check of each case: :func:`~verification.crosscheck.refine.run_refined`
    with ``budget`` seconds per case, or with ``refined`` False one run at the given
    resolutions; ``runner`` (default verification.crosscheck.run) and ``kwargs`` (its
    running options and Resolutions overrides) as run_refined takes them."""
    runner = runner or refine.run_once
    return [
        refine.run_refined(case, budget=budget, runner=runner, **kwargs)
        if refined
        else runner(case, **kwargs)
        for case in cases
    ]


def level_cases(case, levels, direction: float | None = None) -> list:
    """``case`` excited at each of ``levels`` (g RMS) along ``direction`` (rad from the
    axis; None: the case's own)."""
    return [case.with_excitation(level=v, direction=direction) for v in levels]


def crosscheck_levels(case, levels, direction: float | None = None, **kwargs) -> dict:
    """{"levels": [one result per level], "summary": :func:`level_summary`}: the cases of
    :func:`level_cases` cross-checked by :func:`run_cases` (``kwargs``)."""
    results = run_cases(level_cases(case, levels, direction), **kwargs)
    return {"levels": results, "summary": level_summary(levels, results)}


def level_summary(levels, results) -> dict:
    """Per quantity, one entry per level: {"level", "modal", "fem" (the two limits),
    "difference", "relative_difference", "combined_error", "tolerance", "verdict"} from
    the rows of each level's result."""
    summary: dict = {}
    for level, result in zip(levels, results):
        for row in result["rows"]:
            summary.setdefault(row["quantity"], []).append(
                {"level": level, "modal": row["modal"]["value"], "fem": row["fem"]["value"]}
                | {
                    k: row.get(k)
                    for k in (
                        "difference",
                        "relative_difference",
                        "combined_error",
                        "tolerance",
                        "verdict",
                    )
                }
            )
    return summary


__all__ = ["crosscheck_levels", "level_cases", "level_summary", "parse_levels", "run_cases"]
