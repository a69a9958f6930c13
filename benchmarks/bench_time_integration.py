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
three alternated ``--repeats`` times on a shared machine; medians and their ratios are
printed and written with the machine and commit to benchmarks/results/time_integration.json.
The default mesh is also run once in-process by the Python loop, whose tip maxima the
compiled run's must equal to 1e-10, and once with simulate's default time-step check
(200 more periods at half the step), which Exudyn's run has no counterpart of.

Run from the project root: .venv/bin/python benchmarks/bench_time_integration.py
[--repeats 3] [--periods 600]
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

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "time_integration.json"
LEVEL, OMEGA = 0.20, 3.65
MAXIMA = ("w_tip_max", "u_tip_max", "psi_tip_max")


def exudyn_run(periods: int, n_el: int, steps_per_period: int = 200) -> dict:
    """The Exudyn model of the module docstring, integrated; its tip maxima over the last
    response period and its solver counters."""
    import exudyn as exu
    import numpy as np
    import scipy.integrate
    from exudyn.itemInterface import (Cable2D, CoordinateConstraint, CoordinateSpringDamper,
                                      LoadMassProportional, MarkerBodyMass,
                                      MarkerNodeCoordinate, MassPoint2D, NodePointGround,
                                      Point2DS1, SensorNode)
    from exudyn.utilities import CreateSymbolicUserFunction

    from physics.case import Case

    case = Case.paper(level=LEVEL, Omega=OMEGA)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddMarker(MarkerNodeCoordinate(
        nodeNumber=mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0])), coordinate=0))
    le = 1.0 / n_el
    psi0 = 1.5 * 0.01                      # psi = psi0 (2 S - S^2): w_tip = 0.01 to O(psi0^3)
    nodes = []
    for i in range(n_el + 1):
        S = i * le
        x, z = (scipy.integrate.quad(lambda s, f=f: f(psi0 * (2 * s - s * s)), 0, S)[0]
                for f in (math.cos, math.sin))
        psi = psi0 * (2 * S - S * S)
        nodes.append(mbs.AddNode(Point2DS1(referenceCoordinates=[S, 0, 1, 0],
                                           initialCoordinates=[x - S, z, math.cos(psi) - 1,
                                                               math.sin(psi)])))
    EA = case.axial_stiffness
    cables = [mbs.AddObject(Cable2D(length=le, massPerLength=1.0, bendingStiffness=1.0,
                                    axialStiffness=EA, bendingDamping=case.eta_d,
                                    axialDamping=case.eta_d * EA,
                                    nodeNumbers=[nodes[i], nodes[i + 1]]))
              for i in range(n_el)]

    def coordinate(node, k):
        return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=k))

    for k in (0, 1, 3):                                      # clamp: x, z, slope z'
        mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, coordinate(nodes[0], k)]))
    for i, node in enumerate(nodes[1:], start=1):
        share = le if i < n_el else le / 2
        for k in (0, 1):
            mbs.AddObject(CoordinateSpringDamper(markerNumbers=[ground, coordinate(node, k)],
                                                 stiffness=0.0, damping=case.c_d * share))
    tip = mbs.AddObject(MassPoint2D(mass=case.gamma, nodeNumber=nodes[-1]))
    esym = exu.symbolic
    ratio, Omega = case.a_x / case.Gamma, case.Omega

    def gamma_eff(mbs, t, load):              # Gamma_eff(tau) / Gamma times -Gamma e_x
        return (1.0 - ratio * esym.sin(Omega * t)) * load

    for body in cables + [tip]:
        load = mbs.AddLoad(LoadMassProportional(
            markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)),
            loadVector=[-case.Gamma, 0, 0], loadVectorUserFunction=gamma_eff))
        mbs.SetLoadParameter(load, "loadVectorUserFunction", CreateSymbolicUserFunction(
            mbs, gamma_eff, "loadVectorUserFunction", load))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                      writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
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
    out = {"w_tip_max": float(np.max(np.abs(last[:, 2]))),
           "u_tip_max": float(np.max(-last[:, 1])),
           "psi_tip_max": float(np.max(np.abs(np.arctan2(last[:, 4], 1 + last[:, 3])))),
           "solve_time": solve_time, "steps": periods * steps_per_period,
           "version": exu.__version__}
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
    return wall, cpu, json.loads(done.stdout[done.stdout.index("{"):])


