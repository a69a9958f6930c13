"""Pseudo-arclength continuation of R(x, lam) = 0 with fold, branch-point and
period-doubling location and branch switching.

The engine sees only an AlgebraicProblem (solvers.protocol). In scaled unknowns
z = (x / x_scale, lam / lam_scale), a step from a converged point z_k with unit tangent
t_k predicts

    z_p = z_k + ds t_k + ds^2 / 2 (t_k - t_{k-1}) / |z_k - z_{k-1}|,           # Eq. (C1)

(the last term, the path's curvature kappa from the last two tangents, only with the
"quadratic" predictor, from the second step on, and while ds |kappa| <= QUADRATIC_TURN)
and corrects by Newton on the bordered system (Keller 1977)

    R(x, lam) = 0,    t_k . (z - z_p) = 0,

with the Jacobian [[R_x, R_lam], [t_k^T]] (scaled). The next tangent solves
[[R_x, R_lam], [t_k^T]] t = (0, 1), normalised, so its orientation follows t_k.

Test functions, evaluated at every converged point (Govaerts, Numerical Methods for
Bifurcations of Dynamical Equilibria, SIAM 2000, Sect. 3-4; Kuznetsov, Elements of
Applied Bifurcation Theory, Sect. 10.2):

- fold: dlam/ds, the last component of t;
- branch point (BP): det [[R_x, R_lam], [t^T]], which changes sign at a simple BP;
- period doubling (PD): det(I + Phi) = prod (1 + mu_i) from the Floquet multipliers that
  ``record`` returns under ``multipliers`` (solvers.floquet.period_doubling_test);
- Neimark-Sacker (NS, only when asked for in ``detect``): prod_{i<j} (mu_i mu_j - 1)
  from the same multipliers (solvers.floquet.neimark_sacker_test); a located zero whose
  multipliers have no complex pair on the unit circle is a neutral saddle and is dropped;
- the problem's own test functions, when it has ``test_functions(x, lam) -> dict``
  (solvers.bifurcation_curves: the cusp coefficient of a fold curve).

A sign change between two consecutive points is located by Brent's method on the
arclength sigma in (0, ds) along the chord, every trial point corrected with the
constraint t_k . (z - z_k) = sigma. Problems signal a failed evaluation by raising an
ArithmeticError (solvers.shooting.ShootingError is one), a ValueError (LinAlgError, or a
model rejecting a parameter value) or a RuntimeError, or by returning non-finite values:
the corrector then fails with that message and the step is halved.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solvers.floquet import neimark_sacker_test, period_doubling_test, torus_pair
from solvers.linalg import bordered_matrix, chord_solver, factorization
from solvers.options import ContinuationOptions
from solvers.results import Branch, BranchPoint, SpecialPoint

log = logging.getLogger(__name__)

#: Exceptions of residual/jacobian that mean "cannot evaluate here" (a failed inner
#: Newton solve, a singular matrix, a parameter the model rejects): the corrector fails
#: with the exception's message and the step is halved.
_EVALUATION_ERRORS = (ArithmeticError, ValueError, RuntimeError)


#: The largest turn ds |kappa| (rad) over a step for which the quadratic predictor keeps
#: its curvature term (Eq. C1).
QUADRATIC_TURN = 0.2
#: A located zero of a test function must be one: a value above this share of the larger
#: end value at the located sign change means the function jumped there (the corrector
#: changed branch along the chord), and the step is rejected and halved. A zero located to
#: xtol leaves about 2 xtol / ds of it (6e-5 for a branch point), so 1e-3 is a margin of
#: 16; jumps seen: 4e-2 and 0.19 at the end of the modal N = 2 harmonic-balance branch,
#: 3.1e-3 at the end of the FE branch (4 elements of order 4, H = 30), where the trial
#: points near the pitchfork vertex converged onto the trivial solution at Omega = 3.6243,
#: 0.046 below the branch point (with 1e-2 that was taken for the branch point).
LOCATE_JUMP = 1e-3
#: A chord update larger than this share of the one before hands over to Newton.
CHORD_RATE = 0.25
#: Chord updates a fixed-factorisation correction (:meth:`_Engine.chord_correct`) may
#: take, and the share of the Newton update tolerance it converges to.
CHORD_MAX_UPDATES = 30
CHORD_TARGET = 1e-3
#: GMRES for a tangent (:meth:`_Engine.refined_tangent`): the relative tolerance of its
#: preconditioned residual and its largest number of products (a Jacobian and its
#: factorisation cost about 12 products of the FE branch).
TANGENT_TOL = 1e-9
TANGENT_PRODUCTS = 12
#: Inverse iterations for the null vector of the bordered matrix at a branch point.
BRANCH_SWITCH_ITERATIONS = 3


class _CorrectorFailure(Exception):
    """The corrector did not converge; the message says why."""


@dataclass
class _State:
    """A converged point in scaled unknowns with everything the tests need."""

    z: np.ndarray
    t: np.ndarray
    n_newton: int
    record: dict | None = None
    tests: dict | None = None
    bp_test: tuple | None = None


def continuation(problem, x0, lam0: float, options: ContinuationOptions | None = None,
                 tangent=None, progress=None) -> Branch:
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
    return _Engine(problem, options or ContinuationOptions(), progress).run(x0, lam0, tangent)


def correct_at(problem, x0, lam: float, options: ContinuationOptions | None = None):
    """Newton on R(x, lam) = 0 at fixed lam from x0 with the corrector and acceptance
    tests of :func:`continuation`; returns (x, iterations) or raises ArithmeticError
    saying why it did not converge."""
    x, _, its = correct_along(problem, x0, lam, None, options)
    return x, its


def correct_along(problem, x0, lam0: float, direction, options: ContinuationOptions | None = None):
    """Newton on R(x, lam) = 0 restricted to the hyperplane through (x0, lam0) normal to
    ``direction`` (an unscaled (dx, dlam), n_unknowns + 1; None: dlam, i.e. fixed lam),
    the corrector and acceptance tests of :func:`continuation`: unlike a fixed-lam
    solve it also converges at and near a fold. Returns (x, lam, iterations) or raises
    ArithmeticError saying why it did not converge."""
    engine = _Engine(problem, options or ContinuationOptions(), None)
    try:
        z, _, _, its = engine.correct(engine.to_z(x0, lam0), engine.unit_normal(direction))
    except _CorrectorFailure as fail:
        raise ArithmeticError(str(fail)) from fail
    x, lam = engine.x_lam(z)
    return x, lam, its


def switch_at_period_doubling(problem, point: SpecialPoint, amplitude: float,
                              options: ContinuationOptions | None = None, direction: int = 1,
                              progress=None, doubled=None) -> Branch:
    """Start the period-2 branch at a period-doubling point of ``problem``.

    The doubled problem (``problem.period_doubled()``) has a branch point where the
    period-1 orbit has the multiplier -1; its new branch leaves along the Floquet
    eigenvector e of that multiplier. The start is x_PD + amplitude e (e of unit scaled
    norm, its largest component of the sign of ``direction``), corrected on the
    hyperplane normal to (e, 0).
    ``problem`` must provide ``period_doubled()`` (or pass the doubled problem as
    ``doubled``) and ``monodromy(x, lam)``.
    """
    options = options or ContinuationOptions()
    if point.kind != "PD":
        raise ValueError(f"point must be a PD special point, got kind {point.kind!r}")
    mu, vectors = np.linalg.eig(problem.monodromy(point.x, point.lam))
    e = vectors[:, int(np.argmin(np.abs(mu + 1.0)))]
    e = np.real(e * np.conj(e[np.argmax(np.abs(e))]))         # the real eigenvector
    scale = _Engine(problem, options, None).scale
    t = _orient(np.append(e / scale[:-1], 0.0), direction)
    x_start = point.x + amplitude * t[:-1] * scale[:-1]
    doubled = problem.period_doubled() if doubled is None else doubled
    return continuation(doubled, x_start, point.lam, options, tangent=t * scale,
                        progress=progress)


def switch_at_branch_point(problem, point: SpecialPoint, amplitude: float,
                           options: ContinuationOptions | None = None, direction: int = 1,
                           progress=None) -> Branch:
    """Start the crossing branch at a located branch point.

    At a simple BP the null space of the scaled [R_x, R_lam] is two-dimensional; the new
    direction is its vector orthogonal to the tangent t of the branch the point was found
    on, i.e. the null vector of the bordered matrix B = [[R_x, R_lam], [t^T]], found by
    inverse iteration with one factorisation of B (singular at the BP up to the location
    tolerance, so BRANCH_SWITCH_ITERATIONS iterations converge; a dense SVD costs 4 s at
    the 2432 unknowns of the FE branch). The start is z_BP + amplitude t_new.
    """
    options = options or ContinuationOptions()
    if point.kind != "BP":
        raise ValueError(f"point must be a BP special point, got kind {point.kind!r}")
    engine = _Engine(problem, options, None)
    z = engine.to_z(point.x, point.lam)
    Jx, Jl = engine.scaled_jacobian(z)
    t = np.asarray(point.tangent, dtype=float) / np.linalg.norm(point.tangent)
    lu = factorization(bordered_matrix(Jx, Jl, t), engine.eliminate)
    v = np.random.default_rng(0).standard_normal(z.size)       # deterministic start
    for _ in range(BRANCH_SWITCH_ITERATIONS):
        v = lu.solve(v)
        v /= np.linalg.norm(v)
    t_new = _orient(v - (v @ t) * t, direction)
    t_new /= np.linalg.norm(t_new)
    x_start, lam_start = engine.x_lam(z + amplitude * t_new)
    return continuation(problem, x_start, lam_start, options, tangent=t_new * engine.scale,
                        progress=progress)


def unknown_scale(options: ContinuationOptions, n: int) -> np.ndarray:
    """The scales of (x, lam) in which the continuation measures its arclength: x_scale
    (a float or n floats) and lam_scale."""
    x_scale = np.asarray(options.x_scale, dtype=float).ravel()
    if x_scale.size not in (1, n):
        raise ValueError(f"x_scale must be a float or have {n} entries, got {x_scale.size}")
    return np.append(np.broadcast_to(x_scale, (n,)), options.lam_scale)


class _Engine:
    """One continuation run: scaling, corrector, tangents, tests, location, counters."""

    def __init__(self, problem, options: ContinuationOptions, progress):
        self.problem = problem
        self.opt = options
        self.progress = progress
        n = int(problem.n_unknowns)
        self.scale = unknown_scale(options, n)
        self.n = n
        self.branch = Branch(problem.parameter)
        # unknowns the problem's Jacobian holds in a diagonal block (the resultants of the
        # mixed FE form): condensed out of every bordered solve (solvers.linalg)
        self.eliminate = getattr(problem, "eliminable", None)
        # chord updates only pay where a residual costs much less than a Jacobian and its
        # factorisation (harmonic balance; a shooting residual is the whole flow)
        self.max_chord = options.max_chord if getattr(problem, "cheap_residual", False) else 0
        # and accepting a step on a chord update needs the Jacobian's products for its
        # tangent (:meth:`refined_tangent`)
        self.refines_tangents = self.max_chord > 0 and hasattr(problem, "jacobian_operator")
        self._last_factorization = None

    # --- scaled unknowns ------------------------------------------------------------
    def to_z(self, x, lam) -> np.ndarray:
        return np.append(np.asarray(x, dtype=float), float(lam)) / self.scale

    def x_lam(self, z):
        y = z * self.scale
        return y[:-1], float(y[-1])

    def scaled_jacobian(self, z):
        x, lam = self.x_lam(z)
        Jx, Jl = self.problem.jacobian(x, lam)
        self.branch.n_jacobian += 1
        col = self.scale[:-1]
        if np.any(col != 1.0):
            if sp.issparse(Jx):
                Jx = sp.csr_matrix(Jx)
                Jx = sp.csr_matrix((Jx.data * col[Jx.indices], Jx.indices, Jx.indptr),
                                   shape=Jx.shape)
            else:
                Jx = np.asarray(Jx) * col[None, :]
        return Jx, np.asarray(Jl, dtype=float) * self.scale[-1]

    # --- corrector and tangent --------------------------------------------------------
    def correct(self, z_guess, t, max_update: float = math.inf, near_singular: bool = False,
                chord: bool = True, accept_chord: bool = False):
        """Newton on R = 0, t . (z - z_guess) = 0; returns (z, Jx, Jl, updates) with the
        Jacobian at the accepted z (None, None when a chord update accepted it), or
        raises _CorrectorFailure. The last factorisation, of [J; t^T], is kept for
        :meth:`tangent` and :meth:`refined_tangent`.

        For a problem with ``cheap_residual`` True, between Newton updates the last
        factorisation is reused (chord updates, at most ``max_chord`` in all) while each
        update is at most CHORD_RATE of the one before: after a Newton update from the
        predictor the chord contracts by 0.01 to 0.1 per update on the FE branch. A
        Newton update at z is the acceptance test, and the Jacobian is then that at the
        accepted z. With ``accept_chord`` (the steps of a run, for a problem with a
        ``jacobian_operator``) a chord update is the test instead: with its contraction
        rho = |dz_k| / |dz_k-1| <= CHORD_RATE, the distance of z to the root is at most
        |dz_k| / (1 - CHORD_RATE), which must be within newton_tol (1 + |z|), the bound
        the Newton test gives; the tangent is then refined (:meth:`refined_tangent`), so
        that a step takes one Jacobian instead of two.
        ``near_singular`` (used when locating branch points, where the bordered matrix
        is singular and Newton updates along its null vector are round-off amplified)
        relaxes the update test to sqrt(newton_tol); the residual test is unchanged.
        """
        z = z_guess.copy()
        tol = math.sqrt(self.opt.newton_tol) if near_singular else self.opt.newton_tol
        lu, previous, chords, budget = None, math.inf, 0, self.max_chord if chord else 0
        for its in range(self.opt.max_newton + 1):
            while True:
                lam = self.x_lam(z)[1]
                R, dz = self._update(z, z_guess, t, lu)
                r_norm, step = float(np.max(np.abs(R))), float(np.max(np.abs(dz)))
                bound = tol * (1.0 + np.max(np.abs(z)))
                converged = r_norm <= self.opt.residual_tol and step <= bound
                contracting = step <= CHORD_RATE * previous
                if accept_chord and lu is not None and contracting \
                        and r_norm <= self.opt.residual_tol \
                        and step <= (1.0 - CHORD_RATE) * bound:
                    self.branch.n_newton += its
                    return z, None, None, its + chords
                if lu is None or converged or not contracting or chords >= budget:
                    break                          # a Newton update at this z
                z, previous, chords = z + dz, step, chords + 1
                self.branch.n_chord += 1
            try:
                Jx, Jl = self.scaled_jacobian(z)
                lu = factorization(bordered_matrix(Jx, Jl, t), self.eliminate)
                self._last_factorization = (Jx, t, lu)
                dz = -np.asarray(lu.solve(np.append(R, t @ (z - z_guess))))
            except _EVALUATION_ERRORS as err:
                raise _CorrectorFailure(f"evaluation failed at {self.problem.parameter}="
                                        f"{lam:.10g}: {err}") from err
            self._check_finite(R, dz, lam)
            r_norm, step = float(np.max(np.abs(R))), float(np.max(np.abs(dz)))
            if r_norm <= self.opt.residual_tol and step <= tol * (1.0 + np.max(np.abs(z))):
                self.branch.n_newton += its
                return z, Jx, Jl, its + chords
            if step > max_update:
                raise _CorrectorFailure(f"Newton update {step:.3g} exceeds {max_update:.3g} "
                                        f"at {self.problem.parameter}={lam:.10g}")
            z, previous = z + dz, step
        self.branch.n_newton += self.opt.max_newton
        raise _CorrectorFailure(f"no convergence in {self.opt.max_newton} Newton iterations "
                                f"near {self.problem.parameter}={lam:.10g} (|R| = {r_norm:.3g}, "
                                f"last update {step:.3g})")

    def chord_correct(self, z_guess, t, lu):
        """The point of R = 0, t . (z - z_guess) = 0 by chord updates with a given
        factorisation ``lu`` of a bordered matrix [J; t_0^T] at a point near it (any
        nearby Jacobian and border serve: the iteration's fixed point is the root), no
        Jacobian evaluated. With contraction rate rho = |dz_k| / |dz_k-1| <= CHORD_RATE the
        error of z is at most |dz| / (1 - rho). A Newton corrector's last update is
        below newton_tol (1 + |z|) and its point, converged quadratically, is far more
        accurate than that; so the chord updates go on to CHORD_TARGET times it, or to
        where they stop contracting (round-off) when they are within (1 - CHORD_RATE)
        newton_tol (1 + |z|) by then, with |R(z)| <= residual_tol at the accepted z and
        at least one measured contraction. Returns z, or None when the updates do not
        contract before that (the caller then corrects with Newton)."""
        z, previous = z_guess.copy(), math.inf
        for _ in range(CHORD_MAX_UPDATES):
            R, dz = self._update(z, z_guess, t, lu)
            step = float(np.max(np.abs(dz)))
            tol = self.opt.newton_tol * (1.0 + np.max(np.abs(z)))
            small_residual = float(np.max(np.abs(R))) <= self.opt.residual_tol
            if step > CHORD_RATE * previous:
                ok = small_residual and previous <= (1.0 - CHORD_RATE) * tol
                return z if ok else None
            if previous < math.inf and small_residual and step <= CHORD_TARGET * tol:
                return z
            z, previous = z + dz, step
            self.branch.n_chord += 1
        return None

    @property
    def last_factorization(self):
        """The factorisation of the last corrector's bordered matrix at its accepted z."""
        return None if self._last_factorization is None else self._last_factorization[2]

    def _update(self, z, z_guess, t, lu):
        """R(z) and, when a factorisation ``lu`` is given, the chord update
        -lu^-1 (R, t . (z - z_guess)) (else zeros)."""
        x, lam = self.x_lam(z)
        try:
            R = np.asarray(self.problem.residual(x, lam), dtype=float)
            self.branch.n_residual += 1
            dz = np.zeros(z.size) if lu is None else \
                -np.asarray(chord_solver(lu)(np.append(R, t @ (z - z_guess))))
        except _EVALUATION_ERRORS as err:
            raise _CorrectorFailure(f"evaluation failed at {self.problem.parameter}="
                                    f"{lam:.10g}: {err}") from err
        self._check_finite(R, dz, lam)
        return R, dz

    def _check_finite(self, R, dz, lam: float) -> None:
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(dz))):
            raise _CorrectorFailure(f"non-finite residual or update at "
                                    f"{self.problem.parameter}={lam:.10g}")

    def tangent(self, Jx, Jl, t_ref):
        """Unit tangent t (t . t_ref > 0) and the branch-point test (sign, log|det|) of
        [J; t^T], both from one factorisation of B = [J; t_ref^T]
        (the corrector's last one when it was of this B): B y = e_{n+1} gives t = y / |y|,
        and det [J; t^T] = det B / (t_ref . t) = det B |y|."""
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        last = self._last_factorization
        if last is not None and last[0] is Jx and np.array_equal(last[1], t_ref):
            lu = last[2]
        else:
            lu = factorization(bordered_matrix(Jx, Jl, t_ref), self.eliminate)
        y = lu.solve(rhs)
        sign, logdet = lu.slogdet()
        norm = float(np.linalg.norm(y))
        return y / norm, (sign, logdet + math.log(norm))

    def refined_tangent(self, z, t_ref):
        """:meth:`tangent` at a z accepted on a chord update, without its Jacobian: B y =
        e_{n+1} for B = [J(z); t_ref^T] by GMRES on B_0^-1 B y = B_0^-1 e_{n+1} from
        y = B_0^-1 e_{n+1}, with B_0 the corrector's last factorisation (at a point
        ds^2 |kappa| away) and the products B y from the problem's
        ``jacobian_operator``, to TANGENT_TOL (preconditioned, the residual is the
        error of y). On the FE branch (3 elements of order 4, H = 30) that takes 3-9
        products and gives the factorised tangent to 4e-12. Branch-point test: det B
        has the sign of det B_0 when every eigenvalue of I - B_0^-1 B is below 1 in
        modulus (the real eigenvalues of B_0^-1 B are then positive); the chord updates
        that accepted z contracted by CHORD_RATE under that iteration matrix (with B
        between their iterates).
        Its log|det| is taken from B_0 (the magnitude only scales the jump check of a
        location, whose trial points are factorised). When GMRES has not converged in
        TANGENT_PRODUCTS products, the Jacobian at z is assembled instead."""
        lu = self._last_factorization[2]
        x, lam = self.x_lam(z)
        apply = self.problem.jacobian_operator(x, lam)
        scale = self.scale

        def preconditioned(y):
            return lu.solve(np.append(apply(y[:-1] * scale[:-1], y[-1] * scale[-1]),
                                      t_ref @ y))

        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        start = lu.solve(rhs)
        y, info = spla.gmres(spla.LinearOperator((self.n + 1,) * 2, matvec=preconditioned,
                                                 dtype=float),
                             start, x0=start.copy(), rtol=TANGENT_TOL, atol=0.0,
                             restart=TANGENT_PRODUCTS, maxiter=1)
        if info != 0:
            return self.tangent(*self.scaled_jacobian(z), t_ref)
        sign, logdet = lu.slogdet()
        norm = float(np.linalg.norm(y))
        return y / norm, (sign, logdet + math.log(norm))

    def state(self, z, t, bp_test, n_newton, record: bool = True) -> _State:
        """A converged point with tangent, test functions and (``record``, always for
        the PD test, which reads the multipliers) the problem's record."""
        st = _State(z, t, n_newton)
        st.bp_test = bp_test
        if record or {"PD", "NS"} & set(self.opt.detect):
            self.add_record(st)
        st.tests = self.tests(st)
        return st

    def add_record(self, st: _State) -> _State:
        if st.record is None:
            st.record = self.problem.record(*self.x_lam(st.z))
        return st

    def tests(self, st: _State) -> dict:
        out = {}
        if "fold" in self.opt.detect:
            out["fold"] = float(st.t[-1])
        if "BP" in self.opt.detect:
            out["BP"] = st.bp_test
        if "PD" in self.opt.detect and "multipliers" in st.record:
            out["PD"] = period_doubling_test(st.record["multipliers"])
        if "NS" in self.opt.detect and "multipliers" in st.record:
            out["NS"] = neimark_sacker_test(st.record["multipliers"])
        if hasattr(self.problem, "test_functions"):
            out.update(self.problem.test_functions(*self.x_lam(st.z)))
        return out

    # --- the run ----------------------------------------------------------------------
    def run(self, x0, lam0, tangent) -> Branch:
        start = time.perf_counter()
        try:
            a = self.start(x0, lam0, tangent)
        except _CorrectorFailure as fail:
            self.finish(2, f"the initial point did not converge: {fail}", start)
            return self.branch
        self.append(a, 0.0)
        ds = self.opt.ds
        previous = None
        while self.branch.n_steps < self.opt.max_steps:
            try:
                b = self.step(a, ds, previous)
                b, bound = self.clip_to_bounds(a, b)
                stop = self.detect_and_locate(a, b)
            except _CorrectorFailure as fail:
                self.branch.n_rejected += 1
                ds *= self.opt.shrink
                log.debug("step rejected (%s); ds -> %.3g", fail, ds)
                if ds < self.opt.ds_min:
                    _, lam = self.x_lam(a.z)
                    self.finish(1, f"stopped at {self.problem.parameter}={lam:.10g} after "
                                   f"{self.branch.n_steps} steps: the step size fell below "
                                   f"ds_min={self.opt.ds_min:g} ({fail}); the "
                                   f"{len(self.branch.points)} converged points computed so "
                                   f"far are kept", start)
                    return self.branch
                continue
            self.branch.n_steps += 1
            if stop:                       # the points beyond a stop point are dropped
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

    def unit_normal(self, direction) -> np.ndarray:
        """The unit vector in scaled unknowns of an unscaled direction (dx, dlam); None:
        the lam axis (a fixed-lam corrector)."""
        if direction is None:
            normal = np.zeros(self.n + 1)
            normal[-1] = 1.0
            return normal
        normal = np.asarray(direction, dtype=float) / self.scale
        return normal / np.linalg.norm(normal)

    def start(self, x0, lam0, tangent) -> _State:
        z0 = self.to_z(x0, lam0)
        t_ref = self.unit_normal(tangent)
        z, Jx, Jl, its = self.correct(z0, t_ref)
        st = self.state(z, *self.tangent(Jx, Jl, t_ref), its)
        if tangent is None and self.opt.direction < 0:
            st.t = -st.t
            st.bp_test = (-st.bp_test[0], st.bp_test[1])     # det [J; -t^T] = -det [J; t^T]
            st.tests = self.tests(st)
        return st

    def predict(self, a: _State, ds: float, previous: _State | None) -> np.ndarray:
        """The predictor of Eq. (C1); the curvature term only while the turn it predicts,
        ds |kappa|, stays below QUADRATIC_TURN (at a sharp turn such as the pitchfork
        vertex where a branch rejoins the trivial solution, extrapolating the curvature
        overshoots onto another branch)."""
        z = a.z + ds * a.t
        if previous is not None and self.opt.predictor == "quadratic":
            kappa = (a.t - previous.t) / np.linalg.norm(a.z - previous.z)
            if ds * np.linalg.norm(kappa) <= QUADRATIC_TURN:
                z = z + 0.5 * ds**2 * kappa
        return z

    def step(self, a: _State, ds: float, previous: _State | None = None) -> _State:
        z, Jx, Jl, its = self.correct(self.predict(a, ds, previous), a.t,
                                      max_update=10.0 * self.opt.ds_max,
                                      accept_chord=self.refines_tangents)
        t, bp_test = self.tangent(Jx, Jl, a.t) if Jx is not None \
            else self.refined_tangent(z, a.t)
        if t @ a.t < math.cos(self.opt.max_angle):
            raise _CorrectorFailure(f"the tangent turned by {math.acos(min(1, t @ a.t)):.3g} "
                                    f"rad > max_angle={self.opt.max_angle:g}")
        return self.state(z, t, bp_test, its)

    def clip_to_bounds(self, a: _State, b: _State):
        """Replace b by the point on lam_min / lam_max when b lies beyond it."""
        lam_a, lam_b = self.x_lam(a.z)[1], self.x_lam(b.z)[1]
        for bound, name in ((self.opt.lam_max, "lam_max"), (self.opt.lam_min, "lam_min")):
            if (lam_b - bound) * (lam_a - bound) < 0 or lam_b == bound:
                frac = (bound - lam_a) / (lam_b - lam_a)
                e_lam = np.zeros(self.n + 1)
                e_lam[-1] = 1.0
                z_guess = a.z + frac * (b.z - a.z)
                z_guess[-1] = bound / self.scale[-1]
                try:
                    z, Jx, Jl, its = self.correct(z_guess, e_lam)
                except _CorrectorFailure:
                    return b, f"{name}={bound:g} passed (the bound itself did not converge)"
                return self.state(z, *self.tangent(Jx, Jl, a.t), its), f"reached {name}={bound:g}"
        return b, ""

    def append(self, st: _State, ds: float, special: str = "") -> None:
        x, lam = self.x_lam(st.z)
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

    # --- special points ---------------------------------------------------------------
    def detect_and_locate(self, a: _State, b: _State) -> str:
        """Locate every test function that changed sign between a and b, in order of
        arclength; located points are appended to the branch (before b). Returns a stop
        message, after which nothing more is appended, when a kind in ``stop_on`` was
        located, else ""."""
        changed = [kind for kind, value_a in a.tests.items()
                   if kind in b.tests and _sign(value_a) * _sign(b.tests[kind]) < 0]
        stops = [kind for kind in changed if kind in self.opt.stop_on]
        if stops and self.opt.bracket_stops:
            found = {stops[0]: self.bracketed(stops[0], a, b)}
        else:
            found = {kind: self.locate(kind, a, b, chord="BP" not in changed)
                     for kind in changed}
        found = _merge_pitchfork_vertex(found, math.sqrt(self.opt.newton_tol))
        for sigma, special, st in sorted(found.values(), key=lambda item: item[0]):
            if special.kind == "NS" and torus_pair(special.record["multipliers"]) is None:
                log.info("NS test zero at %s=%.10g is a neutral saddle (no complex pair on "
                         "the unit circle): not a special point", self.problem.parameter,
                         special.lam)
                continue
            special.index = len(self.branch.points)
            self.branch.special_points.append(special)
            if st is not None:
                self.append(st, sigma, special.kind)
            log.info("%s located at %s=%.12g", special.kind, self.problem.parameter,
                     special.lam)
            if special.kind in self.opt.stop_on:
                return f"stopped at the {special.kind} point {self.problem.parameter}=" \
                       f"{special.lam:.10g}"
        return ""

    def locate(self, kind: str, a: _State, b: _State, chord: bool = True):
        """Brent's method on the test function over the arclength sigma in (0, ds).

        Every trial point is corrected on the hyperplane t_a . (z - z_a) = sigma from a
        tangent predictor at the nearest point already corrected. Branch points are
        located to max(locate_tol, sqrt(newton_tol) ds): there the corrector is
        ill-conditioned, and at a pitchfork vertex the error in lam is quadratic in the
        error in sigma. ``chord``: the trial correctors may use chord updates (not in a
        step where a branch point is located, :meth:`correct`).
        """
        sigma_b = float(a.t @ (b.z - a.z))
        states = {0.0: a, sigma_b: b}
        ref_bp = a.tests["BP"][1] if kind == "BP" else 0.0
        near_singular = kind == "BP"
        xtol = self.opt.locate_tol
        if near_singular:
            xtol = max(xtol, math.sqrt(self.opt.newton_tol) * sigma_b)

        def value(st: _State) -> float:
            return _test_value(kind, st, ref_bp)

        def corrected(sigma: float) -> _State:
            near = min(states, key=lambda known: abs(known - sigma))
            st = states[near]
            guess = st.z + (sigma - near) / float(a.t @ st.t) * st.t
            z, Jx, Jl, its = self.correct(guess, a.t, max_update=10.0 * self.opt.ds_max,
                                          near_singular=near_singular, chord=chord)
            return self.state(z, *self.tangent(Jx, Jl, a.t), its, record=False)

        def f(sigma: float) -> float:
            if sigma not in states:
                try:
                    states[sigma] = corrected(sigma)
                except _CorrectorFailure:      # exactly singular at sigma: step aside
                    states[sigma] = corrected(sigma + 0.5 * xtol)
            return value(states[sigma])

        values = {"a": value(a), "b": value(b)}
        try:
            sigma = scipy.optimize.brentq(f, 0.0, sigma_b, xtol=xtol,
                                          maxiter=self.opt.max_locate)
            values["located"] = f(sigma)
            st = states[sigma]
            message = ""
        except (_CorrectorFailure, RuntimeError) as fail:
            sigma, st = (0.0, a) if abs(values["a"]) < abs(values["b"]) else (sigma_b, b)
            values["located"] = value(st)
            message = f"not located ({fail}); the bracket end nearer the zero is kept"
            log.warning("%s %s", kind, message)
        if not message and abs(values["located"]) > LOCATE_JUMP * max(abs(values["a"]),
                                                                       abs(values["b"])):
            lam_a, lam_b = self.x_lam(a.z)[1], self.x_lam(b.z)[1]
            raise _CorrectorFailure(
                f"the {kind} test function jumps instead of crossing zero between "
                f"{self.problem.parameter}={lam_a:.10g} and {lam_b:.10g} (value "
                f"{values['located']:.3g} at the sign change, {values['a']:.3g} and "
                f"{values['b']:.3g} at the ends): the step crossed onto another branch")
        special = self.special_point(kind, st, a, b, values, message)
        inner = st if 0.0 < sigma < sigma_b and not message else None
        return sigma, special, inner

    def bracketed(self, kind: str, a: _State, b: _State):
        """A stop of ``bracket_stops``: the special point is the bracket end nearer the
        zero of the test function (``located`` False), no trial point is corrected."""
        ref_bp = a.tests["BP"][1] if kind == "BP" else 0.0
        values = {"a": _test_value(kind, a, ref_bp), "b": _test_value(kind, b, ref_bp)}
        sigma_b = float(a.t @ (b.z - a.z))
        sigma, st = (0.0, a) if abs(values["a"]) < abs(values["b"]) else (sigma_b, b)
        values["located"] = values["a" if st is a else "b"]
        return sigma, self.special_point(kind, st, a, b, values,
                                         "bracketed, not located (bracket_stops)"), None

    def special_point(self, kind: str, st: _State, a: _State, b: _State, values: dict,
                      message: str) -> SpecialPoint:
        """The SpecialPoint of ``kind`` at ``st`` (located unless there is a ``message``),
        bracketed by the consecutive points a and b."""
        st = self.add_record(st)
        x, lam = self.x_lam(st.z)
        return SpecialPoint(kind, lam, x, values, (self.x_lam(a.z)[1], self.x_lam(b.z)[1]),
                            (0.0, float(a.t @ (b.z - a.z))), -1, st.t.copy(), st.record,
                            located=not message, message=message)


