"""Show a case: the dimensionless groups of Eq. (9), T0 and the excitation."""

from __future__ import annotations

from solvers.provenance import provenance
from verification.cli.common import add_case_args, add_output_args, case_from_args
from verification.cli.output import emit


def add_args(p):
    add_case_args(p)
    add_output_args(p)


def run(args) -> int:
    case = case_from_args(args)
    result = {"case": case.to_dict(), "provenance": provenance()}
    lines = [f"{k:>14} = {v}" for k, v in case.to_dict().items() if k != "si"]
    if case.si is not None:
        lines.append(f"{'T0 [s]':>14} = {case.si.T0_si:.6g}")
    emit(result, args.json, "\n".join(lines))
    return 0
