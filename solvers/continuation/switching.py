"""Branch switching: the start of a new branch at a located period doubling or branch
point, continued by solvers.continuation.stepping."""

from __future__ import annotations

import numpy as np

from physics.errors import BadInput
from solvers.continuation.corrector import Corrector, unknown_scale
from solvers.continuation.stepping import continuation
from solvers.options import ContinuationOptions
from solvers.results import Branch, SpecialPoint


def switch_at_period_doubling(
    problem,
    point: SpecialPoint,
    amplitude: float,
    options: ContinuationOptions | None = None,
    direction: int = 1,
    progress=None,
    doubled=None,
) -> Branch:
    """Start the period-2 branch at a period-doubling point of ``problem``.

    The doubled problem (``problem.period_doubled()``) has a branch point where the
    period-1 orbit has the multiplier -1; its new branch leaves along the Floquet
    eigenvector e of that multiplier. The start is x_PD + amplitude e (e of unit scaled
    norm, its largest component of the sign of ``direction``), corrected on the
    hyperplane normal to (e, 0).
    ``problem`` must provide ``period_doubled()`` (or pass the doubled problem as
    ``doubled``) and ``monodromy(x, lam)``.
    """
    options = options or ContinuationOptions()
    if point.kind != "PD":
        raise BadInput(f"point must be a PD special point, got kind {point.kind!r}")
    mu, vectors = np.linalg.eig(problem.monodromy(point.x, point.lam))
    e = vectors[:, int(np.argmin(np.abs(mu + 1.0)))]
    e = np.real(e * np.conj(e[np.argmax(np.abs(e))]))  # the real eigenvector
    scale = unknown_scale(options, int(problem.n_unknowns), problem)
    t = _orient(np.append(e / scale[:-1], 0.0), direction)
    x_start = point.x + amplitude * t[:-1] * scale[:-1]
    doubled = problem.period_doubled() if doubled is None else doubled
    return continuation(doubled, x_start, point.lam, options, tangent=t * scale, progress=progress)


def switch_at_branch_point(
    problem,
    point: SpecialPoint,
    amplitude: float,
    options: ContinuationOptions | None = None,
    direction: int = 1,
    progress=None,
) -> Branch:
    """Start the crossing branch at a located branch point.

    At a simple BP the null space of the scaled [R_x, R_lam] is two-dimensional; the new
    direction is its vector orthogonal to the tangent t of the branch the point was found
    on, i.e. the null vector of the bordered matrix B = [[R_x, R_lam], [t^T]], found by
    inverse iteration with one factorisation of B (singular at the BP up to the location
    tolerance, so ``options.branch_switch_iterations`` iterations converge; a dense SVD
    costs 4 s at the 2432 unknowns of the FE branch). The start is z_BP + amplitude t_new.
    """
    options = options or ContinuationOptions()
    if point.kind != "BP":
        raise BadInput(f"point must be a BP special point, got kind {point.kind!r}")
    corrector = Corrector(problem, options)
    z = corrector.to_z(point.x, point.lam)
    Jx, Jl = corrector.jacobian(z)
    t = np.asarray(point.tangent, dtype=float) / np.linalg.norm(point.tangent)
    lu = corrector.bordered_factorization(Jx, Jl, t)
    v = np.random.default_rng(0).standard_normal(z.size)  # deterministic start
    for _ in range(options.branch_switch_iterations):
        v = lu.solve(v)
        v /= np.linalg.norm(v)
    t_new = _orient(v - (v @ t) * t, direction)
    t_new /= np.linalg.norm(t_new)
    x_start, lam_start = corrector.x_lam(z + amplitude * t_new)
    return continuation(
        problem, x_start, lam_start, options, tangent=t_new * corrector.scale, progress=progress
    )


def _orient(t: np.ndarray, direction: int) -> np.ndarray:
    """Unit vector along t whose largest x-component has the sign of ``direction``."""
    t = t / np.linalg.norm(t)
    return t * direction * np.sign(t[np.argmax(np.abs(t[:-1]))])


__all__ = ["switch_at_branch_point", "switch_at_period_doubling"]
