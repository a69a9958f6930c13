"""Hill's method (solvers/hill.py) against monodromy matrices and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from solvers.hb import HarmonicBalanceProblem
from solvers.hill import HillOptions, hill_floquet, spectral_centroids
from tests.reference.oscillators import DuffingMathieu, DuffingParams, Mathieu2DOF


def monodromy_multipliers(matrices, n: int, period: float) -> np.ndarray:
    """Eigenvalues of the monodromy matrix of M y'' + C y' + K y = 0 over ``period``,
    ``matrices(tau) -> (K, C, M)``: DOP853 on the first-order form, rtol 1e-12."""

    def rhs(tau, y):
        K, C, M = matrices(tau)
        Y = y.reshape(2 * n, 2 * n)
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        return (A @ Y).ravel()

    out = scipy.integrate.solve_ivp(
        rhs, (0.0, period), np.eye(2 * n).ravel(), method="DOP853", rtol=1e-12, atol=1e-14
    )
    return np.linalg.eigvals(out.y[:, -1].reshape(2 * n, 2 * n))


def assert_same_multipliers(a, b, tol):
    """Each multiplier of a matched to its own nearest in b (optimal assignment)."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    assert len(a) == len(b) and np.max(cost[rows, cols]) < tol, (a, b)


def trivial_hill(system, Omega, p, H=12, **hill):
    problem = HarmonicBalanceProblem(system, n_harmonics=H, p=p, hill=HillOptions(**hill))
    return problem, problem.hill(np.zeros(problem.n_unknowns), Omega)


@pytest.mark.parametrize("Omega", [1.9, 2.0, 2.3])
@pytest.mark.parametrize("p", [1, 2])
def test_hill_damped_mathieu_matches_monodromy(Omega, p):
    """Damped Mathieu (zeta = 0.02, delta = 0.3) inside (Omega = 1.9, 2.0: a real multiplier
    beyond -1 per forcing period) and outside (2.3) its first tongue, over one (p = 1)
    and two (p = 2) forcing periods: Hill's selected multipliers (H = 12) equal the
    eigenvalues of the DOP853 monodromy matrix to 1e-8 (both are converged far below:
    Hill's error decays geometrically in H), and so does the stability flag."""
    system = DuffingMathieu(DuffingParams(delta=0.3, zeta=0.02, Omega=Omega))
    problem, hill = trivial_hill(system, Omega, p)
    ref = monodromy_multipliers(
        lambda t: system.jacobians(np.zeros(1), 0, 0, t), 1, problem.period(Omega)
    )
    assert_same_multipliers(hill.multipliers, ref, 1e-8)
    assert hill.stable == bool(np.max(np.abs(ref)) < 1.0)
    assert np.all(np.abs(hill.centroids) <= 0.5 + 1e-9)


def test_hill_liouville_and_constant_coefficient_closed_forms():
    """Closed forms: (i) delta = 0 gives lambda = -zeta omega0 +- i omega0 sqrt(1 - zeta^2)
    exactly (1e-12); (ii) for any delta the product of the two multipliers is
    exp(-2 zeta omega0 T) (Liouville), 1e-10."""
    system = DuffingMathieu(DuffingParams(delta=0.0, zeta=0.05, Omega=2.0))
    _, hill = trivial_hill(system, 2.0, 2)
    exact = -0.05 + 1j * np.sqrt(1 - 0.05**2) * np.array([1.0, -1.0])
    # the selected copy is the one centred on harmonic 0, i.e. Im lambda = +-omega0
    assert_same_multipliers(hill.exponents, exact, 1e-12)
    for delta in (0.2, 0.6):
        system = DuffingMathieu(DuffingParams(delta=delta, zeta=0.05, Omega=2.0))
        problem, hill = trivial_hill(system, 2.0, 2, H=16)
        assert abs(np.prod(hill.multipliers) - np.exp(-0.1 * problem.period(2.0))) < 1e-10


def test_hill_coupled_mathieu_2dof_matches_monodromy():
    """Two coupled damped Mathieu oscillators (tests/reference Mathieu2DOF) at Omega = 2.0,
    p = 2: four multipliers, one unstable, equal to the monodromy's to 1e-8; the sparse
    path (ARPACK shift-invert, 12 eigenvalues) gives the same largest modulus (1e-9)."""
    system = Mathieu2DOF()
    problem, hill = trivial_hill(system, 2.0, 2, H=15)
    ref = monodromy_multipliers(
        lambda t: system.jacobians(None, None, None, t), 2, problem.period(2.0)
    )
    assert_same_multipliers(hill.multipliers, ref, 1e-8)
    assert not hill.stable
    _, sparse = trivial_hill(system, 2.0, 2, H=15, method="sparse", n_eigs=12)
    assert sparse.method == "sparse"
    assert abs(sparse.max_abs_multiplier - np.max(np.abs(ref))) < 1e-9


def duffing_orbits():
    """The three coexisting H = 20 orbits of the forced Duffing oscillator of test_hb."""
    from tests.test_hb import DUFFING, duffing_h1_coefficients, h1_guess

    system = DuffingMathieu(DUFFING)
    problem = HarmonicBalanceProblem(system, n_harmonics=20, p=1)
    sols = [problem.solve(h1_guess(problem, AB), 1.5) for AB in duffing_h1_coefficients(DUFFING)]
    assert all(s.success for s in sols)
    return system, problem, [s.x for s in sols]


