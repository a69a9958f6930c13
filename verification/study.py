"""Studies: models x resolutions x cases x quantities, run in parallel, cached, resumable.

A study is declared in a TOML file (:meth:`Study.from_toml`) or built in code / from the
command line (:meth:`Study.from_dict`). It is validated completely before anything runs:
an unknown key or quantity, a missing field or a resolution out of range raises
ValueError naming the file, the line and the reason. Example (examples/study_small.toml)::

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
cache directory as ``<sha256 of the canonical JSON of its inputs>.json`` with its inputs,
value, wall time and provenance, so an interrupted study (Ctrl-C, a killed worker) resumes
without recomputing any finished point. Quantities of one group (the tongue edges, the
frequency-response values, the steady maxima) are computed by one call per point.
"""
from __future__ import annotations

import concurrent.futures
import hashlib
import itertools
import json
import logging
import math
import multiprocessing
import re
import sys
import time
import tomllib
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

from solvers.provenance import provenance
from solvers.results import to_jsonable
from verification.cases import Case
from verification.models import MODELS, ModelSpec
from verification.quantities import (AXES, LIMITS, MODEL_AXES, QUANTITIES, Quantity,
                                     case_dict, check_resolution, point_inputs)

log = logging.getLogger(__name__)

DEFAULT_CACHE = Path("results/cache")
DEFAULT_OUT = Path("results/studies")
#: Resolution keys of a study: the axes, with dt given as steps_per_period.
RESOLUTION_KEYS = ("N", "n_quad", "elements", "element", "grading", "harmonics",
                   "steps_per_period")
TOP_KEYS = ("name", "quantities", "models", "resolution", "cases", "parameters", "run", "dask")
CASE_LISTS = ("levels", "a_x", "gravity", "Omega")
CASE_SCALARS = ("Gamma", "gamma", "J_d", "c_d", "eta_d", "slenderness", "nu", "k_shear",
                "from_si")
RUN_KEYS = ("max_workers", "cache")
DASK_KEYS = ("scheduler", "local", "n_workers")
MAX_WORKERS = 64


# --- values and lines -----------------------------------------------------------------


def parse_values(value, name: str) -> tuple:
    """A resolution entry as a tuple: a value, a list, "A:B", "A:B:step" or "a,b,c".

    Ranges are inclusive of both ends (``"1:10"`` is 1, 2, ..., 10).
    """
    if isinstance(value, (list, tuple)):
        items = list(value)
    elif isinstance(value, str):
        items = _parse_text(value.strip(), name)
    else:
        items = [value]
    if not items:
        raise ValueError(f"{name} must not be empty")
    if len(set(items)) != len(items):
        raise ValueError(f"{name} has repeated values: {items}")
    return tuple(items)


def _parse_text(text: str, name: str) -> list:
    number = r"-?\d+"
    if re.fullmatch(rf"{number}:{number}(:{number})?", text):
        parts = [int(p) for p in text.split(":")]
        start, stop, step = parts[0], parts[1], parts[2] if len(parts) == 3 else 1
        if step < 1 or stop < start:
            raise ValueError(f"{name} range {text!r} must have A <= B and step >= 1")
        return list(range(start, stop + 1, step))
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise ValueError(f"{name} must be a value, a list A,B,C or a range A:B[:step], "
                         f"got {text!r}")
    return [_number_or_text(t) for t in items]


def _number_or_text(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


class _Locator:
    """Lines of the tables and keys of a TOML text, for error messages."""

    _table = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]")
    _key = re.compile(r"^\s*([A-Za-z0-9_\-]+(?:\s*\.\s*[A-Za-z0-9_\-]+)*)\s*=")

    def __init__(self, source: str, text: str | None = None):
        self.source = source
        self.lines = {}
        table = ""
        for number, line in enumerate((text or "").splitlines(), start=1):
            if m := self._table.match(line):
                table = m.group(1)
                self.lines.setdefault((table, None), number)
            elif m := self._key.match(line):
                *prefix, key = [p.strip() for p in m.group(1).split(".")]
                full = ".".join([table] * bool(table) + prefix)
                self.lines.setdefault((full, key), number)

    def error(self, reason: str, table: str = "", key: str | None = None) -> ValueError:
        line = self.lines.get((table, key)) or self.lines.get((table, None))
        where = f"{self.source}:{line}" if line else self.source
        return ValueError(f"{where}: {reason}")


