"""The pseudo-arclength corrector: Newton and chord updates on the bordered system.

In scaled unknowns z = (x / x_scale, lam / lam_scale) a point is corrected from a guess
z_p on the hyperplane normal to a unit vector t (the tangent of the last point, Keller
1977) by Newton's method on

    R(x, lam) = 0,    t . (z - z_p) = 0,                                     # Eq. (C2)

with the bordered Jacobian [[R_x, R_lam], [t^T]] (scaled). Between Newton updates the
last factorisation may be reused (chord updates) while they contract. A point is accepted
on an update below newton_tol (1 + |z|) (max norm) with max |R| <= residual_tol at the
point itself: no unevaluated point is ever accepted.

A problem signals that it cannot be evaluated at a point by raising one of
:data:`EVALUATION_ERRORS`, or by returning non-finite values: the corrector then fails
with that message (:class:`CorrectorFailure`) and a continuation step is halved. Those
are the numerical failures: a physics.errors.NumericalFailure (the stage Newton failure
of solvers.shooting.ShootingError, a parameter value the model rejects,
solvers.protocol.with_parameter), a singular factorisation (numpy.linalg.LinAlgError,
which solvers.linalg raises for SuperLU's too), a floating-point overflow. Any other
exception is a programming error and propagates: a step is never halved around a bug.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from physics.errors import BadInput, ConvergenceFailure, NumericalFailure
from solvers.linalg import bordered_matrix, chord_solver, factorization
from solvers.options import ContinuationOptions
from solvers.results import Branch

#: Exceptions of residual/jacobian that mean "cannot evaluate here" (a failed inner
#: Newton solve, a parameter the model rejects, a singular matrix, an overflow): the
#: corrector fails with the exception's message.
EVALUATION_ERRORS = (NumericalFailure, np.linalg.LinAlgError, FloatingPointError, OverflowError)


class CorrectorFailure(ConvergenceFailure):
    """The corrector did not converge; the message says why and where."""


def unknown_scale(options: ContinuationOptions, n: int, problem=None) -> np.ndarray:
    """The scales of (x, lam) in which the continuation measures its arclength: x_scale
    (a float or n floats), times the problem's own ``arclength_scale`` when it has one
    (n floats, or None: a discretised field's unknowns weighted by their share of it, so
    that the arclength of a branch does not grow with the mesh), and lam_scale."""
    x_scale = np.asarray(options.x_scale, dtype=float).ravel()
    if x_scale.size not in (1, n):
        raise BadInput(f"x_scale must be a float or have {n} entries, got {x_scale.size}")
    own = getattr(problem, "arclength_scale", None)
    scale = np.broadcast_to(x_scale, (n,)) if own is None else x_scale * own
    return np.append(scale, options.lam_scale)


class Corrector:
    """The corrector of one problem: scaling, Newton and chord updates, counters.

    Parameters
    ----------
    problem : AlgebraicProblem (solvers.protocol).
    options : ContinuationOptions (tolerances, chord updates, scales).
    branch : the Branch whose counters (n_newton, n_chord, n_residual, n_jacobian) the
        corrector advances (a new empty one by default).

    The public interface, for continuation and for callers that correct points of a
    branch themselves (solvers.extrema): :meth:`to_z` / :meth:`x_lam` (scaled unknowns),
    :meth:`unit_normal`, :meth:`jacobian`, :meth:`correct` (Newton, Eq. C2),
    :meth:`chord_correct` (with a given factorisation, no Jacobian),
    :attr:`last_factorization` and :meth:`bordered_factorization`. Both correctors raise
    :class:`CorrectorFailure` saying why they did not converge.
    """

    def __init__(self, problem, options: ContinuationOptions, branch: Branch | None = None):
        self.problem = problem
        self.opt = options
        self.n = int(problem.n_unknowns)
        self.scale = unknown_scale(options, self.n, problem)
        self.branch = Branch(problem.parameter) if branch is None else branch
        # unknowns the problem's Jacobian holds in a diagonal block (the resultants of the
        # mixed FE form): condensed out of every bordered solve (solvers.linalg)
        self.eliminate = getattr(problem, "eliminable", None)
        # chord updates only pay where a residual costs much less than a Jacobian and its
        # factorisation (harmonic balance; a shooting residual is the whole flow)
        self.max_chord = options.max_chord if getattr(problem, "cheap_residual", False) else 0
        # and accepting a step on a chord update needs the Jacobian's products for its
        # tangent (solvers.continuation.tangent.refined_tangent)
        self.refines_tangents = self.max_chord > 0 and hasattr(problem, "jacobian_operator")
        # (R_x, t, factorisation) of the last Newton corrector's bordered matrix
        self._last_factorization: tuple[Any, np.ndarray, Any] | None = None

    # --- scaled unknowns ------------------------------------------------------------
    def to_z(self, x, lam) -> np.ndarray:
        """Scaled unknowns z = (x / x_scale, lam / lam_scale), (n + 1,)."""
        return np.append(np.asarray(x, dtype=float), float(lam)) / self.scale

    def x_lam(self, z):
        """(x, lam) of scaled unknowns z."""
        y = z * self.scale
        return y[:-1], float(y[-1])

    def unit_normal(self, direction) -> np.ndarray:
        """The unit vector in scaled unknowns of an unscaled direction (dx, dlam); None:
        the lam axis (a fixed-lam corrector)."""
        if direction is None:
            normal = np.zeros(self.n + 1)
            normal[-1] = 1.0
            return normal
        normal = np.asarray(direction, dtype=float) / self.scale
        return normal / np.linalg.norm(normal)

    def jacobian(self, z) -> tuple[Any, np.ndarray]:
        """(R_x, R_lam) at z as the problem gives them, unscaled: the factorisations of
        :meth:`bordered_factorization` carry the scales."""
        x, lam = self.x_lam(z)
        Jx, Jl = self.problem.jacobian(x, lam)
        self.branch.n_jacobian += 1
        return Jx, np.asarray(Jl, dtype=float)

    # --- correctors -----------------------------------------------------------------
    def correct(
        self,
        z_guess,
        t,
        max_update: float = math.inf,
        near_singular: bool = False,
        chord: bool = True,
        accept_chord: bool = False,
    ):
        """Newton on R = 0, t . (z - z_guess) = 0 (Eq. C2); returns (z, Jx, Jl, updates)
        with the Jacobian at the accepted z (None, None when a chord update accepted it),
        or raises CorrectorFailure. The last factorisation, of [J; t^T], is kept for the
        tangents (:attr:`last_factorization`, :meth:`bordered_factorization`).

        For a problem with ``cheap_residual`` True, between Newton updates the last
        factorisation is reused (chord updates, at most ``max_chord`` in all) while each
        update is at most ``chord_rate`` of the one before: after a Newton update from
        the predictor the chord contracts by 0.01 to 0.1 per update on the FE branch. A
        Newton update at z is the acceptance test, and the Jacobian is then that at the
        accepted z. With ``accept_chord`` (the steps of a run, for a problem with a
        ``jacobian_operator``) a chord update is the test instead: with its contraction
        rho = |dz_k| / |dz_k-1| <= chord_rate, the distance of z to the root is at most
        |dz_k| / (1 - chord_rate), which must be within newton_tol (1 + |z|), the bound
        the Newton test gives; the tangent is then refined
        (solvers.continuation.tangent.refined_tangent), so that a step takes one
        Jacobian instead of two.
        ``near_singular`` (used when locating branch points, where the bordered matrix
        is singular and Newton updates along its null vector are round-off amplified)
        relaxes the update test to sqrt(newton_tol); the residual test is unchanged.
        ``max_update``: a larger Newton update fails the corrector (it is leaving for
        another branch).
        """
        z = z_guess.copy()
        tol = math.sqrt(self.opt.newton_tol) if near_singular else self.opt.newton_tol
        rate = self.opt.chord_rate
        lu, previous, chords, budget = None, math.inf, 0, self.max_chord if chord else 0
        for its in range(self.opt.max_newton + 1):
            while True:
                lam = self.x_lam(z)[1]
                R, dz = self._update(z, z_guess, t, lu)
                r_norm, step = float(np.max(np.abs(R))), float(np.max(np.abs(dz)))
                bound = tol * (1.0 + np.max(np.abs(z)))
                converged = r_norm <= self.opt.residual_tol and step <= bound
                contracting = step <= rate * previous
                if (
                    accept_chord
                    and lu is not None
                    and contracting
                    and r_norm <= self.opt.residual_tol
                    and step <= (1.0 - rate) * bound
                ):
                    self.branch.n_newton += its
                    return z, None, None, its + chords
                if lu is None or converged or not contracting or chords >= budget:
                    break  # a Newton update at this z
                z, previous, chords = z + dz, step, chords + 1
                self.branch.n_chord += 1
            try:
                Jx, Jl = self.jacobian(z)
                lu = self.bordered_factorization(Jx, Jl, t)
                self._last_factorization = (Jx, t, lu)
                dz = -np.asarray(lu.solve(np.append(R, t @ (z - z_guess))))
            except EVALUATION_ERRORS as err:
                raise CorrectorFailure(
                    f"evaluation failed at {self.problem.parameter}={lam:.10g}: {err}"
                ) from err
            self._check_finite(R, dz, lam)
            r_norm, step = float(np.max(np.abs(R))), float(np.max(np.abs(dz)))
            if r_norm <= self.opt.residual_tol and step <= tol * (1.0 + np.max(np.abs(z))):
                self.branch.n_newton += its
                return z, Jx, Jl, its + chords
            if step > max_update:
                raise CorrectorFailure(
                    f"Newton update {step:.3g} exceeds {max_update:.3g} "
                    f"at {self.problem.parameter}={lam:.10g}"
                )
            z, previous = z + dz, step
        self.branch.n_newton += self.opt.max_newton
        raise CorrectorFailure(
            f"no convergence in {self.opt.max_newton} Newton iterations "
            f"near {self.problem.parameter}={lam:.10g} (|R| = {r_norm:.3g}, "
            f"last update {step:.3g})"
        )

    def chord_correct(self, z_guess, t, lu):
        """The point of R = 0, t . (z - z_guess) = 0 by chord updates with a given
        factorisation ``lu`` of a bordered matrix [J; t_0^T] at a point near it (any
        nearby Jacobian and border serve: the iteration's fixed point is the root), no
        Jacobian evaluated. With contraction rate rho = |dz_k| / |dz_k-1| <= chord_rate
        the error of z is at most |dz| / (1 - rho). A Newton corrector's last update is
        below newton_tol (1 + |z|) and its point, converged quadratically, is far more
        accurate than that; so the chord updates go on to ``chord_target`` times it, or
        to where they stop contracting (round-off) when they are within
        (1 - chord_rate) newton_tol (1 + |z|) by then, with |R(z)| <= residual_tol at the
        accepted z and at least one measured contraction, in at most
        ``chord_max_updates``. Returns z, or None when the updates do not contract before
        that (the caller then corrects with Newton)."""
        z, previous, rate = z_guess.copy(), math.inf, self.opt.chord_rate
        for _ in range(self.opt.chord_max_updates):
            R, dz = self._update(z, z_guess, t, lu)
            step = float(np.max(np.abs(dz)))
            tol = self.opt.newton_tol * (1.0 + np.max(np.abs(z)))
            small_residual = float(np.max(np.abs(R))) <= self.opt.residual_tol
            if step > rate * previous:
                ok = small_residual and previous <= (1.0 - rate) * tol
                return z if ok else None
            if previous < math.inf and small_residual and step <= self.opt.chord_target * tol:
                return z
            z, previous = z + dz, step
            self.branch.n_chord += 1
        return None

    @property
    def last_factorization(self):
        """The factorisation of the last corrector's bordered matrix at its accepted z."""
        return None if self._last_factorization is None else self._last_factorization[2]

    def bordered_factorization(self, Jx, Jl, t):
        """The factorisation of the bordered Jacobian in scaled unknowns, [[R_x S, R_lam
        s], [t^T]] with S, s the scales of x and lam (:meth:`jacobian` gives R_x, R_lam):
        the last Newton corrector's when it was of this Jacobian (the same object) and
        border, else a new one. That matrix is [[R_x, R_lam], [(t / scale)^T]]
        diag(scale): the problem's Jacobian is factorised as it is, bordered by
        t / scale, and the solutions are divided by the scales (no pass over the
        Jacobian's entries)."""
        last = self._last_factorization
        if last is not None and last[0] is Jx and np.array_equal(last[1], t):
            return last[2]
        if np.all(self.scale == 1.0):
            return factorization(bordered_matrix(Jx, Jl, t), self.eliminate)
        return _ScaledFactorization(
            factorization(bordered_matrix(Jx, Jl, t / self.scale), self.eliminate), self.scale
        )

    def _update(self, z, z_guess, t, lu):
        """R(z) and, when a factorisation ``lu`` is given, the chord update
        -lu^-1 (R, t . (z - z_guess)) (else zeros)."""
        x, lam = self.x_lam(z)
        try:
            R = np.asarray(self.problem.residual(x, lam), dtype=float)
            self.branch.n_residual += 1
            dz = (
                np.zeros(z.size)
                if lu is None
                else -np.asarray(chord_solver(lu)(np.append(R, t @ (z - z_guess))))
            )
        except EVALUATION_ERRORS as err:
            raise CorrectorFailure(
                f"evaluation failed at {self.problem.parameter}={lam:.10g}: {err}"
            ) from err
        self._check_finite(R, dz, lam)
        return R, dz

    def _check_finite(self, R, dz, lam: float) -> None:
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(dz))):
            raise CorrectorFailure(
                f"non-finite residual or update at {self.problem.parameter}={lam:.10g}"
            )


