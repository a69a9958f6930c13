"""Saved report results: one JSON file per section result under ``results/report``.

A result is recomputed only when its file is missing or its recorded inputs differ, so an
interrupted ``beamcheck report`` resumes where it stopped.
"""
from __future__ import annotations

import json
from pathlib import Path

from solvers.provenance import provenance
from solvers.results import to_jsonable


class ResultStore:
    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    def path(self, name: str) -> Path:
        return self.root / f"{name}.json"

    def load(self, name: str) -> dict | None:
        p = self.path(name)
        return json.loads(p.read_text()) if p.exists() else None

    def is_fresh(self, name: str, inputs: dict) -> bool:
        """Saved for exactly these inputs (a result saved as unavailable is not fresh)."""
        saved = self.load(name)
        return (saved is not None and saved.get("inputs") == to_jsonable(inputs)
                and "unavailable" not in saved.get("data", {}))

    def save(self, name: str, inputs: dict, data: dict, wall_time: float) -> dict:
        """Write one result atomically with its inputs, wall time and provenance."""
        record = {"inputs": to_jsonable(inputs), "data": to_jsonable(data),
                  "wall_time": wall_time, "provenance": provenance()}
        tmp = self.path(name).with_suffix(".tmp")
        tmp.write_text(json.dumps(record))
        tmp.replace(self.path(name))
        return record

    def all(self) -> dict:
        return {p.stem: json.loads(p.read_text()) for p in sorted(self.root.glob("*.json"))}
