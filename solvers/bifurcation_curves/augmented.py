"""The minimally augmented (bordered) system of a codimension-1 bifurcation as an
AlgebraicProblem: a curve of folds, period doublings or branch points of a
:class:`~solvers.bifurcation_curves.family.TwoParameterFamily`.

For R(x; lam, mu) = 0 (any AlgebraicProblem family in two case parameters, see
:class:`TwoParameterFamily`) a codimension-1 bifurcation is a point where a matrix
A(x; lam, mu) of size m x m is singular. With bordering vectors b, c (m,) the bordered
systems (Govaerts, Numerical Methods for Bifurcations of Dynamical Equilibria, SIAM 2000,
Sect. 3.3; Kuznetsov, Elements of Applied Bifurcation Theory, Sect. 10.2.2)

    [[A, b], [c^T, 0]] [v; g] = [0; 1],        [[A^T, c], [b^T, 0]] [w; g] = [0; 1]    (MA1)

define one scalar g(x; lam, mu) that vanishes exactly where A is singular (v and w are
then its right and left null vectors); the curve of such points is the zero set of

    F(y, lam; mu) = (R(x)[free], g) = 0,       x[free] = y, x[~free] = x_fixed,       (MA2)

n_free + 1 equations in n_free + 2 unknowns, continued by pseudo-arclength
(solvers.continuation) with (y, lam) as unknowns and mu as the parameter. Since
c^T v = 1 and b^T w = 1, differentiating (MA1) gives

    dg = -w^T (dA) v,                                                               (MA3)

and the second derivatives of R this needs are central differences of the Jacobians along
the null vector (v and w extended by zeros to the full x):

    d/dx (w^T R_x v) = [R_x(x + eps v) - R_x(x - eps v)]^T w / (2 eps),
    d/dp (w^T R_x v) = w^T [R_p(x + eps v) - R_p(x - eps v)] / (2 eps),  p = lam, mu,  (MA4)

(R_xp v = d/deps R_p(x + eps v) by symmetry of mixed partials). The curve itself is the
zero set of (MA2), evaluated with the problems' exact Jacobians: the differences (MA4)
only enter the Newton matrix and change the convergence rate, never the points.
After every converged point b and c are reset to w and v (normalised), so that (MA1)
stays well conditioned (Govaerts, Sect. 4.1; BifurcationKit updates them the same way).

Kinds (the matrix A and the rows kept):

- ``"fold"``: A = R_x[free, free]; the folds of the one-parameter branches (saddle-nodes
  of periodic orbits for shooting or harmonic balance problems).
- ``"PD"``: A = R_x + 2 I for a shooting problem R = phi_T(x) - x, i.e. A = Phi + I: a
  Floquet multiplier -1 (period doubling of the period-T orbit).
- ``"BP"``: A = R_x[crit, crit] with crit the unknowns not in ``free``: the symmetry-breaking
  branch point of a solution that keeps x[crit] = x_fixed[crit] (= 0) for all parameters
  (the invariant subspace of the trivial, straight solution). There R_x is block
  triangular, the free block is regular and the critical block singular. This is how the
  tongue edges appear in the p = 2 problems (shooting or harmonic balance): a multiplier
  +1 over 2T, i.e. -1 over the forcing period T.

Codimension-2 points along a curve: extrema of mu (a fold of the curve in its parameter,
located by the engine: the minimum of the tongue in a_x is the instability threshold) and,
on fold curves, cusps, where the quadratic coefficient w^T R_xx[v, v] of the normal form
changes sign (two fold branches meet; Kuznetsov Sect. 8.2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from physics.errors import BadInput
from solvers.bifurcation_curves.family import TwoParameterFamily
from solvers.linalg import bordered_matrix, factorization

#: Kinds of bifurcation curves.
CURVE_KINDS = ("fold", "PD", "BP")
#: Relative step of the central differences (MA4) along the unit null vector: their error
#: is ~eps^2 |R_xxxx| plus the Jacobians' noise (the shooting stage tolerance 1e-12) over
#: eps, both far below what slows Newton.
FD_STEP = 1e-5
#: Differences of (MA4).
DIFFERENCES = ("central", "forward")
#: Inverse iterations for the start borders b, c of a sparse A (singular up to the start
#: point's location tolerance, so a few converge; a dense SVD of the 3392 unknowns of the
#: FE branch would take half a minute).
BORDER_ITERATIONS = 4


@dataclass
class _Linearisation:
    """Everything (MA1)-(MA4) give at one point (cached per point)."""

    F: np.ndarray
    J: object  # dense ndarray or CSR, as the family's R_x
    J_mu: np.ndarray
    v: np.ndarray
    w: np.ndarray
    cusp: float


class SingularityCurve:
    """The minimally augmented system (MA2) as an AlgebraicProblem for the engine.

    Parameters
    ----------
    family : TwoParameterFamily.
    kind : "fold", "PD" or "BP" (module docstring).
    free : (n,) booleans or indices of the unknowns that vary along the curve (default all);
        the others stay at ``x_fixed``. "BP" needs a proper subset (the invariant subspace
        of the trivial solution), possibly empty.
    x_fixed : (n,) values of the unknowns outside ``free`` (default zeros).
    fd_step : relative step eps of (MA4).
    difference : "central" (MA4), or "forward" (one Jacobian evaluation fewer per Newton
        iteration, error O(eps) in the Newton matrix: for costly problems).

    Unknowns are (x[free], lam), the parameter is mu; ``record`` adds lam, mu, g, the null
    vector and (fold) the cusp coefficient to the family's record. Call
    :meth:`init_borders` at the start point (done by :func:`continue_curve`).
    """

    def __init__(
        self,
        family: TwoParameterFamily,
        kind: str = "fold",
        free=None,
        x_fixed=None,
        fd_step: float = FD_STEP,
        difference: str = "central",
    ):
        if kind not in CURVE_KINDS:
            raise BadInput(f"kind must be one of {CURVE_KINDS}, got {kind!r}")
        n = family.n_unknowns
        self.family, self.kind, self.n = family, kind, n
        self.free = _mask("free", free, n, default=True)
        self.crit = {"fold": self.free, "PD": np.ones(n, bool), "BP": ~self.free}[kind]
        if not self.crit.any():
            raise BadInput(
                f"the singular block of the {kind} kind is empty: free must "
                f"leave out the symmetry-breaking unknowns for BP and must not "
                f"be empty for fold"
            )
        self.x_fixed = np.zeros(n) if x_fixed is None else np.asarray(x_fixed, float).copy()
        if self.x_fixed.shape != (n,):
            raise BadInput(f"x_fixed must have shape ({n},), got {self.x_fixed.shape}")
        if not 0.0 < fd_step <= 1e-2:
            raise BadInput(f"fd_step must lie in (0, 1e-2], got {fd_step!r}")
        if difference not in DIFFERENCES:
            raise BadInput(f"difference must be one of {DIFFERENCES}, got {difference!r}")
        self.fd_step, self.difference = fd_step, difference
        self.shift = 2.0 if kind == "PD" else 0.0
        self.n_free = int(np.count_nonzero(self.free))
        self.n_unknowns = self.n_free + 1
        self.parameter = family.mu
        # the bordering vectors, set by init_borders
        self.b: np.ndarray | None = None
        self.c: np.ndarray | None = None
        # the last linearisation (_linearise) and its key (None: nothing cached)
        self._cache_key: tuple[bytes, float, bytes | None] | None = None
        self._cache: _Linearisation | None = None
        # the condensable unknowns among the curve's unknowns and among A's
        self.eliminable = _positions(family.eliminable, self.free)
        self._crit_eliminable = _positions(family.eliminable, self.crit)

    # --- coordinates ------------------------------------------------------------------
    def full_x(self, X) -> np.ndarray:
        """The family's unknowns x from the curve's unknowns X = (x[free], lam)."""
        x = self.x_fixed.copy()
        x[self.free] = np.asarray(X, dtype=float)[:-1]
        return x

    def unknowns(self, x, lam: float) -> np.ndarray:
        return np.append(np.asarray(x, dtype=float)[self.free], float(lam))

    def matrix(self, R_x):
        """A of (MA1): the critical block of R_x, plus 2 I for a PD (sparse for a sparse
        R_x)."""
        A = _block(R_x, self.crit, self.crit)
        if self.shift:
            eye = sp.identity(A.shape[0], format="csr") if sp.issparse(A) else np.eye(A.shape[0])
            A = A + self.shift * eye
        return A

    # --- bordering vectors ------------------------------------------------------------
    def init_borders(self, X, mu: float) -> None:
        """b, c from the singular vectors of the smallest singular value of A at (X, mu):
        a dense SVD, or for a sparse A inverse iteration with A and A^T."""
        A = self.matrix(self.family.jacobian(self.full_x(X), X[-1], mu, with_mu=False)[0])
        if sp.issparse(A):
            lu = factorization(A, self._crit_eliminable)
            w = v = np.random.default_rng(0).standard_normal(A.shape[0])
            for _ in range(BORDER_ITERATIONS):
                v, w = lu.solve(v), lu.solve(w, transposed=True)
                v, w = v / np.linalg.norm(v), w / np.linalg.norm(w)
            self.b, self.c = w, v
        else:
            U, _, Vt = scipy.linalg.svd(A)
            self.b, self.c = U[:, -1].copy(), Vt[-1].copy()
        self._cache_key = None

    def update_borders(self, X, mu: float) -> None:
        """b, c <- w / |w|, v / |v| at a converged point (orientation kept)."""
        lin = self._linearise(X, mu)
        self.b, self.c = lin.w / np.linalg.norm(lin.w), lin.v / np.linalg.norm(lin.v)
        self._cache_key = None

    def null_vectors(self, A):
        """(v, w, g) of (MA1) from one factorisation (condensed for the mixed FE form)."""
        m = A.shape[0]
        lu = factorization(
            bordered_matrix(A, self.b, np.append(self.c, 0.0)), self._crit_eliminable
        )
        e = np.zeros(m + 1)
        e[-1] = 1.0
        vg = lu.solve(e)
        return vg[:m], lu.solve(e, transposed=True)[:m], float(vg[m])

    # --- AlgebraicProblem -------------------------------------------------------------
    def residual(self, X, mu: float) -> np.ndarray:
        """F of (MA2), from the linearisation the engine's Jacobian reads next."""
        return self._linearise(X, mu).F

    def jacobian(self, X, mu: float):
        lin = self._linearise(X, mu)
        return lin.J, lin.J_mu

    def record(self, X, mu: float) -> dict:
        x, lam = self.full_x(X), float(X[-1])
        lin = self._linearise(X, mu)
        out = dict(self.family.record(x, lam, mu))
        out.update(
            {
                self.family.lam: lam,
                self.family.mu: float(mu),
                "g": float(lin.F[-1]),
                "null_vector": lin.v / np.linalg.norm(lin.v),
            }
        )
        if self.kind == "fold":
            out["cusp_test"] = lin.cusp
        return out

    def test_functions(self, X, mu: float) -> dict:
        """The cusp coefficient w^T R_xx[v, v] / (|v|^2 |w|) of a fold curve (its sign
        change is located by the engine like its own test functions)."""
        return {"cusp": self._linearise(X, mu).cusp} if self.kind == "fold" else {}

    def _linearise(self, X, mu: float) -> _Linearisation:
        X = np.asarray(X, dtype=float)
        key = (X.tobytes(), float(mu), None if self.b is None else self.b.tobytes())
        if self._cache_key == key:
            assert self._cache is not None  # set together with its key
            return self._cache
        if self.b is None:
            raise RuntimeError("call init_borders before evaluating the curve")
        x, lam = self.full_x(X), float(X[-1])
        fam = self.family
        R_x, R_lam, R_mu = fam.jacobian(
            x, lam, mu, with_mu=self.n_free > 0 or self.difference != "central"
        )
        R = fam.residual(x, lam, mu)
        v, w, g = self.null_vectors(self.matrix(R_x))
        V, W = np.zeros(self.n), np.zeros(self.n)
        V[self.crit], W[self.crit] = v, w
        eps = self.fd_step * max(1.0, float(np.max(np.abs(x)))) / np.linalg.norm(V)
        plus = fam.jacobian(x + eps * V, lam, mu)
        if self.difference == "central":
            minus, h = fam.jacobian(x - eps * V, lam, mu), 2.0 * eps
        else:
            minus, h = (R_x, R_lam, R_mu), eps
        grad_x = -(plus[0] - minus[0]).T @ W / h  # (MA3-4)
        g_lam = -W @ (plus[1] - minus[1]) / h
        g_mu = -W @ (plus[2] - minus[2]) / h
        f = self.free
        J = bordered_matrix(_block(R_x, f, f), R_lam[f], np.append(grad_x[f], g_lam))
        J_mu = np.append(R_mu[f] if self.n_free else np.zeros(0), g_mu)
        cusp = float(-grad_x @ V) / (float(V @ V) * float(np.linalg.norm(W)))
        self._cache = _Linearisation(np.append(R[f], g), J, J_mu, v, w, cusp)
        self._cache_key = key
        return self._cache


def _block(M, rows: np.ndarray, cols: np.ndarray):
    """M[rows][:, cols] for boolean masks, dense or sparse; M itself when both are
    all True."""
    if rows.all() and cols.all():
        return M
    return M[rows][:, cols] if sp.issparse(M) else M[np.ix_(rows, cols)]


def _positions(indices, mask: np.ndarray):
    """Positions among the True entries of ``mask`` of the ``indices`` inside it (None
    for None)."""
    if indices is None:
        return None
    return np.flatnonzero(np.isin(np.flatnonzero(mask), indices))


def _mask(name: str, value, n: int, default: bool) -> np.ndarray:
    if value is None:
        return np.full(n, default)
    value = np.asarray(value)
    if value.dtype == bool:
        if value.shape != (n,):
            raise BadInput(f"{name} must have shape ({n},) as booleans, got {value.shape}")
        return value.copy()
    mask = np.zeros(n, bool)
    if value.size and (value.min() < 0 or value.max() >= n):
        raise BadInput(f"{name} indices must lie in [0, {n - 1}], got {value!r}")
    mask[value.astype(int)] = True
    return mask


__all__ = ["CURVE_KINDS", "DIFFERENCES", "FD_STEP", "SingularityCurve"]
