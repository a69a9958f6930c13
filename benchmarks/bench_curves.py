"""Benchmark and acceptance measurements of the two-parameter curves (modal model, N = 6).

- the tongue (PD curve of the trivial orbit, shooting) over 0.12-0.30 g: wall time, its
  edges at 0.15 / 0.20 / 0.25 g against the linear Floquet edges
  (analysis.linear.tongue_edges, Magnus), its minimum against the linear threshold;
- the fold curve of the period-2 branch over 0.13-0.30 g (shooting): wall time, its
  Omega at 0.15 / 0.20 / 0.25 g against the folds of the one-parameter frequency-response
  curves at those levels (analysis.frc);
- the response against the level at the fold curve's Omega at 0.15 g (frc --parameter
  level): its fold against the fold curve's a_x there;
- with --fem, the FE tongue (harmonic balance) at 8, 16 and 32 elements: its minimum,
  observed order and Richardson limit.

Wall and CPU times are printed (on a shared machine the CPU time is the fairer figure).

Run: .venv/bin/python benchmarks/bench_curves.py [--N 6] [--no-fold] [--fem]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny matrices: no BLAS threads

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

from analysis.curves import fold_curve, level_to_a_x, tongue  # noqa: E402
from analysis.frc_parameter import parameter_response  # noqa: E402
from analysis.linear import threshold, tongue_edges  # noqa: E402
from analysis.response import frequency_response  # noqa: E402
from modal_model.model import ModalBeam  # noqa: E402
from physics.case import Case  # noqa: E402
from solvers.bifurcation_curves import points_at  # noqa: E402

LEVELS = (0.15, 0.20, 0.25)


def bench_tongue(model, case):
    start, cpu = time.perf_counter(), time.process_time()
    result = tongue(model, (level_to_a_x(case, 0.12), level_to_a_x(case, 0.30)))
    print(
        f"tongue 0.12-0.30 g: {time.perf_counter() - start:.1f} s (CPU "
        f"{time.process_time() - cpu:.1f} s), {len(result.points)} "
        f"points ({result.message})"
    )
    for level in LEVELS:
        a_x = level_to_a_x(case, level)
        edges = tongue_edges(model, case.replace(a_x=a_x), xtol=1e-14)
        got = sorted(X[-1] for X in points_at(result, a_x))
        print(
            f"  {level:.2f} g: Omega {got[0]:.12f} {got[1]:.12f}, minus linear Floquet "
            f"{got[0] - edges.Omega_low:.2e} {got[1] - edges.Omega_high:.2e}"
        )
    thr = threshold(model, case)
    for sp in result.special_points:
        print(
            f"  {sp['kind']}: Omega {sp['Omega']:.12f} a_x {sp['a_x']:.14f}; minus linear "
            f"threshold {sp['Omega'] - thr['Omega']:.2e} {sp['a_x'] - thr['a_x']:.2e}"
        )


def bench_fold(model, case):
    start, cpu = time.perf_counter(), time.process_time()
    result = fold_curve(
        model.with_params(a_x=level_to_a_x(case, 0.20)),
        (level_to_a_x(case, 0.13), level_to_a_x(case, 0.30)),
    )
    print(
        f"fold curve 0.13-0.30 g: {time.perf_counter() - start:.1f} s (CPU "
        f"{time.process_time() - cpu:.1f} s; start frc "
        f"{result.meta['frc_wall_time']:.1f} s), {len(result.points)} points "
        f"({result.message}); special points {result.special_points}"
    )
    for level in LEVELS:
        a_x = level_to_a_x(case, level)
        frc = frequency_response(model.with_params(a_x=a_x))
        fold = [sp for sp in frc.branch.special_points if sp.kind == "fold"][0]
        got = [X[-1] for X in points_at(result, a_x)]
        print(
            f"  {level:.2f} g: fold curve Omega {got}, one-parameter fold "
            f"{fold.lam:.12f}, difference {min(abs(g - fold.lam) for g in got):.2e}"
        )
    return result


def bench_level(model, case, fold):
    """The response against the level at the fold curve's Omega at 0.15 g (frc
    --parameter level, started at 0.30 g) folds at 0.15 g."""
    a_x = level_to_a_x(case, 0.15)
    (X,) = points_at(fold, a_x)
    start, cpu = time.perf_counter(), time.process_time()
    response = parameter_response(
        model.with_params(a_x=level_to_a_x(case, 0.30)), "level", float(X[-1]), (0.12, 0.30)
    )
    folds = [sp["a_x"] for sp in response.to_json()["special_points"] if sp["kind"] == "fold"]
    print(
        f"response against the level at Omega = {X[-1]:.10f}, 0.12-0.30 g: "
        f"{time.perf_counter() - start:.1f} s (CPU {time.process_time() - cpu:.1f} s; start frc "
        f"{response.meta['start_frc_wall_time']:.1f} s); folds at a_x "
        f"{folds}, minus the fold curve's {[f'{f - a_x:.2e}' for f in folds]}"
    )


def bench_fem_tongue(case, elements=(1, 2, 4), harmonics: int = 6):
    """The FE tongue (harmonic balance of the mixed form, BP curve of the trivial axial
    vibration; the trivial solution converges in H at once, analysis.frc_hb) under
    mesh refinement with elements of order 4: its minimum, the observed order and the
    Richardson limit."""
    from analysis.models import ModelSpec

    minima = []
    for n_el in elements:
        model = ModelSpec("fem", n_el=n_el).build(case, harmonic_balance=True)
        start, cpu = time.perf_counter(), time.process_time()
        result = tongue(
            model,
            (level_to_a_x(case, 0.12), level_to_a_x(case, 0.30)),
            method="hb",
            n_harmonics=harmonics,
        )
        (minimum,) = [sp for sp in result.special_points if sp["kind"] == "minimum"]
        minima.append((minimum["Omega"], minimum["a_x"]))
        print(
            f"FE tongue {n_el} el., H = {harmonics}: {time.perf_counter() - start:.1f} s "
            f"(CPU {time.process_time() - cpu:.1f} s), minimum Omega {minimum['Omega']:.8f} "
            f"a_x {minimum['a_x']:.8f}"
        )
    for k, name in enumerate(("Omega", "a_x")):
        values = [m[k] for m in minima[-3:]]
        ratio = (values[0] - values[1]) / (values[1] - values[2])
        order = math.log2(ratio)
        limit = values[2] - (values[1] - values[2]) / (2.0**order - 1.0)
        print(f"  minimum {name}: observed order {order:.2f}, Richardson {limit:.8f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=6)
    parser.add_argument("--no-fold", action="store_true")
    parser.add_argument(
        "--fem", action="store_true", help="also the FE tongue, 1/2/4 el. of order 4"
    )
    args = parser.parse_args()
    case = Case.paper(level=0.20)
    model = ModalBeam(case, args.N)
    bench_tongue(model, case)
    if not args.no_fold:
        bench_level(model, case, bench_fold(model, case))
    if args.fem:
        bench_fem_tongue(case)


if __name__ == "__main__":
    main()
