"""The order-p Simo-Reissner element (fem.elements.reissner) and the mixed form: exact
tangents for p = 1..6, p = 1 equal to the classical one-point element, objectivity,
exponential convergence in p and no locking over four decades of slenderness."""

import math

import numpy as np
import pytest
import scipy.linalg

from fem import FEBeam, natural_frequencies, natural_modes
from fem.mesh import THETA, U, W
from fem.statics import critical_gravity, static_equilibrium, tip_force
from physics.case import Case
from tests.reference.linear_reissner import element_force_and_tangent
from verification.elastica import end_loaded_cantilever

NO_GRAVITY = Case.paper(gravity=False, tip_mass_ratio=0.0)


def _state(beam, seed):
    rng = np.random.default_rng(seed)
    y = 0.2 * rng.normal(size=beam.n_dof)
    y[THETA : beam.n_q : 3] += np.linspace(0.3, 4.2, beam.n_q // 3)
    return y, rng.normal(size=beam.n_dof)


def _central_difference(fun, x, h=1e-6):
    return np.array([(fun(x + h * e) - fun(x - h * e)) / (2 * h) for e in np.eye(x.size)]).T


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6])
@pytest.mark.parametrize("mixed", [False, True])
def test_order_p_tangents_match_finite_differences(order, mixed):
    """dr/dy and dr/dv (Kelvin-Voigt H[v] terms and, in the mixed form, the resultant
    rows and columns) against central differences (h = 1e-6) at slenderness 3 and
    rotations up to 4 rad; relative tolerance 1e-7 (truncation ~ h^2 |r'''| ~ 1e-10)."""
    beam = FEBeam(Case.paper(slenderness=3.0, eta_d=0.1), 2, order=order, mixed=mixed)
    y, v = _state(beam, order)
    a = np.zeros(beam.n_dof)
    Ky, Kv, _ = (m.toarray() for m in beam.jacobians(y, v, a, 0.4))
    r = lambda y_, v_: beam.residual(y_, v_, a, 0.4)
    assert np.max(np.abs(Ky - _central_difference(lambda x: r(x, v), y))) < 1e-7 * np.max(
        np.abs(Ky)
    )
    assert np.max(np.abs(Kv - _central_difference(lambda x: r(y, x), v))) < 1e-7 * np.max(
        np.abs(Kv)
    )


def test_order_1_reproduces_the_one_point_linear_element():
    """p = 1 equals the hand-written classical element (tests/reference) at the real
    slenderness and rotations of several turns: forces and tangents to 1e-13 relative."""
    beam = FEBeam(NO_GRAVITY, 5, order=1)
    q, _ = _state(beam, 7)
    s = beam.section
    f_ref, K_ref = np.zeros(beam.n_dof), np.zeros((beam.n_dof, beam.n_dof))
    for e, dofs in enumerate(beam.mesh.edofs):
        d = np.where(dofs >= 0, q[np.maximum(dofs, 0)], 0.0)
        f_e, K_e = element_force_and_tangent(beam.mesh.Le[e], d, s.EA, s.GA_s, s.EI)
        live = dofs >= 0
        f_ref[dofs[live]] += f_e[live]
        K_ref[np.ix_(dofs[live], dofs[live])] += K_e[np.ix_(live, live)]
    assert np.max(np.abs(beam.internal_force(q) - f_ref)) < 1e-13 * np.max(np.abs(f_ref))
    K = beam.tangent_stiffness(q).toarray()
    assert np.max(np.abs(K - K_ref)) < 1e-13 * np.max(np.abs(K_ref))


@pytest.mark.parametrize("order", [2, 4, 7])
@pytest.mark.parametrize("alpha", [2.9, 2 * math.pi + 0.4, -13.0])
def test_order_p_rigid_rotation_gives_zero_strain_and_force(order, alpha):
    """All nodes moved by one rigid rotation alpha about the clamp (the clamp node too is
    at zero displacement): every strain of the other elements vanishes to 1e-12 (theta ~ 13, shape
    derivatives ~ p^2), forces to 1e-6 (~1e-16 EA)."""
    beam = FEBeam(NO_GRAVITY, 3, order=order)
    S = beam.mesh.S[1:]
    q = np.zeros(beam.n_dof)
    q[U::3], q[W::3], q[THETA::3] = S * math.cos(alpha) - S, S * math.sin(alpha), alpha
    f = beam.internal_force(q)
    # the clamp section stays at theta = 0: only the first element is strained
    assert np.max(np.abs(beam.strains(q)[1:])) < 1e-12
    assert np.max(np.abs(f[3 * order :])) < 1e-6


def _elastica_tip(beam, P=10.0):
    result = tip_force(beam, P, n_steps=10)
    assert result.success, result.message
    return np.array(beam.tip(result.q))


def _exact_tip(P=10.0):
    exact = end_loaded_cantilever(P)
    return np.array([1.0 - exact.x_tip, exact.z_tip, exact.theta_tip])


