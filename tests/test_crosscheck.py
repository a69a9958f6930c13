"""The converged cross-check: limits with error bars (verification.convergence.limit),
verdicts, the time-step extrapolation of steady states and the crosscheck command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.extrapolation import limit
from analysis.steady_map import _predicted_state, compare_with_branch, integrator_steady_state
from physics.case import Case
from physics.errors import ConvergenceFailure
from solvers.continuation import continuation
from solvers.hb import HarmonicBalanceProblem
from solvers.options import ContinuationOptions
from tests.reference.oscillators import DuffingMathieu, DuffingParams
from verification import crosscheck
from verification.cli import main
from verification.crosscheck import fe_points
from verification.verdicts import crosscheck_row


def test_limit_of_an_exact_power_law_is_exact_with_the_correction_as_error_bar():
    """f = 2 + 3 h^3 over h = 1/N, N = 6..20 (not geometric): every observed order is 3,
    the extrapolation is exact to round-off; the error bar is the whole correction
    |f* - f_20| = 3 / 20^3 (the extrapolations agree, so the spread is smaller)."""
    N = np.arange(6, 22, 2)
    res = limit(1.0 / N, 2.0 + 3.0 * N**-3.0)
    assert res.status == "extrapolated" and res.order == pytest.approx(3.0, rel=1e-8)
    assert abs(res.value - 2.0) < 1e-13
    assert res.error == pytest.approx(3.0 / 20**3, rel=1e-9)


def test_limit_error_bar_covers_the_truth_before_the_asymptotic_range():
    """f = 1 + h^2 + 5 h^3, h = 1/N: the observed order drifts from 2.5 towards 2. Over
    N = 4..64 it drifts by more than the tolerance (2.51, 2.34, 2.21): "unresolved", the
    finest value with an error bar that covers the truth (the larger of its last change
    and the correction at the smallest recent order); over N = 8..256 it is called stable (2.21,
    2.12,
    2.06) and the error bar (2.3e-5) contains the truth (the value is 4.8e-7 off)."""

    def f(N):
        return 1.0 + N**-2.0 + 5.0 * N**-3.0

    N = np.array([4, 8, 16, 32, 64])
    drifting = limit(1.0 / N, f(N))
    assert drifting.status == "unresolved" and drifting.value == f(64)
    # error bar: the last change, larger here than the correction at order 2.21
    assert drifting.error == pytest.approx(f(32) - f(64))
    assert drifting.error >= f(64) - 1.0
    N = np.array([8, 16, 32, 64, 128, 256])
    res = limit(1.0 / N, f(N))
    assert res.status == "extrapolated"
    assert abs(res.value - 1.0) <= res.error < 1e-4


def test_limit_with_two_points_uses_the_formal_order_and_its_whole_correction():
    res = limit([0.5, 0.25], [1.25, 1.0625], formal_order=2.0)  # 1 + h^2
    assert res.status == "formal" and res.value == pytest.approx(1.0)
    assert res.error == pytest.approx(0.0625)
    assert limit([0.5, 0.25], [1.25, 1.0625]).status == "unresolved"
    with pytest.raises(ValueError, match="decreasing"):
        limit([0.25, 0.5], [1.0, 2.0])


@pytest.mark.parametrize(
    "fem, expected",
    [
        ({"value": 1.0 + 2e-6, "error": 1e-6, "status": "formal"}, "agree"),
        ({"value": 1.0 + 5e-5, "error": 1e-6, "status": "formal"}, "disagree"),
        ({"value": 1.0 + 2e-6, "error": 1e-3, "status": "formal"}, "unresolved"),
        ({"value": 1.0 + 2e-6, "error": 1e-6, "status": "unresolved"}, "unresolved"),
        ({"value": None, "error": None, "status": "not computed"}, "unresolved"),
    ],
)
def test_verdict(fem, expected):
    """agree: |difference| <= combined error <= tolerance; disagree: the difference is
    outside the combined error; unresolved: error bars wider than the tolerance or a side
    without a resolved limit."""
    modal = {"value": 1.0, "error": 2e-6, "status": "extrapolated", "resolution": "N"}
    row = crosscheck_row("omega1", modal, {**fem, "resolution": "FE"}, 1e-5)
    assert row["verdict"] == expected
    assert set(row) >= {
        "quantity",
        "modal",
        "fem",
        "difference",
        "relative_difference",
        "combined_error",
        "verdict",
    }


def test_time_integration_steady_state_extrapolates_to_the_hb_orbit():
    """Forced Duffing (1 DOF): Newmark's steady state found as the fixed point of its
    one-period map at 50, 100, 200 steps, Richardson-extrapolated at the observed order 2,
    equals the harmonic-balance orbit (H = 15, converged to ~1e-12) within its error bar
    and 1e-6 (measured 1.5e-7), while the finest step alone is 1e-4 off."""
    system = DuffingMathieu(DuffingParams(omega0=1.0, zeta=0.05, alpha=1.0, F=0.1, Omega=0.8))
    problem = HarmonicBalanceProblem(system, 15, p=1)
    options = ContinuationOptions(ds=0.05, ds_max=0.2, lam_min=0.8, lam_max=1.0)
    branch = continuation(problem, np.zeros(problem.n_unknowns), 0.8, options)
    for pt in branch.points:
        pt.record["stable"] = True  # below the fold: stable
    (row,) = compare_with_branch(
        problem, branch, Omegas=(0.95,), steps=(50, 100, 200), names=("w_tip_max",)
    )
    w = row["w_tip_max"]
    assert w["limit"]["status"] == "formal" and w["limit"]["orders"][0] == pytest.approx(
        2.0, abs=0.05
    )
    assert abs(w["difference"]) <= w["limit"]["error"]
    assert abs(w["relative_difference"]) < 1e-6
    assert abs(w["finest_relative_difference"]) > 1e-5
    # started from the predicted fixed point with their own Jacobian, the finer step
    # sizes converge in at most two Newton iterations
    assert max(row["newton_iterations"][1:]) <= 2


def test_period_map_start_is_exact_for_a_step_error_quadratic_in_dt():
    """y(dt) = y(0) + C dt^2 exactly: the predicted fixed point at a finer step equals it,
    from the branch's orbit y(0) and one step size, and from two step sizes."""
    rng = np.random.default_rng(3)
    y0, C = rng.normal(size=6), rng.normal(size=6)

    def exact(k):
        return y0 + C / k**2

    states = {k: {"y": exact(k)} for k in (50, 100)}
    for done, k in (((50,), 100), ((50, 100), 200)):
        np.testing.assert_allclose(
            _predicted_state(y0, done, states, k), exact(k), rtol=0, atol=1e-15
        )