# --- the study ------------------------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """A validated study declaration (use :meth:`from_toml` or :meth:`from_dict`).

    name : label (file stem of a TOML file by default).
    quantities, models : names (``verification.quantities.QUANTITIES``, "modal"/"fem").
    resolution : key -> tuple of values, keys from ``RESOLUTION_KEYS``.
    cases : the Case objects (product of levels or a_x, gravity, Omega).
    parameters : settings passed to every quantity that takes them.
    scheduler : None (local processes), "local" (a dask LocalCluster) or an address.
    max_workers : local processes or LocalCluster workers.
    cache : cache directory; source : where the declaration came from.
    """

    name: str
    quantities: tuple
    models: tuple
    resolution: dict
    cases: tuple
    parameters: dict = field(default_factory=dict)
    scheduler: str | None = None
    max_workers: int = 2
    cache: str = str(DEFAULT_CACHE)
    source: str = "<study>"

    @classmethod
    def from_toml(cls, path: str | Path, registry: dict | None = None) -> "Study":
        """Read and validate a TOML study file; errors name the file and the line."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"study file {str(path)!r} does not exist")
        text = path.read_text()
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"{path}: not valid TOML: {err}") from None
        data.setdefault("name", path.stem)
        return cls.from_dict(data, registry, source=str(path), text=text)

    @classmethod
    def from_dict(cls, data: dict, registry: dict | None = None, source: str = "<study>",
                  text: str | None = None, cases: tuple | None = None) -> "Study":
        """Validate a declaration with the layout of the TOML file (see the module doc).

        ``cases`` (Case objects) replaces a [cases] table, for studies built in code.
        """
        registry = QUANTITIES if registry is None else registry
        where = _Locator(source, text)
        _check_keys(data, TOP_KEYS, "", where)
        for required in ("quantities", "models"):
            if required not in data:
                raise where.error(f"missing field {required!r} (a list of "
                                  f"{'quantity names' if required == 'quantities' else 'models'})")
        quantities = _names(data["quantities"], "quantities", list(registry), where)
        models = _names(data["models"], "models", MODELS, where)
        resolution = _resolution(data.get("resolution", {}), models, where)
        if cases is not None and "cases" in data:
            raise where.error("give either a [cases] table or Case objects, not both")
        cases = tuple(cases) if cases is not None else _cases(data.get("cases", {}), where)
        run = _section(data, "run", RUN_KEYS, where)
        dask = _section(data, "dask", DASK_KEYS, where)
        study = cls(name=str(data.get("name", "study")), quantities=quantities, models=models,
                    resolution=resolution, cases=cases,
                    parameters=dict(_section(data, "parameters", None, where)),
                    scheduler=_scheduler(dask, where),
                    max_workers=_workers(run, dask, where),
                    cache=str(run.get("cache", DEFAULT_CACHE)), source=source)
        _check_quantities(study, registry, where)
        return study

    def specs(self, model: str) -> list:
        """The ModelSpec of every resolution of ``model``."""
        keys = {"modal": ("N", "n_quad"), "fem": ("elements", "element", "grading")}[model]
        values = [self.resolution.get(k, (getattr(ModelSpec, k),)) for k in keys]
        return [ModelSpec(model=model, **dict(zip(keys, combo)))
                for combo in itertools.product(*values)]

    def points(self, registry: dict | None = None) -> list:
        """Every (case, model resolution, quantity, parameters) point of the study.

        Points of different cases may share a key (omega1 does not depend on a_x): they
        are computed once.
        """
        registry = QUANTITIES if registry is None else registry
        points = []
        for case, model, name in itertools.product(self.cases, self.models, self.quantities):
            quantity = registry[name]
            if model not in quantity.axes:
                continue
            for spec in self.specs(model):
                for parameters in self._parameter_sets(quantity, model):
                    points.append(Point.make(quantity, spec, case, parameters))
        return points

    def _parameter_sets(self, quantity: Quantity, model: str) -> list:
        given = quantity.accepted(self.parameters)
        axes = quantity.resolution_axes(model, given)
        swept = [AXES[a] for a in ("harmonics", "dt") if a in axes and AXES[a] in self.resolution]
        return [{**given, **dict(zip(swept, combo))}
                for combo in itertools.product(*(self.resolution[k] for k in swept))]

    def to_dict(self) -> dict:
        return {"name": self.name, "quantities": list(self.quantities),
                "models": list(self.models),
                "resolution": {k: list(v) for k, v in self.resolution.items()},
                "cases": [c.to_dict() for c in self.cases], "parameters": self.parameters,
                "scheduler": self.scheduler, "max_workers": self.max_workers,
                "cache": self.cache, "source": self.source}


