"""The modal model's residual and effective tangent for the compiled time loop (protocol
item 13, solvers.time._kernels): r of Eq. (11) and S = c_q dr/dq + c_v dr/dv + c_a dr/da
of Eqs. (K1)-(K3), from the kernels of ModalBeam.residual_and_jacobians
(modal_model._kernels), S dense in the band layout S[i, N - 1 + j - i] of the loop.
The body acceleration (G_x, G_z) = (G_x0 - a_x sin(Omega tau), G_z0 - a_z sin(Omega tau))
of Eq. (B1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from modal_model._kernels import modal_residual, modal_residual_jacobians


@njit(cache=True, nogil=True)
def residual_tangent(q, v, a, tau, data, c_q, c_v, c_a, want, r, S):
    """r and (``want``) S at (q, v, a, tau).

    data = (G_x0, G_z0, a_x, a_z, Omega, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G,
    G_mu): the body acceleration and the inputs of modal_model._kernels."""
    G_x0, G_z0, a_x, a_z, Omega, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, G_mu = data
    G_x = G_x0 - a_x * np.sin(Omega * tau)
    G_z = G_z0 - a_z * np.sin(Omega * tau)
    if not want:
        r[:] = modal_residual(q, v, a, G_x, G_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag)
        return
    res, K, Cv, M = modal_residual_jacobians(
        q, v, a, G_x, G_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, G_mu
    )
    r[:] = res
    N = q.shape[0]
    for i in range(N):
        for j in range(N):
            S[i, N - 1 + j - i] = c_q * K[i, j] + c_v * Cv[i, j] + c_a * M[i, j]
