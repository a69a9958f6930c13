"""Hill's stability scheduled along a harmonic-balance branch continued without it.

Hill's method itself (solvers.hill) costs about 1 s per point of the default FE branch,
several times a continuation step, so a branch is continued with ``problem.stability``
False and its stability filled in afterwards where it can change (:func:`fill_stability`),
then given to its special points (:func:`special_point_stability`). ``problem`` is a
:class:`~solvers.hb.problem.HarmonicBalanceProblem` (its ``stability_record``).
"""

from __future__ import annotations

import math

import numpy as np

from solvers.options import check_integer


def fill_stability(
    problem, branch, stride: int = 8, ahead: dict | None = None, specials: bool = True
) -> int:
    """Hill's stability on a branch continued without it (``problem.stability`` False).

    Hill's method runs at every ``stride``-th point, the last one and every located
    special point; wherever two neighbouring evaluated points differ in stability (or
    one is unknown), at the point halfway between them, recursively (bisection), so that
    each change of stability is bracketed by adjacent evaluated points at the cost of
    log2(stride) evaluations. A point between two evaluated neighbours of the same
    stability takes it, marked ``stability: "bracketed (...)"`` with no multipliers: a
    multiplier that left and re-entered the unit circle within ``stride`` steps would be
    missed (Hill's cost, about 1 s per point of the default FE branch, is what this
    saves: 10 evaluations of its 51 points instead of 17 with stride 4 and every point
    between a change's neighbours). A marginal point (a multiplier on the unit circle
    within the tolerance: a fold or a branch point, where the stability changes) agrees
    with either neighbour: 8 evaluations instead of 10 on the 3-element order-4 branch
    at H = 30, whose fold would otherwise be bisected against its unstable side.
    ``ahead``: point index -> Future of ``problem.stability_record`` at that point,
    evaluations started while the branch was continued (analysis.frc_hb), used
    instead of evaluating again; the marks not among them are evaluated first and each
    bracket is bisected as soon as its two ends are known, so that this thread's work
    overlaps the evaluations still under way elsewhere, and a Future still queued when
    this thread needs it is cancelled and evaluated here (this thread takes its share of
    the queue).
    ``specials`` False leaves the special points to :func:`special_point_stability`.
    Returns the number of Hill evaluations at points."""
    check_integer("stride", stride, 1, 1 << 20)
    points = branch.points
    done = {}
    ahead = ahead or {}

    def evaluate(i):
        if i not in done:
            future = ahead.get(i)
            done[i] = (
                future.result()
                if future is not None and not future.cancel()
                else problem.stability_record(points[i].x, points[i].lam)
            )
            points[i].record.update(done[i])
        return done[i]["stable"]

    def bracket(a, b):
        """Evaluated a < b: bisect down to adjacent points wherever they differ, else
        give the points between them the stability of both. A marginal end (a
        multiplier on the unit circle: a fold or branch point, where the stability
        changes) agrees with either."""
        if b - a < 2:
            return
        if needs_bisection(done[a], done[b]):
            mid = (a + b) // 2
            evaluate(mid)
            bracket(a, mid)
            bracket(mid, b)
            return
        decided = _decided(done[a], done[b])
        where = "at both neighbours" if len(decided) == 2 else "beside a marginal point"
        for i in range(a + 1, b):
            points[i].record.update(
                multipliers=np.empty(0, dtype=complex),
                exponents=np.empty(0, dtype=complex),
                max_abs_multiplier=math.nan,
                stable=decided[0]["stable"],
                stability=f"bracketed ({decided[0]['stability']} {where})",
            )

    marks = sorted(
        set(range(0, len(points), stride))
        | {len(points) - 1}
        | {i for i, pt in enumerate(points) if pt.special}
    )
    for i in marks:  # this thread's own marks first, while the others finish theirs
        if i not in ahead:
            evaluate(i)
    evaluate(marks[0])
    for a, b in zip(marks, marks[1:]):  # a bracket as soon as its ends are known
        evaluate(b)
        bracket(a, b)
    if specials:
        special_point_stability(problem, branch)
    return len(done)


def needs_bisection(a: dict, b: dict) -> bool:
    """Whether :func:`fill_stability` bisects between two evaluated points with the
    stability records ``a`` and ``b``: one is unknown, or they differ, a marginal end
    agreeing with either; the point it evaluates next is the one halfway between them."""
    decided = _decided(a, b)
    return any(e["stable"] is None for e in (a, b)) or any(
        e["stable"] != decided[0]["stable"] for e in decided
    )


def _decided(a: dict, b: dict) -> list:
    """The records of two neighbours that decide their stability: the ones not marginal,
    or both when both are."""
    return [e for e in (a, b) if e["stability"] != "marginal"] or [a, b]


#: The keys of :meth:`~solvers.hb.problem.HarmonicBalanceProblem.stability_record`.
STABILITY_KEYS = ("multipliers", "exponents", "max_abs_multiplier", "stable", "stability")


def special_point_stability(problem, branch) -> None:
    """The stability of the special points of a branch whose points have theirs
    (:func:`fill_stability`): a special point's record takes that of the point it is,
    and Hill's method runs at one that is none of them (a stop bracketed beyond the
    last point)."""
    for sp_ in branch.special_points:
        same = [pt for pt in branch.points if pt.lam == sp_.lam and np.array_equal(pt.x, sp_.x)]
        if not same:
            sp_.record.update(problem.stability_record(sp_.x, sp_.lam))
        elif "stable" in same[0].record:
            sp_.record.update({key: same[0].record[key] for key in STABILITY_KEYS})


__all__ = ["STABILITY_KEYS", "fill_stability", "needs_bisection", "special_point_stability"]
