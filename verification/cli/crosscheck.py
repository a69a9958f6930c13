"""The converged cross-check: each model's limit with an error bar, and their agreement.

One row per quantity of the configuration: for the paper's upright beam shaken along its
axis (default level 0.20 g) omega1, omega1_no_gravity, threshold, pd_low, pd_high,
fold_Omega, fold_w, fold_psi, fold_u, peak_w, peak_psi, peak_u; shaken across its axis
(--excitation transverse, or --gravity-angle 90 for the horizontal cantilever: forced, the
period-1 primary resonance near omega_1; default level 0.06 g) omega1, omega1_no_gravity,
the static tip values static_w, static_psi, static_u where the beam sags, and the fold and
peak rows. Each row: the modal limit in N (harmonic balance branches), the FE limit in the
mesh and H carried to the inextensible limit of the modal model (EA, GA_s -> infinity:
--fem-stiffness-check), their difference, the combined error, the verdict agree /
disagree / unresolved, and the FE effect of extension and shear
(verification.crosscheck). Finished points are cached like a study's, so an interrupted
run resumes.

Exit status: 0 when every row agrees; 1 when a row disagrees or is unresolved, or a point
failed (--allow-failures: 0); 2 for bad input. Examples:

    beamcheck crosscheck --level 0.20 --json
    beamcheck crosscheck --excitation transverse
    beamcheck crosscheck --gravity-angle 90 --excitation transverse --level 0.06
    beamcheck crosscheck --level 0.20 --no-gravity --fem-elements 2,4,6 --fem-order 4
    beamcheck crosscheck --level 0.20 --fem-elements none --scheduler tcp://HOST:8786
    beamcheck crosscheck --auto --auto-N 6
"""

from __future__ import annotations

import json
from pathlib import Path

from physics.errors import BadInput
from verification import crosscheck, verdicts
from verification.cli.common import (
    add_case_args,
    add_output_args,
    add_running_args,
    add_verdict_args,
    case_from_args,
    excitation_direction,
)
from verification.cli.output import emit
from verification.study import parse_values


def _defaults(field: str) -> str:
    """ "(default A; forced: B)": a resolution's default in both configurations."""

    def show(resolutions):
        value = getattr(resolutions, field)
        return _csv(value) if isinstance(value, tuple) else value

    return f"(default {show(crosscheck.PARAMETRIC)}; forced: {show(crosscheck.FORCED)})"


def add_args(p):
    add_case_args(p, omega=False)
    g = p.add_argument_group(
        "resolutions (A:B, A:B:step or a,b,c; defaults by configuration: "
        "parametric, and forced by a transverse body acceleration)"
    )
    g.add_argument("--modal-N", dest="modal_N", help=f"modal N-sequence {_defaults('modal_N')}")
    g.add_argument(
        "--modal-harmonics",
        dest="modal_n_harmonics",
        type=int,
        help=f"H of the modal branches {_defaults('modal_n_harmonics')}",
    )
    g.add_argument(
        "--modal-harmonics-check",
        dest="modal_n_harmonics_check",
        type=int,
        help="H of the H-error check at the finest N (0: none) "
        f"{_defaults('modal_n_harmonics_check')}",
    )
    g.add_argument(
        "--fem-elements",
        dest="fem_n_el",
        help=f"FE mesh sequence, or 'none' for the modal side only {_defaults('fem_n_el')}",
    )
    g.add_argument(
        "--fem-harmonics",
        dest="fem_n_harmonics",
        type=int,
        help=f"H of the FE branches {_defaults('fem_n_harmonics')}",
    )
    g.add_argument(
        "--fem-harmonics-check",
        dest="fem_n_harmonics_check",
        type=int,
        help="H of the FE H-error check: the fold and the peaks of every FE "
        "branch again with this H on a window of the branch (0: none, the "
        "FE branch rows then stay unresolved) "
        f"{_defaults('fem_n_harmonics_check')}",
    )
    g.add_argument(
        "--fem-order",
        dest="fem_order",
        type=int,
        help=f"FE element order, 1 to 10 {_defaults('fem_order')}",
    )
    g.add_argument(
        "--fem-stiffness-check",
        dest="fem_stiffness_check",
        type=float,
        help="factor k of the FE extensibility check: a mesh (the finest; "
        "forced: 2 elements when in the sequence) again with EA and GA_s "
        "times k, the FE limits extrapolated in 1/EA to the inextensible one "
        "of the modal model (0: none, the FE side keeps its finite stiffness) "
        f"{_defaults('fem_stiffness_check')}",
    )
    a = p.add_argument_group("AUTO-07p (the paper's solver) on the modal model")
    a.add_argument(
        "--auto",
        action="store_true",
        help="instead: AUTO-07p's PD points, fold Omega and fold values against "
        "shooting (also step-converged) and harmonic balance, at --level "
        "(default 0.15, 0.20 and 0.25 g)",
    )
    a.add_argument(
        "--auto-N",
        dest="auto_N",
        default="6,10",
        help="N of the AUTO-07p comparison (default %(default)s)",
    )
    add_running_args(p)
    add_verdict_args(p)
    p.add_argument("--out", help="also write the result JSON to this file")
    add_output_args(p)


