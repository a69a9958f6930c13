"""Numba kernels of the 2-D geometrically exact beam.

Everything here is dimensionless (EI = 1, m = 1, L = 1) and works on plain arrays:

* point kinematics ``_reissner_point`` (order-p Simo-Reissner element, at one of its p
  Gauss points) and ``_corotational_kinematics`` give three strain measures e(d), their
  gradient B (3, n_e) and Hessians H (3, n_e, n_e), with element DOFs
  ``d = (u_0, w_0, theta_0, ..., u_p, w_p, theta_p)`` node by node (n_e = 3 (p + 1));
* ``_element`` turns them, with the section matrices D (n_gp, 3, 3) (integration weights
  included) and the DOF rates ``v``, into the element residual and its exact
  derivatives with respect to the DOFs and their rates. In the displacement form the
  residual is the internal force f_e = sum_g B_g^T sigma_g. In the mixed
  (Hellinger-Reissner) form the resultants of the stiff strains (``stiff``) are unknowns
  sigma_s of their own, appended to the element vector, and the element adds their
  constitutive rows D_s (e_s + eta_d B_s v) - sigma_s (fem.mixed);
* assembly kernels that scatter the element data of all elements (and of many time
  samples, for harmonic balance) into the reduced vector and into the data arrays of a
  fixed CSR pattern through a precomputed map (COO index arrays -> CSR positions).

Kelvin-Voigt damping acts on the strain rates (Eq. 6): every section
resultant is ``stiffness * (strain + eta_d * strain_rate)``. The strain rate is
``B(d) v``; its derivative with respect to ``d`` (the ``H[v]`` terms below) is part of
the exact tangent. The section matrix must not couple stiff and other strains (true of
both elements: D is diagonal for Simo-Reissner, and the corotational axial row is
uncoupled).

The module is long because the element kernels of both formulations share their quadrature
loops and one assembly routine, which numba compiles together.
"""

from __future__ import annotations

import numpy as np
from numba import njit

REISSNER = 0
COROTATIONAL = 1


# --------------------------------------------------------------------------- kinematics
@njit(cache=True, nogil=True)
def _reissner_strains(Nv, Nd, Le, d):
    """Strains of the order-p Simo-Reissner element at one point with shape values Nv
    and xi-derivatives Nd (p + 1,).

    r' = (1 + u', w'), theta interpolated (additive 2-D rotations, hence objective for any
    angle), eps = r'.t - 1, gamma_s = r'.n, kappa = theta'. eps is written as
    u' c + w' s - 2 sin^2(theta / 2) to avoid cancellation."""
    du = 0.0
    b = 0.0
    theta = 0.0
    kappa = 0.0
    for i in range(Nv.shape[0]):
        du += Nd[i] * d[3 * i]
        b += Nd[i] * d[3 * i + 1]
        theta += Nv[i] * d[3 * i + 2]
        kappa += Nd[i] * d[3 * i + 2]
    du /= Le
    b /= Le
    kappa /= Le
    c = np.cos(theta)
    s = np.sin(theta)
    half = np.sin(0.5 * theta)
    eps = du * c + b * s - 2.0 * half * half
    gam = -(1.0 + du) * s + b * c
    return eps, gam, kappa, c, s