def test_integrator_steady_state_reports_non_convergence():
    system = DuffingMathieu(DuffingParams(omega0=1.0, zeta=0.05, alpha=1.0, F=0.1, Omega=0.8))
    with pytest.raises(ConvergenceFailure, match="did not converge"):
        integrator_steady_state(system, np.array([0.5, 0.0]), 20, p=1, max_iter=1)


def test_fem_resolution_rejects_bad_values():
    with pytest.raises(ValueError, match="n_el"):
        crosscheck.FEResolution(0)
    with pytest.raises(ValueError, match=r"order must be an integer in \[1, 10\]"):
        crosscheck.FEResolution(4, order=11)


def test_crosscheck_cli_bad_input_exits_2(capsys):
    assert main(["crosscheck", "--modal-N", "6", "--fem-elements", "none"]) == 2
    assert "modal_N needs at least 2" in capsys.readouterr().err
    assert main(["crosscheck", "--fem-elements", "4.5"]) == 2


@pytest.mark.slow
def test_crosscheck_cli_small_run_rows_and_cache(tmp_path, capsys):
    """A small run without refinement (modal N = 2, 3, 4 at H = 10, FE 2 and 3 elements
    at H = 10, without the FE H-check: on these linear-element branches its fold window
    does not converge, and test_h_check_values_equal_the_whole_branch_at_the_new_harmonics
    tests it) writes
    one row per quantity with the documented fields, and a second run reads every point
    from the cache."""
    args = [
        "crosscheck",
        "--level",
        "0.25",
        "--modal-N",
        "2,3,4",
        "--modal-harmonics",
        "10",
        "--modal-harmonics-check",
        "12",
        "--fem-elements",
        "2,3",
        "--fem-order",
        "1",
        "--fem-harmonics",
        "10",
        "--fem-harmonics-check",
        "0",
        "--cache",
        str(tmp_path),
        "--no-progress",
        "--json",
        "--allow-failures",
        "--no-refine",
    ]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert [r["quantity"] for r in first["rows"]] == list(crosscheck.QUANTITY_NAMES)
    for row in first["rows"]:
        assert row["verdict"] in ("agree", "disagree", "unresolved")
        assert set(row["modal"]) == {"value", "error", "resolution"}
        assert isinstance(row["fem"]["extensibility"], float)  # the EA x 10 check ran
    assert first["settings"]["fem_stiffness_check"] == 10.0
    assert first["rows"][0]["modal"]["value"] == pytest.approx(1.8234, abs=2e-2)
    assert main(args) == 0
    second = json.loads(capsys.readouterr().out)
    assert all(s["n_computed"] == 0 for s in second["study"])
    assert second["rows"] == first["rows"]


