"""Results that are their own JSON: a dict (the layout the commands print and the report
saves, unchanged) with methods to save, load, draw and tabulate it, as
``scipy.optimize.OptimizeResult`` is a dict with attribute access. The cross-check
(verification.crosscheck CrosscheckResult) and the convergence study
(verification.convergence ConvergenceResult) are of this kind."""

from __future__ import annotations

import json
from pathlib import Path

from physics.errors import BadInput
from solvers.results import to_jsonable


class JSONResult(dict):
    """A result dict with :meth:`to_json`, :meth:`save` and :meth:`load`; subclasses add
    ``plot``, ``to_dataframe`` and the notebook display (``summary_items``)."""

    #: What the result is, for its display.
    title = "result"

    def to_json(self) -> dict:
        """The plain dict (strict JSON: missing values None)."""
        return to_jsonable(dict(self))

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to the JSON file ``path`` (what ``--out`` and ``--json``
        write); :meth:`load` reads it back."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=1, allow_nan=False))
        return path

    @classmethod
    def load(cls, path: str | Path):
        """The result in the JSON file ``path`` (written by :meth:`save`, by the command's
        ``--out`` or by its ``--json`` output redirected to a file)."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise BadInput(
                f"path must be a JSON file of a {cls.title}, got {str(path)!r}: {err}"
            ) from err
        missing = (
            [k for k in cls.required if k not in data]
            if isinstance(data, dict)
            else list(cls.required)
        )
        if missing:
            raise BadInput(f"{str(path)!r} is not a {cls.title}: it lacks {missing}")
        return cls(data)

    #: The entries a saved result of this kind has.
    required: tuple = ()

    def summary_items(self) -> list:
        """(name, value) pairs of the notebook display."""
        return []

    def summary_table(self) -> tuple:
        """(rows, columns) of the notebook display's table."""
        return [], []

    def __repr__(self) -> str:
        from solvers.tables import cell

        items = ", ".join(f"{k}={cell(v, 6)}" for k, v in self.summary_items()[:4])
        return f"{type(self).__name__}({items})"

    def _repr_html_(self) -> str:
        from solvers.tables import html_summary

        rows, columns = self.summary_table()
        return html_summary(self.title, self.summary_items(), rows, columns)


__all__ = ["JSONResult"]
