"""The fixed-step Newmark / generalized-alpha loop in compiled code, for a model that
provides a compiled residual-and-tangent kernel (protocol item 13, ``compiled_kernel``).

Steps, Newton iterations and the convergence test run in numba (solvers.time._kernels)
in chunks of CHUNK_STEPS steps; between chunks the loop returns to Python for the
progress callback (and so that Ctrl-C is seen). A step whose Newton iteration fails is
handed to the Python step, which halves it as solvers.time.integrate does. The
per-step arithmetic is that of solvers.time.generalized_alpha ``alpha_step``, so both
loops give one trajectory up to round-off (tests/test_time_compiled.py).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numpy as np
from numba import types

from solvers.time import _kernels

#: Steps per call of the compiled loop: 256 steps of the default FE model take ~30 ms
#: (a call's own cost is ~0.1 ms), so progress is reported and Ctrl-C seen that often.
CHUNK_STEPS = 256


class CompiledKernel(NamedTuple):
    """What ``system.compiled_kernel()`` returns (protocol item 13).

    kernel : numba-jitted ``kernel(q, v, a, tau, data, c_q, c_v, c_a, want, r, S)``
        (float64 C-contiguous vectors q, v, a, r of shape (n_dof,), scalars tau, c_q,
        c_v, c_a, the boolean want, S of shape (n_dof, 2 bandwidth + 1)): overwrite r
        with r(q, v, a, tau) and, if want, S with the band of c_q dr/dq + c_v dr/dv +
        c_a dr/da, S[i, bandwidth + j - i] holding entry (i, j).
    data : tuple of the kernel's fixed inputs (arrays and scalars).
    bandwidth : the largest |i - j| of a nonzero entry of the tangents.
    """

    kernel: Any
    data: tuple
    bandwidth: int


def compiled_kernel(system) -> CompiledKernel | None:
    """The system's compiled kernel, or None when it has none (the Python loop runs)."""
    make = getattr(system, "compiled_kernel", None)
    return None if make is None else make()


_ENTRIES: dict = {}


def _kernel_signature(data_type):
    vector = types.float64[::1]
    return types.none(
        vector,
        vector,
        vector,
        types.float64,
        data_type,
        types.float64,
        types.float64,
        types.float64,
        types.boolean,
        vector,
        types.float64[:, ::1],
    )


def _entry(kernel, args: tuple):
    """The compiled alpha_chunk for the kernel's data types, the kernel typed as a
    first-class function of its signature (not as its dispatcher, whose type names the
    function's address: numba's disk cache would miss it in every new process)."""
    arg_types = tuple(numba.typeof(x) for x in args)
    key = (kernel, arg_types)
    if key not in _ENTRIES:
        signature = _kernel_signature(arg_types[0])
        kernel.compile(signature)
        full = (types.FunctionType(signature),) + arg_types
        _kernels.alpha_chunk.compile(full)
        # numba's CompileResult is a namedtuple of a field list its stubs do not spell out
        _ENTRIES[key] = _kernels.alpha_chunk.overloads[full].entry_point  # type: ignore[attr-defined]
    return _ENTRIES[key]


class CompiledLoop:
    """The compiled step loop of one run: its kernel, scratch and factorisation.

    ``run(q, v, a, k, k_stop, Q, V, first_stored)`` advances the state arrays (q, v, a)
    in place over steps k .. k_stop - 1 and returns (status, k, newton_iterations) as
    solvers.time._kernels.alpha_chunk."""

    def __init__(self, compiled: CompiledKernel, n: int, tau0: float, h: float, par, options):
        w = int(compiled.bandwidth)
        if not 0 <= w < n:
            raise ValueError(f"bandwidth must lie in [0, {n - 1}], got {w!r}")
        self.kernel, self.data = compiled.kernel, compiled.data
        self.tau0, self.h = float(tau0), float(h)
        self.par = (float(par.alpha_m), float(par.alpha_f), float(par.gamma), float(par.beta))
        self.tol, self.max_newton = float(options.newton_tol), int(options.max_newton)
        self.reuse = bool(options.reuse_tangent)
        self.n_factorizations = 0
        self.work = (
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.zeros((n, 2 * w + 1)),
            np.zeros((n, 3 * w + 1)),
            np.zeros(n, dtype=np.int64),
            np.zeros(n, dtype=np.int64),
            np.zeros(1, dtype=np.bool_),
        )

    def run(self, q, v, a, k: int, k_stop: int, Q, V, first_stored: int):
        counts = np.zeros(2, dtype=np.int64)
        args = (
            self.data,
            q,
            v,
            a,
            self.tau0,
            self.h,
            int(k),
            int(k_stop),
            self.par,
            self.tol,
            self.max_newton,
            self.reuse,
            self.work,
            Q,
            V,
            int(first_stored),
            counts,
        )
        status, k = _entry(self.kernel, args)(self.kernel, *args)
        self.n_factorizations += int(counts[1])
        return int(status), int(k), int(counts[0])
