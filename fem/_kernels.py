"""Numba kernels of the 2-D geometrically exact beam (SPEC section 4).

Everything here is dimensionless (EI = 1, m = 1, L = 1) and works on plain arrays:

* per-element kinematics ``_reissner_kinematics`` and ``_corotational_kinematics``
  give three strain measures e(d), their gradient B (3, 6) and Hessians H (3, 6, 6),
  with element DOFs ``d = (u1, w1, theta1, u2, w2, theta2)``;
* ``_resultants`` turns them, with the element's section matrix D (3, 3) and the DOF
  rates ``v``, into the internal force ``f_e`` (6,) and its exact derivatives
  ``k_e = d f_e / d d`` and ``c_e = d f_e / d v`` (6, 6), for either element;
* assembly kernels that scatter the element data of all elements (and of many time
  samples, for harmonic balance) into the reduced vector and into the data arrays of a
  fixed CSR pattern through a precomputed map (COO index arrays -> CSR positions).

Kelvin-Voigt damping acts on the strain rates (SPEC section 2, Eq. 6): every section
resultant is ``stiffness * (strain + eta_d * strain_rate)``. The strain rate is
``B(d) v``; its derivative with respect to ``d`` (the ``H[v]`` terms below) is part of
the exact tangent.
"""
from __future__ import annotations

import numpy as np
from numba import njit

REISSNER = 0
COROTATIONAL = 1


# --------------------------------------------------------------------------- kinematics
@njit(cache=True)
def _reissner_strains(Le, d):
    """Strains of the linear Simo-Reissner element at its single (reduced) point.

    r' = (1 + u', w'), theta_m = (theta1 + theta2) / 2 (additive 2-D rotations, hence
    objective for any angle), eps = r'.t - 1, gamma_s = r'.n, kappa = theta'.
    eps is written as u' c + w' s - 2 sin^2(theta_m / 2) to avoid cancellation."""
    du = (d[3] - d[0]) / Le
    b = (d[4] - d[1]) / Le
    theta_m = 0.5 * (d[2] + d[5])
    c = np.cos(theta_m)
    s = np.sin(theta_m)
    half = np.sin(0.5 * theta_m)
    eps = du * c + b * s - 2.0 * half * half
    gam = -(1.0 + du) * s + b * c
    kappa = (d[5] - d[2]) / Le
    return eps, gam, kappa, c, s


@njit(cache=True)
def _reissner_kinematics(Le, d, e, B, H, tmp):
    """Linear Simo-Reissner element, one-point (reduced) integration, locking-free.

    e = (eps, gamma_s, kappa); with a = 1 + u', b = w' and theta_m:
    B_eps = c a_d + s b_d + gamma theta_m_d, B_gamma = -s a_d + c b_d - (1 + eps) theta_m_d,
    B_kappa = kappa_d; H_eps = sym(theta_m_d, -s a_d + c b_d) - (1 + eps) theta_m_d^2,
    H_gamma = -sym(theta_m_d, c a_d + s b_d) - gamma theta_m_d^2, H_kappa = 0.
    tmp : (>= 4, 6) scratch rows."""
    eps, gam, kappa, c, s = _reissner_strains(Le, d)
    e[0], e[1], e[2] = eps, gam, kappa
    g1 = tmp[0]  # -s a_d + c b_d
    g2 = tmp[1]  # c a_d + s b_d
    dt = tmp[2]  # theta_m_d
    tmp[:4] = 0.0
    g1[0], g1[3], g1[1], g1[4] = s / Le, -s / Le, -c / Le, c / Le
    g2[0], g2[3], g2[1], g2[4] = -c / Le, c / Le, -s / Le, s / Le
    dt[2], dt[5] = 0.5, 0.5
    for j in range(6):
        B[0, j] = g2[j] + gam * dt[j]
        B[1, j] = g1[j] - (1.0 + eps) * dt[j]
        B[2, j] = 0.0
    B[2, 2], B[2, 5] = -1.0 / Le, 1.0 / Le
    for i in range(6):
        for j in range(6):
            tt = dt[i] * dt[j]
            H[0, i, j] = dt[i] * g1[j] + g1[i] * dt[j] - (1.0 + eps) * tt
            H[1, i, j] = -(dt[i] * g2[j] + g2[i] * dt[j]) - gam * tt
            H[2, i, j] = 0.0


