"""Harmonic balance of any MechanicalSystem, with exact Jacobian and Hill stability.

The periodic response of r(q, v, a, tau) = 0 (solvers.protocol) with response frequency
w = Omega / p (p = 2 for the parametric resonance of the paper: the base excitation then
enters at harmonic 2) is sought as the truncated real Fourier series

    q(tau) = X_0 + sum_{k=1}^{H} X_k^c cos(k theta) + X_k^s sin(k theta),  theta = w tau,
                                                                            # Eq. (HB1)
    v = w dq/dtheta,  a = w^2 d^2q/dtheta^2,

and the residual is projected on the same 2H + 1 functions (Galerkin):

    R_0 = <r>,  R_k^c = 2 <r cos k theta>,  R_k^s = 2 <r sin k theta>,      # Eq. (HB2)

with <.> the mean over N equispaced phases theta_j = 2 pi j / N (alternating
frequency-time, Cameron & Griffin 1989; real FFTs numpy.fft.rfft / irfft). The unknowns
are ordered DOF-major, x[i m + k] = X_k[i] / dof_scale[i] with m = 2H + 1 and k running
over [const, cos 1, sin 1, ..., cos H, sin H], and the residual rows likewise, multiplied
by the per-DOF ``residual_scale``. DOF-major order keeps the Jacobian of a
finite-element model banded (bandwidth m times that of its tangent), so SuperLU's
default column ordering finds a fill-in close to the banded optimum: at 16 elements,
H = 30 its factorisation takes 0.14 s against 1.06 s in harmonic-major order.

Number of samples. N >= 4H + 1 is required, and the default is the smallest power of two
>= 4H + 1 (at least 8). Reasons: (i) a cubic nonlinearity of an H-harmonic signal has
harmonics up to 3H, which alias onto harmonics <= H only if N <= 4H, so N >= 4H + 1 makes
the projection exact for cubic terms (the Duffing tests check the single-harmonic closed
form to round-off); NLvib uses the same N = 4H + 1; (ii) the exact Jacobian below needs
the DFT bins of the time-domain tangents up to 2H < N / 2. The beam models are not
polynomial (trigonometric functions of the rotation, the nested integrals of Eq. 11), but
their spectra decay like Bessel functions J_n(A) of the amplitude A <= 3 pi / 4, so the
aliasing error of the power of two above 4H + 1 is at round-off for every H >= 5;
tests/test_hb.py checks that doubling N changes the residual of a large-amplitude modal
state by less than 1e-12 relative.

Exact Jacobian (NLvib-style, built from the time-domain tangents). With K_j, C_j, M_j the
tangents dr/dq, dr/dv, dr/da at the samples and G[F] the Galerkin matrix of a sampled
matrix function F (the projection of F e_l on e_k, e_k the basis functions of (HB1),
computed from the DFT bins of each
entry's time series through the product formulas of cos/sin),

    dR/dX = G[K] + G[C] D + G[M] D^2,                                         # Eq. (HB3)

D the derivative in coefficient space (w k on the 2x2 block of harmonic k). Omega enters
the residual only through w (the forcing phase Omega tau_j = p theta_j is fixed), so

    dR/dOmega = P[(C_j v_j + 2 M_j a_j) / Omega],                             # Eq. (HB4)

P the projection (HB2). Other continuation parameters (a_x, Gamma...) enter the protocol
only through ``with_params``; their derivative is a central difference of the residual in
that one scalar (exact to round-off for the parameters that enter affinely, as a_x,
Gamma, c_d, eta_d do in both beam models), the only finite difference here.

Half-period symmetry (``odd_dofs``). The beam is symmetric under the mirror w -> -w, and
with p = 2 its forcing is periodic with half the response period, so the trivial solution
and the whole period-2 branch of the parametric resonance satisfy

    q_i(tau + T / 2) = -q_i(tau) for the mirror-odd DOFs (w, theta; every modal q_k),
    q_i(tau + T / 2) = +q_i(tau) for the others (u),                      # Eq. (HB5)

i.e. the odd DOFs carry only odd harmonics of w and the others only even ones. Given
``odd_dofs``, the unknowns (and residual rows) are restricted to that subspace, which the
residual maps into itself: half the unknowns, and the continuation no longer sees the
symmetry-breaking bifurcations. Those are not physical at 0.20 g (the modal shooting has
none) but the truncation creates them: at 16 elements and H = 20 the FE branch had a
branch point at Omega = 3.7435 whose null vector lies entirely (1 - 1.6e-8) in the
complementary subspace, on harmonics 6-12. Hill's stability is still computed in the full
basis, so a perturbation that breaks the symmetry is seen as an instability.

Harmonics per DOF (``dof_harmonics``). A DOF i may carry only its first H_i <= H
harmonics: its higher coefficients are no unknowns and its residual is projected on the
same H_i harmonics (Galerkin), so the system stays square; the samples follow the largest
H. The finite-element beam needs it: its centreline u, w (u' = (1 + eps) cos theta - 1,
w' = (1 + eps) sin theta) and its resultants are nonlinear functions of the rotation,
with wider spectra, whereas the modal model carries the rotation alone and integrates
the centreline exactly. Truncating u, w at the rotation's H is what made the FE branch
converge more slowly in H than the modal one (README).

Algebraic DOFs (``system.algebraic_dofs``, optional). A system may declare DOFs y whose
residual rows read r_y = g(q, v) - y, with y absent from g and from every mass and rate
term: the resultants of the mixed finite-element form (fem.model, ``mixed``). Their
harmonics stay unknowns of Newton's method (so that, as in the mixed-integration-point
Newton of Magisano, Leonetti & Garcea 2017, the tangent carries the linearly updated
resultants instead of D e(q) recomputed at a poor iterate), but Hill's problem, posed at a
converged orbit, eliminates them: their rows hold no acceleration and the other rows no
rate of y, so with S = J0_yy^{-1} (diagonal, -I for unit scales)

    J0' = J0_qq - J0_qy S J0_yq,  J1' = J1_qq - J0_qy S J1_yq,  J2' = J2_qq,    # Eq. (HB6)

the exact Hill problem of the other DOFs, without the infinite eigenvalues of the
massless rows and with fewer unknowns.

Structure. Each nonzero (i, j) of the time-domain tangent pattern gives a dense
(2H + 1) x (2H + 1) block coupling the harmonics of DOFs i and j, so a sparse
(finite-element) tangent gives a sparse Jacobian with nnz = nnz(K) (2H + 1)^2 and a
bandwidth (2H + 1) times that of K (DOF-major order); the CSR index arrays are built once per pattern and
reused. Dense (modal) tangents give a dense Jacobian.
"""
from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.interpolate
import scipy.optimize
import scipy.sparse as sp

