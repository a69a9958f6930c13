"""Inertia, viscous damping and the effective-gravity loads (SPEC sections 2 and 4).

In the clamp frame every material point feels the axial body force -Gamma_eff(tau)
per unit mass, Gamma_eff = Gamma - a_x sin(Omega tau) (Eq. 10): a distributed load
-Gamma_eff along -x on the beam (unit mass per length) and -gamma Gamma_eff on the tip
mass. Viscous damping -c_d v per unit length acts on the beam translations only (Eq. 6).

Mass: the element's mass of linear interpolation per translation (unit mass per
length) and for the rotation (rotary inertia rho I = J_d), either consistent,
Le/6 [[2, 1], [1, 2]], or lumped (row sum), Le/2 [[1, 0], [0, 1]], as the element type
chooses (``ElementType.lumped_mass``), plus the point mass gamma on the tip translations
(no rotary inertia of the tip mass). The viscous matrix is c_d times the translational
beam mass. Dead loads: no load stiffness.
"""
from __future__ import annotations

import numpy as np

from fem.mesh import THETA, U, W, BeamMesh, CsrPattern

_CONSISTENT = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
_LUMPED = np.eye(2) / 2.0


def _element_matrix(Le: float, translational: float, rotary: float, lumped: bool) -> np.ndarray:
    """(6, 6) mass of linear interpolation, DOF order (u1, w1, t1, u2, w2, t2)."""
    m = np.zeros((6, 6))
    weights = (translational, translational, rotary)
    for comp, weight in zip((U, W, THETA), weights):
        idx = [comp, 3 + comp]
        m[np.ix_(idx, idx)] = weight * Le * (_LUMPED if lumped else _CONSISTENT)
    return m


def _assemble_constant(mesh: BeamMesh, pattern: CsrPattern, translational: float,
                       rotary: float, lumped: bool) -> np.ndarray:
    """CSR data (nnz,) on ``pattern`` of the linear-interpolation mass with weights."""
    data = np.zeros(pattern.nnz)
    for e, Le in enumerate(mesh.Le):
        m_e = _element_matrix(Le, translational, rotary, lumped)
        live = pattern.element_map[e] >= 0
        np.add.at(data, pattern.element_map[e][live], m_e[live])
    return data


def mass_data(mesh: BeamMesh, pattern: CsrPattern, J_d: float, gamma: float,
              lumped: bool) -> np.ndarray:
    """CSR data of M: beam (unit mass per length, rotary J_d) plus the tip mass gamma."""
    data = _assemble_constant(mesh, pattern, 1.0, J_d, lumped)
    for comp in (U, W):
        tip = mesh.dof(mesh.n_el, comp)
        data[pattern.position(tip, tip)] += gamma
    return data


def viscous_data(mesh: BeamMesh, pattern: CsrPattern, c_d: float, lumped: bool) -> np.ndarray:
    """CSR data of C_visc = c_d times the translational beam mass (Eq. 6; no tip mass)."""
    return _assemble_constant(mesh, pattern, c_d, 0.0, lumped)


def gravity_shape(mesh: BeamMesh, gamma: float) -> np.ndarray:
    """g (n_dof,) with f_ext(tau) = Gamma_eff(tau) g: consistent nodal loads of the
    distributed -Gamma_eff (Le / 2 per node) plus -gamma Gamma_eff at the tip, along x."""
    nodal = np.zeros(mesh.n_el + 1)
    np.add.at(nodal, mesh.mesh.t[0], 0.5 * mesh.Le)
    np.add.at(nodal, mesh.mesh.t[1], 0.5 * mesh.Le)
    nodal[-1] += gamma
    g = np.zeros(mesh.n_dof)
    g[U::3] = -nodal[1:]
    return g
