"""Saved report results: one JSON file per section result under ``results/report``.

A result is recomputed only when its file is missing or its recorded inputs differ, so an
interrupted ``beamcheck report`` resumes where it stopped.
"""
from __future__ import annotations

import json
import time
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

    def get_or_compute(self, name: str, inputs: dict, compute) -> dict:
        """The saved result for ``inputs``, or ``compute()`` saved with inputs, wall time
        and provenance (a result saved as unavailable is tried again)."""
        inputs = to_jsonable(inputs)
        saved = self.load(name)
        if saved is not None and saved.get("inputs") == inputs \
                and "unavailable" not in saved.get("data", {}):
            return saved
        start = time.perf_counter()
        data = compute()
        record = {"inputs": inputs, "data": to_jsonable(data),
                  "wall_time": time.perf_counter() - start, "provenance": provenance()}
        tmp = self.path(name).with_suffix(".tmp")
        tmp.write_text(json.dumps(record))
        tmp.replace(self.path(name))
        return record

    def all(self) -> dict:
        return {p.stem: json.loads(p.read_text()) for p in sorted(self.root.glob("*.json"))}
