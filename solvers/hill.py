"""Hill's method: Floquet exponents of a periodic orbit from its harmonic-balance matrices.

Linearising r(q, v, a, tau) = 0 about a T-periodic orbit gives the linear periodic system

    M(t) y'' + C(t) y' + K(t) y = 0,    K = dr/dq, C = dr/dv, M = dr/da on the orbit.

Floquet's theorem gives solutions y = exp(lambda t) p(t) with p T-periodic. Expanding p in
the same truncated real Fourier basis as the harmonic balance (H harmonics of
w = 2 pi / T) and projecting (Galerkin) gives Hill's quadratic eigenvalue problem

    (J0 + lambda J1 + lambda^2 J2) P = 0,                                   # Eq. (H1)
    J0 = G[K] + G[C] D + G[M] D^2,  J1 = G[C] + 2 G[M] D,  J2 = G[M],

where G[.] is the Galerkin matrix of a time-varying matrix and D the derivative in
coefficient space; J0 is exactly the harmonic-balance Jacobian. It is solved in linear
(first-order) form A z = lambda B z, z = (P, lambda P), by shift-invert about a real shift
sigma: the eigenvalues mu of (A - sigma B)^{-1} B give lambda = sigma + 1 / mu, and
(A - sigma B) z = B y needs only a factorisation of Q(sigma) = J0 + sigma J1 + sigma^2 J2
(Eq. H2 below), so the near-massless rotary DOFs of a finite-element model (J_d ~ 1e-12,
J2 nearly singular) only send eigenvalues to mu ~ 0 instead of breaking the solve.

Selection of the meaningful exponents. The truncated problem has 2 n_dof (2H + 1)
eigenvalues: every Floquet exponent lambda appears with its copies lambda + i k w, whose
eigenvectors are the same p(t) with its spectrum shifted by k harmonics, plus spurious
eigenvalues of the truncation with eigenvectors piled up at the highest harmonics. Copies
share one multiplier exp(lambda T), so one copy per exponent is kept: following Lazarus &
Thomas (C. R. Mecanique 338, 2010, the eigenvector "symmetry" criterion, compared with the
smallest-imaginary-part criterion by Peletan et al., Nonlinear Dyn. 72, 2013), each
eigenvector is written in complex exponentials p = sum_k p_k exp(i k w t) and its spectral
centroid c = sum_k k |p_k|^2 / sum_k |p_k|^2 is computed; copies have centroids that differ
by integers. Eigenvalues are taken in order of increasing |c|, each one kept unless it is a
copy of one already kept (equal real part, imaginary parts a nonzero multiple of w apart;
this settles the tie of a real negative multiplier, whose two central copies a +- i w/2
have c = +-1/2), until 2 n_dof are kept; eigenvectors with |c| > H/2 (the truncation
artefacts) are never used. The imaginary-part criterion is not used because it fails for
stiff systems: the axial modes of the finite-element beam have frequencies ~5e3, far
beyond H w.

Two paths (:class:`HillOptions`): "dense" computes the whole spectrum (small problems, e.g.
the modal model), "sparse" only the ``n_eigs`` eigenvalues nearest the shift (ARPACK,
shift-invert with a sparse LU of Q(sigma); the finite-element model, whose mixed form's
resultants are eliminated inside the LU, Eq. H3 of :class:`HillBlock`, at a cost linear
in the mesh: benchmarks/bench_hb_scaling.py), and reports, among
the central copies found (|c| <= 1/2), the ``n_report`` of largest real part. Only central
copies are used because the off-centre ones are less accurate: at a branch point of the
FE trivial solution (16 elements, H = 20) the copy two harmonics away from lambda = -9e-9
sits at Re = +5e-6, enough to flag a false instability. The central copy of an exponent
family with imaginary part nu (mod w) lies at distance about sqrt(Re^2 + nu^2) from
sigma = 0, so the slow, lightly damped families of the lowest modes, which decide
stability, are among the eigenvalues nearest the shift; the heavily damped stiff families
(axial, shear, higher bending modes of the FE model, |Re lambda| >> 1) are left out. The
multipliers are exp(lambda T) over the response period T = 2 pi / w.

The module is long because it is one method: its block structure, the two paths with the
elimination of algebraic unknowns each needs, and the selection of copies both share.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from physics.errors import BadInput, ConvergenceFailure
from solvers.linalg import combine, factorization, without_stored_zeros

log = logging.getLogger(__name__)

HILL_METHODS = ("auto", "dense", "sparse")
CENTROID_SLACK = 1e-3  # sparse path: central copies |c| <= 1/2 + slack
SHIFT_NUDGE = 1e-3  # a singular Q(sigma) is retried at sigma + SHIFT_NUDGE w
#: The default shift, in units of the response frequency w (HillOptions ``shift``).
DEFAULT_SHIFT = 1e-2
COPY_TOL = 1e-7  # copies: equal real parts and imaginary parts k w apart, relative
#: ARPACK's relative tolerance on the shift-inverted eigenvalues (sparse path): 1e-12
#: moves no multiplier of the 4-element FE branch by more than 1e-14 and costs 15 % more
#: solves; the solves themselves are accurate to about 1e-11 (_refined_solve).
ARPACK_TOL = 1e-10


@dataclass(frozen=True)
class HillOptions:
    """Options of :func:`hill_floquet` (validated on construction).

    method : "dense" (whole spectrum), "sparse" (``n_eigs`` eigenvalues nearest ``shift``)
        or "auto" (dense when the linear form of every block has at most ``dense_max``
        unknowns).
    dense_max : the largest linear form, 2 x the block size (2 n_dof (2H + 1) for one
        block), solved densely by "auto": a dense eigensolution of 528 unknowns (the
        symmetric block of 16 FE elements at H = 5) takes 0.3 s, its sparse twin 0.02 s,
        and Hill's method runs at every point of a branch.
    n_eigs : eigenvalues computed by the sparse path. 24 and 40 give the same multipliers
        (to 2e-13) and stability at every point of the modal (N = 6, H = 30) and FE
        (default mesh, H = 20) branches at 0.15-0.25 g; 24 costs about 30 % less per FE
        point.
    n_report : exponents reported by the sparse path: the n_report of largest real part
        among the distinct ones found (a conjugate pair is never split), so that the
        reported set, and the period-doubling test of solvers.continuation built on it,
        does not change size from point to point.
    shift : the real shift sigma of the shift-invert transform; None (the default):
        DEFAULT_SHIFT w, off zero. Zero is an exact exponent at every fold and branch
        point of a branch (multiplier 1: Q(0) = J0 is singular there, with the branch's
        tangent or the bifurcating direction as null vector), and a solve with a
        singular Q is only as exact as its factorisation: the FE beam's frontal LU
        condenses stiff resultants whose round-off then becomes the near-zero
        exponent's error, growing with the mesh. Off zero Q(sigma) is regular and one
        refinement step makes its solves exact to round-off; the eigenvalues nearest
        the shift are the same.
    stability_tol : the orbit is unstable when the largest multiplier modulus exceeds
        1 + stability_tol. Converged Hill multipliers of the test problems match the
        monodromy matrix to 1e-8 (tests/test_hill.py), so 1e-6 flags only real growth.
    """

    method: str = "auto"
    dense_max: int = 300
    n_eigs: int = 24
    n_report: int = 8
    shift: float | None = None
    stability_tol: float = 1e-6

    def __post_init__(self):
        if self.method not in HILL_METHODS:
            raise BadInput(f"method must be one of {HILL_METHODS}, got {self.method!r}")
        if not (isinstance(self.dense_max, (int, np.integer)) and self.dense_max >= 2):
            raise BadInput(f"dense_max must be an integer >= 2, got {self.dense_max!r}")
        if not (isinstance(self.n_eigs, (int, np.integer)) and self.n_eigs >= 1):
            raise BadInput(f"n_eigs must be an integer >= 1, got {self.n_eigs!r}")
        if not (isinstance(self.n_report, (int, np.integer)) and self.n_report >= 1):
            raise BadInput(f"n_report must be an integer >= 1, got {self.n_report!r}")
        if self.shift is not None and not np.isfinite(self.shift):
            raise BadInput(f"shift must be a finite real number, got {self.shift!r}")
        if not (np.isfinite(self.stability_tol) and self.stability_tol >= 0):
            raise BadInput(
                f"stability_tol must be a finite number >= 0, got {self.stability_tol!r}"
            )


@dataclass
class HillResult:
    """Selected Floquet exponents and multipliers of one periodic orbit.

    Attributes
    ----------
    exponents : (n_sel,) complex, the selected exponents lambda (one copy each).
    multipliers : (n_sel,) complex, exp(lambda T) over the response period T.
    centroids : (n_sel,) spectral centroids of their eigenvectors (in harmonics).
    period : T = 2 pi / w.
    max_real_part : largest Re(lambda) used for the stability decision.
    max_abs_multiplier : exp(max_real_part T).
    stable : max_abs_multiplier <= 1 + stability_tol.
    method : "dense" or "sparse"; n_computed : eigenvalues computed.
    """

    exponents: np.ndarray
    multipliers: np.ndarray
    centroids: np.ndarray
    period: float
    max_real_part: float
    max_abs_multiplier: float
    stable: bool
    method: str
    n_computed: int


class HillBlock(NamedTuple):
    """One diagonal block of Hill's problem (Eq. H1) on a subspace of the basis.

    J0, J1, J2 : (size, size) dense or sparse matrices of the block's unknowns.
    mask : (n,) booleans of the block's basis functions, n = n_dof (2H + 1), in the
        DOF-major real basis of solvers.hb (index i (2H + 1) + k for DOF i and basis
        function k of [const, cos w t, sin w t, ..., cos H w t, sin H w t]); None: all.
    algebraic : None, or (size,) booleans of the unknowns that are harmonics of algebraic
        DOFs (the resultants of the mixed finite-element form, solvers.hb Eq. HB6): their
        block of J0 is diagonal and J1, J2 hold nothing in their columns (nor J2 in their
        rows), so that with Q = J0 + lambda J1 + lambda^2 J2 and y those unknowns

            Q' = Q_qq - J0_qy J0_yy^-1 Q_yq                                     # Eq. (H3)

        is Hill's quadratic of the others, whose exponents are computed; the eigenvectors
        are reported with zeros at the algebraic unknowns. The sparse path never forms
        Q' (dense within every element): Q'(sigma)^-1 b is the q-part of
        Q(sigma)^-1 (b, 0), solved by fronts with y condensed in them
        (solvers.linalg.frontal), the factorisation of Newton's Jacobian, which Q(0) = J0
        is on the block.
    """

    J0: Any
    J1: Any
    J2: Any
    mask: Any
    algebraic: Any = None


def hill_floquet(
    blocks, n_dof: int, n_harmonics: int, omega: float, options: HillOptions | None = None
) -> HillResult:
    """Floquet exponents and multipliers by Hill's method, Eq. (H1).

    Parameters
    ----------
    blocks : list of :class:`HillBlock` (or tuples (J0, J1, J2, mask[, algebraic])): the
        diagonal blocks of Hill's matrices on subspaces of the basis that the
        linearisation does not couple (one block of the whole basis, mask None, in
        general; the half-period symmetric subspace of solvers.hb and its complement for
        a symmetric orbit). Every family of copies lambda + i k w has members in every
        block it touches, so the sparse path asks each of B blocks for ceil(n_eigs / B)
        eigenvalues.
    n_dof, n_harmonics : sizes of the basis.
    omega : w, the fundamental frequency of the orbit (T = 2 pi / w).
    options : :class:`HillOptions`.
    """
    options = options or HillOptions()
    n = n_dof * (2 * n_harmonics + 1)
    blocks = [_check_block(block, n, n_dof, n_harmonics) for block in blocks]
    method = options.method
    if method == "auto":
        largest = max(int(np.count_nonzero(~block.algebraic)) for block in blocks)
        method = "dense" if 2 * largest <= options.dense_max else "sparse"
    k = -(-options.n_eigs // len(blocks))
    shift = DEFAULT_SHIFT * omega if options.shift is None else options.shift
    spectra = [_block_spectrum(method, block, k, shift, omega, n) for block in blocks]
    lam = np.concatenate([s[0] for s in spectra])
    P = np.hstack([s[1] for s in spectra])
    c = spectral_centroids(P, n_dof, n_harmonics)
    resolved = np.flatnonzero(np.isfinite(lam) & (np.abs(c) <= 0.5 * n_harmonics))
    if resolved.size == 0:
        raise ConvergenceFailure(
            "Hill's method found no resolved eigenvalue: increase n_eigs or n_harmonics"
        )
    candidates = resolved[np.argsort(np.abs(c[resolved]), kind="stable")]
    if method == "sparse":
        candidates = candidates[np.abs(c[candidates]) <= 0.5 + CENTROID_SLACK]
    chosen = _one_copy_each(lam, candidates, omega, 2 * n_dof)
    if chosen.size == 0:
        raise ConvergenceFailure(
            "Hill's method found no central eigenvalue among the "
            f"{lam.size} computed: increase n_eigs"
        )
    if method == "sparse":
        chosen = _rightmost(lam, chosen, options.n_report)
    T = 2.0 * np.pi / omega
    order = chosen[np.argsort(-lam[chosen].real, kind="stable")]
    max_re = float(np.max(lam[chosen].real))
    with np.errstate(over="ignore"):  # a wildly unstable orbit: inf is the answer
        max_mod = float(np.exp(max_re * T))
        multipliers = np.exp(lam[order] * T)
    return HillResult(
        exponents=lam[order],
        multipliers=multipliers,
        centroids=c[order],
        period=T,
        max_real_part=max_re,
        max_abs_multiplier=max_mod,
        stable=bool(max_mod <= 1.0 + options.stability_tol),
        method=method,
        n_computed=int(lam.size),
    )


def _check_block(block, n: int, n_dof: int, n_harmonics: int) -> HillBlock:
    block = HillBlock(*block)
    mask = np.ones(n, dtype=bool) if block.mask is None else np.asarray(block.mask, dtype=bool)
    size = int(mask.sum())
    algebraic = (
        np.zeros(size, dtype=bool)
        if block.algebraic is None
        else np.asarray(block.algebraic, dtype=bool)
    )
    if (
        mask.shape != (n,)
        or algebraic.shape != (size,)
        or any(J.shape != (size, size) for J in block[:3])
    ):
        raise BadInput(
            f"every Hill block must have a mask of {n} booleans (n_dof={n_dof}, "
            f"H={n_harmonics}), J0, J1, J2 of its size and algebraic None or of its size; "
            f"got mask {mask.shape}, {block.J0.shape}, {block.J1.shape}, {block.J2.shape}, "
            f"algebraic {algebraic.shape}"
        )
    return HillBlock(block.J0, block.J1, block.J2, mask, algebraic)


def _block_spectrum(method, block: HillBlock, k, shift, omega, n):
    """Eigenvalues of one block and their eigenvectors in the full basis (zeros outside
    the block and at its algebraic unknowns)."""
    unknowns = np.flatnonzero(block.mask)[~block.algebraic]
    k = min(k, 2 * unknowns.size - 2)
    try:
        lam, P = _spectrum(method, block, shift, k)
    except (RuntimeError, np.linalg.LinAlgError) as err:  # shift on an eigenvalue
        nudged = shift + SHIFT_NUDGE * omega
        log.info("Hill: Q(sigma) singular at sigma=%g (%s); retrying at %g", shift, err, nudged)
        lam, P = _spectrum(method, block, nudged, k)
    full = np.zeros((n, P.shape[1]), dtype=complex)
    full[unknowns] = P
    return lam, full


def _rightmost(lam, chosen, n_report):
    """The n_report exponents of largest real part (largest multiplier moduli), plus the
    conjugate partner of the last one when the cut would split a pair."""
    order = chosen[np.argsort(-lam[chosen].real, kind="stable")]
    keep = list(order[:n_report])
    rest = order[n_report:]
    if (
        keep
        and rest.size
        and abs(lam[rest[0]] - np.conj(lam[keep[-1]])) <= COPY_TOL * max(1.0, abs(lam[keep[-1]]))
        and lam[keep[-1]].imag != 0
    ):
        keep.append(rest[0])
    return np.asarray(keep, dtype=int)


def _one_copy_each(lam, candidates, omega, limit):
    """Walk ``candidates`` (ordered by |centroid|) and keep one copy of each exponent:
    lambda_j is a copy of a kept lambda_i when Re lambda_j = Re lambda_i and
    (Im lambda_j - Im lambda_i) / w is a nonzero integer (relative tolerance COPY_TOL).
    This settles the tie of real negative multipliers, whose two central copies
    a +- i w / 2 have centroids +-1/2. Stop after ``limit`` exponents."""
    kept = []
    for j in candidates:
        scale = max(1.0, abs(lam[j]))
        shift = (lam[j].imag - lam[kept].imag) / omega
        copy = (
            (np.abs(lam[j].real - lam[kept].real) <= COPY_TOL * scale)
            & (np.abs(shift - np.round(shift)) <= COPY_TOL * scale)
            & (np.round(shift) != 0)
        )
        if not np.any(copy):
            kept.append(j)
            if len(kept) == limit:
                break
    return np.asarray(kept, dtype=int)


def spectral_centroids(P: np.ndarray, n_dof: int, n_harmonics: int) -> np.ndarray:
    """Spectral centroid sum_k k |p_k|^2 / sum_k |p_k|^2 of each column of P.

    P : (n_dof (2H + 1), n_vec) complex coefficients in the DOF-major real basis (see
    :func:`hill_floquet`); p_{+k} = (P_cos - i P_sin) / 2, p_{-k} = (P_cos + i P_sin) / 2.
    """
    blocks = P.reshape(n_dof, 2 * n_harmonics + 1, -1).transpose(1, 0, 2)
    cos, sin = blocks[1::2], blocks[2::2]
    plus = np.sum(np.abs(cos - 1j * sin) ** 2, axis=1) / 4.0  # (H, n_vec)
    minus = np.sum(np.abs(cos + 1j * sin) ** 2, axis=1) / 4.0
    k = np.arange(1, n_harmonics + 1)[:, None]
    total = np.sum(np.abs(blocks[0]) ** 2, axis=0) + np.sum(plus + minus, axis=0)
    return np.sum(k * (plus - minus), axis=0) / np.where(total > 0, total, 1.0)


def _shifted_operator(J0, J1, J2, algebraic: np.ndarray, sigma: float):
    """Factorised Q(sigma) = J0 + sigma J1 + sigma^2 J2 and L1 = J1 + sigma J2, the two
    blocks of (A - sigma B)^{-1} B:  z1 = -Q^{-1} ((J1 + sigma J2) y1 + J2 y2),
    z2 = y1 + sigma z1 (Eq. H2). With ``algebraic`` unknowns (Eq. H3) Q is the
    uncondensed matrix, factorised by fronts with them condensed in them; else a sparse
    Q by SuperLU with the minimum-degree ordering of A^T + A, which suits the
    block-banded harmonic-balance matrices (half the time of COLAMD), a dense one by
    LU."""
    Q = J0 if sigma == 0 else combine((1.0, J0), (sigma, J1), (sigma**2, J2))
    L1 = J1 if sigma == 0 else combine((1.0, J1), (sigma, J2))
    if algebraic.any():
        return _refined_solve(factorization(sp.csr_matrix(Q), np.flatnonzero(algebraic)), Q), L1
    if sp.issparse(Q):
        return spla.splu(sp.csc_matrix(Q), permc_spec="MMD_AT_PLUS_A").solve, L1
    return factorization(Q).solve, L1


def _refined_solve(lu, Q):
    """The solve of the frontal LU of Q with its step of iterative refinement
    (solvers.linalg.frontal) taking the residual with Q without its stored zeros (a third
    of the entries of the FE beam's uncondensed Q(0): harmonics its tangents do not
    couple). Without the refinement the multipliers of the 4-element branch move by up
    to 8e-7; with it a second step moves them by 1e-11 away from a fold."""
    residual_matrix = _without_zeros(Q)

    def solve(b):
        x = lu.unrefined_solve(b)
        return x + lu.unrefined_solve(b - residual_matrix @ x)

    return solve


def _spectrum(method, block: HillBlock, sigma, k):
    if method == "dense":
        return _dense_spectrum(*_condensed(block), sigma)
    return _sparse_spectrum(block, sigma, k)


def _condensed(block: HillBlock) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense J0', J1', J2' of the block's non-algebraic unknowns (Eq. H3: J0' + lambda
    J1' + lambda^2 J2' = Q')."""
    J0, J1, J2 = (_dense(J) for J in block[:3])
    y = block.algebraic
    if not y.any():
        return J0, J1, J2
    q = ~y
    coupling = J0[np.ix_(q, y)] / np.diag(J0)[y]  # J0_qy J0_yy^-1
    return (
        J0[np.ix_(q, q)] - coupling @ J0[np.ix_(y, q)],
        J1[np.ix_(q, q)] - coupling @ J1[np.ix_(y, q)],
        J2[np.ix_(q, q)],
    )


