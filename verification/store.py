"""The result store of studies and of the report: one JSON file per record,
``<root>/<key>.json``, written atomically (a temporary file renamed), so that a record is
whole or absent and an interrupted run resumes from what it finished.

A record holds its inputs, its payload (a study point's ``value``, a report section's
``data``), its wall time and the provenance (version, git commit) of the code that made
it. Records are strict JSON: a missing value is null, never NaN or Infinity.
"""

from __future__ import annotations

import json
from pathlib import Path

from solvers.provenance import provenance
from solvers.results import to_jsonable


class ResultStore:
    """Records keyed by name (a report section) or by input hash (a study point).

    Parameters
    ----------
    root : directory of the JSON files (created on the first save).
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, key: str) -> Path:
        """The file of record ``key`` (a section name or an input hash)."""
        return self.root / f"{key}.json"

    def __contains__(self, key: str) -> bool:
        return self.path(key).exists()

    def load(self, key: str) -> dict | None:
        """The record ``key``, or None when there is none."""
        path = self.path(key)
        return json.loads(path.read_text()) if path.exists() else None

    def holds(self, key: str, inputs: dict) -> bool:
        """Whether record ``key`` exists and was made from exactly ``inputs``."""
        saved = self.load(key)
        return saved is not None and saved.get("inputs") == to_jsonable(inputs)

    def save(self, key: str, inputs: dict, wall_time: float, **payload) -> dict:
        """Write record ``key`` atomically.

        Parameters
        ----------
        key : the record's name or input hash.
        inputs : what the result was computed from (compared by :meth:`holds`).
        wall_time : seconds it took.
        **payload : the result fields (``value`` of a study point, ``data`` of a report
            section, ...).

        Returns
        -------
        dict : the record as written (JSON types), with the provenance.
        A non-finite number in the payload is written as null (solvers.results.to_jsonable).
        """
        record = to_jsonable(
            {"inputs": inputs, **payload, "wall_time": wall_time, "provenance": provenance()}
        )
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.path(key).with_suffix(".tmp")
        tmp.write_text(json.dumps(record, allow_nan=False))
        tmp.replace(self.path(key))
        return record

    def all(self) -> dict:
        """Every record of the store, by key."""
        return {p.stem: json.loads(p.read_text()) for p in sorted(self.root.glob("*.json"))}
