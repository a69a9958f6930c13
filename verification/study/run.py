"""Running a study: tasks (the points of one group share one computation) on a pool,
every finished point written at once to the result store, so that an interrupted study
resumes without recomputing anything; the rows and counters of the run.
"""

from __future__ import annotations

import json
import logging
import math
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

from solvers.provenance import provenance
from solvers.results import to_jsonable
from verification.progress import progress_bar
from verification.quantities import QUANTITIES, case_dict, flatten
from verification.store import ResultStore
from verification.study.declaration import Point, Study, input_hash
from verification.study.pools import DaskPool, LocalPool

log = logging.getLogger(__name__)

DEFAULT_OUT = Path("results/studies")
#: The error of a point whose task was not started because the run's deadline had passed
#: (:func:`run_studies`): not a failure, and computed when the study runs again.
NOT_STARTED = "not computed: the deadline passed before it started"


@dataclass(frozen=True)
class Task:
    """The points of one group that share one ``compute`` call; ``store`` the study
    cache's directory, for a quantity that keeps shared intermediate results there
    (``Quantity.uses_store``)."""

    points: tuple
    store: str | None = None

    @property
    def first(self) -> Point:
        return self.points[0]


def evaluate_task(task: Task) -> dict:
    """Run one task (in a worker).

    Returns
    -------
    dict : {"value", "wall_time"} or {"error", "wall_time"}.

    A failing computation is reported, not raised, so that one bad point does not stop a
    study; it is not cached and is retried when the study runs again.
    """
    point = task.first
    start = time.perf_counter()
    extra = {"store": task.store} if point.quantity.uses_store else {}
    try:
        value = point.quantity.compute(point.spec, point.case, **point.parameters, **extra)
    except Exception as err:  # noqa: BLE001 - reported in the row, the study goes on
        return {"error": f"{type(err).__name__}: {err}", "wall_time": time.perf_counter() - start}
    return {"value": value, "wall_time": time.perf_counter() - start}


def _tasks(points: list, store: str | None = None) -> list:
    groups = {}
    for point in points:
        shared = {k: v for k, v in point.inputs.items() if k != "quantity"}
        groups.setdefault((point.quantity.group, input_hash(shared)), []).append(point)
    return [Task(tuple(group), store) for group in groups.values()]


@dataclass
class StudyResult:
    """Rows of a finished (or stopped) study and its counters.

    rows : one dict per point: quantity, model resolution, parameters, case summary
        (level, a_x, Omega, gravity) and full case, value (float or dict; None when the
        point failed or was not computed), error, wall_time, cached (True when read from
        the cache), key.
    success : every point has a value; message : what happened.
    n_points (distinct points: rows of different cases may share one), n_computed (by
    this run), n_cached (found in the cache), n_failed; wall_time.
    """

    name: str
    rows: list
    success: bool
    message: str
    n_points: int
    n_computed: int
    n_cached: int
    n_failed: int
    wall_time: float
    study: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return to_jsonable(
            {
                "name": self.name,
                "success": self.success,
                "message": self.message,
                "n_points": self.n_points,
                "n_computed": self.n_computed,
                "n_cached": self.n_cached,
                "n_failed": self.n_failed,
                "wall_time": self.wall_time,
                "study": self.study,
                "rows": self.rows,
                "provenance": provenance(),
            }
        )

    def save(self, directory: str | Path = DEFAULT_OUT) -> Path:
        """Write ``directory/<name>.json`` (what the report reads)."""
        path = Path(directory) / f"{self.name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=1, allow_nan=False))
        return path

    def values(self, quantity: str) -> list:
        return [row["value"] for row in self.rows if row["quantity"] == quantity]

    @classmethod
    def load(cls, path: str | Path) -> "StudyResult":
        """The study :meth:`save` wrote (``beamcheck study``: ``DIR/<name>.json``)."""
        data = json.loads(Path(path).read_text())
        return cls(
            **{
                f: data[f]
                for f in (
                    "name",
                    "rows",
                    "success",
                    "message",
                    "n_points",
                    "n_computed",
                    "n_cached",
                    "n_failed",
                    "wall_time",
                )
            },
            study=data.get("study", {}),
        )

    def to_dataframe(self):
        """One row per point and value: the quantity (an entry of a dict-valued one as
        "threshold.a_x"), its model resolution and parameters, the case summary (level,
        a_x, Omega, gravity), value, error, wall_time, cached. Needs pandas (the
        ``table`` extra)."""
        from solvers.tables import dataframe

        rows = []
        for row in self.rows:
            base = {k: v for k, v in row.items() if k not in ("case", "value")}
            values = (
                flatten(row["quantity"], row["value"])
                if row["value"] is not None
                else {row["quantity"]: None}
            )
            rows += [{**base, "quantity": name, "value": value} for name, value in values.items()]
        return dataframe(rows, ["quantity", "model", "value", "error"])

    def __repr__(self) -> str:
        return (
            f"StudyResult({self.name}: {self.n_points} points, {self.n_computed} "
            f"computed, {self.n_cached} cached, {self.n_failed} failed, "
            f"success={self.success})"
        )

    def _repr_html_(self) -> str:
        from solvers.tables import html_summary

        return html_summary(
            f"Study {self.name}",
            [
                ("points", self.n_points),
                ("computed", self.n_computed),
                ("cached", self.n_cached),
                ("failed", self.n_failed),
                ("success", self.success),
                ("message", self.message),
                ("wall time [s]", self.wall_time),
            ],
        )


