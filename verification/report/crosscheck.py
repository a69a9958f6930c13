"""The converged cross-check table of the report, rendered from a saved
``beamcheck crosscheck --json`` result (verification.crosscheck.run)."""
from __future__ import annotations

import html

from verification.report.build import _fmt, table

_VERDICT_CLASS = {"agree": "pass", "disagree": "fail", "unresolved": "na"}


def crosscheck_html(result: dict) -> str:
    """The rows (both limits with their error bars, difference, combined error, verdict)
    and the modal N-sequences behind them, as HTML."""
    case = result["case"]
    rows = []
    for row in result["rows"]:
        m, f = row["modal"], row["fem"]
        rows.append([row["quantity"], m["value"], m["error"], f["value"], f["error"],
                     row["relative_difference"], row["combined_error"], row["tolerance"],
                     f"<span class='{_VERDICT_CLASS[row['verdict']]}'>{row['verdict']}</span>"])
    settings = result["settings"]
    levels = settings["modal_N"]
    history = [[name, *(side.get("sequence", {}).get(str(n)) for n in levels),
                side.get("limit", {}).get("order"), side["status"]]
               for name, side in result["modal"].items()]
    note = (f"level {_fmt(case.get('level_g_rms'), 4)} g, gravity {case.get('gravity')}; modal "
            f"N = {', '.join(map(str, levels))} (harmonic balance H = "
            f"{settings['modal_harmonics']}), FE elements "
            f"{', '.join(map(str, settings['fem_elements'])) or 'none'} (H = "
            f"{settings['fem_harmonics']}); resolutions and error estimates per side are in "
            f"the saved JSON.")
    return ("<h2>Converged cross-check</h2>"
            + table(["quantity", "modal limit", "error", "FE limit", "error", "rel. difference",
                     "combined error", "tolerance", "verdict"], rows)
            + f"<p class='note'>{html.escape(note)}</p>"
            + "<h3>Modal convergence in N</h3>"
            + table(["quantity", *(f"N = {n}" for n in levels), "order", "limit"], history))


__all__ = ["crosscheck_html"]
