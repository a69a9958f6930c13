"""The frequency-response curve of the modal model computed by AUTO-07p, in beamcheck's
result format (:class:`analysis.frc.FrequencyResponse`: the trivial branch with its PD
points, the period-2 branch with its fold and branch point; the JSON of ``beamcheck frc``).

AUTO continues the autonomous system of analysis.auto07p.export by orthogonal collocation
and reports, for every point, the tip maxima of its solution measures (PVLS) and its
Floquet multipliers (the diagnostics, 6 digits). The autonomous system has two
multipliers more than the beam: 1 (any autonomous orbit) and exp(-2 T) (the forcing
oscillator's limit cycle, r' = r (1 - r^2)); they are removed, what remains are the
multipliers of the beam's monodromy over the period T, the ones shooting computes.
Stability is AUTO's own verdict (the sign of PT).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from analysis.auto07p.export import AutoOptions, export
from analysis.auto07p.read import (
    END_TYPES,
    SPECIAL_TYPES,
    collocation_states,
    read_diagram,
    read_multipliers,
    read_solutions,
)
from analysis.auto07p.run import find_auto, run_driver
from analysis.frc import FrequencyResponse, outcome_message
from physics.errors import NumericalFailure
from solvers.floquet import classify
from solvers.results import Branch, BranchPoint, PeriodicOrbit, SpecialPoint

#: Stability within this distance of the unit circle is "marginal": AUTO prints the
#: multipliers with 6 significant digits.
MULTIPLIER_TOL = 1e-5


def frequency_response_auto(
    beam,
    options: AutoOptions | None = None,
    Omega_range: tuple | None = None,
    directory=None,
    timeout: float | None = None,
) -> FrequencyResponse:
    """The period-2 frequency-response branch of ``beam`` (a ModalBeam) by AUTO-07p.

    Parameters
    ----------
    beam : ModalBeam; its case, N and quadrature are exported as they are.
    options : AutoOptions (NTST, NCOL, tolerances, steps; default its defaults).
    Omega_range : (Omega_min, Omega_max) of the tongue search (default: that of
        analysis.frc, 0.97 to 1.03 times 2 omega_1).
    directory : where the files and AUTO's output stay; default a temporary directory,
        removed afterwards.
    timeout : seconds the driver may take (default: no limit).

    Returns
    -------
    FrequencyResponse : ``success`` when the period-2 branch closed on the upper PD
        point; ``wall_time`` is the driver's (AUTO's two runs), ``meta["auto07p"]`` has
        the options, windows and the build and run times.

    Raises
    ------
    AutoNotFound : AUTO-07p or gfortran missing (analysis.auto07p.run.find_auto).
    NumericalFailure : the equations did not build, or AUTO failed before the trivial
        branch was written.
    """
    installation = find_auto()
    if directory is not None:
        return _respond(
            beam, options, Omega_range, Path(directory), installation, timeout, kept=True
        )
    with tempfile.TemporaryDirectory(prefix="beamcheck-auto07p-") as tmp:
        return _respond(beam, options, Omega_range, Path(tmp), installation, timeout, kept=False)


def _respond(beam, options, Omega_range, directory: Path, installation, timeout, kept):
    files = export(beam, directory, options, Omega_range)
    run = run_driver(files, installation, timeout)
    described = files.to_dict()
    meta = {
        "case": beam.params.to_dict(),
        "n_modes": beam.n_dof,
        "n_quad": beam.n_quad,
        "auto07p": {
            "options": described["options"],
            "windows": described["windows"],
            "directory": str(directory) if kept else None,
            "times": run.times(),
            "auto_dir": str(installation.auto_dir),
        },
    }
    if not (directory / "b.trivial").is_file():
        raise NumericalFailure(
            f"AUTO-07p wrote no trivial branch in {directory}:\n{run.log[-2000:]}"
        )
    trivial = read_branch(directory, "trivial", beam)
    pds = [sp for sp in trivial.special_points if sp.kind == "PD"]
    if len(pds) < 2:
        windows = files.windows
        message = (
            f"found {len(pds)} period-doubling points of the trivial solution in "
            f"Omega in [{windows.Omega_min:.6g}, {windows.Omega_max:.6g}]: no "
            f"parametric resonance tongue at this level (or widen Omega_range)"
        )
        return FrequencyResponse(trivial, None, False, message, run.run_time, meta)
    if not (directory / "b.period2").is_file():
        last = run.log.strip().splitlines()[-1:] or ["no output"]
        return FrequencyResponse(
            trivial,
            None,
            False,
            f"the period-2 run of AUTO-07p failed: {last[0]}",
            run.run_time,
            meta,
        )
    branch = read_branch(directory, "period2", beam)
    bps = [sp for sp in branch.special_points if sp.kind == "BP"]
    closed = bool(bps) and abs(bps[-1].lam - pds[1].lam) < 1e-6 * pds[1].lam
    message = outcome_message(
        branch,
        closed,
        "period-2 branch (AUTO-07p)",
        ("PD", pds[0].lam),
        ("PD", pds[1].lam),
        bps[-1].lam if bps else None,
    )
    return FrequencyResponse(
        trivial, branch, branch.success and closed, message, run.run_time, meta
    )


def read_branch(directory: Path, name: str, beam) -> Branch:
    """The Branch of AUTO's ``b./d./s.<name>`` in ``directory`` for ``beam`` (the
    ModalBeam exported): a point per line of the diagram, the located special points
    with their stored orbits (``orbit_tau``, ``orbit_q``, ``orbit_v``)."""
    points = read_diagram(directory / f"b.{name}")
    multipliers = read_multipliers(directory / f"d.{name}")
    orbits = {sol.label: sol for sol in read_solutions(directory / f"s.{name}")}
    branch = Branch("Omega")
    for i, point in enumerate(points):
        record = _record(point, multipliers.get((point.branch, point.point)))
        kind = SPECIAL_TYPES.get(point.type, "")
        branch.points.append(
            BranchPoint(np.empty(0), record["Omega"], record, np.empty(0), special=kind)
        )
        if kind and point.label in orbits:
            orbit = stored_orbit(beam, orbits[point.label], record)
            record.update(orbit_tau=orbit.tau, orbit_q=orbit.q, orbit_v=orbit.v)
        if kind:
            neighbours = [
                points[max(i - 1, 0)].values["Omega"],
                points[min(i + 1, len(points) - 1)].values["Omega"],
            ]
            branch.special_points.append(
                SpecialPoint(
                    kind,
                    record["Omega"],
                    np.empty(0),
                    {},
                    tuple(neighbours),
                    (None, None),
                    i,
                    np.empty(0),
                    record,
                    True,
                    f"located by AUTO-07p (label {point.label})",
                )
            )
    last = points[-1] if points else None
    branch.n_steps = len(points)
    branch.success = last is not None and last.type != -9
    branch.status = 0 if branch.success else 1
    end = (
        "no point"
        if last is None
        else f"{END_TYPES.get(last.type) or SPECIAL_TYPES.get(last.type, 'a regular point')} "
        f"Omega={last.values['Omega']:.10g}"
    )
    branch.message = f"AUTO-07p {'ended' if branch.success else 'failed'} at {end}"
    return branch


def _record(point, mu) -> dict:
    """Omega, period, tip maxima, the beam's multipliers and the stability of a point."""
    values = point.values
    record = {
        "Omega": values["Omega"],
        "period": values["period"],
        "w_tip_max": values["w_tip_max"],
        "u_tip_max": values["u_tip_max"],
        "psi_tip_max": values["psi_tip_max"],
        "stable": point.stable,
        "auto_label": point.label,
        "auto_type": point.type,
    }
    if mu is not None:
        beam_mu = beam_multipliers(mu, values["period"])
        radius = float(np.max(np.abs(beam_mu)))
        record.update(
            multipliers=beam_mu,
            max_abs_multiplier=radius,
            stability=classify(beam_mu, MULTIPLIER_TOL),
        )
    return record


