"""Implicit Newmark-family step on the residual r(q, v, a, tau) = 0.

Chung & Hulbert (1993) generalized-alpha: the residual is enforced at the intermediate
state q_{n+1-alpha_f}, v_{n+1-alpha_f}, a_{n+1-alpha_m}, tau_{n+1-alpha_f}, with

    alpha_m = (2 rho - 1) / (rho + 1),  alpha_f = rho / (rho + 1),
    gamma = 1/2 - alpha_m + alpha_f,     beta = (1 - alpha_m + alpha_f)^2 / 4,

second-order accurate and unconditionally stable for linear problems; rho_inf = 1 gives no
numerical dissipation, rho_inf < 1 damps the highest frequencies. Newmark's average
acceleration (trapezoidal) rule is alpha_m = alpha_f = 0, gamma = 1/2, beta = 1/4: it
conserves the energy of linear undamped systems exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.errors import ConvergenceFailure
from solvers.linalg import DENSE_SOLVE_MAX, combine, factorize, linear_solve, to_dense

#: The accuracy order of both schemes (tests/test_time_integration.py observes it).
ORDER = 2


@dataclass(frozen=True)
class AlphaParameters:
    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float

    @classmethod
    def newmark(cls) -> "AlphaParameters":
        return cls(0.0, 0.0, 0.5, 0.25)

    @classmethod
    def chung_hulbert(cls, rho_inf: float) -> "AlphaParameters":
        if not 0.0 <= rho_inf <= 1.0:
            raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf!r}")
        alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
        alpha_f = rho_inf / (rho_inf + 1.0)
        gamma = 0.5 - alpha_m + alpha_f
        return cls(alpha_m, alpha_f, gamma, 0.25 * (1.0 - alpha_m + alpha_f) ** 2)


@dataclass
class StepOutcome:
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    converged: bool
    iterations: int
    residual_norm: float
    Z: np.ndarray | None = None


def alpha_step(
    system,
    q,
    v,
    a,
    tau,
    h,
    par: AlphaParameters,
    tol: float,
    max_newton: int,
    Z: np.ndarray | None = None,
) -> StepOutcome:
    """One step of size h from (q, v, a) at tau; Newton on a_{n+1} with the exact
    effective tangent S = (1-af)(beta h^2 K + gamma h C) + (1-am) M.

    ``Z`` (optional, (3 n, m)): derivatives of (q, v, a) with respect to m parameters,
    carried through the step (:func:`step_sensitivity`) into ``StepOutcome.Z``."""
    am, af, g, b = par.alpha_m, par.alpha_f, par.gamma, par.beta
    q_pred = q + h * v + h * h * (0.5 - b) * a
    v_pred = v + h * (1.0 - g) * a
    a_new = a.copy()
    tau_a = tau + (1.0 - af) * h
    scale = max(1.0, float(np.max(np.abs(q))))
    res_norm, previous = np.inf, np.inf
    for it in range(1, max_newton + 1):
        q_new = q_pred + b * h * h * a_new
        v_new = v_pred + g * h * a_new
        q_a = (1.0 - af) * q_new + af * q
        v_a = (1.0 - af) * v_new + af * v
        a_a = (1.0 - am) * a_new + am * a
        r, (K, C, M) = residual_and_jacobians(system, q_a, v_a, a_a, tau_a)
        res_norm = float(np.linalg.norm(r))
        if not np.all(np.isfinite(r)):
            return StepOutcome(q_new, v_new, a_new, False, it, np.inf)
        S = combine(((1.0 - af) * b * h * h, K), ((1.0 - af) * g * h, C), ((1.0 - am), M))
        solve = factorize(S)
        da = -solve(r)
        a_new = a_new + da
        update = b * h * h * float(np.max(np.abs(da)))
        if _converged(update, previous, tol * scale):
            q_new = q_pred + b * h * h * a_new
            v_new = v_pred + g * h * a_new
            Z_new = None if Z is None else step_sensitivity(Z, h, par, (K, C, M), solve)
            return StepOutcome(q_new, v_new, a_new, True, it, res_norm, Z_new)
        previous = update
    return StepOutcome(
        q_pred + b * h * h * a_new, v_pred + g * h * a_new, a_new, False, max_newton, res_norm
    )


class StepFailure(ConvergenceFailure):
    """A step that failed after every halving; ``iterations`` counts its Newton iterations."""

    def __init__(self, message: str, iterations: int):
        super().__init__(message)
        self.iterations = iterations


def robust_step(system, q, v, a, Z, tau, h, par, options):
    """A step of size h, split into 2^k substeps (k <= max_halvings) while Newton fails;
    the sensitivity Z (or None) follows the substeps."""
    iterations = 0
    for level in range(options.max_halvings + 1):
        n_sub = 2**level
        hs = h / n_sub
        qs, vs, as_, Zs = q, v, a, Z
        ok = True
        for j in range(n_sub):
            out = alpha_step(
                system,
                qs,
                vs,
                as_,
                tau + j * hs,
                hs,
                par,
                options.newton_tol,
                options.max_newton,
                Zs,
            )
            iterations += out.iterations
            if not out.converged:
                ok = False
                break
            qs, vs, as_, Zs = out.q, out.v, out.a, out.Z
        if ok:
            return qs, vs, as_, Zs, iterations, level
    raise StepFailure(
        f"Newton did not converge at tau={tau + j * hs:.6g} with step {hs:.3g} after "
        f"{options.max_halvings} halvings (residual norm {out.residual_norm:.3g}); "
        f"history kept up to tau={tau:.6g}",
        iterations,
    )


def _converged(update: float, previous: float, tol: float) -> bool:
    """Whether the q-error left after a Newton update of size ``update`` (the one before
    it ``previous``) is within ``tol``: the update itself, or its geometric bound
    update rho / (1 - rho) with the measured contraction rho = update / previous < 1. On
    the FE orbit the updates go 2e-3, 1e-6, 3e-11 (in a): the bound accepts after the
    second (its error 1e-14 in q) where the update alone needed the third."""
    if update <= tol:
        return True
    if not np.isfinite(previous):  # no contraction measured yet
        return False
    rho = update / previous
    return rho < 1.0 and update * rho / (1.0 - rho) <= tol


def step_sensitivity(Z: np.ndarray, h: float, par: AlphaParameters, tangents, solve):
    """d(q, v, a)_{n+1} = G d(q, v, a)_n applied to the columns of Z, G the derivative of
    the step: with the residual r(q_a, v_a, a_a) = 0 at the intermediate state,

        S da_{n+1} = -(K dq + ((1-af) h K + C) dv
                       + ((1-af) h^2 (1/2 - beta) K + (1-af) h (1-gamma) C + am M) da),
        dq_{n+1} = dq + h dv + h^2 ((1/2 - beta) da + beta da_{n+1}),
        dv_{n+1} = dv + h ((1 - gamma) da + gamma da_{n+1}),

    K, C, M the tangents and ``solve`` the factorised S of the step's last Newton
    iteration (at the converged state to the size of its last update)."""
    am, af, g, b = par.alpha_m, par.alpha_f, par.gamma, par.beta
    K, C, M = tangents
    n = Z.shape[0] // 3
    if n <= DENSE_SOLVE_MAX:  # sparse products with 3 n columns cost 3x the dense ones
        K, C, M = to_dense(K), to_dense(C), to_dense(M)
    dq, dv, da = Z[:n], Z[n : 2 * n], Z[2 * n :]
    rhs = (
        K @ (dq + (1.0 - af) * h * dv + (1.0 - af) * h * h * (0.5 - b) * da)
        + C @ (dv + (1.0 - af) * h * (1.0 - g) * da)
        + am * (M @ da)
    )
    da_new = -solve(rhs)
    return np.vstack(
        [
            dq + h * dv + h * h * ((0.5 - b) * da + b * da_new),
            dv + h * ((1.0 - g) * da + g * da_new),
            da_new,
        ]
    )


def residual_and_jacobians(system, q, v, a, tau):
    """Protocol item 10 when the model has it, else residual and jacobians separately."""
    if hasattr(system, "residual_and_jacobians"):
        return system.residual_and_jacobians(q, v, a, tau)
    return system.residual(q, v, a, tau), system.jacobians(q, v, a, tau)


def consistent_acceleration(system, q, v, tau) -> np.ndarray:
    """a(0) from r(q, v, a, tau) = 0 (the residual is linear in a)."""
    r0 = system.residual(q, v, np.zeros_like(q), tau)
    _, _, M = system.jacobians(q, v, np.zeros_like(q), tau)
    return -linear_solve(M, r0)
