"""Convergence studies: a quantity refined along one resolution axis as a cached study,
each sequence analysed by :mod:`analysis.extrapolation` (observed orders, Richardson
extrapolation, fitted error laws), h = 1/N for the modal modes, 1/elements for the mesh,
1/H for the harmonics, dt = (2 pi/Omega)/steps for the time step.

The modal omega_1 converges algebraically, like N^-3: every basis function has
Phi_k''(1) = Delta_k'''(1) / beta_k = 0 (no shear force at the free end of the bare
clamped-free beam), while the tip mass needs one (psi''(1) != 0 in the free vibration),
so the Galerkin series cannot represent the tip and converges only algebraically. With
gravity the error also alternates between odd and even N (local rates about 2.8 and 3.1),
so a refinement over consecutive N is not in the asymptotic range by the order check, and
one over even N is (tests/test_convergence.py measures both).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from analysis.extrapolation import analyse
from physics.case import Case
from physics.errors import BadInput
from solvers.provenance import provenance
from verification.quantities import QUANTITIES, flatten
from verification.results import JSONResult
from verification.study import DEFAULT_CACHE, Study, run_study

#: Refinement axes of ``converge``: the study resolution key of each.
REFINEMENT_KEYS = {
    "N": "N",
    "n_el": "n_el",
    "order": "order",
    "n_harmonics": "n_harmonics",
    "dt": "steps_per_period",
}


def step_sizes(axis: str, values, case: Case) -> np.ndarray:
    """h of each resolution value: 1/N, 1/elements, 1/order, 1/H, or dt = T /
    steps_per_period (p-refinement converges exponentially: its orders are reported as
    observed, and Richardson only applies once they settle)."""
    values = np.asarray(values, dtype=float)
    if axis == "dt":
        return case.forcing_period / values
    if axis not in REFINEMENT_KEYS:
        raise BadInput(f"axis must be one of {tuple(REFINEMENT_KEYS)}, got {axis!r}")
    return 1.0 / values


# --- the refinement study -------------------------------------------------------------


def converge(
    model: str,
    axis: str,
    resolution: dict,
    quantities,
    case: Case,
    parameters: dict | None = None,
    exact: dict | None = None,
    scheduler: str | None = None,
    max_workers: int = 2,
    cache: str | Path = DEFAULT_CACHE,
    progress: bool = True,
    registry: dict | None = None,
) -> ConvergenceResult:
    """Run ``quantities`` over the refinement ``resolution[REFINEMENT_KEYS[axis]]`` of
    ``axis`` (other resolutions fixed) as a cached study and analyse every sequence.

    Returns a :class:`ConvergenceResult`, the dict {"axis", "resolution", "h", "rows",
    "observed_order", "extrapolated", "fits", "analysis", "failures", "study", "case",
    "provenance"}; dict-valued quantities (threshold) are analysed entry by entry
    ("threshold.a_x").
    """
    study = convergence_study(model, axis, resolution, quantities, case, parameters, registry)
    result = run_study(
        study,
        registry,
        scheduler=scheduler,
        max_workers=max_workers,
        cache=cache,
        progress=progress,
    )
    key = REFINEMENT_KEYS[axis]
    return ConvergenceResult(
        _summarise(result, axis, key, tuple(resolution[key]), case, exact or {}, model)
    )


def convergence_study(
    model: str,
    axis: str,
    resolution: dict,
    quantities,
    case: Case,
    parameters: dict | None = None,
    registry: dict | None = None,
) -> Study:
    """The validated study :func:`converge` runs (one axis refined, every quantity
    depending on it)."""
    key = REFINEMENT_KEYS.get(axis)
    if key is None:
        raise BadInput(f"axis must be one of {tuple(REFINEMENT_KEYS)}, got {axis!r}")
    levels = resolution.get(key, ())
    if len(levels) < 2:
        raise BadInput(f"give a sequence of at least 2 values for {key}, got {list(levels)}")
    others = [k for k, v in resolution.items() if k != key and len(v) > 1]
    if others:
        raise BadInput(f"refine one axis at a time: {key} and {others} both have several values")
    study = Study.from_dict(
        {
            "name": f"converge-{model}-{axis}",
            "quantities": list(quantities),
            "models": [model],
            "resolution": resolution,
            "parameters": parameters or {},
        },
        registry,
        source="<converge>",
        cases=(case,),
    )
    registry = QUANTITIES if registry is None else registry
    for name in study.quantities:
        quantity = registry[name]
        axes = quantity.resolution_axes(model, quantity.accepted(study.parameters))
        if axis not in axes:
            raise BadInput(
                f"quantity {name} does not depend on {axis} for the {model} "
                f"model (it depends on {', '.join(axes)})"
            )
    return study


def _summarise(result, axis, key, levels, case, exact, model) -> dict:
    table, failures = {}, []
    for row in result.rows:
        if row["value"] is None:
            failures.append({"quantity": row["quantity"], key: row[key], "error": row["error"]})
            continue
        for name, value in flatten(row["quantity"], row["value"]).items():
            table.setdefault(name, {})[row[key]] = value
    h_all = dict(zip(levels, step_sizes(axis, levels, case)))
    rows = [
        {
            key: level,
            "h": float(h_all[level]),
            **{name: values.get(level) for name, values in table.items()},
        }
        for level in sorted(levels, key=lambda lv: -h_all[lv])
    ]
    analysis = {}
    for name, values in table.items():
        res = sorted(values, key=lambda lv: -h_all[lv])
        analysis[name] = analyse(
            axis, res, [h_all[r] for r in res], [values[r] for r in res], exact.get(name)
        )
    return {
        "axis": axis,
        "model": model,
        "resolution_key": key,
        "resolution": list(levels),
        "h": [float(h_all[lv]) for lv in levels],
        "rows": rows,
        "observed_order": {n: a["observed_order"] for n, a in analysis.items()},
        "extrapolated": {n: a["extrapolated"] for n, a in analysis.items()},
        "fits": {n: a["fits"] for n, a in analysis.items()},
        "messages": {n: a["message"] for n, a in analysis.items()},
        "analysis": analysis,
        "failures": failures,
        "study": {
            k: getattr(result, k)
            for k in (
                "name",
                "success",
                "message",
                "n_points",
                "n_computed",
                "n_cached",
                "n_failed",
                "wall_time",
            )
        },
        "case": case.to_dict(),
        "provenance": provenance(),
    }


def write_csv(summary: dict, path: str | Path) -> Path:
    """The rows of a :func:`converge` summary as CSV (resolution, h, one column a quantity)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(summary["rows"][0]) if summary["rows"] else []
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(summary["rows"])
    return path


