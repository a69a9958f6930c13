"""The continuation of a bifurcation curve (solvers.bifurcation_curves.augmented) in both
directions from a start, its codimension-2 points (extrema of mu, cusps) and its points at
a given mu."""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solvers.bifurcation_curves.augmented import SingularityCurve
from solvers.continuation import continuation, correct_at
from solvers.options import ContinuationOptions
from solvers.results import to_jsonable

log = logging.getLogger(__name__)


@dataclass
class BifurcationCurve:
    """Result of :func:`continue_curve`.

    branches : the engine's branches (one per direction run), in the order of the curve;
    points : converged points of the whole curve as dicts (lam, mu and the family's
    record scalars); special_points : "minimum" / "maximum" of mu (the engine's folds of
    the curve, classified) and "cusp" (fold curves); problem, options : the
    SingularityCurve and the ContinuationOptions it was continued with.
    """

    kind: str
    lam: str
    mu: str
    branches: list
    success: bool
    message: str
    wall_time: float
    points: list = field(default_factory=list)
    special_points: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    problem: SingularityCurve | None = None
    options: ContinuationOptions | None = None

    def to_json(self) -> dict:
        return to_jsonable(
            {
                "kind": self.kind,
                "lam": self.lam,
                "mu": self.mu,
                "success": self.success,
                "message": self.message,
                "wall_time": self.wall_time,
                "points": self.points,
                "special_points": self.special_points,
                "counters": [b.counters() for b in self.branches],
                **self.meta,
            }
        )

    def __repr__(self) -> str:
        kinds = ", ".join(sp["kind"] for sp in self.special_points) or "none"
        return (
            f"BifurcationCurve({self.kind} in ({self.lam}, {self.mu}): {len(self.points)} "
            f"points, special points {kinds}, success={self.success}, "
            f"message={self.message!r})"
        )

    def _repr_html_(self) -> str:
        from solvers.tables import html_summary

        return html_summary(
            f"{self.kind} curve in ({self.lam}, {self.mu})",
            [
                ("points", len(self.points)),
                ("success", self.success),
                ("message", self.message),
                ("wall time [s]", self.wall_time),
            ],
            self.special_points,
            ["kind", self.lam, self.mu, "located"],
        )

    def to_dataframe(self, special: bool = False):
        """One row per point of the curve (lam, mu and the family's record scalars), or
        with ``special`` its minima, maxima and cusps. Needs pandas (the ``table``
        extra)."""
        from solvers.tables import dataframe

        return dataframe(
            self.special_points if special else self.points,
            (["kind"] if special else []) + [self.lam, self.mu],
        )

    def special_points_dataframe(self):
        """:meth:`to_dataframe` of the special points."""
        return self.to_dataframe(special=True)

    def plot(
        self,
        ax=None,
        y: str | None = None,
        color: str = "k",
        label: str | None = None,
        special_points: bool = True,
    ):
        """The curve in the (lam, ``y``) plane (``y`` default mu, or another entry of
        its points) in path order, its minima, maxima and cusps marked and labelled.
        Returns the axes (analysis.plotting.plot_curves draws tongue and fold curve
        together, against the level too)."""
        from solvers.plotting import axes, mark_special_points

        ax = axes(ax)
        y = y or self.mu
        ax.plot(
            [p[self.lam] for p in self.points],
            [p[y] for p in self.points],
            color + "-",
            lw=1,
            label=label or f"{self.kind} curve",
        )
        if special_points:
            mark_special_points(ax, self.special_points, self.lam, y, color)
        ax.set_xlabel(self.lam)
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
        return ax


def continue_curve(
    curve: SingularityCurve,
    x0,
    lam0: float,
    mu0: float,
    options: ContinuationOptions | None = None,
    directions=(1, -1),
    progress=None,
) -> BifurcationCurve:
    """Follow the bifurcation curve of ``curve`` through a guess (x0, lam0) at mu0.

    Parameters
    ----------
    curve : SingularityCurve.
    x0, lam0 : guess of the family's unknowns and of lam near the curve at mu = mu0
        (for example a fold located on a one-parameter branch); corrected at fixed mu0.
    options : ContinuationOptions of the curve (its lam_min / lam_max bound mu); "fold"
        in ``detect`` locates the extrema of mu, and the cusp test of fold curves is
        always located.
    directions : the runs from the start, +1 (mu increasing first) and/or -1; the points
        of a -1 run come first, reversed, so ``points`` follows the curve.
    progress : optional callable(BranchPoint).
    """
    start = time.perf_counter()
    options = options or ContinuationOptions()
    X = curve.unknowns(x0, lam0)
    curve.init_borders(X, mu0)
    X0, _ = correct_at(curve, X, mu0, options)
    curve.init_borders(X0, mu0)
    assert curve.b is not None and curve.c is not None  # set by init_borders
    borders = (curve.b.copy(), curve.c.copy())
    detect = ("fold",) if "fold" in options.detect else ()  # the family's PD/BP tests

    def step_done(point):
        curve.update_borders(point.x, point.lam)
        if progress is not None:
            progress(point)

    runs = []
    for direction in directions:
        curve.b, curve.c = (v.copy() for v in borders)
        opts = dataclasses.replace(options, direction=int(direction), detect=detect)
        runs.append((direction, continuation(curve, X0, mu0, opts, progress=step_done)))
    ordered = [b for d, b in runs if d < 0] + [b for d, b in runs if d > 0]
    points: list[dict] = []
    specials: list[dict | None] = []
    for direction, branch in runs:
        _merge_cusps_and_extrema(branch.special_points, curve.family.mu)
        pts = [_point(curve, p.x, p.lam, p.record, p.special) for p in branch.points]
        sps = [_special(curve, point) for point in branch.special_points]
        if direction < 0:
            points = pts[::-1] + points[1:] if points else pts[::-1]
            specials = sps[::-1] + specials
        else:
            points = points + (pts[1:] if points else pts)
            specials = specials + sps
    success = all(b.success for _, b in runs)
    message = "; ".join(f"direction {d:+d}: {b.message}" for d, b in runs)
    log.info("%s curve: %d points, %s", curve.kind, len(points), message)
    return BifurcationCurve(
        curve.kind,
        curve.family.lam,
        curve.family.mu,
        ordered,
        success,
        message,
        time.perf_counter() - start,
        points,
        [s for s in specials if s is not None],
        problem=curve,
        options=options,
    )