def _dense_spectrum(J0, J1, J2, sigma):
    n = J0.shape[0]
    solve, L1 = _shifted_operator(J0, J1, J2, np.zeros(n, dtype=bool), sigma)
    z1 = -solve(np.hstack([L1, J2]))  # Eq. (H2) on identity
    z2 = np.hstack([np.eye(n), np.zeros((n, n))]) + sigma * z1
    # numpy's eig releases the GIL (scipy.linalg.eig holds it): Hill may run on a thread
    # beside a continuation (solvers.workers)
    mu, Z = np.linalg.eig(np.vstack([z1, z2]))
    mu, Z = mu.astype(complex, copy=False), Z.astype(complex, copy=False)
    with np.errstate(divide="ignore"):
        lam = np.where(np.abs(mu) > 0, sigma + 1.0 / mu, np.inf)
    return lam, Z[:n]


def _sparse_spectrum(block: HillBlock, sigma, k):
    """The k eigenvalues of Eq. (H1) nearest sigma (ARPACK on the shift-inverted linear
    form of the non-algebraic unknowns, Eqs. H2, H3) and their eigenvectors there."""
    J0, J1, J2 = (
        J if isinstance(J, np.ndarray) or sp.isspmatrix_csr(J) else sp.csr_matrix(J)
        for J in block[:3]
    )
    solve, L1 = _shifted_operator(J0, J1, J2, block.algebraic, sigma)
    L1, J2 = (_without_zeros(J) for J in (L1, J2))
    q = np.flatnonzero(~block.algebraic)
    n, n_q = J0.shape[0], q.size
    y1, y2 = np.zeros(n), np.zeros(n)  # the block's unknowns, zero at the algebraic ones

    def matvec(y):
        y = np.asarray(y).ravel()
        y1[q], y2[q] = y[:n_q], y[n_q:]
        z1 = -solve(L1 @ y1 + J2 @ y2)[q]
        return np.concatenate([z1, y[:n_q] + sigma * z1])

    op = spla.LinearOperator((2 * n_q, 2 * n_q), matvec=matvec, dtype=float)
    v0 = np.ones(2 * n_q) / np.sqrt(2 * n_q)  # deterministic start vector
    try:
        mu, Z = spla.eigs(op, k=k, which="LM", v0=v0, tol=ARPACK_TOL, maxiter=50 * n_q)
    except spla.ArpackNoConvergence as err:  # keep the converged pairs
        log.warning(
            "Hill: ARPACK converged %d of %d eigenvalues; using those", len(err.eigenvalues), k
        )
        mu, Z = err.eigenvalues, err.eigenvectors
        if len(mu) == 0:
            raise ConvergenceFailure("Hill's method: ARPACK converged no eigenvalue") from err
    return sigma + 1.0 / mu, Z[:n_q]


def _without_zeros(J):
    """J without its stored zeros: the harmonic-balance matrices share the pattern of J0,
    where G[M] of a constant mass is block-diagonal and G[C] of the FE beam's damping
    holds a fraction of it, and every product walks the stored entries."""
    if not sp.issparse(J):
        return J
    return without_stored_zeros(J)


def _dense(J) -> np.ndarray:
    return J.toarray() if sp.issparse(J) else np.asarray(J)
