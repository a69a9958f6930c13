"""The entry point ``integrate``: fixed-step implicit schemes and an adaptive reference."""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.integrate

from physics.errors import BadInput
from solvers.linalg import linear_solve
from solvers.results import TimeHistory
from solvers.time.generalized_alpha import (AlphaParameters, alpha_step, consistent_acceleration,
                                            residual_and_jacobians)

log = logging.getLogger(__name__)

METHODS = ("newmark", "generalized-alpha", "dop853")


@dataclass(frozen=True)
class TimeOptions:
    """Options of :func:`integrate` (validated on construction).

    method : "newmark" (average acceleration), "generalized-alpha" (Chung-Hulbert) or
        "dop853" (adaptive explicit Runge-Kutta of order 8, a reference for small models).
    dt : step for the fixed-step schemes; the output sample spacing for dop853.
    rho_inf : spectral radius at infinity of generalized-alpha, in [0, 1].
    newton_tol : Newton stops when the correction of q, or the error left after it as
        bounded from the measured contraction, is below newton_tol * max(1, |q|).
    max_newton : Newton iterations per step before the step is halved.
    max_halvings : how many times a failing step is halved before the run stops.
    rtol, atol : tolerances of dop853.
    """

    method: str = "newmark"
    dt: float = 0.02
    rho_inf: float = 1.0
    newton_tol: float = 1e-10
    max_newton: int = 20
    max_halvings: int = 6
    rtol: float = 1e-10
    atol: float = 1e-12

    def __post_init__(self):
        if self.method not in METHODS:
            raise BadInput(f"method must be one of {METHODS}, got {self.method!r}")
        if not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0):
            raise BadInput(f"dt must be a finite number > 0, got {self.dt!r}")
        if not 0.0 <= self.rho_inf <= 1.0:
            raise BadInput(f"rho_inf must lie in [0, 1], got {self.rho_inf!r}")
        if not self.newton_tol > 0:
            raise BadInput(f"newton_tol must be > 0, got {self.newton_tol!r}")
        if int(self.max_newton) < 1:
            raise BadInput(f"max_newton must be >= 1, got {self.max_newton!r}")

    @property
    def alpha(self) -> AlphaParameters:
        if self.method == "newmark":
            return AlphaParameters.newmark()
        return AlphaParameters.chung_hulbert(self.rho_inf)


def integrate(system, q0, v0, tau0: float, tau1: float, options: TimeOptions | None = None,
              store_from: float | None = None, progress=None, a0=None,
              sensitivity: bool = False, **kw) -> TimeHistory:
    """Integrate ``system`` from (q0, v0) at tau0 to tau1.

    Samples are stored at every step from ``store_from`` (default tau0) on. ``progress``
    is an optional callable ``progress(tau)``; keyword arguments build ``TimeOptions``.
    ``a0`` continues a previous run with its final acceleration (``TimeHistory.a_final``);
    by default a0 solves r(q0, v0, a0, tau0) = 0, which for the FE model's nearly massless
    rotations is only well posed at an equilibrated state.
    A step whose Newton iteration fails is halved up to ``max_halvings`` times; after
    that the run stops with ``success=False`` and keeps the history computed so far.
    ``sensitivity`` (fixed-step schemes): also the exact derivative of the final (q, v, a)
    with respect to the initial one, ``TimeHistory.sensitivity``, carried step by step
    (solvers.time.generalized_alpha step_sensitivity): one solve with 3 n_dof right-hand
    sides per step instead of one integration per unknown by finite differences.
    """
    options = options or TimeOptions(**kw)
    if not tau1 > tau0:
        raise BadInput(f"tau1 must exceed tau0, got tau0={tau0!r}, tau1={tau1!r}")
    q0 = np.asarray(q0, dtype=float).copy()
    v0 = np.asarray(v0, dtype=float).copy()
    store_from = tau0 if store_from is None else store_from
    start = time.perf_counter()
    if options.method == "dop853":
        if sensitivity:
            raise BadInput("sensitivity needs a fixed-step method (newmark or "
                             "generalized-alpha), not dop853")
        hist = _integrate_dop853(system, q0, v0, tau0, tau1, options, store_from)
    else:
        hist = _integrate_alpha(system, q0, v0, tau0, tau1, options, store_from, progress, a0,
                                sensitivity)
    hist.wall_time = time.perf_counter() - start
    hist.meta.update(method=options.method, dt=options.dt, rho_inf=options.rho_inf,
                     tau0=tau0, tau1=tau1)
    return hist