def beam_multipliers(mu: np.ndarray, period: float) -> np.ndarray:
    """The multipliers of the beam: those of the autonomous system without the one
    nearest 1 and the one nearest exp(-2 T) (module docstring), sorted by decreasing
    modulus, a conjugate pair with Im > 0 first (as solvers.floquet.multipliers)."""
    mu = list(np.asarray(mu, dtype=complex))
    for target in (1.0, np.exp(-2.0 * period)):
        mu.pop(int(np.argmin(np.abs(np.array(mu) - target))))
    mu = np.array(mu)
    return mu[np.lexsort((-mu.imag, -np.abs(mu)))]


def stored_orbit(beam, solution, record: dict, refine: int = 8) -> PeriodicOrbit:
    """An orbit of AUTO's solution file mapped back to the beam.

    Parameters
    ----------
    beam : the ModalBeam exported.
    solution : StoredSolution (analysis.auto07p.read).
    record : the point's record (multipliers and stability).
    refine : tip samples per stored point, through the collocation polynomials.

    Returns
    -------
    PeriodicOrbit : q, v at AUTO's NTST NCOL + 1 points, time tau from the forcing phase
        (the oscillator is at x = sin(Omega tau), y = cos(Omega tau)), tip histories of
        Eq. (1) at S = 1 on the refined samples.
    """
    n = beam.n_dof
    Omega, period = float(solution.PAR[0]), float(solution.PAR[10])
    x0, y0 = solution.U[2 * n : 2 * n + 2, 0]
    tau0 = (np.arctan2(x0, y0) % (2.0 * np.pi)) / Omega
    t_dense = np.linspace(0.0, 1.0, refine * (solution.t.size - 1) + 1)
    observed = beam.observe(collocation_states(solution, t_dense)[:n])
    return PeriodicOrbit(
        tau=tau0 + period * solution.t,
        q=solution.U[:n].copy(),
        v=solution.U[n : 2 * n].copy(),
        period=period,
        parameter="Omega",
        lam=Omega,
        Omega=Omega,
        multipliers=record.get("multipliers", np.empty(0, dtype=complex)),
        stable=record["stable"],
        stability=record.get("stability", "unknown"),
        tau_dense=tau0 + period * t_dense,
        observables=beam.observables,
        histories={ob.name: values for ob, values in zip(beam.observables, observed)},
    )
