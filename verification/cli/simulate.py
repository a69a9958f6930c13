"""Steady parametric response by time integration; maxima over the last response period.

By default the run is continued at half the step to estimate the time-step error of the
maxima (Richardson, order 2: analysis.simulate.steady_response); ``--rtol`` chooses the
step for a relative accuracy of the maxima, ``--no-error-check`` skips the check."""

from __future__ import annotations

import dataclasses
import sys

from analysis.simulate import SimulationOptions, steady_response
from solvers.provenance import provenance
from verification.cli.common import (
    add_case_args,
    add_model_args,
    add_output_args,
    case_from_args,
    spec_from_args,
)
from verification.cli.output import emit
from verification.progress import progress_bar

SCALARS = ("w_tip_max", "u_tip_max", "psi_tip_max", "theta_minus_psi_max", "periodicity_defect")
#: The time-step error estimate and the runs it compares (analysis.simulate).
CHECK = (
    "steps_per_period",
    "periods",
    "time_step_error",
    "relative_time_step_error",
    "step_converged",
    "time_step_check",
)


def add_args(p):
    add_model_args(p)
    add_case_args(p)
    p.add_argument("--periods", type=int, default=1500, help="forcing periods to integrate")
    p.add_argument("--steps-per-period", dest="steps_per_period", type=int, default=100)
    p.add_argument(
        "--integrator",
        default=None,
        help="newmark, generalized-alpha or dop853 (default: newmark for modal, "
        "generalized-alpha for fem)",
    )
    p.add_argument(
        "--rho-inf",
        dest="rho_inf",
        type=float,
        default=None,
        help="generalized-alpha spectral radius (default 0.95)",
    )
    p.add_argument(
        "--w-tip0",
        dest="w_tip0",
        type=float,
        default=0.01,
        help="initial first-mode tip deflection",
    )
    p.add_argument(
        "--rtol",
        type=float,
        default=None,
        help="relative accuracy of the tip maxima, in (0, 1): the step is refined "
        "until their estimated time-step error meets it",
    )
    p.add_argument(
        "--no-error-check",
        dest="error_check",
        action="store_false",
        help="skip the run at half the step that estimates the time-step error",
    )
    p.add_argument(
        "--check-periods",
        dest="check_periods",
        type=int,
        default=None,
        help="forcing periods of each check run (default: a third of --periods)",
    )
    p.add_argument("--out", help="save the last response period (npz + JSON sidecar) here")
    p.add_argument(
        "--vtu",
        help="export the deformed centreline over the last response period "
        "as a VTU series (.pvd, opens in ParaView) under this path",
    )
    add_output_args(p)


def _progress_bar(total: float):
    """The simulated time over all runs (a bar on a terminal, log lines elsewhere); its
    total grows when the step is refined."""
    bar = progress_bar(
        total,
        desc="simulate",
        unit="tau",
        leave=False,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} tau [{elapsed}<{remaining}]",
    )

    def update(tau):
        bar.total = max(bar.total, tau)
        bar.update(tau - bar.n)

    return bar, update


def _summary(result: dict) -> str:
    """One line per tip quantity, the maxima with their time-step error; then the step."""
    errors = result.get("time_step_error") or {}
    limits = result.get("step_converged") or {}
    lines = []
    for k in SCALARS:
        if k not in result:
            continue
        line = f"{k} = {result[k]:.8g}"
        if k in errors:
            line += f" +- {errors[k]:.2g} (time step; step-converged {limits[k]:.8g})"
        lines.append(line)
    check = result.get("time_step_check")
    if check:
        lines.append(
            f"time step: {result['steps_per_period']} steps per forcing period, "
            f"relative error <= {result['relative_time_step_error']:.2g} (Richardson "
            f"from {check['steps_per_period'][0]} and {check['steps_per_period'][1]}, "
            f"order {check['order']})"
        )
    return "\n".join(lines)


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    method, rho_inf = spec.default_integrator
    options = SimulationOptions(
        periods=args.periods,
        steps_per_period=args.steps_per_period,
        integrator=args.integrator or method,
        rho_inf=rho_inf if args.rho_inf is None else args.rho_inf,
        w_tip0=args.w_tip0,
        error_check=args.error_check,
        check_periods=args.check_periods,
        rtol=args.rtol,
    )
    model = spec.build(case)
    planned = options.periods + (options.periods_per_check if options.checked else 0)
    bar, update = _progress_bar(planned * case.forcing_period)
    try:
        res = steady_response(model, options, progress=update)
    finally:
        bar.close()
    result = {k: res[k] for k in SCALARS + CHECK if k in res}
    result.update({k: res[k] for k in ("success", "message", "n_steps", "n_newton", "wall_time")})
    result.update(
        simulated_time_per_wall_second=res["simulated_time"] / max(res["wall_time"], 1e-9),
        options=dataclasses.asdict(options),
        model=spec.to_dict(),
        case=case.to_dict(),
        provenance=provenance(),
    )
    if args.out and res.get("success"):
        from solvers.results import save_npz_with_sidecar

        save_npz_with_sidecar(
            args.out,
            {k: res[k] for k in ("tau", "u_tip", "w_tip", "psi_tip", "q_last_period")},
            result,
        )
    if args.vtu and res.get("success"):
        from fem.io import export_centreline_series

        x, z = model.centreline(res["q_last_period"], 41)
        result["vtu"] = str(export_centreline_series(x, z, res["tau"], args.vtu))
    if not res.get("success"):
        sys.stderr.write(f"beamcheck: simulation failed: {res['message']}\n")
        emit(result, args.json, f"failed: {res['message']}")
        return 1
    emit(result, args.json, _summary(result))
    return 0
