"""The cross-model rows of the report's agreement table (verification/report/build.py) as
accuracy benchmarks, at the report's settings and tolerances (0.20 g; modal N = 6, FE
Simo-Reissner 4 elements of order 4, mixed harmonic balance, rotation H = 20). Slow: FE
branches and long time integrations."""
import pytest

from modal_model import ModalBeam
from physics import Case
from verification.commands.frc import compute_frc
from verification.frc import frequency_response
from verification.frc_hb import branch_problem, frequency_response_hb
from verification.models import ModelSpec
from verification.linear import tongue_edges
from verification.report.build import steady_tolerance
from verification.report.compute import FE_HB_H, MAGNUS_STEPS, refinement_row
from verification.simulate import SimulationOptions, SweepOptions, steady_response, steady_sweep

pytestmark = [pytest.mark.slow, pytest.mark.accuracy]
CASE = Case.paper(level=0.20)
FE = ModelSpec("fem")          # the report's FE model: 4 elements of order 4, mixed HB
MODAL = ModelSpec("modal", N=6)


def _fold(branch):
    return next(sp for sp in branch.special_points if sp.kind == "fold")


@pytest.fixture(scope="module")
def modal_frc():
    frc = frequency_response(MODAL.build(CASE))
    assert frc.success, frc.message
    return frc


def _fe_frc(spec):
    frc = compute_frc(spec, CASE, "hb", FE_HB_H)
    assert frc.success, frc.message
    return frc


@pytest.fixture(scope="module")
def fe_frc():
    return _fe_frc(FE)


def test_modal_hb_h40_matches_shooting_at_the_fold(modal_frc, accuracy):
    """Harmonic balance H = 40 against shooting, both N = 6: the fold and the tip maxima
    there within 2e-6 (H = 40 converges the modal branch to 1e-7, README)."""
    hb = frequency_response_hb(ModalBeam(CASE, 6), n_harmonics=40)
    assert hb.success, hb.message
    f_hb, f_sh = _fold(hb.branch), _fold(modal_frc.branch)
    accuracy.check("fold Omega 0.20 g, modal HB H=40 vs shooting", f_hb.lam, f_sh.lam, 2e-6)
    for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
        accuracy.check(f"{key} at the fold 0.20 g, modal HB H=40 vs shooting",
                       f_hb.record[key], f_sh.record[key], 2e-6)


def test_fe_branch_points_and_fold_match_modal(fe_frc, modal_frc, accuracy):
    """The report's FE branch (4 elements of order 4, mixed HB, rotation H = 20) against
    modal N = 6: the branch points at the tongue edges within 5e-4 in Omega, the fold and the
    tip maxima there within 5e-3 relative (measured: fold 1.0e-4, psi 1.8e-3, u 1.4e-3;
    the modal model's own N = 6 to 12 change is of the same size, README)."""
    row = refinement_row(fe_frc.to_json(), FE, FE_HB_H)
    low, high = (sp.lam for sp in modal_frc.pd_points)
    for side, ref in (("low", low), ("high", high)):
        accuracy.check(f"branch point Omega {side} 0.20 g, FE vs modal N=6",
                       row[f"bp_{side}"], ref, 5e-4, relative=False)
    fold = _fold(modal_frc.branch)
    accuracy.check("fold Omega 0.20 g, FE vs modal N=6", row["fold_Omega"], fold.lam, 5e-3)
    for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
        accuracy.check(f"{key} at the fold 0.20 g, FE vs modal N=6", row[key],
                       fold.record[key], 5e-3)


def test_fe_hb_matches_fe_time_integration(fe_frc, accuracy):
    """At Omega = 3.70 on the stable branch: generalized-alpha (480 steps per period, 150
    periods, the report's refined run) started on the HB orbit stays within 1e-3 of it in
    the tip maxima (the integrator's own orbit is ~30 per-period defects away, README)."""
    system = FE.build(CASE.replace(Omega=3.70))
    hb_system = FE.build(CASE, harmonic_balance=True)        # the branch's mixed form
    problem = branch_problem(hb_system, FE_HB_H)
    stable = [pt for pt in fe_frc.branch.points if pt.record.get("stable") and not pt.special]
    start = min(stable, key=lambda pt: abs(pt.lam - 3.70))
    sol = problem.solve(start.x, 3.70)
    assert sol.success, sol.message
    hb = problem.record(sol.x, 3.70)
    _, Q, V, _ = problem.states(sol.x, 3.70)
    method, rho_inf = FE.default_integrator
    res = steady_response(system, SimulationOptions(periods=150, steps_per_period=480,
                                                    integrator=method, rho_inf=rho_inf),
                          q0=hb_system.displacements(Q[:, 0]),
                          v0=hb_system.displacements(V[:, 0]))
    assert res["success"], res["message"]
    for key in ("w_tip_max", "psi_tip_max", "u_tip_max"):
        accuracy.check(f"FE {key} at Omega=3.70, HB H={FE_HB_H} vs generalized-alpha", hb[key],
                       res[key], 1e-3, relative=False)


def test_fe_steady_time_integration_matches_modal(accuracy):
    """Steady response at Omega = 3.65, 0.20 g by time integration (the --quick report's
    settings: 600 periods from w_tip = 0.3, 100 steps per period) of both models: w_tip
    and psi_tip within the report's tolerance there, 1e-2 (the modal N = 6 reference is
    4.9e-3 from N = 12 at this steep point; verification.report.build STEADY_TOLERANCE)."""
    sweep = SweepOptions(steps_per_period=100, first_periods=600, w_tip0=0.3)
    fe, modal = (steady_sweep(spec, CASE, (3.65,), sweep)[0] for spec in (FE, MODAL))
    assert fe["success"] and modal["success"]
    for key in ("w_tip_max", "psi_tip_max"):
        accuracy.check(f"steady {key} 0.20 g Omega=3.65, FE vs modal N=6", fe[key],
                       modal[key], steady_tolerance(3.65))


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
        accuracy.check(f"PD Omega {side} {level:.2f} g, shooting N=6 vs linear Floquet N=6",
                       pd.lam, edge, 1e-6, relative=False)
