"""Shooting with the Gauss-Legendre flow: order, exact sensitivities, multipliers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from solvers.floquet import floquet_exponents, monodromy_linear, multiplier_distance, multipliers
from solvers.gauss_legendre import gauss_legendre
from solvers.options import ShootingOptions
from solvers.shooting import ShootingProblem
from tests.reference.oscillators import DuffingMathieu
from tests.reference.stuart_landau import StuartLandau


@pytest.mark.parametrize("s", [1, 2, 3])
def test_gauss_legendre_tableau_satisfies_order_conditions(s):
    """B(2s): sum b_i c_i^(k-1) = 1/k for k <= 2s, and C(s): sum_j a_ij c_j^(k-1) = c_i^k / k
    for k <= s (Hairer-Norsett-Wanner II.7), to round-off."""
    tab = gauss_legendre(s)
    for k in range(1, 2 * s + 1):
        assert abs(tab.b @ tab.c ** (k - 1) - 1.0 / k) < 1e-14
    for k in range(1, s + 1):
        assert np.max(np.abs(tab.a @ tab.c ** (k - 1) - tab.c**k / k)) < 1e-14


def test_shooting_stuart_landau_multipliers_match_closed_form():
    """On the exact cycle the multipliers are (1, exp(-2 r T)) and the exponents (0, -2 r)
    (tests/reference/stuart_landau.py). Three stages, 64 steps: the observed error is
    ~1e-10 (order 6), asserted at 1e-8."""
    sl = StuartLandau()
    problem = ShootingProblem(sl, p=1, stages=3, steps_per_period=64)
    mu = multipliers(problem.monodromy(sl.cycle_state(), sl.params.Omega))
    assert multiplier_distance(mu, sl.cycle_multipliers()) < 1e-8
    exponents = np.sort(floquet_exponents(mu, problem.period(sl.params.Omega)).real)
    assert np.max(np.abs(exponents - [-2 * sl.params.r, 0.0])) < 1e-8


def test_shooting_stuart_landau_trivial_exponents_match_closed_form():
    """About q = 0 the exponents are r +- i sqrt(omega^2 - r^2): compare the multipliers
    exp(lambda T) to 1e-8 (order 6 at 64 steps)."""
    sl = StuartLandau()
    problem = ShootingProblem(sl, p=1, stages=3, steps_per_period=64)
    mu = multipliers(problem.monodromy(np.zeros(2), sl.params.Omega))
    exact = np.exp(sl.trivial_exponents() * problem.period(sl.params.Omega))
    assert multiplier_distance(mu, exact) < 1e-8


@pytest.mark.parametrize("s", [2, 3])
def test_shooting_residual_converges_at_order_2s(s):
    """The exact cycle state is a fixed point of the exact flow, so |R| is the global error
    of the s-stage Gauss method: the fitted log-log slope over 16..64 steps must lie
    within 0.3 of 2 s."""
    sl = StuartLandau()
    steps = np.array([16, 24, 32, 48, 64])
    errors = [
        np.max(
            np.abs(
                ShootingProblem(sl, p=1, stages=s, steps_per_period=int(n)).residual(
                    sl.cycle_state(), sl.params.Omega
                )
            )
        )
        for n in steps
    ]
    slope = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope - 2 * s) < 0.3


@pytest.mark.parametrize("parameter", ["Omega", "F", "delta"])
def test_shooting_jacobian_matches_finite_differences(parameter):
    """dR/dx and dR/dlam of a nonlinear Duffing-Mathieu period-2 orbit against central
    differences (step 1e-6: truncation ~1e-12, round-off ~1e-10): agree to 1e-7."""
    dm = DuffingMathieu(alpha=1.0, delta=0.3, F=0.2, Omega=2.1, zeta=0.05)
    problem = ShootingProblem(dm, p=2, parameter=parameter, steps_per_period=24)
    x, lam, eps = np.array([0.3, -0.2]), getattr(dm.params, parameter), 1e-6
    Jx, Jl = problem.jacobian(x, lam)
    Jx_fd = np.column_stack(
        [
            (problem.residual(x + eps * e, lam) - problem.residual(x - eps * e, lam)) / (2 * eps)
            for e in np.eye(2)
        ]
    )
    Jl_fd = (problem.residual(x, lam + eps) - problem.residual(x, lam - eps)) / (2 * eps)
    assert np.max(np.abs(Jx - Jx_fd)) < 1e-7
    assert np.max(np.abs(Jl - Jl_fd)) < 1e-7


def test_shooting_monodromy_of_damped_mathieu_matches_dop853():
    """Multipliers of q = 0 of the damped Mathieu equation against the variational
    equation integrated by DOP853 at rtol = atol = 1e-13; 3 stages, 64 steps per period
    (order 6): agreement to 1e-9."""
    dm = DuffingMathieu(delta=0.3, zeta=0.02, Omega=2.05)
    problem = ShootingProblem(dm, p=1, stages=3, steps_per_period=64)
    mu = multipliers(problem.monodromy(np.zeros(2), dm.params.Omega))

    def rhs(tau, y):
        K = dm.params.omega0**2 * (1 - dm.params.delta * math.sin(dm.params.Omega * tau))
        A = np.array([[0.0, 1.0], [-K, -2 * dm.params.zeta * dm.params.omega0]])
        return (A @ y.reshape(2, 2)).ravel()

    sol = scipy.integrate.solve_ivp(
        rhs, (0, dm.forcing_period), np.eye(2).ravel(), method="DOP853", rtol=1e-13, atol=1e-13
    )
    assert multiplier_distance(mu, multipliers(sol.y[:, -1].reshape(2, 2))) < 1e-9


def test_shooting_trivial_orbit_is_exact_and_record_is_complete():
    """q = 0 solves the unforced Duffing-Mathieu equation for any Omega: R(0) = 0 exactly;
    record carries the documented keys with zero tip maxima."""
    dm = DuffingMathieu(alpha=1.0, delta=0.3, Omega=2.0)
    problem = ShootingProblem(dm, p=2)
    assert np.all(problem.residual(np.zeros(2), 2.0) == 0.0)
    rec = problem.record(np.zeros(2), 2.0)
    for key in (
        "Omega",
        "period",
        "w_tip_max",
        "u_tip_max",
        "psi_tip_max",
        "multipliers",
        "stable",
        "stability",
        "orbit_tau",
        "orbit_q",
        "orbit_v",
    ):
        assert key in rec
    assert rec["w_tip_max"] == 0.0 and rec["orbit_q"].shape == (1, problem.n_steps + 1)


def test_shooting_tip_maximum_of_forced_linear_oscillator_matches_closed_form():
    """Forced linear oscillator: steady amplitude F / sqrt((w0^2 - W^2)^2 + (2 zeta w0 W)^2).
    One Newton step solves the linear R = 0; the dense-output maximum of |q| matches to
    1e-7 (Gauss-2 at 64 steps: ~1e-9; Hermite sampling at 8 per step: ~1e-8)."""
    dm = DuffingMathieu(zeta=0.05, F=0.1, Omega=1.3)
    problem = ShootingProblem(dm, p=1, steps_per_period=64)
    x0 = np.zeros(2)
    Jx, _ = problem.jacobian(x0, 1.3)
    x = x0 - np.linalg.solve(Jx, problem.residual(x0, 1.3))
    assert np.max(np.abs(problem.residual(x, 1.3))) < 1e-12
    exact = 0.1 / math.hypot(1 - 1.3**2, 2 * 0.05 * 1.3)
    assert abs(problem.record(x, 1.3)["w_tip_max"] - exact) < 1e-7


def test_shooting_multiplier_error_estimate_tracks_true_error():
    """Gauss-2 at 16 steps on the Stuart-Landau cycle: the step-halving estimate must be
    within a factor 3 of the true multiplier error (asymptotic regime of order 4)."""
    sl = StuartLandau()
    problem = ShootingProblem(sl, p=1, steps_per_period=16, check_multipliers=True)
    x = sl.cycle_state()
    true = multiplier_distance(
        multipliers(problem.monodromy(x, sl.params.Omega)), sl.cycle_multipliers()
    )
    estimate = problem.record(x, sl.params.Omega)["multiplier_error"]
    assert true / 3 < estimate < 3 * true


def test_shooting_modal_trivial_multipliers_match_linear_floquet():
    """ModalBeam N = 6 at 0.20 g, Omega = 3.65, about psi = 0: the two multipliers nearest
    -1 from shooting (Gauss-2, 32 steps) agree with the Magnus monodromy of the
    linearisation to 1e-7 (the accuracy the PD cross-check to 1e-6 in Omega needs)."""
    from modal_model.model import ModalBeam
    from physics.case import Case

    model = ModalBeam(Case.paper(level=0.20, Omega=3.65), 6)
    problem = ShootingProblem(model, p=1, steps_per_period=32)
    mu = multipliers(problem.monodromy(np.zeros(12), 3.65))
    M, C, _ = model.linear_matrices(0.0)
    lin = monodromy_linear(M, C, lambda tau: model.linear_matrices(tau)[2], model.forcing_period)
    assert multiplier_distance(mu[:2], lin.multipliers[:2]) < 1e-7


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"steps_per_period": 2}, "steps_per_period"),
        ({"stages": 4}, "stages"),
        ({"newton_tol": 0.0}, "newton_tol"),
        ({"max_newton": 0}, "max_newton"),
        ({"n_sub": 0}, "n_sub"),
        ({"check_multipliers": 1}, "check_multipliers"),
    ],
)
def test_shooting_options_reject_bad_values(kw, name):
    with pytest.raises(ValueError, match=name):
        ShootingOptions(**kw)


def test_shooting_problem_rejects_bad_period_and_parameter():
    with pytest.raises(ValueError, match="p "):
        ShootingProblem(DuffingMathieu(), p=0)
    with pytest.raises(ValueError, match="parameter"):
        ShootingProblem(DuffingMathieu(), parameter="nonsense")
