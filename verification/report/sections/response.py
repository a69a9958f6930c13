"""Frequency-response curves of both models, the modal harmonic balance against shooting,
the FE refinement tables and the two-parameter curves."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from analysis.curves import START_LEVEL, curve_json, fold_curve, level_to_a_x, tongue
from analysis.frc_hb import add_stability, branch_problem
from analysis.frc_parameter import parameter_response
from analysis.linear import natural_frequencies
from analysis.models import ModelSpec
from analysis.response import branch_options, frequency_response, model_response
from physics.case import Case
from physics.errors import NumericalFailure
from verification.branches import stored_response
from verification.report.sections.time import time_integration
from verification.report.settings import ReportSettings
from verification.verdicts import refinement_row

#: Phases of the harmonic-balance orbit at the peak (the shooting orbit has its own).
PEAK_ORBIT_SAMPLES = 128


def section_frc(
    settings: ReportSettings,
    model: str,
    level: float,
    gravity: bool = True,
    method: str = "hb",
    cache_dir: str | None = None,
) -> dict:
    """The frequency-response curve at one level: the modal model (N = 6) by harmonic
    balance (its tangent turn and step limited so the curve draws smoothly) or by
    shooting, with the time histories and centreline snapshots of the orbit at peak
    amplitude; the FE model (the default mesh) by harmonic balance, its branch shared with
    the cross-check (verification.branches, under ``cache_dir``) and its Hill stability
    added, at the time-integration level with each integrator's steady states against
    it."""
    case = Case.paper(level=level, gravity=gravity)
    spec = ModelSpec("modal", N=6) if model == "modal" else ModelSpec("fem")
    if model == "modal":
        options = (
            replace(
                branch_options(method), max_angle=settings.frc_max_angle, ds_max=settings.frc_ds_max
            )
            if method == "hb"
            else None
        )
        frc = model_response(
            spec, case, method, n_harmonics=settings.modal_n_harmonics, options=options
        )
    else:
        frc = stored_response(spec, case, settings.fe_n_harmonics, cache_dir)
        if frc.success:
            add_stability(frc)
    out = frc.to_json()
    out["omega_1"] = float(natural_frequencies(spec, case, 1)[0])
    out["mesh"] = {"n_el": spec.n_el, "order": spec.order} if model == "fem" else None
    if frc.branch is None or not len(frc.branch):
        return out
    if model == "modal":
        out["peak_orbit"] = _peak_orbit(spec.build(case, harmonic_balance=method == "hb"), frc)
    elif level == settings.steady_level:
        out["time_integration"] = time_integration(
            spec,
            case,
            branch_problem(spec.build(case, harmonic_balance=True), settings.fe_n_harmonics),
            frc.branch,
            settings.steady_Omegas,
        )
    return out


def _peak_orbit(system, frc, n_snapshots: int = 16) -> dict:
    """Tip histories and deformed centrelines over one response period at peak w_tip (a
    shooting record carries its orbit; a harmonic-balance one is sampled from its series)."""
    branch = frc.branch
    point = branch.points[int(np.argmax(branch.column("w_tip_max")))]
    if "orbit_q" in point.record:
        q, tau = np.asarray(point.record["orbit_q"]), np.asarray(point.record["orbit_tau"])
    else:
        tau, q, _, _ = frc.problem.states(point.x, point.lam, PEAK_ORBIT_SAMPLES)
        tau, q = np.append(tau, frc.problem.period(point.lam)), np.hstack([q, q[:, :1]])
    u, w, psi = system.tip(q)
    idx = np.linspace(0, q.shape[1] - 1, n_snapshots).round().astype(int)
    x, z = system.centreline(q[:, idx], 41)
    return {
        "Omega": float(point.lam),
        "tau": tau,
        "u_tip": u,
        "w_tip": w,
        "psi_tip": psi,
        "x": x,
        "z": z,
    }


def section_hb_modal(settings: ReportSettings) -> dict:
    """The 0.20 g modal branch (N = 6) by harmonic balance for increasing H: the located
    fold and the tip maxima there, compared with the shooting branch of the
    frc_modal_0.20 section (the same model and case)."""
    case, spec = Case.paper(level=0.20), ModelSpec("modal", N=6)
    rows = []
    for H in settings.hb_modal_n_harmonics:
        d = model_response(spec, case, "hb", n_harmonics=H).to_json()
        fold = next(sp for sp in d["special_points"] if sp["kind"] == "fold")
        rows.append(
            {
                "method": "hb",
                "H": H,
                "fold_Omega": fold["Omega"],
                "w_tip_max": fold["w_tip_max"],
                "psi_tip_max": fold["psi_tip_max"],
                "u_tip_max": fold["u_tip_max"],
                "wall_time": d["wall_time"],
                "hb_tail": max((p.get("hb_tail", 0.0) for p in d["branch"]), default=None),
            }
        )
    return {"rows": rows}


def section_fe_hb_refinement(settings: ReportSettings, axis: str) -> dict:
    """The FE harmonic-balance branch at 0.20 g (mixed form) refined in H on the default
    mesh (``axis`` "harmonics") or in the mesh at ``settings.fe_n_harmonics`` ("elements");
    the default mesh at that H is the frc_fem_0.20 section's. Each row: the located fold
    and the tip maxima there, the branch points, the largest harmonic tail and the cost;
    a run too coarse to close its branch, or whose continuation fails, is a row that says
    so (too few harmonics is what the table shows)."""
    case = Case.paper(level=0.20)
    runs = (
        [(ModelSpec("fem"), H) for H in settings.fe_refinement_n_harmonics]
        if axis == "harmonics"
        else [
            (ModelSpec("fem", n_el=n, order=p), settings.fe_n_harmonics)
            for n, p in settings.fe_refinement_meshes
        ]
    )
    rows = []
    for spec, H in runs:
        try:
            frc = model_response(spec, case, "hb", n_harmonics=H)
        except NumericalFailure as err:
            rows.append(
                {
                    "n_el": spec.n_el,
                    "order": spec.order,
                    "H": H,
                    "success": False,
                    "message": f"{type(err).__name__}: {err}",
                    "wall_time": None,
                    "n_points": 0,
                }
            )
            continue
        rows.append(refinement_row(frc.to_json(), spec.n_el, spec.order, H))
    return {"axis": axis, "rows": rows}


def section_curves(settings: ReportSettings) -> dict:
    """The two-parameter picture of the modal model (N = 6) by harmonic balance: the
    tongue (branch-point curve of the straight solution, its minimum the threshold) and
    the fold curve of the period-2 branch over the curve levels, and the response against
    the level at ``settings.response_Omegas``, all started from one frequency-response
    curve at START_LEVEL."""
    spec = ModelSpec("modal", N=6)
    H = settings.modal_n_harmonics
    system = spec.build(Case.paper(level=START_LEVEL), harmonic_balance=True)
    start = frequency_response(system, "hb", n_harmonics=H)
    out = _two_parameter_curves(
        spec,
        {"tongue": settings.tongue_n_harmonics, "fold": H},
        settings.curve_levels,
        start,
    )
    out["response"] = [
        parameter_response(
            system, "level", Omega, settings.curve_levels, method="hb", n_harmonics=H, start=start
        ).to_json()
        for Omega in settings.response_Omegas
    ]
    return out


def section_curves_fem(settings: ReportSettings) -> dict:
    """The same tongue and fold curve of the default FE model (mixed form, harmonic
    balance), drawn over the modal ones."""
    return _two_parameter_curves(
        ModelSpec("fem"),
        {"tongue": settings.tongue_n_harmonics, "fold": settings.fe_curve_n_harmonics},
        settings.curve_levels,
    )


def _two_parameter_curves(spec: ModelSpec, harmonics: dict, levels: tuple, start=None) -> dict:
    """{"levels", "model", "tongue", "fold"}: the tongue and the fold curve over ``levels``
    by harmonic balance, as ``beamcheck curve`` computes them (``harmonics`` H by kind;
    ``start``: the fold curve's start frequency response at START_LEVEL when already
    computed)."""
    case = Case.paper()
    a_x_range = tuple(level_to_a_x(case, v) for v in levels)
    edges = tongue(
        spec.build(case.replace(a_x=a_x_range[1]), harmonic_balance=True),
        a_x_range,
        method="hb",
        n_harmonics=harmonics["tongue"],
    )
    fold = fold_curve(
        spec.build(Case.paper(level=START_LEVEL), harmonic_balance=True),
        a_x_range,
        method="hb",
        frc=start,
        n_harmonics=harmonics["fold"],
    )
    return {
        "levels": list(levels),
        "model": spec.label(),
        "method": "hb",
        "harmonics": harmonics,
        "tongue": curve_json(edges, case),
        "fold": curve_json(fold, case),
    }
