"""Result objects: arrays in ``.npz`` plus a JSON sidecar with inputs and provenance.

The solvers' records (time histories, periodic orbits, branches with their special
points) are kept in one module, past 400 lines, because they share that file layout and
its readers; their tables and drawings live in solvers.tables and solvers.plotting."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from solvers.provenance import provenance


def to_jsonable(value):
    """Convert numpy scalars/arrays (and nested containers) to JSON-ready Python objects,
    strict JSON: a non-finite float (a missing value) becomes None, never NaN or
    Infinity."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return {"real": to_jsonable(value.real), "imag": to_jsonable(value.imag)}
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return to_jsonable(value.astype(object))
        return value.tolist() if value.dtype != object else [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, complex):
        return {"real": to_jsonable(value.real), "imag": to_jsonable(value.imag)}
    return value


def save_npz_with_sidecar(path: str | Path, arrays: dict, meta: dict) -> Path:
    """Write ``path.npz`` and ``path.json`` (meta plus provenance)."""
    path = Path(path).with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path.with_suffix(".npz"), **arrays)
    sidecar = dict(meta)
    sidecar["provenance"] = provenance()
    path.with_suffix(".json").write_text(
        json.dumps(to_jsonable(sidecar), indent=2, allow_nan=False)
    )
    return path.with_suffix(".npz")


@dataclass
class TimeHistory:
    """Stored samples of a time integration, time on the last axis.

    Attributes
    ----------
    tau : (n_t,) sample times.
    q, v : (n_dof, n_t) coordinates and velocities.
    success, status, message : outcome (status 0 done, 1 Newton failure, 2 interrupted).
    n_steps, n_newton, n_rejected : counters; wall_time in seconds.
    a_final : the scheme's acceleration at the end (to continue the run).
    sensitivity : (3 n_dof, 3 n_dof) derivative of the final (q, v, a) with respect to
        the initial one, when asked for (solvers.time.integrate ``sensitivity``).
    """

    tau: np.ndarray
    q: np.ndarray
    v: np.ndarray
    success: bool = True
    status: int = 0
    message: str = "done"
    n_steps: int = 0
    n_newton: int = 0
    n_rejected: int = 0
    wall_time: float = 0.0
    meta: dict = field(default_factory=dict)
    a_final: np.ndarray | None = None
    sensitivity: np.ndarray | None = None

    def counters(self) -> dict:
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "n_steps": self.n_steps,
            "n_newton": self.n_newton,
            "n_rejected": self.n_rejected,
            "wall_time": self.wall_time,
        }

    def to_json(self) -> dict:
        return to_jsonable({**self.counters(), **self.meta, "provenance": provenance()})

    def save(self, path: str | Path) -> Path:
        return save_npz_with_sidecar(
            path, {"tau": self.tau, "q": self.q, "v": self.v}, {**self.counters(), **self.meta}
        )


# --- periodic orbits and continuation branches (solvers.shooting, solvers.continuation) ---


