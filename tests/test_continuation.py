"""Pseudo-arclength continuation: folds, branch points, period doublings, switching,
failure reporting and saved branches, on problems with known answers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
import scipy.sparse

from physics.errors import BadInput, ConvergenceFailure, NoSolution
from solvers.continuation import (
    Corrector,
    continuation,
    switch_at_branch_point,
    switch_at_period_doubling,
)
from solvers.continuation.tangent import tangent
from solvers.floquet import monodromy_linear, multipliers, nearest_multiplier
from solvers.linalg import bordered_matrix, factorization
from solvers.options import ContinuationOptions
from solvers.results import Branch
from solvers.shooting import ShootingProblem
from tests.reference.oscillators import DuffingMathieu


class Circle:
    """x^2 + lam^2 = 1: folds exactly at lam = +-1 (x = 0)."""

    n_unknowns, parameter = 1, "lam"

    def residual(self, x, lam):
        return np.array([x[0] ** 2 + lam**2 - 1.0])

    def jacobian(self, x, lam):
        return np.array([[2.0 * x[0]]]), np.array([2.0 * lam])

    def record(self, x, lam):
        return {"radius": float(math.hypot(x[0], lam))}


class Pitchfork:
    """x (lam - x^2) = 0: the branches x = 0 and x^2 = lam cross at the BP (0, 0)."""

    n_unknowns, parameter = 1, "lam"

    def residual(self, x, lam):
        return np.array([x[0] * (lam - x[0] ** 2)])

    def jacobian(self, x, lam):
        return np.array([[lam - 3.0 * x[0] ** 2]]), np.array([x[0]])

    def record(self, x, lam):
        return {}


class Breaking:
    """x = lam, but evaluations fail (FloatingPointError) beyond lam = 0.5."""

    n_unknowns, parameter = 1, "lam"

    def residual(self, x, lam):
        if lam > 0.5:
            raise FloatingPointError(f"model undefined at lam={lam}")
        return np.array([x[0] - lam])

    def jacobian(self, x, lam):
        return np.array([[1.0]]), np.array([-1.0])

    def record(self, x, lam):
        return {}


def test_continuation_circle_folds_at_plus_minus_one_and_comes_back():
    """Both folds located to 1e-9 in lam (Brent at locate_tol 1e-10 in arclength; lam is
    quadratic in the arclength error at a fold), every point on the circle to 1e-9, and
    the branch returns to its start after one turn."""
    options = ContinuationOptions(ds=0.05, ds_max=0.1, max_steps=80)
    branch = continuation(Circle(), np.array([1.0]), 0.0, options)
    folds = [sp for sp in branch.special_points if sp.kind == "fold"]
    assert [round(f.lam) for f in folds[:2]] == [1, -1]
    assert all(abs(abs(f.lam) - 1.0) < 1e-9 and f.located for f in folds)
    assert np.max(np.abs(branch.column("radius") - 1.0)) < 1e-9
    angle = np.unwrap(np.arctan2(branch.x[:, 0], branch.lam))
    turn = np.argmax(np.abs(angle - angle[0]) > 2 * math.pi) - 1
    assert abs(branch.x[turn, 0] - 1.0) < 0.05 and abs(branch.lam[turn]) < 0.2


def test_pitchfork_branch_point_located_and_switched():
    """The BP of x (lam - x^2) is at (0, 0): located on the trivial branch to 1e-8 in lam;
    switching follows x = sqrt(lam) up to lam_max. Accepted points satisfy |R| <= 1e-9,
    so |x - sqrt(lam)| <= 1e-9 / (2 x^2) <= 1e-7 on the points (x >= 0.01) is the bound."""
    options = ContinuationOptions(ds=0.05, lam_max=1.0)
    trivial = continuation(Pitchfork(), np.array([0.0]), -1.0, options)
    bp = [sp for sp in trivial.special_points if sp.kind == "BP"]
    assert len(bp) == 1 and abs(bp[0].lam) < 1e-8
    branch = switch_at_branch_point(Pitchfork(), bp[0], 0.01, options)
    assert branch.success and abs(branch.lam[-1] - 1.0) < 1e-12
    assert np.max(np.abs(branch.x[:, 0] - np.sqrt(branch.lam))) < 1e-7


def test_bracketed_stop_ends_the_run_without_locating():
    """``bracket_stops``: the trivial branch of x (lam - x^2) stops at the step over its
    branch point (lam = 0), reported unlocated at the bracket end nearer the zero of the
    test function, without the residuals of Brent's trial points; located, the same
    stop lies inside that bracket to 1e-8."""
    options = ContinuationOptions(
        ds=0.05, ds_max=0.05, lam_max=1.0, stop_on=("BP",), bracket_stops=True
    )
    branch = continuation(Pitchfork(), np.array([0.0]), -1.0, options)
    (bp,) = branch.special_points
    assert bp.kind == "BP" and not bp.located and "bracketed" in bp.message
    assert bp.lam in bp.bracket and bp.bracket[0] < 0.0 < bp.bracket[1]
    located = continuation(
        Pitchfork(), np.array([0.0]), -1.0, dataclasses.replace(options, bracket_stops=False)
    )
    (exact,) = located.special_points
    assert exact.located and abs(exact.lam) < 1e-8 and exact.bracket == bp.bracket
    assert branch.counters()["n_residual"] < located.counters()["n_residual"]
    with pytest.raises(ValueError, match="bracket_stops"):
        ContinuationOptions(bracket_stops=1)


def test_failing_continuation_keeps_branch_and_says_where():
    """Evaluations fail beyond lam = 0.5: the run stops (status 1) with a message naming
    the last converged lam and ds_min; every kept point is converged (|R| <= 1e-9)."""
    options = ContinuationOptions(ds=0.1, ds_max=0.1, ds_min=1e-4)
    branch = continuation(Breaking(), np.array([0.0]), 0.0, options)
    assert not branch.success and branch.status == 1
    assert "ds_min" in branch.message and f"lam={branch.lam[-1]:.10g}" in branch.message
    assert branch.lam[-1] <= 0.5 and branch.lam[-1] > 0.5 - 2e-4
    assert all(abs(pt.x[0] - pt.lam) <= 1e-9 for pt in branch.points)


def test_initial_point_that_does_not_converge_reports_status_2():
    """x^2 + lam^2 = 1 has no solution at lam = 2: status 2, no points stored."""
    branch = continuation(Circle(), np.array([1.0]), 2.0, ContinuationOptions(max_newton=5))
    assert branch.status == 2 and not branch.success and len(branch) == 0
    assert "initial point" in branch.message


def test_branch_ends_exactly_on_the_parameter_bound():
    branch = continuation(
        Circle(), np.array([1.0]), 0.0, ContinuationOptions(ds=0.07, lam_max=0.333)
    )
    assert branch.lam[-1] == pytest.approx(0.333, abs=1e-14) and "lam_max" in branch.message


def test_a_run_started_on_the_bound_and_heading_out_ends_there():
    """Started on lam_max with the tangent pointing beyond it, the run ends at its first
    point (it must not go round the circle outside the range and come back); heading
    in, it runs to the other bound."""
    x0 = np.array([math.sqrt(1.0 - 0.3**2)])  # on the circle at lam = 0.3
    options = ContinuationOptions(ds=0.05, lam_min=-0.3, lam_max=0.3)  # direction +1: lam up
    out = continuation(Circle(), x0, 0.3, options)
    assert len(out.points) == 1 and "lam_max" in out.message and out.success
    inward = continuation(Circle(), x0, 0.3, dataclasses.replace(options, direction=-1))
    assert inward.success and inward.lam[-1] == pytest.approx(-0.3, abs=1e-14)


def _forced_duffing_problem():
    dm = DuffingMathieu(omega0=1.0, zeta=0.05, alpha=1.0, F=0.1, Omega=0.6)
    return dm, ShootingProblem(dm, p=1, stages=3, steps_per_period=32)


def _dop853_orbit_check(dm, x, Omega):
    """Independent certificate: DOP853 (rtol 1e-12) over one period from x returns the end
    state and the multipliers of the variational equation."""
    p = dm.params

    def rhs(tau, y):
        q, v, Phi = y[0], y[1], y[2:].reshape(2, 2)
        k = p.omega0**2 + 3 * p.alpha * q * q
        A = np.array([[0.0, 1.0], [-k, -2 * p.zeta * p.omega0]])
        a = (
            -2 * p.zeta * p.omega0 * v
            - p.omega0**2 * q
            - p.alpha * q**3
            + p.F * math.cos(Omega * tau)
        )
        return np.concatenate([[v, a], (A @ Phi).ravel()])

    y0 = np.concatenate([x, np.eye(2).ravel()])
    sol = scipy.integrate.solve_ivp(
        rhs, (0, 2 * math.pi / Omega), y0, method="DOP853", rtol=1e-12, atol=1e-12
    )
    return sol.y[:2, -1], multipliers(sol.y[2:, -1].reshape(2, 2))


def test_forced_duffing_folds_located_and_independently_certified():
    """Forced Duffing (zeta 0.05, alpha 1, F 0.1): the hardening branch has two folds. At
    each located fold an independent DOP853 integration (rtol 1e-12) closes the orbit
    to 1e-7 and its variational equation has a multiplier 1 to 1e-6 (a fold is a
    periodic orbit with multiplier +1). Gauss-3 at 32 steps: observed closure 1.3e-8 and
    multiplier defect 4e-8 (they shrink 10x at 48 steps, order 6). Stability changes at
    each fold."""
    dm, problem = _forced_duffing_problem()
    branch = continuation(
        problem, np.zeros(2), 0.6, ContinuationOptions(ds=0.05, ds_max=0.1, lam_max=2.0)
    )
    folds = [sp for sp in branch.special_points if sp.kind == "fold"]
    assert branch.success and len(folds) == 2
    assert 1.2 < folds[0].lam < 1.26 and 1.14 < folds[1].lam < folds[0].lam
    for fold in folds:
        end, mu = _dop853_orbit_check(dm, fold.x, fold.lam)
        assert np.max(np.abs(end - fold.x)) < 1e-7
        assert abs(nearest_multiplier(mu, 1.0)[1] - 1.0) < 1e-6
        stable = branch.column("stable")
        assert stable[fold.index - 1] != stable[fold.index + 1]


def test_forced_duffing_continuation_through_folds_and_back():
    """Continuing back from the end of the forward run (direction -1) crosses the same two
    folds in reverse order at the same Omega to 1e-8, and ends on the start."""
    _, problem = _forced_duffing_problem()
    options = ContinuationOptions(ds=0.05, ds_max=0.1, lam_min=0.6, lam_max=2.0)
    forward = continuation(problem, np.zeros(2), 0.6, options)
    back = continuation(
        problem,
        forward.x[-1],
        forward.lam[-1],
        ContinuationOptions(ds=0.05, ds_max=0.1, lam_min=0.6, lam_max=2.0, direction=-1),
    )
    f_fwd = [sp.lam for sp in forward.special_points if sp.kind == "fold"]
    f_back = [sp.lam for sp in back.special_points if sp.kind == "fold"]
    assert len(f_back) == 2 and np.max(np.abs(np.array(f_fwd) - f_back[::-1])) < 1e-8
    assert back.lam[-1] == pytest.approx(0.6, abs=1e-12)
    assert np.max(np.abs(back.x[-1] - forward.x[0])) < 1e-8


class _CheapResidual:
    """A problem that declares its residual cheap, so that the corrector takes chord
    updates (a shooting residual is the whole flow: it does not, by default)."""

    cheap_residual = True

    def __init__(self, problem):
        self._problem = problem

    def __getattr__(self, name):
        return getattr(self._problem, name)


def test_chord_updates_save_jacobians_and_change_no_located_fold():
    """The corrector's chord updates (the factorisation of its last Newton update reused
    while the updates shrink 4x each) end on the same acceptance test as Newton alone:
    the forced Duffing branch has the same two folds to 1e-9 with and without them
    (max_chord = 0), every point's residual is within residual_tol, and the chord run
    needs fewer Jacobians; without ``cheap_residual`` the corrector takes none."""
    _, shooting = _forced_duffing_problem()
    problem = _CheapResidual(shooting)
    plain = continuation(
        shooting, np.zeros(2), 0.6, ContinuationOptions(ds=0.05, ds_max=0.1, lam_max=2.0)
    )
    assert plain.n_chord == 0
    runs = {}
    for max_chord in (0, 8):
        options = ContinuationOptions(ds=0.05, ds_max=0.1, lam_max=2.0, max_chord=max_chord)
        runs[max_chord] = continuation(problem, np.zeros(2), 0.6, options)
    folds = {
        k: np.array([sp.lam for sp in b.special_points if sp.kind == "fold"])
        for k, b in runs.items()
    }
    assert folds[0].size == folds[8].size == 2
    assert np.max(np.abs(folds[0] - folds[8])) < 1e-9
    assert runs[0].n_chord == 0 < runs[8].n_chord
    assert runs[8].n_jacobian < runs[0].n_jacobian
    worst = max(np.max(np.abs(problem.residual(pt.x, pt.lam))) for pt in runs[8].points)
    assert worst <= ContinuationOptions().residual_tol


class _WithJacobianOperator(_CheapResidual):
    """:class:`_CheapResidual` with the optional ``jacobian_operator`` (from its exact
    Jacobian), so that the steps accept chord updates and refine their tangents."""

    def jacobian_operator(self, x, lam):
        J, J_lam = self._problem.jacobian(x, lam)
        return lambda dx, dlam: J @ dx + J_lam * dlam


def test_steps_accepted_on_chord_updates_keep_the_folds_and_save_jacobians():
    """With a ``jacobian_operator`` a step is accepted on a chord update and its tangent
    refined (solvers.continuation.tangent.refined_tangent, GMRES preconditioned by the
    corrector's
    factorisation): the forced Duffing branch has the same two folds to 1e-9 as with
    Newton alone, every point's residual is within residual_tol, every stored tangent
    is the factorised tangent at its point to 1e-8, and fewer Jacobians are assembled
    than with chord updates alone."""
    _, shooting = _forced_duffing_problem()
    options = ContinuationOptions(ds=0.05, ds_max=0.1, lam_max=2.0)
    newton = continuation(shooting, np.zeros(2), 0.6, options)
    chords = continuation(_CheapResidual(shooting), np.zeros(2), 0.6, options)
    problem = _WithJacobianOperator(shooting)
    refined = continuation(problem, np.zeros(2), 0.6, options)
    folds = [
        np.array([sp.lam for sp in b.special_points if sp.kind == "fold"])
        for b in (newton, refined)
    ]
    assert folds[0].size == folds[1].size == 2
    assert np.max(np.abs(folds[0] - folds[1])) < 1e-9
    assert refined.n_jacobian < chords.n_jacobian
    corrector = Corrector(problem, options)
    assert np.all(corrector.scale == 1.0)  # stored tangents are those of the steps
    for a, b in zip(refined.points, refined.points[1:]):
        assert np.max(np.abs(problem.residual(b.x, b.lam))) <= options.residual_tol
        if not b.special:
            z = corrector.to_z(b.x, b.lam)
            exact, _ = tangent(corrector, *corrector.jacobian(z), a.tangent)
            assert np.max(np.abs(b.tangent - exact)) < 1e-8


def test_chord_correct_with_a_nearby_factorisation_lands_on_the_exact_point():
    """Corrector.chord_correct (the extrema's trial points, solvers.extrema) with the
    factorisation of [J; t^T] at a point 0.05 rad away on the unit circle converges, with
    no Jacobian evaluated, to the exact intersection of the circle with the hyperplane
    (here the radius) through the guess (to 1e-11, a hundredth of newton_tol: the
    updates go on to chord_target of it); from a point 1.2 rad away the updates do not
    contract by chord_rate and it hands back None (the caller's Newton then takes over)."""
    corrector = Corrector(Circle(), ContinuationOptions())

    def on_circle(phi):
        return np.array([math.cos(phi), math.sin(phi)])

    def factorised_at(phi):
        z = on_circle(phi)
        Jx, Jl = corrector.jacobian(z)
        return factorization(bordered_matrix(Jx, Jl, np.array([-z[1], z[0]])))

    normal = np.array([-math.sin(0.4), math.cos(0.4)])  # the tangent at 0.4 rad
    guess = 1.02 * on_circle(0.4)  # off the circle; the plane is the radius
    n_jacobian = corrector.branch.n_jacobian
    z = corrector.chord_correct(guess, normal, factorised_at(0.45))
    exact = on_circle(0.4)
    assert corrector.branch.n_jacobian == n_jacobian + 1  # only the one factorised
    assert np.max(np.abs(z - exact)) < 1e-11
    assert corrector.chord_correct(guess, normal, factorised_at(1.6)) is None


def _mathieu_pd_reference(dm, bracket):
    """Root of det(I + Phi(Omega)) from the Magnus monodromy (independent of shooting)."""
    p = dm.params

    def test(Omega):
        K = lambda tau: np.array([[p.omega0**2 * (1 - p.delta * math.sin(Omega * tau))]])
        Phi = monodromy_linear(
            np.eye(1), np.array([[2 * p.zeta * p.omega0]]), K, 2 * math.pi / Omega, n_steps=64
        ).monodromy
        return np.linalg.det(np.eye(2) + Phi)

    return scipy.optimize.brentq(test, *bracket, xtol=1e-13)


def test_damped_mathieu_pd_points_match_linear_floquet():
    """The trivial period-1 branch of the damped Mathieu equation (delta 0.3, zeta 0.02)
    has PD points at the edges of the principal tongue near Omega = 2. Shooting
    (Gauss-3, 48 steps) and the Magnus reference (order 6, 64 steps) each carry ~1e-10
    error; the located Omega agree to 1e-8."""
    dm = DuffingMathieu(delta=0.3, zeta=0.02, Omega=1.7)
    problem = ShootingProblem(dm, p=1, stages=3, steps_per_period=48)
    trivial = continuation(
        problem,
        np.zeros(2),
        1.7,
        ContinuationOptions(ds=0.02, ds_max=0.02, lam_max=2.3, detect=("PD",)),
    )
    pds = [sp.lam for sp in trivial.special_points if sp.kind == "PD"]
    assert len(pds) == 2
    for lam in pds:
        assert abs(lam - _mathieu_pd_reference(dm, (lam - 0.01, lam + 0.01))) < 1e-8


def test_period_doubling_switch_and_branch_point_switch_reach_same_branch():
    """Duffing-Mathieu (alpha 1, delta 0.3): the period-2 branch started at the lower PD
    point (Floquet eigenvector of -1) and the one started at the BP of the trivial
    period-2 branch (null vector) are the same curve: BP and PD coincide to 1e-8 in
    Omega, and points of one branch solve the other's problem to 1e-9 with matching
    amplitude at equal Omega (interpolated, 1e-4)."""
    dm = DuffingMathieu(alpha=1.0, delta=0.3, zeta=0.02, Omega=1.8)
    p1 = ShootingProblem(dm, p=1, steps_per_period=32)
    scan = ContinuationOptions(ds=0.02, ds_max=0.02, lam_max=2.2, detect=("PD", "BP"))
    pd = [sp for sp in continuation(p1, np.zeros(2), 1.8, scan).special_points if sp.kind == "PD"][
        0
    ]
    p2 = p1.period_doubled()
    bp = [sp for sp in continuation(p2, np.zeros(2), 1.8, scan).special_points if sp.kind == "BP"][
        0
    ]
    assert abs(bp.lam - pd.lam) < 1e-8
    follow = ContinuationOptions(ds=0.02, ds_max=0.05, lam_max=2.2, max_steps=60)
    via_pd = switch_at_period_doubling(p1, pd, 1e-3, follow)
    via_bp = switch_at_branch_point(p2, bp, 1e-3, follow)
    assert via_pd.success and via_bp.success
    check = ShootingProblem(dm, p=2, steps_per_period=32)
    for pt in via_pd.points[::5]:
        assert np.max(np.abs(check.residual(pt.x, pt.lam))) < 1e-9
    amp_pd, amp_bp = via_pd.column("w_tip_max"), via_bp.column("w_tip_max")
    grid = np.linspace(max(via_pd.lam[1], via_bp.lam[1]), 2.1, 5)
    assert (
        np.max(np.abs(np.interp(grid, via_pd.lam, amp_pd) - np.interp(grid, via_bp.lam, amp_bp)))
        < 1e-4
    )
    assert via_pd.column("w_tip_max")[-1] > 0.1  # a genuine period-2 response


def test_branch_save_and_load_roundtrip(tmp_path):
    _, problem = _forced_duffing_problem()
    branch = continuation(
        problem, np.zeros(2), 0.6, ContinuationOptions(ds=0.05, ds_max=0.1, max_steps=25)
    )
    path = branch.save(tmp_path / "duffing")
    loaded = Branch.load(path)
    assert np.array_equal(loaded.lam, branch.lam) and np.array_equal(loaded.x, branch.x)
    assert np.array_equal(loaded.column("multipliers"), branch.column("multipliers"))
    assert np.array_equal(loaded.column("orbit_q"), branch.column("orbit_q"))
    assert [sp.lam for sp in loaded.special_points] == [sp.lam for sp in branch.special_points]
    assert loaded.message == branch.message and loaded.n_newton == branch.n_newton
    js = branch.to_json()
    assert "orbit_q" not in js["branch"][0] and "w_tip_max" in js["branch"][0]


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"ds": 1.0}, "ds"),
        ({"ds_min": 0.0}, "ds_min"),
        ({"shrink": 1.0}, "shrink"),
        ({"direction": 0}, "direction"),
        ({"lam_min": 2.0, "lam_max": 1.0}, "lam_min"),
        ({"detect": ("hopf",)}, "detect"),
        ({"x_scale": -1.0}, "x_scale"),
        ({"max_steps": 0}, "max_steps"),
        ({"max_chord": -1}, "max_chord"),
        ({"quadratic_turn": -0.1}, r"quadratic_turn .*\[0\.0, "),
        ({"update_limit": 0.0}, r"update_limit .*\(0\.0, "),
        ({"locate_jump": 1.5}, r"locate_jump .*\(0\.0, 1\.0\]"),
        ({"chord_rate": 1.0}, r"chord_rate .*\(0\.0, 1\.0\)"),
        ({"chord_max_updates": 0}, r"chord_max_updates .*\[1, "),
        ({"chord_target": 0.0}, r"chord_target .*\(0\.0, 1\.0\]"),
        ({"tangent_tol": 0.1}, r"tangent_tol .*\(0\.0, 0\.01\]"),
        ({"tangent_products": 2.5}, r"tangent_products .*\[1, "),
        ({"branch_switch_iterations": 0}, r"branch_switch_iterations .*\[1, "),
    ],
)
def test_continuation_options_reject_bad_values(kw, name):
    """Every field, the tuning knobs of the corrector, tangent, predictor and location
    included, is checked on construction: BadInput naming the field and its range."""
    with pytest.raises(BadInput, match=name):
        ContinuationOptions(**kw)


