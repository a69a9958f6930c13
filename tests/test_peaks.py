"""Peaks of smooth functions (solvers.peaks) and the refined orbit maxima of harmonic
balance, against exact extrema."""

import math

import numpy as np
import pytest

from solvers.hb.basis import trigonometric_value
from solvers.hb.maxima import refined_max
from solvers.peaks import parabolic_minimum


def _exact_minimum_function(x):
    """f = -cos(x - 0.3) + 0.1 cos(2 (x - 0.3)): f' = 0 and f'' = 0.6 at x = 0.3 exactly,
    f = -0.9 there, with a cubic term about it (x - 0.3 is not the only scale)."""
    return -math.cos(x - 0.3) + 0.1 * math.cos(2.0 * (x - 0.3)) + 0.05 * math.sin(x - 0.3) ** 3


def test_parabolic_minimum_finds_an_exact_minimum_in_a_few_evaluations():
    """From three points 0.05 apart the minimum at 0.3 is found to 1e-7 in x (the value's
    round-off, 1e-16, resolves x to ~2e-8 only) and 1e-15 in value, in at most 8
    evaluations of f (Brent's bounded search takes about 20)."""
    calls = []

    def f(x, predicted):
        calls.append(x)
        return _exact_minimum_function(x)

    x = [0.22, 0.27, 0.32]
    x_min, value = parabolic_minimum(
        f,
        x,
        [_exact_minimum_function(v) for v in x],
        (0.0, 1.0),
        1e-9,
        span_tol=1e-6,
        noise_span=1e-6,
    )
    assert abs(x_min - 0.3) < 1e-7
    assert abs(value + 0.9) < 1e-15
    assert len(calls) <= 8


def test_parabolic_minimum_rejects_a_concave_function_and_a_vertex_out_of_bounds():
    with pytest.raises(ArithmeticError, match="not convex"):
        parabolic_minimum(
            lambda x, p: -x * x, [-0.1, 0.0, 0.2], [-0.01, 0.0, -0.04], (-1.0, 1.0), 1e-9
        )
    with pytest.raises(ArithmeticError, match="left"):
        parabolic_minimum(
            lambda x, p: (x - 5.0) ** 2, [0.0, 0.1, 0.2], [25.0, 24.01, 23.04], (-1.0, 1.0), 1e-9
        )


def test_refined_orbit_maximum_equals_the_exact_maximum_of_a_trigonometric_polynomial():
    """A random trigonometric polynomial of degree 12 sampled at 64 phases: the refined
    maximum equals the maximum found by Newton on its derivative from a 1e5-point grid to
    1e-13 (relative)."""
    rng = np.random.default_rng(3)
    spectrum = np.concatenate(
        [[0.2], (rng.normal(size=12) + 1j * rng.normal(size=12)) / np.arange(1, 13) ** 2]
    )
    k = np.arange(spectrum.size)

    def value(theta):
        return trigonometric_value(spectrum, theta)

    theta = 2 * np.pi * np.arange(64) / 64
    samples = np.array([value(t) for t in theta])
    dense = np.linspace(0, 2 * np.pi, 100001)
    t = dense[np.argmax([value(v) for v in dense])]
    for _ in range(20):  # Newton on the derivative, from the grid
        d1 = -2 * (k * spectrum * np.exp(1j * k * t)).imag.sum()
        d2 = -2 * (k**2 * spectrum * np.exp(1j * k * t)).real.sum()
        t -= d1 / d2
    exact = value(t)
    assert abs(refined_max(samples, value) - exact) < 1e-13 * abs(exact)


def test_refined_maximum_of_a_flat_orbit_is_its_value_and_the_series_evaluates_vectorised():
    """A constant series (the trivial branch): the refined maximum is that constant, with
    no interior maximum to find; the series at an array of phases equals its values
    phase by phase (FourierBasis.evaluate, trigonometric_value)."""
    from solvers.hb.basis import FourierBasis

    assert refined_max(np.zeros(64), lambda theta: np.zeros_like(theta)) == 0.0
    basis = FourierBasis(5, 32)
    X = np.random.default_rng(2).standard_normal((basis.m, 3))
    theta = np.array([0.1, 1.7, 4.0])
    by_phase = np.column_stack([basis.evaluate(X, t) for t in theta])
    assert np.allclose(basis.evaluate(X, theta), by_phase, rtol=0, atol=1e-14)
    spectrum = np.fft.rfft(basis.to_time(X)[0])[:6] / basis.N
    values = [trigonometric_value(spectrum, t) for t in theta]
    assert np.allclose(trigonometric_value(spectrum, theta), values, rtol=0, atol=1e-14)
