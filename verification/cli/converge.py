"""Convergence under refinement of one resolution: observed order, Richardson, error law.

Every resolution option takes a value, a range A:B or A:B:step (inclusive) or a list
a,b,c; exactly one of them must hold several values (the refinement).

Each sequence's verdict is "resolved" (asymptotic, or converged to round-off) or
"unresolved" (not asymptotic: more or finer resolutions would tell). Exit status: 0 when
every point was computed, whatever the verdicts; 1 when a point failed (--allow-failures:
0); 2 for bad input. Examples:

    beamcheck converge --model modal --N 1:10 --quantity omega1,threshold --json
    beamcheck converge --model fem --elements 2,4,8,16,32,64 --order 1 --quantity omega1
    beamcheck converge --model fem --elements 2 --order 1:8 --quantity omega1,omega2
    beamcheck converge --model modal --N 1 --steps-per-period 32,64,128,256,512 \\
        --quantity end_w --periods 4 --w-tip0 0.3
"""

from __future__ import annotations

from analysis.models import MODELS, ModelSpec
from physics.errors import BadInput
from verification.cli.common import (
    add_case_args,
    add_output_args,
    add_running_args,
    add_verdict_args,
    api_name,
    case_from_args,
)
from verification.cli.output import emit
from verification.convergence import REFINEMENT_KEYS, converge, plot, write_csv
from verification.quantities import QUANTITIES
from verification.study import parse_values

SETTINGS = ("periods", "integrator", "rho_inf", "w_tip0", "method")


def add_args(p):
    g = p.add_argument_group("model and resolution (value, A:B, A:B:step or a,b,c)")
    g.add_argument("--model", default="modal", choices=MODELS)
    g.add_argument("--N", help="modal Galerkin modes, 1 to 20 (default 6)")
    g.add_argument("--n-quad", dest="n_quad", type=int, help="modal quadrature nodes")
    g.add_argument("--elements", help="finite elements (default 16)")
    g.add_argument("--element", help="reissner or corotational (default reissner)")
    g.add_argument("--order", help="Simo-Reissner element order, 1 to 10 (default 4)")
    g.add_argument("--grading", type=float, help="FE mesh grading (default 1)")
    g.add_argument("--harmonics", help="harmonic-balance harmonics H")
    g.add_argument(
        "--steps-per-period",
        dest="steps_per_period",
        help="time steps per forcing period (dt = (2 pi / Omega) / steps)",
    )
    p.add_argument("--quantity", required=True, help=f"comma list of: {', '.join(QUANTITIES)}")
    s = p.add_argument_group("settings of the quantities")
    s.add_argument("--periods", type=int, help="forcing periods of time integration")
    s.add_argument("--integrator", help="newmark, generalized-alpha or dop853")
    s.add_argument("--rho-inf", dest="rho_inf", type=float)
    s.add_argument("--w-tip0", dest="w_tip0", type=float, help="initial tip deflection")
    s.add_argument("--method", help="frequency response: shooting or hb")
    p.add_argument(
        "--exact",
        action="append",
        default=[],
        metavar="QUANTITY=VALUE",
        help="known limit of a quantity (repeatable): errors are taken from it",
    )
    add_case_args(p)
    add_running_args(p)
    add_verdict_args(p)
    p.add_argument("--csv", help="write the rows to this CSV file")
    p.add_argument("--plot", help="write a log-log error plot to this PNG file")
    add_output_args(p)


def _resolution(args) -> dict:
    out = {}
    for option in ("N", "elements", "element", "order", "harmonics", "steps_per_period"):
        raw = getattr(args, option)
        if raw is not None:
            out[api_name(option)] = parse_values(raw, f"--{option.replace('_', '-')}")
    for key in ("n_quad", "grading"):
        if getattr(args, key) is not None:
            out[key] = (getattr(args, key),)
    if args.model == "modal":
        out.setdefault("N", (6,))
    else:
        out.setdefault("n_el", (ModelSpec.n_el,))
    return out


def _axis(resolution: dict) -> str:
    axes = [axis for axis, key in REFINEMENT_KEYS.items() if len(resolution.get(key, ())) > 1]
    if len(axes) != 1:
        raise BadInput(
            "give several values (A:B or a,b,c) for exactly one of --N, "
            f"--elements, --order, --harmonics, --steps-per-period; got "
            f"{axes or 'none'}"
        )
    return axes[0]


def _exact(items) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep:
            raise BadInput(f"--exact must be QUANTITY=VALUE, got {item!r}")
    return out


def _text(summary: dict) -> str:
    key = summary["resolution_key"]
    names = list(summary["analysis"])
    lines = [f"{key:>8} " + " ".join(f"{n:>22}" for n in names)]
    for row in summary["rows"]:
        lines.append(
            f"{row[key]:>8} "
            + " ".join(
                f"{row[n]:>22.14g}" if row.get(n) is not None else f"{'failed':>22}" for n in names
            )
        )
    for name, a in summary["analysis"].items():
        fit = (a["fits"] or [{}])[0].get("law", "no fit")
        status = "resolved" if (a.get("extrapolated") or {}).get("asymptotic") else "unresolved"
        lines.append(f"{name}: {status}: {a['message']}; best fit {fit}")
    for failure in summary["failures"]:
        lines.append(f"failed: {failure}")
    return "\n".join(lines)


def run(args) -> int:
    quantities = [q.strip() for q in args.quantity.split(",") if q.strip()]
    resolution = _resolution(args)
    axis = _axis(resolution)
    parameters = {k: getattr(args, k) for k in SETTINGS if getattr(args, k) is not None}
    summary = converge(
        args.model,
        axis,
        resolution,
        quantities,
        case_from_args(args),
        parameters=parameters,
        exact=_exact(args.exact),
        scheduler=args.scheduler,
        max_workers=args.workers,
        cache=args.cache,
        progress=args.progress,
    )
    if args.csv:
        summary["csv"] = str(write_csv(summary, args.csv))
    if args.plot:
        summary["plot"] = str(plot(summary, args.plot))
    summary["verdicts"] = {
        name: "resolved" if (a.get("extrapolated") or {}).get("asymptotic") else "unresolved"
        for name, a in summary["analysis"].items()
    }
    summary["passed"] = summary["study"]["success"]
    emit(summary, args.json, _text(summary))
    return 0 if summary["passed"] or args.allow_failures else 1
