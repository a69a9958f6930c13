"""The entry point ``integrate``: fixed-step implicit schemes and an adaptive reference."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from physics.errors import BadInput
from solvers.linalg import linear_solve
from solvers.results import TimeHistory
from solvers.time._kernels import NEWTON_FAILED
from solvers.time.compiled import CHUNK_STEPS, CompiledLoop, compiled_kernel
from solvers.time.generalized_alpha import (
    AlphaParameters,
    StepFailure,
    consistent_acceleration,
    residual_and_jacobians,
    robust_step,
)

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
    compiled : run the fixed-step schemes in compiled code when the system provides a
        compiled kernel (protocol item 13, solvers.time.compiled); the same steps as the
        Python loop, which runs otherwise (and always with ``sensitivity``).
    reuse_tangent : in compiled code, keep the factorised effective tangent across Newton
        iterations and steps while the updates contract by REFRESH_CONTRACTION or better
        (chord iterations, stopped by the same contraction bound). Each step then leaves
        an error up to newton_tol where full Newton's quadratic convergence leaves far
        less, and the run amplifies it: the FE beam's observable maxima after 600 forcing
        periods move by 1e-9 (round-off, 3e-15, without it). The modal beam keeps one
        factorisation for a whole run; the FE beam refactorises about once per step
        (its stiff axial and shear directions turn with the sections). Off by default.
    """

    method: str = "newmark"
    dt: float = 0.02
    rho_inf: float = 1.0
    newton_tol: float = 1e-10
    max_newton: int = 20
    max_halvings: int = 6
    rtol: float = 1e-10
    atol: float = 1e-12
    compiled: bool = True
    reuse_tangent: bool = False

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
        for name in ("compiled", "reuse_tangent"):
            if not isinstance(getattr(self, name), bool):
                raise BadInput(f"{name} must be True or False, got {getattr(self, name)!r}")

    @property
    def alpha(self) -> AlphaParameters:
        if self.method == "newmark":
            return AlphaParameters.newmark()
        return AlphaParameters.chung_hulbert(self.rho_inf)


def integrate(
    system,
    q0,
    v0,
    tau0: float,
    tau1: float,
    options: TimeOptions | None = None,
    store_from: float | None = None,
    progress=None,
    a0=None,
    sensitivity: bool = False,
    **kw,
) -> TimeHistory:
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
            raise BadInput(
                "sensitivity needs a fixed-step method (newmark or generalized-alpha), not dop853"
            )
        hist = _integrate_dop853(system, q0, v0, tau0, tau1, options, store_from)
    else:
        hist = _integrate_alpha(
            system, q0, v0, tau0, tau1, options, store_from, progress, a0, sensitivity
        )
    hist.wall_time = time.perf_counter() - start
    hist.meta.update(
        method=options.method, dt=options.dt, rho_inf=options.rho_inf, tau0=tau0, tau1=tau1
    )
    return hist


def _integrate_alpha(
    system, q, v, tau0, tau1, options, store_from, progress, a0, sensitivity: bool = False
) -> TimeHistory:
    a = consistent_acceleration(system, q, v, tau0) if a0 is None else np.asarray(a0, float).copy()
    n_steps = int(math.ceil((tau1 - tau0) / options.dt - 1e-9))
    run = _Run(
        q,
        v,
        a,
        np.eye(3 * q.size) if sensitivity else None,
        tau0,
        (tau1 - tau0) / n_steps,
        n_steps,
        store_from,
    )
    compiled = None if sensitivity or not options.compiled else compiled_kernel(system)
    if compiled is None:
        _python_steps(system, run, options, progress)
    else:
        _compiled_steps(
            system,
            CompiledLoop(compiled, q.size, tau0, run.h, options.alpha, options),
            run,
            options,
            progress,
        )
    return run.history()


