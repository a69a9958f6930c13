"""Rotation-based geometrically exact modal Galerkin model (paper Section 2, Eqs. 1-11)."""
