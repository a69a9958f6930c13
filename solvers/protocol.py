"""The one contract between models and solvers.

A mechanical system is written, in dimensionless time tau, as

    r(q, v, a, tau) = M(q) a + f(q, v, tau) = 0,

with q the generalised coordinates (modal amplitudes or finite-element DOFs),
v = dq/dtau and a = d^2q/dtau^2. The residual is linear in a.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from physics.errors import BadInput, NoSolution


@runtime_checkable
class MechanicalSystem(Protocol):
    """Contract every model implements (numbered, as in SciPy's ``OdeSolver``).

    1. ``n_dof`` : int, the number of unknowns.
    2. ``residual(q, v, a, tau) -> r`` with shape ``(n_dof,)``.
    3. ``jacobians(q, v, a, tau) -> (dr/dq, dr/dv, dr/da)``, each ``(n_dof, n_dof)``,
       dense ``ndarray`` or ``scipy.sparse`` matrix. Exact, not finite differences.
    4. ``params`` : the frozen :class:`physics.case.Case` the model was built
       with; ``with_params(**kw)`` returns a new model with those case fields changed
       (for example ``Omega`` or ``a_x``). Models never mutate themselves.
    5. ``forcing_period`` : float, 2 pi / Omega (the period of the excitation).
    6. ``observables`` and ``observe(q)``: the model's named scalar outputs and their
       values at q of shape ``(n_dof,)`` or ``(n_dof, n_t)`` (time on the last axis), as
       solvers.observables specifies; what the periodic-orbit problems maximise over an
       orbit and record.
    7. ``centreline(q, n_points) -> (x, z)``: positions of ``n_points`` points of the
       deformed centreline relative to the clamp (over L), for plots and export.
    8. ``energy(q, v, tau) -> float`` (optional): kinetic plus potential energy, for
       conservation tests of undamped, unforced systems.
    9. ``residual_batch(Q, V, A, tau)`` and ``jacobians_batch(Q, V, A, tau) ->
       BatchJacobians`` (optional): the residual and the Jacobians at many time samples,
       time on the last axis, for harmonic balance (one kernel call instead of one per
       sample).
    10. ``residual_and_jacobians(q, v, a, tau) -> (r, (dr/dq, dr/dv, dr/da))`` (optional):
       both at once when the model can share work between them; Newton loops use it.
    11. ``initial_state(amplitude) -> (q0, v0)`` (optional): a static equilibrium plus a
       perturbation of the model's own measure ``amplitude``, at rest (used by the
       analyses, not by the solvers).
    12. ``orbit_observables`` and ``observe_orbit(q, v, a, tau, omega)`` (optional):
       quantities of a whole periodic orbit (solvers.observables items 3-4), for a model
       that recovers a value from the equations of motion over the orbit more accurately
       than from the unknowns at one instant.
    13. ``compiled_kernel() -> CompiledKernel | None`` (optional): the residual and the
       effective tangent as a numba-jitted ``kernel(q, v, a, tau, data, c_q, c_v, c_a,
       want, r, S)`` with its fixed inputs ``data`` (a tuple of arrays and scalars) and
       the tangents' half-bandwidth (solvers.time.compiled.CompiledKernel): the kernel
       overwrites r with the residual and, if ``want``, the band array S (n_dof,
       2 bandwidth + 1) with c_q dr/dq + c_v dr/dv + c_a dr/da, entry (i, j) at
       S[i, bandwidth + j - i]. The Newmark-family integrators then run their steps,
       Newton iterations and band LU in compiled code; None, or no such method, keeps
       the Python loop over items 2 and 3 (or 10).
    """

    n_dof: int
    params: Any
    forcing_period: float
    observables: tuple

    def residual(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: float) -> np.ndarray: ...

    def jacobians(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: float): ...

    def with_params(self, **changes) -> "MechanicalSystem": ...

    def observe(self, q: np.ndarray) -> np.ndarray: ...

    def centreline(self, q: np.ndarray, n_points: int = 101): ...


def with_parameter(system, name: str, value: float):
    """``system.with_params(name=value)`` (item 4), a NoSolution when the model rejects the
    value (its case validation raises a ValueError, physics.errors.BadInput or the
    physics.case check): a continuation stepping out of the model's domain then halves
    its step (solvers.continuation.corrector) instead of stopping."""
    try:
        return system.with_params(**{name: value})
    except ValueError as err:
        raise NoSolution(f"{name}={value:.10g} is outside the model's domain: {err}") from err


@runtime_checkable
class AlgebraicProblem(Protocol):
    """What continuation sees: R(x, lam) = 0 with a named scalar parameter.

    1. ``n_unknowns`` : int, the length of x.
    2. ``parameter`` : str, the name of the continued case field (``"Omega"``, ``"a_x"``...).
    3. ``residual(x, lam) -> R`` with shape ``(n_unknowns,)``.
    4. ``jacobian(x, lam) -> (dR/dx, dR/dlam)``: ``(n, n)`` dense or sparse, and ``(n,)``.
    5. ``record(x, lam) -> dict``: the quantities stored with each branch point (the
       maxima of the observables, Floquet multipliers, stability flag...). Called on
       converged points only.
    6. ``eliminable`` (optional): indices of unknowns whose block of dR/dx is diagonal,
       condensed out of every solve (solvers.linalg).
    7. ``cheap_residual`` (optional, default False): True when a residual costs much
       less than a Jacobian and its factorisation, so that the corrector may reuse a
       factorisation for chord updates (solvers.continuation).
    8. ``jacobian_operator(x, lam) -> apply`` (optional): ``apply(dx, dlam)`` returns
       dR/dx dx + dR/dlam dlam at (x, lam), exact, without assembling dR/dx; with it and
       ``cheap_residual`` a continuation step accepts its corrector on a chord update and
       refines its tangent with the corrector's factorisation (one Jacobian per step).
    """

    n_unknowns: int
    parameter: str

    def residual(self, x: np.ndarray, lam: float) -> np.ndarray: ...

    def jacobian(self, x: np.ndarray, lam: float): ...

    def record(self, x: np.ndarray, lam: float) -> dict: ...


@dataclass(frozen=True)
class BatchJacobians:
    """Jacobians at n_t time samples on one CSR pattern (for harmonic balance; protocol item 9).

    ``indptr`` and ``indices`` describe the common CSR structure of all matrices;
    ``dq`` and ``dv`` are (nnz, n_t) data arrays of dr/dq and dr/dv at each sample and
    ``da`` the (nnz,) data of a constant dr/da = M (the FE beam) or (nnz, n_t) of a
    state-dependent one (the modal model). ``matrix(name, k)`` builds one CSR
    matrix; element-level sums (for example sum_k c_k dq[:, k]) can be formed directly on
    the data arrays.
    """

    indptr: np.ndarray
    indices: np.ndarray
    dq: np.ndarray
    dv: np.ndarray
    da: np.ndarray
    #: True: the pattern is the full row-major one and the matrices are used dense (the
    #: modal model's).
    dense: bool = False

    @property
    def shape(self) -> tuple[int, int]:
        n = self.indptr.shape[0] - 1
        return n, n

    def matrix(self, name: str, k: int | None = None) -> sp.csr_matrix:
        """CSR matrix of ``name`` in {"dq", "dv", "da"} at sample k (da needs no k)."""
        if name not in ("dq", "dv", "da"):
            raise BadInput(f"name must be one of 'dq', 'dv', 'da', got {name!r}")
        data = getattr(self, name)
        data = data if data.ndim == 1 else data[:, k]
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
