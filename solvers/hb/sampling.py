"""The time-domain side of alternating frequency-time: a MechanicalSystem's residual and
tangents sampled at the N phases of an orbit (solvers.hb.basis), time on the last axis.

The tangents dr/dq, dr/dv, dr/da of all samples are stored on one pattern (the union of
theirs), entry p at (rows[p], cols[p]) with its N sampled values, which is what the
Galerkin matrices of the exact Jacobian read (solvers.hb.assembly) and what
:func:`apply_sampled` multiplies with.

Half-period symmetry. On the symmetric subspace (Eq. HB5, solvers.hb.subspace) the state
at phase theta + pi is the mirror image S q of the state at theta (S = diag(mirror), +1
and -1), and the system is equivariant, r(S q, S v, S a, tau + T/2) = S r(q, v, a, tau):
its forcing has period T/2. Given ``mirror`` and an even N, the system is therefore
evaluated at the first N/2 samples only, and the others are their images: S r for the
residual and S K S (entry (i, j) times mirror_i mirror_j) for each tangent. That halves
the model's work, the largest part of a Newton step of the modal model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from solvers._hb_kernels import sampled_product


@dataclass
class Tangents:
    """Entries (rows[p], cols[p]) of dr/dq, dr/dv, dr/da at every sample, (P, N) each,
    in ascending rows (row-major order, as every constructor below gives them)."""

    rows: np.ndarray
    cols: np.ndarray
    K: np.ndarray
    C: np.ndarray
    M: np.ndarray
    sparse: bool


def sample_tangents(system, Q, V, A, tau, mirror=None) -> Tangents:
    """dr/dq, dr/dv, dr/da at every sample on the union of their sparsity patterns (one
    batched call when the system has ``jacobians_batch``); with ``mirror`` ((n_dof,)
    signs, or None) the second half of an even number of samples are the images of the
    first (module docstring)."""
    half = _half(Q, mirror)
    if half:
        tan = sample_tangents(system, Q[:, :half], V[:, :half], A[:, :half], tau[:half])
        sign = (mirror[tan.rows] * mirror[tan.cols])[:, None]
        K, C, M = (_with_images(v, sign) for v in (tan.K, tan.C, tan.M))
        return replace(tan, K=K, C=C, M=M)
    n, N = Q.shape
    if hasattr(system, "jacobians_batch"):
        return _batch_tangents(system.jacobians_batch(Q, V, A, tau), n, N)
    mats = [system.jacobians(Q[:, j], V[:, j], A[:, j], float(tau[j])) for j in range(N)]
    if not any(sp.issparse(M) for trio in mats for M in trio):
        stack = np.asarray(mats, dtype=float)  # (N, 3, n, n)
        vals = stack.reshape(N, 3, n * n).transpose(1, 2, 0)
        rows, cols = np.divmod(np.arange(n * n), n)
        return Tangents(rows, cols, vals[0], vals[1], vals[2], sparse=False)
    coo = [[sp.coo_matrix(M) for M in trio] for trio in mats]
    keys = [[c.row.astype(np.int64) * n + c.col for c in trio] for trio in coo]
    union = np.unique(np.concatenate([k for trio in keys for k in trio]))
    vals = np.zeros((3, union.size, N))
    for j in range(N):
        for t in range(3):
            np.add.at(vals[t, :, j], np.searchsorted(union, keys[j][t]), coo[j][t].data)
    rows, cols = np.divmod(union, n)
    return Tangents(rows, cols, vals[0], vals[1], vals[2], sparse=True)


def _batch_tangents(batch, n: int, N: int) -> Tangents:
    """The optional batched format: an object with CSR ``indptr``, ``indices`` common to
    all samples and data arrays ``dq``, ``dv`` (nnz, N) and ``da`` (nnz, N) or (nnz,)
    (constant mass), as solvers.protocol.BatchJacobians (dense with its ``dense`` flag,
    the modal model's)."""
    rows = np.repeat(np.arange(n), np.diff(batch.indptr))
    M = np.asarray(batch.da, dtype=float)
    M = np.broadcast_to(M[:, None], (M.size, N)) if M.ndim == 1 else M
    return Tangents(
        rows,
        np.asarray(batch.indices),
        np.asarray(batch.dq, dtype=float),
        np.asarray(batch.dv, dtype=float),
        M,
        sparse=not getattr(batch, "dense", False),
    )


def sample_residual(system, Q, V, A, tau, mirror=None) -> np.ndarray:
    """The residual r(q_j, v_j, a_j, tau_j) at every sample, (n_dof, N): one batched call
    when the system has ``residual_batch`` (protocol item 9); with ``mirror`` the second
    half of an even number of samples are the images of the first (module docstring)."""
    half = _half(Q, mirror)
    if half:
        r = sample_residual(system, Q[:, :half], V[:, :half], A[:, :half], tau[:half])
        return np.hstack([r, mirror[:, None] * r])
    if hasattr(system, "residual_batch"):
        return np.asarray(system.residual_batch(Q, V, A, tau), dtype=float)
    return np.stack(
        [system.residual(Q[:, j], V[:, j], A[:, j], float(tau[j])) for j in range(Q.shape[1])],
        axis=-1,
    )


def _with_images(values: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Sampled tangent entries (P, N/2) followed by their images (sign times them). A
    constant entry set (a view broadcast over the samples, as a constant mass) stays a
    view: an equivariant system's constant entries sit where the signs agree."""
    if values.strides[1] == 0:
        return np.broadcast_to(values[:, :1], (values.shape[0], 2 * values.shape[1]))
    return np.hstack([values, sign * values])


def _half(Q, mirror) -> int:
    """N / 2 when the images of the first half of the N samples give the second half
    (``mirror`` given, N even), else 0."""
    N = Q.shape[1]
    return N // 2 if mirror is not None and N % 2 == 0 else 0


def apply_sampled(rows, cols, values, X, n_dof) -> np.ndarray:
    """sum_p values[p, t] X[cols[p], t] into row rows[p]: sampled mat-vec, (n_dof, N),
    compiled (solvers._hb_kernels sampled_product)."""
    X = np.ascontiguousarray(X, dtype=float)
    return sampled_product(rows, cols, values, X, np.zeros((n_dof, X.shape[1])))


__all__ = ["Tangents", "apply_sampled", "sample_residual", "sample_tangents"]
