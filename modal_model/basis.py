"""Galerkin basis Phi_k(S) = Delta_k'(S) / beta_k (paper Section 2, after Eq. 10).

Delta_k is the k-th clamped-free Euler-Bernoulli eigenfunction,
Delta = cosh(bS) - cos(bS) - sigma (sinh(bS) - sin(bS)), sigma = (cosh b + cos b)/(sinh b + sin b),
normalised so that int_0^1 Delta^2 dS = 1, and beta_k the k-th root of 1 + cos b cosh b = 0.
The textbook form cancels two exponentially large terms and loses every digit near k = 12;
here the growing exponentials are rewritten as exp(b (S - 1)), which never exceeds 1:

    Phi = sin(bS) + sigma cos(bS) + [(1 - sigma) e^{bS} - (1 + sigma) e^{-bS}] / 2,
    (1 - sigma) e^{bS} = 2 (sin b - cos b - e^{-b}) e^{b (S - 1)} / (1 - e^{-2b} + 2 sin b e^{-b}).

Phi_k(0) = 0 and Phi_k'(1) = 0 for every k; int Phi_j' Phi_k' = beta_k^2 delta_jk.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.optimize

from physics.errors import BadInput

MAX_MODES = 20


def _frequency_function(beta: float) -> float:
    """cos(b) + 1/cosh(b): the clamped-free equation 1 + cos b cosh b = 0 divided by cosh b."""
    return math.cos(beta) + 1.0 / math.cosh(beta)


@functools.lru_cache(maxsize=None)
def beta_roots(n_modes: int) -> np.ndarray:
    """The first ``n_modes`` roots of 1 + cos(beta) cosh(beta) = 0, to machine precision."""
    if not (isinstance(n_modes, int) and 1 <= n_modes <= 4 * MAX_MODES):
        raise BadInput(f"n_modes must be an integer in [1, {4 * MAX_MODES}], got {n_modes!r}")
    roots = []
    for k in range(1, n_modes + 1):
        centre = (k - 0.5) * math.pi
        root = scipy.optimize.brentq(
            _frequency_function,
            centre - 0.5,
            centre + 0.5,
            xtol=1e-15,
            rtol=4 * np.finfo(float).eps,
            maxiter=200,
        )
        roots.append(root)
    out = np.array(roots)
    out.setflags(write=False)
    return out


def _sigma_terms(beta: np.ndarray):
    em = np.exp(-beta)
    den = 1.0 - em**2 + 2.0 * np.sin(beta) * em
    sigma = (1.0 + em**2 + 2.0 * np.cos(beta) * em) / den
    growth = 2.0 * (np.sin(beta) - np.cos(beta) - em) / den
    return sigma, growth


def phi(S: np.ndarray, n_modes: int, derivative: int = 0) -> np.ndarray:
    """Phi_k^(d)(S) for k = 1..n_modes, shape (len(S), n_modes); derivative d in 0, 1, 2."""
    if derivative not in (0, 1, 2):
        raise BadInput(f"derivative must be 0, 1 or 2, got {derivative!r}")
    S = np.asarray(S, dtype=float)[:, None]
    beta = beta_roots(n_modes)[None, :]
    sigma, growth = _sigma_terms(beta)
    bS = beta * S
    A = growth * np.exp(beta * (S - 1.0))  # (1 - sigma) e^{bS}
    B = (1.0 + sigma) * np.exp(-bS)  # (1 + sigma) e^{-bS}
    sin, cos = np.sin(bS), np.cos(bS)
    if derivative == 0:
        return sin + sigma * cos + 0.5 * (A - B)
    if derivative == 1:
        return beta * (cos - sigma * sin + 0.5 * (A + B))
    return beta**2 * (-sin - sigma * cos + 0.5 * (A - B))


def delta(S: np.ndarray, n_modes: int) -> np.ndarray:
    """Delta_k(S), the clamped-free eigenfunctions (unit L2 norm), shape (len(S), n_modes)."""
    S = np.asarray(S, dtype=float)[:, None]
    beta = beta_roots(n_modes)[None, :]
    sigma, growth = _sigma_terms(beta)
    bS = beta * S
    A = growth * np.exp(beta * (S - 1.0))
    B = (1.0 + sigma) * np.exp(-bS)
    # cosh - sigma sinh = [(1 - sigma) e^{bS} + (1 + sigma) e^{-bS}] / 2
    return 0.5 * (A + B) - np.cos(bS) + sigma * np.sin(bS)