@njit(cache=True)
def _corotational_local(Le, d):
    """Chord length change u_l, local rotations and the chord frame of the element.

    u_l = l_n - L0 computed as (l_n^2 - L0^2) / (l_n + L0) (no cancellation).
    The local rotations theta_bar_i are the angles from the chord to the nodal section,
    atan2 of the chord components in the section frame of the continuous nodal rotation
    theta_i: the chord angle is never formed modulo 2 pi, so any number of full turns is
    exact as long as |theta_bar_i| < pi."""
    dx = Le + d[3] - d[0]
    dz = d[4] - d[1]
    ln = np.sqrt(dx * dx + dz * dz)
    du = d[3] - d[0]
    u_l = ((2.0 * Le + du) * du + dz * dz) / (ln + Le)
    c = dx / ln
    s = dz / ln
    c1, s1 = np.cos(d[2]), np.sin(d[2])
    c2, s2 = np.cos(d[5]), np.sin(d[5])
    tb1 = np.arctan2(c * s1 - s * c1, c * c1 + s * s1)
    tb2 = np.arctan2(c * s2 - s * c2, c * c2 + s * s2)
    return u_l, tb1, tb2, ln, c, s


@njit(cache=True)
def _corotational_kinematics(Le, d, e, B, H, tmp):
    """Corotational 2-D element (Crisfield / Battini), e = (u_l, theta_bar1, theta_bar2).

    B = [r; e3 - z/l_n; e6 - z/l_n] with r = (-c, -s, 0, c, s, 0),
    z = (s, -c, 0, -s, c, 0); H_u = z z^T / l_n, H_theta_bar = (r z^T + z r^T) / l_n^2.
    tmp : (>= 2, 6) scratch rows."""
    u_l, tb1, tb2, ln, c, s = _corotational_local(Le, d)
    e[0], e[1], e[2] = u_l, tb1, tb2
    r = tmp[0]
    z = tmp[1]
    r[0], r[1], r[2], r[3], r[4], r[5] = -c, -s, 0.0, c, s, 0.0
    z[0], z[1], z[2], z[3], z[4], z[5] = s, -c, 0.0, -s, c, 0.0
    for j in range(6):
        B[0, j] = r[j]
        B[1, j] = -z[j] / ln
        B[2, j] = -z[j] / ln
    B[1, 2] += 1.0
    B[2, 5] += 1.0
    for i in range(6):
        for j in range(6):
            H[0, i, j] = z[i] * z[j] / ln
            H[1, i, j] = (r[i] * z[j] + z[i] * r[j]) / (ln * ln)
            H[2, i, j] = H[1, i, j]


@njit(cache=True)
def _kinematics(kind, Le, d, e, B, H, tmp):
    """Strain measures e (3,), B = de/dd (3, 6) and H = d2e/dd2 (3, 6, 6) of one element."""
    if kind == REISSNER:
        _reissner_kinematics(Le, d, e, B, H, tmp)
    else:
        _corotational_kinematics(Le, d, e, B, H, tmp)


# --------------------------------------------------------------------------- resultants
@njit(cache=True)
def _resultants(B, H, D, e, v, eta, f_e, k_e, c_e, tmp):
    """Element force and exact tangents from the strain measures (any element).

    With the section matrix D (3, 3) (integration weight included) and Kelvin-Voigt
    resultants sigma = D (e + eta B v) (Eq. 6):
    f_e = B^T sigma, k_e = B^T D (B + eta H[v]) + sum_i sigma_i H_i, c_e = eta B^T D B,
    H[v] the rows H_i v. Overwrites f_e, k_e, c_e; tmp : (>= 11, 6) scratch rows."""
    Hv, DB, DBH = tmp[0:3], tmp[3:6], tmp[6:9]
    total, sigma = tmp[9], tmp[10]
    for i in range(3):
        rate = 0.0
        for j in range(6):
            acc = 0.0
            for l in range(6):
                acc += H[i, j, l] * v[l]
            Hv[i, j] = acc
            rate += B[i, j] * v[j]
        total[i] = e[i] + eta * rate
    for i in range(3):
        acc = 0.0
        for m in range(3):
            acc += D[i, m] * total[m]
        sigma[i] = acc
        for j in range(6):
            db = 0.0
            dbh = 0.0
            for m in range(3):
                db += D[i, m] * B[m, j]
                dbh += D[i, m] * (B[m, j] + eta * Hv[m, j])
            DB[i, j] = db
            DBH[i, j] = dbh
    for j in range(6):
        acc = 0.0
        for i in range(3):
            acc += B[i, j] * sigma[i]
        f_e[j] = acc
        for l in range(6):
            k_acc = 0.0
            c_acc = 0.0
            for i in range(3):
                k_acc += B[i, j] * DBH[i, l] + sigma[i] * H[i, j, l]
                c_acc += B[i, j] * DB[i, l]
            k_e[j, l] = k_acc
            c_e[j, l] = eta * c_acc


