"""Render ``report/index.html`` from saved results only: each section's saved data turned
into a small view (rows, figures as data URIs) and drawn by its Jinja2 template
(``templates/``); the verdicts are read from the saved VERDICTS record
(verification.verdicts computed them), never decided here.

This module is long because it is the one place that turns every section's saved layout
into its view; each view is a short function named after its section.
"""

from __future__ import annotations

import math
from pathlib import Path

import jinja2
import numpy as np
from markupsafe import Markup, escape

from solvers.provenance import provenance
from verification import verdicts
from verification.report import figures
from verification.report.renders import Renders
from verification.report.schedule import VERDICTS
from verification.report.sections.primary import CONFIGURATIONS, crosscheck_section
from verification.report.sections.studies import (
    CROSSCHECK_LEVELS,
    CROSSCHECKS,
    FORCED_CROSSCHECKS,
)

STYLE = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;
color:#222}
table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}
td.l,th.l{text-align:left}.pass{color:#080;font-weight:bold}.fail{color:#b00;font-weight:bold}
.na{color:#888}img{max-width:100%;margin:0.5em 0}h2{border-bottom:1px solid #ddd;margin-top:2em}
.note{background:#f8f8f0;border-left:3px solid #cc9;padding:0.4em 0.8em;font-size:0.9em}
.failures{background:#fdecec;border:2px solid #b00;padding:0.2em 1em;color:#700}
nav ul{margin:0.2em 0;padding-left:1.4em}nav li{margin:0.1em 0}
figure{margin:0.5em 0}img.render{max-width:48%;vertical-align:top;margin-right:1%}"""

# Records on <body> how many figures decoded, for the headless-browser test.
IMAGE_CHECK = """window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-ok', ok);
});"""

VERDICT_CLASS = {
    "pass": "pass",
    "agree": "pass",
    "fail": "fail",
    "disagree": "fail",
    "missing": "fail",
    "unresolved": "na",
}
LEVELS = verdicts.LEVELS


def number(x, digits: int = 7) -> str:
    """A cell value as text: numbers to ``digits`` significant digits, None as a dash."""
    if x is None:
        return "—"
    if isinstance(x, bool) or isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}" if math.isfinite(x) else "nan"
    return str(x)


def _cell(x):
    return x if isinstance(x, Markup) else escape(number(x))


def verdict_span(verdict: str) -> Markup:
    return Markup(f"<span class='{VERDICT_CLASS[verdict]}'>{escape(verdict)}</span>")


class Headings:
    """The page's h2/h3 headings in document order, each with its anchor, collected while
    the templates render (the table of contents)."""

    def __init__(self):
        self.items = []

    def __call__(self, level: int, title: str) -> Markup:
        ident = f"sec{len(self.items) + 1}"
        self.items.append((level, ident, title))
        return Markup(f"<h{level} id='{ident}'>{escape(title)}</h{level}>")

    def contents(self) -> list:
        """[(id, title, [(id, title) of its h3s])] of the h2 headings."""
        out = []
        for level, ident, title in self.items:
            if level == 2 or not out:
                out.append((ident, title, []))
            else:
                out[-1][2].append((ident, title))
        return out


def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("verification.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["num"] = number
    env.filters["cell"] = _cell
    env.globals["verdict"] = verdict_span
    return env


def _data(results: dict, name: str):
    """(data, None) of a saved section, or (None, why it is absent)."""
    rec = results.get(name)
    if rec is None:
        return None, f"{name}: not computed"
    if rec.get("status") == "failed":
        return None, f"{name}: failed ({rec.get('error')})"
    return rec["data"], None


# --- views, one per section ---------------------------------------------------------------


def view_verdicts(results: dict) -> dict:
    saved = results.get(VERDICTS, {}).get("data") or {"agreement": [], "problems": []}
    rows = [
        [
            r["quantity"],
            r["label"],
            r["value"],
            r["source"],
            r["reference"],
            r["difference"],
            r["tolerance"],
            verdict_span(r["verdict"]),
        ]
        for r in saved["agreement"]
    ]
    return {"rows": rows}


def view_case(results: dict) -> dict:
    d, err = _data(results, "case")
    if err:
        return {"error": err}
    paper, si = d["paper"], d["from_si"]
    keys = ("Gamma", "tip_mass_ratio", "J_d", "c_d", "eta_d", "slenderness", "nu", "k_shear")
    return {
        "rows": [[k, paper[k], si[k]] for k in keys],
        "si_rows": [[k, v] for k, v in si["si"].items()],
        "levels": [[f"{lv} g RMS", a] for lv, a in d["levels"].items()],
        "J_d_si": si["J_d"],
        "J_d": paper["J_d"],
        "Gamma_si": si["Gamma"],
        "gamma_si": si["tip_mass_ratio"],
        "Gamma": paper["Gamma"],
        "gamma": paper["tip_mass_ratio"],
    }


def view_frequencies(results: dict) -> dict:
    d, err = _data(results, "frequencies")
    if err:
        return {"error": err}
    ex_ng, ex_g, paper = d["exact_no_gravity"], d["exact_gravity"], d["paper"]
    rows = [
        ["exact (tip-mass equation / heavy-column shooting)", ex_g[0], ex_ng[0], ex_g[1], ex_ng[1]],
        [
            "paper (its N = 6 model)",
            paper["omega_1_gravity"],
            paper["omega_1_no_gravity"],
            None,
            None,
        ],
    ]
    for r in d["modal"]:
        rows.append(
            [
                f"modal N = {r['N']}",
                r["gravity"][0],
                r["no_gravity"][0],
                r["gravity"][1] if len(r["gravity"]) > 1 else None,
                r["no_gravity"][1] if len(r["no_gravity"]) > 1 else None,
            ]
        )
    for r in d["fem"]:
        rows.append(
            [
                f"FE {r['element']} {r['n_el']} el.",
                r["gravity"][0],
                r["no_gravity"][0],
                r["gravity"][1],
                r["no_gravity"][1],
            ]
        )
    modal = {r["N"]: r for r in d["modal"]}
    series = {
        "modal, no gravity (vs exact)": (
            list(modal),
            [modal[N]["no_gravity"][0] / ex_ng[0] - 1 for N in modal],
        ),
        "modal, gravity (vs heavy column)": (
            list(modal),
            [modal[N]["gravity"][0] / ex_g[0] - 1 for N in modal],
        ),
    }
    fe_series = {}
    for el in ("reissner", "corotational"):
        rs = [r for r in d["fem"] if r["element"] == el]
        if rs:
            fe_series[f"FE {el}, gravity"] = (
                [r["n_el"] for r in rs],
                [r["gravity"][0] / ex_g[0] - 1 for r in rs],
            )
    n6 = modal.get(6, modal[max(modal)])
    return {
        "rows": rows,
        "modal_plot": figures.convergence_plot(series, "N", "ω1 error against N"),
        "fe_plot": figures.convergence_plot(fe_series, "elements", "FE ω1 error against mesh")
        if fe_series
        else None,
        "paper_g": paper["omega_1_gravity"],
        "paper_ng": paper["omega_1_no_gravity"],
        "exact_g": ex_g[0],
        "exact_ng": ex_ng[0],
        "paper_above_exact": 100 * (paper["omega_1_gravity"] / ex_g[0] - 1),
        "paper_above_exact_ng": 100 * (paper["omega_1_no_gravity"] / ex_ng[0] - 1),
        "paper_above_n6": paper["omega_1_gravity"] > n6["gravity"][0],
    }


def view_threshold(results: dict) -> dict:
    d, err = _data(results, "threshold")
    if err:
        return {"error": err}
    th6 = next(r for r in d["rows"] if r["N"] == 6)
    case, _ = _data(results, "case")
    levels = (case or {}).get("levels", {})
    return {
        "rows": [
            [r["N"], r["a_x"], r["level_g_rms"], r["Omega"], r["Omega_over_omega_1"]]
            for r in d["rows"]
        ],
        "plot": figures.tongue_plot(d["tongue"], th6, levels),
        "edges": [[lv, e["Omega_low"], e["Omega_high"]] for lv, e in d["edges_N6"].items()],
    }


def _minimum(tongue: dict):
    return next((sp for sp in tongue["special_points"] if sp["kind"] == "minimum"), None)


def view_curves(results: dict) -> dict:
    d, err = _data(results, "curves")
    if err:
        return {"error": None if "not computed" in err else err}
    folds = {}
    for lv in LEVELS:
        frc, _ = _data(results, f"frc_modal_{lv}")
        fold = next(
            (sp for sp in (frc or {}).get("special_points", []) if sp["kind"] == "fold"), None
        )
        if fold:
            folds[lv] = fold["Omega"]
    fe, _ = _data(results, "curves_fem")
    view = {
        "d": d,
        "label": verdicts.curve_label(d),
        "fe": fe,
        "plot": figures.curves_plot(d["tongue"], d["fold"], folds, fe),
        "response_plot": figures.level_response_plot(d["response"]),
        "rows": [
            [r["Omega"], sp["kind"], sp["level_g_rms"]]
            for r in d["response"]
            for sp in r["special_points"]
        ],
    }
    if fe:
        view["minima"] = [_minimum(c["tongue"]) for c in (d, fe)]
    return view


def view_steady(results: dict) -> dict:
    rows, histories, errors, maps = [], {}, [], []
    for name in ("steady_modal", "steady_fem_reissner"):
        d, err = _data(results, name)
        if err:
            if "not computed" not in err:
                errors.append(err)
            continue
        for r in d["runs"]:
            rows.append(
                [
                    d["label"],
                    r["Omega"],
                    r.get("w_tip_max"),
                    r.get("psi_tip_max"),
                    r.get("u_tip_max"),
                    r.get("theta_minus_psi_max"),
                    r.get("periodicity_defect"),
                    f"{r.get('wall_time', 0):.1f} s",
                ]
            )
        if d["runs"] and "tau" in d["runs"][0]:
            histories[d["label"]] = d["runs"][0]
        if "time_integration" in d:
            maps.append(d["time_integration"])
    fe, _ = _data(results, "frc_fem_0.20")
    if fe and "time_integration" in fe:
        maps.append(fe["time_integration"])
    body = []
    for d in maps:
        for r in d["rows"]:
            for key in verdicts.TIP_KEYS:
                e = r[key]
                body.append(
                    [
                        d["label"],
                        r["Omega"],
                        key,
                        e["sequence"][-1],
                        e["limit"]["value"],
                        e["limit"]["error"],
                        r["branch"][key],
                        e["relative_difference"],
                        e["finest_relative_difference"],
                    ]
                )
        if d["rows"]:
            first = d["rows"][0]
            body.append(
                [
                    f"{d['label']}: {first['method']} (ρ∞ = {first['rho_inf']}), "
                    f"{', '.join(map(str, first['steps_per_period']))} steps per forcing "
                    f"period, {sum(r['period_maps'] for r in d['rows'])} period maps, "
                    f"{sum(r['wall_time'] for r in d['rows']):.0f} s",
                    *[None] * 8,
                ]
            )
    title = "Last response period, 0.20 g, Ω = 3.65"
    return {
        "rows": rows,
        "errors": errors,
        "maps": body,
        "plot": figures.time_history_plot(histories, title) if histories else None,
    }


def view_hb_modal(results: dict) -> dict:
    d, err = _data(results, "hb_modal")
    if err:
        return {"error": None if "not computed" in err else err}
    shooting, err = _data(results, "frc_modal_0.20")
    fold = (
        None
        if err
        else next((sp for sp in shooting.get("special_points", []) if sp["kind"] == "fold"), None)
    )
    if fold is None:
        return {"error": f"the shooting branch of frc_modal_0.20 is missing ({err or 'no fold'})"}
    shoot = {
        "method": "shooting",
        "H": None,
        "fold_Omega": fold["Omega"],
        **{k: fold[k] for k in verdicts.TIP_KEYS},
        "wall_time": shooting["wall_time"],
    }
    return {
        "rows": [
            [
                r["method"],
                r["H"],
                r["fold_Omega"],
                r["w_tip_max"],
                r["psi_tip_max"],
                r["u_tip_max"],
                r.get("hb_tail"),
                r["wall_time"],
            ]
            for r in [shoot] + d["rows"]
        ]
    }


def _frc_summary(name: str, d: dict) -> list:
    peak = max(d["branch"], key=lambda p: p["w_tip_max"])
    pd = verdicts.pd_points(d)
    folds = [sp["Omega"] for sp in d.get("special_points", []) if sp["kind"] == "fold"]
    return [
        name,
        verdicts.method_label(d),
        pd[0] if pd else None,
        pd[1] if len(pd) > 1 else None,
        folds[0] if folds else None,
        peak["w_tip_max"],
        max(p["psi_tip_max"] for p in d["branch"]),
        max(p["u_tip_max"] for p in d["branch"]),
        len(d["branch"]),
        d.get("wall_time"),
    ]


def _fe_label(fe: dict) -> str:
    mesh = fe.get("mesh") or {}
    return (
        f"FE reissner {mesh.get('n_el')} el. p={mesh.get('order')} "
        f"(HB mixed, H={fe.get('n_harmonics')})"
    )


def view_frc(results: dict, renders: Renders) -> dict:
    curves, rows, errors = {}, [], []
    for name in sorted(results):
        if not name.startswith("frc"):
            continue
        d, err = _data(results, name)
        if err or not d.get("branch"):
            errors.append(err or f"{name}: {d.get('message', 'no branch')}")
            continue
        curves[name] = d
        rows.append(_frc_summary(name, d))
    levels = []
    for lv in LEVELS:
        modal, fe = curves.get(f"frc_modal_{lv}"), curves.get(f"frc_fem_{lv}")
        if not (modal or fe):
            continue
        sel = {
            label: d["branch"]
            for label, d in (
                (f"modal N=6 ({verdicts.method_label(modal or {})})", modal),
                (_fe_label(fe or {}), fe),
            )
            if d
        }
        entry = {
            "level": lv,
            "plot": figures.frc_plot(sel, f"{lv} g RMS"),
            "difference": None,
            "histories": None,
            "snapshots": None,
            "renders": None,
        }
        if modal and fe:
            entry["difference"] = figures.difference_plot(
                fe["branch"],
                modal["branch"],
                "FE − modal",
                f"{_fe_label(fe)} minus modal N=6 at equal Ω on the stable branch, {lv} g RMS",
            )
        if modal and "peak_orbit" in modal:
            po = modal["peak_orbit"]
            entry["histories"] = figures.time_history_plot(
                {"modal N=6": po},
                f"Tip histories over one period at the peak, Ω = "
                f"{po['Omega']:.4f} ({lv} g; paper Figs. 5, 8, 11)",
            )
            x, z = np.asarray(po["x"]), np.asarray(po["z"])
            entry["snapshots"] = figures.snapshots_plot(
                x, z, f"Centreline over one period at the peak ({lv} g; paper Figs. 6, 9, 12)"
            )
            entry["renders"] = renders.submit(x, z, f"{lv} g")
        levels.append(entry)
    family = {
        k: v["branch"]
        for k, v in curves.items()
        if k.startswith("frc13_modal_") or (k.startswith("frc_modal_") and k.count("_") == 2)
    }
    view = {
        "rows": rows,
        "errors": errors,
        "levels": levels,
        "family": figures.family_plot(family) if len(family) > 1 else None,
        "gravity": None,
    }
    g, ng = curves.get("frc_modal_0.20"), curves.get("frc_modal_0.20_no_gravity")
    if g and ng:
        peak_g, peak_ng = (max(c["branch"], key=lambda p: p["w_tip_max"]) for c in (g, ng))
        view["gravity"] = {
            "plot": figures.frc_plot(
                {"gravity": g["branch"], "no gravity": ng["branch"]},
                "0.20 g RMS against Ω/ω1",
                {"gravity": g["omega_1"], "no gravity": ng["omega_1"]},
            ),
            "rows": [
                ["gravity", g["omega_1"], peak_g["w_tip_max"], peak_g["Omega"] / g["omega_1"]],
                [
                    "no gravity",
                    ng["omega_1"],
                    peak_ng["w_tip_max"],
                    peak_ng["Omega"] / ng["omega_1"],
                ],
            ],
        }
    return view


def view_fe_refinement(results: dict) -> dict:
    modal, _ = _data(results, "frc_modal_0.20")
    ref = next((sp for sp in (modal or {}).get("special_points", []) if sp["kind"] == "fold"), None)
    tables = []
    fe, _ = _data(results, "frc_fem_0.20")
    label = _fe_label(fe) if fe else "FE"
    for name, title in (
        ("fe_hb_harmonics", f"in the harmonics H ({label})"),
        ("fe_hb_elements", "in the mesh (Reissner, at the report's FE H)"),
    ):
        rows = verdicts.fe_rows(results, name)
        if not rows:
            continue
        body = []
        for r in rows:
            diffs = [
                (r[k] / ref[k2] - 1.0) if ref and k in r else None
                for k, k2 in (
                    ("fold_Omega", "Omega"),
                    ("w_tip_max", "w_tip_max"),
                    ("psi_tip_max", "psi_tip_max"),
                    ("u_tip_max", "u_tip_max"),
                )
            ]
            body.append(
                [
                    f"{r['n_el']} x {r.get('order', 1)}",
                    r["H"],
                    r.get("fold_Omega"),
                    r.get("w_tip_max"),
                    r.get("psi_tip_max"),
                    r.get("u_tip_max"),
                ]
                + [None if x is None else f"{100 * x:+.3f} %" for x in diffs]
                + [
                    r.get("bp_low"),
                    r.get("bp_high"),
                    r.get("hb_tail_max"),
                    r.get("n_folds"),
                    r["n_points"],
                    r["wall_time"],
                    "closed" if r["success"] else r["message"],
                ]
            )
        tables.append({"title": f"FE harmonic balance at 0.20 g refined {title}", "rows": body})
    return {"tables": tables}


def view_fe_order(results: dict) -> dict:
    d, err = _data(results, "fe_order")
    if err:
        return {"error": err}
    rows, plots = [], []
    for study in d["studies"]:
        name = study["benchmark"]
        series = {
            f"h, p = {p}": ([r["n_unknowns"] for r in h["rows"]], [r["error"] for r in h["rows"]])
            for p, h in study["h_refinement"].items()
        }
        series["p = 1..8 on 2 elements"] = (
            [r["n_unknowns"] for r in study["p_refinement"]],
            [r["error"] for r in study["p_refinement"]],
        )
        orders = ", ".join(
            f"p={p}: {h['observed_order']:.2f}" for p, h in study["h_refinement"].items()
        )
        within = [r for r in study["p_refinement"] if r["n_unknowns"] <= verdicts.FE_ORDER_UNKNOWNS]
        best = min(within, key=lambda r: r["error"]) if within else None
        rows.append(
            [
                name,
                orders,
                best and best["n_unknowns"],
                best and best["error"],
                study["extension_and_shear"],
            ]
        )
        plots.append((name, figures.convergence_plot(series, "unknowns", name)))
    return {"rows": rows, "plots": plots, "slenderness": d.get("slenderness")}


def view_convergence(results: dict) -> dict:
    d, err = _data(results, "convergence")
    if err:
        return {"error": err}
    titles = {
        "frc_vs_N": "Fold frequency and peak tip response of the 0.20 g modal branch "
        "against N (harmonic balance, the cross-check's points; shooting "
        "with --quick)",
        "dt": "Newmark time step: tip values at the end of 4 large-amplitude periods (N = 1)",
    }
    studies = []
    for name, conv in d.items():
        key = conv["resolution_key"]
        quantities = [k for k in conv["rows"][0] if k not in (key, "h")]
        summary = []
        for q in quantities:
            ex = conv["extrapolated"].get(q, {})
            summary.append(
                [
                    q,
                    conv["observed_order"].get(q),
                    ex.get("value"),
                    ex.get("error_estimate"),
                    ex.get("message", ""),
                ]
            )
        studies.append(
            {
                "name": name,
                "title": titles.get(name, name),
                "key": key,
                "header": [key] + quantities,
                "rows": [[r[key]] + [r.get(q) for q in quantities] for r in conv["rows"]],
                "summary": summary,
                "plot": figures.convergence_study_plot(conv),
            }
        )
    return {"studies": studies}


def view_crosscheck(results: dict, name: str) -> dict | None:
    from verification.crosscheck import extensibility_effect

    d, err = _data(results, name)
    if err:
        return None if "not computed" in err else {"error": err}
    rows = [
        [
            row["quantity"],
            number(row["modal"]["value"], 10),
            number(row["modal"]["error"], 2),
            number(row["fem"]["value"], 10),
            number(row["fem"]["error"], 2),
            number(row["relative_difference"], 2),
            number(row["combined_error"], 2),
            row["tolerance"],
            verdict_span(row["verdict"]),
            number(extensibility_effect(row), 2),
        ]
        for row in d["rows"]
    ]
    levels = d["settings"]["modal_N"]
    history = [
        [
            q,
            *(side.get("sequence", {}).get(str(n)) for n in levels),
            side.get("limit", {}).get("order"),
            side["status"],
        ]
        for q, side in d["modal"].items()
    ]
    return {
        "rows": rows,
        "case": d["case"],
        "settings": d["settings"],
        "levels": levels,
        "history": history,
        "plot": figures.crosscheck_history_plot(d),
    }


def view_crosscheck_levels(results: dict) -> dict:
    """The cross-check along the level (--full): the fold rows of both models against
    the level with their differences drawn, per quantity and level the relative
    difference, the relative combined error and the verdict, each level's refinements
    and, from the saved verdicts, what an unresolved row needs."""
    d, err = _data(results, CROSSCHECK_LEVELS)
    if err:
        return {"error": None if "not computed" in err else err}
    levels = sorted({e["level"] for entries in d["summary"].values() for e in entries})
    rows = []
    for name, entries in d["summary"].items():
        by_level = {e["level"]: e for e in entries}
        cells = [_level_cell(by_level.get(level)) for level in levels]
        rows.append([name, entries[0]["tolerance"], *cells])
    saved = (results.get(VERDICTS, {}).get("data") or {}).get("crosscheck", [])
    return {
        "levels": levels,
        "header": [f"{level:.4g} g" for level in levels],
        "rows": rows,
        "plot": figures.crosscheck_levels_plot(d["summary"]),
        "refinements": [_level_refinements(r) for r in d["levels"]],
        "needs": [
            [r["quantity"], r["need"]]
            for r in saved
            if r.get("section") == CROSSCHECK_LEVELS and r.get("need")
        ],
        "resolution": _level_resolution(d["levels"][0]["settings"] if d["levels"] else {}),
    }


def _level_resolution(settings: dict) -> str:
    def listed(key):
        value = settings.get(key)
        return "—" if value is None else ", ".join(map(str, value))

    return (
        f"modal N = {listed('modal_N')} (H = {number(settings.get('modal_n_harmonics'))}), FE "
        f"elements {listed('fem_n_el')} (H = {number(settings.get('fem_n_harmonics'))})"
    )


def _level_cell(entry: dict | None) -> Markup:
    """relative difference ± relative combined error, and the verdict."""
    if entry is None:
        return Markup("—")
    modal, rel, comb = entry["modal"], entry["relative_difference"], entry["combined_error"]
    bar = None if comb is None or not modal else comb / abs(modal)
    text = f"{number(rel, 2)} ± {number(bar, 2)} "
    return escape(text) + verdict_span(entry["verdict"])


def _level_refinements(result: dict) -> str:
    """One line of a level's refinement record: its rounds, raises and points."""
    ref = result.get("refinement") or {}
    level = f"{result['case']['level_g_rms']:.4g} g"
    raised = "; ".join(
        f"round {r['round']} ({', '.join(r['rows'])}): "
        + ", ".join(f"{k} {v['from']} → {v['to']}" for k, v in r["raised"].items())
        for r in ref.get("refinements", [])
    )
    points = ", ".join(f"{p['computed']} / {p['cached']}" for p in ref.get("round_points", []))
    stopped = (
        f"; round {ref['interrupted']} stopped by the budget" if ref.get("interrupted") else ""
    )
    return (
        f"{level}: {raised or 'no refinement'}; points computed / from the cache per run: "
        f"{points or '—'}{stopped}"
    )


def _primary_row(d: dict) -> list:
    folds = [sp["Omega"] for sp in d.get("special_points", []) if sp["kind"] == "fold"]
    branch = d["branch"]
    return [
        d["label"],
        d["omega_1"],
        d["static_tip"]["w_tip"],
        ", ".join(number(f, 8) for f in folds) or "-",
        max(p["w_tip_max"] for p in branch),
        max(p["psi_tip_max"] for p in branch),
        max(p["u_tip_max"] for p in branch),
        len(branch),
        d.get("wall_time"),
    ]


def view_primary(results: dict) -> dict:
    """Per forced configuration: both models' period-1 curves, FE minus modal along each
    stable stretch of the branch, and the configuration's cross-check."""
    configurations = []
    for name in CONFIGURATIONS:
        d, err = _data(results, f"primary_{name}")
        check = view_crosscheck(results, crosscheck_section(name))
        if err and "not computed" in err and check is None:
            continue
        entry = {
            "name": name,
            "error": err,
            "crosscheck": check,
            "rows": [],
            "plot": None,
            "differences": [],
        }
        if d:
            entry["title"], entry["case"] = d["title"], d["case"]
            sides = {k: d[k] for k in ("modal", "fem") if d[k].get("branch")}
            entry["rows"] = [_primary_row(side) for side in sides.values()]
            entry["plot"] = figures.frc_plot(
                {side["label"]: side["branch"] for side in sides.values()},
                f"{d['case']['level_g_rms']:.3g} g RMS, {d['title']}",
            )
            for k, diff in enumerate(d.get("differences", [])):
                entry["differences"].append(
                    figures.differences_plot(
                        {key: (diff["Omega"], diff[key]) for key, _ in figures.TIP_KEYS},
                        "FE − modal",
                        f"{d['fem']['label']} minus {d['modal']['label']} at equal "
                        f"Ω (the modal orbit solved there), stable stretch {k + 1}",
                    )
                )
        configurations.append(entry)
    return {"configurations": configurations}


def view_auto07p(results: dict) -> dict:
    d, err = _data(results, "auto07p")
    if err:
        return {"error": None if "not computed" in err else err, "skipped": None}
    if d.get("skipped"):
        return {"skipped": d["reason"]}
    tables = {}
    for r in d["rows"]:
        tables.setdefault(r["N"], []).append(
            [
                r["case"],
                r["quantity"],
                number(r["auto07p"], 11),
                number(r.get("shooting"), 11),
                number(r.get("shooting_dt0"), 11),
                number(r.get("hb"), 11),
                number(r.get("shooting_minus_auto07p"), 2),
                number(r.get("shooting_dt0_minus_auto07p"), 2),
                number(r.get("hb_minus_auto07p"), 2),
                verdict_span(r.get("verdict", "missing")),
            ]
        )
    runs = [[r["case"], r["N"], r["method"], r["success"], r["wall_time"]] for r in d["runs"]]
    options = d["auto_options"]
    return {
        "skipped": None,
        "tables": sorted(tables.items()),
        "runs": runs,
        "ntst": options.get("ntst"),
        "ncol": options.get("ncol"),
    }


def view_backbone(results: dict) -> dict:
    """The backbone section (--full): its rows with verdicts and convergence histories (the
    cross-check's view) and both backbones drawn."""
    view = view_crosscheck(results, "backbone")
    if view is None or "error" in view:
        return view or {"error": None}
    curves = _data(results, "backbone")[0]["curves"]
    drawn = [
        [label, number(c["omega_k"], 10), len(c["amplitude"]), number(c["wall_time"], 3)]
        for label, c in curves.items()
    ]
    return {
        **view,
        "drawn": drawn,
        "backbones": figures.backbone_plot(curves, _period_two_responses(results)),
        "wall_time": results["backbone"].get("wall_time"),
    }


def _period_two_responses(results: dict) -> dict:
    """The modal frequency-response curves of the default case (gravity on) at their
    response frequency Omega / 2 over omega_1, for drawing over the backbone."""
    out = {}
    for name in sorted(results):
        if not (
            name.startswith("frc_modal_") and name[len("frc_modal_") :].replace(".", "").isdigit()
        ):
            continue
        d, err = _data(results, name)
        points = (
            [] if err else [pt for pt in d.get("branch", []) if pt.get("psi_tip_max") is not None]
        )
        if points:
            out[f"forced {name[len('frc_modal_') :]} g"] = {
                "Omega_ratio": [pt["Omega"] / (2.0 * d["omega_1"]) for pt in points],
                "amplitude": [pt["psi_tip_max"] for pt in points],
            }
    return out


def view_provenance(results: dict) -> dict:
    rows = [
        [name, rec.get("wall_time"), rec.get("provenance", {}).get("git_commit", "")[:10]]
        for name, rec in results.items()
    ]
    total = sum(r[1] or 0 for r in rows)
    return {
        "rows": rows,
        "details": [[k, str(v)] for k, v in provenance().items()]
        + [["total compute time [s]", f"{total:.1f}"]],
    }


# --- the page -----------------------------------------------------------------------------

#: (template, view) of the body's sections in order; a view taking ``renders`` gets it.
BODY = (
    ("crosscheck_levels", view_crosscheck_levels),
    ("agreement", view_verdicts),
    ("case", view_case),
    ("frequencies", view_frequencies),
    ("threshold", view_threshold),
    ("curves", view_curves),
    ("steady", view_steady),
    ("frc", view_frc),
    ("primary", view_primary),
    ("fe_refinement", view_fe_refinement),
    ("fe_order", view_fe_order),
    ("hb_modal", view_hb_modal),
    ("auto07p", view_auto07p),
    ("backbone", view_backbone),
    ("convergence", view_convergence),
    ("provenance", view_provenance),
)


def render_page(results: dict, renders: Renders) -> str:
    """The report's HTML, the pyvista renders as :class:`Renders` placeholders."""
    env, headings = environment(), Headings()
    parts = []
    for name in CROSSCHECKS:
        if name in FORCED_CROSSCHECKS:  # in their configuration's section
            continue
        view = view_crosscheck(results, name)
        if view is not None:
            parts.append(
                env.get_template("sections/crosscheck.html.j2").render(
                    v={"error": None, **view}, h=headings
                )
            )
    for template, view_fn in BODY:
        view = view_fn(results, renders) if template == "frc" else view_fn(results)
        parts.append(
            env.get_template(f"sections/{template}.html.j2").render(
                v={"error": None, **view}, h=headings
            )
        )
    problems = (results.get(VERDICTS, {}).get("data") or {}).get("problems", [])
    return env.get_template("report.html.j2").render(
        style=STYLE,
        image_check=Markup(IMAGE_CHECK),
        problems=problems,
        contents=headings.contents(),
        body=Markup("".join(parts)),
    )


def build_report(results: dict, out_dir: str | Path) -> tuple[Path, list]:
    """Write ``out_dir/index.html`` from the saved ``results`` (name -> record); returns
    its path and the renders that failed (each a one-line reason)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    renders = Renders(out_dir)
    try:
        page = renders.fill(render_page(results, renders))
    finally:
        renders.close()
    path = out_dir / "index.html"
    path.write_text(page)
    return path, renders.failures