from solvers._hb_kernels import accumulate_galerkin, galerkin_fill, galerkin_pattern
from solvers.floquet import classify
from solvers.hill import HillOptions, HillResult, hill_floquet
from solvers.linalg import linear_solve, read_only, schur_complement
from solvers.observables import maximum_keys, observables_of, observe, orbit_observables_of
from solvers.peaks import parabolic_minimum

log = logging.getLogger(__name__)


#: Phase tolerance of the located maxima of the observables (the value's error is quadratic
#: in it), and
#: the span of the three phases below which they are converged
PEAK_PHASE_TOL = 1e-9
PEAK_PHASE_SPAN = 1e-6


def default_n_samples(n_harmonics: int) -> int:
    """The smallest power of two >= 4H + 1, at least 8 (see the module docstring)."""
    return max(8, 1 << math.ceil(math.log2(4 * n_harmonics + 1)))


def _refined_max(samples: np.ndarray, value) -> float:
    """The maximum of a smooth periodic function of the phase: the largest of its
    equispaced ``samples``, refined from it and its two neighbours by successive
    parabolic interpolation on ``value(theta)`` to 1e-9 in theta (the value is quadratic
    in that error); Brent's bounded search over the neighbouring phases where the
    parabola fails (a flat or kinked top)."""
    d_theta = 2.0 * np.pi / samples.size
    j = int(np.argmax(samples))
    x = [(j - 1) * d_theta, j * d_theta, (j + 1) * d_theta]
    y = [-samples[j - 1], -samples[j], -samples[(j + 1) % samples.size]]
    try:
        return -parabolic_minimum(lambda theta, _: -value(theta), x, y, (x[0], x[2]),
                                  PEAK_PHASE_TOL, span_tol=PEAK_PHASE_SPAN,
                                  noise_span=PEAK_PHASE_SPAN)[1]
    except ArithmeticError:
        res = scipy.optimize.minimize_scalar(lambda theta: -value(theta), bounds=(x[0], x[2]),
                                             method="bounded", options={"xatol": 1e-12})
        return float(max(samples[j], -res.fun))


def _trigonometric_value(spectrum: np.ndarray, theta: float) -> float:
    """The real trigonometric polynomial sum_k c_k exp(i k theta) + c.c. (the constant
    once) at phase theta, ``spectrum`` = (c_0, ..., c_H) as numpy's ``rfft`` divided by
    the number of samples (below the Nyquist frequency)."""
    terms = spectrum * np.exp(1j * np.arange(spectrum.size) * theta)
    return float(terms[0].real + 2.0 * terms[1:].real.sum())


# --- the Fourier basis -------------------------------------------------------------
class FourierBasis:
    """Real truncated Fourier basis, Eq. (HB1), on N equispaced phases.

    Coefficient arrays have the harmonics on the first axis, in the order
    [const, cos 1, sin 1, ..., cos H, sin H] (length m = 2H + 1); sampled arrays have time
    on the last axis.
    """

    def __init__(self, n_harmonics: int, n_samples: int):
        self.H = int(n_harmonics)
        self.N = int(n_samples)
        self.m = 2 * self.H + 1
        self.theta = 2.0 * np.pi * np.arange(self.N) / self.N
        self.k = np.arange(1, self.H + 1)
        #: the harmonic of each coefficient slot [const, cos 1, sin 1, ..., cos H, sin H]
        self.slot_harmonic = np.concatenate([[0], np.repeat(self.k, 2)])
        self._build_galerkin_tables()

    # transforms
    def to_time(self, X: np.ndarray, n_samples: int | None = None) -> np.ndarray:
        """Samples of the series (HB1), X (m, ...) -> (..., n) (n = N by default; a larger
        n is exact trigonometric interpolation)."""
        n = self.N if n_samples is None else int(n_samples)
        if n < self.m:        # irfft would silently drop the harmonics above n / 2
            raise ValueError(f"n_samples must be at least 2H + 1 = {self.m}, got {n}")
        X = np.asarray(X, dtype=float)
        Z = np.zeros((self.H + 1,) + X.shape[1:], dtype=complex)
        Z[0] = n * X[0]
        Z[1:] = 0.5 * n * (X[1::2] - 1j * X[2::2])
        return np.moveaxis(np.fft.irfft(Z, n=n, axis=0), 0, -1)

    def from_time(self, r: np.ndarray) -> np.ndarray:
        """Projection (HB2) of samples r (..., N) -> coefficients (m, ...)."""
        C = np.fft.rfft(np.asarray(r, dtype=float), axis=-1)[..., : self.H + 1] / self.N
        C = np.moveaxis(C, -1, 0)
        X = np.empty((self.m,) + C.shape[1:])
        X[0] = C[0].real
        X[1::2] = 2.0 * C[1:].real
        X[2::2] = -2.0 * C[1:].imag
        return X

    def derivative(self, X: np.ndarray, omega: float) -> np.ndarray:
        """Coefficients of d/dtau of the series with fundamental frequency omega."""
        kw = (omega * self.k).reshape((-1,) + (1,) * (X.ndim - 1))
        out = np.zeros_like(X)
        out[1::2] = kw * X[2::2]
        out[2::2] = -kw * X[1::2]
        return out

    def evaluate(self, X: np.ndarray, theta: float) -> np.ndarray:
        """The series (HB1) at one phase theta, X (m, n_dof) -> (n_dof,)."""
        ang = self.k * theta
        return X[0] + np.cos(ang) @ X[1::2] + np.sin(ang) @ X[2::2]

    # Galerkin matrices
    def _build_galerkin_tables(self) -> None:
        """Index/weight tables of the product formulas: with c_n = <F cos n theta>,
        s_n = <F sin n theta> (c_{-n} = c_n, s_{-n} = -s_n), the projection of
        F cos(l theta) / F sin(l theta) on cos(k theta) / sin(k theta) is
        cos-cos: c_{k-l} + c_{k+l};  sin-cos: s_{k+l} + s_{k-l};
        cos-sin: s_{l+k} + s_{l-k};  sin-sin: c_{k-l} - c_{k+l};
        the constant is cos(0 theta) with a row weight 1/2. Entry (k, l) of a block is
        flat index k m + l; the derivative D (w h on the 2x2 block of harmonic h) maps
        column l of G to column ``partner`` with factor ``d1`` (G D), and D^2 scales
        column l by ``d2`` (times w and w^2)."""
        H, m = self.H, self.m
        harm = self.slot_harmonic
        is_sin = np.zeros(m, dtype=bool)
        is_sin[2::2] = True
        k = harm[:, None] * np.ones((1, m), dtype=int)
        l = np.ones((m, 1), dtype=int) * harm[None, :]
        rs, cs = is_sin[:, None] & np.ones((1, m), bool), np.ones((m, 1), bool) & is_sin[None, :]
        n1 = np.where(~rs & cs, l - k, k - l)        # first term index
        n2 = k + l
        use_s = rs ^ cs                             # sin-cos and cos-sin use s
        w2 = np.where(rs & cs, -1.0, 1.0)
        row_weight = np.where(harm == 0, 0.5, 1.0)[:, None] * np.ones((1, m))
        offset = 2 * H                               # index n -> n + 2H in the full table
        base = np.where(use_s, 4 * H + 1, 0)        # s table follows the c table
        self._i1 = (base + n1 + offset).ravel()
        self._i2 = (base + n2 + offset).ravel()
        self._w1 = row_weight.ravel()
        self._w2 = (row_weight * w2).ravel()
        slot = np.arange(m)
        self.partner = np.where(slot == 0, 0, np.where(is_sin, slot - 1, slot + 1))
        self.d1 = np.where(slot == 0, 0.0, np.where(is_sin, harm, -harm)).astype(float)
        self.d2 = -(harm.astype(float) ** 2)

    def spectrum_table(self, F: np.ndarray) -> np.ndarray:
        """The DFT bins of sampled scalar functions F (P, N) that the Galerkin entries
        read: (P, 8H + 2), [c_n, n = -2H..2H; s_n, n = -2H..2H] (exact zeros beyond the
        mean for a constant row, e.g. a constant mass)."""
        F = np.asarray(F, dtype=float)
        constant = np.all(F == F[:, :1], axis=1)
        C = np.zeros((F.shape[0], 2 * self.H + 1), dtype=complex)
        C[constant, 0] = F[constant, 0]
        if not np.all(constant):
            C[~constant] = np.fft.rfft(F[~constant], axis=-1)[:, : 2 * self.H + 1] / self.N
        c, s = C.real, -C.imag
        return np.concatenate([c[:, :0:-1], c, -s[:, :0:-1], s], axis=1)

    def galerkin_entries(self, table: np.ndarray, p: np.ndarray, kl: np.ndarray,
                         out: np.ndarray | None = None, slot_factor: np.ndarray | None = None,
                         slot: np.ndarray | None = None, factor: float = 1.0,
                         nonzero: np.ndarray | None = None) -> np.ndarray:
        """Entries (p, kl) of the Galerkin blocks of the functions of ``table``
        (:meth:`spectrum_table`): block p, flat entry kl = k m + l; with ``out``, added
        to it times factor slot_factor[slot] (the column factors of G D and G D^2).
        ``nonzero``: the table's rows that are not all zero (:func:`nonzero_rows`; computed
        when not given), whose entries alone are summed."""
        out = np.zeros(np.size(p)) if out is None else out
        slot_factor = np.ones(1) if slot_factor is None else slot_factor
        slot = np.zeros(np.size(p), dtype=np.int64) if slot is None else slot
        nonzero = nonzero_rows(table) if nonzero is None else nonzero
        accumulate_galerkin(out, table, nonzero, p, kl, self._i1, self._w1, self._i2,
                            self._w2, slot_factor, slot, float(factor))
        return out

    def galerkin_block(self, rows, cols, pattern: dict, terms, omega: float, row_scale,
                       col_scale) -> np.ndarray:
        """The CSR data of sum_t factor_t G[X_t] D^order_t on a subspace pattern of
        ``HarmonicBalanceProblem._pattern_for`` (tangent entries ``rows``, ``cols``),
        rows and columns scaled by the DOF scales; ``terms``: (spectrum table, its
        nonzero rows, order 0-2, factor) per term, D at frequency ``omega``
        (solvers._hb_kernels galerkin_fill)."""
        return galerkin_fill(
            rows, cols, pattern["order"], self.m, pattern["row_sub"], pattern["col_sub"],
            pattern["indices"].size, tuple(t[0] for t in terms), tuple(t[1] for t in terms),
            np.array([t[2] for t in terms]), np.array([t[3] for t in terms], dtype=float),
            self._i1, self._w1, self._i2, self._w2, self.partner, omega * self.d1,
            omega * omega * self.d2, row_scale, col_scale)

    def galerkin(self, F: np.ndarray) -> np.ndarray:
        """Galerkin matrices of sampled scalar functions, F (P, N) -> (P, m, m), exact for
        the discrete projection (HB2) since 2H < N / 2."""
        P, mm = F.shape[0], self.m * self.m
        p, kl = np.divmod(np.arange(P * mm), mm)
        return self.galerkin_entries(self.spectrum_table(F), p, kl).reshape(P, self.m, self.m)


