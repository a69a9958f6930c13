"""Numbers quoted in the prose pages, computed at every build from the results snapshot
and the code (MyST substitutions, ``{{ name }}`` in a page): the explanation pages quote
results without typing them."""

from __future__ import annotations

import math

from beamcheck_docs.markdown import error, number


def _row(snapshot: dict, section: str, quantity: str) -> dict | None:
    data = snapshot["sections"].get(section)
    return next((r for r in data["rows"] if r["quantity"] == quantity), None) if data else None


def _effect(row: dict | None) -> float | None:
    """The FE effect of extension and shear of a cross-check row, relative."""
    if row is None or row["fem"].get("extensibility") is None or not row["modal"]["value"]:
        return None
    return -row["fem"]["extensibility"] / abs(row["modal"]["value"])


def _percent(value: float) -> str:
    return f"{100 * value:+.2f} %"


def substitutions(snapshot: dict) -> dict[str, str]:
    """name -> text of every number the prose pages quote ('-' where the snapshot lacks
    the section)."""
    from physics import Case, SIData

    out: dict[str, str] = {
        "J_d_paper": number(Case.paper().J_d, 2),
        "J_d_si": number(Case.from_si().J_d, 2),
    }
    T0 = SIData().T0_si
    freq = snapshot["sections"].get("frequencies")
    if freq:
        paper = freq["paper"]
        n6 = next(r for r in freq["modal"] if r["N"] == 6)
        exact_g, exact_0 = freq["exact_gravity"][0], freq["exact_no_gravity"][0]
        out |= {
            "omega1_paper": number(paper["omega_1_gravity"]),
            "omega1_paper_ng": number(paper["omega_1_no_gravity"]),
            "omega1_N6": number(n6["gravity"][0], 7),
            "omega1_N6_ng": number(n6["no_gravity"][0], 7),
            "omega1_exact": number(exact_g, 7),
            "omega1_exact_ng": number(exact_0, 7),
            "omega1_paper_rel": _percent(paper["omega_1_gravity"] / exact_g - 1),
            "omega1_paper_ng_rel": _percent(paper["omega_1_no_gravity"] / exact_0 - 1),
            "f1_measured": number(paper["measured_f1_Hz"]),
            "omega1_measured": number(2 * math.pi * paper["measured_f1_Hz"] * T0, 5),
            "f1_model": number(exact_g / (2 * math.pi * T0), 3),
        }
    out["T0"] = number(T0, 5)
    thr = snapshot["sections"].get("threshold")
    if thr:
        n6 = next(r for r in thr["rows"] if r["N"] == 6)
        out |= {
            "threshold_N6": number(n6["level_g_rms"], 5),
            "threshold_paper": number(thr["paper"]),
            "threshold_rel": _percent(n6["level_g_rms"] / thr["paper"] - 1),
            "threshold_Omega": number(n6["Omega"], 6),
            "threshold_ratio": number(n6["Omega_over_omega_1"], 6),
        }
    for quantity in ("omega1", "threshold", "fold_Omega", "fold_psi", "fold_u", "peak_u"):
        out[f"ext_{quantity}"] = error(_effect(_row(snapshot, "crosscheck_0.20", quantity)))
    rows = snapshot["sections"].get("crosscheck_0.20", {}).get("rows", [])
    diffs = [abs(r["relative_difference"]) for r in rows if r["relative_difference"] is not None]
    out["crosscheck_max_diff"] = error(max(diffs)) if diffs else "-"
    verdicts = [r["verdict"] for r in rows]
    out["crosscheck_agree"] = f"{verdicts.count('agree')} of {len(verdicts)}"
    return out
