"""Render ``report/index.html`` from saved results only (figures embedded as data URIs)."""
from __future__ import annotations

import html
import math
import re
from pathlib import Path

import numpy as np

from solvers.provenance import provenance
from analysis.models import ModelSpec
from verification.report import figures
from verification.report.compute import CROSSCHECKS, FE_HB_H, refinement_row

STYLE = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}
td.l,th.l{text-align:left}.pass{color:#080;font-weight:bold}.fail{color:#b00;font-weight:bold}
.na{color:#888}img{max-width:100%;margin:0.5em 0}h2{border-bottom:1px solid #ddd;margin-top:2em}
.note{background:#f8f8f0;border-left:3px solid #cc9;padding:0.4em 0.8em;font-size:0.9em}
nav ul{margin:0.2em 0;padding-left:1.4em}nav li{margin:0.1em 0}
figure{margin:0.5em 0}img.render{max-width:48%;vertical-align:top;margin-right:1%}"""


# Records on <body> how many figures decoded, for the headless-browser test.
IMAGE_CHECK = """window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-ok', ok);
});"""


def _fmt(x, digits=7):
    if x is None:
        return "—"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int,)):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}" if math.isfinite(x) else "nan"
    return html.escape(str(x))


def table(header, rows, left=1) -> str:
    th = "".join(f"<th class='{'l' if i < left else ''}'>{html.escape(h)}</th>"
                 for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(
        f"<td class='{'l' if i < left else ''}'>{c if isinstance(c, str) and c.startswith('<') else _fmt(c)}</td>"
        for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><tr>{th}</tr>{body}</table>"


def _data(results, name):
    rec = results.get(name)
    if rec is None:
        return None, f"{name}: not computed"
    data = rec["data"]
    if "unavailable" in data:
        return None, f"{name}: unavailable ({data['unavailable']})"
    return data, None


def _na(msg):
    return f"<p class='na'>{html.escape(msg)}</p>"


class Agreement:
    """Rows of the agreement table: quantity, two values, difference, tolerance, verdict."""

    def __init__(self):
        self.rows = []

    def add(self, quantity, label_a, a, label_b, b, tol, relative=True):
        if a is None or b is None:
            self.rows.append([quantity, label_a, a, label_b, b, None, tol, "<span class='na'>n/a</span>"])
            return
        diff = abs(a - b) / abs(b) if relative else abs(a - b)
        ok = diff <= tol
        verdict = "<span class='pass'>pass</span>" if ok else "<span class='fail'>FAIL</span>"
        self.rows.append([quantity, label_a, a, label_b, b, diff, tol, verdict])

    def html(self):
        return table(["quantity", "model A", "value A", "model B / reference", "value B",
                      "difference", "tolerance", "verdict"], self.rows, left=1)


def section_case(results):
    d, err = _data(results, "case")
    if err:
        return _na(err)
    paper, si = d["paper"], d["from_si"]
    keys = ("Gamma", "gamma", "J_d", "c_d", "eta_d", "slenderness", "nu", "k_shear")
    rows = [[k, paper[k], si[k]] for k in keys]
    si_rows = [[k, v] for k, v in si["si"].items()]
    levels = [[f"{lv} g RMS", a] for lv, a in d["levels"].items()]
    return ("<h2>1. Case</h2><p>Dimensionless groups of Eq. (9): the paper's simulation values "
            "(the default case) and the values computed from the SI data of Table 1.</p>"
            + table(["group", "paper (default)", "from Table 1 SI data"], rows)
            + "<p class='note'>J_d from Table 1 is h²/(12 L²) = 9.3e-8, not the paper's 2.5e-12; "
              "Gamma and gamma are 0.29815 and 0.57009 from the SI data against the rounded 0.298 and "
              "0.570. Both differences are negligible for the response (J_d multiplies a term "
              "~1e-7 of the inertia); the default case keeps the paper's values.</p>"
            + table(["SI quantity", "value"], si_rows)
            + table(["excitation level", "a_x = sqrt(2) level Gamma"], levels))


def section_frequencies(results, agree: Agreement):
    d, err = _data(results, "frequencies")
    if err:
        return _na(err)
    ex_ng, ex_g = d["exact_no_gravity"], d["exact_gravity"]
    paper = d["paper"]
    rows = [["exact (tip-mass equation / heavy-column shooting)", ex_g[0], ex_ng[0], ex_g[1], ex_ng[1]],
            ["paper (its N = 6 model)", paper["omega_1_gravity"], paper["omega_1_no_gravity"], None, None]]
    for r in d["modal"]:
        rows.append([f"modal N = {r['N']}", r["gravity"][0], r["no_gravity"][0],
                     r["gravity"][1] if len(r["gravity"]) > 1 else None,
                     r["no_gravity"][1] if len(r["no_gravity"]) > 1 else None])
    for r in d.get("fem", []):
        rows.append([f"FE {r['element']} {r['elements']} el.", r["gravity"][0], r["no_gravity"][0],
                     r["gravity"][1], r["no_gravity"][1]])
    out = ("<h2>2. Linear natural frequencies about the straight equilibrium</h2>"
           + table(["model", "ω1 gravity", "ω1 no gravity", "ω2 gravity", "ω2 no gravity"], rows))
    if "fem_unavailable" in d:
        out += _na(f"finite-element frequencies unavailable: {d['fem_unavailable']}")
    modal = {r["N"]: r for r in d["modal"]}
    Nmax = max(modal)
    series = {"modal, no gravity (vs exact)": (list(modal), [modal[N]["no_gravity"][0] / ex_ng[0] - 1 for N in modal]),
              "modal, gravity (vs heavy column)": (list(modal), [modal[N]["gravity"][0] / ex_g[0] - 1 for N in modal])}
    out += f"<img alt='modal frequency convergence' src='{figures.convergence_plot(series, 'N', 'ω1 error against N')}'>"
    fe_series = {}
    for el in ("reissner", "corotational"):
        rs = [r for r in d.get("fem", []) if r["element"] == el]
        if rs:
            fe_series[f"FE {el}, gravity"] = ([r["elements"] for r in rs],
                                              [r["gravity"][0] / ex_g[0] - 1 for r in rs])
    if fe_series:
        out += f"<img alt='FE frequency convergence' src='{figures.convergence_plot(fe_series, 'elements', 'FE ω1 error against mesh')}'>"
    out += ("<p class='note'>The paper's ω1 = 1.8250 / 1.9288 are 0.08 % above the exact values "
            f"{ex_g[0]:.6f} / {ex_ng[0]:.6f} and above this model's N = 6 values; the difference is "
            "reported, not tuned away (the paper's own discretisation is the likely cause). The "
            "modal ω1 converges algebraically, like N^-3: the basis forces Φ''(1) = 0 while the "
            "tip mass makes ψ''(1) nonzero.</p>")
    agree.add("ω1 no gravity", f"modal N={Nmax}", modal[Nmax]["no_gravity"][0], "exact root", ex_ng[0], 2e-5)
    agree.add("ω1 gravity", f"modal N={Nmax}", modal[Nmax]["gravity"][0], "heavy-column shooting", ex_g[0], 2e-5)
    agree.add("ω1 gravity", "modal N=6", modal.get(6, modal[Nmax])["gravity"][0], "paper", paper["omega_1_gravity"], 2e-3)
    for el in ("reissner", "corotational"):
        rs = [r for r in d.get("fem", []) if r["element"] == el and r["elements"] >= 32]
        if rs:
            agree.add("ω1 gravity", f"FE {el} {rs[0]['elements']} el.", rs[0]["gravity"][0],
                      "heavy-column shooting", ex_g[0], 1e-4)
    return out


def section_threshold(results, agree: Agreement):
    d, err = _data(results, "threshold")
    if err:
        return _na(err)
    rows = [[r["N"], r["a_x"], r["level_g_rms"], r["Omega"], r["Omega_over_omega_1"]] for r in d["rows"]]
    th6 = next(r for r in d["rows"] if r["N"] == 6)
    agree.add("threshold [g RMS]", "modal N=6", th6["level_g_rms"], "paper", d["paper"], 5e-3)
    case = results.get("case", {}).get("data", {})
    lv = {k: v for k, v in case.get("levels", {}).items()}
    edges = [[lvl, e["Omega_low"], e["Omega_high"]] for lvl, e in d["edges_N6"].items()]
    return ("<h2>3. Parametric-instability threshold and tongue (linear Floquet)</h2>"
            + table(["N", "a_x threshold", "level [g RMS]", "Ω at threshold", "Ω/ω1"], rows, left=0)
            + f"<img alt='instability tongue' src='{figures.tongue_plot(d['tongue'], th6, lv)}'>"
            + table(["level [g RMS]", "PD Ω low", "PD Ω high"], edges))


#: FE-vs-modal tolerance of the steady states by time integration: 5e-3 (the time-step
#: error, amplified by the weak attraction), 1e-2 at Omega = 3.65, where the branch is
#: steep next to the lower tongue edge and the modal N = 6 reference is itself off: by
#: harmonic balance (H = 30) psi_tip there is 0.663357 at N = 6, 0.666588 at N = 12 and
#: 0.667339 for the FE model (4 x 4), i.e. N = 6 is 4.9e-3 below N = 12 and the FE 1.1e-3
#: above it, on the side of the N -> infinity trend.
STEADY_TOLERANCE = {3.65: 1e-2}


def steady_tolerance(Omega: float) -> float:
    return STEADY_TOLERANCE.get(round(Omega, 2), 5e-3)


def _fe_curves_html(modal: dict, fe: dict) -> str:
    """The FE curves (report --full) against the modal ones: the tongue minima and the fold
    curves' Omega at the FE points' levels (:func:`_relative_to_curve`; the linear
    interpolation is far finer than N = 6's own error, ~1e-4)."""
    minima = [next((sp for sp in c["tongue"]["special_points"] if sp["kind"] == "minimum"),
                   None) for c in (modal, fe)]
    diffs = [d for d in (_relative_to_curve(p, modal["fold"]["points"])
                         for p in fe["fold"]["points"]) if d is not None]
    text = (f"<p>{fe['model']} (harmonic balance, dashed): tongue {len(fe['tongue']['points'])} "
            f"points ({fe['tongue']['wall_time']:.0f} s), fold curve {len(fe['fold']['points'])} "
            f"points ({fe['fold']['wall_time']:.0f} s).")
    if all(minima):
        text += (f" Tongue minimum: FE {minima[1]['level_g_rms']:.7f} g RMS at Ω = "
                 f"{minima[1]['Omega']:.7f}, modal N = 6 {minima[0]['level_g_rms']:.7f} g RMS "
                 f"at Ω = {minima[0]['Omega']:.7f}.")
    if diffs:
        text += (f" Fold curve Ω, FE / modal N = 6 - 1: {min(diffs):.2e} to {max(diffs):.2e} "
                 f"over {len(diffs)} FE points (the modal N = 6 error).")
    return text + "</p>"


def _relative_to_curve(point: dict, path: list) -> float | None:
    """Omega of ``point`` relative to the fold curve ``path`` (points in path order) at its
    level, minus 1: the curve turns at its lowest level (the cusp near the threshold, two
    fold branches over the same levels), so each side is interpolated linearly in the
    level and the nearer one taken; None outside the curve's levels."""
    turn = int(np.argmin([p["level_g_rms"] for p in path]))
    values = []
    for side in (path[:turn + 1], path[turn:]):
        side = sorted(side, key=lambda p: p["level_g_rms"])
        levels = [p["level_g_rms"] for p in side]
        if len(side) > 1 and levels[0] <= point["level_g_rms"] <= levels[-1]:
            values.append(np.interp(point["level_g_rms"], levels, [p["Omega"] for p in side]))
    if not values:
        return None
    return point["Omega"] / min(values, key=lambda v: abs(v - point["Omega"])) - 1.0


def _curve_label(curves: dict) -> str:
    """How the modal tongue was computed: the PD curve of shooting or the branch-point
    curve of harmonic balance (the period-2 problem's view of the same points)."""
    if curves.get("method", "shooting") == "shooting":
        return "PD curve, shooting N=6"
    H = curves.get("harmonics", {})
    return f"BP curve, HB N=6 H={H.get('tongue')}; fold curve H={H.get('fold')}"


def section_curves(results, agree: Agreement):
    """Tongue, fold curve and the response against the level (modal N = 6, by the method
    the section records): the tongue's minimum against the linear Floquet threshold, the
    folds of the frequency-response curves against the fold curve."""
    d, err = _data(results, "curves")
    if err:
        return _na(err) if "not computed" not in err else ""
    th, _ = _data(results, "threshold")
    minimum = next((sp for sp in d["tongue"]["special_points"] if sp["kind"] == "minimum"),
                   None)
    if th and minimum:
        th6 = next(r for r in th["rows"] if r["N"] == 6)
        agree.add("tongue minimum a_x (curve) vs threshold", _curve_label(d), minimum["a_x"],
                  "linear Floquet N=6", th6["a_x"], 1e-8)
    folds = {}
    for lv in ("0.15", "0.20", "0.25"):
        frc, _ = _data(results, f"frc_modal_{lv}")
        fold = _fold(frc) if frc else None
        if fold:
            folds[lv] = fold["Omega"]
    rows = [[r["Omega"], sp["kind"], sp["level_g_rms"]] for r in d["response"]
            for sp in r["special_points"]]
    fe, _ = _data(results, "curves_fem")
    return ("<h2>3b. Two-parameter curves: tongue, fold curve, response against the level</h2>"
            f"<p>Continuation in (Ω, a_x) over {d['levels'][0]}-{d['levels'][1]} g RMS "
            f"({_curve_label(d)}): "
            f"tongue {len(d['tongue']['points'])} points ({d['tongue']['wall_time']:.0f} s), "
            f"fold curve {len(d['fold']['points'])} points ({d['fold']['wall_time']:.0f} s).</p>"
            + (_fe_curves_html(d, fe) if fe else "") +
            f"<img alt='curves' src='{figures.curves_plot(d['tongue'], d['fold'], folds, fe)}'>"
            f"<img alt='response against the level' "
            f"src='{figures.level_response_plot(d['response'])}'>"
            + table(["Ω", "special point", "level [g RMS]"], rows))


#: Time integration extrapolated in dt against the same model's harmonic-balance branch
#: (issue 12: 1e-4; measured ~1e-6, the dt-extrapolation's residue).
TIME_INTEGRATION_TOLERANCE = 1e-4


def section_steady(results, agree: Agreement):
    rows, histories, errors, maps = [], {}, [], []
    runs = {}
    for name in ("steady_modal", "steady_fem_reissner"):
        d, err = _data(results, name)
        if err:
            if "not computed" not in err:
                errors.append(_na(err))
            continue
        runs[d["label"]] = {r["Omega"]: r for r in d["runs"]}
        for r in d["runs"]:
            rows.append([d["label"], r["Omega"], r.get("w_tip_max"), r.get("psi_tip_max"),
                         r.get("u_tip_max"), r.get("theta_minus_psi_max"),
                         r.get("periodicity_defect"), f"{r.get('wall_time', 0):.1f} s"])
        if d["runs"] and "tau" in d["runs"][0]:
            histories[d["label"]] = d["runs"][0]
        if "time_integration" in d:
            maps.append(d["time_integration"])
    fe, _ = _data(results, "frc_fem_0.20")
    if fe and "time_integration" in fe:
        maps.append(fe["time_integration"])
    if not rows and not maps:
        return "<h2>4. Steady parametric response by time integration</h2>" + "".join(errors)
    modal = runs.get("modal N=6", {})
    for label, by_Omega in runs.items():              # --quick: the two transients
        if label.startswith("FE"):
            for Omega, r in by_Omega.items():
                m = modal.get(Omega)
                if m and "w_tip_max" in r and "w_tip_max" in m:
                    for key in ("w_tip_max", "psi_tip_max"):
                        agree.add(f"steady {key} (0.20 g, Ω={Omega:.2f}), transient", label,
                                  r[key], "modal N=6", m[key], steady_tolerance(Omega))
    img = (f"<img alt='steady time histories' src='{figures.time_history_plot(histories, 'Last response period, 0.20 g, Ω = 3.65')}'>"
           if histories else "")
    out = ["<h2>4. Steady parametric response by time integration (0.20 g)</h2>"]
    if rows:
        out.append("<p>From a first-mode tip deflection of 0.3 inside the tongue (Ω = 3.65), "
                   "600 forcing periods at 100 steps: the straight state is left and the orbit "
                   "reached. The section rotation θ differs from the centreline angle ψ by the "
                   "shear angle (column max|θ−ψ|). The orbits attract weakly (|μ| ≈ 0.97 per "
                   "response period), so a transient's values carry a time-step error about 30 "
                   "times the integrator's per-period defect; the next table removes it.</p>"
                   + table(["model", "Ω", "max|w_tip|", "max|ψ_tip|", "max u_tip", "max|θ−ψ|",
                            "periodicity defect", "wall"], rows))
    if maps:
        out.append(_time_integration_html(maps, agree))
    return "".join(out + errors) + img


def _time_integration_html(maps, agree: Agreement) -> str:
    """The integrators' own steady states (fixed points of the one-period map) at several
    steps per period, extrapolated in dt, against each model's harmonic-balance branch."""
    body = []
    for d in maps:
        for r in d["rows"]:
            steps = r["steps_per_period"]
            for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
                e = r[key]
                body.append([d["label"], r["Omega"], key, e["sequence"][-1], e["limit"]["value"],
                             e["limit"]["error"], r["branch"][key], e["relative_difference"],
                             e["finest_relative_difference"]])
                agree.add(f"{key} (0.20 g, Ω={r['Omega']:.2f}), time integration dt→0 vs HB",
                          f"{d['label']} {r['method']}", e["limit"]["value"],
                          f"HB H={d['n_harmonics']}", r["branch"][key],
                          TIME_INTEGRATION_TOLERANCE)
        first = d["rows"][0] if d["rows"] else None
        if first:
            body.append([f"{d['label']}: {first['method']} (ρ∞ = {first['rho_inf']}), "
                         f"{', '.join(map(str, steps))} steps per forcing period, "
                         f"{sum(r['period_maps'] for r in d['rows'])} period maps, "
                         f"{sum(r['wall_time'] for r in d['rows']):.0f} s", *[None] * 8])
    return ("<h3>The integrators' steady states extrapolated in the time step</h3>"
            "<p>Each integrator's own periodic orbit is the fixed point of its one-response-"
            "period map, found by Newton's method from the harmonic-balance orbit (Broyden-"
            "updated forward-difference Jacobian); its tip maxima converge like dt² and are "
            "Richardson-extrapolated (error bar: the whole correction). Relative differences "
            "to the model's own harmonic-balance branch at the same Ω.</p>"
            + table(["model", "Ω", "quantity", "finest dt", "dt → 0", "error bar", "HB branch",
                     "rel. diff. (dt → 0)", "rel. diff. (finest)"], body))


def section_hb_modal(results, agree: Agreement):
    d, err = _data(results, "hb_modal")
    if err:
        return _na(err) if "not computed" not in err else ""
    shooting, err = _data(results, "frc_modal_0.20")      # the same model and case
    fold = None if err else _fold(shooting)
    if fold is None:
        return _na(f"the shooting branch of frc_modal_0.20 is missing ({err or 'no fold'})")
    shoot = {"method": "shooting", "H": None, "fold_Omega": fold["Omega"],
             **{k: fold[k] for k in ("w_tip_max", "psi_tip_max", "u_tip_max")},
             "wall_time": shooting["wall_time"]}
    rows = [[r["method"], r["H"], r["fold_Omega"], r["w_tip_max"], r["psi_tip_max"],
             r["u_tip_max"], r.get("hb_tail"), r["wall_time"]] for r in [shoot] + d["rows"]]
    best = max(d["rows"], key=lambda r: r["H"])
    for key in ("fold_Omega", "w_tip_max", "psi_tip_max", "u_tip_max"):
        agree.add(f"modal HB H={best['H']} vs shooting: {key} at the fold 0.20 g", "HB",
                  best[key], "shooting", shoot[key], 2e-6)
    return ("<h3>Modal model: harmonic balance against shooting (0.20 g, at the fold)</h3>"
            + table(["method", "H", "fold Ω", "w_tip", "ψ_tip", "u_tip",
                     "largest top-10% harmonic share", "time [s]"], rows))


def _special(d, kind):
    return [sp["Omega"] for sp in d.get("special_points", []) if sp["kind"] == kind]


def _peak(d):
    return max(d["branch"], key=lambda p: p["w_tip_max"])


def _edges(d) -> list:
    """The tongue edges of a frequency-response record: the PD points of shooting, the
    branch points (at the full H) of harmonic balance."""
    if "tongue_edges" in d:
        return [v for v in (d["tongue_edges"]["low"], d["tongue_edges"]["high"]) if v is not None]
    return _special(d, "PD")


def _method_label(d) -> str:
    """"HB H=..." of a harmonic-balance frequency-response record, else "shooting"."""
    return f"HB H={d['n_harmonics']}" if "n_harmonics" in d else "shooting"


def _frc_rows(name, d):
    peak = _peak(d)
    pd = _edges(d)
    folds = _special(d, "fold")
    return [name, _method_label(d), pd[0] if pd else None, pd[1] if len(pd) > 1 else None,
            folds[0] if folds else None, peak["w_tip_max"], max(p["psi_tip_max"] for p in d["branch"]),
            max(p["u_tip_max"] for p in d["branch"]), len(d["branch"]), d.get("wall_time")]


def section_frc(results, agree: Agreement, renders: "Renders"):
    out = ["<h2>5. Frequency-response curves (period-2 branch, stable solid, unstable dashed)</h2>"]
    curves, rows = {}, []
    for name in sorted(results):
        if not name.startswith("frc"):
            continue
        d, err = _data(results, name)
        if err or not d.get("branch"):
            out.append(_na(err or f"{name}: {d.get('message', 'no branch')}"))
            continue
        curves[name] = d
        rows.append(_frc_rows(name, d))
    if not curves:
        return "".join(out)
    out.append(table(["curve", "method", "PD/BP Ω low", "PD/BP Ω high", "fold Ω", "peak |w_tip|",
                      "peak |ψ_tip|",
                      "peak u_tip", "points", "time [s]"], rows))
    for lv in ("0.15", "0.20", "0.25"):
        modal, fe = curves.get(f"frc_modal_{lv}"), curves.get(f"frc_fem_{lv}")
        sel = {label: d["branch"] for label, d in
               ((f"modal N=6 ({_method_label(modal or {})})", modal), (FE_LABEL, fe)) if d}
        if sel:
            out.append(f"<h3>{lv} g RMS (paper Figs. 4, 7, 10)</h3>"
                       f"<img alt='frc {lv} g' src='{figures.frc_plot(sel, f'{lv} g RMS')}'>")
        diff = modal and fe and figures.difference_plot(
            fe["branch"], modal["branch"], "FE − modal",
            f"{FE_LABEL} minus modal N=6 at equal Ω on the stable branch, {lv} g RMS")
        if diff:
            out.append(f"<img alt='FE minus modal {lv} g' src='{diff}'>")
        d = curves.get(f"frc_modal_{lv}")
        if d and "peak_orbit" in d:
            po = d["peak_orbit"]
            po_Omega = po["Omega"]
            out.append(f"<img alt='peak time histories {lv} g' src='{figures.time_history_plot({'modal N=6': po}, f'Tip histories over one period at the peak, Ω = {po_Omega:.4f} ({lv} g; paper Figs. 5, 8, 11)')}'>")
            out.append(_snapshot_images(po, f"{lv} g", renders))
    fam = {k: v["branch"] for k, v in curves.items()
           if k.startswith("frc13_modal_") or (k.startswith("frc_modal_") and k.count("_") == 2)}
    if len(fam) > 1:
        out.append("<h3>Family of curves with increasing a_x (paper Fig. 13)</h3>"
                   f"<img alt='fig13' src='{figures.family_plot(fam)}'>")
    g, ng = curves.get("frc_modal_0.20"), curves.get("frc_modal_0.20_no_gravity")
    if g and ng:
        sel = {"gravity": g["branch"], "no gravity": ng["branch"]}
        scale = {"gravity": g["omega_1"], "no gravity": ng["omega_1"]}
        out.append("<h3>Effect of gravity at 0.20 g (paper Fig. 14)</h3>"
                   f"<img alt='fig14' src='{figures.frc_plot(sel, '0.20 g RMS against Ω/ω1', scale)}'>")
        peak_g, peak_ng = _peak(g), _peak(ng)
        out.append(table(["case", "ω1", "peak |w_tip|", "Ω/ω1 at peak"],
                         [["gravity", g["omega_1"], peak_g["w_tip_max"], peak_g["Omega"] / g["omega_1"]],
                          ["no gravity", ng["omega_1"], peak_ng["w_tip_max"], peak_ng["Omega"] / ng["omega_1"]]]))
    _agreement_frc(results, curves, agree)
    return "".join(out)


FE_LABEL = f"{ModelSpec('fem').label()} (HB mixed, H={FE_HB_H})"


def _snapshot_images(po, label, renders: "Renders") -> str:
    x, z = np.asarray(po["x"]), np.asarray(po["z"])
    title = f"Centreline over one period at the peak ({label}; paper Figs. 6, 9, 12)"
    return (f"<img alt='snapshots {label}' src='{figures.snapshots_plot(x, z, title)}'>"
            + renders.submit(x, z, label))


class Renders:
    """The pyvista renders of the peak orbits (snapshots and animation), drawn in a process
    of their own while this one draws the matplotlib figures (they took 11 s of the
    build's 32 s); :meth:`submit` returns a placeholder that :meth:`fill` replaces."""

    def __init__(self, images_dir: Path):
        from concurrent.futures import ProcessPoolExecutor
        self.images_dir, self.jobs = images_dir, {}
        self.pool = ProcessPoolExecutor(max_workers=1)

    def submit(self, x, z, label: str) -> str:
        stem = f"snapshots_{label.replace(' ', '_').replace('.', 'p')}"
        token = f"<!--render {stem}-->"
        self.jobs[token] = (label, self.pool.submit(_rendered, x, z, self.images_dir / stem))
        return token

    def fill(self, page: str) -> str:
        """``page`` with every placeholder replaced by its renders (or why they are
        missing)."""
        for token, (label, job) in self.jobs.items():
            try:
                png, gif = job.result()
                html_ = (f"<figure><img alt='pyvista snapshots {label}' class='render' "
                         f"src='{png}'><img alt='animation {label}' class='render' "
                         f"src='{gif}'><figcaption>Peak response {label}: shapes over one "
                         f"period (blue to red) and the animation (pyvista)</figcaption>"
                         f"</figure>")
            except Exception as err:   # pyvista rendering needs an off-screen OpenGL context
                html_ = _na(f"pyvista rendering unavailable: {type(err).__name__}: {err}")
            page = page.replace(token, html_)
        return page

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


def _rendered(x, z, stem: Path) -> tuple:
    """(PNG, GIF) data URIs of the snapshots and the animation, cropped to the beam."""
    from fem.io import render_animation, render_snapshots
    png = figures.crop_to_content(render_snapshots(x, z, stem.with_suffix(".png")))
    gif = figures.crop_to_content(render_animation(x, z, stem.with_suffix(".gif"), fps=12))
    return figures.file_to_data_uri(png), figures.file_to_data_uri(gif)


def _agreement_frc(results, curves, agree: Agreement):
    th, _ = _data(results, "threshold")
    for lv in ("0.15", "0.20", "0.25"):
        d = curves.get(f"frc_modal_{lv}")
        if d and th:
            pd, edges, label = _edges(d), th["edges_N6"].get(lv), f"{_method_label(d)} N=6"
            if len(pd) == 2 and edges:
                agree.add(f"PD Ω low {lv} g", label, pd[0], "linear Floquet N=6", edges["Omega_low"], 1e-6, relative=False)
                agree.add(f"PD Ω high {lv} g", label, pd[1], "linear Floquet N=6", edges["Omega_high"], 1e-6, relative=False)
    fe, modal = curves.get("frc_fem_0.20"), curves.get("frc_modal_0.20")
    if fe and modal:
        fe_row = _finest_fe_row(results, fe)
        label = f"FE HB {fe_row['elements']} el. H={fe_row['H']}"
        for side in ("low", "high"):
            ref = _special(modal, "PD")
            if fe_row.get(f"bp_{side}") is not None and len(ref) == 2:
                agree.add(f"branch point Ω {side} 0.20 g", label, fe_row[f"bp_{side}"],
                          "modal N=6", ref[0 if side == "low" else 1], 5e-4, relative=False)
        f_m = _fold(modal)
        if "fold_Omega" in fe_row and f_m:
            agree.add("fold Ω 0.20 g", label, fe_row["fold_Omega"], "modal N=6", f_m["Omega"], 5e-3)
            for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
                agree.add(f"{key} at the fold 0.20 g", label, fe_row[key], "modal N=6",
                          f_m[key], 5e-3)


def _fe_rows(results, name: str) -> list:
    """Rows of an FE refinement section with the frc_fem_0.20 branch's row merged in."""
    d, _ = _data(results, name)
    rows = list(d["rows"]) if d else []
    fe, _ = _data(results, "frc_fem_0.20")
    if fe and fe.get("branch"):
        rows.append(refinement_row(fe, ModelSpec("fem"), FE_HB_H))
    key = "H" if name == "fe_hb_harmonics" else "n_unknowns"
    return sorted(rows, key=lambda r: (r.get(key) or 0, r["elements"]))


def _finest_fe_row(results, fe) -> dict:
    """The finest FE mesh whose branch closed (the default one without the mesh
    section): the FE side of the FE-vs-modal rows."""
    closed = [r for r in _fe_rows(results, "fe_hb_elements") if r["success"]]
    return closed[-1] if closed else refinement_row(fe, ModelSpec("fem"), FE_HB_H)


def section_fe_refinement(results) -> str:
    """Tables of the FE harmonic-balance branch (0.20 g) refined in H and in the mesh,
    with the differences from the modal branch (N = 6) at its fold."""
    modal, _ = _data(results, "frc_modal_0.20")
    ref = _fold(modal) if modal else None
    out = []
    for name, title in (("fe_hb_harmonics", f"in the harmonics H ({ModelSpec('fem').label()})"),
                        ("fe_hb_elements", f"in the mesh (Reissner, H = {FE_HB_H})")):
        rows = _fe_rows(results, name)
        if not rows:
            continue
        body = []
        for r in rows:
            diffs = [(r[k] / ref[k2] - 1.0) if ref and k in r else None
                     for k, k2 in (("fold_Omega", "Omega"), ("w_tip_max", "w_tip_max"),
                                   ("psi_tip_max", "psi_tip_max"), ("u_tip_max", "u_tip_max"))]
            body.append([f"{r['elements']} x {r.get('order', 1)}", r["H"], r.get("fold_Omega"),
                         r.get("w_tip_max"),
                         r.get("psi_tip_max"), r.get("u_tip_max")]
                        + [None if x is None else f"{100 * x:+.3f} %" for x in diffs]
                        + [r.get("bp_low"), r.get("bp_high"), r.get("hb_tail_max"),
                           r.get("n_folds"), r["n_points"], r["wall_time"],
                           "closed" if r["success"] else html.escape(r["message"])])
        out.append(f"<h3>FE harmonic balance at 0.20 g refined {title}</h3>"
                   + table(["elements x order", "H", "fold Ω", "w_tip", "ψ_tip", "u_tip", "Δ fold Ω",
                            "Δ w", "Δ ψ", "Δ u", "BP Ω low", "BP Ω high",
                            "largest top-10% harmonic share", "folds", "points", "time [s]",
                            "branch"],
                           body, left=0))
    if out:
        out.insert(0, "<p>Values at the located hardening fold of branches that closed; "
                      "Δ: relative to the modal branch (N = 6, shooting) at its fold. The "
                      "converged branch has one fold (and, when it is located, the "
                      "pitchfork vertex at its end); more folds, or a branch that does not "
                      "return to the trivial solution, mean too few harmonics. The harmonic "
                      "share does not tell: the FE truncation error comes back through the "
                      "stiff axial and shear constraints (README).</p>")
    return "".join(out)


def _fold(d):
    """The located fold of a branch (its Omega and tip maxima), or None."""
    return next((sp for sp in d.get("special_points", []) if sp["kind"] == "fold"), None)


_VERDICT_CLASS = {"agree": "pass", "disagree": "fail", "unresolved": "na"}


def crosscheck_html(result: dict) -> str:
    """The rows (both limits with their error bars, difference, combined error, verdict)
    and the modal N-sequences behind them, as HTML."""
    from verification.crosscheck import extensibility_effect
    case = result["case"]
    rows = []
    for row in result["rows"]:
        m, f = row["modal"], row["fem"]
        # limits to 10 digits (they differ in the 8th to 10th), errors to 2
        rows.append([row["quantity"], _fmt(m["value"], 10), _fmt(m["error"], 2),
                     _fmt(f["value"], 10), _fmt(f["error"], 2),
                     _fmt(row["relative_difference"], 2), _fmt(row["combined_error"], 2),
                     row["tolerance"],
                     f"<span class='{_VERDICT_CLASS[row['verdict']]}'>{row['verdict']}</span>",
                     _fmt(extensibility_effect(row), 2)])
    settings = result["settings"]
    levels = settings["modal_N"]
    history = [[name, *(side.get("sequence", {}).get(str(n)) for n in levels),
                side.get("limit", {}).get("order"), side["status"]]
               for name, side in result["modal"].items()]
    note = (f"level {_fmt(case.get('level_g_rms'), 4)} g, gravity {case.get('gravity')}; modal "
            f"N = {', '.join(map(str, levels))} (harmonic balance H = "
            f"{settings['modal_harmonics']}), FE elements "
            f"{', '.join(map(str, settings['fem_elements'])) or 'none'} (H = "
            f"{settings['fem_harmonics']}, H-check {settings.get('fem_harmonics_check')}); "
            f"the modal tip rotation is the one recovered from the moment balance; "
            f"resolutions and error estimates per side are in the saved JSON. "
            + (f"The FE limits are carried to the inextensible, unshearable limit of the "
               f"modal model: the finest mesh again with EA and GA_s times "
               f"{settings['fem_stiffness_check']:g}, extrapolated linearly in 1/EA (1/"
               f"{settings['fem_stiffness_check']:g} of the correction added to the error "
               f"bar); the last column is the effect of extension and shear on the FE value "
               f"relative to the modal one (README, 'What the cross-check shows')."
               if settings.get("fem_stiffness_check") else
               f"The FE limits keep the beam's finite EA: differences beyond the error bars "
               f"in the fold and tip values of the large orbit are extension and shear, which "
               f"the inextensible modal model leaves out (they scale as 1/EA; README, 'What "
               f"the cross-check shows')."))
    return ("<h2>Converged cross-check</h2>"
            + table(["quantity", "modal limit", "error", "FE limit", "error", "rel. difference",
                     "combined error", "tolerance", "verdict", "FE ext./shear effect"],
                    rows)
            + f"<p class='note'>{html.escape(note)}</p>"
            + _crosscheck_histories(result)
            + "<h3>Modal convergence in N</h3>"
            + table(["quantity", *(f"N = {n}" for n in levels), "order", "limit"], history))


def _crosscheck_histories(result: dict) -> str:
    """The two convergence histories of every row approaching the common limit
    (:func:`figures.crosscheck_history_plot`), or nothing without sequences."""
    uri = figures.crosscheck_history_plot(result)
    return ("<h3>Convergence histories</h3><p class='note'>Each side's sequence, carried by "
            "its H-correction (and, for the FE side, to the inextensible limit), against its "
            "resolution h; the dashed line is the combined error bar.</p>"
            f"<img alt='cross-check convergence histories' src='{uri}'>") if uri else ""


def section_crosscheck(results, name: str) -> str:
    """A saved converged cross-check (:func:`crosscheck_html`), or nothing."""
    d, err = _data(results, name)
    if err or not d:
        return _na(err) if err else ""
    return crosscheck_html(d)


def section_fe_order(results, agree: Agreement):
    """FE accuracy per unknown (verification.fe_order): p-refinement on 2 elements and
    h-refinement at orders 1, 2, 4, 6 for each benchmark, with the extension/shear effect."""
    d, err = _data(results, "fe_order")
    if err:
        return _na(err)
    out = ["<h2>FE elements of order p: accuracy per unknown</h2>"
           "<p>Errors against the same FE model's p-converged value (4 elements of order "
           "10), L/h = 945. The last column is what separates the converged FE value from the "
           "inextensible, unshearable reference (elliptic integrals, 2/π, 7.837347, "
           "heavy-column shooting): the physics of extension and shear, O((h/L)²), not "
           "error (README).</p>"]
    rows = []
    for study in d["studies"]:
        name = study["benchmark"]
        series = {f"h, p = {p}": ([r["n_unknowns"] for r in h["rows"]],
                                  [r["error"] for r in h["rows"]])
                  for p, h in study["h_refinement"].items()}
        series["p = 1..8 on 2 elements"] = ([r["n_unknowns"] for r in study["p_refinement"]],
                                            [r["error"] for r in study["p_refinement"]])
        orders = ", ".join(f"p={p}: {h['observed_order']:.2f}"
                           for p, h in study["h_refinement"].items())
        within = [r for r in study["p_refinement"] if r["n_unknowns"] <= 60]
        best = min(within, key=lambda r: r["error"]) if within else None
        rows.append([name, orders, best and best["n_unknowns"], best and best["error"],
                     study["extension_and_shear"]])
        out.append(f"<img alt='fe order {name}' src='{figures.convergence_plot(series, 'unknowns', name)}'>")
        if best:
            agree.add(f"FE {name}, <= 60 unknowns vs p-converged", f"{best['n_unknowns']} unknowns",
                      best["error"], "target", 0.0, 1e-8, relative=False)
    out.insert(1, table(["benchmark", "observed h-orders (last three meshes)",
                         "unknowns (best <= 60)", "error there", "extension and shear"], rows))
    return "".join(out)


def section_convergence(results):
    d, err = _data(results, "convergence")
    if err:
        return _na(err)
    out = ["<h2>6. Convergence</h2>"]
    titles = {"frc_vs_N": "Fold frequency and peak tip response of the 0.20 g modal branch "
                          "against N (harmonic balance, the cross-check's points; shooting "
                          "with --quick)",
              "dt": "Newmark time step: tip values at the end of 4 large-amplitude periods (N = 1)"}
    for name, conv in d.items():
        key = conv["resolution_key"]
        quantities = [k for k in conv["rows"][0] if k not in (key, "h")]
        rows = [[r[key]] + [r.get(q) for q in quantities] for r in conv["rows"]]
        out.append(f"<h3>{html.escape(titles.get(name, name))}</h3>"
                   + table([key] + quantities, rows, left=0))
        summary = []
        for q in quantities:
            ex = conv["extrapolated"].get(q, {})
            order = conv["observed_order"].get(q)
            summary.append([q, order, ex.get("value"), ex.get("error_estimate"),
                            html.escape(ex.get("message", ""))])
        out.append(table(["quantity", "observed order (last three)", "Richardson value",
                          "error estimate", "verdict"], summary))
        finest = conv["rows"][-1]
        series = {q: ([r[key] for r in conv["rows"][:-1]],
                      [abs(r[q] / finest[q] - 1) for r in conv["rows"][:-1]]) for q in quantities}
        out.append(f"<img alt='convergence {name}' src='{figures.convergence_plot(series, key, 'difference from the finest resolution')}'>")
    return "".join(out)


def section_provenance(results):
    rows = [[name, rec.get("wall_time"), rec.get("provenance", {}).get("git_commit", "")[:10]]
            for name, rec in results.items()]
    prov = provenance()
    total = sum(r[1] or 0 for r in rows)
    return ("<h2>Provenance</h2>" + table(["result", "compute time [s]", "commit"], rows)
            + table(["item", "value"], [[k, str(v)] for k, v in prov.items()]
                    + [["total compute time [s]", f"{total:.1f}"]]))


def with_contents(page: str) -> tuple[str, str]:
    """(table of contents, page with anchors): every <h2> and <h3> gets an id, and the
    contents list the h2 headings with their h3 headings nested."""
    items = []

    def anchor(match):
        level, title = match.group(1), match.group(2)
        ident = f"sec{len(items) + 1}"
        items.append((level, ident, title))
        return f"<h{level} id='{ident}'>{title}</h{level}>"

    page = re.sub(r"<h([23])>(.*?)</h\1>", anchor, page)
    toc, open_sub = ["<nav><h2>Contents</h2><ul>"], False
    for level, ident, title in items:
        if level == "3" and not open_sub:
            toc.append("<ul>")
            open_sub = True
        elif level == "2" and open_sub:
            toc.append("</ul>")
            open_sub = False
        toc.append(f"<li><a href='#{ident}'>{title}</a></li>")
    toc.append("</ul>" * (2 if open_sub else 1) + "</nav>")
    return "".join(toc), page


def build_report(results: dict, out_dir: str | Path) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    renders = Renders(out_dir)
    try:
        page = renders.fill(_page(results, renders))
    finally:
        renders.close()
    path = out_dir / "index.html"
    path.write_text(page)
    return path


def _page(results: dict, renders: Renders) -> str:
    """The report's HTML, the pyvista renders as :class:`Renders` placeholders."""
    agree = Agreement()
    body = [section_case(results), section_frequencies(results, agree),
            section_threshold(results, agree), section_curves(results, agree),
            section_steady(results, agree),
            section_frc(results, agree, renders), section_fe_refinement(results),
            section_fe_order(results, agree),
            section_hb_modal(results, agree),
            section_convergence(results)]
    checks = "".join(section_crosscheck(results, name) for name in CROSSCHECKS)
    head = ("<h1>beamcheck verification report</h1><p>Two independent geometrically exact models "
            "of the axially excited vertical cantilever with tip mass (Farokhi, Kohtanen &amp; "
            "Erturk, MSSP 2023): the rotation-based modal Galerkin model and a 2-D finite-element "
            "beam. Every number below was read from saved results.</p>"
            "<h2>Agreement</h2>" + agree.html()
            + "<p class='note'>Reading the verdicts: the FE rows at the fold use the default FE "
              "model (4 elements of order 4, mesh-converged to 5e-7 at the fold) or, with "
              "--full, the finest mesh of the mesh table whose branch closed; what is left "
              "between the models there is the harmonic truncation of the FE branch and the "
              "modal model's N = 6 (README). Time integration is compared with each model's "
              "branch through the integrator's own periodic orbit, extrapolated in the time "
              "step (section 4).</p>")
    intro, agreement = head.split("<h2>Agreement</h2>", 1)
    contents, sections = with_contents(checks + "<h2>Agreement</h2>" + agreement + "".join(body)
                                       + section_provenance(results))
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>beamcheck report</title>"
            f"<style>{STYLE}</style></head><body>{intro}{contents}{sections}"
            f"<script>{IMAGE_CHECK}</script></body></html>")
    return page
