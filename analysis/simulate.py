"""Steady-state response by direct time integration, for either model.

The parametric response is subharmonic: its period is 2 forcing periods (4 pi / Omega,
the quantities of the report). Maxima are taken over the last response period.

The module is long because a steady response, its time-step error estimate and the sweeps of
both share one integration driver and its options.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from analysis.models import initial_state
from physics.errors import BadInput
from solvers.peaks import periodic_peak
from solvers.time import ORDER, TimeOptions, integrate

log = logging.getLogger(__name__)


#: The amplitudes of the tip response (keys of :func:`tip_maxima` and of the maxima of the
#: models' observables that the periodic-orbit problems record); their time-step errors
#: are estimated.
AMPLITUDES = ("w_tip_max", "psi_tip_max", "u_tip_max")
#: Tip maxima below this (in L or rad) are the remnants of a decayed response: their
#: relative time-step errors are taken against it rather than against themselves.
RESPONSE_FLOOR = 1e-3
#: Step refinements of ``rtol`` before it gives up; the next step count is chosen from
#: the observed error and the order, with the margin STEP_MARGIN, and grows at most
#: MAX_STEP_GROWTH times per refinement (a run that has not settled yet overstates its
#: step error; the refined runs continue its settling).
MAX_REFINEMENTS = 4
STEP_MARGIN = 1.1
MAX_STEP_GROWTH = 4.0
MAX_STEPS_PER_PERIOD = 100000


@dataclass(frozen=True)
class SimulationOptions:
    """periods : forcing periods to integrate (>= 2, even numbers recommended);
    steps_per_period : fixed steps per forcing period (Newmark family) or output samples
    per period (dop853); integrator : "newmark", "generalized-alpha" or "dop853";
    rho_inf : generalized-alpha dissipation; w_tip0 : initial first-mode tip deflection;
    error_check : also integrate at half the step, from the final state, to estimate the
    time-step error of the tip maxima (:func:`steady_response`; fixed-step schemes);
    check_periods : forcing periods of each such check run (default: a third of
    ``periods``, at least 2); rtol : choose the step so that the estimated relative
    time-step error of every tip maximum is at most rtol, in (0, 1) (implies
    error_check; steps_per_period is then the first step tried); compiled : use the
    model's compiled step loop when it has one (solvers.time.compiled)."""

    periods: int = 1500
    steps_per_period: int = 100
    integrator: str = "newmark"
    rho_inf: float = 0.9
    w_tip0: float = 0.01
    error_check: bool = False
    check_periods: int | None = None
    rtol: float | None = None
    compiled: bool = True

    def __post_init__(self):
        _check_count("periods", self.periods, 2)
        _check_count("steps_per_period", self.steps_per_period, 4, MAX_STEPS_PER_PERIOD)
        TimeOptions(method=self.integrator, rho_inf=self.rho_inf)  # validates both
        if self.check_periods is not None:
            _check_count("check_periods", self.check_periods, 2)
        if self.rtol is not None:
            if (
                isinstance(self.rtol, bool)
                or not isinstance(self.rtol, (int, float))
                or not 0.0 < self.rtol < 1.0
            ):
                raise BadInput(f"rtol must be a number in (0, 1), got {self.rtol!r}")
            if self.integrator == "dop853":
                raise BadInput(
                    "rtol chooses the step of a fixed-step integrator (newmark or "
                    "generalized-alpha), not of dop853"
                )

    @property
    def checked(self) -> bool:
        """Whether the time-step error is estimated (fixed-step integrators only)."""
        return (self.error_check or self.rtol is not None) and self.integrator != "dop853"

    @property
    def periods_per_check(self) -> int:
        return self.check_periods or max(2, -(-self.periods // 3))

    def time_options(self, steps_per_period: int, forcing_period: float) -> TimeOptions:
        return TimeOptions(
            method=self.integrator,
            dt=forcing_period / steps_per_period,
            rho_inf=self.rho_inf,
            compiled=self.compiled,
        )


def _check_count(name: str, value, low: int, high: int | None = None) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int)
        or value < low
        or (high is not None and value > high)
    ):
        allowed = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise BadInput(f"{name} must be an integer {allowed}, got {value!r}")


def tip_maxima(system, q: np.ndarray) -> dict:
    """Maxima of |w_tip|, u_tip (shortening) and |psi_tip| over one response period sampled
    at q (n_dof, n_t), last sample = first, each refined by a parabola (solvers.peaks)."""
    u, w, psi = system.tip(q)
    out = {
        "w_tip_max": periodic_peak(np.abs(w)),
        "u_tip_max": periodic_peak(u),
        "psi_tip_max": periodic_peak(np.abs(psi)),
    }
    if hasattr(system, "theta_tip"):
        out["theta_minus_psi_max"] = float(np.max(np.abs(system.theta_tip(q) - psi)))
    return out


