"""Harmonic balance of the mixed finite-element form (fem.model ``mixed``) and the
condensed Hill problem (solvers.hb Eq. HB6); stability filled on a finished branch."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fem.model import FEBeam
from fem.statics import static_equilibrium
from physics.case import Case
from solvers import linalg
from solvers.hb import HarmonicBalanceProblem, fill_stability
from solvers.linalg import condensed as condensation
from solvers.linalg import substructures, to_dense
from solvers.linalg.lu import DenseLU
from solvers.linalg.patterns import stored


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
    """Hill's quadratic Q(lam) = J0 + lam J1 + lam^2 J2 on the nodal DOFs (Eq. HB6) equals
    the Schur complement of the resultants in the uncondensed Q(lam) (both subspaces),
    to 1e-12 relative."""
    beam, problem, x = mixed_problem
    entry = problem._linearisation(x, 3.7)
    w = problem.frequency(3.7)
    for subspace, (J0, J1, J2, mask) in zip(("kept", "dropped"), problem.hill_matrices(x, 3.7)):
        full = [
            problem._assembly.block(entry, subspace, subspace, name, w).toarray()
            for name in ("J0", "J1", "J2")
        ]
        Q = full[0] + lam * full[1] + lam**2 * full[2]
        masks = problem._space.masks
        is_q = masks[subspace + "_q"][masks[subspace]]
        Qqq, Qqy = Q[np.ix_(is_q, is_q)], Q[np.ix_(is_q, ~is_q)]
        Qyq, Qyy = Q[np.ix_(~is_q, is_q)], Q[np.ix_(~is_q, ~is_q)]
        schur = Qqq - Qqy @ np.linalg.solve(Qyy, Qyq)
        condensed = to_dense(J0) + lam * to_dense(J1) + lam**2 * to_dense(J2)
        assert np.max(np.abs(condensed - schur)) < 1e-12 * np.max(np.abs(schur))
        assert mask.sum() == is_q.sum()


def test_fill_stability_equals_hill_at_every_point():
    """Modal beam (N = 2, H = 12) lateral branch at 0.20 g: stability filled with stride 3
    equals Hill at every point (each change bracketed by evaluated neighbours) with fewer
    evaluations than points; the branch's own stability (Hill in the side thread of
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


def test_schur_pattern_by_kernel_is_the_product_of_the_patterns(mixed_problem):
    """The pattern of the condensed Hill matrices (solvers.linalg.condensed
    _schur_pattern, summed by the Schur kernel on ones) equals that of
    A_rr + A_ry A_yr from scipy's product of the stored patterns."""
    _, problem, x = mixed_problem
    A = sp.csr_matrix(problem.jacobian(x, 3.7)[0])
    y = np.asarray(problem.eliminable)
    r = np.setdiff1d(np.arange(A.shape[0]), y)
    A_rr, A_ry, A_yr = A[r][:, r], sp.csc_matrix(A[r][:, y]), A[y][:, r]
    by_kernel = condensation._schur_pattern(A_rr, A_ry, A_yr, *condensation._cached_groups(A_yr))
    by_product = stored(A_rr) + stored(A_ry) @ stored(A_yr)
    assert np.array_equal(by_kernel.toarray(), by_product.toarray() != 0)


def test_hill_by_substructures_equals_hill_by_dense_lu(mixed_problem, monkeypatch):
    """The shift-invert Hill problem (sparse path) of the mixed beam factorised by
    substructures (solvers.linalg.lu.SubstructuredLU, the plan carried by the condensed J0)
    gives the exponents of the dense LU to 1e-10 relative."""
    from solvers.hill import HillOptions

    beam, _, x = mixed_problem
    problem = HarmonicBalanceProblem(
        beam,
        n_harmonics=4,
        p=2,
        odd_dofs=beam.lateral_dofs,
        hill=HillOptions(method="sparse", n_eigs=12),
    )
    monkeypatch.setattr(condensation, "DENSE_FILL", 0.0)
    exponents = []
    for gain in (1.0, 0.0):
        monkeypatch.setattr(substructures, "SUBSTRUCTURE_GAIN", gain)
        monkeypatch.setattr(condensation, "_SUBSTRUCTURES", {})
        problem._linearisation_key = None
        J0 = problem.hill_matrices(x, 3.7)[0][0]
        assert (getattr(J0, "substructures", None) is not None) == (gain == 1.0)
        exponents.append(np.sort_complex(problem.hill(x, 3.7).exponents))
    assert np.max(np.abs(exponents[0] - exponents[1])) < 1e-10 * np.max(np.abs(exponents[1]))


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


def test_sparse_schur_complement_is_the_sparse_product(mixed_problem, monkeypatch):
    """Above DENSE_SCHUR_MAX the Schur complement is summed as CSR one block product per
    group of resultants: equal to scipy's A_rr - A_ry D^-1 A_yr to 1e-14 relative."""
    _, problem, x = mixed_problem
    monkeypatch.setattr(condensation, "DENSE_SCHUR_MAX", 0)
    A = sp.csr_matrix(problem.jacobian(x, 3.7)[0])
    y = np.asarray(problem.eliminable)
    r = np.setdiff1d(np.arange(A.shape[0]), y)
    A_rr, A_ry, A_yr = A[r][:, r], A[r][:, y], A[y][:, r]
    d = A.diagonal()[y]
    exact = (A_rr - A_ry @ sp.diags(1.0 / d) @ A_yr).toarray()
    S = linalg.schur_complement(A_rr, A_ry, d, A_yr)
    assert sp.issparse(S)
    assert np.max(np.abs(S.toarray() - exact)) < 1e-14 * np.max(np.abs(exact))
