"""The physical case shared by both models: the paper's Table 1 SI data, the
dimensionless groups of Eq. (9) and the frozen, validated :class:`Case`.

It imports neither model, so ``fem``, ``modal_model``, ``solvers`` and ``verification``
may all depend on it.
"""
from physics.case import SQRT2, Case, SIData

__all__ = ["Case", "SIData", "SQRT2"]
