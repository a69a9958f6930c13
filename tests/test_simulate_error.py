"""The time-step error that ``steady_response`` and ``beamcheck simulate`` report: it
brackets the difference from the step-converged maxima, ``rtol`` meets its target, bad
options are refused by name."""

import json
import math

import pytest

from analysis.simulate import AMPLITUDES, SimulationOptions, steady_response, time_step_errors
from modal_model.model import ModalBeam
from physics.case import Case
from verification.cli import main

COARSE = 25  # steps per forcing period: a time-step error of ~10 %


#: A case whose orbit attracts fast: with 4.4 times the paper's viscous damping, at
#: 1.0 g, its Floquet multipliers are ~0.93 per response period (the paper's case: ~0.97
#: near the tongue edge), so that runs started 10 % off the orbit settle to 1e-5 in 150
#: forcing periods. Tip rotation 1.13 rad.
CASE = Case.paper(level=1.0, Omega=3.6, c_d=0.15)


@pytest.fixture(scope="module")
def settled():
    """The modal beam (N = 2) after 400 forcing periods at COARSE steps per period with
    the error check, and the step-converged maxima: Richardson from runs at 100 and 200
    steps per period continued from that state for 150 periods (their error bar ~4e-4,
    thirty times below the tested errors)."""
    model = ModalBeam(CASE, 2)
    checked = steady_response(
        model, SimulationOptions(periods=400, steps_per_period=COARSE, error_check=True)
    )
    state = dict(q0=checked["q_final"], v0=checked["v_final"], a0=checked["a_final"])
    fine = [
        steady_response(model, SimulationOptions(periods=150, steps_per_period=s), **state)
        for s in (100, 200)
    ]
    reference = {k: v["limit"] for k, v in time_step_errors(*fine).items()}
    return model, checked, reference


def test_time_step_error_brackets_the_step_converged_maxima(settled):
    """At COARSE steps per period every reported maximum lies within its estimated
    time-step error of the step-converged value, and the estimate is not loose by more
    than 2x (Richardson's distance plus its bar is 5/4 of the asymptotic error; observed
    ratios 1.24); the Richardson limits themselves are within that error bar too."""
    _, res, reference = settled
    assert res["success"] and res["steps_per_period"] == COARSE
    assert res["time_step_check"]["steps_per_period"] == [COARSE, 2 * COARSE]
    assert res["time_step_check"]["periods"] == [400, 134]
    for key in AMPLITUDES:
        actual = abs(res[key] - reference[key])
        estimate = res["time_step_error"][key]
        assert actual <= estimate <= 2.0 * actual
        assert abs(res["step_converged"][key] - reference[key]) <= estimate
    assert res["relative_time_step_error"] == pytest.approx(
        max(res["time_step_error"][k] / res[k] for k in AMPLITUDES)
    )


def test_rtol_chooses_a_step_that_meets_it(settled):
    """rtol = 1e-2 from COARSE steps (relative error ~0.06) refines the step once (to 69
    steps per period) and reports a run whose maxima are within 1e-2 of the
    step-converged ones, relative, as its own estimate says."""
    model, _, reference = settled
    res = steady_response(model, SimulationOptions(periods=400, steps_per_period=COARSE, rtol=1e-2))
    assert res["success"], res["message"]
    assert COARSE < res["steps_per_period"] <= 8 * COARSE
    assert res["relative_time_step_error"] <= 1e-2
    for key in AMPLITUDES:
        assert abs(res[key] - reference[key]) <= 1e-2 * abs(reference[key])


def test_rtol_out_of_reach_is_a_failure_that_says_why():
    """A target that the step cap cannot reach reports success False and the error it got."""
    model = ModalBeam(Case.paper(level=0.2, Omega=3.65), 1)
    res = steady_response(
        model, SimulationOptions(periods=4, steps_per_period=8, rtol=1e-12, check_periods=2)
    )
    assert not res["success"] and "rtol 1e-12 not met" in res["message"]
    assert res["time_step_error"] is not None


@pytest.mark.parametrize(
    "options, name",
    [
        ({"rtol": 0.0}, "rtol"),
        ({"rtol": 1.0}, "rtol"),
        ({"rtol": math.nan}, "rtol"),
        ({"rtol": 1e-3, "integrator": "dop853"}, "rtol"),
        ({"check_periods": 1}, "check_periods"),
        ({"periods": 1}, "periods"),
        ({"steps_per_period": 3}, "steps_per_period"),
    ],
)
def test_bad_simulation_options_name_the_option(options, name):
    with pytest.raises(ValueError, match=name):
        SimulationOptions(**options)


def _strict(text: str):
    def refuse(constant):
        raise AssertionError(f"non-strict JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_cli_simulate_reports_its_time_step_error_in_strict_json(capsys):
    """The JSON carries the estimate, the extrapolated maxima and the runs compared; the
    summary shows each maximum with its error; --no-error-check leaves them out."""
    argv = ["simulate", "--N", "1", "--level", "0.2", "--periods", "6", "--steps-per-period", "20"]
    assert main([*argv, "--json"]) == 0
    out = _strict(capsys.readouterr().out)
    assert set(out["time_step_error"]) == set(AMPLITUDES) == set(out["step_converged"])
    assert out["time_step_check"]["steps_per_period"] == [20, 40]
    assert out["relative_time_step_error"] > 0
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "psi_tip_max = " in text and "+- " in text and "time step: 20 steps" in text
    assert main([*argv, "--json", "--no-error-check"]) == 0
    assert "time_step_error" not in _strict(capsys.readouterr().out)