class _Run:
    """The state of a fixed-step run: (q, v, a) and the sensitivity Z after ``k`` steps of
    size h from tau0, the stored states (from step ``first`` on), counters and outcome."""

    def __init__(self, q, v, a, Z, tau0, h, n_steps, store_from):
        self.q, self.v, self.a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        self.Z, self.tau0, self.h, self.n_steps = Z, tau0, h, n_steps
        self.first = _first_stored(tau0, h, n_steps, store_from)
        self.Q = np.empty((q.size, max(0, n_steps + 1 - self.first)))
        self.V = np.empty_like(self.Q)
        self.k = self.n_newton = self.n_rejected = 0
        self.status, self.message = 0, "done"
        self._store()

    def tau(self, k: int) -> float:
        return self.tau0 + k * self.h

    def _store(self):
        column = self.k - self.first
        if column >= 0:
            self.Q[:, column], self.V[:, column] = self.q, self.v

    def advance(self, step):
        """Take the result of solvers.time.generalized_alpha ``robust_step`` as step k."""
        q, v, a, self.Z, iterations, rejected = step
        self.q[:], self.v[:], self.a[:] = q, v, a
        self.n_newton += iterations
        self.n_rejected += rejected
        self.k += 1
        self._store()

    def fail(self, failure: StepFailure):
        self.n_newton += failure.iterations
        self.status, self.message = 1, str(failure)
        log.warning(self.message)

    def history(self) -> TimeHistory:
        stored = max(0, self.k + 1 - self.first)
        taus = self.tau0 + np.arange(self.first, self.first + stored) * self.h
        return TimeHistory(
            taus,
            self.Q[:, :stored],
            self.V[:, :stored],
            success=self.status == 0,
            status=self.status,
            message=self.message,
            n_steps=self.k,
            n_newton=self.n_newton,
            n_rejected=self.n_rejected,
            a_final=self.a,
            sensitivity=self.Z if self.status == 0 else None,
        )


def _first_stored(tau0: float, h: float, n_steps: int, store_from: float) -> int:
    """The first step count m whose state is stored: tau0 + m h >= store_from (to 1e-12
    relative for m >= 1; m = 0 exactly); n_steps + 1 when none is."""
    if tau0 >= store_from:
        return 0
    taus = tau0 + np.arange(1, n_steps + 1) * h
    return 1 + int(np.searchsorted(taus, store_from - 1e-12 * abs(store_from), side="left"))


def _robust(system, run: _Run, options):
    """Step run.k in Python (halved while Newton fails); False once it cannot be done."""
    try:
        run.advance(
            robust_step(
                system, run.q, run.v, run.a, run.Z, run.tau(run.k), run.h, options.alpha, options
            )
        )
    except StepFailure as failure:
        run.fail(failure)
        return False
    return True


def _python_steps(system, run: _Run, options, progress):
    while run.k < run.n_steps and _robust(system, run, options):
        if progress is not None:
            progress(run.tau(run.k))


def _compiled_steps(system, loop: CompiledLoop, run: _Run, options, progress):
    """Chunks of CHUNK_STEPS compiled steps; a step whose Newton iteration fails there
    is redone (and halved) in Python."""
    while run.k < run.n_steps:
        status, run.k, iterations = loop.run(
            run.q,
            run.v,
            run.a,
            run.k,
            min(run.n_steps, run.k + CHUNK_STEPS),
            run.Q,
            run.V,
            run.first,
        )
        run.n_newton += iterations
        if status == NEWTON_FAILED and not _robust(system, run, options):
            return
        if progress is not None:
            progress(run.tau(run.k))


def _integrate_dop853(system, q, v, tau0, tau1, options, store_from) -> TimeHistory:
    import scipy.integrate  # 0.4 s of imports that the fixed-step schemes do not need

    n = q.size
    zeros = np.zeros(n)

    def rhs(tau, y):
        qq, vv = y[:n], y[n:]
        r0, (_, _, M) = residual_and_jacobians(system, qq, vv, zeros, tau)
        return np.concatenate([vv, -linear_solve(M, r0)])

    start = max(tau0, store_from)
    n_out = max(2, int(math.ceil((tau1 - start) / options.dt)) + 1)
    t_eval = np.linspace(start, tau1, n_out)
    sol = scipy.integrate.solve_ivp(
        rhs,
        (tau0, tau1),
        np.concatenate([q, v]),
        method="DOP853",
        t_eval=t_eval,
        rtol=options.rtol,
        atol=options.atol,
    )
    return TimeHistory(
        sol.t,
        sol.y[:n],
        sol.y[n:],
        success=bool(sol.success),
        status=0 if sol.success else 1,
        message=sol.message,
        n_steps=int(sol.nfev // 12),
        n_newton=0,
    )