@njit(cache=True, nogil=True)
def _reissner_point(Nv, Nd, Le, d, e, B, H, tmp, hessian):
    """Simo-Reissner element of order p at one Gauss point: e, B and (``hessian``) H.

    e = (eps, gamma_s, kappa); with a = 1 + u', b = w' and theta at the point:
    B_eps = c a_d + s b_d + gamma theta_d, B_gamma = -s a_d + c b_d - (1 + eps) theta_d,
    B_kappa = kappa_d; H_eps = sym(theta_d, -s a_d + c b_d) - (1 + eps) theta_d^2,
    H_gamma = -sym(theta_d, c a_d + s b_d) - gamma theta_d^2, H_kappa = 0.
    tmp : (>= 3, n_e) scratch rows."""
    eps, gam, kappa, c, s = _reissner_strains(Nv, Nd, Le, d)
    e[0], e[1], e[2] = eps, gam, kappa
    n = d.shape[0]
    g1 = tmp[0]  # -s a_d + c b_d
    g2 = tmp[1]  # c a_d + s b_d
    dt = tmp[2]  # theta_d
    tmp[:3, :n] = 0.0
    for i in range(Nv.shape[0]):
        nd = Nd[i] / Le
        g1[3 * i], g1[3 * i + 1] = -s * nd, c * nd
        g2[3 * i], g2[3 * i + 1] = c * nd, s * nd
        dt[3 * i + 2] = Nv[i]
    for j in range(n):
        B[0, j] = g2[j] + gam * dt[j]
        B[1, j] = g1[j] - (1.0 + eps) * dt[j]
        B[2, j] = 0.0
    for i in range(Nv.shape[0]):
        B[2, 3 * i + 2] = Nd[i] / Le
    if not hessian:
        return
    for i in range(n):
        for j in range(n):
            tt = dt[i] * dt[j]
            H[0, i, j] = dt[i] * g1[j] + g1[i] * dt[j] - (1.0 + eps) * tt
            H[1, i, j] = -(dt[i] * g2[j] + g2[i] * dt[j]) - gam * tt
            H[2, i, j] = 0.0


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def _corotational_kinematics(Le, d, e, B, H, tmp, hessian):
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
    if not hessian:
        return
    for i in range(6):
        for j in range(6):
            H[0, i, j] = z[i] * z[j] / ln
            H[1, i, j] = (r[i] * z[j] + z[i] * r[j]) / (ln * ln)
            H[2, i, j] = H[1, i, j]


@njit(cache=True, nogil=True)
def _kinematics(kind, Nv, Nd, Le, d, e, B, H, tmp, hessian=True):
    """Strain measures e (3,), B = de/dd (3, n_e) and, with ``hessian`` (a residual
    alone needs none), H = d2e/dd2 (3, n_e, n_e) at one integration point (shape values
    Nv, Nd; unused by the corotational element)."""
    if kind == REISSNER:
        _reissner_point(Nv, Nd, Le, d, e, B, H, tmp, hessian)
    else:
        _corotational_kinematics(Le, d, e, B, H, tmp, hessian)


