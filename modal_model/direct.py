"""Literal, slow evaluation of the paper's Eq. (11): the test reference for the kernels.

Every nested integral of Eq. (11) is computed as written, by Gauss-Legendre quadrature on
its own interval ([0, 1] for the outer integral, [S, 1] for xi and [0, xi] for zeta), with
Phi_k evaluated directly at every point (no shared grid, no cumulative matrix, no
Lagrangian rewriting). The tip mass enters through the Dirac delta of the xi integral.
Two typographical slips of the printed Eq. (11) are read as the derivation (Eq. 10)
requires: inside the zeta integrals the basis is Phi_k(zeta), not Phi_k(S).

The body acceleration beyond the paper's (physics.case Eq. B1): the static weight's axial
part Gamma_g cos(theta) enters as the paper's gravity term (Eq. 5), the axial base
acceleration as its a_x term, and the transverse component G_z through its virtual work
as written, the transverse displacement's variation delta z(S) = int_0^S cos psi delta psi
integrated against the mass (1 + gamma delta(S - 1)) over S (Eq. B2 before the
integral identity that turns it into Eq. B3).
"""

from __future__ import annotations

import math

import numpy as np

from modal_model.basis import phi
from physics.case import Case


def _gauss(a: float, b: float, n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


def eq11_residual(case: Case, n_modes: int, q, v, a, tau: float, n_gauss: int = 64) -> np.ndarray:
    """Left-hand side of Eq. (11) for j = 1..N (slow: O(n_gauss^3 N))."""
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    psi = lambda S: phi(S, n_modes) @ q  # noqa: E731
    psi_t = lambda S: phi(S, n_modes) @ v  # noqa: E731
    psi_tt = lambda S: phi(S, n_modes) @ a  # noqa: E731
    forcing = case.a_x * math.sin(case.Omega * tau)
    G_x_static = case.static_gravity[0]
    G_z = case.Gamma_eff_z(tau)

    def inner(xi: float):
        """int_0^xi of the four zeta integrands of Eq. (11)."""
        z, wz = _gauss(0.0, xi, n_gauss)
        p, pt, ptt = psi(z), psi_t(z), psi_tt(z)
        s, c = np.sin(p), np.cos(p)
        return np.array(
            [wz @ (pt * s), wz @ (pt * c), wz @ (ptt * s + pt**2 * c), wz @ (ptt * c - pt**2 * s)]
        )

    def outer_xi(S: float):
        """int_S^1 (.) d xi of the inner integrals, with the tip-mass delta at xi = 1."""
        xi, wxi = _gauss(S, 1.0, n_gauss)
        inner_vals = np.array([inner(x) for x in xi])  # (n_gauss, 4)
        tip = inner(1.0)
        viscous = wxi @ inner_vals[:, :2]
        inertia = wxi @ inner_vals[:, 2:] + case.tip_mass_ratio * tip[2:]
        return viscous, inertia, (1.0 - S) + case.tip_mass_ratio

    S, wS = _gauss(0.0, 1.0, n_gauss)
    P, P2 = phi(S, n_modes), phi(S, n_modes, derivative=2)
    p = P @ q
    s, c = np.sin(p), np.cos(p)
    r = case.J_d * (P.T @ (wS * (P @ a)))  # rotary inertia
    r -= P.T @ (wS * (P2 @ (q + case.eta_d * v)))  # -int Phi_j Phi_k''
    r -= G_x_static * (P.T @ (wS * ((1.0 - S) + case.tip_mass_ratio) * s))  # gravity
    r += G_z * _transverse_virtual_work(case, n_modes, psi, n_gauss)
    for i, Si in enumerate(S):
        viscous, inertia, tail_mass = outer_xi(Si)
        integrand = (
            case.c_d * (s[i] * viscous[0] + c[i] * viscous[1])
            + s[i] * (inertia[0] + forcing * tail_mass)
            + c[i] * inertia[1]
        )
        r += wS[i] * P[i] * integrand
    return r


def _transverse_virtual_work(case: Case, n_modes: int, psi, n_gauss: int) -> np.ndarray:
    """dZ/dq_j (N,) of Z = int_0^1 (1 + gamma delta(S - 1)) z(S) dS, the mass-weighted
    transverse displacement, as written: int_0^1 int_0^S cos psi(zeta) Phi_j(zeta) d zeta
    dS + gamma int_0^1 cos psi Phi_j d zeta (its body force -G_z does the virtual work
    -G_z delta Z, so +G_z dZ/dq enters the residual)."""

    def inner(S: float) -> np.ndarray:
        z, wz = _gauss(0.0, S, n_gauss)
        return (wz * np.cos(psi(z))) @ phi(z, n_modes)

    S, wS = _gauss(0.0, 1.0, n_gauss)
    return wS @ np.array([inner(Si) for Si in S]) + case.tip_mass_ratio * inner(1.0)
