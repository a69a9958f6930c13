"""The time-domain side of alternating frequency-time: a MechanicalSystem's residual and
tangents sampled at the N phases of an orbit (solvers.hb.basis), time on the last axis.

The tangents dr/dq, dr/dv, dr/da of all samples are stored on one pattern (the union of
theirs), entry p at (rows[p], cols[p]) with its N sampled values, which is what the
Galerkin matrices of the exact Jacobian read (solvers.hb.assembly) and what
:func:`apply_sampled` multiplies with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass
class Tangents:
    """Entries (rows[p], cols[p]) of dr/dq, dr/dv, dr/da at every sample, (P, N) each."""

    rows: np.ndarray
    cols: np.ndarray
    K: np.ndarray
    C: np.ndarray
    M: np.ndarray
    sparse: bool


def sample_tangents(system, Q, V, A, tau) -> Tangents:
    """dr/dq, dr/dv, dr/da at every sample on the union of their sparsity patterns (one
    batched call when the system has ``jacobians_batch``)."""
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


def sample_residual(system, Q, V, A, tau) -> np.ndarray:
    """The residual r(q_j, v_j, a_j, tau_j) at every sample, (n_dof, N): one batched call
    when the system has ``residual_batch`` (protocol item 9)."""
    if hasattr(system, "residual_batch"):
        return np.asarray(system.residual_batch(Q, V, A, tau), dtype=float)
    return np.stack(
        [system.residual(Q[:, j], V[:, j], A[:, j], float(tau[j])) for j in range(Q.shape[1])],
        axis=-1,
    )


def apply_sampled(rows, cols, values, X, n_dof) -> np.ndarray:
    """sum_p values[p, t] X[cols[p], t] into row rows[p]: sampled mat-vec, (n_dof, N)."""
    contrib = values * X[cols]
    scatter = sp.csr_matrix(
        (np.ones(rows.size), (rows, np.arange(rows.size))), shape=(n_dof, rows.size)
    )
    return scatter @ contrib


__all__ = ["Tangents", "apply_sampled", "sample_residual", "sample_tangents"]
