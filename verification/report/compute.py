"""Compute and save every result the report shows (default and ``--quick`` settings).

Each section is a function ``settings -> dict`` run through the ResultStore, so finished
sections are not recomputed. A section whose backend is missing or fails is saved as
``{"unavailable": reason}`` and the report says so instead of showing a number.
"""
from __future__ import annotations

import json
import logging
import time
import traceback
from concurrent.futures import (FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor,
                                wait)
from dataclasses import asdict, dataclass, replace

import numpy as np

from physics.case import Case
from solvers.provenance import provenance
from verification.exact import greenhill_gamma, heavy_column_frequencies, tip_mass_frequencies
from analysis.models import ModelSpec
from verification.quantities import MAGNUS_STEPS
from verification.report.progress import SectionProgress
from verification.store import ResultStore
from verification.study import evaluate_task, store_outcome

log = logging.getLogger(__name__)

PAPER = {"omega_1_gravity": 1.8250, "omega_1_no_gravity": 1.9288, "threshold_g_rms": 0.1233,
         "measured_f1_Hz": 6.0}
LEVELS = (0.15, 0.20, 0.25)
#: extra levels of the Fig. 13 family (with LEVELS)
FIG13_LEVELS = (0.13, 0.175, 0.30)
#: frequencies at 0.20 g of the time integration against the branches (on the stable
#: branch; the transient runs at the first, inside the tongue) and the harmonics of the
#: modal harmonic-balance branch there (converged to ~1e-7, far below the dt-error)
STEADY_OMEGAS = (3.65, 3.70, 3.76)
STEADY_LEVEL = 0.20
MODAL_HB_H = 30
#: Largest turn of the tangent and largest step of the modal harmonic-balance
#: frequency-response curves: the defaults (0.6, 0.4) give 21-28 points, drawn as visible
#: polygons (Omega steps up to 0.085); these give 41-65 points, Omega steps up to 0.024,
#: like shooting, for 1-3 s more per curve
FRC_STEPS = {"max_angle": 0.2, "ds_max": 0.1}
#: harmonics of the FE branches (FE_HB_H: that of the frc_fem sections and of the FE side
#: of the report's cross-checks, the command's default; rotation H = 30, centreline 45:
#: fold values within 1.2e-5 of H = 40, where H = 20 leaves 2.3e-4 and so cross-check
#: error bars wider than the 1e-4 tolerance, for 50 s instead of 25 s per branch) and the
#: refinements of the FE harmonic-balance tables
FE_HB_H = 30
FE_HB_HARMONICS = (10, 15, 20, 25, 40)
FE_HB_MESHES = ((2, 4), (6, 4), (4, 6))
#: Levels (g RMS) of the two-parameter curves (the threshold, 0.1233, inside), and the
#: frequencies of the response
#: against the level (inside the hysteresis range of 0.20 g: 3.6705 to 3.8342)
CURVE_LEVELS = (0.12, 0.30)
#: harmonics of the tongues (the straight solution: the FE model's axial vibration, the
#: modal model's psi = 0), and the levels of the FE fold curve: from 0.13 g, since below
#: it the curve turns at a cusp 1e-4 g above the threshold that the FE corrector, at its
#: residual floor (~1e-8), does not resolve (over 0.12-0.30 g the run stalled there after
#: 500 s, 103 points; the modal curve turns there cleanly)
TONGUE_H = 6
FE_FOLD_LEVELS = (0.13, 0.30)
RESPONSE_OMEGAS = (3.75, 3.80)


@dataclass(frozen=True)
class ReportSettings:
    """quick: the two-minute settings; full: also the sections marked ``full_only`` (the
    FE branches at 0.15 and 0.25 g, the FE refinement tables)."""

    quick: bool = False
    full: bool = False

    @property
    def modal_N(self):
        return (2, 4, 6, 8, 12) if self.quick else (1, 2, 3, 4, 6, 8, 10, 12, 16, 20)

    @property
    def threshold_N(self):
        return (6,) if self.quick else (2, 4, 6, 8)

    @property
    def fe_meshes(self):
        return (4, 8, 16) if self.quick else (4, 8, 16, 32, 64)



def section_case(settings: ReportSettings) -> dict:
    paper, si = Case.paper(), Case.from_si()
    return {"paper": paper.to_dict(), "from_si": si.to_dict(),
            "levels": {f"{lv:.2f}": Case.paper(level=lv).a_x for lv in LEVELS}}