def nonzero_rows(table: np.ndarray) -> np.ndarray:
    """Rows of a spectrum table, or of sampled tangent entries, that are not all zero (a
    tangent entry that vanishes on the whole orbit, as most of a lumped mass, adds
    nothing to any Galerkin entry)."""
    return np.any(table != 0.0, axis=1)


# --- time-domain tangents on a fixed pattern ------------------------------------------
@dataclass
class _Tangents:
    """Entries (rows[p], cols[p]) of dr/dq, dr/dv, dr/da at every sample, (P, N) each."""

    rows: np.ndarray
    cols: np.ndarray
    K: np.ndarray
    C: np.ndarray
    M: np.ndarray
    sparse: bool


def _sample_tangents(system, Q, V, A, tau) -> _Tangents:
    """dr/dq, dr/dv, dr/da at every sample on the union of their sparsity patterns."""
    n, N = Q.shape
    if hasattr(system, "jacobians_batch"):
        return _batch_tangents(system.jacobians_batch(Q, V, A, tau), n, N)
    mats = [system.jacobians(Q[:, j], V[:, j], A[:, j], float(tau[j])) for j in range(N)]
    if not any(sp.issparse(M) for trio in mats for M in trio):
        stack = np.asarray(mats, dtype=float)                       # (N, 3, n, n)
        vals = stack.reshape(N, 3, n * n).transpose(1, 2, 0)
        rows, cols = np.divmod(np.arange(n * n), n)
        return _Tangents(rows, cols, vals[0], vals[1], vals[2], sparse=False)
    coo = [[sp.coo_matrix(M) for M in trio] for trio in mats]
    keys = [[c.row.astype(np.int64) * n + c.col for c in trio] for trio in coo]
    union = np.unique(np.concatenate([k for trio in keys for k in trio]))
    vals = np.zeros((3, union.size, N))
    for j in range(N):
        for t in range(3):
            np.add.at(vals[t, :, j], np.searchsorted(union, keys[j][t]), coo[j][t].data)
    rows, cols = np.divmod(union, n)
    return _Tangents(rows, cols, vals[0], vals[1], vals[2], sparse=True)


