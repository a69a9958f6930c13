"""Inertia, viscous damping and the body-acceleration loads (Eqs. 6, 10 and B1).

In the clamp frame every material point feels the uniform body force -(G_x, G_z)(tau)
per unit mass (physics.case Eq. B1; upright G_x = Gamma_eff = Gamma - a_x sin(Omega tau),
Eq. 10): distributed loads -G_x along x and -G_z along z on the beam (unit mass per
length) and gamma times them on the tip mass. Viscous damping -c_d v per unit length acts
on the beam translations only (Eq. 6).

Mass: the element's mass of its Lagrange interpolation (fem.gll) per translation (unit
mass per length) and for the rotation (rotary inertia rho I = J_d), either consistent,
int l_i l_j dS by p + 1 Gauss points (exact), or lumped by the GLL quadrature on the
element's own nodes (diagonal; Le/2 [[1, 0], [0, 1]] for p = 1), plus the point mass
gamma on the tip translations (no rotary inertia of the tip mass). The viscous matrix is
c_d times the translational beam mass. Dead loads: no load stiffness; their consistent
nodal values int l_i dS equal the GLL weights (exact: degree p).
"""

from __future__ import annotations

import numpy as np

from fem.gll import gauss_points, gll_nodes, lagrange
from fem.mesh import THETA, BeamMesh, CsrPattern, U, W
from physics.errors import BadInput

MASS_KINDS = ("lumped", "consistent")


def reference_mass(order: int, kind: str) -> np.ndarray:
    """(p + 1, p + 1) mass int_0^1 l_i l_j dxi of the element's Lagrange basis."""
    nodes, weights = gll_nodes(order)
    if kind == "lumped":
        return np.diag(weights)
    if kind != "consistent":
        raise BadInput(f"mass must be one of {MASS_KINDS}, got {kind!r}")
    xi, w = gauss_points(order + 1)
    Nv, _ = lagrange(nodes, xi)
    return Nv.T @ (w[:, None] * Nv)


def _element_matrix(
    Le: float, m_ref: np.ndarray, translational: float, rotary: float
) -> np.ndarray:
    """(n_e, n_e) element mass, DOF order node by node (u, w, theta)."""
    n_nodes = m_ref.shape[0]
    m = np.zeros((3 * n_nodes, 3 * n_nodes))
    for comp, weight in zip((U, W, THETA), (translational, translational, rotary)):
        idx = 3 * np.arange(n_nodes) + comp
        m[np.ix_(idx, idx)] = weight * Le * m_ref
    return m


def _assemble_constant(
    mesh: BeamMesh, pattern: CsrPattern, m_ref: np.ndarray, translational: float, rotary: float
) -> np.ndarray:
    """CSR data (nnz,) on ``pattern`` of the interpolation mass with weights."""
    data = np.zeros(pattern.nnz)
    for e, Le in enumerate(mesh.Le):
        m_e = _element_matrix(Le, m_ref, translational, rotary)
        n = m_e.shape[0]  # the element's DOFs (then any resultants)
        where = pattern.element_map[e][:n, :n]
        live = where >= 0
        np.add.at(data, where[live], m_e[live])
    return data


def mass_data(
    mesh: BeamMesh, pattern: CsrPattern, J_d: float, gamma: float, kind: str
) -> np.ndarray:
    """CSR data of M: beam (unit mass per length, rotary J_d) plus the tip mass gamma."""
    data = _assemble_constant(mesh, pattern, reference_mass(mesh.order, kind), 1.0, J_d)
    for comp in (U, W):
        tip = mesh.dof(mesh.tip_node, comp)
        data[pattern.position(tip, tip)] += gamma
    return data


def viscous_data(mesh: BeamMesh, pattern: CsrPattern, c_d: float, kind: str) -> np.ndarray:
    """CSR data of C_visc = c_d times the translational beam mass (Eq. 6; no tip mass)."""
    return _assemble_constant(mesh, pattern, reference_mass(mesh.order, kind), c_d, 0.0)


def gravity_shape(mesh: BeamMesh, gamma: float, component: int = U) -> np.ndarray:
    """g (n_dof,) with f_ext(tau) = G(tau) g: consistent nodal loads of the distributed
    body force -G (Le times the GLL weights) plus -gamma G at the tip, along x (the axial
    G_x = Gamma_eff, ``component`` U) or z (the transverse G_z, ``component`` W)."""
    weights = gll_nodes(mesh.order)[1]
    nodal = np.zeros(mesh.n_nodes)
    np.add.at(nodal, mesh.element_nodes, mesh.Le[:, None] * weights[None, :])
    nodal[-1] += gamma
    g = np.zeros(mesh.n_dof)
    g[component::3] = -nodal[1:]
    return g
