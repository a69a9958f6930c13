"""solvers.linalg.buffers: a large work array is handed out again only once nothing else
refers to it, and the sums and copies written into such arrays equal numpy's."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import scipy.sparse as sp

from solvers.linalg import buffers, combine, without_stored_zeros
from solvers.linalg.patterns import bordered_matrix

LARGE = buffers.POOLED_BYTES // 8 + 1  # float64 entries of a kept array


@pytest.fixture(autouse=True)
def fresh_pool(monkeypatch):
    monkeypatch.setattr(buffers, "_kept", [])


def test_a_released_array_is_handed_out_again():
    first = buffers.empty(LARGE)
    address = first.ctypes.data
    del first
    assert buffers.empty(LARGE).ctypes.data == address


def _csr_on(a):
    return sp.csr_matrix((a, np.arange(a.size), np.array([0, a.size])), shape=(1, a.size))


@pytest.mark.parametrize(
    "holder, memory",
    [
        (lambda a: a[10:], lambda h: h),  # a view
        (_csr_on, lambda h: h.data),
        (lambda a: [a], lambda h: h[0]),  # any other reference
    ],
    ids=["view", "sparse matrix", "list"],
)
def test_an_array_still_referred_to_is_never_handed_out(holder, memory):
    first = buffers.empty(LARGE)
    kept = holder(first)
    assert np.shares_memory(memory(kept), first)
    address = first.ctypes.data
    del first
    second = buffers.empty(LARGE)
    addresses = {address, second.ctypes.data}
    assert len(addresses) == 2
    del kept, second
    assert buffers.empty(LARGE).ctypes.data in addresses  # both free again: one reused


def test_small_arrays_and_other_types_are_not_shared():
    small = buffers.empty(100)
    assert all(a is not small for a in buffers._kept)
    floats = buffers.empty(LARGE)
    address = floats.ctypes.data
    del floats
    assert buffers.empty(LARGE, np.int64).ctypes.data != address


def test_free_arrays_are_let_go_beyond_the_byte_limit(monkeypatch):
    monkeypatch.setattr(buffers, "KEPT_BYTES", 3 * LARGE * 8)
    held = buffers.empty(LARGE)
    for k in range(1, 6):
        buffers.empty(LARGE + k)  # each a new size, released at once
    assert sum(a.nbytes for a in buffers._kept) <= buffers.KEPT_BYTES
    assert any(a is held for a in buffers._kept)
    assert buffers._kept[-1].size == LARGE + 5  # the newest stays


def test_release_lets_go_of_the_free_arrays_only():
    held = buffers.empty(LARGE)
    buffers.empty(LARGE + 1)  # released at once
    buffers.release()
    assert len(buffers._kept) == 1 and buffers._kept[0] is held


def test_a_released_analysis_leaves_no_free_array():
    @buffers.released
    def analysis(n):
        work = buffers.empty(n)
        work[:] = 1.0
        return float(work.sum())

    assert analysis(LARGE) == LARGE
    assert buffers._kept == []


def test_threads_never_share_an_array():
    taken, barrier = [], threading.Barrier(4)

    def take():
        barrier.wait()
        taken.append(buffers.empty(LARGE))

    threads = [threading.Thread(target=take) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({a.ctypes.data for a in taken}) == 4


def test_sums_and_borders_in_kept_arrays_equal_numpy():
    rng = np.random.default_rng(1)
    n = 3000
    A = sp.random(n, n, density=LARGE / n**2 * 1.2, random_state=2, format="csr")
    B = A.copy()
    B.data = rng.standard_normal(A.nnz)
    assert A.data.nbytes >= buffers.POOLED_BYTES
    for _ in range(2):  # the second time in the arrays the first released
        total = combine((0.3, A), (-1.7, B), (2.5, A))
        assert np.array_equal(total.data, 0.3 * A.data + -1.7 * B.data + 2.5 * A.data)
        column, row = rng.standard_normal(n), rng.standard_normal(n + 1)
        bordered = bordered_matrix(A, column, row)
        expected = sp.bmat([[A, column[:, None]], [row[None, :-1], row[-1:, None]]])
        assert abs(bordered - expected).max() == 0.0


def test_without_stored_zeros_equals_scipys_elimination():
    A = sp.random(400, 300, density=0.2, random_state=3, format="csr")
    A.data[::3] = 0.0  # stored zeros
    stripped, expected = without_stored_zeros(A), A.copy()
    expected.eliminate_zeros()
    for name in ("indptr", "indices", "data"):
        assert np.array_equal(getattr(stripped, name), getattr(expected, name))
