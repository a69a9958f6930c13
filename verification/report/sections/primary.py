"""The forced configurations: the primary resonance of the upright beam shaken sideways and
of the horizontal cantilever shaken vertically, by both models, beside their converged
cross-checks (verification.crosscheck, the study sections ``crosscheck_<name>``)."""

from __future__ import annotations

import logging
import math

import numpy as np

from analysis.frc_primary import PRIMARY_HARMONICS
from analysis.linear import natural_frequencies
from analysis.models import ModelSpec
from analysis.response import model_response
from physics.case import Case
from verification.crosscheck import FORCED
from verification.report.settings import ReportSettings

log = logging.getLogger(__name__)

#: The forced configurations by name: the case's fields beyond the paper's (its level
#: the cross-check's default, FORCED.level, along the transverse direction) and a title.
CONFIGURATIONS = {
    "transverse": ({"direction": 0.5 * math.pi}, "the upright beam shaken sideways"),
    "horizontal": (
        {"direction": 0.5 * math.pi, "gravity_angle": 0.5 * math.pi},
        "the horizontal cantilever shaken vertically, across its axis",
    ),
}
#: The models of the curves: the cross-check's finest resolutions (modal N = 20, FE 3
#: elements of order 4), both at PRIMARY_HARMONICS, so that their difference along the
#: stable branch shows the models' gap rather than either's truncation.
MODAL = ModelSpec("modal", N=20)
FEM = ModelSpec("fem", n_el=FORCED.fem_n_el[-1], order=FORCED.fem_order)


def configuration_case(name: str) -> Case:
    """The case of the forced configuration ``name`` at the cross-check's default level."""
    changes, _ = CONFIGURATIONS[name]
    return Case.paper(level=FORCED.level, **changes)


def crosscheck_section(name: str) -> str:
    """The name of the configuration's cross-check section."""
    return f"crosscheck_{name}_{FORCED.level:.2f}"


def section_primary(settings: ReportSettings, configuration: str) -> dict:
    """The period-1 frequency response of the forced ``configuration`` by both models
    (harmonic balance, Hill's stability) over the default window 0.8-1.3 omega_1, with
    omega_1 about the equilibrium, the static tip values of each model, and FE minus
    modal along each stable stretch (:func:`stable_differences`)."""
    case = configuration_case(configuration)
    out = {
        "configuration": configuration,
        "title": CONFIGURATIONS[configuration][1],
        "case": case.to_dict(),
        "n_harmonics": PRIMARY_HARMONICS,
    }
    responses = {}
    for key, spec in (("modal", MODAL), ("fem", FEM)):
        frc = responses[key] = model_response(spec, case, "hb", n_harmonics=PRIMARY_HARMONICS)
        data = frc.to_json()
        data["label"] = spec.label()
        data["omega_1"] = float(natural_frequencies(spec, case, 1)[0])
        system = spec.build(case)
        data["static_tip"] = dict(
            zip(
                ("u_tip", "w_tip", "psi_tip"),
                (float(v) for v in system.tip(system.static_equilibrium())),
            )
        )
        out[key] = data
    if all(r.branch is not None and len(r.branch) for r in responses.values()):
        out["differences"] = stable_differences(responses["fem"], responses["modal"])
    return out


def stable_runs(branch) -> list:
    """The stable stretches of a branch in arclength order, lists of point indices, each
    single-valued in Omega: a primary resonance has two in its hysteresis, the resonant
    one up to the peak's fold and the low one beyond the jump-up fold."""
    runs, run = [], []
    for i, point in enumerate(branch.points):
        if point.record.get("stable"):
            run.append(i)
        elif run:
            runs.append(run)
            run = []
    return runs + ([run] if run else [])


def stable_differences(fem, modal) -> list:
    """FE minus modal at equal Omega on each stable stretch: at every stable FE point the
    modal orbit is solved at the same Omega (Newton from the modal branch interpolated
    linearly in Omega within the same stretch), so the difference is that of the models,
    not of the branches' interpolation (the resonance is sharp: linear interpolation
    between the points of either branch errs by up to 1e-2 there). The tip rotation is the
    modal one recovered from the moment balance. Returns one dict per stretch: "Omega" and
    the differences of "w_tip_max", "psi_tip_max", "u_tip_max"."""
    problem, out = modal.problem, []
    for fe_run, modal_run in zip(stable_runs(fem.branch), stable_runs(modal.branch)):
        lams = np.array([modal.branch.points[i].lam for i in modal_run])
        order = np.argsort(lams)
        xs = np.array([modal.branch.points[modal_run[i]].x for i in order])
        lams = lams[order]
        rows = {"Omega": [], "w_tip_max": [], "psi_tip_max": [], "u_tip_max": []}
        for i in fe_run:
            point = fem.branch.points[i]
            if not lams[0] <= point.lam <= lams[-1]:
                continue
            guess = np.array([np.interp(point.lam, lams, xs[:, k]) for k in range(xs.shape[1])])
            solution = problem.solve(guess, point.lam)
            if not solution.success:
                log.warning("modal orbit at Omega=%.10g not found: %s", point.lam, solution.message)
                continue
            maxima = problem.observable_maxima(solution.x, point.lam)
            rows["Omega"].append(point.lam)
            for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
                modal_key = "psi_tip_balance_max" if key == "psi_tip_max" else key
                rows[key].append(point.record[key] - maxima[modal_key])
        out.append(rows)
    return out


__all__ = [
    "CONFIGURATIONS",
    "configuration_case",
    "crosscheck_section",
    "section_primary",
    "stable_differences",
    "stable_runs",
]
