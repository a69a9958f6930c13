"""Two-parameter continuation of folds, period doublings and branch points by a minimally
augmented (bordered) system (Govaerts 2000; the method of MatCont and BifurcationKit).

- :mod:`solvers.bifurcation_curves.family`: :class:`TwoParameterFamily`, R(x; lam, mu)
  from the one-parameter problems of a system;
- :mod:`solvers.bifurcation_curves.augmented`: :class:`SingularityCurve`, the bordered
  system (Eqs. MA1-MA4) of a fold, PD or BP curve as an AlgebraicProblem;
- :mod:`solvers.bifurcation_curves.curve`: :func:`continue_curve` (both directions, the
  extrema of mu and the cusps), :class:`BifurcationCurve`, :func:`points_at`.
"""

from solvers.bifurcation_curves.augmented import CURVE_KINDS, SingularityCurve
from solvers.bifurcation_curves.curve import BifurcationCurve, continue_curve, points_at
from solvers.bifurcation_curves.family import TwoParameterFamily

__all__ = [
    "BifurcationCurve",
    "CURVE_KINDS",
    "SingularityCurve",
    "TwoParameterFamily",
    "continue_curve",
    "points_at",
]