def section_frequencies(settings: ReportSettings) -> dict:
    case = Case.paper()
    out = {"exact_no_gravity": tip_mass_frequencies(case.gamma, 3).tolist(),
           "exact_gravity": heavy_column_frequencies(case.Gamma, case.gamma, 3).tolist(),
           "greenhill_no_tip_mass": greenhill_gamma(0.0),
           "critical_Gamma_tip_mass": greenhill_gamma(case.gamma),
           "paper": PAPER, "modal": [], "fem": []}
    for N in settings.modal_N:
        row = {"N": N}
        for grav in (True, False):
            w = ModelSpec("modal", N=N).build(case.replace(gravity=grav)).natural_frequencies()
            row["gravity" if grav else "no_gravity"] = w[:3].tolist()
        out["modal"].append(row)
    try:
        from analysis.linear import natural_frequencies
        for element in ("reissner", "corotational"):
            for n_el in settings.fe_meshes:
                row = {"element": element, "elements": n_el}
                for grav in (True, False):
                    spec = ModelSpec("fem", elements=n_el, element=element, order=1)
                    row["gravity" if grav else "no_gravity"] = natural_frequencies(
                        spec, case.replace(gravity=grav), 3).tolist()
                out["fem"].append(row)
    except Exception as err:   # the FE model may not be installed in this build
        out["fem_unavailable"] = _reason(err)
    return out


def section_threshold(settings: ReportSettings) -> dict:
    from analysis.linear import threshold, tongue_edges
    case = Case.paper()
    rows = []
    for N in settings.threshold_N:
        model = ModelSpec("modal", N=N).build(case)
        rows.append({"N": N, **threshold(model, case, MAGNUS_STEPS)})
    model = ModelSpec("modal", N=6).build(case)
    th = rows[[r["N"] for r in rows].index(6)]
    tongue = []
    factors = (1.05, 1.5, 2.2, 3.0) if settings.quick else (1.02, 1.1, 1.3, 1.6, 2.0, 2.5, 3.0)
    for a_x in th["a_x"] * np.array(factors):
        e = tongue_edges(model, case.replace(a_x=float(a_x)), th["omega_1"], MAGNUS_STEPS)
        tongue.append({"a_x": float(a_x), "Omega_low": e.Omega_low, "Omega_high": e.Omega_high})
    edges = {}
    for lv in LEVELS:
        e = tongue_edges(model, Case.paper(level=lv), th["omega_1"], MAGNUS_STEPS)
        edges[f"{lv:.2f}"] = {"Omega_low": e.Omega_low, "Omega_high": e.Omega_high}
    return {"rows": rows, "tongue": tongue, "edges_N6": edges, "paper": PAPER["threshold_g_rms"]}


def section_convergence(settings: ReportSettings, cache_dir: str) -> dict:
    """Refinement studies through verification.convergence: the fold and peaks of the
    0.20 g modal branch against N, and the time-step order of Newmark (tip values at the
    final time of a large-amplitude N = 1 run, where the phase error shows)."""
    from verification.convergence import converge
    return {key: converge(**kwargs, cache=cache_dir, progress=False)
            for key, kwargs in _convergence_runs(settings)}


def _convergence_runs(settings: ReportSettings) -> list:
    """(key, converge keyword arguments) of the convergence section's studies. Without
    --quick the branch values against N are the cross-check's modal points (harmonic
    balance at REPORT_MODAL_HARMONICS, N = 6 to 20: computed once for both sections);
    with it shooting at N = 2 to 5."""
    from verification.crosscheck import MODAL_N
    case = Case.paper(level=0.20)
    branch = {"resolution": {"N": (2, 3, 4, 5)}} if settings.quick else {
        "resolution": {"N": MODAL_N, "harmonics": (REPORT_MODAL_HARMONICS,)},
        "parameters": {"method": "hb"}}
    # the tip rotation twice: the series value and the moment-balance recovery, which the
    # cross-check compares (modal_model.recovery; harmonic balance only)
    quantities = ("fold_Omega", "peak_w", "peak_psi", "peak_u") + \
        (() if settings.quick else ("peak_psi_balance",))
    return [("frc_vs_N", {"model": "modal", "axis": "N", **branch, "quantities": quantities,
                          "case": case}),
            ("dt", {"model": "modal", "axis": "dt",
                    "resolution": {"N": (1,), "steps_per_period": (32, 64, 128, 256, 512)},
                    "quantities": ("end_w", "end_psi"), "case": case,
                    "parameters": {"periods": 4, "w_tip0": 0.3, "integrator": "newmark"}})]


