"""Frequency-response curves of the parametric resonance by shooting and continuation.

For one excitation level the straight solution psi = 0 (q = 0, exact for every Omega) is
continued in Omega as a period-1 orbit (period 2 pi / Omega); its Floquet multipliers
locate the two period-doubling (PD) points where a multiplier crosses -1: the edges of the
principal instability tongue near Omega = 2 omega_1. At the lower PD point the solver
switches onto the period-2 branch (the subharmonic response, period 4 pi / Omega) along
the Floquet eigenvector of the multiplier -1 and follows it through its fold (saddle-node)
back to the trivial solution at the upper PD point, where the period-2 problem has a
branch point (paper Section 4: "two period-doubling bifurcations appear in the static
zero-amplitude branch, giving rise to periodic solution branches, one stable and one
unstable. The two branches coincide at a saddle-node bifurcation near the peak").
Every point carries Omega, max |w_tip|, max u_tip, max |psi_tip| (Eq. 1 at S = 1), the
multipliers and the stability flag; the orbit at the step points is kept for plotting.

The module is long because it holds the frequency-response result type that every method
returns (its JSON layout, save and load, tables, plots) beside the shooting driver.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from physics.errors import BadInput
from solvers.continuation import continuation, switch_at_period_doubling
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.results import Branch, to_jsonable
from solvers.shooting import ShootingProblem

log = logging.getLogger(__name__)

#: Default search interval of the tongue, in units of 2 omega_1 (at 0.25 g the modal
#: tongue spans 0.991 to 1.008), and the largest Omega step of the trivial branch in the
#: same units (the tongue is 0.005 wide at 0.15 g and closes at the threshold).
TONGUE_SEARCH = (0.97, 1.03)
TONGUE_STEP = 1e-3
#: Default window of a forced case's period-1 branch (analysis.frc_primary) in units of
#: omega_1: from below the resonance, where the orbit is nearly linear, to above the
#: hardening fold of the default levels (at 1.2 rad of tip rotation the fold lies at
#: 1.05-1.1 omega_1).
PRIMARY_WINDOW = (0.8, 1.3)
#: Gauss-Legendre s = 3 (order 6) at 48 steps per forcing period. At 24 steps the PD
#: points already agree with the linear Floquet tongue edges to 2e-10, but near the fold
#: at 0.20 g (u_tip ~ 0.89, psi_tip ~ 2.1) the tip maxima are off by up to 1e-4 (u_tip
#: 0.892323 / 0.892420 / 0.892421 at 24 / 48 / 96 steps, N = 4): 48 steps keep every
#: printed digit of the report (tests/test_frc_crosscheck.py).
DEFAULT_SHOOTING = ShootingOptions(stages=3, steps_per_period=48)
#: Default upper bound of the nontrivial branch, in units of 2 omega_1 (the hardening
#: fold lies above the tongue).
BRANCH_OMEGA_MAX = 1.6
#: Continuation of the period-2 branch (its stop_on and Omega bounds are set per run),
#: with Neimark-Sacker detection (a complex pair of multipliers leaving the unit circle).
BRANCH_OPTIONS = ContinuationOptions(
    ds=0.02, ds_max=0.1, max_steps=400, detect=("fold", "BP", "PD", "NS")
)


def tongue_window(spec, case, Omega_min=None, Omega_max=None):
    """The window (Omega_min, Omega_max) the tongue is sought in, a missing end from the
    default TONGUE_SEARCH window around 2 omega_1 of ``spec`` at ``case`` (of a forced
    case: the window of its branch, PRIMARY_WINDOW around
    omega_1); None when neither end is given (the drivers' default). Raises BadInput
    unless 0 < Omega_min < Omega_max."""
    if Omega_min is None and Omega_max is None:
        return None
    from analysis.linear import natural_frequencies

    omega_1 = float(natural_frequencies(spec, case, 1)[0])
    centre, factors = (
        (2 * omega_1, TONGUE_SEARCH)
        if case.excitation == "parametric"
        else (omega_1, PRIMARY_WINDOW)
    )
    lo = Omega_min if Omega_min is not None else centre * factors[0]
    hi = Omega_max if Omega_max is not None else centre * factors[1]
    if not 0 < lo < hi:
        raise BadInput(
            f"Omega_min and Omega_max must satisfy 0 < Omega_min < Omega_max, got {lo!r}, {hi!r}"
        )
    return lo, hi


@dataclass
class FrequencyResponse:
    """Result of :func:`frequency_response`.

    Attributes
    ----------
    trivial : the period-1 branch of q = 0 with its PD points (``special_points``).
    branch : the period-2 branch from the lower PD point through the fold to the branch
        point at the upper PD point (``None`` when the tongue was not found).
    success, message : outcome; wall_time : seconds; meta : case and options.
    problem, options : the AlgebraicProblem and ContinuationOptions of ``branch`` (what
        solvers.extrema needs to locate points between its stored ones).
    """

    trivial: Branch
    branch: Branch | None
    success: bool
    message: str
    wall_time: float
    meta: dict = field(default_factory=dict)
    problem: object = None
    options: ContinuationOptions | None = None

    @property
    def pd_points(self) -> list:
        return [sp for sp in self.trivial.special_points if sp.kind == "PD"]

    def tongue_edges(self) -> tuple:
        """(Omega_low, Omega_high) of the tongue the branch connects (None where not
        found): the PD points of the trivial solution."""
        edges = [sp.lam for sp in self.pd_points]
        return (edges + [None, None])[:2]

    def to_json(self) -> dict:
        """``{"branch": [...], "special_points": [...], ...}``: the period-2 points
        (Omega, tip maxima, multipliers, stable), the PD points of the trivial solution
        followed by the special points of the period-2 branch, counters."""
        branch = self.branch.to_json() if self.branch is not None else {}
        specials = [sp.to_json("Omega") for sp in self.pd_points]
        specials += branch.get("special_points", [])
        out = {
            "success": self.success,
            "message": self.message,
            "wall_time": self.wall_time,
            "branch": branch.get("branch", []),
            "special_points": specials,
            "trivial": {
                k: v
                for k, v in self.trivial.to_json().items()
                if k not in ("branch", "special_points")
            },
            "counters": {
                k: v
                for k, v in branch.items()
                if k not in ("branch", "special_points", "provenance")
            },
            **self.meta,
        }
        return to_jsonable(out)

    def save(self, directory: str | Path) -> Path:
        """``directory/trivial.{npz,json}``, ``directory/branch.{npz,json}`` (orbits in
        ``record_orbit_q`` etc.) and ``directory/response.json`` (outcome and meta)."""
        directory = Path(directory)
        self.trivial.save(directory / "trivial")
        if self.branch is not None:
            self.branch.save(directory / "branch")
        outcome = {
            "success": self.success,
            "message": self.message,
            "wall_time": self.wall_time,
            "meta": self.meta,
        }
        (directory / "response.json").write_text(json.dumps(to_jsonable(outcome), indent=1))
        return directory

    @classmethod
    def load(cls, directory: str | Path) -> "FrequencyResponse":
        """The data of a response :meth:`save` wrote (``beamcheck frc --out DIR``): its
        branches, outcome and meta, without the problem and options (None). A response
        of the harmonic-balance driver loads with
        :meth:`analysis.frc_hb.HBFrequencyResponse.load` (or analysis.load_response,
        which picks the class)."""
        parts = cls.saved_parts(directory)
        if "n_harmonics" in parts["meta"]:
            raise BadInput(
                f"{directory} holds a harmonic-balance response: load it with "
                f"HBFrequencyResponse.load or analysis.load_response"
            )
        return cls(
            parts["trivial"],
            parts["branch"],
            parts["success"],
            parts["message"],
            parts["wall_time"],
            parts["meta"],
        )

    @property
    def omega_1(self) -> float | None:
        """The first natural frequency the tongue is sought around: from the meta
        (harmonic balance), else from the system of the problem (None when unknown, as
        for a loaded shooting response)."""
        if "omega_1" in self.meta:
            return float(self.meta["omega_1"])
        system = getattr(self.problem, "system", None)
        if system is not None and hasattr(system, "natural_frequencies"):
            return float(system.natural_frequencies()[0])
        return None

    def label(self) -> str:
        """The model (when the problem is known) and the method, for legends."""
        method = f"HB H={self.meta['n_harmonics']}" if "n_harmonics" in self.meta else "shooting"
        system = getattr(self.problem, "system", None)
        if hasattr(system, "n_modes"):
            return f"modal N={system.n_modes} ({method})"
        if hasattr(system, "mesh"):
            return f"FE {system.mesh.n_el} el. p={system.mesh.order} ({method})"
        return method

    def plot(
        self,
        ax=None,
        key="w_tip_max",
        *,
        others: dict | None = None,
        label: str | None = None,
        x: str = "Omega",
        special_points: bool = True,
    ):
        """The tip maximum ``key`` ("w_tip_max", "psi_tip_max", "u_tip_max", or a
        sequence of them side by side) against ``x`` ("Omega" or "Omega/omega_1"), stable
        solid, unstable dashed, the PD / BP / fold / NS points marked and labelled; with
        ``others`` (label -> response, for example the other model's) those on the same
        axes. The report draws the same (analysis.plotting). Returns the axes (a list
        for a sequence of keys)."""
        from analysis.plotting import plot_tip_maxima

        curves = {label or self.label(): self, **(others or {})}
        if x not in ("Omega", "Omega/omega_1"):
            raise BadInput(f"x must be 'Omega' or 'Omega/omega_1', got {x!r}")
        scale = (
            {name: _omega_1_of(name, r) for name, r in curves.items()}
            if x == "Omega/omega_1"
            else None
        )
        return plot_tip_maxima(curves, key, ax, scale, special_points)

    def to_dataframe(self, special: bool = False):
        """One row per point of the period-2 branch (Omega, the tip maxima, stable,
        special: the kind of a located special point, and the other scalar records), or
        with ``special`` the special points: the tongue edges on the trivial solution,
        then those of the branch (kind, Omega, located, tip maxima ...). Needs pandas
        (the ``table`` extra)."""
        from solvers.tables import dataframe, scalar_entries

        columns = ["Omega", "w_tip_max", "psi_tip_max", "u_tip_max", "stable"]
        if special:
            return dataframe(
                [scalar_entries(sp) for sp in self.to_json()["special_points"]],
                ["kind"] + columns[:1] + ["located"] + columns[1:],
            )
        return dataframe(
            self.branch.table() if self.branch is not None else [], columns + ["special"]
        )

    def special_points_dataframe(self):
        """:meth:`to_dataframe` of the special points."""
        return self.to_dataframe(special=True)

    def __repr__(self) -> str:
        n = len(self.branch) if self.branch is not None else 0
        specials = self.pd_points + (self.branch.special_points if n else [])
        kinds = ", ".join(sp.kind for sp in specials) or "none"
        return (
            f"{type(self).__name__}({self.label()}: {n} points, special points {kinds}, "
            f"success={self.success}, message={self.message!r})"
        )

    def _repr_html_(self) -> str:
        from solvers.tables import html_summary, scalar_entries

        data = self.to_json()
        low, high = data.get("Omega_range") or (None, None)
        return html_summary(
            f"Frequency response, {self.label()}",
            [
                ("a_x", data.get("case", {}).get("a_x")),
                ("Omega from", low),
                ("Omega to", high),
                ("points", len(data["branch"])),
                ("success", self.success),
                ("message", self.message),
                ("wall time [s]", self.wall_time),
            ],
            [scalar_entries(sp) for sp in data["special_points"]],
            ["kind", "Omega", "w_tip_max", "psi_tip_max", "u_tip_max", "located"],
        )

    @staticmethod
    def saved_parts(directory: str | Path) -> dict:
        """The branches and the outcome written by :meth:`save`: ``{"trivial", "branch"
        (None when absent), "success", "message", "wall_time", "meta"}``."""
        directory = Path(directory)
        parts = json.loads((directory / "response.json").read_text())
        parts["trivial"] = Branch.load(directory / "trivial")
        parts["branch"] = (
            Branch.load(directory / "branch") if (directory / "branch.json").exists() else None
        )
        return parts


def _omega_1_of(label: str, response) -> float:
    """omega_1 of a response drawn against Omega/omega_1 (BadInput when unknown)."""
    omega_1 = response.omega_1 if hasattr(response, "omega_1") else response.get("omega_1")
    if omega_1 is None:
        raise BadInput(
            f"the response {label!r} does not know omega_1 (a loaded shooting "
            f"response): draw it against Omega"
        )
    return omega_1


def frequency_response_shooting(
    system,
    Omega_range: tuple | None = None,
    shooting: ShootingOptions | None = None,
    options: ContinuationOptions | None = None,
    amplitude: float = 1e-3,
    progress=None,
) -> FrequencyResponse:
    """The period-2 frequency-response branch of the parametric resonance of ``system``.

    Parameters
    ----------
    system : MechanicalSystem whose ``params`` has ``Omega`` (for example ModalBeam) and
        for which q = 0 is a solution for every Omega.
    Omega_range : (Omega_min, Omega_max) of the search for the PD points; the period-2
        branch may run up to max(Omega_max, BRANCH_OMEGA_MAX 2 omega_1). Default
        TONGUE_SEARCH times 2 omega_1 (``system.natural_frequencies()[0]``). The trivial
        branch is followed in Omega steps of TONGUE_STEP 2 omega_1 (or
        TONGUE_STEP (Omega_min + Omega_max) / 2 without natural_frequencies), so a tongue
        narrower than that can be missed.
    shooting : ShootingOptions of both problems (default DEFAULT_SHOOTING).
    options : ContinuationOptions of the period-2 branch (stop_on and the Omega bounds
        are set here).
    amplitude : scaled distance from the PD point of the first period-2 point.
    progress : optional callable(BranchPoint).

    Returns
    -------
    FrequencyResponse : the trivial branch with its PD points and the period-2 branch
        (records: Omega, tip maxima, multipliers, stable); ``success`` when the branch
        closed on the upper PD point.
    """
    start = time.perf_counter()
    shooting = shooting or DEFAULT_SHOOTING
    Omega_min, Omega_max, Omega_top, step = _ranges(system, Omega_range)
    trivial_problem = ShootingProblem(system, p=1, parameter="Omega", options=shooting)
    trivial_options = ContinuationOptions(
        ds=step, ds_max=step, lam_min=Omega_min, lam_max=Omega_max, detect=("PD",), max_steps=2000
    )
    trivial = continuation(
        trivial_problem, np.zeros(2 * system.n_dof), Omega_min, trivial_options, progress=progress
    )
    meta = {
        "case": _params_dict(system),
        "shooting": shooting.__dict__,
        "Omega_range": [Omega_min, Omega_max],
    }
    pds = [sp for sp in trivial.special_points if sp.kind == "PD" and sp.located]
    if len(pds) < 2:
        message = (
            f"found {len(pds)} period-doubling points of the trivial solution in "
            f"Omega in [{Omega_min:.6g}, {Omega_max:.6g}]: no parametric resonance "
            f"tongue at this level (or widen Omega_range)"
        )
        log.info(message)  # the result carries it
        return FrequencyResponse(trivial, None, False, message, time.perf_counter() - start, meta)
    options = options or BRANCH_OPTIONS
    options = _replace(
        options, stop_on=("BP",), lam_min=0.5 * Omega_min, lam_max=max(Omega_top, Omega_max)
    )
    branch_problem = trivial_problem.period_doubled()
    branch = switch_at_period_doubling(
        trivial_problem, pds[0], amplitude, options, progress=progress, doubled=branch_problem
    )
    meta["shooting_counters"] = {
        "trivial": dict(trivial_problem.counters),
        "branch": dict(branch_problem.counters),
    }
    bps = [sp for sp in branch.special_points if sp.kind == "BP"]
    closed = bool(bps) and abs(bps[-1].lam - pds[1].lam) < 1e-6 * pds[1].lam
    message = outcome_message(
        branch,
        closed,
        "period-2 branch",
        ("PD", pds[0].lam),
        ("PD", pds[1].lam),
        bps[-1].lam if bps else None,
    )
    log.info(message)
    meta["continuation"] = {k: v for k, v in options.__dict__.items()}
    return FrequencyResponse(
        trivial,
        branch,
        branch.success and closed,
        message,
        time.perf_counter() - start,
        meta,
        branch_problem,
        options,
    )


def outcome_message(
    branch, closed: bool, what: str, start: tuple, target: tuple, end: float | None
) -> str:
    """How a frequency-response branch ended: stopped early, did not return to the upper
    bifurcation point ``target`` = (kind, Omega), or closed there."""
    if not branch.success:
        return f"the {what} stopped early: {branch.message}"
    if not closed:
        return (
            f"the {what} did not return to the upper {target[0]} point "
            f"Omega={target[1]:.10g}: {branch.message}"
        )
    folds = sum(sp.kind == "fold" for sp in branch.special_points)
    return (
        f"{what} from {start[0]} Omega={start[1]:.10g} through {folds} fold(s) to the "
        f"branch point Omega={end:.10g}"
    )


def _ranges(system, Omega_range):
    omega_1 = None
    if hasattr(system, "natural_frequencies"):
        omega_1 = float(system.natural_frequencies()[0])
    if Omega_range is None:
        if omega_1 is None:
            raise BadInput("Omega_range is required for a system without natural_frequencies()")
        Omega_range = tuple(2.0 * omega_1 * f for f in TONGUE_SEARCH)
    Omega_min, Omega_max = (float(v) for v in Omega_range)
    if not 0.0 < Omega_min < Omega_max:
        raise BadInput(f"Omega_range must satisfy 0 < Omega_min < Omega_max, got {Omega_range!r}")
    centre = omega_1 if omega_1 is not None else 0.25 * (Omega_min + Omega_max)
    top = 2.0 * omega_1 * BRANCH_OMEGA_MAX if omega_1 is not None else Omega_max
    return Omega_min, Omega_max, top, 2.0 * centre * TONGUE_STEP


def _replace(options: ContinuationOptions, **changes) -> ContinuationOptions:
    return dataclasses.replace(options, **changes)


def _params_dict(system) -> dict:
    params = system.params
    return params.to_dict() if hasattr(params, "to_dict") else dict(params.__dict__)
