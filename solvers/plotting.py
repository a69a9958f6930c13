"""Drawing continued branches with matplotlib: stable parts solid, unstable parts dashed,
special points marked and labelled. Model-agnostic (what is drawn comes in as record
keys); matplotlib is imported on first use, so that importing the solvers stays cheap.

The frequency-response, two-parameter and convergence figures of the analyses and the
report (analysis.plotting, verification.plotting) are drawn with these functions.
"""

from __future__ import annotations

import numpy as np

#: Marker of each special-point kind (solvers.results.SpecialPoint, the curve special
#: points of solvers.bifurcation_curves).
MARKERS = {
    "fold": "o",
    "BP": "s",
    "PD": "D",
    "NS": "^",
    "cusp": "P",
    "minimum": "*",
    "maximum": "v",
}


def axes(ax=None, figsize=(5.5, 3.8)):
    """``ax``, or the axes of a new figure of ``figsize`` inches."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=figsize)[1]


def axes_row(n: int, ax=None, figsize=None):
    """``n`` axes side by side: ``ax`` (a sequence of n axes) or those of a new figure,
    as a list."""
    if ax is not None:
        ax = list(np.atleast_1d(ax))
        if len(ax) != n:
            from physics.errors import BadInput

            raise BadInput(f"ax must hold one axes per key ({n}), got {len(ax)}")
        return ax
    import matplotlib.pyplot as plt

    return list(plt.subplots(1, n, figsize=figsize or (4.0 * n, 3.4), squeeze=False)[1][0])


def stability_lines(ax, x, y, stable, labels=(None, None), styles=("-", "--"), color=None, **line):
    """Draw y against x, solid where ``stable`` and dashed elsewhere (points without a
    stability, None, count as unstable), in one colour: ``color``, or the next of the
    axes' cycle. Returns the two Line2D (stable, unstable)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    stable = np.array([bool(s) for s in stable], dtype=bool)
    (solid,) = ax.plot(
        x, np.where(stable, y, np.nan), styles[0], color=color, label=labels[0], **line
    )
    (dashed,) = ax.plot(
        x, np.where(~stable, y, np.nan), styles[1], color=solid.get_color(), label=labels[1], **line
    )
    return solid, dashed


def mark_special_points(
    ax, points, x: str, y: str, color=None, x_scale: float = 1.0, annotate: bool = True
) -> list:
    """Mark each special point (a dict with ``kind`` and the entries ``x``, ``y``) with
    the marker of its kind, labelled once per kind in the legend and, with ``annotate``,
    its kind written beside it. Points missing either entry are skipped. Returns the
    Line2D drawn."""
    drawn, seen = [], {line.get_label() for line in ax.get_lines()}
    for point in points:
        if point.get(x) is None or point.get(y) is None:
            continue
        kind = point["kind"]
        px, py = float(point[x]) / x_scale, float(point[y])
        label = kind if kind not in seen else None
        seen.add(kind)
        (mark,) = ax.plot(
            [px],
            [py],
            MARKERS.get(kind, "x"),
            ms=6,
            mfc="none",
            color=color or "k",
            ls="none",
            label=label,
        )
        drawn.append(mark)
        if annotate:
            ax.annotate(kind, (px, py), textcoords="offset points", xytext=(4, 4), fontsize=7)
    return drawn


def plot_branch(
    branch,
    y: str,
    ax=None,
    x: str | None = None,
    special_points: bool = True,
    label: str | None = None,
    color=None,
):
    """One record entry ``y`` of a :class:`~solvers.results.Branch` against its
    parameter (or the record entry ``x``), stable solid and unstable dashed (the record's
    ``stable``; a point without it counts as unstable, a branch without it is solid),
    its special points marked. Returns the axes."""
    ax = axes(ax)
    xs = branch.lam if x is None else branch.column(x)
    judged = any("stable" in pt.record for pt in branch.points)
    stable = [pt.record.get("stable", False) if judged else True for pt in branch.points]
    labels = (f"{label} stable", f"{label} unstable") if label else (None, None)
    line, _ = stability_lines(ax, xs, branch.column(y), stable, labels, color=color)
    if special_points:
        x_key = x or branch.parameter
        points = [
            {"kind": sp.kind, x_key: sp.lam if x is None else sp.record.get(x), y: sp.record.get(y)}
            for sp in branch.special_points
        ]
        mark_special_points(ax, points, x_key, y, color=line.get_color())
    ax.set_xlabel(x or branch.parameter)
    ax.set_ylabel(y)
    ax.grid(alpha=0.3)
    return ax


__all__ = ["MARKERS", "axes", "axes_row", "mark_special_points", "plot_branch", "stability_lines"]