def _batch_tangents(batch, n: int, N: int) -> _Tangents:
    """The optional batched format: an object with CSR ``indptr``, ``indices`` common to
    all samples and data arrays ``dq``, ``dv`` (nnz, N) and ``da`` (nnz, N) or (nnz,)
    (constant mass), as solvers.protocol.BatchJacobians (dense with its ``dense`` flag,
    the modal model's)."""
    rows = np.repeat(np.arange(n), np.diff(batch.indptr))
    M = np.asarray(batch.da, dtype=float)
    M = np.broadcast_to(M[:, None], (M.size, N)) if M.ndim == 1 else M
    return _Tangents(rows, np.asarray(batch.indices), np.asarray(batch.dq, dtype=float),
                     np.asarray(batch.dv, dtype=float), M,
                     sparse=not getattr(batch, "dense", False))


def _sample_residual(system, Q, V, A, tau) -> np.ndarray:
    if hasattr(system, "residual_batch"):
        return np.asarray(system.residual_batch(Q, V, A, tau), dtype=float)
    return np.stack([system.residual(Q[:, j], V[:, j], A[:, j], float(tau[j]))
                     for j in range(Q.shape[1])], axis=-1)


def _apply(rows, cols, values, X, n_dof) -> np.ndarray:
    """sum_p values[p, t] X[cols[p], t] into row rows[p]: sampled mat-vec, (n_dof, N)."""
    contrib = values * X[cols]
    scatter = sp.csr_matrix((np.ones(rows.size), (rows, np.arange(rows.size))),
                            shape=(n_dof, rows.size))
    return scatter @ contrib


# --- the problem -----------------------------------------------------------------------
@dataclass
class HBSolution:
    """Outcome of :meth:`HarmonicBalanceProblem.solve` (Newton at a fixed parameter)."""

    x: np.ndarray
    lam: float
    success: bool
    status: int
    message: str
    n_iter: int
    residual_norm: float
    step_norm: float