def _test_value(kind: str, st: _State, ref_bp: float) -> float:
    """The test function ``kind`` at st; the branch-point determinant relative to
    exp(ref_bp) (its log|det| at the bracket's start)."""
    if kind == "BP":
        sign, logdet = st.tests["BP"]
        return sign * math.exp(logdet - ref_bp)
    return st.tests[kind]


def _merge_pitchfork_vertex(found: dict, tol: float) -> dict:
    """A path through a symmetric pitchfork turns at the branch point: lam(s) has a fold
    exactly there. When a fold and a BP are located within tol * ds of each other in one
    step, keep one BP at the fold's location (Brent on dlam/ds is well conditioned there,
    the corrector near the BP is not)."""
    if "fold" not in found or "BP" not in found:
        return found
    (s_fold, fold, st_fold), (s_bp, bp, _) = found["fold"], found["BP"]
    if not (fold.located and bp.located and abs(s_fold - s_bp) <= tol * bp.interval[1]):
        return found
    bp.lam, bp.x, bp.tangent, bp.record = fold.lam, fold.x, fold.tangent, fold.record
    bp.test_values["fold_located"] = fold.test_values["located"]
    bp.message = (f"coincides with a fold of the path (symmetric pitchfork); placed at the "
                  f"fold, {abs(s_fold - s_bp):.2g} in arclength from the zero of the BP test")
    return {"BP": (s_fold, bp, st_fold)}


def _orient(t: np.ndarray, direction: int) -> np.ndarray:
    """Unit vector along t whose largest x-component has the sign of ``direction``."""
    t = t / np.linalg.norm(t)
    return t * direction * np.sign(t[np.argmax(np.abs(t[:-1]))])


def _sign(value) -> float:
    """Sign of a test value (the BP test is a (sign, log|det|) pair)."""
    return float(value[0]) if isinstance(value, tuple) else float(np.sign(value))


