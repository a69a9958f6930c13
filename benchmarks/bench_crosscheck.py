"""Cost of the modal side of ``beamcheck crosscheck``: per N, the harmonic-balance branch
(H = 40), the location of its amplitude extrema, the threshold and the tongue edges.

Run from the project root:

    .venv/bin/python benchmarks/bench_crosscheck.py            # N = 6 and 20
    .venv/bin/python benchmarks/bench_crosscheck.py --N 6,12,20

Prints wall-clock times only (no assertions); their sum over the N-sequence (divided by
the workers) is the cold-cache time of the modal side.
"""

from __future__ import annotations

import argparse
import logging
import time

from analysis.frc_hb import frequency_response_hb
from analysis.models import ModelSpec
from modal_model.model import ModalBeam
from physics.case import Case
from solvers.extrema import locate_extrema
from verification.evaluations import instability_threshold, tongue


def timed(f):
    start = time.perf_counter()
    out = f()
    return time.perf_counter() - start, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", default="6,20", help="comma list of N")
    parser.add_argument("--harmonics", type=int, default=40)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    case = Case.paper(level=0.20)
    print(
        f"{'N':>3} {'branch':>8} {'points':>6} {'extrema':>8} {'threshold':>9} {'tongue':>7}  (s)"
    )
    for N in (int(n) for n in args.N.split(",")):
        spec = ModelSpec("modal", N=N)
        t_branch, res = timed(
            lambda: frequency_response_hb(ModalBeam(case, N), n_harmonics=args.harmonics)
        )
        t_ext, _ = timed(lambda: locate_extrema(res.problem, res.branch, res.options))
        t_thr, _ = timed(lambda: instability_threshold(spec, case, 256))
        t_tongue, _ = timed(lambda: tongue(spec, case, 256))
        print(
            f"{N:3d} {t_branch:8.1f} {len(res.branch.points):6d} {t_ext:8.1f} {t_thr:9.1f} "
            f"{t_tongue:7.1f}"
        )


if __name__ == "__main__":
    main()