class _FailsOnce(Circle):
    """The unit circle whose residual raises ``error`` at its first evaluation beyond
    lam = 0.5, and evaluates as usual after that."""

    def __init__(self, error: Exception):
        self.error, self.raised = error, False

    def residual(self, x, lam):
        if lam > 0.5 and not self.raised:
            self.raised = True
            raise self.error
        return super().residual(x, lam)


@pytest.mark.parametrize(
    "error",
    [
        ConvergenceFailure("stage Newton failed"),
        NoSolution("Omega outside the model's domain"),
        np.linalg.LinAlgError("singular matrix"),
        FloatingPointError("overflow"),
    ],
)
def test_a_numerical_failure_in_the_residual_halves_the_step(error):
    """A residual that cannot be evaluated once (a numerical failure: a failed inner
    Newton solve, a parameter outside the model's domain, a singular factorisation, an
    overflow) costs one rejected, halved step: the branch around the circle has the
    folds of the run without the failure (to 1e-12) and one rejection more."""
    options = ContinuationOptions(ds=0.1, ds_max=0.1, max_steps=60)
    clean = continuation(Circle(), np.array([1.0]), 0.0, options)
    failed = continuation(_FailsOnce(error), np.array([1.0]), 0.0, options)
    folds = [
        np.array([sp.lam for sp in b.special_points if sp.kind == "fold"]) for b in (clean, failed)
    ]
    assert failed.success and failed.n_rejected == clean.n_rejected + 1
    assert folds[0].size == folds[1].size == 2
    assert np.max(np.abs(folds[0] - folds[1])) < 1e-12


