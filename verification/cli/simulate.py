"""Steady parametric response by time integration; maxima over the last response period."""
from __future__ import annotations

import dataclasses
import sys

from solvers.provenance import provenance
from verification.cli.output import emit
from verification.cli.common import (add_case_args, add_model_args, add_output_args,
                                          case_from_args, spec_from_args)
from analysis.simulate import SimulationOptions, steady_response

SCALARS = ("w_tip_max", "u_tip_max", "psi_tip_max", "theta_minus_psi_max", "periodicity_defect")


def add_args(p):
    add_model_args(p)
    add_case_args(p)
    p.add_argument("--periods", type=int, default=1500, help="forcing periods to integrate")
    p.add_argument("--steps-per-period", dest="steps_per_period", type=int, default=100)
    p.add_argument("--integrator", default=None,
                   help="newmark, generalized-alpha or dop853 (default: newmark for modal, "
                        "generalized-alpha for fem)")
    p.add_argument("--rho-inf", dest="rho_inf", type=float, default=None,
                   help="generalized-alpha spectral radius (default 0.95)")
    p.add_argument("--w-tip0", dest="w_tip0", type=float, default=0.01,
                   help="initial first-mode tip deflection")
    p.add_argument("--out", help="save the last response period (npz + JSON sidecar) here")
    p.add_argument("--vtu", help="export the deformed centreline over the last response period "
                                 "as a VTU series (.pvd, opens in ParaView) under this path")
    add_output_args(p)


def _progress_bar(total: float):
    from tqdm import tqdm
    bar = tqdm(total=total, unit="tau", file=sys.stderr, leave=False, mininterval=0.5,
               bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} tau [{elapsed}<{remaining}]")

    def update(tau):
        bar.n = tau
        bar.refresh() if bar.n >= bar.total else bar.update(0)
    return bar, update


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    method, rho_inf = spec.default_integrator
    options = SimulationOptions(periods=args.periods, steps_per_period=args.steps_per_period,
                                integrator=args.integrator or method,
                                rho_inf=rho_inf if args.rho_inf is None else args.rho_inf,
                                w_tip0=args.w_tip0)
    model = spec.build(case)
    bar, update = _progress_bar(options.periods * case.forcing_period)
    try:
        res = steady_response(model, options, progress=update)
    finally:
        bar.close()
    result = {k: res[k] for k in SCALARS if k in res}
    result.update({k: res[k] for k in ("success", "message", "n_steps", "n_newton", "wall_time")})
    result.update(simulated_time_per_wall_second=options.periods * case.forcing_period
                  / max(res["wall_time"], 1e-9),
                  options=dataclasses.asdict(options),
                  model=spec.to_dict(), case=case.to_dict(), provenance=provenance())
    if args.out and res.get("success"):
        from solvers.results import save_npz_with_sidecar
        save_npz_with_sidecar(args.out, {k: res[k] for k in ("tau", "u_tip", "w_tip", "psi_tip",
                                                             "q_last_period")}, result)
    if args.vtu and res.get("success"):
        from fem.io import export_centreline_series
        x, z = model.centreline(res["q_last_period"], 41)
        result["vtu"] = str(export_centreline_series(x, z, res["tau"], args.vtu))
    if not res.get("success"):
        sys.stderr.write(f"beamcheck: simulation failed: {res['message']}\n")
        emit(result, args.json, f"failed: {res['message']}")
        return 1
    emit(result, args.json, "\n".join(f"{k} = {result[k]:.8g}" for k in SCALARS if k in result))
    return 0
