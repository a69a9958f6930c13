"""Cost of the finite-element beam: residual and Jacobian evaluations, and simulated
forcing periods per wall second at 16 elements for both elements and both integrators
(and the modal model at N = 6 for comparison).

Run: .venv/bin/python benchmarks/bench_fem.py [--periods 20] [--steps-per-period 60]
Prints timings only (no assertions); the 1500-period estimate is extrapolated linearly.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analysis.models import initial_state
from fem import FEBeam
from physics.case import Case
from solvers.linalg import combine, linear_solve
from solvers.time import integrate


def _per_call(fun, n: int = 2000) -> float:
    fun()
    start = time.perf_counter()
    for _ in range(n):
        fun()
    return (time.perf_counter() - start) / n * 1e6


def evaluation_costs(beam) -> dict:
    """Microseconds per residual, per residual + Jacobians, and per integrator-side
    effective-matrix combination and sparse solve (the solver's share of an iteration)."""
    rng = np.random.default_rng(0)
    q, v, a = (1e-2 * rng.normal(size=beam.n_dof) for _ in range(3))
    K, C, M = beam.jacobians(q, v, a, 0.1)
    S = combine((1e-4, K), (1e-2, C), (1.0, M))
    return {
        "residual": _per_call(lambda: beam.residual(q, v, a, 0.1)),
        "residual+jacobians": _per_call(lambda: beam.residual_and_jacobians(q, v, a, 0.1)),
        "combine": _per_call(lambda: combine((1e-4, K), (1e-2, C), (1.0, M))),
        "linear_solve": _per_call(lambda: linear_solve(S, q)),
    }


def periods_per_second(system, periods: int, steps_per_period: int, method: str) -> tuple:
    q0, v0 = initial_state(system, 0.05)
    T = system.forcing_period
    hist = integrate(
        system, q0, v0, 0.0, periods * T, dt=T / steps_per_period, method=method, rho_inf=0.9
    )
    return periods / hist.wall_time, hist.n_newton / max(hist.n_steps, 1), hist.success


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=20)
    parser.add_argument("--steps-per-period", type=int, default=60)
    args = parser.parse_args(argv)
    case = Case.paper(level=0.2, Omega=3.65)
    print(
        f"case: 0.20 g, Omega = 3.65; {args.steps_per_period} steps per forcing period, "
        f"{args.periods} periods from w_tip = 0.05"
    )
    for element in ("reissner", "corotational"):
        beam = FEBeam(case, 16, element)
        costs = evaluation_costs(beam)
        print(f"\nFE {element}, 16 elements (n_dof = {beam.n_dof}), microseconds per call:")
        for name, value in costs.items():
            print(f"  {name:20s} {value:8.1f}")
        for method in ("newmark", "generalized-alpha"):
            rate, iters, ok = periods_per_second(beam, args.periods, args.steps_per_period, method)
            print(
                f"  {method:18s} {rate:7.1f} periods/s ({iters:.2f} Newton/step, "
                f"success={ok}); 1500 periods ~ {1500 / rate:6.1f} s"
            )
    from modal_model.model import ModalBeam

    modal = ModalBeam(case, 6)
    for method in ("newmark", "generalized-alpha"):
        rate, iters, ok = periods_per_second(modal, args.periods, args.steps_per_period, method)
        print(
            f"modal N=6 {method:18s} {rate:7.1f} periods/s ({iters:.2f} Newton/step); "
            f"1500 periods ~ {1500 / rate:6.1f} s"
        )


if __name__ == "__main__":
    main()