@pytest.mark.accuracy
def test_order_p_elastica_converges_exponentially():
    """Elastica tip (P L^2/EI = 10) on 2 elements against the same mesh at p = 10: the
    error falls at least 15x per order from p = 3 (measured 2.5e-4, 4.7e-6, 2.2e-7,
    1.1e-8, 7.4e-10 at p = 3..7), and 42 unknowns (p = 7) are within 1e-8."""
    reference = _elastica_tip(FEBeam(NO_GRAVITY, 2, order=10))
    errors = [
        np.max(np.abs(_elastica_tip(FEBeam(NO_GRAVITY, 2, order=p)) - reference))
        for p in range(3, 8)
    ]
    assert all(a > 15 * b for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1e-8


@pytest.mark.accuracy
def test_order_p_elastica_has_no_locking_over_four_decades_of_slenderness():
    """2 elements of order 8: the difference to the inextensible, unshearable closed form
    is the physics of extension and shear, O((h/L)^2): z_tip differs by 1.19e-2, 1.19e-4,
    1.19e-6, 1.19e-8 at L/h = 10, 100, 1000, 1e4, a factor 100 +- 1 % per decade (locking
    would make the error grow with L/h instead)."""
    dz = [
        (_elastica_tip(FEBeam(NO_GRAVITY.replace(slenderness=s), 2, order=8)) - _exact_tip())[1]
        for s in (10.0, 100.0, 1000.0, 1e4)
    ]
    ratios = np.array(dz[:-1]) / np.array(dz[1:])
    assert np.all(np.abs(ratios / 100.0 - 1.0) < 0.01)


@pytest.mark.accuracy
def test_order_p_frequencies_within_60_unknowns():
    """omega_1..3 with gravity and the tip mass on 2 elements of order 8 (48 unknowns)
    against 4 elements of order 10: within 1e-10 relative (measured <= 2e-12), solved in
    the scaled mixed form (fem.modes), which removes the displacement form's round-off
    floor of ~2e-7."""
    case = Case.paper()
    reference = natural_frequencies(FEBeam(case, 4, order=10), 3)
    omega = natural_frequencies(FEBeam(case, 2, order=8), 3)
    assert np.max(np.abs(omega / reference - 1)) < 1e-10


@pytest.mark.accuracy
def test_order_p_greenhill_within_60_unknowns():
    """Self-weight buckling of the column without tip mass: 2 elements of order 6 (36
    unknowns) within 1e-8 of 4 elements of order 10 (measured 2.6e-10); the converged
    value differs from the inextensible 7.837347 by the extensibility, 6.8e-7."""
    column = Case.paper(gravity=True, tip_mass_ratio=0.0)
    reference = critical_gravity(FEBeam(column, 4, order=10)).Gamma_cr
    assert critical_gravity(FEBeam(column, 2, order=6)).Gamma_cr == pytest.approx(
        reference, rel=1e-8
    )
    assert 1e-7 < abs(reference / 7.837347 - 1) < 2e-6


def test_mixed_eigenproblem_matches_the_displacement_pencil():
    """The scaled mixed eigenproblem (fem.modes) against the displacement-form pencil
    (K, M) solved densely by LAPACK: equal to the latter's round-off floor, 5e-7."""
    beam = FEBeam(Case.paper(), 4, order=4)
    K = beam.tangent_stiffness(static_equilibrium(beam)).toarray()
    mu = scipy.linalg.eigh(beam.mass_matrix.toarray(), 0.5 * (K + K.T), eigvals_only=True)
    dense = 1.0 / np.sqrt(mu[::-1][:3])
    assert np.allclose(natural_frequencies(beam, 3), dense, rtol=5e-7, atol=0)


@pytest.mark.parametrize("order", [0, 11, 2.5, True])
def test_order_rejects_bad_values(order):
    with pytest.raises(ValueError, match="order must be an integer in"):
        FEBeam(NO_GRAVITY, 2, order=order)


def test_mixed_form_has_the_displacement_form_equilibrium_and_modes():
    """The mixed form's static equilibrium under gravity equals the displacement form's
    (to 1e-18 absolute on displacements of 3e-8), its resultants are D_s e_s, and its
    mode shapes are the displacement form's with the resultants appended."""
    case = Case.paper(level=0.2)
    disp, mixed = FEBeam(case, 3, order=3), FEBeam(case, 3, order=3, mixed=True)
    q, y = static_equilibrium(disp), static_equilibrium(mixed)
    assert np.max(np.abs(q - mixed.displacements(y))) < 1e-18
    assert np.allclose(mixed.mixed_state(q), y, rtol=1e-9, atol=1e-12)
    _, shapes_mixed = natural_modes(mixed, 2)
    _, shapes = natural_modes(disp, 2)
    assert np.allclose(shapes_mixed[: disp.n_dof], shapes, rtol=0, atol=1e-9)


def test_converge_cli_refines_in_the_order(tmp_path, capsys):
    """`beamcheck converge --order 2:5` on 2 elements: one row per order, omega_1 changing
    by less at each order (exponential convergence), the order in every row's model."""
    import json

    from verification.cli import main

    assert (
        main(
            [
                "converge",
                "--model",
                "fem",
                "--elements",
                "2",
                "--order",
                "2:5",
                "--quantity",
                "omega1",
                "--no-progress",
                "--cache",
                str(tmp_path),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    values = [row["omega1"] for row in out["rows"]]
    assert [row["order"] for row in out["rows"]] == [2, 3, 4, 5]
    changes = np.abs(np.diff(values))
    assert np.all(changes[1:] < changes[:-1] / 10)
    assert main(["converge", "--model", "fem", "--order", "0:2", "--quantity", "omega1"]) == 2
