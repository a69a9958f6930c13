"""What a user computes with one model: linear frequencies and the instability threshold,
time integration of a case, frequency-response curves by any method, continuation in a
case parameter, two-parameter curves (tongue and fold curve) and steady maps.

The entry points load on first use, so that importing the package stays cheap:

>>> from physics import Case
>>> from analysis import ModelSpec, natural_frequencies
>>> round(float(natural_frequencies(ModelSpec("modal", N=6), Case.paper(), 1)[0]), 4)
1.8235
"""

import importlib

#: public name -> the module that defines it
_ENTRY_POINTS = {
    "ModelSpec": "analysis.models",
    "initial_state": "analysis.models",
    "natural_frequencies": "analysis.linear",
    "threshold": "analysis.linear",
    "tongue_edges": "analysis.linear",
    "SimulationOptions": "analysis.simulate",
    "steady_response": "analysis.simulate",
    "FrequencyResponse": "analysis.frc",
    "frequency_response": "analysis.response",
    "model_response": "analysis.response",
    "load_response": "analysis.response",
    "frequency_response_hb": "analysis.frc_hb",
    "frequency_response_shooting": "analysis.frc",
    "parameter_response": "analysis.frc_parameter",
    "tongue": "analysis.curves",
    "fold_curve": "analysis.curves",
    "richardson": "analysis.extrapolation",
    "limit": "analysis.extrapolation",
}

__all__ = sorted(_ENTRY_POINTS)


def __getattr__(name: str):
    if name not in _ENTRY_POINTS:
        raise AttributeError(f"module 'analysis' has no attribute {name!r}")
    return getattr(importlib.import_module(_ENTRY_POINTS[name]), name)


def __dir__():
    return sorted(set(globals()) | set(_ENTRY_POINTS))
