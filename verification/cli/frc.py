"""Frequency-response curve: of the parametric resonance (the upright beam shaken along its
axis), PD points of the trivial solution and the period-2 branch through its fold; of the
primary resonance of a forced beam (--excitation transverse, or the weight across the
axis, --gravity-angle 90), the period-1 branch near omega_1 from the linear response at
small amplitude through its folds; Floquet (shooting) or Hill (harmonic balance)
stability of every point; or, with ``--parameter``, the period-2 response at a fixed
Omega against a case parameter.

    beamcheck frc --model modal --level 0.20 --json
    beamcheck frc --excitation transverse --level 0.06 --json
    beamcheck frc --model fem --gravity-angle 90 --excitation transverse --level 0.06 --harmonics 12
    beamcheck frc --parameter level --Omega 3.75 --range 0.12:0.30 --json
"""

from __future__ import annotations

from analysis.response import (
    branch_options,
    check_method,
    default_harmonics,
    model_response,
    period_multiple,
)
from physics.case import field_name
from physics.errors import BadInput
from solvers.provenance import provenance
from verification.cli.common import (
    add_case_args,
    add_continuation_args,
    add_model_args,
    add_output_args,
    case_from_args,
    continuation_options_from_args,
    parse_range,
    shooting_options_from_args,
    spec_from_args,
)
from verification.cli.output import emit
from verification.progress import progress_bar

#: --parameter values: Omega (the frequency-response curve) or a case parameter at fixed
#: Omega (analysis.frc_parameter.PARAMETERS; gamma, the paper's symbol, is tip_mass_ratio).
PARAMETER_CHOICES = ("Omega", "level", "a_x", "Gamma", "c_d", "eta_d", "gamma")


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    p.add_argument(
        "--method",
        default=None,
        help="hb (harmonic balance, the default) or shooting (the modal model only)",
    )
    p.add_argument(
        "--harmonics",
        type=int,
        default=None,
        help="harmonic-balance harmonics H (default, of Omega/2: 56 for the modal "
        "model, whose 0.20 g fold they resolve to 2e-9, 30 for the FE model, whose "
        "fold values need about 30; forced: 16 of Omega)",
    )
    p.add_argument(
        "--full-basis",
        action="store_true",
        help="harmonic balance in the full Fourier basis instead of the "
        "half-period symmetric subspace (shows symmetry-breaking "
        "bifurcations; a forced response is always in the full basis)",
    )
    p.add_argument(
        "--period-multiple",
        dest="period_multiple",
        type=int,
        default=None,
        help="the response period in forcing periods (default the problem's: 2 "
        "for the parametric resonance, 1 for a forced beam)",
    )
    p.add_argument(
        "--parameter",
        default="Omega",
        help=f"continued parameter, one of {', '.join(PARAMETER_CHOICES)} "
        f"(default Omega; the others at fixed --Omega over --range)",
    )
    p.add_argument("--Omega", type=float, help="fixed excitation frequency (with --parameter)")
    p.add_argument(
        "--range",
        dest="range_",
        metavar="A:B",
        help="range of the continued parameter (with --parameter; level in g RMS)",
    )
    p.add_argument(
        "--Omega-min",
        dest="Omega_min",
        type=float,
        help="lower end of the tongue search (default 0.97 x 2 omega_1; forced: "
        "of the branch, 0.8 omega_1)",
    )
    p.add_argument(
        "--Omega-max",
        dest="Omega_max",
        type=float,
        help="upper end of the tongue search (default 1.03 x 2 omega_1; forced: "
        "of the branch, 1.3 omega_1)",
    )
    add_continuation_args(p)
    p.add_argument("--plot", help="write the curve (w, psi, u against Omega) to this PNG")
    p.add_argument("--out", help="save the branches and orbits (npz + JSON) in this directory")
    add_output_args(p)


def _Omega_range(args, spec, case):
    """(Omega_min, Omega_max) from --Omega-min / --Omega-max (a missing end from the
    default window), or None."""
    from analysis.frc import tongue_window

    return tongue_window(spec, case, args.Omega_min, args.Omega_max)


