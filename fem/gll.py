"""Lagrange interpolation on Gauss-Lobatto-Legendre nodes and Gauss quadrature on [0, 1].

The order-p element of fem.elements.reissner interpolates u, w and theta with the p + 1
Lagrange polynomials l_i of the Gauss-Lobatto-Legendre (GLL) nodes: the two ends and the
p - 1 roots of P_p' (Legendre), mapped to xi in [0, 1]. GLL nodes keep the Lagrange basis
well conditioned up to high order (its Lebesgue constant grows like log p), and the GLL
quadrature on the same nodes gives the diagonal (lumped) mass of spectral elements.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre

from physics.errors import BadInput

MAX_ORDER = 10


def gll_nodes(p: int) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, weights) of the (p + 1)-point Gauss-Lobatto-Legendre rule on [0, 1].

    Exact for polynomials of degree 2p - 1; weights 2 / (p (p + 1) P_p(x_i)^2) on [-1, 1].
    """
    if p < 1:
        raise BadInput(f"p must be an integer >= 1, got {p!r}")
    coeffs = np.zeros(p + 1)
    coeffs[p] = 1.0
    interior = legendre.legroots(legendre.legder(coeffs)) if p > 1 else np.empty(0)
    x = np.concatenate([[-1.0], np.sort(interior.real), [1.0]])
    w = 2.0 / (p * (p + 1) * legendre.legval(x, coeffs) ** 2)
    return 0.5 * (x + 1.0), 0.5 * w


def gauss_points(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(points, weights) of the n-point Gauss-Legendre rule on [0, 1] (degree 2n - 1)."""
    x, w = legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def lagrange(nodes: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
    """Values and xi-derivatives of the Lagrange polynomials of ``nodes`` at ``xi``.

    Returns two arrays of shape xi.shape + (n_nodes,). Product formula with the
    derivative as the sum over the left-out factor (exact, no differencing)."""
    nodes = np.asarray(nodes, dtype=float)
    xi = np.asarray(xi, dtype=float)
    n = nodes.size
    diff = xi[..., None] - nodes  # (..., n)
    denom = np.array([np.prod(nodes[i] - np.delete(nodes, i)) for i in range(n)])
    values = np.empty(xi.shape + (n,))
    derivs = np.empty(xi.shape + (n,))
    for i in range(n):
        others = np.delete(diff, i, axis=-1)  # (..., n - 1)
        values[..., i] = np.prod(others, axis=-1) / denom[i]
        total = np.zeros(xi.shape)
        for j in range(n - 1):
            total = total + np.prod(np.delete(others, j, axis=-1), axis=-1)
        derivs[..., i] = total / denom[i]
    return values, derivs