def plot(summary: dict, path: str | Path) -> Path:
    """Log-log plot of |f - f_ref| against the resolution for every quantity, with the
    fitted algebraic law dashed (verification.plotting.plot_convergence), written to the
    PNG file ``path`` without touching pyplot's state."""
    from matplotlib.figure import Figure

    from verification.plotting import plot_convergence

    fig = Figure(figsize=(6.4, 4.4))
    plot_convergence(summary, fig.add_subplot())
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path


class ConvergenceResult(JSONResult):
    """The dict of :func:`converge` (``beamcheck converge --json``), with :meth:`plot`,
    :meth:`to_dataframe` and a notebook display."""

    title = "convergence study"
    required = ("axis", "resolution_key", "rows", "analysis")

    def quantities(self) -> list:
        """The analysed quantities (entries "threshold.a_x" of dict-valued ones)."""
        return list(self["analysis"])

    def to_dataframe(self, summary: bool = False):
        """One row per resolution (the resolution, h and every quantity's value), or with
        ``summary`` one row per quantity: observed order, extrapolated limit and its error
        estimate, whether the sequence is asymptotic, the best fitted law and the
        message. Needs pandas (the ``table`` extra)."""
        from solvers.tables import dataframe

        if not summary:
            return dataframe(self["rows"], [self["resolution_key"], "h"])
        return dataframe(
            [_summary_row(name, a) for name, a in self["analysis"].items()],
            ["quantity", "observed_order", "limit", "error_estimate", "asymptotic"],
        )

    def plot(self, ax=None, reference: str = "limit", quantities=None):
        """The error of each quantity against the resolution, log-log: from the limit
        (exact or extrapolated) with the fitted law, the observed order and the limit in
        the legend (``beamcheck converge --plot``), or with ``reference="finest"`` the
        difference from the finest resolution (the report's figure). Returns the axes."""
        from verification.plotting import plot_convergence

        return plot_convergence(self, ax, reference, quantities)

    def summary_items(self) -> list:
        levels = self["resolution"]
        return [
            ("model", self.get("model")),
            ("refined", f"{self['resolution_key']} in {min(levels)}..{max(levels)}"),
            ("success", (self.get("study") or {}).get("success")),
            ("failures", len(self.get("failures", []))),
        ]

    def summary_table(self) -> tuple:
        return (
            [_summary_row(name, a) for name, a in self["analysis"].items()],
            ["quantity", "observed_order", "limit", "error_estimate", "asymptotic"],
        )


def _summary_row(name: str, analysis: dict) -> dict:
    extrapolated = analysis.get("extrapolated") or {}
    return {
        "quantity": name,
        "observed_order": analysis.get("observed_order"),
        "limit": extrapolated.get("value"),
        "error_estimate": extrapolated.get("error_estimate"),
        "asymptotic": bool(extrapolated.get("asymptotic")),
        "fit": (analysis.get("fits") or [{}])[0].get("law"),
        "message": analysis.get("message"),
    }


__all__ = [
    "ConvergenceResult",
    "REFINEMENT_KEYS",
    "converge",
    "convergence_study",
    "plot",
    "step_sizes",
    "write_csv",
]
