"""LU of a block-tridiagonal matrix with dense borders: the separator of
solvers.linalg.frontal (the element ends of a finite-element beam along its length, and
the bordering row and column of a continuation's arclength equation).

With T the block-tridiagonal part (diagonal blocks D_l, below them L_l = T[l, l - 1],
above them U_l = T[l, l + 1]), B and C the border column and row and E the corner,

    M = [[T, B], [C, E]],   Delta = E - C T^-1 B,   det M = det T det Delta.

T is factorised by block elimination along its levels (block Thomas):

    D'_0 = D_0,   X_l = D'_l^-1 U_l,   D'_l = D_l - L_l X_(l-1),   det T = prod det D'_l,

each D'_l by LAPACK's LU with partial pivoting within the block. Every product is a
level-3 BLAS call on blocks of one element end (2 b^3 flops each for blocks of size b),
where a banded LU of the same matrix, blind to the blocks, does 2 n (2 b) (4 b) flops at
a band of 2 b and stores its band column by column, so that the separator's entries
scatter over it. A solve with M is a block elimination followed by one step of iterative
refinement with M: T is the Jacobian's own block, singular at a fold where the bordered
M is not, and block elimination alone loses the digits that cond(T) costs there; with
one refinement step it solves bordered systems to the accuracy of a backward-stable LU
of M (Govaerts & Pryce, BIT 30, 1990). The determinant is that of the computed factors,
whose near-zero pivot of T and the large Delta it gives cancel in the product (the
branch-point test takes its sign).
"""

from __future__ import annotations

import numpy as np

from solvers.linalg.lu import DenseLU


class BlockTridiagonalLU:
    """Block LU of T with the blocks ``diag`` D_l, ``lower`` L_l = T[l, l - 1] and
    ``upper`` U_l = T[l, l + 1], each (n_levels, b_max, b_max) with the block of level l
    in its leading (sizes[l], sizes[l']) corner (lower[0] and upper[-1] unused);
    ``solve(b, transposed=False)`` for b of shape (n,) or (n, k), ``matvec(x,
    transposed=False)`` and ``slogdet()``. The arrays are taken over."""

    def __init__(self, diag, lower, upper, sizes):
        self.sizes = np.asarray(sizes, dtype=np.int64)
        self.starts = np.concatenate([[0], np.cumsum(self.sizes)])
        self.n = int(self.starts[-1])
        n_levels = self.sizes.size
        self.D = [diag[l, : self.sizes[l], : self.sizes[l]] for l in range(n_levels)]
        self.L = [None] + [
            lower[l, : self.sizes[l], : self.sizes[l - 1]] for l in range(1, n_levels)
        ]
        self.U = [upper[l, : self.sizes[l], : self.sizes[l + 1]] for l in range(n_levels - 1)]
        self.factors, self.X = [], []
        for l in range(n_levels):
            pivot = self.D[l] if l == 0 else self.D[l] - self.L[l] @ self.X[l - 1]
            self.factors.append(DenseLU(pivot))
            if l + 1 < n_levels:
                self.X.append(self.factors[l].solve(self.U[l]))

    def _levels(self, v):
        return [v[self.starts[l] : self.starts[l + 1]] for l in range(self.sizes.size)]

    def solve(self, b, transposed: bool = False):
        """T^-1 b, or T^-T b when ``transposed``."""
        b = np.asarray(b, dtype=float)
        parts, last = self._levels(b), self.sizes.size - 1
        x = np.empty_like(b)
        xs = self._levels(x)
        if not transposed:  # forward through D'_l and L_l, back through X_l
            g: list[np.ndarray] = []
            for l, part in enumerate(parts):
                g.append(self.factors[l].solve(part if l == 0 else part - self.L[l] @ g[l - 1]))
            xs[last][...] = g[last]
            for l in range(last - 1, -1, -1):
                xs[l][...] = g[l] - self.X[l] @ xs[l + 1]
        else:  # T^T = (unit upper X)^T (lower D', L)^T
            h = [parts[0]]
            for l in range(1, last + 1):
                h.append(parts[l] - self.X[l - 1].T @ h[l - 1])
            xs[last][...] = self.factors[last].solve(h[last], True)
            for l in range(last - 1, -1, -1):
                xs[l][...] = self.factors[l].solve(h[l] - self.L[l + 1].T @ xs[l + 1], True)
        return x

    def matvec(self, x, transposed: bool = False):
        """T x, or T^T x."""
        parts, last = self._levels(np.asarray(x, dtype=float)), self.sizes.size - 1
        below, above = (self.U, self.L[1:]) if transposed else (self.L[1:], self.U)
        out = []
        for l, part in enumerate(parts):
            y = (self.D[l].T if transposed else self.D[l]) @ part
            if l > 0:
                y += (below[l - 1].T if transposed else below[l - 1]) @ parts[l - 1]
            if l < last:
                y += (above[l].T if transposed else above[l]) @ parts[l + 1]
            out.append(y)
        return np.concatenate(out)

    def slogdet(self):
        """(sign, log|det T|) = those of prod det D'_l."""
        sign, logdet = 1.0, 0.0
        for lu in self.factors:
            s, value = lu.slogdet()
            sign, logdet = sign * s, logdet + value
        return sign, logdet


