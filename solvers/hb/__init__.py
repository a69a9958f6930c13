"""Harmonic balance of any MechanicalSystem: periodic orbits as the Fourier coefficients
of an AlgebraicProblem, with exact Jacobian and Hill stability.

The package is cut along its seams:

- :mod:`solvers.hb.basis`: the Fourier basis (Eqs. HB1, HB2), its number of samples and
  the Galerkin product tables of alternating frequency-time;
- :mod:`solvers.hb.sampling`: the system's residual and tangents at the sample phases;
- :mod:`solvers.hb.subspace`: the coefficients kept (half-period symmetry HB5, harmonics
  per DOF, algebraic DOFs);
- :mod:`solvers.hb.assembly`: the exact Jacobian (HB3) and Hill's matrices on those
  subspaces, the algebraic DOFs condensed out of Hill's problem (HB6);
- :mod:`solvers.hb.problem`: :class:`HarmonicBalanceProblem` (HB4: dR/dOmega);
- :mod:`solvers.hb.newton`: Newton's method at a fixed parameter;
- :mod:`solvers.hb.maxima`: the maxima of the system's observables over an orbit, and
  along a branch continued without them;
- :mod:`solvers.hb.stability`: Hill's stability scheduled along a finished branch
  (Hill's method itself is solvers.hill).
"""

from solvers.hb.basis import FourierBasis, default_n_samples, harmonic_tail
from solvers.hb.maxima import fill_maxima
from solvers.hb.newton import HBSolution
from solvers.hb.problem import HarmonicBalanceProblem
from solvers.hb.stability import (
    STABILITY_KEYS,
    fill_stability,
    needs_bisection,
    special_point_stability,
)

__all__ = [
    "FourierBasis",
    "HBSolution",
    "HarmonicBalanceProblem",
    "STABILITY_KEYS",
    "default_n_samples",
    "fill_maxima",
    "fill_stability",
    "harmonic_tail",
    "needs_bisection",
    "special_point_stability",
]
