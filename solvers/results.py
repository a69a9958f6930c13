"""Result objects: arrays in ``.npz`` plus a JSON sidecar with inputs and provenance."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from solvers.provenance import provenance


def to_jsonable(value):
    """Convert numpy scalars/arrays (and nested containers) to JSON-ready Python objects."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return {"real": value.real.tolist(), "imag": value.imag.tolist()}
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, complex):
        return {"real": value.real, "imag": value.imag}
    return value


def save_npz_with_sidecar(path: str | Path, arrays: dict, meta: dict) -> Path:
    """Write ``path.npz`` and ``path.json`` (meta plus provenance)."""
    path = Path(path).with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path.with_suffix(".npz"), **arrays)
    sidecar = dict(meta)
    sidecar["provenance"] = provenance()
    path.with_suffix(".json").write_text(json.dumps(to_jsonable(sidecar), indent=2))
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

    def counters(self) -> dict:
        return {"success": self.success, "status": self.status, "message": self.message,
                "n_steps": self.n_steps, "n_newton": self.n_newton,
                "n_rejected": self.n_rejected, "wall_time": self.wall_time}

    def to_json(self) -> dict:
        return to_jsonable({**self.counters(), **self.meta, "provenance": provenance()})

    def save(self, path: str | Path) -> Path:
        return save_npz_with_sidecar(path, {"tau": self.tau, "q": self.q, "v": self.v},
                                     {**self.counters(), **self.meta})
