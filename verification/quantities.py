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
two tongue edges, the three steady-response maxima) are computed once per point.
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
from physics.errors import BadInput, ConvergenceFailure, NoSolution
from solvers.time.integrate import METHODS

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


# --- the computations ---------------------------------------------------------------


def natural_frequency(spec: ModelSpec, case: Case, k: int) -> float:
    """omega_k about the static equilibrium under the weight (straight upright, sagged
    across the vertical)."""
    from analysis.linear import natural_frequencies

    return float(natural_frequencies(spec, case, k)[k - 1])


def natural_frequency_no_gravity(spec: ModelSpec, case: Case) -> float:
    """omega_1 of the case without gravity (the exact tip-mass frequency equation's root
    in the limit)."""
    return natural_frequency(spec, case.replace(gravity=False), 1)


def static_tip(spec: ModelSpec, case: Case) -> dict:
    """The tip values at the static equilibrium under the weight alone (the base motion
    ignored): static_w, static_psi [rad], static_u (the shortening); for
    the modal model also static_psi_balance, the tip rotation of the moment balance
    (modal_model.recovery), which converges in N like the integrals."""
    model = spec.build(case.replace(a_x=0.0, a_z=0.0))
    q = model.static_equilibrium()
    u, w, psi = model.tip(q)
    out = {"static_w": float(w), "static_psi": float(psi), "static_u": float(u)}
    if spec.model == "modal":
        from modal_model.recovery import tip_rotation_at_rest

        out["static_psi_balance"] = float(tip_rotation_at_rest(model, q))
    return out


def instability_threshold(spec: ModelSpec, case: Case, steps_per_period: int) -> dict:
    """Smallest a_x (and its RMS level in g and Omega) of the principal tongue."""
    from analysis.linear import threshold

    res = threshold(spec.build(case), case, steps_per_period)
    return {"a_x": res["a_x"], "level": res["level_g_rms"], "Omega": res["Omega"]}


def tongue(spec: ModelSpec, case: Case, steps_per_period: int) -> dict:
    """Period-doubling points of the straight solution at the case's a_x."""
    from analysis.linear import tongue_edges

    edges = tongue_edges(spec.build(case), case, None, steps_per_period)
    return {"pd_low": edges.Omega_low, "pd_high": edges.Omega_high}


def frequency_response(
    spec: ModelSpec,
    case: Case,
    method: str,
    steps_per_period: int = 32,
    n_harmonics: int = 30,
    Omega_min=None,
    Omega_max=None,
    ds=None,
    ds_max=None,
    max_steps=None,
) -> dict:
    """Values of the frequency-response branch: the fold (its Omega and
    the tip maxima of its orbit), the peaks of max |w_tip|, max |psi_tip|, max u_tip along
    the continuous branch (located extrema, solvers.extrema) and the tongue edges the
    branch connects: the period-2 branch of a parametric case; the period-1 primary
    resonance of a forced one, up to its peak's fold and the peaks (no tongue edges,
    None).

    ``method`` "shooting": analysis.frc (Gauss-Legendre shooting with
    ``steps_per_period`` steps per forcing period); "hb": analysis.frc_hb (harmonic
    balance with ``n_harmonics`` harmonics of Omega/2). ``Omega_min``, ``Omega_max``: the
    window the tongue is sought in (analysis.frc.tongue_window); ``ds``, ``ds_max``,
    ``max_steps``: the period-2 branch's step controls (ContinuationOptions.with_steps);
    None keeps the drivers' defaults, as the CLI's --Omega-min ... --max-steps do.
    """
    return branch_values(
        frequency_response_run(
            spec,
            case,
            method,
            steps_per_period,
            n_harmonics,
            Omega_min,
            Omega_max,
            ds,
            ds_max,
            max_steps,
        )
    )


def frequency_response_run(
    spec: ModelSpec,
    case: Case,
    method: str,
    steps_per_period: int = 32,
    n_harmonics: int = 30,
    Omega_min=None,
    Omega_max=None,
    ds=None,
    ds_max=None,
    max_steps=None,
):
    """The successful frequency response (analysis.response) behind
    :func:`frequency_response` (same arguments); ConvergenceFailure when it fails."""
    from analysis.frc import tongue_window
    from analysis.response import branch_options, model_response

    window = {
        "Omega_range": tongue_window(spec, case, Omega_min, Omega_max),
        "options": branch_options(method, case).with_steps(ds, ds_max, max_steps),
    }
    if case.excitation == "forced":  # only the fold of the peak and the peaks
        window["to_peaks"] = True
    if method == "shooting":
        from solvers.options import ShootingOptions

        res = model_response(
            spec,
            case,
            method,
            shooting=ShootingOptions(steps_per_period=steps_per_period),
            **window,
        )
    else:  # without Hill: no value here depends on the stability
        res = model_response(spec, case, method, n_harmonics=n_harmonics, stability=False, **window)
    if not res.success:
        raise ConvergenceFailure(f"frequency-response continuation failed: {res.message}")
    return res


