"""Figures of the comparisons: convergence studies (error against resolution, log-log)
and the cross-check's convergence histories with their error bars, drawn by the result
classes' ``plot`` (verification.convergence ConvergenceResult,
verification.crosscheck CrosscheckResult), by ``beamcheck converge --plot`` and by the
report (verification.report.figures). They read the results' JSON layouts, which is what
the report reads from its saved files; matplotlib is imported on first use.
"""

from __future__ import annotations

import numpy as np

from physics.errors import BadInput
from solvers.plotting import axes


def plot_error_series(
    series: dict, xlabel: str, title: str, ax=None, ylabel: str = "relative error"
):
    """series: label -> (resolutions, errors); |error| against the resolution, log-log
    (zero errors left out). Returns the axes."""
    ax = axes(ax)
    for label, (x, err) in series.items():
        x, err = np.asarray(x, float), np.abs(np.asarray(err, float))
        keep = err > 0
        ax.loglog(x[keep], err[keep], "o-", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_convergence(
    result: dict, ax=None, reference: str = "limit", quantities=None, title: str | None = None
):
    """A convergence study (the dict of :func:`verification.convergence.converge`) on
    log-log axes against its resolution, one line a quantity (``quantities``, default
    all):

    * ``reference="limit"``: |f - f_ref|, f_ref the known exact value or the Richardson
      extrapolation, with the fitted algebraic law dashed; the legend gives the observed
      order and the extrapolated limit (``beamcheck converge --plot``);
    * ``reference="finest"``: |f / f_finest - 1| without the finest resolution (the
      report's figure, which needs no extrapolation).

    Returns the axes."""
    key = result["resolution_key"]
    names = list(quantities or _quantities(result))
    if reference == "finest":
        finest, rows = result["rows"][-1], result["rows"][:-1]
        series = {
            q: ([r[key] for r in rows], [abs(r[q] / finest[q] - 1) for r in rows]) for q in names
        }
        return plot_error_series(series, key, title or "difference from the finest resolution", ax)
    if reference != "limit":
        raise BadInput(f"reference must be 'limit' or 'finest', got {reference!r}")
    import matplotlib.ticker

    ax = axes(ax, figsize=(6.4, 4.4))
    for name in names:
        analysis = result["analysis"][name]
        fit = next((fit for fit in analysis["fits"] if fit["kind"] == "algebraic"), None)
        if fit is None:
            continue
        rows = [r for r in result["rows"] if r.get(name) is not None]
        x = np.array([r[key] for r in rows], dtype=float)
        h = np.array([r["h"] for r in rows])
        e = np.abs(np.array([r[name] for r in rows]) - analysis["reference"]["value"])
        keep = e > 0
        (line,) = ax.loglog(x[keep], e[keep], "o-", label=_convergence_label(name, analysis, fit))
        ax.loglog(x, fit["C"] * h ** fit["p"], "--", color=line.get_color(), lw=0.8)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel(key)
    ax.set_ylabel("|f - f_ref|")
    ax.set_title(title or f"convergence in {result['axis']} ({result['model']} model)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def _quantities(result: dict) -> list:
    key = result["resolution_key"]
    return [k for k in result["rows"][0] if k not in (key, "h")] if result["rows"] else []


def _convergence_label(name: str, analysis: dict, fit: dict) -> str:
    """The legend entry: the fitted order, the observed order and the limit."""
    text = f"{name} (p = {fit['p']:.2f}"
    if analysis.get("observed_order") is not None:
        text += f", observed {analysis['observed_order']:.2f}"
    limit = (analysis.get("extrapolated") or {}).get("value")
    if limit is not None:
        text += f", limit {limit:.10g}"
    return text + ")"


def plot_crosscheck_quantity(result: dict, quantity: str, ax=None, legend: bool = True):
    """One quantity of a cross-check (the dict of :func:`verification.crosscheck.run`):
    both convergence histories approaching the common limit, |f - L| / |L| against h
    (1/N for the modal model, 1/elements for the FE model), L the modal limit; each
    sequence shifted by its side's corrections (the H-correction; for the FE side also
    the extensibility correction to the inextensible limit), so that both approach the
    same physics at the same H; the dashed line is the combined error bar. Returns the
    axes."""
    from matplotlib.ticker import NullFormatter

    row = next((r for r in result["rows"] if r["quantity"] == quantity), None)
    if row is None or row["modal"]["value"] is None:
        raise BadInput(
            f"quantity must be one of the cross-check's rows with a modal limit "
            f"({', '.join(_compared(result))}), got {quantity!r}"
        )
    ax = axes(ax, figsize=(3.2, 2.6))
    target = row["modal"]["value"]
    for side, marker, label in (
        ("modal", "o-", "modal, h = 1/N"),
        ("fem", "s-", "FE, h = 1/elements"),
    ):
        entry = result.get(side, {}).get(quantity, {})
        limit = entry.get("limit", {}).get("value")
        if not entry.get("sequence") or limit is None or entry["value"] is None:
            continue
        shift = entry["value"] - limit
        n = np.array(sorted(int(k) for k in entry["sequence"]), dtype=float)
        f = np.array([entry["sequence"][str(int(k))] for k in n]) + shift
        err = np.abs(f - target) / abs(target)
        keep = err > 0
        ax.loglog(1.0 / n[keep], err[keep], marker, ms=3, lw=1, label=label)
    if row["combined_error"]:
        ax.axhline(row["combined_error"] / abs(target), color="k", ls="--", lw=0.8)
    ax.set_title(quantity, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.tick_params(labelsize=7)
    if legend:
        ax.legend(fontsize=7)
    return ax


def _compared(result: dict) -> list:
    return [r["quantity"] for r in result["rows"] if r["modal"]["value"] is not None]


def crosscheck_figure(result: dict, n_col: int = 4):
    """The report's figure of a cross-check: :func:`plot_crosscheck_quantity` of every
    quantity with a modal limit, ``n_col`` to a row, the legend on the first. Returns the
    figure, or None without FE side or without rows."""
    import matplotlib.pyplot as plt

    names = _compared(result)
    if not names or "fem" not in result:
        return None
    n_row = -(-len(names) // n_col)
    fig, grid = plt.subplots(n_row, n_col, figsize=(12, 2.4 * n_row), squeeze=False)
    for ax, name in zip(grid.flat, names):
        plot_crosscheck_quantity(result, name, ax, legend=False)
    for ax in grid.flat[len(names) :]:
        ax.set_visible(False)
    grid.flat[0].legend(fontsize=7)
    fig.supxlabel("h", fontsize=9)
    fig.supylabel("relative distance from the modal limit", fontsize=9)
    fig.tight_layout()
    return fig


def levels_figure(summary: dict, prefix: str = "fold_"):
    """The cross-check along the level (the ``summary`` of
    verification.crosscheck.levels.level_summary): per quantity named ``prefix...`` a
    column, both models' limits against the level above, and below their difference
    relative to the modal limit with the combined error bar and the tolerance band
    (shaded); a level whose row is unresolved without a combined error is a hollow
    marker. Returns the figure, or None when no such quantity has a value."""
    import matplotlib.pyplot as plt

    names = [
        name
        for name, entries in summary.items()
        if name.startswith(prefix) and any(e["modal"] is not None for e in entries)
    ]
    if not names:
        return None
    fig, grid = plt.subplots(
        2, len(names), figsize=(3.2 * len(names), 5.0), sharex=True, squeeze=False
    )
    for (top, bottom), name in zip(grid.T, names):
        _plot_level_values(top, summary[name])
        _plot_level_difference(bottom, summary[name])
        top.set_title(name, fontsize=9)
    grid[0, 0].legend(fontsize=7)
    grid[1, 0].legend(fontsize=7)
    grid[1, 0].set_ylabel("(FE - modal) / |modal|", fontsize=8)
    fig.supxlabel("level [g RMS]", fontsize=9)
    fig.tight_layout()
    return fig


def _plot_level_values(ax, entries: list) -> None:
    for side, marker, label in (("modal", "o-", "modal limit"), ("fem", "s--", "FE limit")):
        points = [(e["level"], e[side]) for e in entries if e[side] is not None]
        if points:
            ax.plot(*zip(*points), marker, ms=3, lw=1, label=label)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=7)


def _plot_level_difference(ax, entries: list) -> None:
    """Relative difference with the relative combined error bar, the tolerance shaded."""
    levels = np.array([e["level"] for e in entries], dtype=float)
    tolerance = np.array([e["tolerance"] for e in entries], dtype=float)
    ax.fill_between(levels, -tolerance, tolerance, color="0.85", label="tolerance")
    label = "FE - modal, combined error"
    for e in entries:
        if e["relative_difference"] is None:
            continue
        bar = None if e["combined_error"] is None else e["combined_error"] / abs(e["modal"])
        ax.errorbar(
            e["level"],
            e["relative_difference"],
            yerr=bar,
            fmt="o",
            mfc=None if bar is not None else "none",
            color="C3",
            ms=4,
            capsize=2,
            label=label,
        )
        label = None
    ax.axhline(0.0, color="k", lw=0.5)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=7)
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))


__all__ = [
    "crosscheck_figure",
    "levels_figure",
    "plot_convergence",
    "plot_crosscheck_quantity",
    "plot_error_series",
]
