"""The sections that run as cached studies: the convergence studies, the converged
cross-checks and the cross-check along the level. Their points (the first round's, for the
self-refining cross-check along the level) are computed by the report's pool
(verification.report.schedule) before the sections read them from the study cache."""

from __future__ import annotations

from physics.case import Case
from verification import crosscheck
from verification.convergence import converge, convergence_study
from verification.crosscheck.levels import crosscheck_levels, level_cases
from verification.report.sections.primary import (
    CONFIGURATIONS,
    configuration_case,
    crosscheck_section,
)
from verification.report.settings import ReportSettings

CONVERGENCE = "convergence"
#: The converged cross-checks by section name: (level, gravity, only with --full); the
#: 0.20 g one leads the report.
CROSSCHECKS = {
    "crosscheck_0.20": (0.20, True, False),
    "crosscheck_0.15": (0.15, True, True),
    "crosscheck_0.25": (0.25, True, True),
    "crosscheck_0.20_no_gravity": (0.20, False, True),
}
#: The cross-checks of the forced configurations (verification.report.sections.primary),
#: with --full, at their configuration's default resolutions.
FORCED_CROSSCHECKS = {crosscheck_section(name): name for name in CONFIGURATIONS}
CROSSCHECKS |= {name: (None, True, True) for name in FORCED_CROSSCHECKS}
#: The cross-check of the paper's case at each of ``settings.crosscheck_levels``, refined
#: (``beamcheck crosscheck --levels``), with --full.
CROSSCHECK_LEVELS = "crosscheck_levels"
STUDY_SECTIONS = (CONVERGENCE, *CROSSCHECKS, CROSSCHECK_LEVELS)


def section_convergence(settings: ReportSettings, cache_dir: str) -> dict:
    """Refinement studies through verification.convergence: the fold and peaks of the
    0.20 g modal branch against N, and the time-step order of Newmark (tip values at the
    final time of a large-amplitude N = 1 run, where the phase error shows)."""
    return {
        key: converge(**kwargs, cache=cache_dir, progress=False)
        for key, kwargs in convergence_runs(settings)
    }


def convergence_runs(settings: ReportSettings) -> list:
    """(key, converge keyword arguments) of the convergence section's studies. Without
    --quick the branch values against N are the cross-check's modal points (harmonic
    balance at the modal harmonics, the cross-check's N: computed once for both
    sections); with it shooting at N = 2 to 5."""
    case = Case.paper(level=0.20)
    branch = (
        {"resolution": {"N": (2, 3, 4, 5)}}
        if settings.quick
        else {
            "resolution": {"N": crosscheck.MODAL_N, "n_harmonics": (settings.modal_n_harmonics,)},
            "parameters": {"method": "hb"},
        }
    )
    # the tip rotation twice: the series value and the moment-balance recovery, which the
    # cross-check compares (modal_model.recovery; harmonic balance only)
    quantities = ("fold_Omega", "peak_w", "peak_psi", "peak_u") + (
        () if settings.quick else ("peak_psi_balance",)
    )
    return [
        (
            "frc_vs_N",
            {"model": "modal", "axis": "N", **branch, "quantities": quantities, "case": case},
        ),
        (
            "dt",
            {
                "model": "modal",
                "axis": "dt",
                "resolution": {"N": (1,), "steps_per_period": (32, 64, 128, 256, 512)},
                "quantities": ("end_w", "end_psi"),
                "case": case,
                "parameters": {"periods": 4, "w_tip0": 0.3, "integrator": "newmark"},
            },
        ),
    ]


def section_crosscheck(settings: ReportSettings, cache_dir: str, name: str) -> dict:
    """One converged cross-check with the command's FE resolutions at the report's FE
    harmonics and the modal branches at the modal harmonics, checked at
    ``settings.modal_n_harmonics_check``, its points cached with the report's studies."""
    case, kwargs = crosscheck_arguments(settings, name)
    return crosscheck.run(case, **kwargs, cache=cache_dir, progress=False)


def section_crosscheck_levels(settings: ReportSettings, cache_dir: str) -> dict:
    """The cross-check of the paper's case at each of ``settings.crosscheck_levels``,
    refined within ``settings.crosscheck_levels_budget`` seconds per level, at the
    resolutions of the other cross-checks (verification.crosscheck.levels, as
    ``beamcheck crosscheck --levels``): {"levels": [one result per level], "summary"}."""
    return crosscheck_levels(
        Case.paper(),
        settings.crosscheck_levels,
        budget=settings.crosscheck_levels_budget,
        cache=cache_dir,
        progress=False,
        **_resolutions(settings),
    )


def crosscheck_arguments(settings: ReportSettings, name: str) -> tuple:
    """(case, keyword arguments of verification.crosscheck.run) of the section ``name``."""
    if name in FORCED_CROSSCHECKS:
        return configuration_case(FORCED_CROSSCHECKS[name]), {}
    level, gravity, _ = CROSSCHECKS[name]
    return Case.paper(level=level, gravity=gravity), _resolutions(settings)


def _resolutions(settings: ReportSettings) -> dict:
    """The report's harmonics of the paper's cross-checks (Resolutions overrides)."""
    return {
        "fem_n_harmonics": settings.fe_n_harmonics,
        "modal_n_harmonics": settings.modal_n_harmonics,
        "modal_n_harmonics_check": settings.modal_n_harmonics_check,
    }


def section_studies(name: str, settings: ReportSettings) -> list:
    """The studies (verification.study) a study section runs (the cross-check along the
    level: its first round at every level; refinement adds its rounds' points itself)."""
    if name == CONVERGENCE:
        return [convergence_study(**kwargs) for _, kwargs in convergence_runs(settings)]
    if name == CROSSCHECK_LEVELS:
        return [
            study
            for case in level_cases(Case.paper(), settings.crosscheck_levels)
            for study in crosscheck.crosscheck_studies(case, **_resolutions(settings))
        ]
    case, kwargs = crosscheck_arguments(settings, name)
    return crosscheck.crosscheck_studies(case, **kwargs)
