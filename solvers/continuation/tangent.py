"""The unit tangent of a branch and the branch-point test, from the bordered matrix.

The tangent at a converged point solves [[R_x, R_lam], [t_ref^T]] y = (0, 1) with t_ref
the previous tangent, t = y / |y|, so its orientation follows t_ref; the same
factorisation gives the branch-point test det [[R_x, R_lam], [t^T]] (Govaerts 2000,
Sect. 3-4), which changes sign at a simple branch point.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla

from solvers.continuation.corrector import Corrector


def tangent(corrector: Corrector, Jx, Jl, t_ref) -> tuple[np.ndarray, tuple[float, float]]:
    """Unit tangent t (t . t_ref > 0) and the branch-point test (sign, log|det|) of
    [J; t^T], both from one factorisation of B = [J; t_ref^T] (the corrector's last one
    when it was of this B): B y = e_{n+1} gives t = y / |y|, and
    det [J; t^T] = det B / (t_ref . t) = det B |y|."""
    rhs = np.zeros(corrector.n + 1)
    rhs[-1] = 1.0
    lu = corrector.bordered_factorization(Jx, Jl, t_ref)
    y = lu.solve(rhs)
    sign, logdet = lu.slogdet()
    norm = float(np.linalg.norm(y))
    return y / norm, (sign, logdet + math.log(norm))


def refined_tangent(corrector: Corrector, z, t_ref) -> tuple[np.ndarray, tuple[float, float]]:
    """:func:`tangent` at a z accepted on a chord update, without its Jacobian: B y =
    e_{n+1} for B = [J(z); t_ref^T] by GMRES on B_0^-1 B y = B_0^-1 e_{n+1} from
    y = B_0^-1 e_{n+1}, with B_0 the corrector's last factorisation (at a point
    ds^2 |kappa| away) and the products B y from the problem's ``jacobian_operator``, to
    the relative tolerance ``tangent_tol`` (preconditioned, the residual is the error of
    y). On the FE branch (3 elements of order 4, H = 30) that takes 3-9 products and
    gives the factorised tangent to 4e-12. Branch-point test: det B has the sign of
    det B_0 when every eigenvalue of I - B_0^-1 B is below 1 in modulus (the real
    eigenvalues of B_0^-1 B are then positive); the chord updates that accepted z
    contracted by ``chord_rate`` under that iteration matrix (with B between their
    iterates). Its log|det| is taken from B_0 (the magnitude only scales the jump check
    of a branch point's location, whose trial points are factorised). When GMRES has not
    converged in ``tangent_products`` products (a Jacobian and its factorisation cost
    about 12 on the FE branch), the Jacobian at z is assembled instead."""
    lu = corrector.last_factorization
    x, lam = corrector.x_lam(z)
    apply = corrector.problem.jacobian_operator(x, lam)
    scale, n = corrector.scale, corrector.n

    def preconditioned(y):
        return lu.solve(np.append(apply(y[:-1] * scale[:-1], y[-1] * scale[-1]), t_ref @ y))

    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    start = lu.solve(rhs)
    options = corrector.opt
    y, info = spla.gmres(
        spla.LinearOperator((n + 1,) * 2, matvec=preconditioned, dtype=float),
        start,
        x0=start.copy(),
        rtol=options.tangent_tol,
        atol=0.0,
        restart=options.tangent_products,
        maxiter=1,
    )
    if info != 0:
        return tangent(corrector, *corrector.jacobian(z), t_ref)
    sign, logdet = lu.slogdet()
    norm = float(np.linalg.norm(y))
    return y / norm, (sign, logdet + math.log(norm))


def accepted_tangent(
    corrector: Corrector, z, Jx, Jl, t_ref
) -> tuple[np.ndarray, tuple[float, float]]:
    """The tangent and branch-point test at a point z the corrector accepted: from its
    Jacobian (Jx, Jl) when a Newton update accepted it, else (Jx None, a chord update)
    refined (:func:`refined_tangent`)."""
    if Jx is not None:
        return tangent(corrector, Jx, Jl, t_ref)
    return refined_tangent(corrector, z, t_ref)


__all__ = ["accepted_tangent", "refined_tangent", "tangent"]
