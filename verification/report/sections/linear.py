"""The case, the linear natural frequencies, the instability threshold and tongue, and the
FE element's accuracy per unknown."""

from __future__ import annotations

import numpy as np

from analysis.linear import natural_frequencies, threshold, tongue_edges
from analysis.models import ModelSpec
from physics.case import Case
from verification.exact import greenhill_gamma, heavy_column_frequencies, tip_mass_frequencies
from verification.quantities import MAGNUS_STEPS
from verification.report.settings import PAPER, ReportSettings


def section_case(settings: ReportSettings) -> dict:
    """The paper's groups and those from the SI data of Table 1, and a_x of each level."""
    paper, si = Case.paper(), Case.from_si()
    return {
        "paper": paper.to_dict(),
        "from_si": si.to_dict(),
        "levels": {f"{lv:.2f}": Case.paper(level=lv).a_x for lv in settings.levels},
    }


def section_frequencies(settings: ReportSettings) -> dict:
    """omega_1..3 with and without gravity: exact (tip-mass frequency equation,
    heavy-column shooting), the paper's, the modal model's against N and the FE model's
    (linear elements) against the mesh."""
    case = Case.paper()
    out = {
        "exact_no_gravity": tip_mass_frequencies(case.tip_mass_ratio, 3).tolist(),
        "exact_gravity": heavy_column_frequencies(case.Gamma, case.tip_mass_ratio, 3).tolist(),
        "greenhill_no_tip_mass": greenhill_gamma(0.0),
        "critical_Gamma_tip_mass": greenhill_gamma(case.tip_mass_ratio),
        "paper": PAPER,
        "modal": [],
        "fem": [],
    }
    for N in settings.modal_N:
        row = {"N": N}
        for gravity in (True, False):
            w = ModelSpec("modal", N=N).build(case.replace(gravity=gravity)).natural_frequencies()
            row["gravity" if gravity else "no_gravity"] = w[:3].tolist()
        out["modal"].append(row)
    for element in ("reissner", "corotational"):
        for n_el in settings.fe_meshes:
            row = {"element": element, "n_el": n_el}
            spec = ModelSpec("fem", n_el=n_el, element=element, order=1)
            for gravity in (True, False):
                row["gravity" if gravity else "no_gravity"] = natural_frequencies(
                    spec, case.replace(gravity=gravity), 3
                ).tolist()
            out["fem"].append(row)
    return out


def section_threshold(settings: ReportSettings) -> dict:
    """The threshold against N (linear Floquet), the N = 6 tongue at multiples of it, and
    its edges at each level."""
    case = Case.paper()
    rows = [
        {"N": N, **threshold(ModelSpec("modal", N=N).build(case), case, MAGNUS_STEPS)}
        for N in settings.threshold_N
    ]
    model = ModelSpec("modal", N=6).build(case)
    th = rows[[r["N"] for r in rows].index(6)]
    tongue = []
    for a_x in th["a_x"] * np.array(settings.tongue_factors):
        e = tongue_edges(model, case.replace(a_x=float(a_x)), th["omega_1"], MAGNUS_STEPS)
        tongue.append({"a_x": float(a_x), "Omega_low": e.Omega_low, "Omega_high": e.Omega_high})
    edges = {}
    for lv in settings.levels:
        e = tongue_edges(model, Case.paper(level=lv), th["omega_1"], MAGNUS_STEPS)
        edges[f"{lv:.2f}"] = {"Omega_low": e.Omega_low, "Omega_high": e.Omega_high}
    return {"rows": rows, "tongue": tongue, "edges_N6": edges, "paper": PAPER["threshold_g_rms"]}


def section_fe_order(settings: ReportSettings) -> dict:
    """FE accuracy per unknown: h- and p-refinement of the static, buckling and frequency
    benchmarks (verification.fe_order)."""
    from verification.fe_order import BENCHMARKS, NO_GRAVITY, order_study

    return {
        "slenderness": NO_GRAVITY.slenderness,
        "studies": [order_study(name) for name in BENCHMARKS],
    }
