"""The result of a backbone computation (analysis.backbone): the family of free orbits of
one mode, its rows for the JSON output, the orbits located at given amplitudes, and its
storage on disk.

A row per orbit: Omega, Omega / omega_k, the period, the amplitude, the maxima of |w_tip|,
|psi_tip|, u_tip over the orbit, the energy and its drift over the orbit, the unfolding
parameter eps and, where computed, the conservative Floquet classification
(solvers.autonomous.conservative_stability); null where an entry was not computed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from solvers.options import ContinuationOptions
from solvers.results import Branch, to_jsonable

#: The scalar entries of the conservative stability, NaN (null in JSON) at the points
#: where it was not evaluated (:func:`complete_records`).
STABILITY_SCALARS = ("trivial_multiplier_error", "floquet_test", "nearest_one")

#: Prefix of the kinds of the located amplitudes (special points "amplitude=0.5").
TARGET = "amplitude="


def target_kind(amplitude: float) -> str:
    """The special-point kind of the orbit located at ``amplitude``."""
    return f"{TARGET}{amplitude:g}"


@dataclass
class Backbone:
    """Result of :func:`analysis.backbone.backbone`.

    Attributes
    ----------
    branch : the continued family (solvers.results.Branch; lam = Omega).
    omega_k : the linear frequency of the mode about the equilibrium.
    success, message, wall_time : outcome.
    meta : model, case, mode, method, resolution, amplitude definition and range.
    problem, options : the AlgebraicProblem and ContinuationOptions of the branch.
    """

    branch: Branch
    omega_k: float
    success: bool
    message: str
    wall_time: float
    meta: dict = field(default_factory=dict)
    problem: object = None
    options: ContinuationOptions | None = None

    @property
    def amplitude_key(self) -> str:
        return self.meta["amplitude"]["key"]

    def at_amplitudes(self) -> list:
        """The orbits located at the target amplitudes: {"amplitude", "Omega",
        "Omega_ratio"} each, the first crossing of each target along the family."""
        out, seen = [], set()
        for sp in self.branch.special_points:
            if sp.kind.startswith(TARGET) and sp.kind not in seen and sp.located:
                seen.add(sp.kind)
                out.append(
                    {
                        "amplitude": float(sp.kind[len(TARGET) :]),
                        "Omega": sp.lam,
                        "Omega_ratio": sp.lam / self.omega_k,
                    }
                )
        return sorted(out, key=lambda row: row["amplitude"])

    def points(self) -> list:
        """One row per point (JSON layout of ``beamcheck backbone``)."""
        return [
            _row(pt.lam, pt.record, self.omega_k, self.amplitude_key, pt.special)
            for pt in self.branch.points
        ]

    def special_points(self) -> list:
        """The folds and branch points of the family (internal resonances) and the
        located amplitudes, with the row of their orbit."""
        return [
            {
                "kind": sp.kind,
                "located": sp.located,
                "message": sp.message,
                **_row(sp.lam, sp.record, self.omega_k, self.amplitude_key),
            }
            for sp in self.branch.special_points
        ]

    def curve(self) -> dict:
        """{"Omega_ratio", "amplitude"}: the backbone as :func:`plot_backbones` draws it."""
        points = self.points()
        return {
            "Omega_ratio": [pt["Omega_ratio"] for pt in points],
            "amplitude": [pt["amplitude"] for pt in points],
        }

    def plot(self, ax=None, others: dict | None = None, label: str | None = None):
        """The backbone (Omega / omega_k against the amplitude) with ``others`` (label ->
        Backbone, for example the other model's) on the same axes; the report draws the
        same (:func:`plot_backbones`). Returns the axes."""
        curves = {label or self.meta.get("label", "backbone"): self, **(others or {})}
        return plot_backbones(curves, ax)

    def to_json(self) -> dict:
        counters = self.branch.counters()
        return to_jsonable(
            {
                **self.meta,
                "omega_k": self.omega_k,
                "success": self.success,
                "message": self.message,
                "wall_time": self.wall_time,
                "points": self.points(),
                "special_points": self.special_points(),
                "at_amplitudes": self.at_amplitudes(),
                "counters": {k: v for k, v in counters.items() if k not in ("success", "message")},
            }
        )

    def save(self, directory: str | Path) -> Path:
        """The branch (npz and JSON, solvers.results.Branch.save) and this result's JSON."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        self.branch.save(directory / "branch")
        (directory / "backbone.json").write_text(json.dumps(self.to_json(), allow_nan=False))
        return directory

    @classmethod
    def load(cls, directory: str | Path) -> "Backbone":
        """The result :meth:`save` wrote (without its problem: it was not pickled)."""
        directory = Path(directory)
        saved = json.loads((directory / "backbone.json").read_text())
        meta = {
            k: v
            for k, v in saved.items()
            if k
            not in (
                "omega_k",
                "success",
                "message",
                "wall_time",
                "points",
                "special_points",
                "at_amplitudes",
                "counters",
            )
        }
        return cls(
            Branch.load(directory / "branch"),
            saved["omega_k"],
            saved["success"],
            saved["message"],
            saved["wall_time"],
            meta,
        )


def _row(Omega: float, record: dict, omega_k: float, key: str, special: str = "") -> dict:
    row = {
        "Omega": Omega,
        "Omega_ratio": Omega / omega_k,
        "period": record.get("period", 2.0 * math.pi / Omega),
        "amplitude": record.get(key),
        **{name: record.get(f"{name}_max") for name in ("w_tip", "psi_tip", "u_tip")},
        **{
            name: record.get(name)
            for name in (
                "energy",
                "energy_drift",
                "eps",
                "stable",
                "stability",
                "floquet_test",
                "nearest_one",
                "trivial_multiplier_error",
                "hb_tail",
            )
        },
    }
    if key != "psi_tip_max":
        row[key[:-4]] = record.get(key)
    if special:
        row["special"] = special
    return row


def plot_backbones(curves: dict, ax=None, dotted: dict | None = None):
    """Omega / omega_k against the amplitude of each backbone of ``curves`` (label ->
    Backbone or its :meth:`Backbone.curve` layout), and of each curve of ``dotted`` (the
    same layout; the report's forced responses at Omega / 2) dotted. Returns the axes."""
    from solvers.plotting import axes

    ax = axes(ax)
    for label, curve in curves.items():
        curve = curve.curve() if isinstance(curve, Backbone) else curve
        ax.plot(curve["Omega_ratio"], curve["amplitude"], label=label)
    for label, curve in (dotted or {}).items():
        ax.plot(curve["Omega_ratio"], curve["amplitude"], ":", lw=1, label=label)
    ax.set_xlabel(r"$\Omega/\omega_k$")
    ax.set_ylabel(r"max $|\psi_{tip}|$ [rad]")
    ax.legend(fontsize=8)
    return ax


def complete_records(branch: Branch) -> None:
    """Every point's record with the STABILITY_SCALARS (NaN where the stability was
    bracketed or failed), so that the records stack into the saved branch."""
    for pt in branch.points:
        for key in STABILITY_SCALARS:
            pt.record.setdefault(key, math.nan)


__all__ = [
    "Backbone",
    "STABILITY_SCALARS",
    "TARGET",
    "complete_records",
    "plot_backbones",
    "target_kind",
]
