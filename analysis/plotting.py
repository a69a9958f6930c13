"""Figures of one model's results: frequency-response curves, responses against a case
parameter and two-parameter curves, drawn by the results' ``plot`` methods and by the
report (verification.report.figures), so that a notebook and the report show the same
picture.

Every function takes the result objects (analysis.frc FrequencyResponse,
analysis.frc_parameter ParameterResponse, solvers.bifurcation_curves BifurcationCurve)
or their JSON layouts (``to_json()``, :func:`analysis.curves.curve_json`), which is what
the report reads from its saved files, draws into ``ax`` (a new figure when None) and
returns the axes. matplotlib is imported on first use.
"""

from __future__ import annotations

import numpy as np

from physics.errors import BadInput
from solvers.plotting import axes, axes_row, mark_special_points, stability_lines

#: The tip maxima a frequency response records, with their axis labels (Eq. 1 at S = 1).
TIP_KEYS = {
    "w_tip_max": r"max $|w_{tip}|/L$",
    "psi_tip_max": r"max $|\psi_{tip}|$",
    "u_tip_max": r"max $u_{tip}/L$",
}


def response_data(response) -> tuple:
    """(points, special points) of a frequency or parameter response in its JSON layout:
    a result with ``to_json``, its dict (``branch``, ``special_points``) or a list of
    point dicts (no special points)."""
    if hasattr(response, "to_json"):
        response = response.to_json()
    if isinstance(response, dict):
        return response.get("branch", []), response.get("special_points", [])
    return list(response), []


def _tip_label(key: str) -> str:
    if key not in TIP_KEYS:
        raise BadInput(f"key must be one of {tuple(TIP_KEYS)}, got {key!r}")
    return TIP_KEYS[key]


def plot_frequency_response(
    curves: dict,
    key: str = "w_tip_max",
    ax=None,
    x_scale: dict | None = None,
    special_points: bool = True,
):
    """The tip maximum ``key`` against Omega of each curve of ``curves`` (label ->
    response, :func:`response_data`), stable solid, unstable dashed, one colour a curve
    (the axes' colour cycle); with ``x_scale`` (label -> omega_1) against Omega/omega_1;
    with ``special_points`` the PD / BP / fold / NS points marked and labelled. Returns
    the axes."""
    ax = axes(ax)
    name = _tip_label(key)
    for label, response in curves.items():
        points, specials = response_data(response)
        scale = (x_scale or {}).get(label, 1.0)
        Omega = np.array([p["Omega"] for p in points]) / scale
        stable = [p.get("stable", False) for p in points]
        line, _ = stability_lines(
            ax, Omega, [p[key] for p in points], stable, (f"{label} stable", f"{label} unstable")
        )
        if special_points:
            mark_special_points(ax, specials, "Omega", key, line.get_color(), scale)
        ax.set_ylabel(name)
        ax.set_xlabel(r"$\Omega$" if not x_scale else r"$\Omega/\omega_1$")
        ax.grid(alpha=0.3)
    return ax


def frequency_response_figure(
    curves: dict,
    title: str,
    x_scale: dict | None = None,
    special_points: bool = False,
    keys=tuple(TIP_KEYS),
):
    """The report's frequency-response figure: :func:`plot_frequency_response` of each
    tip maximum side by side, the legend on the first, ``title`` above. Returns the
    figure."""
    import matplotlib.pyplot as plt

    fig, row = plt.subplots(1, len(keys), figsize=(12, 3.4), squeeze=False)
    for ax, key in zip(row[0], keys):
        plot_frequency_response(curves, key, ax, x_scale, special_points)
    row[0][0].legend(fontsize=6)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_tip_maxima(
    curves: dict, key, ax=None, x_scale: dict | None = None, special_points: bool = True
):
    """:func:`plot_frequency_response` of one key into ``ax``, or of a sequence of keys
    into as many axes (``ax`` a sequence, or a new row), the legend on the first. Returns
    the axes (a list for a sequence)."""
    if isinstance(key, str):
        ax = plot_frequency_response(curves, key, ax, x_scale, special_points)
        ax.legend(fontsize=7)
        return ax
    row = axes_row(len(key), ax, figsize=(12, 3.4))
    for one, k in zip(row, key):
        plot_frequency_response(curves, k, one, x_scale, special_points)
    row[0].legend(fontsize=6)
    if ax is None:
        row[0].figure.tight_layout()
    return row


def plot_parameter_response(
    responses: list, key: str = "w_tip_max", ax=None, special_points: bool = False
):
    """The tip maximum ``key`` against the continued parameter at fixed Omega of each
    response (analysis.frc_parameter ParameterResponse or its JSON; the level in g RMS),
    stable solid, unstable dotted. Returns the axes."""
    ax = axes(ax)
    for response in responses:
        data = response.to_json() if hasattr(response, "to_json") else response
        x = parameter_key(data)
        points = data["branch"]
        line, _ = stability_lines(
            ax,
            [p[x] for p in points],
            [p[key] for p in points],
            [p.get("stable", False) for p in points],
            (f"Ω = {data['Omega']:g}", None),
            ("-", ":"),
            lw=1,
        )
        if special_points:
            mark_special_points(ax, data["special_points"], x, key, line.get_color())
        ax.set_xlabel("level [g RMS]" if x == "level_g_rms" else x)
    ax.set_ylabel(_tip_label(key))
    ax.grid(alpha=0.3)
    return ax


