"""Floquet multipliers, stability classification and the linear Floquet helper."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from solvers.floquet import (
    ParametricStiffness,
    _generic_exponents,
    _magnus_monodromy,
    _parametric_exponents,
    classify,
    floquet_exponents,
    monodromy_linear,
    multiplier_distance,
    multipliers,
    nearest_multiplier,
    period_doubling_test,
)

ZETA, DELTA, OMEGA = 0.02, 0.3, 2.05


def _mathieu_K(tau):
    """Damped Mathieu a + 2 zeta v + (1 - delta sin(Omega tau)) q = 0 (omega0 = 1)."""
    return np.array([[1.0 - DELTA * math.sin(OMEGA * tau)]])


def _dop853_monodromy(A_of, period):
    """Independent reference: the fundamental matrix by DOP853 at rtol = atol = 1e-13."""
    n = A_of(0.0).shape[0]

    def rhs(tau, y):
        return (A_of(tau) @ y.reshape(n, n)).ravel()

    sol = scipy.integrate.solve_ivp(
        rhs, (0.0, period), np.eye(n).ravel(), method="DOP853", rtol=1e-13, atol=1e-13
    )
    return sol.y[:, -1].reshape(n, n)


def _mathieu_A(tau):
    return np.array([[0.0, 1.0], [-_mathieu_K(tau)[0, 0], -2.0 * ZETA]])


def test_monodromy_linear_damped_mathieu_matches_dop853():
    """Magnus-4 plus Richardson (order 6) at 256 steps against DOP853 at 1e-13: the
    observed error estimate is ~1e-13, so 1e-10 leaves margin for the reference."""
    T = 2 * math.pi / OMEGA
    res = monodromy_linear(np.eye(1), np.array([[2 * ZETA]]), _mathieu_K, T)
    ref = _dop853_monodromy(_mathieu_A, T)
    assert np.max(np.abs(res.monodromy - ref)) < 1e-10
    assert multiplier_distance(res.multipliers, multipliers(ref)) < 1e-10
    assert res.error_estimate < 1e-9


def test_monodromy_linear_determinant_is_liouville_exact():
    """det Phi = exp(-tr(M^-1 C) T) exactly (Liouville); for two coupled damped Mathieu
    oscillators the product of the multipliers must match it to 1e-12 relative."""
    w = np.array([1.0, 2.3])
    C = np.diag(2 * 0.01 * w)

    def K(tau):
        return np.diag(w**2) * (1 - 0.2 * math.sin(2.0 * tau)) + 0.3 * np.array([[0, 1], [1, 0]])

    res = monodromy_linear(np.eye(2), C, K, math.pi)
    assert abs(np.prod(res.multipliers).real / math.exp(-np.trace(C) * math.pi) - 1) < 1e-12


@pytest.mark.parametrize("form", ["generic", "parametric"])
def test_magnus_monodromy_converges_at_order_4(form):
    """The unextrapolated Magnus product has global error O(h^4): the fitted log-log slope
    over 16..128 steps must lie in [3.8, 4.2], with the exponents from A(tau) at the Gauss
    points or from the constant parts of A = A0 + sin(Omega tau) B."""
    T = 2 * math.pi / OMEGA
    ref = monodromy_linear(np.eye(1), np.array([[2 * ZETA]]), _mathieu_K, T, n_steps=1024)
    exponents = (
        _generic_exponents(_mathieu_A)
        if form == "generic"
        else _parametric_exponents(_mathieu_A(0.0), np.array([[0.0, 0.0], [DELTA, 0.0]]), OMEGA)
    )
    steps = np.array([16, 32, 64, 128])
    errors = [
        np.max(np.abs(_magnus_monodromy(exponents(0.0, T, int(n))) - ref.monodromy)) for n in steps
    ]
    slope = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert 3.8 < slope < 4.2


def test_parametric_stiffness_gives_the_generic_monodromy():
    """Two modes, K(tau) = K0 + sin(Omega tau) K1 with coupled K1: the monodromy from the
    constant parts (ParametricStiffness) equals that from K(tau) at the Gauss points to
    round-off (1e-13), and ParametricStiffness evaluates K(tau)."""
    K0, K1 = np.array([[1.0, 0.2], [0.2, 6.0]]), np.array([[-0.3, 0.1], [0.1, -0.5]])
    M, C = np.array([[1.0, 0.1], [0.1, 2.0]]), np.diag([0.04, 0.1])
    K = ParametricStiffness(K0, K1, OMEGA)
    assert np.array_equal(K(0.3), K0 + math.sin(OMEGA * 0.3) * K1)
    T = 2 * math.pi / OMEGA
    fast = monodromy_linear(M, C, K, T, n_steps=64)
    generic = monodromy_linear(M, C, lambda tau: K0 + math.sin(OMEGA * tau) * K1, T, n_steps=64)
    assert np.max(np.abs(fast.monodromy - generic.monodromy)) < 1e-13


def test_monodromy_linear_constant_coefficients_equal_matrix_exponential():
    """With K constant the Magnus step is exact: Phi = expm(A T) to round-off."""
    import scipy.linalg

    A = np.array([[0.0, 1.0], [-2.0, -0.1]])
    res = monodromy_linear(
        np.eye(1), np.array([[0.1]]), lambda t: np.array([[2.0]]), 3.0, n_steps=8
    )
    assert np.max(np.abs(res.monodromy - scipy.linalg.expm(3.0 * A))) < 1e-13


def test_classify_nearest_and_exponents_on_known_multipliers():
    """Exact small cases: classification thresholds, the multiplier nearest -1 and the
    exponents log(mu) / T."""
    mu = np.array([-0.999, 0.5 + 0.1j, 0.5 - 0.1j])
    assert classify(mu) == "stable"
    assert classify(np.array([-1.0 - 1e-8])) == "marginal"
    assert classify(np.array([1.01, 0.2])) == "unstable"
    assert nearest_multiplier(mu, -1.0) == (0, -0.999 + 0j)
    lam = floquet_exponents(np.array([math.exp(-0.5)]), 2.0)
    assert abs(lam[0] - (-0.25)) < 1e-15


def test_period_doubling_test_changes_sign_at_minus_one_only():
    """prod(1 + mu) is negative iff an odd number of real multipliers lie below -1."""
    assert period_doubling_test(np.array([-1.1, 0.3])) < 0
    assert period_doubling_test(np.array([-0.9, 0.3])) > 0
    assert period_doubling_test(np.array([-1.1 + 0.2j, -1.1 - 0.2j])) > 0


def test_multipliers_sorted_by_decreasing_modulus():
    Phi = np.diag([0.1, -2.0, 0.5])
    assert np.allclose(multipliers(Phi), [-2.0, 0.5, 0.1])


@pytest.mark.parametrize(
    "kw, name",
    [({"n_steps": 7}, "n_steps"), ({"n_steps": 2}, "n_steps"), ({"period": -1.0}, "period")],
)
def test_monodromy_linear_rejects_bad_input(kw, name):
    args = dict(M=np.eye(1), C=np.zeros((1, 1)), K_of_tau=_mathieu_K, period=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        monodromy_linear(**args)