@pytest.mark.parametrize(
    "error",
    [
        ValueError("a bug"),
        TypeError("a bug"),
        KeyError("a bug"),
        RuntimeError("a bug"),
        ZeroDivisionError("a bug"),
    ],
)
def test_a_programming_error_in_the_residual_propagates(error):
    """Any other exception (a plain ValueError, a TypeError...) is a programming error:
    continuation raises it instead of halving the step around it."""
    with pytest.raises(type(error), match="a bug"):
        continuation(
            _FailsOnce(error),
            np.array([1.0]),
            0.0,
            ContinuationOptions(ds=0.1, ds_max=0.1, max_steps=80),
        )


def test_a_parameter_the_model_rejects_is_a_numerical_failure():
    """A parameter value outside the model's domain (its validation raises a ValueError)
    is a NoSolution of the problem's residual (solvers.protocol.with_parameter), which
    the corrector treats as a failed evaluation; an exactly singular sparse matrix is a
    LinAlgError (SuperLU's RuntimeError converted), like a dense one's."""
    from solvers.hb import HarmonicBalanceProblem

    class Positive(DuffingMathieu):
        def with_params(self, **changes):
            if changes.get("Omega", 1.0) <= 0.0:
                raise BadInput(f"Omega must lie in (0, inf), got {changes['Omega']!r}")
            return Positive(self.params, **changes)

    problem = HarmonicBalanceProblem(Positive(), 1, p=1)
    with pytest.raises(NoSolution, match="Omega=-0.5 is outside"):
        problem.residual(np.zeros(problem.n_unknowns), -0.5)
    singular = scipy.sparse.identity(500, format="lil")
    singular[7, 7] = 0.0
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        factorization(singular.tocsr())


