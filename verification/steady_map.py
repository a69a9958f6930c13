"""Steady states of a fixed-step time integrator, extrapolated in the time step and
compared with the periodic branch.

Along the stable branch the orbit attracts weakly (|mu| ~ 0.97 per response period), so
a fixed-step integrator started anywhere needs thousands of periods to settle, and its
per-period defect d moves the state it settles to by ~d / (1 - |mu|) (README). Both are
avoided here: the integrator's own periodic steady state is the fixed point of its
one-response-period map P_dt (two forcing periods, p = 2),

    P_dt(y) - y = 0,    y = (q, v) at tau = 0 (mod 2 T_f),                      # Eq. (TM1)

found by Newton's method started from the harmonic-balance orbit. The Jacobian of P_dt
is a forward difference (one map per unknown): it only steers the iteration, whose
converged point is exact to the residual tolerance. The tip maxima over that orbit
converge like dt^2 (Newmark) and are Richardson-extrapolated in dt
(verification.convergence.limit) and compared with the branch (harmonic balance at the
same Omega, whose H-error is far below the dt-error).
"""
from __future__ import annotations

import logging
import time

import numpy as np

from solvers.extrema import AMPLITUDES
from solvers.linalg import linear_solve
from solvers.time.integrate import TimeOptions, integrate
from verification.convergence import limit
from verification.simulate import tip_maxima

log = logging.getLogger(__name__)

#: Steps per forcing period of the dt-sequence.
STEPS = (100, 200, 400)
#: Stable-branch frequencies at 0.20 g (between the lower PD point and the fold).
OMEGAS = (3.65, 3.70, 3.76)
#: Newton tolerance of the fixed point (max norm of P(y) - y), relative to |y|.
MAP_TOL = 1e-11
#: Forward-difference step of the map's Jacobian, relative to max(1, |y|).
FD_STEP = 1e-7


def period_map(system, y: np.ndarray, steps_per_period: int, method: str = "newmark",
               rho_inf: float = 1.0, p: int = 2):
    """The state after p forcing periods from y = (q, v) at tau = 0, and the history."""
    n = system.n_dof
    T = system.forcing_period
    options = TimeOptions(method=method, dt=T / steps_per_period, rho_inf=rho_inf)
    hist = integrate(system, y[:n], y[n:], 0.0, p * T, options)
    if not hist.success:
        raise ValueError(f"time integration failed: {hist.message}")
    return np.concatenate([hist.q[:, -1], hist.v[:, -1]]), hist


def integrator_steady_state(system, y0: np.ndarray, steps_per_period: int,
                            method: str = "newmark", rho_inf: float = 1.0, p: int = 2,
                            tol: float = MAP_TOL, max_iter: int = 12, jacobian=None) -> dict:
    """Fixed point of the one-response-period map (Eq. TM1) from y0 by Newton's method.

    ``jacobian`` : dP/dy to reuse (the chord method; from another step size it still
    steers well, the map's Jacobian being the monodromy matrix up to O(dt^2)); computed
    by forward differences at the first iterate when None.
    Returns {"y", "history" (the orbit over one response period), "tip" (tip maxima over
    it), "n_iter", "residual", "jacobian"}; raises ValueError when Newton does not
    converge.
    """
    y = np.asarray(y0, dtype=float).copy()
    for it in range(1, max_iter + 1):
        Py, hist = period_map(system, y, steps_per_period, method, rho_inf, p)
        R = Py - y
        scale = max(1.0, float(np.max(np.abs(y))))
        residual = float(np.max(np.abs(R)))
        if residual <= tol * scale:
            return {"y": y, "history": hist, "tip": tip_maxima(system, hist.q),
                    "n_iter": it - 1, "residual": residual, "jacobian": jacobian}
        if jacobian is None:
            jacobian = _map_jacobian(system, y, Py, steps_per_period, method, rho_inf, p)
        y = y - linear_solve(jacobian - np.eye(y.size), R)
    raise ValueError(f"the fixed point of the period map at {steps_per_period} steps per "
                     f"period did not converge in {max_iter} Newton iterations (|P(y) - y| = "
                     f"{residual:.3g})")


def _map_jacobian(system, y, Py, steps_per_period, method, rho_inf, p) -> np.ndarray:
    """Forward differences of the period map, one column per unknown."""
    eps = FD_STEP * max(1.0, float(np.max(np.abs(y))))
    J = np.empty((y.size, y.size))
    for j in range(y.size):
        e = np.zeros(y.size)
        e[j] = eps
        J[:, j] = (period_map(system, y + e, steps_per_period, method, rho_inf, p)[0] - Py) / eps
    return J


def hb_orbit_at(problem, branch, Omega: float):
    """The harmonic-balance solution at Omega on the stable part of ``branch``: Newton at
    fixed Omega from the nearest stable point. Returns (x, tip maxima)."""
    stable = [pt for pt in branch.points if pt.record.get("stable")]
    if not stable:
        raise ValueError("the branch has no stable point")
    start = min(stable, key=lambda pt: abs(pt.lam - Omega))
    sol = problem.solve(start.x, Omega)
    if not sol.success:
        raise ValueError(sol.message)
    return sol.x, problem.tip_maxima(sol.x, Omega)


def compare_with_branch(problem, branch, Omegas=OMEGAS, steps=STEPS, method: str = "newmark",
                        rho_inf: float = 1.0, names=AMPLITUDES, progress=None) -> list:
    """At each Omega: the integrator's steady tip maxima ``names`` at every
    steps-per-period, their limit in dt (order checked; Newmark's formal order 2 when too
    few points), and the harmonic-balance values of the branch. One dict per Omega."""
    rows = []
    for Omega in Omegas:
        start = time.perf_counter()
        x, branch_tip = hb_orbit_at(problem, branch, Omega)
        system = problem.system_at(Omega)
        _, Q, V, _ = problem.states(x, Omega)
        y = np.concatenate([Q[:, 0], V[:, 0]])          # the orbit at tau = 0
        states, jacobian = {}, None
        for n in steps:
            states[n] = integrator_steady_state(system, y, n, method, rho_inf, problem.p,
                                                jacobian=jacobian)
            y, jacobian = states[n]["y"], states[n]["jacobian"]
            if progress is not None:
                progress(f"Omega={Omega:g}: {n} steps per period, "
                         f"{states[n]['n_iter']} Newton iterations")
        dt = np.array([system.forcing_period / n for n in steps])
        row = {"Omega": Omega, "steps_per_period": list(steps), "branch": branch_tip,
               "newton_iterations": [states[n]["n_iter"] for n in steps]}
        for name in names:
            value = branch_tip[name]
            seq = [states[n]["tip"][name] for n in steps]
            lim = limit(dt, seq, formal_order=2.0)
            row[name] = {"sequence": seq, "limit": lim.to_dict(),
                         "difference": lim.value - value,
                         "relative_difference": (lim.value - value) / abs(value),
                         "finest_relative_difference": (seq[-1] - value) / abs(value)}
        row["wall_time"] = time.perf_counter() - start
        rows.append(row)
        log.info("time integration at Omega=%g: %.1f s", Omega, row["wall_time"])
    return rows


__all__ = ["OMEGAS", "STEPS", "compare_with_branch", "hb_orbit_at",
           "integrator_steady_state", "period_map"]