def _csv(values) -> str:
    return ",".join(str(v) for v in values)


def _integers(text: str, name: str) -> tuple:
    if text.strip().lower() == "none":
        return ()
    values = parse_values(text, name)
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise BadInput(f"{name} must be integers, got {text!r}")
    return tuple(values)


def _text(result: dict) -> str:
    def fmt(side):
        if side["value"] is None:
            return f"{'-':>14} {'':>9}"
        err = "-" if side["error"] is None else f"{side['error']:.1e}"
        return f"{side['value']:14.9f} +-{err:>8}"

    lines = [f"{'quantity':>17} {'modal':>25} {'FE':>25} {'rel. diff':>10} verdict   FE ext./shear"]
    for row in result["rows"]:
        rel, effect = row["relative_difference"], crosscheck.extensibility_effect(row)
        effect = "-" if effect is None else f"{effect:.2e}"
        lines.append(
            f"{row['quantity']:>17} {fmt(row['modal'])} {fmt(row['fem'])} "
            f"{'-' if rel is None else f'{rel:10.2e}':>10} {row['verdict']:<10}"
            f"{effect:>10}"
        )
    for fail in result["failures"]:
        lines.append(
            f"failed: {fail['quantity']} {fail['model']} N={fail['N']} "
            f"n_el={fail['n_el']}: {fail['error']}"
        )
    t = result["timing"]
    lines.append(
        f"{t['wall_time']:.1f} s; worker time of the computed points "
        f"{t['computed_worker_time']:.1f} s (all modal points {t['modal_worker_time']:.1f} s,"
        f" FE {t['fem_worker_time']:.1f} s)"
    )
    return "\n".join(lines)


def run(args) -> int:
    if not 1 <= args.workers <= 64:
        raise BadInput(f"--workers must be in [1, 64], got {args.workers}")
    if args.auto:
        return _run_auto(args)
    case = case_from_args(args)
    if args.level is None and args.a_x is None and args.a_z is None:
        direction = excitation_direction(args)
        probe = case.with_excitation(level=1.0, direction=direction)
        case = case.with_excitation(level=crosscheck.resolutions(probe).level, direction=direction)
    given = {
        name: getattr(args, name)
        for name in (
            "fem_n_harmonics",
            "fem_order",
            "fem_n_harmonics_check",
            "modal_n_harmonics",
            "modal_n_harmonics_check",
            "fem_stiffness_check",
        )
        if getattr(args, name) is not None
    }
    if args.modal_N is not None:
        given["modal_N"] = _integers(args.modal_N, "modal-N")
    if args.fem_n_el is not None:
        given["fem_n_el"] = _integers(args.fem_n_el, "fem-elements")
    result = crosscheck.run(
        case,
        scheduler=args.scheduler,
        max_workers=args.workers,
        cache=args.cache,
        progress=args.progress,
        **given,
    )
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=1, allow_nan=False))
    outcome = verdicts.outcome(
        (),
        result["rows"],
        [(f"{f['quantity']} {f['model']}", f["error"]) for f in result["failures"]],
    )
    result["passed"], result["problems"] = outcome["passed"], outcome["problems"]
    emit(result, args.json, _text(result))
    return 0 if outcome["passed"] or args.allow_failures else 1


def _run_auto(args) -> int:
    """``--auto``: verification.auto_check at --level (or its three default levels)."""
    from analysis.auto07p.run import auto_missing
    from verification.auto_check import auto_crosscheck, default_cases

    N = _integers(args.auto_N, "auto-N")
    for n in N:
        if not 1 <= n <= 20:
            raise BadInput(f"--auto-N must be integers in [1, 20], got {args.auto_N!r}")
    case = case_from_args(args)
    cases = (
        default_cases()
        if args.level is None and args.a_x is None
        else {f"a_x = {case.a_x:.6g}": case}
    )
    missing = auto_missing()
    if missing:
        raise BadInput(missing)
    result = auto_crosscheck(cases, n_modes=N)
    rows = result["rows"]
    result["passed"] = all(r.get("verdict") == "pass" for r in rows) and bool(rows)
    lines = [
        f"{'case':>12} {'N':>3} {'quantity':>11} {'AUTO-07p':>16} {'dt->0 - AUTO':>13} "
        f"{'shooting - AUTO':>16} {'HB - AUTO':>10} verdict"
    ]
    for r in rows:

        def diff(key, r=r):
            value = r.get(key)
            return "-" if value is None else f"{value:.2e}"

        lines.append(
            f"{r['case']:>12} {r['N']:>3} {r['quantity']:>11} "
            f"{r['auto07p'] if r['auto07p'] is not None else float('nan'):16.11f} "
            f"{diff('shooting_dt0_minus_auto07p'):>13} "
            f"{diff('shooting_minus_auto07p'):>16} {diff('hb_minus_auto07p'):>10} "
            f"{r.get('verdict', '-')}"
        )
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=1, allow_nan=False))
    emit(result, args.json, "\n".join(lines))
    return 0 if result["passed"] or args.allow_failures else 1
