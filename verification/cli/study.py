"""Run a study declared in a TOML file (models x resolutions x cases x quantities).

The file is validated before anything runs; finished points are cached (results/cache)
so an interrupted study resumes; the rows are saved to DIR/<name>.json (the report reads
only such files). See verification.study and examples/study_small.toml.

Exit status: 0 when every point was computed; 1 when a point failed (--allow-failures:
0); 2 for a bad file or option.

    beamcheck study examples/study_small.toml
    beamcheck study examples/study_small.toml --scheduler tcp://HOST:8786
"""

from __future__ import annotations

from physics.errors import BadInput
from verification.cli.common import add_output_args, add_verdict_args
from verification.cli.output import emit
from verification.study import DEFAULT_OUT, Study, run_study


def add_args(p):
    p.add_argument("file", help="study file (TOML)")
    p.add_argument(
        "--scheduler",
        help="dask scheduler tcp://HOST:PORT, or 'local' for a "
        "LocalCluster (overrides the file's [dask] section)",
    )
    p.add_argument("--workers", type=int, help="local processes or LocalCluster workers")
    p.add_argument("--cache", help="cache directory (default: the file's, or results/cache)")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="where <name>.json is written")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    add_verdict_args(p)
    add_output_args(p)


def _text(result, path) -> str:
    lines = [
        f"{row['quantity']:>12} {row['model']:>5} "
        f"{'N=' + str(row['N']) if row['model'] == 'modal' else str(row['n_el']) + ' el.':>8}"
        f" level={row['level']} gravity={row['gravity']}: "
        f"{row['value'] if row['value'] is not None else 'failed: ' + str(row['error'])}"
        for row in result.rows
    ]
    lines.append(
        f"{result.message}: {result.n_points} points, {result.n_computed} computed, "
        f"{result.n_cached} from the cache, {result.n_failed} failed, "
        f"{result.wall_time:.1f} s; rows saved to {path}"
    )
    return "\n".join(lines)


def run(args) -> int:
    if args.workers is not None and not 1 <= args.workers <= 64:
        raise BadInput(f"--workers must be in [1, 64], got {args.workers}")
    study = Study.from_toml(args.file)
    result = run_study(
        study,
        scheduler=args.scheduler,
        max_workers=args.workers,
        cache=args.cache,
        progress=args.progress,
    )
    path = result.save(args.out)
    out = result.to_json()
    out["saved"] = str(path)
    emit(out, args.json, _text(result, path))
    return 0 if result.success or args.allow_failures else 1
