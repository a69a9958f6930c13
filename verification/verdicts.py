"""Every compared quantity, its tolerance and its verdict rule, in one place.

Two kinds of verdict:

* **agreement rows** of the report (:func:`agreement`): a value of one model against an
  exact value, the paper, another method or the other model, with a tolerance on the
  relative (or absolute) difference; verdict "pass", "fail", or "missing" when the
  sections it reads were computed but lack the value;
* **cross-check rows** (:func:`crosscheck_row`): the two models' converged limits with
  their error bars; "agree" when the difference lies within the combined error bar and
  that bar within the tolerance, "disagree" when the difference exceeds the bar, else
  "unresolved".

The report computes the agreement rows from its saved sections after they are computed and
saves them with their verdicts (section ``verdicts``); :func:`outcome` turns saved verdicts
and failed sections into the command's exit status. Nothing here draws or formats.

The module is long because it is the one table of every compared quantity, its tolerance and
its rule, kept together so that a verdict is read in one place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# --- tolerances ---------------------------------------------------------------------------

#: Cross-check tolerance on the combined error bar, relative to the modal limit: 1e-5 for
#: the frequencies, the threshold and the fold frequency, 1e-4 for the tip values at the
#: fold and at the peaks, 1e-5 for the static tip values of a sagged beam.
CROSSCHECK_TOLERANCE = (
    {
        name: 1e-5
        for name in ("omega1", "omega1_no_gravity", "threshold", "pd_low", "pd_high", "fold_Omega")
    }
    | {name: 1e-4 for name in ("fold_w", "fold_psi", "fold_u", "peak_w", "peak_psi", "peak_u")}
    | {name: 1e-5 for name in ("static_w", "static_psi", "static_u")}
)
#: Backbone cross-check tolerance, relative to the modal limit: 1e-5 for the frequencies at
#: the compared tip rotations (verification.backbone_check).
BACKBONE_TOLERANCE = {f"backbone_Omega_{a:g}": 1e-5 for a in (0.5, 1.0, 1.5, 2.0)}
#: Modal omega_1 at its finest N against the exact roots (the algebraic N^-3 convergence
#: leaves about 1e-6 at N = 20).
MODAL_FREQUENCY_TOL = 2e-5
#: The paper's omega_1 and threshold are its N = 6 model's, rounded to 4-5 digits.
PAPER_FREQUENCY_TOL = 2e-3
PAPER_THRESHOLD_TOL = 5e-3
#: FE omega_1 on 32 or more linear elements against heavy-column shooting.
FE_FREQUENCY_TOL = 1e-4
#: The tongue's minimum (continued curve) against the linear Floquet threshold.
TONGUE_MINIMUM_TOL = 1e-8
#: FE-vs-modal steady states by time integration (transients, --quick): 5e-3, the time-step
#: error amplified by the weak attraction; 1e-2 at Omega = 3.65, next to the lower tongue
#: edge, where the branch is steep and the modal N = 6 reference is itself off by ~5e-3
#: from N = 12.
STEADY_TOL = 5e-3
STEADY_TOL_BY_OMEGA = {3.65: 1e-2}
#: Time integration extrapolated in dt against the same model's harmonic-balance branch.
TIME_INTEGRATION_TOL = 1e-4
#: Modal harmonic balance at its largest H against shooting, at the fold.
HB_VS_SHOOTING_TOL = 2e-6
#: Period-doubling points of the branch against the linear Floquet tongue edges
#: (absolute, in Omega).
PD_EDGE_TOL = 1e-6
#: FE branch points against the modal PD points (absolute, in Omega) and FE fold values
#: against the modal N = 6 ones (relative): N = 6 is the coarse side.
FE_EDGE_TOL = 5e-4
FE_FOLD_TOL = 5e-3
#: FE benchmarks: the best error within 60 unknowns against the p-converged value.
FE_ORDER_TOL = 1e-8
FE_ORDER_UNKNOWNS = 60

#: AUTO-07p against beamcheck's step-converged shooting of the same modal model
#: (relative): the PD points, the fold Omega, the tip maxima at the fold (AUTO's
#: collocation at NTST 100, NCOL 4 is converged to about 1e-9 in the fold Omega).
AUTO_TOLERANCE = {
    "pd_low": 1e-8,
    "pd_high": 1e-8,
    "fold_Omega": 1e-7,
    "fold_w": 2e-6,
    "fold_psi": 2e-6,
    "fold_u": 2e-6,
}

LEVELS = ("0.15", "0.20", "0.25")
TIP_KEYS = ("w_tip_max", "psi_tip_max", "u_tip_max")


def steady_tolerance(Omega: float) -> float:
    return STEADY_TOL_BY_OMEGA.get(round(Omega, 2), STEADY_TOL)


# --- agreement rows -----------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """One agreement row: ``value`` of ``label`` against ``reference`` of ``source``."""

    quantity: str
    label: str
    value: float | None
    source: str
    reference: float | None
    tolerance: float
    relative: bool = True

    def to_dict(self) -> dict:
        out = {
            "quantity": self.quantity,
            "label": self.label,
            "value": self.value,
            "source": self.source,
            "reference": self.reference,
            "tolerance": self.tolerance,
            "relative": self.relative,
            "difference": None,
            "verdict": "missing",
        }
        if self.value is None or self.reference is None:
            return out
        diff = abs(self.value - self.reference)
        if self.relative:
            diff /= abs(self.reference)
        out.update(difference=diff, verdict="pass" if diff <= self.tolerance else "fail")
        return out


def _data(results: dict, name: str) -> dict | None:
    """The saved data of section ``name``, None when absent or failed."""
    record = results.get(name)
    if record is None or record.get("status", "done") == "failed":
        return None
    return record.get("data")


def _fold(frc: dict | None) -> dict | None:
    """The located fold of a saved frequency-response record."""
    if not frc:
        return None
    return next((sp for sp in frc.get("special_points", []) if sp["kind"] == "fold"), None)


def pd_points(frc: dict) -> list:
    """The tongue edges of a frequency-response record: the PD points of shooting, the
    branch points (at the full H) of harmonic balance."""
    if "tongue_edges" in frc:
        edges = frc["tongue_edges"]
        return [v for v in (edges["low"], edges["high"]) if v is not None]
    return [sp["Omega"] for sp in frc.get("special_points", []) if sp["kind"] == "PD"]


def method_label(frc: dict) -> str:
    """ "HB H=..." of a harmonic-balance frequency-response record, else "shooting"."""
    return f"HB H={frc['n_harmonics']}" if "n_harmonics" in frc else "shooting"


def _frequency_rows(results: dict) -> list:
    d = _data(results, "frequencies")
    if d is None:
        return []
    exact_ng, exact_g = d["exact_no_gravity"][0], d["exact_gravity"][0]
    modal = {r["N"]: r for r in d["modal"]}
    top = max(modal)
    rows = [
        Row(
            "ω1 no gravity",
            f"modal N={top}",
            modal[top]["no_gravity"][0],
            "exact root",
            exact_ng,
            MODAL_FREQUENCY_TOL,
        ),
        Row(
            "ω1 gravity",
            f"modal N={top}",
            modal[top]["gravity"][0],
            "heavy-column shooting",
            exact_g,
            MODAL_FREQUENCY_TOL,
        ),
        Row(
            "ω1 gravity",
            "modal N=6",
            modal.get(6, modal[top])["gravity"][0],
            "paper",
            d["paper"]["omega_1_gravity"],
            PAPER_FREQUENCY_TOL,
        ),
    ]
    for element in ("reissner", "corotational"):
        fine = [r for r in d["fem"] if r["element"] == element and r["n_el"] >= 32]
        if fine:
            rows.append(
                Row(
                    "ω1 gravity",
                    f"FE {element} {fine[0]['n_el']} el.",
                    fine[0]["gravity"][0],
                    "heavy-column shooting",
                    exact_g,
                    FE_FREQUENCY_TOL,
                )
            )
    return rows


def _threshold_row(results: dict) -> list:
    d = _data(results, "threshold")
    if d is None:
        return []
    th6 = next(r for r in d["rows"] if r["N"] == 6)
    return [
        Row(
            "threshold [g RMS]",
            "modal N=6",
            th6["level_g_rms"],
            "paper",
            d["paper"],
            PAPER_THRESHOLD_TOL,
        )
    ]


def curve_label(curves: dict) -> str:
    """How the modal tongue was computed: the PD curve of shooting or the branch-point
    curve of harmonic balance (the period-2 problem's view of the same points)."""
    if curves.get("method", "shooting") == "shooting":
        return "PD curve, shooting N=6"
    H = curves.get("harmonics", {})
    return f"BP curve, HB N=6 H={H.get('tongue')}; fold curve H={H.get('fold')}"


def _curve_rows(results: dict) -> list:
    d, th = _data(results, "curves"), _data(results, "threshold")
    if d is None or th is None:
        return []
    minimum = next((sp for sp in d["tongue"]["special_points"] if sp["kind"] == "minimum"), None)
    th6 = next(r for r in th["rows"] if r["N"] == 6)
    return [
        Row(
            "tongue minimum a_x (curve) vs threshold",
            curve_label(d),
            minimum["a_x"] if minimum else None,
            "linear Floquet N=6",
            th6["a_x"],
            TONGUE_MINIMUM_TOL,
        )
    ]


def _steady_rows(results: dict) -> list:
    """The FE transients against the modal ones (--quick), and each integrator's steady
    states extrapolated in dt against its model's harmonic-balance branch."""
    runs = {}
    maps = []
    for name in ("steady_modal", "steady_fem_reissner"):
        d = _data(results, name)
        if d is None:
            continue
        runs[d["label"]] = {r["Omega"]: r for r in d["runs"]}
        if "time_integration" in d:
            maps.append(d["time_integration"])
    fe = _data(results, "frc_fem_0.20")
    if fe and "time_integration" in fe:
        maps.append(fe["time_integration"])
    rows = []
    modal = runs.get("modal N=6", {})
    for label, by_Omega in runs.items():
        if not label.startswith("FE"):
            continue
        for Omega, run in by_Omega.items():
            reference = modal.get(Omega)
            for key in ("w_tip_max", "psi_tip_max"):
                rows.append(
                    Row(
                        f"steady {key} (0.20 g, Ω={Omega:.2f}), transient",
                        label,
                        run.get(key),
                        "modal N=6",
                        reference.get(key) if reference else None,
                        steady_tolerance(Omega),
                    )
                )
    for d in maps:
        for r in d["rows"]:
            for key in TIP_KEYS:
                rows.append(
                    Row(
                        f"{key} (0.20 g, Ω={r['Omega']:.2f}), time integration dt→0 vs HB",
                        f"{d['label']} {r['method']}",
                        r[key]["limit"]["value"],
                        f"HB H={d['n_harmonics']}",
                        r["branch"][key],
                        TIME_INTEGRATION_TOL,
                    )
                )
    return rows


def _hb_modal_rows(results: dict) -> list:
    d, shooting = _data(results, "hb_modal"), _data(results, "frc_modal_0.20")
    if d is None or shooting is None:
        return []
    fold = _fold(shooting)
    best = max(d["rows"], key=lambda r: r["H"])
    reference = {"fold_Omega": fold["Omega"], **{k: fold[k] for k in TIP_KEYS}} if fold else {}
    return [
        Row(
            f"modal HB H={best['H']} vs shooting: {key} at the fold 0.20 g",
            "HB",
            best.get(key),
            "shooting",
            reference.get(key),
            HB_VS_SHOOTING_TOL,
        )
        for key in ("fold_Omega", *TIP_KEYS)
    ]


def _frc_rows(results: dict) -> list:
    """The PD points of the modal branches against the linear Floquet edges, and the
    FE branch at 0.20 g (the finest closed mesh of the refinement table, else the
    default mesh) against the modal one: branch points and the fold."""
    rows = []
    th = _data(results, "threshold")
    for lv in LEVELS:
        d = _data(results, f"frc_modal_{lv}")
        if d is None or th is None or lv not in th["edges_N6"]:
            continue
        pd, edges, label = pd_points(d), th["edges_N6"][lv], f"{method_label(d)} N=6"
        for i, side in enumerate(("low", "high")):
            rows.append(
                Row(
                    f"PD Ω {side} {lv} g",
                    label,
                    pd[i] if len(pd) == 2 else None,
                    "linear Floquet N=6",
                    edges[f"Omega_{side}"],
                    PD_EDGE_TOL,
                    relative=False,
                )
            )
    fe, modal = _data(results, "frc_fem_0.20"), _data(results, "frc_modal_0.20")
    if fe is None or modal is None:
        return rows
    fe_row = finest_fe_row(results)
    label = f"FE HB {fe_row['n_el']} el. H={fe_row['H']}"
    pd = [sp["Omega"] for sp in modal.get("special_points", []) if sp["kind"] == "PD"]
    for i, side in enumerate(("low", "high")):
        rows.append(
            Row(
                f"branch point Ω {side} 0.20 g",
                label,
                fe_row.get(f"bp_{side}"),
                "modal N=6",
                pd[i] if len(pd) == 2 else None,
                FE_EDGE_TOL,
                relative=False,
            )
        )
    fold = _fold(modal) or {}
    rows.append(
        Row(
            "fold Ω 0.20 g",
            label,
            fe_row.get("fold_Omega"),
            "modal N=6",
            fold.get("Omega"),
            FE_FOLD_TOL,
        )
    )
    rows += [
        Row(
            f"{key} at the fold 0.20 g",
            label,
            fe_row.get(key),
            "modal N=6",
            fold.get(key),
            FE_FOLD_TOL,
        )
        for key in TIP_KEYS
    ]
    return rows


def refinement_row(frc: dict, n_el: int, order: int, H: int) -> dict:
    """One row of the FE refinement tables from a saved frequency-response record: its
    tongue edges, the located hardening fold and the tip maxima there (only for a branch
    that closed: an unclosed branch's folds are spurious), and the cost."""
    folds = [sp for sp in frc["special_points"] if sp["kind"] == "fold"]
    fold = max(folds, key=lambda sp: sp["Omega"], default=None)
    edges = frc.get("tongue_edges", {})
    branch = frc.get("branch") or []
    row = {
        "n_el": n_el,
        "order": order,
        "n_unknowns": 3 * n_el * order,
        "H": H,
        "success": frc["success"],
        "message": frc["message"],
        "wall_time": frc["wall_time"],
        "n_points": len(branch),
        "n_folds": len(folds),
        "n_newton": frc.get("counters", {}).get("n_newton"),
        "bp_low": edges.get("low"),
        "bp_high": edges.get("high"),
        "hb_tail_max": max((p.get("hb_tail", 0.0) for p in branch), default=None),
    }
    if fold is not None and frc["success"]:
        row.update(fold_Omega=fold["Omega"], **{k: fold[k] for k in TIP_KEYS})
    return row


def fe_rows(results: dict, name: str) -> list:
    """Rows of an FE refinement section with the frc_fem_0.20 branch's row merged in, in
    order of H (harmonics table) or of unknowns (mesh table)."""
    d = _data(results, name)
    rows = list(d["rows"]) if d else []
    fe = _data(results, "frc_fem_0.20")
    if fe and fe.get("branch"):
        mesh = fe["mesh"]
        rows.append(refinement_row(fe, mesh["n_el"], mesh["order"], fe["n_harmonics"]))
    key = "H" if name == "fe_hb_harmonics" else "n_unknowns"
    return sorted(rows, key=lambda r: (r.get(key) or 0, r["n_el"]))


def finest_fe_row(results: dict) -> dict:
    """The finest FE mesh whose branch closed (the default one without the mesh section):
    the FE side of the FE-vs-modal rows."""
    closed = [r for r in fe_rows(results, "fe_hb_elements") if r["success"]]
    if closed:
        return closed[-1]
    fe = _data(results, "frc_fem_0.20") or {}
    return refinement_row(fe, fe["mesh"]["n_el"], fe["mesh"]["order"], fe["n_harmonics"])


def _fe_order_rows(results: dict) -> list:
    d = _data(results, "fe_order")
    if d is None:
        return []
    rows = []
    for study in d["studies"]:
        within = [r for r in study["p_refinement"] if r["n_unknowns"] <= FE_ORDER_UNKNOWNS]
        best = min(within, key=lambda r: r["error"]) if within else None
        rows.append(
            Row(
                f"FE {study['benchmark']}, <= {FE_ORDER_UNKNOWNS} unknowns vs p-converged",
                f"{best['n_unknowns']} unknowns" if best else "-",
                best["error"] if best else None,
                "target",
                0.0,
                FE_ORDER_TOL,
                relative=False,
            )
        )
    return rows


def auto_verdict(quantity: str, value: float | None, auto: float | None) -> str:
    """ "pass" when ``value`` is within AUTO_TOLERANCE of AUTO-07p's ``auto`` (relative),
    "fail" when not, "missing" without both."""
    return Row(quantity, "beamcheck", value, "AUTO-07p", auto, AUTO_TOLERANCE[quantity]).to_dict()[
        "verdict"
    ]


def _auto_rows(results: dict) -> list:
    """The AUTO-07p section's comparisons (none when it was skipped: no AUTO-07p)."""
    d = _data(results, "auto07p")
    if not d or d.get("skipped"):
        return []
    return [
        Row(
            f"{r['quantity']} {r['case']} N={r['N']}, AUTO-07p",
            "shooting dt→0",
            r.get("shooting_dt0"),
            "AUTO-07p",
            r["auto07p"],
            AUTO_TOLERANCE[r["quantity"]],
        )
        for r in d["rows"]
    ]


#: The agreement rules in the report's order, each reading the saved sections.
RULES = (
    _frequency_rows,
    _threshold_row,
    _curve_rows,
    _steady_rows,
    _frc_rows,
    _fe_order_rows,
    _hb_modal_rows,
    _auto_rows,
)


def agreement(results: dict) -> list:
    """Every agreement row (as dicts, with difference and verdict) that the saved
    ``results`` (section name -> record) support."""
    return [row.to_dict() for rule in RULES for row in rule(results)]


# --- cross-check rows ---------------------------------------------------------------------


def crosscheck_row(name: str, modal: dict, fem: dict, tolerance: float) -> dict:
    """One cross-check row: both limits, their difference, the combined error (root sum of
    squares) and the verdict: "agree" when the difference is within the combined error
    and the combined error within the tolerance (relative to the modal value), "disagree"
    when the difference exceeds the combined error, else "unresolved" (a side without a
    resolved limit, or error bars wider than the tolerance)."""
    row = {
        "quantity": name,
        "modal": {k: modal.get(k) for k in ("value", "error", "resolution")},
        "fem": {k: fem.get(k) for k in ("value", "error", "resolution", "extensibility")},
        "difference": None,
        "relative_difference": None,
        "combined_error": None,
        "tolerance": tolerance,
        "verdict": "unresolved",
    }
    if modal.get("value") is None or fem.get("value") is None:
        return row
    difference = fem["value"] - modal["value"]
    row["difference"] = difference
    row["relative_difference"] = difference / abs(modal["value"])
    if modal.get("error") is None or fem.get("error") is None:
        return row
    combined = math.hypot(modal["error"], fem["error"])
    row["combined_error"] = combined
    resolved = modal["status"] != "unresolved" and fem["status"] != "unresolved"
    if abs(difference) > combined and resolved:
        row["verdict"] = "disagree"
    elif resolved and combined <= tolerance * abs(modal["value"]):
        row["verdict"] = "agree"
    return row


def level_rows(results: list) -> list:
    """The cross-check rows of the cross-check at several levels (one result per level,
    verification.crosscheck.levels), each named with its level ("fold_w at 0.2 g"),
    with ``level`` and, for a row its refinement left unresolved, ``need``: the raise it
    needs and why it was not made (verification.crosscheck.refine)."""
    rows = []
    for result in results:
        level = result["case"]["level_g_rms"]
        needs = _needs(result.get("refinement"))
        rows += [
            dict(row, quantity=f"{row['quantity']} at {level:.6g} g", level=level)
            | ({"need": needs[row["quantity"]]} if row["quantity"] in needs else {})
            for row in result["rows"]
        ]
    return rows


def _needs(refinement: dict | None) -> dict:
    """{quantity: "needs <raise> (<why>)"} of a refinement record's unresolved rows."""
    out = {}
    for need in (refinement or {}).get("needs", []):
        raised = need["raise"] and ", ".join(f"{k} -> {v['to']}" for k, v in need["raise"].items())
        out[need["quantity"]] = f"needs {raised or '-'} ({need['why']})"
    return out


# --- the outcome of a command -------------------------------------------------------------

PASSING = ("pass", "agree")


def outcome(agreement_rows=(), crosscheck_rows=(), failures=()) -> dict:
    """``{"passed": bool, "problems": [...]}`` from saved verdicts: every agreement row
    must pass, every cross-check row agree, nothing may have failed (``failures``: (what,
    why) pairs); each problem is a one-line string naming what did not pass."""
    problems = [f"{what} failed: {reason}" for what, reason in failures]
    problems += [
        f"{r['quantity']} ({r['label']} vs {r['source']}): {r['verdict']}"
        for r in agreement_rows
        if r["verdict"] not in PASSING
    ]
    problems += [
        f"cross-check {r['quantity']}: {r['verdict']}" + (f", {r['need']}" if r.get("need") else "")
        for r in crosscheck_rows
        if r["verdict"] not in PASSING
    ]
    return {"passed": not problems, "problems": problems}


__all__ = [
    "AUTO_TOLERANCE",
    "BACKBONE_TOLERANCE",
    "CROSSCHECK_TOLERANCE",
    "auto_verdict",
    "RULES",
    "Row",
    "agreement",
    "crosscheck_row",
    "fe_rows",
    "level_rows",
    "finest_fe_row",
    "method_label",
    "outcome",
    "pd_points",
    "refinement_row",
    "steady_tolerance",
]