@dataclass(frozen=True)
class Point:
    """One point of a study: quantity, model resolution, case, parameters, cache key."""

    quantity: Quantity
    spec: ModelSpec
    case: Case
    inputs: dict
    key: str

    @classmethod
    def make(cls, quantity: Quantity, spec: ModelSpec, case: Case, parameters: dict) -> "Point":
        inputs = point_inputs(quantity, spec, case, parameters)
        return cls(quantity, spec, case, inputs, input_hash(inputs))

    @property
    def parameters(self) -> dict:
        return self.inputs["parameters"]


def input_hash(inputs: dict) -> str:
    """sha256 of the canonical JSON (sorted keys, no spaces) of a point's inputs."""
    text = json.dumps(to_jsonable(inputs), sort_keys=True, separators=(",", ":"),
                      allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


# --- validation helpers ---------------------------------------------------------------


def _check_keys(table: dict, allowed, name: str, where: _Locator) -> None:
    if not isinstance(table, dict):
        raise where.error(f"{name or 'the study'} must be a table", *_split(name))
    for key in table:
        if key not in allowed:
            raise where.error(f"unknown key {key!r}{' in [' + name + ']' if name else ''}; "
                              f"allowed: {', '.join(allowed)}", name, key)


def _split(name: str) -> tuple:
    table, _, key = name.rpartition(".")
    return (table, key) if key else ("", name)


def _section(data: dict, name: str, allowed, where: _Locator) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise where.error(f"{name} must be a table [{name}]", "", name)
    if allowed is not None:
        _check_keys(table, allowed, name, where)
    return table


def _names(value, name: str, known, where: _Locator) -> tuple:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(v, str) for v in items):
        raise where.error(f"{name} must be a non-empty list of names", "", name)
    for item in items:
        if item not in known:
            kind = "quantity" if name == "quantities" else "model"
            raise where.error(f"unknown {kind} {item!r}; known: {', '.join(known)}", "", name)
    if len(set(items)) != len(items):
        raise where.error(f"{name} has repeated names: {items}", "", name)
    return tuple(items)


def _resolution(table: dict, models: tuple, where: _Locator) -> dict:
    _check_keys(table, RESOLUTION_KEYS, "resolution", where)
    out = {}
    for key, raw in table.items():
        try:
            values = parse_values(raw, key)
            for value in values:
                _check_resolution_value(key, value)
        except ValueError as err:
            raise where.error(f"resolution {key}: {err}", "resolution", key) from None
        out[key] = values
    for model in models:
        for axis in MODEL_AXES[model]:
            if axis not in out and axis != "element":
                raise where.error(f"missing field {axis!r} in [resolution] (the {model} model "
                                  f"needs it; allowed range {list(LIMITS[axis])})",
                                  "resolution")
    return out


def _check_resolution_value(key: str, value) -> None:
    if key in ("N", "elements", "element", "harmonics", "steps_per_period"):
        check_resolution(key, value)
    elif key == "n_quad":
        if isinstance(value, bool) or not isinstance(value, int) or not 8 <= value <= 4096:
            raise ValueError(f"n_quad must be an integer in [8, 4096], got {value!r}")
    elif key == "grading":
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not 0 < value <= 10:
            raise ValueError(f"grading must be a number in (0, 10], got {value!r}")


def _cases(table: dict, where: _Locator) -> tuple:
    _check_keys(table, CASE_LISTS + CASE_SCALARS, "cases", where)
    if "levels" in table and "a_x" in table:
        raise where.error("give either levels or a_x, not both", "cases", "a_x")
    lists = {}
    for key in CASE_LISTS:
        raw = table.get(key, {"levels": [0.20], "gravity": [True], "Omega": [3.65]}.get(key))
        if raw is None:
            continue
        lists[key] = raw if isinstance(raw, list) else [raw]
        if not lists[key]:
            raise where.error(f"{key} must not be empty", "cases", key)
    fixed = {k: table[k] for k in CASE_SCALARS if k in table}
    from_si = fixed.pop("from_si", False)
    cases = []
    for combo in itertools.product(*lists.values()):
        values = dict(zip(lists, combo))
        try:
            cases.append(_case(values, fixed, from_si))
        except ValueError as err:
            field_ = str(err).split()[0]
            key = {"level": "levels", "gravity": "gravity"}.get(field_, field_)
            raise where.error(f"cases: {err}", "cases", key) from None
    return tuple(dict.fromkeys(cases))


