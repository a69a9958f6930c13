"""A Stuart-Landau-type oscillator in mechanical form, with closed-form orbit and Floquet
multipliers (a test system, not from the paper).

    a + omega^2 q - 2 (r - rho^2) v = 0,      rho^2 = q^2 + (v / omega)^2.

Along solutions d(rho^2)/dtau = 4 (r - rho^2) (v / omega)^2, so rho^2 = r is invariant and
attracting for r > 0: the limit cycle q = sqrt(r) cos(omega tau), period T = 2 pi / omega.
Its multipliers are exactly 1 (the phase of an autonomous system) and, by Liouville's
formula det Phi = exp(int_0^T tr A dtau) with tr A = d a / d v = -4 (v / omega)^2 on the
cycle, exp(-4 r T / 2) = exp(-2 r T): the Floquet exponents are 0 and -2 r, as for the
Stuart-Landau equation z' = (r + i omega) z - |z|^2 z. The trivial solution q = 0 has the
exponents r +- i sqrt(omega^2 - r^2) (a + omega^2 q - 2 r v = 0).

The system is autonomous; ``Omega`` only names the period 2 pi / Omega that shooting uses
(set Omega = omega for the cycle).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from tests.reference.oscillators import TipObservables


@dataclass(frozen=True)
class StuartLandauParams:
    omega: float = 1.3
    r: float = 0.25
    Omega: float = 1.3


class StuartLandau(TipObservables):
    """1-DOF MechanicalSystem with an exactly known limit cycle (see module docstring)."""

    n_dof = 1

    def __init__(self, params: StuartLandauParams | None = None, **kw):
        self.params = dataclasses.replace(params or StuartLandauParams(), **kw)

    def with_params(self, **changes) -> "StuartLandau":
        return StuartLandau(self.params, **changes)

    @property
    def forcing_period(self) -> float:
        return 2.0 * math.pi / self.params.Omega

    def residual(self, q, v, a, tau):
        p = self.params
        rho2 = q[0] ** 2 + (v[0] / p.omega) ** 2
        return np.array([a[0] + p.omega**2 * q[0] - 2.0 * (p.r - rho2) * v[0]])

    def jacobians(self, q, v, a, tau):
        p = self.params
        rho2 = q[0] ** 2 + (v[0] / p.omega) ** 2
        K = np.array([[p.omega**2 + 4.0 * q[0] * v[0]]])
        C = np.array([[-2.0 * (p.r - rho2) + 4.0 * v[0] ** 2 / p.omega**2]])
        return K, C, np.eye(1)

    def centreline(self, q, n_points=2):
        return np.linspace(0, 1, n_points), np.zeros(n_points)

    # --- closed forms -----------------------------------------------------------------
    def cycle_state(self, tau: float = 0.0) -> np.ndarray:
        """(q, v) on the limit cycle at tau (phase 0 at tau = 0)."""
        p = self.params
        amp = math.sqrt(p.r)
        return np.array([amp * math.cos(p.omega * tau), -amp * p.omega * math.sin(p.omega * tau)])

    def cycle_multipliers(self, periods: int = 1) -> np.ndarray:
        """(1, exp(-2 r T)) over ``periods`` periods T = 2 pi / omega."""
        T = periods * 2.0 * math.pi / self.params.omega
        return np.array([1.0, math.exp(-2.0 * self.params.r * T)])

    def trivial_exponents(self) -> np.ndarray:
        p = self.params
        nu = math.sqrt(p.omega**2 - p.r**2)
        return np.array([p.r + 1j * nu, p.r - 1j * nu])
