"""Spectral quadrature on S in [0, 1]: Chebyshev-Lobatto nodes, Clenshaw-Curtis weights and
the cumulative integration matrix for the nested integrals of Eq. (11).

``C @ f`` gives int_0^{S_i} f(zeta) d zeta of the polynomial interpolant of f at the nodes
(exact for polynomials of degree < n); the last row of C is the Clenshaw-Curtis weight vector,
since the last node is S = 1. The same interpolant is evaluated between the nodes with the
closed-form barycentric weights of :func:`barycentric_weights`.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev

from physics.errors import BadInput


@functools.lru_cache(maxsize=None)
def chebyshev_grid(n: int):
    """Nodes S (n,), increasing from 0 to 1, weights w (n,) and cumulative matrix C (n, n)."""
    if not (isinstance(n, int) and 4 <= n <= 1024):
        raise BadInput(f"n_quad must be an integer in [4, 1024], got {n!r}")
    t = -np.cos(np.pi * np.arange(n) / (n - 1))  # Lobatto nodes on [-1, 1], increasing
    V = chebyshev.chebvander(t, n - 1)  # V[i, k] = T_k(t_i)
    # Antiderivatives of T_k from -1 (the columns of the identity's coefficients, all at
    # once), evaluated at the nodes; factor 1/2 maps [-1, 1] to [0, 1].
    Vint = chebyshev.chebval(t, chebyshev.chebint(np.eye(n), lbnd=-1.0)).T
    C = 0.5 * np.linalg.solve(V.T, Vint.T).T  # C = Vint V^{-1} / 2
    S = 0.5 * (t + 1.0)
    S[0], S[-1] = 0.0, 1.0
    w = C[-1].copy()
    for arr in (S, w, C):
        arr.setflags(write=False)
    return S, w, C


def barycentric_weights(n: int) -> np.ndarray:
    """The barycentric interpolation weights of the n nodes of :func:`chebyshev_grid`:
    (-1)^j, halved at both ends, the closed form for Chebyshev-Lobatto points (Berrut &
    Trefethen 2004, Barycentric Lagrange Interpolation, section 5). Given explicitly, they
    make the interpolant the same at every call, where weights computed from the nodes
    depend on a random ordering of them."""
    weights = (-1.0) ** np.arange(n)
    weights[[0, -1]] *= 0.5
    return weights
