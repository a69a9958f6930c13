"""Build the verification report (report/index.html) from saved results, computing the
missing ones with the embedded default settings.

Exit status: 0 when every agreement row passes and every cross-check row agrees; 1 when a
row fails, disagrees, is unresolved or missing, or a section could not be computed (the
report is still written, with what did not pass at its top); 2 for bad input.

    beamcheck report
    beamcheck report --quick
    beamcheck report --full --allow-failures
    beamcheck report --no-compute --out report
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from verification.cli.common import add_verdict_args
from verification.cli.output import emit

log = logging.getLogger(__name__)


def add_args(p):
    p.add_argument("--quick", action="store_true", help="smaller settings (under 2 minutes)")
    p.add_argument(
        "--full",
        action="store_true",
        help="also the FE branches at 0.15 and 0.25 g, the FE refinement tables, "
        "the FE curves and three more cross-checks",
    )
    p.add_argument("--out", default="report", help="output directory of index.html")
    p.add_argument(
        "--results",
        default=None,
        help="directory of saved results (default results/report, "
        "results/report-quick or results/report-full)",
    )
    p.add_argument("--no-compute", action="store_true", help="only render what is saved")
    add_verdict_args(p)
    p.add_argument(
        "--no-progress",
        dest="progress",
        action="store_false",
        help="no progress bar (the default when stderr is not a terminal)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def run(args) -> int:
    from verification.report.progress import log_to_file
    from verification.report.render import build_report
    from verification.report.schedule import (
        VERDICTS,
        compute_all,
        compute_verdicts,
        default_sections,
    )
    from verification.report.settings import ReportSettings
    from verification.store import ResultStore

    settings = ReportSettings(quick=args.quick, full=args.full)
    store = ResultStore(args.results or settings.results_dir)
    names = default_sections(settings)
    if not args.no_compute:
        log_path = Path(args.out) / "report.log"
        sys.stderr.write(f"[report] computing into {store.root}; logs in {log_path}\n")
        with log_to_file(log_path, logging.DEBUG if args.verbose else logging.INFO):
            compute_all(store, settings, progress=args.progress and sys.stderr.isatty())
    else:
        compute_verdicts(store, names)
    saved = {name: store.load(name) for name in (*names, VERDICTS)}
    results = {name: rec for name, rec in saved.items() if rec is not None}
    path, render_failures = build_report(results, args.out)
    outcome = results[VERDICTS]["data"]
    problems = outcome["problems"] + render_failures
    summary = {
        "report": str(path),
        "sections": sorted(k for k in results if k != VERDICTS),
        "passed": not problems,
        "problems": problems,
        "agreement": {
            v: sum(r["verdict"] == v for r in outcome["agreement"])
            for v in ("pass", "fail", "missing")
        },
        "crosscheck": {
            v: sum(r["verdict"] == v for r in outcome["crosscheck"])
            for v in ("agree", "disagree", "unresolved")
        },
    }
    text = [
        f"report written to {path}",
        f"agreement rows: {summary['agreement']['pass']} pass, "
        f"{summary['agreement']['fail']} fail, {summary['agreement']['missing']} missing; "
        f"cross-check rows: {summary['crosscheck']['agree']} agree, "
        f"{summary['crosscheck']['disagree']} disagree, "
        f"{summary['crosscheck']['unresolved']} unresolved",
    ]
    text += [f"not passed: {p}" for p in problems]
    emit(summary, args.json, "\n".join(text))
    return 0 if not problems or args.allow_failures else 1