def steady_response(
    system, options: SimulationOptions | None = None, q0=None, v0=None, progress=None, a0=None
) -> dict:
    """Integrate ``options.periods`` forcing periods and report the last response period.

    With ``options.error_check`` (or ``rtol``) the run is continued from its final state
    at half the step for ``options.periods_per_check`` periods, and the time-step error of
    each tip maximum M_h is estimated from the pair by Richardson extrapolation with the
    integrators' order 2 (analysis.extrapolation.limit): |M_h - M*| + |M* - M_h/2|, its
    distance from the extrapolated limit M* plus the limit's own error bar (the whole
    correction), 5/3 |M_h - M_h/2|. Starting next to its own orbit the check run needs
    only to settle, not to grow: near a tongue edge the orbit attracts weakly (|mu| ~
    0.97 per response period), and 100 response periods leave ~2 % of the step
    difference in the check. With ``rtol`` the step is refined, from the observed error
    and the order, until every estimated relative error is at most rtol; the finer run of
    a pair is reported when it meets rtol and the coarser does not.

    Parameters
    ----------
    system : MechanicalSystem (ModalBeam or FEBeam) at the case's Omega and a_x.
    options : periods, steps per period, integrator, error check (default
        SimulationOptions()).
    q0, v0 : the initial state; default ``analysis.models.initial_state(system,
        options.w_tip0)``, or for example the final state of a run at a nearby Omega.
    progress : optional callable of the simulated time, summed over all runs.
    a0 : the initial acceleration (``a_final`` of that run), computed when None.

    Returns
    -------
    dict : "success", "message", the tip maxima ("w_tip_max", "u_tip_max",
        "psi_tip_max"), "periodicity_defect" (the state change over the last response
        period, small at a periodic steady state), the last response period ("tau",
        "u_tip", "w_tip", "psi_tip", "q_last_period"), the final state ("q_final",
        "v_final", "a_final"), "steps_per_period" and "periods" of the reported run, the
        integration counters summed over all runs and "simulated_time". When checked:
        "time_step_error" (the estimated absolute error of each maximum; None when the
        check run failed), "relative_time_step_error" (the largest relative one),
        "step_converged" (the Richardson limits) and "time_step_check" (the runs
        compared: steps per period, periods, their maxima and periodicity defects).
    """
    options = options or SimulationOptions()
    if q0 is None:
        q0, v0 = initial_state(system, options.w_tip0)
    clock = _Clock(progress)
    first = _steady_run(
        system, options, options.steps_per_period, options.periods, (q0, v0, a0), clock
    )
    if not first["success"] or not options.checked:
        return first
    return _checked(system, options, first, clock)


def _steady_run(
    system, options: SimulationOptions, steps: int, periods: int, state, clock: "_Clock"
) -> dict:
    """One integration of ``periods`` forcing periods at ``steps`` per period from
    state = (q0, v0, a0): its last response period, maxima and counters."""
    q0, v0, a0 = state
    T = system.forcing_period
    tau1 = periods * T
    hist = integrate(
        system,
        q0,
        v0,
        0.0,
        tau1,
        options.time_options(steps, T),
        store_from=tau1 - 2.0 * T,
        progress=clock.of_run(),
        a0=a0,
    )
    clock.finish(tau1)
    result = {
        "success": hist.success,
        "message": hist.message,
        **hist.counters(),
        "steps_per_period": steps,
        "periods": periods,
        "simulated_time": tau1,
    }
    if not hist.success or hist.tau.size < 2 or hist.tau[-1] < tau1 * (1 - 1e-12):
        result["success"] = False
        log.warning("simulation stopped early: %s", hist.message)
        return result
    scale = max(1.0, float(np.max(np.abs(hist.q))))
    defect = float(np.max(np.abs(hist.q[:, -1] - hist.q[:, 0]))) / scale
    result.update(tip_maxima(system, hist.q))
    u, w, psi = system.tip(hist.q)
    result.update(
        periodicity_defect=defect,
        tau=hist.tau,
        u_tip=u,
        w_tip=w,
        psi_tip=psi,
        q_final=hist.q[:, -1],
        v_final=hist.v[:, -1],
        a_final=hist.a_final,
        q_last_period=hist.q,
    )
    return result


class _Clock:
    """The simulated time of the runs so far, for one progress callback over all runs."""

    def __init__(self, progress):
        self.progress, self.done = progress, 0.0

    def of_run(self):
        if self.progress is None:
            return None
        return lambda tau: self.progress(self.done + tau)

    def finish(self, tau1: float):
        self.done += tau1


def _final_state(run: dict) -> tuple:
    return run["q_final"], run["v_final"], run["a_final"]