def section_steady(settings: ReportSettings, model: str, element: str = "reissner") -> dict:
    """Time integration at 0.20 g for one model.

    runs: a transient at Omega = 3.65 (inside the tongue) from a first-mode tip deflection
    of 0.3, 600 forcing periods at 100 steps: the straight state is left and the orbit
    reached. The orbits attract weakly (|mu| ~ 0.97 per response period), so such a run
    carries a time-step error ~30 times the integrator's per-period defect.
    time_integration (modal, not with --quick): the integrator's own steady states at
    STEADY_OMEGAS, extrapolated in dt, against the harmonic-balance branch (N = 6, H =
    MODAL_HB_H; analysis.steady_map); the FE ones are in the frc_fem_0.20 section,
    which has the FE branch."""
    from analysis.simulate import SweepOptions, steady_sweep
    case = Case.paper(level=STEADY_LEVEL)
    spec = ModelSpec("modal", N=6) if model == "modal" else ModelSpec("fem", element=element)
    sweep = {"steps_per_period": 100, "first_periods": 600, "w_tip0": 0.3}
    keep = ("Omega", "w_tip_max", "u_tip_max", "psi_tip_max", "theta_minus_psi_max",
            "periodicity_defect", "wall_time", "n_steps", "success", "message", "tau", "u_tip",
            "w_tip", "psi_tip")
    runs = steady_sweep(spec, case, (STEADY_OMEGAS[0],), SweepOptions(**sweep))
    out = {"label": spec.label(), "case": case.to_dict(), "sweep": sweep,
           "runs": [{k: r[k] for k in keep if k in r} for r in runs]}
    if model == "modal" and not settings.quick:
        from analysis.response import model_response
        from analysis.frc_hb import branch_problem
        frc = model_response(spec, case, "hb", n_harmonics=MODAL_HB_H)
        problem = branch_problem(spec.build(case, harmonic_balance=True), MODAL_HB_H)
        out["time_integration"] = time_integration(spec, case, problem, frc.branch)
    return out


def time_integration(spec: ModelSpec, case: Case, problem, branch) -> dict:
    """The integrator's steady states at STEADY_OMEGAS extrapolated in dt against the
    harmonic-balance ``branch`` (analysis.steady_map), with the model's default
    integrator."""
    from analysis.steady_map import STEPS, compare_with_branch
    method, rho_inf = spec.default_integrator
    return {"label": spec.label(), "n_harmonics": problem.n_harmonics,
            "rows": compare_with_branch(problem, branch, STEADY_OMEGAS, STEPS, method, rho_inf,
                                        system=spec.build(case))}


def section_hb_modal(settings: ReportSettings, harmonics=(10, 20, 30, 40)) -> dict:
    """The 0.20 g modal branch (N = 6) by harmonic balance for increasing H: the located
    fold and the tip maxima there (a robust comparison: both methods place the fold
    precisely, whereas branch points are not at the same Omega), against the shooting
    branch of the frc_modal_0.20 section (the same model and case: not computed twice)."""
    from analysis.response import model_response
    case, spec = Case.paper(level=0.20), ModelSpec("modal", N=6)
    rows = []
    for H in harmonics:
        d = model_response(spec, case, "hb", n_harmonics=H).to_json()
        fold = next(sp for sp in d["special_points"] if sp["kind"] == "fold")
        rows.append({"method": "hb", "H": H, "fold_Omega": fold["Omega"],
                     "w_tip_max": fold["w_tip_max"], "psi_tip_max": fold["psi_tip_max"],
                     "u_tip_max": fold["u_tip_max"], "wall_time": d["wall_time"],
                     "hb_tail": max((p.get("hb_tail", 0.0) for p in d["branch"]), default=None)})
    return {"rows": rows}


def section_frc(settings: ReportSettings, model: str, level: float, gravity: bool = True,
                N: int = 6, method: str = "hb") -> dict:
    """Frequency-response curve at one level by harmonic balance (modal: H = MODAL_HB_H,
    fem: FE_HB_H; see the hb_modal and fe_hb_harmonics sections) or, for the modal
    model, by shooting (the frc_modal_0.20 section: the reference of hb_modal), with the
    time histories and centreline snapshots of the orbit at peak amplitude. By shooting
    each modal curve took 16-37 s instead of 4-7 s (README)."""
    from analysis.response import model_response
    from analysis.frc_hb import branch_options
    case = Case.paper(level=level, gravity=gravity)
    spec = ModelSpec("modal", N=N) if model == "modal" else ModelSpec("fem")
    system = spec.build(case, harmonic_balance=method == "hb")
    # the FE branch at 0.20 g keeps the cross-check's options: it is seeded into it
    options = replace(branch_options("hb"), **FRC_STEPS) \
        if (model, method) == ("modal", "hb") else None
    frc = model_response(spec, case, method, n_harmonics=MODAL_HB_H if model == "modal" else FE_HB_H,
                      options=options)
    out = frc.to_json()
    out["omega_1"] = float(natural_frequency(spec, case))
    if frc.branch is None or not len(frc.branch):
        return out
    # extras: a failure here must not discard the branch computed above
    try:
        if model == "modal":
            out["peak_orbit"] = _peak_orbit(system, frc)
        elif level == STEADY_LEVEL:
            out.update(_fem_extras(spec, case, system, frc))
    except Exception as err:
        out["extras_unavailable"] = _reason(err)
    return out


