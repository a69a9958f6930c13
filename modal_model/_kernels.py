"""Numba kernels of the modal model: residual and exact Jacobians of Eq. (11) in its
Lagrangian form (the energies of the docs' modal model page), evaluated on the Chebyshev-Lobatto
grid.

Notation (all arrays on the n quadrature nodes, P[i, k] = Phi_k(S_i)):
  psi = P q,  x = C cos psi,  z = C sin psi                         # Eq. (1)
  B_x = dx/dq = -C (sin psi * P),  B_z = dz/dq = C (cos psi * P)
  x_tt = C (-sin psi psi_tt - cos psi psi_t^2),  z_tt = C (cos psi psi_tt - sin psi psi_t^2)
  r = B_x^T (W_mu x_tt + c_d W x_t) + B_z^T (W_mu z_tt + c_d W z_t)  # inertia, (6) viscous
      + J_d P^T W psi_tt + K (q + eta_d v)                            # rotary, (3), (6) KV
      - Gamma_eff P^T W ((1 - S) + gamma) sin psi                     # Eq. (5)
      + Gamma_z P^T W ((1 - S) + gamma) cos psi                        # Eq. (B3)
W = diag(w) are the Clenshaw-Curtis weights, W_mu = W + gamma e_tip e_tip^T adds the tip
mass (the Dirac delta of Eq. 7), K = diag(beta_k^2) = int Phi' Phi'^T. Gamma_eff and
Gamma_z are the axial and transverse components G_x, G_z of the body acceleration
(physics.case Eq. B1; docs/explanation/models.md, Eqs. B2-B3).

Why the kernels never form B_x, B_z: every product B^T W_mu C diag(d) P of the Jacobians
is P^T [diag(sin or cos psi) G_mu diag(d)] P with the constant G_mu = C^T W_mu C (and
G = C^T W C), so the x- and z-terms of each Jacobian add up to one n x n middle matrix
built entrywise from cos(psi_i - psi_j) and sin(psi_i - psi_j) (Eqs. K1-K3 below), and
each Jacobian costs one product with P (n^2 N) instead of the eight C-products of the
B-form; the residual, P^T (cos psi C^T y_z - sin psi C^T y_x), costs O(n^2).

  dr/da = P^T [G_mu o cos_ij + diag(J_d w)] P                                    (K1)
  dr/dv = P^T [2 G_mu o sin_ij psi_t,j + c_d G o cos_ij] P + eta_d K              (K2)
  dr/dq = P^T [G_mu o (sin_ij psi_tt,j - cos_ij psi_t,j^2) + c_d G o sin_ij psi_t,j
               - diag(cos psi C^T y_x + sin psi C^T y_z
                      + w w_G (Gamma_eff cos psi + Gamma_z sin psi))] P + K                  (K3)
with cos_ij = cos(psi_i - psi_j), sin_ij = sin(psi_i - psi_j), y = W_mu x_tt + c_d W x_t.

The batched Jacobians factor the middle matrices instead of forming them: with
cos_ij = c_i c_j + s_i s_j and sin_ij = s_i c_j - c_i s_j each term of (K1)-(K3) is
(u o P)^T G (v o P) or (u o P)^T G_mu (v o P) for nodal vectors u, v; so with
A_c = G_mu (c o P), A_s = G_mu (s o P), B_c = G (c o P), B_s = G (s o P) (G and G_mu
symmetric) and d the diagonal term of (K3),

  dr/da = P^T Z_M,          Z_M = c o A_c + s o A_s + J_d w o P                     (K4)
  dr/dv = (P^T Z_C)^T + eta_d K,
          Z_C = 2 psi_t o (c o A_s - s o A_c) + c_d (c o B_c + s o B_s)                (K5)
  dr/dq = (P^T Z_K)^T + K,
          Z_K = psi_tt o (c o A_s - s o A_c) - psi_t^2 o (c o A_c + s o A_s)
                + c_d psi_t o (c o B_s - s o B_c) - d o P                              (K6)

(o scales the rows, the nodes); G_mu = G + gamma C_tip^T C_tip adds the tip mass to G
by a rank-one term. For a block of n_b samples that is one product with G of n x 2N n_b
and one with P^T of n x 3N n_b, instead of a product with P of each sample's 3n x n
middle matrices. The moments C^T y of the batched loads are G-products too (no product
with C).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _loads(q, v, a, c_d, gamma, P, C, w):
    """psi_t, psi_tt, sin, cos at the nodes and C^T y_x, C^T y_z (the moments of the
    inertial and viscous loads outboard of each node, y of the module docstring) of one
    state q, v, a (N,), each (n,): the values of :func:`_loads_batch` for one sample,
    written for it because the per-step kernels of shooting and time integration call it
    at every Newton iteration, where the batched one's (n, 1) arrays and column copies
    make them measurably slower. The products with P and C are taken a few columns at a
    time (one matrix traversal each); the batched kernel takes the moments as products
    with G instead (equal to round-off)."""
    N = q.size
    n = w.size
    qva = np.empty((N, 3))
    qva[:, 0] = q
    qva[:, 1] = v
    qva[:, 2] = a
    nodal = P @ qva
    psi_t = nodal[:, 1].copy()
    psi_tt = nodal[:, 2].copy()
    s = np.sin(nodal[:, 0])
    c = np.cos(nodal[:, 0])
    rates = np.empty((n, 4))  # integrands of x_t, z_t, x_tt, z_tt
    for i in range(n):
        psi_t2 = psi_t[i] * psi_t[i]
        rates[i, 0] = -s[i] * psi_t[i]
        rates[i, 1] = c[i] * psi_t[i]
        rates[i, 2] = -s[i] * psi_tt[i] - c[i] * psi_t2
        rates[i, 3] = c[i] * psi_tt[i] - s[i] * psi_t2
    xz = C @ rates
    y = np.empty((n, 2))
    for i in range(n):
        w_mu = w[i] + (gamma if i == n - 1 else 0.0)
        y[i, 0] = w_mu * xz[i, 2] + c_d * w[i] * xz[i, 0]
        y[i, 1] = w_mu * xz[i, 3] + c_d * w[i] * xz[i, 1]
    tails = C.T @ y
    return psi_t, psi_tt, s, c, tails[:, 0].copy(), tails[:, 1].copy()


@njit(cache=True, nogil=True)
def _moment(c, s, tail_x, tail_z, psi_tt, G_x, G_z, J_d, w, w_G):
    """The nodal load of the residual at one node, Eq. (B3): inertia, viscous and rotary
    terms and the body acceleration (G_x, G_z)."""
    return c * tail_z - s * tail_x + J_d * w * psi_tt - G_x * w * w_G * s + G_z * w * w_G * c


@njit(cache=True, nogil=True)
def _residual(
    q, v, psi_tt, s, c, tail_x, tail_z, Gamma_eff, Gamma_z, J_d, eta_d, P, w, w_G, K_diag
):
    nodal = np.empty(w.size)
    for i in range(w.size):
        nodal[i] = _moment(
            c[i], s[i], tail_x[i], tail_z[i], psi_tt[i], Gamma_eff, Gamma_z, J_d, w[i], w_G[i]
        )
    return P.T @ nodal + K_diag * (q + eta_d * v)


@njit(cache=True, nogil=True)
def modal_residual(q, v, a, Gamma_eff, Gamma_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag):
    """r(q, v, a, tau) of Eq. (11) (Lagrangian form) with the body acceleration (Gamma_eff,
    Gamma_z) = (G_x, G_z)(tau) of Eq. (B1); upright Gamma_eff = Gamma - a_x sin(Omega tau)."""
    _, psi_tt, s, c, tail_x, tail_z = _loads(q, v, a, c_d, gamma, P, C, w)
    return _residual(
        q, v, psi_tt, s, c, tail_x, tail_z, Gamma_eff, Gamma_z, J_d, eta_d, P, w, w_G, K_diag
    )


@njit(cache=True, nogil=True)
def _middles(psi_t, psi_tt, s, c, tail_x, tail_z, Gamma_eff, Gamma_z, J_d, c_d, w, w_G, G, G_mu):
    """The middle matrices of Eqs. (K1)-(K3), stacked (3n, n): M, then C_v, then K_q."""
    n = s.size
    mid = np.empty((3 * n, n))
    for i in range(n):
        for j in range(n):
            cos_ij = c[i] * c[j] + s[i] * s[j]
            sin_ij = s[i] * c[j] - c[i] * s[j]
            gm, g = G_mu[i, j], c_d * G[i, j]
            mid[i, j] = gm * cos_ij
            mid[n + i, j] = 2.0 * gm * sin_ij * psi_t[j] + g * cos_ij
            mid[2 * n + i, j] = (
                gm * (sin_ij * psi_tt[j] - cos_ij * psi_t[j] * psi_t[j]) + g * sin_ij * psi_t[j]
            )
        mid[i, i] += J_d * w[i]
        mid[2 * n + i, i] -= c[i] * tail_x[i] + s[i] * tail_z[i] + Gamma_eff * w[i] * w_G[i] * c[i]
        mid[2 * n + i, i] -= Gamma_z * w[i] * w_G[i] * s[i]  # Eq. (B3)
    return mid


@njit(cache=True, nogil=True)
def modal_residual_jacobians(
    q, v, a, Gamma_eff, Gamma_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, G_mu
):
    """r of :func:`modal_residual` and its exact (dr/dq, dr/dv, dr/da) of Eqs. (K1)-(K3),
    each (N, N); G = C^T W C and G_mu = C^T W_mu C."""
    psi_t, psi_tt, s, c, tail_x, tail_z = _loads(q, v, a, c_d, gamma, P, C, w)
    r = _residual(
        q, v, psi_tt, s, c, tail_x, tail_z, Gamma_eff, Gamma_z, J_d, eta_d, P, w, w_G, K_diag
    )
    nodal = (psi_t, psi_tt, s, c, tail_x, tail_z)
    Kq, Cv, M = _jacobians(nodal, Gamma_eff, Gamma_z, J_d, c_d, eta_d, P, w, w_G, K_diag, G, G_mu)
    return r, Kq, Cv, M


@njit(cache=True, nogil=True)
def _jacobians(nodal, Gamma_eff, Gamma_z, J_d, c_d, eta_d, P, w, w_G, K_diag, G, G_mu):
    """(dr/dq, dr/dv, dr/da) of Eqs. (K1)-(K3) from the nodal values of :func:`_loads`,
    ``nodal`` = (psi_t, psi_tt, sin psi, cos psi, C^T y_x, C^T y_z)."""
    psi_t, psi_tt, s, c, tail_x, tail_z = nodal
    n, N = P.shape
    MP = (
        _middles(psi_t, psi_tt, s, c, tail_x, tail_z, Gamma_eff, Gamma_z, J_d, c_d, w, w_G, G, G_mu)
        @ P
    )
    M = P.T @ MP[:n]
    Cv = P.T @ MP[n : 2 * n]
    Kq = P.T @ MP[2 * n :]
    for k in range(N):
        Kq[k, k] += K_diag[k]
        Cv[k, k] += eta_d * K_diag[k]
    return Kq, Cv, M


@njit(cache=True, nogil=True)
def _loads_batch(Q, V, A, c_d, gamma, P, C, G):
    """psi_t, psi_tt, sin psi, cos psi at the nodes and C^T y_x, C^T y_z (the moments of
    the inertial and viscous loads outboard of each node, y of the module docstring) at
    the n_t samples of Q, V, A (N, n_t), each (n, n_t). The moments are
    C^T y = G_mu r_tt + c_d G r_t = G (r_tt + c_d r_t) + gamma C_tip^T (C_tip r_tt), with
    r_t, r_tt the integrands of x_t, x_tt (z_t, z_tt): one product with G over all
    samples instead of one with C and one with C^T."""
    N, n_t = Q.shape
    n = P.shape[0]
    qva = np.empty((N, 3 * n_t))
    qva[:, :n_t] = Q
    qva[:, n_t : 2 * n_t] = V
    qva[:, 2 * n_t :] = A
    nodal = P @ qva
    psi_t = nodal[:, n_t : 2 * n_t].copy()
    psi_tt = nodal[:, 2 * n_t :].copy()
    s = np.sin(nodal[:, :n_t])
    c = np.cos(nodal[:, :n_t])
    tip = C[n - 1]
    loads = np.empty((n, 2 * n_t))  # r_tt + c_d r_t of x, then of z
    tip_tt = np.zeros(2 * n_t)  # C_tip r_tt of x, then of z
    for i in range(n):
        for j in range(n_t):
            psi_t2 = psi_t[i, j] * psi_t[i, j]
            x_tt = -s[i, j] * psi_tt[i, j] - c[i, j] * psi_t2
            z_tt = c[i, j] * psi_tt[i, j] - s[i, j] * psi_t2
            loads[i, j] = x_tt - c_d * s[i, j] * psi_t[i, j]
            loads[i, n_t + j] = z_tt + c_d * c[i, j] * psi_t[i, j]
            tip_tt[j] += tip[i] * x_tt
            tip_tt[n_t + j] += tip[i] * z_tt
    tails = G @ loads
    for i in range(n):
        tip_mass = gamma * tip[i]
        for j in range(2 * n_t):
            tails[i, j] += tip_mass * tip_tt[j]
    return psi_t, psi_tt, s, c, tails[:, :n_t].copy(), tails[:, n_t:].copy()


@njit(cache=True, nogil=True)
def modal_batch(
    Q, V, A, Gamma_eff, Gamma_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G, jacobians
):
    """:func:`modal_residual` at n_t samples, (N, n_t), or with ``jacobians`` the Jacobians
    of :func:`modal_residual_jacobians` there, (3, N*N, n_t) (:func:`_batch_jacobians`),
    the other array of the pair empty: Q, V, A (N, n_t), Gamma_eff and Gamma_z (n_t,);
    G = C^T W C. One compiled entry for both, so that harmonic balance loads one kernel
    from the cache; the products with P and G are taken over all samples at once (the
    same sums as the single-sample kernels in another order: equal to round-off)."""
    loads = _loads_batch(Q, V, A, c_d, gamma, P, C, G)
    N, n_t = Q.shape
    if jacobians:
        J = _batch_jacobians(
            loads, Gamma_eff, Gamma_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G
        )
        return np.empty((N, 0)), J
    r = _batch_residual(Q, V, loads, Gamma_eff, Gamma_z, J_d, eta_d, P, w, w_G, K_diag)
    return r, np.empty((3, N * N, 0))


@njit(cache=True, nogil=True)
def _batch_residual(Q, V, loads, Gamma_eff, Gamma_z, J_d, eta_d, P, w, w_G, K_diag):
    """The residual of :func:`modal_batch` from the nodal values of :func:`_loads_batch`."""
    _, psi_tt, s, c, tail_x, tail_z = loads
    n, n_t = s.shape
    nodal = np.empty((n, n_t))
    for i in range(n):
        for j in range(n_t):
            nodal[i, j] = _moment(
                c[i, j],
                s[i, j],
                tail_x[i, j],
                tail_z[i, j],
                psi_tt[i, j],
                Gamma_eff[j],
                Gamma_z[j],
                J_d,
                w[i],
                w_G[i],
            )
    out = P.T @ nodal
    for k in range(Q.shape[0]):
        for j in range(n_t):
            out[k, j] += K_diag[k] * (Q[k, j] + eta_d * V[k, j])
    return out


#: Bytes of the work arrays of one block of :func:`_batch_jacobians` (7 N n doubles a
#: sample: 21 kB at N = 6, 134 kB at N = 20): a part of a core's L2 cache (0.5-2 MB), which
#: also holds G and P. Larger blocks spill to L3 (at 128 samples of N = 6 a single block
#: costs 2.7 times as much per sample). And the most samples of a block.
BLOCK_BYTES = 256 * 1024
MAX_BLOCK_SAMPLES = 32


@njit(cache=True, nogil=True)
def samples_per_block(N, n):
    """The samples of a block of :func:`_batch_jacobians` for N modes on n nodes."""
    return max(1, min(MAX_BLOCK_SAMPLES, BLOCK_BYTES // (7 * N * n * 8)))


@njit(cache=True, nogil=True)
def _batch_jacobians(loads, Gamma_eff, Gamma_z, J_d, c_d, eta_d, gamma, P, C, w, w_G, K_diag, G):
    """The Jacobians of :func:`modal_residual_jacobians` at the n_t samples of the nodal
    values ``loads`` of :func:`_loads_batch`, row-major flattened: (dr/dq, dr/dv, dr/da),
    each (N*N, n_t), in the factored form (K4)-(K6): per block of
    :func:`samples_per_block` samples one product with G and one with P^T, G_mu from G by
    its rank-one tip term."""
    n, N = P.shape
    n_t = loads[0].shape[1]
    PT = np.ascontiguousarray(P.T)
    out = np.empty((3, N * N, n_t))
    block = samples_per_block(N, n)
    for first in range(0, n_t, block):
        samples = np.arange(first, min(first + block, n_t))
        R = _factored_products(
            loads, samples, Gamma_eff, Gamma_z, J_d, c_d, gamma, P, PT, C, w, w_G, G
        )
        for b, j in enumerate(samples):
            for k in range(N):
                for l in range(N):
                    out[0, k * N + l, j] = R[l, 3 * N * b + 2 * N + k]
                    out[1, k * N + l, j] = R[l, 3 * N * b + N + k]
                    out[2, k * N + l, j] = R[k, 3 * N * b + l]
                out[0, k * N + k, j] += K_diag[k]
                out[1, k * N + k, j] += eta_d * K_diag[k]
    return out


@njit(cache=True, nogil=True)
def _factored_products(loads, samples, Gamma_eff, Gamma_z, J_d, c_d, gamma, P, PT, C, w, w_G, G):
    """P^T [Z_M, Z_C, Z_K] of Eqs. (K4)-(K6) at the given samples, (N, 3N per sample),
    from the nodal values ``loads`` of :func:`_loads_batch`."""
    psi_t, psi_tt, s, c, tail_x, tail_z = loads
    n, N = P.shape
    X = np.empty((n, 2 * N * samples.size))  # [c o P, s o P] of every sample
    for i in range(n):
        for b, j in enumerate(samples):
            for k in range(N):
                X[i, 2 * N * b + k] = c[i, j] * P[i, k]
                X[i, 2 * N * b + N + k] = s[i, j] * P[i, k]
    GX = G @ X
    tip = C[n - 1]  # G_mu = G + gamma tip tip^T, as W_mu = W + gamma e_tip e_tip^T
    tip_X = tip @ X
    Z = np.empty((n, 3 * N * samples.size))  # Z_M, Z_C, Z_K of every sample
    for i in range(n):
        rotary = J_d * w[i]
        body = w[i] * w_G[i]
        tip_mass = gamma * tip[i]
        for b, j in enumerate(samples):
            ci, si, pt, ptt = c[i, j], s[i, j], psi_t[i, j], psi_tt[i, j]
            d = ci * tail_x[i, j] + si * tail_z[i, j] + body * (Gamma_eff[j] * ci + Gamma_z[j] * si)
            for k in range(N):
                b_c, b_s = GX[i, 2 * N * b + k], GX[i, 2 * N * b + N + k]
                a_c = b_c + tip_mass * tip_X[2 * N * b + k]
                a_s = b_s + tip_mass * tip_X[2 * N * b + N + k]
                sin_a = ci * a_s - si * a_c
                cos_a = ci * a_c + si * a_s
                Z[i, 3 * N * b + k] = cos_a + rotary * P[i, k]
                Z[i, 3 * N * b + N + k] = 2.0 * pt * sin_a + c_d * (ci * b_c + si * b_s)
                Z[i, 3 * N * b + 2 * N + k] = (
                    ptt * sin_a - pt * pt * cos_a + c_d * pt * (ci * b_s - si * b_c) - d * P[i, k]
                )
    return PT @ Z
