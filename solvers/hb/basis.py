"""The Fourier basis of harmonic balance and its Galerkin products (alternating
frequency-time).

A periodic signal of fundamental frequency w is sought as the truncated real Fourier
series

    q(tau) = X_0 + sum_{k=1}^{H} X_k^c cos(k theta) + X_k^s sin(k theta),  theta = w tau,
                                                                            # Eq. (HB1)
    v = w dq/dtheta,  a = w^2 d^2q/dtheta^2,

and a sampled function r is projected on the same 2H + 1 functions (Galerkin):

    R_0 = <r>,  R_k^c = 2 <r cos k theta>,  R_k^s = 2 <r sin k theta>,      # Eq. (HB2)

with <.> the mean over N equispaced phases theta_j = 2 pi j / N (alternating
frequency-time, Cameron & Griffin 1989; real FFTs numpy.fft.rfft / irfft).

Number of samples. N >= 4H + 1 is required, and the default is the smallest power of two
>= 4H + 1 (at least 8). Reasons: (i) a cubic nonlinearity of an H-harmonic signal has
harmonics up to 3H, which alias onto harmonics <= H only if N <= 4H, so N >= 4H + 1 makes
the projection exact for cubic terms (the Duffing tests check the single-harmonic closed
form to round-off); NLvib uses the same N = 4H + 1; (ii) the exact Jacobian
(solvers.hb.assembly) needs the DFT bins of the time-domain tangents up to 2H < N / 2.
The beam models are not polynomial (trigonometric functions of the rotation, the nested
integrals of Eq. 11), but their spectra decay like Bessel functions J_n(A) of the
amplitude A <= 3 pi / 4, so the aliasing error of the power of two above 4H + 1 is at
round-off for every H >= 5; tests/test_hb.py checks that doubling N changes the residual
of a large-amplitude modal state by less than 1e-12 relative.

Galerkin matrices. G[F], the projection of F e_l on e_k for a sampled scalar function F
and the basis functions e_k of (HB1), is read off the DFT bins of F through the product
formulas of cos / sin (:meth:`FourierBasis.galerkin_entries`); the derivative D in
coefficient space is w k on the 2x2 block of harmonic k.
"""

from __future__ import annotations

import math

import numpy as np

from physics.errors import BadInput
from solvers._hb_kernels import accumulate_galerkin, galerkin_fill
from solvers.linalg import buffers

#: Rows of sampled functions that FourierBasis.spectrum_table transforms at a time: 512
#: rows of 256 samples and their transforms (about 1 MB each) stay in a core's cache.
SPECTRUM_ROWS = 512


def default_n_samples(n_harmonics: int) -> int:
    """The smallest power of two >= 4H + 1, at least 8 (see the module docstring)."""
    return max(8, 1 << math.ceil(math.log2(4 * n_harmonics + 1)))


