"""Pseudo-arclength continuation: prediction and step control of one run.

A step from a converged point z_k with unit tangent t_k predicts

    z_p = z_k + ds t_k + ds^2 / 2 (t_k - t_{k-1}) / |z_k - z_{k-1}|,           # Eq. (C1)

(the last term, the path's curvature kappa from the last two tangents, only with the
"quadratic" predictor, from the second step on, and while ds |kappa| <= quadratic_turn),
corrects it on the hyperplane through z_p normal to t_k (Eq. C2,
solvers.continuation.corrector), takes the new tangent (solvers.continuation.tangent)
and locates the special points passed (solvers.continuation.events). A step whose
corrector fails, whose tangent turns by more than max_angle or whose test function jumps
is halved (``shrink``); one that converged in at most ``fast_newton`` iterations lets
the next grow by ``grow``, up to ds_max.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from solvers.continuation.corrector import Corrector, CorrectorFailure
from solvers.continuation.events import Events, State
from solvers.continuation.tangent import accepted_tangent, tangent
from solvers.options import ContinuationOptions
from solvers.results import Branch, BranchPoint

log = logging.getLogger(__name__)


def continuation(
    problem,
    x0,
    lam0: float,
    options: ContinuationOptions | None = None,
    tangent=None,
    progress=None,
) -> Branch:
    """Follow the branch of R(x, lam) = 0 through (x0, lam0).

    Parameters
    ----------
    problem : AlgebraicProblem (``residual``, ``jacobian``, ``record``, ``n_unknowns``,
        ``parameter``).
    x0, lam0 : starting guess; corrected at fixed lam0 when ``tangent`` is None,
        otherwise on the hyperplane through (x0, lam0) normal to ``tangent``.
    options : ContinuationOptions.
    tangent : optional (n_unknowns + 1,) initial direction (dx, dlam), unscaled; it
        fixes the orientation (used by branch switching).
    progress : optional callable ``progress(point: BranchPoint)`` after every point.

    Returns
    -------
    Branch whose points are all converged; ``success`` False with a message saying where
    and why when the step size fell below ``ds_min`` (status 1) or the start did not
    converge (status 2).

    Examples
    --------
    The unit circle x^2 + lam^2 = 1 has folds at lam = +-1:

    >>> import numpy as np
    >>> class Circle:
    ...     n_unknowns, parameter = 1, "lam"
    ...     def residual(self, x, lam): return np.array([x[0]**2 + lam**2 - 1])
    ...     def jacobian(self, x, lam): return np.array([[2 * x[0]]]), np.array([2 * lam])
    ...     def record(self, x, lam): return {}
    >>> b = continuation(Circle(), np.array([1.0]), 0.0, ContinuationOptions(max_steps=40))
    >>> [round(sp.lam, 10) for sp in b.special_points if sp.kind == "fold"][:1]
    [1.0]
    """
    return _Run(problem, options or ContinuationOptions(), progress).run(x0, lam0, tangent)


def predict(a: State, ds: float, previous: State | None, options: ContinuationOptions):
    """The predictor of Eq. (C1) from the point a (and the one before, ``previous``); the
    curvature term only while the turn it predicts, ds |kappa|, stays below
    ``options.quadratic_turn`` (at a sharp turn such as the pitchfork vertex where a
    branch rejoins the trivial solution, extrapolating the curvature overshoots onto
    another branch)."""
    z = a.z + ds * a.t
    if previous is not None and options.predictor == "quadratic":
        kappa = (a.t - previous.t) / np.linalg.norm(a.z - previous.z)
        if ds * np.linalg.norm(kappa) <= options.quadratic_turn:
            z = z + 0.5 * ds**2 * kappa
    return z


class _Run:
    """One continuation run: the steps, their control and the branch they build."""

    def __init__(self, problem, options: ContinuationOptions, progress):
        self.problem = problem
        self.opt = options
        self.progress = progress
        self.corrector = Corrector(problem, options)
        self.branch = self.corrector.branch
        self.events = Events(self.corrector, self.append)

    def run(self, x0, lam0, direction) -> Branch:
        start = time.perf_counter()
        try:
            a = self.start(x0, lam0, direction)
        except CorrectorFailure as fail:
            self.finish(2, f"the initial point did not converge: {fail}", start)
            return self.branch
        self.append(a, 0.0)
        outward = self.leaves_bounds(a)
        if outward:  # started on a bound, heading out of the range
            self.finish(0, outward, start)
            return self.branch
        ds = self.opt.ds
        previous = None
        while self.branch.n_steps < self.opt.max_steps:
            try:
                b = self.step(a, ds, previous)
                b, bound = self.clip_to_bounds(a, b)
                stop = self.events.detect_and_locate(a, b)
            except CorrectorFailure as fail:
                self.branch.n_rejected += 1
                ds *= self.opt.shrink
                log.debug("step rejected (%s); ds -> %.3g", fail, ds)
                if ds < self.opt.ds_min:
                    _, lam = self.corrector.x_lam(a.z)
                    self.finish(
                        1,
                        f"stopped at {self.problem.parameter}={lam:.10g} after "
                        f"{self.branch.n_steps} steps: the step size fell below "
                        f"ds_min={self.opt.ds_min:g} ({fail}); the "
                        f"{len(self.branch.points)} converged points computed so "
                        f"far are kept",
                        start,
                    )
                    return self.branch
                continue
            self.branch.n_steps += 1
            if stop:  # the points beyond a stop point are dropped
                self.finish(0, stop, start)
                return self.branch
            self.append(b, ds)
            if bound:
                self.finish(0, bound, start)
                return self.branch
            if b.n_newton <= self.opt.fast_newton:
                ds = min(ds * self.opt.grow, self.opt.ds_max)
            previous, a = a, b
        self.finish(0, f"max_steps={self.opt.max_steps} reached", start)
        return self.branch

    def start(self, x0, lam0, direction) -> State:
        """The first point: (x0, lam0) corrected at fixed lam0, or on the hyperplane
        normal to the unscaled ``direction``; its tangent oriented by ``direction`` or
        by options.direction."""
        corrector = self.corrector
        t_ref = corrector.unit_normal(direction)
        z, Jx, Jl, its = corrector.correct(corrector.to_z(x0, lam0), t_ref)
        t, bp_test = tangent(corrector, Jx, Jl, t_ref)
        if direction is None and self.opt.direction < 0:
            t, bp_test = -t, (-bp_test[0], bp_test[1])  # det [J; -t^T] = -det [J; t^T]
        return self.events.state(z, t, bp_test, its)

    def step(self, a: State, ds: float, previous: State | None = None) -> State:
        """The next point at arclength ds from a (Eqs. C1, C2), or CorrectorFailure."""
        corrector = self.corrector
        z, Jx, Jl, its = corrector.correct(
            predict(a, ds, previous, self.opt),
            a.t,
            max_update=self.opt.update_limit * self.opt.ds_max,
            accept_chord=corrector.refines_tangents,
        )
        t, bp_test = accepted_tangent(corrector, z, Jx, Jl, a.t)
        if t @ a.t < math.cos(self.opt.max_angle):
            raise CorrectorFailure(
                f"the tangent turned by {math.acos(min(1, t @ a.t)):.3g} "
                f"rad > max_angle={self.opt.max_angle:g}"
            )
        return self.events.state(z, t, bp_test, its)

    def leaves_bounds(self, a: State) -> str:
        """A message when a lies on lam_min or lam_max and its tangent points out of the
        range (no step would come back inside before crossing it again), else ""."""
        lam, dlam = self.corrector.x_lam(a.z)[1], a.t[-1]
        if lam >= self.opt.lam_max and dlam > 0:
            return f"reached lam_max={self.opt.lam_max:g} (started on it)"
        if lam <= self.opt.lam_min and dlam < 0:
            return f"reached lam_min={self.opt.lam_min:g} (started on it)"
        return ""

    def clip_to_bounds(self, a: State, b: State):
        """Replace b by the point on lam_min / lam_max when b lies beyond it."""
        corrector = self.corrector
        lam_a, lam_b = corrector.x_lam(a.z)[1], corrector.x_lam(b.z)[1]
        for bound, name in ((self.opt.lam_max, "lam_max"), (self.opt.lam_min, "lam_min")):
            if (lam_b - bound) * (lam_a - bound) < 0 or lam_b == bound:
                frac = (bound - lam_a) / (lam_b - lam_a)
                z_guess = a.z + frac * (b.z - a.z)
                z_guess[-1] = bound / corrector.scale[-1]
                try:
                    z, Jx, Jl, its = corrector.correct(z_guess, corrector.unit_normal(None))
                except CorrectorFailure:
                    return b, f"{name}={bound:g} passed (the bound itself did not converge)"
                return (
                    self.events.state(z, *tangent(corrector, Jx, Jl, a.t), its),
                    f"reached {name}={bound:g}",
                )
        return b, ""

    def append(self, st: State, ds: float, special: str = "") -> None:
        """Store the converged point st, reached by a step ds, on the branch."""
        x, lam = self.corrector.x_lam(st.z)
        # every stored state has its record (Events.state, Events.special_point)
        assert st.record is not None
        point = BranchPoint(x, lam, st.record, st.t.copy(), st.n_newton, ds, special)
        self.branch.points.append(point)
        if self.progress is not None:
            self.progress(point)

    def finish(self, status: int, message: str, start: float) -> None:
        self.branch.status = status
        self.branch.success = status == 0
        self.branch.message = message
        self.branch.wall_time = time.perf_counter() - start
        (log.info if status == 0 else log.warning)("continuation: %s", message)


__all__ = ["continuation", "predict"]