def test_report_renders_a_saved_crosscheck_result(tmp_path):
    """The report's table reads a saved result: one row per quantity with its verdict."""
    from verification.report.render import build_report

    side = {
        "value": 1.0,
        "error": 1e-6,
        "status": "extrapolated",
        "resolution": "r",
        "sequence": {"6": 1.1, "8": 1.05},
        "limit": {"order": 3.0},
    }
    rows = [
        crosscheck_row(name, side, side, crosscheck.TOLERANCE[name])
        for name in crosscheck.QUANTITY_NAMES
    ]
    result = {
        "case": {"level_g_rms": 0.2, "gravity": True},
        "rows": rows,
        "modal": {name: side for name in crosscheck.QUANTITY_NAMES},
        "settings": {
            "modal_N": [6, 8],
            "modal_n_harmonics": 40,
            "fem_n_el": [8],
            "fem_n_harmonics": 30,
            "fem_n_harmonics_check": 40,
            "fem_stiffness_check": 10.0,
        },
    }
    text = build_report({"crosscheck_0.20": {"data": result}}, tmp_path)[0].read_text()
    assert text.count("<span class='pass'>agree</span>") == len(crosscheck.QUANTITY_NAMES)
    assert "N = 8" in text and "peak_psi" in text
    assert "convergence histories" not in text  # no FE side saved: no figure
    side["limit"]["value"] = 1.0
    result["fem"] = {name: side for name in crosscheck.QUANTITY_NAMES}
    text = build_report({"crosscheck_0.20": {"data": result}}, tmp_path)[0].read_text()
    assert "<img alt='cross-check convergence histories' src='data:image/png" in text


def test_located_peaks_do_not_reuse_cached_values_of_the_stored_point_maxima():
    """The frequency-response quantities changed definition (located extrema, then the
    FE harmonics per DOF): their revision is part of the cache key, the other
    quantities' keys are unchanged."""
    from analysis.models import ModelSpec
    from physics.case import Case
    from verification.quantities import QUANTITIES, point_inputs

    spec, case = ModelSpec("modal", N=4), Case.paper(level=0.2)
    assert point_inputs(QUANTITIES["peak_u"], spec, case, {})["revision"] == 2
    assert "revision" not in point_inputs(QUANTITIES["omega1"], spec, case, {})


