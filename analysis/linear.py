"""Linear analysis about the static equilibrium: natural frequencies, the linear forced
response, and the Floquet analysis of the linearised, damped, parametrically excited
system (the principal instability tongue near Omega = 2 omega_1 and its threshold).

Linearised about psi = 0 the modal model is M0 q'' + C0 q' + K(tau) q = 0 with
K(tau) = K0 - Gamma_eff(tau) G and Gamma_eff = Gamma - a_x sin(Omega tau) (Eq. 10): a damped
multi-mode Mathieu system. The straight solution loses stability where a Floquet multiplier
leaves the unit circle through -1 (period doubling): det(Phi(T) + I) changes sign there,
which is the smooth test function used for every root here. The tongue needs the straight
beam to be a solution (``Case.straight``: the weight along the axis, no transverse base
motion).

Forced (a transverse body acceleration, physics.case Eq. B1) the beam has no trivial
solution; linearised about its static equilibrium q_s, with the forcing of amplitude F,

    M q'' + C q' + K (q - q_s) = F sin(Omega tau),   q = q_s + Im(X e^{i Omega tau}),
    X = (K - Omega^2 M + i Omega C)^{-1} F,                                      (L1)

the small-amplitude limit of the primary resonance (:func:`linear_forced_response`).
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.sparse
import scipy.sparse.linalg

from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput, ConvergenceFailure, NoSolution
from solvers.floquet import ParametricStiffness, monodromy_linear
from solvers.peaks import parabolic_minimum

log = logging.getLogger(__name__)


def natural_frequencies(spec: ModelSpec, case: Case, n_modes: int = 3) -> np.ndarray:
    """Natural frequencies of either model about its static equilibrium under the weight
    (straight upright or hanging, sagged horizontal or inclined).

    Parameters
    ----------
    spec : which model and resolution.
    case : the case (a_x and a_z are ignored: free vibration; gravity follows
        ``case.gravity`` and ``case.gravity_angle``).
    n_modes : how many, an integer >= 1 (at most N for the modal model).

    Returns
    -------
    omega : ndarray (n_modes,), omega_1..omega_n in the time unit T0 of Eq. (9).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1:
        raise BadInput(f"n_modes must be an integer >= 1, got {n_modes!r}")
    if spec.model == "modal" and n_modes > spec.N:
        raise BadInput(f"n_modes must be <= N = {spec.N} for the modal model, got {n_modes}")
    return system_frequencies(spec.build(case.replace(a_x=0.0, a_z=0.0)), n_modes)


def system_frequencies(system, n_modes: int = 1) -> np.ndarray:
    """omega_1..omega_n of a built model (ModalBeam or FEBeam) about its static
    equilibrium, the base motion ignored."""
    if hasattr(system, "natural_frequencies"):
        return system.natural_frequencies()[:n_modes]
    from fem.modes import natural_frequencies as fe_frequencies

    return fe_frequencies(system.with_params(a_x=0.0, a_z=0.0), n_modes)


def linear_forced_response(system, Omega: float | None = None, q_static=None) -> np.ndarray:
    """The complex amplitude X (n_dof,) of Eq. (L1): the response of ``system`` linearised
    about its static equilibrium to its base motion at ``Omega`` (default the case's).

    Parameters
    ----------
    system : a MechanicalSystem with ``static_equilibrium()`` and ``with_params``
        (ModalBeam, FEBeam in either form).
    Omega : the excitation frequency.
    q_static : the static equilibrium when known (default ``system.static_equilibrium()``).

    Returns
    -------
    X : complex ndarray (n_dof,); q(tau) = q_s + Re(X) sin(Omega tau) + Im(X) cos(Omega tau).

    The forcing F is read off the residual, r(q_s, 0, 0, tau) = r_free(q_s) - F sin(Omega
    tau) with r_free that of the system without base motion, at Omega tau = pi / 2; K, C,
    M are the exact Jacobians there. Its parametric part (a_x on a straight beam, which
    forces nothing linearly) is left out with the rest of the nonlinearity.
    """
    Omega = system.params.Omega if Omega is None else float(Omega)
    system = system.with_params(Omega=Omega)
    free = system.with_params(a_x=0.0, a_z=0.0)
    q_s = free.static_equilibrium() if q_static is None else np.asarray(q_static, dtype=float)
    zero = np.zeros(system.n_dof)
    F = free.residual(q_s, zero, zero, 0.0) - system.residual(
        q_s, zero, zero, 0.5 * math.pi / Omega
    )
    K, C, M = free.jacobians(q_s, zero, zero, 0.0)
    D = K - Omega**2 * M + 1j * Omega * C
    if scipy.sparse.issparse(D):
        return scipy.sparse.linalg.spsolve(D.tocsc(), F.astype(complex))
    return np.linalg.solve(D, F.astype(complex))


