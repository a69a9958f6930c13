"""Harmonic balance of the mixed finite-element form (fem.model ``mixed``) and its
condensed Hill problem (solvers.hb Eq. HB6, solved by fronts: solvers.hill Eq. H3);
stability filled on a finished branch."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fem.model import FEBeam
from fem.statics import static_equilibrium
from physics.case import Case
from solvers import linalg
from solvers.hb import HarmonicBalanceProblem, fill_maxima, fill_stability, needs_bisection
from solvers.linalg import to_dense
from solvers.linalg.lu import DenseLU


def _bent_state(problem, beam):
    """A large lateral first-harmonic state of the mixed beam, resultants included."""
    X = np.zeros((problem.basis.m, beam.n_dof))
    X[0] = static_equilibrium(beam)
    S, n_q = beam.mesh.S[1:], beam.n_q
    X[1, 1:n_q:3], X[1, 2:n_q:3] = 0.3 * S**2, 0.9 * S
    X[4, 0:n_q:3] = -0.05 * S
    X[2, n_q:] = 0.05  # some resultant harmonics
    return problem.unknowns(X)


@pytest.fixture(scope="module")
def mixed_problem():
    beam = FEBeam(Case.paper(level=0.20, slenderness=20.0), 2, order=2, mixed=True)
    problem = HarmonicBalanceProblem(beam, n_harmonics=4, p=2, odd_dofs=beam.lateral_dofs)
    return beam, problem, _bent_state(problem, beam)


def test_mixed_hb_jacobian_matches_finite_differences(mixed_problem):
    """dR/dx (nodal and resultant harmonics, symmetric subspace) and dR/dOmega against
    central differences, 1e-7 relative (slenderness 20: EA ~ 5e3)."""
    _, problem, x = mixed_problem
    J, dR = problem.jacobian(x, 3.7)
    fd = np.column_stack(
        [
            (problem.residual(x + 1e-6 * e, 3.7) - problem.residual(x - 1e-6 * e, 3.7)) / 2e-6
            for e in np.eye(x.size)
        ]
    )
    J = J.toarray()
    assert np.max(np.abs(J - fd)) < 1e-7 * np.max(np.abs(J))
    fd_lam = (problem.residual(x, 3.7 + 1e-6) - problem.residual(x, 3.7 - 1e-6)) / 2e-6
    assert np.max(np.abs(dR - fd_lam)) < 1e-7 * np.max(np.abs(dR))


def test_jacobian_operator_is_the_assembled_jacobian(mixed_problem):
    """jacobian_operator(x, lam)(dx, dlam) (the sampled tangents applied to dx, AFT)
    equals dR/dx dx + dR/dlam dlam of the assembled Jacobian to 1e-13 relative, for
    several directions."""
    _, problem, x = mixed_problem
    J, dR = problem.jacobian(x, 3.7)
    apply = problem.jacobian_operator(x, 3.7)
    rng = np.random.default_rng(5)
    for _ in range(3):
        dx, dlam = rng.standard_normal(x.size), float(rng.standard_normal())
        exact = J @ dx + dR * dlam
        assert np.max(np.abs(apply(dx, dlam) - exact)) < 1e-13 * np.max(np.abs(exact))


def test_unrefined_frontal_solve_is_close_and_refinement_restores_it(mixed_problem):
    """The chord updates' solve (solvers.linalg chord_solver: the frontal LU without
    its refinement step) is within 1e-6 relative of the direct LU on the bordered mixed
    Jacobian, the refined solve within 1e-10; a dense LU's chord solver is its solve."""

    _, problem, x = mixed_problem
    J, dR = problem.jacobian(x, 3.7)
    rng = np.random.default_rng(4)
    A = linalg.bordered_matrix(J, dR, rng.standard_normal(J.shape[1] + 1))
    b = rng.standard_normal(A.shape[0])
    direct = DenseLU(A.toarray()).solve(b)
    condensed = linalg.factorization(A, problem.eliminable)
    scale = np.max(np.abs(direct))
    assert np.max(np.abs(linalg.chord_solver(condensed)(b) - direct)) < 1e-6 * scale
    assert np.max(np.abs(condensed.solve(b) - direct)) < 1e-10 * scale
    dense = DenseLU(A.toarray())
    assert linalg.chord_solver(dense) == dense.solve


