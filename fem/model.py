"""FEBeam: the 2-D geometrically exact finite-element beam as a MechanicalSystem.

Semi-discrete equations of motion in the clamp frame (Eq. 6, Eq. 10):

    r(q, v, a, tau) = M a + C_visc v + f_int(q, v) - G_x(tau) g_x - G_z(tau) g_z = 0,

with M the constant mass (beam, rotary J_d, tip mass gamma), C_visc = c_d times the
translational beam mass, f_int the element internal forces with Kelvin-Voigt damping
on the strain rates, and g_x, g_z the load shapes of the body acceleration (fem.loads;
physics.case Eq. B1, upright G_x = Gamma_eff of Eq. 10 and G_z = -a_z sin(Omega tau)):
dead loads, without load stiffness. The Jacobians
are dr/dq = d f_int/dq, dr/dv = C_visc + d f_int/dv and dr/da = M, all CSR matrices on
one sparsity pattern (that of the element couplings), assembled in numba kernels.

The module is long because FEBeam implements the whole model protocol (solvers.protocol) for
both elements and both forms: residual, Jacobians, batches, statics, loads and the compiled
kernel share its assembled arrays.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from fem import _kernels
from fem.elements import get_element
from fem.loads import MASS_KINDS, gravity_shape, mass_data, viscous_data
from fem.mesh import THETA, BeamMesh, CsrPattern, U, W
from fem.section import Section
from physics.case import Case, with_forcing
from physics.errors import BadInput
from solvers.observables import Observable
from solvers.protocol import BatchJacobians

#: Harmonics of the centreline and the resultants over those of the rotation in harmonic
#: balance (``harmonics_per_dof``). At 0.20 g (4 elements of order 4, rotation H = 20)
#: 1.5 leaves the fold's psi_tip 2.2e-4 below its H = 40 value, the modal model's own
#: H-error there; 1 (one H for all DOFs) leaves 1.8e-3 and 1.25 leaves 2.8e-4.
CENTRELINE_HARMONICS = 1.5


class FEBeam:
    """Geometrically exact 2-D finite-element cantilever with tip mass.

    Parameters
    ----------
    case : the frozen dimensionless case (Eq. 9); ``Case.paper()`` when None.
    n_el : number of elements, integer in [1, 4096].
    element : "reissner" (Simo-Reissner of order p, p-point reduced integration) or
        "corotational" (Crisfield/Battini, Euler-Bernoulli local element, p = 1).
    grading : mesh grading exponent > 0, element ends at S_i = (i / n_el)^grading.
    order : polynomial order p in [1, 10] of the Simo-Reissner element.
    mass : "lumped" (GLL quadrature) or "consistent"; the element's default when None
        (lumped for Simo-Reissner, consistent for the corotational element).
    mixed : the mixed (Hellinger-Reissner) form: the resultants of the stiff strains
        (axial and shear force for Simo-Reissner, the axial force for the corotational
        element) at every integration point are unknowns of their own, with the
        constitutive rows D_s (e_s + eta_d de_s/dtau) - sigma_s = 0 (no mass). Same
        solutions in time; in harmonic balance only the retained harmonics of the
        constitutive law are enforced instead of a penalty on all of them, and Newton
        keeps the stiff constraints linearised.
    centreline_harmonics : harmonics of u, w and the resultants over those of theta in
        harmonic balance (:meth:`harmonics_per_dof`), in [1, 4].

    Unknowns: q = (u, w, theta) at nodes 1..n_el p (node 0 clamped), n_q = 3 n_el p, then
    in the mixed form sigma (n_el, n_gp, n_s) element by element: n_dof = n_q + n_sigma.

    Examples
    --------
    >>> beam = FEBeam(Case.paper(level=0.20), n_el=16, element="corotational")
    >>> from fem.states import initial_state
    >>> q0, v0 = initial_state(beam, w_tip=0.05)
    >>> round(float(beam.tip(q0)[1]), 12)
    0.05
    """

    def __init__(
        self,
        case: Case | None = None,
        n_el: int = 16,
        element: str = "reissner",
        grading: float = 1.0,
        order: int = 1,
        mass: str | None = None,
        mixed: bool = False,
        centreline_harmonics: float = CENTRELINE_HARMONICS,
    ) -> None:
        case = Case.paper() if case is None else case
        if not isinstance(case, Case):
            raise BadInput(f"case must be a physics.case.Case, got {type(case).__name__}")
        self.params = case
        self.element = get_element(element, order)
        self.mesh = BeamMesh(n_el=n_el, grading=grading, order=order)
        self.mass = self.element.default_mass if mass is None else mass
        if self.mass not in MASS_KINDS:
            raise BadInput(f"mass must be one of {MASS_KINDS}, got {mass!r}")
        if not isinstance(mixed, (bool, np.bool_)):
            raise BadInput(f"mixed must be True or False, got {mixed!r}")
        self.mixed = bool(mixed)
        if (
            isinstance(centreline_harmonics, bool)
            or not isinstance(centreline_harmonics, (int, float))
            or not 1.0 <= centreline_harmonics <= 4.0
        ):
            raise BadInput(
                f"centreline_harmonics must be a number in [1, 4], got {centreline_harmonics!r}"
            )
        self.centreline_harmonics = float(centreline_harmonics)
        self.section = Section.from_case(case)
        self._Le = np.ascontiguousarray(self.mesh.Le)
        Nv, Nd = self.element.shape_tables()
        self._Nv, self._Nd = np.ascontiguousarray(Nv), np.ascontiguousarray(Nd)
        self._D = np.ascontiguousarray(
            [self.element.section_matrices(Le, self.section) for Le in self._Le]
        )
        self._stiff = np.array(self.element.stiff if self.mixed else (), dtype=np.int64)
        self.n_q = self.mesh.n_dof
        n_res = self._D.shape[1] * self._stiff.size  # resultants per element
        self.n_sigma = self.mesh.n_el * n_res
        self.n_dof = self.n_q + self.n_sigma
        sigma_dofs = self.n_q + np.arange(self.n_sigma).reshape(self.mesh.n_el, n_res)
        # D_s of every resultant unknown, in their order (element, point, strain)
        self._resultant_stiffness = self._D[:, :, self._stiff, self._stiff].ravel()
        self._edofs = np.ascontiguousarray(np.hstack([self.mesh.edofs, sigma_dofs]))
        self._pattern = CsrPattern.from_edofs(self._edofs, self.n_dof)
        self._M_data = mass_data(self.mesh, self._pattern, case.J_d, case.tip_mass_ratio, self.mass)
        self._C_data = viscous_data(self.mesh, self._pattern, case.c_d, self.mass)
        self._M = self._csr(self._M_data.copy())
        self._M.data.flags.writeable = False  # shared by every jacobians() call
        self._C = self._csr(self._C_data)
        pad = np.zeros(self.n_sigma)
        self._g = np.concatenate([gravity_shape(self.mesh, case.tip_mass_ratio), pad])
        self._g_z = np.concatenate([gravity_shape(self.mesh, case.tip_mass_ratio, W), pad])

    # --- construction ---------------------------------------------------------------
    def _like(self, case: Case, n_el: int) -> "FEBeam":
        return FEBeam(
            case,
            n_el=n_el,
            element=self.element.name,
            grading=self.mesh.grading,
            order=self.mesh.order,
            mass=self.mass,
            mixed=self.mixed,
            centreline_harmonics=self.centreline_harmonics,
        )

    def with_form(self, mixed: bool) -> "FEBeam":
        """The same model in the mixed (True) or the displacement (False) form."""
        return FEBeam(
            self.params,
            n_el=self.mesh.n_el,
            element=self.element.name,
            grading=self.mesh.grading,
            order=self.mesh.order,
            mass=self.mass,
            mixed=mixed,
            centreline_harmonics=self.centreline_harmonics,
        )

    def displacements(self, y) -> np.ndarray:
        """The nodal DOFs q (n_q,) + time axes of the unknowns y (either form)."""
        return np.asarray(y, dtype=float)[: self.n_q]

    def symmetric_tangent(self, y):
        """(K_s, c): the mixed-form tangent dr/dy at rest (v = 0) as a symmetric, well
        scaled matrix K_s = C^-1 K C, C = diag(c), c = sqrt(D_s) on the resultants and 1
        on the nodal DOFs; its eigenvectors z map back as y = c z.

        The resultant rows D_s B_s dy - dsigma become sqrt(D_s) (B_s dy - dsigma /
        sqrt(D_s)): blocks [[K_g, B_s^T sqrt(D_s)], [sqrt(D_s) B_s, -I]]. Its eigenvalues
        are those of K, and its Schur complement is the displacement-form tangent, whose
        own entries reach D_s / Le^2 ~ 1e10 and bury the bending eigenvalues (~1) under a
        round-off of ~1e-6: frequencies and buckling loads solved here are reproducible
        to ~1e-11 instead of ~1e-7 (fem.modes, fem.statics)."""
        if not self.mixed:
            raise BadInput("symmetric_tangent needs the mixed form (FEBeam(mixed=True))")
        K = self.tangent_stiffness(y)
        c = np.concatenate([np.ones(self.n_q), np.sqrt(self._resultant_stiffness)])
        K_s = (sp.diags(1.0 / c) @ K @ sp.diags(c)).tocsr()
        return 0.5 * (K_s + K_s.T), c

    def mixed_state(self, q, v=None) -> np.ndarray:
        """Unknowns of the mixed form at displacements q (n_q,) and rates v: q followed by
        the resultants D_s (e_s + eta_d B_s v) that make the constitutive rows vanish."""
        q = np.asarray(q, dtype=float)
        if not self.mixed:
            return q.copy()
        v = np.zeros(self.n_q) if v is None else np.asarray(v, dtype=float)
        pad = np.zeros(self.n_sigma)
        r = self._assemble(np.concatenate([q, pad]), np.concatenate([v, pad]), False)[0]
        return np.concatenate([q, r[self.n_q :]])  # rows D_s (e_s + eta_d e_s') - 0

    def with_params(self, **changes) -> "FEBeam":
        """The model with the case fields ``changes`` (Omega, a_x, Gamma...) replaced
        (physics.case.with_forcing: a shallow copy when only Omega and a_x change)."""
        return with_forcing(self, changes, lambda case: self._like(case, self.mesh.n_el))

    def refined(self) -> "FEBeam":
        """The same model on a mesh with twice as many elements."""
        return self._like(self.params, 2 * self.mesh.n_el)

    def __repr__(self) -> str:
        return (
            f"FEBeam(n_el={self.mesh.n_el}, element={self.element.name!r}, "
            f"order={self.mesh.order}, mass={self.mass!r}, mixed={self.mixed}, "
            f"grading={self.mesh.grading}, case={self.params!r})"
        )

    @property
    def order(self) -> int:
        return self.mesh.order

    def kernel_args(self) -> tuple:
        """The model's fixed kernel inputs (kind, Nv, Nd, Le, D, eta_d) of fem._kernels."""
        return (self.element.kernel_id, self._Nv, self._Nd, self._Le, self._D, self.section.eta_d)

    def _sigma_shear(self) -> np.ndarray:
        """(n_sigma,) booleans: the resultants that change sign under the mirror."""
        flips = np.array([k != 0 for k in self._stiff], dtype=bool)  # eps does not
        return np.tile(flips, self.n_sigma // max(1, self._stiff.size))

    @property
    def forcing_period(self) -> float:
        return self.params.forcing_period

    @property
    def lateral_dofs(self) -> np.ndarray:
        """(n_dof,) booleans: the DOFs that change sign under the mirror w -> -w (w and
        theta; u does not), the symmetry used by solvers.hb (``odd_dofs``)."""
        return np.concatenate([np.arange(self.n_q) % 3 != U, self._sigma_shear()])

    def harmonics_per_dof(self, n_harmonics: int) -> np.ndarray:
        """(n_dof,) harmonics of each DOF for harmonic balance (solvers.hb
        ``dof_harmonics``): the rotations theta carry n_harmonics, the centreline u, w and
        the resultants ceil(centreline_harmonics n_harmonics). Those are nonlinear functions of the
        rotation (u' = (1 + eps) cos theta - 1, w' = (1 + eps) sin theta, the strains of
        Eq. 10), whose spectra reach further than theta's; the modal model integrates them
        exactly from psi, so this layout gives both models the same truncation in the
        rotation."""
        wide = math.ceil(self.centreline_harmonics * n_harmonics)
        rotation = np.concatenate(
            [np.arange(self.n_q) % 3 == THETA, np.zeros(self.n_sigma, dtype=bool)]
        )
        return np.where(rotation, n_harmonics, wide)

    @property
    def algebraic_dofs(self) -> np.ndarray:
        """(n_dof,) booleans: the resultant unknowns of the mixed form, whose rows are
        D_s (e_s + eta_d B_s v) - sigma_s (solvers.hb eliminates them, Eq. HB6)."""
        return np.arange(self.n_dof) >= self.n_q

    def dof(self, node: int, component: str) -> int:
        """Reduced DOF of ``component`` in {"u", "w", "theta"} at node >= 1 (the tip is
        node ``mesh.tip_node``)."""
        comps = {"u": U, "w": W, "theta": THETA}
        if component not in comps:
            raise BadInput(f"component must be one of {list(comps)}, got {component!r}")
        return self.mesh.dof(node, comps[component])

    # --- matrices and vectors ---------------------------------------------------------
    def _csr(self, data: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix(
            (data, self._pattern.indices, self._pattern.indptr), shape=(self.n_dof, self.n_dof)
        )

    def _vector(self, x, name: str) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (self.n_dof,):
            raise BadInput(f"{name} must have shape ({self.n_dof},), got {x.shape}")
        return x

    def _batch(self, X, name: str, n_t: int | None = None) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        if X.ndim != 2 or X.shape[0] != self.n_dof or (n_t is not None and X.shape[1] != n_t):
            want = f"({self.n_dof}, {'n_t' if n_t is None else n_t})"
            raise BadInput(f"{name} must have shape {want}, got {X.shape}")
        return X

    def _element_inputs(self) -> tuple:
        """The element inputs of the assembly kernels (fem._kernels._assemble): the
        formulation, shape functions, lengths, DOF map, pattern map, section matrices,
        stiff-strain flags and the Kelvin-Voigt eta_d."""
        return (
            self.element.kernel_id,
            self._Nv,
            self._Nd,
            self._Le,
            self._edofs,
            self._pattern.element_map,
            self._D,
            self._stiff,
            float(self.section.eta_d),
        )

    def _assemble(self, q, v, want_matrices: bool):
        f = np.empty(self.n_dof)
        nnz = self._pattern.nnz if want_matrices else 0
        k_data, c_data = np.empty(nnz), np.empty(nnz)
        _kernels._assemble(
            *self._element_inputs(),
            q,
            v,
            want_matrices,
            f,
            k_data,
            c_data,
        )
        return f, k_data, c_data

    @property
    def mass_matrix(self) -> sp.csr_matrix:
        """dr/da = M (constant; the shared matrix, its data read-only)."""
        return self._M

    def gravity_load(self) -> np.ndarray:
        """Static load of the weight, G_x g_x + G_z g_z with (G_x, G_z) = Gamma_g (cos
        theta, sin theta) (the base motion ignored)."""
        G_x, G_z = self.params.static_gravity
        return self._body_load(G_x, G_z)

    def static_equilibrium(self) -> np.ndarray:
        """The equilibrium (n_dof,) under the weight alone (fem.statics.static_equilibrium):
        straight upright or hanging, sagged when the weight has a transverse component."""
        from fem.statics import static_equilibrium

        return static_equilibrium(self)

    def load_vector(self, tau: float) -> np.ndarray:
        """f_ext(tau) = G_x(tau) g_x + G_z(tau) g_z (Eq. B1; upright G_x = Gamma_eff, Eq. 10)."""
        return self._body_load(self.params.Gamma_eff(tau), self.params.Gamma_eff_z(tau))

    def _body_load(self, G_x, G_z) -> np.ndarray:
        """G_x g_x + G_z g_z for scalars, or (n_dof, n_t) for samples (n_t,) of both
        (the transverse shape only where G_z is not zero throughout)."""
        if np.ndim(G_x) == 0:
            load = G_x * self._g
            return load + G_z * self._g_z if G_z != 0.0 else load
        load = np.outer(self._g, G_x)
        return load + np.outer(self._g_z, G_z) if np.any(G_z != 0.0) else load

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

    def strains(self, q) -> np.ndarray:
        """Strain measures e at every integration point, (n_el, n_gp, 3)."""
        return _kernels._strains(
            self.element.kernel_id,
            self._Nv,
            self._Nd,
            self._Le,
            np.ascontiguousarray(self.mesh.edofs),
            self.displacements(self._vector(q, "q")),
        )

    def strain_energy(self, q) -> float:
        """Elastic strain energy sum_g e_g^T D_g e_g / 2 at q."""
        e = self.strains(q)
        return 0.5 * float(np.einsum("egi,egij,egj->", e, self._D, e))

    # --- MechanicalSystem -------------------------------------------------------------
    def residual(self, q, v, a, tau: float) -> np.ndarray:
        """r = M a + C_visc v + f_int(q, v) - f_ext(tau) (:meth:`load_vector`), shape
        (n_dof,)."""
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

    def compiled_kernel(self):
        """The compiled residual and effective tangent of the time loop (protocol item 13,
        fem._time_kernels); None in the mixed form (its resultant rows carry no mass)."""
        if self.mixed:
            return None
        from fem import _time_kernels
        from solvers.time.compiled import CompiledKernel

        p = self.params
        data = (
            *self._element_inputs(),
            self._pattern.indptr.astype(np.int64),
            self._pattern.indices.astype(np.int64),
            self._M_data,
            self._C_data,
            self._g,
            self._g_z,
            *(float(x) for x in (*p.static_gravity, p.a_x, p.a_z, p.Omega)),
        )
        rows = np.repeat(np.arange(self.n_dof), np.diff(self._pattern.indptr))
        bandwidth = int(np.max(np.abs(self._pattern.indices - rows)))
        return CompiledKernel(_time_kernels.residual_tangent, data, bandwidth)

    def residual_batch(self, Q, V, A, tau) -> np.ndarray:
        """Residuals at n_t samples: Q, V, A (n_dof, n_t), tau (n_t,) -> (n_dof, n_t)."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        F, _, _ = self._assemble_batch(Q, V, tau, False)
        A = self._batch(A, "A", tau.size)
        return self._M @ A + self._C @ V + F - self._body_load(*self.params.body_acceleration(tau))

    def jacobians_batch(self, Q, V, A, tau) -> BatchJacobians:
        """Jacobians at n_t samples (see :class:`BatchJacobians` for the format)."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        _, K, C = self._assemble_batch(Q, V, tau, True)
        return BatchJacobians(
            indptr=self._pattern.indptr,
            indices=self._pattern.indices,
            dq=K,
            dv=C + self._C_data[:, None],
            da=self._M_data.copy(),
        )

    def _assemble_batch(self, Q, V, tau, want_matrices: bool):
        Q, V = self._batch(Q, "Q", tau.size), self._batch(V, "V", tau.size)
        n_t = Q.shape[1]
        F = np.empty((self.n_dof, n_t))
        nnz = self._pattern.nnz if want_matrices else 0
        K, C = np.empty((nnz, n_t)), np.empty((nnz, n_t))
        _kernels._assemble_batch(
            *self._element_inputs(),
            Q,
            V,
            want_matrices,
            F,
            K,
            C,
        )
        return F, K, C

    # --- post-processing --------------------------------------------------------------
    def _full(self, q) -> np.ndarray:
        """Nodal (u, w, theta) of all nodes, clamp included: (n_nodes, 3) + time axes."""
        q = np.asarray(q, dtype=float)
        if q.shape[0] != self.n_dof or q.ndim > 2:
            raise BadInput(
                f"q must have shape ({self.n_dof},) or ({self.n_dof}, n_t), got {q.shape}"
            )
        full = np.zeros((3 * self.mesh.n_nodes,) + q.shape[1:])
        full[3:] = q[: self.n_q]
        return full.reshape((self.mesh.n_nodes, 3) + q.shape[1:])

    def _element_dofs(self, q, e: int) -> np.ndarray:
        """(3 (p + 1),) + time axes: the DOFs of element e, node by node."""
        nodes = self._full(q)[self.mesh.element_nodes[e]]
        return nodes.reshape((-1,) + nodes.shape[2:])

    def tip(self, q):
        """(u_tip, w_tip, psi_tip): shortening -u (positive), transverse w, and the
        centreline angle from the tangent (element-specific, see fem.elements); q of
        shape (n_dof,) or (n_dof, n_t)."""
        nodes = self._full(q)
        psi = self.element.tip_angle(self._Le[-1], self._element_dofs(q, self.mesh.n_el - 1))
        return -nodes[-1, U], nodes[-1, W], psi

    #: The tip response as solvers.observables: the deflection and the rotation change
    #: sign under the mirror w -> -w (their maxima are of the magnitude), the shortening
    #: does not.
    observables = (
        Observable("w_tip", magnitude=True),
        Observable("psi_tip", magnitude=True),
        Observable("u_tip"),
    )

    def observe(self, q) -> np.ndarray:
        """:attr:`observables` at q (n_dof,) or (n_dof, n_t): the rows w_tip, psi_tip,
        u_tip of :meth:`tip`, shape (3,) or (3, n_t)."""
        u, w, psi = self.tip(q)
        return np.array([w, psi, u])

    def theta_tip(self, q):
        """Section rotation theta at the tip node (differs from psi_tip by the shear angle
        for the Simo-Reissner element)."""
        return self._full(q)[-1, THETA]

    def centreline(self, q, n_points: int = 101):
        """Deformed centreline (x, z) at n_points equally spaced S, relative to the clamp
        over L, sampled inside the elements by their own interpolation; shape
        (n_points,) or (n_points, n_t)."""
        if (
            isinstance(n_points, bool)
            or not isinstance(n_points, (int, np.integer))
            or n_points < 2
        ):
            raise BadInput(f"n_points must be an integer >= 2, got {n_points!r}")
        q = np.asarray(q, dtype=float)
        ends = self.mesh.vertices
        S = np.linspace(0.0, 1.0, n_points)
        owner = np.clip(np.searchsorted(ends, S, side="right") - 1, 0, self.mesh.n_el - 1)
        x = np.empty((n_points,) + q.shape[1:])
        z = np.empty_like(x)
        for e in np.unique(owner):
            pts = owner == e
            xi = (S[pts] - ends[e]) / self._Le[e]
            dx, dz = self.element.shape(self._Le[e], self._element_dofs(q, e), xi)
            x[pts] = ends[e] + dx
            z[pts] = dz
        return x, z

    def energy(self, q, v, tau: float = 0.0) -> float:
        """Kinetic + strain + potential of the weight (:meth:`gravity_load`, a dead load):
        the conserved quantity of the undamped system without base motion; tau is unused."""
        q, v = self._vector(q, "q"), self._vector(v, "v")
        kinetic = 0.5 * float(v @ (self._M @ v))
        return kinetic + self.strain_energy(q) - float(self.gravity_load() @ q)
