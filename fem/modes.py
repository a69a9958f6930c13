"""Natural frequencies of the finite-element beam about its gravity-loaded equilibrium.

Linearised free vibration about the static state q_s (a_x = 0, damping dropped):
K_t(q_s) phi = omega^2 M phi. The rotary mass J_d = 2.5e-12 makes M nearly singular, so
the eigenproblem is solved in shift-invert mode about sigma = 0
(``scipy.sparse.linalg.eigsh``, which needs only a factorisation of K_t and a
semi-definite M); each omega^2 is then recomputed as the Rayleigh quotient of its
eigenvector, which is second-order accurate in the vector error.

Reference: without gravity the inextensible, unshearable beam with tip mass gamma has
omega = b^2, b the roots of 1 + cos b cosh b + gamma b (cos b sinh b - sin b cosh b) = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from fem.statics import static_equilibrium
from physics.errors import BadInput, NoSolution

#: Mixed-form systems up to this size are solved densely (:func:`_lowest_pairs`).
DENSE_MODES_MAX = 200


def _check_n_modes(n_modes, n_dof: int) -> None:
    if (
        isinstance(n_modes, bool)
        or not isinstance(n_modes, (int, np.integer))
        or not 1 <= n_modes < n_dof
    ):
        raise BadInput(f"n_modes must be an integer in [1, {n_dof - 1}], got {n_modes!r}")


def natural_modes(beam, n_modes: int = 3, q_static=None):
    """(omega (n_modes,), shapes (n_dof, n_modes)) about q_static (the gravity-loaded
    equilibrium of ``beam`` when None; gravity follows ``beam.params.gravity``).
    Shapes are M-normalised and sorted by frequency, in the beam's own unknowns.

    Solved in the mixed form, K_s z = omega^2 M z with the symmetric, well-scaled tangent
    of :meth:`fem.model.FEBeam.symmetric_tangent` (the resultants carry no mass): the
    same frequencies as the displacement form, without its round-off floor (omega_1
    reproducible to 1e-11 instead of 2e-7 at L/h = 945)."""
    _check_n_modes(n_modes, beam.n_q)
    mixed = beam if beam.mixed else beam.with_form(True)
    if q_static is None:
        y_s = static_equilibrium(mixed)
    else:
        q_static = np.asarray(q_static, dtype=float)
        y_s = q_static if q_static.size == mixed.n_dof else mixed.mixed_state(q_static[: beam.n_q])
    K, c = mixed.symmetric_tangent(y_s)
    M = mixed.mass_matrix
    omega2, vectors = _lowest_pairs(K, M, min(n_modes + 2, beam.n_q - 1))
    order = np.argsort(omega2)[:n_modes]
    if np.any(omega2[order] <= 0):
        raise NoSolution(
            f"the equilibrium is unstable (omega^2 = {omega2[order]}): "
            f"gravity above the buckling load?"
        )
    shapes = c[:, None] * vectors[:, order]
    shapes /= np.sqrt(np.einsum("ik,ik->k", shapes, M @ shapes))
    return np.sqrt(omega2[order]), shapes if beam.mixed else shapes[: beam.n_q]


def _lowest_pairs(K, M, k: int):
    """The k eigenpairs of K z = omega^2 M z nearest 0, by shift-invert about 0: ARPACK,
    or for small systems (where ARPACK cannot build its Krylov space) the dense
    eigenvectors of K^-1 M (1 / omega^2; the massless resultants give 0)."""
    if K.shape[0] > DENSE_MODES_MAX:
        return spla.eigsh(
            K.tocsc(), k=k, M=M.tocsc(), sigma=0.0, which="LM", v0=np.ones(K.shape[0])
        )
    mu, vectors = scipy.linalg.eig(scipy.linalg.solve(K.toarray(), M.toarray()))
    top = np.argsort(-np.abs(mu))[:k]
    return 1.0 / mu[top].real, vectors[:, top].real


def natural_frequencies(beam, n_modes: int = 3) -> np.ndarray:
    """omega_1..omega_n (dimensionless, Eq. 9 time scale) about the static equilibrium,
    with gravity when ``beam.params.gravity`` (a_x ignored)."""
    return natural_modes(beam, n_modes)[0]


def _frequency_equation(b: float, gamma: float) -> float:
    return (
        1.0
        + math.cos(b) * math.cosh(b)
        + gamma * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))
    )


def tip_mass_frequencies(gamma: float, n_modes: int = 3) -> np.ndarray:
    """Exact no-gravity omega_k = b_k^2 of the Euler-Bernoulli cantilever with tip mass
    gamma (roots of the frequency equation above, bracketed on a fine grid of b and
    divided by cosh b for scaling)."""
    import scipy.optimize  # only here: 0.4 s of imports every FE run would pay

    if not math.isfinite(gamma) or gamma < 0:
        raise BadInput(f"gamma must be a finite number in [0, inf), got {gamma!r}")

    def f(b):
        return _frequency_equation(b, gamma) / math.cosh(b)

    grid = np.linspace(1e-3, math.pi * (n_modes + 1), 400 * (n_modes + 1))
    values = np.array([f(b) for b in grid])
    roots = [
        scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15)
        for i in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]
    ]
    return np.array(roots[:n_modes]) ** 2


@dataclass(frozen=True)
class ConvergenceTable:
    """Mesh convergence of omega_1..omega_n.

    n_el (n_meshes,), omega (n_meshes, n_modes), reference (n_modes,),
    error = |omega / reference - 1| (n_meshes, n_modes), order (n_modes,) the observed
    order: minus the slope of log error against log n_el (np.polyfit)."""

    element: str
    gravity: bool
    n_el: np.ndarray
    omega: np.ndarray
    reference: np.ndarray
    error: np.ndarray
    order: np.ndarray

    def format(self) -> str:
        """Plain-text table (one row per mesh)."""
        n_modes = self.omega.shape[1]
        head = "n_el " + " ".join(
            f"{'omega_' + str(k + 1):>14s} {'rel.err':>9s}" for k in range(n_modes)
        )
        rows = [head]
        for n, om, err in zip(self.n_el, self.omega, self.error):
            rows.append(f"{n:4d} " + " ".join(f"{o:14.10f} {e:9.2e}" for o, e in zip(om, err)))
        rows.append("order " + " ".join(f"{p:24.2f}" for p in self.order))
        rows.append("ref  " + " ".join(f"{r:14.10f} {'':9s}" for r in self.reference))
        return "\n".join(rows)


def frequency_convergence(
    case, element: str, n_els=(4, 8, 16, 32, 64), n_modes: int = 3, reference=None
) -> ConvergenceTable:
    """omega_k on a sequence of uniform meshes against ``reference`` (default: the exact
    no-gravity values when ``case.gravity`` is False, else the values on 8 x the finest
    mesh)."""
    from fem.model import FEBeam

    omega = np.array([natural_frequencies(FEBeam(case, n, element), n_modes) for n in n_els])
    if reference is None:
        reference = (
            tip_mass_frequencies(case.tip_mass_ratio, n_modes)
            if not case.gravity
            else natural_frequencies(FEBeam(case, 8 * max(n_els), element), n_modes)
        )
    reference = np.asarray(reference, dtype=float)
    error = np.abs(omega / reference - 1.0)
    order = np.array(
        [-np.polyfit(np.log(n_els), np.log(error[:, k]), 1)[0] for k in range(n_modes)]
    )
    return ConvergenceTable(
        element, case.gravity, np.asarray(n_els), omega, reference, error, order
    )
