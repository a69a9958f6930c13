"""Floquet multipliers, stability, bifurcation test functions and linear Floquet analysis.

For a T-periodic orbit y*(tau) of y' = F(y, tau), the monodromy matrix Phi = dy(T)/dy(0)
(the state-transition matrix of the variational equation over one period) has the
Floquet multipliers mu_i as eigenvalues and the exponents lambda_i = log(mu_i) / T. The
orbit is asymptotically stable when every |mu_i| < 1. A real multiplier leaving the
unit circle through +1 marks a fold or branch point, one through -1 a period doubling.

:func:`monodromy_linear` computes Phi for linear periodic systems
M a + C v + K(tau) q = 0 (for example a model linearised about psi = 0) with a
fourth-order Magnus integrator (Blanes, Casas, Oteo & Ros, Phys. Rep. 470, 2009, Eq. 4.9)
and one Richardson extrapolation; it shares no code with the shooting integrator, so the
two check each other.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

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
    """"stable" if max |mu| < 1 - tol, "unstable" if max |mu| > 1 + tol, else "marginal"."""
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


def monodromy_linear(M: np.ndarray, C: np.ndarray, K_of_tau, period: float,
                     tau0: float = 0.0, n_steps: int = 256) -> LinearFloquet:
    """Monodromy matrix of the linear periodic system M a + C v + K(tau) q = 0.

    First-order form y = (q, v), y' = A(tau) y with
    A = [[0, I], [-M^-1 K(tau), -M^-1 C]]. Each step of size h applies the fourth-order
    Magnus exponential exp(h/2 (A1 + A2) + sqrt(3)/12 h^2 [A2, A1]), A1, A2 at the two
    Gauss points (Blanes et al. 2009, Eq. 4.9); it is time-symmetric, so its error
    expands in h^4, h^6, ... and the Richardson combination (16 Phi_h - Phi_2h) / 15 of
    the n_steps and n_steps / 2 results is of order 6. Exponentials integrate the stiff,
    strongly damped modes without the spurious |R(z)| -> 1 of A-stable Runge-Kutta
    methods.

    Parameters
    ----------
    M, C : (n, n) constant mass and damping matrices (dense).
    K_of_tau : callable tau -> (n, n) stiffness, periodic with ``period``.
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
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 4 \
            or n_steps % 2:
        raise ValueError(f"n_steps must be an even integer >= 4, got {n_steps!r}")
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise ValueError(f"period must be a finite number > 0, got {period!r}")
    M = np.atleast_2d(np.asarray(M, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    M_inv = np.linalg.inv(M)
    n = M.shape[0]

    def A_of(tau):
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -M_inv @ np.atleast_2d(K_of_tau(tau))
        A[n:, n:] = -M_inv @ C
        return A

    fine = _magnus_monodromy(A_of, tau0, period, n_steps)
    coarse = _magnus_monodromy(A_of, tau0, period, n_steps // 2)
    mu_fine = multipliers(fine)
    error = multiplier_distance(mu_fine, multipliers(coarse)) / 15.0
    extrapolated = fine + (fine - coarse) / 15.0
    return LinearFloquet(extrapolated, multipliers(extrapolated), error, float(period),
                         n_steps)


def _magnus_monodromy(A_of, tau0: float, period: float, n_steps: int) -> np.ndarray:
    """Product of fourth-order Magnus step exponentials over one period."""
    h = period / n_steps
    c1, c2 = 0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0
    Phi = np.eye(A_of(tau0).shape[0])
    for k in range(n_steps):
        tau = tau0 + k * h
        A1, A2 = A_of(tau + c1 * h), A_of(tau + c2 * h)
        Omega4 = 0.5 * h * (A1 + A2) + math.sqrt(3.0) / 12.0 * h * h * (A2 @ A1 - A1 @ A2)
        Phi = scipy.linalg.expm(Omega4) @ Phi
    return Phi
