"""Studies: models x resolutions x cases x quantities, run in parallel, cached, resumable.

A study is declared in a TOML file (:meth:`Study.from_toml`) or built in code / from the
command line (:meth:`Study.from_dict`). It is validated completely before anything runs:
an unknown key or quantity, a missing field or a resolution out of range raises
BadInput naming the file, the line and the reason. Example (examples/study_small.toml)::

    name = "small"
    quantities = ["omega1", "threshold"]
    models = ["modal"]

    [resolution]            # every entry: a value, a list, "A:B" or "A:B:step" (inclusive)
    N = "2:4"               # modal; fem needs elements (element defaults to "reissner")
    steps_per_period = [16] # the dt axis; harmonics = "5:30:5" for harmonic balance

    [cases]                 # the product of levels (or a_x), gravity and Omega
    levels = [0.15, 0.20]   # g RMS
    gravity = [true, false]

    [parameters]            # settings of the quantities (periods, integrator, ...)
    [run]                   # max_workers = 2, cache = "results/cache"
    [dask]                  # scheduler = "tcp://HOST:PORT", or local = true (LocalCluster)

Points run in local processes (``ProcessPoolExecutor``, 2 workers, spawned so that they
start clean) or on dask.distributed. Every finished point is written at once to the
result store (:class:`verification.store.ResultStore`) as ``<sha256 of the canonical JSON of its
inputs>.json`` with its inputs,
value, wall time and provenance, so an interrupted study (Ctrl-C, a killed worker) resumes
without recomputing any finished point. Quantities of one group (the tongue edges, the
frequency-response values, the steady maxima) are computed by one call per point.

Modules: :mod:`~verification.study.declaration` (TOML parsing and validation, points and
their keys), :mod:`~verification.study.run` (tasks, execution, rows),
:mod:`~verification.study.pools` (local processes, dask); the records live in
:mod:`verification.store`.
"""

from verification.study.declaration import DEFAULT_CACHE, Point, Study, input_hash, parse_values
from verification.study.run import (
    DEFAULT_OUT,
    NOT_STARTED,
    StudyResult,
    evaluate_task,
    pending_tasks,
    run_studies,
    run_study,
    save_points,
    store_outcome,
)

__all__ = [
    "DEFAULT_CACHE",
    "DEFAULT_OUT",
    "NOT_STARTED",
    "Point",
    "Study",
    "StudyResult",
    "evaluate_task",
    "save_points",
    "input_hash",
    "parse_values",
    "pending_tasks",
    "run_studies",
    "run_study",
    "store_outcome",
]
