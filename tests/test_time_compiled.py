"""The compiled Newmark / generalized-alpha loop (solvers.time.compiled): its band LU, the
models' compiled kernels (protocol item 13) against their Python residual and Jacobians
and against finite differences, the compiled trajectories against the Python loop's,
step halving, and the schemes' energy behaviour and order."""

import math

import numpy as np
import pytest

from analysis.models import ModelSpec, initial_state
from analysis.simulate import AMPLITUDES, SimulationOptions, steady_response
from fem.model import FEBeam
from modal_model.model import ModalBeam
from physics.case import Case
from solvers.linalg import to_dense
from solvers.time import TimeOptions, integrate
from solvers.time._kernels import band_factor, band_solve
from solvers.time.compiled import CHUNK_STEPS, compiled_kernel

MODELS = {
    "modal": lambda case: ModalBeam(case, 3),
    "fem": lambda case: FEBeam(case, n_el=2, order=3),
}
#: the paper's upright beam shaken along its axis, and a beam inclined by 37 degrees shaken
#: at 40 degrees from its axis (both components of the body acceleration of Eq. B1)
CASES = {
    "paper": Case.paper(level=0.2),
    "inclined": Case.paper(gravity_angle=math.radians(37.0)).with_excitation(
        level=0.1, direction=math.radians(40.0)
    ),
}


def _band(A: np.ndarray, w: int) -> np.ndarray:
    n = A.shape[0]
    S = np.zeros((n, 2 * w + 1))
    for i in range(n):
        for j in range(max(0, i - w), min(n, i + w + 1)):
            S[i, w + j - i] = A[i, j]
    return S


@pytest.mark.parametrize("n, w", [(1, 0), (7, 6), (30, 4), (48, 14)])
def test_band_lu_solves_like_dense_lu_with_pivoting(n, w):
    """Random band matrices whose diagonal is small, so that the threshold pivoting swaps
    rows (the interchanges widen U to 2 w): the solution equals numpy's dense solve to
    1e-12 times the condition number, relative."""
    rng = np.random.default_rng(n + w)
    A = rng.normal(size=(n, n)) * (np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= w)
    A[np.diag_indices(n)] *= 1e-5  # below the pivoting threshold: rows swap
    b = rng.normal(size=n)
    W, piv, ext = np.zeros((n, 3 * w + 1)), np.zeros(n, dtype=np.int64), np.zeros(n, np.int64)
    assert band_factor(_band(A, w), W, piv, ext)
    x = b.copy()
    band_solve(W, piv, ext, x)
    exact = np.linalg.solve(A, b)
    assert np.max(np.abs(x - exact)) < 1e-12 * np.linalg.cond(A) * np.max(np.abs(exact))
    if n > 1:
        assert np.any(piv != np.arange(n))


def test_band_lu_reports_a_singular_matrix():
    W, piv, ext = np.zeros((3, 4)), np.zeros(3, dtype=np.int64), np.zeros(3, dtype=np.int64)
    assert not band_factor(_band(np.diag([1.0, 0.0, 2.0]), 1), W, piv, ext)


def _state(system, seed: int):
    rng = np.random.default_rng(seed)
    return [0.3 * rng.normal(size=system.n_dof) for _ in range(3)]


def _kernel_call(compiled, q, v, a, tau, coefficients):
    n = q.size
    r, S = np.empty(n), np.zeros((n, 2 * compiled.bandwidth + 1))
    compiled.kernel(q, v, a, tau, compiled.data, *coefficients, True, r, S)
    return r, S


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("model", MODELS)
def test_compiled_kernel_equals_residual_and_jacobians(model, case):
    """At random states (rotations ~0.3 rad) and two times of a forced case, the kernel's
    residual and its tangent for unit coefficients (dr/dq, dr/dv, dr/da in turn) equal
    the model's residual and jacobians to 1e-12 of their largest entry (the same element
    sums in another order), and the residual-only call gives the same residual."""
    system = MODELS[model](CASES[case])
    compiled = compiled_kernel(system)
    w = compiled.bandwidth
    for seed, tau in ((0, 0.3), (1, 2.1)):
        q, v, a = _state(system, seed)
        r_model = system.residual(q, v, a, tau)
        for coefficients, J in zip(np.eye(3), system.jacobians(q, v, a, tau)):
            r, S = _kernel_call(compiled, q, v, a, tau, coefficients)
            J = to_dense(J)
            assert np.max(np.abs(r - r_model)) <= 1e-12 * np.max(np.abs(r_model))
            assert np.max(np.abs(_band(J, w) - S)) <= 1e-12 * np.max(np.abs(J))
            rows, cols = np.nonzero(J)
            assert np.all(np.abs(rows - cols) <= w)
        r_only = np.empty(system.n_dof)
        compiled.kernel(q, v, a, tau, compiled.data, 1.0, 0.0, 0.0, False, r_only, np.zeros((0, 0)))
        assert np.array_equal(r_only, _kernel_call(compiled, q, v, a, tau, (1, 0, 0))[0])


