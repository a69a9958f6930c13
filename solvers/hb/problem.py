"""Harmonic balance of any MechanicalSystem as an AlgebraicProblem, with exact Jacobian and
Hill stability.

The periodic response of r(q, v, a, tau) = 0 (solvers.protocol) with response frequency
w = Omega / p (p = 2 for the parametric resonance of the paper: the base excitation then
enters at harmonic 2) is sought as the Fourier series (HB1) of solvers.hb.basis, and the
residual, sampled at N phases (solvers.hb.sampling), is projected on the same functions
(HB2). The unknowns are ordered DOF-major, x[i m + k] = X_k[i] / dof_scale[i] with
m = 2H + 1 and k running over [const, cos 1, sin 1, ..., cos H, sin H], and the residual
rows likewise, multiplied by the per-DOF ``residual_scale``; with ``odd_dofs`` and
``dof_harmonics`` they are restricted to a subspace (solvers.hb.subspace). DOF-major
order keeps the Jacobian of a finite-element model banded (bandwidth m times that of its
tangent), so SuperLU's default column ordering finds a fill-in close to the banded
optimum: at 16 elements, H = 30 its factorisation is about 7x faster than in
harmonic-major order.

The Jacobian dR/dX is exact (Eq. HB3, solvers.hb.assembly). Omega enters the residual
only through w (the forcing phase Omega tau_j = p theta_j is fixed), so

    dR/dOmega = P[(C_j v_j + 2 M_j a_j) / Omega],                             # Eq. (HB4)

P the projection (HB2). Other continuation parameters (a_x, Gamma...) enter the protocol
only through ``with_params``; their derivative is a central difference of the residual in
that one scalar (exact to round-off for the parameters that enter affinely, as a_x,
Gamma, c_d, eta_d do in both beam models), the only finite difference here.

The module is long because the harmonic-balance problem implements the whole continuation
problem protocol (residual, exact Jacobian, scaling, subspaces, records) on one sample grid.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from physics.errors import BadInput, NumericalFailure
from solvers.floquet import classify
from solvers.hb.assembly import GalerkinAssembly
from solvers.hb.basis import FourierBasis, default_n_samples, harmonic_tail, nonzero_rows
from solvers.hb.maxima import orbit_maxima, series_maxima
from solvers.hb.newton import HBSolution, newton_at
from solvers.hb.sampling import Tangents, apply_sampled, sample_residual, sample_tangents
from solvers.hb.subspace import CoefficientSpace
from solvers.hill import HillBlock, HillOptions, HillResult, hill_floquet
from solvers.observables import maximum_keys, orbit_observables_of
from solvers.options import check_integer
from solvers.protocol import with_parameter

log = logging.getLogger(__name__)


class HarmonicBalanceProblem:
    """Periodic orbits of a MechanicalSystem as an AlgebraicProblem R(x, lam) = 0.

    Implements :class:`solvers.protocol.AlgebraicProblem` with the Fourier coefficients
    (HB1) as unknowns and the projected residual (HB2) with its exact Jacobian (HB3, HB4).

    Parameters
    ----------
    system : MechanicalSystem (dense or sparse jacobians).
    n_harmonics : H >= 1, the harmonics of the response frequency w = Omega / p.
    p : response period over forcing period (integer >= 1; 2 for parametric resonance).
    parameter : the continued case field (``system.params``), "Omega" by default.
    n_samples : N >= 4H + 1 (default :func:`default_n_samples`).
    dof_scale : (n_dof,) typical size of each coordinate; x = coefficients / dof_scale.
    residual_scale : (n_dof,) row weights of the residual, or None (ones, the default).
        Row weights change what a residual tolerance means: weighting the rows of a
        finite-element beam by 1 / |diag K| (displacement units) would accept a trivial
        solution without its axial vibration (axial force errors of 0.05 show as 1e-10),
        which carries the whole parametric excitation, so the residual is kept in force
        units by default; its round-off floor there is ~1e-8 at large rotations with
        16 elements (EA ~ 1e7).
    hill : :class:`solvers.hill.HillOptions` of the stability analysis in :meth:`record`.
    n_fine : samples of the fine grid on which :meth:`record` looks for the maxima of the
        observables before refining each with a bounded scalar search (default
        max(256, 4 N)).
    odd_dofs : None (all harmonics), or (n_dof,) booleans marking the DOFs that change
        sign under the system's mirror symmetry (``lateral_dofs`` of the beam models):
        the unknowns are then restricted to the half-period symmetric subspace (HB5);
        needs p = 2.
    dof_harmonics : None (every DOF carries all H harmonics), or (n_dof,) integers in
        [1, H]: the harmonics of each DOF (solvers.hb.subspace, "Harmonics per DOF").
    arclength_weights : None, or (n_dof,) positive weights of the DOFs in the arclength
        of a continuation (the quadrature weights of the field each DOF samples, so that
        the norm of a change of the unknowns approximates a norm of the field whatever
        the mesh): the problem's ``arclength_scale``, by which solvers.continuation
        divides the unknowns, is 1 / (sqrt(weight) dof_scale) of each unknown's DOF.

    A system with ``algebraic_dofs`` has those DOFs eliminated from Hill's problem
    (Eq. HB6). ``stability`` (attribute, True by default): whether :meth:`record` runs
    Hill's method; :func:`~solvers.hb.stability.fill_stability` does it afterwards on chosen points.
    ``maxima`` (attribute, True by default): whether :meth:`record` computes the maxima of
    the observables; False leaves their keys None, for
    :func:`~solvers.hb.maxima.fill_maxima` to fill in (or another thread).
    """

    def __init__(
        self,
        system,
        n_harmonics: int = 10,
        p: int = 2,
        parameter: str = "Omega",
        n_samples: int | None = None,
        dof_scale=None,
        residual_scale=None,
        hill: HillOptions | None = None,
        n_fine: int | None = None,
        odd_dofs=None,
        dof_harmonics=None,
        arclength_weights=None,
    ):
        check_integer("n_harmonics", n_harmonics, 1, 200)
        check_integer("p", p, 1, 64)
        fields = {f.name for f in dataclasses.fields(system.params)}
        if parameter not in fields:
            raise BadInput(
                f"parameter must be a field of the system's params "
                f"{sorted(fields)}, got {parameter!r}"
            )
        H = int(n_harmonics)
        N = default_n_samples(H) if n_samples is None else n_samples
        check_integer("n_samples", N, 4 * H + 1, 1 << 16)
        self.system = system
        self.n_dof = int(system.n_dof)
        self.p = int(p)
        self.parameter = parameter
        self.basis = FourierBasis(H, N)
        self.n_harmonics = H
        self.n_full = self.n_dof * self.basis.m
        self._space = CoefficientSpace(system, self.basis, self.p, odd_dofs, dof_harmonics)
        self.odd_dofs, self.dof_harmonics = self._space.odd_dofs, self._space.dof_harmonics
        self._kept = self._space.kept
        # the DOFs' signs under the half-period symmetry (HB5): the system is then
        # evaluated at half the samples (solvers.hb.sampling)
        self._mirror = None if self.odd_dofs is None else np.where(self.odd_dofs, -1.0, 1.0)
        self.n_unknowns = int(np.count_nonzero(self._kept))
        self.dof_scale = _scale_vector("dof_scale", dof_scale, self.n_dof)
        self.residual_scale = _scale_vector("residual_scale", residual_scale, self.n_dof)
        self.arclength_scale = (
            None
            if arclength_weights is None
            else (
                1.0
                / (
                    np.sqrt(_scale_vector("arclength_weights", arclength_weights, self.n_dof))
                    * self.dof_scale
                )
            ).repeat(self.basis.m)[self._kept]
        )
        self._assembly = GalerkinAssembly(
            self.basis, self._space, self.residual_scale, self.dof_scale
        )
        self.hill_options = hill or HillOptions()
        self.stability = True
        self.maxima = True
        self.n_fine = max(256, 4 * N) if n_fine is None else n_fine
        check_integer("n_fine", self.n_fine, 8, 1 << 20)
        self._cache_key: float | None = None
        self._cache_system = None
        # the last linearisation and its (x bytes, lam) key (None: nothing cached)
        self._linearisation_key: tuple[bytes, float] | None = None
        self._linearisation_cache: dict = {}

    @classmethod
    def of(cls, system, n_harmonics: int, **options) -> "HarmonicBalanceProblem":
        """The problem with the system's own harmonics per DOF when it has
        ``harmonics_per_dof(H)`` (the FE beam: its rotations carry n_harmonics, its
        centreline more), else n_harmonics for every DOF; the basis is the largest.
        ``options``: the other arguments of the constructor."""
        if not hasattr(system, "harmonics_per_dof"):
            return cls(system, n_harmonics, **options)
        check_integer("n_harmonics", n_harmonics, 1, 200)
        counts = np.asarray(system.harmonics_per_dof(n_harmonics))
        if counts.max() > 200:
            raise BadInput(
                f"n_harmonics must be at most {n_harmonics * 200 // counts.max()} "
                f"for this model, whose DOFs carry up to {counts.max()} harmonics "
                f"at n_harmonics={n_harmonics} (the basis allows 200)"
            )
        return cls(system, int(counts.max()), dof_harmonics=counts, **options)

    # --- coordinates ---------------------------------------------------------------
    @property
    def symmetric(self) -> bool:
        """True when the unknowns are restricted to the symmetric subspace (HB5)."""
        return self.odd_dofs is not None

    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """Physical coefficients X (m, n_dof) of the unknowns x (zeros outside the
        symmetric subspace)."""
        full = np.zeros(self.n_full)
        full[self._kept] = np.asarray(x, dtype=float)
        return full.reshape(self.n_dof, self.basis.m).T * self.dof_scale

    def unknowns(self, X: np.ndarray) -> np.ndarray:
        """Unknowns x of physical coefficients X (m, n_dof); with ``odd_dofs`` the
        components outside the symmetric subspace are dropped."""
        X = np.asarray(X, dtype=float)
        if X.shape != (self.basis.m, self.n_dof):
            raise BadInput(f"X must have shape ({self.basis.m}, {self.n_dof}), got {X.shape}")
        return (X / self.dof_scale).T.ravel()[self._kept]

    def system_at(self, lam: float):
        """The system with the continued parameter set to lam (the last one is cached)."""
        lam = float(lam)
        if self._cache_key != lam:
            self._cache_system = with_parameter(self.system, self.parameter, lam)
            self._cache_key = lam
        return self._cache_system

    def frequency(self, lam: float) -> float:
        """w = Omega / p, the response frequency."""
        return self.system_at(lam).params.Omega / self.p

    def period(self, lam: float) -> float:
        """T = p 2 pi / Omega, the response period."""
        return 2.0 * np.pi / self.frequency(lam)

    #: The residual (AFT: two FFTs and the batched model residual) costs a tenth of the
    #: Jacobian and its factorisation or less: the corrector may take chord updates.
    cheap_residual = True

    @property
    def has_algebraic(self) -> bool:
        """True when the system declares algebraic DOFs (Eq. HB6)."""
        return bool(self._space.algebraic.any())

    @property
    def eliminable(self) -> np.ndarray | None:
        """Indices of the unknowns that are harmonics of algebraic DOFs: their block of
        the Jacobian is diagonal (-residual_scale dof_scale, Eq. HB6), so every linear
        solve condenses them out first (solvers.linalg); None without algebraic DOFs."""
        if not self.has_algebraic:
            return None
        return np.flatnonzero(self._space.algebraic[self._kept])

    def states(self, x: np.ndarray, lam: float, n_samples: int | None = None):
        """(tau, q, v, a) at n_samples (default N) phases of one response period."""
        w = self.frequency(lam)
        n = self.basis.N if n_samples is None else int(n_samples)
        tau = 2.0 * np.pi * np.arange(n) / n / w
        Q, V, A = self.basis.derivative_samples(self.coefficients(x), w, 3, n)
        return tau, Q, V, A

    # --- AlgebraicProblem ------------------------------------------------------------
    def residual(self, x: np.ndarray, lam: float) -> np.ndarray:
        """Projected residual (HB2), scaled by ``residual_scale``, shape (n_unknowns,)."""
        tau, Q, V, A = self.states(x, lam)
        r = sample_residual(self.system_at(lam), Q, V, A, tau, self._mirror)
        return (self.basis.from_time(r) * self.residual_scale).T.ravel()[self._kept]

    def jacobian(self, x: np.ndarray, lam: float):
        """(dR/dx, dR/dlam): Eq. (HB3) in the scaled unknowns and Eq. (HB4)."""
        tau, Q, V, A = self.states(x, lam)
        entry = self._linearisation(x, lam, (tau, Q, V, A))
        J0 = self._assembly.block(entry, "kept", "kept", "J0", self.frequency(lam))
        return J0, self._dR_dlam(x, lam, entry["tan"], Q, V, A)

    def jacobian_operator(self, x: np.ndarray, lam: float):
        """``apply(dx, dlam) = dR/dx dx + dR/dlam dlam`` at (x, lam) (Eqs. HB3, HB4)
        without assembling dR/dx: the sampled tangents applied to the samples of dx and
        of its two derivatives, projected (HB2), which is the Jacobian's product exactly
        (its Galerkin entries are the same projection). 2-3 ms a product on the
        3-element order-4 FE beam at H = 30, where the Jacobian takes 55 ms and its
        factorisation as long (AlgebraicProblem item 8)."""
        tau, Q, V, A = self.states(x, lam)
        tan = sample_tangents(self.system_at(lam), Q, V, A, tau, self._mirror)
        dR_dlam = self._dR_dlam(x, lam, tan, Q, V, A)
        b, w = self.basis, self.frequency(lam)
        # the entries that are not zero on the whole orbit (of the FE beam's lumped mass
        # 36 of 1440, of its damping 424)
        kept = [nonzero_rows(values) for values in (tan.K, tan.C, tan.M)]
        terms = [
            (tan.rows[k], tan.cols[k], values[k]) for k, values in zip(kept, (tan.K, tan.C, tan.M))
        ]

        def apply(dx: np.ndarray, dlam: float) -> np.ndarray:
            samples = b.derivative_samples(self.coefficients(dx), w)
            s = np.asarray(  # a sum of three arrays, never sum's start 0
                sum(
                    apply_sampled(rows, cols, values, Y, self.n_dof)
                    for (rows, cols, values), Y in zip(terms, samples)
                )
            )
            product = (b.from_time(s) * self.residual_scale).T.ravel()[self._kept]
            return product + dR_dlam * float(dlam)

        return apply

    def parameter_derivative(self, x: np.ndarray, lam: float) -> np.ndarray:
        """dR/dlam alone (HB4), without assembling dR/dx when lam is not Omega."""
        if self.parameter == "Omega":
            return self.jacobian(x, lam)[1]
        return self._dR_dlam(x, lam, None, None, None, None)

    def _linearisation(self, x, lam, states=None) -> dict:
        """Time-domain tangents on the orbit and the DFT tables of their entries (and the
        Jacobian once assembled). The last evaluation is cached, so that ``record``
        (Hill) at the point the corrector just accepted reuses them."""
        key = (np.asarray(x, dtype=float).tobytes(), float(lam))
        if key != self._linearisation_key:
            states = self.states(x, lam) if states is None else states
            self._linearisation_cache = self._assembly.linearise(
                self.system_at(lam), states, self._mirror
            )
            self._linearisation_key = key
        return self._linearisation_cache

    def _dR_dlam(self, x, lam, tan: Tangents | None, Q, V, A) -> np.ndarray:
        """dR/dlam (HB4) from the tangents and the sampled orbit (V, A) when lam is Omega,
        else by central differences of the residual (tan, Q, V, A unused, may be None)."""
        if self.parameter == "Omega":
            assert tan is not None
            s = (
                apply_sampled(tan.rows, tan.cols, tan.C, V, self.n_dof)
                + 2.0 * apply_sampled(tan.rows, tan.cols, tan.M, A, self.n_dof)
            ) / float(lam)
            return (self.basis.from_time(s) * self.residual_scale).T.ravel()[self._kept]  # (HB4)
        h = 1e-6 * max(1.0, abs(float(lam)))
        return (self.residual(x, lam + h) - self.residual(x, lam - h)) / (2.0 * h)

    def record(self, x: np.ndarray, lam: float) -> dict:
        """Omega, the maxima of the observables over the orbit, Hill's multipliers, the
        stability flag and the harmonic-tail convergence indicator of a converged point
        (the stability only when ``stability`` is True;
        :func:`~solvers.hb.stability.fill_stability` adds it to a finished branch; the
        maxima None unless ``maxima`` is True, :func:`~solvers.hb.maxima.fill_maxima`)."""
        X = self.coefficients(x)
        system = self.system_at(lam)
        out = {
            "Omega": float(system.params.Omega),
            self.parameter: float(lam),
            "period": self.period(lam),
        }
        out.update(
            self.observable_maxima(x, lam) if self.maxima else dict.fromkeys(self.observable_keys)
        )
        if self.stability:
            out.update(self.stability_record(x, lam))
        out.update(hb_tail=harmonic_tail(X), n_harmonics=self.n_harmonics, p=self.p)
        return out

    def stability_record(self, x: np.ndarray, lam: float) -> dict:
        """Hill's multipliers, exponents, largest modulus, stable flag and classification.
        When Hill's method fails (no resolved exponent: far too few harmonics) the point
        keeps stable None and the reason under ``stability``."""
        try:
            hill = self.hill(x, lam)
        except NumericalFailure as err:  # the point stands; only its stability is unknown
            log.warning("Hill's method failed at %s=%.8g: %s", self.parameter, lam, err)
            return dict(
                multipliers=np.empty(0, dtype=complex),
                exponents=np.empty(0, dtype=complex),
                max_abs_multiplier=math.nan,
                stable=None,
                stability=f"unknown ({err})",
            )
        return dict(
            multipliers=hill.multipliers,
            exponents=hill.exponents,
            max_abs_multiplier=hill.max_abs_multiplier,
            stable=hill.stable,
            stability=classify(hill.multipliers, self.hill_options.stability_tol),
        )

    # --- analysis of a solution ----------------------------------------------------
    def hill_matrices(self, x: np.ndarray, lam: float) -> list:
        """Hill's problem (solvers.hill Eq. H1) in the scaled full basis, as a list of
        :class:`~solvers.hill.HillBlock` diagonal blocks: one block of the unknowns (the
        whole basis), or with ``odd_dofs`` the symmetric subspace (HB5) and its
        complement, which the linearisation about a symmetric orbit does not couple.
        Both are kept: perturbations that break the symmetry belong to the stability
        question. The harmonics of algebraic DOFs stay in the blocks, marked (Eq. HB6,
        solvers.hill Eq. H3); the J0 block of the unknowns is the Jacobian the corrector
        just used."""
        entry = self._linearisation(x, lam)
        w = self.frequency(lam)
        subspaces = ("kept", "dropped") if self.symmetric else ("kept",)
        masks = self._space.masks
        blocks = []
        for name in subspaces:
            J0, J1, J2 = (self._assembly.block(entry, name, name, J, w) for J in ("J0", "J1", "J2"))
            algebraic = self._space.algebraic[masks[name]] if self.has_algebraic else None
            blocks.append(HillBlock(J0, J1, J2, masks[name], algebraic))
        return blocks

    def hill(self, x: np.ndarray, lam: float) -> HillResult:
        """Floquet exponents and multipliers over the response period by Hill's method."""
        return hill_floquet(
            self.hill_matrices(x, lam),
            self.n_dof,
            self.n_harmonics,
            self.frequency(lam),
            self.hill_options,
        )

    def orbit(self, x: np.ndarray, lam: float, n_t: int = 256):
        """(tau, q, v) of the orbit at n_t phases of one response period, time last."""
        tau, Q, V, _ = self.states(x, lam, n_t)
        return tau, Q, V

    @property
    def observable_keys(self) -> tuple:
        """The keys of :meth:`observable_maxima`: the system's observables, then its orbit
        observables."""
        return maximum_keys(self.system)

    def observable_maxima(self, x: np.ndarray, lam: float) -> dict:
        """The maximum over the orbit of every observable of the system
        (solvers.observables), under its ``key``, on the series (HB1)
        (solvers.hb.maxima.series_maxima); then those of its orbit observables (protocol
        item 12), each projected on the retained harmonics (orbit_maxima)."""
        system = self.system_at(lam)
        out = series_maxima(system, self.basis, self.coefficients(x), self.n_fine)
        if orbit_observables_of(system):
            out.update(
                orbit_maxima(
                    system, self.states(x, lam), self.frequency(lam), self.basis.H, self.n_fine
                )
            )
        return out

    # --- Newton at a fixed parameter and initial guesses --------------------------------
    def solve(
        self, x0: np.ndarray, lam: float, tol: float = 1e-10, max_iter: int = 30
    ) -> HBSolution:
        """Newton's method on R(x, lam) = 0 at fixed lam from x0
        (:func:`solvers.hb.newton.newton_at`, its convergence test and failures)."""
        return newton_at(self, x0, lam, tol, max_iter)

    def guess_from_history(self, history, lam: float) -> np.ndarray:
        """Unknowns x from the last response period of a time history (solvers.results
        TimeHistory): the history is interpolated (cubic spline) at the N sample phases of
        the last period that starts at a whole number of forcing periods (so that the
        forcing phase matches tau = 0 of the series), then projected (HB2)."""
        Omega = self.system_at(lam).params.Omega
        T, T_f = self.period(lam), 2.0 * np.pi / Omega
        tau = np.asarray(history.tau)
        start = math.floor((tau[-1] - T) / T_f + 1e-9) * T_f
        if start < tau[0]:
            raise BadInput(
                f"the history (tau {tau[0]:.6g} to {tau[-1]:.6g}) is shorter than "
                f"one response period T = {T:.6g}"
            )
        import scipy.interpolate  # here, its one use: most runs never need the import

        spline = scipy.interpolate.CubicSpline(tau, history.q, axis=1)
        samples = spline(start + self.basis.theta / self.frequency(lam))
        return self.unknowns(self.basis.from_time(samples))


def _scale_vector(name: str, value, n: int) -> np.ndarray:
    if value is None:
        return np.ones(n)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise BadInput(f"{name} must be None or {n} finite positive numbers, got {value!r}")
    return arr


__all__ = ["HarmonicBalanceProblem"]