@pytest.mark.parametrize("lam", [0.3, 0.2 + 1.1j, -0.7j])
def test_condensed_hill_problem_is_the_schur_complement(mixed_problem, lam):
    """Hill's quadratic on the nodal DOFs, J0' + lam J1' + lam^2 J2' of the blocks' dense
    condensation (solvers.hill Eq. H3, the dense path), equals the Schur complement of the
    resultants in the uncondensed Q(lam) of the blocks (both subspaces), to 1e-12
    relative; the blocks mark exactly the harmonics of the resultants as algebraic."""
    from solvers.hill import _condensed

    _, problem, x = mixed_problem
    masks = problem._space.masks
    for subspace, block in zip(("kept", "dropped"), problem.hill_matrices(x, 3.7)):
        J0, J1, J2 = (to_dense(J) for J in block[:3])
        Q = J0 + lam * J1 + lam**2 * J2
        is_q = masks[subspace + "_q"][masks[subspace]]
        assert np.array_equal(block.algebraic, ~is_q)
        Qqq, Qqy = Q[np.ix_(is_q, is_q)], Q[np.ix_(is_q, ~is_q)]
        Qyq, Qyy = Q[np.ix_(~is_q, is_q)], Q[np.ix_(~is_q, ~is_q)]
        schur = Qqq - Qqy @ np.linalg.solve(Qyy, Qyq)
        C0, C1, C2 = _condensed(block)
        condensed = C0 + lam * C1 + lam**2 * C2
        assert np.max(np.abs(condensed - schur)) < 1e-12 * np.max(np.abs(schur))


@pytest.mark.parametrize("shift", [None, 0.0, 0.37])
def test_hill_by_fronts_equals_hill_of_the_condensed_matrices(mixed_problem, shift):
    """The sparse path's shift-invert solves by fronts on the uncondensed blocks
    (solvers.linalg.frontal, the resultants condensed inside each element) give the
    exponents, and so the multipliers, of the same path on the explicitly condensed
    matrices (Eq. H3, SuperLU), to 1e-10 relative, at the default shift, at 0 and off;
    and the eigenvectors' zeros at the resultants leave the centroids those of the
    condensed problem."""
    from solvers.hill import HillBlock, HillOptions, _condensed, hill_floquet

    _, problem, x = mixed_problem
    options = HillOptions(method="sparse", n_eigs=12, shift=shift)
    blocks = problem.hill_matrices(x, 3.7)
    condensed = [
        HillBlock(
            *(sp.csr_matrix(J) for J in _condensed(block)),
            np.flatnonzero(block.mask)[~block.algebraic],
        )
        for block in blocks
    ]
    masks = [np.zeros(problem.n_full, dtype=bool) for _ in condensed]
    for mask, block in zip(masks, condensed):
        mask[block.mask] = True
    condensed = [block._replace(mask=mask) for block, mask in zip(condensed, masks)]
    w = problem.frequency(3.7)
    by_fronts = hill_floquet(blocks, problem.n_dof, problem.n_harmonics, w, options)
    direct = hill_floquet(condensed, problem.n_dof, problem.n_harmonics, w, options)
    assert by_fronts.exponents.size == direct.exponents.size > 0
    scale = np.max(np.abs(direct.exponents))
    assert np.max(np.abs(by_fronts.exponents - direct.exponents)) < 1e-10 * scale
    assert np.max(np.abs(by_fronts.centroids - direct.centroids)) < 1e-8


