"""Newmark / generalized-alpha: order, energy behaviour, failure handling; DOP853 energy
conservation of the modal model at large amplitude."""

import math

import numpy as np
import pytest

from modal_model.model import ModalBeam
from physics.case import Case
from solvers.time import TimeOptions, integrate
from tests.reference.oscillators import DuffingMathieu


@pytest.mark.parametrize("method", ["newmark", "generalized-alpha"])
def test_newmark_family_converges_at_order_2(method):
    """Undamped linear oscillator, q(10) against cos(10): observed order 2 +- 0.1."""
    system = DuffingMathieu(zeta=0.0)
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    errs = [
        abs(
            integrate(system, [1.0], [0.0], 0.0, 10.0, dt=dt, method=method, rho_inf=0.8).q[0, -1]
            - math.cos(10.0)
        )
        for dt in dts
    ]
    assert np.polyfit(np.log(dts), np.log(errs), 1)[0] == pytest.approx(2.0, abs=0.1)


def test_newmark_conserves_energy_of_nonlinear_oscillator_and_alpha_dissipates():
    """Average acceleration is not exactly conservative for a strongly nonlinear Duffing
    oscillator (amplitude 1.5, alpha = 1), but its energy error is bounded and O(dt^2): below
    1e-3 relative over 100 periods at 200 steps per period, with no drift. Generalized-alpha
    with rho_inf = 0.5 dissipates at coarse steps."""
    system = DuffingMathieu(zeta=0.0, alpha=1.0)
    E0 = system.energy([1.5], [0.0])
    hist = integrate(system, [1.5], [0.0], 0.0, 100 * 2 * math.pi, dt=2 * math.pi / 200)
    E = np.array([system.energy(hist.q[:, k], hist.v[:, k]) for k in range(hist.tau.size)])
    assert np.max(np.abs(E / E0 - 1)) < 1e-3
    damped = integrate(
        system, [1.5], [0.0], 0.0, 20.0, dt=0.5, method="generalized-alpha", rho_inf=0.5
    )
    Ed = np.array([system.energy(damped.q[:, k], damped.v[:, k]) for k in range(damped.tau.size)])
    assert Ed[-1] < 0.99 * E0


@pytest.mark.parametrize("method, rho_inf", [("newmark", 1.0), ("generalized-alpha", 0.8)])
def test_sensitivity_is_the_derivative_of_the_discrete_flow(method, rho_inf):
    """The carried step derivatives equal central differences of the whole run in every
    initial (q, v, a), for the modal beam (N = 2, gravity, base excitation, one forcing
    period at 40 steps, large rotation): to 1e-9 of the largest entry (observed 3e-11,
    the differences' own error at step 1e-6). Newton stops once its estimated error is
    below newton_tol, so the flow is smooth only to that: 1e-15 keeps its noise in the
    differences (newton_tol / step) a thousand times below the tolerance."""
    model = ModalBeam(Case.paper(level=0.20), 2)
    n, T = model.n_dof, model.forcing_period
    q0, v0 = np.array([0.6, -0.05]), np.array([0.1, 0.2])
    options = TimeOptions(method=method, rho_inf=rho_inf, dt=T / 40, newton_tol=1e-15)
    a0 = np.array([0.3, -0.2])

    def final(y):
        hist = integrate(model, y[:n], y[n : 2 * n], 0.0, T, options, a0=y[2 * n :])
        return np.concatenate([hist.q[:, -1], hist.v[:, -1], hist.a_final])

    y0 = np.concatenate([q0, v0, a0])
    Z = integrate(model, q0, v0, 0.0, T, options, a0=a0, sensitivity=True).sensitivity
    step = 1e-6
    fd = np.column_stack(
        [(final(y0 + step * e) - final(y0 - step * e)) / (2 * step) for e in np.eye(3 * n)]
    )
    assert Z.shape == (3 * n, 3 * n)
    assert np.max(np.abs(Z - fd)) < 1e-9 * np.max(np.abs(fd))
    with pytest.raises(ValueError, match="sensitivity"):
        integrate(model, q0, v0, 0.0, T, dt=T / 40, method="dop853", sensitivity=True)


def test_time_options_reject_bad_values():
    for kw, name in (
        ({"dt": 0.0}, "dt"),
        ({"dt": -1.0}, "dt"),
        ({"method": "euler"}, "method"),
        ({"rho_inf": 1.5}, "rho_inf"),
    ):
        with pytest.raises(ValueError, match=name):
            TimeOptions(**kw)


class _Exploding(DuffingMathieu):
    """Residual becomes NaN beyond tau = 1: every step there fails."""

    def residual(self, q, v, a, tau):
        return super().residual(q, v, a, tau) * (np.nan if tau > 1.0 else 1.0)


def test_failed_newton_stops_and_keeps_history():
    hist = integrate(_Exploding(), [1.0], [0.0], 0.0, 3.0, dt=0.1, max_halvings=2)
    assert not hist.success and hist.status == 1
    assert "tau=" in hist.message
    assert hist.tau[-1] == pytest.approx(1.0, abs=0.11)
    assert np.all(np.isfinite(hist.q))


@pytest.mark.accuracy
@pytest.mark.parametrize("n_modes", [2, pytest.param(4, marks=pytest.mark.slow)])
def test_modal_free_oscillation_conserves_energy_at_large_rotation(n_modes, accuracy):
    """Undamped, unforced model (gravity kept: it is conservative), tip rotation > 2 rad:
    DOP853 at rtol 1e-12 conserves energy to 1e-8 relative over 50 linear periods."""
    case = Case.paper(a_x=0.0, c_d=0.0, eta_d=0.0)
    model = ModalBeam(case, n_modes)
    q0, v0 = model.initial_state(1.4)
    assert abs(model.tip(q0)[2]) > 2.0
    T1 = 2 * math.pi / model.natural_frequencies()[0]
    hist = integrate(
        model, q0, v0, 0.0, 50 * T1, method="dop853", dt=T1 / 4, rtol=1e-12, atol=1e-13
    )
    E0 = model.energy(q0, v0)
    E = np.array([model.energy(hist.q[:, k], hist.v[:, k]) for k in range(hist.tau.size)])
    assert hist.success
    accuracy.check(
        f"energy over 50 periods, modal N={n_modes} DOP853 (conserved)",
        E[np.argmax(np.abs(E - E0))],
        E0,
        1e-8,
    )
