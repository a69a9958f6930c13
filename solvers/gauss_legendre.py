"""Steps of the s-stage Gauss-Legendre Runge-Kutta method (order 2 s, A-stable,
symplectic; Hairer, Norsett & Wanner, Solving ODEs I, Sect. II.7) for a MechanicalSystem
r(q, v, a, tau) = 0 in first-order form y = (q, v), y' = (v, a).

The stage unknowns are the accelerations A_i: with the Butcher matrix (a_ij), nodes c_i
and weights b_i,

    V_i = v0 + h sum_j a_ij A_j,   Q_i = q0 + c_i h v0 + h^2 sum_j (a^2)_ij A_j,
    r(Q_i, V_i, A_i, tau0 + c_i h) = 0,                                      (GL)
    v1 = v0 + h sum_i b_i A_i,     q1 = q0 + h v0 + h^2 sum_j (b^T a)_j A_j,

solved by Newton (:func:`stage_newton`) with the matrix
W_ij = h^2 (a^2)_ij K_i + h a_ij C_i + delta_ij M_i (K, C, M = dr/dq, dr/dv, dr/da at
stage i, :class:`StageMatrix`), whose factorisation also gives the exact sensitivity of
the step (solvers.shooting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.polynomial.polynomial as npoly
import scipy.sparse as sp

from physics.errors import BadInput
from solvers import _shooting_kernels as _kernels
from solvers.linalg import combine, factorize, to_dense


@dataclass(frozen=True)
class GaussLegendre:
    """Butcher tableau of the s-stage Gauss-Legendre method.

    a : (s, s), b : (s,), c : (s,); a2 = a @ a and ba = b @ a enter the position
    update; extrapolate[i, j] = l_j(1 + c_i) continues the stage accelerations (the
    Lagrange polynomial through the A_j at c_j) to the next step's nodes.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    a2: np.ndarray
    ba: np.ndarray
    extrapolate: np.ndarray

    @property
    def stages(self) -> int:
        return self.b.size


def gauss_legendre(stages: int) -> GaussLegendre:
    """The s-stage Gauss-Legendre tableau: c_i the roots of the shifted Legendre
    polynomial P_s(2c - 1), a_ij = int_0^{c_i} l_j, b_j = int_0^1 l_j."""
    if stages not in (1, 2, 3):
        raise BadInput(f"stages must be 1, 2 or 3, got {stages!r}")
    x, _ = np.polynomial.legendre.leggauss(stages)
    c = 0.5 * (x + 1.0)
    a = np.empty((stages, stages))
    b = np.empty(stages)
    extrapolate = np.empty((stages, stages))
    for j in range(stages):
        others = np.delete(c, j)
        ell = npoly.polyfromroots(others) / np.prod(c[j] - others)
        integral = npoly.polyint(ell)
        a[:, j] = npoly.polyval(c, integral) - npoly.polyval(0.0, integral)
        b[j] = npoly.polyval(1.0, integral) - npoly.polyval(0.0, integral)
        extrapolate[:, j] = npoly.polyval(1.0 + c, ell)
    return GaussLegendre(a, b, c, a @ a, b @ a, extrapolate)


def residual_and_jacobians(system, q, v, a, tau):
    """(r, (K, C, M)) through the optional one-call protocol method when present."""
    both = getattr(system, "residual_and_jacobians", None)
    if both is not None:
        return both(q, v, a, tau)
    return system.residual(q, v, a, tau), system.jacobians(q, v, a, tau)


def stage_states(q0, v0, h, tab: GaussLegendre, A):
    """Stage positions and velocities (GL) from the stage accelerations A, (s, n)."""
    V = v0 + h * (tab.a @ A)
    Q = q0 + h * tab.c[:, None] * v0 + h * h * (tab.a2 @ A)
    return Q, V


