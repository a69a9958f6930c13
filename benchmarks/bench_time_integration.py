"""Whole-process cost of ``beamcheck simulate --model fem`` against Exudyn's ANCF cable.

The run: the paper's beam at 0.20 g, Omega = 3.65, 600 forcing periods from a first-mode
start of tip deflection 0.01 L. beamcheck integrates its default FE mesh (4 Simo-Reissner
elements of order 4, 48 unknowns) and 16 elements of order 4 (192 unknowns) by
generalized-alpha (rho_inf = 0.95) at 100 steps per forcing period in its compiled loop.
Exudyn (C++, ``pip install exudyn``, the ``bench`` extra) integrates 16 ANCFCable2D
elements (66 coordinates) with the tip mass as a mass point, gravity and the base
excitation as one mass-proportional load per body in the clamp frame (a symbolic, i.e.
compiled, user function of time), Kelvin-Voigt damping as the cable's bending and axial
damping and the viscous damping as nodal dampers (the distributed c_d lumped on the
nodes), by its generalized-alpha solver (spectral radius 0.95, modified Newton) at 200
steps per forcing period, in the same dimensionless units (L = m = EI = 1). Its Newton
tolerance is relative 1e-6: at its default, 1e-8, Newton stalls at ~1e-7 on this beam's
axial stiffness (EA L^2 / EI = 1.07e7) and the adaptive step falls to ~1e-4 of the period.

Each process is timed whole (start to exit, imports and model set-up included), the
runs alternated ``--repeats`` times on a shared machine; CPU times (user + system) do not
depend on the machine's load, wall times do. Medians and the ratios Exudyn / beamcheck
are printed and written with the machine (load averages at start and end), the commit
and the command to benchmarks/results/time_integration.json. The default mesh is also
run once in-process by the Python loop, whose tip maxima the compiled run's must equal to
1e-10, and once with simulate's default time-step check (a third more periods at half
the step), which Exudyn's run has no counterpart of. Without Exudyn its runs are skipped,
and the reason is written.

Run from the project root:

    .venv/bin/python benchmarks/bench_time_integration.py [--repeats 3] [--periods 600]
                                                          [--n-el 4 16]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from analysis.simulate import AMPLITUDES, SimulationOptions, steady_response  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
LEVEL, OMEGA = 0.20, 3.65


def exudyn_run(periods: int, n_el: int, steps_per_period: int = 200) -> dict:
    """The Exudyn model of the module docstring, integrated; its tip maxima over the last
    response period and its solver counters."""
    import exudyn as exu
    import numpy as np
    import scipy.integrate
    from exudyn.itemInterface import (
        Cable2D,
        CoordinateConstraint,
        CoordinateSpringDamper,
        LoadMassProportional,
        MarkerBodyMass,
        MarkerNodeCoordinate,
        MassPoint2D,
        NodePointGround,
        Point2DS1,
        SensorNode,
    )
    from exudyn.utilities import CreateSymbolicUserFunction

    from physics.case import Case

    case = Case.paper(level=LEVEL, Omega=OMEGA)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddMarker(
        MarkerNodeCoordinate(
            nodeNumber=mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0])), coordinate=0
        )
    )
    le = 1.0 / n_el
    psi0 = 1.5 * 0.01  # psi = psi0 (2 S - S^2): w_tip = 0.01 to O(psi0^3)
    nodes = []
    for i in range(n_el + 1):
        S = i * le
        x, z = (
            scipy.integrate.quad(lambda s, f=f: f(psi0 * (2 * s - s * s)), 0, S)[0]
            for f in (math.cos, math.sin)
        )
        psi = psi0 * (2 * S - S * S)
        nodes.append(
            mbs.AddNode(
                Point2DS1(
                    referenceCoordinates=[S, 0, 1, 0],
                    initialCoordinates=[x - S, z, math.cos(psi) - 1, math.sin(psi)],
                )
            )
        )
    EA = case.axial_stiffness
    cables = [
        mbs.AddObject(
            Cable2D(
                length=le,
                massPerLength=1.0,
                bendingStiffness=1.0,
                axialStiffness=EA,
                bendingDamping=case.eta_d,
                axialDamping=case.eta_d * EA,
                nodeNumbers=[nodes[i], nodes[i + 1]],
            )
        )
        for i in range(n_el)
    ]

    def coordinate(node, k):
        return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=k))

    for k in (0, 1, 3):  # clamp: x, z, slope z'
        mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, coordinate(nodes[0], k)]))
    for i, node in enumerate(nodes[1:], start=1):
        share = le if i < n_el else le / 2
        for k in (0, 1):
            mbs.AddObject(
                CoordinateSpringDamper(
                    markerNumbers=[ground, coordinate(node, k)],
                    stiffness=0.0,
                    damping=case.c_d * share,
                )
            )
    tip = mbs.AddObject(MassPoint2D(mass=case.tip_mass_ratio, nodeNumber=nodes[-1]))
    esym = exu.symbolic
    ratio, Omega = case.a_x / case.Gamma, case.Omega

    def gamma_eff(mbs, t, load):  # Gamma_eff(tau) / Gamma times -Gamma e_x
        return (1.0 - ratio * esym.sin(Omega * t)) * load

    for body in cables + [tip]:
        load = mbs.AddLoad(
            LoadMassProportional(
                markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)),
                loadVector=[-case.Gamma, 0, 0],
                loadVectorUserFunction=gamma_eff,
            )
        )
        mbs.SetLoadParameter(
            load,
            "loadVectorUserFunction",
            CreateSymbolicUserFunction(mbs, gamma_eff, "loadVectorUserFunction", load),
        )
    sensor = mbs.AddSensor(
        SensorNode(
            nodeNumber=nodes[-1],
            storeInternal=True,
            writeToFile=False,
            outputVariableType=exu.OutputVariableType.Coordinates,
        )
    )
    mbs.Assemble()
    T = case.forcing_period
    settings = exu.SimulationSettings()
    settings.timeIntegration.numberOfSteps = periods * steps_per_period
    settings.timeIntegration.endTime = periods * T
    settings.timeIntegration.generalizedAlpha.spectralRadius = 0.95
    settings.timeIntegration.newton.useModifiedNewton = True
    settings.timeIntegration.newton.relativeTolerance = 1e-6
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = T / steps_per_period
    start = time.perf_counter()
    mbs.SolveDynamic(settings)
    solve_time = time.perf_counter() - start
    data = mbs.GetSensorStoredData(sensor)
    last = data[data[:, 0] >= data[-1, 0] - 2 * T * (1 + 1e-9)]
    out = {
        "w_tip_max": float(np.max(np.abs(last[:, 2]))),
        "u_tip_max": float(np.max(-last[:, 1])),
        "psi_tip_max": float(np.max(np.abs(np.arctan2(last[:, 4], 1 + last[:, 3])))),
        "solve_time": solve_time,
        "steps": periods * steps_per_period,
        "version": exu.__version__,
    }
    solver = mbs.sys.get("dynamicSolver")
    if solver is not None:
        out["n_newton"] = int(solver.it.newtonStepsCount)
    return out


def _timed(command: list[str]) -> tuple[float, float, dict]:
    """(wall and CPU seconds of the whole process, its JSON output), with Python's
    bytecode cache on, as an ordinary installation has it (a first, untimed run of each
    command fills it and numba's cache)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads(done.stdout[done.stdout.index("{") :])


def beamcheck_command(periods: int, elements: int, check: bool = False) -> list[str]:
    """The beamcheck run; without ``check`` the same work as Exudyn's (no time-step check)."""
    return [
        str(Path(sys.executable).parent / "beamcheck"),
        "simulate",
        "--model",
        "fem",
        "--elements",
        str(elements),
        "--level",
        str(LEVEL),
        "--Omega",
        str(OMEGA),
        "--periods",
        str(periods),
        *([] if check else ["--no-error-check"]),
        "--json",
    ]


def exudyn_command(periods: int) -> list[str]:
    return [
        sys.executable,
        str(Path(__file__).resolve()),
        "--exudyn-run",
        "--periods",
        str(periods),
    ]


def python_loop_maxima(periods: int) -> dict:
    """The default mesh's tip maxima from the Python step loop (in-process)."""
    from analysis.models import ModelSpec
    from physics.case import Case

    spec = ModelSpec("fem")
    method, rho_inf = spec.default_integrator
    res = steady_response(
        spec.build(Case.paper(level=LEVEL, Omega=OMEGA)),
        SimulationOptions(periods=periods, integrator=method, rho_inf=rho_inf, compiled=False),
    )
    return {k: res[k] for k in AMPLITUDES}


def _cpu_model() -> str:
    import platform

    info = Path("/proc/cpuinfo")
    names = [
        line.partition(":")[2].strip()
        for line in (info.read_text().splitlines() if info.is_file() else [])
        if line.startswith("model name")
    ]
    return names[0] if names else platform.processor()


def _runs(args, exudyn_missing: str | None) -> dict:
    """name -> (command of a given number of periods, its description)."""
    runs = {
        f"beamcheck_fem_{n}x4": (
            lambda periods, n=n: beamcheck_command(periods, n),
            f"beamcheck, {n} elements of order 4",
        )
        for n in args.n_el
    }
    runs["beamcheck_fem_4x4_checked"] = (
        lambda periods: beamcheck_command(periods, 4, True),
        "beamcheck, 4 elements of order 4, time-step check",
    )
    if exudyn_missing is None:
        runs["exudyn_ancf_16"] = (exudyn_command, "Exudyn, 16 ANCF cable elements")
    return runs


def _figures(runs: dict, repeats: int, periods: int) -> list[dict]:
    for command, _ in runs.values():  # warm-up: fills the caches
        _timed(command(2))
    walls, cpus, outputs = ({name: [] for name in runs} for _ in range(3))
    for _ in range(repeats):  # alternated
        for name, (command, _) in runs.items():
            wall, cpu, outputs[name] = _timed(command(periods))
            walls[name].append(wall)
            cpus[name].append(cpu)
    keep = AMPLITUDES + ("n_steps", "n_newton", "solve_time", "relative_time_step_error")
    return [
        {
            "run": name,
            "what": what,
            "wall": statistics.median(walls[name]),
            "cpu": statistics.median(cpus[name]),
            "walls": walls[name],
            "cpus": cpus[name],
            **{k: outputs[name][k] for k in keep if k in outputs[name]},
        }
        for name, (_, what) in runs.items()
    ]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--periods", type=int, default=600)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument(
        "--n-el",
        dest="n_el",
        type=int,
        nargs="+",
        default=[4, 16],
        help="beamcheck meshes (elements of order 4) to time; 4 is the default",
    )
    p.add_argument("--exudyn-run", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.exudyn_run:
        print(json.dumps(exudyn_run(args.periods, 16)))
        return 0
    try:
        import exudyn

        missing, version = None, exudyn.__version__
    except ImportError as err:
        missing, version = f"exudyn is not installed ({err}); pip install -e '.[bench]'", None
        print(f"bench_time_integration: Exudyn skipped: {missing}")
    load_at_start = os.getloadavg()
    figures = _figures(_runs(args, missing), args.repeats, args.periods)
    by_run = {row["run"]: row for row in figures}
    reference = python_loop_maxima(args.periods)
    worst = max(
        abs(by_run["beamcheck_fem_4x4"][k] - reference[k]) / abs(reference[k]) for k in AMPLITUDES
    )
    print(
        f"{args.periods} forcing periods at {LEVEL:.2f} g, Omega = {OMEGA}; whole processes, "
        f"median of {args.repeats} alternated runs:"
    )
    for row in figures:
        print(
            f"  {row['run']:26s} {row['wall']:7.2f} s wall {row['cpu']:7.2f} s CPU"
            f"   psi_tip_max {row.get('psi_tip_max', math.nan):.6f}"
        )
    ratios = []
    if missing is None:
        for row in figures:
            if row["run"].startswith("beamcheck"):
                ratio = {
                    "ratio": f"exudyn_ancf_16 / {row['run']}",
                    **{k: by_run["exudyn_ancf_16"][k] / row[k] for k in ("wall", "cpu")},
                }
                ratios.append(ratio)
                print(f"  {ratio['ratio']}: {ratio['wall']:.2f} (wall), {ratio['cpu']:.2f} (CPU)")
    print(
        f"  compiled against Python loop (default mesh): max relative difference of the "
        f"tip maxima {worst:.1e}"
    )
    from solvers.provenance import provenance
    from solvers.results import to_jsonable

    out = {
        "benchmark": "bench_time_integration",
        "command": " ".join(
            [
                "python benchmarks/bench_time_integration.py",
                *(argv if argv is not None else sys.argv[1:]),
            ]
        ),
        "case": {"level_g_rms": LEVEL, "Omega": OMEGA, "periods": args.periods},
        "machine": {
            "cpu": _cpu_model(),
            "cores": os.cpu_count(),
            "load_average_at_start": load_at_start,
            "load_average_at_end": os.getloadavg(),
            "omp_threads": os.environ.get("OMP_NUM_THREADS", "unset"),
            "exudyn": version or f"skipped: {missing}",
        },
        "provenance": provenance(),
        "figures": figures,
        "ratios": ratios,
        "python_loop": {**reference, "compiled_max_relative_difference": worst},
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / ".gitignore").write_text("*\n")
    (RESULTS / "time_integration.json").write_text(json.dumps(to_jsonable(out), indent=2))
    print(f"wrote {RESULTS / 'time_integration.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
