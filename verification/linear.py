"""Linear analysis about the straight equilibrium: natural frequencies, and the Floquet
analysis of the linearised, damped, parametrically excited system (the principal
instability tongue near Omega = 2 omega_1 and its threshold).

Linearised about psi = 0 the modal model is M0 q'' + C0 q' + K(tau) q = 0 with
K(tau) = K0 - Gamma_eff(tau) G and Gamma_eff = Gamma - a_x sin(Omega tau) (Eq. 10): a damped
multi-mode Mathieu system. The straight solution loses stability where a Floquet multiplier
leaves the unit circle through -1 (period doubling): det(Phi(T) + I) changes sign there,
which is the smooth test function used for every root here.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from solvers.floquet import monodromy_linear

from physics.case import Case
from verification.models import ModelSpec

log = logging.getLogger(__name__)


def natural_frequencies(spec: ModelSpec, case: Case, n_modes: int = 3) -> np.ndarray:
    """Natural frequencies of either model about its gravity-loaded straight equilibrium.

    Parameters
    ----------
    spec : which model and resolution.
    case : the case (a_x is ignored: free vibration; gravity follows ``case.gravity``).
    n_modes : how many, an integer >= 1 (at most N for the modal model).

    Returns
    -------
    omega : ndarray (n_modes,), omega_1..omega_n in the time unit T0 of Eq. (9).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1:
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    model = spec.build(case.replace(a_x=0.0))
    if spec.model == "modal":
        if n_modes > spec.N:
            raise ValueError(f"n_modes must be <= N = {spec.N} for the modal model, got {n_modes}")
        return model.natural_frequencies()[:n_modes]
    from fem.modes import natural_frequencies as fe_frequencies
    return fe_frequencies(model, n_modes)


def monodromy(model, case: Case, n_steps: int = 256) -> np.ndarray:
    """Monodromy matrix over one forcing period of the linearisation about q = 0
    (solvers.floquet.monodromy_linear: Magnus exponentials with Richardson extrapolation).

    K(tau) = K0 + a_x sin(Omega tau) G, since dK/dGamma_eff = -G and
    Gamma_eff = Gamma_g - a_x sin(Omega tau).
    """
    m = model.with_params(**{k: getattr(case, k) for k in ("a_x", "Omega")})
    M0, C0, K0 = m.linear_matrices(0.0)
    G = -(m.with_params(a_x=1.0).linear_matrices(0.5 * math.pi / case.Omega)[2] - K0)

    def K_of_tau(tau):
        return K0 + case.a_x * math.sin(case.Omega * tau) * G
    return monodromy_linear(M0, C0, K_of_tau, case.forcing_period, n_steps=n_steps).monodromy


def pd_test(model, case: Case, n_steps: int = 256) -> float:
    """det(Phi(T) + I): positive outside the tongue, negative inside."""
    return float(np.linalg.det(monodromy(model, case, n_steps) + np.eye(2 * model.n_dof)))


@dataclass(frozen=True)
class Tongue:
    """Edges of the principal instability tongue at one a_x (period-doubling points)."""

    a_x: float
    Omega_low: float
    Omega_high: float


def tongue_edges(model, case: Case, omega_1: float | None = None, n_steps: int = 256,
                 xtol: float = 1e-12) -> Tongue:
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
    f = lambda Om: pd_test(model, case.replace(Omega=Om), n_steps)  # noqa: E731
    centre = _tongue_centre(model, case, omega_1, n_steps)
    if f(centre) >= 0:
        raise ValueError(f"a_x = {case.a_x:.6g} is below the instability threshold: the straight "
                         "solution is stable at every Omega near 2 omega_1")
    width = 0.02 * omega_1
    lo = centre - width
    while f(lo) < 0:
        lo -= width
    hi = centre + width
    while f(hi) < 0:
        hi += width
    return Tongue(case.a_x, scipy.optimize.brentq(f, lo, centre, xtol=xtol),
                  scipy.optimize.brentq(f, centre, hi, xtol=xtol))


def _tongue_centre(model, case, omega_1, n_steps):
    """Omega near 2 omega_1 where the test function is most negative."""
    res = scipy.optimize.minimize_scalar(
        lambda Om: pd_test(model, case.replace(Omega=Om), n_steps),
        bounds=(1.9 * omega_1, 2.1 * omega_1), method="bounded", options={"xatol": 1e-9})
    return float(res.x)


#: Relative half-width of the bracket of the critical a_x around the previous one.
CRITICAL_BRACKET = 0.02


def _critical_a_x(model, case, Omega, n_steps, a_hi, guess=None):
    """The a_x where the straight solution loses stability at Omega (a_hi when it does
    not below it): Brent on the PD test, in a bracket of CRITICAL_BRACKET around ``guess``
    (the previous Omega's; the minimiser's trial Omegas are close: 104 PD tests instead
    of 151 at N = 12) or in (1e-9, a_hi)."""
    f = lambda ax: pd_test(model, case.replace(a_x=ax, Omega=Omega), n_steps)  # noqa: E731
    if guess is not None:
        lo, hi = guess * (1.0 - CRITICAL_BRACKET), min(guess * (1.0 + CRITICAL_BRACKET), a_hi)
        if f(lo) > 0 > f(hi):
            return scipy.optimize.brentq(f, lo, hi, xtol=1e-13)
    if f(a_hi) > 0:
        return a_hi
    return scipy.optimize.brentq(f, 1e-9, a_hi, xtol=1e-13)


def threshold(model, case: Case, n_steps: int = 256) -> dict:
    """The instability threshold: the minimum over Omega of the a_x at which the straight
    solution becomes unstable (the tip of the principal tongue, near Omega = 2 omega_1).

    Parameters
    ----------
    model : the model (linear Floquet analysis about q = 0).
    case : the case (its a_x and Omega are ignored).
    n_steps : Magnus steps per forcing period (128 reproduce 512 steps to 1e-9).

    Returns
    -------
    dict : "a_x", "level_g_rms" (a_x / (sqrt(2) Gamma)), "Omega", "Omega_over_omega_1",
        "omega_1", "n_steps".
    """
    omega_1 = model.natural_frequencies()[0]
    a_hi = 4.0 * case.Gamma
    last = []                        # the previous critical a_x brackets the next one

    def critical(Omega):
        a_x = _critical_a_x(model, case, Omega, n_steps, a_hi, last[-1] if last else None)
        if a_x < a_hi:
            last.append(a_x)
        return a_x
    res = scipy.optimize.minimize_scalar(critical, bounds=(1.95 * omega_1, 2.05 * omega_1),
                                         method="bounded", options={"xatol": 1e-8})
    a_x = float(res.fun)
    return {"a_x": a_x, "level_g_rms": a_x / (math.sqrt(2.0) * case.Gamma),
            "Omega": float(res.x), "Omega_over_omega_1": float(res.x) / omega_1,
            "omega_1": float(omega_1), "n_steps": n_steps}
