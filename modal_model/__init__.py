"""Rotation-based geometrically exact modal Galerkin model (paper Section 2, Eqs. 1-11).

>>> from physics import Case
>>> from modal_model import ModalBeam
>>> beam = ModalBeam(Case.paper(level=0.20), n_modes=6)
>>> round(float(beam.natural_frequencies()[0]), 4)
1.8235
"""

from modal_model.model import ModalBeam

__all__ = ["ModalBeam"]