class BorderedLU:
    """LU of M = [[T, B], [C, E]] from a factorisation ``inner`` of T (an object with
    ``solve(b, transposed)``, ``matvec(x, transposed)``, ``slogdet()``, and ``n``, or
    None when T is empty: M = E, a dense LU) and the border B (n, k), C (k, n), E (k, k);
    k = 0 is T alone."""

    def __init__(self, inner, border_col, border_row, corner):
        self.inner, self.B, self.C, self.E = inner, border_col, border_row, corner
        self.k = corner.shape[0]
        if inner is None:
            self.corner_lu = DenseLU(corner)
            return
        self.n = inner.n
        if self.k:
            self.V = inner.solve(border_col)  # T^-1 B
            self.W = inner.solve(border_row.T, True)  # T^-T C^T
            self.corner_lu = DenseLU(corner - border_row @ self.V)

    def _eliminate(self, b, transposed: bool):
        """Block elimination: T xi = b_T, Delta y = b_k - C xi, x = xi - V y (with the
        transposes for M^T)."""
        if self.inner is None:
            return self.corner_lu.solve(b, transposed)
        n = self.n
        xi = self.inner.solve(b[:n], transposed)
        if not self.k:
            return xi
        border, back = (self.B.T, self.W) if transposed else (self.C, self.V)
        y = self.corner_lu.solve(b[n:] - border @ xi, transposed)
        return np.concatenate([xi - back @ y, y])

    def matvec(self, x, transposed: bool = False):
        """M x, or M^T x."""
        if self.inner is None:
            return (self.E.T if transposed else self.E) @ x
        n = self.n
        top = self.inner.matvec(x[:n], transposed)
        if transposed:
            return np.concatenate([top + self.C.T @ x[n:], self.B.T @ x[:n] + self.E.T @ x[n:]])
        return np.concatenate([top + self.B @ x[n:], self.C @ x[:n] + self.E @ x[n:]])

    def solve(self, b, transposed: bool = False):
        """M^-1 b (or M^-T b): block elimination and, with a border, one refinement step."""
        b = np.asarray(b, dtype=float)
        x = self._eliminate(b, transposed)
        if self.k and self.inner is not None:
            x = x + self._eliminate(b - self.matvec(x, transposed), transposed)
        return x

    def slogdet(self):
        """(sign, log|det M|) = those of det T det Delta."""
        sign, logdet = self.corner_lu.slogdet() if self.k else (1.0, 0.0)
        if self.inner is not None:
            s, value = self.inner.slogdet()
            sign, logdet = sign * s, logdet + value
        return sign, logdet


__all__ = ["BlockTridiagonalLU", "BorderedLU"]
