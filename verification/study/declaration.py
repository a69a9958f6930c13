"""Study declarations: the TOML file (or dict) of models x resolutions x cases x
quantities, validated completely before anything runs.

An unknown key or quantity, a missing field or a resolution out of range raises
BadInput naming the file, the line and the reason (see :mod:`verification.study` for
the file layout). A validated :class:`Study` expands into :class:`Point` objects, each
keyed by the sha256 of its inputs (:func:`input_hash`), the key of its stored result.

The module is long because every key of a study file is validated here, each with its own
message naming the file and line.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from analysis.models import MODELS, ModelSpec
from physics.case import Case, field_name
from physics.errors import BadInput
from solvers.results import to_jsonable
from verification.quantities import (
    AXES,
    LIMITS,
    MODEL_AXES,
    QUANTITIES,
    Quantity,
    check_resolution,
    point_inputs,
)

DEFAULT_CACHE = Path("results/cache")
#: Resolution keys of a study: the axes, with dt given as steps_per_period.
RESOLUTION_KEYS = (
    "N",
    "n_quad",
    "n_el",
    "element",
    "order",
    "grading",
    "n_harmonics",
    "steps_per_period",
)
TOP_KEYS = ("name", "quantities", "models", "resolution", "cases", "parameters", "run", "dask")
CASE_LISTS = ("levels", "a_x", "a_z", "gravity", "Omega")
#: ``excitation`` (the direction of ``levels``: "axial", "transverse" or degrees from the
#: beam's axis) and ``gravity_angle_deg`` (the axis from the upward vertical, degrees) as
#: on the command line (--excitation, --gravity-angle).
CASE_SCALARS = (
    "Gamma",
    "gamma",
    "tip_mass_ratio",
    "J_d",
    "c_d",
    "eta_d",
    "slenderness",
    "nu",
    "k_shear",
    "from_si",
    "excitation",
    "gravity_angle_deg",
)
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
        raise BadInput(f"{name} must not be empty")
    if len(set(items)) != len(items):
        raise BadInput(f"{name} has repeated values: {items}")
    return tuple(items)


def _parse_text(text: str, name: str) -> list:
    number = r"-?\d+"
    if re.fullmatch(rf"{number}:{number}(:{number})?", text):
        parts = [int(p) for p in text.split(":")]
        start, stop, step = parts[0], parts[1], parts[2] if len(parts) == 3 else 1
        if step < 1 or stop < start:
            raise BadInput(f"{name} range {text!r} must have A <= B and step >= 1")
        return list(range(start, stop + 1, step))
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise BadInput(f"{name} must be a value, a list A,B,C or a range A:B[:step], got {text!r}")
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

    def error(self, reason: str, table: str = "", key: str | None = None) -> BadInput:
        line = self.lines.get((table, key)) or self.lines.get((table, None))
        where = f"{self.source}:{line}" if line else self.source
        return BadInput(f"{where}: {reason}")


# --- the study ------------------------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """A validated study declaration (use :meth:`from_toml` or :meth:`from_dict`).

    Parameters
    ----------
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
            raise BadInput(f"study file {str(path)!r} does not exist")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as err:
            raise BadInput(
                f"{path}: not a TOML study file (not UTF-8 text: byte "
                f"{err.object[err.start]:#04x} at offset {err.start})"
            ) from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise BadInput(f"{path}: not valid TOML: {err}") from None
        data.setdefault("name", path.stem)
        return cls.from_dict(data, registry, source=str(path), text=text)

    @classmethod
    def from_dict(
        cls,
        data: dict,
        registry: dict | None = None,
        source: str = "<study>",
        text: str | None = None,
        cases: tuple | None = None,
    ) -> "Study":
        """Validate a declaration with the layout of the TOML file (see the module doc).

        ``cases`` (Case objects) replaces a [cases] table, for studies built in code.
        """
        registry = QUANTITIES if registry is None else registry
        where = _Locator(source, text)
        _check_keys(data, TOP_KEYS, "", where)
        for required in ("quantities", "models"):
            if required not in data:
                raise where.error(
                    f"missing field {required!r} (a list of "
                    f"{'quantity names' if required == 'quantities' else 'models'})"
                )
        quantities = _names(data["quantities"], "quantities", list(registry), where)
        models = _names(data["models"], "models", MODELS, where)
        resolution = _resolution(data.get("resolution", {}), models, where)
        if cases is not None and "cases" in data:
            raise where.error("give either a [cases] table or Case objects, not both")
        cases = tuple(cases) if cases is not None else _cases(data.get("cases", {}), where)
        run = _section(data, "run", RUN_KEYS, where)
        dask = _section(data, "dask", DASK_KEYS, where)
        study = cls(
            name=str(data.get("name", "study")),
            quantities=quantities,
            models=models,
            resolution=resolution,
            cases=cases,
            parameters=dict(_section(data, "parameters", None, where)),
            scheduler=_scheduler(dask, where),
            max_workers=_workers(run, dask, where),
            cache=str(run.get("cache", DEFAULT_CACHE)),
            source=source,
        )
        _check_quantities(study, registry, where)
        return study

    def specs(self, model: str) -> list:
        """The ModelSpec of every resolution of ``model`` ("modal" or "fem")."""
        keys = {"modal": ("N", "n_quad"), "fem": ("n_el", "element", "order", "grading")}[model]
        values = [self.resolution.get(k, (getattr(ModelSpec, k),)) for k in keys]
        return [
            ModelSpec(model=model, **dict(zip(keys, combo))) for combo in itertools.product(*values)
        ]

    def points(self, registry: dict | None = None) -> list:
        """Every (case, model resolution, quantity, parameters) point of the study, as
        :class:`Point` objects (``registry``: the quantities by name, default QUANTITIES).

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
        swept = [AXES[a] for a in ("n_harmonics", "dt") if a in axes and AXES[a] in self.resolution]
        return [
            {**given, **dict(zip(swept, combo))}
            for combo in itertools.product(*(self.resolution[k] for k in swept))
        ]

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "quantities": list(self.quantities),
            "models": list(self.models),
            "resolution": {k: list(v) for k, v in self.resolution.items()},
            "cases": [c.to_dict() for c in self.cases],
            "parameters": self.parameters,
            "scheduler": self.scheduler,
            "max_workers": self.max_workers,
            "cache": self.cache,
            "source": self.source,
        }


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
    text = json.dumps(to_jsonable(inputs), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


# --- validation helpers ---------------------------------------------------------------


def _check_keys(table: dict, allowed, name: str, where: _Locator) -> None:
    if not isinstance(table, dict):
        raise where.error(f"{name or 'the study'} must be a table", *_split(name))
    for key in table:
        if key not in allowed:
            raise where.error(
                f"unknown key {key!r}{' in [' + name + ']' if name else ''}; "
                f"allowed: {', '.join(allowed)}",
                name,
                key,
            )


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
            if axis not in out and axis not in ("element", "order"):  # these default
                raise where.error(
                    f"missing field {axis!r} in [resolution] (the {model} model "
                    f"needs it; allowed range {list(LIMITS[axis])})",
                    "resolution",
                )
    return out


def _check_resolution_value(key: str, value) -> None:
    if key in ("N", "n_el", "element", "order", "n_harmonics", "steps_per_period"):
        check_resolution(key, value)
    elif key == "n_quad":
        if isinstance(value, bool) or not isinstance(value, int) or not 8 <= value <= 4096:
            raise BadInput(f"n_quad must be an integer in [8, 4096], got {value!r}")
    elif key == "grading":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 10:
            raise BadInput(f"grading must be a number in (0, 10], got {value!r}")


def _cases(table: dict, where: _Locator) -> tuple:
    _check_keys(table, CASE_LISTS + CASE_SCALARS, "cases", where)
    for amplitude in ("a_x", "a_z"):
        if "levels" in table and amplitude in table:
            raise where.error(f"give either levels or {amplitude}, not both", "cases", amplitude)
    if "excitation" in table and "levels" not in table:
        raise where.error(
            "excitation is the direction of levels: give levels", "cases", "excitation"
        )
    lists = {}
    defaults = {"gravity": [True], "Omega": [3.65]}
    if not {"a_x", "a_z"} & set(table):
        defaults["levels"] = [0.20]
    for key in CASE_LISTS:
        raw = table.get(key, defaults.get(key))
        if raw is None:
            continue
        lists[key] = raw if isinstance(raw, list) else [raw]
        if not lists[key]:
            raise where.error(f"{key} must not be empty", "cases", key)
    fixed = {field_name(k): table[k] for k in CASE_SCALARS if k in table}
    from_si = fixed.pop("from_si", False)
    try:
        _directions(fixed)
    except ValueError as err:
        raise where.error(f"cases: {err}", "cases", str(err).split()[0]) from None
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


def _directions(fixed: dict) -> None:
    """The command line's directions in ``fixed`` as Case fields, in place: excitation
    (axial, transverse or degrees in [0, 90]) as ``direction`` [rad], gravity_angle_deg
    (degrees in [-180, 180]) as ``gravity_angle`` [rad]."""
    if "excitation" in fixed:
        text = fixed.pop("excitation")
        degrees = {"axial": 0.0, "transverse": 90.0}.get(text, text)
        if (
            isinstance(degrees, bool)
            or not isinstance(degrees, (int, float))
            or not 0.0 <= degrees <= 90.0
        ):
            raise BadInput(
                f"excitation must be axial, transverse or an angle in degrees in "
                f"[0, 90], got {text!r}"
            )
        fixed["direction"] = math.radians(degrees)
    if "gravity_angle_deg" in fixed:
        degrees = fixed.pop("gravity_angle_deg")
        if (
            isinstance(degrees, bool)
            or not isinstance(degrees, (int, float))
            or not -180.0 <= degrees <= 180.0
        ):
            raise BadInput(f"gravity_angle_deg must be a number in [-180, 180], got {degrees!r}")
        fixed["gravity_angle"] = math.radians(degrees)


def _case(values: dict, fixed: dict, from_si: bool) -> Case:
    if not isinstance(from_si, bool):
        raise BadInput(f"from_si must be true or false, got {from_si!r}")
    fixed = dict(fixed)
    direction = fixed.pop("direction", None)
    groups = dict(fixed, gravity=values["gravity"], Omega=values["Omega"])
    if values.get("a_z") is not None:
        groups["a_z"] = values["a_z"]
    excitation = {"level": values.get("levels"), "a_x": values.get("a_x"), "direction": direction}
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
            raise where.error(
                f"scheduler must be an address like 'tcp://HOST:PORT', got {address!r}",
                "dask",
                "scheduler",
            )
        return address
    if "local" in dask and not isinstance(dask["local"], bool):
        raise where.error(f"local must be true or false, got {dask['local']!r}", "dask", "local")
    return "local" if dask.get("local") else None


def _workers(run: dict, dask: dict, where: _Locator) -> int:
    if "max_workers" in run and "n_workers" in dask:
        raise where.error("give either [run] max_workers or [dask] n_workers", "dask", "n_workers")
    table, key = ("dask", "n_workers") if "n_workers" in dask else ("run", "max_workers")
    value = (dask if table == "dask" else run).get(key, 2)
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_WORKERS:
        raise where.error(
            f"{key} must be an integer in [1, {MAX_WORKERS}], got {value!r}", table, key
        )
    return value


def _check_quantities(study: Study, registry: dict, where: _Locator) -> None:
    """Every quantity computable for at least one model, every parameter and resolution
    used by at least one quantity, every (quantity, resolution, parameters) valid."""
    used_parameters, used_axes = set(), set()
    for name in study.quantities:
        quantity = registry[name]
        models = [m for m in study.models if m in quantity.axes]
        if not models:
            raise where.error(
                f"quantity {name} is not available for the model(s) "
                f"{', '.join(study.models)} (it needs {', '.join(quantity.models)})",
                "",
                "quantities",
            )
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
            raise where.error(
                f"parameter {key!r} is taken by none of the quantities "
                f"{', '.join(study.quantities)}",
                "parameters",
                key,
            )
    for key in study.resolution:
        if key not in used_axes:
            raise where.error(
                f"resolution {key!r} is used by none of the quantities "
                f"{', '.join(study.quantities)} for the model(s) "
                f"{', '.join(study.models)}",
                "resolution",
                key,
            )


def _blame(message: str, study: Study) -> tuple:
    """The (table, key) an error message of Quantity.check is about."""
    for key in study.parameters:
        if message.startswith(key) or f" {key} " in message:
            return "parameters", key
    if " N " in message or message.startswith("N "):
        return "resolution", "N"
    return "", "quantities"