def parameter_key(data: dict) -> str:
    """The point entry of the continued parameter in a ParameterResponse's JSON:
    ``level_g_rms`` for the level (as the report's saved responses, which carry no
    ``parameter``, all are), else its name."""
    if data.get("parameter", "level") == "level":
        return "level_g_rms"
    return data["continued"]


def parameter_response_figure(responses: list):
    """The report's figure of responses against the level: max |w_tip| and max
    |psi_tip| side by side (:func:`plot_parameter_response`). Returns the figure."""
    import matplotlib.pyplot as plt

    fig, row = plt.subplots(1, 2, figsize=(10, 3.6))
    for ax, key in zip(row, ("w_tip_max", "psi_tip_max")):
        plot_parameter_response(responses, key, ax)
    row[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_curves(
    tongue=None,
    fold=None,
    ax=None,
    y: str = "level_g_rms",
    case=None,
    style: str = "-",
    label: str = "",
    cusps: bool = True,
):
    """The instability tongue and the fold curve in the (Omega, ``y``) plane (``y`` the
    level in g RMS or ``a_x``): the tongue black with its minimum (the threshold) as a
    star, the fold curve blue with its cusps marked (``cusps``), each in path order, in
    the line ``style`` with ``label`` appended to the legend entries. ``tongue`` and
    ``fold`` are BifurcationCurve results (at ``case``, default their system's) or their
    analysis.curves.curve_json. Returns the axes."""
    ax = axes(ax)
    tongue, fold = (None if c is None else _curve_data(c, case) for c in (tongue, fold))
    for data, color, name in ((tongue, "k", "tongue"), (fold, "b", "fold curve (jump-down)")):
        if data is not None:
            ax.plot(
                [p["Omega"] for p in data["points"]],
                [p[y] for p in data["points"]],
                color + style,
                lw=1,
                label=name + label,
            )
    for sp in tongue["special_points"] if tongue is not None else ():
        if sp["kind"] == "minimum":
            ax.plot(
                sp["Omega"],
                sp[y],
                "r*" if not label else "rx",
                ms=9,
                label=f"minimum {_level_text(sp, y)}{label}",
            )
    if cusps and fold is not None:
        mark_special_points(
            ax, [sp for sp in fold["special_points"] if sp["kind"] == "cusp"], "Omega", y, "b"
        )
    ax.set_xlabel(r"$\Omega$")
    ax.set_ylabel("level [g RMS]" if y == "level_g_rms" else r"$a_x$")
    return ax


def _level_text(point: dict, y: str) -> str:
    return f"{point[y]:.5f} g RMS" if y == "level_g_rms" else f"a_x = {point[y]:.6g}"


def _curve_data(curve, case) -> dict:
    """A curve's points and special points with Omega, a_x and level_g_rms (a_x =
    sqrt(2) level Gamma): its curve_json (analysis.curves) as is, or those of a
    BifurcationCurve result at ``case`` (default the case of its system)."""
    if isinstance(curve, dict):
        return curve
    if case is None:
        problem = getattr(curve, "problem", None)
        if problem is None:
            raise BadInput("case is required for a curve without its problem (a loaded one)")
        case = problem.family.system.params
    scale = 1.0 / (np.sqrt(2.0) * case.Gamma)
    return {
        key: [{**p, "level_g_rms": p["a_x"] * scale} for p in getattr(curve, key)]
        for key in ("points", "special_points")
    }


def curves_figure(tongue: dict, fold: dict, folds: dict, fe: dict | None = None):
    """The report's (Omega, level) figure: :func:`plot_curves` of the modal tongue and
    fold curve, the folds of the one-parameter branches (level -> Omega) as circles and,
    with ``fe`` (its ``tongue``, ``fold`` and ``model``), the FE curves dashed over them.
    Returns the figure."""
    ax = axes(None)
    plot_curves(tongue, fold, ax, cusps=False)
    if fe is not None:
        plot_curves(fe["tongue"], fe["fold"], ax, style="--", label=f" {fe['model']}", cusps=False)
    if folds:
        ax.plot(
            list(folds.values()),
            [float(k) for k in folds],
            "bo",
            mfc="none",
            label="folds of the frequency-response curves",
        )
    ax.set_title("Tongue and fold curve" + (" (FE dashed)" if fe else " (modal N = 6)"))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax.figure


__all__ = [
    "TIP_KEYS",
    "curves_figure",
    "frequency_response_figure",
    "parameter_response_figure",
    "plot_curves",
    "plot_frequency_response",
    "plot_parameter_response",
    "plot_tip_maxima",
    "parameter_key",
    "response_data",
]
