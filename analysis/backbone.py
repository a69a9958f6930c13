"""Backbone curves: the free, undamped periodic orbits of one mode of either beam model
(its nonlinear normal mode), their frequency against their amplitude.

The backbone of mode k is the family of periodic orbits of the conservative system, the
case with its excitation and damping removed (a_x = c_d = eta_d = 0; gravity and every
other group kept), that starts from the k-th linear mode about the static equilibrium
(the straight beam under its weight: q = 0 for the modal model,
fem.statics.static_equilibrium for the FE model) at frequency omega_k. It is continued
in the orbit frequency Omega by pseudo-arclength (so that folds in Omega are passed)
with the autonomous periodic-orbit problems of the solvers (solvers.hb.autonomous,
harmonic balance; solvers.shooting_autonomous, shooting), which keep the phase with the
section c . v(0) = 0, c the mass-weighted mode, and regularise the conservative problem
with an artificial damping eps that they solve for and find zero.

Amplitude. The amplitude of an orbit is the maximum over the orbit of the tip rotation
|psi_tip| in rad (the observable ``psi_tip``: the series value of the modal model, the
centreline angle at the FE tip node; or, for the modal model by harmonic balance, the
value recovered from the moment balance, ``psi_tip_balance``, which converges in N at the
rate of the integrals, modal_model.recovery: the cross-check's). It grows monotonically
along the first mode's family, so ``amplitude_range`` (lo, hi) says where the curve
starts (the linear limit for lo = 0, from START_AMPLITUDE) and where it ends: the
continuation stops at the orbit whose amplitude is hi, located on the continuous branch
(a test function of the run, A - hi), as is every amplitude of ``targets``.

Every point carries Omega, Omega / omega_k, the period, the maxima of |w_tip|, |psi_tip|,
u_tip over the orbit, the energy and its drift over the orbit, eps and, where computed,
the Floquet multipliers with the conservative classification (solvers.autonomous). The
special points are the folds and branch points of the family (internal resonances with
higher modes show up as such) and the orbits at the ``targets``.

The module is long because the backbone's start (the linear mode), its continuation by either
method and the record of its special points are one driver.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np

from analysis.backbone_result import Backbone, complete_records, target_kind
from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput, NumericalFailure
from solvers.continuation import continuation, unknown_scale
from solvers.hb import fill_stability
from solvers.hb.autonomous import P_WRAPPED, AutonomousHarmonicBalance
from solvers.linalg import buffers
from solvers.options import ContinuationOptions, ShootingOptions, check_integer, check_number
from solvers.shooting_autonomous import AutonomousShootingProblem, FlowStability

log = logging.getLogger(__name__)

#: The methods, and the default harmonics of harmonic balance. Measured on the modal
#: backbone (N = 6): from H = 20 to 30 the frequency changes by 5e-13 at psi_tip = 1,
#: 1.4e-8 at 1.5 and 1.0e-5 at 2 (from 30 to 40: 1e-16, 2.4e-10, 8.7e-7); near 2 rad the
#: family approaches internal resonances with higher modes and needs H = 30 to 40
#: (verification.backbone_check uses 30 with a check at 40).
METHODS = ("hb", "shooting")
DEFAULT_HARMONICS = 20
#: The shooting of a backbone: Gauss-Legendre s = 3 at 64 steps per period.
DEFAULT_SHOOTING = ShootingOptions(stages=3, steps_per_period=64)
#: The first orbit's amplitude when the range starts at 0 (the linear limit): small
#: enough that its frequency is omega_k (1 + kappa A^2) within 1e-7, large enough that
#: the orbit is well above the solver's tolerances.
START_AMPLITUDE = 1e-3
#: Hill's stability along a harmonic-balance backbone at every STABILITY_STRIDE-th point
#: and where it changes (solvers.hb.fill_stability).
STABILITY_STRIDE = 8
#: The continuation of a backbone: tight Newton tolerances (a point's last Newton update,
#: below newton_tol, is its error: frequencies good to 1e-11), folds and branch points
#: located; its steps are set from the amplitude step (:func:`stepped`).
BACKBONE_OPTIONS = ContinuationOptions(
    ds=0.01,
    ds_min=1e-8,
    ds_max=0.02,
    max_steps=5000,
    newton_tol=1e-11,
    residual_tol=1e-9,
    max_newton=10,
    fast_newton=4,
    detect=("fold", "BP"),
    max_angle=0.3,
)
#: The largest step along the family in units of the amplitude (rad of tip rotation):
#: 61 points from the linear limit to 0.9 rad.
AMPLITUDE_STEP = 0.015
#: Why the FE backbone carries no stability: Hill's method resolves only the exponents
#: that H harmonics of Omega carry, and the FE model's undamped modes above H Omega come
#: out as spurious real pairs; a period of its flow from the orbit, in the displacement
#: form, has stage Newton iterations that diverge on the nearly massless rotations
#: (J_d = 2.5e-12).
FE_STABILITY = (
    "not computed for the FE model: Hill's method misses its undamped modes "
    "above H Omega, and the Gauss-Legendre flow of its nearly massless "
    "rotations does not converge"
)
#: The FE model's residual is in force units; its round-off floor is ~1e-8 at large
#: rotation (analysis.frc_hb), hence a looser residual test (the accuracy of the unknowns
#: comes from the Newton update test).
FE_RESIDUAL_TOL = 1e-7
#: The amplitude observables (module docstring): the default, and the modal model's
#: recovered tip rotation (harmonic balance only).
AMPLITUDE = "psi_tip"
RECOVERED_AMPLITUDE = "psi_tip_balance"
AMPLITUDES = (AMPLITUDE, RECOVERED_AMPLITUDE)


def free_case(case: Case) -> Case:
    """The conservative case of a backbone: ``case`` without excitation (axial and
    transverse) or damping. BadInput for a weight across the beam (its equilibrium sags,
    and the backbone is computed about the straight one): upright or hanging only."""
    if case.static_gravity[1] != 0.0:
        raise BadInput(
            f"gravity_angle must be 0 (upright) or +-pi (hanging) for a backbone, "
            f"or gravity off (the straight equilibrium), got {case.gravity_angle!r}"
        )
    return case.replace(a_x=0.0, a_z=0.0, c_d=0.0, eta_d=0.0)


@buffers.released
def backbone(
    spec: ModelSpec,
    case: Case,
    mode: int = 1,
    amplitude_range=(0.0, 0.9),
    method: str = "hb",
    n_harmonics: int = DEFAULT_HARMONICS,
    shooting: ShootingOptions | None = None,
    options: ContinuationOptions | None = None,
    targets=(),
    stability: bool = True,
    amplitude: str = AMPLITUDE,
    amplitude_step: float = AMPLITUDE_STEP,
    stop_at_fold: bool = False,
    progress=None,
) -> Backbone:
    """The backbone of mode ``mode`` of the model ``spec`` at ``case`` (its excitation and
    damping removed, :func:`free_case`).

    Parameters
    ----------
    spec : the model and its resolution (analysis.models.ModelSpec).
    case : the case; its a_x, c_d and eta_d are ignored.
    mode : k >= 1, the linear mode the family starts from.
    amplitude_range : (lo, hi), 0 <= lo < hi, of the amplitude (module docstring).
    method : "hb" (harmonic balance, both models) or "shooting" (the modal model).
    n_harmonics : H of harmonic balance.
    shooting : ShootingOptions of shooting (default DEFAULT_SHOOTING).
    options : ContinuationOptions (its stop_on is set here); default BACKBONE_OPTIONS
        with the steps of ``amplitude_step`` (:func:`stepped`).
    targets : further amplitudes in (lo, hi) whose orbits are located.
    stability : the Floquet multipliers of the modal model (shooting: at every point;
        harmonic balance: from one period of the flow started on the orbit,
        :class:`_OrbitStability`, at every STABILITY_STRIDE-th point and where the
        stability changes). The FE model's are not computed (FE_STABILITY).
    amplitude_step : the largest step along the family, in units of the amplitude.
    stop_at_fold : end the family at its first fold in Omega (where the first internal
        resonance turns it), if it comes before the amplitude hi.
    amplitude : the observable whose maximum over the orbit is the amplitude, one of
        AMPLITUDES (module docstring).
    progress : optional callable(BranchPoint) after every point.

    Returns
    -------
    Backbone ; ``success`` when the family reached the amplitude hi (or, with
        ``stop_at_fold``, its first fold).

    Examples
    --------
    >>> res = backbone(ModelSpec("modal", N=2), Case.paper(), amplitude_range=(0, 0.3))
    >>> res.success, round(res.at_amplitudes()[-1]["Omega_ratio"], 3)
    (True, 1.001)
    """
    start = time.perf_counter()
    lo, hi, targets = check_arguments(
        spec, mode, amplitude_range, method, targets, amplitude, n_harmonics, amplitude_step
    )
    free = free_case(case)
    system, q_eq, omega_k, shape = _mode(spec, free, mode, method)
    key = f"{amplitude}_max"
    kinds = tuple(target_kind(a) for a in targets + (hi,))
    problem = _problem(system, q_eq, shape, method, n_harmonics, shooting)
    if method == "hb":
        problem.stability = False
    tested = _AmplitudeTests(problem, key, targets + (hi,))
    base = options or BACKBONE_OPTIONS
    if spec.model == "fem" and options is None:
        base = dataclasses.replace(base, residual_tol=FE_RESIDUAL_TOL)
    a0 = max(lo, START_AMPLITUDE * min(1.0, hi))
    y0, direction = _start(problem, method, q_eq, shape, a0)
    if options is None:
        base = stepped(base, amplitude_step, direction)
    run_options = dataclasses.replace(
        base, stop_on=kinds[-1:] + (("fold",) if stop_at_fold else ())
    )
    branch = continuation(tested, y0, omega_k, run_options, tangent=direction, progress=progress)
    if method == "hb" and stability and branch.points and spec.model == "modal":
        flow = _OrbitStability(problem, spec, free, shooting)
        branch.meta["stability_evaluations"] = fill_stability(flow, branch, STABILITY_STRIDE)
        complete_records(branch)
    end = branch.special_points[-1].kind if branch.special_points else ""
    reached = end == kinds[-1] or (stop_at_fold and end == "fold" and branch.success)
    message = (
        f"reached {key[:-4]} = {hi:g}"
        if end == kinds[-1]
        else f"stopped at the first fold, {key[:-4]} = "
        f"{branch.special_points[-1].record.get(key, math.nan):.6g}"
        if reached
        else f"did not reach {key[:-4]} = {hi:g}: {branch.message}"
    )
    meta = {
        "model": spec.to_dict(),
        "label": spec.label(),
        "case": free.to_dict(),
        "mode": mode,
        "method": method,
        "resolution": _resolution(spec, method, n_harmonics, problem),
        "stability": _stability_source(spec, method, stability),
        "amplitude": {
            "key": key,
            "range": [lo, hi],
            "start": a0,
            "targets": list(targets),
            "definition": f"max over the orbit of |{key[:-4]}| [rad]",
        },
    }
    return Backbone(
        branch, omega_k, reached, message, time.perf_counter() - start, meta, problem, run_options
    )


def stepped(options: ContinuationOptions, amplitude_step: float, direction) -> ContinuationOptions:
    """``options`` with the arclength steps of an amplitude step: along the mode's
    direction (unit tip rotation, ``direction`` in the unknowns and Omega) the arclength
    per unit amplitude is |direction / scale|, so ds_max is amplitude_step times that
    (the family's path per unit amplitude grows little with it), ds a third of it."""
    scale = unknown_scale(options, np.size(direction) - 1)
    ds_max = amplitude_step * float(np.linalg.norm(np.asarray(direction) / scale))
    return dataclasses.replace(
        options, ds=ds_max / 3.0, ds_max=ds_max, ds_min=min(options.ds_min, 1e-6 * ds_max)
    )


class _AmplitudeTests:
    """The autonomous problem with test functions A - a for the amplitudes a (the
    continuation locates and, for the last, stops at them); everything else is the
    problem's."""

    def __init__(self, problem, key: str, amplitudes: tuple):
        self._problem = problem
        self._key = key
        self._amplitudes = amplitudes

    def __getattr__(self, name):
        return getattr(self._problem, name)

    def test_functions(self, y, Omega: float) -> dict:
        value = self._problem.observable_maxima(y, Omega)[self._key]
        return {target_kind(a): value - a for a in self._amplitudes}


class _OrbitStability:
    """``stability_record(y, Omega)`` of harmonic-balance orbits for
    solvers.hb.fill_stability: the multipliers of one period of the Gauss-Legendre flow
    started at the orbit's state at tau = 0 (solvers.shooting_autonomous.FlowStability;
    Hill's method misses the modes above H Omega), of the model's time-integration form
    (the FE model's displacement form: its nodal DOFs of the mixed state)."""

    def __init__(self, problem, spec: ModelSpec, case: Case, shooting):
        system = spec.build(case)
        self._problem = problem
        self._n = getattr(system, "n_q", system.n_dof)
        self._flow = FlowStability(system, shooting or DEFAULT_SHOOTING)

    def stability_record(self, y, Omega: float) -> dict:
        """The record, or stable None with the reason when the flow fails there."""
        _, Q, V, _ = self._problem.states(y, Omega)
        try:
            return self._flow.record(Q[: self._n, 0], V[: self._n, 0], Omega)
        except NumericalFailure as err:
            log.warning("no stability at Omega=%.10g: %s", Omega, err)
            return {
                "multipliers": np.empty(0, dtype=complex),
                "exponents": np.empty(0, dtype=complex),
                "max_abs_multiplier": math.nan,
                "stable": None,
                "stability": f"unknown ({err})",
            }


def _stability_source(spec: ModelSpec, method: str, stability: bool) -> str:
    """How the points' multipliers were obtained (the ``stability`` entry of the meta)."""
    if spec.model == "fem":
        return FE_STABILITY
    if method == "shooting":
        return "the monodromy of the shooting flow, at every point"
    if not stability:
        return "not computed (stability=False)"
    return (
        f"the monodromy of one period of the Gauss-Legendre flow from the orbit, at "
        f"every {STABILITY_STRIDE}-th point and where it changes"
    )


def check_arguments(
    spec: ModelSpec,
    mode=1,
    amplitude_range=(0.0, 0.9),
    method: str = "hb",
    targets=(),
    amplitude: str = AMPLITUDE,
    n_harmonics: int = DEFAULT_HARMONICS,
    amplitude_step: float = AMPLITUDE_STEP,
) -> tuple:
    """The arguments of :func:`backbone` checked before anything is built (BadInput naming
    the one out of range); returns (lo, hi, the targets below hi, sorted)."""
    check_integer("n_harmonics", n_harmonics, 1, 200)
    check_number("amplitude_step", amplitude_step, 0.0, 1.0, low_open=True)
    if method not in METHODS:
        raise BadInput(f"method must be one of {METHODS}, got {method!r}")
    if amplitude not in AMPLITUDES:
        raise BadInput(f"amplitude must be one of {AMPLITUDES}, got {amplitude!r}")
    if amplitude == RECOVERED_AMPLITUDE and (spec.model, method) != ("modal", "hb"):
        raise BadInput(
            f"amplitude {RECOVERED_AMPLITUDE} is the modal model's by harmonic "
            f"balance; the {spec.model} model by {method} has {AMPLITUDE}"
        )
    if method == "shooting" and spec.model != "modal":
        raise BadInput(
            "method shooting is available for the modal model only (the FE "
            "model's stiff axial and shear modes make its implicit steps "
            "costly); use hb"
        )
    if (
        isinstance(mode, bool)
        or not isinstance(mode, (int, np.integer))
        or mode < 1
        or (spec.model == "modal" and mode > spec.N)
    ):
        top = spec.N if spec.model == "modal" else "n_dof"
        raise BadInput(f"mode must be an integer in [1, {top}], got {mode!r}")
    try:
        lo, hi = (float(v) for v in amplitude_range)
    except (TypeError, ValueError):
        raise BadInput(
            f"amplitude_range must be two numbers (lo, hi), got {amplitude_range!r}"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise BadInput(
            f"amplitude_range must satisfy 0 <= lo < hi (finite), got {amplitude_range!r}"
        )
    targets = tuple(sorted(float(a) for a in targets))
    if any(not lo < a < hi for a in targets):
        raise BadInput(
            f"targets must lie inside the amplitude range ({lo:g}, {hi:g}), got {targets!r}"
        )
    return lo, hi, tuple(a for a in targets if a != hi)


def _mode(spec: ModelSpec, case: Case, mode: int, method: str):
    """(system, equilibrium, omega_k, shape): the model (harmonic-balance form for hb),
    its static equilibrium, the k-th linear frequency about it and the mode shape in the
    model's unknowns, scaled to a unit tip rotation."""
    system = spec.build(case, harmonic_balance=method == "hb")
    if spec.model == "modal":
        q_eq = np.zeros(system.n_dof)
        omega_k = float(system.natural_frequencies()[mode - 1])
        shape = system.mode_shape(mode - 1)
    else:
        from fem.modes import natural_modes
        from fem.statics import static_equilibrium

        q_eq = static_equilibrium(system)
        omegas, shapes = natural_modes(system, mode, q_static=q_eq)
        omega_k, shape = float(omegas[mode - 1]), shapes[:, mode - 1]
    psi = list(system.observables).index(
        next(ob for ob in system.observables if ob.name == AMPLITUDE)
    )
    delta = 1e-6
    slope = (
        system.observe(q_eq + delta * shape)[psi] - system.observe(q_eq - delta * shape)[psi]
    ) / (2 * delta)
    return system, q_eq, omega_k, shape / slope


def _problem(system, q_eq, shape, method: str, n_harmonics: int, shooting):
    """The autonomous periodic-orbit problem, the phase section along the mass-weighted
    mode."""
    zero = np.zeros_like(q_eq)
    mass = system.jacobians(q_eq, zero, zero, 0.0)[2]
    c = np.asarray(mass @ shape).ravel()
    if method == "hb":
        return AutonomousHarmonicBalance(system, n_harmonics, c, reference=q_eq)
    return AutonomousShootingProblem(
        system, c, reference=q_eq, options=shooting or DEFAULT_SHOOTING
    )


def _start(problem, method: str, q_eq, shape, a0: float):
    """(unknowns, direction) of the first orbit: the linear mode at amplitude a0 (a
    turning point at tau = 0, so that the phase condition holds), and the direction of
    the mode's amplitude (the first orbit is corrected on the hyperplane normal to it)."""
    if method == "hb":
        m = problem.hb.basis.m
        X, dX = np.zeros((m, q_eq.size)), np.zeros((m, q_eq.size))
        X[0], X[1], dX[1] = q_eq, a0 * shape, shape
        return problem.guess(X), np.append(problem.guess(dX), 0.0)
    zero = np.zeros_like(q_eq)
    return problem.guess(q_eq + a0 * shape, zero), np.append(problem.guess(shape, zero), 0.0)


def _resolution(spec: ModelSpec, method: str, n_harmonics: int, problem) -> dict:
    out = {
        "label": spec.label(),
        **spec.to_dict(),
        "method": method,
        "n_unknowns": problem.n_unknowns,
    }
    if method == "hb":
        out.update(
            n_harmonics=n_harmonics,
            n_samples=problem.hb.basis.N,
            wrapped_p=P_WRAPPED,
            symmetric=problem.hb.symmetric,
        )
    else:
        out.update(steps_per_period=problem.options.steps_per_period, stages=problem.options.stages)
    return out


__all__ = [
    "AMPLITUDES",
    "BACKBONE_OPTIONS",
    "Backbone",
    "DEFAULT_HARMONICS",
    "DEFAULT_SHOOTING",
    "METHODS",
    "START_AMPLITUDE",
    "backbone",
    "check_arguments",
    "free_case",
    "target_kind",
]