def test_fem_side_adds_the_h_error_or_leaves_branch_rows_unresolved():
    """Synthetic FE rows (2 and 4 elements at H = 20, the finest with its H = 30 check
    value): the branch rows are corrected by f(30) - f(20) and carry its size in their
    error bar; without the check they are unresolved, while omega1 (no H) keeps its mesh
    error bar."""

    def row(name, n, H, value):
        return {
            "quantity": f"fem_{name}",
            "model": "fem",
            "n_el": n,
            "fem_n_harmonics": H,
            "value": value,
        }

    rows = [
        row("fold_psi", 2, 20, 2.1150),
        row("fold_psi", 4, 20, 2.1153),
        row("fold_psi" + crosscheck.HCHECK, 4, 20, 2.1193),
        row("omega1", 2, 20, 1.8234170),
        row("omega1", 4, 20, 1.8234166),
    ]
    with_check = crosscheck.fem_side(rows, [2, 4], 20, 4, n_harmonics_check=30)
    assert with_check["fold_psi"]["H_error"] == pytest.approx(0.0040, abs=1e-12)
    assert with_check["fold_psi"]["error"] > 0.0040
    without = crosscheck.fem_side(rows, [2, 4], 20, 4)
    assert with_check["fold_psi"]["value"] == pytest.approx(
        without["fold_psi"]["value"] + 0.0040, abs=1e-12
    )
    assert without["fold_psi"]["status"] == "unresolved" and without["fold_psi"]["error"] is None
    assert without["omega1"]["error"] is not None


def test_modal_side_reads_its_h_check_from_the_rows_a_study_writes():
    """The modal branch rows as a study writes them (verification.study.run's rows of the
    cross-check's own modal studies), one point at the check's H: the branch rows are
    corrected by f(H_check) - f(H) at the finest N and carry its size in their error
    bar."""
    from verification.study.run import _row

    case = Case.paper(level=0.20)
    studies = [
        s
        for s in crosscheck.crosscheck_studies(
            case, modal_N=(6, 8, 10, 12), modal_n_harmonics=10, modal_n_harmonics_check=12
        )
        if s.name.startswith("crosscheck-modal")
    ]
    rows = []
    for study in studies:
        for point in study.points(crosscheck.REGISTRY):
            if point.quantity.name != "fold_Omega":
                continue
            H = point.parameters["n_harmonics"]
            value = 3.8 + 1.0 / point.spec.N**3 + 1e-6 * (H == 12)
            rows.append(_row(point, {"value": value, "wall_time": 0.0}, False, {}))
    side = crosscheck.modal_side(rows, [6, 8, 10, 12], 10, 12)["fold_Omega"]
    assert side["H_error"] == pytest.approx(1e-6, rel=1e-6)
    assert side["error"] is not None and side["error"] >= 1e-6


def test_extensibility_extrapolation_is_exact_for_a_value_linear_in_one_over_EA():
    """f = f0 + a / EA on the finest mesh (4 elements) at EA and at 10 EA: the corrected
    FE value is f0 to round-off, the correction a / EA (the limit minus the FE value) is
    kept, a tenth of it joins the error bar; a row without its stiff value is
    unresolved, and the coarser mesh's value plays no part."""
    f0, a, EA, k = 2.1192, -0.031, 1.0e3, 10.0

    def row(name, n, value):
        return {"quantity": f"fem_{name}", "model": "fem", "n_el": n, "value": value}

    fem = {
        name: {
            "value": f0 + a / EA + 1e-6,
            "error": 2e-6,
            "status": "extrapolated",
            "resolution": "FE",
            "sequence": {"3": 7.0, "4": f0 + a / EA},
        }
        for name in ("fold_psi", "fold_u")
    }
    crosscheck.add_extensibility(
        fem, [row("fold_psi", 4, f0 + a / (k * EA)), row("fold_psi", 3, 99.0)], 4, k
    )
    psi = fem["fold_psi"]
    assert psi["value"] == pytest.approx(f0 + 1e-6, abs=1e-14)
    assert psi["extensibility"] == pytest.approx(-a / EA, abs=1e-14)
    assert psi["finite_stiffness_value"] == pytest.approx(f0 + a / EA + 1e-6, abs=1e-15)
    assert psi["error"] == pytest.approx(2e-6 + abs(a / EA) / k, abs=1e-15)
    assert "inextensible limit" in psi["resolution"]
    assert fem["fold_u"]["status"] == "unresolved" and fem["fold_u"]["error"] is None


