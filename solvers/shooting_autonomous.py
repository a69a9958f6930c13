"""Free periodic orbits of a conservative autonomous system by shooting, the frequency an
unknown (solvers.autonomous: the phase condition A1 and the unfolding A2).

With the unknowns y = (q0, v0, eps) and lam = Omega (the orbit's frequency, T = 2 pi /
Omega), the equations are

    phi_T(q0, v0; eps) - (q0, v0) = 0,     c . v0 = 0,                       # Eq. (AS)

phi_T the discrete flow of n fixed Gauss-Legendre steps of the unfolded system (A2)
(solvers.shooting, whose step sensitivities give dphi/d(q0, v0) = Phi, dphi/dOmega through
the step size and dphi/deps through the stage Newton matrix, all exact). The symplectic
Gauss-Legendre flow keeps a modified energy of the undamped system to exponentially small
error (Hairer, Lubich & Wanner, Geometric Numerical Integration, Sect. IX.8), so its
periodic orbits form families as the exact ones do, and the unfolding regularises the
discrete problem as it does the continuous one.
"""

from __future__ import annotations

import math

import numpy as np

from solvers.autonomous import (
    UnfoldedSystem,
    check_direction,
    conservative_reference,
    conservative_stability,
    orbit_energy,
    split_unknowns,
    unfolding_damping,
)
from solvers.floquet import multipliers
from solvers.linalg import bordered_matrix
from solvers.options import ShootingOptions
from solvers.protocol import with_parameter
from solvers.shooting import ShootingProblem