def test_fill_stability_equals_hill_at_every_point():
    """Modal beam (N = 2, H = 12) lateral branch at 0.20 g: stability filled with stride 3
    equals Hill at every point (each change bracketed by evaluated neighbours) with fewer
    evaluations than points; the branch's own stability (Hill in the second worker of
    frequency_response_hb, stride 8) equals it too, and its fold carries the stability of
    its point."""
    from analysis.frc_hb import frequency_response_hb
    from modal_model.model import ModalBeam

    beam = ModalBeam(Case.paper(level=0.20), 2)
    frc = frequency_response_hb(beam, n_harmonics=12)
    assert frc.success, frc.message
    problem = HarmonicBalanceProblem(beam, 12, p=2, odd_dofs=beam.lateral_dofs)
    branch = frc.branch
    exact = [problem.stability_record(pt.x, pt.lam)["stable"] for pt in branch.points]
    assert [pt.record.get("stable") for pt in branch.points[:-1]] == exact[:-1]
    fold = [sp_ for sp_ in branch.special_points if sp_.kind == "fold"][0]
    assert fold.record["stability"] == branch.points[fold.index].record["stability"]
    for pt in branch.points:
        pt.record.pop("stable", None)
    n = fill_stability(problem, branch, stride=3)
    assert [pt.record["stable"] for pt in branch.points] == exact
    assert n < len(branch.points) and len(set(exact)) == 2


def test_maxima_filled_after_the_branch_equal_those_of_every_point():
    """The maxima of the observables, computed beside the branches of
    frequency_response_hb (the trivial scan's after it, the lateral branch's in the second
    worker as its points come), equal problem.observable_maxima at every point and special
    point bit for bit; fill_maxima alone, on records left without them (maxima False),
    gives the same and evaluates each point once."""
    from types import SimpleNamespace

    from analysis.frc_hb import frequency_response_hb
    from modal_model.model import ModalBeam

    beam = ModalBeam(Case.paper(level=0.20), 2)
    frc = frequency_response_hb(beam, n_harmonics=12, stability=False)
    assert frc.success, frc.message
    problem = HarmonicBalanceProblem(beam, 12, p=2, odd_dofs=beam.lateral_dofs)
    keys = problem.observable_keys
    assert keys and problem.maxima  # restored after the lateral branch
    for branch, H in ((frc.trivial, frc.meta["trivial_harmonics"]), (frc.branch, 12)):
        exact = HarmonicBalanceProblem(beam, H, p=2, odd_dofs=beam.lateral_dofs)
        for pt in [*branch.points, *branch.special_points]:
            expected = exact.observable_maxima(pt.x, pt.lam)
            assert all(pt.record[key] == expected[key] for key in keys)
    problem.maxima = False
    points = frc.branch.points[:5]
    branch = SimpleNamespace(
        points=[
            SimpleNamespace(x=pt.x, lam=pt.lam, record=problem.record(pt.x, pt.lam))
            for pt in points
        ],
        special_points=[],
    )
    assert all(pt.record[key] is None for pt in branch.points for key in keys)
    assert fill_maxima(problem, branch) == len(points)
    assert fill_maxima(problem, branch) == 0
    for a, b in zip(points, branch.points):
        assert all(a.record[key] == b.record[key] for key in keys)


class _Changing:
    """A stand-in for a problem along a branch of 30 points: stable up to point 13,
    unstable after it, Hill's records read by point; ``evaluated`` lists the points."""

    def __init__(self):
        self.evaluated = []

    def stability_record(self, x, lam):
        self.evaluated.append(int(lam))
        stable = lam <= 13
        return {
            "multipliers": np.array([0.5 + 0.1 * lam]),
            "exponents": np.array([lam]),
            "max_abs_multiplier": 0.5 + 0.1 * lam,
            "stable": stable,
            "stability": "stable" if stable else "unstable",
        }


def _points(n):
    from types import SimpleNamespace

    return [SimpleNamespace(x=np.array([i]), lam=float(i), special="", record={}) for i in range(n)]


