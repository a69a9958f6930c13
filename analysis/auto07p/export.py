"""The modal model of a case as AUTO-07p input: equations file, constants files, driver.

:func:`export` writes into one directory

- ``<name>.f90``: the equations (analysis.auto07p._fortran): Eq. (11) of a
  :class:`~modal_model.model.ModalBeam` with its basis and quadrature as data, made
  autonomous by the forcing oscillator, with exact derivatives and the tip maxima as
  solution measures;
- ``c.<name>``: the trivial branch q = 0 in Omega (period 2 pi / Omega) across the
  tongue search window, where AUTO locates the period-doubling points from the Floquet
  multipliers;
- ``c.<name>.2``: the period-2 branch from the lower PD point (ISW = -1: AUTO doubles the
  period and the mesh) through its fold to the branch point at the upper PD point;
- ``run_<name>.py``: the two runs through AUTO's Python CLUI (``python3 run_<name>.py``
  in that directory), saved as ``b./s./d.trivial`` and ``b./s./d.period2``.

The windows and steps are those of :func:`analysis.frc.frequency_response_shooting`: the
tongue is sought in TONGUE_SEARCH times 2 omega_1 in steps of TONGUE_STEP 2 omega_1 (on
the trivial branch the arclength is the Omega step: the orbit's shape in scaled time does
not change), the period-2 branch may run from half the lower end to BRANCH_OMEGA_MAX
2 omega_1.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

from analysis.auto07p._fortran import fortran_source
from analysis.frc import BRANCH_OMEGA_MAX, TONGUE_SEARCH, TONGUE_STEP
from physics.errors import BadInput

#: AUTO's parameter indices (PAR(11) is its period) and the names the files give them.
PARAMETERS = {
    1: "Omega",
    2: "a_x",
    3: "Gamma_g",
    4: "gamma",
    5: "J_d",
    6: "c_d",
    7: "eta_d",
    11: "period",
    12: "w_tip_max",
    13: "u_tip_max",
    14: "psi_tip_max",
}
#: The continued and the printed parameters of both runs (AUTO frees the first two).
CONTINUED = ("Omega", "period", "w_tip_max", "u_tip_max", "psi_tip_max")


@dataclass(frozen=True)
class AutoOptions:
    """The AUTO-07p constants beamcheck sets; every other one keeps AUTO's default.

    Parameters
    ----------
    ntst : mesh intervals of the period-2 orbit (NTST); the trivial orbit, half as long,
        gets ntst // 2, so both have the same mesh density. Integer in [10, 2000].
    ncol : collocation points per interval (NCOL), integer in [2, 7]; the orbit is exact
        to O(h^(2 ncol)) at the mesh points, O(h^(ncol + 1)) between them. At 100 and 4
        the PD points and the fold Omega have the 11 digits AUTO prints (NTST 200 or
        NCOL 5 change none of them, modal N = 6 at 0.20 and 0.25 g), the fold's tip
        maxima about 7 (NTST 200 moves psi_tip by 4e-8 at 0.20 g, 1.4e-7 at 0.25 g).
    epsl, epsu : relative Newton tolerances of the parameters and the solution (EPSL,
        EPSU), in (0, 1e-4]; 1e-12, EPSS / 100 as AUTO's manual asks (100 to 1000 times
        EPSL), so the test functions are smooth at the scale EPSS resolves.
    epss : tolerance of the location of special points (EPSS), in (0, 1e-2]: AUTO stops
        when the secant's next arclength step is below EPSS (1 + sqrt(|DS DSMAX|)), so a
        PD point on the trivial branch (arclength = Omega there) is within about EPSS in
        Omega; 1e-10, a hundredth of the 1e-8 at which the PD points are compared (at
        1e-8 they were off by up to 8e-9, modal N = 2, 0.20 g).
    jac : 1, the exact DFDU and DFDP of the equations file; 0, AUTO's differences
        (central, step 1e-7 (1 + max |U|), in U; forward in the parameters). Both give
        the same branch to the printed digits; the differences cost 2 NDIM evaluations
        of the equations per Jacobian instead of about three, 6 times the CPU time of
        the whole run at N = 6.
    ds, ds_max : first and largest arclength step of the period-2 branch (DS, DSMAX).
    max_steps : steps of the period-2 run (NMX), integer >= 10.
    """

    ntst: int = 100
    ncol: int = 4
    epsl: float = 1e-12
    epsu: float = 1e-12
    epss: float = 1e-10
    jac: int = 1
    ds: float = 0.01
    ds_max: float = 0.1
    max_steps: int = 1000

    def __post_init__(self):
        _integer("ntst", self.ntst, 10, 2000)
        _integer("ncol", self.ncol, 2, 7)
        for name, high in (("epsl", 1e-4), ("epsu", 1e-4), ("epss", 1e-2)):
            _positive(name, getattr(self, name), high)
        if self.jac not in (0, 1):
            raise BadInput(
                f"jac must be 0 (AUTO's differences) or 1 (exact derivatives), got {self.jac!r}"
            )
        _positive("ds", self.ds, 1.0)
        _positive("ds_max", self.ds_max, 10.0)
        if self.ds > self.ds_max:
            raise BadInput(
                f"ds must not exceed ds_max, got ds={self.ds!r} > ds_max={self.ds_max!r}"
            )
        _integer("max_steps", self.max_steps, 10, 100000)


def _integer(name: str, value, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise BadInput(f"{name} must be an integer in [{low}, {high}], got {value!r}")


def _positive(name: str, value, high: float) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value <= high:
        raise BadInput(f"{name} must be a number in (0, {high}], got {value!r}")


@dataclass(frozen=True)
class Windows:
    """The Omega windows of the two runs (see the module docstring)."""

    Omega_min: float
    Omega_max: float
    step: float
    branch_min: float
    branch_max: float

    @classmethod
    def of(cls, beam, Omega_range: tuple | None = None) -> "Windows":
        """The windows of ``beam`` (a ModalBeam): the tongue search in ``Omega_range``
        (default TONGUE_SEARCH times 2 omega_1)."""
        omega_1 = float(beam.natural_frequencies()[0])
        lo, hi = Omega_range or tuple(2.0 * omega_1 * f for f in TONGUE_SEARCH)
        if not 0.0 < lo < hi:
            raise BadInput(f"Omega_range must satisfy 0 < Omega_min < Omega_max, got {(lo, hi)!r}")
        return cls(
            float(lo),
            float(hi),
            2.0 * omega_1 * TONGUE_STEP,
            0.5 * lo,
            max(hi, 2.0 * omega_1 * BRANCH_OMEGA_MAX),
        )


@dataclass(frozen=True)
class ExportedFiles:
    """Paths of what :func:`export` wrote, and the windows it used."""

    directory: Path
    name: str
    equations: Path
    constants: tuple
    driver: Path
    windows: Windows
    options: AutoOptions

    def to_dict(self) -> dict:
        return {
            "directory": str(self.directory),
            "name": self.name,
            "equations": str(self.equations),
            "constants": [str(p) for p in self.constants],
            "driver": str(self.driver),
            "windows": asdict(self.windows),
            "options": asdict(self.options),
        }


def export(
    beam,
    directory,
    options: AutoOptions | None = None,
    Omega_range: tuple | None = None,
    name: str = "beam",
) -> ExportedFiles:
    """Write the AUTO-07p files of ``beam`` (a ModalBeam) into ``directory``.

    Parameters
    ----------
    beam : ModalBeam, its case (a_x, damping, gravity) and its N and quadrature.
    directory : created when missing; files of the same names are replaced.
    options : AutoOptions (default: its defaults).
    Omega_range : (Omega_min, Omega_max) of the tongue search (default TONGUE_SEARCH
        times 2 omega_1).
    name : the equations' name (``<name>.f90``, ``c.<name>``), letters, digits and _.

    Returns
    -------
    ExportedFiles
    """
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        raise BadInput(f"name must be letters, digits and _ (not first), got {name!r}")
    options = options or AutoOptions()
    windows = Windows.of(beam, Omega_range)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    equations = directory / f"{name}.f90"
    equations.write_text(fortran_source(beam, name, windows.Omega_min))
    trivial = directory / f"c.{name}"
    trivial.write_text(_constants(beam.n_dof, name, options, _trivial_run(options, windows)))
    period2 = directory / f"c.{name}.2"
    period2.write_text(_constants(beam.n_dof, name, options, _period2_run(options, windows)))
    driver = directory / f"run_{name}.py"
    driver.write_text(_DRIVER.format(name=name))
    return ExportedFiles(directory, name, equations, (trivial, period2), driver, windows, options)


def _trivial_run(options: AutoOptions, windows: Windows) -> dict:
    """The constants of the trivial branch: start at Omega_min, stop at Omega_max."""
    return {
        "IRS": 0,
        "ISW": 1,
        "ILP": 0,
        "NTST": options.ntst // 2,
        "DS": windows.step,
        "DSMIN": 1e-6 * windows.step,
        "DSMAX": windows.step,
        "NMX": 4 * math.ceil((windows.Omega_max - windows.Omega_min) / windows.step),
        "UZSTOP": {"Omega": windows.Omega_max},
    }


def _period2_run(options: AutoOptions, windows: Windows) -> dict:
    """The constants of the period-2 branch: from a PD point, stop at the branch point."""
    return {
        "ISW": -1,
        "ILP": 1,
        "NTST": options.ntst,
        "DS": options.ds,
        "DSMIN": 1e-6 * options.ds,
        "DSMAX": options.ds_max,
        "NMX": options.max_steps,
        "STOP": ["BP1"],
        "UZSTOP": {"Omega": [windows.branch_min, windows.branch_max]},
    }


def _constants(n_modes: int, name: str, options: AutoOptions, run: dict) -> str:
    """A constants file in AUTO-07p's keyword syntax."""
    unames = {k + 1: f"q{k + 1}" for k in range(n_modes)}
    unames.update({n_modes + k + 1: f"v{k + 1}" for k in range(n_modes)})
    unames.update({2 * n_modes + 1: "x", 2 * n_modes + 2: "y"})
    constants = {
        "e": name,
        "unames": unames,
        "parnames": PARAMETERS,
        "NDIM": 2 * n_modes + 2,
        "IPS": 2,
        "ICP": list(CONTINUED),
        "NCOL": options.ncol,
        "IAD": 3,
        "ISP": 2,
        "IPLT": 0,
        "NBC": 0,
        "NINT": 0,
        "NPR": 0,
        "MXBF": 0,
        "IID": 2,
        "ITMX": 8,
        "ITNW": 7,
        "NWTN": 3,
        "JAC": options.jac,
        "EPSL": options.epsl,
        "EPSU": options.epsu,
        "EPSS": options.epss,
        "IADS": 1,
        "NPAR": max(PARAMETERS),
        "THL": {"period": 0.0},
        "THU": {},
        **run,
    }
    return "".join(f"{key} = {value!r}\n" for key, value in constants.items())


_DRIVER = '''"""AUTO-07p on beamcheck's modal model: python3 run_{name}.py (in this directory).

1. the trivial branch q = 0 in Omega (c.{name}); AUTO locates its period-doubling points;
2. the period-2 branch from the first of them (c.{name}.2) through the fold to the
   branch point where it rejoins the trivial solution.
The branches are saved as b./s./d.trivial and b./s./d.period2.
"""
import os
import sys

AUTO_DIR = os.environ.setdefault("AUTO_DIR", "/usr/lib/auto-07p")
sys.path.insert(0, os.path.join(AUTO_DIR, "python"))
from auto import run, save  # noqa: E402  (AUTO-07p's Python CLUI)

trivial = run(e="{name}", c="{name}")
save(trivial, "trivial")
pd = trivial("PD")
if len(pd) == 0:
    sys.exit("no period-doubling point on the trivial branch: no tongue in the window")
save(run(pd[0], c="{name}.2"), "period2")
'''
