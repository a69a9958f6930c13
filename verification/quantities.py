"""The registry of scalar quantities a study or a convergence run computes.

A quantity is a function ``(spec, case, **parameters)`` of a model description
(:class:`~analysis.models.ModelSpec`), a case (Eq. 9 groups, :class:`~physics.case.Case`)
and keyword parameters (the resolutions that are not part of the model, such as the time
step or the number of harmonics, and settings such as the number of periods). It returns
a float or a dict of floats. Each quantity declares, per model, the resolution axes it
depends on, so that a study can be validated before anything runs and so that its cache
key holds exactly the inputs that matter.

Resolution axes (``AXES``):
    N : modal Galerkin modes; n_el, element, order : finite-element mesh, formulation and
    element order; n_harmonics : harmonic-balance harmonics H; dt : time step, given as
    ``steps_per_period`` (dt = (2 pi / Omega) / steps_per_period).

Quantities that share one computation (``group``: the four frequency-response values, the
two tongue edges, the three steady-response maxima) are computed once per point. The
computations themselves are in verification.evaluations; this module is the declarations
(axes, limits, defaults, the registry table), past 400 lines because the registry is one
table of every built-in quantity.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from analysis.models import ELEMENTS, MODELS, ModelSpec
from modal_model.basis import MAX_MODES
from physics.case import Case
from physics.errors import BadInput
from solvers.time.integrate import METHODS
from verification.evaluations import (
    frequency_response,
    instability_threshold,
    natural_frequency,
    natural_frequency_no_gravity,
    static_tip,
    steady,
    tongue,
)

#: Resolution axes and the keyword parameter (or ModelSpec field) that carries each one.
AXES = {
    "N": "N",
    "n_el": "n_el",
    "element": "element",
    "order": "order",
    "n_harmonics": "n_harmonics",
    "dt": "steps_per_period",
}
#: Axes that are fields of ModelSpec, by model.
MODEL_AXES = {"modal": ("N",), "fem": ("n_el", "element", "order")}
#: Allowed integer ranges of the resolution parameters (inclusive).
LIMITS = {
    "N": (1, MAX_MODES),
    "n_el": (1, 4096),
    "order": (1, 10),
    "n_harmonics": (1, 200),
    "steps_per_period": (4, 100000),
}
#: Frequency-response methods by model (analysis.response), the default first.
FRC_METHODS = {model: ModelSpec(model).methods for model in MODELS}
#: Resolution axis of each frequency-response method.
METHOD_AXES = {"shooting": ("dt",), "hb": ("n_harmonics",)}


def check_resolution(name: str, value) -> None:
    """Raise BadInput unless ``value`` is allowed for resolution parameter ``name``."""
    if name == "element":
        if value not in ELEMENTS:
            raise BadInput(f"element must be one of {ELEMENTS}, got {value!r}")
        return
    low, high = LIMITS[name]
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or not low <= value <= high
    ):
        raise BadInput(f"{name} must be an integer in [{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class Quantity:
    """One registered quantity.

    Attributes
    ----------
    name : registry name (also the row label of results).
    compute : ``compute(spec, case, **parameters)``, shared by the quantities of ``group``;
        returns a float, or a dict of which this quantity is entry ``key``.
    key : entry of the dict returned by ``compute`` (None: the whole value).
    axes : model -> resolution axes (``AXES`` names) the quantity depends on; models
        missing here are not supported.
    defaults : keyword parameters and their defaults (``steps_per_period`` stands for the
        dt axis, ``n_harmonics`` for the harmonics axis; the others are settings).
    methods : model -> allowed values of the ``method`` parameter (first: default); the
        method adds its ``METHOD_AXES`` (analysis.response).
    ignores : case fields the quantity does not depend on (left out of its cache key).
    group : quantities of one group share one ``compute`` call.
    min_N : smallest N for the modal model.
    description : one line for listings.
    revision : bumped when the definition changes, so that cached values of the old
        definition are not reused (part of the cache key when nonzero).
    uses_store : ``compute`` also takes ``store``, the directory of the study's cache,
        where it keeps intermediate results that other computations share
        (verification.branches); not part of the cache key.
    """

    name: str
    compute: Callable
    axes: dict
    key: str | None = None
    defaults: dict = field(default_factory=dict)
    methods: dict = field(default_factory=dict)
    ignores: tuple = ()
    group: str = ""
    min_N: int = 1
    description: str = ""
    revision: int = 0
    uses_store: bool = False

    def __post_init__(self):
        if not self.group:
            object.__setattr__(self, "group", self.name)

    def __call__(self, spec: ModelSpec, case: Case, **parameters):
        self.check(spec, parameters)
        value = self.compute(spec, case, **self.parameters(spec.model, parameters))
        return value if self.key is None else value[self.key]

    @property
    def models(self) -> tuple:
        return tuple(m for m in MODELS if m in self.axes)

    def method(self, model: str, parameters: dict) -> str | None:
        allowed = self.methods.get(model, ())
        return parameters.get("method", allowed[0]) if allowed else None

    def accepted(self, parameters: dict) -> dict:
        """The entries of ``parameters`` this quantity takes (a study's parameters are
        shared by all its quantities)."""
        return {
            k: v
            for k, v in parameters.items()
            if k in self.defaults or (k == "method" and self.methods)
        }

    def resolution_axes(self, model: str, parameters: dict | None = None) -> tuple:
        """The axes the quantity depends on for ``model`` (and the chosen method)."""
        if model not in self.axes:
            raise BadInput(
                f"quantity {self.name} is not available for the {model} model "
                f"(models: {', '.join(self.models)})"
            )
        method = self.method(model, parameters or {})
        return tuple(self.axes[model]) + (METHOD_AXES[method] if method else ())

    def parameters(self, model: str, given: dict | None = None) -> dict:
        """The keyword parameters passed to ``compute``: defaults updated by ``given``,
        restricted to the resolution axes of ``model`` (and its method)."""
        given = given or {}
        axes = self.resolution_axes(model, given)
        resolution = {AXES[a] for a in ("n_harmonics", "dt")}
        out = {
            k: given.get(k, v)
            for k, v in self.defaults.items()
            if k not in resolution or any(AXES[a] == k for a in axes)
        }
        method = self.method(model, given)
        if method:
            out["method"] = method
        return out

    def check(self, spec: ModelSpec, parameters: dict | None = None) -> None:
        """Raise BadInput, naming the reason, if the quantity cannot be computed."""
        parameters = parameters or {}
        self.resolution_axes(spec.model, parameters)
        unknown = set(parameters) - set(self.defaults) - ({"method"} if self.methods else set())
        if unknown:
            raise BadInput(
                f"quantity {self.name} takes no parameter(s) {sorted(unknown)}; "
                f"it takes {sorted(self.parameters(spec.model))}"
            )
        if spec.model == "modal" and spec.N < self.min_N:
            raise BadInput(f"quantity {self.name} needs N >= {self.min_N}, got N = {spec.N}")
        method = self.method(spec.model, parameters)
        if method is not None:
            _check_method(spec.model, method)
        for name, value in self.parameters(spec.model, parameters).items():
            _check_parameter(name, value)


def _check_method(model: str, method: str) -> None:
    if method not in FRC_METHODS[model]:
        raise BadInput(f"method for {model} must be one of {FRC_METHODS[model]}, got {method!r}")


def _check_parameter(name: str, value) -> None:
    if name in LIMITS:
        check_resolution(name, value)
    elif name == "periods":
        if isinstance(value, bool) or not isinstance(value, int) or value < 2:
            raise BadInput(f"periods must be an integer >= 2, got {value!r}")
    elif name == "integrator":
        if value not in METHODS + ("default",):
            raise BadInput(f"integrator must be one of {METHODS + ('default',)}, got {value!r}")
    elif name in _CONTINUATION:
        if value is None:
            return
        if name == "max_steps":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise BadInput(f"max_steps must be an integer >= 1, got {value!r}")
        elif (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not 0 < value < math.inf
        ):
            raise BadInput(f"{name} must be a finite number > 0, got {value!r}")
    elif name in ("rho_inf", "w_tip0"):
        low, high = (0.0, 1.0) if name == "rho_inf" else (-1.0, 1.0)
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not low <= value <= high
        ):
            raise BadInput(f"{name} must be a number in [{low}, {high}], got {value!r}")


# --- the registry -------------------------------------------------------------------

_BOTH = {"modal": MODEL_AXES["modal"], "fem": MODEL_AXES["fem"]}
#: The case fields of the base motion, which free vibration and statics ignore.
_FREE = ("a_x", "a_z", "Omega")
_MODAL_DT = {"modal": ("N", "dt")}
#: Magnus steps per period of the linear Floquet quantities (threshold, tongue edges): 128
#: give the 512-step threshold to 4e-11 at N = 20 and 1e-9 at N = 6 in half the time of
#: 256 (tests/test_modal_model.py)
MAGNUS_STEPS = 128
_MAGNUS = {"steps_per_period": MAGNUS_STEPS}
_STEADY_DEFAULTS = {
    "steps_per_period": 100,
    "periods": 1500,
    "integrator": "default",
    "rho_inf": 0.95,
    "w_tip0": 0.01,
}
#: the continuation controls (None: the drivers' defaults) as in ``beamcheck frc``
_CONTINUATION = {
    "Omega_min": None,
    "Omega_max": None,
    "ds": None,
    "ds_max": None,
    "max_steps": None,
}
_FRC_DEFAULTS = {"steps_per_period": 48, "n_harmonics": 30, **_CONTINUATION}


def _registry() -> dict:
    q = []
    for k in (1, 2, 3):
        q.append(
            Quantity(
                f"omega{k}",
                functools.partial(natural_frequency, k=k),
                _BOTH,
                ignores=_FREE,
                min_N=k,
                description=f"natural frequency omega_{k} (gravity-loaded)",
            )
        )
    q.append(
        Quantity(
            "omega1_no_gravity",
            natural_frequency_no_gravity,
            _BOTH,
            ignores=_FREE + ("gravity_angle",),
            description="natural frequency omega_1 without gravity",
        )
    )
    for key, what in (
        ("static_w", "w_tip"),
        ("static_psi", "psi_tip"),
        ("static_u", "u_tip (shortening)"),
    ):
        q.append(
            Quantity(
                key,
                static_tip,
                _BOTH,
                key=key,
                ignores=_FREE,
                group="static",
                description=f"{what} at the static equilibrium under the weight",
            )
        )
    q.append(
        Quantity(
            "static_psi_balance",
            static_tip,
            {"modal": MODEL_AXES["modal"]},
            key="static_psi_balance",
            ignores=_FREE,
            group="static",
            description="psi_tip at the static equilibrium, recovered from the "
            "moment balance (modal)",
        )
    )
    q.append(
        Quantity(
            "threshold",
            instability_threshold,
            _MODAL_DT,
            defaults=_MAGNUS,
            ignores=("a_x", "Omega"),
            description="instability threshold: a_x, level (g RMS) and Omega "
            "(linear Floquet; dt = Magnus step)",
        )
    )
    for key, side in (("pd_low", "lower"), ("pd_high", "upper")):
        q.append(
            Quantity(
                key,
                tongue,
                _MODAL_DT,
                key=key,
                defaults=_MAGNUS,
                ignores=("Omega",),
                group="tongue",
                description=f"{side} tongue edge (PD point of psi = 0) at a_x",
            )
        )
    frc = (
        ("fold_Omega", "fold_Omega", "fold frequency"),
        ("fold_w", "fold_w", "max |w_tip| at the fold"),
        ("fold_psi", "fold_psi", "max |psi_tip| at the fold"),
        ("fold_u", "fold_u", "max u_tip at the fold"),
        ("peak_w", "peak_w", "peak max |w_tip| (located extremum)"),
        ("peak_psi", "peak_psi", "peak max |psi_tip| (located extremum)"),
        ("peak_u", "peak_u", "peak max u_tip (located extremum)"),
        ("branch_pd_low", "pd_low", "lower tongue edge where the branch starts"),
        ("branch_pd_high", "pd_high", "upper tongue edge where the branch ends"),
    )
    for name, key, what in frc:
        q.append(
            Quantity(
                name,
                frequency_response,
                _BOTH,
                key=key,
                defaults=_FRC_DEFAULTS,
                methods=FRC_METHODS,
                ignores=("Omega",),
                group="frc",
                revision=2,
                description=f"{what} of the period-2 frequency-response branch",
            )
        )
    for name, what in (
        ("fold_psi_balance", "max |psi_tip| at the fold"),
        ("peak_psi_balance", "peak max |psi_tip| (located extremum)"),
    ):
        q.append(
            Quantity(
                name,
                frequency_response,
                {"modal": MODEL_AXES["modal"]},
                key=name,
                defaults=_FRC_DEFAULTS,
                methods={"modal": ("hb",)},
                ignores=("Omega",),
                group="frc",
                revision=2,
                description=f"{what} of the period-2 frequency-response branch, "
                "the tip rotation recovered from the moment balance "
                "(modal harmonic balance)",
            )
        )
    steady_axes = {m: axes + ("dt",) for m, axes in _BOTH.items()}
    for key, what in (
        ("steady_w", "max |w_tip|"),
        ("steady_psi", "max |psi_tip|"),
        ("steady_u", "max u_tip"),
    ):
        q.append(
            Quantity(
                key,
                steady,
                steady_axes,
                key=key,
                defaults=_STEADY_DEFAULTS,
                group="steady",
                description=f"{what} over the last response period at Omega (time integration)",
            )
        )
    for key, what in (("end_w", "w_tip"), ("end_psi", "psi_tip"), ("end_u", "u_tip")):
        q.append(
            Quantity(
                key,
                steady,
                steady_axes,
                key=key,
                defaults=_STEADY_DEFAULTS,
                group="steady",
                description=f"{what} at the end of the time integration",
            )
        )
    return {quantity.name: quantity for quantity in q}


#: The built-in quantities by name (a constant table; pass an extended copy to add one).
QUANTITIES: dict = _registry()


def get(name: str, registry: dict | None = None) -> Quantity:
    """The quantity ``name`` or a BadInput listing the known ones."""
    registry = QUANTITIES if registry is None else registry
    if name not in registry:
        raise BadInput(f"unknown quantity {name!r}; known: {', '.join(registry)}")
    return registry[name]


def evaluate(name: str, spec: ModelSpec, case: Case, registry: dict | None = None, **parameters):
    """Compute quantity ``name`` (float or dict of floats) for one model and case."""
    return get(name, registry)(spec, case, **parameters)


def case_dict(case: Case, ignores: tuple = ()) -> dict:
    """The case as JSON-ready fields, without ``ignores`` (and without the derived level
    when a_x is ignored); a non-finite level (Gamma = 0) becomes None."""
    out = case.to_dict()
    for name in ignores + (("level_g_rms",) if "a_x" in ignores else ()):
        out.pop(name, None)
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in out.items()}


def point_inputs(quantity: Quantity, spec: ModelSpec, case: Case, parameters: dict) -> dict:
    """The canonical inputs of one point: what its value depends on, nothing more."""
    inputs = {
        "quantity": quantity.name,
        "model": spec.to_dict(),
        "case": case_dict(case, quantity.ignores),
        "parameters": dict(sorted(quantity.parameters(spec.model, parameters).items())),
    }
    if quantity.revision:
        inputs["revision"] = quantity.revision
    return inputs


def flatten(name: str, value) -> dict:
    """{name: value} for a float; {name.key: value} for each entry of a dict value."""
    if isinstance(value, dict):
        return {f"{name}.{k}": float(v) for k, v in value.items()}
    return {name: float(value)}


__all__ = [
    "AXES",
    "LIMITS",
    "MODEL_AXES",
    "QUANTITIES",
    "Quantity",
    "case_dict",
    "check_resolution",
    "evaluate",
    "flatten",
    "get",
    "point_inputs",
]
