"""Pseudo-arclength continuation of R(x, lam) = 0 with fold, branch-point, period-doubling
and Neimark-Sacker location and branch switching.

The engine sees only an AlgebraicProblem (solvers.protocol), in scaled unknowns
z = (x / x_scale, lam / lam_scale), and every tuning knob in a frozen
:class:`~solvers.options.ContinuationOptions`. It is cut by concern (as BifurcationKit's
Palc, Tangents, Predictor, events and BranchSwitching):

- :mod:`solvers.continuation.corrector`: Newton and chord updates on the bordered system
  (Keller 1977, Eq. C2), the scaling, :func:`correct_at` and :func:`correct_along`;
  :class:`Corrector` is the interface for callers that correct points of a branch
  themselves (solvers.extrema);
- :mod:`solvers.continuation.tangent`: the unit tangent and the branch-point test, by
  factorisation or refined by GMRES from the corrector's factorisation;
- :mod:`solvers.continuation.stepping`: the predictor (Eq. C1) and the step control of a
  run, :func:`continuation`;
- :mod:`solvers.continuation.events`: the test functions, the detection of their sign
  changes and their location by Brent's method;
- :mod:`solvers.continuation.switching`: the start of a new branch at a period doubling
  or a branch point.
"""

from solvers.continuation.corrector import (
    Corrector,
    CorrectorFailure,
    correct_along,
    correct_at,
    unknown_scale,
)
from solvers.continuation.stepping import continuation
from solvers.continuation.switching import switch_at_branch_point, switch_at_period_doubling

__all__ = [
    "Corrector",
    "CorrectorFailure",
    "continuation",
    "correct_along",
    "correct_at",
    "switch_at_branch_point",
    "switch_at_period_doubling",
    "unknown_scale",
]
