"""Free periodic orbits of conservative autonomous systems: what shooting and harmonic
balance share when the period is an unknown.

A MechanicalSystem without forcing (r independent of tau) and without damping has its
periodic orbits in one-parameter families (the nonlinear normal modes; Lyapunov's centre
theorem near a linear mode). With the orbit's frequency Omega = 2 pi / T continued as the
parameter, the periodicity equations of a state x = (q(0), v(0)) (or of Fourier
coefficients) are degenerate twice over:

* the orbit can start at any phase: a phase condition fixes it. Here the Poincare section
  c . v(0) = 0 for a given vector c (the mass-weighted linear mode: the orbit starts where
  that modal velocity vanishes, at the turning point of a brake orbit), Eq. (A1);
* one periodicity equation is redundant: energy is conserved, so for the flow phi_T the
  residual phi_T(x) - x is orthogonal to grad E(x) wherever it vanishes. The unfolding of
  Munoz-Almaraz, Freire, Galan, Doedel & Vanderbauwhede (Physica D 181, 2003) makes the
  problem regular: an artificial damping term eps D v with D symmetric positive
  definite (on the inertial DOFs) is added to the residual,

      r(q, v, a) + eps D v = 0,                                              # Eq. (A2)

  and eps becomes an unknown. Along a periodic orbit of (A2) the energy changes by
  -eps int v . D v dtau over the period, so periodic orbits have eps = 0; and
  d phi_T / d eps, whose component along grad E is that energy change, supplies the
  direction that the redundant equation lacks. The continuation solves for eps and finds
  it zero (to round-off, or to the aliasing of harmonic balance); it is recorded as a
  check.

The unknowns are then (x, eps) with lam = Omega, and the equations (periodicity,
c . v(0) = 0): as many of each. Floquet multipliers of a conservative orbit come with two
trivial ones at +1 (the phase shift along the orbit, and the family's direction, a
Jordan block): :func:`conservative_stability` sets them aside before it classifies the
others (on the unit circle: stable in the sense of Lyapunov; off it, in pairs mu, 1 / mu:
unstable) and forms the multiplier test prod (1 - mu_i) over the others, which changes
sign where a further pair passes through +1: a branch point to another family (an
internal resonance j:1 with a higher mode, whose multiplier exp(i omega_m T) reaches
exp(2 pi i j)) or a fold of the family in its energy.
"""

from __future__ import annotations

import numpy as np

from physics.errors import BadInput
from solvers.floquet import floquet_exponents
from solvers.gauss_legendre import residual_and_jacobians
from solvers.linalg import to_dense

#: Relative size of dr/dv at rest, or of the change of r over tau, that marks a system as
#: damped or forced (:func:`check_conservative`): both are exactly zero for a
#: conservative autonomous model, whatever its round-off.
CONSERVATIVE_TOL = 1e-12


def check_conservative(system, q_ref) -> None:
    """BadInput unless ``system`` is autonomous and undamped at the state q_ref at rest:
    r(q_ref, 0, 0, tau) the same at tau = 0 and 1 (no forcing), dr/dv = 0 there (no
    damping: a conservative residual is even in v)."""
    q_ref = np.asarray(q_ref, dtype=float)
    zero = np.zeros_like(q_ref)
    r0, (K, C, _) = residual_and_jacobians(system, q_ref, zero, zero, 0.0)
    r1 = system.residual(q_ref, zero, zero, 1.0)
    scale = max(1.0, float(np.max(np.abs(to_dense(K)))))
    forced = float(np.max(np.abs(r1 - r0)))
    damped = float(np.max(np.abs(to_dense(C))))
    if forced > CONSERVATIVE_TOL * scale or damped > CONSERVATIVE_TOL * scale:
        raise BadInput(
            f"the system must be autonomous and undamped for free periodic "
            f"orbits: its residual changes by {forced:.3g} over tau (forcing) and "
            f"|dr/dv| = {damped:.3g} at rest (damping); set the excitation and "
            f"the damping to zero"
        )


def conservative_reference(system, reference=None) -> np.ndarray:
    """The reference state (n_dof,) of an autonomous problem (default zeros), BadInput
    unless it has the system's size or unless the system is conservative there
    (:func:`check_conservative`)."""
    n = int(system.n_dof)
    reference = np.zeros(n) if reference is None else np.asarray(reference, dtype=float)
    if reference.shape != (n,):
        raise BadInput(f"reference must have shape ({n},), got {reference.shape}")
    check_conservative(system, reference)
    return reference


def unfolding_damping(system, q_ref):
    """D of Eq. (A2): dr/da at q_ref at rest, the mass matrix there (dense or sparse as
    the system gives it); symmetric positive definite on the inertial DOFs and zero on
    algebraic ones, so that eps D v dissipates energy."""
    q_ref = np.asarray(q_ref, dtype=float)
    zero = np.zeros_like(q_ref)
    return system.jacobians(q_ref, zero, zero, 0.0)[2]


