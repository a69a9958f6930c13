"""The interface every 2-D beam element formulation implements.

An element type is stateless but for its polynomial order: it names the numba kernel
that computes its strains and exact tangents at its integration points (fem._kernels),
and gives, in vectorised NumPy, the two post-processing quantities that depend on its
kinematics: the centreline angle at the tip node and the shape of the deformed
centreline inside an element.

Element DOFs are ``d = (u_0, w_0, theta_0, ..., u_p, w_p, theta_p)`` node by node
(displacements along the undeformed axis x and transverse z, section rotation theta from
x towards z) at the element's p + 1 nodes (fem.mesh); ``d`` may carry a trailing time
axis.
"""

from __future__ import annotations

import abc

import numpy as np


class ElementType(abc.ABC):
    """Contract of an element formulation.

    1. ``name`` : str, the key used by ``FEBeam(element=...)``; ``order`` : int, p.
    2. ``kernel_id`` : int, the selector of its kernel in :mod:`fem._kernels`.
    3. ``default_mass`` : "lumped" or "consistent" (fem.loads).
    4. ``points()`` -> (xi, weights) of its integration points on [0, 1], and
       ``shape_tables()`` -> (Nv, Nd) the shape values and xi-derivatives there,
       (n_gp, p + 1) (the corotational kernel needs none: zeros).
    5. ``section_matrices(Le, section)`` -> (n_gp, 3, 3) matrices D of the element's
       strain measures e at the points (integration weight included): strain energy
       sum_g e_g^T D_g e_g / 2.
    6. ``stiff`` : indices of the stiff (axial, shear) strain measures, whose resultants
       the mixed form of harmonic balance carries as unknowns (fem.mixed).
    7. ``tip_angle(Le, d)`` -> psi at the last node of an element, from the centreline
       tangent; ``shape(Le, d, xi)`` -> (x, z) of the deformed centreline at the element
       coordinates ``xi`` in [0, 1], relative to the undeformed position of node 0.
    """

    name: str
    kernel_id: int
    default_mass: str
    stiff: tuple[int, ...]
    order: int = 1

    @abc.abstractmethod
    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """(xi, weights) of the integration points on [0, 1]."""

    @abc.abstractmethod
    def shape_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(Nv, Nd), (n_gp, p + 1): shape values and xi-derivatives at the points."""

    @abc.abstractmethod
    def section_matrices(self, Le: float, section) -> np.ndarray:
        """(n_gp, 3, 3) stiffness of the strain measures at the points (kernel input)."""

    @abc.abstractmethod
    def tip_angle(self, Le: float, d: np.ndarray) -> np.ndarray:
        """Centreline angle psi at the last node, continuous with theta (any turns)."""

    @abc.abstractmethod
    def shape(self, Le: float, d: np.ndarray, xi: np.ndarray):
        """Deformed centreline offsets (x, z), shape ``xi.shape + d.shape[1:]``."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(order={self.order})"


def chord(Le: float, d: np.ndarray):
    """Chord vector of a deformed two-node element (dx, dz)."""
    return Le + d[3] - d[0], d[4] - d[1]


def angle_from_section(theta: np.ndarray, dx: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """Angle from the section direction t(theta) to the vector (dx, dz), in (-pi, pi]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.arctan2(c * dz - s * dx, c * dx + s * dz)