def _case(values: dict, fixed: dict, from_si: bool) -> Case:
    if not isinstance(from_si, bool):
        raise ValueError(f"from_si must be true or false, got {from_si!r}")
    groups = dict(fixed, gravity=values["gravity"], Omega=values["Omega"])
    excitation = {"level": values.get("levels"), "a_x": values.get("a_x")}
    if from_si:
        damping = {k: groups.pop(k) for k in ("c_d", "eta_d") if k in groups}
        return Case.from_si(**damping, **groups, **excitation)
    return Case(**groups).with_excitation(**excitation)


def _scheduler(dask: dict, where: _Locator) -> str | None:
    if "scheduler" in dask and dask.get("local"):
        raise where.error("give either scheduler or local = true, not both", "dask", "local")
    if "scheduler" in dask:
        address = dask["scheduler"]
        if not isinstance(address, str) or not re.fullmatch(r"(tcp|tls|inproc)://\S+", address):
            raise where.error(f"scheduler must be an address like 'tcp://HOST:PORT', got "
                              f"{address!r}", "dask", "scheduler")
        return address
    if "local" in dask and not isinstance(dask["local"], bool):
        raise where.error(f"local must be true or false, got {dask['local']!r}", "dask", "local")
    return "local" if dask.get("local") else None


def _workers(run: dict, dask: dict, where: _Locator) -> int:
    if "max_workers" in run and "n_workers" in dask:
        raise where.error("give either [run] max_workers or [dask] n_workers", "dask",
                          "n_workers")
    table, key = ("dask", "n_workers") if "n_workers" in dask else ("run", "max_workers")
    value = (dask if table == "dask" else run).get(key, 2)
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_WORKERS:
        raise where.error(f"{key} must be an integer in [1, {MAX_WORKERS}], got {value!r}",
                          table, key)
    return value


def _check_quantities(study: Study, registry: dict, where: _Locator) -> None:
    """Every quantity computable for at least one model, every parameter and resolution
    used by at least one quantity, every (quantity, resolution, parameters) valid."""
    used_parameters, used_axes = set(), set()
    for name in study.quantities:
        quantity = registry[name]
        models = [m for m in study.models if m in quantity.axes]
        if not models:
            raise where.error(f"quantity {name} is not available for the model(s) "
                              f"{', '.join(study.models)} (it needs {', '.join(quantity.models)})",
                              "", "quantities")
        given = quantity.accepted(study.parameters)
        used_parameters |= set(given)
        for model in models:
            axes = quantity.resolution_axes(model, given)
            used_axes |= {AXES[a] for a in axes} | {"modal": {"n_quad"}, "fem": {"grading"}}[model]
            for spec in study.specs(model):
                for parameters in study._parameter_sets(quantity, model):
                    try:
                        quantity.check(spec, parameters)
                    except ValueError as err:
                        raise where.error(str(err), *_blame(str(err), study)) from None
    for key in study.parameters:
        if key not in used_parameters:
            raise where.error(f"parameter {key!r} is taken by none of the quantities "
                              f"{', '.join(study.quantities)}", "parameters", key)
    for key in study.resolution:
        if key not in used_axes:
            raise where.error(f"resolution {key!r} is used by none of the quantities "
                              f"{', '.join(study.quantities)} for the model(s) "
                              f"{', '.join(study.models)}", "resolution", key)


def _blame(message: str, study: Study) -> tuple:
    """The (table, key) an error message of Quantity.check is about."""
    for key in study.parameters:
        if message.startswith(key) or f" {key} " in message:
            return "parameters", key
    if " N " in message or message.startswith("N "):
        return "resolution", "N"
    return "", "quantities"


# --- the cache ------------------------------------------------------------------------


