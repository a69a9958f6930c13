"""Periodic orbits by single shooting with an implicit Gauss-Legendre Runge-Kutta flow.

For a MechanicalSystem r(q, v, a, tau) = M(q) a + f(q, v, tau) = 0 forced with period
2 pi / Omega, a periodic orbit of period T = p 2 pi / Omega starting at tau0 solves

    R(x, lam) = phi_T(x; lam) - x = 0,     x = (q(tau0), v(tau0)),

where phi_T is the discrete flow over T of n fixed steps of the s-stage Gauss-Legendre
method (solvers.gauss_legendre, Eq. GL) applied to y = (q, v), y' = (v, a).
Differentiating (GL) gives the exact step sensitivity dA/d(q0, v0, lam) =
-W^-1 dG/d(q0, v0, lam) from the stage Newton matrix W, so dR/dx = Phi - I (Phi the
monodromy matrix, whose eigenvalues are the Floquet multipliers) and dR/dlam come with
every residual.

The step count is fixed (scaled time): when lam is Omega, h = T / n depends on Omega
and the forcing phase Omega tau at every stage is unchanged, so dR/dOmega is the
derivative through h alone (this assumes, as every model here satisfies, that Omega
enters the residual only through the phase Omega tau). Other parameters enter through
a central difference of r at the stages (exact to round-off for residuals affine in the
parameter, like a_x, Gamma, c_d, eta_d of the modal model).

The module is long because the periodic-orbit problem, its exact monodromy and its parameter
derivatives share one Gauss-Legendre flow and its cached factorisations.
"""

from __future__ import annotations

import logging
import math
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from physics.errors import BadInput, ConvergenceFailure
from solvers import _shooting_kernels as _kernels
from solvers.floquet import classify, multiplier_distance, multipliers
from solvers.gauss_legendre import (
    StageMatrix,
    gauss_legendre,
    residual_and_jacobians,
    stage_newton,
    stage_states,
)
from solvers.linalg import linear_solve
from solvers.observables import observables_of, observe
from solvers.options import ShootingOptions
from solvers.peaks import periodic_peak
from solvers.protocol import with_parameter
from solvers.results import PeriodicOrbit

log = logging.getLogger(__name__)

_MODEL_CACHE = 8
#: Largest number of stored stage sensitivities (floats) kept for warm starts.
_MAX_STORED_SENSITIVITY = 4_000_000


class ShootingError(ConvergenceFailure):
    """The stage Newton iteration of a step failed; the message says where and why."""


@dataclass
class _Flow:
    """One integration over the period: end state, sensitivities, samples."""

    y: np.ndarray  # (2n,) state at tau0 + T
    Z: np.ndarray  # (2n, 2n + 1 + k): [d y / d x | d y / d lam | d y / d mu]
    Y: np.ndarray  # (2n, n_steps + 1) states at the step points
    stages: np.ndarray  # (n_steps, s, n) converged stage accelerations
    h: float
    n_newton: int