def _fem_extras(spec: ModelSpec, case: Case, system, frc) -> dict:
    """At 0.20 g: time integration against the FE branch, and the branch's cross-check
    quantities, which the report's cross-check then reads instead of recomputing the
    branch (:func:`seed_crosscheck`)."""
    from verification.crosscheck import FEResolution, fem_branch_quantities
    from analysis.frc_hb import branch_problem
    resolution = FEResolution(spec.elements, spec.p, FE_HB_H)
    return {"time_integration": time_integration(spec, case, branch_problem(system, FE_HB_H),
                                                 frc.branch),
            "crosscheck_fem": {"resolution": asdict(resolution), "wall_time": frc.wall_time,
                               "values": fem_branch_quantities(case, resolution, frc)}}


def section_curves(settings: ReportSettings) -> dict:
    """The two-parameter picture of the modal model (N = 6) by harmonic balance: the
    tongue (branch-point curve of the straight solution at TONGUE_H, its minimum the
    threshold) and the fold curve of the period-2 branch over CURVE_LEVELS, and the
    response against the level at RESPONSE_OMEGAS (analysis.curves,
    analysis.frc_parameter) at MODAL_HB_H, where the 0.20 g branch is within 1e-7 of
    shooting (section hb_modal), all started from one frequency-response curve at
    START_LEVEL. By shooting the section took 144 s instead of 30 s, with the same tongue
    minimum to 6e-15 and the response's folds to 1.5e-8 g (README)."""
    from analysis.curves import START_LEVEL
    from analysis.response import frequency_response
    from analysis.frc_parameter import parameter_response
    spec = ModelSpec("modal", N=6)
    system = spec.build(Case.paper(level=START_LEVEL), harmonic_balance=True)
    start = frequency_response(system, "hb", n_harmonics=MODAL_HB_H)
    out = _two_parameter_curves(spec, "hb", {"tongue": TONGUE_H, "fold": MODAL_HB_H},
                                start=start)
    out["response"] = [parameter_response(system, "level", Omega, CURVE_LEVELS, method="hb",
                                          n_harmonics=MODAL_HB_H, start=start).to_json()
                       for Omega in RESPONSE_OMEGAS]
    return out


def section_curves_fem(settings: ReportSettings) -> dict:
    """The same tongue and fold curve of the default FE model (mixed form, harmonic
    balance), drawn over the modal ones: the tongue at H = TONGUE_H (the straight
    solution converges in H at once: its minimum equals that of H = 20 to 1e-11, README),
    the fold curve at H = FE_HB_H over FE_FOLD_LEVELS."""
    return _two_parameter_curves(ModelSpec("fem"), "hb",
                                 {"tongue": TONGUE_H, "fold": FE_HB_H}, FE_FOLD_LEVELS)


def _two_parameter_curves(spec: ModelSpec, method: str, harmonics: dict,
                          fold_levels: tuple = CURVE_LEVELS, start=None) -> dict:
    """{"levels", "model", "tongue", "fold"}: the tongue over CURVE_LEVELS and the fold
    curve over ``fold_levels`` as ``beamcheck curve`` computes them (its options by method
    and kind; ``harmonics`` H by kind for harmonic balance; ``start``: the fold curve's
    start frequency response at START_LEVEL when already computed)."""
    from analysis.curves import START_LEVEL, curve_json
    from analysis.curves import fold_curve, level_to_a_x, tongue
    case, hb = Case.paper(), method == "hb"
    a_x_range, fold_range = (tuple(level_to_a_x(case, v) for v in levels)
                             for levels in (CURVE_LEVELS, fold_levels))
    H = {kind: {"n_harmonics": harmonics[kind]} if hb else {} for kind in ("tongue", "fold")}
    edges = tongue(spec.build(case.replace(a_x=a_x_range[1]), harmonic_balance=hb), a_x_range,
                   method=method, **H["tongue"])
    fold = fold_curve(spec.build(Case.paper(level=START_LEVEL), harmonic_balance=hb),
                      fold_range, method=method, frc=start, **H["fold"])
    return {"levels": list(CURVE_LEVELS), "model": spec.label(), "method": method,
            "harmonics": harmonics, "tongue": curve_json(edges, case),
            "fold": curve_json(fold, case)}


