"""The period-2 response at a fixed excitation frequency against one case parameter.

The response against the level (a_x), Gamma, c_d, eta_d or the tip mass ratio at fixed Omega (Fig.
13
of the paper: the amplitude grows fast, then plateaus) is a one-parameter branch of the
same periodic-orbit problem (shooting or harmonic balance, p = 2) continued in that
parameter. It is started on the frequency-response curve at the start value of the
parameter: the branch point of largest w_tip where the curve crosses Omega is corrected
at fixed Omega, then continued both ways to the ends of the range (through its folds; a
branch point, where the response returns to the straight solution, ends a run).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from physics.errors import BadInput, NoSolution
from solvers.continuation import continuation, correct_at
from solvers.linalg import buffers
from solvers.options import ContinuationOptions
from solvers.results import to_jsonable

log = logging.getLogger(__name__)

#: Parameters of ``frc --parameter`` (level is a_x expressed in g RMS).
PARAMETERS = ("level", "a_x", "Gamma", "c_d", "eta_d", "tip_mass_ratio")
#: Arclength control of the parameter branch (unknowns O(1), parameters O(0.01-1)).
PARAMETER_OPTIONS = ContinuationOptions(
    ds=0.02, ds_max=0.1, max_steps=400, stop_on=("BP",), detect=("fold", "BP", "PD", "NS")
)


def parameter_options(method: str) -> ContinuationOptions:
    """The default options by method: harmonic balance takes the corrector tolerances of
    its frequency-response branches (analysis.frc_hb LATERAL_OPTIONS: a residual in
    force units) and detects no PD / NS (Hill's multipliers are over the response
    period)."""
    if method != "hb":
        return PARAMETER_OPTIONS
    from analysis.frc_hb import LATERAL_OPTIONS

    return dataclasses.replace(
        PARAMETER_OPTIONS,
        residual_tol=LATERAL_OPTIONS.residual_tol,
        newton_tol=LATERAL_OPTIONS.newton_tol,
        max_newton=LATERAL_OPTIONS.max_newton,
        detect=("fold", "BP"),
    )


@dataclass
class ParameterResponse:
    """Result of :func:`parameter_response`: ``runs`` the branches from the start in
    ``directions`` (-1 first; a start on a bound runs inwards only), ``start`` the
    frequency-response curve it was started from."""

    parameter: str
    Omega: float
    runs: list
    directions: list
    start: object
    success: bool
    message: str
    wall_time: float
    meta: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The frc layout: ``branch`` (points ordered by the parameter's path, each with
        the parameter named and, for the level, ``level_g_rms``), ``special_points``."""
        name = self.meta["continued"]
        points, specials = [], []
        for direction, run in zip(self.directions, self.runs):
            out = run.to_json()
            if direction < 0:
                points, specials = out["branch"][::-1], out["special_points"][::-1]
            else:
                points += out["branch"][1:] if points else out["branch"]
                specials += out["special_points"]
        if self.parameter == "level":
            scale = 1.0 / (math.sqrt(2.0) * self.meta["case"]["Gamma"])
            for p in points + specials:
                p["level_g_rms"] = p[name] * scale
        return to_jsonable(
            {
                "parameter": self.parameter,
                "continued": name,
                "Omega": self.Omega,
                "success": self.success,
                "message": self.message,
                "wall_time": self.wall_time,
                "branch": points,
                "special_points": specials,
                "counters": [b.counters() for b in self.runs],
                **self.meta,
            }
        )

    def __repr__(self) -> str:
        kinds = ", ".join(sp.kind for run in self.runs for sp in run.special_points) or "none"
        return (
            f"ParameterResponse({self.parameter} at Omega={self.Omega:g}: "
            f"{sum(len(run) for run in self.runs)} points, special points {kinds}, "
            f"success={self.success}, message={self.message!r})"
        )

    def _repr_html_(self) -> str:
        from analysis.plotting import parameter_key
        from solvers.tables import html_summary, scalar_entries

        data = self.to_json()
        return html_summary(
            f"Response against {self.parameter} at Omega = {self.Omega:g}",
            [
                ("range", data["range"]),
                ("points", len(data["branch"])),
                ("success", self.success),
                ("message", self.message),
                ("wall time [s]", self.wall_time),
            ],
            [scalar_entries(sp) for sp in data["special_points"]],
            ["kind", parameter_key(data), "w_tip_max", "located"],
        )

    def to_dataframe(self, special: bool = False):
        """One row per point in the order of the parameter's path (the parameter, for the
        level also ``level_g_rms``, the tip maxima, stable, special), or with
        ``special`` the special points. Needs pandas (the ``table`` extra)."""
        from analysis.plotting import parameter_key
        from solvers.tables import dataframe, scalar_entries

        data = self.to_json()
        rows = data["special_points"] if special else data["branch"]
        first = (
            ["kind", parameter_key(data), "located"]
            if special
            else [parameter_key(data), "w_tip_max", "psi_tip_max", "u_tip_max", "stable", "special"]
        )
        return dataframe([scalar_entries(r) for r in rows], first)

    def special_points_dataframe(self):
        """:meth:`to_dataframe` of the special points."""
        return self.to_dataframe(special=True)

    def plot(self, ax=None, key: str = "w_tip_max", special_points: bool = True):
        """The tip maximum ``key`` against the parameter (the level in g RMS), stable
        solid, unstable dotted, its folds and branch points marked; the report draws the
        same (analysis.plotting.plot_parameter_response). Returns the axes."""
        from analysis.plotting import plot_parameter_response

        return plot_parameter_response([self], key, ax, special_points)


