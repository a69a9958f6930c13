"""The maxima of a system's observables (solvers.observables) over a harmonic-balance
orbit, each located on a fine grid of phases and refined on the series itself.

A pointwise observable is evaluated on the series (HB1) at any phase; an orbit
observable, computed by the model from the samples of one period, is first projected on
the retained harmonics, where harmonic balance enforces the equations: above them the
truncated orbit's residual is not zero (kept, it made the modal model's orbit observable
at H = 40, N = 20 4e-6 off, projected 4e-8).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from solvers.hb.basis import FourierBasis, trigonometric_value
from solvers.observables import observables_of, observe, orbit_observables_of
from solvers.peaks import parabolic_minimum

#: Phase tolerance of the located maxima (the value's error is quadratic in it), and the
#: span of the three phases below which they are converged.
PEAK_PHASE_TOL = 1e-9
PEAK_PHASE_SPAN = 1e-6


def series_maxima(system, basis: FourierBasis, X: np.ndarray, n_fine: int) -> dict:
    """{key: maximum} of the system's observables over the orbit of coefficients X
    (m, n_dof): the largest of n_fine samples, refined by :func:`refined_max` on the
    series between the neighbouring phases."""
    samples = observe(system, basis.to_time(X, n_fine))
    out = {}
    for i, ob in enumerate(observables_of(system)):

        def value(theta, i=i, ob=ob):
            return ob.measure(observe(system, basis.evaluate(X, theta))[i])

        out[ob.key] = refined_max(ob.measure(samples[i]), value)
    return out


def orbit_maxima(system, states, omega: float, n_harmonics: int, n_fine: int) -> dict:
    """{key: maximum} of the system's orbit observables (protocol item 12) over the orbit
    sampled at ``states`` = (tau, Q, V, A) (N equispaced phases of one period of
    fundamental frequency omega): each history projected on the first n_harmonics
    harmonics and its maximum refined on that trigonometric series ({} without orbit
    observables)."""
    orbit = orbit_observables_of(system)
    if not orbit:
        return {}
    tau, Q, V, A = states
    out = {}
    for ob, history in zip(orbit, system.observe_orbit(Q, V, A, tau, omega)):
        spectrum = np.fft.rfft(history)[: n_harmonics + 1] / history.size
        fine = np.fft.irfft(spectrum * n_fine, n=n_fine)
        out[ob.key] = refined_max(
            ob.measure(fine),
            lambda theta, ob=ob, c=spectrum: ob.measure(trigonometric_value(c, theta)),
        )
    return out


def refined_max(samples: np.ndarray, value) -> float:
    """The maximum of a smooth periodic function of the phase: the largest of its
    equispaced ``samples``, refined from it and its two neighbours by successive
    parabolic interpolation on ``value(theta)`` to 1e-9 in theta (the value is quadratic
    in that error); Brent's bounded search over the neighbouring phases where the
    parabola fails (a flat or kinked top)."""
    d_theta = 2.0 * np.pi / samples.size
    j = int(np.argmax(samples))
    x = [(j - 1) * d_theta, j * d_theta, (j + 1) * d_theta]
    y = [-samples[j - 1], -samples[j], -samples[(j + 1) % samples.size]]
    try:
        return -parabolic_minimum(
            lambda theta, _: -value(theta),
            x,
            y,
            (x[0], x[2]),
            PEAK_PHASE_TOL,
            span_tol=PEAK_PHASE_SPAN,
            noise_span=PEAK_PHASE_SPAN,
        )[1]
    except ArithmeticError:
        res = scipy.optimize.minimize_scalar(
            lambda theta: -value(theta),
            bounds=(x[0], x[2]),
            method="bounded",
            options={"xatol": 1e-12},
        )
        return float(max(samples[j], -res.fun))


__all__ = ["PEAK_PHASE_SPAN", "PEAK_PHASE_TOL", "orbit_maxima", "refined_max", "series_maxima"]
