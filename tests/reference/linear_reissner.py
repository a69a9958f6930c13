"""The classical linear two-node Simo-Reissner element with one-point integration, in
plain NumPy: the independent reference that the order-p kernel must reproduce at p = 1.

Midpoint rotation theta_m = (theta_1 + theta_2) / 2, r' = (1 + u', w') constant;
eps = r'.t - 1, gamma = r'.n, kappa = theta'; f = Le B^T D e, K = Le (B^T D B + sum_i
sigma_i H_i) with B and H written out by hand (no Kelvin-Voigt rates: v = 0).
"""

from __future__ import annotations

import numpy as np


def element_force_and_tangent(Le, d, EA, GA, EI):
    """(f (6,), K (6, 6)) of one element with DOFs (u1, w1, t1, u2, w2, t2)."""
    du, b = (d[3] - d[0]) / Le, (d[4] - d[1]) / Le
    th = 0.5 * (d[2] + d[5])
    c, s = np.cos(th), np.sin(th)
    eps, gam, kap = (1 + du) * c + b * s - 1, -(1 + du) * s + b * c, (d[5] - d[2]) / Le
    a_d = np.array([-1, 0, 0, 1, 0, 0]) / Le
    b_d = np.array([0, -1, 0, 0, 1, 0]) / Le
    t_d = np.array([0, 0, 0.5, 0, 0, 0.5])
    k_d = np.array([0, 0, -1, 0, 0, 1]) / Le
    B = np.array([c * a_d + s * b_d + gam * t_d, -s * a_d + c * b_d - (1 + eps) * t_d, k_d])
    g1, g2 = -s * a_d + c * b_d, c * a_d + s * b_d
    H_eps = np.outer(t_d, g1) + np.outer(g1, t_d) - (1 + eps) * np.outer(t_d, t_d)
    H_gam = -(np.outer(t_d, g2) + np.outer(g2, t_d)) - gam * np.outer(t_d, t_d)
    D = np.diag([EA, GA, EI])
    sigma = D @ np.array([eps, gam, kap])
    return Le * B.T @ sigma, Le * (B.T @ D @ B + sigma[0] * H_eps + sigma[1] * H_gam)