def _linear_tongue_edge(model, Omega_guess):
    """Root of det(I + Phi) of the modal linearisation about psi = 0 (Magnus, order 6)."""

    def test(Omega):
        m = model.with_params(Omega=Omega)
        M, C, _ = m.linear_matrices(0.0)
        mu = monodromy_linear(
            M, C, lambda tau: m.linear_matrices(tau)[2], m.forcing_period, n_steps=128
        ).multipliers
        return float(np.real(np.prod(1.0 + mu)))

    return scipy.optimize.brentq(test, Omega_guess - 1e-4, Omega_guess + 1e-4, xtol=1e-12)


@pytest.mark.slow
@pytest.mark.accuracy
def test_frc_modal_020g_branch_runs_from_pd_through_fold_to_pd(accuracy):
    """The 0.20 g modal branch (N = 6, analysis.frc defaults): both PD points of the
    trivial solution equal the linear Floquet tongue edges to 1e-6 in Omega (observed
    2e-10); the period-2 branch has one fold above the tongue, with the tip slope beyond
    pi/2 there (the paper's 0.15 g response), is stable before the fold and unstable after it, and
    ends on the branch point at the upper PD point (1e-6)."""
    from analysis.response import frequency_response
    from modal_model.model import ModalBeam
    from physics.case import Case

    model = ModalBeam(Case.paper(level=0.20), 6)
    fr = frequency_response(model)
    assert fr.success, fr.message
    low, high = (sp.lam for sp in fr.pd_points)
    for side, lam in (("low", low), ("high", high)):
        accuracy.check(
            f"PD Omega {side} 0.20 g, shooting N=6 vs linear Floquet N=6",
            lam,
            _linear_tongue_edge(model, lam),
            1e-6,
            relative=False,
        )
    folds = [sp for sp in fr.branch.special_points if sp.kind == "fold"]
    assert len(folds) == 1 and folds[0].lam > high
    assert folds[0].record["psi_tip_max"] > math.pi / 2
    stable, i = fr.branch.column("stable"), folds[0].index
    assert stable[1 : i - 1].all() and not stable[i + 1 : -1].any()
    bp = fr.branch.special_points[-1]
    assert bp.kind == "BP" and abs(bp.lam - high) < 1e-6
    js = fr.to_json()
    assert {"Omega", "w_tip_max", "u_tip_max", "psi_tip_max", "stable"} <= set(js["branch"][0])
    assert [sp["kind"] for sp in js["special_points"]] == ["PD", "PD", "fold", "BP"]


