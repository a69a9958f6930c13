"""Adaptive refinement of the cross-check: rerun it with the resolution that dominates the
error bar of each unresolved row raised one step, until every row is resolved, a budget
of wall time is spent or the resolution would pass its cap.

Each side's error bar is the sum of parts that :mod:`verification.crosscheck.limits`
records in its entry: the limit of the sequence (``limit["error"]``: the modal
N-extrapolation, the FE mesh extrapolation), the H-correction of a branch value
(``H_error``) and, on the FE side, a 1/k of the extensibility correction. A side whose
status is "unresolved" (its sequence not extrapolated, an H-check or stiffness check that
failed) blocks the verdict whatever its size: its cause is refined, and with it the
largest known part if that alone exceeds the tolerance; otherwise the largest part of
either side is. One round raises, together, what every unresolved row
asks for; the study cache keeps every point that did not change, so a round computes the
new resolutions only. A row is kept from the first round that decides it: refinement
never changes a row that was already decided. An agreement decides a row; a
disagreement only once it is seen again after a refinement of the row's dominant part
(a coarse resolution can underestimate its own error: an H-correction from H = 6 to 8
harmonics leaves FE tip values of the forced horizontal cantilever 3e-4 off their
H = 16 values, outside a bar of 7e-6).
"""

from __future__ import annotations

import time

from verification.crosscheck.run import configuration
from verification.crosscheck.run import run as run_once
from verification.crosscheck.settings import BRANCH_NAMES

#: Default budget of wall time (s): no refinement round starts, and no point of a round,
#: once it is spent (a point that has started is finished).
DEFAULT_BUDGET = 600.0
#: Harmonics added to a branch's H and to the H of its check per refinement.
HARMONICS_STEP = 10
#: The largest resolution refinement may reach: H of each model's branches, the finest
#: FE mesh (elements), the finest modal N (the basis limit) and the stiffness factor k.
CAPS = {
    "fem_n_harmonics": 60,
    "modal_n_harmonics": 60,
    "fem_n_el": 8,
    "modal_N": 20,
    "fem_stiffness_check": 1000.0,
}
#: Why a part's size is unknown.
UNKNOWN = {
    "modal_N": "has no limit (the N-sequence does not extrapolate)",
    "fem_mesh": "has no limit (the mesh sequence does not extrapolate)",
    "modal_harmonics": "is not measured (its H-check failed or was not run)",
    "fem_harmonics": "is not measured (its H-check failed or was not run)",
    "fem_stiffness": "is not measured (the stiffness check failed)",
}
#: Why a row without a value on one side cannot be refined.
NO_VALUE = "a side has no value (a point failed or was not computed)"
#: The parts of an error bar: the side they belong to and what they are.
PARTS = {
    "modal_N": ("modal", "the modal N-extrapolation"),
    "modal_harmonics": ("modal", "the modal H-correction"),
    "fem_mesh": ("fem", "the FE mesh extrapolation"),
    "fem_harmonics": ("fem", "the FE H-correction"),
    "fem_stiffness": ("fem", "the FE 1/EA extrapolation"),
}


def error_parts(name: str, modal: dict, fem: dict, settings: dict) -> dict:
    """{part: size} of row ``name``'s error bars (the keys of :data:`PARTS` that apply to
    it), from the side entries of :func:`~verification.crosscheck.limits.modal_side` and
    :func:`~verification.crosscheck.limits.fem_side`; None where the size is unknown (a
    sequence without a limit, a check that failed or was not run)."""
    parts = {"modal_N": _sequence_error(modal)}
    if name in BRANCH_NAMES:
        parts["modal_harmonics"] = modal.get("H_error")
    if fem.get("status") == "not computed":
        return parts
    parts["fem_mesh"] = _sequence_error(fem)
    if name in BRANCH_NAMES:
        parts["fem_harmonics"] = fem.get("H_error")
    k = settings.get("fem_stiffness_check")
    if k:
        effect = fem.get("extensibility")
        parts["fem_stiffness"] = None if effect is None else abs(effect) / k
    return parts


def _sequence_error(entry: dict) -> float | None:
    """The error of a side's limit in its sequence; None when the sequence gives none
    (one resolution, or a limit whose status is "unresolved")."""
    lim = entry.get("limit")
    if not lim or lim.get("status") == "unresolved":
        return None
    return lim.get("error")


def dominant_parts(row: dict, modal: dict, fem: dict, settings: dict) -> list:
    """What an unresolved row asks to refine: [(part, size, reason)], the causes of each
    side whose part is unknown (they block the verdict whatever the sizes) with, beside
    them, the largest known part when it alone exceeds the tolerance (the row cannot
    agree before it shrinks), else the single largest part; [] when nothing can help (a
    side without a value: a failed or not computed point)."""
    if modal.get("value") is None or fem.get("value") is None:
        return []
    parts = error_parts(row["quantity"], modal, fem, settings)
    allowed = row["tolerance"] * abs(modal["value"])
    known = {p: size for p, size in parts.items() if size is not None}
    largest = max(known, key=known.__getitem__) if known else None
    combined = row.get("combined_error")
    reason = largest and (
        f"{PARTS[largest][1]} {known[largest]:.2g} dominates the combined error "
        f"{'-' if combined is None else f'{combined:.2g}'} > tolerance {allowed:.2g}"
    )
    blocking = [
        (p, None, f"{PARTS[p][1]} {UNKNOWN[p]}: the row cannot be decided")
        for p in parts
        if p not in known
    ]
    if not blocking:
        return [(largest, known[largest], reason)]
    if largest is not None and known[largest] > allowed:
        return blocking + [(largest, known[largest], reason)]
    return blocking


