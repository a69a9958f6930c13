"""The observables contract (solvers.observables): the periodic-orbit problems record the
maxima of whatever observables a system names, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics.errors import BadInput
from solvers.continuation import continuation
from solvers.extrema import locate_extrema
from solvers.hb import HarmonicBalanceProblem
from solvers.observables import Observable, maximum_keys, observe
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.shooting import ShootingProblem
from tests.reference.oscillators import DuffingMathieu, DuffingParams

#: A forced linear oscillator: its orbit is A cos(W tau - phi).
LINEAR = DuffingParams(omega0=1.0, zeta=0.05, F=0.1, Omega=0.93)
AMPLITUDE = LINEAR.F / math.hypot(
    LINEAR.omega0**2 - LINEAR.Omega**2, 2 * LINEAR.zeta * LINEAR.omega0 * LINEAR.Omega
)


class Displacement(DuffingMathieu):
    """The oscillator with observables of its own names: q (a magnitude) and the signed
    offset q - 2 A, whose maximum over the orbit is -A (3 A were it a magnitude); and,
    as an orbit observable, q again from the whole orbit's samples."""

    observables = (Observable("q", magnitude=True), Observable("offset"))
    orbit_observables = (Observable("q_orbit", magnitude=True),)

    def with_params(self, **changes):
        return Displacement(self.params, **changes)

    def observe(self, q):
        q = np.asarray(q)
        return np.array([q[0], q[0] - 2.0 * AMPLITUDE])

    def observe_orbit(self, q, v, a, tau, omega):
        return np.asarray(q)[:1]


def _linear_solution(problem):
    """The periodic orbit of the linear problem by Newton (exact in one step, three for
    round-off)."""
    x = np.zeros(problem.n_unknowns)
    for _ in range(3):
        J, _ = problem.jacobian(x, LINEAR.Omega)
        x = x - np.linalg.solve(np.asarray(J), problem.residual(x, LINEAR.Omega))
    return x


def test_harmonic_balance_records_the_systems_observables():
    """H = 1 harmonic balance of the linear oscillator is exact, so the maxima it records
    under the system's own keys are A, -A (the signed offset) and A again from the orbit
    observable, each to 1e-12 (the refinement on the phase is exact to round-off for a
    pure cosine); no beam key appears."""
    problem = HarmonicBalanceProblem(Displacement(LINEAR), 1, p=1)
    record = problem.record(_linear_solution(problem), LINEAR.Omega)
    assert problem.observable_keys == ("q_max", "offset_max", "q_orbit_max")
    assert abs(record["q_max"] - AMPLITUDE) < 1e-12
    assert abs(record["offset_max"] + AMPLITUDE) < 1e-12
    assert abs(record["q_orbit_max"] - AMPLITUDE) < 1e-12
    assert {"w_tip_max", "psi_tip_max", "u_tip_max"}.isdisjoint(record)


def test_shooting_records_the_systems_pointwise_observables():
    """Shooting (3 Gauss-Legendre stages, 64 steps) records the maxima of the pointwise
    observables, A and -A to the flow's accuracy (1e-9 here, the order-6 error of
    tests/test_extrema.py at 64 steps), from the sampled orbit and from the refined
    ``observable_maxima``; orbit observables are harmonic balance's, not recorded."""
    problem = ShootingProblem(
        Displacement(LINEAR), p=1, options=ShootingOptions(stages=3, steps_per_period=64)
    )
    x = _linear_solution(problem)
    refined = problem.observable_maxima(x, LINEAR.Omega)
    record = problem.record(x, LINEAR.Omega)
    assert problem.observable_keys == ("q_max", "offset_max") == tuple(refined)
    assert abs(refined["q_max"] - AMPLITUDE) < 1e-9
    assert abs(refined["offset_max"] + AMPLITUDE) < 1e-9
    assert abs(record["q_max"] - AMPLITUDE) < 1e-6 and "q_orbit_max" not in record


def test_extrema_locate_every_observable_by_default():
    """With no names, locate_extrema locates the maximum of every key of the problem's
    observable_keys (here on a branch of the linear oscillator through its resonance,
    where the located peak of max |q| is F / (2 zeta w0^2 sqrt(1 - zeta^2)), the
    closed-form resonance peak, to 1e-10)."""
    problem = HarmonicBalanceProblem(Displacement(LINEAR), 1, p=1)
    options = ContinuationOptions(ds=0.05, ds_max=0.2, lam_min=0.7, lam_max=1.3)
    branch = continuation(problem, np.zeros(problem.n_unknowns), 0.7, options)
    peaks = locate_extrema(problem, branch, options)
    assert tuple(peaks) == problem.observable_keys
    z = LINEAR.zeta
    exact = LINEAR.F / (2 * z * LINEAR.omega0**2 * math.sqrt(1 - z * z))
    assert peaks["q_max"].located and abs(peaks["q_max"].value - exact) < 1e-10
    with pytest.raises(BadInput, match="observable_keys"):
        locate_extrema(problem, branch, options, names=("w_tip_max",))


def test_bad_observables_are_refused_with_what_was_expected():
    """An observable needs an identifier name and a boolean magnitude; a system whose
    observe returns the wrong shape is named with the expected one."""
    with pytest.raises(BadInput, match="identifier"):
        Observable("max |q|")
    with pytest.raises(BadInput, match="magnitude"):
        Observable("q", magnitude=1)

    class Wrong(Displacement):
        def observe(self, q):
            return np.zeros(3)

    with pytest.raises(BadInput, match=r"shape \(2,\)"):
        observe(Wrong(LINEAR), np.zeros(1))
    assert maximum_keys(Displacement(LINEAR)) == ("q_max", "offset_max", "q_orbit_max")
