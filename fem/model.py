"""FEBeam: the 2-D geometrically exact finite-element beam as a MechanicalSystem.

Semi-discrete equations of motion in the clamp frame (SPEC section 4, Eq. 6, Eq. 10):

    r(q, v, a, tau) = M a + C_visc v + f_int(q, v) - Gamma_eff(tau) g = 0,

with M the constant mass (beam, rotary J_d, tip mass gamma), C_visc = c_d times the
translational beam mass, f_int the element internal forces with Kelvin-Voigt damping
on the strain rates, and g the effective-gravity load shape (fem.loads). The Jacobians
are dr/dq = d f_int/dq, dr/dv = C_visc + d f_int/dv and dr/da = M, all CSR matrices on
one sparsity pattern (that of the element couplings), assembled in numba kernels.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem import _kernels
from fem.elements import get_element
from fem.loads import gravity_shape, mass_data, viscous_data
from fem.mesh import THETA, U, W, BeamMesh, CsrPattern
from fem.section import Section
from physics.case import Case



@dataclass(frozen=True)
class BatchJacobians:
    """Jacobians at n_t time samples on one CSR pattern (for harmonic balance).

    ``indptr`` and ``indices`` describe the common CSR structure of all matrices;
    ``dq`` and ``dv`` are (nnz, n_t) data arrays of dr/dq and dr/dv at each sample and
    ``da`` the (nnz,) data of the constant dr/da = M. ``matrix(name, k)`` builds one CSR
    matrix; element-level sums (for example sum_k w_k dq[:, k]) can be formed directly on
    the data arrays.
    """

    indptr: np.ndarray
    indices: np.ndarray
    dq: np.ndarray
    dv: np.ndarray
    da: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        n = self.indptr.shape[0] - 1
        return n, n

    def matrix(self, name: str, k: int | None = None) -> sp.csr_matrix:
        """CSR matrix of ``name`` in {"dq", "dv", "da"} at sample k (da needs no k)."""
        if name not in ("dq", "dv", "da"):
            raise ValueError(f"name must be one of 'dq', 'dv', 'da', got {name!r}")
        data = self.da if name == "da" else getattr(self, name)[:, k]
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)


class FEBeam:
    """Geometrically exact 2-D finite-element cantilever with tip mass (SPEC section 4).

    Parameters
    ----------
    case : the frozen dimensionless case (Eq. 9); ``Case.paper()`` when None.
    n_el : number of elements, integer in [1, 4096].
    element : "reissner" (linear Simo-Reissner, reduced integration) or
        "corotational" (Crisfield/Battini, Euler-Bernoulli local element).
    grading : mesh grading exponent > 0, nodes at S_i = (i / n_el)^grading.

    Unknowns: q = (u, w, theta) at nodes 1..n_el (node 0 clamped), n_dof = 3 n_el.

    Examples
    --------
    >>> beam = FEBeam(Case.paper(level=0.20), n_el=16, element="corotational")
    >>> from fem.states import initial_state
    >>> q0, v0 = initial_state(beam, w_tip=0.05)
    >>> round(float(beam.tip(q0)[1]), 12)
    0.05
    """

    def __init__(self, case: Case | None = None, n_el: int = 16, element: str = "reissner",
                 grading: float = 1.0) -> None:
        case = Case.paper() if case is None else case
        if not isinstance(case, Case):
            raise ValueError(f"case must be a physics.case.Case, got {type(case).__name__}")
        self.params = case
        self.element = get_element(element)
        self.mesh = BeamMesh(n_el=n_el, grading=grading)
        self.section = Section.from_case(case)
        self.n_dof = self.mesh.n_dof
        self._Le = np.ascontiguousarray(self.mesh.Le)
        self._edofs = np.ascontiguousarray(self.mesh.edofs)
        self._pattern = CsrPattern.from_edofs(self._edofs, self.n_dof)
        self._D = np.ascontiguousarray(
            [self.element.section_matrix(Le, self.section) for Le in self._Le])
        lumped = self.element.lumped_mass
        self._M_data = mass_data(self.mesh, self._pattern, case.J_d, case.gamma, lumped)
        self._C_data = viscous_data(self.mesh, self._pattern, case.c_d, lumped)
        self._M = self._csr(self._M_data.copy())
        self._M.data.flags.writeable = False  # shared by every jacobians() call
        self._C = self._csr(self._C_data)
        self._g = gravity_shape(self.mesh, case.gamma)

    # --- construction ---------------------------------------------------------------
    def with_params(self, **changes) -> "FEBeam":
        """A new model with the case fields ``changes`` (Omega, a_x, Gamma...) replaced."""
        return FEBeam(self.params.replace(**changes), n_el=self.mesh.n_el,
                      element=self.element.name, grading=self.mesh.grading)

    def refined(self) -> "FEBeam":
        """The same model on a mesh with twice as many elements."""
        return FEBeam(self.params, n_el=2 * self.mesh.n_el, element=self.element.name,
                      grading=self.mesh.grading)

    def __repr__(self) -> str:
        return (f"FEBeam(n_el={self.mesh.n_el}, element={self.element.name!r}, "
                f"grading={self.mesh.grading}, case={self.params!r})")

    @property
    def forcing_period(self) -> float:
        return self.params.forcing_period

    @property
    def lateral_dofs(self) -> np.ndarray:
        """(n_dof,) booleans: the DOFs that change sign under the mirror w -> -w (w and
        theta; u does not), the symmetry used by solvers.hb (``odd_dofs``)."""
        return np.arange(self.n_dof) % 3 != U

    def dof(self, node: int, component: str) -> int:
        """Reduced DOF of ``component`` in {"u", "w", "theta"} at node >= 1."""
        comps = {"u": U, "w": W, "theta": THETA}
        if component not in comps:
            raise ValueError(f"component must be one of {list(comps)}, got {component!r}")
        return self.mesh.dof(node, comps[component])

    # --- matrices and vectors ---------------------------------------------------------
    def _csr(self, data: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix((data, self._pattern.indices, self._pattern.indptr),
                             shape=(self.n_dof, self.n_dof))

    def _vector(self, x, name: str) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (self.n_dof,):
            raise ValueError(f"{name} must have shape ({self.n_dof},), got {x.shape}")
        return x

    def _batch(self, X, name: str, n_t: int | None = None) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        if X.ndim != 2 or X.shape[0] != self.n_dof or (n_t is not None and X.shape[1] != n_t):
            want = f"({self.n_dof}, {'n_t' if n_t is None else n_t})"
            raise ValueError(f"{name} must have shape {want}, got {X.shape}")
        return X

    def _assemble(self, q, v, want_matrices: bool):
        f = np.empty(self.n_dof)
        nnz = self._pattern.nnz if want_matrices else 0
        k_data, c_data = np.empty(nnz), np.empty(nnz)
        _kernels._assemble(self.element.kernel_id, self._Le, self._edofs,
                           self._pattern.element_map, self._D, self.section.eta_d,
                           q, v, want_matrices, f, k_data, c_data)
        return f, k_data, c_data

    @property
    def mass_matrix(self) -> sp.csr_matrix:
        """dr/da = M (constant; the shared matrix, its data read-only)."""
        return self._M

    def gravity_load(self) -> np.ndarray:
        """Static load Gamma_g g (a_x ignored)."""
        return self.params.Gamma_g * self._g

    def load_vector(self, tau: float) -> np.ndarray:
        """f_ext(tau) = Gamma_eff(tau) g (Eq. 10)."""
        return self.params.Gamma_eff(tau) * self._g

    def internal_force(self, q, v=None) -> np.ndarray:
        """f_int(q, v) (n_dof,), Kelvin-Voigt on the strain rates; v = 0 when None."""
        q = self._vector(q, "q")
        v = np.zeros(self.n_dof) if v is None else self._vector(v, "v")
        return self._assemble(q, v, False)[0]

    def tangent_stiffness(self, q, v=None) -> sp.csr_matrix:
        """d f_int / dq at (q, v) (v = 0 when None), CSR."""
        q = self._vector(q, "q")
        v = np.zeros(self.n_dof) if v is None else self._vector(v, "v")
        return self._csr(self._assemble(q, v, True)[1])

    def strain_energy(self, q) -> float:
        """Elastic strain energy sum_e e^T D e / 2 at q."""
        return float(_kernels._strain_energy(self.element.kernel_id, self._Le, self._edofs,
                                             self._D, self._vector(q, "q")))

    # --- MechanicalSystem -------------------------------------------------------------
    def residual(self, q, v, a, tau: float) -> np.ndarray:
        """r = M a + C_visc v + f_int(q, v) - Gamma_eff(tau) g, shape (n_dof,)."""
        q, v, a = self._vector(q, "q"), self._vector(v, "v"), self._vector(a, "a")
        f = self._assemble(q, v, False)[0]
        return self._M @ a + self._C @ v + f - self.load_vector(tau)

    def jacobians(self, q, v, a, tau: float):
        """(dr/dq, dr/dv, dr/da), CSR matrices on one pattern; exact. dr/da = M is the
        model's shared constant matrix (read-only data)."""
        return self.residual_and_jacobians(q, v, a, tau)[1]

    def residual_and_jacobians(self, q, v, a, tau: float):
        """(r, (dr/dq, dr/dv, dr/da)) from one pass over the elements (protocol item 10)."""
        q, v, a = self._vector(q, "q"), self._vector(v, "v"), self._vector(a, "a")
        f, k_data, c_data = self._assemble(q, v, True)
        r = self._M @ a + self._C @ v + f - self.load_vector(tau)
        return r, (self._csr(k_data), self._csr(c_data + self._C_data), self._M)

    def residual_batch(self, Q, V, A, tau) -> np.ndarray:
        """Residuals at n_t samples: Q, V, A (n_dof, n_t), tau (n_t,) -> (n_dof, n_t)."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        F, _, _ = self._assemble_batch(Q, V, tau, False)
        A = self._batch(A, "A", tau.size)
        Gamma_eff = np.array([self.params.Gamma_eff(t) for t in tau])
        return self._M @ A + self._C @ V + F - np.outer(self._g, Gamma_eff)

    def jacobians_batch(self, Q, V, A, tau) -> BatchJacobians:
        """Jacobians at n_t samples (see :class:`BatchJacobians` for the format)."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        _, K, C = self._assemble_batch(Q, V, tau, True)
        return BatchJacobians(indptr=self._pattern.indptr, indices=self._pattern.indices,
                              dq=K, dv=C + self._C_data[:, None], da=self._M_data.copy())

    def _assemble_batch(self, Q, V, tau, want_matrices: bool):
        Q, V = self._batch(Q, "Q", tau.size), self._batch(V, "V", tau.size)
        n_t = Q.shape[1]
        F = np.empty((self.n_dof, n_t))
        nnz = self._pattern.nnz if want_matrices else 0
        K, C = np.empty((nnz, n_t)), np.empty((nnz, n_t))
        _kernels._assemble_batch(self.element.kernel_id, self._Le, self._edofs,
                                 self._pattern.element_map, self._D, self.section.eta_d,
                                 Q, V, want_matrices, F, K, C)
        return F, K, C

    # --- post-processing --------------------------------------------------------------
    def _full(self, q) -> np.ndarray:
        """Nodal (u, w, theta) of all nodes, clamp included: (n_el + 1, 3) + time axes."""
        q = np.asarray(q, dtype=float)
        if q.shape[0] != self.n_dof or q.ndim > 2:
            raise ValueError(f"q must have shape ({self.n_dof},) or ({self.n_dof}, n_t), "
                             f"got {q.shape}")
        full = np.zeros((3 * (self.mesh.n_el + 1),) + q.shape[1:])
        full[3:] = q
        return full.reshape((self.mesh.n_el + 1, 3) + q.shape[1:])

    def _element_dofs(self, q, e: int) -> np.ndarray:
        """(6,) + time axes: the DOFs of element e."""
        nodes = self._full(q)
        t = self.mesh.mesh.t[:, e]
        return np.concatenate([nodes[t[0]], nodes[t[1]]], axis=0)

    def tip(self, q):
        """(u_tip, w_tip, psi_tip): shortening -u (positive), transverse w, and the
        centreline angle from the tangent (element-specific, see fem.elements); q of
        shape (n_dof,) or (n_dof, n_t)."""
        nodes = self._full(q)
        psi = self.element.tip_angle(self._Le[-1], self._element_dofs(q, self.mesh.n_el - 1))
        return -nodes[-1, U], nodes[-1, W], psi

    def theta_tip(self, q):
        """Section rotation theta at the tip node (differs from psi_tip by the shear angle
        for the Simo-Reissner element)."""
        return self._full(q)[-1, THETA]

    def centreline(self, q, n_points: int = 101):
        """Deformed centreline (x, z) at n_points equally spaced S, relative to the clamp
        over L; shape (n_points,) or (n_points, n_t)."""
        if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
            raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
        nodes = self._full(q)
        S_nodes = self.mesh.S
        S = np.linspace(0.0, 1.0, n_points)
        owner = np.clip(np.searchsorted(S_nodes, S, side="right") - 1, 0, self.mesh.n_el - 1)
        x = np.empty((n_points,) + nodes.shape[2:])
        z = np.empty_like(x)
        for e in np.unique(owner):
            pts = owner == e
            xi = (S[pts] - S_nodes[e]) / self._Le[e]
            dx, dz = self.element.shape(self._Le[e], self._element_dofs(q, e), xi)
            x[pts] = S_nodes[e] + nodes[e, U] + dx
            z[pts] = nodes[e, W] + dz
        return x, z

    def energy(self, q, v, tau: float = 0.0) -> float:
        """Kinetic + strain + gravity potential with constant Gamma_eff = Gamma_g
        (the conserved quantity of the undamped, unforced system); tau is unused."""
        q, v = self._vector(q, "q"), self._vector(v, "v")
        kinetic = 0.5 * float(v @ (self._M @ v))
        return kinetic + self.strain_energy(q) - float(self.gravity_load() @ q)