class StageMatrix:
    """The factorised Newton matrix W of the stage equations (GL) and the stage
    Jacobians it was built from: numba LU for dense models, SuperLU for sparse ones."""

    def __init__(self, jac, h, tab: GaussLegendre):
        self._jac = jac
        if isinstance(jac, tuple):  # dense (s, n, n) stacks
            Ks, Cs, Ms = jac
            LU, piv = _kernels.factor_newton_matrix(Ks, Cs, Ms, h, tab.a, tab.a2)
            self._solve = lambda B: _kernels.lu_solve(LU, piv, B)
            return
        s = tab.stages
        blocks = [
            [
                combine(
                    (tab.a2[i, j] * h * h, jac[i][0]),
                    (tab.a[i, j] * h, jac[i][1]),
                    *([(1.0, jac[i][2])] if i == j else []),
                )
                for j in range(s)
            ]
            for i in range(s)
        ]
        self._solve = factorize(sp.bmat(blocks, format="csc"))

    def solve(self, B: np.ndarray) -> np.ndarray:
        """W^-1 B for B of shape (s n,) or (s n, k); the result is (s n, k)."""
        return np.asarray(self._solve(np.ascontiguousarray(B))).reshape(B.shape[0], -1)

    def dense_stiffness_damping(self):
        """(s, n, n) stacks of dr/dq and dr/dv at the stages."""
        if isinstance(self._jac, tuple):
            return self._jac[0], self._jac[1]
        return tuple(np.stack([to_dense(J[k]) for J in self._jac]) for k in range(2))


def _stage_jacobians(system, Q, V, A, taus):
    """Stage residuals G (s, n) and Jacobians: dense (s, n, n) stacks (Ks, Cs, Ms), or a
    list of per-stage (K, C, M) when the model returns sparse matrices."""
    s, n = A.shape
    G = np.empty((s, n))
    stacks = None
    jac = []
    for i in range(s):
        G[i], J = residual_and_jacobians(system, Q[i], V[i], A[i], taus[i])
        if sp.issparse(J[0]):
            jac.append(J)
            continue
        if stacks is None:
            stacks = tuple(np.empty((s, n, n)) for _ in range(3))
        for stack, block in zip(stacks, J):
            stack[i] = block
    return G, (stacks if stacks is not None else jac)


def stage_newton(system, q0, v0, tau, h, tab: GaussLegendre, A, tol, max_newton):
    """Newton on the stage equations (GL).

    Convergence (Hairer & Wanner, Solving ODEs II, Sect. IV.8): with the update norm d_k
    and the rate theta = d_k / d_{k-1}, stop when d_k <= tol or
    theta / (1 - theta) d_k <= tol, both measured as h^2 |dA| against
    tol * max(1, |q0|) and h |dA| against tol * max(1, |v0|).
    Returns (A, stage, iterations, message): ``stage`` is the StageMatrix of the last
    iteration; on failure it is None and ``message`` says why.
    """
    s, n = A.shape
    scale = min(
        tol * max(1.0, float(np.max(np.abs(q0)))) / (h * h),
        tol * max(1.0, float(np.max(np.abs(v0)))) / h,
    )
    taus = tau + tab.c * h
    step = previous = math.inf
    for it in range(1, max_newton + 1):
        Q, V = stage_states(q0, v0, h, tab, A)
        G, jac = _stage_jacobians(system, Q, V, A, taus)
        if not np.all(np.isfinite(G)):
            return A, None, it, "non-finite stage residual"
        stage = StageMatrix(jac, h, tab)
        dA = -stage.solve(G.ravel()).reshape(s, n)
        if not np.all(np.isfinite(dA)):
            return A, None, it, "singular stage Newton matrix"
        A = A + dA
        previous, step = step, float(np.max(np.abs(dA)))
        theta = step / previous if it > 1 else 1.0
        if step <= scale or (theta < 0.5 and theta / (1.0 - theta) * step <= scale):
            return A, stage, it, ""
    return (
        A,
        None,
        max_newton,
        (
            f"no convergence in {max_newton} iterations, last "
            f"update of the stage accelerations {step:.3g}"
        ),
    )


__all__ = [
    "GaussLegendre",
    "StageMatrix",
    "gauss_legendre",
    "residual_and_jacobians",
    "stage_newton",
    "stage_states",
]
