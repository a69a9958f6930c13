"""The frequency-response curve, by any method: the one entry point that every command,
study and report section calls.

The case's excitation chooses the response (``Case.excitation``): a parametric case (the
straight beam a solution: the weight along the axis, axial base motion) has the
period-2 branch of its principal tongue near 2 omega_1; a forced case (a transverse body
acceleration) the period-1 primary resonance near omega_1
(:func:`analysis.frc_primary.frequency_response_primary`). ``method`` "shooting"
continues periodic orbits of the discrete flow with their Floquet multipliers
(:func:`analysis.frc.frequency_response_shooting`); "hb" continues the harmonic-balance
coefficients with Hill's stability (:func:`analysis.frc_hb.frequency_response_hb`). All
return a :class:`~analysis.frc.FrequencyResponse` with the same JSON layout.
"""

from __future__ import annotations

import json
from pathlib import Path

from analysis.frc import BRANCH_OPTIONS, FrequencyResponse, frequency_response_shooting
from analysis.frc_hb import LATERAL_OPTIONS, HBFrequencyResponse, frequency_response_hb
from analysis.frc_primary import (
    HB_OPTIONS,
    PRIMARY_HARMONICS,
    SHOOTING_OPTIONS,
    PrimaryFrequencyResponse,
    frequency_response_primary,
)
from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput
from solvers.linalg import buffers
from solvers.options import ContinuationOptions, ShootingOptions

#: The methods, and the largest number of harmonics a command accepts.
METHODS = ("shooting", "hb")
MAX_HARMONICS = 60
#: Default harmonics of the period-2 parametric branch (of Omega / 2): the FE branch at
#: 0.20 g needs about 30, the modal one 56, where its fold lies within 1e-11 in Omega and
#: 2e-9 in the tip values of shooting's step-converged fold (the tip rotation, with the
#: widest spectrum, needs the most). The forced response's are PRIMARY_HARMONICS (of
#: Omega).
PARAMETRIC_HARMONICS = 30
MODAL_HARMONICS = 56


def default_harmonics(case: Case, model: str | None = None) -> int:
    """PARAMETRIC_HARMONICS (MODAL_HARMONICS for the "modal" ``model``; None, any model:
    :func:`frequency_response`'s default) or, for a forced case, PRIMARY_HARMONICS."""
    if case.excitation != "parametric":
        return PRIMARY_HARMONICS
    return MODAL_HARMONICS if model == "modal" else PARAMETRIC_HARMONICS


def check_method(
    method: str, spec: ModelSpec | None = None, n_harmonics: int | None = None
) -> None:
    """BadInput naming the option unless ``method`` (and ``n_harmonics`` for "hb") is
    allowed for the model ``spec`` describes (shooting: the modal model only)."""
    if method not in METHODS:
        raise BadInput(f"method must be one of {METHODS}, got {method!r}")
    if spec is not None and method not in spec.methods:
        raise BadInput(
            f"method {method} is not available for the {spec.model} model; "
            f"use one of {spec.methods}"
        )
    if (
        method == "hb"
        and n_harmonics is not None
        and (
            isinstance(n_harmonics, bool)
            or not isinstance(n_harmonics, int)
            or not 1 <= n_harmonics <= MAX_HARMONICS
        )
    ):
        raise BadInput(f"harmonics must be an integer in [1, {MAX_HARMONICS}], got {n_harmonics!r}")


def branch_options(method: str, case: Case | None = None) -> ContinuationOptions:
    """The default ContinuationOptions of the branch by ``method``: of the period-2 branch,
    or of the forced response when ``case`` is forced."""
    check_method(method)
    if case is not None and case.excitation == "forced":
        return SHOOTING_OPTIONS if method == "shooting" else HB_OPTIONS
    return BRANCH_OPTIONS if method == "shooting" else LATERAL_OPTIONS


def period_multiple(case: Case, value: int | None = None) -> int:
    """The response period over the forcing period: ``value``, or the problem's own (2
    for a parametric case, 1 for a forced one). BadInput for another value of a
    parametric case (its branch grows out of the tongue's period doublings) or one out
    of [1, 8]."""
    if value is None:
        return 2 if case.excitation == "parametric" else 1
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 8:
        raise BadInput(f"period_multiple must be an integer in [1, 8], got {value!r}")
    if case.excitation == "parametric" and value != 2:
        raise BadInput(
            f"period_multiple of a parametric case must be 2 (its subharmonic "
            f"response), got {value}"
        )
    return value


