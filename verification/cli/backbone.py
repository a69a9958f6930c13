"""Backbone curve of a mode: the free, undamped periodic orbits of either model (its
nonlinear normal mode), frequency against amplitude, with their folds and branch points.

The case's excitation and damping are removed (a_x = c_d = eta_d = 0); every other group
(gravity, the tip mass, J_d, slenderness, nu, k_shear) comes from the options. The
amplitude of an orbit, the axis of --amplitude-range, is the maximum over the orbit of the
tip rotation |psi_tip| in rad (analysis.backbone); the curve starts from the linear mode
(omega_k about the static equilibrium) and ends at the orbit whose amplitude is the upper
end. A computed backbone is kept under --cache and read again for the same inputs.

    beamcheck backbone --model modal --mode 1 --amplitude-range 0:0.9 --json
    beamcheck backbone --model fem --amplitude-range 0:2 --targets 0.5,1,1.5 --json
    beamcheck backbone --model modal --method shooting --gamma 0 --no-gravity
"""
from __future__ import annotations

from analysis.backbone import (AMPLITUDE_STEP, AMPLITUDES, DEFAULT_HARMONICS, METHODS)
from physics.errors import BadInput
from solvers.provenance import provenance
from verification.backbone_check import stored_backbone
from verification.cli.common import (add_case_args, add_model_args, add_output_args,
                                     case_from_args, parse_range, spec_from_args)
from verification.cli.output import emit
from verification.progress import progress_bar
from verification.study import parse_values


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    g = p.add_argument_group("backbone")
    g.add_argument("--mode", type=int, default=1, help="the linear mode k the family starts "
                                                       "from (default 1)")
    g.add_argument("--amplitude-range", dest="amplitude_range", default="0:0.9", metavar="A:B",
                   help="range of the amplitude, the maximum of |psi_tip| over the orbit in "
                        "rad (default %(default)s; 0: from the linear limit)")
    g.add_argument("--targets", default="",
                   help="amplitudes inside the range whose orbits are located (a,b,c)")
    g.add_argument("--method", default="hb", help=f"one of {', '.join(METHODS)} (shooting: "
                                                  f"the modal model; default %(default)s)")
    g.add_argument("--harmonics", type=int, default=DEFAULT_HARMONICS,
                   help="harmonic-balance harmonics H (default %(default)s)")
    g.add_argument("--amplitude-step", dest="amplitude_step", type=float,
                   default=AMPLITUDE_STEP,
                   help="largest step along the family in rad of amplitude (default "
                        "%(default)s)")
    g.add_argument("--amplitude", default=AMPLITUDES[0],
                   help=f"the amplitude observable, one of {', '.join(AMPLITUDES)} (the "
                        f"second: the modal tip rotation recovered from the moment balance)")
    g.add_argument("--stop-at-fold", dest="stop_at_fold", action="store_true",
                   help="end at the first fold of the family (its first internal resonance)")
    g.add_argument("--no-stability", dest="stability", action="store_false",
                   help="leave out the Floquet multipliers of the modal model")
    g.add_argument("--cache", default="results/cache",
                   help="directory of the stored backbones (default %(default)s; 'none': "
                        "compute, keep nothing)")
    add_output_args(p)


def _targets(text: str) -> tuple:
    if not text.strip():
        return ()
    values = parse_values(text, "targets")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise BadInput(f"targets must be numbers a,b,c, got {text!r}")
    return tuple(float(v) for v in values)


def _text(result: dict) -> str:
    lines = [f"{result['label']}, mode {result['mode']}, {result['method']}: "
             f"{result['message']} (omega_{result['mode']} = {result['omega_k']:.10g}, "
             f"{len(result['points'])} points, {result['wall_time']:.1f} s)",
             f"{'Omega/omega_k':>14} {'amplitude':>10} {'w_tip':>9} {'u_tip':>9} "
             f"{'energy':>10}  stability"]
    points = result["points"]
    stride = max(1, len(points) // 20)
    for row in points[::stride] + ([points[-1]] if (len(points) - 1) % stride else []):
        lines.append(f"{row['Omega_ratio']:14.10f} {row['amplitude']:10.6f} "
                     f"{row['w_tip']:9.6f} {row['u_tip']:9.6f} {row['energy'] or 0:10.6f}  "
                     f"{row.get('stability') or '-'}")
    for sp in result["special_points"]:
        lines.append(f"{sp['kind']:>14} at Omega/omega_k = {sp['Omega_ratio']:.10f}, "
                     f"amplitude {sp['amplitude']:.8f}")
    return "\n".join(lines)


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    amplitude_range = parse_range("--amplitude-range", args.amplitude_range)
    spec.build(case)                       # validates the resolution before the bar
    bar = progress_bar(total=100.0, desc="backbone", unit="%", leave=False)
    key = f"{args.amplitude}_max"
    span = amplitude_range[1] - amplitude_range[0]

    def progress(point):
        done = 100.0 * (point.record.get(key, 0.0) - amplitude_range[0]) / span
        bar.update(max(0.0, min(100.0, done) - bar.n))

    try:
        res = stored_backbone(spec, case, None if args.cache == "none" else args.cache,
                              mode=args.mode, amplitude_range=amplitude_range,
                              method=args.method, n_harmonics=args.harmonics,
                              targets=_targets(args.targets), stability=args.stability,
                              amplitude=args.amplitude, amplitude_step=args.amplitude_step,
                              stop_at_fold=args.stop_at_fold, progress=progress)
    finally:
        bar.close()
    result = res.to_json()
    result["provenance"] = provenance()
    emit(result, args.json, _text(result))
    return 0 if res.success else 1