@pytest.mark.parametrize("predictor, order", [("tangent", 2.0), ("quadratic", 4.0)])
def test_predictor_error_order_on_the_unit_circle(predictor, order):
    """Eq. (C1) on x^2 + lam^2 = 1 with exact points and tangents spaced ds apart: the
    distance of the prediction from the circle falls like ds^2 (Euler) and, with the
    curvature of the last two tangents, like ds^4 (ds^3 on a general path; the circle's
    curvature is constant, so the ds^3 term is tangential); observed orders within 0.1."""
    from solvers.continuation.events import State
    from solvers.continuation.stepping import predict

    options = ContinuationOptions(predictor=predictor)

    def on_circle(phi):
        z = np.array([math.cos(phi), math.sin(phi)])
        return State(z, np.array([-math.sin(phi), math.cos(phi)]), 0)

    errors = [
        abs(np.linalg.norm(predict(on_circle(0.3), ds, on_circle(0.3 - ds), options)) - 1.0)
        for ds in (0.02, 0.01)
    ]
    assert abs(math.log2(errors[0] / errors[1]) - order) < 0.1


def test_quadratic_predictor_closes_the_branch_at_the_pitchfork_vertex():
    """Modal N = 2 at 0.20 g: the period-2 branch returns to the upper PD point, where it
    turns sharply onto the trivial solution. Extrapolating the curvature there once sent
    the step onto the trivial branch near the lower PD point (a false BP at 3.6274); with
    the turn limit (quadratic_turn) both predictors end at the same branch point (1e-6)."""
    from analysis.response import frequency_response
    from modal_model.model import ModalBeam
    from physics.case import Case
    from solvers.options import ShootingOptions

    ends = []
    for predictor in ("tangent", "quadratic"):
        frc = frequency_response(
            ModalBeam(Case.paper(level=0.20), 2),
            shooting=ShootingOptions(stages=3, steps_per_period=32),
            options=ContinuationOptions(ds=0.02, ds_max=0.1, predictor=predictor),
        )
        assert frc.success, frc.message
        ends.append([sp.lam for sp in frc.branch.special_points if sp.kind == "BP"][-1])
    assert abs(ends[0] - ends[1]) < 1e-6 and abs(ends[0] - 3.6749) < 1e-3


