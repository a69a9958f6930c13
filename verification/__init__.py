"""What compares: the converged cross-check of the two models (limits, error bars,
verdicts), convergence studies, the quantity registry, studies on a cluster and their
result store; above it the report (``verification.report``) and the ``beamcheck``
command line (``verification.cli``).

The entry points load on first use, so that ``beamcheck`` (whose ``verification.cli``
sets the BLAS thread count before numpy is imported) starts without importing every model
and solver. The analyses of one model live in :mod:`analysis`; their old names here
still work for one version, with a DeprecationWarning.

>>> from physics import Case
>>> from verification import Study
>>> len(Study.from_dict({"name": "demo", "quantities": ["omega1"], "models": ["modal"],
...                  "resolution": {"N": [4, 6]}}).points())
2
"""

import importlib
import warnings

#: public name -> the module that defines it
_ENTRY_POINTS = {
    "converge": "verification.convergence",
    "ConvergenceResult": "verification.convergence",
    "CrosscheckResult": "verification.crosscheck",
    "crosscheck": "verification.crosscheck",
    "Study": "verification.study",
    "run_study": "verification.study",
    "ResultStore": "verification.store",
    "main": "verification.cli",
}
#: names that moved to the analysis layer: still importable from here, with a warning
_MOVED = (
    "ModelSpec",
    "initial_state",
    "natural_frequencies",
    "threshold",
    "tongue_edges",
    "SimulationOptions",
    "steady_response",
    "FrequencyResponse",
    "frequency_response",
    "frequency_response_hb",
    "richardson",
)

__all__ = sorted(_ENTRY_POINTS)


def __getattr__(name: str):
    if name in _MOVED:
        warnings.warn(
            f"verification.{name} is deprecated and will be removed in 0.3; "
            f"import it from analysis (from analysis import {name})",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module("analysis"), name)
    if name not in _ENTRY_POINTS:
        raise AttributeError(f"module 'verification' has no attribute {name!r}")
    module = importlib.import_module(_ENTRY_POINTS[name])
    return module if module.__name__.endswith(name) else getattr(module, name)


def __dir__():
    return sorted(set(globals()) | set(_ENTRY_POINTS))
