"""Time integration of both models at the time-integration level: a transient into the
orbit, and each integrator's own steady states extrapolated in the time step against its
model's harmonic-balance branch."""

from __future__ import annotations

from analysis.models import ModelSpec
from analysis.response import model_response
from analysis.simulate import SweepOptions, steady_sweep
from physics.case import Case
from verification.report.settings import ReportSettings

#: What a transient run keeps (the histories for the plot).
RUN_KEYS = (
    "Omega",
    "w_tip_max",
    "u_tip_max",
    "psi_tip_max",
    "theta_minus_psi_max",
    "periodicity_defect",
    "wall_time",
    "n_steps",
    "success",
    "message",
    "tau",
    "u_tip",
    "w_tip",
    "psi_tip",
)


def section_steady(settings: ReportSettings, model: str) -> dict:
    """Time integration at ``settings.steady_level`` for one model.

    runs: a transient at the first steady frequency (inside the tongue) from a first-mode
    tip deflection of 0.3, 600 forcing periods at 100 steps: the straight state is left
    and the orbit reached. The orbits attract weakly (a Floquet multiplier near 1), so
    such a run carries a time-step error many times the integrator's per-period defect.
    time_integration (modal, not with --quick): the integrator's own steady states at
    the steady frequencies, extrapolated in dt, against the harmonic-balance branch
    (N = 6, the modal harmonics; analysis.steady_map); the FE ones are in the
    frc_fem section at this level, which has the FE branch."""
    from analysis.frc_hb import branch_problem

    case = Case.paper(level=settings.steady_level)
    spec = ModelSpec("modal", N=6) if model == "modal" else ModelSpec("fem")
    sweep = {"steps_per_period": 100, "first_periods": 600, "w_tip0": 0.3}
    runs = steady_sweep(spec, case, settings.steady_Omegas[:1], SweepOptions(**sweep))
    out = {
        "label": spec.label(),
        "case": case.to_dict(),
        "sweep": sweep,
        "runs": [{k: r[k] for k in RUN_KEYS if k in r} for r in runs],
    }
    if model == "modal" and not settings.quick:
        H = settings.modal_n_harmonics
        frc = model_response(spec, case, "hb", n_harmonics=H)
        problem = branch_problem(spec.build(case, harmonic_balance=True), H)
        out["time_integration"] = time_integration(
            spec, case, problem, frc.branch, settings.steady_Omegas
        )
    return out


def time_integration(spec: ModelSpec, case: Case, problem, branch, Omegas) -> dict:
    """The integrator's steady states at ``Omegas`` extrapolated in dt against the
    harmonic-balance ``branch`` (analysis.steady_map), with the model's default
    integrator."""
    from analysis.steady_map import STEPS, compare_with_branch

    method, rho_inf = spec.default_integrator
    return {
        "label": spec.label(),
        "n_harmonics": problem.n_harmonics,
        "rows": compare_with_branch(
            problem, branch, Omegas, STEPS, method, rho_inf, system=spec.build(case)
        ),
    }