class _ScaledFactorization:
    """The factorisation of B diag(scale) from one of B (``lu``): solutions divided by
    the scales, det B diag(scale) = det B prod(scale) (the scales are positive)."""

    def __init__(self, lu, scale: np.ndarray):
        self.lu, self.scale = lu, scale

    def solve(self, b, transposed: bool = False):
        if transposed:
            return self.lu.solve(np.asarray(b, dtype=float) / self.scale, True)
        return self.lu.solve(b) / self.scale

    def unrefined_solve(self, b):
        return chord_solver(self.lu)(b) / self.scale

    def slogdet(self):
        sign, logdet = self.lu.slogdet()
        return sign, logdet + float(np.sum(np.log(self.scale)))


def correct_at(problem, x0, lam: float, options: ContinuationOptions | None = None):
    """Newton on R(x, lam) = 0 at fixed lam from x0 with the corrector and acceptance
    tests of continuation; returns (x, iterations) or raises CorrectorFailure (a
    ConvergenceFailure) saying why it did not converge."""
    x, _, its = correct_along(problem, x0, lam, None, options)
    return x, its


def correct_along(problem, x0, lam0: float, direction, options: ContinuationOptions | None = None):
    """Newton on R(x, lam) = 0 restricted to the hyperplane through (x0, lam0) normal to
    ``direction`` (an unscaled (dx, dlam), n_unknowns + 1; None: dlam, i.e. fixed lam),
    the corrector and acceptance tests of continuation: unlike a fixed-lam solve it also
    converges at and near a fold. Returns (x, lam, iterations) or raises
    CorrectorFailure (a ConvergenceFailure) saying why it did not converge."""
    corrector = Corrector(problem, options or ContinuationOptions())
    z, _, _, its = corrector.correct(corrector.to_z(x0, lam0), corrector.unit_normal(direction))
    x, lam = corrector.x_lam(z)
    return x, lam, its


__all__ = [
    "Corrector",
    "CorrectorFailure",
    "EVALUATION_ERRORS",
    "correct_along",
    "correct_at",
    "unknown_scale",
]
