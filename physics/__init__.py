"""The physical case shared by both models: the paper's Table 1 SI data, the
dimensionless groups of Eq. (9) and the frozen, validated :class:`Case`.

It imports neither model, so ``fem``, ``modal_model``, ``solvers`` and ``verification``
may all depend on it.
"""

from physics.case import PAPER_SYMBOLS, SQRT2, Case, SIData, field_name

__all__ = ["Case", "PAPER_SYMBOLS", "SIData", "SQRT2", "field_name"]