def run_study(
    study: Study,
    registry: dict | None = None,
    scheduler: str | None = None,
    max_workers: int | None = None,
    cache: str | Path | None = None,
    progress: bool = True,
) -> StudyResult:
    """Compute every point of ``study`` that is not in the result store, in parallel.

    Parameters
    ----------
    study : the validated declaration.
    registry : the quantities by name (default ``verification.quantities.QUANTITIES``).
    scheduler : overrides ``study.scheduler`` (None: local processes; "local": a dask
        LocalCluster; "tcp://HOST:PORT": a running dask scheduler).
    max_workers, cache : override the study's (workers; the store's directory).
    progress : a progress bar on stderr with the time left (plain log lines when stderr
        is not a terminal, verification.progress).

    Returns
    -------
    StudyResult : the rows (one per point) and the counters.

    A KeyboardInterrupt (Ctrl-C, or raised by a quantity) stops the run after writing
    every point finished so far, then propagates; a killed local worker ends the run
    with ``success=False``. Either way the next run resumes from the cache.
    """
    return run_studies([study], registry, scheduler, max_workers, cache, progress)[0]


def run_studies(
    studies: list,
    registry: dict | None = None,
    scheduler: str | None = None,
    max_workers: int | None = None,
    cache: str | Path | None = None,
    progress: bool = True,
    cost=None,
    deadline: float | None = None,
) -> list:
    """:func:`run_study` of several studies at once: their uncomputed tasks share one
    pool (so that one study's last long task does not leave the workers of the next
    idle), submitted longest first by ``cost(point) -> float`` of a task's first point
    when given. The scheduler, workers and cache are the first study's unless given.
    With ``deadline`` (a time.monotonic() value) no task starts after it: the points of
    those not started have no value and the error :data:`NOT_STARTED`.
    Returns one StudyResult per study (its wall time: the whole run's)."""
    registry = QUANTITIES if registry is None else registry
    start = time.perf_counter()
    points = [study.points(registry) for study in studies]
    unique = {p.key: p for study_points in points for p in study_points}
    first = studies[0]
    store = ResultStore(cache or first.cache)
    cached = {key for key in unique if key in store}
    tasks = _pending(unique, store, cost)
    scheduler = first.scheduler if scheduler is None else scheduler
    workers = max_workers or first.max_workers
    name = "+".join(study.name for study in studies)
    log.info(
        "study %s: %d distinct points, %d cached, %d tasks to run on %s",
        name,
        len(unique),
        len(cached),
        len(tasks),
        scheduler or f"{workers} local processes",
    )
    errors, message = {}, "done"
    if tasks:
        errors, message = _execute(
            tasks, store, scheduler, workers, progress, len(unique), len(cached), name, deadline
        )
    records = {key: store.load(key) for key in unique}
    wall = time.perf_counter() - start
    return [
        _result(study, study_points, records, cached, errors, message, wall)
        for study, study_points in zip(studies, points)
    ]


def pending_tasks(
    studies: list, store: ResultStore, registry: dict | None = None, cost=None
) -> list:
    """The tasks of ``studies`` whose points ``store`` does not hold yet, longest first
    by ``cost(point)`` when given (for a caller that runs them on a pool of its own and
    writes them with :func:`save_points`)."""
    registry = QUANTITIES if registry is None else registry
    return _pending({p.key: p for study in studies for p in study.points(registry)}, store, cost)


def _pending(unique: dict, store: ResultStore, cost) -> list:
    """The tasks of the points ``unique`` (by key) that ``store`` does not hold."""
    tasks = _tasks([p for key, p in unique.items() if key not in store], str(store.root))
    if cost is not None:
        tasks.sort(key=lambda task: -cost(task.first))
    return tasks