def _branch_options(args, method: str, case):
    """The branch options with --ds, --ds-max, --max-steps applied."""
    return continuation_options_from_args(args, branch_options(method, case))


def _check_parameter_args(args, case) -> None:
    if args.parameter not in PARAMETER_CHOICES:
        raise BadInput(f"parameter must be one of {PARAMETER_CHOICES}, got {args.parameter!r}")
    if args.parameter != "Omega" and case.excitation == "forced":
        raise BadInput(
            "--parameter continues the period-2 parametric response; a forced "
            "case (a transverse body acceleration) has its frequency response "
            "only (--parameter Omega)"
        )
    if args.parameter == "Omega":
        if args.Omega is not None or args.range_ is not None:
            raise BadInput(
                "--Omega and --range go with --parameter (level, a_x, Gamma, c_d, eta_d or gamma)"
            )
        return
    if args.Omega is None or args.range_ is None:
        raise BadInput(f"--parameter {args.parameter} needs --Omega and --range A:B")
    if not args.Omega > 0 or args.Omega == float("inf"):
        raise BadInput(f"--Omega must be a finite number > 0, got {args.Omega!r}")
    lo, _ = parse_range("--range", args.range_)
    if lo < 0:
        raise BadInput(f"--range must lie in [0, inf) for {args.parameter}, got {args.range_!r}")


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    method = args.method or spec.default_method
    if args.harmonics is None:
        args.harmonics = default_harmonics(case, spec.model)
    check_method(method, spec, args.harmonics)
    _check_parameter_args(args, case)
    period = period_multiple(case, args.period_multiple)
    spec.build(case)  # validates the resolution before the progress bar
    options = _branch_options(args, method, case)
    shooting = shooting_options_from_args(args)
    Omega_range = _Omega_range(args, spec, case)
    bar = progress_bar(desc="frc", unit="pt", leave=False)
    try:
        if args.parameter != "Omega":
            return _run_parameter(
                args, spec, case, method, options, shooting, Omega_range, lambda *_: bar.update(1)
            )
        frc = model_response(
            spec,
            case,
            method,
            n_harmonics=args.harmonics,
            progress=lambda *_: bar.update(1),
            symmetric=not args.full_basis,
            Omega_range=Omega_range,
            options=options,
            shooting=shooting,
            period=period,
        )
    finally:
        bar.close()
    result = frc.to_json()
    result.update(method=method, model=spec.to_dict(), provenance=provenance())
    if args.out:
        frc.save(args.out)
    if args.plot:
        from verification.report.figures import frc_plot_file

        frc_plot_file({spec.label(): result["branch"]}, f"{case.level_g_rms:.3g} g RMS", args.plot)
    peak = max(result["branch"], key=lambda p: p["w_tip_max"], default=None)
    text = [frc.message]
    for sp in result["special_points"]:
        text.append(f"{sp['kind']:>5} at Omega = {sp['Omega']:.10g}")
    if peak:
        text.append(f"peak w_tip = {peak['w_tip_max']:.6g} at Omega = {peak['Omega']:.8g}")
    emit(result, args.json, "\n".join(text))
    return 0 if frc.success else 1


def _run_parameter(args, spec, case, method, options, shooting, Omega_range, progress) -> int:
    from analysis.frc_parameter import parameter_options, parameter_response

    parameter = field_name(args.parameter)
    response = parameter_response(
        spec.build(case, harmonic_balance=method == "hb"),
        parameter,
        args.Omega,
        parse_range("--range", args.range_),
        method=method,
        n_harmonics=args.harmonics,
        shooting=shooting,
        options=continuation_options_from_args(args, parameter_options(method)),
        Omega_range=Omega_range,
        progress=progress,
    )
    result = response.to_json()
    result.update(model=spec.to_dict(), provenance=provenance())
    key = "level_g_rms" if parameter == "level" else parameter
    text = [response.message]
    text += [f"{sp['kind']:>5} at {key} = {sp[key]:.10g}" for sp in result["special_points"]]
    emit(result, args.json, "\n".join(text))
    return 0 if response.success else 1
