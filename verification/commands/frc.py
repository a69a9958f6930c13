"""Frequency-response curve of the parametric resonance: PD points of the trivial solution,
the period-2 branch through its fold, Floquet stability of every point."""
from __future__ import annotations

import sys

from solvers.provenance import provenance
from verification.cli import emit
from verification.commands.common import (add_case_args, add_model_args, add_output_args,
                                          case_from_args, spec_from_args)

METHODS = ("shooting", "hb")


def add_args(p):
    add_model_args(p)
    add_case_args(p, omega=False)
    p.add_argument("--method", default=None,
                   help="shooting (modal default) or hb (harmonic balance; fem default)")
    p.add_argument("--harmonics", type=int, default=30,
                   help="harmonic-balance harmonics H (default 30: the FE branch at 0.20 g "
                        "needs about 30, README)")
    p.add_argument("--full-basis", action="store_true",
                   help="harmonic balance in the full Fourier basis instead of the "
                        "half-period symmetric subspace (shows symmetry-breaking bifurcations)")
    p.add_argument("--plot", help="write the curve (w, psi, u against Omega) to this PNG")
    p.add_argument("--out", help="save the branches and orbits (npz + JSON) in this directory")
    add_output_args(p)


def check_frc(spec, method: str, harmonics: int) -> None:
    """ValueError naming the bad option, before anything is computed."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if method == "shooting" and spec.model != "modal":
        raise ValueError("shooting is available for --model modal; use --method hb for fem")
    if method == "hb" and not 1 <= harmonics <= 60:
        raise ValueError(f"harmonics must be an integer in [1, 60], got {harmonics}")


def compute_frc(spec, case, method: str, harmonics: int, progress=None, symmetric: bool = True):
    """The FrequencyResponse of ``spec`` at ``case`` by shooting or harmonic balance
    (``symmetric``: in the half-period symmetric subspace, verification.frc_hb)."""
    check_frc(spec, method, harmonics)
    system = spec.build(case, harmonic_balance=method == "hb")
    if method == "shooting":
        from verification.frc import frequency_response
        return frequency_response(system, progress=progress)
    from verification.frc_hb import frequency_response_hb
    return frequency_response_hb(system, n_harmonics=harmonics, symmetric=symmetric,
                                 progress=progress)


def run(args) -> int:
    case = case_from_args(args)
    spec = spec_from_args(args)
    method = args.method or ("shooting" if spec.model == "modal" else "hb")
    check_frc(spec, method, args.harmonics)
    spec.build(case)                      # validates the resolution before the progress bar
    from tqdm import tqdm
    bar = tqdm(file=sys.stderr, unit="pt", leave=False, mininterval=0.5)
    try:
        frc = compute_frc(spec, case, method, args.harmonics, progress=lambda *_: bar.update(1),
                          symmetric=not args.full_basis)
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
