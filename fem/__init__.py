"""2-D geometrically exact finite-element beam : Simo-Reissner and
corotational elements, statics, modes, initial states, export and rendering (fem.io, lazy
imports).

>>> from physics import Case
>>> from fem import FEBeam, natural_frequencies
>>> beam = FEBeam(Case.paper(), n_el=16, element="reissner")
>>> round(float(natural_frequencies(beam, n_modes=1)[0]), 3)
1.823
"""

from fem.model import BatchJacobians, FEBeam
from fem.modes import natural_frequencies, natural_modes, tip_mass_frequencies
from fem.states import initial_state
from fem.statics import static_equilibrium

__all__ = [
    "BatchJacobians",
    "FEBeam",
    "initial_state",
    "natural_frequencies",
    "natural_modes",
    "static_equilibrium",
    "tip_mass_frequencies",
]
