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
from numpy.polynomial.polynomial import polyval

from solvers.hb.basis import FourierBasis, trigonometric_value
from solvers.observables import observables_of, observe, orbit_observables_of

#: Phase tolerance of the located maxima (the value's error is quadratic in it).
PEAK_PHASE_TOL = 1e-9
#: Chebyshev points (odd: the middle one is the bracket's centre) of the interpolant
#: whose maximum refines a peak, and the most refinements.
PEAK_NODES = 9
PEAK_PASSES = 6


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


def fill_maxima(problem, branch, ahead: dict | None = None, wait: bool = True) -> int:
    """The maxima of the observables in the records of a branch continued without them
    (``problem.maxima`` False, which leaves their keys None), at every point and special
    point still without them: from ``ahead`` (id of a record -> (the record, a Future of
    ``problem.observable_maxima`` at its point) started while the branch was continued,
    analysis.frc_hb) or evaluated here with ``problem``: a Future still queued is
    cancelled and its point evaluated here (this thread takes its share of the queue).
    ``wait`` False leaves the points whose Future is running without them (for a later
    call). Returns the number evaluated here."""
    keys, ahead, evaluated = problem.observable_keys, ahead or {}, 0
    for point in [*branch.points, *branch.special_points]:
        record = point.record
        if not any(record.get(key) is None for key in keys):
            continue
        started, future = ahead.get(id(record), (None, None))
        if started is record and not future.cancel():
            if wait or future.done():
                record.update(future.result())
        else:
            record.update(problem.observable_maxima(point.x, point.lam))
            evaluated += 1
    return evaluated


def refined_max(samples: np.ndarray, value) -> float:
    """The maximum of a smooth periodic function of the phase from its equispaced
    ``samples``, refined on ``value`` (a function of an array of phases).

    Around the largest sample, the function at PEAK_NODES Chebyshev points spanning its
    two neighbours is interpolated, and the interpolant's maximum (Newton on its
    derivative) becomes the centre of a bracket eight times narrower, until the centre
    moves less than PEAK_PHASE_TOL. Over a couple of grid spacings the degree-8
    interpolant resolves the series to round-off, so a pass or two suffice, each one
    vectorised call of ``value``. The result is the largest value evaluated (a flat top,
    as on the trivial branch, is its samples' maximum).
    """
    d_theta = 2.0 * np.pi / samples.size
    j = int(np.argmax(samples))
    best = float(samples[j])
    centre, half = j * d_theta, d_theta
    for _ in range(PEAK_PASSES):
        values = np.asarray(value(centre + half * _UNIT), dtype=float)
        best = max(best, float(values.max()))
        u = _interpolant_maximum(values)
        if u is None or abs(u) * half < PEAK_PHASE_TOL:
            break
        centre, half = centre + half * u, half / 8.0
    return best


#: The Chebyshev points on [-1, 1] and the map of the values there to the power-series
#: coefficients of their interpolant (the Vandermonde matrix of nine Chebyshev points is
#: well conditioned, about 1e3).
_UNIT = np.cos(np.pi * np.arange(PEAK_NODES) / (PEAK_NODES - 1))
_TO_POWERS = np.linalg.inv(np.vander(_UNIT, increasing=True))
_ORDERS = np.arange(1, PEAK_NODES)


def _interpolant_maximum(values: np.ndarray) -> float | None:
    """The abscissa u in [-1, 1] of the maximum of the interpolant of ``values`` at
    ``_UNIT`` (Newton on its derivative from the largest value), None when Newton finds
    no maximum there."""
    d1 = (_TO_POWERS @ values)[1:] * _ORDERS
    d2 = d1[1:] * _ORDERS[:-1]
    u = float(_UNIT[np.argmax(values)])
    for _ in range(PEAK_NODES):
        slope, curvature = polyval(u, d1), polyval(u, d2)
        if not curvature < 0.0:
            return None
        u -= slope / curvature
        if abs(slope / curvature) < 1e-13:
            return u if abs(u) <= 1.0 else None
    return None


__all__ = ["PEAK_PHASE_TOL", "fill_maxima", "orbit_maxima", "refined_max", "series_maxima"]