def section_fe_hb_refinement(settings: ReportSettings, axis: str) -> dict:
    """The FE harmonic-balance branch at 0.20 g (mixed form) refined in H on the default
    mesh (``axis`` "harmonics") or in the mesh at H = FE_HB_H ("elements"); the default
    mesh at FE_HB_H is the frc_fem_0.20 section's. Each row: the located fold and the tip
    maxima there, the branch points, the largest harmonic tail and the cost."""
    from analysis.response import model_response
    case = Case.paper(level=0.20)
    default = ModelSpec("fem")
    runs = [(default, H) for H in FE_HB_HARMONICS] if axis == "harmonics" else \
        [(ModelSpec("fem", elements=n, order=p), FE_HB_H) for n, p in FE_HB_MESHES]
    rows = []
    for spec, H in runs:
        try:
            frc = model_response(spec, case, "hb", n_harmonics=H)
        except Exception as err:        # one failed run must not discard the others
            rows.append({"elements": spec.elements, "order": spec.p, "H": H, "success": False,
                         "message": _reason(err), "wall_time": None, "n_points": 0})
            continue
        rows.append(refinement_row(frc.to_json(), spec, H))
    return {"axis": axis, "rows": rows}


def section_fe_order(settings: ReportSettings) -> dict:
    """FE accuracy per unknown: h- and p-refinement of the static, buckling and frequency
    benchmarks (verification.fe_order)."""
    from verification.fe_order import BENCHMARKS, order_study
    return {"studies": [order_study(name) for name in BENCHMARKS]}


def refinement_row(frc: dict, spec: ModelSpec, H: int) -> dict:
    """One row of the FE refinement tables from an frc JSON record."""
    n_el = spec.elements
    folds = [sp for sp in frc["special_points"] if sp["kind"] == "fold"]
    fold = max(folds, key=lambda sp: sp["Omega"], default=None)      # the hardening fold
    edges = frc.get("tongue_edges", {})
    branch = frc.get("branch") or []
    row = {"elements": n_el, "order": spec.p, "n_unknowns": 3 * n_el * spec.p, "H": H,
           "success": frc["success"], "message": frc["message"],
           "wall_time": frc["wall_time"], "n_points": len(branch), "n_folds": len(folds),
           "n_newton": frc.get("counters", {}).get("n_newton"),
           "bp_low": edges.get("low"), "bp_high": edges.get("high"),
           "hb_tail_max": max((p.get("hb_tail", 0.0) for p in branch), default=None)}
    if fold is not None and frc["success"]:     # an unclosed branch's folds are spurious
        row.update(fold_Omega=fold["Omega"], w_tip_max=fold["w_tip_max"],
                   psi_tip_max=fold["psi_tip_max"], u_tip_max=fold["u_tip_max"])
    return row


def natural_frequency(spec: ModelSpec, case: Case) -> float:
    from analysis.linear import natural_frequencies
    return natural_frequencies(spec, case, 1)[0]


#: Phases of the harmonic-balance orbit at the peak (the shooting orbit has its own).
PEAK_ORBIT_SAMPLES = 128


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
    return {"Omega": float(point.lam), "tau": tau, "u_tip": u, "w_tip": w,
            "psi_tip": psi, "x": x, "z": z}


@dataclass(frozen=True)
class Section:
    """A report section: ``fn(settings, **kwargs)``, its rough cost in seconds (longest
    first keeps both workers busy), whether --quick computes it, whether only --full
    does and whether only --quick does."""

    fn: object
    kwargs: tuple = ()
    cost: float = 10.0
    quick: bool = True
    full_only: bool = False
    quick_only: bool = False

    def __call__(self, settings):
        return self.fn(settings, **dict(self.kwargs))