def monodromy(model, case: Case, n_steps: int = 256) -> np.ndarray:
    """Monodromy matrix over one forcing period of the linearisation about q = 0
    (solvers.floquet.monodromy_linear: Magnus exponentials with Richardson extrapolation).

    K(tau) = K0 + a_x sin(Omega tau) G, since dK/dGamma_eff = -G and
    Gamma_eff = Gamma_g - a_x sin(Omega tau).
    """
    require_straight(case)
    M0, C0, K0, G = _mathieu_matrices(model)
    return monodromy_linear(
        M0,
        C0,
        ParametricStiffness(K0, case.a_x * G, case.Omega),
        case.forcing_period,
        n_steps=n_steps,
    ).monodromy


@functools.lru_cache(maxsize=8)
def _mathieu_matrices(model):
    """(M0, C0, K0, G) of ``model`` linearised about q = 0: they depend on neither a_x
    nor Omega, so the threshold's and the tongue's PD tests share them."""
    M0, C0, K0 = model.with_params(a_x=0.0).linear_matrices(0.0)
    unit = model.with_params(a_x=1.0)
    G = -(unit.linear_matrices(0.5 * math.pi / unit.params.Omega)[2] - K0)
    return M0, C0, K0, G


def require_straight(case: Case) -> None:
    """BadInput unless the straight beam solves ``case`` (``Case.straight``): the tongue
    and the threshold are the instability of that solution."""
    if not case.straight:
        raise BadInput(
            f"the instability threshold and tongue are those of the straight beam, "
            f"which needs no transverse body acceleration (a_z = 0 and the weight "
            f"along the axis, gravity_angle 0 or pi); got a_z = {case.a_z!r}, "
            f"gravity_angle = {case.gravity_angle!r}"
        )


def pd_test(model, case: Case, n_steps: int = 256) -> float:
    """det(Phi(T) + I): positive outside the tongue, negative inside."""
    return float(np.linalg.det(monodromy(model, case, n_steps) + np.eye(2 * model.n_dof)))


@dataclass(frozen=True)
class Tongue:
    """Edges of the principal instability tongue at one a_x (period-doubling points)."""

    a_x: float
    Omega_low: float
    Omega_high: float


def tongue_edges(
    model, case: Case, omega_1: float | None = None, n_steps: int = 256, xtol: float = 1e-12
) -> Tongue:
    """The edges of the principal instability tongue at ``case.a_x``: the two Omega where
    the straight solution loses and regains stability (period-doubling points).

    Parameters
    ----------
    model : the model (its linearisation about q = 0 is used, Floquet by Magnus steps).
    case : the case; its a_x sets the level, its Omega is ignored.
    omega_1 : the first natural frequency (computed from ``model`` when None).
    n_steps : Magnus steps per forcing period.
    xtol : tolerance of the edges in Omega.

    Returns
    -------
    Tongue : a_x, Omega_low, Omega_high.

    Raises
    ------
    ValueError
        when a_x is below the instability threshold (no tongue).
    """
    omega_1 = omega_1 or model.natural_frequencies()[0]
    # cached: Brent evaluates the bracket ends again, already known from the search
    f = functools.lru_cache(maxsize=None)(
        lambda Om: pd_test(model, case.replace(Omega=Om), n_steps)
    )
    centre, f_centre = _inside_tongue(f, omega_1)
    if f_centre >= 0:
        raise NoSolution(
            f"a_x = {case.a_x:.6g} is below the instability threshold: the straight "
            "solution is stable at every Omega near 2 omega_1"
        )
    width = 0.02 * omega_1
    lo = centre - width
    while f(lo) < 0:
        lo -= width
    hi = centre + width
    while f(hi) < 0:
        hi += width
    return Tongue(
        case.a_x,
        scipy.optimize.brentq(f, lo, centre, xtol=xtol),
        scipy.optimize.brentq(f, centre, hi, xtol=xtol),
    )


def _inside_tongue(f, omega_1):
    """(Omega, f there) inside the tongue: 2 omega_1 when the test function ``f`` is
    negative there (the tongue's tip lies within 1e-4 of it for the paper's case), else
    the minimiser of ``f`` near it."""
    f_2w = f(2.0 * omega_1)
    if f_2w < 0:
        return 2.0 * omega_1, f_2w
    res = scipy.optimize.minimize_scalar(
        f, bounds=(1.9 * omega_1, 2.1 * omega_1), method="bounded", options={"xatol": 1e-9}
    )
    return float(res.x), float(res.fun)