@buffers.released
def frequency_response(
    system,
    method: str = "shooting",
    *,
    n_harmonics: int | None = None,
    Omega_range: tuple | None = None,
    shooting: ShootingOptions | None = None,
    options: ContinuationOptions | None = None,
    symmetric: bool = True,
    stability: bool = True,
    period: int | None = None,
    to_peaks: bool = False,
    progress=None,
) -> FrequencyResponse:
    """The frequency-response branch of ``system`` by ``method``: the period-2 branch of
    a parametric case, the period-1 primary resonance of a forced one.

    Parameters
    ----------
    system : a MechanicalSystem (ModalBeam, FEBeam; for "hb" an FEBeam built for harmonic
        balance, ``ModelSpec.build(case, harmonic_balance=True)``).
    method : "shooting" or "hb".
    n_harmonics : H of the harmonic balance (ignored by shooting; default
        :func:`default_harmonics`).
    Omega_range : (Omega_min, Omega_max) of the tongue search; default 0.97 to 1.03 times
        2 omega_1. Forced: of the branch, default analysis.frc_primary.PRIMARY_WINDOW
        times omega_1.
    shooting : ShootingOptions (shooting only; default analysis.frc.DEFAULT_SHOOTING).
    options : ContinuationOptions of the branch (default :func:`branch_options`).
    symmetric : harmonic balance in the half-period symmetric subspace (hb, parametric
        only; the forced response is in the full basis).
    stability : Hill's stability of every point (hb only; shooting always has its
        Floquet multipliers).
    period : the response period in forcing periods (:func:`period_multiple`).
    to_peaks : forced only: stop past the peak's fold and the peaks
        (analysis.frc_primary).
    progress : optional callable(BranchPoint) after every point.

    Returns
    -------
    FrequencyResponse : the trivial branch with its tongue edges and the period-2 branch;
        ``success`` when the branch returned to the upper edge. Forced: a
        PrimaryFrequencyResponse, ``success`` when the branch reached Omega_max.

    Examples
    --------
    >>> from physics import Case
    >>> from modal_model import ModalBeam
    >>> frc = frequency_response(ModalBeam(Case.paper(level=0.20), n_modes=2))
    >>> frc.success
    True
    """
    check_method(method, n_harmonics=n_harmonics)
    n_harmonics = default_harmonics(system.params) if n_harmonics is None else n_harmonics
    p = period_multiple(system.params, period)
    if system.params.excitation == "forced":
        return frequency_response_primary(
            system,
            method,
            n_harmonics=n_harmonics,
            p=p,
            Omega_range=Omega_range,
            shooting=shooting,
            options=options,
            stability=stability,
            to_peaks=to_peaks,
            progress=progress,
        )
    if method == "shooting":
        return frequency_response_shooting(
            system, Omega_range, shooting=shooting, options=options, progress=progress
        )
    return frequency_response_hb(
        system,
        n_harmonics=n_harmonics,
        Omega_range=Omega_range,
        options=options,
        symmetric=symmetric,
        stability=stability,
        progress=progress,
    )


def model_response(
    spec: ModelSpec, case: Case, method: str | None = None, **kwargs
) -> FrequencyResponse:
    """:func:`frequency_response` of the model ``spec`` describes at ``case`` (``method``
    default ``spec.default_method``, ``n_harmonics`` default :func:`default_harmonics`
    of the model), the method checked against the model first."""
    method = method or spec.default_method
    if method == "hb" and kwargs.get("n_harmonics") is None:
        kwargs["n_harmonics"] = default_harmonics(case, spec.model)
    check_method(method, spec, kwargs.get("n_harmonics"))
    return frequency_response(spec.build(case, harmonic_balance=method == "hb"), method, **kwargs)


def load_response(directory, system=None) -> FrequencyResponse:
    """The frequency response that ``FrequencyResponse.save`` (``beamcheck frc --out
    DIR``) wrote to ``directory``, of the class of the method that computed it: a
    :class:`~analysis.frc_primary.PrimaryFrequencyResponse` of a forced case, an
    :class:`~analysis.frc_hb.HBFrequencyResponse` (with its problem when ``system``, the
    model it was computed for, is given) or a :class:`~analysis.frc.FrequencyResponse`."""
    meta = json.loads((Path(directory) / "response.json").read_text())["meta"]
    if meta.get("excitation") == "forced":
        return PrimaryFrequencyResponse.load(directory, system)
    if "n_harmonics" in meta:
        return HBFrequencyResponse.load(directory, system)
    return FrequencyResponse.load(directory)


__all__ = [
    "METHODS",
    "MODAL_HARMONICS",
    "PARAMETRIC_HARMONICS",
    "branch_options",
    "check_method",
    "default_harmonics",
    "frequency_response",
    "load_response",
    "model_response",
    "period_multiple",
]
