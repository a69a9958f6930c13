"""Static equilibria of the finite-element beam: Newton with load stepping, and the
critical effective gravity (self-weight buckling).

Equilibrium: R(q, lam) = f_int(q) - f_ext(lam) = 0 (v = 0, no inertia). The load is
applied in increments of lam from 0 to lam_end; each increment starts from a secant
predictor through the last two converged points and is corrected by Newton with the
exact tangent. A failed increment is halved (up to ``max_halvings`` times); the result
then stops at the last converged point, says why and where, and is flagged
unsuccessful. The load paths used here (end moment, end-loaded elastica, gravity below
buckling) are monotone in lam, so no arc-length control is needed.

Buckling: along the straight gravity-loaded path the smallest eigenvalue of the tangent
K_t(q_s(Gamma)) vanishes at Gamma_cr (Greenhill: m g L^3 / EI = 7.837 without tip mass).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from physics.errors import BadInput, ConvergenceFailure
from solvers.linalg import linear_solve

logger = logging.getLogger(__name__)

#: Load steps of a weight with a transverse component (the horizontal cantilever sags by
#: about 0.1 L under the paper's Gamma and tip mass; Newton from the straight beam alone
#: converges too, these steps keep every increment well inside its basin).
SAG_STEPS = 4


def _positive(name: str, value, integer: bool = False) -> None:
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or not math.isfinite(value) or value <= 0:
        kind = "an integer" if integer else "a number"
        raise BadInput(f"{name} must be {kind} in (0, inf), got {value!r}")


@dataclass(frozen=True)
class StaticOptions:
    """Newton and load-stepping controls.

    n_steps : initial number of equal load increments (>= 1).
    xtol : convergence when the Newton increment satisfies
        ||dq||_inf <= xtol max(1, ||q||_inf) (quadratic convergence makes the
        error of the returned point about xtol^2).
    rtol : and the residual satisfies ||R|| <= rtol max(1, ||f_ext||) + the round-off
        floor 1e-13 EA of the axial forces.
    max_newton : Newton iterations per increment.
    max_halvings : consecutive halvings of a failed increment before giving up.
    """

    n_steps: int = 10
    xtol: float = 1e-11
    rtol: float = 1e-8
    max_newton: int = 25
    max_halvings: int = 12

    def __post_init__(self) -> None:
        _positive("n_steps", self.n_steps, integer=True)
        _positive("xtol", self.xtol)
        _positive("rtol", self.rtol)
        _positive("max_newton", self.max_newton, integer=True)
        if (
            isinstance(self.max_halvings, bool)
            or not isinstance(self.max_halvings, int)
            or self.max_halvings < 0
        ):
            raise BadInput(
                f"max_halvings must be an integer in [0, inf), got {self.max_halvings!r}"
            )


@dataclass(frozen=True)
class StaticResult:
    """Outcome of a load-stepped static solve.

    q : (n_dof,) last converged equilibrium (the one at ``lam`` = lam_end on success).
    lam : load factor reached. path_lam (n_points,), path_q (n_dof, n_points): the
    converged load path, the unloaded start included. status: 0 success, 1 Newton failed
    with the smallest increment.
    """

    q: np.ndarray
    lam: float
    success: bool
    status: int
    message: str
    n_steps: int
    n_newton: int
    path_lam: np.ndarray = field(repr=False)
    path_q: np.ndarray = field(repr=False)


def newton(beam, f_ext: np.ndarray, q0: np.ndarray, options: StaticOptions, free=None):
    """Solve f_int(q) = f_ext from q0 on the DOFs ``free`` (all when None; the others
    are held at their values in q0). Returns (q, converged, n_iter, ||R_free||)."""
    q = np.array(q0, dtype=float)
    free = np.arange(beam.n_dof) if free is None else np.asarray(free)
    r_tol = options.rtol * max(1.0, float(np.linalg.norm(f_ext))) + 1e-13 * beam.section.EA
    r = (beam.internal_force(q) - f_ext)[free]
    norm_r = float(np.linalg.norm(r))
    for it in range(1, options.max_newton + 1):
        if not math.isfinite(norm_r):
            return q, False, it, norm_r
        K = beam.tangent_stiffness(q)[free][:, free]
        dq = linear_solve(K, -r)
        q[free] += dq
        r = (beam.internal_force(q) - f_ext)[free]
        norm_r = float(np.linalg.norm(r))
        small = np.max(np.abs(dq)) <= options.xtol * max(1.0, float(np.max(np.abs(q))))
        if small and norm_r <= r_tol:
            return q, True, it, norm_r
    return q, False, options.max_newton, norm_r


def relaxed_shape(
    beam,
    q_static: np.ndarray,
    shape: np.ndarray,
    held,
    n_steps: int,
    options: StaticOptions | None = None,
) -> np.ndarray:
    """The configuration with the DOFs ``held`` at q_static + shape and the others in
    static equilibrium under the gravity load (reached in n_steps amplitude steps).

    Used to start dynamics from a mode-shaped deflection without exciting the stiff
    axial and rotary equations. ValueError (RuntimeError) if Newton fails."""
    options = options or StaticOptions()
    free = np.setdiff1d(np.arange(beam.n_dof), held)
    f_ext = beam.gravity_load()
    q = np.array(q_static, dtype=float)
    for k in range(1, n_steps + 1):
        guess = q.copy()
        guess[held] = q_static[held] + (k / n_steps) * shape[held]
        guess[free] += shape[free] / n_steps
        q, ok, _, norm_r = newton(beam, f_ext, guess, options, free=free)
        if not ok:
            raise ConvergenceFailure(
                f"relaxing the initial shape failed at amplitude step {k}/"
                f"{n_steps} (|R|={norm_r:.3e})"
            )
    return q


def solve_static(
    beam,
    load,
    lam_end: float = 1.0,
    q0=None,
    n_steps: int | None = None,
    options: StaticOptions | None = None,
) -> StaticResult:
    """Equilibrium under the load ``load(lam) -> f_ext (n_dof,)`` at lam = lam_end > 0.

    Parameters
    ----------
    beam : FEBeam.
    load : callable, the external load vector at load factor lam (q0 is in equilibrium
        with load(0); q0 = 0, the straight unloaded beam, by default).
    n_steps : overrides ``options.n_steps``.
    """
    _positive("lam_end", lam_end)
    options = options or StaticOptions()
    if n_steps is not None:
        options = dataclasses.replace(options, n_steps=n_steps)
    q = np.zeros(beam.n_dof) if q0 is None else np.array(q0, dtype=float)
    lam, step0 = 0.0, lam_end / options.n_steps
    step, halvings, n_newton = step0, 0, 0
    path_lam, path_q = [0.0], [q.copy()]
    while lam < lam_end * (1.0 - 1e-14):
        step = min(step, lam_end - lam)
        predictor = q
        if len(path_q) > 1:
            predictor = q + (q - path_q[-2]) * (step / (path_lam[-1] - path_lam[-2]))
        q_new, ok, its, norm_r = newton(beam, load(lam + step), predictor, options)
        n_newton += its
        if ok:
            lam, q = lam + step, q_new
            path_lam.append(lam)
            path_q.append(q.copy())
            step, halvings = min(2.0 * step, step0), 0
            continue
        halvings += 1
        logger.debug("static increment to lam=%.6g failed (|R|=%.3e), halving", lam + step, norm_r)
        if halvings > options.max_halvings:
            message = (
                f"Newton failed to converge at lam={lam + step:.6g} (|R|={norm_r:.3e}) "
                f"with the smallest increment {step:.3g}; stopped at lam={lam:.6g}"
            )
            logger.warning(message)
            return StaticResult(
                q,
                lam,
                False,
                1,
                message,
                len(path_lam) - 1,
                n_newton,
                np.array(path_lam),
                np.array(path_q).T,
            )
        step *= 0.5
    return StaticResult(
        q,
        lam,
        True,
        0,
        f"converged at lam={lam:.6g}",
        len(path_lam) - 1,
        n_newton,
        np.array(path_lam),
        np.array(path_q).T,
    )


def static_equilibrium(beam) -> np.ndarray:
    """The equilibrium of ``beam`` under its weight (the base motion ignored).

    Parameters
    ----------
    beam : FEBeam; gravity follows ``beam.params.gravity`` and its direction
        ``beam.params.gravity_angle`` (physics.case Eq. B1).

    Returns
    -------
    q : ndarray (n_dof,), the equilibrium under the weight's load
        (:meth:`fem.model.FEBeam.gravity_load`): straight and axially compressed upright
        (one Newton load step), sagged when the weight has a transverse component (its
        load in SAG_STEPS steps).

    Raises
    ------
    RuntimeError
        when Newton does not converge (gravity above the buckling load).
    """
    load = beam.gravity_load()
    steps = 1 if beam.params.static_gravity[1] == 0.0 else SAG_STEPS
    result = solve_static(beam, lambda lam: lam * load, n_steps=steps)
    if not result.success:
        raise ConvergenceFailure(f"static equilibrium under gravity failed: {result.message}")
    return result.q


def end_moment(beam, M: float, n_steps: int = 20, options: StaticOptions | None = None):
    """Cantilever under a tip moment M (EI/L units); M = 2 pi k rolls it into k circles."""
    e = np.zeros(beam.n_dof)
    e[beam.dof(beam.mesh.tip_node, "theta")] = 1.0
    return solve_static(beam, lambda lam: lam * M * e, n_steps=n_steps, options=options)


def tip_force(beam, P: float, n_steps: int = 10, options: StaticOptions | None = None):
    """Cantilever under a dead transverse tip force P (EI/L^2 units) along +z."""
    e = np.zeros(beam.n_dof)
    e[beam.dof(beam.mesh.tip_node, "w")] = 1.0
    return solve_static(beam, lambda lam: lam * P * e, n_steps=n_steps, options=options)


# --------------------------------------------------------------------------- buckling
@dataclass(frozen=True)
class BucklingResult:
    """Critical effective gravity: Gamma_cr where the tangent along the straight
    gravity-loaded path becomes singular. Gamma_linear: the linearised estimate from
    K_0 + Gamma K_G; n_iter secant refinements; lowest_eigenvalue at Gamma_cr."""

    Gamma_cr: float
    Gamma_linear: float
    success: bool
    message: str
    n_iter: int
    lowest_eigenvalue: float


def _loaded(beam, Gamma: float):
    """The model with static gravity Gamma (no base excitation), and its tangent at the
    straight equilibrium (dense)."""
    loaded = beam.with_params(Gamma=Gamma, gravity=True, a_x=0.0)
    return loaded, loaded.tangent_stiffness(static_equilibrium(loaded)).toarray()


def _critical_eigenvalue(beam, Gamma: float) -> float:
    """The eigenvalue of smallest modulus of the symmetric mixed tangent
    (FEBeam.symmetric_tangent) at the straight equilibrium under gravity Gamma: it
    crosses zero where the tangent becomes singular, and carries a round-off of ~1e-12
    instead of the displacement form's ~1e-16 EA / Le (the resultant eigenvalues lie
    below -1)."""
    loaded = beam.with_form(True).with_params(Gamma=Gamma, gravity=True, a_x=0.0)
    K, _ = loaded.symmetric_tangent(static_equilibrium(loaded))
    w = scipy.linalg.eigh(K.toarray(), eigvals_only=True)
    return float(w[np.argmin(np.abs(w))])


def critical_gravity(
    beam, Gamma_probe: float = 1.0, tol: float = 1e-7, max_iter: int = 20
) -> BucklingResult:
    """Self-weight buckling load Gamma_cr of ``beam`` (its own tip mass gamma included).

    The linearised estimate solves (K_0 + Gamma K_G) x = 0 with K_G from the tangent at
    Gamma_probe; a secant iteration on the lowest eigenvalue of the exact tangent along
    the (nonlinear, extensible) straight path then refines it to ``tol`` relative. The
    eigenvalue of smallest modulus of the symmetric mixed tangent (``_critical_eigenvalue``)
    is the secant's function: its round-off (~1e-12) allows ``tol`` down to ~1e-10.
    """
    _positive("Gamma_probe", Gamma_probe)
    _, K0 = _loaded(beam, 0.0)
    _, K1 = _loaded(beam, Gamma_probe)
    K_G = (K1 - K0) / Gamma_probe
    nu = scipy.linalg.eigh(K_G, K0, eigvals_only=True, subset_by_index=[0, 0])[0]
    if nu >= 0:
        return BucklingResult(
            math.nan, math.nan, False, "no compressive geometric stiffness", 0, math.nan
        )
    Gamma_lin = -1.0 / nu
    g0, g1 = Gamma_lin * (1 - 1e-4), Gamma_lin * (1 + 1e-4)
    s0 = _critical_eigenvalue(beam, g0)
    s1 = _critical_eigenvalue(beam, g1)
    for it in range(1, max_iter + 1):
        if s1 == s0:  # both eigenvalues at their round-off floor: nothing to gain
            return BucklingResult(
                g1,
                Gamma_lin,
                True,
                "converged to the round-off floor of the lowest eigenvalue",
                it,
                s1,
            )
        g0, g1, s0 = g1, g1 - s1 * (g1 - g0) / (s1 - s0), s1
        s1 = _critical_eigenvalue(beam, g1)
        if abs(g1 - g0) <= tol * abs(g1):
            return BucklingResult(g1, Gamma_lin, True, "converged", it, s1)
    return BucklingResult(
        g1,
        Gamma_lin,
        False,
        f"secant did not converge in {max_iter} iterations (last change {abs(g1 - g0):.3e})",
        max_iter,
        s1,
    )
