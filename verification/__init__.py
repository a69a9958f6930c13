"""Side-by-side verification of the modal and finite-element models: linear analysis,
steady responses, frequency-response curves, convergence studies, studies on a cluster,
the report and the ``beamcheck`` command line.

The entry points are importable from the package; they load on first use, so that
``beamcheck`` (whose ``verification.cli`` sets the BLAS thread count before numpy is
imported) starts without importing every model and solver:

>>> from physics import Case
>>> from verification import ModelSpec, natural_frequencies
>>> round(float(natural_frequencies(ModelSpec("modal", N=6), Case.paper(), 1)[0]), 4)
1.8235
"""
import importlib

#: public name -> the module that defines it
_ENTRY_POINTS = {
    "ModelSpec": "verification.models",
    "initial_state": "verification.models",
    "natural_frequencies": "verification.linear",
    "threshold": "verification.linear",
    "tongue_edges": "verification.linear",
    "SimulationOptions": "verification.simulate",
    "steady_response": "verification.simulate",
    "FrequencyResponse": "verification.frc",
    "frequency_response": "verification.frc",
    "frequency_response_hb": "verification.frc_hb",
    "converge": "verification.convergence",
    "richardson": "verification.convergence",
    "Study": "verification.study",
    "run_study": "verification.study",
    "ResultStore": "verification.store",
    "main": "verification.cli",
}

__all__ = sorted(_ENTRY_POINTS)


def __getattr__(name: str):
    if name not in _ENTRY_POINTS:
        raise AttributeError(f"module 'verification' has no attribute {name!r}")
    return getattr(importlib.import_module(_ENTRY_POINTS[name]), name)


def __dir__():
    return sorted(set(globals()) | set(_ENTRY_POINTS))
