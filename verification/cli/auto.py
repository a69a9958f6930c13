"""The modal model's frequency response by AUTO-07p, the paper's tool (or its input files).

AUTO-07p continues the trivial branch, switches at its first period-doubling point and
follows the period-2 branch through its fold; the result has the JSON layout of
``beamcheck frc``. With --export-only only the equations, constants and driver are written.

    beamcheck auto --N 6 --level 0.20 --json
    beamcheck auto --N 6 --a-x 0.0843 --ntst 200 --out auto-run
    beamcheck auto --N 10 --export-only --out auto-files

AUTO-07p runs when it is installed (apt-get install auto-07p gfortran); its files and
output stay in --out, else in a temporary directory.
"""

from __future__ import annotations

from analysis.auto07p.export import AutoOptions, Windows, export
from analysis.auto07p.response import frequency_response_auto
from analysis.auto07p.run import auto_missing
from modal_model import ModalBeam
from physics.errors import BadInput
from solvers.provenance import provenance
from verification.cli.common import add_case_args, add_output_args, case_from_args
from verification.cli.output import emit


def add_args(p):
    g = p.add_argument_group("model")
    g.add_argument("--N", type=int, default=6, help="modal Galerkin modes, 1 to 20")
    g.add_argument(
        "--n-quad",
        dest="n_quad",
        type=int,
        default=None,
        help="modal quadrature nodes (default: the model's)",
    )
    add_case_args(p, omega=False)
    defaults = AutoOptions()
    a = p.add_argument_group("AUTO-07p constants (analysis.auto07p.export.AutoOptions)")
    a.add_argument(
        "--ntst",
        type=int,
        help=f"mesh intervals of the period-2 orbit, 10 to 2000 (default {defaults.ntst})",
    )
    a.add_argument(
        "--ncol",
        type=int,
        help=f"collocation points per interval, 2 to 7 (default {defaults.ncol})",
    )
    a.add_argument(
        "--eps",
        type=float,
        help=f"Newton tolerances EPSL = EPSU, in (0, 1e-4] (default {defaults.epsl:g})",
    )
    a.add_argument(
        "--epss",
        type=float,
        help=f"special-point tolerance EPSS, in (0, 1e-2] (default {defaults.epss:g})",
    )
    a.add_argument(
        "--fd-jacobian",
        dest="jac",
        action="store_const",
        const=0,
        help="let AUTO difference the equations (JAC=0) instead of their exact derivatives (JAC=1)",
    )
    a.add_argument(
        "--ds",
        type=float,
        help=f"first arclength step of the period-2 branch (default {defaults.ds:g})",
    )
    a.add_argument(
        "--ds-max",
        dest="ds_max",
        type=float,
        help=f"largest arclength step (default {defaults.ds_max:g})",
    )
    a.add_argument(
        "--max-steps",
        dest="max_steps",
        type=int,
        help=f"steps of the period-2 run (default {defaults.max_steps})",
    )
    p.add_argument(
        "--Omega-min",
        dest="Omega_min",
        type=float,
        help="lower end of the tongue search (default 0.97 x 2 omega_1)",
    )
    p.add_argument(
        "--Omega-max",
        dest="Omega_max",
        type=float,
        help="upper end of the tongue search (default 1.03 x 2 omega_1)",
    )
    p.add_argument(
        "--export-only",
        dest="export_only",
        action="store_true",
        help="write the files to --out and stop (AUTO-07p not needed)",
    )
    p.add_argument("--out", help="directory of the files and of AUTO's output")
    p.add_argument(
        "--timeout", type=float, default=None, help="seconds AUTO may take (default: no limit)"
    )
    add_output_args(p)


def _options(args) -> AutoOptions:
    """AutoOptions with the given options replacing its defaults (--eps sets both EPSL
    and EPSU)."""
    given = {
        name: getattr(args, name)
        for name in ("ntst", "ncol", "epss", "jac", "ds", "ds_max", "max_steps")
    }
    given.update(epsl=args.eps, epsu=args.eps)
    return AutoOptions(**{k: v for k, v in given.items() if v is not None})


def _Omega_range(args, beam):
    """(Omega_min, Omega_max) from --Omega-min / --Omega-max (a missing end from the
    default window), or None."""
    if args.Omega_min is None and args.Omega_max is None:
        return None
    default = Windows.of(beam)
    return (
        default.Omega_min if args.Omega_min is None else args.Omega_min,
        default.Omega_max if args.Omega_max is None else args.Omega_max,
    )


def _check(args) -> None:
    if args.timeout is not None and not args.timeout > 0:
        raise BadInput(f"timeout must be a number of seconds > 0, got {args.timeout!r}")
    if args.export_only and not args.out:
        raise BadInput("--export-only needs --out DIR, the directory to write the files to")


def run(args) -> int:
    _check(args)
    case = case_from_args(args)
    beam = ModalBeam(case, n_modes=args.N, n_quad=args.n_quad)
    options = _options(args)
    Omega_range = _Omega_range(args, beam)
    if args.export_only:
        files = export(beam, args.out, options, Omega_range)
        result = {"files": files.to_dict(), "case": case.to_dict(), "provenance": provenance()}
        emit(
            result,
            args.json,
            f"wrote {files.equations.name}, "
            f"{', '.join(p.name for p in files.constants)} and {files.driver.name} to "
            f"{files.directory}; run: cd {files.directory} && python3 {files.driver.name}",
        )
        return 0
    missing = auto_missing()
    if missing:
        raise BadInput(f"{missing}; or write the files with --export-only --out DIR")
    return _run_auto(args, beam, options, Omega_range)


def _run_auto(args, beam, options, Omega_range) -> int:
    frc = frequency_response_auto(beam, options, Omega_range, args.out, args.timeout)
    result = frc.to_json()
    result.update(
        method="auto07p",
        model={"model": "modal", "N": beam.n_dof, "n_quad": beam.n_quad},
        provenance=provenance(),
    )
    times = frc.meta["auto07p"]["times"]
    text = [frc.message]
    text += [f"{sp['kind']:>5} at Omega = {sp['Omega']:.10g}" for sp in result["special_points"]]
    text.append(
        f"AUTO-07p: {times['driver']:.2f} s ({times['build']:.2f} s to build the equations)"
    )
    emit(result, args.json, "\n".join(text))
    return 0 if frc.success else 1
