"""The coefficients of a harmonic-balance problem and the subspaces it works in.

The coefficients of all DOFs are ordered DOF-major, index i m + k for DOF i and slot k of
[const, cos 1, sin 1, ..., cos H, sin H] (m = 2H + 1). Three structures select among them.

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
basis (the subspace and its complement, which the linearisation about a symmetric orbit
does not couple), so a perturbation that breaks the symmetry is seen as an instability.

Harmonics per DOF (``dof_harmonics``). A DOF i may carry only its first H_i <= H
harmonics: its higher coefficients are no unknowns and its residual is projected on the
same H_i harmonics (Galerkin), so the system stays square; the samples follow the largest
H. The finite-element beam needs it: its centreline u, w (u' = (1 + eps) cos theta - 1,
w' = (1 + eps) sin theta) and its resultants are nonlinear functions of the rotation,
with wider spectra, whereas the modal model carries the rotation alone and integrates
the centreline exactly. Truncated at the rotation's H, u and w would make the FE branch
converge more slowly in H than the modal one.

Algebraic DOFs (``system.algebraic_dofs``, optional): DOFs whose residual rows read
g(q, v) - y (the resultants of the mixed finite-element form), eliminated from Hill's
problem (Eq. HB6, solvers.hb.assembly).
"""

from __future__ import annotations

import numpy as np

from physics.errors import BadInput
from solvers.hb.basis import FourierBasis


class CoefficientSpace:
    """The masks of the DOF-major coefficients (n_dof m) of a system's harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem (its ``algebraic_dofs``, optional, are read).
    basis : FourierBasis of H harmonics.
    p : response period over forcing period (``odd_dofs`` needs p = 2).
    odd_dofs, dof_harmonics : as :class:`solvers.hb.problem.HarmonicBalanceProblem`.

    Attributes
    ----------
    odd_dofs : None or (n_dof,) booleans; dof_harmonics : (n_dof,) integers.
    kept : (n_dof m,) booleans of the unknowns: within each DOF's harmonics and, with
        ``odd_dofs``, in the symmetric subspace (HB5).
    algebraic : (n_dof m,) booleans of the coefficients of algebraic DOFs.
    masks : "kept" and "dropped" (the complement of the symmetric subspace within the
        truncation), each also split into its non-algebraic ("kept_q", "dropped_q") and
        algebraic ("kept_y", "dropped_y") coefficients: the blocks of Hill's problem.
    """

    def __init__(self, system, basis: FourierBasis, p: int, odd_dofs=None, dof_harmonics=None):
        n_dof = int(system.n_dof)
        self.odd_dofs = None if odd_dofs is None else _odd_dof_mask(odd_dofs, n_dof, p)
        self.dof_harmonics = _dof_harmonics(dof_harmonics, n_dof, basis.H)
        truncated = (basis.slot_harmonic[None, :] <= self.dof_harmonics[:, None]).ravel()
        symmetric = _symmetric_subspace(self.odd_dofs, basis, n_dof)
        self.kept = symmetric & truncated
        self.algebraic = np.repeat(_algebraic_mask(system, n_dof), basis.m)
        self.masks = {"kept": self.kept, "dropped": ~symmetric & truncated}
        for name in ("kept", "dropped"):  # Hill's blocks (Eq. HB6)
            self.masks[name + "_q"] = self.masks[name] & ~self.algebraic
            self.masks[name + "_y"] = self.masks[name] & self.algebraic


def _algebraic_mask(system, n_dof: int) -> np.ndarray:
    """(n_dof,) booleans of the system's algebraic DOFs (Eq. HB6), none by default."""
    mask = np.asarray(getattr(system, "algebraic_dofs", np.zeros(n_dof, dtype=bool)))
    if mask.shape != (n_dof,) or mask.dtype != bool:
        raise BadInput(f"algebraic_dofs must be {n_dof} booleans, got {mask!r}")
    return mask


def _odd_dof_mask(odd_dofs, n_dof: int, p: int) -> np.ndarray:
    mask = np.asarray(odd_dofs)
    if mask.shape != (n_dof,) or mask.dtype != bool:
        raise BadInput(f"odd_dofs must be None or {n_dof} booleans, got {odd_dofs!r}")
    if p != 2:
        raise BadInput(f"odd_dofs (the half-period symmetry HB5) needs p = 2, got p={p}")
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
    if (
        counts.shape != (n_dof,)
        or not np.issubdtype(counts.dtype, np.integer)
        or counts.min() < 1
        or counts.max() > H
    ):
        raise BadInput(
            f"dof_harmonics must be None or {n_dof} integers in [1, {H}] "
            f"(n_harmonics), got {dof_harmonics!r}"
        )
    return counts.astype(int)


__all__ = ["CoefficientSpace"]