def time_step_errors(coarse: dict, fine: dict) -> dict:
    """For each tip maximum of two runs (results of :func:`steady_response`) at h and
    h/2: the Richardson limit M* with its error bar (analysis.extrapolation.limit with
    the integrators' order) and the estimated error of either run's value,
    |M - M*| + bar, a bound while the order holds."""
    from analysis.extrapolation import limit  # scipy.optimize: 0.6 s of imports

    h = [1.0 / coarse["steps_per_period"], 1.0 / fine["steps_per_period"]]
    out = {}
    for key in AMPLITUDES:
        values = [coarse[key], fine[key]]
        lim = limit(h, values, formal_order=ORDER)
        out[key] = {"limit": lim.value, "errors": [abs(v - lim.value) + lim.error for v in values]}
    return out


def _relative_error(run: dict, errors: dict, which: int) -> float:
    return max(errors[k]["errors"][which] / max(abs(run[k]), RESPONSE_FLOOR) for k in AMPLITUDES)


def _checked(system, options: SimulationOptions, coarse: dict, clock: _Clock) -> dict:
    """The run (or a refinement) with its time-step error, as :func:`steady_response`."""
    runs = [coarse]
    for refinement in range(MAX_REFINEMENTS + 1):
        fine = _steady_run(
            system,
            options,
            2 * coarse["steps_per_period"],
            options.periods_per_check,
            _final_state(coarse),
            clock,
        )
        runs.append(fine)
        if not fine["success"]:
            return _summed(
                coarse,
                runs,
                f"the time-step check at {fine['steps_per_period']} "
                f"steps per period failed: {fine['message']}",
            )
        errors = time_step_errors(coarse, fine)
        relative = [_relative_error(run, errors, i) for i, run in enumerate((coarse, fine))]
        if options.rtol is None or relative[0] <= options.rtol:
            return _summed(coarse, runs, coarse["message"], (errors, 0, coarse, fine))
        if relative[1] <= options.rtol:
            return _summed(fine, runs, fine["message"], (errors, 1, coarse, fine))
        steps = math.ceil(
            coarse["steps_per_period"]
            * min(MAX_STEP_GROWTH, STEP_MARGIN * math.sqrt(relative[0] / options.rtol))
        )
        if refinement == MAX_REFINEMENTS or steps > MAX_STEPS_PER_PERIOD:
            break
        coarse = _steady_run(
            system, options, steps, options.periods_per_check, _final_state(fine), clock
        )
        runs.append(coarse)
        if not coarse["success"]:
            return _summed(coarse, runs, coarse["message"])
    message = (
        f"rtol {options.rtol:g} not met: estimated relative time-step error "
        f"{relative[1]:.2g} at {fine['steps_per_period']} steps per period"
    )
    log.warning(message)
    result = _summed(fine, runs, message, (errors, 1, coarse, fine))
    result["success"] = False
    return result


def _summed(reported: dict, runs: list, message: str, check=None) -> dict:
    """``reported`` with the counters summed over ``runs`` and, from check = (errors,
    index of the reported run in the pair, coarse, fine), its time-step error (None
    without a check: it failed)."""
    out = dict(reported, message=message)
    for key in ("n_steps", "n_newton", "n_rejected", "wall_time", "simulated_time"):
        out[key] = sum(run.get(key, 0) for run in runs)
    out["success"] = reported["success"] and check is not None
    if check is None:
        out.update(time_step_error=None, relative_time_step_error=None, step_converged=None)
        return out
    errors, which, coarse, fine = check
    out["time_step_error"] = {k: errors[k]["errors"][which] for k in AMPLITUDES}
    out["relative_time_step_error"] = _relative_error(reported, errors, which)
    out["step_converged"] = {k: errors[k]["limit"] for k in AMPLITUDES}
    out["time_step_check"] = {
        "order": ORDER,
        "steps_per_period": [coarse["steps_per_period"], fine["steps_per_period"]],
        "periods": [coarse["periods"], fine["periods"]],
        **{k: [coarse[k], fine[k]] for k in AMPLITUDES + ("periodicity_defect",)},
    }
    return out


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
        periods = (
            options.first_periods
            if not state
            else options.settle_periods
            if reported
            else options.carry_periods
        )
        sim = SimulationOptions(
            periods=periods,
            steps_per_period=options.steps_per_period,
            integrator=method,
            rho_inf=rho_inf,
            w_tip0=options.w_tip0,
        )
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
    sim = SimulationOptions(
        periods=options.refine_periods,
        steps_per_period=options.refine_steps_per_period,
        integrator=method,
        rho_inf=rho_inf,
        w_tip0=options.w_tip0,
    )
    res = steady_response(spec.build(case.replace(Omega=float(Omega))), sim, **state)
    keep = (
        "w_tip_max",
        "u_tip_max",
        "psi_tip_max",
        "periodicity_defect",
        "success",
        "message",
        "wall_time",
    )
    return {
        "steps_per_period": options.refine_steps_per_period,
        "periods": options.refine_periods,
        **{k: res[k] for k in keep if k in res},
    }
