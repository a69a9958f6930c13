"""AUTO-07p against beamcheck: the same 0.20 g frequency-response branch of the modal model
timed by the paper's tool and by beamcheck's shooting and harmonic balance, side by side
in one run on one machine.

Run from the project root:

    .venv/bin/python benchmarks/bench_auto.py                  # N = 6, 12, 16
    .venv/bin/python benchmarks/bench_auto.py --N 6 --processes 6

For each N: AUTO-07p (analysis.auto07p with its default constants and exact derivatives;
the driver's wall and CPU time with AUTO's executable, the build apart), AUTO-07p with
the tolerances of its demos (EPSL = EPSU = 1e-7, EPSS = 1e-5: PD points to ~1e-5 only),
beamcheck's shooting and harmonic balance (their defaults, and harmonic balance at
EQUAL_ACCURACY_H; warmed up at N = 2, so that loading the compiled kernels does not
count), each with its fold Omega and fold tip rotation minus AUTO-07p's. One thread
each; CPU times do not depend on the load of a shared machine, wall times do. Printed:
the times and the ratios AUTO / beamcheck; ``--processes`` adds whole processes
(``beamcheck auto`` against ``beamcheck frc``, by its default, harmonic balance at
EQUAL_ACCURACY_H, and by shooting, interpreter start and imports included). Writes
benchmarks/results/auto.json (machine, commit, figures). Without AUTO-07p it says so and
writes nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import children  # noqa: E402

from analysis.auto07p.export import AutoOptions  # noqa: E402
from analysis.auto07p.response import frequency_response_auto  # noqa: E402
from analysis.auto07p.run import auto_missing  # noqa: E402
from analysis.response import MODAL_HARMONICS, frequency_response  # noqa: E402
from modal_model import ModalBeam  # noqa: E402
from physics import Case  # noqa: E402
from solvers.provenance import provenance  # noqa: E402

LEVEL = 0.20
#: H of the harmonic balance at equal accuracy: the modal model's default
#: (analysis.response.MODAL_HARMONICS), whose fold Omega and fold values lie within 2e-9
#: of the step-converged shooting at N = 6, where AUTO-07p's defaults (NTST = 100,
#: NCOL = 4) are within 4e-8; frequency_response's own default H = 30 leaves 7e-7 in the
#: fold Omega and 2e-5 in the tip rotation there.
EQUAL_ACCURACY_H = MODAL_HARMONICS
RESULTS = Path(__file__).parent / "results"
#: The constants of AUTO's demos (most use these tolerances).
DEMO_TOLERANCES = AutoOptions(epsl=1e-7, epsu=1e-7, epss=1e-5)


def time_auto(beam, options: AutoOptions) -> dict:
    frc = frequency_response_auto(beam, options)
    times = frc.meta["auto07p"]["times"]
    return {
        "success": frc.success,
        "wall": times["driver"],
        "cpu": times["driver_cpu"],
        "build_wall": times["build"],
        "build_cpu": times["build_cpu"],
        "auto_reported": times["auto_total"],
        "points": len(frc.branch.points) if frc.branch else 0,
        **_fold(frc),
    }


def time_beamcheck(beam, method: str, **options) -> dict:
    wall, cpu = time.perf_counter(), time.process_time()
    frc = frequency_response(beam, method, **options)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {
        "success": frc.success,
        "wall": wall,
        "cpu": cpu,
        "points": len(frc.branch.points) if frc.branch else 0,
        **_fold(frc),
    }


def _fold(frc) -> dict:
    """{"fold_Omega", "fold_psi"}: the (largest) fold of the branch and its tip rotation."""
    folds = [sp for sp in (frc.branch.special_points if frc.branch else []) if sp.kind == "fold"]
    fold = max(folds, key=lambda sp: sp.lam, default=None)
    if fold is None:
        return {"fold_Omega": None, "fold_psi": None}
    return {"fold_Omega": fold.lam, "fold_psi": fold.record.get("psi_tip_max")}


def _minus(a, b):
    return None if a is None or b is None else a - b


def _number(value, spec: str) -> str:
    width = spec.split(".")[0]
    return f"{'-':>{width}}" if value is None else format(value, spec)


def time_process(argv: list) -> dict:
    """Wall, CPU time and peak memory of one ``beamcheck`` process (benchmarks.children)."""
    command = [str(Path(sys.executable).with_name("beamcheck")), *argv, "--json"]
    child = children.start(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return {"command": " ".join(["beamcheck", *argv]), **child.wait()}


def machine() -> dict:
    cpu = (
        next(
            (
                line.split(":", 1)[1].strip()
                for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")
            ),
            platform.processor(),
        )
        if Path("/proc/cpuinfo").is_file()
        else platform.processor()
    )
    version = (
        subprocess.run(
            ["dpkg-query", "-W", "-f", "${Version}", "auto-07p"], capture_output=True, text=True
        ).stdout
        or "unknown"
    )
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average_at_end": os.getloadavg(),
        "auto07p": version,
        "omp_threads": os.environ["OMP_NUM_THREADS"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, nargs="+", default=[6, 12, 16])
    parser.add_argument(
        "--processes",
        type=int,
        nargs="*",
        default=[],
        help="N of the whole-process comparison (default none)",
    )
    args = parser.parse_args(argv)
    missing = auto_missing()
    if missing:
        print(f"bench_auto: skipped: {missing}")
        return 0
    load_at_start = os.getloadavg()
    case = Case.paper(level=LEVEL)
    warm = ModalBeam(case, n_modes=2)
    for method in ("shooting", "hb"):
        frequency_response(warm, method)
    figures, ratios, processes = [], [], []
    print(
        f"{'N':>3} {'solver':<24} {'wall [s]':>9} {'CPU [s]':>9} {'points':>7} "
        f"{'fold Omega':>14} {'- AUTO':>9} {'fold psi - AUTO':>16}"
    )
    for N in args.N:
        beam = ModalBeam(case, n_modes=N)
        rows = {
            "auto07p": time_auto(beam, AutoOptions()),
            "auto07p_demo_tolerances": time_auto(beam, DEMO_TOLERANCES),
            "shooting": time_beamcheck(beam, "shooting"),
            "hb": time_beamcheck(beam, "hb"),
            "hb_equal_accuracy": time_beamcheck(beam, "hb", n_harmonics=EQUAL_ACCURACY_H),
        }
        for solver, row in rows.items():
            row["fold_Omega_minus_auto07p"], row["fold_psi_minus_auto07p"] = (
                _minus(row[key], rows["auto07p"][key]) for key in ("fold_Omega", "fold_psi")
            )
            print(
                f"{N:>3} {solver:<24} {row['wall']:>9.2f} {row['cpu']:>9.2f} "
                f"{row['points']:>7} {_number(row['fold_Omega'], '14.10f')} "
                f"{_number(row['fold_Omega_minus_auto07p'], '9.1e')} "
                f"{_number(row['fold_psi_minus_auto07p'], '16.1e')}"
            )
            figures.append({"N": N, "solver": solver, **row})
        for method in ("shooting", "hb", "hb_equal_accuracy"):
            wall, cpu = (rows["auto07p"][k] / rows[method][k] for k in ("wall", "cpu"))
            ratios.append({"N": N, "ratio": f"auto07p / {method}", "wall": wall, "cpu": cpu})
            print(f"{N:>3} AUTO-07p / {method:<17} wall {wall:6.2f}  CPU {cpu:6.2f}")
    for N in args.processes:
        common = ["--N", str(N), "--level", str(LEVEL)]
        shooting = ["--method", "shooting"]  # frc's default is hb at EQUAL_ACCURACY_H
        for argv in (["auto", *common], ["frc", *common], ["frc", *common, *shooting]):
            processes.append({"N": N, **time_process(argv)})
            p = processes[-1]
            print(
                f"{p['command']:<45} wall {p['wall']:8.2f} s  CPU {p['cpu']:8.2f} s  "
                f"max RSS {p['max_rss_mb']:6.0f} MB  exit {p['exit']}"
            )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / ".gitignore").write_text("*\n")
    out = {
        "benchmark": "bench_auto",
        "level_g_rms": LEVEL,
        "machine": {**machine(), "load_average_at_start": load_at_start},
        "provenance": provenance(),
        "auto_options": dataclasses.asdict(AutoOptions()),
        "figures": figures,
        "ratios": ratios,
        "processes": processes,
    }
    (RESULTS / "auto.json").write_text(json.dumps(out, indent=2))
    print(f"wrote {RESULTS / 'auto.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
