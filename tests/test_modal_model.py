"""The modal model: basis, quadrature, Lagrangian form vs literal Eq. (11), Jacobians,
symmetry, linear frequencies and the instability threshold."""

import math

import numpy as np
import pytest
import scipy.interpolate

from analysis.linear import threshold
from modal_model._kernels import samples_per_block
from modal_model.basis import beta_roots, delta, phi
from modal_model.direct import eq11_residual
from modal_model.model import ModalBeam
from modal_model.quadrature import barycentric_weights, chebyshev_grid
from physics.case import Case
from tests.reference.finite_differences import residual_jacobians_fd
from verification.exact import heavy_column_frequencies, tip_mass_frequencies

CASE = Case.paper(level=0.20, Omega=3.7)
#: An inclined beam (37 degrees) shaken at 40 degrees from its axis: every term of Eq. B1.
INCLINED = Case.paper(
    level=0.3, direction=math.radians(40.0), Omega=1.9, gravity_angle=math.radians(37.0)
)


def _large_state(n_modes, seed, tip_rotation=3.0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=n_modes) / np.arange(1, n_modes + 1) ** 2
    q[0] = tip_rotation
    return q, 3 * rng.normal(size=n_modes), 10 * rng.normal(size=n_modes)


def test_modal_beta_roots_solve_frequency_equation_to_machine_precision():
    """1 + cos b cosh b = 0 divided by cosh b is satisfied to a few ulps of cos b."""
    beta = beta_roots(20)
    assert np.all(np.abs(np.cos(beta) + 1 / np.cosh(beta)) < 4e-16 * (1 + beta))
    assert beta[0] == pytest.approx(1.8751040687119611, rel=1e-15)
    assert np.all(np.abs(beta[5:] - (np.arange(6, 21) - 0.5) * np.pi) < 1e-6)


def test_modal_basis_boundary_conditions_and_orthonormality_up_to_k20():
    """Phi_k(0) = 0, Phi_k'(1) = 0, int Delta_j Delta_k = delta_jk and
    int Phi_j' Phi_k' = beta_k^2 delta_jk hold to round-off for every k <= 20 (the
    textbook cosh - sigma sinh form already fails these near k = 12)."""
    S, w, _ = chebyshev_grid(160)
    P, P1, D = phi(S, 20), phi(S, 20, 1), delta(S, 20)
    beta = beta_roots(20)
    assert np.max(np.abs(P[0])) < 1e-14
    assert np.max(np.abs(P1[-1] / beta)) < 1e-14
    assert np.max(np.abs(D.T @ (w[:, None] * D) - np.eye(20))) < 1e-12
    K = P1.T @ (w[:, None] * P1) / np.outer(beta, beta)
    assert np.max(np.abs(K - np.eye(20))) < 1e-12


def test_modal_basis_derivatives_match_finite_differences():
    S = np.linspace(0.05, 0.95, 7)
    h = 1e-5
    for d in (1, 2):
        fd = (phi(S + h, 8, d - 1) - phi(S - h, 8, d - 1)) / (2 * h)
        assert np.max(np.abs(fd - phi(S, 8, d)) / beta_roots(8) ** d) < 1e-7


@pytest.mark.parametrize("case", [CASE, INCLINED], ids=["paper", "inclined"])
@pytest.mark.parametrize("n_modes", [1, 3, 5])
def test_modal_lagrangian_equals_direct_eq11(n_modes, case):
    """The fast Lagrangian form equals the literal nested integrals of Eq. (11) to round-off
    (1e-12 relative) at tip rotations of 3 rad with velocities and accelerations; on the
    inclined beam shaken obliquely with the transverse body force's terms (Eq. B3, the
    integral identity applied) against its virtual work through z(S) as written."""
    model = ModalBeam(case, n_modes)
    for seed in range(2):
        q, v, a = _large_state(n_modes, seed)
        fast = model.residual(q, v, a, 0.37)
        slow = eq11_residual(case, n_modes, q, v, a, 0.37, n_gauss=48)
        assert np.max(np.abs(fast - slow)) <= 1e-12 * np.max(np.abs(slow))


@pytest.mark.parametrize("n_modes", [1, 6, 12])
def test_modal_jacobians_match_finite_differences(n_modes):
    """Central differences (step 1e-6) agree with the exact Jacobians to 1e-7 relative."""
    model = ModalBeam(CASE, n_modes)
    q, v, a = _large_state(n_modes, 3, tip_rotation=2.5)
    exact = model.jacobians(q, v, a, 0.21)
    for fd, ex in zip(residual_jacobians_fd(model.residual, q, v, a, 0.21), exact):
        assert np.max(np.abs(fd - ex)) <= 1e-7 * np.max(np.abs(ex))


