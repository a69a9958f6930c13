"""Static benchmarks of the finite-element beam: roll-up under an end
moment, the end-loaded elastica in closed form, Greenhill's self-weight buckling."""

import math

import numpy as np
import pytest

from fem import FEBeam
from fem.statics import (
    StaticOptions,
    critical_gravity,
    end_moment,
    solve_static,
    static_equilibrium,
    tip_force,
)
from physics.case import Case
from verification.elastica import end_loaded_cantilever

ELEMENTS = ["reissner", "corotational"]
NO_GRAVITY = Case.paper(gravity=False, tip_mass_ratio=0.0)
GREENHILL = 7.837347  # (9/4) j^2, j the first zero of J_{-1/3}


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("turns", [1, 2])
def test_fem_end_moment_closes_circle(element, turns):
    """M = 2 pi k EI/L rolls the cantilever into k circles. Both elements represent
    the constant-curvature state as a regular polygon of equal chords turned by the same
    angle, which closes exactly: the tip returns to the clamp within 1e-8 L (round-off
    ~ 1e-13) at 16 elements, and psi_tip = theta_tip = 2 pi k, unwrapped."""
    beam = FEBeam(NO_GRAVITY, 16, element)
    result = end_moment(beam, 2 * math.pi * turns, n_steps=16 * turns)
    assert result.success, result.message
    u_tip, w_tip, psi_tip = beam.tip(result.q)
    assert math.hypot(1.0 - u_tip, w_tip) < 1e-8
    assert psi_tip == pytest.approx(2 * math.pi * turns, abs=1e-8)
    assert beam.theta_tip(result.q) == pytest.approx(2 * math.pi * turns, abs=1e-8)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_semicircle_tip_error_converges_at_order_2(element):
    """M = pi EI/L: exact tip at (x, z) = (0, 2/pi). Both elements are second order
    (midpoint-rule chords); the observed order from np.polyfit on 8..64 elements is
    2 +- 0.05 and the error at 64 elements is below 1e-4."""
    n_els = np.array([8, 16, 32, 64])
    errors = []
    for n in n_els:
        beam = FEBeam(NO_GRAVITY, int(n), element)
        result = end_moment(beam, math.pi, n_steps=8)
        assert result.success, result.message
        u_tip, w_tip, _ = beam.tip(result.q)
        errors.append(math.hypot(1.0 - u_tip, w_tip - 2.0 / math.pi))
    order = -np.polyfit(np.log(n_els), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.05)
    assert errors[-1] < 1e-4


@pytest.mark.accuracy
@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("P", [1.0, 2.0, 5.0, 10.0])
def test_fem_elastica_tip_matches_elliptic_integrals(element, P, accuracy):
    """Dead transverse tip force P L^2/EI: tip position and slope within 1e-4 of the
    closed form (verification/elastica.py) at 64 elements (second-order elements:
    error ~ (h^2 / 24) int theta'^2 ~ 3e-5 at P = 10; measured <= 7.8e-5 for
    Simo-Reissner, <= 3.7e-5 corotational; extensibility adds only P/EA ~ 1e-6)."""
    beam = FEBeam(NO_GRAVITY, 64, element)
    result = tip_force(beam, P, n_steps=10)
    assert result.success, result.message
    exact = end_loaded_cantilever(P)
    u_tip, w_tip, psi_tip = beam.tip(result.q)
    for name, value, ref in (
        ("x_tip", 1.0 - u_tip, exact.x_tip),
        ("z_tip", w_tip, exact.z_tip),
        ("psi_tip", psi_tip, exact.theta_tip),
    ):
        accuracy.check(
            f"elastica P={P:g} {name}, FE {element} 64 el. vs elliptic integrals",
            value,
            ref,
            1e-4,
            relative=False,
        )


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_greenhill_self_weight_buckling(element):
    """Heavy column without tip mass: Gamma_cr = 7.8373 within 1e-3 relative at 32
    elements (second order: measured 4.0e-4 Simo-Reissner, 1.0e-4 corotational), and
    the linearised estimate K_0 + Gamma K_G agrees with the load-path value to 1e-5
    (the pre-buckling shortening is O(Gamma / EA) ~ 1e-6)."""
    beam = FEBeam(NO_GRAVITY.replace(gravity=True), 32, element)
    result = critical_gravity(beam)
    assert result.success, result.message
    assert result.Gamma_cr == pytest.approx(GREENHILL, rel=1e-3)
    assert result.Gamma_linear == pytest.approx(result.Gamma_cr, rel=1e-5)


def test_fem_buckling_with_tip_mass_agrees_between_elements():
    """Default tip mass gamma = 0.570: both elements, Richardson-extrapolated from 32 and
    64 elements (order 2), agree to 2e-5 relative, and the value obeys Dunkerley's
    lower bound 1/Gamma_cr <= 1/7.837 + gamma/(pi^2/4) (the two loadings' exact
    critical values combined)."""
    values = {}
    for element in ELEMENTS:
        g32, g64 = (critical_gravity(FEBeam(Case.paper(), n, element)).Gamma_cr for n in (32, 64))
        values[element] = (4 * g64 - g32) / 3
    assert values["reissner"] == pytest.approx(values["corotational"], rel=2e-5)
    dunkerley = 1.0 / (1.0 / GREENHILL + 0.570 / (math.pi**2 / 4))
    assert values["reissner"] > dunkerley


def test_fem_static_gravity_shortening_is_exact():
    """Straight column under its weight and the tip weight: u(1) = -Gamma (1/2 + gamma)/EA
    (linear elements are nodally exact for the bar; the geometric nonlinearity enters at
    O((Gamma/EA)^2)); relative error < 1e-9, transverse DOFs and rotations zero."""
    case = Case.paper()
    for element in ELEMENTS:
        beam = FEBeam(case, 8, element)
        q = static_equilibrium(beam)
        u_tip, w_tip, psi_tip = beam.tip(q)
        exact = case.Gamma * (0.5 + case.tip_mass_ratio) / case.axial_stiffness
        assert u_tip == pytest.approx(exact, rel=1e-9)
        assert np.max(np.abs(q[1::3])) == 0.0 and np.max(np.abs(q[2::3])) == 0.0


def test_fem_static_solver_reports_failure_and_keeps_last_point():
    """A Newton budget of one iteration cannot converge the roll-up: the result is flagged
    (success False, status 1), the message says where, and q is the last converged
    point, in equilibrium with its own load factor (residual < 1e-6)."""
    beam = FEBeam(NO_GRAVITY, 8, "corotational")
    e = np.zeros(beam.n_dof)
    e[beam.dof(8, "theta")] = 2 * math.pi
    options = StaticOptions(n_steps=2, max_newton=1, max_halvings=2)
    result = solve_static(beam, lambda lam: lam * e, options=options)
    assert not result.success and result.status == 1
    assert "lam=" in result.message
    assert np.linalg.norm(beam.internal_force(result.q) - result.lam * e) < 1e-6


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"n_steps": 0}, "n_steps"),
        ({"xtol": -1.0}, "xtol"),
        ({"max_newton": 1.5}, "max_newton"),
        ({"max_halvings": -1}, "max_halvings"),
    ],
)
def test_fem_static_options_reject_bad_values(kw, name):
    with pytest.raises(ValueError, match=name):
        StaticOptions(**kw)