def test_needs_bisection_lets_a_marginal_end_agree_with_either():
    def record(stable, stability):
        return {"stable": stable, "stability": stability}

    stable, unstable = record(True, "stable"), record(False, "unstable")
    marginal, unknown = record(True, "marginal"), record(None, "unknown")
    assert not needs_bisection(stable, stable) and not needs_bisection(unstable, unstable)
    assert needs_bisection(stable, unstable) and needs_bisection(unstable, stable)
    assert not needs_bisection(marginal, unstable) and not needs_bisection(stable, marginal)
    assert needs_bisection(unknown, stable) and needs_bisection(marginal, unknown)


def test_bisections_started_ahead_give_the_records_of_fill_stability():
    """The lateral branch's hook (analysis.frc_hb _hill_ahead) evaluates the stride marks
    and, as soon as two of them differ, the points fill_stability bisects at: with those
    evaluations fill_stability gives every point the record it gives alone, from the
    same points and no others."""
    from types import SimpleNamespace

    from analysis.frc_hb import STABILITY_STRIDE, _hill_ahead
    from solvers.workers import SideWorker

    alone, problem = _Changing(), _Changing()
    branch_alone = SimpleNamespace(points=_points(30), special_points=[])
    n_alone = fill_stability(alone, branch_alone, STABILITY_STRIDE)
    branch = SimpleNamespace(points=_points(30), special_points=[])
    futures = {}
    side = SideWorker({"ahead": problem}, "thread")  # its evaluations seen here
    try:
        hook = _hill_ahead(side, futures, None)
        for point in branch.points:
            hook(point)
            for future in list(futures.values()):
                future.result()  # every evaluation done before the next point
        ahead = sorted(problem.evaluated)
        n = fill_stability(_Changing(), branch, STABILITY_STRIDE, futures)
    finally:
        side.shutdown()
    assert n == n_alone
    assert sorted(alone.evaluated) == sorted(set(ahead) | {29})  # the last point after
    assert {12, 14} <= set(ahead)  # bisected ahead between the marks 8 and 16
    for a, b in zip(branch_alone.points, branch.points):
        assert a.record["stability"] == b.record["stability"]
        assert np.array_equal(a.record["multipliers"], b.record["multipliers"])


def test_fill_stability_takes_the_queued_evaluations_and_waits_for_the_others():
    """Of the evaluations started ahead, fill_stability uses the finished one, cancels
    one still queued and evaluates its point itself, and waits for the running one; the
    records are those it gives alone."""
    from concurrent.futures import Future
    from threading import Timer
    from types import SimpleNamespace

    alone = SimpleNamespace(points=_points(30), special_points=[])
    fill_stability(_Changing(), alone, 8)
    finished, queued, running = Future(), Future(), Future()
    finished.set_result(_Changing().stability_record(None, 8.0))
    running.set_running_or_notify_cancel()
    Timer(0.05, running.set_result, [_Changing().stability_record(None, 16.0)]).start()
    here = _Changing()
    branch = SimpleNamespace(points=_points(30), special_points=[])
    fill_stability(here, branch, 8, {8: finished, 24: queued, 16: running})
    assert queued.cancelled() and 24 in here.evaluated
    assert 8 not in here.evaluated and 16 not in here.evaluated
    for a, b in zip(alone.points, branch.points):
        assert a.record["stability"] == b.record["stability"]


