"""Steady-state response by direct time integration, for either model.

The parametric response is subharmonic: its period is 2 forcing periods (4 pi / Omega,
the quantities of the report). Maxima are taken over the last response period.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from physics.errors import BadInput
from solvers.peaks import periodic_peak
from solvers.time import TimeOptions, integrate
from analysis.models import initial_state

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
            raise BadInput(f"periods must be an integer >= 2, got {self.periods!r}")
        if isinstance(self.steps_per_period, bool) or not isinstance(self.steps_per_period, int) \
                or not 4 <= self.steps_per_period <= 100000:
            raise BadInput(f"steps_per_period must be an integer in [4, 100000], got "
                             f"{self.steps_per_period!r}")
        TimeOptions(method=self.integrator, rho_inf=self.rho_inf)   # validates both


#: The amplitudes of the tip response (keys of :func:`tip_maxima` and of the maxima of the
#: models' observables that the periodic-orbit problems record).
AMPLITUDES = ("w_tip_max", "psi_tip_max", "u_tip_max")


def tip_maxima(system, q: np.ndarray) -> dict:
    """Maxima of |w_tip|, u_tip (shortening) and |psi_tip| over one response period sampled
    at q (n_dof, n_t), last sample = first, each refined by a parabola (solvers.peaks)."""
    u, w, psi = system.tip(q)
    out = {"w_tip_max": periodic_peak(np.abs(w)), "u_tip_max": periodic_peak(u),
           "psi_tip_max": periodic_peak(np.abs(psi))}
    if hasattr(system, "theta_tip"):
        out["theta_minus_psi_max"] = float(np.max(np.abs(system.theta_tip(q) - psi)))
    return out


def steady_response(system, options: SimulationOptions | None = None, q0=None, v0=None,
                    progress=None, a0=None) -> dict:
    """Integrate ``options.periods`` forcing periods and report the last response period.

    Parameters
    ----------
    system : MechanicalSystem (ModalBeam or FEBeam) at the case's Omega and a_x.
    options : periods, steps per period, integrator (default SimulationOptions()).
    q0, v0 : the initial state; default
        ``analysis.models.initial_state(system, options.w_tip0)``, or for example the
        final state of a run at a nearby Omega.
    progress : optional callable of the integrator's progress.
    a0 : the initial acceleration (``a_final`` of that run), computed when None.

    Returns
    -------
    dict : "success", "message", the tip maxima ("w_tip_max", "u_tip_max",
        "psi_tip_max"), "periodicity_defect" (the state change over the last response
        period, small at a periodic steady state), the last response period ("tau",
        "u_tip", "w_tip", "psi_tip", "q_last_period"), the final state ("q_final",
        "v_final", "a_final") and the integration counters.
    """
    options = options or SimulationOptions()
    T = system.forcing_period
    if q0 is None:
        q0, v0 = initial_state(system, options.w_tip0)
    tau1 = options.periods * T
    hist = integrate(system, q0, v0, 0.0, tau1,
                     TimeOptions(method=options.integrator, dt=T / options.steps_per_period,
                                 rho_inf=options.rho_inf),
                     store_from=tau1 - 2.0 * T, progress=progress, a0=a0)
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
                  q_final=hist.q[:, -1], v_final=hist.v[:, -1], a_final=hist.a_final,
                  q_last_period=hist.q)
    return result


@dataclass(frozen=True)
class SweepOptions:
    """Steady responses carried up in Omega along the stable branch.

    The first frequency starts from a small first-mode perturbation (inside the tongue);
    each next frequency, ``Omega_step`` higher, starts from the final state of the previous
    one and runs ``carry_periods`` (``settle_periods`` at the reported frequencies).

    ``refine_steps_per_period``: at each reported frequency the steady state is also
    integrated ``refine_periods`` further with this finer step, from the coarse final
    state, and reported under "refined". Why: the orbits attract weakly (|mu| ~ 0.97 per
    response period), so a fixed-step integrator's steady state sits ~30 per-period
    defects from the true orbit, while starting next to its own orbit the finer run needs
    only ~100 response periods to forget the coarse one (0.97^100 ~ 0.05)."""

    first_periods: int = 1500
    carry_periods: int = 60
    settle_periods: int = 400
    Omega_step: float = 0.01
    steps_per_period: int = 100
    w_tip0: float = 0.01
    refine_steps_per_period: int | None = None
    refine_periods: int = 200


def steady_sweep(spec, case, report_Omegas, options: SweepOptions | None = None) -> list:
    """Steady responses of ``spec`` at ``report_Omegas`` (increasing; the first is the
    start, inside the instability tongue), carrying the state up in Omega."""
    options = options or SweepOptions()
    method, rho_inf = spec.default_integrator
    report_Omegas = sorted(report_Omegas)
    grid = [report_Omegas[0]]
    while grid[-1] < report_Omegas[-1] - 1e-12:
        nxt = min(grid[-1] + options.Omega_step, report_Omegas[-1])
        grid += [r for r in report_Omegas if grid[-1] < r < nxt] + [nxt]
    state, results = {}, []
    for Omega in grid:
        reported = any(abs(Omega - r) < 1e-12 for r in report_Omegas)
        periods = (options.first_periods if not state
                   else options.settle_periods if reported else options.carry_periods)
        sim = SimulationOptions(periods=periods, steps_per_period=options.steps_per_period,
                                integrator=method, rho_inf=rho_inf, w_tip0=options.w_tip0)
        res = steady_response(spec.build(case.replace(Omega=float(Omega))), sim, **state)
        if not res["success"]:
            results.append({"Omega": float(Omega), **res})
            break
        state = {"q0": res["q_final"], "v0": res["v_final"], "a0": res["a_final"]}
        if reported:
            if options.refine_steps_per_period:
                res["refined"] = _refined(spec, case, Omega, method, rho_inf, options, state)
            results.append({"Omega": float(Omega), **res})
    return results


def _refined(spec, case, Omega, method, rho_inf, options: SweepOptions, state) -> dict:
    """The tip maxima of the finer run of :class:`SweepOptions` from ``state``."""
    sim = SimulationOptions(periods=options.refine_periods,
                            steps_per_period=options.refine_steps_per_period,
                            integrator=method, rho_inf=rho_inf, w_tip0=options.w_tip0)
    res = steady_response(spec.build(case.replace(Omega=float(Omega))), sim, **state)
    keep = ("w_tip_max", "u_tip_max", "psi_tip_max", "periodicity_defect", "success",
            "message", "wall_time")
    return {"steps_per_period": options.refine_steps_per_period,
            "periods": options.refine_periods, **{k: res[k] for k in keep if k in res}}
