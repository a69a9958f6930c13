"""The cross-model rows of the report's agreement table (verification.verdicts) as
accuracy benchmarks, at the report's settings and tolerances (0.20 g; modal N = 6, FE
Simo-Reissner 4 elements of order 4, mixed harmonic balance, rotation H = 20). Slow: FE
branches and long time integrations."""

import pytest

from analysis.frc_hb import branch_problem, frequency_response_hb
from analysis.linear import tongue_edges
from analysis.models import ModelSpec
from analysis.response import frequency_response, model_response
from analysis.simulate import AMPLITUDES, SweepOptions, steady_sweep
from modal_model import ModalBeam
from physics import Case
from verification.quantities import MAGNUS_STEPS
from verification.report.sections.time import time_integration
from verification.report.settings import ReportSettings
from verification.verdicts import TIME_INTEGRATION_TOL as TIME_INTEGRATION_TOLERANCE
from verification.verdicts import refinement_row, steady_tolerance

pytestmark = [pytest.mark.slow, pytest.mark.accuracy]
SETTINGS = ReportSettings()
FE_HB_H, MODAL_HB_H = SETTINGS.fe_n_harmonics, SETTINGS.modal_n_harmonics
CASE = Case.paper(level=0.20)
FE = ModelSpec("fem")  # the report's FE model: 4 elements of order 4, mixed HB
MODAL = ModelSpec("modal", N=6)


def _fold(branch):
    return next(sp for sp in branch.special_points if sp.kind == "fold")


@pytest.fixture(scope="module")
def modal_frc():
    frc = frequency_response(MODAL.build(CASE))
    assert frc.success, frc.message
    return frc


def _fe_frc(spec):
    frc = model_response(spec, CASE, "hb", n_harmonics=FE_HB_H)
    assert frc.success, frc.message
    return frc


@pytest.fixture(scope="module")
def fe_frc():
    return _fe_frc(FE)


def test_modal_hb_h40_matches_shooting_at_the_fold(modal_frc, accuracy):
    """Harmonic balance H = 40 against shooting, both N = 6: the fold and the tip maxima
    there within 2e-6 (H = 40 converges the modal branch to 1e-7)."""
    hb = frequency_response_hb(ModalBeam(CASE, 6), n_harmonics=40)
    assert hb.success, hb.message
    f_hb, f_sh = _fold(hb.branch), _fold(modal_frc.branch)
    accuracy.check("fold Omega 0.20 g, modal HB H=40 vs shooting", f_hb.lam, f_sh.lam, 2e-6)
    for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
        accuracy.check(
            f"{key} at the fold 0.20 g, modal HB H=40 vs shooting",
            f_hb.record[key],
            f_sh.record[key],
            2e-6,
        )


def test_fe_branch_points_and_fold_match_modal(fe_frc, modal_frc, accuracy):
    """The report's FE branch (4 elements of order 4, mixed HB, rotation H = 20) against
    modal N = 6: the branch points at the tongue edges within 5e-4 in Omega, the fold and the
    tip maxima there within 5e-3 relative (measured: fold 1.0e-4, psi 1.8e-3, u 1.4e-3;
    the modal model's own N = 6 to 12 change is of the same size)."""
    row = refinement_row(fe_frc.to_json(), FE.n_el, FE.order, FE_HB_H)
    low, high = (sp.lam for sp in modal_frc.pd_points)
    for side, ref in (("low", low), ("high", high)):
        accuracy.check(
            f"branch point Omega {side} 0.20 g, FE vs modal N=6",
            row[f"bp_{side}"],
            ref,
            5e-4,
            relative=False,
        )
    fold = _fold(modal_frc.branch)
    accuracy.check("fold Omega 0.20 g, FE vs modal N=6", row["fold_Omega"], fold.lam, 5e-3)
    for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
        accuracy.check(
            f"{key} at the fold 0.20 g, FE vs modal N=6", row[key], fold.record[key], 5e-3
        )


def _time_integration_matches_branch(spec, problem, branch, accuracy):
    """The integrator's own steady states at the report's frequencies (the report's
    time_integration, analysis.steady_map), extrapolated in dt, against the
    harmonic-balance branch within the report's tolerance (1e-4; measured <= 1.3e-6 FE,
    2.8e-7 modal), each difference inside its extrapolation error bar."""
    result = time_integration(spec, CASE, problem, branch, SETTINGS.steady_Omegas)
    for row in result["rows"]:
        for key in AMPLITUDES:
            e = row[key]
            accuracy.check(
                f"{spec.label()} {key} at Omega={row['Omega']:.2f}, "
                f"{row['method']} dt->0 vs HB H={problem.n_harmonics}",
                e["limit"]["value"],
                row["branch"][key],
                TIME_INTEGRATION_TOLERANCE,
            )
            assert abs(e["difference"]) <= e["limit"]["error"]


def test_fe_time_integration_extrapolated_in_dt_matches_the_fe_branch(fe_frc, accuracy):
    problem = branch_problem(FE.build(CASE, harmonic_balance=True), FE_HB_H)
    _time_integration_matches_branch(FE, problem, fe_frc.branch, accuracy)


def test_modal_time_integration_extrapolated_in_dt_matches_the_modal_branch(accuracy):
    frc = model_response(MODAL, CASE, "hb", n_harmonics=MODAL_HB_H)
    assert frc.success, frc.message
    problem = branch_problem(MODAL.build(CASE, harmonic_balance=True), MODAL_HB_H)
    _time_integration_matches_branch(MODAL, problem, frc.branch, accuracy)


def test_fe_steady_time_integration_matches_modal(accuracy):
    """Steady response at Omega = 3.65, 0.20 g by time integration (the --quick report's
    settings: 600 periods from w_tip = 0.3, 100 steps per period) of both models: w_tip
    and psi_tip within the report's tolerance there, 1e-2 (the modal N = 6 reference is
    4.9e-3 from N = 12 at this steep point; verification.verdicts STEADY_TOL_BY_OMEGA)."""
    sweep = SweepOptions(steps_per_period=100, first_periods=600, w_tip0=0.3)
    fe, modal = (steady_sweep(spec, CASE, (3.65,), sweep)[0] for spec in (FE, MODAL))
    assert fe["success"] and modal["success"]
    for key in ("w_tip_max", "psi_tip_max"):
        accuracy.check(
            f"steady {key} 0.20 g Omega=3.65, FE vs modal N=6",
            fe[key],
            modal[key],
            steady_tolerance(3.65),
        )


@pytest.mark.parametrize("level", [0.15, 0.25])
def test_modal_pd_points_match_linear_floquet_tongue_edges(level, accuracy):
    """The PD points of the trivial solution found by shooting continuation (N = 6) equal
    the linear Floquet tongue edges (128 Magnus steps, as in the report) within 1e-6 in
    Omega at the other two levels of the report (0.20 g: tests/test_continuation.py)."""
    case = Case.paper(level=level)
    model = ModalBeam(case, 6)
    frc = frequency_response(model)
    edges = tongue_edges(model, case, n_steps=MAGNUS_STEPS)
    for side, pd, edge in zip(("low", "high"), frc.pd_points, (edges.Omega_low, edges.Omega_high)):
        accuracy.check(
            f"PD Omega {side} {level:.2f} g, shooting N=6 vs linear Floquet N=6",
            pd.lam,
            edge,
            1e-6,
            relative=False,
        )
