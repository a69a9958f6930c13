"""A two-parameter family R(x; lam, mu) = 0 built from the one-parameter AlgebraicProblems
of a system, each with its own exact derivatives (the input of the bifurcation curves,
solvers.bifurcation_curves.augmented)."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np

from physics.errors import BadInput
from solvers.protocol import with_parameter

#: Problems kept per continued parameter (each keeps its own warm starts and caches).
_PROBLEM_CACHE = 4


class TwoParameterFamily:
    """R(x; lam, mu) = 0 built from one-parameter AlgebraicProblems of a system.

    Parameters
    ----------
    build : callable ``build(system, parameter) -> AlgebraicProblem`` continued in the case
        field ``parameter`` (for example ``lambda s, p: ShootingProblem(s, 2, p)``).
    system : MechanicalSystem whose ``params`` hold ``lam`` and ``mu``; ``with_params``
        sets the parameter that a problem does not continue.
    lam, mu : names of the two case fields (for example "Omega" and "a_x").

    The problem continued in lam (at fixed mu) gives R, R_x and R_lam; the one continued
    in mu (at fixed lam) gives R_mu, both with the problems' own exact derivatives. A new
    value of the fixed parameter makes a new problem, from the last one through its
    ``with_system(system)`` when it has one (shooting: keeps the warm starts).
    """

    def __init__(self, build, system, lam: str, mu: str):
        if lam == mu:
            raise BadInput(f"the two parameters must differ, got lam = mu = {lam!r}")
        for name in (lam, mu):
            if not hasattr(system.params, name):
                raise BadInput(f"parameter must be a field of the system's params, got {name!r}")
        self.build, self.system, self.lam, self.mu = build, system, lam, mu
        # the problems continued in each parameter, by the other parameter's value
        self._problems: dict[str, OrderedDict[float, Any]] = {
            lam: OrderedDict(),
            mu: OrderedDict(),
        }
        self.n_unknowns = int(self.problem(lam, getattr(system.params, mu)).n_unknowns)

    def problem(self, parameter: str, other: float):
        """The problem continued in ``parameter`` with the other parameter = ``other``."""
        cache = self._problems[parameter]
        key = float(other)
        if key not in cache:
            fixed = self.mu if parameter == self.lam else self.lam
            system = with_parameter(self.system, fixed, key)
            last = next(reversed(cache.values()), None)
            cache[key] = (
                last.with_system(system)
                if last is not None and hasattr(last, "with_system")
                else self.build(system, parameter)
            )
            if len(cache) > _PROBLEM_CACHE:
                cache.popitem(last=False)
        cache.move_to_end(key)
        return cache[key]

    def residual(self, x, lam: float, mu: float) -> np.ndarray:
        return np.asarray(self.problem(self.lam, mu).residual(x, lam), dtype=float)

    @property
    def eliminable(self):
        """Unknowns the problems hold in a diagonal block of R_x (the resultants of the
        mixed FE form; solvers.linalg condenses them), or None."""
        return getattr(
            self.problem(self.lam, getattr(self.system.params, self.mu)), "eliminable", None
        )

    def jacobian(self, x, lam: float, mu: float, with_mu: bool = True):
        """(R_x as the problem gives it, dense or sparse; R_lam; R_mu or None). R_mu from
        the mu-problem's ``parameter_derivative`` when it has one (no Jacobian)."""
        R_x, R_lam = self.problem(self.lam, mu).jacobian(x, lam)
        R_mu = None
        if with_mu:
            other = self.problem(self.mu, lam)
            R_mu = (
                other.parameter_derivative(x, mu)
                if hasattr(other, "parameter_derivative")
                else other.jacobian(x, mu)[1]
            )
        return R_x, np.asarray(R_lam, dtype=float), R_mu

    def record(self, x, lam: float, mu: float) -> dict:
        return self.problem(self.lam, mu).record(x, lam)


__all__ = ["TwoParameterFamily"]
