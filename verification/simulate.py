"""Steady-state response by direct time integration, for either model.

The parametric response is subharmonic: its period is 2 forcing periods (4 pi / Omega,
SPEC section 5). Maxima are taken over the last response period.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from solvers.time import TimeOptions, integrate

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SimulationOptions:
    """periods : forcing periods to integrate (>= 2, even numbers recommended);
    steps_per_period : fixed steps per forcing period (Newmark family) or output samples
    per period (dop853); integrator : "newmark", "generalized-alpha" or "dop853";
    rho_inf : generalized-alpha dissipation; w_tip0 : initial first-mode tip deflection."""

    periods: int = 1500
    steps_per_period: int = 100
    integrator: str = "newmark"
    rho_inf: float = 0.9
    w_tip0: float = 0.01

    def __post_init__(self):
        if isinstance(self.periods, bool) or not isinstance(self.periods, int) or self.periods < 2:
            raise ValueError(f"periods must be an integer >= 2, got {self.periods!r}")
        if isinstance(self.steps_per_period, bool) or not isinstance(self.steps_per_period, int) \
                or not 4 <= self.steps_per_period <= 100000:
            raise ValueError(f"steps_per_period must be an integer in [4, 100000], got "
                             f"{self.steps_per_period!r}")
        TimeOptions(method=self.integrator, rho_inf=self.rho_inf)   # validates both


def tip_maxima(system, q: np.ndarray) -> dict:
    """Maxima of |w_tip|, u_tip (shortening) and |psi_tip| over the samples q (n_dof, n_t)."""
    u, w, psi = system.tip(q)
    out = {"w_tip_max": float(np.max(np.abs(w))), "u_tip_max": float(np.max(u)),
           "psi_tip_max": float(np.max(np.abs(psi)))}
    if hasattr(system, "theta_tip"):
        out["theta_minus_psi_max"] = float(np.max(np.abs(system.theta_tip(q) - psi)))
    return out


def steady_response(system, options: SimulationOptions | None = None, q0=None, v0=None,
                    progress=None) -> dict:
    """Integrate ``options.periods`` forcing periods and report the last response period.

    Starts from ``system.initial_state(w_tip0)`` unless (q0, v0) are given (for example the
    final state of a run at a nearby Omega). Returns tip maxima, the periodicity defect
    (the state change over the last response period: small at a periodic steady state),
    the stored last response period, the final state and the integration counters.
    """
    options = options or SimulationOptions()
    T = system.forcing_period
    if q0 is None:
        q0, v0 = system.initial_state(options.w_tip0)
    tau1 = options.periods * T
    hist = integrate(system, q0, v0, 0.0, tau1,
                     TimeOptions(method=options.integrator, dt=T / options.steps_per_period,
                                 rho_inf=options.rho_inf),
                     store_from=tau1 - 2.0 * T, progress=progress)
    result = {"success": hist.success, "message": hist.message, **hist.counters()}
    if not hist.success or hist.tau.size < 2 or hist.tau[-1] < tau1 * (1 - 1e-12):
        result["success"] = False
        log.warning("simulation stopped early: %s", hist.message)
        return result
    scale = max(1.0, float(np.max(np.abs(hist.q))))
    defect = float(np.max(np.abs(hist.q[:, -1] - hist.q[:, 0]))) / scale
    result.update(tip_maxima(system, hist.q))
    u, w, psi = system.tip(hist.q)
    result.update(periodicity_defect=defect, tau=hist.tau, u_tip=u, w_tip=w, psi_tip=psi,
                  q_final=hist.q[:, -1], v_final=hist.v[:, -1], q_last_period=hist.q)
    return result
