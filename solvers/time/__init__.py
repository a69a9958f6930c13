"""Time integration of a MechanicalSystem: Newmark, generalized-alpha, DOP853.

``integrate`` is the single entry point; the schemes live in their own modules.
"""

from solvers.time.generalized_alpha import ORDER
from solvers.time.integrate import TimeOptions, integrate

__all__ = ["ORDER", "TimeOptions", "integrate"]
