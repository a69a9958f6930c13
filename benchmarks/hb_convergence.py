"""Convergence in H of the 0.20 g harmonic-balance branch: fold values, fold count, cost.

Run from the project root (minutes per row; rows are appended to a JSON-lines file so an
interrupted run keeps what it finished):

    .venv/bin/python benchmarks/hb_convergence.py --form mixed --elements 4 --order 4 \\
        --harmonics 10,15,20,25,30,40 [--stiffness-scale 0.01] [--centreline-harmonics 1]
        [--out rows.jsonl]

Each row: the FE discretisation, the form (mixed: resultants of the stiff strains as
unknowns; displacement: the penalty form), H, whether the lateral branch closed, its fold
count, the values at the hardening fold (Omega, max w_tip, max psi_tip, max u_tip), the
Newton iterations per continuation step and the wall time. ``--stiffness-scale`` divides
L/h by sqrt(scale), i.e. multiplies EA and GA_s by ``scale`` (the FE truncation error
that comes back through the stiff axial and shear constraints scales with them). ``--model modal``
gives the modal model's rows (N modes).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time

from analysis.frc_hb import frequency_response_hb
from analysis.models import ModelSpec
from physics.case import Case


def branch_row(spec: ModelSpec, case: Case, H: int) -> dict:
    """One harmonic-balance branch of ``spec`` at ``case`` summarised as a row."""
    system = spec.build(case, harmonic_balance=True)
    start = time.perf_counter()
    frc = frequency_response_hb(system, n_harmonics=H)
    row = {
        "model": spec.to_dict(),
        "slenderness": case.slenderness,
        "H": H,
        "n_unknowns": frc.meta.get("n_unknowns"),
        "closed": frc.success,
        "time": time.perf_counter() - start,
        "message": frc.message,
    }
    if frc.branch is None:
        return row
    counters = frc.branch.counters()
    folds = [sp for sp in frc.branch.special_points if sp.kind == "fold" and sp.located]
    row.update(
        n_folds=len(folds),
        newton_per_step=counters["n_newton"] / max(1, counters["n_steps"]),
        n_points=counters["n_points"],
        branch_time=counters["wall_time"],
    )
    if folds:
        fold = max(folds, key=lambda sp: sp.lam)
        row["fold"] = {
            "Omega": fold.lam,
            **{k: fold.record[k] for k in ("w_tip_max", "psi_tip_max", "u_tip_max")},
        }
    return row


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="fem", choices=("fem", "modal"))
    parser.add_argument("--N", type=int, default=6)
    parser.add_argument("--elements", type=int, default=4)
    parser.add_argument("--order", type=int, default=4)
    parser.add_argument("--form", default="mixed", choices=("mixed", "displacement"))
    parser.add_argument("--harmonics", default="10,15,20,25,30,40")
    parser.add_argument("--stiffness-scale", type=float, default=1.0)
    parser.add_argument(
        "--centreline-harmonics",
        type=float,
        default=None,
        help="harmonics of u, w and the resultants over theta's (FE; "
        "1 = one H for all DOFs; default 1.5)",
    )
    parser.add_argument("--level", type=float, default=0.20)
    parser.add_argument("--out", help="append the rows to this JSON-lines file")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    case = Case.paper(level=args.level)
    case = case.replace(slenderness=case.slenderness * math.sqrt(args.stiffness_scale))
    spec = ModelSpec(
        args.model,
        N=args.N,
        n_el=args.elements,
        order=args.order,
        mixed=args.form == "mixed",
        centreline_harmonics=args.centreline_harmonics,
    )
    for H in (int(h) for h in args.harmonics.split(",")):
        row = branch_row(spec, case, H)
        fold = row.get("fold", {})
        form = args.form if args.model == "fem" else "-"
        print(
            f"{spec.label():>24} {form:>12} H={H:3d} closed={row['closed']!s:5} "
            f"folds={row.get('n_folds', 0):2d} "
            + " ".join(
                f"{fold.get(k, math.nan):.7f}"
                for k in ("Omega", "w_tip_max", "psi_tip_max", "u_tip_max")
            )
            + f" newton/step={row.get('newton_per_step', math.nan):.2f} {row['time']:.1f} s",
            flush=True,
        )
        if args.out:
            with open(args.out, "a") as f:
                f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
