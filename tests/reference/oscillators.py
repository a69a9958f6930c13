"""Small analytic MechanicalSystems for solver tests.

DuffingMathieu (Eq. numbers refer to nothing in the paper; this is a test system):

    a + 2 zeta omega0 v + omega0^2 (1 - delta sin(Omega tau)) q + alpha q^3 - F cos(Omega tau) = 0

delta = 0 gives the forced Duffing oscillator; alpha = F = 0 the damped Mathieu equation.
Mathieu2DOF: two linearly coupled damped Mathieu oscillators (a linear periodic system).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from solvers.observables import Observable


class TipObservables:
    """The beam models' observables (solvers.observables) for a test system whose first
    coordinate plays the tip deflection (``tip`` gives the shortening and the rotation as
    zeros): its periodic-orbit records carry the beam's keys (w_tip_max, ...)."""

    observables = (
        Observable("w_tip", magnitude=True),
        Observable("psi_tip", magnitude=True),
        Observable("u_tip"),
    )

    def tip(self, q):
        q = np.asarray(q)
        return np.zeros_like(q[0]), q[0], np.zeros_like(q[0])

    def observe(self, q):
        u, w, psi = self.tip(q)
        return np.array([w, psi, u])


@dataclass(frozen=True)
class DuffingParams:
    omega0: float = 1.0
    zeta: float = 0.02
    delta: float = 0.0
    alpha: float = 0.0
    F: float = 0.0
    Omega: float = 2.0


class DuffingMathieu(TipObservables):
    """1-DOF Duffing-Mathieu oscillator implementing solvers.protocol.MechanicalSystem."""

    n_dof = 1

    def __init__(self, params: DuffingParams | None = None, **kw):
        self.params = dataclasses.replace(params or DuffingParams(), **kw)

    def with_params(self, **changes) -> "DuffingMathieu":
        return DuffingMathieu(self.params, **changes)

    @property
    def forcing_period(self) -> float:
        return 2.0 * math.pi / self.params.Omega

    def _stiffness(self, tau):
        p = self.params
        return p.omega0**2 * (1.0 - p.delta * math.sin(p.Omega * tau))

    def residual(self, q, v, a, tau):
        p = self.params
        return (
            a
            + 2 * p.zeta * p.omega0 * v
            + self._stiffness(tau) * q
            + p.alpha * q**3
            - p.F * math.cos(p.Omega * tau)
        )

    def jacobians(self, q, v, a, tau):
        p = self.params
        K = np.array([[self._stiffness(tau) + 3 * p.alpha * q[0] ** 2]])
        return K, np.array([[2 * p.zeta * p.omega0]]), np.eye(1)

    def centreline(self, q, n_points=2):
        return np.linspace(0, 1, n_points), np.zeros(n_points)

    def energy(self, q, v, tau=0.0):
        p = self.params
        return 0.5 * v[0] ** 2 + 0.5 * p.omega0**2 * q[0] ** 2 + 0.25 * p.alpha * q[0] ** 4


@dataclass(frozen=True)
class Mathieu2Params:
    omega: tuple = (1.0, 2.3)
    zeta: float = 0.01
    delta: float = 0.2
    coupling: float = 0.3
    Omega: float = 2.0


class Mathieu2DOF(TipObservables):
    """M a + C v + K(tau) q = 0 with K(tau) = K0 (1 - delta sin Omega tau) + coupling."""

    n_dof = 2

    def __init__(self, params: Mathieu2Params | None = None, **kw):
        self.params = dataclasses.replace(params or Mathieu2Params(), **kw)

    def with_params(self, **changes) -> "Mathieu2DOF":
        return Mathieu2DOF(self.params, **changes)

    @property
    def forcing_period(self) -> float:
        return 2.0 * math.pi / self.params.Omega

    def matrices(self, tau):
        p = self.params
        w = np.asarray(p.omega, dtype=float)
        K = np.diag(w**2) * (1.0 - p.delta * math.sin(p.Omega * tau))
        K = K + p.coupling * np.array([[0.0, 1.0], [1.0, 0.0]])
        return np.eye(2), np.diag(2 * p.zeta * w), K

    def residual(self, q, v, a, tau):
        M, C, K = self.matrices(tau)
        return M @ a + C @ v + K @ q

    def jacobians(self, q, v, a, tau):
        M, C, K = self.matrices(tau)
        return K, C, M

    def centreline(self, q, n_points=2):
        return np.linspace(0, 1, n_points), np.zeros(n_points)
