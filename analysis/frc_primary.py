"""Frequency-response curves of the forced beam: the primary resonance near omega_1.

A transverse body acceleration (a transverse base motion, or the weight of a horizontal or
inclined beam under any base motion; physics.case Eq. B1) forces the beam directly: there
is no trivial solution, and near omega_1 the response is a period-1 orbit (T = 2 pi /
Omega, ``p`` = 1; the user may ask for p forcing periods). Its frequency response is one
branch, found thus:

1. at Omega_min, below the resonance, the orbit is nearly linear: its start is the
   linear forced response about the static equilibrium (analysis.linear Eq. L1),
   corrected at that Omega by the periodic-orbit problem (shooting, solvers.shooting, or
   harmonic balance in the full Fourier basis, solvers.hb: the half-period symmetric
   subspace HB5 is not a symmetry of a sagged beam, nor of an axial and a transverse
   excitation together);
2. the branch is continued in Omega upwards through its folds (the hardening resonance
   bends it above omega_1: up to the fold of its peak, back along the unstable middle
   branch to the jump-up fold, on along the low branch) to Omega_max; or, ``to_peaks``,
   only up to its first fold and on until every amplitude has passed its maximum (what
   the cross-check's rows need: the peak's fold and the peaks, at about half the cost);
3. its stability is that of the Floquet multipliers (shooting, at every point) or Hill's
   method (harmonic balance: at every STABILITY_STRIDE-th point and wherever it changes,
   solvers.hb fill_stability, and at every point between two folds).

Every point carries Omega, the maxima over the orbit of |w_tip|, u_tip, |psi_tip| (and the
modal model's orbit observables), the multipliers and the stability flag: the JSON layout
of analysis.frc, with the tongue's PD points left empty.

The module is long because the period-1 branch, its start from the linear forced response and
its stability between folds are one driver, parallel to analysis.frc_hb.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.frc import DEFAULT_SHOOTING, PRIMARY_WINDOW, FrequencyResponse
from analysis.frc_hb import LATERAL_OPTIONS, STABILITY_STRIDE
from analysis.linear import linear_forced_response, system_frequencies
from physics.errors import BadInput
from solvers.continuation import continuation, unknown_scale
from solvers.hb import HarmonicBalanceProblem, fill_stability, special_point_stability
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.results import Branch, to_jsonable
from solvers.shooting import ShootingProblem

log = logging.getLogger(__name__)

#: Default harmonics (of Omega / p): on the upright beam at 0.06 g (tip rotation 1.14 rad)
#: the fold's tip values at H = 16 are within 3e-7 of H = 20-24 (modal N = 3), those at
#: H = 10 and 12 within 6e-7 and 1e-5 (the error is not monotone in H).
PRIMARY_HARMONICS = 16
#: Continuation of the harmonic-balance branch: the corrector tolerances and detected
#: events of the parametric branches (a residual in force units; the full basis sees
#: symmetry-breaking bifurcations), with room for the longer forced curves; Hill's method
#: at the parametric branches' STABILITY_STRIDE.
HB_OPTIONS = dataclasses.replace(LATERAL_OPTIONS, max_steps=400)
#: Continuation of the shooting branch, with period-doubling and Neimark-Sacker detection.
SHOOTING_OPTIONS = ContinuationOptions(
    ds=0.02, ds_max=0.2, max_steps=600, detect=("fold", "BP", "PD", "NS")
)
#: ``to_peaks``: the steps continued past the first fold at a time, and how often, until
#: every amplitude's largest stored value lies inside the branch.
PAST_FOLD_STEPS = 2
PAST_FOLD_ROUNDS = 6


@dataclass
class PrimaryFrequencyResponse(FrequencyResponse):
    """:class:`analysis.frc.FrequencyResponse` of the forced beam: no trivial branch
    (``trivial`` None, no tongue edges), ``branch`` the period-p branch from the linear
    start at Omega_min to Omega_max."""

    @property
    def pd_points(self) -> list:
        return []

    def tongue_edges(self) -> tuple:
        return (None, None)

    def to_json(self) -> dict:
        """The frc JSON (analysis.frc.FrequencyResponse.to_json): ``branch``,
        ``special_points`` (those of the branch), ``counters`` and the meta."""
        branch = self.branch.to_json() if self.branch is not None else {}
        return to_jsonable(
            {
                "success": self.success,
                "message": self.message,
                "wall_time": self.wall_time,
                "branch": branch.get("branch", []),
                "special_points": branch.get("special_points", []),
                "counters": {
                    k: v
                    for k, v in branch.items()
                    if k not in ("branch", "special_points", "provenance")
                },
                **self.meta,
            }
        )

    def save(self, directory: str | Path) -> Path:
        """``directory/branch.{npz,json}`` and ``directory/response.json``."""
        directory = Path(directory)
        if self.branch is not None:
            self.branch.save(directory / "branch")
        outcome = {
            "success": self.success,
            "message": self.message,
            "wall_time": self.wall_time,
            "meta": self.meta,
        }
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "response.json").write_text(json.dumps(to_jsonable(outcome), indent=1))
        return directory

    @classmethod
    def load(cls, directory: str | Path, system=None) -> "PrimaryFrequencyResponse":
        """The response :meth:`save` wrote; a harmonic-balance one with its problem and
        continuation options rebuilt from the saved meta when ``system``, the model it was
        computed for, is given (else its data only, enough to plot and tabulate it)."""
        directory = Path(directory)
        parts = json.loads((directory / "response.json").read_text())
        meta = parts["meta"]
        branch = Branch.load(directory / "branch") if (directory / "branch.json").exists() else None
        problem = (
            hb_problem(system, meta["n_harmonics"], meta["p"])
            if system is not None and "n_harmonics" in meta
            else None
        )
        options = (
            ContinuationOptions(
                **{
                    k: tuple(v) if isinstance(v, list) else v
                    for k, v in meta["continuation"].items()
                }
            )
            if "continuation" in meta
            else None
        )
        return cls(
            None,
            branch,
            parts["success"],
            parts["message"],
            parts["wall_time"],
            meta,
            problem,
            options,
        )


def frequency_response_primary(
    system,
    method: str = "hb",
    *,
    n_harmonics: int = PRIMARY_HARMONICS,
    p: int = 1,
    Omega_range: tuple | None = None,
    shooting: ShootingOptions | None = None,
    options: ContinuationOptions | None = None,
    stability: bool = True,
    to_peaks: bool = False,
    progress=None,
) -> PrimaryFrequencyResponse:
    """The period-p frequency response of the forced ``system`` near omega_1.

    Parameters
    ----------
    system : ModalBeam or FEBeam (for "hb" built for harmonic balance,
        ``ModelSpec.build(case, harmonic_balance=True)``) whose case is forced
        (``Case.excitation``).
    method : "shooting" or "hb".
    n_harmonics : H of the harmonic balance (harmonics of Omega / p).
    p : the response period in forcing periods (1: the primary resonance).
    Omega_range : (Omega_min, Omega_max) of the branch; default PRIMARY_WINDOW times
        omega_1 (about the static equilibrium).
    shooting : ShootingOptions (default analysis.frc.DEFAULT_SHOOTING).
    options : ContinuationOptions of the branch (default HB_OPTIONS or SHOOTING_OPTIONS;
        its Omega bounds, direction and stop_on are set here, and its x_scale lowered to
        the largest linear response amplitude at omega_1 when that is smaller: a weakly
        forced resonance, of width 2 zeta omega_1 in Omega, would otherwise be stepped
        over in steps made of Omega alone).
    stability : Hill's stability of the harmonic-balance branch (shooting always has its
        Floquet multipliers).
    to_peaks : stop past the first fold, once every amplitude has passed its maximum
        (:func:`continue_past_peaks`), instead of at Omega_max.
    progress : optional callable(BranchPoint) after every point.

    Returns
    -------
    PrimaryFrequencyResponse : ``success`` when the branch reached Omega_max (with
        ``to_peaks``: passed a fold and every amplitude's maximum).
    """
    start = time.perf_counter()
    if system.params.excitation != "forced":
        raise BadInput(
            "the primary resonance needs a forced case (a transverse base "
            "acceleration a_z > 0, or a weight across the axis): this case is "
            "parametric, whose response analysis.response computes"
        )
    if isinstance(p, bool) or not isinstance(p, int) or not 1 <= p <= 8:
        raise BadInput(f"period_multiple (p) must be an integer in [1, 8], got {p!r}")
    omega_1 = float(system_frequencies(system, 1)[0])
    lo, hi = Omega_range or tuple(omega_1 * f for f in PRIMARY_WINDOW)
    if not 0.0 < lo < hi:
        raise BadInput(f"Omega_range must satisfy 0 < Omega_min < Omega_max, got {(lo, hi)!r}")
    if method == "hb":
        problem = hb_problem(system, n_harmonics, p)
        problem.stability = False  # Hill afterwards, where the stability changes
        default = HB_OPTIONS
    elif method == "shooting":
        problem = ShootingProblem(
            system, p=p, parameter="Omega", options=shooting or DEFAULT_SHOOTING
        )
        default = SHOOTING_OPTIONS
    else:
        raise BadInput(f"method must be one of ('shooting', 'hb'), got {method!r}")
    options = options or default
    peak = float(np.max(np.abs(linear_forced_response(system, omega_1))))
    options = dataclasses.replace(
        options,
        lam_min=lo,
        lam_max=hi,
        direction=1,
        stop_on=("fold",) if to_peaks else (),
        x_scale=_lowered(options.x_scale, peak),
    )
    branch = continuation(
        problem, linear_start(problem, system, lo), lo, options, progress=progress
    )
    past = (
        to_peaks
        and _stopped_at_fold(branch)
        and continue_past_peaks(problem, branch, options, progress)
    )
    meta = {
        "case": system.params.to_dict(),
        "excitation": "forced",
        "p": p,
        "method": method,
        "Omega_range": [lo, hi],
        "omega_1": omega_1,
        "continuation": dict(options.__dict__),
    }
    if method == "hb":
        meta.update(
            n_harmonics=n_harmonics,
            basis_harmonics=problem.n_harmonics,
            n_samples=problem.basis.N,
            symmetric=False,
            n_unknowns=problem.n_unknowns,
        )
        if stability and branch.points:
            meta["hill_evaluations"] = fill_stability(
                problem, branch, STABILITY_STRIDE, specials=False
            ) + between_folds_stability(problem, branch)
            special_point_stability(problem, branch)
        problem.stability = True
    else:
        meta["shooting"] = problem.options.__dict__
        meta["shooting_counters"] = dict(problem.counters)
    folds = sum(sp.kind == "fold" for sp in branch.special_points)
    if to_peaks:
        success = branch.success and past
        end = (
            f"past the peaks to Omega={branch.points[-1].lam:.10g}"
            if success
            else f"the period-{p} branch did not pass a fold and the peaks: {branch.message}"
        )
    else:
        success = (
            branch.success and bool(branch.points) and abs(branch.points[-1].lam - hi) <= 1e-9 * hi
        )
        end = (
            f"to Omega={hi:.10g}"
            if success
            else f"the period-{p} branch did not reach Omega_max={hi:.10g}: {branch.message}"
        )
    message = (
        f"period-{p} branch from Omega={lo:.10g} through {folds} fold(s) {end}" if success else end
    )
    log.info(message)
    return PrimaryFrequencyResponse(
        None, branch, success, message, time.perf_counter() - start, meta, problem, options
    )


def _lowered(x_scale, peak: float):
    """x_scale (a float or a tuple) capped at ``peak`` (when positive)."""
    if not peak > 0.0:
        return x_scale
    if isinstance(x_scale, tuple):
        return tuple(min(s, peak) for s in x_scale)
    return min(x_scale, peak)


def _stopped_at_fold(branch) -> bool:
    return (
        branch.success
        and bool(branch.special_points)
        and branch.special_points[-1].kind == "fold"
        and branch.points[-1].special == "fold"
    )


def continue_past_peaks(problem, branch, options: ContinuationOptions, progress=None) -> bool:
    """Extend ``branch``, stopped at a fold, by PAST_FOLD_STEPS steps at a time (at most
    PAST_FOLD_ROUNDS times) until the largest stored value of every recorded amplitude
    (``*_max``) lies before its last point, so that solvers.extrema brackets each peak.
    The extension starts at the fold along its tangent; its points and special points
    are appended to ``branch``. Returns whether every peak is bracketed."""
    names = [k for k in branch.points[0].record if k.endswith("_max")]
    scale = unknown_scale(options, int(problem.n_unknowns))
    more = dataclasses.replace(options, max_steps=PAST_FOLD_STEPS, stop_on=(), detect=())
    for _ in range(PAST_FOLD_ROUNDS):
        if all(
            np.argmax([pt.record[n] for pt in branch.points]) < len(branch.points) - 1
            for n in names
        ):
            return True
        last = branch.points[-1]
        extension = continuation(
            problem, last.x, last.lam, more, tangent=last.tangent * scale, progress=progress
        )
        offset = len(branch.points) - 1
        branch.points.extend(extension.points[1:])
        for sp in extension.special_points:
            branch.special_points.append(dataclasses.replace(sp, index=sp.index + offset))
        for counter in (
            "n_steps",
            "n_rejected",
            "n_newton",
            "n_chord",
            "n_residual",
            "n_jacobian",
            "wall_time",
        ):
            setattr(branch, counter, getattr(branch, counter) + getattr(extension, counter))
        if not extension.success or len(extension.points) < 2:
            branch.success, branch.message = False, extension.message
            return False
    return False


def between_folds_stability(problem, branch) -> int:
    """Hill's method at every point between two consecutive folds of ``branch`` (the
    middle of a hysteresis, unstable for a saddle-node pair): a stretch shorter than the
    stride of :func:`solvers.hb.fill_stability` lies between two stable evaluated points
    and would take their stability. Returns the number of evaluations."""
    folds = sorted(sp.index for sp in branch.special_points if sp.kind == "fold")
    count = 0
    for first, last in zip(folds, folds[1:]):
        for point in branch.points[first + 1 : last]:
            if point.record.get("stability", "").startswith("bracketed"):
                point.record.update(problem.stability_record(point.x, point.lam))
                count += 1
    return count


def hb_problem(system, n_harmonics: int, p: int = 1) -> HarmonicBalanceProblem:
    """The period-p harmonic-balance problem of the forced response, full basis (the FE
    beam's own harmonics per DOF, solvers.hb HarmonicBalanceProblem.of)."""
    return HarmonicBalanceProblem.of(system, n_harmonics, p=p)


def linear_start(problem, system, Omega: float) -> np.ndarray:
    """Unknowns of ``problem`` (harmonic balance or shooting) on the linear forced
    response at ``Omega`` (analysis.linear Eq. L1): q = q_s + Re X sin + Im X cos."""
    q_s = system.with_params(a_x=0.0, a_z=0.0).static_equilibrium()
    X = linear_forced_response(system, Omega, q_s)
    if isinstance(problem, ShootingProblem):
        return np.concatenate([q_s + X.imag, Omega * X.real])  # (q, v) at tau = 0
    coefficients = np.zeros((problem.basis.m, problem.n_dof))
    coefficients[0] = q_s
    harmonic = problem.p  # Omega is harmonic p of the response frequency
    if harmonic <= problem.n_harmonics:
        coefficients[2 * harmonic - 1] = X.imag
        coefficients[2 * harmonic] = X.real
    return problem.unknowns(coefficients)


__all__ = [
    "HB_OPTIONS",
    "PRIMARY_HARMONICS",
    "PRIMARY_WINDOW",
    "PrimaryFrequencyResponse",
    "SHOOTING_OPTIONS",
    "between_folds_stability",
    "frequency_response_primary",
    "hb_problem",
    "linear_start",
]
