"""AUTO-07p, the tool of the source paper, as an independent solver of the modal model.

The model of a :class:`~modal_model.model.ModalBeam` is written as an AUTO-07p equations
file (Fortran, its basis and quadrature as data, exact derivatives), with the constants
of two runs and a driver for AUTO's Python CLUI (:mod:`analysis.auto07p.export`); AUTO is
found, the equations built and the driver run in a work directory
(:mod:`analysis.auto07p.run`); its output is read back (:mod:`analysis.auto07p.read`)
into beamcheck's FrequencyResponse (:mod:`analysis.auto07p.response`):

>>> from physics import Case
>>> from modal_model import ModalBeam
>>> from analysis.auto07p import frequency_response_auto
>>> frc = frequency_response_auto(ModalBeam(Case.paper(level=0.20), n_modes=4))  # doctest: +SKIP
>>> frc.tongue_edges()  # doctest: +SKIP
(3.623549..., 3.671145...)
"""

from analysis.auto07p.export import AutoOptions, export
from analysis.auto07p.response import frequency_response_auto
from analysis.auto07p.run import AutoNotFound, auto_missing, find_auto

__all__ = [
    "AutoNotFound",
    "AutoOptions",
    "auto_missing",
    "export",
    "find_auto",
    "frequency_response_auto",
]