class HarmonicBalanceProblem:
    """Periodic orbits of a MechanicalSystem as an AlgebraicProblem R(x, lam) = 0.

    Implements :class:`solvers.protocol.AlgebraicProblem` with the Fourier coefficients
    (HB1) as unknowns and the projected residual (HB2) with its exact Jacobian (HB3, HB4).

    Parameters
    ----------
    system : MechanicalSystem (dense or sparse jacobians).
    n_harmonics : H >= 1, the harmonics of the response frequency w = Omega / p.
    p : response period over forcing period (integer >= 1; 2 for parametric resonance).
    parameter : the continued case field (``system.params``), "Omega" by default.
    n_samples : N >= 4H + 1 (default :func:`default_n_samples`).
    dof_scale : (n_dof,) typical size of each coordinate; x = coefficients / dof_scale.
    residual_scale : (n_dof,) row weights of the residual, or None (ones, the default).
        Row weights change what a residual tolerance means: weighting the rows of a
        finite-element beam by 1 / |diag K| (displacement units) would accept a trivial
        solution without its axial vibration (axial force errors of 0.05 show as 1e-10),
        which carries the whole parametric excitation, so the residual is kept in force
        units by default; its round-off floor there is ~1e-8 at large rotations with
        16 elements (EA ~ 1e7).
    hill : :class:`solvers.hill.HillOptions` of the stability analysis in :meth:`record`.
    n_fine : samples of the fine grid on which :meth:`record` looks for the maxima of the
        observables before refining each with a bounded scalar search (default
        max(256, 4 N)).
    odd_dofs : None (all harmonics), or (n_dof,) booleans marking the DOFs that change
        sign under the system's mirror symmetry (``lateral_dofs`` of the beam models):
        the unknowns are then restricted to the half-period symmetric subspace (HB5);
        needs p = 2.
    dof_harmonics : None (every DOF carries all H harmonics), or (n_dof,) integers in
        [1, H]: the harmonics of each DOF (see "Harmonics per DOF" above).

    A system with ``algebraic_dofs`` has those DOFs eliminated from Hill's problem
    (Eq. HB6). ``stability`` (attribute, True by default): whether :meth:`record` runs
    Hill's method; :func:`fill_stability` does it afterwards on chosen points.
    """

    def __init__(self, system, n_harmonics: int = 10, p: int = 2, parameter: str = "Omega",
                 n_samples: int | None = None, dof_scale=None, residual_scale=None,
                 hill: HillOptions | None = None, n_fine: int | None = None,
                 odd_dofs=None, dof_harmonics=None):
        _check_int("n_harmonics", n_harmonics, 1, 200)
        _check_int("p", p, 1, 64)
        fields = {f.name for f in dataclasses.fields(system.params)}
        if parameter not in fields:
            raise ValueError(f"parameter must be a field of the system's params "
                             f"{sorted(fields)}, got {parameter!r}")
        H = int(n_harmonics)
        N = default_n_samples(H) if n_samples is None else n_samples
        _check_int("n_samples", N, 4 * H + 1, 1 << 16)
        self.system = system
        self.n_dof = int(system.n_dof)
        self.p = int(p)
        self.parameter = parameter
        self.basis = FourierBasis(H, N)
        self.n_harmonics = H
        self.n_full = self.n_dof * self.basis.m
        self.odd_dofs = None if odd_dofs is None else _odd_dof_mask(odd_dofs, self.n_dof,
                                                                    self.p)
        self.dof_harmonics = _dof_harmonics(dof_harmonics, self.n_dof, H)
        truncated = _truncation(self.dof_harmonics, self.basis)
        symmetric = _symmetric_subspace(self.odd_dofs, self.basis, self.n_dof)
        self._kept = symmetric & truncated
        algebraic = np.repeat(_algebraic_mask(system, self.n_dof), self.basis.m)
        self._masks = {"kept": self._kept, "dropped": ~symmetric & truncated}
        for name in ("kept", "dropped"):             # Hill's blocks (Eq. HB6)
            self._masks[name + "_q"] = self._masks[name] & ~algebraic
            self._masks[name + "_y"] = self._masks[name] & algebraic
        self._algebraic = algebraic
        self.n_unknowns = int(np.count_nonzero(self._kept))
        self.dof_scale = _scale_vector("dof_scale", dof_scale, self.n_dof)
        self.residual_scale = _scale_vector("residual_scale", residual_scale, self.n_dof)
        self.hill_options = hill or HillOptions()
        self.stability = True
        self.n_fine = max(256, 4 * N) if n_fine is None else n_fine
        _check_int("n_fine", self.n_fine, 8, 1 << 20)
        self._cache_key = None
        self._cache_system = None
        self._pattern_key = None
        self._pattern = None
        self._linearisation_key = None
        self._linearisation_cache = None

    @classmethod
    def of(cls, system, n_harmonics: int, **options) -> "HarmonicBalanceProblem":
        """The problem with the system's own harmonics per DOF when it has
        ``harmonics_per_dof(H)`` (the FE beam: its rotations carry n_harmonics, its
        centreline more), else n_harmonics for every DOF; the basis is the largest.
        ``options``: the other arguments of the constructor."""
        if not hasattr(system, "harmonics_per_dof"):
            return cls(system, n_harmonics, **options)
        _check_int("n_harmonics", n_harmonics, 1, 200)
        counts = np.asarray(system.harmonics_per_dof(n_harmonics))
        if counts.max() > 200:
            raise ValueError(f"n_harmonics must be at most {n_harmonics * 200 // counts.max()} "
                             f"for this model, whose DOFs carry up to {counts.max()} harmonics "
                             f"at n_harmonics={n_harmonics} (the basis allows 200)")
        return cls(system, int(counts.max()), dof_harmonics=counts, **options)

    # --- coordinates ---------------------------------------------------------------
    @property
    def symmetric(self) -> bool:
        """True when the unknowns are restricted to the symmetric subspace (HB5)."""
        return self.odd_dofs is not None

    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """Physical coefficients X (m, n_dof) of the unknowns x (zeros outside the
        symmetric subspace)."""
        full = np.zeros(self.n_full)
        full[self._kept] = np.asarray(x, dtype=float)
        return full.reshape(self.n_dof, self.basis.m).T * self.dof_scale

    def unknowns(self, X: np.ndarray) -> np.ndarray:
        """Unknowns x of physical coefficients X (m, n_dof); with ``odd_dofs`` the
        components outside the symmetric subspace are dropped."""
        X = np.asarray(X, dtype=float)
        if X.shape != (self.basis.m, self.n_dof):
            raise ValueError(f"X must have shape ({self.basis.m}, {self.n_dof}), got {X.shape}")
        return (X / self.dof_scale).T.ravel()[self._kept]

    def system_at(self, lam: float):
        """The system with the continued parameter set to lam (the last one is cached)."""
        lam = float(lam)
        if self._cache_key != lam:
            self._cache_system = self.system.with_params(**{self.parameter: lam})
            self._cache_key = lam
        return self._cache_system

    def frequency(self, lam: float) -> float:
        """w = Omega / p, the response frequency."""
        return self.system_at(lam).params.Omega / self.p

    def period(self, lam: float) -> float:
        """T = p 2 pi / Omega, the response period."""
        return 2.0 * np.pi / self.frequency(lam)

    #: The residual (AFT: two FFTs and the batched model residual) costs a tenth of the
    #: Jacobian and its factorisation or less: the corrector may take chord updates.
    cheap_residual = True

    @property
    def has_algebraic(self) -> bool:
        """True when the system declares algebraic DOFs (Eq. HB6)."""
        return bool(self._algebraic.any())

    @property
    def eliminable(self) -> np.ndarray | None:
        """Indices of the unknowns that are harmonics of algebraic DOFs: their block of
        the Jacobian is diagonal (-residual_scale dof_scale, Eq. HB6), so every linear
        solve condenses them out first (solvers.linalg); None without algebraic DOFs."""
        if not self.has_algebraic:
            return None
        return np.flatnonzero(self._algebraic[self._kept])

    def states(self, x: np.ndarray, lam: float, n_samples: int | None = None):
        """(tau, q, v, a) at n_samples (default N) phases of one response period."""
        X = self.coefficients(x)
        w = self.frequency(lam)
        b = self.basis
        DX = b.derivative(X, w)
        n = b.N if n_samples is None else int(n_samples)
        tau = 2.0 * np.pi * np.arange(n) / n / w
        return tau, b.to_time(X, n), b.to_time(DX, n), b.to_time(b.derivative(DX, w), n)

    # --- AlgebraicProblem ------------------------------------------------------------
    def residual(self, x: np.ndarray, lam: float) -> np.ndarray:
        """Projected residual (HB2), scaled by ``residual_scale``, shape (n_unknowns,)."""
        tau, Q, V, A = self.states(x, lam)
        r = _sample_residual(self.system_at(lam), Q, V, A, tau)
        return (self.basis.from_time(r) * self.residual_scale).T.ravel()[self._kept]

    def jacobian(self, x: np.ndarray, lam: float):
        """(dR/dx, dR/dlam): Eq. (HB3) in the scaled unknowns and Eq. (HB4)."""
        tau, Q, V, A = self.states(x, lam)
        entry = self._linearisation(x, lam, (tau, Q, V, A))
        J0 = self._block(entry, "kept", "kept", "J0", self.frequency(lam))
        return J0, self._dR_dlam(x, lam, entry["tan"], Q, V, A)

    def jacobian_operator(self, x: np.ndarray, lam: float):
        """``apply(dx, dlam) = dR/dx dx + dR/dlam dlam`` at (x, lam) (Eqs. HB3, HB4)
        without assembling dR/dx: the sampled tangents applied to the samples of dx and
        of its two derivatives, projected (HB2), which is the Jacobian's product exactly
        (its Galerkin entries are the same projection). 2-3 ms a product on the
        3-element order-4 FE beam at H = 30, where the Jacobian takes 55 ms and its
        factorisation as long (AlgebraicProblem item 8)."""
        tau, Q, V, A = self.states(x, lam)
        tan = _sample_tangents(self.system_at(lam), Q, V, A, tau)
        dR_dlam = self._dR_dlam(x, lam, tan, Q, V, A)
        b, w = self.basis, self.frequency(lam)
        # the entries that are not zero on the whole orbit (of the FE beam's lumped mass
        # 36 of 1440, of its damping 424)
        kept = [nonzero_rows(values) for values in (tan.K, tan.C, tan.M)]
        terms = [(tan.rows[k], tan.cols[k], values[k])
                 for k, values in zip(kept, (tan.K, tan.C, tan.M))]

        def apply(dx: np.ndarray, dlam: float) -> np.ndarray:
            X = self.coefficients(dx)
            DX = b.derivative(X, w)
            s = sum(_apply(rows, cols, values, b.to_time(Y), self.n_dof)
                    for (rows, cols, values), Y in zip(terms, (X, DX, b.derivative(DX, w))))
            product = (b.from_time(s) * self.residual_scale).T.ravel()[self._kept]
            return product + dR_dlam * float(dlam)

        return apply

    def parameter_derivative(self, x: np.ndarray, lam: float) -> np.ndarray:
        """dR/dlam alone (HB4), without assembling dR/dx when lam is not Omega."""
        if self.parameter == "Omega":
            return self.jacobian(x, lam)[1]
        return self._dR_dlam(x, lam, None, None, None, None)

    def _linearisation(self, x, lam, states=None) -> dict:
        """Time-domain tangents on the orbit and the DFT tables of their entries (and the
        Jacobian once assembled). The last evaluation is cached, so that ``record``
        (Hill) at the point the corrector just accepted reuses them."""
        key = (np.asarray(x, dtype=float).tobytes(), float(lam))
        if key != self._linearisation_key:
            tau, Q, V, A = self.states(x, lam) if states is None else states
            tan = _sample_tangents(self.system_at(lam), Q, V, A, tau)
            tables = {name: self.basis.spectrum_table(getattr(tan, name))
                      for name in ("K", "C", "M")}
            self._linearisation_cache = {
                "tan": tan, "tables": tables,
                "nonzero": {name: nonzero_rows(t) for name, t in tables.items()}}
            self._linearisation_key = key
        return self._linearisation_cache

    def _dR_dlam(self, x, lam, tan: _Tangents, Q, V, A) -> np.ndarray:
        if self.parameter == "Omega":
            s = (_apply(tan.rows, tan.cols, tan.C, V, self.n_dof)
                 + 2.0 * _apply(tan.rows, tan.cols, tan.M, A, self.n_dof)) / float(lam)
            return (self.basis.from_time(s) * self.residual_scale).T.ravel()[self._kept]  # (HB4)
        h = 1e-6 * max(1.0, abs(float(lam)))
        return (self.residual(x, lam + h) - self.residual(x, lam - h)) / (2.0 * h)

    def record(self, x: np.ndarray, lam: float) -> dict:
        """Omega, the maxima of the observables over the orbit, Hill's multipliers, the
        stability flag and the harmonic-tail convergence indicator of a converged point (the
        stability only when ``stability`` is True; :func:`fill_stability` adds it to a
        finished branch)."""
        X = self.coefficients(x)
        system = self.system_at(lam)
        out = {"Omega": float(system.params.Omega), self.parameter: float(lam),
               "period": self.period(lam)}
        out.update(self.observable_maxima(x, lam))
        if self.stability:
            out.update(self.stability_record(x, lam))
        out.update(hb_tail=harmonic_tail(X), n_harmonics=self.n_harmonics, p=self.p)
        return out

    def stability_record(self, x: np.ndarray, lam: float) -> dict:
        """Hill's multipliers, exponents, largest modulus, stable flag and classification.
        When Hill's method fails (no resolved exponent: far too few harmonics) the point
        keeps stable None and the reason under ``stability``."""
        try:
            hill = self.hill(x, lam)
        except ValueError as err:        # the point stands; only its stability is unknown
            log.warning("Hill's method failed at %s=%.8g: %s", self.parameter, lam, err)
            return dict(multipliers=np.empty(0, dtype=complex),
                        exponents=np.empty(0, dtype=complex), max_abs_multiplier=math.nan,
                        stable=None, stability=f"unknown ({err})")
        return dict(multipliers=hill.multipliers, exponents=hill.exponents,
                    max_abs_multiplier=hill.max_abs_multiplier, stable=hill.stable,
                    stability=classify(hill.multipliers, self.hill_options.stability_tol))

    # --- analysis of a solution ----------------------------------------------------
    def hill_matrices(self, x: np.ndarray, lam: float) -> list:
        """Hill's problem (solvers.hill Eq. H1) in the scaled full basis, as a list of
        (J0, J1, J2, mask) diagonal blocks: one block of the unknowns (the whole basis),
        or with ``odd_dofs`` the symmetric subspace (HB5) and its complement, which the
        linearisation about a symmetric orbit does not couple. Both are kept:
        perturbations that break the symmetry belong to the stability question. The J0
        block of the unknowns is the Jacobian the corrector just used."""
        entry = self._linearisation(x, lam)
        w = self.frequency(lam)
        subspaces = ("kept", "dropped") if self.symmetric else ("kept",)
        return [tuple(self._hill_block(entry, name, J, w) for J in ("J0", "J1", "J2"))
                + (self._masks[name + "_q"],) for name in subspaces]

    def hill(self, x: np.ndarray, lam: float) -> HillResult:
        """Floquet exponents and multipliers over the response period by Hill's method."""
        return hill_floquet(self.hill_matrices(x, lam), self.n_dof, self.n_harmonics,
                            self.frequency(lam), self.hill_options)

    def orbit(self, x: np.ndarray, lam: float, n_t: int = 256):
        """(tau, q, v) of the orbit at n_t phases of one response period, time last."""
        tau, Q, V, _ = self.states(x, lam, n_t)
        return tau, Q, V

    @property
    def observable_keys(self) -> tuple:
        """The keys of :meth:`observable_maxima`: the system's observables, then its orbit
        observables."""
        return maximum_keys(self.system)

    def observable_maxima(self, x: np.ndarray, lam: float) -> dict:
        """The maximum over the orbit of every observable of the system
        (solvers.observables), under its ``key``: located on the fine grid, then refined
        by successive parabolic interpolation on the series (HB1) between the
        neighbouring grid phases (:func:`_refined_max`). The system's orbit observables
        (protocol item 12) follow, each projected on the retained harmonics and refined
        the same way on that trigonometric series."""
        X = self.coefficients(x)
        system = self.system_at(lam)
        samples = observe(system, self.basis.to_time(X, self.n_fine))
        out = {}
        for i, ob in enumerate(observables_of(system)):
            def value(theta, i=i, ob=ob):
                return ob.measure(observe(system, self.basis.evaluate(X, theta))[i])

            out[ob.key] = _refined_max(ob.measure(samples[i]), value)
        orbit = orbit_observables_of(system)
        if orbit:
            # projected on the retained harmonics, where harmonic balance enforces the
            # equations (above them the truncated orbit's residual is not zero: kept, it
            # made the modal model's recovered value at H = 40, N = 20 4e-6 off,
            # projected 4e-8)
            tau, Q, V, A = self.states(x, lam)
            histories = system.observe_orbit(Q, V, A, tau, self.frequency(lam))
            for ob, history in zip(orbit, histories):
                spectrum = np.fft.rfft(history)[: self.basis.H + 1] / history.size
                fine = np.fft.irfft(spectrum * self.n_fine, n=self.n_fine)
                out[ob.key] = _refined_max(
                    ob.measure(fine),
                    lambda theta, ob=ob, c=spectrum: ob.measure(_trigonometric_value(c, theta)))
        return out

    # --- Newton at a fixed parameter and initial guesses --------------------------------
    def solve(self, x0: np.ndarray, lam: float, tol: float = 1e-10,
              max_iter: int = 30) -> HBSolution:
        """Newton's method on R(x, lam) = 0 at fixed lam.

        Converged when the correction satisfies |dx|_inf <= tol max(1, |x|_inf); a failure
        (no convergence in max_iter, non-finite residual, singular Jacobian) returns
        success False with the reason, the last iterate kept only for diagnosis.
        """
        x = np.array(x0, dtype=float)
        step = np.inf
        for it in range(1, max_iter + 1):
            R = self.residual(x, lam)
            if not np.all(np.isfinite(R)):
                return self._failed(x, lam, it, np.inf, step, "non-finite residual")
            J, _ = self.jacobian(x, lam)
            try:
                dx = linear_solve(J, -R, self.eliminable)
            except (np.linalg.LinAlgError, RuntimeError) as err:
                return self._failed(x, lam, it, np.linalg.norm(R), step,
                                    f"singular Jacobian ({err})")
            x += dx
            step = float(np.max(np.abs(dx)))
            if step <= tol * max(1.0, float(np.max(np.abs(x)))):
                res = float(np.linalg.norm(self.residual(x, lam)))
                return HBSolution(x, float(lam), True, 0, "converged", it, res, step)
        return self._failed(x, lam, max_iter, np.linalg.norm(self.residual(x, lam)), step,
                            f"no convergence in {max_iter} iterations")

    def _failed(self, x, lam, it, res, step, why) -> HBSolution:
        message = (f"harmonic balance Newton failed at {self.parameter}={lam:.8g} "
                   f"(H={self.n_harmonics}, iteration {it}): {why}; |R|={res:.3g}, "
                   f"last |dx|={step:.3g}")
        log.warning(message)
        return HBSolution(x, float(lam), False, 1, message, it, float(res), float(step))

    def guess_from_history(self, history, lam: float) -> np.ndarray:
        """Unknowns x from the last response period of a time history (solvers.results
        TimeHistory): the history is interpolated (cubic spline) at the N sample phases of
        the last period that starts at a whole number of forcing periods (so that the
        forcing phase matches tau = 0 of the series), then projected (HB2)."""
        Omega = self.system_at(lam).params.Omega
        T, T_f = self.period(lam), 2.0 * np.pi / Omega
        tau = np.asarray(history.tau)
        start = math.floor((tau[-1] - T) / T_f + 1e-9) * T_f
        if start < tau[0]:
            raise ValueError(f"the history (tau {tau[0]:.6g} to {tau[-1]:.6g}) is shorter than "
                             f"one response period T = {T:.6g}")
        spline = scipy.interpolate.CubicSpline(tau, history.q, axis=1)
        samples = spline(start + self.basis.theta / self.frequency(lam))
        return self.unknowns(self.basis.from_time(samples))

    # --- assembly --------------------------------------------------------------------
    def _hill_block(self, entry: dict, subspace: str, name: str, w: float):
        """Hill's matrix ``name`` (J0, J1, J2) on the non-algebraic DOFs of ``subspace``
        ("kept": the symmetric subspace HB5, or the whole basis; "dropped": its
        complement), with the algebraic DOFs of the same subspace condensed out
        (Eq. HB6). Sparse (CSR) for a sparse tangent pattern, else dense."""
        q = subspace + "_q"
        J = self._block(entry, q, q, name, w)
        if not self.has_algebraic or name == "J2":
            return J
        key = ("condensed", name, subspace)
        if key not in entry:
            y = subspace + "_y"
            d = self._y_diagonal(y)
            J_qy = self._block(entry, q, y, "J0", w)
            J_yq = self._block(entry, y, q, name, w)
            if sp.issparse(J):
                entry[key] = schur_complement(J, J_qy, d, J_yq)
            else:
                entry[key] = J - (J_qy / d) @ J_yq
        return entry[key]

    def _y_diagonal(self, y: str) -> np.ndarray:
        """The J0 block of the algebraic DOFs of ``y``, diagonal by the contract of
        Eq. (HB6): rows g - y give -residual_scale dof_scale of each coefficient's DOF."""
        dof = np.flatnonzero(self._masks[y]) // self.basis.m
        return -(self.residual_scale * self.dof_scale)[dof]

    def _block(self, entry: dict, rows: str, cols: str, name: str, w: float):
        """Hill's matrix ``name`` (J0, J1, J2: sum of factor G[X] D^order, Eqs. HB3, H1)
        on the ``rows`` and ``cols`` subspaces (keys of the masks), scaled rows and
        columns, computing only the Galerkin entries it holds (a quarter of them for the
        symmetric FE beam); cached with the linearisation ``entry``. Sparse (CSR) for a
        sparse tangent pattern, else dense."""
        if (name, rows, cols) in entry:
            return entry[(name, rows, cols)]
        tan, pat = entry["tan"], self._pattern_for(entry["tan"], rows, cols)
        terms = [(entry["tables"][t], entry["nonzero"][t], order, factor)
                 for t, order, factor in _HILL_TERMS[name]]
        data = self.basis.galerkin_block(tan.rows, tan.cols, pat, terms, w,
                                         self.residual_scale, self.dof_scale)
        J = sp.csr_matrix((data, pat["indices"], pat["indptr"]), shape=pat["shape"])
        entry[(name, rows, cols)] = J if entry["tan"].sparse else J.toarray()
        return entry[(name, rows, cols)]

    def _pattern_for(self, tan: _Tangents, rows: str, cols: str) -> dict:
        """The CSR pattern of the Galerkin blocks on the ``rows`` and ``cols`` subspaces
        (entry (k, l) of block p sits at row rows[p] m + k, column cols[p] m + l,
        DOF-major) and what walks it (solvers._hb_kernels galerkin_fill): the tangent
        entries sorted by (row, column) and the maps of the unknowns to the subspaces.
        Cached per tangent pattern."""
        key = (tan.rows.tobytes(), tan.cols.tobytes())
        if key != self._pattern_key:
            self._pattern = {}
            self._pattern_key = key
        if (rows, cols) not in self._pattern:
            m, r_mask, c_mask = self.basis.m, self._masks[rows], self._masks[cols]
            row_sub = np.where(r_mask, np.cumsum(r_mask) - 1, -1)   # full -> subspace
            col_sub = np.where(c_mask, np.cumsum(c_mask) - 1, -1)
            order = np.lexsort((tan.cols, tan.rows))
            C, counts = galerkin_pattern(tan.rows, tan.cols, order, m, row_sub, col_sub)
            # read-only: solvers.linalg then finds its plans for them by their memory
            indices, indptr = read_only(C.astype(np.int32),
                                        np.concatenate([[0], np.cumsum(counts)]).astype(np.int32))
            self._pattern[(rows, cols)] = {
                "order": order, "row_sub": row_sub, "col_sub": col_sub, "indices": indices,
                "indptr": indptr, "shape": (counts.size, int(c_mask.sum()))}
        return self._pattern[(rows, cols)]