def trigonometric_value(spectrum: np.ndarray, theta):
    """The real trigonometric polynomial sum_k c_k exp(i k theta) + c.c. (the constant
    once) at phase theta (a float, or an array of phases: an array), ``spectrum`` =
    (c_0, ..., c_H) as numpy's ``rfft`` divided by the number of samples (below the
    Nyquist frequency)."""
    terms = spectrum * np.exp(1j * np.multiply.outer(theta, np.arange(spectrum.size)))
    values = terms[..., 0].real + 2.0 * terms[..., 1:].real.sum(axis=-1)
    return float(values) if np.ndim(theta) == 0 else values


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
        # the coefficient slots [const, cos k, sin k] in the (re, im) pairs of the bins
        # 0..H of a real FFT, and their factors: bin k = (N / 2) (X_k^c - i X_k^s), bin 0
        # = N X_0 (the imaginary part of bin 0 stays zero)
        self._bin_slots = np.r_[0, 2 : 2 * self.H + 2]
        self._bin_scale = np.r_[1.0, np.tile([0.5, -0.5], self.H)]
        self._build_galerkin_tables()
        # the last constant table (spectrum_table): its values and the table
        self._kept_constant: tuple[np.ndarray, np.ndarray] | None = None

    # transforms
    def to_time(self, X: np.ndarray, n_samples: int | None = None) -> np.ndarray:
        """Samples of the series (HB1), X (m, ...) -> (..., n) (n = N by default; a larger
        n is exact trigonometric interpolation)."""
        return self.derivative_samples(X, 0.0, 1, n_samples)[0]

    def derivative_samples(
        self, X: np.ndarray, omega: float, orders: int = 3, n_samples: int | None = None
    ) -> np.ndarray:
        """Samples of the series (HB1) and of its first ``orders`` - 1 derivatives d/dtau
        at fundamental frequency omega, X (m, ...) -> (orders, ..., n): the bins of
        derivative o are those of X times (i k omega)^o, and all of them go through one
        inverse real FFT (the orbit q, v, a of a harmonic-balance state in one call)."""
        n = self.N if n_samples is None else int(n_samples)
        if n < self.m:  # irfft would silently drop the harmonics above n / 2
            raise BadInput(f"n_samples must be at least 2H + 1 = {self.m}, got {n}")
        X = np.asarray(X, dtype=float)
        bins = np.zeros(X.shape[1:] + (2 * self.H + 2,))  # (re, im) of bins 0..H
        bins[..., self._bin_slots] = _last_axis_first(X, inverse=True) * (n * self._bin_scale)
        Z = bins.view(complex)
        if orders > 1:
            Z = Z * (1j * omega * np.arange(self.H + 1)) ** np.arange(orders).reshape(
                (orders,) + (1,) * Z.ndim
            )
        else:
            Z = Z[None]
        return np.fft.irfft(Z, n=n, axis=-1)

    def from_time(self, r: np.ndarray) -> np.ndarray:
        """Projection (HB2) of samples r (..., N) -> coefficients (m, ...)."""
        C = np.fft.rfft(np.asarray(r, dtype=float), axis=-1)[..., : self.H + 1]
        X = np.ascontiguousarray(C).view(float)[..., self._bin_slots] * (
            1.0 / (self.N * self._bin_scale)
        )
        return _last_axis_first(X)

    def derivative(self, X: np.ndarray, omega: float) -> np.ndarray:
        """Coefficients of d/dtau of the series with fundamental frequency omega."""
        kw = (omega * self.k).reshape((-1,) + (1,) * (X.ndim - 1))
        out = np.zeros_like(X)
        out[1::2] = kw * X[2::2]
        out[2::2] = -kw * X[1::2]
        return out

    def evaluate(self, X: np.ndarray, theta) -> np.ndarray:
        """The series (HB1) at phase theta, X (m, n_dof) -> (n_dof,); at an array of n
        phases -> (n_dof, n)."""
        ang = np.multiply.outer(theta, self.k)
        values = X[0] + np.cos(ang) @ X[1::2] + np.sin(ang) @ X[2::2]
        return values.T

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
        n1 = np.where(~rs & cs, l - k, k - l)  # first term index
        n2 = k + l
        use_s = rs ^ cs  # sin-cos and cos-sin use s
        w2 = np.where(rs & cs, -1.0, 1.0)
        row_weight = np.where(harm == 0, 0.5, 1.0)[:, None] * np.ones((1, m))
        offset = 2 * H  # index n -> n + 2H in the full table
        base = np.where(use_s, 4 * H + 1, 0)  # s table follows the c table
        self._i1 = (base + n1 + offset).ravel()
        self._i2 = (base + n2 + offset).ravel()
        self._w1 = row_weight.ravel()
        self._w2 = (row_weight * w2).ravel()
        slot = np.arange(m)
        self.partner = np.where(slot == 0, 0, np.where(is_sin, slot - 1, slot + 1))
        # the same tables read at the partner slot (the column of G D): entry k m + l of
        # these is entry k m + partner[l] of those
        at_partner = (np.arange(m)[:, None] * m + self.partner[None, :]).ravel()
        self._partner_tables = tuple(
            np.ascontiguousarray(t[at_partner]) for t in (self._i1, self._w1, self._i2, self._w2)
        )
        self.d1 = np.where(slot == 0, 0.0, np.where(is_sin, harm, -harm)).astype(float)
        self.d2 = -(harm.astype(float) ** 2)

    def spectrum_table(self, F: np.ndarray) -> np.ndarray:
        """The DFT bins of sampled scalar functions F (P, N) that the Galerkin entries
        read: (P, 8H + 2), [c_n, n = -2H..2H; s_n, n = -2H..2H] (exact zeros beyond the
        mean for a constant row, e.g. a constant mass). A view broadcast over the samples
        is constant without looking, and its table is kept for the next call with the
        same values (the FE mass, at every linearisation; not to be written). The rows
        are transformed SPECTRUM_ROWS at a time: the temporaries of all of them at once
        (8200 rows at 16 elements of order 4, H = 30) would go to memory and back."""
        F = np.asarray(F, dtype=float)
        if F.strides[1] == 0:
            return self._constant_table(F[:, 0])
        table = np.zeros((F.shape[0], 8 * self.H + 2))
        for start in range(0, F.shape[0], SPECTRUM_ROWS):
            rows = slice(start, start + SPECTRUM_ROWS)
            self._spectrum_rows(F[rows], table[rows])
        return table

    def _constant_table(self, values: np.ndarray) -> np.ndarray:
        """The table of the constant functions ``values``, the kept one when they are the
        values it was made of."""
        kept = self._kept_constant
        if kept is not None and np.array_equal(kept[0], values):
            return kept[1]
        table = np.zeros((values.size, 8 * self.H + 2))
        table[:, 2 * self.H] = values
        self._kept_constant = (values.copy(), table)
        return table

    def _spectrum_rows(self, F: np.ndarray, out: np.ndarray) -> None:
        """The rows ``out`` of :meth:`spectrum_table` (zeros on entry) of the samples F:
        from the transforms of the rows that vary, or of all of them when most vary (a
        gather and a scatter then cost more than the transforms they save)."""
        n = 2 * self.H
        constant = np.all(F == F[:, :1], axis=1)
        if not constant.all():
            gather = np.count_nonzero(constant) > constant.size // 2
            C = np.fft.rfft(F[~constant] if gather else F, axis=-1)[:, : n + 1]
            C /= self.N
            rows = np.empty((C.shape[0], out.shape[1])) if gather else out
            rows[:, n : 2 * n + 1] = C.real  # c_k, k = 0..2H, and c_-k = c_k
            rows[:, :n] = C.real[:, :0:-1]
            rows[:, 3 * n + 1 :] = -C.imag  # s_k = -Im, and s_-k = -s_k
            rows[:, 2 * n + 1 : 3 * n + 1] = C.imag[:, :0:-1]
            if gather:
                out[~constant] = rows
            else:
                out[constant] = 0.0
        out[constant, n] = F[constant, 0]

    def galerkin_entries(
        self,
        table: np.ndarray,
        p: np.ndarray,
        kl: np.ndarray,
        out: np.ndarray | None = None,
        slot_factor: np.ndarray | None = None,
        slot: np.ndarray | None = None,
        factor: float = 1.0,
        nonzero: np.ndarray | None = None,
    ) -> np.ndarray:
        """Entries (p, kl) of the Galerkin blocks of the functions of ``table``
        (:meth:`spectrum_table`): block p, flat entry kl = k m + l; with ``out``, added
        to it times factor slot_factor[slot] (the column factors of G D and G D^2).
        ``nonzero``: the table's rows that are not all zero (:func:`nonzero_rows`; computed
        when not given), whose entries alone are summed."""
        out = np.zeros(np.size(p)) if out is None else out
        slot_factor = np.ones(1) if slot_factor is None else slot_factor
        slot = np.zeros(np.size(p), dtype=np.int64) if slot is None else slot
        nonzero = nonzero_rows(table) if nonzero is None else nonzero
        accumulate_galerkin(
            out,
            table,
            nonzero,
            p,
            kl,
            self._i1,
            self._w1,
            self._i2,
            self._w2,
            slot_factor,
            slot,
            float(factor),
        )
        return out

    def galerkin_block(
        self, rows, cols, pattern: dict, terms, omega: float, row_scale, col_scale
    ) -> np.ndarray:
        """The CSR data of sum_t factor_t G[X_t] D^order_t on a subspace pattern of
        :meth:`solvers.hb.assembly.GalerkinAssembly.pattern` (tangent entries ``rows``,
        ``cols``), rows and columns scaled by the DOF scales; ``terms``: (spectrum table, its
        nonzero rows, order 0-2, factor) per term, D at frequency ``omega``
        (solvers._hb_kernels galerkin_fill), into an array of solvers.linalg.buffers."""
        return galerkin_fill(
            rows,
            cols,
            pattern["order"],
            self.m,
            pattern["row_sub"],
            pattern["col_sub"],
            buffers.empty(pattern["indices"].size),
            tuple(t[0] for t in terms),
            tuple(t[1] for t in terms),
            np.array([t[2] for t in terms]),
            np.array([t[3] for t in terms], dtype=float),
            self._i1,
            self._w1,
            self._i2,
            self._w2,
            self._partner_tables,
            omega * self.d1,
            omega * omega * self.d2,
            row_scale,
            col_scale,
        )

    def galerkin(self, F: np.ndarray) -> np.ndarray:
        """Galerkin matrices of sampled scalar functions, F (P, N) -> (P, m, m), exact for
        the discrete projection (HB2) since 2H < N / 2."""
        P, mm = F.shape[0], self.m * self.m
        p, kl = np.divmod(np.arange(P * mm), mm)
        return self.galerkin_entries(self.spectrum_table(F), p, kl).reshape(P, self.m, self.m)


