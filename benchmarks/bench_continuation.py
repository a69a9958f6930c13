"""Benchmark: the full 0.20 g frequency-response branch of the modal model (N = 6).

PD point -> fold -> PD point with stability, by shooting (Gauss-Legendre) and
pseudo-arclength continuation (verification/frc.py). Prints the wall time and its
breakdown (points, corrector Newton iterations, flows = residual + Jacobian evaluations,
stage Newton iterations, model calls and their share of the time), the special points,
and the cross-check of the PD points against the linear Floquet tongue edges
(solvers.floquet.monodromy_linear, Magnus order 6). ``--convergence`` adds the fold and
peak values at twice the steps per period.

Run: .venv/bin/python benchmarks/bench_continuation.py [--level 0.20] [--N 6]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny matrices: no BLAS threads

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.optimize  # noqa: E402

from analysis.response import frequency_response  # noqa: E402
from modal_model.model import ModalBeam  # noqa: E402
from physics.case import Case  # noqa: E402
from solvers.floquet import monodromy_linear  # noqa: E402
from solvers.options import ShootingOptions  # noqa: E402


def model_call_cost(model, repeats: int = 2000) -> float:
    """Seconds per residual_and_jacobians call at a large-amplitude state."""
    q = np.full(model.n_dof, 0.3)
    z = np.zeros(model.n_dof)
    model.residual_and_jacobians(q, z, z, 0.1)
    start = time.perf_counter()
    for _ in range(repeats):
        model.residual_and_jacobians(q, z, z, 0.1)
    return (time.perf_counter() - start) / repeats


def linear_pd_edge(model, Omega_guess: float) -> float:
    """Tongue edge: root of det(I + Phi(Omega)) of the linearisation about psi = 0."""

    def test(Omega):
        m = model.with_params(Omega=Omega)
        M, C, _ = m.linear_matrices(0.0)
        res = monodromy_linear(
            M, C, lambda tau: m.linear_matrices(tau)[2], m.forcing_period, n_steps=256
        )
        return float(np.real(np.prod(1.0 + res.multipliers)))

    return scipy.optimize.brentq(test, Omega_guess - 2e-4, Omega_guess + 2e-4, xtol=1e-12)


def run(level: float, N: int, steps: int, stages: int) -> dict:
    model = ModalBeam(Case.paper(level=level), N)
    start = time.perf_counter()
    fr = frequency_response(model, shooting=ShootingOptions(steps_per_period=steps, stages=stages))
    total = time.perf_counter() - start
    return {"fr": fr, "total": total, "model": model}


def report(level: float, N: int, steps: int, stages: int, out: dict) -> None:
    fr, total, model = out["fr"], out["total"], out["model"]
    cost = model_call_cost(model)
    print(
        f"modal N={N}, level {level} g RMS, Gauss-Legendre s={stages}, {steps} steps per "
        f"forcing period"
    )
    print(f"  result: {fr.message}")
    print(f"  total wall time            {total:8.2f} s")
    for name, branch in (("trivial (period 1)", fr.trivial), ("period-2 branch", fr.branch)):
        if branch is None:
            continue
        sc = fr.meta["shooting_counters"]["trivial" if branch is fr.trivial else "branch"]
        model_time = sc["model_calls"] * cost
        print(
            f"  {name}: {branch.wall_time:6.2f} s, {len(branch)} points, "
            f"{branch.n_steps} steps ({branch.n_rejected} rejected), "
            f"{branch.n_newton} corrector Newton iterations, {branch.n_residual} residual "
            f"and {branch.n_jacobian} Jacobian calls = {sc['flows']} flows"
        )
        per_flow = 1e3 * sc["flow_time"] / max(sc["flows"], 1)
        print(
            f"      flows {sc['flow_time']:6.2f} s ({per_flow:.1f} ms each, "
            f"{sc['steps']} GL steps, "
            f"{sc['stage_newton'] / max(sc['steps'], 1):.2f} stage Newton iterations per "
            f"step); model calls {sc['model_calls']} x {1e6 * cost:.1f} us = "
            f"{model_time:.2f} s ({100 * model_time / max(branch.wall_time, 1e-9):.0f}% of "
            f"the branch)"
        )
    for sp in fr.pd_points:
        edge = linear_pd_edge(model, sp.lam)
        print(
            f"  PD  Omega={sp.lam:.10f}  linear Floquet edge {edge:.10f}  "
            f"difference {sp.lam - edge:+.2e}"
        )
    if fr.branch is not None:
        for sp in fr.branch.special_points:
            r = sp.record
            print(
                f"  {sp.kind:4s} Omega={sp.lam:.10f}  w_tip_max={r['w_tip_max']:.6f}  "
                f"u_tip_max={r['u_tip_max']:.6f}  psi_tip_max={r['psi_tip_max']:.6f} "
                f"(pi/2 = {math.pi / 2:.4f})"
            )
        w = fr.branch.column("w_tip_max")
        print(
            f"  peak: w_tip_max={w.max():.6f} at Omega={fr.branch.lam[w.argmax()]:.6f}, "
            f"psi_tip_max={fr.branch.column('psi_tip_max').max():.6f}, "
            f"u_tip_max={fr.branch.column('u_tip_max').max():.6f}; "
            f"stable points {int(fr.branch.column('stable').sum())}/{len(fr.branch)}"
        )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=float, default=0.20)
    parser.add_argument("--N", type=int, default=6)
    parser.add_argument("--steps", type=int, default=24)
    parser.add_argument("--stages", type=int, default=3)
    parser.add_argument(
        "--convergence", action="store_true", help="repeat with twice the steps per period"
    )
    args = parser.parse_args(argv)
    report(
        args.level,
        args.N,
        args.steps,
        args.stages,
        run(args.level, args.N, args.steps, args.stages),
    )
    if args.convergence:
        report(
            args.level,
            args.N,
            2 * args.steps,
            args.stages,
            run(args.level, args.N, 2 * args.steps, args.stages),
        )


if __name__ == "__main__":
    main()