def next_resolution(part: str, res) -> dict:
    """{field: (from, to)}: the one-step raise of ``part`` from the resolutions ``res``
    (a configured :class:`~verification.crosscheck.settings.Resolutions`)."""
    if part in ("fem_harmonics", "modal_harmonics"):
        model = part.split("_")[0]
        H = getattr(res, f"{model}_n_harmonics")
        check = getattr(res, f"{model}_n_harmonics_check")
        if check is None:  # the H-error not measured: measure it first
            return {f"{model}_n_harmonics_check": (None, H + HARMONICS_STEP)}
        return {
            f"{model}_n_harmonics": (H, H + HARMONICS_STEP),
            f"{model}_n_harmonics_check": (check, check + HARMONICS_STEP),
        }
    if part == "fem_mesh":  # the H-check kept on the old finest mesh: its points cached
        finest = res.fem_n_el[-1]
        return {
            "fem_n_el": (res.fem_n_el, res.fem_n_el + (finest + 1,)),
            "fem_checked_n_el": (res.fem_checked_n_el, res.fem_checked_n_el + (finest,)),
        }
    if part == "modal_N":  # even N (settings.MODAL_N)
        return {"modal_N": (res.modal_N, res.modal_N + (res.modal_N[-1] + 2,))}
    k = res.fem_stiffness_check
    return {"fem_stiffness_check": (k, 10.0 * k)}


def over_cap(raise_: dict, caps: dict = CAPS) -> str | None:
    """The first field of a raise (:func:`next_resolution`) that would pass its cap
    (``caps``, as :data:`CAPS`; a sequence by its finest entry), None when all stay within."""
    for field, (_, to) in raise_.items():
        top = max(to) if isinstance(to, tuple) else to
        if field in caps and top > caps[field]:
            return field
    return None


def run_refined(
    case, *, budget: float = DEFAULT_BUDGET, caps: dict = CAPS, runner=run_once, **kwargs
) -> dict:
    """:func:`verification.crosscheck.run` of ``case`` (``kwargs``: its running options
    and Resolutions overrides), then rounds of refinement (module docstring) while a row
    is unresolved, ``budget`` seconds are not spent and a raise stays within ``caps``.

    The first run is always complete; a round submits no new point once the budget is
    spent (its finished points stay in the cache). The rows such a round could not
    decide keep their entries of the last complete round and are reported with the
    raise they need.

    Returns the last complete round's result with each row (and its side entries) taken
    from the first round that decided it, the failures of every round, the total wall
    time, and ``refinement``: {"budget", "caps", "rounds", "round_wall_times" (s, the
    first run's and each round's), "round_points": [{"computed", "cached",
    "not_started"}] (distinct points, per run), "refinements": [{"round", "rows",
    "part", "raised": {field: {"from", "to"}}, "reason"}], "needs": [{"quantity",
    "part", "raise", "why"}] (each row still unresolved: the raise it would need next, and
    why it was not made: the budget, or the cap it would pass), "row_rounds": {quantity:
    round}, "interrupted": the round the budget stopped, or None}.
    """
    running = {
        k: kwargs.pop(k) for k in ("scheduler", "max_workers", "cache", "progress") if k in kwargs
    }
    overrides = dict(kwargs)
    start = time.monotonic()
    result = complete = runner(case, **running, **overrides)
    kept, rounds, refinements, interrupted = _decided(result, 0, {}), 0, [], None
    disagreed = _disagreeing(result)
    round_times, points = [time.monotonic() - start], [_points(result)]
    worker_time = result["timing"]["computed_worker_time"]
    failures = list(result["failures"])
    while True:
        res = configuration(case, **overrides)
        asks = _asks(result, kept, res, caps)
        raises = {part: ask for part, ask in asks.items() if ask["over_cap"] is None}
        if not raises or time.monotonic() - start >= budget:
            break
        rounds += 1
        for part, ask in raises.items():
            overrides.update({field: to for field, (_, to) in ask["raise"].items()})
            refinements.append(_record(rounds, part, ask))
        result = runner(case, **running, **overrides, deadline=start + budget)
        round_times.append(time.monotonic() - start - sum(round_times))
        points.append(_points(result))
        worker_time += result["timing"]["computed_worker_time"]
        failures += [f for f in result["failures"] if f not in failures]
        kept = _decided(result, rounds, kept, disagreed)
        disagreed |= _disagreeing(result)
        if result.get("not_started"):
            interrupted, asks = rounds, raises  # what the stopped round was to raise
            break
        complete = result
    spent = time.monotonic() - start
    out = _merged(complete, kept, failures, spent, worker_time)
    out["refinement"] = {
        "budget": budget,
        "caps": dict(caps),
        "rounds": rounds,
        "round_wall_times": round_times,
        "round_points": points,
        "refinements": refinements,
        "needs": _needs(complete, kept, asks, spent, budget, caps),
        "row_rounds": {name: r for name, (r, _, _, _) in kept.items()},
        "interrupted": interrupted,
    }
    return out