def beamcheck_command(periods: int, elements: int, check: bool = False) -> list[str]:
    """The beamcheck run; without ``check`` the same work as Exudyn's (no time-step check)."""
    return [str(Path(sys.executable).parent / "beamcheck"), "simulate", "--model", "fem",
            "--elements", str(elements), "--level", str(LEVEL), "--Omega", str(OMEGA),
            "--periods", str(periods), *([] if check else ["--no-error-check"]), "--json"]


def exudyn_command(periods: int) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), "--exudyn-run", "--periods",
            str(periods)]


def python_loop_maxima(periods: int) -> dict:
    """The default mesh's tip maxima from the Python step loop (in-process)."""
    from analysis.models import ModelSpec
    from analysis.simulate import SimulationOptions, steady_response
    from physics.case import Case

    spec = ModelSpec("fem")
    method, rho_inf = spec.default_integrator
    res = steady_response(spec.build(Case.paper(level=LEVEL, Omega=OMEGA)),
                          SimulationOptions(periods=periods, integrator=method,
                                            rho_inf=rho_inf, compiled=False))
    return {k: res[k] for k in MAXIMA}


def _machine() -> dict:
    import platform
    cpu = next((line.split(":", 1)[1].strip() for line in
                Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor()) \
        if Path("/proc/cpuinfo").exists() else platform.processor()
    return {"cpu": cpu, "cores": os.cpu_count(), "load_average": os.getloadavg()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--periods", type=int, default=600)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--exudyn-run", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.exudyn_run:
        print(json.dumps(exudyn_run(args.periods, 16)))
        return 0
    try:
        import exudyn  # noqa: F401
        skip = None
    except ImportError as err:
        skip = f"exudyn is not installed ({err}); pip install -e '.[bench]'"
        print(f"Exudyn skipped: {skip}")
    runs = {"beamcheck_fem_4x4": lambda periods: beamcheck_command(periods, 4),
            "beamcheck_fem_16x4": lambda periods: beamcheck_command(periods, 16),
            "beamcheck_fem_4x4_checked": lambda periods: beamcheck_command(periods, 4, True)}
    if skip is None:
        runs["exudyn_ancf_16"] = exudyn_command
    for command in runs.values():                          # warm-up: fills the caches
        _timed(command(2))
    walls, cpus, outputs = ({name: [] for name in runs} for _ in range(3))
    for _ in range(args.repeats):                          # alternated
        for name, command in runs.items():
            wall, cpu, outputs[name] = _timed(command(args.periods))
            walls[name].append(wall)
            cpus[name].append(cpu)
    figures = {name: {"wall_median_s": statistics.median(walls[name]), "walls_s": walls[name],
                      "cpu_median_s": statistics.median(cpus[name]), "cpus_s": cpus[name],
                      **{k: outputs[name].get(k) for k in MAXIMA + (
                          "wall_time", "n_steps", "n_newton", "solve_time", "time_step_error")
                         if k in outputs[name]}}
               for name in runs}
    reference = python_loop_maxima(args.periods)
    compiled = figures["beamcheck_fem_4x4"]
    worst = max(abs(compiled[k] - reference[k]) / abs(reference[k]) for k in MAXIMA)
    result = {"case": {"level": LEVEL, "Omega": OMEGA, "periods": args.periods},
              "figures": figures, "python_loop_maxima": reference,
              "compiled_vs_python_max_relative_difference": worst,
              "exudyn": outputs.get("exudyn_ancf_16", {}).get("version") or f"skipped: {skip}"}
    print(f"{args.periods} forcing periods at {LEVEL:.2f} g, Omega = {OMEGA}; whole processes, "
          f"median of {args.repeats} alternated runs:")
    for name, fig in figures.items():
        print(f"  {name:20s} {fig['wall_median_s']:7.2f} s wall {fig['cpu_median_s']:7.2f} s CPU"
              f"   psi_tip_max {fig.get('psi_tip_max', math.nan):.6f}")
    if skip is None:
        for name in ("beamcheck_fem_4x4", "beamcheck_fem_16x4", "beamcheck_fem_4x4_checked"):
            ratios = {kind: figures["exudyn_ancf_16"][f"{kind}_median_s"]
                      / figures[name][f"{kind}_median_s"] for kind in ("wall", "cpu")}
            result[f"exudyn_over_{name}"] = ratios
            print(f"  Exudyn / {name}: {ratios['wall']:.2f} (wall), {ratios['cpu']:.2f} (CPU)")
    print(f"  compiled against Python loop (default mesh): max relative difference of the "
          f"tip maxima {worst:.1e}")
    from solvers.provenance import provenance
    from solvers.results import to_jsonable
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(to_jsonable({**result, "machine": _machine(),
                                               "provenance": provenance()}), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