#: The Hill matrices (solvers.hill Eq. H1; J0 is the Jacobian HB3) as sums of
#: factor G[X] D^order over the tangents X = K (dr/dq), C (dr/dv), M (dr/da).
_HILL_TERMS = {"J0": (("K", 0, 1.0), ("C", 1, 1.0), ("M", 2, 1.0)),
               "J1": (("C", 0, 1.0), ("M", 1, 2.0)),
               "J2": (("M", 0, 1.0),)}


def fill_stability(problem: HarmonicBalanceProblem, branch, stride: int = 8,
                   ahead: dict | None = None, specials: bool = True) -> int:
    """Hill's stability on a branch continued without it (``problem.stability`` False).

    Hill's method runs at every ``stride``-th point, the last one and every located
    special point; wherever two neighbouring evaluated points differ in stability (or
    one is unknown), at the point halfway between them, recursively (bisection), so that
    each change of stability is bracketed by adjacent evaluated points at the cost of
    log2(stride) evaluations. A point between two evaluated neighbours of the same
    stability takes it, marked ``stability: "bracketed (...)"`` with no multipliers: a
    multiplier that left and re-entered the unit circle within ``stride`` steps would be
    missed (Hill's cost, about 1 s per point of the default FE branch, is what this
    saves: 10 evaluations of its 51 points instead of 17 with stride 4 and every point
    between a change's neighbours). A marginal point (a multiplier on the unit circle
    within the tolerance: a fold or a branch point, where the stability changes) agrees
    with either neighbour: 8 evaluations instead of 10 on the 3-element order-4 branch
    at H = 30, whose fold would otherwise be bisected against its unstable side.
    ``ahead``: point index -> Future of ``problem.stability_record`` at that point,
    evaluations started while the branch was continued (analysis.frc_hb), used
    instead of evaluating again; ``specials`` False leaves the special points to
    :func:`special_point_stability`. Returns the number of Hill evaluations at points."""
    _check_int("stride", stride, 1, 1 << 20)
    points = branch.points
    done = {}
    ahead = ahead or {}

    def evaluate(i):
        if i not in done:
            done[i] = ahead[i].result() if i in ahead else \
                problem.stability_record(points[i].x, points[i].lam)
            points[i].record.update(done[i])
        return done[i]["stable"]

    def bracket(a, b):
        """Evaluated a < b: bisect down to adjacent points wherever they differ, else
        give the points between them the stability of both. A marginal end (a
        multiplier on the unit circle: a fold or branch point, where the stability
        changes) agrees with either."""
        if b - a < 2:
            return
        ends = [done[a], done[b]]
        decided = [e for e in ends if e["stability"] != "marginal"] or ends
        if any(e["stable"] is None for e in ends) \
                or any(e["stable"] != decided[0]["stable"] for e in decided):
            mid = (a + b) // 2
            evaluate(mid)
            bracket(a, mid)
            bracket(mid, b)
            return
        where = "at both neighbours" if len(decided) == 2 else "beside a marginal point"
        for i in range(a + 1, b):
            points[i].record.update(
                multipliers=np.empty(0, dtype=complex), exponents=np.empty(0, dtype=complex),
                max_abs_multiplier=math.nan, stable=decided[0]["stable"],
                stability=f"bracketed ({decided[0]['stability']} {where})")

    marks = sorted(set(range(0, len(points), stride)) | {len(points) - 1}
                   | {i for i, pt in enumerate(points) if pt.special})
    for i in marks:
        evaluate(i)
    for a, b in zip(marks, marks[1:]):
        bracket(a, b)
    if specials:
        special_point_stability(problem, branch)
    return len(done)


