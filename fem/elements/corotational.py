"""Two-node corotational element (Crisfield; Battini) with an Euler-Bernoulli local
element.

The rigid motion of the chord is removed: with l_n the current chord length and
(c, s) its direction, the local deformations are the stretch u_l = l_n - L0 and the
nodal rotations relative to the chord, theta_bar_i, taken as the angle from the chord to
the section i (atan2 in the section frame of the continuous nodal rotation theta_i).
The chord angle itself is never formed modulo 2 pi, so a rigid rotation of any angle
(several full turns included) gives zero local deformation and zero forces exactly;
the only limit is |theta_bar_i| < pi inside one element. The local element is the
linear Euler-Bernoulli one: N = EA u_l / L0, (M1, M2) = EI/L0 [[4, 2], [2, 4]] theta_bar
(Kelvin-Voigt on their rates: the axial and bending strain rates of the local element).
Inextensible and unshearable limit: psi = theta at the
nodes, so psi_tip = theta_tip.

Inertia: the constant consistent mass of linear interpolation of the translations plus
the rotary inertia rho I with linear interpolation of theta (fem.loads). Written in the
global frame it is invariant under rigid motions and needs no gyroscopic or
configuration-dependent terms (Crisfield's choice), so the residual stays linear in the
acceleration and dr/da is constant; the price is order-2 convergence of the
frequencies, the same order as the corotational kinematics themselves. The cubic
inertia of Le, Battini & Hjiaj (2014) is not used: it makes M depend on q and adds
convective terms to the residual and its tangents. Measured on the default case
(gravity, tip mass), the first-frequency error at 8/16/32/64 elements is 3.2e-4,
7.9e-5, 1.9e-5, 4.5e-6 (the lumped mass gives 2.2e-3 ... 3.4e-5).
"""

from __future__ import annotations

import numpy as np

from fem._kernels import COROTATIONAL
from fem.elements.base import ElementType, angle_from_section, chord
from physics.errors import BadInput


class Corotational(ElementType):
    name = "corotational"
    kernel_id = COROTATIONAL
    default_mass = "consistent"
    stiff = (0,)

    def __init__(self, order: int = 1):
        if order != 1:
            raise BadInput(
                f"order must be 1 for the corotational element (two nodes), got {order!r}"
            )

    def points(self):
        """One nominal point: the local element's deformations are element-wide."""
        return np.array([0.5]), np.array([1.0])

    def shape_tables(self):
        return np.zeros((1, 2)), np.zeros((1, 2))

    def section_matrices(self, Le, section):
        """Linear Euler-Bernoulli local element on (u_l, theta_bar1, theta_bar2):
        EA/L0 for the stretch, EI/L0 [[4, 2], [2, 4]] for the end rotations."""
        EI = section.EI / Le
        return np.array(
            [[[section.EA / Le, 0.0, 0.0], [0.0, 4.0 * EI, 2.0 * EI], [0.0, 2.0 * EI, 4.0 * EI]]]
        )

    def tip_angle(self, Le, d):
        return np.asarray(d[5], dtype=float)

    def shape(self, Le, d, xi):
        """Chord plus the cubic (Hermite) local deflection of the local element."""
        dx, dz = chord(Le, d)
        ln = np.hypot(dx, dz)
        c, s = dx / ln, dz / ln
        tb1 = -angle_from_section(d[2], dx, dz)
        tb2 = -angle_from_section(d[5], dx, dz)
        xi = np.asarray(xi, dtype=float)
        xi = xi.reshape(xi.shape + (1,) * np.ndim(dx))
        w_l = ln * ((xi - 2 * xi**2 + xi**3) * tb1 + (xi**3 - xi**2) * tb2)
        return d[0] + xi * dx - w_l * s, d[1] + xi * dz + w_l * c
