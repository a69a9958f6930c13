"""Frozen, validated option records of the periodic-orbit and continuation solvers.

Problem, algorithm and options are separate (DESIGN.md, convention 4): a
:class:`~solvers.shooting.ShootingProblem` takes a :class:`ShootingOptions`,
:func:`~solvers.continuation.continuation` takes a :class:`ContinuationOptions`. Every
field is checked on construction; a bad value raises ``physics.errors.BadInput`` (a
``ValueError``) naming the field, the allowed range and the value received.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from physics.errors import BadInput

#: Kinds of special points the continuation engine knows (fold, branch point,
#: period doubling, Neimark-Sacker).
SPECIAL_KINDS = ("fold", "BP", "PD", "NS")
#: Predictors of the continuation step (solvers.continuation).
PREDICTORS = ("quadratic", "tangent")


def check_number(
    name: str,
    value,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    allow_inf: bool = False,
    high_open: bool = False,
) -> None:
    """BadInput naming ``name``, the range [low, high] (open at an end with ``low_open``,
    ``high_open``) and the value unless ``value`` is a real number in it (finite unless
    ``allow_inf``)."""
    lo, hi = "(" if low_open else "[", ")" if high_open else "]"
    allowed = f"{lo}{low}, {high}{hi}"
    ok_type = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok_type or math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise BadInput(
            f"{name} must be a {'' if allow_inf else 'finite '}number in {allowed}, got {value!r}"
        )
    if value < low or value > high or (low_open and value == low) or (high_open and value == high):
        raise BadInput(f"{name} must lie in {allowed}, got {value!r}")


def check_integer(name: str, value, low: int, high: int | None = None) -> None:
    """BadInput naming ``name``, the range [low, high] (no upper bound for None) and the
    value unless ``value`` is an integer (Python or numpy) in it."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < low
        or (high is not None and value > high)
    ):
        allowed = f"[{low}, {'inf' if high is None else high}]"
        raise BadInput(f"{name} must be an integer in {allowed}, got {value!r}")


@dataclass(frozen=True)
class ShootingOptions:
    """Discretisation of the periodic-orbit (shooting) problem.

    Parameters
    ----------
    steps_per_period : fixed Gauss-Legendre steps per forcing period 2 pi / Omega; an
        orbit of period p 2 pi / Omega uses p * steps_per_period steps. Integer >= 4.
    stages : Gauss-Legendre stages s in {1, 2, 3} (order 2 s, A-stable, symplectic).
    newton_tol : the stage Newton iteration of every step stops when the update of the
        stage displacements h^2 dA is below newton_tol * max(1, |q|) and that of the
        stage velocities h dA below newton_tol * max(1, |v|). In (0, 1e-4].
    max_newton : stage Newton iterations per step, integer >= 1.
    n_sub : samples per step of the cubic-Hermite dense output used for the maxima of
        the observables in :meth:`~solvers.shooting.ShootingProblem.record`, integer >= 1.
    stability_tol : multipliers within this distance of the unit circle are reported as
        ``marginal`` (see :func:`solvers.floquet.classify`). In [0, 0.1].
    check_multipliers : when True, ``record`` also integrates with the step halved and
        reports the change of the multipliers as ``multiplier_error``.
    fd_step : relative step of the central difference dr/dlam for parameters other
        than Omega (exact up to round-off when r is affine in the parameter, as it is
        in a_x, Gamma, c_d and eta_d). In (0, 1e-2].
    """

    steps_per_period: int = 64
    stages: int = 2
    newton_tol: float = 1e-12
    max_newton: int = 12
    n_sub: int = 8
    stability_tol: float = 1e-6
    check_multipliers: bool = False
    fd_step: float = 1e-6

    def __post_init__(self):
        check_integer("steps_per_period", self.steps_per_period, 4)
        check_integer("stages", self.stages, 1, 3)
        check_number("newton_tol", self.newton_tol, 0.0, 1e-4, low_open=True)
        check_integer("max_newton", self.max_newton, 1)
        check_integer("n_sub", self.n_sub, 1)
        check_number("stability_tol", self.stability_tol, 0.0, 0.1)
        check_number("fd_step", self.fd_step, 0.0, 1e-2, low_open=True)
        if not isinstance(self.check_multipliers, bool):
            raise BadInput(
                f"check_multipliers must be True or False, got {self.check_multipliers!r}"
            )