#: The keys of :meth:`HarmonicBalanceProblem.stability_record`.
STABILITY_KEYS = ("multipliers", "exponents", "max_abs_multiplier", "stable", "stability")


def special_point_stability(problem: HarmonicBalanceProblem, branch) -> None:
    """The stability of the special points of a branch whose points have theirs
    (:func:`fill_stability`): a special point's record takes that of the point it is,
    and Hill's method runs at one that is none of them (a stop bracketed beyond the
    last point)."""
    for sp_ in branch.special_points:
        same = [pt for pt in branch.points
                if pt.lam == sp_.lam and np.array_equal(pt.x, sp_.x)]
        if not same:
            sp_.record.update(problem.stability_record(sp_.x, sp_.lam))
        elif "stable" in same[0].record:
            sp_.record.update({key: same[0].record[key] for key in STABILITY_KEYS})


def harmonic_tail(X: np.ndarray, fraction: float = 0.1) -> float:
    """Share of the oscillating response carried by the highest harmonics:
    |X_k, k > H - ceil(fraction H)| / |X_k, k >= 1| (Frobenius norms; 0 for a constant).
    """
    H = (X.shape[0] - 1) // 2
    n_top = max(1, math.ceil(fraction * H))
    total = np.linalg.norm(X[1:])
    return float(np.linalg.norm(X[1 + 2 * (H - n_top):]) / total) if total > 0 else 0.0