def branch_values(res, located: tuple | None = None) -> dict:
    """fold_Omega, fold_w, fold_psi, fold_u, peak_w, peak_psi, peak_u, pd_low, pd_high of a
    successful frequency response (analysis.frc / frc_hb result): the tongue edges,
    and the values at the fold and the peaks of its branch (:func:`fold_and_peaks`, or
    ``located``, its result when the caller has it; :func:`point_values`)."""
    low, high = res.tongue_edges()
    fold, peaks = located or fold_and_peaks(res.problem, res.branch, res.options)
    return {"pd_low": low, "pd_high": high, **point_values(res.problem, fold, peaks)}


def last_fold(branch):
    """The located fold of largest Omega of ``branch`` (NoSolution when there is none)."""
    folds = [sp for sp in branch.special_points if sp.kind == "fold" and sp.located]
    if not folds:
        raise NoSolution("the frequency-response branch has no located fold")
    return max(folds, key=lambda sp: sp.lam)


#: Row name suffix of each amplitude (fold_w, peak_w, ...).
_AMPLITUDE_ROWS = {
    "w_tip_max": "w",
    "psi_tip_max": "psi",
    "u_tip_max": "u",
    "psi_tip_balance_max": "psi_balance",
}


def fold_and_peaks(problem, branch, options) -> tuple:
    """(fold, peaks): :func:`last_fold` and the located maxima along ``branch`` of the
    amplitudes the problem records (solvers.extrema.Extremum by name, with the
    problem's own ``options``): max |w_tip|, max u_tip, max |psi_tip| and, where the
    problem records it (the modal model's harmonic balance, modal_model.recovery), the
    tip rotation recovered from the moment balance."""
    from solvers.extrema import locate_extrema

    fold = last_fold(branch)
    names = tuple(n for n in _AMPLITUDE_ROWS if n in branch.points[0].record)
    return fold, locate_extrema(problem, branch, options, names=names)


def point_values(problem, fold, peaks: dict) -> dict:
    """fold_Omega, the tip maxima of the fold's orbit (fold_w, ...) and the peak values
    (peak_w, ...; ``peaks`` maps each amplitude to an Extremum or to its value)."""
    at_fold = problem.observable_maxima(fold.x, fold.lam)
    out = {"fold_Omega": float(fold.lam)}
    for name, peak in peaks.items():
        short = _AMPLITUDE_ROWS[name]
        out[f"fold_{short}"] = float(at_fold[name])
        out[f"peak_{short}"] = float(getattr(peak, "value", peak))
    return out


def steady(
    spec: ModelSpec,
    case: Case,
    steps_per_period: int,
    periods: int,
    integrator: str,
    rho_inf: float,
    w_tip0: float,
) -> dict:
    """Maxima of |w_tip|, u_tip and |psi_tip| over the last response period (two forcing
    periods) after ``periods`` forcing periods of time integration, and
    the tip values at the final time tau = periods 2 pi / Omega (a grid point for every
    steps_per_period: they converge at the order of the integrator, which the maxima, being
    insensitive to the phase error, need not show)."""
    from analysis.simulate import SimulationOptions, steady_response

    if integrator == "default":  # Newmark (modal) / generalized-alpha (fem)
        integrator, rho_inf = spec.default_integrator
    options = SimulationOptions(
        periods=periods,
        steps_per_period=steps_per_period,
        integrator=integrator,
        rho_inf=rho_inf,
        w_tip0=w_tip0,
    )
    res = steady_response(spec.build(case), options)
    if not res["success"]:
        raise ConvergenceFailure(f"time integration failed: {res['message']}")
    return {
        "steady_w": res["w_tip_max"],
        "steady_psi": res["psi_tip_max"],
        "steady_u": res["u_tip_max"],
        "end_w": float(res["w_tip"][-1]),
        "end_psi": float(res["psi_tip"][-1]),
        "end_u": float(res["u_tip"][-1]),
    }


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
