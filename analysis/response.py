"""The frequency-response curve of the parametric resonance, by any method: the one entry
point that every command, study and report section calls.

``method`` "shooting" continues periodic orbits of the discrete flow with their Floquet
multipliers (:func:`analysis.frc.frequency_response_shooting`); "hb" continues the
harmonic-balance coefficients with Hill's stability
(:func:`analysis.frc_hb.frequency_response_hb`). Both return a
:class:`~analysis.frc.FrequencyResponse` with the same JSON layout.
"""
from __future__ import annotations

import json
from pathlib import Path

from analysis.frc import BRANCH_OPTIONS, FrequencyResponse, frequency_response_shooting
from analysis.frc_hb import LATERAL_OPTIONS, HBFrequencyResponse, frequency_response_hb
from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput
from solvers.options import ContinuationOptions, ShootingOptions

#: The methods, and the largest number of harmonics a command accepts.
METHODS = ("shooting", "hb")
MAX_HARMONICS = 60


def check_method(method: str, spec: ModelSpec | None = None,
                 n_harmonics: int | None = None) -> None:
    """BadInput naming the option unless ``method`` (and ``n_harmonics`` for "hb") is
    allowed for the model ``spec`` describes (shooting: the modal model only)."""
    if method not in METHODS:
        raise BadInput(f"method must be one of {METHODS}, got {method!r}")
    if spec is not None and method not in spec.methods:
        raise BadInput(f"method {method} is not available for the {spec.model} model; "
                       f"use one of {spec.methods}")
    if method == "hb" and n_harmonics is not None and (
            isinstance(n_harmonics, bool) or not isinstance(n_harmonics, int)
            or not 1 <= n_harmonics <= MAX_HARMONICS):
        raise BadInput(f"harmonics must be an integer in [1, {MAX_HARMONICS}], got "
                       f"{n_harmonics!r}")


def branch_options(method: str) -> ContinuationOptions:
    """The default ContinuationOptions of the period-2 branch by ``method``."""
    check_method(method)
    return BRANCH_OPTIONS if method == "shooting" else LATERAL_OPTIONS


def frequency_response(system, method: str = "shooting", *, n_harmonics: int = 30,
                       Omega_range: tuple | None = None,
                       shooting: ShootingOptions | None = None,
                       options: ContinuationOptions | None = None, symmetric: bool = True,
                       stability: bool = True, progress=None) -> FrequencyResponse:
    """The period-2 frequency-response branch of ``system`` by ``method``.

    Parameters
    ----------
    system : a MechanicalSystem (ModalBeam, FEBeam; for "hb" an FEBeam built for harmonic
        balance, ``ModelSpec.build(case, harmonic_balance=True)``).
    method : "shooting" or "hb".
    n_harmonics : H of the harmonic balance (ignored by shooting).
    Omega_range : (Omega_min, Omega_max) of the tongue search; default 0.97 to 1.03 times
        2 omega_1.
    shooting : ShootingOptions (shooting only; default analysis.frc.DEFAULT_SHOOTING).
    options : ContinuationOptions of the period-2 branch (default :func:`branch_options`).
    symmetric : harmonic balance in the half-period symmetric subspace (hb only).
    stability : Hill's stability of every point (hb only; shooting always has its
        Floquet multipliers).
    progress : optional callable(BranchPoint) after every point.

    Returns
    -------
    FrequencyResponse : the trivial branch with its tongue edges and the period-2 branch;
        ``success`` when the branch returned to the upper edge.

    Examples
    --------
    >>> from physics import Case
    >>> from modal_model import ModalBeam
    >>> frc = frequency_response(ModalBeam(Case.paper(level=0.20), n_modes=2))
    >>> frc.success
    True
    """
    check_method(method, n_harmonics=n_harmonics)
    if method == "shooting":
        return frequency_response_shooting(system, Omega_range, shooting=shooting,
                                           options=options, progress=progress)
    return frequency_response_hb(system, n_harmonics=n_harmonics, Omega_range=Omega_range,
                                 options=options, symmetric=symmetric, stability=stability,
                                 progress=progress)


def model_response(spec: ModelSpec, case: Case, method: str | None = None,
                   **kwargs) -> FrequencyResponse:
    """:func:`frequency_response` of the model ``spec`` describes at ``case`` (``method``
    default ``spec.default_method``), the method checked against the model first."""
    method = method or spec.default_method
    check_method(method, spec, kwargs.get("n_harmonics"))
    return frequency_response(spec.build(case, harmonic_balance=method == "hb"), method,
                              **kwargs)


def load_response(directory, system=None) -> FrequencyResponse:
    """The frequency response that ``FrequencyResponse.save`` (``beamcheck frc --out
    DIR``) wrote to ``directory``, of the class of the method that computed it: an
    :class:`~analysis.frc_hb.HBFrequencyResponse` (with its problem when ``system``, the
    model it was computed for, is given) or a :class:`~analysis.frc.FrequencyResponse`."""
    meta = json.loads((Path(directory) / "response.json").read_text())["meta"]
    if "n_harmonics" in meta:
        return HBFrequencyResponse.load(directory, system)
    return FrequencyResponse.load(directory)


__all__ = ["METHODS", "branch_options", "check_method", "frequency_response",
           "load_response", "model_response"]