def _integrate_alpha(system, q, v, tau0, tau1, options, store_from, progress, a0,
                     sensitivity: bool = False) -> TimeHistory:
    par = options.alpha
    a = consistent_acceleration(system, q, v, tau0) if a0 is None else np.asarray(a0, float).copy()
    Z = np.eye(3 * q.size) if sensitivity else None
    n_steps = int(math.ceil((tau1 - tau0) / options.dt - 1e-9))
    h = (tau1 - tau0) / n_steps
    taus, qs, vs = [], [], []
    if tau0 >= store_from:
        taus.append(tau0), qs.append(q.copy()), vs.append(v.copy())
    n_newton = n_rejected = 0
    status, message = 0, "done"
    for k in range(n_steps):
        tau = tau0 + k * h
        try:
            q, v, a, Z, iters, rejected = _robust_step(system, q, v, a, Z, tau, h, par,
                                                       options)
        except _StepFailure as fail:
            n_newton += fail.iterations
            status, message = 1, str(fail)
            log.warning(message)
            break
        n_newton += iters
        n_rejected += rejected
        tau_next = tau0 + (k + 1) * h
        if tau_next >= store_from - 1e-12 * abs(store_from):
            taus.append(tau_next), qs.append(q.copy()), vs.append(v.copy())
        if progress is not None:
            progress(tau_next)
    q_arr = np.array(qs).T if qs else np.empty((q.size, 0))
    v_arr = np.array(vs).T if vs else np.empty((q.size, 0))
    return TimeHistory(np.array(taus), q_arr, v_arr, success=status == 0, status=status,
                       message=message, n_steps=k + 1 if status == 0 else k,
                       n_newton=n_newton, n_rejected=n_rejected, a_final=a,
                       sensitivity=Z if status == 0 else None)


class _StepFailure(RuntimeError):
    def __init__(self, message: str, iterations: int):
        super().__init__(message)
        self.iterations = iterations


def _robust_step(system, q, v, a, Z, tau, h, par, options):
    """A step of size h, split into 2^k substeps (k <= max_halvings) while Newton fails;
    the sensitivity Z (or None) follows the substeps."""
    iterations = 0
    for level in range(options.max_halvings + 1):
        n_sub = 2**level
        hs = h / n_sub
        qs, vs, as_, Zs = q, v, a, Z
        ok = True
        for j in range(n_sub):
            out = alpha_step(system, qs, vs, as_, tau + j * hs, hs, par, options.newton_tol,
                             options.max_newton, Zs)
            iterations += out.iterations
            if not out.converged:
                ok = False
                break
            qs, vs, as_, Zs = out.q, out.v, out.a, out.Z
        if ok:
            return qs, vs, as_, Zs, iterations, level
    raise _StepFailure(
        f"Newton did not converge at tau={tau + j * hs:.6g} with step {hs:.3g} after "
        f"{options.max_halvings} halvings (residual norm {out.residual_norm:.3g}); "
        f"history kept up to tau={tau:.6g}", iterations)


def _integrate_dop853(system, q, v, tau0, tau1, options, store_from) -> TimeHistory:
    n = q.size
    zeros = np.zeros(n)

    def rhs(tau, y):
        qq, vv = y[:n], y[n:]
        r0, (_, _, M) = residual_and_jacobians(system, qq, vv, zeros, tau)
        return np.concatenate([vv, -linear_solve(M, r0)])

    start = max(tau0, store_from)
    n_out = max(2, int(math.ceil((tau1 - start) / options.dt)) + 1)
    t_eval = np.linspace(start, tau1, n_out)
    sol = scipy.integrate.solve_ivp(rhs, (tau0, tau1), np.concatenate([q, v]), method="DOP853",
                                    t_eval=t_eval, rtol=options.rtol, atol=options.atol)
    return TimeHistory(sol.t, sol.y[:n], sol.y[n:], success=bool(sol.success),
                       status=0 if sol.success else 1, message=sol.message,
                       n_steps=int(sol.nfev // 12), n_newton=0)