@dataclass
class PeriodicOrbit:
    """One periodic orbit: states at the step points and densely sampled observables.

    Attributes
    ----------
    tau : (n_t,) times over one period (n_t = n_steps + 1); q, v : (n_dof, n_t).
    period : the orbit period; parameter, lam : the continued parameter and its value;
        Omega : the forcing frequency.
    multipliers : (2 n_dof,) Floquet multipliers; stable : all |mu| < 1; stability :
        "stable" | "unstable" | "marginal" (solvers.floquet.classify).
    tau_dense : (n_d,) times of the dense output (cubic Hermite) of q.
    observables : the system's solvers.observables.Observable records; histories : their
        values at tau_dense, {name: (n_d,)}.
    """

    tau: np.ndarray
    q: np.ndarray
    v: np.ndarray
    period: float
    parameter: str
    lam: float
    Omega: float
    multipliers: np.ndarray
    stable: bool
    stability: str
    tau_dense: np.ndarray
    observables: tuple
    histories: dict
    meta: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Parameter, period, stability and the maximum of every observable over the
        orbit (under its ``key``)."""
        return {
            "parameter": self.parameter,
            self.parameter: self.lam,
            "Omega": self.Omega,
            "period": self.period,
            "stable": self.stable,
            "stability": self.stability,
            "multipliers": self.multipliers,
            **{
                ob.key: float(np.max(ob.measure(self.histories[ob.name])))
                for ob in self.observables
            },
        }

    def to_json(self) -> dict:
        return to_jsonable({**self.summary(), **self.meta, "provenance": provenance()})

    def save(self, path: str | Path) -> Path:
        """``path.npz`` (tau, q, v, multipliers, tau_dense and each observable's history
        under its name) and the ``path.json`` sidecar (:meth:`summary` and meta)."""
        arrays = {
            name: getattr(self, name) for name in ("tau", "q", "v", "multipliers", "tau_dense")
        }
        arrays.update(self.histories)
        return save_npz_with_sidecar(path, arrays, {**self.summary(), **self.meta})


@dataclass
class SpecialPoint:
    """A located fold, branch point, period doubling or Neimark-Sacker point on a branch.

    Attributes
    ----------
    kind : "fold" | "BP" | "PD" | "NS", or the name of one of the problem's own test
        functions (the "cusp" of a fold curve, solvers.bifurcation_curves).
    lam, x : the located point (converged), or the bracket end nearer the zero of the
        test function when ``located`` is False.
    test_values : the test function at the two bracketing points ("a", "b") and at the
        located point ("located").
    bracket : (lam_a, lam_b), the parameter at the two consecutive branch points between
        which the test function changed sign; interval : (0, ds) the arclength bracket.
    index : position of the point in ``Branch.points``.
    tangent : unit tangent (dx/ds, dlam/ds) in scaled unknowns at the located point.
    record : problem.record at the located point; located, message : outcome.
    """

    kind: str
    lam: float
    x: np.ndarray
    test_values: dict
    bracket: tuple
    interval: tuple
    index: int
    tangent: np.ndarray
    record: dict = field(default_factory=dict)
    located: bool = True
    message: str = ""

    def to_json(self, parameter: str = "lam") -> dict:
        return to_jsonable(
            {
                "kind": self.kind,
                parameter: self.lam,
                "bracket": list(self.bracket),
                "interval": list(self.interval),
                "test_values": self.test_values,
                "index": self.index,
                "located": self.located,
                "message": self.message,
                **_scalar_items(self.record),
            }
        )


@dataclass
class BranchPoint:
    """One converged point of a branch: unknowns x, parameter lam, problem.record(x, lam),
    the unit tangent in scaled unknowns, the corrector iterations it took, the step that
    reached it and ``special`` (the kind when it is a located special point, else "")."""

    x: np.ndarray
    lam: float
    record: dict
    tangent: np.ndarray
    n_newton: int = 0
    ds: float = 0.0
    special: str = ""


@dataclass
class Branch:
    """A continued branch of solutions of R(x, lam) = 0.

    Attributes
    ----------
    parameter : name of lam.
    points : converged points in order of arclength (located special points included,
        flagged by ``special``); special_points : SpecialPoint list.
    success, status, message : outcome (status 0 finished, 1 step size fell below
        ds_min, 2 the initial point did not converge).
    n_steps, n_rejected, n_newton, n_chord, n_residual, n_jacobian, wall_time : counters
        (n_newton: corrector updates with a fresh Jacobian, n_chord: with a reused one).
    """

    parameter: str
    points: list = field(default_factory=list)
    special_points: list = field(default_factory=list)
    success: bool = True
    status: int = 0
    message: str = "done"
    n_steps: int = 0
    n_rejected: int = 0
    n_newton: int = 0
    n_chord: int = 0
    n_residual: int = 0
    n_jacobian: int = 0
    wall_time: float = 0.0
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.points)

    @property
    def lam(self) -> np.ndarray:
        return np.array([pt.lam for pt in self.points])

    @property
    def x(self) -> np.ndarray:
        """(n_points, n_unknowns)."""
        return np.array([pt.x for pt in self.points])

    def column(self, key: str) -> np.ndarray:
        """A record entry over the branch, points on the first axis."""
        return np.array([pt.record[key] for pt in self.points])

    def __repr__(self) -> str:
        lam = self.lam
        span = f" in [{lam.min():.6g}, {lam.max():.6g}]" if lam.size else ""
        kinds = ", ".join(sp.kind for sp in self.special_points) or "none"
        return (
            f"Branch({self.parameter}{span}: {len(self.points)} points, special points "
            f"{kinds}, success={self.success}, message={self.message!r})"
        )

    def _repr_html_(self) -> str:
        from solvers.tables import branch_html

        return branch_html(self)

    def table(self, special: bool = False) -> list:
        """One dict per point (the parameter, ``special``: the kind of a located special
        point or "", and the scalar record entries: the observables' maxima, ``stable``
        ...), or with ``special`` per special point (kind, the parameter, located, index,
        the bracket and the scalar record entries)."""
        from solvers.tables import branch_rows

        return branch_rows(self, special)

    def to_dataframe(self, special: bool = False):
        """:meth:`table` as a DataFrame (pandas: the ``table`` extra)."""
        from solvers.tables import dataframe

        first = ["kind", self.parameter, "located"] if special else [self.parameter, "special"]
        return dataframe(self.table(special), first)

    def special_points_dataframe(self):
        """:meth:`to_dataframe` of the special points."""
        return self.to_dataframe(special=True)

    def plot(
        self,
        y: str,
        ax=None,
        x: str | None = None,
        special_points: bool = True,
        label: str | None = None,
        color=None,
    ):
        """The record entry ``y`` against the parameter (or the entry ``x``), stable solid
        and unstable dashed, special points marked (solvers.plotting.plot_branch).
        Returns the axes."""
        from solvers.plotting import plot_branch

        return plot_branch(self, y, ax, x, special_points, label, color)

    def counters(self) -> dict:
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "n_points": len(self.points),
            "n_steps": self.n_steps,
            "n_rejected": self.n_rejected,
            "n_newton": self.n_newton,
            "n_chord": self.n_chord,
            "n_residual": self.n_residual,
            "n_jacobian": self.n_jacobian,
            "wall_time": self.wall_time,
        }

    def to_json(self) -> dict:
        """Counters, meta, per-point scalars and small vectors (``branch``) and special
        points; bulky arrays (orbits) only go to :meth:`save`."""
        branch = [
            {self.parameter: pt.lam, "special": pt.special, **_scalar_items(pt.record)}
            for pt in self.points
        ]
        return to_jsonable(
            {
                "parameter": self.parameter,
                **self.counters(),
                **self.meta,
                "branch": branch,
                "special_points": [sp.to_json(self.parameter) for sp in self.special_points],
                "provenance": provenance(),
            }
        )

    def save(self, path: str | Path) -> Path:
        """``path.npz`` (x, lam, tangent, step ds and corrector iterations per point, every
        record entry stacked over the points as ``record_<key>``, special points as
        ``special_x``, ``special_lam``, ``special_tangent``) and the ``path.json`` sidecar
        (:meth:`to_json` without provenance, which it adds): :meth:`load` restores the
        branch, its special points with their scalar records."""
        arrays = {
            "lam": self.lam,
            "x": self.x,
            "tangent": np.array([pt.tangent for pt in self.points]),
            "ds": np.array([pt.ds for pt in self.points], dtype=float),
            "n_newton": np.array([pt.n_newton for pt in self.points], dtype=int),
            "special": np.array([pt.special for pt in self.points], dtype=str),
            "special_x": np.array([sp.x for sp in self.special_points]),
            "special_lam": np.array([sp.lam for sp in self.special_points]),
            "special_tangent": _stack_padded([sp.tangent for sp in self.special_points])
            if self.special_points
            else np.empty(0),
        }
        keys = list(dict.fromkeys(k for pt in self.points for k in pt.record))
        missing = {}
        for key in keys:
            values = [pt.record.get(key, _MISSING) for pt in self.points]
            absent = [i for i, v in enumerate(values) if v is _MISSING]
            if absent:  # a point without the entry (Hill's stability left out)
                missing[key] = absent
                filler = _filler(next(v for v in values if v is not _MISSING))
                values = [filler if v is _MISSING else v for v in values]
            arrays[f"record_{key}"] = _stack_padded(values)
        meta = self.to_json()
        meta.pop("provenance")
        meta["record_keys"] = keys
        meta["record_missing"] = missing
        return save_npz_with_sidecar(path, arrays, meta)

    @classmethod
    def load(cls, path: str | Path) -> "Branch":
        """Read a branch written by :meth:`save` (special points with the scalar entries
        of their records)."""
        path = Path(path).with_suffix("")
        meta = json.loads(path.with_suffix(".json").read_text())
        with np.load(path.with_suffix(".npz")) as data:
            arrays = {k: data[k] for k in data.files}
        keys = meta.pop("record_keys")
        missing = {k: set(v) for k, v in meta.pop("record_missing", {}).items()}
        n = arrays["lam"].size
        ds = arrays.get("ds", np.zeros(n))
        n_newton = arrays.get("n_newton", np.zeros(n, dtype=int))
        points = [
            BranchPoint(
                arrays["x"][i],
                float(arrays["lam"][i]),
                {k: _item(arrays[f"record_{k}"][i]) for k in keys if i not in missing.get(k, ())},
                arrays["tangent"][i],
                int(n_newton[i]),
                float(ds[i]),
                special=str(arrays["special"][i]),
            )
            for i in range(n)
        ]
        parameter = meta.pop("parameter")
        tangents = arrays.get("special_tangent", np.empty(0))
        specials = [
            SpecialPoint(
                d["kind"],
                float(arrays["special_lam"][j]),
                arrays["special_x"][j],
                d["test_values"],
                tuple(d["bracket"]),
                tuple(d["interval"]),
                d["index"],
                tangents[j] if tangents.size else np.empty(0),
                record={k: v for k, v in d.items() if k not in _SPECIAL_FIELDS and k != parameter},
                located=d["located"],
                message=d["message"],
            )
            for j, d in enumerate(meta.pop("special_points"))
        ]
        counters = {
            k: meta.pop(k)
            for k in (
                "success",
                "status",
                "message",
                "n_steps",
                "n_rejected",
                "n_newton",
                "n_residual",
                "n_jacobian",
                "wall_time",
            )
        }
        counters["n_chord"] = meta.pop("n_chord", 0)  # saved before chord updates
        for key in ("branch", "n_points", "provenance"):
            meta.pop(key, None)
        return cls(parameter, points, specials, meta=meta, **counters)


#: The fields of :meth:`SpecialPoint.to_json` that are not entries of its record.
_SPECIAL_FIELDS = ("kind", "bracket", "interval", "test_values", "index", "located", "message")


#: A record entry a point does not have.
_MISSING = object()


def _filler(example):
    """A stand-in of the type of ``example`` for a point without that record entry (the
    sidecar lists the points, :meth:`Branch.load` leaves it out again)."""
    if isinstance(example, (bool, np.bool_)):
        return False
    if isinstance(example, str):
        return ""
    if np.ndim(example) > 0:
        return np.empty(0, dtype=np.asarray(example).dtype)
    return np.nan


def _stack_padded(values: list) -> np.ndarray:
    """Stack per-point record entries; entries of different lengths (Hill reports as many
    multipliers as it selects) are padded with NaN."""
    arrays = [np.asarray(v) for v in values]
    shapes = {a.shape for a in arrays}
    if len(shapes) == 1:
        return np.stack(arrays)
    width = max(a.size for a in arrays)
    dtype = np.result_type(*arrays, np.float64)
    out = np.full((len(arrays), width), np.nan, dtype=dtype)
    for row, a in zip(out, arrays):
        row[: a.size] = a.ravel()
    return out


def _scalar_items(record: dict) -> dict:
    """The entries of a record fit for JSON: scalars, strings and 1-D arrays of at most
    64 entries (for example the multipliers)."""
    out = {}
    for key, value in record.items():
        if isinstance(value, np.ndarray) and (value.ndim > 1 or value.size > 64):
            continue
        out[key] = value
    return out


def _item(value):
    return value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value