class AutonomousShootingProblem:
    """Free periodic orbits of a conservative autonomous MechanicalSystem as an
    AlgebraicProblem R(y, Omega) = 0 (Eq. AS), y = (q0, v0, eps).

    Parameters
    ----------
    system : MechanicalSystem without forcing or damping (solvers.autonomous
        check_conservative); its ``params.Omega`` sets the period of the shooting, and
        is what ``with_params(Omega=...)`` changes.
    phase_direction : c (n_dof,) of the phase condition c . v(0) = 0 (Eq. A1).
    damping : D of the unfolding (Eq. A2), default dr/da at ``reference`` at rest.
    reference : the state (n_dof,) the checks and D are evaluated at (the equilibrium;
        default zeros).
    options : ShootingOptions (steps per period of the orbit, stages, tolerances).

    ``record`` holds Omega, the period, eps, the maxima of the observables, the energy
    and its drift over the step points (the conservation error of the discrete orbit),
    and the multipliers with their conservative classification
    (solvers.autonomous.conservative_stability).
    """

    parameter = "Omega"

    def __init__(
        self,
        system,
        phase_direction,
        damping=None,
        reference=None,
        options: ShootingOptions | None = None,
        **kw,
    ):
        n = int(system.n_dof)
        reference = conservative_reference(system, reference)
        self.system = system
        self.n_dof = n
        self.n_unknowns = 2 * n + 1
        self.phase_direction = check_direction("phase_direction", phase_direction, n)
        self.damping = unfolding_damping(system, reference) if damping is None else damping
        self._base = ShootingProblem(
            system,
            p=1,
            parameter="Omega",
            options=options or ShootingOptions(**kw),
            sensitivities=(self._dr_deps,),
        )
        self.options = self._base.options
        self._inner = (0.0, self._base)

    def _dr_deps(self, Q, V, A, tau) -> np.ndarray:
        """d/deps of the unfolded residual (A2): D v."""
        return self.damping @ V

    def shooting(self, eps: float) -> ShootingProblem:
        """The shooting problem of the unfolded system at eps (the last one kept; it
        shares the warm starts of the others)."""
        eps = float(eps)
        if self._inner[0] != eps:
            system = self.system if eps == 0.0 else UnfoldedSystem(self.system, self.damping, eps)
            self._inner = (eps, self._base.with_system(system))
        return self._inner[1]

    def _split(self, y):
        return split_unknowns(y, self.n_unknowns)

    def period(self, Omega: float) -> float:
        return 2.0 * math.pi / float(Omega)

    # --- AlgebraicProblem -------------------------------------------------------------
    def residual(self, y, Omega: float) -> np.ndarray:
        """(phi_T(x; eps) - x, c . v0), shape (2 n_dof + 1,)."""
        x, eps = self._split(y)
        periodic = self.shooting(eps).residual(x, Omega)
        return np.append(periodic, self.phase_direction @ x[self.n_dof :])

    def jacobian(self, y, Omega: float):
        """([[Phi - I, dphi/deps], [(0, c), 0]], (dphi/dOmega, 0)), exact."""
        x, eps = self._split(y)
        problem = self.shooting(eps)
        J, dR_dOmega = problem.jacobian(x, Omega)
        d_eps = problem.parameter_sensitivities(x, Omega)[:, 0]
        row = np.concatenate([np.zeros(self.n_dof), self.phase_direction, [0.0]])
        return bordered_matrix(J, d_eps, row), np.append(dR_dOmega, 0.0)

    def record(self, y, Omega: float) -> dict:
        """The shooting record (solvers.shooting) of the orbit with eps, the energy and
        its drift, and the conservative stability in place of the forced one."""
        x, eps = self._split(y)
        problem = self.shooting(eps)
        out = problem.record(x, Omega)
        out["eps"] = eps
        out.update(
            conservative_stability(out["multipliers"], out["period"], self.options.stability_tol)
        )
        out.update(orbit_energy(self.system, out["orbit_q"], out["orbit_v"]))
        return out

    # --- the orbit --------------------------------------------------------------------
    @property
    def observable_keys(self) -> tuple:
        return self._base.observable_keys

    def observable_maxima(self, y, Omega: float) -> dict:
        """The maxima of the observables over the discrete orbit (solvers.shooting)."""
        x, eps = self._split(y)
        return self.shooting(eps).observable_maxima(x, Omega)

    def orbit(self, y, Omega: float):
        """The solvers.results.PeriodicOrbit through y."""
        x, eps = self._split(y)
        return self.shooting(eps).orbit(x, Omega)

    def system_at(self, Omega: float):
        """The conservative system at frequency Omega (only the period changes)."""
        return with_parameter(self.system, "Omega", Omega)

    def guess(self, q0, v0) -> np.ndarray:
        """Unknowns y of a start state (q0, v0), eps = 0."""
        return np.concatenate([np.asarray(q0, dtype=float), np.asarray(v0, dtype=float), [0.0]])


class FlowStability:
    """Floquet multipliers of a periodic orbit of a conservative system from the monodromy
    of one period of the discrete flow started on it (solvers.shooting), classified by
    solvers.autonomous.conservative_stability.

    For an orbit found otherwise (harmonic balance): Hill's method resolves only the
    exponents whose eigenvectors the H harmonics of the orbit frequency can carry, and the
    modes of a conservative model above H Omega, undamped, come out as spurious real
    pairs; the flow has no such limit. Its multipliers are those of the orbit to the
    orbit's own error (a Jordan block: the trivial pair to about its square root).

    Parameters
    ----------
    system : the conservative autonomous MechanicalSystem to integrate.
    options : ShootingOptions of the flow (steps per period, stages).
    """

    def __init__(self, system, options: ShootingOptions | None = None):
        self.flow = ShootingProblem(system, p=1, parameter="Omega", options=options)

    def record(self, q0, v0, Omega: float) -> dict:
        """The conservative stability of the orbit through (q0, v0) of frequency Omega."""
        x = np.concatenate([np.asarray(q0, dtype=float), np.asarray(v0, dtype=float)])
        mu = multipliers(self.flow.monodromy(x, Omega))
        return conservative_stability(mu, 2.0 * math.pi / Omega, self.flow.options.stability_tol)


__all__ = ["AutonomousShootingProblem", "FlowStability"]
