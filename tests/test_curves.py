"""The modal model's two-parameter curves (verification.curves) against one-parameter
branches: the fold curve through the folds of the frequency-response curves and through
the fold of the response against the level at fixed Omega."""
from __future__ import annotations

import pytest

from modal_model.model import ModalBeam
from solvers.bifurcation_curves import points_at
from verification.cases import Case
from verification.curves import fold_curve, level_to_a_x
from verification.frc import frequency_response
from verification.frc_parameter import parameter_response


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
    start = model.with_params(a_x=level_to_a_x(case, 0.28))      # the start value
    response = parameter_response(start, "level", float(X[-1]), (0.18, 0.30))
    folds = [sp for sp in response.to_json()["special_points"] if sp["kind"] == "fold"]
    assert response.success and len(folds) == 1
    assert abs(folds[0]["a_x"] - a_x) < 1e-7