# --------------------------------------------------------------------------- element
@njit(cache=True, nogil=True)
def _element(
    kind,
    Nv,
    Nd,
    Le,
    D,
    stiff,
    eta,
    d,
    v,
    sig,
    want_matrices,
    r_e,
    k_e,
    c_e,
    e,
    B,
    H,
    tmp,
    c_k=1.0,
    c_c=1.0,
    combined=False,
):
    """Residual r_e and, if want_matrices, the exact tangents k_e = d r_e / d(d, sigma),
    c_e = d r_e / d(v) of one element (overwritten), summed over its n_gp integration
    points (a residual alone skips the n_e^2 loops: a third of the cost). ``combined``:
    k_e receives c_k k_e + c_c c_e instead and c_e is left alone (the effective tangent
    of an implicit step in a quarter less time).

    Element vector (d (n_e,), sigma (n_gp n_s,)): sigma are the resultants of the stiff
    strains ``stiff`` (n_s,) at each point, present in the mixed form (n_s >= 1) only.
    Displacement form: r_e = sum_g B^T D (e + eta B v), k_e = B^T D (B + eta H[v]) +
    sum_i sigma_i H_i, c_e = eta B^T D B. Mixed form: the stiff rows of sigma are the
    unknowns, their force is B_s^T sigma_s (k_e: sigma_s H_s and the column B_s^T), and
    each adds the constitutive row D_s (e_s + eta B_s v) - sigma_s with its derivatives
    D_s (B_s + eta H_s[v]), -1 and eta D_s B_s. tmp : (>= 8, n_e) scratch rows."""
    n = d.shape[0]
    n_s = stiff.shape[0]
    r_e[:] = 0.0
    if want_matrices:
        k_e[:, :] = 0.0
        if not combined:
            c_e[:, :] = 0.0
    k_w = c_k if combined else 1.0  # the weight of d r_e / d(d, sigma)
    Hv, total, sigma = tmp[3:6], tmp[6], tmp[7]
    is_stiff = np.zeros(3, dtype=np.bool_)
    for k in range(n_s):
        is_stiff[stiff[k]] = True
    for g in range(D.shape[0]):
        _kinematics(kind, Nv[g], Nd[g], Le, d, e, B, H, tmp, want_matrices)
        for i in range(3):
            rate = 0.0
            for j in range(n):
                if want_matrices:
                    acc = 0.0
                    for l in range(n):
                        acc += H[i, j, l] * v[l]
                    Hv[i, j] = acc
                rate += B[i, j] * v[j]
            total[i] = e[i] + eta * rate
        for i in range(3):
            acc = 0.0
            for m in range(3):
                if not is_stiff[m]:
                    acc += D[g, i, m] * total[m]
            sigma[i] = acc
        for k in range(n_s):
            i = stiff[k]
            row = n + g * n_s + k
            sigma[i] = sig[g * n_s + k]
            r_e[row] = D[g, i, i] * total[i] - sigma[i]
            if not want_matrices:
                continue
            k_e[row, row] = -k_w
            for j in range(n):
                k_e[j, row] = k_w * B[i, j]
                if combined:
                    k_e[row, j] = D[g, i, i] * ((c_k + c_c * eta) * B[i, j] + c_k * eta * Hv[i, j])
                else:
                    k_e[row, j] = D[g, i, i] * (B[i, j] + eta * Hv[i, j])
                    c_e[row, j] = eta * D[g, i, i] * B[i, j]
        for j in range(n):
            acc = 0.0
            for i in range(3):
                acc += B[i, j] * sigma[i]
            r_e[j] += acc
        if not want_matrices:
            continue
        # the tangents as sums of 3 outer products with DC = D B (in the kinematics'
        # scratch rows) and DB = D (B + eta H[v]) (over H[v]): a third of the products
        # of the triple sum
        DC, DB = tmp[:3], Hv
        _section_product(D[g], is_stiff, B, DC)
        for i in range(3):
            for l in range(n):
                DB[i, l] = B[i, l] + eta * Hv[i, l]
        _section_product(D[g], is_stiff, DB, DB)
        if combined:  # B^T (c_k DB + c_c eta DC): both in one product
            for i in range(3):
                for l in range(n):
                    DB[i, l] = c_k * DB[i, l] + c_c * eta * DC[i, l]
        for j in range(n):  # rows as axpys over contiguous rows (vectorised)
            k_row, c_row = k_e[j], c_e[j]
            for i in range(3):
                s_i, b_ij, eb_ij = k_w * sigma[i], B[i, j], eta * B[i, j]
                H_ij, DB_i, DC_i = H[i, j], DB[i], DC[i]
                if combined:
                    for l in range(n):
                        k_row[l] += s_i * H_ij[l] + b_ij * DB_i[l]
                    continue
                for l in range(n):
                    k_row[l] += s_i * H_ij[l] + b_ij * DB_i[l]
                    c_row[l] += eb_ij * DC_i[l]


@njit(cache=True, nogil=True)
def _section_product(D_g, is_stiff, X, out):
    """out = D_g X (3, n) over the non-stiff strains (zero rows for the stiff ones),
    column by column, so that out may be X."""
    for l in range(X.shape[1]):
        column = (X[0, l], X[1, l], X[2, l])
        for i in range(3):
            acc = 0.0
            if not is_stiff[i]:
                for m in range(3):
                    if not is_stiff[m]:
                        acc += D_g[i, m] * column[m]
            out[i, l] = acc


# --------------------------------------------------------------------------- assembly
@njit(cache=True, nogil=True)
def _gather(edofs_e, x, out):
    """Element values from the reduced vector; clamped DOFs (index -1) are zero."""
    for i in range(edofs_e.shape[0]):
        out[i] = x[edofs_e[i]] if edofs_e[i] >= 0 else 0.0


