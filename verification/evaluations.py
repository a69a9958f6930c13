"""The computations behind the built-in quantities (verification.quantities): each is a
function ``(spec, case, **parameters)`` of a model description, a case and keyword
parameters that returns a float or a dict of floats, from the analyses of one model
(linear frequencies and statics, Floquet threshold and tongue, frequency-response curves
with their folds and peaks, steady time responses)."""

from __future__ import annotations

from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import ConvergenceFailure, NoSolution


def natural_frequency(spec: ModelSpec, case: Case, k: int) -> float:
    """omega_k about the static equilibrium under the weight (straight upright, sagged
    across the vertical)."""
    from analysis.linear import natural_frequencies

    return float(natural_frequencies(spec, case, k)[k - 1])


def natural_frequency_no_gravity(spec: ModelSpec, case: Case) -> float:
    """omega_1 of the case without gravity (the exact tip-mass frequency equation's root
    in the limit)."""
    return natural_frequency(spec, case.replace(gravity=False), 1)


def static_tip(spec: ModelSpec, case: Case) -> dict:
    """The tip values at the static equilibrium under the weight alone (the base motion
    ignored): static_w, static_psi [rad], static_u (the shortening); for
    the modal model also static_psi_balance, the tip rotation of the moment balance
    (modal_model.recovery), which converges in N like the integrals."""
    model = spec.build(case.replace(a_x=0.0, a_z=0.0))
    q = model.static_equilibrium()
    u, w, psi = model.tip(q)
    out = {"static_w": float(w), "static_psi": float(psi), "static_u": float(u)}
    if spec.model == "modal":
        from modal_model.recovery import tip_rotation_at_rest

        out["static_psi_balance"] = float(tip_rotation_at_rest(model, q))
    return out


def instability_threshold(spec: ModelSpec, case: Case, steps_per_period: int) -> dict:
    """Smallest a_x (and its RMS level in g and Omega) of the principal tongue."""
    from analysis.linear import threshold

    res = threshold(spec.build(case), case, steps_per_period)
    return {"a_x": res["a_x"], "level": res["level_g_rms"], "Omega": res["Omega"]}


def tongue(spec: ModelSpec, case: Case, steps_per_period: int) -> dict:
    """Period-doubling points of the straight solution at the case's a_x."""
    from analysis.linear import tongue_edges

    edges = tongue_edges(spec.build(case), case, None, steps_per_period)
    return {"pd_low": edges.Omega_low, "pd_high": edges.Omega_high}


def frequency_response(spec: ModelSpec, case: Case, method: str, **settings) -> dict:
    """Values of the frequency-response branch: the fold (its Omega and
    the tip maxima of its orbit), the peaks of max |w_tip|, max |psi_tip|, max u_tip along
    the continuous branch (located extrema, solvers.extrema) and the tongue edges the
    branch connects: the period-2 branch of a parametric case; the period-1 primary
    resonance of a forced one, up to its peak's fold and the peaks (no tongue edges,
    None).

    ``settings`` are the keywords of :func:`frequency_response_run`: with ``method``
    "shooting", analysis.frc (Gauss-Legendre shooting with ``steps_per_period`` steps per
    forcing period); "hb": analysis.frc_hb (harmonic
    balance with ``n_harmonics`` harmonics of Omega/2). ``Omega_min``, ``Omega_max``: the
    window the tongue is sought in (analysis.frc.tongue_window); ``ds``, ``ds_max``,
    ``max_steps``: the period-2 branch's step controls (ContinuationOptions.with_steps);
    None keeps the drivers' defaults, as the CLI's --Omega-min ... --max-steps do.
    """
    return branch_values(frequency_response_run(spec, case, method, **settings))


def frequency_response_run(
    spec: ModelSpec,
    case: Case,
    method: str,
    steps_per_period: int = 32,
    n_harmonics: int = 30,
    Omega_min=None,
    Omega_max=None,
    ds=None,
    ds_max=None,
    max_steps=None,
):
    """The successful frequency response (analysis.response) behind
    :func:`frequency_response` (same arguments); ConvergenceFailure when it fails."""
    from analysis.frc import tongue_window
    from analysis.response import branch_options, model_response

    window = {
        "Omega_range": tongue_window(spec, case, Omega_min, Omega_max),
        "options": branch_options(method, case).with_steps(ds, ds_max, max_steps),
    }
    if case.excitation == "forced":  # only the fold of the peak and the peaks
        window["to_peaks"] = True
    if method == "shooting":
        from solvers.options import ShootingOptions

        res = model_response(
            spec,
            case,
            method,
            shooting=ShootingOptions(steps_per_period=steps_per_period),
            **window,
        )
    else:  # without Hill: no value here depends on the stability
        res = model_response(spec, case, method, n_harmonics=n_harmonics, stability=False, **window)
    if not res.success:
        raise ConvergenceFailure(f"frequency-response continuation failed: {res.message}")
    return res


