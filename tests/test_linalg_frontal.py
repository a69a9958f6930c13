"""The LU by fronts of the mixed FE harmonic-balance Jacobian (solvers.linalg.frontal) and
the bordered banded LU of its separator (solvers.linalg.banded), against dense LU."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fem.model import FEBeam
from fem.statics import static_equilibrium
from physics.case import Case
from solvers import linalg
from solvers.hb import HarmonicBalanceProblem
from solvers.linalg import frontal
from solvers.linalg.banded import BorderedBandLU
from solvers.linalg.frontal import FrontalLU, plan_fronts
from solvers.linalg.lu import DenseLU
from tests.test_hb_mixed import _bent_state


def _band_storage(T, kl, ku):
    """T in the layout of LAPACK's dgbtrf (kl extra rows on top)."""
    n = T.shape[0]
    band = np.zeros((2 * kl + ku + 1, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            band[kl + ku + i - j, j] = T[i, j]
    return band


def _banded(n, kl, ku, rng):
    T = np.zeros((n, n))
    for k in range(-kl, ku + 1):
        T += np.diag(rng.standard_normal(n - abs(k)), k)
    return T


def _relative_error(x, exact):
    return np.max(np.abs(x - exact)) / np.max(np.abs(exact))


@pytest.mark.parametrize("k", [0, 2])
def test_bordered_band_lu_equals_dense_lu(k):
    """M = [[T, B], [C, D]] with T banded (kl = 3, ku = 2): solve, transposed solve and
    (sign, log|det|) equal dense LU to 1e-12 relative (cond M ~ 1e2, random entries)."""
    rng = np.random.default_rng(1)
    n, kl, ku = 40, 3, 2
    T = _banded(n, kl, ku, rng) + 6.0 * np.eye(n)
    B, C, D = (rng.standard_normal(s) for s in ((n, k), (k, n), (k, k)))
    M = np.block([[T, B], [C, D]])
    lu = BorderedBandLU(_band_storage(T, kl, ku), kl, ku, B, C, D)
    dense = DenseLU(M)
    b = rng.standard_normal(n + k)
    for transposed in (False, True):
        assert _relative_error(lu.solve(b, transposed), dense.solve(b, transposed)) < 1e-12
    (s1, l1), (s2, l2) = lu.slogdet(), dense.slogdet()
    assert s1 == s2 and abs(l1 - l2) < 1e-12 * abs(l1)


def test_bordered_band_lu_at_a_fold_of_its_band():
    """T singular to 1e-13 of its norm (a fold of the Jacobian) while the bordered M is
    not: block elimination with one refinement step solves M to the 1e-10 relative of a
    dense LU of M (cond M ~ 1e3), where T alone amplifies round-off by 1e13; the sign of
    det M is the dense LU's."""
    rng = np.random.default_rng(2)
    n, kl = 30, 2
    T = _banded(n, kl, kl, rng) + 5.0 * np.eye(n)
    # det(T + delta e e^T) = det T (1 + delta (T^-1)_nn), e the last unit vector
    T[-1, -1] -= np.linalg.solve(T, np.eye(n)[:, -1])[-1] ** -1 * (1.0 - 1e-13)
    assert np.linalg.cond(T) > 1e12
    B, C, D = rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.zeros((1, 1))
    M = np.block([[T, B], [C, D]])
    assert np.linalg.cond(M) < 1e5
    lu = BorderedBandLU(_band_storage(T, kl, kl), kl, kl, B, C, D)
    b = rng.standard_normal(n + 1)
    dense = DenseLU(M)
    assert _relative_error(lu.solve(b), dense.solve(b)) < 1e-10
    assert lu.slogdet()[0] == dense.slogdet()[0]


def _problem(n_el, order=4, n_harmonics=4):
    beam = FEBeam(Case.paper(level=0.20, slenderness=20.0), n_el, order=order, mixed=True)
    problem = HarmonicBalanceProblem(beam, n_harmonics=n_harmonics, p=2, odd_dofs=beam.lateral_dofs)
    return beam, problem


@pytest.fixture(scope="module")
def bordered():
    """The bordered Jacobian of 3 elements of order 4 (H = 4) at a bent state."""
    beam, problem = _problem(3)
    J, dR = problem.jacobian(_bent_state(problem, beam), 3.7)
    border = np.random.default_rng(3).standard_normal(J.shape[1] + 1)
    return problem, J, linalg.bordered_matrix(J, dR, border)


@pytest.mark.parametrize("gain", [np.inf, 0.0], ids=["banded", "dense"])
def test_frontal_lu_equals_dense_lu(bordered, monkeypatch, gain):
    """The bordered mixed Jacobian solved by fronts (separator banded, or dense), for A
    and A^T, equals dense LU to 1e-11 relative (cond A ~ 1e9 at slenderness 20, the
    digits the dense LU itself keeps), with the sign and log|det| of the dense LU to
    1e-12 (the branch-point test); the unrefined solve (chord updates) within 1e-6; a
    block named for elimination that is not diagonal is refused."""
    monkeypatch.setattr(frontal, "BAND_GAIN", gain)
    monkeypatch.setattr(frontal, "_PLANS", {})
    problem, _, A = bordered
    lu = linalg.factorization(A, problem.eliminable)
    assert isinstance(lu, FrontalLU) and (lu.plan.n_band > 0) == (gain == np.inf)
    dense = DenseLU(A.toarray())
    b = np.random.default_rng(4).standard_normal(A.shape[0])
    for transposed in (False, True):
        assert _relative_error(lu.solve(b, transposed), dense.solve(b, transposed)) < 1e-11
    assert _relative_error(linalg.chord_solver(lu)(b), dense.solve(b)) < 1e-6
    (s1, l1), (s2, l2) = lu.slogdet(), dense.slogdet()
    assert s1 == s2 and abs(l1 - l2) < 1e-12 * abs(l1)
    with pytest.raises(ValueError, match="eliminate"):
        linalg.factorization(A, np.arange(problem.n_unknowns // 2))


def test_fronts_are_the_elements_and_the_separator_is_banded_at_any_mesh(monkeypatch):
    """Order 4: one front per element (its 3 inner nodes, and the tip in the last one,
    with their resultants), each of the same size at 8 and at 16 elements; the separator
    holds the element ends between two elements and the border, banded with the same
    band at both meshes (the cost of the factorisation is linear in the number of
    elements; BAND_GAIN forces the band, which the planner skips where a dense LU of
    the separator costs less)."""
    monkeypatch.setattr(frontal, "BAND_GAIN", np.inf)
    plans = {}
    for n_el in (8, 16):
        beam, problem = _problem(n_el)
        J, dR = problem.jacobian(_bent_state(problem, beam), 3.7)
        A = linalg.bordered_matrix(J, dR, np.ones(J.shape[1] + 1))
        plans[n_el] = plan = plan_fronts(A, problem.eliminable)
        ends = np.zeros((problem.basis.m, beam.n_dof))
        for node in beam.mesh.order * np.arange(1, n_el):
            ends[:, [beam.dof(int(node), c) for c in ("u", "w", "theta")]] = 1.0
        assert len(plan.fronts) == n_el
        assert plan.separator.size == np.count_nonzero(problem.unknowns(ends)) + 1
    sizes = [
        {(f.rows.size, f.n_interior, f.ys.size) for f in plan.fronts} for plan in plans.values()
    ]
    assert sizes[0] == sizes[1] and len(sizes[0]) == 3  # first, inner, last element
    assert plans[8].kl == plans[16].kl > 0
    for plan in plans.values():
        assert plan.n_band == plan.separator.size - 1  # the border: one row


def test_frontal_plan_of_the_straight_state_serves_the_bent_one(monkeypatch):
    """Plans are cached by the stored pattern, not the values: on the straight solution
    the lateral-axial couplings vanish, and the plan made there factorises a bent state
    of the same pattern exactly (solve 1e-11 of dense LU, log|det| 1e-12)."""
    monkeypatch.setattr(frontal, "_PLANS", {})
    beam, problem = _problem(2)
    X0 = np.zeros((problem.basis.m, beam.n_dof))
    X0[0] = static_equilibrium(beam)
    J_straight = problem.jacobian(problem.unknowns(X0), 3.7)[0]
    linalg.factorization(J_straight, problem.eliminable)
    J = problem.jacobian(_bent_state(problem, beam), 3.7)[0]
    assert np.array_equal(J.indices, J_straight.indices)
    assert abs(J - J_straight).max() > 0.0
    lu = linalg.factorization(J, problem.eliminable)
    assert len(frontal._PLANS) == 1
    dense = DenseLU(J.toarray())
    b = np.random.default_rng(5).standard_normal(J.shape[0])
    assert _relative_error(lu.solve(b), dense.solve(b)) < 1e-11
    (s1, l1), (s2, l2) = lu.slogdet(), dense.slogdet()
    assert s1 == s2 and abs(l1 - l2) < 1e-12 * abs(l1)


def test_a_dense_matrix_is_not_factorised_by_fronts():
    """The fronts are for sparse matrices: a dense one named with unknowns to eliminate
    gets its plain LU."""
    A = np.eye(3) + 0.1
    assert not isinstance(linalg.factorization(A, np.array([0])), FrontalLU)
    assert not isinstance(linalg.factorization(sp.csr_matrix(A)), FrontalLU)