@pytest.mark.parametrize("model", MODELS)
def test_compiled_tangent_matches_finite_differences(model):
    """S e_k = d/de r(q + c_q e e_k, v + c_v e e_k, a + c_a e e_k) by central differences
    with the coefficients of a generalized-alpha step (h = T/100): to 1e-6 of the
    largest entry of S (step 1e-6: truncation ~1e-12, round-off ~|r| 1e-16 / 1e-6)."""
    system = MODELS[model](Case.paper(level=0.2))
    compiled = compiled_kernel(system)
    h = system.forcing_period / 100
    coefficients = np.array([0.26 * h * h, 0.51 * h, 0.97])
    q, v, a = _state(system, 2)
    _, S = _kernel_call(compiled, q, v, a, 0.7, coefficients)
    eps = 1e-6
    w = compiled.bandwidth
    for k in range(system.n_dof):
        shift = [c * eps * np.eye(system.n_dof)[k] for c in coefficients]
        plus = system.residual(q + shift[0], v + shift[1], a + shift[2], 0.7)
        minus = system.residual(q - shift[0], v - shift[1], a - shift[2], 0.7)
        column = (plus - minus) / (2 * eps)
        rows = np.arange(max(0, k - w), min(system.n_dof, k + w + 1))
        assert np.max(np.abs(S[rows, w + k - rows] - column[rows])) < 1e-6 * np.max(np.abs(S))
        outside = np.setdiff1d(np.arange(system.n_dof), rows)
        assert np.all(column[outside] == 0.0)


@pytest.mark.parametrize(
    "element, order, mixed",
    [
        ("reissner", 3, False),
        ("reissner", 2, True),
        ("corotational", 1, False),
        ("corotational", 1, True),
    ],
)
def test_combined_element_tangent_is_the_weighted_sum(element, order, mixed):
    """fem._kernels._assemble with ``combined`` gives c_k dr/dy + c_c dr/dv of its two
    separate tangents (both elements, both forms, a moving state): to 1e-12 of the
    largest entry (the same products, summed in another order), the same residual."""
    from fem import _kernels

    beam = FEBeam(Case.paper(level=0.2), n_el=3, element=element, order=order, mixed=mixed)
    rng = np.random.default_rng(4)
    y, v = 0.2 * rng.normal(size=beam.n_dof), 0.3 * rng.normal(size=beam.n_dof)
    nnz = beam._pattern.nnz
    args = (
        beam.element.kernel_id,
        beam._Nv,
        beam._Nd,
        beam._Le,
        beam._edofs,
        beam._pattern.element_map,
        beam._D,
        beam._stiff,
        beam.section.eta_d,
        y,
        v,
        True,
    )
    r, k, c = np.empty(beam.n_dof), np.empty(nnz), np.empty(nnz)
    _kernels._assemble(*args, r, k, c)
    r_s, s = np.empty(beam.n_dof), np.empty(nnz)
    _kernels._assemble(*args, r_s, s, np.empty(0), 0.3, 0.7, True)
    assert np.array_equal(r, r_s)
    assert np.max(np.abs(s - (0.3 * k + 0.7 * c))) <= 1e-12 * np.max(np.abs(k))


