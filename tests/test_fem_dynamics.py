"""Time integration of the finite-element beam with solvers.time.integrate: observed
order 2 in dt, energy conservation of the average-acceleration rule (undamped,
unforced, large amplitude) and numerical decay of generalized-alpha with rho_inf < 1."""

import numpy as np
import pytest

from fem import FEBeam
from fem.states import initial_state
from fem.statics import static_equilibrium
from physics.case import Case
from solvers.time import integrate


@pytest.mark.parametrize(
    "element, method", [("corotational", "newmark"), ("reissner", "generalized-alpha")]
)
def test_fem_time_integration_converges_at_order_2(element, method):
    """Damped, excited beam (0.20 g, 8 elements) from a 0.3 L mode-shaped deflection:
    tip (w, psi) at tau = 1 against dt = 1e-3; dt = 0.02, 0.01, 0.005 give the observed
    order 2 +- 0.2 (np.polyfit; both schemes are second order; rho_inf = 0.9)."""
    beam = FEBeam(Case.paper(level=0.2), 8, element)
    q0, v0 = initial_state(beam, 0.3)
    run = lambda dt: integrate(beam, q0, v0, 0.0, 1.0, dt=dt, method=method, rho_inf=0.9)
    reference = np.array(beam.tip(run(1e-3).q[:, -1]))[1:]
    dts = np.array([0.02, 0.01, 0.005])
    errors = [np.max(np.abs(np.array(beam.tip(run(dt).q[:, -1]))[1:] - reference)) for dt in dts]
    assert np.polyfit(np.log(dts), np.log(errors), 1)[0] == pytest.approx(2.0, abs=0.2)


def _energy_history(beam, hist):
    E_static = beam.energy(static_equilibrium(beam), np.zeros(beam.n_dof))
    return np.array(
        [beam.energy(hist.q[:, k], hist.v[:, k]) - E_static for k in range(hist.tau.size)]
    )


@pytest.mark.slow
@pytest.mark.parametrize("element", ["reissner", "corotational"])
def test_fem_newmark_conserves_energy_and_alpha_dissipates(element):
    """Undamped (c_d = eta_d = 0), unforced (a_x = 0), gravity-loaded beam released from a
    0.6 L deflection, 8 elements, 2 periods of the first mode (T1 = 3.45) at 300 steps
    per period. The average-acceleration rule keeps the energy (above the static one)
    within 2e-3 (measured 5e-4 to 7e-4); generalized-alpha with rho_inf = 0.5 at 50
    steps per period loses more than 1 % (its dissipation of the resolved bending motion
    is of third order in dt: small, but visible at coarse steps).

    Slenderness L/h = 30 here: with eta_d = 0 and the real L/h = 945 the trapezoidal
    rule is unstable on this stiff nonlinear system (energy grows without bound, the
    known failure of the rule in nonlinear elastodynamics, Simo & Tarnow 1992); the
    Kelvin-Voigt damping of the default case removes the instability."""
    beam = FEBeam(Case.paper(c_d=0.0, eta_d=0.0, slenderness=30.0), 8, element)
    q0, v0 = initial_state(beam, 0.6)
    T1 = 3.45
    newmark = integrate(beam, q0, v0, 0.0, 2 * T1, dt=T1 / 300)
    E = _energy_history(beam, newmark)
    assert newmark.success and np.max(np.abs(E / E[0] - 1)) < 2e-3
    alpha = integrate(
        beam, q0, v0, 0.0, 2 * T1, dt=T1 / 50, method="generalized-alpha", rho_inf=0.5
    )
    E_alpha = _energy_history(beam, alpha)
    assert alpha.success and E_alpha[-1] < 0.99 * E_alpha[0]
