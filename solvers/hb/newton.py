"""Newton's method on a harmonic-balance problem at a fixed parameter (the start of a
branch, the orbit at a given Omega), its failures reported, not raised."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from solvers.linalg import linear_solve

log = logging.getLogger(__name__)


@dataclass
class HBSolution:
    """Outcome of :func:`newton_at` (Newton at a fixed parameter)."""

    x: np.ndarray
    lam: float
    success: bool
    status: int
    message: str
    n_iter: int
    residual_norm: float
    step_norm: float


def newton_at(
    problem, x0: np.ndarray, lam: float, tol: float = 1e-10, max_iter: int = 30
) -> HBSolution:
    """Newton's method on R(x, lam) = 0 of a HarmonicBalanceProblem at fixed lam.

    Converged when the correction satisfies |dx|_inf <= tol max(1, |x|_inf); a failure
    (no convergence in max_iter, non-finite residual, singular Jacobian) returns
    success False with the reason, the last iterate kept only for diagnosis.
    """
    x = np.array(x0, dtype=float)
    step = np.inf
    for it in range(1, max_iter + 1):
        R = problem.residual(x, lam)
        if not np.all(np.isfinite(R)):
            return _failed(problem, x, lam, it, np.inf, step, "non-finite residual")
        J, _ = problem.jacobian(x, lam)
        try:
            dx = linear_solve(J, -R, problem.eliminable)
        except np.linalg.LinAlgError as err:
            return _failed(
                problem, x, lam, it, np.linalg.norm(R), step, f"singular Jacobian ({err})"
            )
        x += dx
        step = float(np.max(np.abs(dx)))
        if step <= tol * max(1.0, float(np.max(np.abs(x)))):
            res = float(np.linalg.norm(problem.residual(x, lam)))
            return HBSolution(x, float(lam), True, 0, "converged", it, res, step)
    return _failed(
        problem,
        x,
        lam,
        max_iter,
        np.linalg.norm(problem.residual(x, lam)),
        step,
        f"no convergence in {max_iter} iterations",
    )


def _failed(problem, x, lam, it, res, step, why) -> HBSolution:
    message = (
        f"harmonic balance Newton failed at {problem.parameter}={lam:.8g} "
        f"(H={problem.n_harmonics}, iteration {it}): {why}; |R|={res:.3g}, "
        f"last |dx|={step:.3g}"
    )
    log.warning(message)
    return HBSolution(x, float(lam), False, 1, message, it, float(res), float(step))


__all__ = ["HBSolution", "newton_at"]