#: The threshold's tolerances. CRITICAL_RTOL: of the critical a_x at one Omega (secant).
#: The critical a_x is quadratic about its minimum (at 0.20 g, N = 6, a_x''/a_x = 2800),
#: so its 1e-12 noise resolves the minimum's Omega to ~2e-8 only: the minimisation stops
#: when the vertex is within THRESHOLD_OMEGA_RTOL of the best point and the three Omegas
#: span less than THRESHOLD_SPAN (a distant point biases the vertex by the cubic term);
#: below NOISE_SPAN a non-convex parabola is the noise, and the best point is the result.
CRITICAL_RTOL = 1e-12
THRESHOLD_OMEGA_RTOL = 1e-8
THRESHOLD_SPAN = 1e-5
NOISE_SPAN = 1e-6
#: Relative spacing of the first three Omegas about 2 omega_1, and the most parabolic steps
THRESHOLD_SPACING = 5e-4
THRESHOLD_MAX_STEPS = 50


def _critical_a_x(model, case, Omega, n_steps, a_hi, guess=None):
    """The a_x where the straight solution loses stability at Omega (a_hi when it does
    not below it): the secant method on the PD test from ``guess`` (a prediction from the
    neighbouring Omegas), or Brent in (1e-9, a_hi) without one or when the secant fails."""
    f = lambda ax: pd_test(model, case.replace(a_x=ax, Omega=Omega), n_steps)  # noqa: E731
    if guess is not None:
        sol = scipy.optimize.root_scalar(
            f,
            x0=guess,
            x1=guess * (1.0 + 1e-6),
            method="secant",
            xtol=CRITICAL_RTOL * guess,
            rtol=CRITICAL_RTOL,
        )
        if sol.converged and 0.0 < sol.root < a_hi:
            return float(sol.root)
    if f(a_hi) > 0:
        return a_hi
    return scipy.optimize.brentq(f, 1e-9, a_hi, xtol=1e-13)


def threshold(model, case: Case, n_steps: int = 256) -> dict:
    """The instability threshold: the minimum over Omega of the a_x at which the straight
    solution becomes unstable (the tip of the principal tongue, near Omega = 2 omega_1).

    The critical a_x(Omega) is smooth and convex about its minimum. It is minimised by
    successive parabolic interpolation (solvers.peaks.parabolic_minimum) from three Omegas
    about 2 omega_1, each new critical a_x found by the secant method from the parabola's
    prediction: about 37 PD tests instead of 104 for Brent's bounded minimisation, the
    same threshold to 2e-12 at N = 6 to 20.

    Parameters
    ----------
    model : the model (linear Floquet analysis about q = 0).
    case : the case (its a_x and Omega are ignored).
    n_steps : Magnus steps per forcing period (128 reproduce 512 steps to 1e-9).

    Returns
    -------
    dict : "a_x", "level_g_rms" (a_x / (sqrt(2) Gamma)), "Omega", "Omega_over_omega_1",
        "omega_1", "n_steps".

    Raises
    ------
    ArithmeticError
        when the critical a_x is not convex about the current Omegas (above its noise),
        its minimum leaves 1.95-2.05 omega_1, or THRESHOLD_MAX_STEPS steps do not converge.
    """
    require_straight(case)
    omega_1 = model.natural_frequencies()[0]
    a_hi = 4.0 * case.Gamma
    x = [2.0 * omega_1 * (1.0 + k * THRESHOLD_SPACING) for k in (-1, 0, 1)]
    y = []
    for Omega in x:
        y.append(_critical_a_x(model, case, Omega, n_steps, a_hi, y[-1] if y else None))
    try:
        Omega, a_x = parabolic_minimum(
            lambda Om, guess: _critical_a_x(model, case, Om, n_steps, a_hi, guess),
            x,
            y,
            (1.95 * omega_1, 2.05 * omega_1),
            THRESHOLD_OMEGA_RTOL * x[1],
            THRESHOLD_SPAN * x[1],
            NOISE_SPAN * x[1],
            THRESHOLD_MAX_STEPS,
        )
    except ArithmeticError as err:
        raise ConvergenceFailure(f"threshold: the critical a_x about 2 omega_1: {err}") from err
    return {
        "a_x": a_x,
        "level_g_rms": a_x / (math.sqrt(2.0) * case.Gamma),
        "Omega": Omega,
        "Omega_over_omega_1": Omega / omega_1,
        "omega_1": float(omega_1),
        "n_steps": n_steps,
    }
