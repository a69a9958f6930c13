"""Time integration against the harmonic-balance branch at several levels.

At each level the model's branch is computed by harmonic balance (modal N = 6, H = 30; FE
the default mesh, H = 20) and, at three frequencies on its stable part (a quarter, half
and three quarters of the way from the lowest stable point to the fold), the
integrator's own periodic orbit (analysis.steady_map: the fixed point of the
one-period map, at 100, 200 and 400 steps per forcing period) is extrapolated in dt and
compared with the branch. Run from the project root (minutes per FE level); one JSON
line per level is appended to ``--out``:

    .venv/bin/python benchmarks/time_integration.py --model fem --levels 0.15,0.20,0.25 \\
        [--out time_integration.jsonl]
"""

from __future__ import annotations

import argparse
import json
import time

from analysis.frc_hb import branch_problem
from analysis.models import ModelSpec
from analysis.response import model_response
from analysis.simulate import AMPLITUDES
from analysis.steady_map import STEPS, compare_with_branch, stable_lateral_points
from physics.case import Case
from solvers.provenance import provenance
from solvers.results import to_jsonable

HARMONICS = {"modal": 30, "fem": 20}
FRACTIONS = (0.25, 0.5, 0.75)


def stable_frequencies(branch, fractions=FRACTIONS) -> tuple:
    """Frequencies at ``fractions`` of the way from the lowest stable branch point off the
    straight solution to the hardening fold."""
    fold = max(sp.lam for sp in branch.special_points if sp.kind == "fold")
    low = min(pt.lam for pt in stable_lateral_points(branch))
    return tuple(round(low + f * (fold - low), 4) for f in fractions)


def level_row(spec: ModelSpec, level: float) -> dict:
    case = Case.paper(level=level)
    H = HARMONICS[spec.model]
    start = time.perf_counter()
    frc = model_response(spec, case, "hb", n_harmonics=H)
    if not frc.success:
        return {"level": level, "success": False, "message": frc.message}
    branch_time = time.perf_counter() - start
    Omegas = stable_frequencies(frc.branch)
    method, rho_inf = spec.default_integrator
    rows = compare_with_branch(
        branch_problem(spec.build(case, harmonic_balance=True), H),
        frc.branch,
        Omegas,
        STEPS,
        method,
        rho_inf,
        system=spec.build(case),
    )
    worst = max(abs(r[k]["relative_difference"]) for r in rows for k in AMPLITUDES)
    return {
        "level": level,
        "model": spec.to_dict(),
        "H": H,
        "success": True,
        "Omegas": Omegas,
        "rows": rows,
        "max_relative_difference": worst,
        "branch_time": branch_time,
        "time_integration_time": sum(r["wall_time"] for r in rows),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", choices=("modal", "fem"), default="modal")
    p.add_argument("--levels", default="0.15,0.20,0.25")
    p.add_argument("--out", default="time_integration.jsonl")
    args = p.parse_args(argv)
    spec = ModelSpec(args.model, N=6)
    for level in (float(v) for v in args.levels.split(",")):
        try:
            row = level_row(spec, level)
        except ValueError as err:  # one failed level must not lose the others
            row = {"level": level, "success": False, "message": str(err)}
        with open(args.out, "a") as f:
            f.write(json.dumps(to_jsonable({**row, "provenance": provenance()})) + "\n")
        if not row["success"]:
            print(f"{level:.2f} g: failed: {row['message']}")
            continue
        print(
            f"{level:.2f} g, {spec.label()}: Omega {row['Omegas']}: max relative difference "
            f"{row['max_relative_difference']:.2e} (branch {row['branch_time']:.0f} s, time "
            f"integration {row['time_integration_time']:.0f} s)",
            flush=True,
        )
        for r in row["rows"]:
            print(
                "   Omega = {:.4f}: ".format(r["Omega"])
                + ", ".join(
                    f"{k} {r[k]['limit']['value']:.8f} ({r[k]['relative_difference']:+.1e})"
                    for k in AMPLITUDES
                )
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