def test_hill_forced_duffing_branches_match_variational_monodromy():
    """Lower, middle and upper Duffing orbits at Omega = 1.5: Hill's multipliers equal those
    of the monodromy of the variational equation y'' + 2 zeta y' + (1 + 3 q(tau)^2) y = 0
    along the HB orbit (DOP853, rtol 1e-12) to 1e-7; the middle (saddle) orbit is the
    only unstable one, with a real multiplier > 1."""
    system, problem, xs = duffing_orbits()
    flags = []
    for x in xs:
        hill = problem.hill(x, 1.5)
        X = problem.coefficients(x)

        def matrices(tau, X=X):
            q = problem.basis.evaluate(X, problem.frequency(1.5) * tau)
            return system.jacobians(q, np.zeros(1), np.zeros(1), tau)

        ref = monodromy_multipliers(matrices, 1, problem.period(1.5))
        assert_same_multipliers(hill.multipliers, ref, 1e-7)
        flags.append(hill.stable)
    assert flags == [True, False, True]


def test_hill_centroid_shifts_by_one_per_harmonic():
    """The spectral centroid of p(t) exp(i k w t) is that of p plus k (exact for p that
    stays inside the truncation), the property the copy selection rests on."""
    H, n_dof = 6, 2
    rng = np.random.default_rng(5)
    e = np.zeros((2 * H + 1, n_dof), dtype=complex)  # complex exponential coefs
    e[H - 1 : H + 2] = rng.standard_normal((3, n_dof)) + 1j * rng.standard_normal((3, n_dof))

    def real_basis(e):
        P = np.zeros((2 * H + 1, n_dof), dtype=complex)
        P[0] = e[H]
        P[1::2] = e[H + 1 :] + e[H - 1 :: -1]  # cos: p_k + p_-k
        P[2::2] = 1j * (e[H + 1 :] - e[H - 1 :: -1])  # sin: i (p_k - p_-k)
        return P.T.reshape(-1, 1)  # DOF-major

    c0 = spectral_centroids(real_basis(e), n_dof, H)[0]
    for k in (1, 2, -3):
        shifted = np.roll(e, k, axis=0)
        assert abs(spectral_centroids(real_basis(shifted), n_dof, H)[0] - (c0 + k)) < 1e-13


def test_hill_rejects_bad_shapes_and_options():
    with pytest.raises(ValueError, match="mask"):
        hill_floquet([(np.eye(3), np.eye(3), np.eye(3), None)], n_dof=1, n_harmonics=2, omega=1.0)
    for kw, name in [
        ({"method": "qr"}, "method"),
        ({"n_eigs": 0}, "n_eigs"),
        ({"stability_tol": -1.0}, "stability_tol"),
        ({"dense_max": 1}, "dense_max"),
    ]:
        with pytest.raises(ValueError, match=name):
            HillOptions(**kw)


def test_hill_on_modal_beam_orbits_matches_the_shooting_monodromy():
    """The 0.20 g modal branch (N = 3) by harmonic balance (H = 24, symmetric subspace):
    at a stable point of the upper branch and an unstable point of the lower one, the
    shooting orbit (Gauss-Legendre, 64 steps per forcing period, exact monodromy)
    started from the HB state converges next to it (1e-4), and Hill's dominant
    multipliers equal the monodromy's to 1e-6, with the same stability flag."""
    from analysis.frc_hb import branch_problem, frequency_response_hb
    from modal_model.model import ModalBeam
    from physics.case import Case
    from solvers.options import ShootingOptions
    from solvers.shooting import ShootingProblem

    beam = ModalBeam(Case.paper(level=0.20), 3)
    frc = frequency_response_hb(beam, n_harmonics=24)
    assert frc.success
    problem = branch_problem(beam, 24)
    shooting = ShootingProblem(beam, p=2, options=ShootingOptions(stages=3, steps_per_period=64))
    points = frc.branch.points
    i_fold = int(np.argmax(frc.branch.lam))
    middle = 0.5 * (points[i_fold].lam + points[-1].lam)  # of the lower branch
    lower = min(points[i_fold + 1 :], key=lambda pt: abs(pt.lam - middle))
    for pt in (points[i_fold // 2], lower):
        _, Q, V = problem.orbit(pt.x, pt.lam)
        x = np.concatenate([Q[:, 0], V[:, 0]])
        sol = scipy.optimize.root(
            lambda y: shooting.residual(y, pt.lam),
            x,
            jac=lambda y: shooting.jacobian(y, pt.lam)[0],
            tol=1e-13,
        )
        assert sol.success and np.max(np.abs(sol.x - x)) < 1e-4
        rec = shooting.record(sol.x, pt.lam)
        hill = np.asarray(problem.hill(pt.x, pt.lam).multipliers)  # the record may be bracketed
        dominant = lambda mu: mu[np.argsort(-np.abs(mu))][:2]  # noqa: E731
        assert (
            np.max(
                np.abs(
                    np.sort_complex(dominant(hill)) - np.sort_complex(dominant(rec["multipliers"]))
                )
            )
            < 1e-6
        )
        assert pt.record["stable"] == rec["stable"]
