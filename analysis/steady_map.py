"""Steady states of a fixed-step time integrator, extrapolated in the time step and
compared with the periodic branch.

Along the stable branch the orbit attracts weakly (|mu| ~ 0.97 per response period), so
a fixed-step integrator started anywhere needs thousands of periods to settle, and its
per-period defect d moves the state it settles to by ~d / (1 - |mu|). Both are
avoided here: the integrator's own periodic steady state is the fixed point of its
one-response-period map P_dt (two forcing periods, p = 2),

    P_dt(y) - y = 0,    y = (q, v, a) at tau = 0 (mod 2 T_f),                   # Eq. (TM1)

found by Newton's method started from the harmonic-balance orbit. The state carries the
acceleration, the scheme's own third state variable, so that no start needs
r(q, v, a) = 0 solved for a: the FE model's nearly massless rotations make that
ill-posed off an equilibrated state. At each step size Newton starts from the fixed
point predicted by y(dt) = y(0) + C dt^2 through the two coarser ones (the first finer
one through the coarsest and the branch's orbit, y(0)), with the exact Jacobian of P_dt
there, the step derivatives carried through one map (solvers.time.integrate
``sensitivity``; forward differences had cost one map per unknown), then updated by
Broyden's rank-one formula: two iterations per finer step size on the FE branch, where
the coarsest step's Jacobian, carried over, had taken 6 to 9 with a start at the coarser
fixed point. It only steers the iteration, whose converged point is exact to
the residual tolerance. The tip maxima over that orbit
converge like dt^2 (Newmark, generalized-alpha) and are Richardson-extrapolated in dt
(analysis.extrapolation.limit) and compared with the branch (harmonic balance at the
same Omega, whose H-error is far below the dt-error).

For the FE model use generalized-alpha (rho_inf < 1): under Newmark's trapezoidal rule
the stiff, overdamped axial and shear modes keep amplification factors near -1, so
P_dt - I is nearly singular in their directions and every step needs many Newton
iterations; rho_inf = 0.9 damps them by 0.9 per step.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import scipy.linalg

from analysis.extrapolation import limit
from analysis.simulate import AMPLITUDES, tip_maxima
from physics.errors import BadInput, ConvergenceFailure, NoSolution
from solvers.time.generalized_alpha import consistent_acceleration
from solvers.time.integrate import TimeOptions, integrate

log = logging.getLogger(__name__)

#: Steps per forcing period of the dt-sequence.
STEPS = (100, 200, 400)
#: Stable-branch frequencies at 0.20 g (between the lower PD point and the fold).
OMEGAS = (3.65, 3.70, 3.76)
#: Newton tolerance of the fixed point: max norm of P(y) - y in q and in v, relative to
#: max(1, that block's max norm). The orbit attracts weakly (1 - |mu| ~ 0.03), so the
#: state is within ~30 MAP_TOL of the fixed point: 3e-9, far below the dt-differences
#: that are extrapolated.
MAP_TOL = 1e-10
#: Newton tolerance of each time step in the maps: the map's noise stays far below
#: MAP_TOL (at the integrators' default, 1e-10, it is ~1e-11 and Newton stalls there).
STEP_TOL = 1e-12
#: Tip deflection, relative to the branch's largest, below which a branch point is left
#: out as a start: the straight solution, or the lateral branch next to a tongue edge,
#: where its stability is marginal (at 0.15 g the small-amplitude points next to the
#: upper edge are flagged stable and lead away from the large-amplitude branch).
NONTRIVIAL = 0.05


def period_map(
    system,
    y: np.ndarray,
    steps_per_period: int,
    method: str = "newmark",
    rho_inf: float = 1.0,
    p: int = 2,
    sensitivity: bool = False,
):
    """The state (q, v, a) after p forcing periods from y = (q, v, a) at tau = 0, and the
    history (with ``sensitivity``, its ``sensitivity``: the map's exact Jacobian)."""
    n = system.n_dof
    T = system.forcing_period
    options = TimeOptions(
        method=method, dt=T / steps_per_period, rho_inf=rho_inf, newton_tol=STEP_TOL
    )
    hist = integrate(
        system, y[:n], y[n : 2 * n], 0.0, p * T, options, a0=y[2 * n :], sensitivity=sensitivity
    )
    if not hist.success:
        raise ConvergenceFailure(f"time integration failed: {hist.message}")
    return np.concatenate([hist.q[:, -1], hist.v[:, -1], hist.a_final]), hist


def integrator_steady_state(
    system,
    y0: np.ndarray,
    steps_per_period: int,
    method: str = "newmark",
    rho_inf: float = 1.0,
    p: int = 2,
    tol: float = MAP_TOL,
    max_iter: int = 20,
) -> dict:
    """Fixed point of the one-response-period map (Eq. TM1) from y0 by Newton's method.

    y0 : (q, v, a), or (q, v) with a from the equations of motion at tau = 0.
    The Jacobian dP/dy - I is computed exactly by the map at y0 that gives the first
    residual, Broyden-updated after every step, and computed again where a Newton step,
    halved up to MAX_HALVINGS times, does not reduce the residual or makes the
    integration fail.
    Returns {"y", "history" (the orbit over one response period), "tip" (tip maxima over
    it), "n_iter", "n_maps" (period maps integrated), "residual"}; raises ConvergenceFailure when
    Newton does not converge, saying how far it got.
    """
    n = system.n_dof
    y = np.asarray(y0, dtype=float).copy()
    if y.size == 2 * n:
        y = np.concatenate([y, consistent_acceleration(system, y[:n], y[n:], 0.0)])
    if y.size != 3 * n:
        raise BadInput(f"y0 must have 2 n_dof or 3 n_dof = {3 * n} entries, got {y.size}")
    maps = _Maps(system, steps_per_period, method, rho_inf, p)
    Py, hist = maps(y, sensitivity=True)  # the residual and the Jacobian at y0
    R = Py - y
    residual = _residual(R, y, n)
    B, fresh, n_iter = hist.sensitivity - np.eye(y.size), True, 0
    while residual > tol:
        if n_iter == max_iter:
            raise ConvergenceFailure(
                f"the fixed point of the period map at {steps_per_period} steps "
                f"per period did not converge in {max_iter} Newton iterations "
                f"(relative |P(y) - y| = {residual:.3g})"
            )
        if B is None:
            B, fresh = maps.jacobian(y) - np.eye(y.size), True
        trial = _reducing_step(maps, y, -scipy.linalg.solve(B, R), residual)
        if trial is None:
            if fresh:
                raise ConvergenceFailure(
                    f"the period map at {steps_per_period} steps per period: "
                    f"no Newton step reduces |P(y) - y| = {residual:.3g}"
                )
            B = None
            continue
        y_new, Py, hist, R_new, residual = trial
        s = y_new - y
        B = B + np.outer(R_new - R - B @ s, s) / (s @ s)  # Broyden's update
        y, R, fresh, n_iter = y_new, R_new, False, n_iter + 1
    return {
        "y": y,
        "history": hist,
        "tip": tip_maxima(system, hist.q),
        "n_iter": n_iter,
        "n_maps": maps.count,
        "residual": residual,
    }


#: Halvings of a Newton step of the period map before its Jacobian is recomputed.
MAX_HALVINGS = 3


class _Maps:
    """The period map at one step size, counting the maps integrated."""

    def __init__(self, system, steps_per_period, method, rho_inf, p):
        self.system, self.steps, self.args = system, steps_per_period, (method, rho_inf, p)
        self.count = 0

    def __call__(self, y, sensitivity: bool = False):
        self.count += 1
        return period_map(self.system, y, self.steps, *self.args, sensitivity=sensitivity)

    def jacobian(self, y) -> np.ndarray:
        """The exact Jacobian of the map (one map carrying the step derivatives,
        solvers.time.integrate ``sensitivity``)."""
        return self(y, sensitivity=True)[1].sensitivity


def _reducing_step(maps, y, step, residual):
    """(y, P(y), history, P(y) - y, residual) at the first of y + step, y + step / 2, ...
    (MAX_HALVINGS halvings) whose map succeeds with a smaller residual, or None."""
    for _ in range(MAX_HALVINGS + 1):
        trial = y + step
        try:
            Py, hist = maps(trial)
        except ValueError:  # the integration failed: too long a step
            step = step / 2
            continue
        R = Py - trial
        r = _residual(R, trial, maps.system.n_dof)
        if r < residual:
            return trial, Py, hist, R, r
        step = step / 2
    return None


def _residual(R: np.ndarray, y: np.ndarray, n: int) -> float:
    """max over the q and v blocks of |R| / max(1, |y|) (MAP_TOL); a follows them."""
    return max(
        float(np.max(np.abs(R[k : k + n]))) / max(1.0, float(np.max(np.abs(y[k : k + n]))))
        for k in (0, n)
    )


def stable_lateral_points(branch) -> list:
    """The stable, regular points of ``branch`` off the straight solution."""
    largest = max((pt.record.get("w_tip_max", 0.0) for pt in branch.points), default=0.0)
    return [
        pt
        for pt in branch.points
        if pt.record.get("stable")
        and not pt.special
        and pt.record.get("w_tip_max", 0.0) > NONTRIVIAL * largest
    ]


def hb_orbit_at(problem, branch, Omega: float):
    """The harmonic-balance solution at Omega on the stable part of ``branch`` off the
    straight solution: Newton at fixed Omega from the straight-line interpolation
    between the two consecutive stable points that bracket Omega (a lone nearest point
    can be far along a steep branch), else from the nearest stable point. Returns
    (x, tip maxima)."""
    stable = stable_lateral_points(branch)
    if not stable:
        raise NoSolution("the branch has no stable point off the straight solution")
    x0 = _bracketed_start(branch, {id(pt) for pt in stable}, Omega)
    if x0 is None:
        x0 = min(stable, key=lambda pt: abs(pt.lam - Omega)).x
    sol = problem.solve(x0, Omega)
    if not sol.success:
        raise ConvergenceFailure(sol.message)
    return sol.x, problem.observable_maxima(sol.x, Omega)


def _bracketed_start(branch, stable_ids: set, Omega: float):
    """x interpolated at Omega between consecutive stable branch points that bracket it
    (the one of largest amplitude when several do), or None."""
    pairs = [
        (a, b)
        for a, b in zip(branch.points[:-1], branch.points[1:])
        if id(a) in stable_ids
        and id(b) in stable_ids
        and min(a.lam, b.lam) <= Omega <= max(a.lam, b.lam)
        and a.lam != b.lam
    ]
    if not pairs:
        return None
    a, b = max(pairs, key=lambda ab: ab[0].record.get("w_tip_max", 0.0))
    t = (Omega - a.lam) / (b.lam - a.lam)
    return (1.0 - t) * np.asarray(a.x) + t * np.asarray(b.x)


def compare_with_branch(
    problem,
    branch,
    Omegas=OMEGAS,
    steps=STEPS,
    method: str = "newmark",
    rho_inf: float = 1.0,
    names=AMPLITUDES,
    system=None,
    progress=None,
) -> list:
    """At each Omega: the integrator's steady tip maxima ``names`` at every
    steps-per-period, their limit in dt (order checked; the schemes' formal order 2 when
    too few points), and the harmonic-balance values of the branch. One dict per Omega.

    system : the model that is integrated in time (default: the branch's). Its DOFs must
        be the first ``system.n_dof`` of the branch's system: the FE model's displacement
        form against the branch of its mixed form (fem.model.FEBeam, q before the
        resultants).
    """
    rows = []
    for Omega in Omegas:
        start = time.perf_counter()
        x, branch_tip = hb_orbit_at(problem, branch, Omega)
        model = problem.system_at(Omega) if system is None else system.with_params(Omega=Omega)
        n = model.n_dof
        _, Q, V, A = problem.states(x, Omega)
        # the orbit at tau = 0: the fixed point's limit dt -> 0
        y_limit = np.concatenate([Q[:n, 0], V[:n, 0], A[:n, 0]])
        # one map turns the physical acceleration into the scheme's own state variable
        # (generalized-alpha's lags it), which Newton would otherwise see as a large,
        # stiff initial transient
        y = period_map(model, y_limit, steps[0], method, rho_inf, problem.p)[0]
        states = {}
        for i, k in enumerate(steps):
            if i:
                y = _predicted_state(y_limit, steps[:i], states, k)
            states[k] = integrator_steady_state(model, y, k, method, rho_inf, problem.p)
            if progress is not None:
                progress(
                    f"Omega={Omega:g}: {k} steps per period, "
                    f"{states[k]['n_iter']} Newton iterations"
                )
        dt = np.array([model.forcing_period / k for k in steps])
        row = {
            "Omega": Omega,
            "steps_per_period": list(steps),
            "method": method,
            "rho_inf": rho_inf,
            "branch": branch_tip,
            "newton_iterations": [states[k]["n_iter"] for k in steps],
            "period_maps": sum(states[k]["n_maps"] for k in steps),
        }
        for name in names:
            value = branch_tip[name]
            seq = [states[k]["tip"][name] for k in steps]
            lim = limit(dt, seq, formal_order=2.0)
            row[name] = {
                "sequence": seq,
                "limit": lim.to_dict(),
                "difference": lim.value - value,
                "relative_difference": (lim.value - value) / abs(value),
                "finest_relative_difference": (seq[-1] - value) / abs(value),
            }
        row["wall_time"] = time.perf_counter() - start
        rows.append(row)
        log.info("time integration at Omega=%g: %.1f s", Omega, row["wall_time"])
    return rows


def _predicted_state(y_limit: np.ndarray, done: tuple, states: dict, steps: int) -> np.ndarray:
    """The fixed point at ``steps`` per period predicted from the last two known ones
    (the branch's orbit ``y_limit`` being that of dt -> 0), assuming y(dt) = y(0) + C dt^2:
    the start of Newton at a finer step, its residual ~100 times smaller than from the
    coarser fixed point."""
    known = [(0.0, y_limit)] + [(1.0 / k, states[k]["y"]) for k in done]
    (h1, y1), (h2, y2) = known[-2:]
    h = 1.0 / steps
    return y2 + (y2 - y1) * (h * h - h2 * h2) / (h2 * h2 - h1 * h1)


__all__ = [
    "OMEGAS",
    "STEPS",
    "compare_with_branch",
    "hb_orbit_at",
    "integrator_steady_state",
    "period_map",
    "stable_lateral_points",
]
