"""Build the verification report (report/index.html) from saved results, computing the
missing ones with the embedded default settings."""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from verification.cli.output import emit

log = logging.getLogger(__name__)


def add_args(p):
    p.add_argument("--quick", action="store_true", help="smaller settings (under 2 minutes)")
    p.add_argument("--full", action="store_true",
                   help="also the FE branches at 0.15 and 0.25 g and the FE refinement tables")
    p.add_argument("--out", default="report", help="output directory of index.html")
    p.add_argument("--results", default=None,
                   help="directory of saved results (default results/report or results/report-quick)")
    p.add_argument("--no-compute", action="store_true", help="only render what is saved")
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def run(args) -> int:
    from verification.report.build import build_report
    from verification.report.compute import ReportSettings, compute_all, default_sections
    from verification.report.progress import log_to_file
    from verification.store import ResultStore
    if args.quick and args.full:
        raise ValueError("--quick and --full exclude each other")
    settings = ReportSettings(quick=args.quick, full=args.full)
    default_dir = ("results/report-quick" if args.quick else
                   "results/report-full" if args.full else "results/report")
    store = ResultStore(args.results or default_dir)
    if not args.no_compute:
        log_path = Path(args.out) / "report.log"
        sys.stderr.write(f"[report] computing into {store.root}; logs in {log_path}\n")
        with log_to_file(log_path, logging.DEBUG if args.verbose else logging.INFO):
            compute_all(store, settings, progress=True)
    saved = {name: store.load(name) for name in default_sections(settings)}
    results = {name: rec for name, rec in saved.items() if rec is not None}
    path = build_report(results, args.out)
    unavailable = [k for k, v in results.items() if "unavailable" in v.get("data", {})]
    emit({"report": str(path), "sections": sorted(results), "unavailable": unavailable},
         args.json, f"report written to {path}" + (f" (unavailable: {', '.join(unavailable)})"
                                                   if unavailable else ""))
    return 0
