"""Special points of a branch: test functions at every converged point, the detection of
their sign changes and their location by Brent's method.

Test functions, evaluated at every converged point (Govaerts, Numerical Methods for
Bifurcations of Dynamical Equilibria, SIAM 2000, Sect. 3-4; Kuznetsov, Elements of
Applied Bifurcation Theory, Sect. 10.2):

- fold: dlam/ds, the last component of t;
- branch point (BP): det [[R_x, R_lam], [t^T]], which changes sign at a simple BP
  (solvers.continuation.tangent);
- period doubling (PD): det(I + Phi) = prod (1 + mu_i) from the Floquet multipliers that
  ``record`` returns under ``multipliers`` (solvers.floquet.period_doubling_test);
- Neimark-Sacker (NS, only when asked for in ``detect``): prod_{i<j} (mu_i mu_j - 1)
  from the same multipliers (solvers.floquet.neimark_sacker_test); a located zero whose
  multipliers have no complex pair on the unit circle is a neutral saddle and is dropped;
- the problem's own test functions, when it has ``test_functions(x, lam) -> dict``
  (solvers.bifurcation_curves: the cusp coefficient of a fold curve).

A sign change between two consecutive points is located by Brent's method on the
arclength sigma in (0, ds) along the chord, every trial point corrected with the
constraint t_k . (z - z_k) = sigma.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize

from solvers.continuation.corrector import Corrector, CorrectorFailure
from solvers.continuation.tangent import accepted_tangent
from solvers.floquet import neimark_sacker_test, period_doubling_test, torus_pair
from solvers.results import SpecialPoint

log = logging.getLogger(__name__)


@dataclass
class State:
    """A converged point in scaled unknowns with everything the tests need: the unit
    tangent t, the corrector iterations, the problem's record, the test values and the
    branch-point test (sign, log|det|)."""

    z: np.ndarray
    t: np.ndarray
    n_newton: int
    record: dict | None = None  # evaluated on demand (Events.add_record)
    tests: dict[str, Any] = field(default_factory=dict)
    bp_test: tuple[float, float] | None = None


class Events:
    """The test functions of a run and the location of their zeros.

    Parameters
    ----------
    corrector : the run's Corrector (its problem, options and branch).
    append : callable ``append(state, ds, special)`` that stores a located point on the
        branch (the run's, which also reports progress).
    """

    def __init__(self, corrector: Corrector, append):
        self.corrector = corrector
        self.problem = corrector.problem
        self.opt = corrector.opt
        self.append = append

    def state(
        self,
        z: np.ndarray,
        t: np.ndarray,
        bp_test: tuple[float, float],
        n_newton: int,
        record: bool = True,
    ) -> State:
        """A converged point with tangent, test functions and (``record``, always for
        the PD test, which reads the multipliers) the problem's record."""
        st = State(z, t, n_newton, bp_test=bp_test)
        if record or {"PD", "NS"} & set(self.opt.detect):
            self.add_record(st)
        st.tests = self.test_values(st)
        return st

    def add_record(self, st: State) -> dict:
        """The problem's record at st's point, evaluated once and kept on st."""
        if st.record is None:
            st.record = self.problem.record(*self.corrector.x_lam(st.z))
        return st.record

    def test_values(self, st: State) -> dict:
        """The test functions of ``detect`` (and the problem's own) at st."""
        out: dict[str, Any] = {}  # floats, and the BP test's (sign, log|det|)
        if "fold" in self.opt.detect:
            out["fold"] = float(st.t[-1])
        if "BP" in self.opt.detect:
            out["BP"] = st.bp_test
        if {"PD", "NS"} & set(self.opt.detect):  # Events.state has added the record
            record = self.add_record(st)
            if "PD" in self.opt.detect and "multipliers" in record:
                out["PD"] = period_doubling_test(record["multipliers"])
            if "NS" in self.opt.detect and "multipliers" in record:
                out["NS"] = neimark_sacker_test(record["multipliers"])
        if hasattr(self.problem, "test_functions"):
            out.update(self.problem.test_functions(*self.corrector.x_lam(st.z)))
        return out

    def detect_and_locate(self, a: State, b: State) -> str:
        """Locate every test function that changed sign between a and b, in order of
        arclength; located points are appended to the branch (before b). Returns a stop
        message, after which nothing more is appended, when a kind in ``stop_on`` was
        located, else ""."""
        changed = [
            kind
            for kind, value_a in a.tests.items()
            if kind in b.tests and _sign(value_a) * _sign(b.tests[kind]) < 0
        ]
        stops = [kind for kind in changed if kind in self.opt.stop_on]
        if stops and self.opt.bracket_stops:
            found = {stops[0]: self.bracketed(stops[0], a, b)}
        else:
            found = {kind: self.locate(kind, a, b, chord="BP" not in changed) for kind in changed}
        found = _merge_pitchfork_vertex(found, math.sqrt(self.opt.newton_tol))
        for sigma, special, st in sorted(found.values(), key=lambda item: item[0]):
            if special.kind == "NS" and torus_pair(special.record["multipliers"]) is None:
                log.info(
                    "NS test zero at %s=%.10g is a neutral saddle (no complex pair on "
                    "the unit circle): not a special point",
                    self.problem.parameter,
                    special.lam,
                )
                continue
            special.index = len(self.corrector.branch.points)
            self.corrector.branch.special_points.append(special)
            if st is not None:
                self.append(st, sigma, special.kind)
            log.info("%s located at %s=%.12g", special.kind, self.problem.parameter, special.lam)
            if special.kind in self.opt.stop_on:
                return (
                    f"stopped at the {special.kind} point {self.problem.parameter}="
                    f"{special.lam:.10g}"
                )
        return ""

    def locate(self, kind: str, a: State, b: State, chord: bool = True):
        """Brent's method on the test function over the arclength sigma in (0, ds).

        Every trial point is corrected on the hyperplane t_a . (z - z_a) = sigma from a
        tangent predictor at the nearest point already corrected. Branch points are
        located to max(locate_tol, sqrt(newton_tol) ds): there the corrector is
        ill-conditioned, and at a pitchfork vertex the error in lam is quadratic in the
        error in sigma. ``chord``: the trial correctors may use chord updates and accept
        a point on one, with a refined tangent, as the steps of a run do (not in a step
        where a branch point is located: its test reads the determinant of a
        factorisation at the trial point; Corrector.correct). A located zero whose
        value exceeds ``locate_jump`` of the larger end value is a jump: the step is
        rejected (CorrectorFailure).
        """
        sigma_b = float(a.t @ (b.z - a.z))
        states = {0.0: a, sigma_b: b}
        ref_bp = a.tests["BP"][1] if kind == "BP" else 0.0
        near_singular = kind == "BP"
        xtol = self.opt.locate_tol
        if near_singular:
            xtol = max(xtol, math.sqrt(self.opt.newton_tol) * sigma_b)

        def value(st: State) -> float:
            return _test_value(kind, st, ref_bp)

        def corrected(sigma: float) -> State:
            near = min(states, key=lambda known: abs(known - sigma))
            st = states[near]
            guess = st.z + (sigma - near) / float(a.t @ st.t) * st.t
            z, Jx, Jl, its = self.corrector.correct(
                guess,
                a.t,
                max_update=self.opt.update_limit * self.opt.ds_max,
                near_singular=near_singular,
                chord=chord,
                accept_chord=chord and self.corrector.refines_tangents,
            )
            t = accepted_tangent(self.corrector, z, Jx, Jl, a.t)
            return self.state(z, *t, its, record=False)

        def f(sigma: float) -> float:
            if sigma not in states:
                try:
                    states[sigma] = corrected(sigma)
                except CorrectorFailure:  # exactly singular at sigma: step aside
                    states[sigma] = corrected(sigma + 0.5 * xtol)
            return value(states[sigma])

        values = {"a": value(a), "b": value(b)}
        try:
            sigma, result = scipy.optimize.brentq(
                f,
                0.0,
                sigma_b,
                xtol=xtol,
                maxiter=self.opt.max_locate,
                full_output=True,
                disp=False,
            )
            if not result.converged:
                raise CorrectorFailure(
                    f"Brent's method did not converge in {result.iterations} iterations"
                )
            values["located"] = f(sigma)
            st = states[sigma]
            message = ""
        except CorrectorFailure as fail:
            sigma, st = (0.0, a) if abs(values["a"]) < abs(values["b"]) else (sigma_b, b)
            values["located"] = value(st)
            message = f"not located ({fail}); the bracket end nearer the zero is kept"
            log.warning("%s %s", kind, message)
        jump = self.opt.locate_jump * max(abs(values["a"]), abs(values["b"]))
        if not message and abs(values["located"]) > jump:
            lam_a, lam_b = self.corrector.x_lam(a.z)[1], self.corrector.x_lam(b.z)[1]
            raise CorrectorFailure(
                f"the {kind} test function jumps instead of crossing zero between "
                f"{self.problem.parameter}={lam_a:.10g} and {lam_b:.10g} (value "
                f"{values['located']:.3g} at the sign change, {values['a']:.3g} and "
                f"{values['b']:.3g} at the ends): the step crossed onto another branch"
            )
        special = self.special_point(kind, st, a, b, values, message)
        inner = st if 0.0 < sigma < sigma_b and not message else None
        return sigma, special, inner

    def bracketed(self, kind: str, a: State, b: State):
        """A stop of ``bracket_stops``: the special point is the bracket end nearer the
        zero of the test function (``located`` False), no trial point is corrected."""
        ref_bp = a.tests["BP"][1] if kind == "BP" else 0.0
        values = {"a": _test_value(kind, a, ref_bp), "b": _test_value(kind, b, ref_bp)}
        sigma_b = float(a.t @ (b.z - a.z))
        sigma, st = (0.0, a) if abs(values["a"]) < abs(values["b"]) else (sigma_b, b)
        values["located"] = values["a" if st is a else "b"]
        return (
            sigma,
            self.special_point(kind, st, a, b, values, "bracketed, not located (bracket_stops)"),
            None,
        )

    def special_point(
        self, kind: str, st: State, a: State, b: State, values: dict, message: str
    ) -> SpecialPoint:
        """The SpecialPoint of ``kind`` at ``st`` (located unless there is a ``message``),
        bracketed by the consecutive points a and b."""
        record = self.add_record(st)
        x, lam = self.corrector.x_lam(st.z)
        bracket = (self.corrector.x_lam(a.z)[1], self.corrector.x_lam(b.z)[1])
        return SpecialPoint(
            kind,
            lam,
            x,
            values,
            bracket,
            (0.0, float(a.t @ (b.z - a.z))),
            -1,
            st.t.copy(),
            record,
            located=not message,
            message=message,
        )


def _test_value(kind: str, st: State, ref_bp: float) -> float:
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
    bp.message = (
        f"coincides with a fold of the path (symmetric pitchfork); placed at the "
        f"fold, {abs(s_fold - s_bp):.2g} in arclength from the zero of the BP test"
    )
    return {"BP": (s_fold, bp, st_fold)}


def _sign(value) -> float:
    """Sign of a test value (the BP test is a (sign, log|det|) pair)."""
    return float(value[0]) if isinstance(value, tuple) else float(np.sign(value))


__all__ = ["Events", "State"]
