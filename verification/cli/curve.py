"""Two-parameter curves in the (Omega, a_x) plane: the instability tongue (with its minimum,
the threshold) or the fold of the period-2 branch against the excitation level.

    beamcheck curve --model modal --kind tongue --level-range 0.12:0.30 --json
    beamcheck curve --model modal --kind fold --level-range 0.13:0.30 --json
    beamcheck curve --model fem --elements 16 --harmonics 30 --kind fold --level-range 0.15:0.25
"""

from __future__ import annotations

from analysis.curves import CURVES, START_LEVEL, curve_json, curve_options
from analysis.response import check_method, default_harmonics
from physics.errors import BadInput, NoSolution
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


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    p.add_argument("--kind", required=True, help=f"one of {', '.join(CURVES)}")
    p.add_argument(
        "--level-range",
        dest="level_range",
        required=True,
        help="A:B, RMS levels in g (a_x = sqrt(2) level Gamma) the curve spans",
    )
    p.add_argument(
        "--Omega-range",
        dest="Omega_range",
        help="A:B, the window the start is sought in (tongue: the edges at the "
        "top level must lie in it; fold: the search of the one-parameter "
        "branch)",
    )
    p.add_argument(
        "--method",
        default=None,
        help="hb (harmonic balance, the default) or shooting (the modal model only)",
    )
    p.add_argument(
        "--harmonics",
        type=int,
        default=None,
        help="harmonic-balance harmonics H (default, of Omega/2: 56 for the modal model, "
        "30 for the FE model)",
    )
    add_continuation_args(p)
    add_output_args(p)


def check_curve(spec, kind: str, method: str, harmonics: int) -> None:
    """BadInput naming the bad option (the method as for frc)."""
    if kind not in CURVES:
        raise BadInput(f"kind must be one of {CURVES}, got {kind!r}")
    check_method(method, spec, harmonics)


def run(args) -> int:
    from analysis.curves import fold_curve, level_to_a_x, tongue

    case = case_from_args(args)
    spec = spec_from_args(args)
    method = args.method or spec.default_method
    if args.harmonics is None:
        args.harmonics = default_harmonics(case, spec.model)
    check_curve(spec, args.kind, method, args.harmonics)
    hb = method == "hb"  # the FE model's harmonic balance is in its mixed form
    levels = parse_range("--level-range", args.level_range)
    if levels[0] < 0:
        raise BadInput(f"--level-range must lie in [0, inf) g, got {args.level_range!r}")
    Omega_range = parse_range("--Omega-range", args.Omega_range) if args.Omega_range else None
    if Omega_range is not None and Omega_range[0] <= 0:
        raise BadInput(f"--Omega-range must lie in (0, inf), got {args.Omega_range!r}")
    options = continuation_options_from_args(args, curve_options(method, args.kind))
    shooting = shooting_options_from_args(args)
    a_x_range = tuple(level_to_a_x(case, v) for v in levels)
    bar = progress_bar(desc="curve", unit="pt", leave=False)
    common = dict(
        method=method,
        options=options,
        n_harmonics=args.harmonics,
        shooting=shooting,
        progress=lambda *_: bar.update(1),
    )
    try:
        if args.kind == "tongue":
            result = tongue(
                spec.build(case.replace(a_x=a_x_range[1]), harmonic_balance=hb),
                a_x_range,
                Omega_window=Omega_range,
                **common,
            )
        else:
            start = min(max(START_LEVEL, levels[0]), levels[1])
            system = spec.build(case.replace(a_x=level_to_a_x(case, start)), harmonic_balance=hb)
            try:
                result = fold_curve(system, a_x_range, Omega_range=Omega_range, **common)
            except NoSolution as err:
                raise _below_threshold(spec, case, levels) or err from err
    finally:
        bar.close()
    out = curve_json(result, case)
    out.update(
        model=spec.to_dict(), case=case.to_dict(), level_range=list(levels), provenance=provenance()
    )
    text = [f"{args.kind} curve: {len(out['points'])} points, {result.message}"]
    text += [
        f"{sp['kind']:>8} at Omega = {sp['Omega']:.10g}, a_x = {sp['a_x']:.10g} "
        f"({sp['level_g_rms']:.8g} g RMS)"
        for sp in out["special_points"]
    ]
    emit(out, args.json, "\n".join(text))
    return 0 if result.success else 1


def _below_threshold(spec, case, levels: tuple):
    """NoSolution saying that the fold curve needs levels above the instability threshold,
    when ``levels`` lie below it (the modal model's linear Floquet threshold at the same N,
    or N = 6 for the FE model); None otherwise."""
    from analysis.linear import threshold
    from analysis.models import ModelSpec
    from verification.quantities import MAGNUS_STEPS

    modal = spec if spec.model == "modal" else ModelSpec("modal", N=6)
    level = threshold(modal.build(case), case, MAGNUS_STEPS)["level_g_rms"]
    if levels[1] >= level:
        return None
    return NoSolution(
        f"no parametric-resonance tongue below {level:.4f} g RMS (the "
        f"instability threshold of {modal.label()}): the fold curve exists only "
        f"above it, and --level-range {levels[0]:g}:{levels[1]:g} lies below; "
        f"try a range that ends above {level:.4f}"
    )
