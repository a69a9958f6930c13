"""Natural frequencies about the (gravity-loaded) straight equilibrium."""

from __future__ import annotations

from analysis.linear import natural_frequencies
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
    p.add_argument("--n-modes", dest="n_modes", type=int, default=3, help="how many frequencies")
    add_output_args(p)


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    omega = natural_frequencies(spec, case, args.n_modes)
    result = {
        "omega": omega,
        "model": spec.to_dict(),
        "case": case.to_dict(),
        "provenance": provenance(),
    }
    text = "\n".join(f"omega_{k + 1} = {w:.10g}" for k, w in enumerate(omega))
    emit(result, args.json, f"{spec.label()}, gravity {'on' if case.gravity else 'off'}\n{text}")
    return 0
