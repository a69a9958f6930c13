"""LU of a banded matrix with dense borders: the separator of solvers.linalg.frontal (the
element ends of a finite-element beam along its length, and the bordering row and column
of a continuation's arclength equation).

With T the banded part, B and C the border column and row and D the corner,

    M = [[T, B], [C, D]],   Delta = D - C T^-1 B,   det M = det T det Delta,

T is factorised by LAPACK's banded LU with partial pivoting (dgbtrf: 2 n kl (kl + ku)
flops instead of the dense 2 n^3 / 3), and a solve is a block elimination followed by one
step of iterative refinement with M: T is the Jacobian's own block, singular at a fold
where the bordered M is not, and block elimination alone loses the digits that
cond(T) costs there; with one refinement step it solves bordered systems to the accuracy
of a backward-stable LU of M (Govaerts & Pryce, BIT 30, 1990). The determinant is that of
the computed factors, whose near-zero pivot of T and the large Delta it gives cancel in
the product (the branch-point test takes its sign).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import blas, lapack

from solvers.linalg.lu import DenseLU


class BorderedBandLU:
    """LU of M = [[T, B], [C, D]], T (n_band, n_band) banded with kl sub- and ku
    super-diagonals, given in the layout of LAPACK's dgbtrf (``band``, (2 kl + ku + 1,
    n_band), T[i, j] at band[kl + ku + i - j, j]); B (n_band, k), C (k, n_band), D (k, k).
    n_band = 0 is a dense LU of D; k = 0 a plain banded LU. The arrays are taken over."""

    def __init__(self, band, kl: int, ku: int, border_col, border_row, corner):
        self.kl, self.ku, self.n_band = int(kl), int(ku), band.shape[1]
        self.B, self.C, self.D = border_col, border_row, corner
        self.k = corner.shape[0]
        if self.n_band == 0:
            self.corner_lu = DenseLU(corner)
            return
        self.T = band[kl:].copy() if self.k else None  # for the refinement
        self.lu, self.piv, info = lapack.dgbtrf(band, kl, ku, overwrite_ab=1)
        if info > 0:
            raise np.linalg.LinAlgError(f"banded LU: exactly singular pivot {info}")
        if self.k:
            self.V = self._band_solve(border_col, False)  # T^-1 B
            self.W = self._band_solve(border_row.T, True)  # T^-T C^T
            self.corner_lu = DenseLU(corner - border_row @ self.V)

    def _band_solve(self, b, transposed: bool):
        x, info = lapack.dgbtrs(self.lu, self.kl, self.ku, b, self.piv, trans=int(transposed))
        return x

    def _eliminate(self, b, transposed: bool):
        """Block elimination: T xi = b_T, Delta y = b_k - C xi, x = xi - V y (with the
        transposes for M^T)."""
        if self.n_band == 0:
            return self.corner_lu.solve(b, transposed)
        n = self.n_band
        xi = self._band_solve(b[:n, None], transposed)[:, 0]
        if not self.k:
            return xi
        border, back = (self.B.T, self.W) if transposed else (self.C, self.V)
        y = self.corner_lu.solve(b[n:] - border @ xi, transposed)
        return np.concatenate([xi - back @ y, y])

    def matvec(self, x, transposed: bool = False):
        """M x, or M^T x."""
        n = self.n_band
        if n == 0:
            return (self.D.T if transposed else self.D) @ x
        top = blas.dgbmv(n, n, self.kl, self.ku, 1.0, self.T, x[:n], trans=int(transposed))
        if transposed:
            return np.concatenate([top + self.C.T @ x[n:], self.B.T @ x[:n] + self.D.T @ x[n:]])
        return np.concatenate([top + self.B @ x[n:], self.C @ x[:n] + self.D @ x[n:]])

    def solve(self, b, transposed: bool = False):
        """M^-1 b (or M^-T b): block elimination and, with a border, one refinement step."""
        b = np.asarray(b, dtype=float)
        x = self._eliminate(b, transposed)
        if self.k and self.n_band:
            x = x + self._eliminate(b - self.matvec(x, transposed), transposed)
        return x

    def slogdet(self):
        """(sign, log|det M|) = those of det T det Delta."""
        sign, logdet = self.corner_lu.slogdet() if self.k else (1.0, 0.0)
        if self.n_band:
            diag = self.lu[self.kl + self.ku]
            swaps = np.count_nonzero(self.piv != np.arange(self.n_band))
            sign *= float(np.prod(np.sign(diag))) * (-1.0) ** swaps
            logdet += float(np.sum(np.log(np.abs(diag))))
        return sign, logdet


__all__ = ["BorderedBandLU"]