class ShootingProblem:
    """Periodic orbits of period p 2 pi / Omega as an AlgebraicProblem R(x, lam) = 0.

    Parameters
    ----------
    system : MechanicalSystem (solvers.protocol), forced with period 2 pi / Omega.
    p : the orbit period in forcing periods (2 for the subharmonic parametric response).
    parameter : name of the continued field of ``system.params`` ("Omega", "a_x", ...).
    options : ShootingOptions (or its fields as keyword arguments).
    tau0 : phase of the orbit start (the forcing fixes the phase: x = (q, v) at tau0).
    sensitivities : callables ``dr_dmu(Q, V, A, tau) -> (n_dof,)``, the derivatives of the
        system's residual with respect to further scalars mu it depends on (the unfolding
        parameter of solvers.shooting_autonomous); the flow then also carries
        d phi_T / d mu, exact like dR/dlam (:meth:`parameter_sensitivities`).

    Notes
    -----
    Implements solvers.protocol.AlgebraicProblem with ``n_unknowns = 2 n_dof``. One
    integration yields residual and Jacobian together; the last one is cached, so
    ``residual``, ``jacobian``, ``monodromy`` and ``record`` at the same (x, lam) cost one
    flow. The converged stages of the previous flow warm-start the next (their effect on
    the result is below ``newton_tol``). ``counters`` accumulates the work done.
    A failed stage Newton iteration raises :class:`ShootingError` (a ConvergenceFailure).
    The sensitivities use the Newton matrix of the last stage iteration, exact up to the
    stage tolerance.
    """

    def __init__(
        self,
        system,
        p: int = 2,
        parameter: str = "Omega",
        options: ShootingOptions | None = None,
        tau0: float = 0.0,
        sensitivities: tuple = (),
        **kw,
    ):
        if isinstance(p, bool) or not isinstance(p, int) or p < 1:
            raise BadInput(
                f"p (orbit period in forcing periods) must be an integer >= 1, got {p!r}"
            )
        if not hasattr(system.params, parameter):
            raise BadInput(f"parameter must be a field of the system's params, got {parameter!r}")
        if not math.isfinite(tau0):
            raise BadInput(f"tau0 must be a finite number, got {tau0!r}")
        self.system = system
        self.p = p
        self.parameter = parameter
        self.options = options or ShootingOptions(**kw)
        self.tau0 = float(tau0)
        self.sensitivities = tuple(sensitivities)
        self.n_dof = int(system.n_dof)
        self.n_unknowns = 2 * self.n_dof
        self.n_steps = p * self.options.steps_per_period
        self._tableau = gauss_legendre(self.options.stages)
        self._systems: OrderedDict = OrderedDict()
        self._cache: tuple | None = None
        self._warm: dict = {}
        self.counters = {
            "flows": 0,
            "steps": 0,
            "stage_newton": 0,
            "model_calls": 0,
            "flow_time": 0.0,
        }

    # --- construction ---------------------------------------------------------------
    def period_doubled(self) -> "ShootingProblem":
        """The same problem for orbits of twice the period (branch switching at a PD)."""
        return ShootingProblem(
            self.system, 2 * self.p, self.parameter, self.options, self.tau0, self.sensitivities
        )

    def with_system(self, system) -> "ShootingProblem":
        """The same problem for another system of the same size (a second parameter
        changed), warm-started from this one's last stages (they only seed the stage
        Newton iterations)."""
        other = ShootingProblem(
            system, self.p, self.parameter, self.options, self.tau0, self.sensitivities
        )
        other._warm = self._warm
        return other

    def system_at(self, lam: float):
        """The system with ``parameter = lam`` (cached)."""
        lam = float(lam)
        if getattr(self.system.params, self.parameter) == lam:
            return self.system
        if lam not in self._systems:
            self._systems[lam] = with_parameter(self.system, self.parameter, lam)
            if len(self._systems) > _MODEL_CACHE:
                self._systems.popitem(last=False)
        return self._systems[lam]

    def period(self, lam: float) -> float:
        return self.p * self.system_at(lam).forcing_period

    # --- AlgebraicProblem -------------------------------------------------------------
    def residual(self, x: np.ndarray, lam: float) -> np.ndarray:
        """R(x, lam) = phi_T(x) - x, shape (2 n_dof,)."""
        return self._evaluate(x, lam).y - np.asarray(x, dtype=float)

    def jacobian(self, x: np.ndarray, lam: float):
        """(dR/dx = Phi - I, dR/dlam), exact derivatives of the discrete flow."""
        flow = self._evaluate(x, lam)
        n2 = self.n_unknowns
        return flow.Z[:, :n2] - np.eye(n2), flow.Z[:, n2].copy()

    def parameter_sensitivities(self, x: np.ndarray, lam: float) -> np.ndarray:
        """d phi_T / d mu of the ``sensitivities``, (2 n_dof, k)."""
        return self._evaluate(x, lam).Z[:, self.n_unknowns + 1 :].copy()

    def monodromy(self, x: np.ndarray, lam: float, n_steps: int | None = None) -> np.ndarray:
        """Phi = d phi_T / d x, (2 n_dof, 2 n_dof)."""
        return self._evaluate(x, lam, n_steps).Z[:, : self.n_unknowns].copy()

    def record(self, x: np.ndarray, lam: float) -> dict:
        """Omega, the parameter, period, the maxima of the observables over the orbit
        (:meth:`_sampled_maxima`), Floquet multipliers, stability and the orbit at the step
        points (``orbit_tau``, ``orbit_q``, ``orbit_v``; time on the last axis)."""
        flow = self._evaluate(x, lam)
        system = self.system_at(lam)
        mu = multipliers(flow.Z[:, : self.n_unknowns])
        radius = float(np.max(np.abs(mu)))
        out: dict[str, Any] = {
            "Omega": float(system.params.Omega),
            self.parameter: float(lam),
            "period": self.period(lam),
        }
        out.update(self._sampled_maxima(system, flow))
        out.update(
            multipliers=mu,
            max_abs_multiplier=radius,
            stable=radius < 1.0,
            stability=classify(mu, self.options.stability_tol),
        )
        if self.options.check_multipliers:
            out["multiplier_error"] = self.multiplier_error(x, lam)
        n = self.n_dof
        out.update(
            orbit_tau=self.tau0 + flow.h * np.arange(self.n_steps + 1),
            orbit_q=flow.Y[:n].copy(),
            orbit_v=flow.Y[n:].copy(),
        )
        return out

    def multiplier_error(self, x: np.ndarray, lam: float) -> float:
        """Estimated error of the multipliers at (x, lam): their change when the step is
        halved times 2^(2 s) / (2^(2 s) - 1) (Richardson, the method is of order 2 s)."""
        mu = multipliers(self.monodromy(x, lam))
        mu_fine = multipliers(self.monodromy(x, lam, 2 * self.n_steps))
        order = 2 ** (2 * self.options.stages)
        return multiplier_distance(mu, mu_fine) * order / (order - 1)

    def orbit(self, x: np.ndarray, lam: float) -> PeriodicOrbit:
        """The orbit through x with multipliers and the densely sampled histories of the
        system's observables."""
        flow = self._evaluate(x, lam)
        system = self.system_at(lam)
        rec = self.record(x, lam)
        tau_d, Q_d = self._dense(flow)
        observables = observables_of(system)
        histories = dict(zip((ob.name for ob in observables), observe(system, Q_d)))
        n = self.n_dof
        return PeriodicOrbit(
            tau=rec["orbit_tau"],
            q=flow.Y[:n].copy(),
            v=flow.Y[n:].copy(),
            period=rec["period"],
            parameter=self.parameter,
            lam=float(lam),
            Omega=rec["Omega"],
            multipliers=rec["multipliers"],
            stable=rec["stable"],
            stability=rec["stability"],
            tau_dense=tau_d,
            observables=observables,
            histories=histories,
            meta={"p": self.p, "n_steps": self.n_steps, "stages": self.options.stages},
        )

    # --- the flow -----------------------------------------------------------------------
    def _evaluate(self, x, lam, n_steps=None) -> _Flow:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_unknowns,):
            raise BadInput(f"x must have shape ({self.n_unknowns},), got {x.shape}")
        n_steps = self.n_steps if n_steps is None else n_steps
        key = (x.tobytes(), float(lam), n_steps)
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        start = time.perf_counter()
        flow = self._flow(x, float(lam), n_steps)
        self.counters["flows"] += 1
        self.counters["steps"] += n_steps
        self.counters["stage_newton"] += flow.n_newton
        self.counters["flow_time"] += time.perf_counter() - start
        self._cache = (key, flow)
        return flow

    def _flow(self, x: np.ndarray, lam: float, n_steps: int) -> _Flow:
        n, tab = self.n_dof, self._tableau
        system = self.system_at(lam)
        h = self.period(lam) / n_steps
        dr_dlam = self._parameter_derivative(lam)
        q, v = x[:n].copy(), x[n:].copy()
        Z = np.zeros((2 * n, 2 * n + 1 + len(self.sensitivities)))
        Z[:, : 2 * n] = np.eye(2 * n)
        Y = np.empty((2 * n, n_steps + 1))
        Y[:, 0] = x
        stages = np.empty((n_steps, tab.stages, n))
        keep_sensitivity = n_steps * tab.stages * n * (2 * n + 1) <= _MAX_STORED_SENSITIVITY
        sensitivity = np.empty((n_steps, tab.stages * n, 2 * n + 1)) if keep_sensitivity else None
        warm = self._warm.get(n_steps)
        n_newton = 0
        A = None
        for k in range(n_steps):
            tau = self.tau0 + k * h
            guesses = self._stage_guesses(system, Y[:, k], tau, A, warm, k, lam)
            A, stage, its = self._solve_step(system, q, v, tau, h, guesses, lam)
            n_newton += its
            E, dA = self._step_derivative(q, v, tau, h, A, stage, dr_dlam, lam)
            Z = _kernels.propagate(E, Z)
            q, v = (q + h * v + h * h * (tab.ba @ A), v + h * (tab.b @ A))
            Y[:n, k + 1], Y[n:, k + 1] = q, v
            stages[k] = A
            if sensitivity is not None:  # keep_sensitivity
                sensitivity[k] = dA[:, : 2 * n + 1]
        self._warm[n_steps] = (stages, sensitivity, Y, lam)
        return _Flow(Y[:, -1].copy(), Z, Y, stages, h, n_newton)

    def _stage_guesses(self, system, y, tau, A_prev, warm, k, lam) -> list:
        """Initial stage accelerations to try, best first: the previous flow's stages
        of step k corrected to first order for the change of the step's start state and
        of lam (their sensitivity is known), then the extrapolation of the previous
        step (or the consistent acceleration at the start)."""
        tab, n = self._tableau, self.n_dof
        guesses = []
        if warm is not None:
            stages, sensitivity, Y_old, lam_old = warm
            guess = stages[k].copy()
            if sensitivity is not None:
                delta = np.append(y - Y_old[:, k], lam - lam_old)
                guess += (sensitivity[k] @ delta).reshape(tab.stages, n)
            guesses.append(guess)
        if A_prev is not None:
            guesses.append(tab.extrapolate @ A_prev)
        else:
            zero = np.zeros(n)
            r, (_, _, M) = residual_and_jacobians(system, y[:n], y[n:], zero, tau)
            self.counters["model_calls"] += 1
            guesses.append(np.tile(-linear_solve(M, r), (tab.stages, 1)))
        return guesses

    def _solve_step(self, system, q, v, tau, h, guesses, lam):
        failure = ""
        for A in guesses:
            out = stage_newton(
                system,
                q,
                v,
                tau,
                h,
                self._tableau,
                A,
                self.options.newton_tol,
                self.options.max_newton,
            )
            self.counters["model_calls"] += out[2] * self._tableau.stages
            if out[1] is not None:
                return out[:3]
            failure = out[3]
        raise ShootingError(
            f"stage Newton iteration failed at tau={tau:.6g} (step size "
            f"{h:.3g}) with {self.parameter}={lam:.10g}: {failure}"
        )

    def _parameter_derivative(self, lam: float):
        """Callable (Q, V, A, tau) -> dr/dlam, or None when lam is Omega (handled through
        the step size, see the module docstring)."""
        if self.parameter == "Omega":
            return None
        delta = self.options.fd_step * max(1.0, abs(lam))
        plus, minus = self.system_at(lam + delta), self.system_at(lam - delta)

        def dr_dlam(Q, V, A, tau):
            self.counters["model_calls"] += 2
            return (plus.residual(Q, V, A, tau) - minus.residual(Q, V, A, tau)) / (2 * delta)

        return dr_dlam

    def _step_derivative(self, q0, v0, tau, h, A, stage: "StageMatrix", dr_dlam, lam):
        """(E, dA): E = d(q1, v1) / d(q0, v0, lam, mu), shape (2n, 2n + 1 + k), from
        differentiating (GL), and dA = -W^-1 dG/d(q0, v0, lam, mu), (s n, 2n + 1 + k), the
        stage sensitivity through the factorised stage Newton matrix W (mu: the k
        ``sensitivities``)."""
        tab = self._tableau
        if dr_dlam is None:
            dG, dh_dlam = np.zeros(A.shape), -h / lam
        else:
            Q, V = stage_states(q0, v0, h, tab, A)
            dG = np.array(
                [dr_dlam(Q[i], V[i], A[i], tau + tab.c[i] * h) for i in range(tab.stages)]
            )
            dh_dlam = 0.0
        Ks, Cs = stage.dense_stiffness_damping()
        B = _kernels.sensitivity_rhs(Ks, Cs, A, v0, h, tab.c, tab.a, tab.a2, dG, dh_dlam)
        if self.sensitivities:
            Q, V = stage_states(q0, v0, h, tab, A)
            dG_mu = [
                np.concatenate(
                    [dr(Q[i], V[i], A[i], tau + tab.c[i] * h) for i in range(tab.stages)]
                )
                for dr in self.sensitivities
            ]
            B = np.column_stack([B] + dG_mu)
        dA = -stage.solve(B)
        return _kernels.step_matrix(dA, A, v0, h, tab.b, tab.ba, dh_dlam), dA

    # --- samples ------------------------------------------------------------------------
    def _dense(self, flow: _Flow):
        """Cubic-Hermite samples of q, n_sub per step (fourth-order accurate)."""
        n, n_sub, h = self.n_dof, self.options.n_sub, flow.h
        theta = np.arange(n_sub) / n_sub
        h00 = 2 * theta**3 - 3 * theta**2 + 1
        h10 = theta**3 - 2 * theta**2 + theta
        h01 = -2 * theta**3 + 3 * theta**2
        h11 = theta**3 - theta**2
        q, v = flow.Y[:n], flow.Y[n:]
        Q = (
            q[:, :-1, None] * h00
            + h * v[:, :-1, None] * h10
            + q[:, 1:, None] * h01
            + h * v[:, 1:, None] * h11
        ).reshape(n, -1)
        Q = np.concatenate([Q, q[:, -1:]], axis=1)
        tau = self.tau0 + h * (np.arange(Q.shape[1]) / n_sub)
        return tau, Q

    @property
    def observable_keys(self) -> tuple:
        """The keys of :meth:`observable_maxima` and of the maxima in :meth:`record`: the
        system's pointwise observables (its orbit observables are harmonic balance's)."""
        return tuple(ob.key for ob in observables_of(self.system))

    def observable_maxima(self, x: np.ndarray, lam: float, xatol: float = 1e-11) -> dict:
        """The maximum over the orbit of the discrete flow of every observable of the
        system (solvers.observables), under its ``key``; each a smooth function of
        (x, lam) (the amplitude functionals of solvers.extrema).

        The largest cubic-Hermite sample locates the peak; Brent's method on the time
        tau within one step either side refines it, every trial state q(tau) reached by
        one Gauss-Legendre step of the fractional size tau - tau_k from the step point
        tau_k before it (order 2 s, like the flow, instead of the O(h^4) of the Hermite
        samples that ``record`` uses).
        """
        flow = self._evaluate(x, lam)
        system = self.system_at(lam)
        tau_d, Q = self._dense(flow)
        samples = observe(system, Q)
        period = self.period(lam)
        out = {}
        for i, ob in enumerate(observables_of(system)):
            j = int(np.argmax(ob.measure(samples[i])))

            def negative(tau, i=i, ob=ob):
                state = self._state_at(system, flow, tau % period)
                return -ob.measure(observe(system, state)[i])

            peak = tau_d[j] - self.tau0
            res = scipy.optimize.minimize_scalar(
                negative,
                bounds=(peak - flow.h, peak + flow.h),
                method="bounded",
                options={"xatol": xatol},
            )
            out[ob.key] = -float(res.fun)
        return out

    def _state_at(self, system, flow: _Flow, t: float) -> np.ndarray:
        """q at tau0 + t (0 <= t < T): one Gauss-Legendre step of size t - k h from the
        step point k = floor(t / h)."""
        n, tab = self.n_dof, self._tableau
        k = min(int(t // flow.h), self.n_steps - 1)
        h = t - k * flow.h
        q, v = flow.Y[:n, k], flow.Y[n:, k]
        if h <= 0.0:
            return q.copy()
        A, stage, _, why = stage_newton(
            system,
            q,
            v,
            self.tau0 + k * flow.h,
            h,
            tab,
            flow.stages[k].copy(),
            self.options.newton_tol,
            self.options.max_newton,
        )
        if stage is None:
            raise ShootingError(f"fractional step at tau={self.tau0 + t:.6g} failed: {why}")
        return q + h * v + h * h * (tab.ba @ A)

    def _sampled_maxima(self, system, flow: _Flow) -> dict:
        """The maximum of every observable over the dense samples of the orbit, each
        refined by the parabola through the largest sample and its neighbours."""
        _, Q = self._dense(flow)
        samples = observe(system, Q)
        return {
            ob.key: periodic_peak(ob.measure(values))
            for ob, values in zip(observables_of(system), samples)
        }
