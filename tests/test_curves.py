"""The modal model's two-parameter curves (analysis.curves) against one-parameter
branches: the fold curve through the folds of the frequency-response curves and through
the fold of the response against the level at fixed Omega."""

from __future__ import annotations

import pytest

from analysis.curves import fold_curve, level_to_a_x
from analysis.frc_parameter import parameter_response
from analysis.response import frequency_response
from modal_model.model import ModalBeam
from physics.case import Case
from solvers.bifurcation_curves import points_at


@pytest.mark.slow
def test_modal_fold_curve_passes_through_one_parameter_folds_in_Omega_and_in_level():
    """Modal N = 2: the fold curve over 0.15-0.25 g (shooting, started at 0.20 g) meets
    the fold of the frequency-response curve at 0.17 g (a branch it was not started from)
    within 1e-7 in Omega, and at Omega of the curve at 0.23 g the response against the
    level (frc --parameter level) folds at 0.23 g within 1e-7 in a_x: the same saddle-node
    reached along three different one-parameter paths."""
    case = Case.paper(level=0.20)
    model = ModalBeam(case, 2)
    curve = fold_curve(model, (level_to_a_x(case, 0.15), level_to_a_x(case, 0.25)))
    assert curve.success
    a_x = level_to_a_x(case, 0.17)
    frc = frequency_response(model.with_params(a_x=a_x))
    fold = [sp.lam for sp in frc.branch.special_points if sp.kind == "fold"]
    (X,) = points_at(curve, a_x)
    assert len(fold) == 1 and abs(X[-1] - fold[0]) < 1e-7
    a_x = level_to_a_x(case, 0.23)
    (X,) = points_at(curve, a_x)
    start = model.with_params(a_x=level_to_a_x(case, 0.28))  # the start value
    response = parameter_response(start, "level", float(X[-1]), (0.18, 0.30))
    folds = [sp for sp in response.to_json()["special_points"] if sp["kind"] == "fold"]
    assert response.success and len(folds) == 1
    assert abs(folds[0]["a_x"] - a_x) < 1e-7


@pytest.mark.slow
def test_fe_tongue_passes_through_the_branch_points_of_the_trivial_solution():
    """FE beam (8 Reissner elements of order 4 in the mixed form, harmonic balance H = 6,
    p = 2 symmetric subspace):
    the tongue continued as the BP curve of the trivial axial vibration (lateral block
    singular, axial unknowns free) meets, at 0.20 g, the two branch points located on
    the trivial branch continued in Omega with the same discretisation, within 1e-6 (the
    branch points are located to about sqrt(newton_tol) ds = 2e-7), and has one
    minimum (the FE threshold, 1 % above the modal one at this coarse mesh; it converges
    at order 2 in the mesh, benchmarks/bench_curves.py --fem)."""
    import dataclasses

    from analysis.curves import _trivial, tongue
    from analysis.frc_hb import LATERAL_OPTIONS, branch_problem
    from analysis.models import ModelSpec
    from solvers.continuation import continuation

    case = Case.paper(level=0.20)
    model = ModelSpec("fem", n_el=8).build(case, harmonic_balance=True)  # mixed form
    result = tongue(
        model, (level_to_a_x(case, 0.12), level_to_a_x(case, 0.25)), method="hb", n_harmonics=6
    )
    assert result.success and [sp["kind"] for sp in result.special_points] == ["minimum"]
    problem = branch_problem(model, 6)
    options = dataclasses.replace(
        LATERAL_OPTIONS,
        ds=0.005,
        ds_max=0.005,
        lam_min=3.6,
        lam_max=3.7,
        detect=("BP",),
        max_steps=1000,
    )
    trivial = continuation(problem, _trivial(problem, model, 3.6), 3.6, options)
    bps = [sp.lam for sp in trivial.special_points if sp.kind == "BP"]
    got = sorted(X[-1] for X in points_at(result, case.a_x))
    assert len(bps) == 2 and max(abs(a - b) for a, b in zip(got, bps)) < 1e-6


def test_fe_fold_curve_turns_at_its_cusp_on_the_tongue_edge():
    """FE beam (2 Reissner elements of order 4, mixed form, harmonic balance H = 10):
    the fold curve started at 0.13 g and continued down reaches its cusp, where the
    period-2 orbit shrinks to the straight beam, and climbs back as its mirror image to
    0.14 g. The cusp
    is the curve's minimum in a_x (one point) and, an orbit of zero amplitude, lies on
    the edge of the tongue of the same discretisation: within 1e-6 in Omega of the
    tongue's edge at its a_x (both are located to ~1e-9 there; the tongue's edges are
    7e-4 apart at that level), with a tip rotation below 1e-2 of the curve's largest."""
    from analysis.curves import tongue
    from analysis.models import ModelSpec

    case = Case.paper(level=0.13)
    model = ModelSpec("fem", n_el=2).build(case, harmonic_balance=True)
    a_x_range = (level_to_a_x(case, 0.12), level_to_a_x(case, 0.14))
    curve = fold_curve(model, a_x_range, method="hb", n_harmonics=10)
    assert curve.success
    kinds = {sp["kind"]: sp for sp in curve.special_points}
    assert set(kinds) == {"cusp", "minimum"}
    cusp = kinds["cusp"]
    assert cusp["located"] and (cusp["a_x"], cusp["Omega"]) == (
        kinds["minimum"]["a_x"],
        kinds["minimum"]["Omega"],
    )
    assert cusp["psi_tip_max"] < 1e-2 * max(p["psi_tip_max"] for p in curve.points)
    edges = tongue(model, a_x_range, method="hb", n_harmonics=6)
    Omegas = [X[-1] for X in points_at(edges, cusp["a_x"])]
    assert min(abs(Om - cusp["Omega"]) for Om in Omegas) < 1e-6