@njit(cache=True, nogil=True)
def _assemble(
    kind,
    Nv,
    Nd,
    Le,
    edofs,
    csr_map,
    D,
    stiff,
    eta,
    y,
    v,
    want_matrices,
    r,
    k_data,
    c_data,
    c_k=1.0,
    c_c=1.0,
    combined=False,
):
    """Residual r and, if want_matrices, the CSR data of dr/dy and dr/dv of all elements
    (``combined``: of c_k dr/dy + c_c dr/dv in k_data, c_data unused; :func:`_element`).

    Nv, Nd (n_gp, p + 1) shape values and xi-derivatives at the integration points;
    Le (n_el,); edofs (n_el, n_l) global index of each element entry (its DOFs, then its
    resultant unknowns in the mixed form) or -1 (clamped); csr_map (n_el, n_l, n_l) the
    CSR data position of each element entry or -1; D (n_el, n_gp, 3, 3) the section
    matrices; stiff (n_s,) the strains with resultant unknowns (empty: displacement form).
    y, v : unknowns and their rates (rates of the resultants unused). Outputs overwritten.
    """
    r[:] = 0.0
    if want_matrices:
        k_data[:] = 0.0
        if not combined:
            c_data[:] = 0.0
    n_l = edofs.shape[1]
    n = n_l - D.shape[1] * stiff.shape[0]
    yl, vl = np.empty(n_l), np.empty(n_l)
    r_e, k_e, c_e = np.empty(n_l), np.empty((n_l, n_l)), np.empty((n_l, n_l))
    e, B, H, tmp = np.empty(3), np.empty((3, n)), np.empty((3, n, n)), np.empty((8, n))
    for el in range(Le.shape[0]):
        _gather(edofs[el], y, yl)
        _gather(edofs[el], v, vl)
        _element(
            kind,
            Nv,
            Nd,
            Le[el],
            D[el],
            stiff,
            eta,
            yl[:n],
            vl[:n],
            yl[n:],
            want_matrices,
            r_e,
            k_e,
            c_e,
            e,
            B,
            H,
            tmp,
            c_k,
            c_c,
            combined,
        )
        for i in range(n_l):
            gi = edofs[el, i]
            if gi < 0:
                continue
            r[gi] += r_e[i]
            if want_matrices:
                for j in range(n_l):
                    pos = csr_map[el, i, j]
                    if pos >= 0:
                        k_data[pos] += k_e[i, j]
                        if not combined:
                            c_data[pos] += c_e[i, j]


@njit(cache=True, nogil=True)
def _assemble_batch(
    kind, Nv, Nd, Le, edofs, csr_map, D, stiff, eta, Y, V, want_matrices, R, K_data, C_data
):
    """_assemble at every column of Y, V (n, n_t); R (n, n_t), K_data and C_data
    (nnz, n_t) hold the residuals and the CSR data per time sample."""
    r = np.empty(Y.shape[0])
    k_data = np.empty(K_data.shape[0])
    c_data = np.empty(C_data.shape[0])
    for t in range(Y.shape[1]):
        _assemble(
            kind,
            Nv,
            Nd,
            Le,
            edofs,
            csr_map,
            D,
            stiff,
            eta,
            np.ascontiguousarray(Y[:, t]),
            np.ascontiguousarray(V[:, t]),
            want_matrices,
            r,
            k_data,
            c_data,
        )
        R[:, t] = r
        if want_matrices:
            K_data[:, t] = k_data
            C_data[:, t] = c_data


@njit(cache=True, nogil=True)
def _strains(kind, Nv, Nd, Le, edofs, q):
    """Strain measures at every integration point, (n_el, n_gp, 3)."""
    n = edofs.shape[1]
    d, e = np.empty(n), np.empty(3)
    B, H, tmp = np.empty((3, n)), np.empty((3, n, n)), np.empty((3, n))
    out = np.empty((Le.shape[0], Nv.shape[0], 3))
    for el in range(Le.shape[0]):
        _gather(edofs[el], q, d)
        for g in range(Nv.shape[0]):
            _kinematics(kind, Nv[g], Nd[g], Le[el], d, e, B, H, tmp, False)
            out[el, g] = e
    return out
