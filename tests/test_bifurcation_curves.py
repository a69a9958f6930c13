"""Two-parameter continuation (solvers.bifurcation_curves): fold curves against a closed
form, tongues against linear Floquet edges, the derivatives of the minimally augmented
system against finite differences, and Neimark-Sacker detection on a periodic branch."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from solvers.bifurcation_curves import (
    SingularityCurve,
    TwoParameterFamily,
    continue_curve,
    points_at,
)
from solvers.continuation import continuation
from solvers.floquet import monodromy_linear, neimark_sacker_test, torus_pair
from solvers.hb import HarmonicBalanceProblem
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.shooting import ShootingProblem
from tests.reference.oscillators import DuffingMathieu

#: Forced Duffing a + 2 zeta v + q + alpha q^3 = F cos(Omega tau): k = 1, c = 2 zeta.
ZETA, ALPHA = 0.05, 1.0


def _duffing_hb_family(F=0.3, Omega=0.8):
    system = DuffingMathieu(zeta=ZETA, alpha=ALPHA, F=F, Omega=Omega)

    def build(s, parameter):
        return HarmonicBalanceProblem(s, 1, p=1, parameter=parameter)

    return system, TwoParameterFamily(build, system, "Omega", "F")


def _duffing_fold_F(Omega: float) -> list:
    """The first-harmonic (H = 1) fold amplitudes of the forced Duffing oscillator.

    With u = A^2, delta = k - Omega^2 and D = delta + 3/4 alpha u the response satisfies
    F^2 = u (D^2 + c^2 Omega^2); folds in Omega have d(F^2)/du = 0, i.e.
    27/16 alpha^2 u^2 + 3 alpha delta u + delta^2 + c^2 Omega^2 = 0 (real for
    delta^2 >= 3 c^2 Omega^2, the cusp at equality). Returns the F of both roots."""
    c, delta = 2 * ZETA, 1.0 - Omega**2
    disc = 9 * delta**2 - 6.75 * (delta**2 + c**2 * Omega**2)
    out = []
    for sign in (1, -1):
        u = (-3 * delta + sign * math.sqrt(max(disc, 0.0))) / (2 * 27 / 16 * ALPHA)
        out.append(math.sqrt(u * ((delta + 0.75 * ALPHA * u) ** 2 + c**2 * Omega**2)))
    return out


def _duffing_fold_curve():
    system, fam = _duffing_hb_family()
    problem = fam.problem("Omega", 0.3)
    start = problem.solve(np.zeros(problem.n_unknowns), 0.8).x
    branch = continuation(
        problem, start, 0.8, ContinuationOptions(ds=0.05, ds_max=0.1, lam_max=2.5, detect=("fold",))
    )
    fold = [sp for sp in branch.special_points if sp.kind == "fold"][0]
    curve = SingularityCurve(fam, "fold")
    return continue_curve(
        curve,
        fold.x,
        fold.lam,
        0.3,
        ContinuationOptions(
            ds=0.02, ds_max=0.1, lam_min=0.0, lam_max=0.4, newton_tol=1e-10, max_steps=200
        ),
    )


@pytest.fixture(scope="module")
def duffing_fold_curve():
    return _duffing_fold_curve()


def test_duffing_fold_curve_matches_first_harmonic_closed_form_and_its_cusp(duffing_fold_curve):
    """Harmonic balance with H = 1 is exactly the first-harmonic approximation (N = 5
    samples alias q^3 onto harmonics 2 and 3 only), so every point of the fold curve in
    (Omega, F) satisfies the closed form of :func:`_duffing_fold_F` to the Newton
    tolerance (observed 2e-11; bound 1e-8), both branches of it are traced from one
    start, and the cusp where they meet, Omega_c^2 - 1 = sqrt(3) c Omega_c, is located
    to 1e-8 (observed 5e-11) as the minimum of F: the cusp test w^T R_xx[v, v] changes
    sign next to it, and a cusp is a stationary point of the curve in the parameter
    plane, so the cusp is placed at the located minimum (one point, both kinds)."""
    result = duffing_fold_curve
    assert result.success and len(result.points) > 20
    errors = [min(abs(p["F"] - f) for f in _duffing_fold_F(p["Omega"])) for p in result.points]
    assert max(errors) < 1e-8
    c = 2 * ZETA
    Omega_c = (math.sqrt(3) * c + math.sqrt(3 * c**2 + 4)) / 2
    F_c = _duffing_fold_F(Omega_c)[0]
    kinds = {sp["kind"]: sp for sp in result.special_points}
    assert set(kinds) == {"cusp", "minimum"}
    for sp in kinds.values():
        assert sp["Omega"] == pytest.approx(Omega_c, abs=1e-8)
        assert sp["F"] == pytest.approx(F_c, abs=1e-8)
    assert (kinds["cusp"]["Omega"], kinds["cusp"]["F"]) == (
        kinds["minimum"]["Omega"],
        kinds["minimum"]["F"],
    )
    assert all(p["F"] > F_c - 1e-9 for p in result.points)


def test_fold_curve_jacobian_matches_finite_differences(duffing_fold_curve):
    """The Newton matrix of the minimally augmented fold system (MA3-MA4: exact problem
    Jacobians, second derivatives by central differences along the null vector) against
    central differences of the residual (MA2) itself at an off-curve point: agreement to
    1e-6 relative (the difference steps leave ~1e-9)."""
    result = duffing_fold_curve
    curve = result.problem
    X = result.branches[0].points[3].x + np.array([1e-3, -2e-3, 1e-3, 5e-3])
    mu = result.branches[0].points[3].lam + 1e-3
    J, J_mu = curve.jacobian(X, mu)
    h = 1e-6
    fd = np.column_stack(
        [
            (curve.residual(X + h * e, mu) - curve.residual(X - h * e, mu)) / (2 * h)
            for e in np.eye(X.size)
        ]
    )
    fd_mu = (curve.residual(X, mu + h) - curve.residual(X, mu - h)) / (2 * h)
    scale = np.max(np.abs(J))
    assert np.max(np.abs(J - fd)) < 1e-6 * scale
    assert np.max(np.abs(J_mu - fd_mu)) < 1e-6 * scale
    forward = SingularityCurve(curve.family, "fold", difference="forward", fd_step=1e-7)
    forward.b, forward.c = curve.b, curve.c
    assert np.max(np.abs(forward.jacobian(X, mu)[0] - fd)) < 1e-5 * scale


def _mathieu_pd_test(Omega, delta, zeta):
    K = lambda tau: np.array([[1.0 - delta * math.sin(Omega * tau)]])  # noqa: E731
    Phi = monodromy_linear(
        np.eye(1), np.array([[2 * zeta]]), K, 2 * math.pi / Omega, n_steps=64
    ).monodromy
    return float(np.linalg.det(np.eye(2) + Phi))


MATHIEU_ZETA = 0.02
MATHIEU_DELTAS = (0.1, 0.15)


@pytest.fixture(scope="module")
def mathieu_floquet():
    """The tongue edges of the damped Mathieu equation at MATHIEU_DELTAS (zeros of
    det(I + Phi), Magnus order 6 at 64 steps: ~1e-11, independent of shooting and harmonic
    balance) and its threshold (Omega, delta): the double zero, where det(I + Phi) and its
    Omega-derivative vanish."""
    zeta = MATHIEU_ZETA
    edges = {}
    for delta in MATHIEU_DELTAS:
        f = lambda Om, delta=delta: _mathieu_pd_test(Om, delta, zeta)  # noqa: E731
        centre = scipy.optimize.minimize_scalar(f, bounds=(1.95, 2.05), method="bounded").x
        edges[delta] = (
            scipy.optimize.brentq(f, 1.8, centre, xtol=1e-14),
            scipy.optimize.brentq(f, centre, 2.2, xtol=1e-14),
        )

    def double_zero(z):
        Om, delta = z
        h = 1e-5
        return [
            _mathieu_pd_test(Om, delta, zeta),
            (_mathieu_pd_test(Om + h, delta, zeta) - _mathieu_pd_test(Om - h, delta, zeta))
            / (2 * h),
        ]

    threshold = scipy.optimize.fsolve(double_zero, [2.0, 4 * zeta], xtol=1e-13)
    return edges, threshold


@pytest.mark.parametrize("kind", [pytest.param("PD", marks=pytest.mark.slow), "BP"])
def test_damped_mathieu_tongue_matches_floquet_edges_and_threshold(kind, mathieu_floquet):
    """Damped Mathieu a + 2 zeta v + (1 - delta sin Omega tau) q = 0 (zeta 0.02): the
    tongue continued in (Omega, delta) from its lower edge at delta = 0.15 down through
    its minimum and up the upper edge, as the PD curve of the trivial period-1 shooting
    orbit (Gauss-3, 32 steps) or as the BP curve of the trivial p = 2 harmonic-balance
    solution (H = 12), equals the Floquet edges at delta = 0.1 and 0.15 to 1e-8
    (observed 7e-11 for both), and its minimum equals the threshold to 1e-8 in delta and
    1e-6 in Omega (observed 2e-11 and 7e-11, the size of the reference's own error)."""
    edges, threshold = mathieu_floquet
    system = DuffingMathieu(zeta=MATHIEU_ZETA, delta=0.15, Omega=2.0)
    options = ShootingOptions(stages=3, steps_per_period=32)

    def build(s, parameter):
        if kind == "PD":
            return ShootingProblem(s, p=1, parameter=parameter, options=options)
        return HarmonicBalanceProblem(s, 12, p=2, parameter=parameter, odd_dofs=[True])

    fam = TwoParameterFamily(build, system, "Omega", "delta")
    curve = SingularityCurve(fam, kind, free=[])
    top = max(MATHIEU_DELTAS)
    result = continue_curve(
        curve,
        np.zeros(fam.n_unknowns),
        edges[top][0],
        top,
        ContinuationOptions(ds=0.02, ds_max=0.2, lam_min=0.0, lam_max=top, newton_tol=1e-11),
        directions=(-1,),
    )
    assert result.success
    for delta in MATHIEU_DELTAS:
        got = sorted(X[-1] for X in points_at(result, delta))
        assert np.max(np.abs(np.array(got) - edges[delta])) < 1e-8
    (minimum,) = result.special_points
    assert minimum["kind"] == "minimum"
    assert abs(minimum["delta"] - threshold[1]) < 1e-8
    assert abs(minimum["Omega"] - threshold[0]) < 1e-6


def test_neimark_sacker_located_where_a_complex_pair_leaves_the_unit_circle():
    """Forced linear oscillator a + 2 zeta v + q = F cos(Omega tau) continued in zeta
    from 0.05 to -0.05 at Omega = 1.3: its periodic response has the multipliers
    exp((-zeta +- i sqrt(1 - zeta^2)) T), T = 2 pi / Omega, so a complex pair crosses the
    unit circle exactly at zeta = 0 with angle +-T mod 2 pi. The NS test
    prod_{i<j} (mu_i mu_j - 1) changes sign there; located to 1e-9 in zeta with |mu| = 1
    to 1e-9 (observed 5e-13 and 2e-12). The branch has no fold, BP or PD."""
    system = DuffingMathieu(zeta=0.05, F=0.2, Omega=1.3)
    problem = ShootingProblem(
        system, p=1, parameter="zeta", options=ShootingOptions(stages=3, steps_per_period=32)
    )
    branch = continuation(
        problem,
        np.zeros(2),
        0.05,
        ContinuationOptions(
            ds=0.01,
            ds_max=0.02,
            lam_min=-0.05,
            lam_max=0.05,
            direction=-1,
            detect=("fold", "BP", "PD", "NS"),
        ),
    )
    assert branch.success
    (ns,) = branch.special_points
    assert ns.kind == "NS" and abs(ns.lam) < 1e-9
    mu = torus_pair(ns.record["multipliers"])
    assert abs(abs(mu) - 1.0) < 1e-9
    assert math.cos(np.angle(mu)) == pytest.approx(math.cos(2 * math.pi / 1.3), abs=1e-8)


def test_neimark_sacker_test_ignores_real_multipliers_and_flags_neutral_saddles():
    """The test is positive-weighted and real; it vanishes for a complex pair on the
    circle and for reciprocal real multipliers (a neutral saddle, which torus_pair
    rejects), and not at a multiplier -1 or +1 alone."""
    on_circle = np.array([np.exp(0.7j), np.exp(-0.7j), 0.3])
    assert abs(neimark_sacker_test(on_circle)) < 1e-15
    assert torus_pair(on_circle) == pytest.approx(np.exp(0.7j))
    saddle = np.array([2.0, 0.5, 0.1])
    assert abs(neimark_sacker_test(saddle)) < 1e-15 and torus_pair(saddle) is None
    assert abs(neimark_sacker_test(np.array([-1.0, 0.2, 0.1]))) > 1e-3
    inside, outside = (np.array([r * np.exp(0.7j), r * np.exp(-0.7j), 0.3]) for r in (0.9, 1.1))
    assert neimark_sacker_test(inside) * neimark_sacker_test(outside) < 0


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"kind": "hopf"}, "kind"),
        ({"kind": "BP"}, "singular block"),
        ({"free": []}, "singular block"),
        ({"fd_step": 0.1}, "fd_step"),
        ({"difference": "backward"}, "difference"),
        ({"free": [7]}, "free"),
    ],
)
def test_singularity_curve_rejects_bad_input(kw, message):
    _, fam = _duffing_hb_family()
    with pytest.raises(ValueError, match=message):
        SingularityCurve(fam, **kw)


def test_two_parameter_family_rejects_equal_or_unknown_parameters():
    system, fam = _duffing_hb_family()
    with pytest.raises(ValueError, match="differ"):
        TwoParameterFamily(fam.build, system, "F", "F")
    with pytest.raises(ValueError, match="field"):
        TwoParameterFamily(fam.build, system, "Omega", "level")