def _both_loops(system, q0, v0, tau1, **kw):
    runs = [integrate(system, q0, v0, 0.0, tau1, compiled=c, **kw) for c in (True, False)]
    for hist in runs:
        assert hist.success
    return runs


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("method, rho_inf", [("newmark", 1.0), ("generalized-alpha", 0.9)])
def test_compiled_loop_follows_the_python_loop(model, method, rho_inf):
    """300 steps (3 forcing periods at 0.20 g) from a first-mode start of tip deflection
    0.3 (rotations ~0.5 rad): the compiled loop's states equal the Python loop's to 1e-10
    of their largest value at every step (the same Newton iterates; observed ~1e-15 in q,
    the FE rotation rates ~1e-11: their near-zero rotary inertia makes them sensitive to
    the LU's round-off), with the same Newton iteration count and stored times. The final
    accelerations agree to 1e-8 of the largest (observed 3e-10 on the FE rotations):
    Newton fixes a only to newton_tol / (beta h^2) ~ 1e-6, through the same iterates, so
    what differs is the round-off of the last LU solve."""
    system = MODELS[model](Case.paper(level=0.2))
    q0, v0 = initial_state(system, 0.3)
    T = system.forcing_period
    compiled, python = _both_loops(
        system, q0, v0, 3 * T, method=method, rho_inf=rho_inf, dt=T / 100, store_from=T
    )
    assert compiled.q.shape == python.q.shape == (system.n_dof, 201)
    assert np.array_equal(compiled.tau, python.tau)
    for name in ("q", "v"):
        got, want = getattr(compiled, name), getattr(python, name)
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))
    assert np.max(np.abs(compiled.a_final - python.a_final)) <= 1e-8 * np.max(
        np.abs(python.a_final)
    )
    assert compiled.n_newton == python.n_newton and compiled.n_steps == python.n_steps == 300


def test_failed_compiled_steps_are_halved_like_python_steps():
    """With at most 2 Newton iterations per step the modal beam's coarse steps (T/20)
    fail now and then; the compiled loop hands them to the Python step, which halves
    them: the run equals the Python loop's (states to 1e-10, the same rejected and
    Newton counts, at least one rejection)."""
    system = ModalBeam(Case.paper(level=0.2), 3)
    q0, v0 = system.initial_state(0.4)
    T = system.forcing_period
    compiled, python = _both_loops(system, q0, v0, 4 * T, dt=T / 20, max_newton=2)
    assert python.n_rejected > 0
    assert (compiled.n_rejected, compiled.n_newton) == (python.n_rejected, python.n_newton)
    assert np.max(np.abs(compiled.q - python.q)) <= 1e-10 * np.max(np.abs(python.q))


def test_compiled_loop_reports_progress_per_chunk():
    """Progress comes once per chunk of CHUNK_STEPS steps (and at the end), with the
    time reached; an exception raised there (a Ctrl-C) stops the run."""
    system = ModalBeam(Case.paper(level=0.2), 2)
    q0, v0 = system.initial_state(0.1)
    n_steps = 2 * CHUNK_STEPS + 10
    seen = []
    integrate(system, q0, v0, 0.0, n_steps * 0.01, dt=0.01, progress=seen.append)
    assert np.allclose(seen, [CHUNK_STEPS * 0.01, 2 * CHUNK_STEPS * 0.01, n_steps * 0.01])

    def interrupt(tau):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        integrate(system, q0, v0, 0.0, n_steps * 0.01, dt=0.01, progress=interrupt)


def test_mixed_form_has_no_compiled_kernel():
    """The mixed form's resultant rows carry no mass: it keeps the Python loop."""
    assert compiled_kernel(FEBeam(Case.paper(), 2, order=2, mixed=True)) is None
    assert compiled_kernel(FEBeam(Case.paper(), 2, order=2)) is not None


def _energy_error(system, q0, v0, steps_per_period: int, periods: int) -> float:
    T = 2 * math.pi / system.natural_frequencies()[0]
    hist = integrate(system, q0, v0, 0.0, periods * T, dt=T / steps_per_period)
    assert hist.success
    E = np.array([system.energy(hist.q[:, k], hist.v[:, k]) for k in range(hist.tau.size)])
    return float(np.max(np.abs(E / E[0] - 1.0)))