def _result(
    study: Study,
    points: list,
    records: dict,
    cached: set,
    errors: dict,
    message: str,
    wall_time: float,
) -> StudyResult:
    """The StudyResult of one study's ``points`` from the store's ``records``."""
    keys = {p.key for p in points}
    rows = [_row(p, records[p.key], p.key in cached, errors) for p in points]
    n_failed = sum(records[key] is None for key in keys)
    n_cached = len(keys & cached)
    if n_failed and message == "done":
        message = f"{n_failed} of {len(keys)} distinct points failed (see the rows' error)"
    return StudyResult(
        study.name,
        rows,
        n_failed == 0,
        message,
        len(keys),
        len(keys) - n_cached - n_failed,
        n_cached,
        n_failed,
        wall_time,
        study.to_dict(),
    )


def _execute(tasks, store, scheduler, workers, progress, total, initial, name, deadline=None):
    """Run the tasks; write each finished point at once. Returns (errors, message).

    Without ``deadline`` every task is submitted at once; with it (a time.monotonic()
    value) no more tasks than the pool runs at a time, and none once it has passed: the
    tasks not started are reported :data:`NOT_STARTED` (the finished ones are cached)."""
    pool = (
        LocalPool(min(workers, len(tasks))) if scheduler is None else DaskPool(scheduler, workers)
    )
    errors, message = {}, "done"
    bar = progress_bar(total=total, initial=initial, desc=name, unit="pt", disable=not progress)
    pending, running = list(tasks), {}
    window = len(tasks) if deadline is None else pool.slots
    try:
        while pending or running:
            while pending and len(running) < window and _before(deadline):
                task = pending.pop(0)
                running[pool.submit(evaluate_task, task)] = task
            if not running:
                break
            for future in pool.first_completed(running):
                bar.update(store_outcome(running.pop(future), future.result(), store, errors))
    except BrokenProcessPool as err:
        message = (
            f"a worker process died ({err}); {len(running) + len(pending)} task(s) not run; "
            f"the finished points are cached: run the study again to resume"
        )
        log.error(message)
        errors.update(
            {
                p.key: "not computed: a worker process died"
                for task in [*running.values(), *pending]
                for p in task.points
            }
        )
        pending = []
    except BaseException:
        pool.stop()
        for future, task in running.items():
            if pool.finished(future):
                store_outcome(task, future.result(), store, errors)
        raise
    finally:
        bar.close()
        pool.close()
    if pending:
        message = f"{len(pending)} task(s) not started: the deadline passed"
        log.info("study %s: %s", name, message)
        errors.update({p.key: NOT_STARTED for task in pending for p in task.points})
    return errors, message


def _before(deadline: float | None) -> bool:
    return deadline is None or time.monotonic() < deadline


def store_outcome(task: Task, outcome: dict, store: ResultStore, errors: dict) -> int:
    """Store the points of a finished task (or note its error in ``errors``); how many
    points."""
    if "error" in outcome:
        log.warning("%s failed: %s", task.first.quantity.group, outcome["error"])
        errors.update({p.key: outcome["error"] for p in task.points})
    else:
        save_points(task.points, outcome["value"], outcome["wall_time"], store)
    return len(task.points)


def save_points(points, value, wall_time: float, store: ResultStore) -> None:
    """Write the points computed together by one ``compute`` call (``value`` its result:
    a dict keyed by the quantities' ``key``, or the value of a single point)."""
    for point in points:
        store.save(
            point.key,
            point.inputs,
            wall_time,
            value=value if point.quantity.key is None else value[point.quantity.key],
            computed_with=[p.quantity.name for p in points],
            finished=time.strftime("%Y-%m-%dT%H:%M:%S"),
        )


def _row(point: Point, record: dict | None, cached: bool, errors: dict) -> dict:
    case = point.case
    level = case.level_g_rms
    row = {
        "quantity": point.quantity.name,
        **point.spec.to_dict(),
        **point.parameters,
        "level": round(level, 12) if math.isfinite(level) else None,
        "a_x": case.a_x,
        "Omega": case.Omega,
        "gravity": case.gravity,
        "value": None if record is None else record["value"],
        "error": errors.get(point.key) if record is None else None,
        "wall_time": None if record is None else record["wall_time"],
        "cached": cached,
        "key": point.key,
        "case": case_dict(case),
    }
    if record is None and row["error"] is None:
        row["error"] = "not computed"
    return row