@dataclass(frozen=True)
class ContinuationOptions:
    """Pseudo-arclength continuation (Keller) with step control and event location.

    Arclength is measured in scaled unknowns z = (x / x_scale, lam / lam_scale).

    Parameters
    ----------
    ds, ds_min, ds_max : initial, smallest and largest arclength step,
        0 < ds_min <= ds <= ds_max.
    max_steps : accepted continuation steps before the run ends (integer >= 1).
    newton_tol : a corrector iterate z is accepted when its Newton update is below
        newton_tol * (1 + |z|) (max norm) ...
    residual_tol : ... and max |R(x, lam)| <= residual_tol at z itself (no unevaluated
        point is ever accepted).
    max_newton : corrector iterations before the step is halved.
    max_chord : chord updates (with the corrector's last factorisation, no new
        Jacobian) a corrector may make between Newton updates, in all, integer >= 0 (0:
        Newton only); each must shrink by ``chord_rate`` or Newton takes over.
    chord_rate : a chord update larger than this share of the one before hands over to
        Newton; a chord update accepts a point only with this contraction (its distance
        to the root is then at most |dz| / (1 - chord_rate)). In (0, 1).
    chord_max_updates, chord_target : the chord updates a fixed-factorisation correction
        (solvers.continuation.Corrector.chord_correct, the trial points of
        solvers.extrema) may take, integer >= 1, and the share of the Newton update
        tolerance it converges to, in (0, 1].
    fast_newton : a step that converged in at most this many iterations lets the next
        one grow by ``grow``.
    grow, shrink : step factors, grow >= 1 and 0 < shrink < 1.
    max_angle : largest angle (rad) between consecutive unit tangents; a step turning
        more is rejected and halved (guards against jumping between branches).
    lam_min, lam_max : the run ends at these parameter bounds (the last point is placed
        on the bound).
    direction : +1 or -1, the sign of dlam/ds at the start when the tangent has a lam
        component (ignored when an initial tangent is given).
    x_scale, lam_scale : scales of the unknowns (a float, or a tuple of floats for
        x_scale) and of the parameter, > 0.
    detect : kinds of special points to detect and locate, a subset of
        ("fold", "BP", "PD", "NS"), default ("fold", "BP", "PD"); "PD" and "NS" need
        ``record`` to return ``multipliers``.
    stop_on : kinds that end the run once located: of ("fold", "BP", "PD", "NS"), or
        names of the problem's own test functions (``test_functions``, solvers.continuation
        events; an amplitude reached, analysis.backbone).
    bracket_stops : a kind of ``stop_on`` ends the run at the first step over which its
        test changes sign, without locating it (or any other sign change of that step):
        the special point is the bracket end nearer the zero, ``located`` False. For a
        caller that locates that point better elsewhere: the pitchfork vertex where a
        lateral branch returns to the trivial solution is its fold and its branch point
        at once, ill-conditioned on the lateral branch and well-conditioned on the
        trivial one (analysis.frc_hb).
    locate_tol : arclength tolerance of the Brent location of special points, > 0.
    max_locate : Brent iterations per special point.
    predictor : "quadratic" (tangent plus the curvature of the path estimated from the
        last two tangents, solvers.continuation.stepping Eq. C1) or "tangent" (Euler).
    quadratic_turn : the largest turn ds |kappa| (rad) over a step for which the
        quadratic predictor keeps its curvature term, in [0, pi].
    update_limit : a step's corrector fails (the step is halved) on a Newton update
        larger than update_limit * ds_max, in scaled unknowns: it is leaving for
        another branch. > 0.
    locate_jump : a located zero of a test function must be one: a value above this
        share of the larger end value at the located sign change means the function
        jumped there (the corrector changed branch along the chord), and the step is
        rejected and halved. In (0, 1]. A zero located to xtol leaves about 2 xtol / ds
        of it (6e-5 for a branch point), so 1e-3 is a margin of 16; jumps seen: 4e-2 and
        0.19 at the end of the modal N = 2 harmonic-balance branch, 3.1e-3 at the end of
        the FE branch (4 elements of order 4, H = 30), where the trial points near the
        pitchfork vertex converged onto the trivial solution at Omega = 3.6243, 0.046
        below the branch point (with 1e-2 that was taken for the branch point).
    tangent_tol, tangent_products : GMRES for a tangent at a point accepted on a chord
        update (solvers.continuation.tangent.refined_tangent): the relative tolerance of
        its preconditioned residual, in (0, 1e-2], and its largest number of products,
        integer >= 1 (a Jacobian and its factorisation cost about 12 products of the FE
        branch, beyond which the Jacobian is assembled instead).
    branch_switch_iterations : inverse iterations for the null vector of the bordered
        matrix at a branch point (solvers.continuation.switching), integer >= 1.
    """

    ds: float = 0.02
    ds_min: float = 1e-6
    ds_max: float = 0.2
    max_steps: int = 500
    newton_tol: float = 1e-9
    residual_tol: float = 1e-9
    max_newton: int = 8
    max_chord: int = 8
    fast_newton: int = 3
    grow: float = 1.5
    shrink: float = 0.5
    max_angle: float = 0.6
    lam_min: float = -math.inf
    lam_max: float = math.inf
    direction: int = 1
    x_scale: float | tuple = 1.0
    lam_scale: float = 1.0
    detect: tuple = ("fold", "BP", "PD")
    stop_on: tuple = ()
    bracket_stops: bool = False
    locate_tol: float = 1e-10
    max_locate: int = 60
    predictor: str = "quadratic"
    quadratic_turn: float = 0.2
    update_limit: float = 10.0
    locate_jump: float = 1e-3
    chord_rate: float = 0.25
    chord_max_updates: int = 30
    chord_target: float = 1e-3
    tangent_tol: float = 1e-9
    tangent_products: int = 12
    branch_switch_iterations: int = 3

    def with_steps(self, ds=None, ds_max=None, max_steps=None) -> "ContinuationOptions":
        """These options with the step controls that are given (None: kept): ds_max
        alone caps ds, ds alone raises ds_max to it, and ds_min follows ds down; the
        record validates the result (BadInput naming the field and its range)."""
        changes = {
            k: v
            for k, v in (("ds", ds), ("ds_max", ds_max), ("max_steps", max_steps))
            if v is not None
        }
        for name in ("ds", "ds_max"):
            if name in changes:
                check_number(name, changes[name], 0.0, low_open=True)
        if "ds_max" in changes and "ds" not in changes:
            changes["ds"] = min(self.ds, changes["ds_max"])
        if "ds" in changes and "ds_max" not in changes:
            changes["ds_max"] = max(self.ds_max, changes["ds"])
        if "ds" in changes:
            changes["ds_min"] = min(self.ds_min, changes["ds"])
        return dataclasses.replace(self, **changes)

    def __post_init__(self):
        check_number("ds_min", self.ds_min, 0.0, low_open=True)
        check_number("ds_max", self.ds_max, self.ds_min)
        check_number("ds", self.ds, self.ds_min, self.ds_max)
        check_integer("max_steps", self.max_steps, 1)
        check_number("newton_tol", self.newton_tol, 0.0, 1e-2, low_open=True)
        check_number("residual_tol", self.residual_tol, 0.0, low_open=True)
        check_integer("max_newton", self.max_newton, 1)
        check_integer("max_chord", self.max_chord, 0)
        check_integer("fast_newton", self.fast_newton, 0)
        check_number("grow", self.grow, 1.0, 10.0)
        check_number("shrink", self.shrink, 0.0, 1.0, low_open=True, high_open=True)
        check_number("max_angle", self.max_angle, 0.0, math.pi, low_open=True)
        check_number("lam_min", self.lam_min, allow_inf=True)
        check_number("lam_max", self.lam_max, allow_inf=True)
        if not self.lam_min < self.lam_max:
            raise BadInput(
                f"lam_min must be below lam_max, got lam_min={self.lam_min!r}, "
                f"lam_max={self.lam_max!r}"
            )
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise BadInput(f"direction must be +1 or -1, got {self.direction!r}")
        scales = self.x_scale if isinstance(self.x_scale, tuple) else (self.x_scale,)
        for value in scales:
            check_number("x_scale", value, 0.0, low_open=True)
        check_number("lam_scale", self.lam_scale, 0.0, low_open=True)
        if not isinstance(self.detect, tuple) or not set(self.detect) <= set(SPECIAL_KINDS):
            raise BadInput(
                f"detect must be a tuple of kinds from {SPECIAL_KINDS}, got {self.detect!r}"
            )
        if not isinstance(self.stop_on, tuple) or not all(
            isinstance(k, str) and k for k in self.stop_on
        ):
            raise BadInput(
                f"stop_on must be a tuple of kinds from {SPECIAL_KINDS} or names "
                f"of the problem's test functions, got {self.stop_on!r}"
            )
        if not isinstance(self.bracket_stops, bool):
            raise BadInput(f"bracket_stops must be True or False, got {self.bracket_stops!r}")
        check_number("locate_tol", self.locate_tol, 0.0, low_open=True)
        check_integer("max_locate", self.max_locate, 1)
        if self.predictor not in PREDICTORS:
            raise BadInput(f"predictor must be one of {PREDICTORS}, got {self.predictor!r}")
        check_number("quadratic_turn", self.quadratic_turn, 0.0, math.pi)
        check_number("update_limit", self.update_limit, 0.0, low_open=True)
        check_number("locate_jump", self.locate_jump, 0.0, 1.0, low_open=True)
        check_number("chord_rate", self.chord_rate, 0.0, 1.0, low_open=True, high_open=True)
        check_integer("chord_max_updates", self.chord_max_updates, 1)
        check_number("chord_target", self.chord_target, 0.0, 1.0, low_open=True)
        check_number("tangent_tol", self.tangent_tol, 0.0, 1e-2, low_open=True)
        check_integer("tangent_products", self.tangent_products, 1)
        check_integer("branch_switch_iterations", self.branch_switch_iterations, 1)
