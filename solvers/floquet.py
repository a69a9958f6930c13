"""Floquet multipliers, stability, bifurcation test functions and linear Floquet analysis.

For a T-periodic orbit y*(tau) of y' = F(y, tau), the monodromy matrix Phi = dy(T)/dy(0)
(the state-transition matrix of the variational equation over one period) has the
Floquet multipliers mu_i as eigenvalues and the exponents lambda_i = log(mu_i) / T. The
orbit is asymptotically stable when every |mu_i| < 1. A real multiplier leaving the
unit circle through +1 marks a fold or branch point, one through -1 a period doubling.

:func:`monodromy_linear` computes Phi for linear periodic systems
M a + C v + K(tau) q = 0 (for example a model linearised about its straight equilibrium)
with a fourth-order Magnus integrator (Blanes, Casas, Oteo & Ros, Phys. Rep. 470, 2009,
Eq. 4.9) and one Richardson extrapolation; it shares no code with the shooting integrator,
so the two check each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from physics.errors import BadInput

#: Default distance from the unit circle within which stability is undecided: the
#: shooting multipliers are accurate to about 1e-8 at the default discretisation
#: (tests/test_shooting.py), and a multiplier this close to the circle belongs to a
#: point within about 1e-6 / |d mu / d lam| of a bifurcation.
STABILITY_TOL = 1e-6


def multipliers(monodromy: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus.

    Parameters
    ----------
    monodromy : (n, n) array.

    Returns
    -------
    (n,) complex array; conjugate pairs are adjacent, the one with Im > 0 first.
    """
    mu = np.linalg.eigvals(np.asarray(monodromy, dtype=float)).astype(complex)
    order = np.lexsort((-mu.imag, -np.round(np.abs(mu), 12)))
    return mu[order]


def floquet_exponents(mu: np.ndarray, period: float) -> np.ndarray:
    """lambda_i = log(mu_i) / T (principal branch of the complex logarithm)."""
    return np.log(np.asarray(mu, dtype=complex)) / period


def classify(mu: np.ndarray, tol: float = STABILITY_TOL) -> str:
    """ "stable" if max |mu| < 1 - tol, "unstable" if max |mu| > 1 + tol, else "marginal"."""
    radius = float(np.max(np.abs(mu)))
    if radius < 1.0 - tol:
        return "stable"
    if radius > 1.0 + tol:
        return "unstable"
    return "marginal"


def nearest_multiplier(mu: np.ndarray, target: float) -> tuple[int, complex]:
    """Index and value of the multiplier nearest ``target`` (for example -1 or +1)."""
    mu = np.asarray(mu, dtype=complex)
    index = int(np.argmin(np.abs(mu - target)))
    return index, complex(mu[index])


def period_doubling_test(mu: np.ndarray) -> float:
    """Re prod_i (1 + mu_i) = det(I + Phi): changes sign exactly when a real multiplier
    crosses -1 (complex pairs contribute |1 + mu|^2 > 0)."""
    return float(np.real(np.prod(1.0 + np.asarray(mu, dtype=complex))))


def neimark_sacker_test(mu: np.ndarray) -> float:
    """Re prod_{i<j} (mu_i mu_j - 1) / (1 + |mu_i mu_j|), the determinant of the
    bialternate product Phi (.) Phi - I up to positive factors (Govaerts 2000, Sect. 4.4;
    Kuznetsov, Sect. 10.3): real, and zero when a complex pair crosses the unit circle
    (mu_i mu_j = |mu_i|^2 = 1) or two real multipliers have mu_i mu_j = 1 (a neutral
    saddle, see :func:`torus_pair`). The weights keep the product of many factors finite."""
    mu = np.asarray(mu, dtype=complex)
    i, j = np.triu_indices(mu.size, 1)
    products = mu[i] * mu[j]
    return float(np.real(np.prod((products - 1.0) / (1.0 + np.abs(products)))))


def torus_pair(mu: np.ndarray, tol: float = 1e-3):
    """The complex multiplier (Im > 0) nearest the unit circle when it lies within tol of
    it (a Neimark-Sacker pair), else None."""
    mu = np.asarray(mu, dtype=complex)
    pairs = mu[mu.imag > tol]
    if pairs.size == 0:
        return None
    nearest = pairs[np.argmin(np.abs(np.abs(pairs) - 1.0))]
    return complex(nearest) if abs(abs(nearest) - 1.0) <= tol else None


def multiplier_distance(mu_a: np.ndarray, mu_b: np.ndarray) -> float:
    """Largest |mu_a - mu_b| over the best one-to-one pairing of two multiplier sets."""
    mu_a, mu_b = np.asarray(mu_a, dtype=complex), np.asarray(mu_b, dtype=complex)
    cost = np.abs(mu_a[:, None] - mu_b[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols]))


@dataclass(frozen=True)
class LinearFloquet:
    """Result of :func:`monodromy_linear`.

    monodromy : (2n, 2n) for the state (q, v).
    multipliers : (2n,) sorted by decreasing modulus.
    error_estimate : max change of the multipliers between n_steps / 2 and n_steps
        Magnus steps, divided by 15 (the error of the unextrapolated fine result; the
        extrapolated one is more accurate still).
    """

    monodromy: np.ndarray
    multipliers: np.ndarray
    error_estimate: float
    period: float
    n_steps: int

    @property
    def stability(self) -> str:
        return classify(self.multipliers)


