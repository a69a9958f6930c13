"""Arguments shared by several subcommands and their translation into Case / ModelSpec."""

from __future__ import annotations

import argparse
import dataclasses
import math

from analysis.models import ELEMENTS, MODELS, ModelSpec
from physics.case import Case, field_name
from physics.errors import BadInput

#: The API's name of each option that the command line spells its own way (the case
#: groups' are physics.case.PAPER_SYMBOLS): the one place the two vocabularies meet.
API_NAMES = {"elements": "n_el", "harmonics": "n_harmonics"}


def api_name(option: str) -> str:
    """The API / JSON / study-file name of a command-line option's destination."""
    return API_NAMES.get(option, field_name(option))


def add_case_args(p: argparse.ArgumentParser, omega: bool = True) -> None:
    g = p.add_argument_group("case (dimensionless groups of Eq. 9; defaults: the paper's)")
    x = g.add_mutually_exclusive_group()
    x.add_argument(
        "--level",
        type=float,
        help="RMS base acceleration in g along --excitation (axial: a_x = sqrt(2) level Gamma)",
    )
    x.add_argument(
        "--a-x", dest="a_x", type=float, help="dimensionless peak axial base acceleration a_x"
    )
    g.add_argument(
        "--a-z",
        dest="a_z",
        type=float,
        help="dimensionless peak transverse base acceleration a_z (with --a-x or "
        "alone, not with --level)",
    )
    g.add_argument(
        "--excitation",
        default=None,
        help="direction of the base motion of --level: axial (default), transverse, "
        "or its angle from the beam's axis in degrees, 0 to 90",
    )
    g.add_argument(
        "--gravity-angle",
        dest="gravity_angle",
        type=float,
        default=None,
        metavar="DEG",
        help="the beam's axis from the upward vertical in degrees, -180 to 180: 0 "
        "upright (default), 90 horizontal, 180 hanging",
    )
    if omega:
        g.add_argument(
            "--Omega", type=float, default=3.65, help="excitation frequency Omega = w T0"
        )
    g.add_argument(
        "--no-gravity", action="store_true", help="remove the static weight (Gamma_eff = -a_x sin)"
    )
    g.add_argument(
        "--from-si",
        action="store_true",
        help="groups from the SI data of Table 1 instead of the paper's rounded values",
    )
    for name, help_ in CASE_OPTIONS:
        g.add_argument(f"--{name.replace('_', '-')}", dest=name, type=float, help=help_)


#: The case groups the command line sets, by option name (--gamma is the paper's symbol of
#: the tip_mass_ratio field: physics.case.PAPER_SYMBOLS).
CASE_OPTIONS = (
    ("Gamma", "m g L^3/EI"),
    ("gamma", "tip mass ratio M/(m L)"),
    ("J_d", "rotary inertia rho I/(m L^2)"),
    ("c_d", "viscous damping"),
    ("eta_d", "Kelvin-Voigt damping"),
    ("slenderness", "L/h: the FE model's axial and shear stiffness"),
    ("nu", "Poisson's ratio of the FE model's shear stiffness"),
    ("k_shear", "shear correction factor of the FE model"),
)


#: The named directions of --excitation, in degrees from the beam's axis.
EXCITATIONS = {"axial": 0.0, "transverse": 90.0}


def excitation_direction(args) -> float | None:
    """The direction [rad] of the base motion --excitation names (None: not given)."""
    text = getattr(args, "excitation", None)
    if text is None:
        return None
    try:
        degrees = EXCITATIONS[text] if text in EXCITATIONS else float(text)
    except ValueError:
        raise BadInput(
            f"excitation must be axial, transverse or an angle in degrees in [0, 90], got {text!r}"
        ) from None
    if not 0.0 <= degrees <= 90.0:
        raise BadInput(
            f"excitation must be axial, transverse or an angle in degrees in [0, 90], got {text!r}"
        )
    return math.radians(degrees)


def case_from_args(args) -> Case:
    overrides = {
        api_name(k): getattr(args, k) for k, _ in CASE_OPTIONS if getattr(args, k, None) is not None
    }
    if getattr(args, "Omega", None) is not None:
        overrides["Omega"] = args.Omega
    overrides["gravity"] = not args.no_gravity
    if getattr(args, "gravity_angle", None) is not None:
        if not -180.0 <= args.gravity_angle <= 180.0:
            raise BadInput(
                f"gravity-angle must lie in [-180, 180] degrees, got {args.gravity_angle!r}"
            )
        overrides["gravity_angle"] = math.radians(args.gravity_angle)
    a_z = getattr(args, "a_z", None)
    direction = excitation_direction(args)
    if a_z is not None:
        if args.level is not None:
            raise BadInput(
                "--a-z goes with --a-x or alone, not with --level (give the "
                "direction of --level by --excitation)"
            )
        overrides["a_z"] = a_z
    if args.from_si:
        damping = {k: overrides.pop(k) for k in ("c_d", "eta_d") if k in overrides}
        case = Case.from_si(**damping, **overrides)
    else:
        case = Case(**overrides)
    if args.level is not None and args.level < 0:
        raise BadInput(f"level must be >= 0 (g RMS), got {args.level!r}")
    if direction is not None and args.level is None and (args.a_x is not None or a_z is not None):
        raise BadInput(
            "--excitation sets the direction of --level; with --a-x / --a-z the amplitudes give it"
        )
    return case.with_excitation(
        level=args.level, a_x=args.a_x, direction=direction if args.level is not None else None
    )


