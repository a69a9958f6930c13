"""Backbone curve of a mode: the free, undamped periodic orbits of either model (its
nonlinear normal mode), frequency against amplitude, with their folds and branch points.

The case's excitation and damping are removed (a_x = c_d = eta_d = 0); every other group
(gravity, the tip mass, J_d, slenderness, nu, k_shear) comes from the options. The
amplitude of an orbit, the axis of --amplitude-range, is the maximum over the orbit of the
tip rotation |psi_tip| in rad (analysis.backbone); the curve starts from the linear mode
(omega_k about the static equilibrium) and ends at the orbit whose amplitude is the upper
end. A computed backbone is kept under --cache and read again for the same inputs.

With --crosscheck, the first mode's backbone of both models instead, each converged in its
resolution with an error bar (verification.backbone_check): the frequency at tip rotations
0.5, 1, 1.5 and 2 rad, each modal limit against the FE limit with its verdict
(verification.verdicts.BACKBONE_TOLERANCE); --model, --mode, --method and the
single-backbone options are then not used, the points are cached like a study's.

Exit status: 0 when the backbone reached the upper amplitude (--crosscheck: every row
agrees); 1 when it stopped before (a row disagrees or is unresolved, or a point failed;
--allow-failures: 0); 2 for bad input. Examples:

    beamcheck backbone --model modal --mode 1 --amplitude-range 0:0.9 --json
    beamcheck backbone --model fem --amplitude-range 0:2 --targets 0.5,1,1.5 --json
    beamcheck backbone --model modal --method shooting --gamma 0 --no-gravity
    beamcheck backbone --crosscheck --json
"""

from __future__ import annotations

import json
from pathlib import Path

from analysis.backbone import (
    AMPLITUDE_STEP,
    AMPLITUDES,
    DEFAULT_HARMONICS,
    METHODS,
    check_arguments,
)
from physics.errors import BadInput
from solvers.provenance import provenance
from verification import backbone_check, verdicts
from verification.backbone_check import stored_backbone
from verification.cli.common import (
    add_case_args,
    add_model_args,
    add_output_args,
    add_verdict_args,
    case_from_args,
    parse_range,
    spec_from_args,
)
from verification.cli.crosscheck import _csv, _integers
from verification.cli.crosscheck import _text as crosscheck_text
from verification.cli.output import emit
from verification.progress import progress_bar
from verification.study import parse_values


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    g = p.add_argument_group("backbone")
    g.add_argument(
        "--mode", type=int, default=1, help="the linear mode k the family starts from (default 1)"
    )
    g.add_argument(
        "--amplitude-range",
        dest="amplitude_range",
        default="0:0.9",
        metavar="A:B",
        help="range of the amplitude, the maximum of |psi_tip| over the orbit in "
        "rad (default %(default)s; 0: from the linear limit)",
    )
    g.add_argument(
        "--targets", default="", help="amplitudes inside the range whose orbits are located (a,b,c)"
    )
    g.add_argument(
        "--method",
        default="hb",
        help=f"one of {', '.join(METHODS)} (shooting: the modal model; default %(default)s)",
    )
    g.add_argument(
        "--harmonics",
        type=int,
        default=DEFAULT_HARMONICS,
        help="harmonic-balance harmonics H (default %(default)s)",
    )
    g.add_argument(
        "--amplitude-step",
        dest="amplitude_step",
        type=float,
        default=AMPLITUDE_STEP,
        help="largest step along the family in rad of amplitude (default %(default)s)",
    )
    g.add_argument(
        "--amplitude",
        default=AMPLITUDES[0],
        help=f"the amplitude observable, one of {', '.join(AMPLITUDES)} (the "
        f"second: the modal tip rotation recovered from the moment balance)",
    )
    g.add_argument(
        "--stop-at-fold",
        dest="stop_at_fold",
        action="store_true",
        help="end at the first fold of the family (its first internal resonance)",
    )
    g.add_argument(
        "--no-stability",
        dest="stability",
        action="store_false",
        help="leave out the Floquet multipliers of the modal model",
    )
    g.add_argument(
        "--cache",
        default="results/cache",
        help="directory of the stored backbones and cross-check points "
        "(default %(default)s; 'none': compute, keep nothing)",
    )
    _add_crosscheck_args(p)
    add_verdict_args(p)
    p.add_argument("--out", help="also write the result JSON to this file")
    add_output_args(p)


def _add_crosscheck_args(p):
    b = backbone_check
    g = p.add_argument_group("the cross-check of both models' first backbone (--crosscheck)")
    g.add_argument(
        "--crosscheck",
        action="store_true",
        help="the backbone rows of both models, converged, with their verdicts",
    )
    g.add_argument(
        "--modal-N",
        dest="modal_N",
        default=_csv(b.BACKBONE_MODAL_N),
        help="modal N-sequence (default %(default)s)",
    )
    g.add_argument(
        "--modal-harmonics",
        dest="modal_n_harmonics",
        type=int,
        default=b.BACKBONE_MODAL_HARMONICS,
        help="H of the modal backbones (default %(default)s)",
    )
    g.add_argument(
        "--modal-harmonics-check",
        dest="modal_n_harmonics_check",
        type=int,
        default=b.BACKBONE_MODAL_HARMONICS_CHECK,
        help="H of the H-error check at the finest N (0: none; default %(default)s)",
    )
    g.add_argument(
        "--fem-elements",
        dest="fem_n_el",
        default=_csv(b.BACKBONE_FE_ELEMENTS),
        help="FE mesh sequence, or 'none' for the modal side only (default %(default)s)",
    )
    g.add_argument(
        "--fem-order",
        dest="fem_order",
        type=int,
        default=b.BACKBONE_FE_ORDER,
        help="FE element order, 1 to 10 (default %(default)s)",
    )
    g.add_argument(
        "--fem-harmonics",
        dest="fem_n_harmonics",
        type=int,
        default=b.BACKBONE_FE_HARMONICS,
        help="H of the FE backbones (default %(default)s)",
    )
    g.add_argument(
        "--fem-harmonics-check",
        dest="fem_n_harmonics_check",
        type=int,
        default=b.BACKBONE_FE_HARMONICS_CHECK,
        help="H of the FE H-error check on the finest mesh (0: none; default %(default)s)",
    )
    g.add_argument(
        "--fem-stiffness-check",
        dest="fem_stiffness_check",
        type=float,
        default=b.BACKBONE_FE_STIFFNESS,
        help="factor k of the FE extensibility check: the finest mesh again "
        "with EA and GA_s times k, extrapolated to the inextensible modal "
        "limit (0: none; default %(default)s)",
    )
    g.add_argument("--workers", type=int, default=2, help="local processes (default 2)")
    g.add_argument("--scheduler", help="dask scheduler tcp://HOST:PORT (default: local processes)")
    g.add_argument("--no-progress", dest="progress", action="store_false")


