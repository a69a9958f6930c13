"""Element kernels of the finite-element beam: exact tangents against finite
differences, objectivity under rigid rotations of any angle, the strain energy as the
potential of the internal forces, and the batched evaluation against single calls."""

import math

import numpy as np
import pytest

from fem import FEBeam, _kernels
from fem.mesh import THETA, U, W
from physics.case import Case

ELEMENTS = ["reissner", "corotational"]


def _state(beam, seed, turns=0.0):
    """A large-rotation state (sections beyond several full turns) and a velocity."""
    rng = np.random.default_rng(seed)
    q = 0.2 * rng.normal(size=beam.n_dof)
    q[THETA::3] += 2 * math.pi * turns + np.linspace(0.3, 1.2, beam.mesh.n_el)
    return q, rng.normal(size=beam.n_dof)


def _central_difference(fun, x, h):
    return np.array([(fun(x + h * e) - fun(x - h * e)) / (2 * h) for e in np.eye(x.size)]).T


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("turns", [0.0, 2.5])
def test_fem_internal_force_tangents_match_finite_differences(element, turns):
    """d f_int/dq (with the Kelvin-Voigt H[v] terms) and d f_int/dv against central
    differences (h = 1e-6, truncation ~ h^2 |f'''| ~ 1e-10) at slenderness 3, where the
    axial round-off does not mask the bending terms; relative tolerance 1e-7."""
    beam = FEBeam(Case.paper(slenderness=3.0, eta_d=0.1), 3, element)
    q, v = _state(beam, 1, turns)
    K = beam.tangent_stiffness(q, v).toarray()
    K_fd = _central_difference(lambda x: beam.internal_force(x, v), q, 1e-6)
    assert np.max(np.abs(K - K_fd)) < 1e-7 * np.max(np.abs(K))
    C = beam.jacobians(q, v, 0 * q, 0.0)[1].toarray() - beam._C.toarray()
    C_fd = _central_difference(lambda x: beam.internal_force(q, x), v, 1e-6)
    assert np.max(np.abs(C - C_fd)) < 1e-7 * np.max(np.abs(C))


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_residual_jacobians_match_finite_differences_at_real_slenderness(element):
    """Full residual (mass, viscous and Kelvin-Voigt damping, loads) at L/h = 945:
    dr/dq against central differences with h = 1e-6 (the truncation error h^2 |f'''|
    shrinks 100-fold per decade of h, as it must, and is ~ 1e-3 here, round-off
    ~ 1e-16 |f| / h ~ 1e-6; tolerance 1e-10 of the largest entry, ~ 1e8); dr/dv and dr/da are
    affine in v and a: differences with h = 1
    are exact up to round-off of the forces (1e-9) on entries of O(1)."""
    beam = FEBeam(Case.paper(level=0.2), 4, element)
    q, v = _state(beam, 2, 1.0)
    q *= 1e-3  # modest strains keep the axial forces (and their round-off) small
    a = np.random.default_rng(3).normal(size=beam.n_dof)
    Kq, Kv, Ka = (m.toarray() for m in beam.jacobians(q, v, a, 0.7))
    r = lambda q_, v_, a_: beam.residual(q_, v_, a_, 0.7)
    assert np.max(np.abs(Kq - _central_difference(lambda x: r(x, v, a), q, 1e-6))) < 1e-10 * np.max(
        np.abs(Kq)
    )
    assert np.max(np.abs(Kv - _central_difference(lambda x: r(q, x, a), v, 1.0))) < 1e-6
    assert np.max(np.abs(Ka - _central_difference(lambda x: r(q, v, x), a, 1.0))) < 1e-6


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_strain_energy_is_potential_of_internal_force(element):
    """At eta_d = 0 f_int = dU/dq: central differences of U (h = 1e-6) agree to 1e-7
    relative (slenderness 3)."""
    beam = FEBeam(Case.paper(slenderness=3.0, eta_d=0.0), 3, element)
    q, _ = _state(beam, 4, 1.3)
    grad = np.array(
        [
            (beam.strain_energy(q + 1e-6 * e) - beam.strain_energy(q - 1e-6 * e)) / 2e-6
            for e in np.eye(beam.n_dof)
        ]
    )
    f = beam.internal_force(q)
    assert np.max(np.abs(grad - f)) < 1e-7 * np.max(np.abs(f))


