"""Compute and save every result the report shows (default and ``--quick`` settings).

Each section is a function ``settings -> dict`` run through the ResultStore, so finished
sections are not recomputed. A section whose backend is missing or fails is saved as
``{"unavailable": reason}`` and the report says so instead of showing a number.
"""
from __future__ import annotations

import logging
import traceback
from dataclasses import asdict, dataclass

import numpy as np

from solvers.provenance import provenance
from verification.cases import Case
from verification.exact import greenhill_gamma, heavy_column_frequencies, tip_mass_frequencies
from verification.models import ModelSpec

log = logging.getLogger(__name__)

PAPER = {"omega_1_gravity": 1.8250, "omega_1_no_gravity": 1.9288, "threshold_g_rms": 0.1233,
         "measured_f1_Hz": 6.0}
LEVELS = (0.15, 0.20, 0.25)
#: extra levels of the Fig. 13 family (with LEVELS)
FIG13_LEVELS = (0.13, 0.175, 0.30)


@dataclass(frozen=True)
class ReportSettings:
    quick: bool = False

    @property
    def modal_N(self):
        return (2, 4, 6, 8, 12) if self.quick else (1, 2, 3, 4, 6, 8, 10, 12, 16, 20)

    @property
    def threshold_N(self):
        return (6,) if self.quick else (2, 4, 6, 8, 10)

    @property
    def magnus_steps(self):
        """128 steps reproduce the 512-step threshold to 1e-9 (tests/test_modal_model.py)."""
        return 128 if self.quick else 256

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
        from verification.linear import natural_frequencies
        for element in ("reissner", "corotational"):
            for n_el in settings.fe_meshes:
                row = {"element": element, "elements": n_el}
                for grav in (True, False):
                    spec = ModelSpec("fem", elements=n_el, element=element)
                    row["gravity" if grav else "no_gravity"] = natural_frequencies(
                        spec, case.replace(gravity=grav), 3).tolist()
                out["fem"].append(row)
    except Exception as err:   # the FE model may not be installed in this build
        out["fem_unavailable"] = _reason(err)
    return out


def section_threshold(settings: ReportSettings) -> dict:
    from verification.linear import threshold, tongue_edges
    case = Case.paper()
    rows = []
    for N in settings.threshold_N:
        model = ModelSpec("modal", N=N).build(case)
        rows.append({"N": N, **threshold(model, case, settings.magnus_steps)})
    model = ModelSpec("modal", N=6).build(case)
    th = rows[[r["N"] for r in rows].index(6)]
    tongue = []
    factors = (1.05, 1.5, 2.2, 3.0) if settings.quick else (1.02, 1.1, 1.3, 1.6, 2.0, 2.5, 3.0)
    for a_x in th["a_x"] * np.array(factors):
        e = tongue_edges(model, case.replace(a_x=float(a_x)), th["omega_1"], settings.magnus_steps)
        tongue.append({"a_x": float(a_x), "Omega_low": e.Omega_low, "Omega_high": e.Omega_high})
    edges = {}
    for lv in LEVELS:
        e = tongue_edges(model, Case.paper(level=lv), th["omega_1"], settings.magnus_steps)
        edges[f"{lv:.2f}"] = {"Omega_low": e.Omega_low, "Omega_high": e.Omega_high}
    return {"rows": rows, "tongue": tongue, "edges_N6": edges, "paper": PAPER["threshold_g_rms"]}


def section_convergence(settings: ReportSettings, cache_dir: str) -> dict:
    """Refinement studies through verification.convergence: the fold and peaks of the
    0.20 g modal branch against N, and the time-step order of Newmark (tip values at the
    final time of a large-amplitude N = 1 run, where the phase error shows)."""
    from verification.convergence import converge
    out = {}
    Ns = (2, 3, 4, 5) if settings.quick else tuple(range(2, 11))
    out["frc_vs_N"] = converge("modal", "N", {"N": Ns}, ("fold_Omega", "peak_w", "peak_psi", "peak_u"),
                               Case.paper(level=0.20), cache=cache_dir, progress=False)
    out["dt"] = converge("modal", "dt", {"N": (1,), "steps_per_period": (32, 64, 128, 256, 512)},
                         ("end_w", "end_psi"), Case.paper(level=0.20),
                         parameters={"periods": 4, "w_tip0": 0.3, "integrator": "newmark"},
                         cache=cache_dir, progress=False)
    return out


def _steady_model(args) -> tuple:
    """One model's sweep (run in a worker process)."""
    from verification.simulate import SweepOptions, steady_sweep
    spec, case, Omegas, sweep = args
    keep = ("Omega", "w_tip_max", "u_tip_max", "psi_tip_max", "theta_minus_psi_max",
            "periodicity_defect", "wall_time", "n_steps", "success", "message", "tau", "u_tip",
            "w_tip", "psi_tip")
    try:
        runs = steady_sweep(spec, case, Omegas, SweepOptions(**sweep))
        return spec.label(), [{k: r[k] for k in keep if k in r} for r in runs]
    except Exception as err:
        return spec.label(), {"unavailable": _reason(err)}