SECTIONS = {
    "case": Section(section_case, cost=0.0),
    "frequencies": Section(section_frequencies, cost=20.0),
    "threshold": Section(section_threshold, cost=55.0),
    "steady_modal": Section(section_steady, (("model", "modal"),), cost=30.0),
    # without --quick the FE time integration is that of the frc_fem_0.20 section
    "steady_fem_reissner": Section(section_steady, (("model", "fem"),), cost=60.0,
                                   quick_only=True),
    "frc_fem_0.20": Section(section_frc, (("model", "fem"), ("level", 0.20)), cost=180.0,
                            quick=False),
    "frc_fem_0.15": Section(section_frc, (("model", "fem"), ("level", 0.15)), cost=70.0,
                            quick=False, full_only=True),
    "frc_fem_0.25": Section(section_frc, (("model", "fem"), ("level", 0.25)), cost=95.0,
                            quick=False, full_only=True),
    "hb_modal": Section(section_hb_modal, cost=60.0, quick=False),
    "fe_hb_harmonics": Section(section_fe_hb_refinement, (("axis", "harmonics"),), cost=900.0,
                               quick=False, full_only=True),
    "fe_hb_elements": Section(section_fe_hb_refinement, (("axis", "elements"),), cost=600.0,
                              quick=False, full_only=True),
    "fe_order": Section(section_fe_order, cost=50.0, quick=False),
    "curves": Section(section_curves, cost=60.0, quick=False),
    "curves_fem": Section(section_curves_fem, cost=300.0, quick=False, full_only=True),
    "frc_modal_0.20_no_gravity": Section(section_frc, (("model", "modal"), ("level", 0.20),
                                                        ("gravity", False)), cost=8.0),
}
for _lv in LEVELS:
    SECTIONS[f"frc_modal_{_lv:.2f}"] = Section(
        section_frc, (("model", "modal"), ("level", _lv))
        + ((("method", "shooting"),) if _lv == STEADY_LEVEL else ()), cost=8.0)
for _lv in FIG13_LEVELS:
    SECTIONS[f"frc13_modal_{_lv:.3f}"] = Section(section_frc, (("model", "modal"), ("level", _lv)),
                                                 cost=8.0, quick=False)
#: run after the others, in this process: their studies have a process pool of their own
CONVERGENCE = "convergence"
CONVERGENCE_COST = 30.0
#: The converged cross-checks (verification.crosscheck) by section name: (level, gravity,
#: only with --full); the 0.20 g one leads the report.
CROSSCHECKS = {"crosscheck_0.20": (0.20, True, False), "crosscheck_0.15": (0.15, True, True),
               "crosscheck_0.25": (0.25, True, True),
               "crosscheck_0.20_no_gravity": (0.20, False, True)}
CROSSCHECK_COST = 300.0
#: The modal side of the report's cross-checks: H = 30, its H-error measured against
#: H = 40 at N = 20 (the command's 40 / 50 cost twice as much; the H = 30 modal fold
#: values are within 1.2e-5 of H = 40, so the modal error bars of the branch rows grow to
#: about that, a tenth of their 1e-4 tolerance).
REPORT_MODAL_HARMONICS = 30
REPORT_MODAL_HARMONICS_CHECK = 40
STUDY_SECTIONS = (CONVERGENCE, *CROSSCHECKS)


def section_crosscheck(settings: ReportSettings, cache_dir: str, name: str) -> dict:
    """One converged cross-check with the command's default FE resolutions (H = FE_HB_H,
    checked at H = 40) and the modal branches at REPORT_MODAL_HARMONICS, checked at
    REPORT_MODAL_HARMONICS_CHECK, its points cached with the report's study cache."""
    from verification import crosscheck
    case, kwargs = _crosscheck_arguments(name)
    return crosscheck.run(case, **kwargs, cache=cache_dir, progress=False)


def _crosscheck_arguments(name: str) -> tuple:
    """(case, keyword arguments) of the cross-check section ``name``."""
    level, gravity, _ = CROSSCHECKS[name]
    return Case.paper(level=level, gravity=gravity), {
        "fem_harmonics": FE_HB_H, "modal_harmonics": REPORT_MODAL_HARMONICS,
        "modal_harmonics_check": REPORT_MODAL_HARMONICS_CHECK}


def section_studies(name: str, settings: ReportSettings) -> list:
    """The studies (verification.study) a study section runs."""
    if name == CONVERGENCE:
        from verification.convergence import convergence_study
        return [convergence_study(**kwargs) for _, kwargs in _convergence_runs(settings)]
    from verification.crosscheck import crosscheck_studies
    case, kwargs = _crosscheck_arguments(name)
    return crosscheck_studies(case, **kwargs)