def _last_axis_first(X: np.ndarray, inverse: bool = False) -> np.ndarray:
    """X with its last axis moved to the front (a view; ``inverse``: the first to the
    back), as numpy.moveaxis without its argument checks, which cost as much as a
    transform of a few DOFs."""
    axes = tuple(range(1, X.ndim)) + (0,) if inverse else (X.ndim - 1,) + tuple(range(X.ndim - 1))
    return X.transpose(axes)


def nonzero_rows(table: np.ndarray) -> np.ndarray:
    """Rows of a spectrum table, or of sampled tangent entries, that are not all zero (a
    tangent entry that vanishes on the whole orbit, as most of a lumped mass, adds
    nothing to any Galerkin entry)."""
    return np.any(table != 0.0, axis=1)


def harmonic_tail(X: np.ndarray, fraction: float = 0.1) -> float:
    """Share of the oscillating response carried by the highest harmonics:
    |X_k, k > H - ceil(fraction H)| / |X_k, k >= 1| (Frobenius norms; 0 for a constant).
    """
    H = (X.shape[0] - 1) // 2
    n_top = max(1, math.ceil(fraction * H))
    total = np.linalg.norm(X[1:])
    return float(np.linalg.norm(X[1 + 2 * (H - n_top) :]) / total) if total > 0 else 0.0


__all__ = [
    "FourierBasis",
    "default_n_samples",
    "harmonic_tail",
    "nonzero_rows",
    "trigonometric_value",
]