@pytest.mark.parametrize("n_modes", [1, 6, 20])
def test_modal_batched_kernels_equal_the_sample_by_sample_ones(n_modes):
    """residual_batch and jacobians_batch (one kernel call for all harmonic-balance samples)
    give, at every sample, the per-sample residual and Jacobians to round-off (they take
    their products over many samples at once, and the Jacobians in the factored form of
    modal_model._kernels, the same sums in another order), in the dense row-major
    BatchJacobians layout (the finite-difference test above checks the values), over
    more samples than one block of the Jacobians' kernel."""
    model = ModalBeam(CASE, n_modes)
    rng = np.random.default_rng(5)
    n_t = 2 * samples_per_block(n_modes, model.n_quad) + 3
    Q, V, A = (rng.normal(size=(n_modes, n_t)) for _ in range(3))
    tau = rng.uniform(0.0, 2.0, size=n_t)
    R = model.residual_batch(Q, V, A, tau)
    batch = model.jacobians_batch(Q, V, A, tau)
    assert batch.dense and batch.shape == (n_modes, n_modes)
    for j in range(tau.size):
        args = Q[:, j], V[:, j], A[:, j], tau[j]
        single = model.residual(*args)
        assert R[:, j] == pytest.approx(single, rel=0, abs=1e-13 * np.abs(single).max())
        for name, exact in zip(("dq", "dv", "da"), model.jacobians(*args)):
            scale = 1e-13 * np.abs(exact).max()
            assert batch.matrix(name, j).toarray() == pytest.approx(exact, rel=0, abs=scale)


def test_modal_mass_matrix_symmetric_positive_definite():
    model = ModalBeam(CASE, 6)
    q, _, _ = _large_state(6, 4)
    M = model.mass_matrix(q)
    assert np.max(np.abs(M - M.T)) < 1e-14 * np.max(np.abs(M))
    assert np.min(np.linalg.eigvalsh(M)) > 0


@pytest.mark.parametrize("n_modes", [6, 10])
def test_modal_quadrature_resolves_eq11_to_round_off(n_modes):
    """Doubling the default quadrature changes the residual by < 1e-12 relative at a tip
    rotation of 5 rad (beyond anything the parametric response reaches)."""
    model = ModalBeam(CASE, n_modes)
    fine = ModalBeam(CASE, n_modes, n_quad=2 * model.n_quad)
    q, v, a = _large_state(n_modes, 5, tip_rotation=5.0)
    r = model.residual(q, v, a, 0.1)
    assert np.max(np.abs(r - fine.residual(q, v, a, 0.1))) < 1e-12 * np.max(np.abs(r))


def test_modal_q_to_minus_q_symmetry_to_round_off():
    """psi -> -psi is a symmetry of Eq. (10): r(-q, -v, -a) = -r(q, v, a), and the tip
    shortening is even while w_tip and psi_tip are odd."""
    model = ModalBeam(CASE, 6)
    q, v, a = _large_state(6, 6)
    r = model.residual(q, v, a, 0.8)
    assert np.max(np.abs(model.residual(-q, -v, -a, 0.8) + r)) < 1e-13 * np.max(np.abs(r))
    u, w, p = model.tip(q)
    u2, w2, p2 = model.tip(-q)
    assert (u2, w2, p2) == pytest.approx((u, -w, -p), abs=1e-15)


def test_modal_rigid_straight_tip_kinematics():
    """A uniform rotation is not in the basis, but for any state the tip shortening and
    deflection satisfy |r_tip| <= 1 (inextensibility) and equal Eq. (1) by fine quadrature."""
    model = ModalBeam(CASE, 6)
    q, _, _ = _large_state(6, 7)
    u, w, _ = model.tip(q)
    S, wq, _ = chebyshev_grid(400)
    psi = phi(S, 6) @ q
    assert 1 - u == pytest.approx(wq @ np.cos(psi), abs=1e-13)
    assert w == pytest.approx(wq @ np.sin(psi), abs=1e-13)


def test_modal_barycentric_weights_interpolate_the_nodes_polynomials_exactly():
    """The closed-form weights are those of the nodes (as computed from them, up to a
    factor) and reproduce a polynomial of degree n - 1 between the nodes to round-off."""
    S, _, _ = chebyshev_grid(33)
    weights = barycentric_weights(33)
    products = np.array([np.prod(np.delete(S[j] - S, j)) for j in range(33)])
    computed = 1.0 / products
    assert weights / weights[0] == pytest.approx(computed / computed[0], rel=1e-10)
    coefficients = np.random.default_rng(3).normal(size=33)
    x = np.linspace(0.0, 1.0, 101)
    exact = np.polynomial.chebyshev.chebval(2.0 * x - 1.0, coefficients)
    nodal = np.polynomial.chebyshev.chebval(2.0 * S - 1.0, coefficients)
    interpolant = scipy.interpolate.BarycentricInterpolator(S, nodal, wi=weights)
    assert interpolant(x) == pytest.approx(exact, abs=1e-13 * np.abs(exact).max())