def test_undamped_newmark_energy_error_is_bounded_and_of_order_2():
    """Undamped, unforced modal beam (N = 2, gravity kept: conservative) at a tip rotation
    of ~1 rad, 20 linear periods in the compiled loop: the trapezoidal rule conserves a
    quadratic energy exactly; for this nonlinear one its error stays bounded (below 1e-3
    at 100 steps per period) and falls like dt^2 (observed order 2 +- 0.2 between 100,
    200 and 400 steps per period)."""
    system = ModalBeam(Case.paper(a_x=0.0, c_d=0.0, eta_d=0.0), 2)
    q0, v0 = system.initial_state(0.7)
    steps = np.array([100, 200, 400])
    errors = [_energy_error(system, q0, v0, s, 20) for s in steps]
    assert errors[0] < 1e-3
    assert -np.polyfit(np.log(steps), np.log(errors), 1)[0] == pytest.approx(2.0, abs=0.2)


@pytest.mark.parametrize("method", ["newmark", "generalized-alpha"])
def test_compiled_schemes_converge_at_order_2(method):
    """The modal beam (N = 3) forced at 0.20 g over one forcing period from a first-mode
    start of tip rotation ~0.5 rad, in the compiled loop: the final state converges like
    dt^2 against a run at 1/8 of the finest step, from 200 steps per period on (observed
    order 2.0 +- 0.1; coarser steps are not yet asymptotic; the FE beam's order is
    tests/test_fem_dynamics.py)."""
    system = ModalBeam(Case.paper(level=0.2), 3)
    q0, v0 = system.initial_state(0.3)
    T = system.forcing_period

    def final(steps):
        hist = integrate(system, q0, v0, 0.0, T, dt=T / steps, method=method, rho_inf=0.9)
        return hist.q[:, -1]

    reference = final(6400)
    steps = np.array([200, 400, 800])
    errors = [np.max(np.abs(final(s) - reference)) for s in steps]
    assert -np.polyfit(np.log(steps), np.log(errors), 1)[0] == pytest.approx(2.0, abs=0.1)


def test_options_check_the_loop_switches():
    for name in ("compiled", "reuse_tangent"):
        with pytest.raises(ValueError, match=name):
            TimeOptions(**{name: 1})


def test_reused_tangent_keeps_the_newton_tolerance():
    """Chord iterations on a reused factorisation (reuse_tangent) stop by the same
    contraction bound: over 100 steps of the modal beam from a small start their states
    stay within newton_tol * steps of full Newton's (each step's error is bounded by
    newton_tol relative)."""
    system = ModelSpec("modal", N=3).build(Case.paper(level=0.2))
    q0, v0 = system.initial_state(0.05)
    T = system.forcing_period
    full, chord = (
        integrate(system, q0, v0, 0.0, T, dt=T / 100, reuse_tangent=r) for r in (False, True)
    )
    assert np.max(np.abs(full.q - chord.q)) < 1e-10 * 100 * max(1.0, np.max(np.abs(full.q)))


@pytest.mark.parametrize("model", MODELS)
def test_simulated_tip_maxima_equal_the_python_loops(model):
    """``steady_response`` (6 forcing periods at 0.20 g from a first-mode start of tip
    deflection 0.3, the models' default integrators) reports the same tip maxima and
    periodicity defect with the compiled loop as with the Python loop, to 1e-10
    relative: the two loops take the same Newton iterates (observed ~1e-15)."""
    system = MODELS[model](Case.paper(level=0.2))
    method, rho_inf = ModelSpec(model).default_integrator
    runs = [
        steady_response(
            system,
            SimulationOptions(
                periods=6, integrator=method, rho_inf=rho_inf, w_tip0=0.3, compiled=compiled
            ),
        )
        for compiled in (True, False)
    ]
    assert all(run["success"] for run in runs)
    assert runs[0]["n_newton"] == runs[1]["n_newton"]
    for key in (*AMPLITUDES, "periodicity_defect"):
        assert abs(runs[0][key] - runs[1][key]) <= 1e-10 * abs(runs[1][key]), key