@buffers.released
def parameter_response(
    system,
    parameter: str,
    Omega: float,
    value_range: tuple,
    method: str = "shooting",
    n_harmonics: int = 30,
    shooting=None,
    options: ContinuationOptions | None = None,
    Omega_range=None,
    progress=None,
    start=None,
) -> ParameterResponse:
    """The period-2 branch of ``system`` at ``Omega`` continued in ``parameter``.

    Parameters
    ----------
    system : ModalBeam or FEBeam (its case gives every other parameter).
    parameter : one of PARAMETERS; ``value_range`` is in its units (g RMS for level).
    Omega : the fixed excitation frequency.
    value_range : (A, B), A < B: the run bounds. The start is the case's value when it lies
        in [A, B] (the level of a case without excitation does not), else B.
    method, n_harmonics, shooting : the periodic-orbit problem (analysis.frc,
        analysis.frc_hb).
    options : ContinuationOptions of the runs (default :func:`parameter_options`; bounds
        set here).
    Omega_range : tongue search window of the start frequency-response curve.
    start : that frequency-response curve when already computed (``method``'s, of
        ``system`` at the start value: the case's when it lies in the range), else None.
    """
    start_time = time.perf_counter()
    if parameter not in PARAMETERS:
        raise BadInput(f"parameter must be one of {PARAMETERS}, got {parameter!r}")
    lo, hi = (float(v) for v in value_range)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise BadInput(f"range must satisfy A < B (finite), got {tuple(value_range)!r}")
    if not (math.isfinite(Omega) and Omega > 0):
        raise BadInput(f"Omega must be a finite number > 0, got {Omega!r}")
    name = "a_x" if parameter == "level" else parameter
    to_value = (
        (lambda v: math.sqrt(2.0) * v * system.params.Gamma)
        if parameter == "level"
        else (lambda v: v)
    )
    lo, hi = to_value(lo), to_value(hi)
    current = getattr(system.params, name)
    value0 = current if lo <= current <= hi and (parameter != "level" or current > 0) else hi
    system = system.with_params(**{name: value0})
    frc = start
    if frc is None:
        from analysis.response import frequency_response

        frc = frequency_response(
            system, method, n_harmonics=n_harmonics, shooting=shooting, Omega_range=Omega_range
        )
    if frc.branch is None or len(frc.branch.points) < 2:
        raise NoSolution(f"no period-2 branch at {name}={value0:.8g} to start from: {frc.message}")
    fixed = system.with_params(Omega=Omega)
    problem = _problem(fixed, method, n_harmonics, shooting, name)
    options = options or parameter_options(method)
    x0 = _crossing(frc, Omega, value0, fixed, method, n_harmonics, shooting, options)
    x0, _ = correct_at(problem, x0, value0, options)
    opts = dataclasses.replace(options, lam_min=lo, lam_max=hi)
    directions = [d for d in (-1, 1) if (d < 0 and value0 > lo) or (d > 0 and value0 < hi)]
    runs = [
        continuation(problem, x0, value0, dataclasses.replace(opts, direction=d), progress=progress)
        for d in directions
    ]
    success = all(b.success for b in runs)
    message = "; ".join(
        f"{name} {'down' if d < 0 else 'up'} from {value0:.8g}: {b.message}"
        for d, b in zip(directions, runs)
    )
    meta = {
        "case": system.params.to_dict(),
        "method": method,
        "start_value": value0,
        "range": [lo, hi],
        "continued": name,
        "start_frc_wall_time": frc.wall_time,
    }
    return ParameterResponse(
        parameter,
        Omega,
        runs,
        directions,
        frc,
        success,
        message,
        time.perf_counter() - start_time,
        meta,
    )


def _problem(system, method, n_harmonics, shooting, parameter):
    """The p = 2 periodic-orbit problem continued in ``parameter``, with the unknowns of
    the frequency-response branches (harmonic balance: the symmetric subspace HB5)."""
    if method == "shooting":
        from analysis.frc import DEFAULT_SHOOTING
        from solvers.shooting import ShootingProblem

        return ShootingProblem(
            system, p=2, parameter=parameter, options=shooting or DEFAULT_SHOOTING
        )
    from solvers.hb import HarmonicBalanceProblem

    return HarmonicBalanceProblem.of(
        system, n_harmonics, p=2, parameter=parameter, odd_dofs=system.lateral_dofs
    )


def _crossing(frc, Omega, value0, system, method, n_harmonics, shooting, options) -> np.ndarray:
    """The unknowns where the frequency-response branch crosses Omega with the largest
    w_tip, corrected at fixed Omega."""
    branch = frc.branch
    omega_problem = _problem(system, method, n_harmonics, shooting, "Omega")
    best = None
    for p, q in zip(branch.points, branch.points[1:]):
        if (p.lam - Omega) * (q.lam - Omega) > 0 or p.lam == q.lam:
            continue
        s = (Omega - p.lam) / (q.lam - p.lam)
        w = (1 - s) * p.record["w_tip_max"] + s * q.record["w_tip_max"]
        if best is None or w > best[0]:
            best = (w, p.x + s * (q.x - p.x))
    if best is None:
        raise NoSolution(
            f"Omega={Omega:.8g} is not on the period-2 branch at the start "
            f"value {value0:.8g} (it spans Omega in [{branch.lam.min():.8g}, "
            f"{branch.lam.max():.8g}])"
        )
    return correct_at(omega_problem, best[1], Omega, options)[0]
