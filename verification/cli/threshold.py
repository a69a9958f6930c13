"""Parametric-instability threshold: minimum a_x over Omega (linear Floquet, modal model)."""

from __future__ import annotations

from analysis.linear import threshold, tongue_edges
from physics.errors import BadInput
from solvers.provenance import provenance
from verification.cli.common import (
    add_case_args,
    add_model_args,
    add_output_args,
    case_from_args,
    spec_from_args,
)
from verification.cli.output import emit


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    p.add_argument("--steps", type=int, default=256, help="Magnus steps per forcing period")
    add_output_args(p)


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    if spec.model != "modal":
        raise BadInput(
            "threshold is computed with --model modal (the FE trivial solution "
            "is not static; use 'beamcheck frc --model fem' for its branch points)"
        )
    if args.steps < 16:
        raise BadInput(f"--steps must be >= 16, got {args.steps}")
    model = spec.build(case)
    result = threshold(model, case, args.steps)
    if case.a_x > result["a_x"]:
        edges = tongue_edges(model, case, result["omega_1"], args.steps)
        result["tongue_at_a_x"] = {
            "a_x": case.a_x,
            "Omega_low": edges.Omega_low,
            "Omega_high": edges.Omega_high,
        }
    result.update(model=spec.to_dict(), case=case.to_dict(), provenance=provenance())
    emit(
        result,
        args.json,
        f"threshold a_x = {result['a_x']:.8g} ({result['level_g_rms']:.6g} g RMS) at "
        f"Omega = {result['Omega']:.8g} (Omega/omega_1 = {result['Omega_over_omega_1']:.6g})",
    )
    return 0
