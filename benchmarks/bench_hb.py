"""Harmonic-balance timings: cost breakdown per Newton iteration, scaling with elements
and harmonics, and (``--branch``) the full FE frequency-response branch.

Run from the project root:

    .venv/bin/python benchmarks/bench_hb.py                 # breakdown + scaling table
    .venv/bin/python benchmarks/bench_hb.py --branch        # + the 0.20 g branch (minutes)

Prints wall-clock times only (no assertions). The breakdown is measured at a
large-amplitude lateral state (tip rotation ~1 rad) of the mixed FEBeam at 0.20 g, in the
half-period symmetric subspace (solvers.hb Eq. HB5) with the harmonics per DOF of
``HarmonicBalanceProblem.of`` (H of the rotations; what frc uses): residual (AFT: irfft,
batched residual, rfft), Jacobian assembly (batched tangents, DFT tables, the Galerkin
entries the matrix holds, CSR), factorisation (solvers.linalg: the resultants condensed
out, dense or banded sparse LU of the rest) and solve; Hill's stability (shift-invert
eigenvalues, one block per subspace) on the trivial orbit inside the tongue
(Omega = 3.645).
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

from fem.model import FEBeam
from fem.statics import static_equilibrium
from physics.case import Case
from solvers.hb import HarmonicBalanceProblem
from solvers.linalg import factorize


def best_of(f, repeat=3, clock=time.perf_counter):
    """Smallest time of ``repeat`` calls of f (seconds of ``clock``: wall by default),
    and f's last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        t = clock()
        out = f()
        best = min(best, clock() - t)
    return best, out


def lateral_state(problem, beam, amplitude=0.8):
    """Static equilibrium plus a first-harmonic rigid-like lateral rotation of the beam
    (the resultants of the mixed form at their static values)."""
    X = np.zeros((problem.basis.m, beam.n_dof))
    X[0] = static_equilibrium(beam)
    S = beam.mesh.S[1:]
    n_q = beam.n_q
    X[1, 1:n_q:3] = 0.5 * amplitude * S**2
    X[1, 2:n_q:3] = amplitude * S
    X[4, 0:n_q:3] = -0.1 * amplitude**2 * S
    return problem.unknowns(X)


def breakdown(n_el: int, H: int, element: str, order: int = 1, mixed: bool = True) -> dict:
    beam = FEBeam(Case.paper(level=0.20), n_el=n_el, element=element, order=order, mixed=mixed)
    problem = HarmonicBalanceProblem.of(beam, H, p=2, odd_dofs=beam.lateral_dofs)
    x, Omega = lateral_state(problem, beam), 3.7
    problem.residual(x, Omega)  # compile / warm up
    problem.jacobian(x, Omega)
    out = {
        "n_el": n_el,
        "p": order,
        "form": "mixed" if mixed else "displ.",
        "H": H,
        "n": problem.n_unknowns,
        "N": problem.basis.N,
        "basis": "symmetric",
    }
    out["residual"], _ = best_of(lambda: problem.residual(x, Omega))

    def fresh_jacobian():
        problem._linearisation_key = None  # defeat the cache: full assembly
        return problem.jacobian(x, Omega)[0]

    out["jacobian"], J = best_of(fresh_jacobian)
    out["nnz"] = J.nnz
    out["lu"], solve = best_of(lambda: factorize(J, problem.eliminable))
    out["solve"], _ = best_of(lambda: solve(np.ones(J.shape[0])))
    X0 = np.zeros((problem.basis.m, beam.n_dof))
    X0[0] = static_equilibrium(beam)
    trivial = problem.solve(problem.unknowns(X0), 3.645)  # inside the tongue

    def fresh_hill():
        problem._linearisation_key = None
        return problem.hill(trivial.x, 3.645)

    out["hill"], hill = best_of(fresh_hill, repeat=2)
    out["hill_method"] = hill.method
    return out


def print_table(rows) -> None:
    print(
        f"{'basis':>9} {'form':>6} {'n_el':>5} {'p':>2} {'H':>3} {'unknowns':>8} {'N':>4} "
        f"{'nnz':>9} {'residual':>9} {'jacobian':>9} {'LU':>8} {'solve':>8} {'hill':>8}"
    )
    for r in rows:
        print(
            f"{r['basis']:>9} {r['form']:>6} {r['n_el']:5d} {r['p']:2d} {r['H']:3d} "
            f"{r['n']:8d} {r['N']:4d} {r['nnz']:9d} "
            f"{r['residual'] * 1e3:7.1f}ms {r['jacobian'] * 1e3:7.1f}ms {r['lu'] * 1e3:6.1f}ms "
            f"{r['solve'] * 1e3:6.2f}ms {r['hill'] * 1e3:6.0f}ms"
        )


def branch(n_el: int, H: int, element: str, order: int) -> None:
    from analysis.frc_hb import frequency_response_hb

    beam = FEBeam(Case.paper(level=0.20), n_el=n_el, element=element, order=order, mixed=True)
    t = time.perf_counter()
    frc = frequency_response_hb(beam, n_harmonics=H)
    total = time.perf_counter() - t
    print(
        f"\nFE branch, 0.20 g, {n_el} {element} elements of order {order}, H = {H}: {total:.1f} s"
    )
    print(f"  {frc.message}")
    for name, b in (
        ("trivial scan", frc.trivial),
        ("edge (full H)", frc.edge),
        ("lateral", frc.branch),
    ):
        if b is None:
            continue
        c = b.counters()
        per = c["n_newton"] / max(1, c["n_steps"])
        print(
            f"  {name:14s} {c['n_points']:4d} points {c['n_steps']:4d} steps "
            f"{c['n_rejected']:3d} rejected {c['n_newton']:5d} Newton ({per:.1f}/step) "
            f"{c['n_jacobian']:5d} Jacobians  {c['wall_time']:.1f} s"
        )
    for spt in frc.to_json()["special_points"]:
        print(
            f"  {spt['kind']:>5} Omega = {spt['Omega']:.8f}  w_tip_max = "
            f"{spt.get('w_tip_max', 0.0):.5f}  H = {spt.get('n_harmonics')}"
        )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--element", default="reissner")
    parser.add_argument("--branch", action="store_true", help="also time the full branch")
    parser.add_argument("--elements", type=int, default=4)
    parser.add_argument("--order", type=int, default=4)
    parser.add_argument("--harmonics", type=int, default=30)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    rows = [
        breakdown(n_el, H, args.element, order=p)
        for n_el, p, H in ((16, 1, 20), (16, 1, 30), (2, 4, 30), (4, 4, 20), (4, 4, 30))
    ]
    print(f"Harmonic balance of FEBeam ({args.element}), per evaluation (best of 3):")
    print_table(rows)
    if args.branch:
        branch(args.elements, args.harmonics, args.element, args.order)


if __name__ == "__main__":
    main()
