"""2-D geometrically exact finite-element beam (SPEC section 4): Simo-Reissner and
corotational elements, statics, modes, export and rendering (fem.io, lazy imports)."""
from fem.model import BatchJacobians, FEBeam
from fem.modes import natural_frequencies, natural_modes, tip_mass_frequencies

__all__ = ["BatchJacobians", "FEBeam", "natural_frequencies", "natural_modes",
           "tip_mass_frequencies"]
