"""The FE beam's residual and effective tangent for the compiled time loop (protocol
item 13, solvers.time._kernels), in the displacement form:

    r = M a + C_visc v + f_int(q, v) - Gamma_eff(tau) g,                        (Eq. 10)
    S = c_q df_int/dq + c_v (C_visc + df_int/dv) + c_a M,

the same terms as FEBeam.residual and FEBeam.jacobians, from the same element kernels
(fem._kernels._assemble, its weighted sum of the two tangents, into the model's CSR
pattern), then scattered into the band layout S[i, w + j - i] of the loop.
Gamma_eff = Gamma_g - a_x sin(Omega tau).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fem._kernels import _assemble


@njit(cache=True, nogil=True)
def residual_tangent(q, v, a, tau, data, c_q, c_v, c_a, want, r, S):
    """r and (``want``) the band S of the module docstring at (q, v, a, tau).

    data = (kind, Nv, Nd, Le, edofs, csr_map, D, stiff, eta_d, indptr, indices, M_data,
    C_data, g, g_z, G_x0, G_z0, a_x, a_z, Omega): the element inputs of
    fem._kernels._assemble, the CSR pattern with the data of M and C_visc on it, the load
    shapes g, g_z and the body acceleration (G_x, G_z) = (G_x0 - a_x sin(Omega tau),
    G_z0 - a_z sin(Omega tau)) of Eq. (B1)."""
    (
        kind,
        Nv,
        Nd,
        Le,
        edofs,
        csr_map,
        D,
        stiff,
        eta_d,
        indptr,
        indices,
        M_data,
        C_data,
        g,
        g_z,
        G_x0,
        G_z0,
        a_x,
        a_z,
        Omega,
    ) = data
    n = q.shape[0]
    s_data = np.empty(M_data.shape[0] if want else 0)  # c_q df_int/dq + c_v df_int/dv
    _assemble(
        kind,
        Nv,
        Nd,
        Le,
        edofs,
        csr_map,
        D,
        stiff,
        eta_d,
        q,
        v,
        want,
        r,
        s_data,
        s_data,
        c_q,
        c_v,
        True,
    )
    G_x = G_x0 - a_x * np.sin(Omega * tau)
    G_z = G_z0 - a_z * np.sin(Omega * tau)
    for i in range(n):
        inertia = 0.0
        viscous = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            inertia += M_data[k] * a[indices[k]]
            viscous += C_data[k] * v[indices[k]]
        r[i] = inertia + viscous + r[i] - G_x * g[i] - G_z * g_z[i]
    if not want:
        return
    w = (S.shape[1] - 1) // 2
    S[:, :] = 0.0
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            S[i, w + indices[k] - i] = s_data[k] + c_v * C_data[k] + c_a * M_data[k]