class Cache:
    """One JSON file per finished point: ``<directory>/<key>.json``."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def load(self, key: str) -> dict | None:
        path = self.path(key)
        return json.loads(path.read_text()) if path.exists() else None

    def save(self, key: str, record: dict) -> None:
        """Write atomically (a temporary file renamed), so a record is whole or absent."""
        self.directory.mkdir(parents=True, exist_ok=True)
        tmp = self.path(key).with_suffix(".tmp")
        tmp.write_text(json.dumps(to_jsonable(record), allow_nan=False))
        tmp.replace(self.path(key))


# --- running --------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """The points of one group that share one ``compute`` call."""

    points: tuple

    @property
    def first(self) -> Point:
        return self.points[0]


def evaluate_task(task: Task) -> dict:
    """Run one task (in a worker): {"value", "wall_time"} or {"error", "wall_time"}.

    A failing computation is reported, not raised, so that one bad point does not stop a
    study; it is not cached and is retried when the study runs again.
    """
    point = task.first
    start = time.perf_counter()
    try:
        value = point.quantity.compute(point.spec, point.case, **point.parameters)
    except Exception as err:   # noqa: BLE001 - reported in the row, the study goes on
        return {"error": f"{type(err).__name__}: {err}", "wall_time": time.perf_counter() - start}
    return {"value": value, "wall_time": time.perf_counter() - start}


def _tasks(points: list) -> list:
    groups = {}
    for point in points:
        shared = {k: v for k, v in point.inputs.items() if k != "quantity"}
        groups.setdefault((point.quantity.group, input_hash(shared)), []).append(point)
    return [Task(tuple(group)) for group in groups.values()]


def _record(point: Point, outcome: dict, task: Task) -> dict:
    value = outcome["value"]
    return {"inputs": point.inputs,
            "value": value if point.quantity.key is None else value[point.quantity.key],
            "wall_time": outcome["wall_time"],
            "computed_with": [p.quantity.name for p in task.points],
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S"), "provenance": provenance()}


class _LocalPool:
    """Spawned local processes (clean interpreters, no inherited threads)."""

    def __init__(self, max_workers: int):
        self.pool = concurrent.futures.ProcessPoolExecutor(
            max_workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, task: Task):
        return self.pool.submit(evaluate_task, task)

    def as_completed(self, futures):
        return concurrent.futures.as_completed(futures)

    def stop(self) -> None:
        """Cancel what has not started and wait for what is running."""
        self.pool.shutdown(wait=True, cancel_futures=True)

    @staticmethod
    def finished(future) -> bool:
        return future.done() and not future.cancelled() and future.exception() is None

    def close(self) -> None:
        self.pool.shutdown(wait=True)


class _DaskPool:
    """dask.distributed: a scheduler address, or "local" for a LocalCluster."""

    def __init__(self, scheduler: str, n_workers: int):
        try:
            from distributed import Client, LocalCluster
        except ImportError as err:
            raise ValueError(f"a dask scheduler needs dask.distributed: {err}") from None
        self.cluster = None
        if scheduler == "local":
            self.cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                        processes=True, dashboard_address=None)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="10s")
            except OSError as err:
                raise ValueError(f"cannot reach the dask scheduler {scheduler}: {err}") from None

    def submit(self, task: Task):
        return self.client.submit(evaluate_task, task, pure=False)

    def as_completed(self, futures):
        from distributed import as_completed
        return as_completed(futures)

    def stop(self) -> None:
        pass

    @staticmethod
    def finished(future) -> bool:
        return future.status == "finished"

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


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
        return to_jsonable({"name": self.name, "success": self.success, "message": self.message,
                            "n_points": self.n_points, "n_computed": self.n_computed,
                            "n_cached": self.n_cached, "n_failed": self.n_failed,
                            "wall_time": self.wall_time, "study": self.study, "rows": self.rows,
                            "provenance": provenance()})

    def save(self, directory: str | Path = DEFAULT_OUT) -> Path:
        """Write ``directory/<name>.json`` (what the report reads)."""
        path = Path(directory) / f"{self.name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=1, allow_nan=False))
        return path

    def values(self, quantity: str) -> list:
        return [row["value"] for row in self.rows if row["quantity"] == quantity]


def run_study(study: Study, registry: dict | None = None, scheduler: str | None = None,
              max_workers: int | None = None, cache: str | Path | None = None,
              progress: bool = True) -> StudyResult:
    """Compute every point of ``study`` that is not in the cache, in parallel.

    scheduler : overrides ``study.scheduler`` (None: local processes; "local": a dask
        LocalCluster; "tcp://HOST:PORT": a running dask scheduler).
    max_workers, cache : override the study's.
    progress : a tqdm bar on stderr with the time left.

    A KeyboardInterrupt (Ctrl-C, or raised by a quantity) stops the run after writing
    every point finished so far, then propagates; a killed local worker ends the run
    with ``success=False``. Either way the next run resumes from the cache.
    """
    registry = QUANTITIES if registry is None else registry
    start = time.perf_counter()
    points = study.points(registry)
    unique = {p.key: p for p in points}
    store = Cache(cache or study.cache)
    cached = {key for key in unique if store.path(key).exists()}
    tasks = _tasks([p for key, p in unique.items() if key not in cached])
    scheduler = study.scheduler if scheduler is None else scheduler
    workers = max_workers or study.max_workers
    log.info("study %s: %d points (%d distinct), %d cached, %d tasks to run on %s", study.name,
             len(points), len(unique), len(cached), len(tasks),
             scheduler or f"{workers} local processes")
    errors, message = {}, "done"
    if tasks:
        errors, message = _execute(tasks, store, scheduler, workers, progress, len(unique),
                                   len(cached), study.name)
    records = {key: store.load(key) for key in unique}
    rows = [_row(p, records[p.key], p.key in cached, errors) for p in points]
    n_failed = sum(record is None for record in records.values())
    if n_failed and message == "done":
        message = f"{n_failed} of {len(unique)} distinct points failed (see the rows' error)"
    return StudyResult(study.name, rows, n_failed == 0, message, len(unique),
                       len(unique) - len(cached) - n_failed, len(cached), n_failed,
                       time.perf_counter() - start, study.to_dict())


def _execute(tasks, store, scheduler, workers, progress, total, initial, name):
    """Run the tasks; write each finished point at once. Returns (errors, message)."""
    from tqdm import tqdm
    pool = _LocalPool(min(workers, len(tasks))) if scheduler is None \
        else _DaskPool(scheduler, workers)
    errors, message = {}, "done"
    bar = tqdm(total=total, initial=initial, desc=name, unit="pt", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    futures = {}
    try:
        futures = {pool.submit(task): task for task in tasks}
        for future in pool.as_completed(list(futures)):
            outcome = future.result()
            bar.update(_store(futures.pop(future), outcome, store, errors))
    except BrokenProcessPool as err:
        message = (f"a worker process died ({err}); {len(futures)} task(s) not run; the "
                   f"finished points are cached: run the study again to resume")
        log.error(message)
        errors.update({p.key: "not computed: a worker process died"
                       for task in futures.values() for p in task.points})
    except BaseException:
        pool.stop()
        for future, task in futures.items():
            if pool.finished(future):
                _store(task, future.result(), store, errors)
        raise
    finally:
        bar.close()
        pool.close()
    return errors, message


def _store(task: Task, outcome: dict, store: Cache, errors: dict) -> int:
    """Cache the points of a finished task (or note its error); how many points."""
    if "error" in outcome:
        log.warning("%s failed: %s", task.first.quantity.group, outcome["error"])
        errors.update({p.key: outcome["error"] for p in task.points})
    else:
        for point in task.points:
            store.save(point.key, _record(point, outcome, task))
    return len(task.points)


def _row(point: Point, record: dict | None, cached: bool, errors: dict) -> dict:
    case = point.case
    level = case.level_g_rms
    row = {"quantity": point.quantity.name, **point.spec.to_dict(), **point.parameters,
           "level": round(level, 12) if math.isfinite(level) else None, "a_x": case.a_x,
           "Omega": case.Omega, "gravity": case.gravity,
           "value": None if record is None else record["value"],
           "error": errors.get(point.key) if record is None else None,
           "wall_time": None if record is None else record["wall_time"],
           "cached": cached, "key": point.key, "case": case_dict(case)}
    if record is None and row["error"] is None:
        row["error"] = "not computed"
    return row


__all__ = ["Cache", "DEFAULT_CACHE", "DEFAULT_OUT", "Point", "Study",
           "StudyResult", "evaluate_task", "input_hash", "parse_values", "run_study"]
