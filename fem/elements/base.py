"""The interface every 2-D beam element formulation implements.

An element type is stateless: it names the numba kernel that computes its internal
force and exact tangents (fem._kernels), and gives, in vectorised NumPy, the two
post-processing quantities that depend on its kinematics: the centreline angle at the
tip node and the shape of the deformed centreline inside an element.

Element DOFs are ``d = (u1, w1, theta1, u2, w2, theta2)`` (displacements along the
undeformed axis x and transverse z, section rotation theta from x towards z); ``d`` may
carry a trailing time axis.
"""
from __future__ import annotations

import abc

import numpy as np


class ElementType(abc.ABC):
    """Contract of an element formulation.

    1. ``name`` : str, the key used by ``FEBeam(element=...)``.
    2. ``kernel_id`` : int, the selector of its kernel in :mod:`fem._kernels`.
    3. ``lumped_mass`` : bool, lumped (row-sum) rather than consistent mass of linear
       interpolation (fem.loads).
    4. ``section_matrix(Le, section)`` -> (3, 3) matrix D of the element's strain
       measures e (integration weight included): strain energy e^T D e / 2.
    5. ``tip_angle(Le, d)`` -> psi at node 2 of an element, from the centreline tangent.
    6. ``shape(Le, d, xi)`` -> (x, z) of the deformed centreline at the element
       coordinates ``xi`` in [0, 1], relative to the deformed position of node 1.
    """

    name: str
    kernel_id: int
    lumped_mass: bool

    @abc.abstractmethod
    def section_matrix(self, Le: float, section) -> np.ndarray:
        """(3, 3) stiffness of the element's three strain measures (kernel input)."""

    @abc.abstractmethod
    def tip_angle(self, Le: float, d: np.ndarray) -> np.ndarray:
        """Centreline angle psi at node 2, continuous with theta (any number of turns)."""

    @abc.abstractmethod
    def shape(self, Le: float, d: np.ndarray, xi: np.ndarray):
        """Deformed centreline offsets (x, z), shape ``xi.shape + d.shape[1:]``."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def chord(Le: float, d: np.ndarray):
    """Chord vector of the deformed element (dx, dz)."""
    return Le + d[3] - d[0], d[4] - d[1]


def angle_from_section(theta: np.ndarray, dx: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """Angle from the section direction t(theta) to the vector (dx, dz), in (-pi, pi]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.arctan2(c * dz - s * dx, c * dx + s * dz)
