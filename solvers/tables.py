"""Results as tables: pandas DataFrames (the optional ``table`` extra, imported on first
use) and the short HTML summary a notebook shows for a result (``_repr_html_``)."""

from __future__ import annotations

import html
import math

import numpy as np


def pandas():
    """The pandas module; ImportError naming the extra that installs it when missing."""
    try:
        import pandas as pd
    except ImportError as err:
        raise ImportError(
            "to_dataframe needs pandas: pip install 'beamcheck[table]' (or pip install pandas)"
        ) from err
    return pd


def dataframe(rows: list, columns: list | None = None):
    """A DataFrame of ``rows`` (dicts), with the ``columns`` first when given (in that
    order; those no row has are left out) and the others after them; a column of
    booleans with missing entries (the stability of a point where it was not computed)
    has pandas' nullable "boolean" dtype."""
    pd = pandas()
    frame = pd.DataFrame.from_records(rows) if rows else pd.DataFrame(columns=columns or [])
    if columns:
        first = [c for c in columns if c in frame.columns]
        frame = frame[first + [c for c in frame.columns if c not in first]]
    for name in frame.columns:  # True / False / missing: pandas' nullable boolean,
        values = frame[name].dropna()  # whose missing entries select nothing in a mask
        if (
            frame[name].dtype == object
            and len(values)
            and all(isinstance(v, (bool, np.bool_)) for v in values)
        ):
            frame[name] = frame[name].astype("boolean")
    return frame


def scalar_entries(record: dict) -> dict:
    """The entries of a record that fit a table cell: numbers, booleans, strings, None
    (arrays such as the multipliers are left out)."""
    out = {}
    for key, value in record.items():
        if isinstance(value, np.ndarray) and value.ndim == 0:
            value = value.item()
        if value is None or isinstance(value, (bool, int, float, str, np.number, np.bool_)):
            out[key] = value.item() if isinstance(value, (np.number, np.bool_)) else value
    return out


def cell(value, digits: int = 8) -> str:
    """A value as table text: floats to ``digits`` significant digits, None as a dash."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return str(value)


def html_summary(
    title: str, items: list, table: list | None = None, columns: list | None = None
) -> str:
    """The notebook display of a result: ``title``, a two-column list of (name, value)
    ``items`` and, when given, a ``table`` of rows (dicts) with ``columns``."""
    parts = [f"<div><strong>{html.escape(title)}</strong>", "<table>"]
    parts += [
        f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
        f"<td style='text-align:left'>{html.escape(cell(v))}</td></tr>"
        for k, v in items
    ]
    parts.append("</table>")
    if table:
        columns = columns or list(table[0])
        parts.append(
            "<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in columns) + "</tr>"
        )
        parts += [
            "<tr>" + "".join(f"<td>{html.escape(cell(row.get(c)))}</td>" for c in columns) + "</tr>"
            for row in table
        ]
        parts.append("</table>")
    parts.append("</div>")
    return "\n".join(parts)


def branch_rows(branch, special: bool = False) -> list:
    """The rows of :meth:`solvers.results.Branch.table`."""
    name = branch.parameter
    if special:
        return [
            {
                "kind": sp.kind,
                name: sp.lam,
                "located": sp.located,
                "index": sp.index,
                "bracket_low": min(sp.bracket),
                "bracket_high": max(sp.bracket),
                **scalar_entries(sp.record),
                "message": sp.message,
            }
            for sp in branch.special_points
        ]
    return [
        {**scalar_entries(pt.record), name: pt.lam, "special": pt.special} for pt in branch.points
    ]


def branch_html(branch) -> str:
    """The notebook display of a :class:`~solvers.results.Branch`."""
    return html_summary(
        f"Branch in {branch.parameter}",
        [
            ("points", len(branch.points)),
            ("steps", branch.n_steps),
            ("success", branch.success),
            ("message", branch.message),
            ("wall time [s]", branch.wall_time),
        ],
        branch_rows(branch, special=True),
        ["kind", branch.parameter, "located"],
    )


__all__ = [
    "branch_html",
    "branch_rows",
    "cell",
    "dataframe",
    "html_summary",
    "pandas",
    "scalar_entries",
]