def _points(result: dict) -> dict:
    """Distinct points of one run: computed, read from the cache and not started."""
    studies = result.get("study", [])
    return {
        "computed": sum(s["n_computed"] for s in studies),
        "cached": sum(s["n_cached"] for s in studies),
        "not_started": result.get("not_started", 0),
    }


def _needs(result: dict, kept: dict, asks: dict, spent: float, budget: float, caps: dict) -> list:
    """What each row still unresolved would need next, and why it was not done."""
    asked = {name for ask in asks.values() for name in ask["rows"]}
    return [
        {
            "quantity": name,
            "part": part,
            "raise": _jsonable_raise(ask["raise"]),
            "why": _why_not(ask, spent, budget, caps),
        }
        for part, ask in asks.items()
        for name in ask["rows"]
        if name not in kept
    ] + [
        {"quantity": r["quantity"], "part": None, "raise": None, "why": NO_VALUE}
        for r in result["rows"]
        if r["quantity"] not in kept and r["quantity"] not in asked
    ]


def _decided(result: dict, round_: int, kept: dict, disagreed: set = frozenset()) -> dict:
    """``kept`` with every row of ``result`` decided that it lacks: {quantity: (round,
    row, modal entry, fem entry)}. A row that agrees is decided; one that disagrees only
    when it also disagreed in an earlier round (``disagreed``): a first disagreement is
    refined once more, as an error bar too small at a coarse resolution (an H-correction
    from too few harmonics) gives one too."""
    out = dict(kept)
    for row in result["rows"]:
        name, verdict = row["quantity"], row["verdict"]
        if name in out or verdict == "unresolved":
            continue
        if verdict == "agree" or name in disagreed:
            out[name] = (round_, row, result["modal"][name], result["fem"][name])
    return out


def _disagreeing(result: dict) -> set:
    return {row["quantity"] for row in result["rows"] if row["verdict"] == "disagree"}


def _asks(result: dict, kept: dict, res, caps: dict) -> dict:
    """{part: {"rows", "size", "reason", "raise", "over_cap"}} of the rows still
    unresolved: for each part, the rows that ask for it, the reason of the one whose part
    is largest, the raise and the field of it that would pass its cap (None: none)."""
    asks: dict = {}
    for row in result["rows"]:
        name = row["quantity"]
        if name in kept:
            continue
        for part, size, reason in dominant_parts(
            row, result["modal"][name], result["fem"][name], result["settings"]
        ):
            raise_ = next_resolution(part, res)
            ask = asks.setdefault(
                part,
                {
                    "rows": [],
                    "size": size,
                    "reason": reason,
                    "raise": raise_,
                    "over_cap": over_cap(raise_, caps),
                },
            )
            ask["rows"].append(name)
            if size is not None and (ask["size"] is None or size > ask["size"]):
                ask.update(size=size, reason=reason)
    return asks


def _record(round_: int, part: str, ask: dict) -> dict:
    return {
        "round": round_,
        "rows": list(ask["rows"]),
        "part": part,
        "raised": _jsonable_raise(ask["raise"]),
        "reason": ask["reason"],
    }


def _jsonable_raise(raise_: dict | None) -> dict | None:
    if raise_ is None:
        return None
    return {
        field: {
            "from": list(a) if isinstance(a, tuple) else a,
            "to": list(b) if isinstance(b, tuple) else b,
        }
        for field, (a, b) in raise_.items()
    }


def _why_not(ask: dict, spent: float, budget: float, caps: dict) -> str:
    field = ask["over_cap"]
    if field is not None:
        return f"{ask['reason']}; its next step would pass the cap {field} {caps[field]:g}"
    return f"{ask['reason']}; the budget of {budget:g} s was spent ({spent:.0f} s)"


def _merged(result: dict, kept: dict, failures: list, wall: float, worker_time: float) -> dict:
    """The last round's result with the decided rows and side entries of ``kept``."""
    out = type(result)(result)
    out["rows"] = [kept[r["quantity"]][1] if r["quantity"] in kept else r for r in result["rows"]]
    for index, side in ((2, "modal"), (3, "fem")):
        out[side] = {
            name: kept[name][index] if name in kept else entry
            for name, entry in result[side].items()
        }
    out["failures"] = failures
    out["success"] = not failures
    out["timing"] = dict(result["timing"], wall_time=wall, computed_worker_time=worker_time)
    return out


__all__ = [
    "CAPS",
    "DEFAULT_BUDGET",
    "HARMONICS_STEP",
    "PARTS",
    "dominant_parts",
    "error_parts",
    "next_resolution",
    "over_cap",
    "run_refined",
]
