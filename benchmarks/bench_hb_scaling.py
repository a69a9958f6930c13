"""Harmonic balance of the FE beam against its mesh: the cost of a Newton step and the
whole 0.20 g branch from 2 to 32 elements (order 4, H = 30).

Run from the project root:

    .venv/bin/python benchmarks/bench_hb_scaling.py                    # 2 ... 32 elements
    .venv/bin/python benchmarks/bench_hb_scaling.py --elements 4 16 --repeat 3

Two measurements per mesh:

- a Newton step in-process, on one thread (CPU time, best of 3, after a warm-up): the
  residual, the Jacobian (HB3) and its bordered factorisation (solvers.linalg.frontal),
  one solve, at a large lateral state of the mixed beam at 0.20 g
  (benchmarks/bench_hb.py lateral_state); and
  one evaluation of Hill's stability there (solvers.hill, both blocks, the linearisation
  assembled afresh; best of 2) with the shift-invert solves it took;
- the branch as a new user runs it (the fronts in their pool of threads,
  solvers.linalg.threads), a whole process: ``beamcheck frc --model fem
  --elements N --order 4 --harmonics 30 --level 0.20 --json`` (interpreter start, imports
  and compiled kernels loaded from their cache included), ``--repeat`` times with the
  meshes alternated (median), one after the other or (``--parallel``) all at once; its
  lateral branch's points, steps, Newton iterations and Jacobians from the JSON output.

Printed: the table, the ratios to the default mesh (ModelSpec's n_el, else the smallest)
and the exponents of power laws fitted to the Newton step, to the branch's seconds per
continuation step (its own wall time, from the JSON) and to the process's CPU seconds per
step (np.polyfit of the logs). CPU times do not depend on the load of a shared machine,
wall times do: the load average at start and end is recorded.
Writes benchmarks/results/hb_scaling.json (machine, load, commit, figures, the command
of each process).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The branch processes run as a new user's (the fronts in their pool of threads); the
#: Newton step and Hill's evaluation in this process are timed on one thread.
PROCESS_ENV = dict(os.environ)
os.environ.setdefault("BEAMCHECK_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import children  # noqa: E402
import numpy as np  # noqa: E402
from bench_auto import machine  # noqa: E402
from bench_hb import best_of, lateral_state  # noqa: E402

from analysis.models import ModelSpec  # noqa: E402
from fem.model import FEBeam  # noqa: E402
from physics.case import Case  # noqa: E402
from solvers import hill as hill_module  # noqa: E402
from solvers.hb import HarmonicBalanceProblem  # noqa: E402
from solvers.linalg import bordered_matrix, factorization  # noqa: E402
from solvers.provenance import provenance  # noqa: E402

LEVEL, ORDER, HARMONICS = 0.20, 4, 30
RESULTS = Path(__file__).parent / "results"


def newton_step(n_el: int) -> dict:
    """CPU seconds of the parts of one Newton step of the bordered system at n_el
    elements (one thread: its wall time on an idle machine)."""
    beam = FEBeam(Case.paper(level=LEVEL), n_el=n_el, order=ORDER, mixed=True)
    problem = HarmonicBalanceProblem.of(beam, HARMONICS, p=2, odd_dofs=beam.lateral_dofs)
    x, Omega = lateral_state(problem, beam), 3.7
    border = np.random.default_rng(0).standard_normal(problem.n_unknowns + 1)

    def jacobian():
        problem._linearisation_key = None  # a new point: full assembly
        return problem.jacobian(x, Omega)

    def factorise():
        return factorization(bordered_matrix(J, dR, border), problem.eliminable)

    J, dR = jacobian()
    lu = factorise()  # plans and kernels, once
    out = {"n_el": n_el, "unknowns": problem.n_unknowns, "nnz": int(J.nnz)}
    out["residual_s"], _ = best_of(lambda: problem.residual(x, Omega), clock=time.process_time)
    out["jacobian_s"], (J, dR) = best_of(jacobian, clock=time.process_time)
    out["factorisation_s"], lu = best_of(factorise, clock=time.process_time)
    out["solve_s"], _ = best_of(lambda: lu.solve(np.ones(J.shape[0] + 1)), clock=time.process_time)
    out["newton_step_s"] = out["jacobian_s"] + out["factorisation_s"] + out["solve_s"]
    out["hill_s"], out["hill_solves"] = min(hill_evaluation(problem, x, Omega) for _ in range(2))
    return out


def hill_evaluation(problem, x, Omega) -> tuple:
    """(CPU seconds, shift-invert solves) of Hill's method at (x, Omega), its blocks
    assembled from a fresh linearisation."""
    solves = []
    eigs = hill_module.spla.eigs

    def counted(op, **options):
        def matvec(v):
            solves.append(1)
            return op.matvec(v)

        return eigs(hill_module.spla.LinearOperator(op.shape, matvec, dtype=float), **options)

    hill_module.spla.eigs = counted
    try:
        start = time.process_time()
        problem._linearisation_key = None
        problem.hill(x, Omega)
        return time.process_time() - start, len(solves)
    finally:
        hill_module.spla.eigs = eigs


def branch_command(n_el: int) -> list:
    return [
        "frc",
        "--model",
        "fem",
        "--elements",
        str(n_el),
        "--order",
        str(ORDER),
        "--harmonics",
        str(HARMONICS),
        "--level",
        f"{LEVEL:.2f}",
        "--json",
    ]


def branch_processes(meshes, parallel: bool) -> dict:
    """Wall and CPU seconds of one ``beamcheck frc`` process per mesh and its branch's
    counters, the processes one after the other or (``parallel``) all at once: their
    CPU seconds are the same either way, their wall seconds only on an idle machine."""
    out = {}
    for group in [meshes] if parallel else [[n] for n in meshes]:
        started = {}
        for n_el in group:
            stdout = tempfile.TemporaryFile()
            command = [str(Path(sys.executable).with_name("beamcheck")), *branch_command(n_el)]
            child = children.start(
                command, stdout=stdout, stderr=subprocess.DEVNULL, env=PROCESS_ENV
            )
            started[child.launcher.pid] = (n_el, stdout, child)
        while started:
            pid, _, _ = os.wait4(-1, 0)
            n_el, stdout, child = started.pop(pid)
            figures = child.figures()
            stdout.seek(0)
            counters = json.loads(stdout.read())["counters"] if figures["exit"] == 0 else {}
            out[n_el] = {
                "exit": figures["exit"],
                "wall_s": figures["wall"],
                "cpu_s": figures["cpu"],
                "max_rss_mb": figures["max_rss_mb"],
                **{
                    k: counters.get(k)
                    for k in ("n_points", "n_steps", "n_newton", "n_jacobian", "wall_time")
                },
            }
    return out


def exponent(n_el, seconds) -> float | None:
    """The exponent of the power law seconds ~ n_el^k fitted to the logs."""
    ok = [(n, s) for n, s in zip(n_el, seconds) if s]
    if len(ok) < 2:
        return None
    n, s = np.log(np.array(ok, dtype=float)).T
    return float(np.polyfit(n, s, 1)[0])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[2, 4, 8, 16, 32])
    parser.add_argument(
        "--repeat", type=int, default=1, help="whole-process runs per mesh, alternated (median)"
    )
    parser.add_argument("--no-branch", action="store_true", help="the Newton steps only")
    parser.add_argument(
        "--parallel",
        action="store_true",
        help="the meshes' processes at once (CPU times only are comparable)",
    )
    args = parser.parse_args(argv)
    load_at_start = os.getloadavg()
    meshes = sorted(set(args.elements))
    runs = {n: [] for n in meshes}
    for _ in range(0 if args.no_branch else args.repeat):
        for n, run in branch_processes(meshes, args.parallel).items():
            runs[n].append(run)
    steps = {n: newton_step(n) for n in meshes}
    figures = []
    print(
        f"{'n_el':>4} {'unknowns':>8} {'Newton step':>11} {'Hill':>7} {'points':>6} {'steps':>5} "
        f"{'Newton':>6} {'Jacobians':>9} {'s/step':>7} {'process':>8} {'CPU':>7} "
        f"{'CPU/step':>8}"
    )
    for n in meshes:
        row = dict(steps[n])
        ok = [r for r in runs[n] if r["exit"] == 0]
        if ok:
            median = {
                k: float(np.median([r[k] for r in ok])) for k in ("wall_s", "cpu_s", "wall_time")
            }
            last = ok[-1]
            row.update(
                points=last["n_points"],
                steps=last["n_steps"],
                newton=last["n_newton"],
                jacobians=last["n_jacobian"],
                process_wall_s=median["wall_s"],
                process_cpu_s=median["cpu_s"],
                branch_s_per_step=median["wall_time"] / last["n_steps"],
                process_cpu_s_per_step=median["cpu_s"] / last["n_steps"],
                runs=runs[n],
                command="beamcheck " + " ".join(branch_command(n)),
            )
        figures.append(row)
        print(
            f"{n:>4} {row['unknowns']:>8} {row['newton_step_s']:>10.3f}s {row['hill_s']:>6.2f}s "
            f"{row.get('points', '-'):>6} {row.get('steps', '-'):>5} "
            f"{row.get('newton', '-'):>6} {row.get('jacobians', '-'):>9} "
            f"{row.get('branch_s_per_step', float('nan')):>7.3f} "
            f"{row.get('process_wall_s', float('nan')):>7.1f}s "
            f"{row.get('process_cpu_s', float('nan')):>6.1f}s "
            f"{row.get('process_cpu_s_per_step', float('nan')):>7.2f}s"
        )
    first = next((r for r in figures if r["n_el"] == ModelSpec.n_el), figures[0])
    ratios = [
        {
            "n_el": r["n_el"],
            "to_n_el": first["n_el"],
            "newton_step": r["newton_step_s"] / first["newton_step_s"],
            "hill": r["hill_s"] / first["hill_s"],
            **(
                {
                    "process_wall": r["process_wall_s"] / first["process_wall_s"],
                    "process_cpu": r["process_cpu_s"] / first["process_cpu_s"],
                    "points": r["points"] / first["points"],
                }
                if "points" in r and "points" in first
                else {}
            ),
        }
        for r in figures
        if r is not first
    ]
    fits = {
        "newton_step": exponent(meshes, [r["newton_step_s"] for r in figures]),
        "hill": exponent(meshes, [r["hill_s"] for r in figures]),
        "branch_s_per_step": exponent(meshes, [r.get("branch_s_per_step") for r in figures]),
        "process_cpu_s_per_step": exponent(
            meshes, [r.get("process_cpu_s_per_step") for r in figures]
        ),
    }
    for r in ratios:
        print(
            f"{r['n_el']:>4} / {r['to_n_el']} elements: Newton step x{r['newton_step']:.2f}, "
            f"Hill x{r['hill']:.2f}"
            + (
                f", process wall x{r['process_wall']:.2f}, CPU x{r['process_cpu']:.2f}, "
                f"points x{r['points']:.2f}"
                if "points" in r
                else ""
            )
        )
    print(
        "power-law exponents (seconds ~ n_el^k): "
        + ", ".join(f"{k} {v:.2f}" for k, v in fits.items() if v is not None)
    )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / ".gitignore").write_text("*\n")
    command = " ".join(
        ["python benchmarks/bench_hb_scaling.py", *(sys.argv[1:] if argv is None else argv)]
    )
    out = {
        "benchmark": "bench_hb_scaling",
        "command": command,
        "level_g_rms": LEVEL,
        "order": ORDER,
        "n_harmonics": HARMONICS,
        "machine": {**machine(), "load_average_at_start": load_at_start},
        "provenance": provenance(),
        "figures": figures,
        "ratios": ratios,
        "exponents": fits,
    }
    (RESULTS / "hb_scaling.json").write_text(json.dumps(out, indent=2, allow_nan=False))
    print(f"wrote {RESULTS / 'hb_scaling.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
