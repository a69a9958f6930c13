"""AUTO-07p, the paper's tool, against beamcheck's own solvers on the same modal model.

For each case and N the frequency response is computed three times, by AUTO-07p
(orthogonal collocation, analysis.auto07p), by shooting and by harmonic balance
(analysis.response.frequency_response), and the tongue edges (the PD points of the
trivial solution), the fold Omega and the tip maxima of the fold's orbit are put side by
side with their differences from AUTO's. Where the numbers part, the discretisations
explain it: shooting's Gauss-Legendre steps per period (analysis.frc.DEFAULT_SHOOTING,
order 6 in the step), the harmonic balance's truncation at H harmonics, AUTO's NTST and
NCOL (order 2 NCOL at the mesh points). For the modal model at N = 6 and 0.20 g, AUTO's
fold Omega does not move with NTST 200 or NCOL 5; shooting is 1.4e-7 below it at 48
steps per period and 2e-9 at 96 (the order-6 ratio), the harmonic balance 6.6e-7 above
at H = 30 and 6e-9 at H = 40; the PD points agree to 1e-10 (shooting) and 1e-8 (the
harmonic balance's tongue edges).

:func:`auto_crosscheck` returns JSON-ready rows; without AUTO-07p it returns no rows and
the reason (``skipped``), which is no error.
"""

from __future__ import annotations

import dataclasses

from analysis.auto07p.export import AutoOptions
from analysis.auto07p.response import frequency_response_auto
from analysis.auto07p.run import auto_missing
from analysis.frc import DEFAULT_SHOOTING
from analysis.response import frequency_response
from modal_model import ModalBeam
from physics.case import Case
from physics.errors import NumericalFailure
from solvers.results import to_jsonable
from verification.evaluations import last_fold
from verification.verdicts import auto_verdict

#: The excitation levels [g RMS] and the numbers of modes of the default comparison.
LEVELS = (0.15, 0.20, 0.25)
N_MODES = (6, 10)
#: beamcheck's methods compared with AUTO-07p, and the compared quantities.
METHODS = ("shooting", "hb")
#: Shooting at the default steps per period and at twice as many, extrapolated with the
#: order 2 s of s-stage Gauss-Legendre: beamcheck's step-converged value, which the
#: verdict compares with AUTO's (verification.verdicts AUTO_TOLERANCE).
CONVERGED = "shooting_dt0"
QUANTITIES = ("pd_low", "pd_high", "fold_Omega", "fold_w", "fold_psi", "fold_u")
_MAXIMA = {"fold_w": "w_tip_max", "fold_psi": "psi_tip_max", "fold_u": "u_tip_max"}


def default_cases(levels=LEVELS) -> dict:
    """{label: Case}: the paper's case at each RMS level (a_x = sqrt(2) level Gamma)."""
    return {f"{level:.2f} g": Case.paper(level=level) for level in levels}


def auto_crosscheck(
    cases: dict | None = None, n_modes=N_MODES, methods=METHODS, options: AutoOptions | None = None
) -> dict:
    """AUTO-07p's PD points, fold Omega and fold values next to beamcheck's.

    Parameters
    ----------
    cases : {label: Case} (default :func:`default_cases`: 0.15, 0.20 and 0.25 g).
    n_modes : the numbers of modes N.
    methods : beamcheck's methods, a subset of ("shooting", "hb"), each with its
        defaults.
    options : AutoOptions of AUTO's runs (default its defaults).

    Returns
    -------
    dict : ``skipped`` (bool) and ``reason``; ``rows``, one per case, N and quantity:
        case, a_x, N, quantity, the value by "auto07p" and by each method (None where
        that run failed), ``<method>_minus_auto07p``, and with shooting the
        step-converged value (CONVERGED) and the ``verdict`` of its agreement with AUTO's
        (verification.verdicts.auto_verdict); ``runs``, one per computation:
        case, N, method, success, message, wall_time [s]; ``auto_options``.
    """
    options = options or AutoOptions()
    out = {
        "skipped": False,
        "reason": "",
        "rows": [],
        "runs": [],
        "auto_options": dataclasses.asdict(options),
    }
    reason = auto_missing()
    if reason:
        return {**out, "skipped": True, "reason": reason}
    for N in n_modes:
        for label, case in (cases or default_cases()).items():
            beam = ModalBeam(case, n_modes=N)
            values = {
                "auto07p": _solve(
                    out["runs"],
                    label,
                    N,
                    "auto07p",
                    lambda beam=beam: frequency_response_auto(beam, options),
                    auto_values,
                )
            }
            for method in methods:
                values[method] = _solve(
                    out["runs"],
                    label,
                    N,
                    method,
                    lambda beam=beam, method=method: frequency_response(beam, method),
                    beamcheck_values,
                )
            if "shooting" in methods:
                values[CONVERGED] = _step_converged(out["runs"], label, N, beam, values["shooting"])
            out["rows"] += _rows(label, case, N, values)
    return to_jsonable(out)


