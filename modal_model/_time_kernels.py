"""The modal model's residual and effective tangent for the compiled time loop (protocol
item 13, solvers.time._kernels): r of Eq. (11) and S = c_q dr/dq + c_v dr/dv + c_a dr/da
of Eqs. (K1)-(K3), from the kernels of ModalBeam.residual_and_jacobians
(modal_model._kernels), S dense in the band layout S[i, N - 1 + j - i] of the loop.
Gamma_eff = Gamma_g - a_x sin(Omega tau).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from modal_model._kernels import modal_residual, modal_residual_jacobians


@njit(cache=True, nogil=True)
def residual_tangent(q, v, a, tau, data, c_q, c_v, c_a, want, r, S):
    """r and (``want``) S at (q, v, a, tau).

    data = (Gamma_g, a_x, Omega, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, G_mu):
    the forcing and the inputs of modal_model._kernels."""
    Gamma_g, a_x, Omega, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, G_mu = data
    Gamma_eff = Gamma_g - a_x * np.sin(Omega * tau)
    if not want:
        r[:] = modal_residual(q, v, a, Gamma_eff, J_d, c_d, eta_d, gamma, P, C, w, w_G,
                              K_diag)
        return
    res, K, Cv, M = modal_residual_jacobians(q, v, a, Gamma_eff, J_d, c_d, eta_d, gamma, P,
                                             C, w, w_G, K_diag, G, G_mu)
    r[:] = res
    N = q.shape[0]
    for i in range(N):
        for j in range(N):
            S[i, N - 1 + j - i] = c_q * K[i, j] + c_v * Cv[i, j] + c_a * M[i, j]
