"""Free periodic orbits of conservative systems (solvers.autonomous,
solvers.shooting_autonomous, solvers.hb.autonomous) against the exact backbone of the
Duffing oscillator, with exact Jacobians, the unfolding parameter at zero and the energy
conserved along each orbit."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from scipy.special import ellipk

from analysis.backbone import free_case
from analysis.models import ModelSpec
from fem.statics import static_equilibrium
from physics.case import Case
from physics.errors import BadInput
from solvers.autonomous import conservative_stability
from solvers.continuation import continuation
from solvers.hb.autonomous import AutonomousHarmonicBalance
from solvers.linalg import to_dense
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.shooting_autonomous import AutonomousShootingProblem
from tests.reference.oscillators import DuffingMathieu

ALPHA = 1.0
#: The family from the linear limit to Omega = 1.5 (amplitude 1.31, alpha A^2 = 1.7: far
#: from the linear limit, the orbit's third harmonic 4 % of the first).
OPTIONS = ContinuationOptions(
    ds=0.05, ds_max=0.1, max_steps=200, lam_max=1.5, newton_tol=1e-12, residual_tol=1e-11, detect=()
)


class FreeDuffing(DuffingMathieu):
    """a + q + alpha q^3 = 0: undamped, unforced; its one DOF is mirror-odd (HB5)."""

    lateral_dofs = np.array([True])

    def with_params(self, **changes) -> "FreeDuffing":
        return FreeDuffing(self.params, **changes)


def free_duffing() -> FreeDuffing:
    return FreeDuffing(zeta=0.0, alpha=ALPHA, F=0.0, Omega=1.0)


def exact_frequency(A: float) -> float:
    """The Duffing backbone: q = A cn(omega t, k) with omega^2 = 1 + alpha A^2 and k^2 =
    alpha A^2 / (2 omega^2), whose period is 4 K(k) / omega."""
    w2 = 1.0 + ALPHA * A * A
    return math.pi * math.sqrt(w2) / (2.0 * ellipk(ALPHA * A * A / (2.0 * w2)))


@functools.lru_cache(maxsize=None)
def shooting_family(steps: int):
    problem = AutonomousShootingProblem(
        free_duffing(), [1.0], options=ShootingOptions(stages=3, steps_per_period=steps)
    )
    branch = continuation(
        problem, problem.guess([1e-3], [0.0]), 1.0, OPTIONS, tangent=np.array([1.0, 0.0, 0.0, 0.0])
    )
    assert branch.success, branch.message
    return branch, [abs(pt.x[0]) for pt in branch.points]


@functools.lru_cache(maxsize=None)
def hb_family(H: int):
    problem = AutonomousHarmonicBalance(free_duffing(), H, [1.0])
    X = np.zeros((problem.hb.basis.m, 1))
    dX = X.copy()
    X[1, 0], dX[1, 0] = 1e-3, 1.0
    branch = continuation(
        problem, problem.guess(X), 1.0, OPTIONS, tangent=np.append(problem.guess(dX), 0.0)
    )
    assert branch.success, branch.message
    # the phase condition puts a turning point at tau = 0: q(0) is the amplitude
    return branch, [abs(problem.states(pt.x, pt.lam)[1][0, 0]) for pt in branch.points]


def relative_errors(branch, amplitudes) -> np.ndarray:
    return np.array(
        [abs(pt.lam / exact_frequency(A) - 1.0) for pt, A in zip(branch.points, amplitudes)]
    )


def test_shooting_backbone_of_duffing_converges_at_order_2s_to_the_elliptic_one():
    """Gauss-Legendre s = 3 has order 6: the frequency error over the whole family falls
    by 2^6 = 64 (within 25 %) per doubling of the steps, and is below 1e-8 at 32 steps
    per period, 3e-10 at 64 (the measured 7.9e-9, 1.2e-10)."""
    worst = []
    for steps in (16, 32, 64):
        branch, amplitudes = shooting_family(steps)
        assert amplitudes[-1] > 1.3 and branch.points[-1].lam == pytest.approx(1.5)
        worst.append(relative_errors(branch, amplitudes).max())
    assert worst[1] < 1e-8 and worst[2] < 3e-10
    assert 48 < worst[0] / worst[1] < 80 and 48 < worst[1] / worst[2] < 80


def test_hb_backbone_of_duffing_converges_spectrally_to_the_elliptic_one():
    """Harmonic balance of the analytic orbit: the error falls geometrically in H (below
    1e-5 at H = 5, 1e-8 at H = 9, 1e-11 at H = 13; the measured 7.6e-6, 4.2e-9, 2.3e-12)."""
    bounds = {5: 1e-5, 9: 1e-8, 13: 1e-11}
    for H, bound in bounds.items():
        branch, amplitudes = hb_family(H)
        assert relative_errors(branch, amplitudes).max() < bound, H


@pytest.mark.parametrize("method", ["shooting", "hb"])
def test_unfolding_parameter_stays_zero_and_energy_is_conserved(method):
    """Periodic orbits of the unfolded system have eps = 0: the continuation finds it to
    round-off (shooting: to the stage Newton tolerance, 1e-12; harmonic balance: 1e-15).
    The energy along each orbit is constant to the discretisation's error: the
    Gauss-Legendre flow at 64 steps (order 6) to 1e-9 (the measured 1.9e-10),
    harmonic balance at H = 13 to 1e-9 (its truncation; the measured 2.6e-10)."""
    branch, _ = shooting_family(64) if method == "shooting" else hb_family(13)
    eps = np.array([pt.x[-1] for pt in branch.points])
    drift = np.array([pt.record["energy_drift"] for pt in branch.points])
    assert np.max(np.abs(eps)) < (1e-11 if method == "shooting" else 1e-15)
    assert np.max(drift) < 1e-9
    energies = [pt.record["energy"] for pt in branch.points]
    assert np.all(np.diff(energies) > 0)  # the family grows in energy


def fd_jacobian(problem, y, lam, h=1e-6):
    """Central differences of the residual in (y, lam)."""
    cols = []
    for k in range(y.size + 1):
        dy = np.zeros(y.size + 1)
        dy[k] = h
        up = problem.residual(y + dy[:-1], lam + dy[-1])
        down = problem.residual(y - dy[:-1], lam - dy[-1])
        cols.append((up - down) / (2 * h))
    return np.column_stack(cols)


def assert_exact_jacobian(problem, y, lam, rtol):
    J, dR = problem.jacobian(y, lam)
    exact = np.column_stack([to_dense(J), dR])
    fd = fd_jacobian(problem, y, lam)
    assert np.max(np.abs(exact - fd)) <= rtol * np.max(np.abs(exact))


def test_shooting_jacobian_with_period_eps_and_phase_rows_matches_fd():
    """d/d(q0, v0, eps, Omega) of (phi_T - x, c . v0) at eps != 0 on a 2-DOF modal beam,
    against central differences (their error, h^2 times the third derivative, ~1e-9
    of the largest entry)."""
    system = ModelSpec("modal", N=2).build(free_case(Case.paper()))
    c = system.mode_shape(0)
    problem = AutonomousShootingProblem(
        system, c, options=ShootingOptions(stages=2, steps_per_period=24)
    )
    y = np.concatenate([0.3 * c, [0.0, 0.05], [0.02]])
    assert_exact_jacobian(problem, y, 1.9, 1e-7)


@pytest.mark.parametrize("model", ["modal", "fem"])
def test_hb_jacobian_with_period_eps_and_phase_rows_matches_fd(model):
    """The same for harmonic balance, of the modal model (N = 2) and of the FE model
    (1 element of order 3, sparse) at an orbit with all harmonics excited, eps = 0.02."""
    spec = ModelSpec(model, N=2) if model == "modal" else ModelSpec("fem", n_el=1, order=3)
    system = spec.build(free_case(Case.paper()), harmonic_balance=True)
    q_eq = np.zeros(system.n_dof) if model == "modal" else static_equilibrium(system)
    rng = np.random.default_rng(3)
    problem = AutonomousHarmonicBalance(
        system, 3, rng.standard_normal(system.n_dof), reference=q_eq
    )
    X = np.zeros((problem.hb.basis.m, system.n_dof))
    X[0] = q_eq
    X[1:] = 0.02 * rng.standard_normal((problem.hb.basis.m - 1, system.n_dof))
    y = problem.guess(X)
    y[-1] = 0.02
    assert_exact_jacobian(problem, y, 1.8, 1e-7)


def test_damped_or_forced_systems_are_refused():
    """A free periodic orbit needs a conservative autonomous system: damping or forcing is
    BadInput naming both."""
    for kw in ({"zeta": 0.02, "F": 0.0}, {"zeta": 0.0, "F": 0.3}):
        system = FreeDuffing(alpha=ALPHA, Omega=1.0, **kw)
        with pytest.raises(BadInput, match="autonomous and undamped"):
            AutonomousShootingProblem(system, [1.0])
        with pytest.raises(BadInput, match="autonomous and undamped"):
            AutonomousHarmonicBalance(system, 3, [1.0])
    with pytest.raises(BadInput, match="phase_direction"):
        AutonomousShootingProblem(free_duffing(), [0.0])


def test_conservative_stability_sets_the_trivial_pair_aside():
    """Of multipliers (1 + 1e-7, 1 - 1e-7, e^{+-0.3i}) the pair at 1 is trivial (its
    error 1e-7), the rest on the unit circle: stable, the test prod (1 - mu) / (1 + |mu|)
    positive; a real pair (2, 1/2) makes the orbit unstable and the test negative."""
    rot = np.exp(0.3j)
    out = conservative_stability([1 + 1e-7, 1 - 1e-7, rot, rot.conjugate()], 2.0, 1e-6)
    assert out["stable"] and out["trivial_multiplier_error"] == pytest.approx(1e-7)
    assert out["floquet_test"] > 0 and out["nearest_one"] == pytest.approx(abs(rot - 1))
    out = conservative_stability([1.0, 1.0, 2.0, 0.5], 2.0, 1e-6)
    assert out["stability"] == "unstable" and out["floquet_test"] < 0


class Pendulum(FreeDuffing):
    """a + sin q = 0: a softening family, its nonlinearity not a polynomial (the
    harmonic balance samples it)."""

    def with_params(self, **changes) -> "Pendulum":
        return Pendulum(self.params, **changes)

    def residual(self, q, v, a, tau):
        return a + np.sin(q)

    def jacobians(self, q, v, a, tau):
        return np.array([[math.cos(q[0])]]), np.zeros((1, 1)), np.eye(1)

    def energy(self, q, v, tau=0.0):
        return 0.5 * v[0] ** 2 + 1.0 - math.cos(q[0])


def test_pendulum_backbone_matches_the_complete_elliptic_integral():
    """The pendulum's period 4 K(k), k = sin(A / 2), down to Omega = 0.8 (A = 1.8 rad):
    harmonic balance at H = 15 and shooting at 64 steps (order 6) within 1e-10 at every
    point (the measured 4.4e-12 and 5.1e-11)."""
    system = Pendulum(zeta=0.0, alpha=0.0, F=0.0, Omega=1.0)
    options = dataclasses.replace(OPTIONS, lam_max=math.inf, lam_min=0.8)

    def exact(A):
        return math.pi / (2.0 * ellipk(math.sin(A / 2.0) ** 2))

    hb = AutonomousHarmonicBalance(system, 15, [1.0])
    X = np.zeros((hb.hb.basis.m, 1))
    dX = X.copy()
    X[1, 0], dX[1, 0] = 1e-3, 1.0
    branch = continuation(hb, hb.guess(X), 1.0, options, tangent=np.append(hb.guess(dX), 0.0))
    assert branch.success and branch.points[-1].lam == pytest.approx(0.8)
    errors = [
        abs(pt.lam / exact(abs(hb.states(pt.x, pt.lam)[1][0, 0])) - 1.0) for pt in branch.points
    ]
    assert max(errors) < 1e-10
    shot = AutonomousShootingProblem(
        system, [1.0], options=ShootingOptions(stages=3, steps_per_period=64)
    )
    branch = continuation(
        shot, shot.guess([1e-3], [0.0]), 1.0, options, tangent=np.array([1.0, 0.0, 0.0, 0.0])
    )
    assert branch.success and branch.points[-1].lam == pytest.approx(0.8)
    assert max(abs(pt.lam / exact(abs(pt.x[0])) - 1.0) for pt in branch.points) < 1e-10
