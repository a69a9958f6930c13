"""Numba kernels of the modal model: residual and exact Jacobians of Eq. (11) in its
Lagrangian form (SPEC section 3), evaluated on the Chebyshev-Lobatto grid.

Notation (all arrays on the n quadrature nodes, P[i, k] = Phi_k(S_i)):
  psi = P q,  x = C cos psi,  z = C sin psi                         # Eq. (1)
  B_x = dx/dq = -C (sin psi * P),  B_z = dz/dq = C (cos psi * P)
  x_tt = B_x a - C (cos psi psi_t^2),  z_tt = B_z a - C (sin psi psi_t^2)
  r = B_x^T (W_mu x_tt + c_d W x_t) + B_z^T (W_mu z_tt + c_d W z_t)   # inertia, Eq. (6) viscous
      + J_d P^T W psi_tt + K (q + eta_d v)                             # rotary inertia, Eqs. (3), (6) KV
      - Gamma_eff P^T W ((1 - S) + gamma) sin psi                      # Eq. (5)
W = diag(w) are the Clenshaw-Curtis weights, W_mu = W + gamma e_tip e_tip^T adds the tip
mass (the Dirac delta of Eq. 7), K = diag(beta_k^2) = int Phi' Phi'^T.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _kinematics(q, v, P, C):
    psi = P @ q
    psi_t = P @ v
    s = np.sin(psi)
    c = np.cos(psi)
    n, N = P.shape
    SP = np.empty((n, N))
    CP = np.empty((n, N))
    for i in range(n):
        for k in range(N):
            SP[i, k] = s[i] * P[i, k]
            CP[i, k] = c[i] * P[i, k]
    Bx = -(C @ SP)
    Bz = C @ CP
    return psi, psi_t, s, c, Bx, Bz


@njit(cache=True)
def _generalised_accelerations(q, v, a, P, C, w, gamma, c_d):
    psi, psi_t, s, c, Bx, Bz = _kinematics(q, v, P, C)
    psi_tt = P @ a
    x_tt = Bx @ a - C @ (c * psi_t * psi_t)
    z_tt = Bz @ a - C @ (s * psi_t * psi_t)
    x_t = Bx @ v
    z_t = Bz @ v
    w_mu = w.copy()
    w_mu[-1] += gamma
    y_x = w_mu * x_tt + c_d * w * x_t
    y_z = w_mu * z_tt + c_d * w * z_t
    return psi, psi_t, psi_tt, s, c, Bx, Bz, w_mu, y_x, y_z


@njit(cache=True)
def _assemble_residual(q, v, psi_tt, s, Bx, Bz, y_x, y_z, Gamma_eff, J_d, eta_d, P, w, w_G,
                       K_diag):
    r = Bx.T @ y_x + Bz.T @ y_z
    r += J_d * (P.T @ (w * psi_tt))
    r -= Gamma_eff * (P.T @ (w * w_G * s))
    r += K_diag * (q + eta_d * v)
    return r


@njit(cache=True)
def modal_residual(q, v, a, Gamma_eff, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag):
    """r(q, v, a, tau) of Eq. (11) (Lagrangian form); Gamma_eff = Gamma - a_x sin(Omega tau)."""
    psi, psi_t, psi_tt, s, c, Bx, Bz, w_mu, y_x, y_z = _generalised_accelerations(
        q, v, a, P, C, w, gamma, c_d)
    return _assemble_residual(q, v, psi_tt, s, Bx, Bz, y_x, y_z, Gamma_eff, J_d, eta_d, P, w,
                              w_G, K_diag)


@njit(cache=True)
def _scale_rows(d, A):
    out = np.empty_like(A)
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            out[i, k] = d[i] * A[i, k]
    return out


@njit(cache=True)
def modal_residual_jacobians(q, v, a, Gamma_eff, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag):
    """r of :func:`modal_residual` and its exact (dr/dq, dr/dv, dr/da), each (N, N), sharing
    the kinematics."""
    psi, psi_t, psi_tt, s, c, Bx, Bz, w_mu, y_x, y_z = _generalised_accelerations(
        q, v, a, P, C, w, gamma, c_d)
    r = _assemble_residual(q, v, psi_tt, s, Bx, Bz, y_x, y_z, Gamma_eff, J_d, eta_d, P, w,
                           w_G, K_diag)
    psi_t2 = psi_t * psi_t
    # dr/da = M(q)
    M = Bx.T @ _scale_rows(w_mu, Bx) + Bz.T @ _scale_rows(w_mu, Bz)
    M += J_d * (P.T @ _scale_rows(w, P))
    # dr/dv: convective terms through psi_t^2, viscous terms, Kelvin-Voigt
    Dx = C @ _scale_rows(-2.0 * c * psi_t, P)
    Dz = C @ _scale_rows(-2.0 * s * psi_t, P)
    Cv = Bx.T @ _scale_rows(w_mu, Dx) + Bz.T @ _scale_rows(w_mu, Dz)
    Cv += c_d * (Bx.T @ _scale_rows(w, Bx) + Bz.T @ _scale_rows(w, Bz))
    # dr/dq: derivative of B_x, B_z themselves ...
    tail_x = C.T @ y_x
    tail_z = C.T @ y_z
    Kq = -(P.T @ _scale_rows(c * tail_x + s * tail_z, P))
    # ... of the accelerations and velocities they multiply ...
    Ex = C @ _scale_rows(s * psi_t2 - c * psi_tt, P)
    Ez = C @ _scale_rows(-c * psi_t2 - s * psi_tt, P)
    Fx = C @ _scale_rows(-c * psi_t, P)
    Fz = C @ _scale_rows(-s * psi_t, P)
    Kq += Bx.T @ (_scale_rows(w_mu, Ex) + c_d * _scale_rows(w, Fx))
    Kq += Bz.T @ (_scale_rows(w_mu, Ez) + c_d * _scale_rows(w, Fz))
    # ... gravity and elasticity
    Kq -= Gamma_eff * (P.T @ _scale_rows(w * w_G * c, P))
    N = q.size
    for k in range(N):
        Kq[k, k] += K_diag[k]
        Cv[k, k] += eta_d * K_diag[k]
    return r, Kq, Cv, M