def test_the_stiffness_check_is_a_study_of_the_finest_mesh_at_k_times_EA():
    """The stiff study holds the finest mesh only, on the case with the slenderness times
    sqrt(k) (EA and GA_s times k, EI unchanged); a factor outside [2, 1e4] is refused."""
    case = Case.paper(level=0.20)
    studies = crosscheck.crosscheck_studies(case, fem_stiffness_check=10.0)
    stiff = [s for s in studies if s.name == "crosscheck-fem-stiff"]
    assert len(stiff) == 1
    points = stiff[0].points(crosscheck.REGISTRY)
    assert {p.spec.n_el for p in points} == {crosscheck.FE_ELEMENTS[-1]}
    assert [p.case.slenderness for p in points] == pytest.approx(
        [case.slenderness * 10**0.5] * len(points), rel=1e-15
    )
    assert all(
        s.name != "crosscheck-fem-stiff"
        for s in crosscheck.crosscheck_studies(case, fem_stiffness_check=None)
    )
    with pytest.raises(ValueError, match="fem_stiffness_check"):
        crosscheck.crosscheck_studies(case, fem_stiffness_check=1.5)


def test_the_fe_branch_rows_share_one_stored_response(tmp_path, monkeypatch):
    """The FE branch rows of a cross-check study computed with a store keep their
    frequency response there (verification.branches): the same response asked for again
    (the report's FE section) is read back, not computed, and gives the same branch
    values to the last digit."""
    from analysis.models import ModelSpec
    from verification import branches
    from verification.evaluations import branch_values

    case = Case.paper(level=0.20)
    spec = ModelSpec("fem", n_el=1, order=4)
    first = branches.stored_response(spec, case, 10, tmp_path)
    assert first.success, first.message
    calls = []
    monkeypatch.setattr(branches, "model_response", lambda *a, **k: calls.append(a))
    again = branches.stored_response(spec, case, 10, tmp_path)
    assert calls == []
    assert branch_values(again) == branch_values(first)
    assert [pt.lam for pt in again.branch.points] == [pt.lam for pt in first.branch.points]


def test_fe_threshold_is_the_tongue_minimum_whatever_the_range(monkeypatch):
    """The FE threshold is a property of the model: with the tongue's tolerances the
    located tongue minimum of a coarse FE model (2 linear elements) is the same from the
    0.12-0.20 g and the 0.12-0.30 g curves to 1e-9 (with the curves' default tolerances
    it moved by 2.3e-6 on the default mesh), and the same H = 6 and H = 10."""
    case = Case.paper(level=0.20)
    spec = crosscheck.FEResolution(2, order=1).spec()
    values = []
    for levels, harmonics in (((0.12, 0.20), 6), ((0.12, 0.30), 6), ((0.12, 0.20), 10)):
        monkeypatch.setattr(fe_points, "FE_THRESHOLD_LEVELS", levels)
        monkeypatch.setattr(fe_points, "FE_THRESHOLD_HARMONICS", harmonics)
        values.append(crosscheck.fem_threshold(spec, case))
    assert 0.05 < values[0] < 0.07
    assert max(values) - min(values) < 1e-9 * values[0]


def test_h_check_values_equal_the_whole_branch_at_the_new_harmonics():
    """The H = 16 check of an H = 12 branch (modal N = 3, 0.20 g; the fold located again
    on a short piece of the branch, the amplitudes at the H = 12 peaks' Omega) against the
    whole H = 16 branch: the fold values agree to the locate tolerance, and the peak
    values, stationary along the branch, to 1e-3 of their change from H = 12 to 16."""
    from analysis.frc_hb import frequency_response_hb
    from modal_model import ModalBeam
    from verification.evaluations import branch_values, fold_and_peaks

    beam = ModalBeam(Case.paper(level=0.20), 3)
    coarse = frequency_response_hb(beam, n_harmonics=12, stability=False)
    at_12 = branch_values(coarse)
    at_16 = branch_values(frequency_response_hb(beam, n_harmonics=16, stability=False))
    check = crosscheck.h_check_values(
        coarse, *fold_and_peaks(coarse.problem, coarse.branch, coarse.options), 16
    )
    for name in crosscheck.BRANCH_NAMES:
        value = check[name + crosscheck.HCHECK]
        if name.startswith("fold"):
            assert value == pytest.approx(at_16[name], rel=1e-8), name
        else:
            assert abs(value - at_16[name]) <= 1e-3 * abs(at_16[name] - at_12[name]), name