def branch_values(res, located: tuple | None = None) -> dict:
    """fold_Omega, fold_w, fold_psi, fold_u, peak_w, peak_psi, peak_u, pd_low, pd_high of a
    successful frequency response (analysis.frc / frc_hb result): the tongue edges,
    and the values at the fold and the peaks of its branch (:func:`fold_and_peaks`, or
    ``located``, its result when the caller has it; :func:`point_values`)."""
    low, high = res.tongue_edges()
    fold, peaks = located or fold_and_peaks(res.problem, res.branch, res.options)
    return {"pd_low": low, "pd_high": high, **point_values(res.problem, fold, peaks)}


def last_fold(branch):
    """The located fold of largest Omega of ``branch`` (NoSolution when there is none)."""
    folds = [sp for sp in branch.special_points if sp.kind == "fold" and sp.located]
    if not folds:
        raise NoSolution("the frequency-response branch has no located fold")
    return max(folds, key=lambda sp: sp.lam)


#: Row name suffix of each amplitude (fold_w, peak_w, ...).
_AMPLITUDE_ROWS = {
    "w_tip_max": "w",
    "psi_tip_max": "psi",
    "u_tip_max": "u",
    "psi_tip_balance_max": "psi_balance",
}


def fold_and_peaks(problem, branch, options) -> tuple:
    """(fold, peaks): :func:`last_fold` and the located maxima along ``branch`` of the
    amplitudes the problem records (solvers.extrema.Extremum by name, with the
    problem's own ``options``): max |w_tip|, max u_tip, max |psi_tip| and, where the
    problem records it (the modal model's harmonic balance, modal_model.recovery), the
    tip rotation recovered from the moment balance."""
    from solvers.extrema import locate_extrema

    fold = last_fold(branch)
    names = tuple(n for n in _AMPLITUDE_ROWS if n in branch.points[0].record)
    return fold, locate_extrema(problem, branch, options, names=names)


def point_values(problem, fold, peaks: dict) -> dict:
    """fold_Omega, the tip maxima of the fold's orbit (fold_w, ...) and the peak values
    (peak_w, ...; ``peaks`` maps each amplitude to an Extremum or to its value)."""
    at_fold = problem.observable_maxima(fold.x, fold.lam)
    out = {"fold_Omega": float(fold.lam)}
    for name, peak in peaks.items():
        short = _AMPLITUDE_ROWS[name]
        out[f"fold_{short}"] = float(at_fold[name])
        out[f"peak_{short}"] = float(getattr(peak, "value", peak))
    return out


def steady(
    spec: ModelSpec,
    case: Case,
    steps_per_period: int,
    periods: int,
    integrator: str,
    rho_inf: float,
    w_tip0: float,
) -> dict:
    """Maxima of |w_tip|, u_tip and |psi_tip| over the last response period (two forcing
    periods) after ``periods`` forcing periods of time integration, and
    the tip values at the final time tau = periods 2 pi / Omega (a grid point for every
    steps_per_period: they converge at the order of the integrator, which the maxima, being
    insensitive to the phase error, need not show)."""
    from analysis.simulate import SimulationOptions, steady_response

    if integrator == "default":  # Newmark (modal) / generalized-alpha (fem)
        integrator, rho_inf = spec.default_integrator
    options = SimulationOptions(
        periods=periods,
        steps_per_period=steps_per_period,
        integrator=integrator,
        rho_inf=rho_inf,
        w_tip0=w_tip0,
    )
    res = steady_response(spec.build(case), options)
    if not res["success"]:
        raise ConvergenceFailure(f"time integration failed: {res['message']}")
    return {
        "steady_w": res["w_tip_max"],
        "steady_psi": res["psi_tip_max"],
        "steady_u": res["u_tip_max"],
        "end_w": float(res["w_tip"][-1]),
        "end_psi": float(res["psi_tip"][-1]),
        "end_u": float(res["u_tip"][-1]),
    }
