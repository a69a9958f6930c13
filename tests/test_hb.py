"""Harmonic balance (solvers.hb): transforms, exact Jacobian, closed forms, time
integration and aliasing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from fem.statics import static_equilibrium
from physics.errors import ConvergenceFailure
from solvers.hb import FourierBasis, HarmonicBalanceProblem, default_n_samples, harmonic_tail
from tests.reference.oscillators import DuffingMathieu, DuffingParams

# Forced Duffing with three coexisting solutions at Omega = 1.5 (H = 1 amplitudes
# 1.4433, 1.0229, 0.4516 from the cubic below).
DUFFING = DuffingParams(omega0=1.0, zeta=0.05, alpha=1.0, F=0.5, Omega=1.5)


def duffing_h1_amplitudes(par: DuffingParams) -> np.ndarray:
    """Real roots R of the single-harmonic relation
    R^2 [(omega0^2 - Omega^2 + 3/4 alpha R^2)^2 + (2 zeta omega0 Omega)^2] = F^2."""
    d = par.omega0**2 - par.Omega**2
    c = (2 * par.zeta * par.omega0 * par.Omega) ** 2
    u = np.roots([(0.75 * par.alpha) ** 2, 1.5 * par.alpha * d, d * d + c, -(par.F**2)])
    return np.sort(np.sqrt(u[np.abs(u.imag) < 1e-12].real))


def duffing_h1_coefficients(par: DuffingParams) -> list:
    """(A, B) of q = A cos(Omega tau) + B sin(Omega tau) for each root R: the linear 2x2
    system [[k, c], [-c, k]] (A, B) = (F, 0), k = omega0^2 - Omega^2 + 3/4 alpha R^2,
    c = 2 zeta omega0 Omega."""
    c = 2 * par.zeta * par.omega0 * par.Omega
    out = []
    for R in duffing_h1_amplitudes(par):
        k = par.omega0**2 - par.Omega**2 + 0.75 * par.alpha * R**2
        out.append(np.linalg.solve([[k, c], [-c, k]], [par.F, 0.0]))
    return out


def fd_jacobian(problem, x, lam, h=1e-6):
    cols = [
        (problem.residual(x + h * e, lam) - problem.residual(x - h * e, lam)) / (2 * h)
        for e in np.eye(x.size)
    ]
    return np.column_stack(cols)


def h1_guess(problem, coefficients):
    """Unknowns with harmonic 1 set to (A, B) (or to A alone for a scalar)."""
    X = np.zeros((problem.basis.m, problem.n_dof))
    X[1:3, 0] = (
        np.broadcast_to(np.asarray(coefficients, dtype=float), (2,))
        if np.ndim(coefficients)
        else [coefficients, 0.0]
    )
    return problem.unknowns(X)


def test_fourier_galerkin_blocks_equal_direct_sums():
    """The Galerkin blocks built from DFT bins with the product formulas equal the direct
    sums (2/N) sum_j psi_k F psi_l (1/N for the constant row) to round-off (1e-14)."""
    basis = FourierBasis(4, 20)
    F = np.random.default_rng(1).standard_normal((3, basis.N))
    th = basis.theta
    E = np.vstack([np.ones_like(th)] + [f(k * th) for k in basis.k for f in (np.cos, np.sin)])
    weights = np.r_[1.0, np.full(2 * basis.H, 2.0)] / basis.N
    direct = np.einsum("kt,pt,lt->pkl", E * weights[:, None], F, E)
    assert np.max(np.abs(basis.galerkin(F) - direct)) < 1e-14
    constant = np.array([[2.0], [-3.0]]) * np.ones((1, basis.N))  # the fast path
    direct = np.einsum("kt,pt,lt->pkl", E * weights[:, None], constant, E)
    assert np.max(np.abs(basis.galerkin(constant) - direct)) < 1e-14
    broadcast = np.broadcast_to(constant[:, :1], constant.shape)  # a constant mass
    assert np.array_equal(basis.spectrum_table(broadcast), basis.spectrum_table(constant))
    for mixed in (np.vstack([constant, constant, F[:1]]), np.vstack([constant[:1], F])):
        # most rows constant (the varying ones transformed apart), most varying
        direct = np.einsum("kt,pt,lt->pkl", E * weights[:, None], mixed, E)
        assert np.max(np.abs(basis.galerkin(mixed) - direct)) < 1e-14
    X = np.random.default_rng(2).standard_normal((basis.m, 2))
    assert np.max(np.abs(basis.to_time(X) - (E.T @ X).T)) < 1e-14
    assert np.max(np.abs(basis.from_time(basis.to_time(X)) - X)) < 1e-14


def test_hb_jacobian_matches_finite_differences_duffing_mathieu():
    """dR/dx (Eq. HB3) and dR/dOmega (Eq. HB4) of the p = 2 Duffing-Mathieu problem at a
    random state against central differences (h = 1e-6: truncation h^2 |R'''| and
    round-off eps |R| / h are both ~1e-10, so 1e-8 relative)."""
    system = DuffingMathieu(DuffingParams(alpha=1.0, F=0.3, delta=0.2, zeta=0.05, Omega=1.3))
    problem = HarmonicBalanceProblem(system, n_harmonics=5, p=2)
    x = 0.5 * np.random.default_rng(3).standard_normal(problem.n_unknowns)
    J, dR = problem.jacobian(x, 1.3)
    scale = np.max(np.abs(J))
    assert np.max(np.abs(J - fd_jacobian(problem, x, 1.3))) < 1e-8 * scale
    fd = (problem.residual(x, 1.3 + 1e-6) - problem.residual(x, 1.3 - 1e-6)) / 2e-6
    assert np.max(np.abs(dR - fd)) < 1e-8 * max(1.0, np.max(np.abs(dR)))


def test_hb_jacobian_matches_finite_differences_modal_beam():
    """Same check on the modal beam (N = 3, H = 4, dense tangents), at a
    large-amplitude state (tip rotation ~2 rad), for Omega (exact, HB4) and for a_x (the
    central difference of the residual, affine in a_x); 1e-7 relative."""
    from modal_model.model import ModalBeam
    from physics.case import Case

    beam = ModalBeam(Case.paper(level=0.20, Omega=3.7), n_modes=3)
    problem = HarmonicBalanceProblem(beam, n_harmonics=4, p=2)
    X = np.zeros((problem.basis.m, 3))
    X[1] = [1.6, -0.05, 0.01]
    X[2] = [0.4, 0.02, 0.0]
    X[5, 0] = 0.1
    x = problem.unknowns(X)
    J, dR = problem.jacobian(x, 3.7)
    assert np.max(np.abs(J - fd_jacobian(problem, x, 3.7))) < 1e-7 * np.max(np.abs(J))
    fd = (problem.residual(x, 3.7 + 1e-6) - problem.residual(x, 3.7 - 1e-6)) / 2e-6
    assert np.max(np.abs(dR - fd)) < 1e-7 * np.max(np.abs(dR))
    p_ax = HarmonicBalanceProblem(beam, n_harmonics=4, p=2, parameter="a_x")
    _, dR_ax = p_ax.jacobian(x, beam.params.a_x)
    a_x = beam.params.a_x
    secant = (p_ax.residual(x, a_x + 1e-3) - p_ax.residual(x, a_x)) / 1e-3
    assert np.max(np.abs(dR_ax - secant)) < 1e-7 * np.max(np.abs(dR_ax))


def test_hb_jacobian_matches_finite_differences_fem_sparse():
    """Sparse (CSR) assembly on the finite-element beam (2 Reissner elements, H = 3) at a
    bent state, with row and column weights: equal to central differences within 1e-6
    relative (the FE axial rows, EA ~ 1e7, make the round-off of the difference
    eps EA |q| / h ~ 1e-3 absolute, i.e. ~1e-10 of the largest entry, ~1e9)."""
    from fem.model import FEBeam
    from physics.case import Case

    beam = FEBeam(Case.paper(level=0.20, Omega=3.7), n_el=2)
    weights = np.tile([1e-7, 1e-6, 1.0], 2)
    problem = HarmonicBalanceProblem(
        beam, n_harmonics=3, p=2, residual_scale=weights, dof_scale=np.tile([0.5, 1.0, 2.0], 2)
    )
    X = np.zeros((problem.basis.m, beam.n_dof))
    X[1, 1::3] = [0.2, 0.6]  # w
    X[1, 2::3] = [0.8, 1.0]  # theta
    X[0, 0::3] = [-0.05, -0.15]  # u
    x = problem.unknowns(X)
    J, dR = problem.jacobian(x, 3.7)
    assert J.format == "csr"
    Jd = J.toarray()
    assert np.max(np.abs(Jd - fd_jacobian(problem, x, 3.7, h=1e-7))) < 1e-6 * np.max(np.abs(Jd))
    fd = (problem.residual(x, 3.7 + 1e-6) - problem.residual(x, 3.7 - 1e-6)) / 2e-6
    assert np.max(np.abs(dR - fd)) < 1e-6 * np.max(np.abs(dR))


def test_hb_duffing_single_harmonic_equals_closed_form():
    """With H = 1 (N = 8 >= 4H + 1, exact for the cubic) the three coexisting Duffing
    solutions at Omega = 1.5 and a natural-parameter sweep of the upper branch satisfy
    the single-harmonic amplitude relation to round-off (1e-12 relative)."""
    system = DuffingMathieu(DUFFING)
    problem = HarmonicBalanceProblem(system, n_harmonics=1, p=1)
    exact = duffing_h1_amplitudes(DUFFING)
    found = []
    for AB in duffing_h1_coefficients(DUFFING):
        sol = problem.solve(h1_guess(problem, 1.02 * AB), 1.5)
        assert sol.success, sol.message
        X = problem.coefficients(sol.x)
        found.append(np.hypot(X[1, 0], X[2, 0]))
        assert abs(X[0, 0]) < 1e-14
    assert np.allclose(np.sort(found), exact, rtol=1e-12, atol=0)
    x = h1_guess(problem, duffing_h1_coefficients(DUFFING)[-1])
    for Omega in np.linspace(1.5, 1.9, 9):
        sol = problem.solve(x, Omega)
        assert sol.success, sol.message
        x = sol.x
        X = problem.coefficients(x)
        R = np.hypot(X[1, 0], X[2, 0])
        par = DuffingParams(**{**DUFFING.__dict__, "Omega": Omega})
        assert np.min(np.abs(duffing_h1_amplitudes(par) - R)) < 1e-12 * R


def test_hb_duffing_converged_orbit_is_periodic_under_time_integration():
    """At H = 15 each of the three Duffing orbits is reproduced by a DOP853 integration
    over one period (rtol 1e-12) from its HB initial state: |y(T) - y(0)| < 1e-9 (the HB
    truncation error decays geometrically: below 1e-12 at H = 15). The amplitude error
    against H = 25 decays geometrically in H (log-linear fit slope < -1 per harmonic)."""
    system = DuffingMathieu(DUFFING)
    ref = HarmonicBalanceProblem(system, n_harmonics=25, p=1)
    p15 = HarmonicBalanceProblem(system, n_harmonics=15, p=1)
    peaks = []
    for AB in duffing_h1_coefficients(DUFFING):
        sol = ref.solve(h1_guess(ref, AB), 1.5)
        assert sol.success, sol.message
        peaks.append(ref.observable_maxima(sol.x, 1.5)["w_tip_max"])
        X = ref.coefficients(sol.x)
        sol15 = p15.solve(p15.unknowns(X[: p15.basis.m]), 1.5)
        _, q, v = p15.orbit(sol15.x, 1.5, n_t=64)
        y0 = np.array([q[0, 0], v[0, 0]])

        def rhs(tau, y):
            return [y[1], -system.residual(y[:1], y[1:], np.zeros(1), tau)[0]]

        out = scipy.integrate.solve_ivp(
            rhs, (0.0, p15.period(1.5)), y0, method="DOP853", rtol=1e-12, atol=1e-14
        )
        assert np.max(np.abs(out.y[:, -1] - y0)) < 1e-9
    assert np.all(np.diff(peaks) > 0.1)  # three distinct orbits
    # geometric convergence in H of the upper-branch peak
    upper = ref.solve(h1_guess(ref, duffing_h1_coefficients(DUFFING)[-1]), 1.5)
    peak_ref = ref.observable_maxima(upper.x, 1.5)["w_tip_max"]
    Hs = np.array([1, 3, 5, 7])
    errors = []
    for H in Hs:
        pH = HarmonicBalanceProblem(system, n_harmonics=int(H), p=1)
        solH = pH.solve(pH.unknowns(ref.coefficients(upper.x)[: pH.basis.m]), 1.5)
        errors.append(abs(pH.observable_maxima(solH.x, 1.5)["w_tip_max"] - peak_ref))
    slope = np.polyfit(Hs, np.log(errors), 1)[0]
    assert slope < -1.0


def test_hb_parametric_subharmonic_orbit_p2_is_periodic():
    """p = 2: the subharmonic (period 2 x 2 pi / Omega) orbit of an undriven Duffing-Mathieu
    oscillator inside its first tongue is found from a guess at harmonic 1 of Omega / 2
    and reproduced by DOP853 over one response period to 1e-9; its even harmonics vanish
    (the orbit has the half-period symmetry q(tau + T/2) = -q(tau)) to 1e-12."""
    system = DuffingMathieu(DuffingParams(delta=0.3, alpha=1.0, zeta=0.02, Omega=2.1))
    problem = HarmonicBalanceProblem(system, n_harmonics=15, p=2)
    sol = problem.solve(h1_guess(problem, 0.5), 2.1)
    assert sol.success, sol.message
    X = problem.coefficients(sol.x)
    assert np.hypot(X[1, 0], X[2, 0]) > 0.1
    assert (
        np.max(np.abs(X[0])) < 1e-12
        and np.max(np.abs(X[3::4])) < 1e-12
        and np.max(np.abs(X[4::4])) < 1e-12
    )
    _, q, v = problem.orbit(sol.x, 2.1, n_t=64)

    def rhs(tau, y):
        return [y[1], -system.residual(y[:1], y[1:], np.zeros(1), tau)[0]]

    out = scipy.integrate.solve_ivp(
        rhs, (0.0, problem.period(2.1)), [q[0, 0], v[0, 0]], method="DOP853", rtol=1e-12, atol=1e-14
    )
    assert np.max(np.abs(out.y[:, -1] - [q[0, 0], v[0, 0]])) < 1e-9


def test_hb_aliasing_residual_unchanged_when_samples_doubled():
    """Default N (power of two >= 4H + 1) versus 2N on the modal beam (N = 6, H = 10) at
    an extreme state (tip rotation ~2.4 rad, several harmonics): the projected residual
    changes by less than 1e-12 relative, i.e. nothing is aliased beyond round-off."""
    from modal_model.model import ModalBeam
    from physics.case import Case

    beam = ModalBeam(Case.paper(level=0.25, Omega=3.8), n_modes=6)
    pa = HarmonicBalanceProblem(beam, n_harmonics=10, p=2)
    pb = HarmonicBalanceProblem(beam, n_harmonics=10, p=2, n_samples=2 * pa.basis.N)
    assert pa.basis.N == default_n_samples(10) == 64
    rng = np.random.default_rng(4)
    X = np.zeros((pa.basis.m, 6))
    X[1, 0], X[2, 0] = 2.0, 0.8
    X[1:, :] += (
        0.05 * rng.standard_normal((pa.basis.m - 1, 6)) / np.arange(1, pa.basis.m)[:, None] ** 2
    )
    x = pa.unknowns(X)
    Ra, Rb = pa.residual(x, 3.8), pb.residual(x, 3.8)
    assert np.max(np.abs(Ra - Rb)) < 1e-12 * np.max(np.abs(Ra))


def test_hb_solution_invariant_under_dof_scaling():
    """The unknown scaling changes x by dof_scale only: the same orbit (1e-12)."""
    system = DuffingMathieu(DUFFING)
    plain = HarmonicBalanceProblem(system, n_harmonics=5, p=1)
    scaled = HarmonicBalanceProblem(
        system, n_harmonics=5, p=1, dof_scale=[7.0], residual_scale=[0.01]
    )
    AB = duffing_h1_coefficients(DUFFING)[-1]
    a = plain.solve(h1_guess(plain, AB), 1.5)
    b = scaled.solve(h1_guess(scaled, AB), 1.5)
    assert a.success and b.success
    assert np.max(np.abs(plain.coefficients(a.x) - scaled.coefficients(b.x))) < 1e-12


def test_hb_guess_from_time_history_converges_fast():
    """An FFT of the last period of a converged time integration (solvers.time, generalized
    alpha at 200 steps per period, 60 periods from rest on the upper-branch basin) is
    within 1e-3 of the HB orbit and Newton converges from it in at most 4 iterations."""
    from solvers.time import integrate

    system = DuffingMathieu(DUFFING)
    problem = HarmonicBalanceProblem(system, n_harmonics=9, p=1)
    exact = problem.solve(h1_guess(problem, duffing_h1_coefficients(DUFFING)[-1]), 1.5)
    _, q0, v0 = problem.orbit(exact.x, 1.5)
    T = problem.period(1.5)
    hist = integrate(system, q0[:, 0] * 1.01, v0[:, 0], 0.0, 60 * T, method="newmark", dt=T / 200)
    assert hist.success
    guess = problem.guess_from_history(hist, 1.5)
    assert np.max(np.abs(guess - exact.x)) < 1e-3
    sol = problem.solve(guess, 1.5)
    assert sol.success and sol.n_iter <= 4
    assert np.max(np.abs(sol.x - exact.x)) < 1e-10


def test_hb_record_observable_maxima_and_tail_closed_form():
    """record(): for the H = 1 Duffing orbit q = A cos(theta) + B sin(theta) the refined
    maximum of |w_tip| = |q| is hypot(A, B) to 1e-12, and the harmonic tail of a series
    with coefficients X_k = 2^-k is its closed form."""
    system = DuffingMathieu(DUFFING)
    problem = HarmonicBalanceProblem(system, n_harmonics=1, p=1)
    sol = problem.solve(h1_guess(problem, duffing_h1_coefficients(DUFFING)[-1]), 1.5)
    rec = problem.record(sol.x, 1.5)
    X = problem.coefficients(sol.x)
    assert abs(rec["w_tip_max"] - np.hypot(X[1, 0], X[2, 0])) < 1e-12
    assert rec["Omega"] == 1.5 and isinstance(rec["stable"], bool)
    H = 10
    Xs = np.zeros((2 * H + 1, 1))
    Xs[1::2, 0] = 2.0 ** -np.arange(1, H + 1)
    expected = 2.0**-10 / np.sqrt(np.sum(4.0 ** -np.arange(1, H + 1)))
    assert abs(harmonic_tail(Xs) - expected) < 1e-15


def test_hb_fem_trivial_solution_has_only_even_harmonics():
    """The trivial FE solution (straight beam vibrating axially, p = 2) from the static
    equilibrium: lateral DOFs (w, theta) zero and odd harmonics of Omega / 2 zero to
    round-off (1e-14 of the axial amplitude), since its period is 2 pi / Omega."""
    from fem.model import FEBeam
    from physics.case import Case

    beam = FEBeam(Case.paper(level=0.20), n_el=4)
    problem = HarmonicBalanceProblem(beam, n_harmonics=6, p=2)
    X = np.zeros((problem.basis.m, beam.n_dof))
    X[0] = static_equilibrium(beam)
    sol = problem.solve(problem.unknowns(X), 3.6)
    assert sol.success, sol.message
    X = problem.coefficients(sol.x)
    axial = np.max(np.abs(X[3:5, 0::3]))
    assert axial > 0
    assert np.max(np.abs(X[:, 1::3])) == 0 and np.max(np.abs(X[:, 2::3])) == 0
    odd = np.r_[[1 + 4 * j for j in range(3)], [2 + 4 * j for j in range(3)]]
    assert np.max(np.abs(X[odd])) < 1e-14 * axial


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"n_harmonics": 0}, "n_harmonics"),
        ({"p": 0}, "p"),
        ({"parameter": "omega"}, "parameter"),
        ({"n_harmonics": 4, "n_samples": 16}, "n_samples"),
        ({"dof_scale": [0.0]}, "dof_scale"),
        ({"residual_scale": [1.0, 2.0]}, "residual_scale"),
    ],
)
def test_hb_bad_options_raise_naming_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        HarmonicBalanceProblem(DuffingMathieu(DUFFING), **kw)


def test_hb_newton_failure_says_where_and_why():
    """A hopeless Newton run (1 iteration from far away) reports failure with the
    parameter value and the reason; nothing is returned as converged."""
    problem = HarmonicBalanceProblem(DuffingMathieu(DUFFING), n_harmonics=3, p=1)
    sol = problem.solve(h1_guess(problem, 30.0), 1.5, max_iter=1)
    assert not sol.success and sol.status == 1
    assert "Omega=1.5" in sol.message and "no convergence" in sol.message


def symmetric_pair(system, H):
    """The same harmonic-balance problem in the full basis and in the half-period
    symmetric subspace (Eq. HB5)."""
    return (
        HarmonicBalanceProblem(system, n_harmonics=H, p=2),
        HarmonicBalanceProblem(system, n_harmonics=H, p=2, odd_dofs=system.lateral_dofs),
    )


def test_symmetric_subspace_is_invariant_and_its_jacobian_exact():
    """FE beam (2 Reissner elements, H = 4) at a random symmetric state (odd harmonics in
    w, theta; even in u): the full residual has no component outside the subspace
    (1e-12 relative), the restricted residual is the full one's kept part, and the
    restricted Jacobian equals central differences (1e-6 relative, as for the full
    sparse Jacobian above); half the unknowns (u: 1 + 2 H/2, w and theta: 2 H/2 each)."""
    from fem.model import FEBeam
    from physics.case import Case

    beam = FEBeam(Case.paper(level=0.20, Omega=3.7), n_el=2)
    full, sym = symmetric_pair(beam, 4)
    assert sym.n_unknowns == 2 * (1 + 4) + 4 * 4 and sym.symmetric and not full.symmetric
    X = 0.3 * np.random.default_rng(5).standard_normal((full.basis.m, beam.n_dof))
    x = sym.unknowns(X)
    X_sym = sym.coefficients(x)
    R_full = full.residual(full.unknowns(X_sym), 3.7)
    outside = full.unknowns(X_sym) == 0.0
    assert np.max(np.abs(R_full[outside])) < 1e-12 * np.max(np.abs(R_full))
    assert np.max(np.abs(sym.residual(x, 3.7) - R_full[~outside])) < 1e-12 * np.max(np.abs(R_full))
    J, dR = sym.jacobian(x, 3.7)
    Jd = J.toarray()
    assert np.max(np.abs(Jd - fd_jacobian(sym, x, 3.7, h=1e-7))) < 1e-6 * np.max(np.abs(Jd))
    fd = (sym.residual(x, 3.7 + 1e-6) - sym.residual(x, 3.7 - 1e-6)) / 2e-6
    assert np.max(np.abs(dR - fd)) < 1e-6 * np.max(np.abs(dR))


@pytest.mark.parametrize("model", ["modal", "fem"])
def test_mirrored_half_of_the_samples_equals_sampling_them_all(model):
    """On the symmetric subspace (HB5) the residual and tangents at phases theta + pi are
    the mirror images of those at theta (solvers.hb.sampling): evaluating the first half
    and mirroring equals evaluating all N samples, to round-off (1e-13 relative), for the
    modal beam (every DOF odd) and the FE beam (u even), at a random symmetric orbit of
    large amplitude, with the excitation on."""
    from fem.model import FEBeam
    from modal_model import ModalBeam
    from physics.case import Case
    from solvers.hb.sampling import sample_residual, sample_tangents

    case = Case.paper(level=0.20, Omega=3.8)
    beam = ModalBeam(case, n_modes=4) if model == "modal" else FEBeam(case, n_el=2)
    sym = symmetric_pair(beam, 6)[1]
    X = 0.3 * np.random.default_rng(11).standard_normal((sym.basis.m, beam.n_dof))
    tau, Q, V, A = sym.states(sym.unknowns(X), 3.8)
    mirror = np.where(beam.lateral_dofs, -1.0, 1.0)
    assert (mirror > 0).any() == (model == "fem")

    def close(a, b):
        return np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(b))

    assert close(sample_residual(beam, Q, V, A, tau, mirror), sample_residual(beam, Q, V, A, tau))
    half, full = sample_tangents(beam, Q, V, A, tau, mirror), sample_tangents(beam, Q, V, A, tau)
    assert np.array_equal(half.rows, full.rows) and np.array_equal(half.cols, full.cols)
    assert all(close(getattr(half, k), getattr(full, k)) for k in ("K", "C", "M"))


def test_symmetric_solution_solves_the_full_problem_with_the_same_stability():
    """Parametric Duffing-Mathieu (F = 0, hardening, inside its tongue): Newton in the
    symmetric subspace converges to a period-2 orbit that solves the full problem (1e-10)
    and whose Hill multipliers, computed on the two uncoupled blocks, equal those of the
    full Hill matrix (1e-10)."""
    from tests.reference.oscillators import DuffingMathieu as Oscillator

    class Symmetric(Oscillator):
        lateral_dofs = np.array([True])

        def with_params(self, **changes):
            return Symmetric(self.params, **changes)

    system = Symmetric(DuffingParams(alpha=1.0, delta=0.3, zeta=0.02, Omega=2.1))
    full, sym = symmetric_pair(system, 9)
    X = np.zeros((sym.basis.m, 1))
    X[1, 0] = 0.8
    sol = sym.solve(sym.unknowns(X), 2.1)
    assert sol.success and np.max(np.abs(sym.coefficients(sol.x))) > 0.1  # not trivial
    x_full = full.unknowns(sym.coefficients(sol.x))
    assert np.max(np.abs(full.residual(x_full, 2.1))) < 1e-10
    a, b = sym.hill(sol.x, 2.1), full.hill(x_full, 2.1)
    assert np.max(np.abs(np.sort_complex(a.multipliers) - np.sort_complex(b.multipliers))) < 1e-10
    assert a.stable == b.stable


def test_odd_dofs_rejects_bad_values():
    system = DuffingMathieu(DUFFING)
    with pytest.raises(ValueError, match="odd_dofs"):
        HarmonicBalanceProblem(system, n_harmonics=3, p=2, odd_dofs=[1])
    with pytest.raises(ValueError, match="p = 2"):
        HarmonicBalanceProblem(system, n_harmonics=3, p=1, odd_dofs=np.array([True]))


def test_record_keeps_the_point_when_hill_fails(monkeypatch):
    """A converged point whose stability Hill's method cannot decide is recorded with
    stable None and the reason, its tip maxima intact (no exception into the
    continuation)."""
    problem = HarmonicBalanceProblem(DuffingMathieu(DUFFING), n_harmonics=3, p=1)
    X = np.zeros((problem.basis.m, 1))
    X[1, 0] = 0.5

    def fail(x, lam):
        raise ConvergenceFailure("Hill's method found no central eigenvalue")

    monkeypatch.setattr(problem, "hill", fail)
    rec = problem.record(problem.unknowns(X), 1.5)
    assert rec["stable"] is None and rec["stability"].startswith("unknown (Hill")
    assert math.isnan(rec["max_abs_multiplier"]) and rec["multipliers"].size == 0
    assert abs(rec["w_tip_max"] - 0.5) < 1e-12


def test_to_time_refuses_too_few_samples():
    """Fewer than 2H + 1 samples cannot hold the series: irfft would drop harmonics."""
    basis = FourierBasis(4, 20)
    with pytest.raises(ValueError, match="n_samples"):
        basis.to_time(np.ones((basis.m, 1)), 8)


def test_dof_harmonics_jacobian_exact_and_residual_a_projection():
    """Mixed FE beam (2 Reissner elements of order 2), theta at H = 3 and the centreline
    and resultants at 5 (fem.model harmonics_per_dof, default factor 1.5), symmetric
    subspace (through HarmonicBalanceProblem.of, one H for all with factor 1): the
    unknowns are exactly the coefficients within each DOF's harmonics, the residual is
    the full-basis residual's part on them (1e-12 relative), and the Jacobian equals
    central differences (1e-6 relative, as for the uniform sparse Jacobian)."""
    from fem.model import FEBeam
    from physics.case import Case

    beam = FEBeam(Case.paper(level=0.20, Omega=3.7), n_el=2, order=2, mixed=True)
    counts = beam.harmonics_per_dof(3)
    assert set(counts) == {3, 5}
    odd = beam.lateral_dofs
    full = HarmonicBalanceProblem(beam, n_harmonics=5, p=2, odd_dofs=odd)
    cut = HarmonicBalanceProblem(beam, n_harmonics=5, p=2, odd_dofs=odd, dof_harmonics=counts)
    per_dof = [(c + 1) // 2 * 2 if o else 1 + c // 2 * 2 for c, o in zip(counts, odd)]
    assert cut.n_unknowns == sum(per_dof) < full.n_unknowns
    assert HarmonicBalanceProblem.of(beam, 3, p=2, odd_dofs=odd).n_unknowns == cut.n_unknowns
    uniform = FEBeam(beam.params, n_el=2, order=2, mixed=True, centreline_harmonics=1)
    assert HarmonicBalanceProblem.of(uniform, 3, p=2).n_harmonics == 3
    X = 0.3 * np.random.default_rng(7).standard_normal((full.basis.m, beam.n_dof))
    X[:, beam.n_q :] = 0.0
    x = cut.unknowns(X)
    X_cut = cut.coefficients(x)
    harmonic = np.concatenate([[0], np.repeat(np.arange(1, 6), 2)])
    assert np.all(X_cut[harmonic[:, None] > counts[None, :]] == 0.0)
    R_full = full.residual(full.unknowns(X_cut), 3.7)
    inside = full.unknowns(cut.coefficients(np.arange(1, cut.n_unknowns + 1.0))) != 0.0
    assert np.max(np.abs(cut.residual(x, 3.7) - R_full[inside])) < 1e-12 * np.max(np.abs(R_full))
    Jd = cut.jacobian(x, 3.7)[0].toarray()
    assert np.max(np.abs(Jd - fd_jacobian(cut, x, 3.7, h=1e-7))) < 1e-6 * np.max(np.abs(Jd))


@pytest.mark.parametrize(
    "counts", [np.array([3.0]), np.array([0]), np.array([4]), np.array([3, 3])]
)
def test_dof_harmonics_rejects_bad_values(counts):
    """Non-integers, counts outside [1, H] and a wrong length name the parameter."""
    with pytest.raises(ValueError, match=r"dof_harmonics must be None or 1 integers in \[1, 3\]"):
        HarmonicBalanceProblem(DuffingMathieu(DUFFING), n_harmonics=3, p=1, dof_harmonics=counts)


@pytest.mark.parametrize("value", [0.5, 5.0, True, "1.5"])
def test_fe_centreline_harmonics_rejects_bad_values(value):
    from fem.model import FEBeam

    with pytest.raises(ValueError, match=r"centreline_harmonics must be a number in \[1, 4\]"):
        FEBeam(n_el=2, centreline_harmonics=value)


def test_per_dof_layout_too_many_harmonics_names_the_limit():
    """H = 150 with the centreline at 1.5 H exceeds the 200-harmonic basis: the error names
    n_harmonics and the largest H this model allows."""
    from fem.model import FEBeam

    with pytest.raises(ValueError, match=r"n_harmonics must be at most 133 for this model"):
        HarmonicBalanceProblem.of(FEBeam(n_el=1, mixed=True), 150)


@pytest.mark.slow
def test_modal_branch_at_015g_closes_at_the_upper_tongue_edge_with_chord_updates():
    """0.15 g, modal N = 20, H = 50 (the cross-check's H-check): the lateral branch
    returns to the upper tongue edge through one fold. With chord updates the step control
    must count them: counting Newton updates alone let every step grow, and this branch
    stepped over the branch point at the pitchfork vertex and ran back to the lower edge.
    The end is the upper edge located on the straight solution to 1e-6 (the vertex is
    ill-conditioned), and the fold equals that of Newton alone (max_chord = 0) to 1e-9."""
    import dataclasses

    from analysis.frc_hb import LATERAL_OPTIONS, frequency_response_hb
    from analysis.models import ModelSpec
    from physics.case import Case

    system = ModelSpec("modal", N=20).build(Case.paper(level=0.15), harmonic_balance=True)
    folds = []
    for options in (LATERAL_OPTIONS, dataclasses.replace(LATERAL_OPTIONS, max_chord=0)):
        frc = frequency_response_hb(system, n_harmonics=50, stability=False, options=options)
        assert frc.success, frc.message
        kinds = [sp.kind for sp in frc.branch.special_points]
        assert kinds == ["fold", "BP"]
        assert abs(frc.branch.special_points[-1].lam - frc.tongue_edges()[1]) < 1e-6
        folds.append(frc.branch.special_points[0].lam)
    assert abs(folds[0] - folds[1]) < 1e-9
