"""Simo-Reissner element of any order p = 1..10 with reduced (p-point Gauss) integration.

Kinematics: u, w and theta are interpolated with the Lagrange
polynomials of the p + 1 Gauss-Lobatto-Legendre nodes (fem.gll); at each integration
point r' = (1 + u', w'), and the strains are eps = r'.t(theta) - 1 (axial),
gamma_s = r'.n(theta) (shear), kappa = theta' (bending), with the real section
EA = 12 (L/h)^2 and GA_s = k E A / (2 (1 + nu)). In 2-D rotations add, so the
interpolated rotation is objective for any angle.

Why p Gauss points. r' is a polynomial of degree p - 1 and theta of degree p, so the
full rule (p + 1 points) would ask the shear strain to vanish at p + 1 points in the thin
limit, one condition more than a degree-p theta and a degree-(p - 1) w' can meet in
every element without bending: shear locking, and likewise membrane locking of eps once
the element curves. With p points, the Gauss points of the degree-p interpolation are its
superconvergent (Barlow) points for first derivatives, the constraints number exactly the
p free coefficients of w' - theta, and the bending energy (kappa^2, degree 2p - 2) is
still integrated exactly. The only price is zero-energy modes, and there are none in a
clamped beam: the p-point rule still ranks the stiffness of each element 3 (p + 1) - 3
(tests/test_fem_kernels.py checks the rank). p = 1 is the classical one-point element.

The tip angle is psi_tip = theta_tip + phi, with phi = atan2(gamma_s, 1 + eps) the shear
angle (from the section direction to the tangent), extrapolated to the tip from its
values at the p Gauss points by their Lagrange polynomial (constant for p = 1). This is
continuous with theta through any number of turns.

Inertia: lumped (GLL quadrature on the element's nodes: the row sum Le/2 for p = 1; for
p >= 2 the diagonal mass of spectral elements, exact to degree 2p - 1) or consistent
(p + 1 Gauss points, exact), for the translations and the rotary inertia (fem.loads).
Measured on the default case (gravity, tip mass) at p = 1, the first-frequency error at
8/16/32/64 elements is 1.3e-4, 3.2e-5, 7.8e-6, 1.9e-6 with the lumped mass and 2.0e-3,
5.1e-4, 1.3e-4, 3.2e-5 with the consistent one (both order 2): with one-point
integration the consistent mass adds its over-stiffening to the element's, the lumped
mass largely cancels it (the classical pairing).
"""

from __future__ import annotations

import numpy as np

from fem._kernels import REISSNER
from fem.elements.base import ElementType, angle_from_section
from fem.gll import MAX_ORDER, gauss_points, gll_nodes, lagrange
from physics.errors import BadInput


class Reissner(ElementType):
    name = "reissner"
    kernel_id = REISSNER
    default_mass = "lumped"
    stiff = (0, 1)

    def __init__(self, order: int = 1):
        if (
            isinstance(order, bool)
            or not isinstance(order, (int, np.integer))
            or not 1 <= order <= MAX_ORDER
        ):
            raise BadInput(f"order must be an integer in [1, {MAX_ORDER}], got {order!r}")
        self.order = int(order)
        self._nodes = gll_nodes(self.order)[0]
        self._xi_g, self._w_g = gauss_points(self.order)
        self._Nv, self._Nd = lagrange(self._nodes, self._xi_g)
        # Lagrange polynomials of the Gauss points at the tip: extrapolates phi
        self._to_tip = lagrange(self._xi_g, np.array(1.0))[0]

    def points(self):
        return self._xi_g, self._w_g

    def shape_tables(self):
        return self._Nv, self._Nd

    def section_matrices(self, Le, section):
        """w_g Le diag(EA, GA_s, EI) for (eps, gamma_s, kappa) at each Gauss point."""
        D = np.diag([section.EA, section.GA_s, section.EI])
        return Le * self._w_g[:, None, None] * D

    def _tangent(self, Le, d, Nd):
        """r' = (1 + u', w') at points with shape derivatives Nd (n, p + 1)."""
        u, w = d[0::3], d[1::3]
        return 1.0 + np.tensordot(Nd, u, axes=1) / Le, np.tensordot(Nd, w, axes=1) / Le

    def tip_angle(self, Le, d):
        d = np.asarray(d, dtype=float)
        a, b = self._tangent(Le, d, self._Nd)
        theta_g = np.tensordot(self._Nv, d[2::3], axes=1)
        phi_g = angle_from_section(theta_g, a, b)
        return d[-1] + np.tensordot(self._to_tip, phi_g, axes=1)

    def shape(self, Le, d, xi):
        d = np.asarray(d, dtype=float)
        xi = np.asarray(xi, dtype=float)
        Nv, _ = lagrange(self._nodes, xi)
        return xi.reshape(xi.shape + (1,) * (d.ndim - 1)) * Le + np.tensordot(
            Nv, d[0::3], axes=1
        ), np.tensordot(Nv, d[1::3], axes=1)
