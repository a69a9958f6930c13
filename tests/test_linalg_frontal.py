"""The LU by fronts of the mixed FE harmonic-balance Jacobian (solvers.linalg.frontal) and
the bordered block-tridiagonal LU of its separator (solvers.linalg.blocktridiagonal),
against dense LU."""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest
import scipy.sparse as sp

from fem.model import FEBeam
from fem.statics import static_equilibrium
from physics.case import Case
from solvers import linalg
from solvers.hb import HarmonicBalanceProblem
from solvers.linalg import frontal, threads
from solvers.linalg.blocktridiagonal import BlockTridiagonalLU, BorderedLU
from solvers.linalg.frontal import FrontalLU, plan_fronts
from solvers.linalg.lu import DenseLU
from tests.test_hb_mixed import _bent_state


def _block_tridiagonal(sizes, rng, shift):
    """A random block-tridiagonal T with diagonal blocks of ``sizes`` (plus ``shift`` I)
    and its blocks in the padded layout of BlockTridiagonalLU."""
    starts, b = np.concatenate([[0], np.cumsum(sizes)]), max(sizes)
    T = np.zeros((starts[-1],) * 2)
    blocks = np.zeros((3, len(sizes), b, b))
    for l, size in enumerate(sizes):
        for kind, m in ((0, l), (1, l - 1), (2, l + 1)):
            if 0 <= m < len(sizes):
                block = rng.standard_normal((size, sizes[m])) + (
                    shift * np.eye(size) if kind == 0 else 0
                )
                blocks[kind, l, :size, : sizes[m]] = block
                T[starts[l] : starts[l + 1], starts[m] : starts[m + 1]] = block
    return T, blocks


def _relative_error(x, exact):
    return np.max(np.abs(x - exact)) / np.max(np.abs(exact))


@pytest.mark.parametrize("k", [0, 2])
def test_bordered_block_tridiagonal_lu_equals_dense_lu(k):
    """M = [[T, B], [C, E]] with T block tridiagonal (blocks of 4, 6, 5 and 3 unknowns):
    solve, transposed solve (of one vector and of several), the product with M and
    M^T, and (sign, log|det|) equal dense LU to 1e-12 relative (cond M ~ 1e2, random
    entries)."""
    rng = np.random.default_rng(1)
    T, blocks = _block_tridiagonal([4, 6, 5, 3], rng, shift=6.0)
    n = T.shape[0]
    B, C, E = (rng.standard_normal(s) for s in ((n, k), (k, n), (k, k)))
    M = np.block([[T, B], [C, E]])
    lu = BorderedLU(BlockTridiagonalLU(*blocks, [4, 6, 5, 3]), B, C, E)
    dense = DenseLU(M)
    b = rng.standard_normal(n + k)
    for transposed in (False, True):
        assert _relative_error(lu.solve(b, transposed), dense.solve(b, transposed)) < 1e-12
        assert _relative_error(lu.matvec(b, transposed), (M.T if transposed else M) @ b) < 1e-14
    several = rng.standard_normal((n, 3))
    inner = BlockTridiagonalLU(
        *_block_tridiagonal([4, 6, 5, 3], np.random.default_rng(1), 6.0)[1], [4, 6, 5, 3]
    )
    assert _relative_error(inner.solve(several, True), np.linalg.solve(T.T, several)) < 1e-12
    (s1, l1), (s2, l2) = lu.slogdet(), dense.slogdet()
    assert s1 == s2 and abs(l1 - l2) < 1e-12 * abs(l1)


def test_bordered_block_tridiagonal_lu_at_a_fold_of_its_blocks():
    """T singular to 1e-13 of its norm (a fold of the Jacobian) while the bordered M is
    not: block elimination with one refinement step solves M to the 1e-10 relative of a
    dense LU of M (cond M ~ 1e3), where T alone amplifies round-off by 1e13; the sign of
    det M is the dense LU's."""
    rng = np.random.default_rng(2)
    sizes = [5, 5, 5, 5, 5, 5]
    T, blocks = _block_tridiagonal(sizes, rng, shift=5.0)
    n = T.shape[0]
    # det(T + delta e e^T) = det T (1 + delta (T^-1)_nn), e the last unit vector
    delta = -(np.linalg.solve(T, np.eye(n)[:, -1])[-1] ** -1) * (1.0 - 1e-13)
    T[-1, -1] += delta
    blocks[0, -1, 4, 4] += delta
    assert np.linalg.cond(T) > 1e12
    B, C, E = rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.zeros((1, 1))
    M = np.block([[T, B], [C, E]])
    assert np.linalg.cond(M) < 1e5
    lu = BorderedLU(BlockTridiagonalLU(*blocks, sizes), B, C, E)
    b = rng.standard_normal(n + 1)
    dense = DenseLU(M)
    assert _relative_error(lu.solve(b), dense.solve(b)) < 1e-10
    assert lu.slogdet()[0] == dense.slogdet()[0]


