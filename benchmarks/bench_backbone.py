"""The cost of a backbone: the first mode of the default beam from the linear limit to a tip
rotation of 2 rad, by harmonic balance for the modal model (N = 6) and the FE model (its
default mesh), and by shooting for the modal model, at the command's defaults.

Run from the project root:

    .venv/bin/python benchmarks/bench_backbone.py
    .venv/bin/python benchmarks/bench_backbone.py --end 0.9 --skip-fem

Each run is warmed up on a small family first (loading the compiled kernels does not
count). One thread each; CPU times do not depend on the load of a shared machine, wall
times do. Printed: wall and CPU time, points and CPU time per point, and the ratios to the
modal harmonic-balance backbone. Writes benchmarks/results/backbone.json (machine, commit,
load, figures).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from analysis.backbone import backbone  # noqa: E402
from analysis.models import ModelSpec  # noqa: E402
from physics import Case  # noqa: E402
from solvers.provenance import provenance  # noqa: E402

RESULTS = Path(__file__).parent / "results"
RUNS = {
    "modal N=6 hb": (ModelSpec("modal", N=6), "hb"),
    "modal N=6 shooting": (ModelSpec("modal", N=6), "shooting"),
    "FE default hb": (ModelSpec("fem"), "hb"),
}


def time_run(spec: ModelSpec, method: str, end: float) -> dict:
    backbone(
        spec if spec.model == "modal" else ModelSpec("fem", n_el=1, order=3),
        Case.paper(),
        amplitude_range=(0.0, 0.05),
        method=method,
    )  # warm-up
    wall, cpu = time.perf_counter(), time.process_time()
    res = backbone(spec, Case.paper(), amplitude_range=(0.0, end), method=method)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    n = len(res.branch.points)
    return {
        "success": res.success,
        "message": res.message,
        "wall": wall,
        "cpu": cpu,
        "points": n,
        "cpu_per_point": cpu / max(n, 1),
        "label": spec.label(),
        "at_amplitudes": res.at_amplitudes(),
    }


def _cpu_name() -> str:
    info = Path("/proc/cpuinfo")
    lines = info.read_text().splitlines() if info.is_file() else []
    return next(
        (line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")),
        platform.processor(),
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--end", type=float, default=2.0, help="amplitude [rad] (default 2)")
    parser.add_argument("--skip-fem", action="store_true", help="the modal runs only")
    args = parser.parse_args(argv)
    load_at_start = os.getloadavg()
    figures = {}
    for name, (spec, method) in RUNS.items():
        if args.skip_fem and spec.model == "fem":
            continue
        figures[name] = time_run(spec, method, args.end)
        f = figures[name]
        print(
            f"{name:>20}: {f['wall']:7.1f} s wall, {f['cpu']:7.1f} s CPU, {f['points']} "
            f"points, {f['cpu_per_point']:.3f} s CPU per point ({f['message']})",
            flush=True,
        )
    base = figures["modal N=6 hb"]["cpu"]
    ratios = {name: f["cpu"] / base for name, f in figures.items()}
    for name, ratio in ratios.items():
        print(f"{name:>20}: {ratio:6.2f} x the CPU time of the modal harmonic balance")
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / ".gitignore").write_text("*\n")
    out = {
        "end": args.end,
        "figures": figures,
        "cpu_ratios": ratios,
        "machine": {
            "cpu": _cpu_name(),
            "cores": os.cpu_count(),
            "load_average_at_start": load_at_start,
            "load_average_at_end": os.getloadavg(),
        },
        "provenance": provenance(),
    }
    (RESULTS / "backbone.json").write_text(json.dumps(out, indent=2))
    print(f"wrote {RESULTS / 'backbone.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