def _targets(text: str) -> tuple:
    if not text.strip():
        return ()
    values = parse_values(text, "targets")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise BadInput(f"targets must be numbers a,b,c, got {text!r}")
    return tuple(float(v) for v in values)


def _text(result: dict) -> str:
    lines = [
        f"{result['label']}, mode {result['mode']}, {result['method']}: "
        f"{result['message']} (omega_{result['mode']} = {result['omega_k']:.10g}, "
        f"{len(result['points'])} points, {result['wall_time']:.1f} s)",
        f"{'Omega/omega_k':>14} {'amplitude':>10} {'w_tip':>9} {'u_tip':>9} "
        f"{'energy':>10}  stability",
    ]
    points = result["points"]
    stride = max(1, len(points) // 20)
    for row in points[::stride] + ([points[-1]] if (len(points) - 1) % stride else []):
        lines.append(
            f"{row['Omega_ratio']:14.10f} {row['amplitude']:10.6f} "
            f"{row['w_tip']:9.6f} {row['u_tip']:9.6f} {row['energy'] or 0:10.6f}  "
            f"{row.get('stability') or '-'}"
        )
    for sp in result["special_points"]:
        lines.append(
            f"{sp['kind']:>14} at Omega/omega_k = {sp['Omega_ratio']:.10f}, "
            f"amplitude {sp['amplitude']:.8f}"
        )
    return "\n".join(lines)


def run(args) -> int:
    if args.crosscheck:
        return _run_crosscheck(args)
    case = case_from_args(args)
    spec = spec_from_args(args)
    amplitude_range = parse_range("--amplitude-range", args.amplitude_range)
    targets = _targets(args.targets)
    check_arguments(
        spec,
        args.mode,
        amplitude_range,
        args.method,
        targets,
        args.amplitude,
        args.harmonics,
        args.amplitude_step,
    )
    spec.build(case)  # validates the resolution before the bar
    bar = progress_bar(total=100.0, desc="backbone", unit="%", leave=False)
    key = f"{args.amplitude}_max"
    span = amplitude_range[1] - amplitude_range[0]

    def progress(point):
        done = 100.0 * (point.record.get(key, 0.0) - amplitude_range[0]) / span
        bar.update(max(0.0, min(100.0, done) - bar.n))

    try:
        res = stored_backbone(
            spec,
            case,
            None if args.cache == "none" else args.cache,
            mode=args.mode,
            amplitude_range=amplitude_range,
            method=args.method,
            n_harmonics=args.harmonics,
            targets=targets,
            stability=args.stability,
            amplitude=args.amplitude,
            amplitude_step=args.amplitude_step,
            stop_at_fold=args.stop_at_fold,
            progress=progress,
        )
    finally:
        bar.close()
    result = res.to_json()
    result["provenance"] = provenance()
    _write(result, args.out)
    emit(result, args.json, _text(result))
    return 0 if res.success else 1


def _run_crosscheck(args) -> int:
    """--crosscheck: verification.backbone_check.run and the verdicts of its rows."""
    if not 1 <= args.workers <= 64:
        raise BadInput(f"--workers must be in [1, 64], got {args.workers}")
    if args.cache == "none":
        raise BadInput(
            "--cache must be a directory with --crosscheck (its points are "
            "cached like a study's), got 'none'"
        )
    result = backbone_check.run(
        case_from_args(args),
        modal_N=_integers(args.modal_N, "modal-N"),
        fem_n_el=_integers(args.fem_n_el, "fem-elements"),
        modal_n_harmonics=args.modal_n_harmonics,
        modal_n_harmonics_check=args.modal_n_harmonics_check or None,
        fem_order=args.fem_order,
        fem_n_harmonics=args.fem_n_harmonics,
        fem_n_harmonics_check=args.fem_n_harmonics_check or None,
        fem_stiffness_check=args.fem_stiffness_check or None,
        scheduler=args.scheduler,
        max_workers=args.workers,
        cache=args.cache,
        progress=args.progress,
    )
    outcome = verdicts.outcome(
        (),
        result["rows"],
        [(f"{f['quantity']} {f['model']}", f["error"]) for f in result["failures"]],
    )
    result["passed"], result["problems"] = outcome["passed"], outcome["problems"]
    _write(result, args.out)
    emit(result, args.json, crosscheck_text(result))
    return 0 if outcome["passed"] or args.allow_failures else 1


def _write(result: dict, out: str | None) -> None:
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(result, indent=1, allow_nan=False))