def test_modal_centreline_is_exact_for_a_uniform_rotation_and_the_same_at_every_call():
    """psi = theta uniform (not in the basis, but the centreline integrates whatever psi
    the nodes hold): x = S cos theta, z = S sin theta; and the interpolation between the
    nodes does not depend on numpy's global random state."""
    model = ModalBeam(CASE, 6)
    q, _, _ = _large_state(6, 11)
    np.random.seed(1)
    first = model.centreline(q, 57)
    np.random.seed(2)
    second = model.centreline(q, 57)
    assert all(np.array_equal(a, b) for a, b in zip(first, second))
    theta = 0.7
    straight = ModalBeam(CASE, 6)
    straight.psi = lambda q: np.full(straight.n_quad, theta)
    x, z = straight.centreline(q, 57)
    S_out = np.linspace(0.0, 1.0, 57)
    assert x == pytest.approx(S_out * math.cos(theta), abs=1e-14)
    assert z == pytest.approx(S_out * math.sin(theta), abs=1e-14)


@pytest.mark.accuracy
def test_modal_omega1_converges_to_tip_mass_root(accuracy):
    """Without gravity omega_1 converges to the exact tip-mass root (SPEC 6): within 2e-5
    relative by N = 12, and algebraically at a rate near 3 (the basis forces Phi''(1) = 0
    while the tip mass makes psi''(1) nonzero)."""
    exact = tip_mass_frequencies(CASE.tip_mass_ratio, 1)[0]
    Ns = np.array([4, 6, 8, 10, 12])
    errs = np.array(
        [ModalBeam(CASE.replace(gravity=False), N).natural_frequencies()[0] / exact - 1 for N in Ns]
    )
    assert np.all(errs > 0)  # Rayleigh-Ritz: upper bounds
    accuracy.check(
        "omega_1 no gravity, modal N=12 vs exact tip-mass root", (1 + errs[-1]) * exact, exact, 2e-5
    )
    rate = -np.polyfit(np.log(Ns), np.log(errs), 1)[0]
    assert 2.5 < rate < 3.5


@pytest.mark.accuracy
def test_modal_omega1_with_gravity_matches_independent_heavy_column(accuracy):
    """With gravity, N = 20 agrees with the shooting solution of the displacement-form heavy
    column (verification.exact) within 3e-6 (the N^-3 truncation error at N = 20)."""
    exact = heavy_column_frequencies(CASE.Gamma, CASE.tip_mass_ratio, 1)[0]
    modal = ModalBeam(CASE, 20).natural_frequencies()[0]
    accuracy.check("omega_1 gravity, modal N=20 vs heavy-column shooting", modal, exact, 3e-6)


@pytest.mark.accuracy
def test_modal_omega1_within_0p2_percent_of_paper(accuracy):
    """The paper's omega_1 = 1.8250 (its N = 6 model, gravity) against N = 6 here:
    1.823513, 0.08 % low (the converged value is 1.823417); the report accepts
    2e-3."""
    accuracy.check(
        "omega_1 gravity, modal N=6 vs paper",
        ModalBeam(CASE, 6).natural_frequencies()[0],
        1.8250,
        2e-3,
    )


@pytest.mark.accuracy
def test_modal_threshold_within_half_percent_of_paper(accuracy):
    """Paper: parametric resonance exists only above 0.1233 g RMS; N = 6, 0.5 %. (128 Magnus
    steps per period: the threshold agrees with 512 steps to 1e-9.)"""
    result = threshold(ModalBeam(CASE, 6), CASE, n_steps=128)
    accuracy.check("threshold [g RMS], modal N=6 vs paper", result["level_g_rms"], 0.1233, 5e-3)
    accuracy.check(
        "threshold Omega / omega_1, modal N=6 vs 2", result["Omega_over_omega_1"], 2.0, 1e-3
    )


def test_modal_threshold_is_the_stationary_point_of_the_critical_level():
    """At the returned threshold (N = 2, 128 Magnus steps) the PD test changes sign across
    a_x (1 +- 1e-10), and the critical a_x at Omega +- h (h = 1e-5 Omega) is higher on both
    sides, with a central slope that puts the minimum within 1e-7 Omega of the returned
    Omega (the cubic term's bias on this stencil is ~1e-10 Omega)."""
    from analysis.linear import _critical_a_x, pd_test

    model = ModalBeam(CASE, 2)
    res = threshold(model, CASE, n_steps=128)
    a, Om = res["a_x"], res["Omega"]
    below, above = (
        pd_test(model, CASE.replace(a_x=a * (1 + s * 1e-10), Omega=Om), 128) for s in (-1, 1)
    )
    assert below > 0 > above
    h = 1e-5 * Om
    left, right = (_critical_a_x(model, CASE, Om + s * h, 128, 4 * CASE.Gamma, a) for s in (-1, 1))
    curvature = (left + right - 2 * a) / h**2
    assert left > a and right > a and curvature > 0
    offset = (right - left) / (2 * h) / curvature
    assert abs(offset) < 1e-7 * Om


def test_modal_rejects_bad_mode_counts():
    for N in (0, 21, 2.5, True):
        with pytest.raises(ValueError, match="N"):
            ModalBeam(CASE, N)