def study_tasks(names, settings: ReportSettings, cache_dir: str, skip=frozenset()) -> dict:
    """label -> Task: the uncomputed tasks of the study sections ``names``, planned over
    all of them at once so that a computation two sections share (the convergence
    section's branch values against N are the cross-check's modal points) runs once and
    stores every point of both (tasks with keys in ``skip`` left out: the FE points the
    frc_fem sections will seed), to run in the report's pool beside the other sections;
    the sections then read them from the cache."""
    from verification.crosscheck import REGISTRY, expected_cost
    from verification.study import pending_tasks
    studies = [study for name in names for study in section_studies(name, settings)]
    tasks = pending_tasks(studies, ResultStore(cache_dir, allow_nan=False), REGISTRY,
                          expected_cost)
    out = {}
    for task in (t for t in tasks if not {p.key for p in t.points} & skip):
        point = task.first
        H = point.parameters.get("harmonics", point.parameters.get("fem_harmonics"))
        out[f"study point #{len(out) + 1} {point.spec.label()}" + (f" H={H}" if H else "")] = task
    return out


def seeded_keys(names) -> frozenset:
    """Keys of the cross-check FE points that :func:`seed_crosscheck` will write from the
    frc_fem sections among ``names`` (computed in this run or saved)."""
    from verification.crosscheck import FE_ELEMENTS, FE_ORDER, FEResolution, fem_points
    spec = ModelSpec("fem")
    if spec.elements not in FE_ELEMENTS or spec.p != FE_ORDER:
        return frozenset()
    keys = set()
    for name in (n for n in names if n in CROSSCHECKS):
        level, gravity, _ = CROSSCHECKS[name]
        if gravity and f"frc_fem_{level:.2f}" in names:
            resolution = FEResolution(spec.elements, spec.p, FE_HB_H)
            keys |= {p.key for p in fem_points(Case.paper(level=level), resolution)}
    return frozenset(keys)


def _previous_wall(cache_root, key: str, default: float) -> float:
    """The wall time of point ``key`` in any saved study cache (other commits), else
    ``default``: the progress bar's estimate."""
    for path in sorted(cache_root.glob(f"*/{key}.json")):
        try:
            return float(json.loads(path.read_text())["wall_time"])
        except (OSError, ValueError, KeyError):
            continue
    return default


def _reason(err: Exception) -> str:
    log.debug("section failed:\n%s", traceback.format_exc())
    return f"{type(err).__name__}: {err}"


def default_sections(settings: ReportSettings) -> tuple:
    """Every section --quick, the default or --full settings compute, the studies
    (convergence, cross-checks; not with --quick) last."""
    checks = () if settings.quick else tuple(
        name for name, (*_, full_only) in CROSSCHECKS.items() if settings.full or not full_only)
    return tuple(k for k, sec in SECTIONS.items()
                 if (sec.quick or not settings.quick) and (settings.full or not sec.full_only)
                 and (settings.quick or not sec.quick_only)) \
        + (CONVERGENCE,) + checks


def _run_section(name: str, settings: ReportSettings, cache_dir: str):
    """(name, data, wall time) of one section; a failure becomes {"unavailable": reason}."""
    start = time.perf_counter()
    try:
        if name == CONVERGENCE:
            data = section_convergence(settings, cache_dir)
        elif name in CROSSCHECKS:
            data = section_crosscheck(settings, cache_dir, name)
        else:
            data = SECTIONS[name](settings)
    except Exception as err:
        data = {"unavailable": _reason(err)}
    return name, data, time.perf_counter() - start


def section_inputs(settings: ReportSettings, name: str, commit) -> dict:
    """What a saved section is keyed by: the settings, its name and the git commit."""
    return {"settings": asdict(settings), "section": name, "git_commit": commit}


def _fresh(store, name: str, inputs: dict) -> bool:
    """Saved for exactly these inputs (a section saved as unavailable is not fresh)."""
    return store.holds(name, inputs) and "unavailable" not in store.load(name)["data"]


def expected_cost(store, name: str) -> float:
    """Seconds a section is expected to take: its last saved wall time (of any commit or
    settings), else its rough cost."""
    saved = store.load(name)
    if saved is not None and saved.get("wall_time"):
        return float(saved["wall_time"])
    if name in SECTIONS:
        return SECTIONS[name].cost
    return CROSSCHECK_COST if name in CROSSCHECKS else CONVERGENCE_COST