def test_fill_maxima_takes_the_queued_maxima_and_leaves_the_running_ones_unless_waiting():
    """fill_maxima cancels a queued evaluation and evaluates its point here, uses a
    finished one, and with ``wait`` False leaves a running one's point for a later call."""
    from concurrent.futures import Future
    from types import SimpleNamespace

    problem = SimpleNamespace(
        observable_keys=("w_max",), observable_maxima=lambda x, lam: {"w_max": 2.0 * lam}
    )
    points = [SimpleNamespace(x=None, lam=float(i), record={"w_max": None}) for i in range(3)]
    branch = SimpleNamespace(points=points, special_points=[])
    futures = [Future() for _ in points]
    futures[0].set_result({"w_max": 0.0})
    futures[2].set_running_or_notify_cancel()
    ahead = {id(pt.record): (pt.record, f) for pt, f in zip(points, futures)}
    assert fill_maxima(problem, branch, ahead, wait=False) == 1
    assert futures[1].cancelled() and [pt.record["w_max"] for pt in points] == [0.0, 2.0, None]
    futures[2].set_result({"w_max": 4.0})
    assert fill_maxima(problem, branch, ahead) == 0 and points[2].record["w_max"] == 4.0


@pytest.mark.slow
def test_mixed_fe_branch_closes_at_20_harmonics():
    """16 linear elements, H = 20 for every DOF: the mixed form closes the 0.20 g branch
    with one fold (the displacement form wanders through 11 spurious folds), with
    at most 4 Newton iterations per step. (With the centreline at 1.5 H these linear
    elements do not close at H = 20.)"""
    from analysis.frc_hb import frequency_response_hb

    beam = FEBeam(Case.paper(level=0.20), 16, mixed=True, centreline_harmonics=1)
    frc = frequency_response_hb(beam, n_harmonics=20)
    assert frc.success, frc.message
    folds = [sp_ for sp_ in frc.branch.special_points if sp_.kind == "fold"]
    assert len(folds) == 1 and folds[0].lam == pytest.approx(3.8381, abs=1e-3)
    counters = frc.branch.counters()
    assert counters["n_newton"] / counters["n_steps"] <= 4.0


def test_arclength_of_a_field_does_not_grow_with_the_mesh():
    """The arclength norm of branch_problem (analysis.frc_hb arclength_weights) of one
    field, a bent state sampled at 4 and at 16 elements of order 4: equal to 5 % (two
    samplings of the same integrals; the tip node, a sample beyond the element's own,
    weighs 1 / n_el), where unit weights differ by the factor 2 = sqrt(16 / 4); on the
    default mesh every scale is exactly 1 (the steps of unit
    weights), and a modal problem has none."""
    from analysis.frc_hb import branch_problem
    from modal_model.model import ModalBeam

    norms = {}
    for n_el in (4, 16):
        beam = FEBeam(Case.paper(level=0.20), n_el, order=4, mixed=True)
        problem = branch_problem(beam, 4)
        x = _bent_state(problem, beam)
        norms[n_el] = (np.linalg.norm(x / problem.arclength_scale), np.linalg.norm(x))
        if n_el == 4:
            assert np.all(problem.arclength_scale == 1.0)
    assert norms[16][0] == pytest.approx(norms[4][0], rel=0.05)
    assert norms[16][1] == pytest.approx(2.0 * norms[4][1], rel=0.05)
    assert branch_problem(ModalBeam(Case.paper(level=0.20), 2), 4).arclength_scale is None


def test_marginal_multiplier_at_the_fold_is_one():
    """At the fold of the FE lateral branch (2 elements of order 4, H = 10) zero is an
    exact Floquet exponent (J0 singular, the branch's tangent its null vector): with the
    default shift, off zero, Hill's largest multiplier there is 1 to 1e-9 (a shift of
    exactly zero leaves the frontal solves of the singular Q(0) the round-off of the
    condensed resultants, 5e-8 here)."""
    from analysis.frc_hb import branch_problem, frequency_response_hb

    beam = FEBeam(Case.paper(level=0.20), 2, order=4, mixed=True)
    frc = frequency_response_hb(beam, n_harmonics=10, stability=False)
    fold = next(sp_ for sp_ in frc.branch.special_points if sp_.kind == "fold")
    record = branch_problem(beam, 10).stability_record(fold.x, fold.lam)
    assert abs(np.max(np.abs(record["multipliers"])) - 1.0) < 1e-9