def test_a_test_function_jump_is_not_located_as_a_branch_point():
    """Modal N = 2 by harmonic balance (H = 30): a long step near the end of the lateral
    branch used to cross onto another branch along the chord, where the BP test jumps
    from 1 to -0.03; Brent "located" a branch point at w_tip = 0.09 (test value 0.04, not a
    zero). Such a step is rejected and halved (locate_jump); the lateral branch's end is
    now bracketed (``bracket_stops``) and replaced by the branch point located on the
    trivial solution (analysis.frc_hb), which the scan found within 2e-4 in Omega,
    with w_tip < 1e-3."""
    from analysis.frc_hb import frequency_response_hb
    from modal_model.model import ModalBeam
    from physics.case import Case

    frc = frequency_response_hb(ModalBeam(Case.paper(level=0.20), 2), n_harmonics=30)
    assert frc.success, frc.message
    end = frc.branch.special_points[-1]
    scan = [sp.lam for sp in frc.trivial.special_points if sp.kind == "BP"][-1]
    assert end.kind == "BP" and abs(end.lam - scan) < 2e-4
    assert end.record["w_tip_max"] < 1e-3
    assert abs(end.test_values["located"]) <= 1e-2 * max(
        abs(end.test_values["a"]), abs(end.test_values["b"])
    )


def test_bordered_factorisation_in_scaled_unknowns():
    """Corrector.bordered_factorization with x_scale and lam_scale != 1 (the problem's
    Jacobian factorised as it is, bordered by t / scale) solves [[R_x S, R_lam s], [t^T]]
    and its transpose to 1e-14 and gives its sign and log|det| (dense, explicitly
    scaled)."""
    corrector = Corrector(Circle(), ContinuationOptions(x_scale=3.0, lam_scale=0.5))
    z = corrector.to_z(np.array([0.6]), 0.8)
    Jx, Jl = corrector.jacobian(z)
    t = np.array([0.8, -0.6])
    lu = corrector.bordered_factorization(Jx, Jl, t)
    scaled = np.array([[Jx[0, 0] * 3.0, Jl[0] * 0.5], t])
    b = np.array([0.3, -1.1])
    assert np.max(np.abs(lu.solve(b) - np.linalg.solve(scaled, b))) < 1e-14
    assert np.max(np.abs(lu.solve(b, True) - np.linalg.solve(scaled.T, b))) < 1e-14
    sign, logdet = lu.slogdet()
    assert (sign, logdet) == pytest.approx(tuple(np.linalg.slogdet(scaled)), abs=1e-14)
