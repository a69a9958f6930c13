"""AUTO-07p, the paper's own continuation code, as a third solver of the modal model beside
beamcheck's shooting and harmonic balance (verification.auto_check); skipped, with the
reason, where AUTO-07p is not installed."""

from __future__ import annotations

from verification.auto_check import auto_crosscheck, default_cases
from verification.report.settings import ReportSettings


def section_auto07p(settings: ReportSettings) -> dict:
    """AUTO-07p's PD points, fold Omega and fold values against shooting (also
    step-converged) and harmonic balance at the report's levels and ``settings.auto_N``."""
    return auto_crosscheck(default_cases(settings.levels), n_modes=settings.auto_N)