def _element_response(element, Le, d, v, order=1):
    """Strain measures at the first point and f_e of one free element from the kernels
    (the residual-only call, which skips the tangents, must give the same f_e)."""
    beam = FEBeam(Case.paper(), 1, element, order=order)
    kind, Nv, Nd, _, _, eta = beam.kernel_args()
    D = beam.element.section_matrices(Le, beam.section)
    n = d.size
    e, B, H, tmp = np.empty(3), np.empty((3, n)), np.empty((3, n, n)), np.empty((8, n))
    f_e, k_e, c_e = np.empty(n), np.empty((n, n)), np.empty((n, n))
    stiff = np.empty(0, dtype=np.int64)
    _kernels._element(
        kind, Nv, Nd, Le, D, stiff, eta, d, v, np.empty(0), True, f_e, k_e, c_e, e, B, H, tmp
    )
    residual_only = np.empty(n)
    _kernels._element(
        kind,
        Nv,
        Nd,
        Le,
        D,
        stiff,
        eta,
        d,
        v,
        np.empty(0),
        False,
        residual_only,
        k_e,
        c_e,
        e,
        B,
        H,
        tmp,
    )
    assert np.array_equal(residual_only, f_e)  # the same sums, without the tangents
    _kernels._kinematics(kind, Nv[0], Nd[0], Le, d, e, B, H, tmp)
    return e, f_e


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("alpha", [0.7, -2.9, math.pi, 2 * math.pi + 0.4, 5 * math.pi, -13.0])
def test_fem_rigid_rotation_gives_zero_strain_and_force(element, alpha):
    """A free element (Le = 0.1, real section EA = 1.07e7) moved rigidly: translated and
    rotated by alpha (any angle, several turns included), theta1 = theta2 = alpha, with
    the rigid-body velocity of a spin. Strains (and strain rates, through the
    Kelvin-Voigt forces) vanish to 1e-15 and forces to 1e-7 (round-off ~ 1e-16 EA)."""
    Le, X = 0.1, np.array([0.3, 0.4])
    c, s = math.cos(alpha), math.sin(alpha)
    shift = np.array([0.05, -0.02])
    r1 = np.array([c * X[0], s * X[0]]) + shift
    r2 = np.array([c * X[1], s * X[1]]) + shift
    d = np.array([r1[0] - X[0], r1[1], alpha, r2[0] - X[1], r2[1], alpha])
    spin = np.array([-r1[1], r1[0], 1.0, -r2[1], r2[0], 1.0])  # d/dt of a rotation
    e, f_e = _element_response(element, Le, d, spin)
    assert np.max(np.abs(e)) < 1e-15
    assert np.max(np.abs(f_e)) < 1e-7


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("alpha", [3.0, 2 * math.pi + 1.0, -9.0])
def test_fem_rotated_clamped_beam_tip_angle_follows_rotation(element, alpha):
    """Straight beam whose clamp section is at 0 but every other node rotated rigidly
    by alpha (beyond pi and several turns): psi_tip = theta_tip = alpha exactly
    (unwrapped, not modulo 2 pi), to 1e-12."""
    beam = FEBeam(Case.paper(), 8, element)
    S = beam.mesh.S[1:]
    q = np.zeros(beam.n_dof)
    q[U::3] = S * math.cos(alpha) - S
    q[W::3] = S * math.sin(alpha)
    q[THETA::3] = alpha
    assert beam.tip(q)[2] == pytest.approx(alpha, abs=1e-12)
    assert beam.theta_tip(q) == pytest.approx(alpha, abs=1e-12)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_batch_evaluation_equals_single_calls(element):
    """residual_batch and jacobians_batch at 5 samples equal the single-sample calls
    (same kernels: agreement to round-off, 1e-12 relative)."""
    beam = FEBeam(Case.paper(level=0.25), 4, element)
    rng = np.random.default_rng(5)
    Q, V, A = (1e-2 * rng.normal(size=(beam.n_dof, 5)) for _ in range(3))
    tau = np.linspace(0.0, 1.0, 5)
    R = beam.residual_batch(Q, V, A, tau)
    batch = beam.jacobians_batch(Q, V, A, tau)
    for k in range(5):
        r = beam.residual(Q[:, k], V[:, k], A[:, k], tau[k])
        assert np.allclose(R[:, k], r, rtol=0, atol=1e-12 * np.max(np.abs(r)))
        mats = beam.jacobians(Q[:, k], V[:, k], A[:, k], tau[k])
        for name, m in zip(("dq", "dv", "da"), mats):
            assert np.allclose(batch.matrix(name, k).toarray(), m.toarray(), rtol=1e-12, atol=0)
