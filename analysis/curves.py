"""Two-parameter curves of the parametric resonance in the (Omega, a_x) plane.

- The tongue: the edges of the principal instability region of the straight solution,
  where a Floquet multiplier of the trivial orbit over the forcing period is -1. With
  shooting (modal model) this is the PD curve of the period-1 trivial orbit
  (solvers.bifurcation_curves kind "PD": A = Phi(T) + I, x = 0 held fixed); with harmonic
  balance (p = 2, lateral unknowns odd harmonics of Omega / 2) it is the curve of
  symmetry-breaking branch points of the trivial solution (kind "BP": the lateral block
  of the p = 2 Jacobian is singular, the axial unknowns, none for the modal model, follow
  the trivial solution). Continued in a_x, it turns at the instability threshold: the
  minimum of a_x along the curve (the linear Floquet threshold of analysis.linear).
- The fold curve: the saddle-node of the period-2 branch (the jump-down frequency)
  against the level, continued from the fold of one frequency-response curve
  (analysis.frc, analysis.frc_hb) by the minimally augmented fold system.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np

from analysis.frc_hb import trivial_guess
from analysis.response import frequency_response
from physics.errors import BadInput, ConvergenceFailure, NoSolution
from solvers.bifurcation_curves import (
    BifurcationCurve,
    SingularityCurve,
    TwoParameterFamily,
    continue_curve,
)
from solvers.hb import HarmonicBalanceProblem
from solvers.linalg import buffers
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.shooting import ShootingProblem

log = logging.getLogger(__name__)

CURVES = ("tongue", "fold")
#: Level (g RMS) of the frequency-response curve whose fold starts the fold curve
#: (clipped into the curve's range).
START_LEVEL = 0.20
METHODS = ("shooting", "hb")
#: Arclength steps of the curves: in (Omega, a_x) and the orbit's unknowns, all O(0.1-1).
CURVE_OPTIONS = ContinuationOptions(
    ds=0.01,
    ds_min=1e-7,
    ds_max=0.15,
    max_steps=400,
    newton_tol=1e-10,
    residual_tol=1e-9,
    max_newton=10,
    fast_newton=4,
    locate_tol=1e-10,
    detect=("fold",),
)
#: The same with harmonic balance, whose residual is in force units with a round-off floor
#: of ~1e-8 for the FE beam (analysis.frc_hb LATERAL_OPTIONS). The test function g of
#: (MA1) is solved from the bordered FE Jacobian (entries up to EA ~ 1e7, condition ~1e9):
#: its round-off stalls Newton updates at ~2e-8 (8 elements, H = 30), hence newton_tol
#: 1e-7 (the points are then accurate to about 1e-7, against FE-modal gaps of 1e-4).
HB_CURVE_OPTIONS = dataclasses.replace(CURVE_OPTIONS, residual_tol=1e-6, newton_tol=1e-7)
#: The harmonic-balance tongue: the branch-point curve of the straight solution, whose
#: bordered lateral block converges further (4 x 4 elements of order 4, H = 6 and 20).
#: With HB_CURVE_OPTIONS its located minimum, the FE threshold, was 2.3e-6 off and moved
#: with the curve's range; with these both ranges and H = 6, 10, 14, 20 agree to 1e-11.
HB_TONGUE_OPTIONS = dataclasses.replace(HB_CURVE_OPTIONS, residual_tol=1e-9, newton_tol=1e-11)


def curve_options(method: str, kind: str = "fold") -> ContinuationOptions:
    """The default ContinuationOptions of the ``kind`` ("fold" or "tongue") curves by
    ``method``."""
    if method != "hb":
        return CURVE_OPTIONS
    return HB_TONGUE_OPTIONS if kind == "tongue" else HB_CURVE_OPTIONS


#: Differences (MA4) by method (the tongue keeps central ones): forward ones save a third of the
#: shooting flows, with a step of 1e-6 along the unit null vector balancing their
#: truncation error against the Jacobians' noise (~1e-12 / 1e-6); the FE harmonic-balance
#: Jacobian has entries ~EA = 1e7 and round-off ~1e-9, hence central differences with a
#: step of 1e-4 (noise ~1e-5, truncation ~1e-8, relative).
CURVE_DIFFERENCES = {"shooting": ("forward", 1e-6), "hb": ("central", 1e-4)}


def level_to_a_x(case, level: float) -> float:
    """a_x = sqrt(2) level Gamma: the RMS level in g as the peak acceleration of Eq. (9)."""
    return math.sqrt(2.0) * level * case.Gamma


def family(
    system, method: str, p: int, shooting: ShootingOptions | None = None, n_harmonics: int = 30
) -> TwoParameterFamily:
    """The (Omega, a_x) family of period-p problems of ``system`` by shooting or harmonic
    balance (in the half-period symmetric subspace HB5 for p = 2)."""
    if method not in METHODS:
        raise BadInput(f"method must be one of {METHODS}, got {method!r}")
    if method == "shooting":
        from analysis.frc import DEFAULT_SHOOTING

        options = shooting or DEFAULT_SHOOTING

        def build(s, parameter):
            return ShootingProblem(s, p=p, parameter=parameter, options=options)
    else:
        odd = system.lateral_dofs if p == 2 else None

        def build(s, parameter):
            return HarmonicBalanceProblem.of(s, n_harmonics, p=p, parameter=parameter, odd_dofs=odd)

    return TwoParameterFamily(build, system, "Omega", "a_x")


@buffers.released
def tongue(
    system,
    a_x_range: tuple,
    method: str = "shooting",
    Omega_start=None,
    options: ContinuationOptions | None = None,
    n_harmonics: int = 30,
    shooting: ShootingOptions | None = None,
    Omega_window=None,
    progress=None,
) -> BifurcationCurve:
    """The instability tongue of the straight solution of ``system`` over a_x_range.

    Parameters
    ----------
    system : ModalBeam (trivial solution q = 0) or, with ``method="hb"``, FEBeam (whose
        trivial solution carries its axial vibration: the axial unknowns are free along
        the curve, the lateral ones stay zero).
    a_x_range : (a_x_min, a_x_max); the curve starts on the lower edge at a_x_max and
        goes down; past the minimum it climbs the upper edge to a_x_max. When a_x_min lies
        above the minimum, the upper edge is continued separately from a_x_max.
    method : "shooting" (PD curve of the period-1 orbit) or "hb" (BP curve, p = 2).
    Omega_start : (Omega_low, Omega_high) guesses of the edges at a_x_max (default: the
        linear Floquet edges, analysis.linear.tongue_edges, of the modal model of the
        same case, N = 6 for the FE beam: within ~2e-4 of its edges).
    Omega_window : optional (Omega_min, Omega_max) the start edges must lie in.
    """
    start = time.perf_counter()
    lo, hi = _check_range("a_x_range", a_x_range)
    options = dataclasses.replace(
        options or curve_options(method, "tongue"), lam_min=lo, lam_max=hi
    )
    if method == "shooting" and not hasattr(system, "natural_frequencies"):
        raise BadInput(
            "the shooting tongue needs the trivial solution q = 0 (the modal "
            "model); use method='hb' for the FE beam"
        )
    if Omega_start is None:
        Omega_start = _linear_edges(system, hi)
    if Omega_window is not None and not (
        Omega_window[0] <= Omega_start[0] and Omega_start[1] <= Omega_window[1]
    ):
        raise BadInput(
            f"Omega_range {tuple(Omega_window)!r} does not contain the tongue "
            f"edges {Omega_start[0]:.8g}, {Omega_start[1]:.8g} at "
            f"a_x={hi:.8g}"
        )
    p = 1 if method == "shooting" else 2
    fam = family(system, method, p, shooting, n_harmonics)
    if method == "shooting":
        curve = SingularityCurve(fam, "PD", free=[])
        starts = [np.zeros(fam.n_unknowns)] * 2
    else:
        lateral = _lateral_unknowns(fam.problem("Omega", hi), system)
        curve = SingularityCurve(fam, "BP", free=~lateral, fd_step=CURVE_DIFFERENCES["hb"][1])
        starts = [_trivial(fam.problem("Omega", hi), system, Om) for Om in Omega_start]
    result = continue_curve(
        curve, starts[0], Omega_start[0], hi, options, directions=(-1,), progress=progress
    )
    last = result.branches[-1].points[-1]
    if last.lam <= lo * (1.0 + 1e-12):  # stopped on the lower bound: no minimum
        upper = continue_curve(
            curve, starts[1], Omega_start[1], hi, options, directions=(-1,), progress=progress
        )
        result.points += upper.points[::-1]
        result.branches += upper.branches
        result.special_points += upper.special_points
        result.success &= upper.success
        result.message += f"; upper edge: {upper.message}"
    result.wall_time = time.perf_counter() - start
    result.meta.update(method=method, p=p, a_x_range=[lo, hi])
    return result


def _linear_edges(system, a_x: float) -> tuple:
    """The linear Floquet tongue edges at a_x (analysis.linear) of ``system``, or of
    the modal model (N = 6) of its case when it has no linear matrices (the FE beam)."""
    from analysis.linear import tongue_edges

    model = system
    if not hasattr(system, "linear_matrices"):
        from modal_model.model import ModalBeam

        model = ModalBeam(system.params, 6)
    edges = tongue_edges(model, model.params.replace(a_x=a_x))
    return edges.Omega_low, edges.Omega_high


def _lateral_unknowns(problem: HarmonicBalanceProblem, system) -> np.ndarray:
    """(n_unknowns,) booleans: the harmonic-balance unknowns of lateral DOFs."""
    X = np.zeros((problem.basis.m, problem.n_dof))
    X[:, np.asarray(system.lateral_dofs, dtype=bool)] = 1.0
    return problem.unknowns(X) != 0.0


def _trivial(problem: HarmonicBalanceProblem, system, Omega: float) -> np.ndarray:
    """The trivial p = 2 solution at Omega (the axial vibration about the static
    equilibrium, lateral unknowns zero), by Newton from the static equilibrium."""
    solution = problem.solve(trivial_guess(system, problem), Omega)
    if not solution.success:
        raise ConvergenceFailure(
            f"the trivial solution at Omega={Omega:.8g} did not converge: {solution.message}"
        )
    return solution.x


@buffers.released
def fold_curve(
    system,
    a_x_range: tuple,
    method: str = "shooting",
    options: ContinuationOptions | None = None,
    n_harmonics: int = 30,
    shooting: ShootingOptions | None = None,
    Omega_range=None,
    progress=None,
    frc=None,
) -> BifurcationCurve:
    """The fold (saddle-node) of the period-2 branch against a_x over a_x_range.

    It starts from the fold of the frequency-response curve at ``system.params.a_x``
    (clipped into a_x_range; analysis.frc or frc_hb by ``method``, with the tongue
    search window ``Omega_range``; ``frc`` when already computed) and is continued both
    ways to the ends of the range.
    """
    start = time.perf_counter()
    lo, hi = _check_range("a_x_range", a_x_range)
    a_x0 = min(max(system.params.a_x, lo), hi)
    system = system.with_params(a_x=a_x0)
    if frc is None:  # only its fold is read
        frc = frequency_response(
            system,
            method,
            n_harmonics=n_harmonics,
            shooting=shooting,
            Omega_range=Omega_range,
            stability=False,
        )
    folds = [
        sp
        for sp in (frc.branch.special_points if frc.branch else [])
        if sp.kind == "fold" and sp.located
    ]
    if not folds:
        raise NoSolution(
            f"no fold on the frequency-response curve at a_x={a_x0:.8g} to "
            f"start the fold curve from: {frc.message}"
        )
    fam = family(system, method, 2, shooting, n_harmonics)
    difference, fd_step = CURVE_DIFFERENCES[method]
    curve = SingularityCurve(fam, "fold", difference=difference, fd_step=fd_step)
    options = dataclasses.replace(options or curve_options(method), lam_min=lo, lam_max=hi)
    result = continue_curve(
        curve, folds[0].x, folds[0].lam, a_x0, options, directions=(1, -1), progress=progress
    )
    result.wall_time = time.perf_counter() - start
    result.meta.update(
        method=method,
        p=2,
        a_x_range=[lo, hi],
        start_a_x=a_x0,
        start_fold_Omega=folds[0].lam,
        frc_wall_time=frc.wall_time,
    )
    return result


def _check_range(name: str, value) -> tuple:
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise BadInput(f"{name} must satisfy 0 <= min < max, got {tuple(value)!r}")
    return lo, hi


def curve_json(result, case) -> dict:
    """``{"points": [{"Omega", "a_x", "level_g_rms", "w_tip", "psi_tip", "u_tip"}],
    "special_points": [{"kind", "Omega", "a_x", "level_g_rms"}], ...}``."""

    def point(p):
        return {
            "Omega": p["Omega"],
            "a_x": p["a_x"],
            "level_g_rms": p["a_x"] / (2.0**0.5 * case.Gamma),
            "w_tip": p.get("w_tip_max", 0.0),
            "psi_tip": p.get("psi_tip_max", 0.0),
            "u_tip": p.get("u_tip_max", 0.0),
        }

    specials = [
        {
            "kind": sp["kind"],
            **{k: v for k, v in point(sp).items() if k in ("Omega", "a_x", "level_g_rms")},
            "located": sp["located"],
        }
        for sp in result.special_points
    ]
    return {
        "kind": result.kind,
        "success": result.success,
        "message": result.message,
        "wall_time": result.wall_time,
        "points": [point(p) for p in result.points],
        "special_points": specials,
        **result.meta,
    }