def section_steady(settings: ReportSettings) -> dict:
    """Time integration at 0.20 g: Omega = 3.65 (inside the tongue, from a small
    perturbation), then carried up the stable branch; both models, two processes.

    The steady orbits attract weakly (|mu| ~ 0.97 per response period all along the
    branch), so an integrator's per-period defect d moves its steady state by about
    d / (1 - |mu|) ~ 30 d: at 100 steps per period the modal w_tip is still 0.5 % from
    its dt -> 0 limit, hence 160 steps (0.2 %)."""
    from concurrent.futures import ProcessPoolExecutor
    case = Case.paper(level=0.20)
    specs = [ModelSpec("modal", N=6), ModelSpec("fem", elements=16, element="reissner")]
    if settings.quick:     # start nearer the orbit so that 600 periods reach it
        jobs = [(s, (3.65,), {"steps_per_period": 100, "first_periods": 600, "w_tip0": 0.3})
                for s in specs]
    else:
        sweep = {"steps_per_period": 160, "Omega_step": 0.02}
        jobs = [(s, (3.65, 3.70, 3.76), sweep) for s in specs]
        jobs.append((ModelSpec("fem", elements=16, element="corotational"), (3.65,), sweep))
    with ProcessPoolExecutor(max_workers=2) as pool:
        runs = dict(pool.map(_steady_model, [(s, case, Om, sw) for s, Om, sw in jobs]))
    return {"case": case.to_dict(), "Omegas": sorted({o for _, Om, _ in jobs for o in Om}),
            "sweeps": {s.label(): sw for s, _, sw in jobs}, "runs": runs}


def section_frc(settings: ReportSettings, model: str, level: float, gravity: bool = True,
                N: int = 6) -> dict:
    """Frequency-response curve (modal: shooting; fem: harmonic balance) at one level, with
    the time histories and centreline snapshots of the orbit at peak amplitude."""
    from verification.commands.frc import compute_frc
    case = Case.paper(level=level, gravity=gravity)
    if model == "modal":
        spec, method = ModelSpec("modal", N=N), "shooting"
    else:
        spec, method = ModelSpec("fem", elements=16, element="reissner"), "hb"
    system = spec.build(case)
    frc = compute_frc(spec, case, method, 10 if settings.quick else 20)
    out = frc.to_json()
    out["omega_1"] = float(natural_frequency(spec, case))
    if frc.branch is not None and len(frc.branch):
        out["peak_orbit"] = _peak_orbit(system, frc.branch)
    return out


def natural_frequency(spec: ModelSpec, case: Case) -> float:
    from verification.linear import natural_frequencies
    return natural_frequencies(spec, case, 1)[0]


def _peak_orbit(system, branch, n_snapshots: int = 16) -> dict:
    """Tip histories and deformed centrelines over one response period at peak w_tip."""
    k = int(np.argmax(branch.column("w_tip_max")))
    rec = branch.points[k].record
    q, tau = np.asarray(rec["orbit_q"]), np.asarray(rec["orbit_tau"])
    u, w, psi = system.tip(q)
    idx = np.linspace(0, q.shape[1] - 1, n_snapshots).round().astype(int)
    x, z = system.centreline(q[:, idx], 41)
    return {"Omega": float(branch.points[k].lam), "tau": tau, "u_tip": u, "w_tip": w,
            "psi_tip": psi, "x": x, "z": z}


SECTIONS = {
    "case": section_case,
    "convergence": None,    # needs the store's cache directory: bound in compute_all
    "frequencies": section_frequencies,
    "threshold": section_threshold,
    "steady": section_steady,
}
for _lv in LEVELS:
    SECTIONS[f"frc_modal_{_lv:.2f}"] = (lambda lv: lambda s: section_frc(s, "modal", lv))(_lv)
SECTIONS["frc_modal_0.20_no_gravity"] = lambda s: section_frc(s, "modal", 0.20, gravity=False)
for _lv in FIG13_LEVELS:
    SECTIONS[f"frc13_modal_{_lv:.3f}"] = (lambda lv: lambda s: section_frc(s, "modal", lv))(_lv)
SECTIONS["frc_fem_0.20"] = lambda s: section_frc(s, "fem", 0.20)


def _reason(err: Exception) -> str:
    log.debug("section failed:\n%s", traceback.format_exc())
    return f"{type(err).__name__}: {err}"


def default_sections(settings: ReportSettings) -> tuple:
    """Every section; --quick leaves out the extra Fig. 13 levels."""
    return tuple(k for k in SECTIONS if not (settings.quick and k.startswith("frc13_")))


def compute_all(store, settings: ReportSettings, sections=None, progress=None) -> dict:
    """Run the named sections (default: :func:`default_sections`) through the store; a
    failing section is saved as unavailable."""
    results = {}
    for name in sections or default_sections(settings):
        fn = SECTIONS[name] or (lambda s: section_convergence(s, str(store.root / "cache")))
        if progress:
            progress(name)

        def run(fn=fn):
            try:
                return fn(settings)
            except Exception as err:
                return {"unavailable": _reason(err)}
        # keyed by the commit too: results of other code are recomputed, not mixed in
        inputs = {"settings": asdict(settings), "section": name,
                  "git_commit": provenance()["git_commit"]}
        results[name] = store.get_or_compute(name, inputs, run)
    return results