def _point(curve: SingularityCurve, X, mu, record, special="") -> dict:
    out: dict[str, Any] = {
        k: v
        for k, v in record.items()
        if np.isscalar(v) and not isinstance(v, (complex, np.complexfloating))
    }
    out.update({curve.family.lam: float(X[-1]), curve.family.mu: float(mu)})
    if special:
        out["special"] = special
    return out


#: Branch points between a cusp test's sign change and the extremum of mu it coincides with.
CUSP_EXTREMUM_POINTS = 2


def _merge_cusps_and_extrema(specials: list, mu: str) -> None:
    """Give each cusp and the extremum of mu next to it (within CUSP_EXTREMUM_POINTS
    branch points) one location: the extremum's when it is located, else the cusp's.

    A cusp is a stationary point of the fold curve in the parameter plane, so mu(s) has an
    extremum exactly there: in the normal form 0 = beta_1 + beta_2 x - x^3 the curve is
    (beta_1, beta_2) = (-2 x^3, 3 x^2) (Kuznetsov Sect. 8.2), and in the mirror-symmetric
    one, 0 = A (mu + c A^2 + d A^4), where the fold curve of the nontrivial orbits ends on
    the line mu = 0 of singular trivial ones, it is (mu, c) = (d A^4, -2 d A^2). The
    symmetric end point is a singular point of the fold system: near it the corrector's
    round-off floor rises, and Brent's method on either test function (dmu/ds, or the
    cusp coefficient, a second difference of the bordered system) may fail to converge or
    find the zero a step away.
    """
    extrema = [sp for sp in specials if sp.kind == "fold"]
    for cusp in (sp for sp in specials if sp.kind == "cusp"):
        near = [e for e in extrema if abs(e.index - cusp.index) <= CUSP_EXTREMUM_POINTS]
        if not near:
            continue
        extremum = min(near, key=lambda e: (not e.located, abs(e.index - cusp.index)))
        if extremum.located:
            _place(cusp, extremum, f"the extremum of {mu} next to it")
        elif cusp.located:
            _place(extremum, cusp, "the cusp next to it")


def _place(point, at, what: str) -> None:
    """Move the special point ``point`` to the located special point ``at``."""
    how = "its own zero located" if point.located else "its own zero not located"
    point.lam, point.x, point.tangent, point.record = at.lam, at.x, at.tangent, at.record
    point.located, point.index = True, at.index
    point.message = f"placed at {what} ({how})"


def _special(curve: SingularityCurve, point) -> dict | None:
    """A located special point of the engine as a curve special point: a fold of the
    curve in mu is a "minimum" or "maximum" of mu."""
    kind = point.kind
    if kind == "fold":  # dmu/ds from - to + along the run: a minimum
        kind = "minimum" if point.test_values["a"] < 0 < point.test_values["b"] else "maximum"
    elif kind != "cusp":
        return None
    out = _point(curve, point.x, point.lam, point.record or {})
    out.update(kind=kind, located=point.located, message=point.message)
    return out


def points_at(
    result: BifurcationCurve, mu: float, options: ContinuationOptions | None = None
) -> list:
    """The curve's points at the parameter value mu, one per crossing of mu by the
    computed curve, each corrected at fixed mu (Newton on (MA2)) from the linear
    interpolation of its two neighbours (with ``options``, default the curve's own); a
    list of curve unknowns X = (x[free], lam)."""
    curve = result.problem
    out: list[np.ndarray] = []
    options = options or result.options
    for branch in result.branches:
        for p, q in zip(branch.points, branch.points[1:]):
            if (p.lam - mu) * (q.lam - mu) > 0 or p.lam == q.lam:
                continue
            s = (mu - p.lam) / (q.lam - p.lam)
            X = correct_at(curve, p.x + s * (q.x - p.x), mu, options)[0]
            if not any(np.allclose(X, Y, rtol=0, atol=1e-8) for Y in out):
                out.append(X)
    return out


__all__ = ["BifurcationCurve", "continue_curve", "points_at"]
