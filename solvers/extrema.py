"""Extrema of the observables along a continued branch, located as special points.

Along a branch (x(s), lam(s)) of R(x, lam) = 0 the maximum over the orbit of an
observable m of the system (solvers.observables; of its magnitude where it says so),

    A(s) = max over tau of m(q(tau; x(s), lam(s))),

is a smooth function of the arclength s, and its peak is the point where dA/ds = 0.
The maximum over the *stored* points misses it by O(ds^2) (by 1.5e-3 in one of the beam
models' amplitudes at 0.15 g); here it is bracketed between stored points and located on
the continuous branch, like a fold, with the problem's own pseudo-arclength corrector
(solvers.continuation):

1. the bracket is the stored point of the largest recorded amplitude and its two
   neighbours; it is parametrised by the arclength sigma along the chords of its two
   steps (continuous at the middle point);
2. every trial point at sigma is corrected on the hyperplane normal to its chord
   (c . (z - z_j) = sigma - sigma_j in scaled unknowns z), from the cubic Hermite
   interpolant of the two stored points and their tangents, by chord updates with the
   factorisation of the last trial point's Newton corrector
   (solvers.continuation.Corrector.chord_correct: a residual and a back substitution
   per update, where a Newton
   corrector costs two Jacobians and their factorisations), Newton when they do not
   contract (the first trial points; Brent's later ones are close to each other);
3. Brent's method (parabolic interpolation with golden-section safeguard, scipy's
   ``minimize_scalar(method="bounded")``) maximises A(sigma) over the bracket; when the
   maximum lands on a bracket end the bracket moves one step that way and the search is
   repeated (so an inaccurate recorded amplitude cannot pick the wrong bracket).

Why the value and not the zero of dA/ds: near the peak A = A* - c (sigma - sigma*)^2 / 2,
so an error e in the located arclength costs only c e^2 / 2 in the value: with e below
1e-6 of the bracket (the Brent tolerance) the value is exact to round-off (on the modal
N = 8, H = 20 branch at 0.20 g the peaks with 1e-5 and 1e-6 differ by 1e-14), which is
all the reported quantity needs; a tighter tolerance only spends trial points on the
corrector's noise. The derivative dA/ds = grad A . t (envelope theorem: the gradient of
the observable at the maximising phase) would need gradients of the observables that
the MechanicalSystem protocol does not provide (a nonlinear function of the unknowns for
the finite-element model) and, for shooting, the flow sensitivities at the interior peak
time; Brent on A needs neither and converges superlinearly to the same point.

The amplitudes of a point are ``problem.observable_maxima(x, lam)`` (a dict keyed
``Observable.key``), the exact maxima over the problem's own orbit:
solvers.hb.HarmonicBalanceProblem (the Fourier series, parabolic interpolation on the
phase) and solvers.shooting.ShootingProblem (the discrete flow, Brent on the time with
fractional Gauss-Legendre steps); the names to locate are keys of it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from physics.errors import BadInput
from solvers.continuation import Corrector, CorrectorFailure
from solvers.options import ContinuationOptions
from solvers.results import Branch, BranchPoint, to_jsonable

log = logging.getLogger(__name__)

#: Brent tolerance on the bracket arclength, relative to the bracket length (module
#: docstring: the value's error is quadratic in it).
SIGMA_TOL = 1e-6
#: Bracket moves before the search gives up (the recorded maximum is that far off).
MAX_MOVES = 8


@dataclass
class Extremum:
    """The located maximum of one amplitude along a branch.

    Attributes
    ----------
    name : the amplitude, a key of ``problem.observable_maxima``.
    value : its maximum over the continuous branch; lam, x : the point where it is
        reached (converged).
    stored_max : the largest value over the stored points (for comparison).
    bracket : (lam_a, lam_b) of the stored points bracketing it; index : the stored
        point of the largest recorded amplitude at the end of the search (an index of
        ``BranchPath.points``, the branch's distinct points).
    located : True for an interior maximum; False when it lies at an end of the branch
        (``value`` is then that end point's) or the search failed (``message``).
    n_corrections : corrector solves spent.
    """

    name: str
    value: float
    lam: float
    x: np.ndarray
    stored_max: float
    bracket: tuple
    index: int
    located: bool = True
    message: str = ""
    n_corrections: int = 0
    meta: dict = field(default_factory=dict)

    def to_json(self, parameter: str = "lam") -> dict:
        return to_jsonable(
            {
                "name": self.name,
                "value": self.value,
                parameter: self.lam,
                "stored_max": self.stored_max,
                "bracket": list(self.bracket),
                "index": self.index,
                "located": self.located,
                "message": self.message,
                "n_corrections": self.n_corrections,
            }
        )


class BranchPath:
    """The continuous branch between stored points: corrected points at arclength sigma
    along the chords of consecutive stored points (steps 1-2 of the module docstring)."""

    def __init__(self, problem, branch: Branch, options: ContinuationOptions | None = None):
        self.problem = problem
        self.corrector = Corrector(problem, options or ContinuationOptions())
        self.points: list[BranchPoint] = []
        z: list[np.ndarray] = []
        for pt in branch.points:  # a located point may repeat a stored one
            zi = self.corrector.to_z(pt.x, pt.lam)
            if not z or np.any(zi != z[-1]):
                self.points.append(pt)
                z.append(zi)
        if len(self.points) < 2:
            raise BadInput(f"branch must have at least 2 distinct points, got {len(self.points)}")
        self.z = np.array(z)
        chords = np.diff(self.z, axis=0)
        self.length = np.linalg.norm(chords, axis=1)
        self.normal = chords / self.length[:, None]
        self.t = np.array(
            [
                _unit(pt.tangent)
                if np.size(pt.tangent) == self.z.shape[1]
                else self.normal[min(i, len(self.normal) - 1)]
                for i, pt in enumerate(self.points)
            ]
        )
        self.n_corrections = 0
        self._lu = None  # the last Newton corrector's factorisation

    def point(self, step: int, sigma: float):
        """(x, lam) at arclength sigma in [0, length[step]] along chord ``step``."""
        if sigma <= 0.0:
            return self.corrector.x_lam(self.z[step])
        if sigma >= self.length[step]:
            return self.corrector.x_lam(self.z[step + 1])
        L, u = self.length[step], sigma / self.length[step]
        t0, t1 = self.t[step], self.t[step + 1]
        if t0 @ self.normal[step] <= 0.0 or t1 @ self.normal[step] <= 0.0:
            t0 = t1 = self.normal[step]  # tangents not along the chord
        guess = (
            (2 * u**3 - 3 * u**2 + 1) * self.z[step]
            + (u**3 - 2 * u**2 + u) * L * t0
            + (-2 * u**3 + 3 * u**2) * self.z[step + 1]
            + (u**3 - u**2) * L * t1
        )
        normal = self.normal[step]
        guess += (self.z[step] + sigma * normal - guess) @ normal * normal  # on the plane
        self.n_corrections += 1
        z = None if self._lu is None else self.corrector.chord_correct(guess, normal, self._lu)
        if z is None:
            z = self.corrector.correct(guess, normal, max_update=10.0 * L)[0]
            self._lu = self.corrector.last_factorization
        return self.corrector.x_lam(z)


def locate_extrema(
    problem,
    branch: Branch,
    options: ContinuationOptions | None = None,
    names=None,
    sigma_tol: float = SIGMA_TOL,
) -> dict:
    """The maximum of each amplitude in ``names`` along ``branch``.

    Parameters
    ----------
    problem : the AlgebraicProblem the branch was continued with; it must provide
        ``observable_maxima(x, lam) -> dict`` (HarmonicBalanceProblem, ShootingProblem)
        and ``observable_keys``, the keys of that dict.
    branch : a finished Branch (its points and their unit tangents in scaled unknowns).
    options : the ContinuationOptions of the branch (its scaling and corrector
        tolerances); default ContinuationOptions().
    names : amplitudes to locate, keys of ``observable_maxima`` recorded at every point
        (default all of ``problem.observable_keys``).
    sigma_tol : Brent tolerance on the arclength, relative to the bracket length.

    Returns
    -------
    {name: Extremum}.
    """
    if not hasattr(problem, "observable_maxima"):
        raise BadInput(
            f"problem {type(problem).__name__} has no observable_maxima(x, lam): "
            "the amplitude functional of the extrema"
        )
    names = problem.observable_keys if names is None else tuple(names)
    unknown = set(names) - set(problem.observable_keys)
    if unknown:
        raise BadInput(
            f"names must be among the problem's observable_keys "
            f"{problem.observable_keys}, got {sorted(unknown)}"
        )
    path = BranchPath(problem, branch, options)
    amplitudes = _Amplitudes(path)
    return {name: _locate_one(path, amplitudes, name, sigma_tol) for name in names}


class _Amplitudes:
    """problem.observable_maxima at (step, sigma) of the path, stored points read once."""

    def __init__(self, path: BranchPath):
        self.path = path
        # the maxima at the stored points ("point", index) and at (step, sigma)
        self.cache: dict[tuple[str | int, int | float], dict] = {}

    def __call__(self, step: int, sigma: float) -> dict:
        path = self.path
        if sigma <= 0.0 or sigma >= path.length[step]:
            index = step + (sigma > 0.0)
            key = ("point", index)
            if key not in self.cache:
                pt = path.points[index]
                self.cache[key] = path.problem.observable_maxima(pt.x, pt.lam)
            return self.cache[key]
        at = (step, sigma)
        if at not in self.cache:
            self.cache[at] = path.problem.observable_maxima(*path.point(step, sigma))
        return self.cache[at]


def _locate_one(path: BranchPath, amplitudes, name: str, sigma_tol: float) -> Extremum:
    """Steps 1-3 of the module docstring for one amplitude."""
    points = path.points
    stored = np.array([pt.record[name] for pt in points], dtype=float)
    n_steps = stored.size - 1
    i = int(np.argmax(stored))
    start = path.n_corrections
    seen: set[int] = set()
    while i not in seen and len(seen) < MAX_MOVES:
        seen.add(i)
        steps = [s for s in (i - 1, i) if 0 <= s < n_steps]
        try:
            step, sigma, value = _search(path, amplitudes, name, steps, sigma_tol)
        except CorrectorFailure as fail:
            return _stored(
                points,
                stored,
                name,
                i,
                f"not located ({fail}); the stored point is kept",
                path,
                start,
            )
        at_start = step == steps[0] and sigma <= 0.0
        at_end = step == steps[-1] and sigma >= path.length[step]
        if not (at_start or at_end):
            x, lam = path.point(step, sigma)
            return Extremum(
                name,
                value,
                lam,
                x,
                float(stored.max()),
                (points[steps[0]].lam, points[steps[-1] + 1].lam),
                i,
                True,
                "",
                path.n_corrections - start,
            )
        j = steps[0] if at_start else steps[-1] + 1
        if j in (0, n_steps):
            return _stored(
                points,
                stored,
                name,
                j,
                "the maximum lies at an end of the branch",
                path,
                start,
                value,
            )
        i = j
    return _stored(
        points,
        stored,
        name,
        i,
        f"no maximum inside the bracket after {len(seen)} moves",
        path,
        start,
    )


def _stored(points, stored, name, i, message, path, start, value=None) -> Extremum:
    pt = points[i]
    log.info("%s maximum: %s", name, message)
    return Extremum(
        name,
        float(stored[i] if value is None else value),
        pt.lam,
        pt.x,
        float(stored.max()),
        (pt.lam, pt.lam),
        i,
        False,
        message,
        path.n_corrections - start,
    )


def _search(path: BranchPath, amplitudes, name: str, steps: list, sigma_tol: float):
    """Brent's maximisation of the amplitude over the consecutive ``steps`` (arclength
    along their chords, continuous at the shared point). Returns (step, sigma, value) of
    the best point found, the bracket ends included."""
    offsets = np.concatenate([[0.0], np.cumsum(path.length[steps])])

    def where(sigma: float):
        k = min(int(np.searchsorted(offsets, sigma, side="right")) - 1, len(steps) - 1)
        return steps[max(k, 0)], sigma - offsets[max(k, 0)]

    def value(sigma: float) -> float:
        return amplitudes(*where(sigma))[name]

    total = float(offsets[-1])
    res = scipy.optimize.minimize_scalar(
        lambda s: -value(s),
        bounds=(0.0, total),
        method="bounded",
        options={"xatol": sigma_tol * total},
    )
    candidates = [(value(0.0), 0.0), (value(total), total), (-float(res.fun), float(res.x))]
    best, sigma = max(candidates, key=lambda c: c[0])
    step, s = where(sigma)
    return step, s, best


def _unit(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    return t / np.linalg.norm(t)


__all__ = ["BranchPath", "Extremum", "locate_extrema"]