def _algebraic_mask(system, n_dof: int) -> np.ndarray:
    """(n_dof,) booleans of the system's algebraic DOFs (Eq. HB6), none by default."""
    mask = np.asarray(getattr(system, "algebraic_dofs", np.zeros(n_dof, dtype=bool)))
    if mask.shape != (n_dof,) or mask.dtype != bool:
        raise ValueError(f"algebraic_dofs must be {n_dof} booleans, got {mask!r}")
    return mask


def _odd_dof_mask(odd_dofs, n_dof: int, p: int) -> np.ndarray:
    mask = np.asarray(odd_dofs)
    if mask.shape != (n_dof,) or mask.dtype != bool:
        raise ValueError(f"odd_dofs must be None or {n_dof} booleans, got {odd_dofs!r}")
    if p != 2:
        raise ValueError(f"odd_dofs (the half-period symmetry HB5) needs p = 2, got p={p}")
    return mask


def _symmetric_subspace(odd_dofs, basis: FourierBasis, n_dof: int) -> np.ndarray:
    """(n_dof m,) booleans of the DOF-major coefficients kept: all, or those of Eq. (HB5)
    (odd harmonics of the odd DOFs, even harmonics, the constant included, of the
    others)."""
    if odd_dofs is None:
        return np.ones(n_dof * basis.m, dtype=bool)
    odd_harmonic = basis.slot_harmonic % 2 == 1
    return (odd_dofs[:, None] == odd_harmonic[None, :]).ravel()


def _dof_harmonics(dof_harmonics, n_dof: int, H: int) -> np.ndarray:
    """(n_dof,) harmonics of each DOF: all H by default, else each in [1, H]."""
    if dof_harmonics is None:
        return np.full(n_dof, H)
    counts = np.asarray(dof_harmonics)
    if counts.shape != (n_dof,) or not np.issubdtype(counts.dtype, np.integer) \
            or counts.min() < 1 or counts.max() > H:
        raise ValueError(f"dof_harmonics must be None or {n_dof} integers in [1, {H}] "
                         f"(n_harmonics), got {dof_harmonics!r}")
    return counts.astype(int)


def _truncation(dof_harmonics: np.ndarray, basis: FourierBasis) -> np.ndarray:
    """(n_dof m,) booleans of the DOF-major coefficients within each DOF's harmonics."""
    return (basis.slot_harmonic[None, :] <= dof_harmonics[:, None]).ravel()


def _check_int(name: str, value, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")


def _scale_vector(name: str, value, n: int) -> np.ndarray:
    if value is None:
        return np.ones(n)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise ValueError(f"{name} must be None or {n} finite positive numbers, got {value!r}")
    return arr