def test_levels_make_a_shuffled_path_block_tridiagonal():
    """The level structure of a path whose vertices are shuffled, beside a second
    component (a triangle): every edge joins one level to itself or the next, the path
    takes one level per vertex from one of its ends, the triangle two levels after it."""
    rng = np.random.default_rng(6)
    n = 9
    label = rng.permutation(n + 3)
    edges = [(label[i], label[i + 1]) for i in range(n - 1)]
    edges += [(label[n], label[n + 1]), (label[n + 1], label[n + 2]), (label[n], label[n + 2])]
    heads, tails = np.array(edges).T
    S = sp.csr_matrix((np.ones(2 * len(edges)), (np.r_[heads, tails], np.r_[tails, heads])))
    S = (S + sp.eye(n + 3)).tocsr()
    levels = frontal._levels(S)
    rows, cols = S.nonzero()
    assert np.all(np.abs(levels[rows] - levels[cols]) <= 1)
    path = levels[label[:n]]
    assert sorted(path) == list(range(n)) and abs(path[-1] - path[0]) == n - 1
    assert sorted(levels[label[n:]]) == [n, n + 1, n + 1]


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


@pytest.mark.parametrize("gain", [np.inf, 0.0], ids=["blocks", "dense"])
def test_frontal_lu_equals_dense_lu(bordered, monkeypatch, gain):
    """The bordered mixed Jacobian solved by fronts (separator by blocks, or dense), for A
    and A^T, equals dense LU to 1e-11 relative (cond A ~ 1e9 at slenderness 20, the
    digits the dense LU itself keeps), with the sign and log|det| of the dense LU to
    1e-12 (the branch-point test); the unrefined solve (chord updates) within 1e-6; a
    block named for elimination that is not diagonal is refused."""
    monkeypatch.setattr(frontal, "BLOCK_GAIN", gain)
    monkeypatch.setattr(frontal, "_PLANS", {})
    problem, _, A = bordered
    lu = linalg.factorization(A, problem.eliminable)
    assert isinstance(lu, FrontalLU) and (lu.plan.sizes.size > 0) == (gain == np.inf)
    dense = DenseLU(A.toarray())
    b = np.random.default_rng(4).standard_normal(A.shape[0])
    for transposed in (False, True):
        assert _relative_error(lu.solve(b, transposed), dense.solve(b, transposed)) < 1e-11
    assert _relative_error(linalg.chord_solver(lu)(b), dense.solve(b)) < 1e-6
    (s1, l1), (s2, l2) = lu.slogdet(), dense.slogdet()
    assert s1 == s2 and abs(l1 - l2) < 1e-12 * abs(l1)
    with pytest.raises(ValueError, match="eliminate"):
        linalg.factorization(A, np.arange(problem.n_unknowns // 2))


def test_fronts_eliminated_in_threads_give_the_factors_of_one_thread(bordered, monkeypatch):
    """The fronts eliminated by a pool of 3 threads (solvers.linalg.threads) and in the
    calling thread alone give the same factors and solves, bit for bit: each front is
    eliminated alone and the separator adds their shares in the fronts' order."""
    problem, _, A = bordered
    b = np.random.default_rng(5).standard_normal(A.shape[0])
    results = []
    for n in ("1", "3"):
        monkeypatch.setenv("BEAMCHECK_THREADS", n)
        lu = FrontalLU(A, problem.eliminable)
        results.append((lu.solve(b), lu.solve(b, True), lu.slogdet()))
    assert all(np.array_equal(x, y) for x, y in zip(results[0][:2], results[1][:2]))
    assert results[0][2] == results[1][2]


def test_thread_count_is_the_cores_or_beamcheck_threads(monkeypatch):
    """BEAMCHECK_THREADS sets the pool's size, an integer >= 1 (else a ValueError that
    names it); unset, the cores the process may use. map_in_threads keeps the order of
    its items and raises the first exception of a thread."""
    monkeypatch.delenv("BEAMCHECK_THREADS", raising=False)
    assert threads.thread_count() >= 1
    monkeypatch.setenv("BEAMCHECK_THREADS", "2")
    assert threads.thread_count() == 2
    assert threads.map_in_threads(lambda k: k * k, range(7)) == [k * k for k in range(7)]
    with pytest.raises(ZeroDivisionError):
        threads.map_in_threads(lambda k: 1 / (k - 3), range(7))
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("BEAMCHECK_THREADS", bad)
        with pytest.raises(ValueError, match="BEAMCHECK_THREADS must be an integer >= 1"):
            threads.thread_count()


def test_a_forked_child_eliminates_its_fronts_with_a_pool_of_its_own(monkeypatch):
    """A process forked after the pool started (a process pool's worker) gets a pool of
    its own: the parent's threads do not exist in it, and their pool would queue the
    child's work for ever."""
    monkeypatch.setenv("BEAMCHECK_THREADS", "2")
    assert threads.map_in_threads(abs, [-1, -2]) == [1, 2]
    with multiprocessing.get_context("fork").Pool(1) as pool:
        child = pool.apply_async(threads.map_in_threads, (abs, [-3, -4, -5]))
        assert child.get(timeout=60) == [3, 4, 5]


def test_fronts_are_the_elements_and_the_separator_one_block_per_element_end(monkeypatch):
    """Order 4: one front per element (its 3 inner nodes, and the tip in the last one,
    with their resultants), each of the same size at 8 and at 16 elements; the separator
    holds the element ends between two elements, one diagonal block each in the order
    along the beam, and the border, one dense row (the cost of the factorisation is
    linear in the number of elements; BLOCK_GAIN forces the blocks, which the planner
    skips where a dense LU of the separator costs less)."""
    monkeypatch.setattr(frontal, "BLOCK_GAIN", np.inf)
    plans = {}
    for n_el in (8, 16):
        beam, problem = _problem(n_el)
        J, dR = problem.jacobian(_bent_state(problem, beam), 3.7)
        A = linalg.bordered_matrix(J, dR, np.ones(J.shape[1] + 1))
        plans[n_el] = plan = plan_fronts(A, problem.eliminable)
        ends = [
            set(np.flatnonzero(problem.unknowns(_marked(problem, beam, node))))
            for node in beam.mesh.order * np.arange(1, n_el)
        ]
        assert len(plan.fronts) == n_el
        assert plan.separator.size == sum(len(end) for end in ends) + 1
        starts = np.concatenate([[0], np.cumsum(plan.sizes)])
        blocks = [set(plan.separator[a:b]) for a, b in zip(starts, starts[1:])]
        assert blocks in (ends, ends[::-1])  # from one end of the beam or the other
    sizes = [
        {(f.rows.size, f.n_interior, f.ys.size) for f in plan.fronts} for plan in plans.values()
    ]
    assert sizes[0] == sizes[1] and len(sizes[0]) == 3  # first, inner, last element
    assert set(plans[8].sizes) == set(plans[16].sizes)


def _marked(problem, beam, node):
    """The coefficients (m, n_dof) with ones at every harmonic of the node's u, w and
    theta."""
    X = np.zeros((problem.basis.m, beam.n_dof))
    X[:, [beam.dof(int(node), c) for c in ("u", "w", "theta")]] = 1.0
    return X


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


def test_dense_lu_solves_like_numpy_for_every_right_side():
    """DenseLU (LAPACK getrs on its factors): one and several right sides, transposed,
    and a complex right side of a real matrix, against numpy.linalg.solve to 1e-13; no
    right side at all gives an empty solution."""
    rng = np.random.default_rng(7)
    A = rng.standard_normal((12, 12)) + 4.0 * np.eye(12)
    lu = DenseLU(A)
    b, several = rng.standard_normal(12), rng.standard_normal((12, 3))
    z = b + 1j * rng.standard_normal(12)
    for transposed in (False, True):
        M = A.T if transposed else A
        for rhs in (b, several, z):
            assert _relative_error(lu.solve(rhs, transposed), np.linalg.solve(M, rhs)) < 1e-13
        assert lu.solve(np.zeros((12, 0)), transposed).shape == (12, 0)  # a front without boundary
