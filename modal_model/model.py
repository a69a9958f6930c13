"""ModalBeam: the rotation-based modal model as a solvers.protocol.MechanicalSystem."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from modal_model import _kernels, recovery, statics
from modal_model.basis import MAX_MODES, beta_roots, phi
from modal_model.quadrature import barycentric_weights, chebyshev_grid
from physics.case import Case, with_forcing
from physics.errors import BadInput, NoSolution
from solvers.observables import Observable
from solvers.protocol import BatchJacobians


def default_n_quad(n_modes: int) -> int:
    """Quadrature nodes: enough that Eq. (11) is resolved to round-off at tip rotations of
    several radians (tests/test_modal_model.py checks that doubling changes nothing)."""
    return max(48, 40 + 4 * n_modes)


class ModalBeam:
    """psi(S, tau) = sum_k Phi_k(S) q_k(tau) with all nonlinear terms of Eq. (11) kept.

    Parameters
    ----------
    case : Case, the dimensionless groups (Eq. 9) and the excitation.
    n_modes : N, the number of Galerkin modes, 1 to 20.
    n_quad : quadrature nodes of the nested integrals (default :func:`default_n_quad`).

    It implements :class:`solvers.protocol.MechanicalSystem`: unknowns q (N,), time tau in
    units of T0, every Jacobian exact.

    Examples
    --------
    >>> from physics import Case
    >>> beam = ModalBeam(Case.paper(level=0.20), n_modes=6)
    >>> q0, v0 = beam.initial_state(0.01)
    >>> round(float(beam.tip(q0)[1]), 4)
    0.01
    """

    def __init__(self, case: Case, n_modes: int = 6, n_quad: int | None = None):
        if (
            isinstance(n_modes, bool)
            or not isinstance(n_modes, (int, np.integer))
            or not 1 <= n_modes <= MAX_MODES
        ):
            raise BadInput(f"n_modes (N) must be an integer in [1, {MAX_MODES}], got {n_modes!r}")
        if not isinstance(case, Case):
            raise BadInput(f"case must be a physics.case.Case, got {type(case).__name__}")
        self.params = case
        self.n_modes = self.n_dof = int(n_modes)
        self.n_quad = default_n_quad(self.n_dof) if n_quad is None else n_quad
        self.S, self.w, self.C = chebyshev_grid(self.n_quad)
        self.P = np.ascontiguousarray(phi(self.S, self.n_dof))
        self.beta = beta_roots(self.n_dof)
        self.K_diag = self.beta**2  # int Phi_j' Phi_k' = beta_k^2 delta_jk
        self.w_G = (1.0 - self.S) + case.tip_mass_ratio  # Eq. (5): m (L - s) + M
        self.phi_tip = self.P[-1].copy()
        self._C = np.ascontiguousarray(self.C)
        self._w = np.ascontiguousarray(self.w)
        # G = C^T W C and G_mu = C^T W_mu C, constant, for the Jacobians (modal_model._kernels)
        self._G = np.ascontiguousarray(self.C.T @ (self.w[:, None] * self.C))
        self._G_mu = np.ascontiguousarray(
            self._G + case.tip_mass_ratio * np.outer(self.C[-1], self.C[-1])
        )

    # --- protocol -----------------------------------------------------------------
    def with_params(self, **changes) -> "ModalBeam":
        """The same model for the case with the named fields changed (``Omega``, ``a_x``, ...;
        physics.case.with_forcing: a shallow copy when only Omega and a_x change)."""
        return with_forcing(self, changes, lambda case: ModalBeam(case, self.n_dof, self.n_quad))

    @property
    def forcing_period(self) -> float:
        return self.params.forcing_period

    @property
    def lateral_dofs(self) -> np.ndarray:
        """(n_dof,) booleans: every modal coordinate changes sign under the mirror
        psi -> -psi (Eq. 10 is odd in psi), the symmetry used by solvers.hb."""
        return np.ones(self.n_dof, dtype=bool)

    def _args(self, tau):
        """The kernel arguments at time ``tau`` (a float, or (n_t,) samples): the body
        acceleration (G_x, G_z) of Eq. (B1) there and the model's arrays."""
        p = self.params
        if np.ndim(tau) == 0:
            body = (p.Gamma_eff(tau), p.Gamma_eff_z(tau))
        else:
            body = p.body_acceleration(np.atleast_1d(tau))
        return (
            *body,
            p.J_d,
            p.c_d,
            p.eta_d,
            p.tip_mass_ratio,
            self.P,
            self._C,
            self._w,
            self.w_G,
            self.K_diag,
        )

    def residual(self, q, v, a, tau):
        """The residual of Eq. (11), r = M(q) a + f(q, v, tau).

        Parameters
        ----------
        q, v, a : ndarray (N,), modal coordinates and their first and second tau-derivatives.
        tau : time (units of T0); sets the body acceleration (G_x, G_z)(tau) of Eq. (B1),
            upright G_x = Gamma_eff = Gamma_g - a_x sin(Omega tau).

        Returns
        -------
        r : ndarray (N,).
        """
        return _kernels.modal_residual(_vec(q), _vec(v), _vec(a), *self._args(float(tau)))

    def jacobians(self, q, v, a, tau):
        """Exact (dr/dq, dr/dv, dr/da) at (q, v, a, tau) (arguments as :meth:`residual`),
        each a dense ndarray (N, N)."""
        return self.residual_and_jacobians(q, v, a, tau)[1]

    def residual_and_jacobians(self, q, v, a, tau):
        """(r, (dr/dq, dr/dv, dr/da)) in one kernel call (protocol item 10)."""
        r, K, C, M = _kernels.modal_residual_jacobians(
            _vec(q), _vec(v), _vec(a), *self._args(float(tau)), self._G, self._G_mu
        )
        return r, (K, C, M)

    def compiled_kernel(self):
        """The compiled residual and effective tangent of the time loop (protocol item 13,
        modal_model._time_kernels); the tangents are dense (bandwidth N - 1)."""
        from modal_model import _time_kernels
        from solvers.time.compiled import CompiledKernel

        p = self.params
        scalars = (
            *p.static_gravity,
            p.a_x,
            p.a_z,
            p.Omega,
            p.J_d,
            p.c_d,
            p.eta_d,
            p.tip_mass_ratio,
        )
        data = (
            *(float(x) for x in scalars),
            self.P,
            self._C,
            self._w,
            self.w_G,
            self.K_diag,
            self._G,
            self._G_mu,
        )
        return CompiledKernel(_time_kernels.residual_tangent, data, self.n_dof - 1)

    def residual_batch(self, Q, V, A, tau) -> np.ndarray:
        """:meth:`residual` at n_t samples (protocol item 9): Q, V, A (N, n_t), tau
        (n_t,) -> (N, n_t), in one kernel call."""
        return self._batched(Q, V, A, tau, False)[0]

    def jacobians_batch(self, Q, V, A, tau) -> BatchJacobians:
        """:meth:`jacobians` at n_t samples (protocol item 9), as dense N x N patterns in
        the :class:`solvers.protocol.BatchJacobians` format, in one kernel call."""
        K, C, M = self._batched(Q, V, A, tau, True)[1]
        N = self.n_dof
        return BatchJacobians(
            indptr=np.arange(0, N * N + 1, N),
            indices=np.tile(np.arange(N), N),
            dq=K,
            dv=C,
            da=M,
            dense=True,
        )

    def _batched(self, Q, V, A, tau, jacobians: bool):
        return _kernels.modal_batch(
            _batch(Q), _batch(V), _batch(A), *self._args(np.atleast_1d(tau)), self._G, jacobians
        )

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) (N, N) of Eq. (11): rotary, beam and tip-mass inertia."""
        z = np.zeros(self.n_dof)
        return self.jacobians(q, z, z, 0.0)[2]

    def psi(self, q):
        """Centreline rotation at the quadrature nodes, (n_quad,) or (n_quad, n_t)."""
        return self.P @ np.asarray(q)

    def tip(self, q):
        """Tip response, Eq. (1) at S = 1.

        Parameters
        ----------
        q : ndarray (N,) or (N, n_t) (time on the last axis).

        Returns
        -------
        u_tip, w_tip, psi_tip : floats or ndarrays (n_t,): the shortening (positive) and the
            transverse displacement, over L, and the tip rotation [rad].
        """
        psi = self.psi(q)
        x_tip = self.w @ np.cos(psi)
        w_tip = self.w @ np.sin(psi)
        return 1.0 - x_tip, w_tip, self.phi_tip @ np.asarray(q)

    #: The tip response as solvers.observables: the deflection and the rotation change
    #: sign under the mirror psi -> -psi (their maxima are of the magnitude), the
    #: shortening does not.
    observables = (
        Observable("w_tip", magnitude=True),
        Observable("psi_tip", magnitude=True),
        Observable("u_tip"),
    )
    #: The tip rotation recovered from the moment balance over a periodic orbit
    #: (modal_model.recovery): it converges in N like the integrals (N^-3), the series
    #: value of :meth:`tip` like N^-2.
    orbit_observables = recovery.ORBIT_OBSERVABLES

    def observe(self, q) -> np.ndarray:
        """:attr:`observables` at q (N,) or (N, n_t): the rows w_tip, psi_tip, u_tip of
        :meth:`tip`, shape (3,) or (3, n_t)."""
        u, w, psi = self.tip(q)
        return np.array([w, psi, u])

    def observe_orbit(self, q, v, a, tau, omega: float) -> np.ndarray:
        """:attr:`orbit_observables` on a periodic orbit, (1, n_t): the tip rotation
        recovered from the moment balance (modal_model.recovery Eqs. R1-R2).

        Parameters
        ----------
        q, v, a : ndarray (N, n_t) at n_t equispaced phases of one period.
        tau : ndarray (n_t,), their times.
        omega : the orbit's fundamental frequency.
        """
        return recovery.observe_orbit(self, q, v, a, tau, omega)

    def centreline(self, q, n_points: int = 101):
        """Deformed centreline, Eq. (1), relative to the clamp.

        Parameters
        ----------
        q : ndarray (N,) or (N, n_t).
        n_points : equally spaced arc lengths S in [0, 1].

        Returns
        -------
        x, z : ndarrays (n_points,) or (n_points, n_t), over L.
        """
        psi = self.psi(q)
        x_nodes = self.C @ np.cos(psi)
        z_nodes = self.C @ np.sin(psi)
        S_out = np.linspace(0.0, 1.0, n_points)
        import scipy.interpolate  # here, its one use: most runs never need the import

        interp = scipy.interpolate.BarycentricInterpolator(
            self.S, np.stack([x_nodes, z_nodes]), axis=1, wi=barycentric_weights(self.n_quad)
        )
        xz = interp(S_out)
        return xz[0], xz[1]

    def energy(self, q, v, tau: float = 0.0) -> float:
        """Kinetic + elastic + potential of the body acceleration (G_x, G_z) at tau
        (Eq. B2) of the Lagrangian form."""
        q, v = _vec(q), _vec(v)
        kinetic = 0.5 * v @ self.mass_matrix(q) @ v
        elastic = 0.5 * np.sum(self.K_diag * q * q)
        psi = self.psi(q)
        body = self.w @ (
            self.w_G
            * (
                self.params.Gamma_eff(tau) * np.cos(psi)
                + self.params.Gamma_eff_z(tau) * np.sin(psi)
            )
        )
        return float(kinetic + elastic + body)

    # --- linear analysis about the static equilibrium ---------------------------------
    def static_equilibrium(self) -> np.ndarray:
        """q_s (N,) at rest under the weight (modal_model.statics, Eq. S1): 0 for the
        upright or hanging beam, the sagged state of a horizontal or inclined one."""
        return statics.static_equilibrium(self)

    def linear_matrices(self, tau: float = 0.0, q0=None):
        """(M0, C0, K(tau)) of the system linearised about q0 (default psi = 0): the
        batched Jacobians at one sample, the kernel that harmonic balance calls (a
        frequency response, which starts from the natural frequencies, then loads one
        compiled kernel from the cache, not two)."""
        N = self.n_dof
        q = np.zeros((N, 1)) if q0 is None else _vec(q0).reshape(N, 1)
        z = np.zeros((N, 1))
        batch = self.jacobians_batch(q, z, z, np.array([float(tau)]))
        K, C, M = (np.ascontiguousarray(d.reshape(N, N)) for d in (batch.dq, batch.dv, batch.da))
        return M, C, K

    def _free(self) -> "ModalBeam":
        """The model without base motion (free vibration under the weight alone)."""
        return self.with_params(a_x=0.0, a_z=0.0)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies about the static equilibrium
        (:meth:`static_equilibrium`) under the weight Gamma_g."""
        free = self._free()
        M, _, K = free.linear_matrices(q0=free.static_equilibrium())
        eig = scipy.linalg.eigh(K, M, eigvals_only=True)
        if eig[0] <= 0:
            raise NoSolution(
                f"the equilibrium is buckled (lowest eigenvalue {eig[0]:.3g});"
                f" Gamma = {self.params.Gamma_g} exceeds the critical load"
            )
        return np.sqrt(eig)

    def mode_shape(self, k: int = 0) -> np.ndarray:
        """Modal amplitudes of the k-th linear mode about the static equilibrium,
        normalised to w_tip = 1 (to first order)."""
        free = self._free()
        q_s = free.static_equilibrium()
        M, _, K = free.linear_matrices(q0=q_s)
        _, vecs = scipy.linalg.eigh(K, M)
        shape = vecs[:, k]
        # the tip deflection's derivative: d w_tip = int_0^1 cos(psi_s) d psi dS
        return shape / (self.w @ (np.cos(self.P @ q_s) * (self.P @ shape)))

    def initial_state(self, w_tip: float):
        """The static equilibrium plus a first-mode rotation, at rest.

        Parameters
        ----------
        w_tip : tip deflection over L of the perturbation (exact to first order).

        Returns
        -------
        q0, v0 : ndarray (N,) each; v0 = 0.
        """
        return self._free().static_equilibrium() + w_tip * self.mode_shape(0), np.zeros(self.n_dof)


def _vec(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def _batch(X) -> np.ndarray:
    """Samples (N, n_t), time last, as a C-contiguous float array."""
    X = np.asarray(X, dtype=float)
    return np.ascontiguousarray(X if X.ndim == 2 else X[:, None])