@dataclass(frozen=True)
class ParametricStiffness:
    """K(tau) = K0 + sin(Omega tau) K1, the stiffness of a parametrically excited system
    (for example Eq. 10 linearised about the straight equilibrium). Callable like any
    ``K_of_tau``; given to :func:`monodromy_linear` it lets the Magnus exponents be formed
    from three constant matrices, since then
    [A(t2), A(t1)] = (sin Omega t1 - sin Omega t2) [A0, B]."""

    K0: np.ndarray
    K1: np.ndarray
    Omega: float

    def __call__(self, tau: float) -> np.ndarray:
        return self.K0 + math.sin(self.Omega * tau) * self.K1


def monodromy_linear(
    M: np.ndarray, C: np.ndarray, K_of_tau, period: float, tau0: float = 0.0, n_steps: int = 256
) -> LinearFloquet:
    """Monodromy matrix of the linear periodic system M a + C v + K(tau) q = 0.

    First-order form y = (q, v), y' = A(tau) y with
    A = [[0, I], [-M^-1 K(tau), -M^-1 C]]. Each step of size h applies the fourth-order
    Magnus exponential exp(h/2 (A1 + A2) + sqrt(3)/12 h^2 [A2, A1]), A1, A2 at the two
    Gauss points (Blanes et al. 2009, Eq. 4.9); it is time-symmetric, so its error
    expands in h^4, h^6, ... and the Richardson combination (16 Phi_h - Phi_2h) / 15 of
    the n_steps and n_steps / 2 results is of order 6. Exponentials integrate the stiff,
    strongly damped modes without the spurious |R(z)| -> 1 of A-stable Runge-Kutta
    methods. The step exponentials of a period are evaluated as one stack.

    Parameters
    ----------
    M, C : (n, n) constant mass and damping matrices (dense).
    K_of_tau : callable tau -> (n, n) stiffness, periodic with ``period``; a
        :class:`ParametricStiffness` is evaluated from its constant parts.
    period : T > 0, the period over which the state is transported.
    tau0 : start of the period.
    n_steps : Magnus steps over T (even, >= 4).

    Returns
    -------
    LinearFloquet

    Examples
    --------
    Damped Mathieu equation a + 2 zeta v + (1 - delta sin(2 tau)) q = 0 over T = pi:

    >>> import numpy as np
    >>> res = monodromy_linear(np.eye(1), np.array([[0.04]]),
    ...                        lambda t: np.array([[1 - 0.1 * np.sin(2 * t)]]), np.pi)
    >>> bool(abs(np.linalg.det(res.monodromy) - np.exp(-0.04 * np.pi)) < 1e-12)
    True
    """
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 4 or n_steps % 2:
        raise BadInput(f"n_steps must be an even integer >= 4, got {n_steps!r}")
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise BadInput(f"period must be a finite number > 0, got {period!r}")
    M = np.atleast_2d(np.asarray(M, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    M_inv = np.linalg.inv(M)
    n = M.shape[0]

    def first_order(K, damped=True):
        """[[0, I], [-M^-1 K, -M^-1 C]], or [[0, 0], [-M^-1 K, 0]] for a stiffness part."""
        A = np.zeros((2 * n, 2 * n))
        if damped:
            A[:n, n:] = np.eye(n)
            A[n:, n:] = -M_inv @ C
        A[n:, :n] = -M_inv @ np.atleast_2d(K)
        return A

    if isinstance(K_of_tau, ParametricStiffness):
        exponents = _parametric_exponents(
            first_order(K_of_tau.K0), first_order(K_of_tau.K1, damped=False), K_of_tau.Omega
        )
    else:
        exponents = _generic_exponents(lambda tau: first_order(K_of_tau(tau)))
    fine = _magnus_monodromy(exponents(tau0, period, n_steps))
    coarse = _magnus_monodromy(exponents(tau0, period, n_steps // 2))
    mu_fine = multipliers(fine)
    error = multiplier_distance(mu_fine, multipliers(coarse)) / 15.0
    extrapolated = fine + (fine - coarse) / 15.0
    return LinearFloquet(extrapolated, multipliers(extrapolated), error, float(period), n_steps)


_GAUSS = np.array([0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0])
_COMMUTATOR = math.sqrt(3.0) / 12.0


def _gauss_times(tau0: float, period: float, n_steps: int):
    """(h, (n_steps, 2) Gauss-point times) of n_steps equal steps over one period."""
    h = period / n_steps
    return h, tau0 + h * (np.arange(n_steps)[:, None] + _GAUSS[None, :])


def _generic_exponents(A_of):
    """Magnus exponents of every step, A(tau) evaluated at the Gauss points."""

    def exponents(tau0, period, n_steps):
        h, taus = _gauss_times(tau0, period, n_steps)
        A1 = np.array([A_of(t) for t in taus[:, 0]])
        A2 = np.array([A_of(t) for t in taus[:, 1]])
        return 0.5 * h * (A1 + A2) + _COMMUTATOR * h * h * (A2 @ A1 - A1 @ A2)

    return exponents


def _parametric_exponents(A0, B, Omega):
    """Magnus exponents of every step for A(tau) = A0 + sin(Omega tau) B."""
    commutator = A0 @ B - B @ A0

    def exponents(tau0, period, n_steps):
        h, taus = _gauss_times(tau0, period, n_steps)
        s1, s2 = np.sin(Omega * taus[:, 0]), np.sin(Omega * taus[:, 1])
        return (
            h * A0[None]
            + (0.5 * h * (s1 + s2))[:, None, None] * B[None]
            + (_COMMUTATOR * h * h * (s1 - s2))[:, None, None] * commutator[None]
        )

    return exponents


def _magnus_monodromy(exponents: np.ndarray) -> np.ndarray:
    """Product of the step exponentials exp(exponents[k]), the first step rightmost."""
    steps = scipy.linalg.expm(exponents)
    Phi = steps[0]
    for E in steps[1:]:
        Phi = E @ Phi
    return Phi
