"""Central finite differences of a residual r(q, v, a, tau): the reference of every exact
Jacobian test."""

from __future__ import annotations

import numpy as np


def residual_jacobians_fd(residual, q, v, a, tau: float, eps: float = 1e-6) -> list:
    """(dr/dq, dr/dv, dr/da) of ``residual(q, v, a, tau)`` by central differences of step
    ``eps`` in each component (error O(eps^2) times the third derivative)."""
    states = [np.asarray(x, dtype=float) for x in (q, v, a)]
    n = states[0].size
    out = []
    for which in range(3):
        jac = np.empty((np.asarray(residual(*states, tau)).size, n))
        for j in range(n):
            plus = [x.copy() for x in states]
            minus = [x.copy() for x in states]
            plus[which][j] += eps
            minus[which][j] -= eps
            jac[:, j] = (residual(*plus, tau) - residual(*minus, tau)) / (2 * eps)
        out.append(jac)
    return out