class UnfoldedSystem:
    """The MechanicalSystem r(q, v, a, tau) + eps D v of Eq. (A2), for shooting.

    Parameters
    ----------
    system : the conservative autonomous MechanicalSystem.
    damping : D, (n_dof, n_dof) dense or sparse.
    eps : the unfolding parameter.

    Items 1-8 of solvers.protocol.MechanicalSystem; ``with_params`` keeps D and eps.
    """

    def __init__(self, system, damping, eps: float):
        self.system = system
        self.damping = damping
        self.eps = float(eps)
        self.n_dof = system.n_dof
        self.params = system.params
        self.observables = system.observables

    @property
    def forcing_period(self) -> float:
        return self.system.forcing_period

    def with_params(self, **changes) -> "UnfoldedSystem":
        return UnfoldedSystem(self.system.with_params(**changes), self.damping, self.eps)

    def residual(self, q, v, a, tau):
        return self.system.residual(q, v, a, tau) + self.eps * (self.damping @ v)

    def jacobians(self, q, v, a, tau):
        return self.residual_and_jacobians(q, v, a, tau)[1]

    def residual_and_jacobians(self, q, v, a, tau):
        r, (K, C, M) = residual_and_jacobians(self.system, q, v, a, tau)
        return r + self.eps * (self.damping @ v), (K, C + self.eps * self.damping, M)

    def observe(self, q):
        return self.system.observe(q)

    def centreline(self, q, n_points: int = 101):
        return self.system.centreline(q, n_points)

    def energy(self, q, v, tau: float = 0.0) -> float:
        return self.system.energy(q, v, tau)


def conservative_stability(mu, period: float, tol: float) -> dict:
    """The stability of a conservative orbit of period T from its Floquet multipliers
    ``mu`` (and their exponents log(mu) / T).

    The two multipliers nearest +1 are the trivial ones (module docstring); their largest
    distance from 1 is ``trivial_multiplier_error`` (a Jordan block splits an error e of
    the monodromy into sqrt(e): ~1e-6 for e ~ 1e-12). The others decide: ``stable`` when
    all lie within tol of the unit circle (stable in the sense of Lyapunov, not
    asymptotically), else ``unstable``; ``floquet_test`` = Re prod (1 - mu_i) /
    (1 + |mu_i|) over them (positive with every pair on the circle or real negative,
    negative with one real pair mu, 1 / mu > 0), ``nearest_one`` their distance from +1.
    """
    mu = np.asarray(mu, dtype=complex)
    order = np.argsort(np.abs(mu - 1.0))
    trivial, others = mu[order[:2]], mu[order[2:]]
    radius = float(np.max(np.abs(others))) if others.size else 1.0
    stable = radius <= 1.0 + tol
    return {
        "multipliers": mu,
        "exponents": floquet_exponents(mu, period),
        "max_abs_multiplier": radius,
        "stable": stable,
        "stability": "stable" if stable else "unstable",
        "trivial_multiplier_error": float(np.max(np.abs(trivial - 1.0))) if trivial.size else None,
        "floquet_test": float(np.real(np.prod(_unit_factor(others)))),
        "nearest_one": float(np.min(np.abs(others - 1.0))) if others.size else None,
    }


def _unit_factor(mu: np.ndarray) -> np.ndarray:
    """(1 - mu) / (1 + |mu|), -mu / |mu| in the limit of an overflowed multiplier."""
    finite = np.isfinite(mu)
    out = -np.exp(1j * np.angle(mu)).astype(complex)
    out[finite] = (1.0 - mu[finite]) / (1.0 + np.abs(mu[finite]))
    return out


def orbit_energy(system, Q, V) -> dict:
    """``energy`` (the mean over the samples) and ``energy_drift`` (its largest change,
    relative to max(1, |energy|)) of the states Q, V (n_dof, n_t) of one orbit, when the
    system has ``energy(q, v)`` (protocol item 8), else {}: the drift is the conservation
    error of the orbit."""
    if not hasattr(system, "energy"):
        return {}
    values = np.array([system.energy(Q[:, k], V[:, k]) for k in range(Q.shape[1])])
    mean = float(values.mean())
    return {
        "energy": mean,
        "energy_drift": float((values.max() - values.min()) / max(1.0, abs(mean))),
    }


def split_unknowns(y, n_unknowns: int) -> tuple:
    """(the orbit's unknowns, eps) of an autonomous problem's y (eps last), BadInput
    unless y has n_unknowns entries."""
    y = np.asarray(y, dtype=float)
    if y.shape != (n_unknowns,):
        raise BadInput(f"y must have shape ({n_unknowns},), got {y.shape}")
    return y[:-1], float(y[-1])


def check_direction(name: str, c, n_dof: int) -> np.ndarray:
    """The phase direction c of Eq. (A1) as a float array, BadInput unless it is n_dof
    finite numbers, not all zero."""
    c = np.asarray(c, dtype=float)
    if c.shape != (n_dof,) or not np.all(np.isfinite(c)) or not np.any(c):
        raise BadInput(f"{name} must be {n_dof} finite numbers, not all zero, got shape {c.shape}")
    return c


__all__ = [
    "CONSERVATIVE_TOL",
    "UnfoldedSystem",
    "check_conservative",
    "conservative_reference",
    "check_direction",
    "conservative_stability",
    "orbit_energy",
    "split_unknowns",
    "unfolding_damping",
]
