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

An unresolved row is refined by default: the resolution that dominates its error bar is
raised one step and the cross-check run again (the cache keeps the other points), until
every row is decided, --budget seconds are spent (a round then starts no new point, and
the rows it could not decide stay unresolved with the resolution they need) or a
resolution reaches its cap (verification.crosscheck.refine); rows decided earlier are kept
as they were, a disagreement once it is seen again after one more refinement. The
refinements made, and what a row still unresolved would need, are listed. --no-refine:
one run at the given resolutions. --levels runs the cross-check at each level and adds,
per quantity, the difference and the combined error against the level.

Exit status: 0 when every row (at every level) agrees; 1 when a row disagrees or is
unresolved, or a point failed (--allow-failures: 0); 2 for bad input. Examples:

    beamcheck crosscheck --level 0.20 --json
    beamcheck crosscheck --level 0.25 --budget 300
    beamcheck crosscheck --levels 0.13:0.30:8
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
from verification.crosscheck import refine
from verification.crosscheck.levels import level_cases, level_summary, parse_levels, run_cases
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
    r = p.add_argument_group("refinement and levels")
    r.add_argument(
        "--no-refine",
        dest="refine",
        action="store_false",
        help="one run at the given resolutions: unresolved rows stay unresolved",
    )
    r.add_argument(
        "--budget",
        type=float,
        default=refine.DEFAULT_BUDGET,
        help="wall time (s, per level) after which no refinement round, and no new point "
        "of a round, starts "
        "(default %(default)g; caps: "
        + ", ".join(f"{k} {v:g}" for k, v in refine.CAPS.items())
        + ")",
    )
    r.add_argument(
        "--levels",
        help="the cross-check at each of these levels (g RMS along --excitation): "
        "A:B:n (n levels from A to B) or a,b,c; not with --level / --a-x / --a-z",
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
    lines += _refinement_text(result.get("refinement"))
    t = result["timing"]
    lines.append(
        f"{t['wall_time']:.1f} s; worker time of the computed points "
        f"{t['computed_worker_time']:.1f} s (all modal points {t['modal_worker_time']:.1f} s,"
        f" FE {t['fem_worker_time']:.1f} s)"
    )
    return "\n".join(lines)


def _refinement_text(refinement: dict | None) -> list:
    """The refinements made and what each row still unresolved would need."""
    if refinement is None:
        return []
    lines = []
    for r in refinement["refinements"]:
        raised = ", ".join(f"{k} {v['from']} -> {v['to']}" for k, v in r["raised"].items())
        lines.append(
            f"refined (round {r['round']}, {', '.join(r['rows'])}): {raised}: {r['reason']}"
        )
    if refinement.get("interrupted"):
        stopped = refinement["round_points"][-1]["not_started"]
        lines.append(
            f"round {refinement['interrupted']} stopped by the budget: {stopped} point(s) not "
            f"started; its rows not decided keep the previous round's entries"
        )
    points = refinement.get("round_points", [])
    if len(points) > 1:
        lines.append(
            "points computed / from the cache per run: "
            + ", ".join(f"{p['computed']} / {p['cached']}" for p in points)
        )
    for need in refinement["needs"]:
        raised = need["raise"] and ", ".join(f"{k} -> {v['to']}" for k, v in need["raise"].items())
        lines.append(f"unresolved {need['quantity']}: needs {raised or '-'} ({need['why']})")
    return lines


def _levels_text(results: list, summary: dict) -> str:
    """Each level's table, then per quantity the difference and the combined error against
    the level."""
    blocks = [f"level {r['case']['level_g_rms']:.6g} g\n{_text(r)}" for r in results]
    lines = [f"{'quantity':>17} {'level':>8} {'difference':>11} {'comb. error':>11} verdict"]
    for name, entries in summary.items():
        for e in entries:
            diff, comb = e["difference"], e["combined_error"]
            lines.append(
                f"{name:>17} {e['level']:8.4f} {'-' if diff is None else f'{diff:.2e}':>11} "
                f"{'-' if comb is None else f'{comb:.2e}':>11} {e['verdict']}"
            )
    return "\n\n".join(blocks + ["\n".join(lines)])


def _budget(args) -> float:
    budget = args.budget
    if not (budget >= 0.0 and budget < float("inf")):
        raise BadInput(f"--budget must be a number of seconds >= 0, got {budget!r}")
    return budget


def _levels(args) -> tuple | None:
    if args.levels is None:
        return None
    if args.level is not None or args.a_x is not None or args.a_z is not None:
        raise BadInput("--levels goes alone, not with --level, --a-x or --a-z")
    return parse_levels(args.levels)


def run(args) -> int:
    if not 1 <= args.workers <= 64:
        raise BadInput(f"--workers must be in [1, 64], got {args.workers}")
    if args.auto:
        return _run_auto(args)
    budget, levels = _budget(args), _levels(args)
    case = case_from_args(args)
    direction = excitation_direction(args)
    if args.level is None and args.a_x is None and args.a_z is None:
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
    cases = [case] if levels is None else level_cases(case, levels, direction)
    for c in cases:  # bad overrides are refused before anything runs
        crosscheck.configuration(c, **given)
    running = {
        "scheduler": args.scheduler,
        "max_workers": args.workers,
        "cache": args.cache,
        "progress": args.progress,
    }
    results = run_cases(
        cases, refined=args.refine, budget=budget, runner=crosscheck.run, **running, **given
    )
    if levels is None:
        result, text = results[0], _text(results[0])
    else:
        summary = level_summary(levels, results)
        result, text = {"levels": results, "summary": summary}, _levels_text(results, summary)
    outcome = verdicts.outcome(
        (),
        results[0]["rows"] if levels is None else verdicts.level_rows(results),
        [(f"{f['quantity']} {f['model']}", f["error"]) for r in results for f in r["failures"]],
    )
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=1, allow_nan=False))
    result["passed"], result["problems"] = outcome["passed"], outcome["problems"]
    emit(result, args.json, text)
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
