"""The tip rotation recovered from the moment balance (modal_model.recovery)."""

import numpy as np
import pytest

from modal_model import ModalBeam
from modal_model.basis import phi
from modal_model.recovery import bending_moment, kelvin_voigt_periodic
from physics import Case


@pytest.mark.parametrize("n_modes, tau", [(3, 0.0), (5, 0.37), (8, 1.9)])
def test_galerkin_residual_is_the_moment_balance_projected(n_modes, tau):
    """For every state, r_k = int Phi_k' (psi_S + eta_d psi_St - m) dS (Eq. R1 against
    the Lagrangian residual of Eq. 11): m is the moment of exactly the model's loads."""
    beam = ModalBeam(Case.paper(level=0.20), n_modes=n_modes)
    rng = np.random.default_rng(n_modes)
    scale = 1.0 / np.arange(1, n_modes + 1) ** 2
    q, v, a = rng.normal(size=(3, n_modes)) * scale
    m = bending_moment(beam, q, v, a, tau)
    dP = phi(beam.S, n_modes, derivative=1)
    kappa = dP @ (q + beam.params.eta_d * v)
    projected = dP.T @ (beam.w * (kappa - m))
    r = beam.residual(q, v, a, tau)
    assert np.max(np.abs(projected - r)) <= 1e-12 * np.max(np.abs(r))


def test_bending_moment_vanishes_at_the_tip_and_batches_over_time():
    beam = ModalBeam(Case.paper(level=0.20), n_modes=4)
    rng = np.random.default_rng(0)
    Q, V, A = rng.normal(size=(3, 4, 5)) * 0.3
    tau = np.linspace(0.0, 2.0, 5)
    m = bending_moment(beam, Q, V, A, tau)
    assert m.shape == (beam.n_quad, 5)
    assert np.max(np.abs(m[-1])) <= 1e-14
    for j in range(5):
        assert np.allclose(
            m[:, j], bending_moment(beam, Q[:, j], V[:, j], A[:, j], tau[j]), rtol=0, atol=1e-13
        )


def test_kelvin_voigt_periodic_inverts_the_operator():
    """p + eta_d p' = rhs on a periodic signal: exact for a trigonometric polynomial."""
    omega, eta_d, n = 1.9, 0.0023, 64
    tau = 2 * np.pi * np.arange(n) / n / omega
    p = 0.3 + np.cos(omega * tau) - 0.2 * np.sin(5 * omega * tau + 0.4)
    dp = -omega * np.sin(omega * tau) - np.cos(5 * omega * tau + 0.4) * omega
    assert np.max(np.abs(kelvin_voigt_periodic(p + eta_d * dp, omega, eta_d) - p)) <= 1e-14


@pytest.mark.slow
def test_recovered_tip_rotation_converges_like_the_integrals():
    """At a fixed Omega on the stable 0.20 g branch (harmonic balance H = 20), the
    recovered tip rotation converges in N at the order of w_tip (about 3), the series
    value at a lower one (about 2), and both approach one limit: at N = 20 the series
    is still 4.5e-4 below it, the recovery 1.5e-5."""
    from analysis.extrapolation import three_point_order
    from analysis.frc_hb import branch_problem, frequency_response_hb

    case = Case.paper(level=0.20)
    res = frequency_response_hb(ModalBeam(case, 4), n_harmonics=20, stability=False)
    start = min(
        (pt for pt in res.branch.points if pt.record["w_tip_max"] > 0.6),
        key=lambda pt: abs(pt.lam - 3.78),
    )
    X, Omega = res.problem.coefficients(start.x), start.lam
    values = {}
    for N in (8, 12, 16, 20):
        problem = branch_problem(ModalBeam(case, N), 20)
        guess = np.zeros((X.shape[0], N))
        guess[:, : X.shape[1]] = X
        sol = problem.solve(problem.unknowns(guess), Omega)
        assert sol.success
        X = problem.coefficients(sol.x)
        amplitudes = problem.observable_maxima(sol.x, Omega)
        values[N] = (
            amplitudes["psi_tip_max"],
            amplitudes["psi_tip_balance_max"],
            amplitudes["w_tip_max"],
        )
    h = 1.0 / np.array([12.0, 16.0, 20.0])
    order = {
        name: three_point_order(h, [values[N][i] for N in (12, 16, 20)])
        for i, name in enumerate(("series", "balance", "w"))
    }
    assert abs(order["balance"] - order["w"]) < 0.3
    assert order["balance"] > 2.7 and order["series"] < 2.4
    balance_error = abs(values[20][1] - values[16][1]) / ((20 / 16) ** order["balance"] - 1)
    assert abs(values[20][0] - values[20][1]) > 10 * balance_error