def add_model_args(p: argparse.ArgumentParser, default_model: str = "modal") -> None:
    g = p.add_argument_group("model")
    g.add_argument("--model", default=default_model, help=f"one of {', '.join(MODELS)}")
    g.add_argument("--N", type=int, default=6, help="modal Galerkin modes, 1 to 20")
    g.add_argument("--n-quad", dest="n_quad", type=int, default=None, help="modal quadrature nodes")
    g.add_argument("--elements", type=int, default=4, help="finite elements (default 4)")
    g.add_argument("--element", default="reissner", help=f"one of {', '.join(ELEMENTS)}")
    g.add_argument(
        "--grading", type=float, default=1.0, help="mesh grading towards the clamp (1 = uniform)"
    )
    g.add_argument(
        "--order",
        type=int,
        default=None,
        help="polynomial order of the Simo-Reissner element, 1 to 10 "
        "(default 4; 1 for the corotational element)",
    )
    g.add_argument(
        "--displacement-form",
        dest="mixed",
        action="store_false",
        help="FE harmonic balance in the displacement form (default: mixed form)",
    )


def spec_from_args(args) -> ModelSpec:
    return ModelSpec(
        model=args.model,
        N=args.N,
        n_quad=args.n_quad,
        n_el=args.elements,
        element=args.element,
        grading=args.grading,
        order=args.order,
        mixed=args.mixed,
    )


def add_running_args(p: argparse.ArgumentParser) -> None:
    """--scheduler, --workers, --cache, --no-progress of the commands that run studies."""
    from verification.study import DEFAULT_CACHE

    r = p.add_argument_group("running")
    r.add_argument(
        "--scheduler",
        help="dask scheduler tcp://HOST:PORT, or 'local' for a "
        "LocalCluster (default: local processes)",
    )
    r.add_argument("--workers", type=int, default=2, help="local processes (default 2)")
    r.add_argument("--cache", default=str(DEFAULT_CACHE), help="cache directory")
    r.add_argument("--no-progress", dest="progress", action="store_false")


def add_verdict_args(p: argparse.ArgumentParser) -> None:
    """--allow-failures of the commands whose exit status reports their verdicts."""
    p.add_argument(
        "--allow-failures",
        action="store_true",
        help="exit 0 even when a verdict does not pass (exploratory use)",
    )


def add_output_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="write the result as JSON on stdout")


def parse_range(name: str, text: str) -> tuple[float, float]:
    """``"A:B"`` -> (A, B) with finite A < B; BadInput naming the option otherwise."""
    parts = str(text).split(":")
    try:
        lo, hi = (float(v) for v in parts)
    except ValueError:
        raise BadInput(f"{name} must be a range A:B of two numbers, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise BadInput(f"{name} must be a range A:B with finite A < B, got {text!r}")
    return lo, hi


def add_continuation_args(p: argparse.ArgumentParser) -> None:
    """Control of the continuation runs (defaults: each command's own)."""
    g = p.add_argument_group("continuation control (defaults: as documented per command)")
    g.add_argument("--ds", type=float, help="initial arclength step")
    g.add_argument("--ds-max", dest="ds_max", type=float, help="largest arclength step")
    g.add_argument("--max-steps", dest="max_steps", type=int, help="continuation steps per run")
    g.add_argument(
        "--steps-per-period",
        dest="steps_per_period",
        type=int,
        help="shooting: Gauss-Legendre steps per forcing period (default 48)",
    )


def continuation_options_from_args(args, base):
    """``base`` (a ContinuationOptions) with --ds, --ds-max, --max-steps applied
    (ContinuationOptions.with_steps)."""
    return base.with_steps(*(getattr(args, k, None) for k in ("ds", "ds_max", "max_steps")))


def shooting_options_from_args(args):
    """The frequency-response shooting options with --steps-per-period applied."""
    from analysis.frc import DEFAULT_SHOOTING

    steps = getattr(args, "steps_per_period", None)
    return (
        DEFAULT_SHOOTING
        if steps is None
        else dataclasses.replace(DEFAULT_SHOOTING, steps_per_period=steps)
    )
