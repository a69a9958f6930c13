"""Harmonic-balance frequency responses computed once per inputs and kept on disk.

The cross-check's FE points and the report's FE sections need the same branches (the
default mesh at 0.20 g is both the report's FE curve and the finest mesh of its
cross-check): :func:`stored_response` computes a branch the first time its inputs are
asked for, without Hill's stability (no cross-check value depends on it), saves it
(npz arrays and JSON, verification.store's directory layout) and loads it every later
time; a caller that draws stability adds it to the loaded branch
(:func:`analysis.frc_hb.add_stability`), which gives what the driver would have.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from analysis.frc_hb import HBFrequencyResponse
from analysis.models import ModelSpec
from analysis.response import model_response
from physics.case import Case
from solvers.results import to_jsonable
from verification.quantities import case_dict
from verification.study.declaration import input_hash

log = logging.getLogger(__name__)

#: Bumped when the stored layout or the computation changes (part of every key).
REVISION = 1


def response_inputs(spec: ModelSpec, case: Case, n_harmonics: int) -> dict:
    """What a stored response depends on."""
    return {
        "model": spec.to_dict(),
        "case": case_dict(case, ("Omega",)),
        "method": "hb",
        "n_harmonics": n_harmonics,
        "revision": REVISION,
    }


def response_key(spec: ModelSpec, case: Case, n_harmonics: int) -> str:
    return input_hash(response_inputs(spec, case, n_harmonics))


def stored_response(
    spec: ModelSpec, case: Case, n_harmonics: int, root: str | Path | None
) -> HBFrequencyResponse:
    """The harmonic-balance frequency response of ``spec`` at ``case`` with
    ``n_harmonics`` (analysis.response.model_response, ``stability=False``), from
    ``root/responses/<key>`` when saved there, else computed and saved (a failed one is
    returned, not saved; ``root`` None: computed, not saved)."""
    if root is None:
        return model_response(spec, case, "hb", n_harmonics=n_harmonics, stability=False)
    inputs = response_inputs(spec, case, n_harmonics)
    directory = Path(root) / "responses" / input_hash(inputs)
    system = spec.build(case, harmonic_balance=True)
    marker = directory / "inputs.json"
    if marker.exists() and json.loads(marker.read_text()) == to_jsonable(inputs):
        log.info("%s at %s: read from %s", spec.label(), case_dict(case, ()), directory)
        return HBFrequencyResponse.load(directory, system)
    res = model_response(spec, case, "hb", n_harmonics=n_harmonics, stability=False)
    if res.success:
        res.save(directory)
        marker.write_text(json.dumps(to_jsonable(inputs), indent=1))
    return res


__all__ = ["REVISION", "response_inputs", "response_key", "stored_response"]
