"""Refresh the results the documentation is built from, after ``make report`` (and
``make bench``): no page of the site holds a number typed by hand.

* ``docs/_data/report.json``: the report sections the results pages show (the
  cross-checks, the convergence studies, the FE accuracy tables, the linear frequencies and
  the threshold), trimmed to what the pages read, with the commit that computed them;
* ``docs/_static/tongue_and_fold.png`` (the README's figure: the report's two-parameter
  curves) and ``docs/_static/crosscheck_histories.png`` (the cross-check's convergence
  histories), taken from ``report/index.html`` and reduced to a small palette;
* ``docs/_data/bench/*.json``: copies of ``benchmarks/results/*.json``.

Run from the repository root: ``python docs/tools/snapshot_results.py``
(``--results DIR``, ``--report FILE`` for other locations).
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import re
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "_data"
#: the report's figures the documentation shows: file under docs/_static -> alt text in
#: report/index.html
FIGURES = {
    "tongue_and_fold.png": "curves",
    "crosscheck_histories.png": "cross-check convergence histories",
}
CROSSCHECKS = (
    "crosscheck_0.20",
    "crosscheck_0.15",
    "crosscheck_0.25",
    "crosscheck_0.20_no_gravity",
)
WHOLE = ("fe_order", "frequencies", "threshold")
#: what the pages read of a cross-check side and of a convergence study
SIDE_KEYS = (
    "value",
    "error",
    "status",
    "resolution",
    "sequence",
    "extensibility",
    "finite_stiffness_value",
    "H_error",
)
STUDY_KEYS = (
    "axis",
    "model",
    "resolution_key",
    "resolution",
    "rows",
    "observed_order",
    "extrapolated",
    "failures",
    "case",
)


def trim_crosscheck(data: dict) -> dict:
    """The rows, settings and case of a saved cross-check, with each side's sequences."""
    out = {k: data[k] for k in ("case", "rows", "success", "failures", "settings")}
    for side in ("modal", "fem"):
        out[side] = {
            name: {k: entry[k] for k in SIDE_KEYS if k in entry}
            for name, entry in data[side].items()
        }
    return out


def trim_convergence(data: dict) -> dict:
    return {key: {k: study[k] for k in STUDY_KEYS if k in study} for key, study in data.items()}


def snapshot(results: Path) -> dict:
    """The trimmed sections found in the report's result directory ``results``."""
    sections, provenance = {}, {}
    for name in (*CROSSCHECKS, "convergence", *WHOLE):
        path = results / f"{name}.json"
        if not path.exists():
            continue
        record = json.loads(path.read_text())
        data = record["data"]
        if "unavailable" in data:
            continue
        sections[name] = (
            trim_crosscheck(data)
            if name in CROSSCHECKS
            else trim_convergence(data)
            if name == "convergence"
            else data
        )
        provenance[name] = record["provenance"]
    commits = {p["git_commit"] for p in provenance.values()}
    if len(commits) > 1:
        raise SystemExit(f"the saved sections come from several commits: {sorted(commits)}")
    first = next(iter(provenance.values()), {})
    return {
        "git_commit": first.get("git_commit"),
        "git_dirty": first.get("git_dirty"),
        "beamcheck_version": first.get("beamcheck_version"),
        "settings": "default (make report)",
        "sections": sections,
    }


def extract_figure(report: Path, alt: str, colours: int = 64) -> bytes:
    """The PNG with alt text ``alt`` in the self-contained report page, as a palette PNG."""
    from PIL import Image

    text = report.read_text(encoding="utf-8")
    match = re.search(rf"<img alt='{re.escape(alt)}' src='data:image/png;base64,([^']+)'", text)
    if match is None:
        raise SystemExit(f"no figure with alt text {alt!r} in {report}")
    image = Image.open(io.BytesIO(base64.b64decode(match.group(1)))).convert("RGB")
    buffer = io.BytesIO()
    image.quantize(colours).save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=ROOT / "results" / "report")
    parser.add_argument("--report", type=Path, default=ROOT / "report" / "index.html")
    parser.add_argument("--bench", type=Path, default=ROOT / "benchmarks" / "results")
    args = parser.parse_args(argv)
    DATA.mkdir(parents=True, exist_ok=True)
    snap = snapshot(args.results)
    if snap["sections"]:
        (DATA / "report.json").write_text(json.dumps(snap, indent=1) + "\n")
        print(f"docs/_data/report.json: {sorted(snap['sections'])} at {snap['git_commit']}")
    if args.report.exists():
        for name, alt in FIGURES.items():
            path = ROOT / "docs" / "_static" / name
            path.write_bytes(extract_figure(args.report, alt))
            print(f"{path.relative_to(ROOT)}: {path.stat().st_size} bytes")
    bench = sorted(args.bench.glob("*.json")) if args.bench.is_dir() else []
    if bench:
        (DATA / "bench").mkdir(exist_ok=True)
        for path in bench:
            shutil.copyfile(path, DATA / "bench" / path.name)
        print(f"docs/_data/bench: {len(bench)} files")


if __name__ == "__main__":
    main()
