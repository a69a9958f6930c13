"""The frequency-response defaults (analysis.response): harmonic balance for both models,
at MODAL_HARMONICS for the modal model, where the 0.20 g fold is at shooting's
converged limit."""

import dataclasses
import json
import math

import pytest

from analysis.frc import DEFAULT_SHOOTING
from analysis.models import ModelSpec
from analysis.response import (
    MODAL_HARMONICS,
    PARAMETRIC_HARMONICS,
    PRIMARY_HARMONICS,
    default_harmonics,
    frequency_response,
    model_response,
)
from physics import Case
from verification.cli import main

FOLD_VALUES = ("Omega", "w_tip_max", "psi_tip_max", "u_tip_max")


def _fold(response) -> dict:
    (fold,) = [sp for sp in response.to_json()["special_points"] if sp["kind"] == "fold"]
    return fold


def test_harmonic_balance_is_the_default_method_of_both_models():
    assert ModelSpec("modal").default_method == ModelSpec("fem").default_method == "hb"
    assert ModelSpec("modal").methods == ("shooting", "hb")  # the studies' default first


def test_the_default_harmonics_depend_on_the_model_and_the_excitation():
    parametric, forced = Case.paper(level=0.20), Case.paper(level=0.06, direction=math.pi / 2)
    assert default_harmonics(parametric, "modal") == MODAL_HARMONICS
    assert default_harmonics(parametric, "fem") == default_harmonics(parametric) == 30
    assert PARAMETRIC_HARMONICS == 30
    assert default_harmonics(forced, "modal") == default_harmonics(forced) == PRIMARY_HARMONICS


def test_frc_continues_the_modal_branch_by_harmonic_balance_at_the_modal_harmonics(capsys):
    assert main(["frc", "--N", "2", "--level", "0.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "hb"
    assert out["n_harmonics"] == MODAL_HARMONICS
    assert [sp["kind"] for sp in out["special_points"]].count("fold") == 1


@pytest.mark.slow
def test_at_the_modal_harmonics_the_fold_is_at_the_step_converged_shooting_fold():
    """N = 6 at 0.20 g: the default harmonic balance within 1e-8 of shooting at 240 steps
    per forcing period, five times its default step (its order-6 error there is 1e-11),
    in Omega and the tip values at the fold, and closer to it than shooting at its
    default step."""
    spec, case = ModelSpec("modal", N=6), Case.paper(level=0.20)
    hb = _fold(model_response(spec, case))
    beam = spec.build(case)
    fine_step = dataclasses.replace(DEFAULT_SHOOTING, steps_per_period=240)
    fine = _fold(frequency_response(beam, "shooting", shooting=fine_step))
    default = _fold(frequency_response(beam, "shooting"))
    for key in FOLD_VALUES:
        assert hb[key] == pytest.approx(fine[key], abs=1e-8), key
        assert abs(hb[key] - fine[key]) < abs(default[key] - fine[key]), key