def _step_converged(runs: list, label: str, N: int, beam, coarse: dict | None) -> dict | None:
    """Shooting's values extrapolated in the step: at DEFAULT_SHOOTING (``coarse``) and
    at twice its steps per period, f* = f_2 + (f_2 - f_1) / (2^(2 s) - 1)."""
    shooting = dataclasses.replace(
        DEFAULT_SHOOTING, steps_per_period=2 * DEFAULT_SHOOTING.steps_per_period
    )
    fine = _solve(
        runs,
        label,
        N,
        f"shooting {shooting.steps_per_period} steps",
        lambda: frequency_response(beam, "shooting", shooting=shooting),
        beamcheck_values,
    )
    if coarse is None or fine is None:
        return None
    factor = 2.0 ** (2 * DEFAULT_SHOOTING.stages) - 1.0
    return {key: fine[key] + (fine[key] - coarse[key]) / factor for key in QUANTITIES}


def auto_values(frc) -> dict:
    """The compared quantities of AUTO's FrequencyResponse: the fold's maxima are AUTO's
    solution measures of the located fold."""
    fold = last_fold(frc.branch)
    low, high = frc.tongue_edges()
    return {
        "pd_low": low,
        "pd_high": high,
        "fold_Omega": fold.lam,
        **{key: fold.record[name] for key, name in _MAXIMA.items()},
    }


def beamcheck_values(frc) -> dict:
    """The compared quantities of a shooting or harmonic-balance FrequencyResponse: the
    fold's maxima located on its orbit by the problem's own ``observable_maxima``."""
    fold = last_fold(frc.branch)
    low, high = frc.tongue_edges()
    maxima = frc.problem.observable_maxima(fold.x, fold.lam)
    return {
        "pd_low": low,
        "pd_high": high,
        "fold_Omega": fold.lam,
        **{key: maxima[name] for key, name in _MAXIMA.items()},
    }


def _solve(runs: list, label: str, N: int, method: str, compute, values) -> dict | None:
    """``values(compute())`` and a line in ``runs``; None when the run failed."""
    try:
        frc = compute()
        result = values(frc) if frc.success else None
        runs.append(
            {
                "case": label,
                "N": N,
                "method": method,
                "success": frc.success,
                "message": frc.message,
                "wall_time": frc.wall_time,
            }
        )
    except NumericalFailure as err:
        result = None
        runs.append(
            {
                "case": label,
                "N": N,
                "method": method,
                "success": False,
                "message": str(err).splitlines()[0],
                "wall_time": None,
            }
        )
    return result


def _rows(label: str, case: Case, N: int, values: dict) -> list:
    reference = values["auto07p"]
    rows = []
    for quantity in QUANTITIES:
        row = {"case": label, "a_x": case.a_x, "N": N, "quantity": quantity}
        for method, found in values.items():
            row[method] = None if found is None else found[quantity]
            if method != "auto07p":
                row[f"{method}_minus_auto07p"] = (
                    None
                    if found is None or reference is None
                    else found[quantity] - reference[quantity]
                )
        if CONVERGED in values:
            row["verdict"] = auto_verdict(quantity, row[CONVERGED], row["auto07p"])
        rows.append(row)
    return rows