def compute_all(store, settings: ReportSettings, sections=None, progress: bool = False,
                max_workers: int = 2) -> dict:
    """Compute the named sections (default: :func:`default_sections`) that the store does
    not hold for these settings and this commit, ``max_workers`` at a time, longest
    first; each is saved as soon as it finishes, so an interrupted report resumes. The
    study sections (convergence, cross-checks) have their points computed in the same
    pool, task by task (written to the study cache as they finish), and are then
    assembled in this process from the cache. ``progress``: a bar with the time left and
    a line per section on stderr."""
    names = list(sections or default_sections(settings))
    commit = provenance()["git_commit"]
    inputs = {name: section_inputs(settings, name, commit) for name in names}
    todo = [n for n in names if not _fresh(store, n, inputs[n])]
    # the study cache is keyed by a point's inputs only: one per commit, so that the
    # convergence tables of other code are recomputed too (an interruption still resumes)
    cache_root = store.root / "cache"
    cache_dir = str(cache_root / str(commit)[:12])
    studies = [n for n in todo if n in STUDY_SECTIONS]
    tasks = study_tasks(studies, settings, cache_dir, seeded_keys(names))
    expected = {n: STUDY_ASSEMBLY_COST if n in studies else expected_cost(store, n)
                for n in todo}
    expected.update({label: _previous_wall(cache_root, task.first.key, STUDY_TASK_COST)
                     for label, task in tasks.items()})
    bar = SectionProgress(expected, disable=not progress)
    study_store = ResultStore(cache_dir, allow_nan=False)

    def save(name, result, wall):
        if name in tasks:      # a study point, to the cache its section reads (or retries)
            store_outcome(tasks[name], result, study_store, {})
            bar.finished(name, wall, failed="error" in result)
            return
        store.save(name, inputs[name], wall, data=result)
        bar.finished(name, wall, failed="unavailable" in result)

    jobs = [(n, _run_section, (n, settings, cache_dir)) for n in todo if n not in studies]
    jobs += [(label, _run_task, (label, task)) for label, task in tasks.items()]
    jobs.sort(key=lambda job: -expected[job[0]])
    try:
        with ProcessPoolExecutor(max_workers=max_workers) as pool:
            _drain(pool, jobs, max_workers, bar, save)
        for name in (n for n in studies if n in CROSSCHECKS):
            seed_crosscheck(store, name, settings, commit, cache_dir)
        with ThreadPoolExecutor(max_workers=1) as thread:
            _drain(thread, [(n, _run_section, (n, settings, cache_dir)) for n in studies], 1,
                   bar, save)
    finally:
        bar.close()
    return {n: store.load(n) for n in names}


#: Seconds the progress bar expects for a study section whose points the pool computed
#: (it reads them from the cache), and for a study point never timed before.
STUDY_ASSEMBLY_COST = 2.0
STUDY_TASK_COST = 10.0


def _run_task(label: str, task):
    """(label, outcome of verification.study.evaluate_task, its wall time) in a worker."""
    outcome = evaluate_task(task)
    return label, outcome, outcome["wall_time"]


def seed_crosscheck(store, name: str, settings: ReportSettings, commit, cache_dir: str) -> bool:
    """Hand the FE branch of the frc_fem section at the cross-check's level (its
    ``crosscheck_fem`` quantities, saved by this commit with these settings) to the
    cross-check's cache when its resolution is one of the cross-check's meshes, so the
    branch is not computed twice. Whether it did."""
    from verification.crosscheck import FE_ELEMENTS, FE_ORDER, FEResolution, seed_fem_point
    level, gravity, _ = CROSSCHECKS[name]
    source = f"frc_fem_{level:.2f}"
    if not gravity or not _fresh(store, source, section_inputs(settings, source, commit)):
        return False
    seed = store.load(source)["data"].get("crosscheck_fem")
    if not seed or seed["resolution"]["n_el"] not in FE_ELEMENTS \
            or (seed["resolution"]["order"], seed["resolution"]["H"]) != (FE_ORDER, FE_HB_H):
        return False
    seed_fem_point(Case.paper(level=level, gravity=gravity), FEResolution(**seed["resolution"]),
                   seed["values"], cache_dir, seed["wall_time"])
    return True


def _drain(executor, jobs: list, slots: int, bar, save) -> None:
    """Run ``jobs`` ((name, fn, args): fn(*args) returns (name, result, wall time)) on
    ``executor``, ``slots`` at a time (so the bar knows which run), saving each as it
    finishes and refreshing the bar every second."""
    pending, running = list(jobs), {}
    while pending or running:
        while pending and len(running) < slots:
            name, fn, args = pending.pop(0)
            running[executor.submit(fn, *args)] = name
            bar.started(name)
        done, _ = wait(running, timeout=1.0, return_when=FIRST_COMPLETED)
        for future in done:
            running.pop(future)
            save(*future.result())
        bar.refresh()