# --------------------------------------------------------------------------- assembly
@njit(cache=True)
def _gather(edofs_e, x, out):
    """Element values from the reduced vector; clamped DOFs (index -1) are zero."""
    for i in range(6):
        out[i] = x[edofs_e[i]] if edofs_e[i] >= 0 else 0.0


@njit(cache=True)
def _assemble(kind, Le, edofs, csr_map, D, eta, q, v, want_matrices, f, k_data, c_data):
    """Internal force f (n_dof,) and, if want_matrices, the CSR data of dF/dq and
    dF/dv. Le (n_el,), edofs (n_el, 6) reduced DOF or -1, csr_map (n_el, 6, 6) the CSR
    data position of each element entry or -1, D (n_el, 3, 3) the section matrices.
    Outputs are overwritten."""
    f[:] = 0.0
    if want_matrices:
        k_data[:] = 0.0
        c_data[:] = 0.0
    d, d_t, e, f_e = np.empty(6), np.empty(6), np.empty(3), np.empty(6)
    B, H, tmp = np.empty((3, 6)), np.empty((3, 6, 6)), np.empty((11, 6))
    k_e, c_e = np.empty((6, 6)), np.empty((6, 6))
    for el in range(Le.shape[0]):
        _gather(edofs[el], q, d)
        _gather(edofs[el], v, d_t)
        _kinematics(kind, Le[el], d, e, B, H, tmp)
        _resultants(B, H, D[el], e, d_t, eta, f_e, k_e, c_e, tmp)
        for i in range(6):
            gi = edofs[el, i]
            if gi < 0:
                continue
            f[gi] += f_e[i]
            if want_matrices:
                for j in range(6):
                    pos = csr_map[el, i, j]
                    if pos >= 0:
                        k_data[pos] += k_e[i, j]
                        c_data[pos] += c_e[i, j]


@njit(cache=True)
def _assemble_batch(kind, Le, edofs, csr_map, D, eta, Q, V, want_matrices, F, K_data, C_data):
    """_assemble at every column of Q, V (n_dof, n_t); F (n_dof, n_t), K_data and
    C_data (nnz, n_t) hold the internal forces and the CSR data per time sample."""
    f = np.empty(Q.shape[0])
    k_data = np.empty(K_data.shape[0])
    c_data = np.empty(C_data.shape[0])
    for t in range(Q.shape[1]):
        _assemble(kind, Le, edofs, csr_map, D, eta, np.ascontiguousarray(Q[:, t]),
                  np.ascontiguousarray(V[:, t]), want_matrices, f, k_data, c_data)
        F[:, t] = f
        if want_matrices:
            K_data[:, t] = k_data
            C_data[:, t] = c_data


@njit(cache=True)
def _strain_energy(kind, Le, edofs, D, q):
    """Sum over elements of e^T D e / 2 (the potential of f_int at eta = 0)."""
    d, e = np.empty(6), np.empty(3)
    B, H, tmp = np.empty((3, 6)), np.empty((3, 6, 6)), np.empty((4, 6))
    total = 0.0
    for el in range(Le.shape[0]):
        _gather(edofs[el], q, d)
        _kinematics(kind, Le[el], d, e, B, H, tmp)
        for i in range(3):
            for m in range(3):
                total += 0.5 * e[i] * D[el, i, m] * e[m]
    return total
