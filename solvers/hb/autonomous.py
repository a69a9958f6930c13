"""Free periodic orbits of a conservative autonomous system by harmonic balance, the
frequency an unknown (solvers.autonomous: the phase condition A1 and the unfolding A2).

The orbit of frequency Omega is the series (HB1) of solvers.hb with w = Omega. Its
unknowns are the coefficients x (solvers.hb.problem's, scaled) and the unfolding
parameter eps; the equations are the projected residual (HB2) of the unfolded system and
the phase condition:

    R(x, Omega) + eps Omega G x = 0,     sum_k k c . S_k = 0,                 # Eq. (AH)

with G x the projection of D dq/dtheta (in coefficient space the Kronecker product of D
with the derivative on the basis, exact), and S_k the sine coefficients: c . v(0) =
Omega sum_k k c . S_k. Its Jacobian is that of solvers.hb (HB3, HB4) bordered by the
column Omega G x and the row of the phase condition, exact.

The mirror symmetry of the models makes a mode's orbits half-period symmetric: the
mirror-odd DOFs carry odd harmonics, the others even ones (Eq. HB5). The wrapped problem
is the forced one with p = 2 and the system's Omega at twice the orbit's frequency (its
harmonics are those of Omega_sys / 2 = Omega): the subspace HB5 is defined for p = 2, and
with the forcing absent Omega_sys sets nothing but the period.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from physics.errors import BadInput
from solvers.autonomous import (
    check_direction,
    conservative_reference,
    conservative_stability,
    orbit_energy,
    split_unknowns,
    unfolding_damping,
)
from solvers.hb.basis import harmonic_tail
from solvers.hb.problem import HarmonicBalanceProblem
from solvers.linalg import bordered_matrix, combine

#: The system's Omega over the orbit's frequency (the wrapped problem's p).
P_WRAPPED = 2


class AutonomousHarmonicBalance:
    """Free periodic orbits of a conservative autonomous MechanicalSystem as an
    AlgebraicProblem R(y, Omega) = 0 (Eq. AH), y = (x, eps), Omega the orbit frequency.

    Parameters
    ----------
    system : MechanicalSystem without forcing or damping (solvers.autonomous
        check_conservative), its ``params.Omega`` twice the orbit frequency.
    n_harmonics : H, harmonics of the orbit frequency (per DOF as the system's
        ``harmonics_per_dof`` gives them, HarmonicBalanceProblem.of).
    phase_direction : c (n_dof,) of the phase condition c . v(0) = 0 (Eq. A1).
    damping : D of the unfolding (Eq. A2), default dr/da at ``reference`` at rest.
    reference : the state (n_dof,) the checks and D are evaluated at (the equilibrium;
        default zeros).
    symmetric : restrict the coefficients to the half-period symmetric subspace (HB5) of
        ``system.lateral_dofs`` (Hill's stability still sees the whole basis).
    hill : solvers.hill.HillOptions of the stability.

    ``stability`` (attribute, True by default): whether :meth:`record` runs Hill's
    method (solvers.hb.fill_stability does it afterwards through
    :meth:`stability_record`).
    """

    parameter = "Omega"
    #: A residual costs far less than a Jacobian and its factorisation (solvers.hb).
    cheap_residual = True

    def __init__(
        self,
        system,
        n_harmonics: int,
        phase_direction,
        damping=None,
        reference=None,
        symmetric: bool = True,
        hill=None,
    ):
        n = int(system.n_dof)
        reference = conservative_reference(system, reference)
        self.system = system
        self.hb = HarmonicBalanceProblem.of(
            system,
            n_harmonics,
            p=P_WRAPPED,
            hill=hill,
            odd_dofs=system.lateral_dofs if symmetric else None,
        )
        self.n_harmonics = n_harmonics
        self.n_dof = n
        self.n_unknowns = self.hb.n_unknowns + 1
        self.eliminable = self.hb.eliminable
        c = check_direction("phase_direction", phase_direction, n)
        self.damping = unfolding_damping(system, reference) if damping is None else damping
        self._phase = self._phase_row(c)
        self._G = self._damping_matrix(self.damping)
        self._G_on = None
        self.stability = True

    # --- the added rows and columns -----------------------------------------------
    def _phase_row(self, c: np.ndarray) -> np.ndarray:
        """The row of sum_k k c . S_k in the scaled unknowns."""
        b = self.hb.basis
        X = np.zeros((b.m, self.n_dof))
        X[2::2] = b.k[:, None] * c[None, :]
        return self.hb.unknowns(X * self.hb.dof_scale**2)

    def _damping_matrix(self, D):
        """G of Eq. (AH): D dq/dtheta projected, in the scaled unknowns and residual rows
        (CSR), so that the unfolding term is eps Omega G x."""
        hb, b = self.hb, self.hb.basis
        derivative = b.derivative(np.eye(b.m), 1.0)
        rows = np.repeat(hb.residual_scale, b.m)
        cols = np.repeat(hb.dof_scale, b.m)
        full = (
            sp.diags(rows) @ sp.kron(sp.csr_matrix(D), sp.csr_matrix(derivative)) @ sp.diags(cols)
        )
        kept = hb._kept
        return sp.csr_matrix(full.tocsr()[kept][:, kept])

    def _damping_on(self, J):
        """G on the sparsity pattern of the Jacobian J (G's entries lie in it: the mass
        couples harmonics of DOFs that the tangents couple), so that J + eps Omega G
        keeps J's pattern and the factorisation plans cached for it; dense for a dense J."""
        key = (J.indices.ctypes.data, J.indptr.ctypes.data, J.nnz) if sp.issparse(J) else "dense"
        if key == "dense":
            if self._G_on is None:
                self._G_on = (key, self._G.toarray())
            return self._G_on[1]
        if self._G_on is None or self._G_on[0] != key:
            J = sp.csr_matrix(J)
            rows = np.repeat(np.arange(J.shape[0]), np.diff(J.indptr))
            data = np.asarray(self._G[rows, J.indices]).ravel()
            if not np.isclose(abs(data).sum(), abs(self._G.data).sum(), rtol=1e-12):
                raise BadInput(
                    "the unfolding matrix D couples DOFs that the system's "
                    "tangents do not: give a damping on their pattern"
                )
            self._G_on = (key, sp.csr_matrix((data, J.indices, J.indptr), shape=J.shape))
        return self._G_on[1]

    def _split(self, y):
        return split_unknowns(y, self.n_unknowns)

    # --- AlgebraicProblem -------------------------------------------------------------
    def residual(self, y, Omega: float) -> np.ndarray:
        """(R + eps Omega G x, phase), Eq. (AH), shape (n_unknowns,)."""
        x, eps = self._split(y)
        R = self.hb.residual(x, P_WRAPPED * Omega) + eps * Omega * (self._G @ x)
        return np.append(R, self._phase @ x)

    def jacobian(self, y, Omega: float):
        """(d/d(x, eps), d/dOmega) of Eq. (AH): exact."""
        x, eps = self._split(y)
        J, dR = self.hb.jacobian(x, P_WRAPPED * Omega)
        Gx = self._G @ x
        J = combine((1.0, J), (eps * Omega, self._damping_on(J)))
        column = P_WRAPPED * dR + eps * Gx
        return bordered_matrix(J, Omega * Gx, np.append(self._phase, 0.0)), np.append(column, 0.0)

    def jacobian_operator(self, y, Omega: float):
        """``apply(dy, dOmega)``: the product of the Jacobian of Eq. (AH) without
        assembling it (solvers.hb's operator, bordered)."""
        x, eps = self._split(y)
        inner = self.hb.jacobian_operator(x, P_WRAPPED * Omega)
        Gx = self._G @ x

        def apply(dy, dOmega):
            dx, d_eps = np.asarray(dy[:-1], dtype=float), float(dy[-1])
            top = (
                inner(dx, P_WRAPPED * dOmega)
                + eps * Omega * (self._G @ dx)
                + (Omega * d_eps + eps * dOmega) * Gx
            )
            return np.append(top, self._phase @ dx)

        return apply

    def record(self, y, Omega: float) -> dict:
        """Omega, the period, eps, the maxima of the observables over the orbit, its
        energy and the energy's drift over the samples (harmonic balance conserves it
        only to its truncation), the harmonic tail and, with ``stability``, Hill's
        multipliers with their conservative classification."""
        x, eps = self._split(y)
        lam = P_WRAPPED * Omega
        _, Q, V, _ = self.hb.states(x, lam)
        out = {"Omega": float(Omega), "period": 2.0 * np.pi / Omega, "eps": eps}
        out.update(self.hb.observable_maxima(x, lam))
        out.update(orbit_energy(self.system, Q, V))
        if self.stability:
            out.update(self.stability_record(y, Omega))
        out.update(hb_tail=harmonic_tail(self.hb.coefficients(x)), n_harmonics=self.n_harmonics)
        return out

    def stability_record(self, y, Omega: float) -> dict:
        """Hill's multipliers (solvers.hb) classified as a conservative orbit's
        (solvers.autonomous.conservative_stability); stable None when Hill's method
        failed."""
        x, _ = self._split(y)
        out = self.hb.stability_record(x, P_WRAPPED * Omega)
        if out["stable"] is None:
            return out
        return {
            **out,
            **conservative_stability(
                out["multipliers"], 2.0 * np.pi / Omega, self.hb.hill_options.stability_tol
            ),
        }

    # --- the orbit --------------------------------------------------------------------
    @property
    def observable_keys(self) -> tuple:
        return self.hb.observable_keys

    def observable_maxima(self, y, Omega: float) -> dict:
        """The maxima of the observables over the orbit (solvers.hb.maxima)."""
        return self.hb.observable_maxima(self._split(y)[0], P_WRAPPED * Omega)

    def states(self, y, Omega: float, n_samples: int | None = None):
        """(tau, q, v, a) at n_samples phases of one period."""
        return self.hb.states(self._split(y)[0], P_WRAPPED * Omega, n_samples)

    def guess(self, X) -> np.ndarray:
        """Unknowns y of coefficients X (m, n_dof), eps = 0."""
        return np.append(self.hb.unknowns(X), 0.0)


__all__ = ["AutonomousHarmonicBalance", "P_WRAPPED"]
