"""The primary resonance of the forced beam (analysis.frc_primary): its small-amplitude
limit against the linear forced response (closed form for the modal model), the energy
balance over a period of a large-amplitude orbit of each model, harmonic balance
against shooting, and the dispatch by the case's excitation."""

import dataclasses
import math

import numpy as np
import pytest

from analysis.frc_primary import HB_OPTIONS, PrimaryFrequencyResponse, frequency_response_primary
from analysis.linear import linear_forced_response, threshold
from analysis.models import ModelSpec
from analysis.response import frequency_response, period_multiple
from modal_model.model import ModalBeam
from physics.case import Case
from physics.errors import BadInput
from verification.evaluations import fold_and_peaks, point_values

TRANSVERSE = math.pi / 2
HORIZONTAL = math.pi / 2
#: Corrector tolerances for orbits of amplitude 1e-5 (the defaults are absolute, for
#: amplitudes of order 1).
TIGHT = dataclasses.replace(HB_OPTIONS, newton_tol=1e-14, residual_tol=1e-13)


def _modal_linear_closed_form(beam: ModalBeam, Omega: float) -> complex:
    """The complex tip-deflection amplitude of the upright modal model linearised about
    psi = 0 by hand (Eqs. 1 and B3 at psi = 0: x = S, z = C psi): M0 = J_d P^T W P +
    B^T W_mu B with B = C P, K0 = diag(beta^2) - Gamma P^T W w_G P, C0 = c_d B^T W B +
    eta_d diag(beta^2), and the forcing a_z P^T W w_G of Eq. (B3) at cos psi = 1."""
    p = beam.params
    P, W, C = beam.P, np.diag(beam.w), beam.C
    W_mu = W.copy()
    W_mu[-1, -1] += p.tip_mass_ratio
    B = C @ P
    K = np.diag(beam.beta**2)
    M0 = p.J_d * P.T @ W @ P + B.T @ W_mu @ B
    K0 = K - p.Gamma_g * P.T @ W @ np.diag(beam.w_G) @ P
    C0 = p.c_d * B.T @ W @ B + p.eta_d * K
    F = p.a_z * P.T @ (beam.w * beam.w_G)
    X = np.linalg.solve(K0 - Omega**2 * M0 + 1j * Omega * C0, F)
    return beam.w @ (P @ X)


def test_modal_primary_resonance_tends_to_the_closed_form_linear_response():
    """At 1e-5 g the period-1 branch (harmonic balance, H = 3) has no fold and its
    max |w_tip| equals the modulus of the hand-linearised response at every point to
    1e-6 relative (the nonlinearity enters at the amplitude squared), and its points
    resolve the resonance peak (1.5e-4) to 10 %."""
    case = Case.paper(level=1e-5, direction=TRANSVERSE)
    beam = ModalBeam(case, 4)
    res = frequency_response_primary(beam, "hb", n_harmonics=3, stability=False, options=TIGHT)
    assert res.success and not [sp for sp in res.branch.special_points if sp.kind == "fold"]
    for point in res.branch.points:
        linear = abs(_modal_linear_closed_form(beam, point.lam))
        assert point.record["w_tip_max"] == pytest.approx(linear, rel=1e-6)
    fine = max(
        abs(_modal_linear_closed_form(beam, Omega))
        for Omega in np.linspace(res.branch.lam[0], res.branch.lam[-1], 2001)
    )
    assert max(res.branch.column("w_tip_max")) > 0.9 * fine  # the resonance resolved


def test_fem_primary_resonance_of_the_sagged_beam_tends_to_its_linear_response():
    """The horizontal FE beam at 1e-5 g: max |w_tip| over the period-1 orbit is the sag
    plus the modulus of the linear response about it (analysis.linear Eq. L1, the mixed
    form's Jacobians) at every point, to 1e-6 relative."""
    case = Case.paper(level=1e-5, direction=TRANSVERSE, gravity_angle=HORIZONTAL)
    fe = ModelSpec("fem", n_el=2, order=3).build(case, harmonic_balance=True)
    res = frequency_response_primary(
        fe,
        "hb",
        n_harmonics=3,
        stability=False,
        options=dataclasses.replace(TIGHT, residual_tol=1e-9),
    )
    assert res.success
    q_s = fe.static_equilibrium()
    tip = fe.dof(fe.mesh.tip_node, "w")
    sag = abs(fe.tip(q_s)[1])
    assert sag == pytest.approx(0.0931, abs=1e-4)
    for point in res.branch.points:
        linear = abs(linear_forced_response(fe, point.lam, q_s)[tip])
        assert point.record["w_tip_max"] == pytest.approx(sag + linear, rel=1e-6)


def _power_balance(problem, x, lam, n_samples=512):
    """(input, dissipated): the mean over the orbit of the base motion's power
    v . (r_free - r) and of the damping's v . (r_free - r_undamped) (r_free without base
    motion, r_undamped also without c_d and eta_d), on the harmonic-balance series (of a
    displacement-form model: every residual row a force)."""
    tau, Q, V, A = problem.states(x, lam, n_samples)
    system = problem.system_at(lam)
    free = system.with_params(a_x=0.0, a_z=0.0)
    undamped = free.with_params(c_d=0.0, eta_d=0.0)
    r, r_free, r_undamped = (s.residual_batch(Q, V, A, tau) for s in (system, free, undamped))
    return (
        float(np.mean(np.sum(V * (r_free - r), axis=0))),
        float(np.mean(np.sum(V * (r_free - r_undamped), axis=0))),
    )


@pytest.mark.parametrize("model", ["modal", "fem"])
def test_energy_balance_over_a_period_at_the_fold(model):
    """On the large-amplitude orbit at the peak's fold (0.06 g shaken vertically across the
    horizontal beam, tip rotation above 1 rad) the mean power the base motion puts in
    equals the mean power the damping takes out, to 1e-7 relative: the inertia, elastic
    and weight forces, the transverse terms included, do no net work over a period (the
    FE model in its displacement form, whose Kelvin-Voigt stress is in its force rows)."""
    case = Case.paper(level=0.06, direction=TRANSVERSE, gravity_angle=HORIZONTAL)
    system = (
        ModalBeam(case, 4) if model == "modal" else ModelSpec("fem", n_el=2, order=3).build(case)
    )
    res = frequency_response_primary(system, "hb", n_harmonics=8, stability=False, to_peaks=True)
    fold = [sp for sp in res.branch.special_points if sp.kind == "fold"][0]
    assert fold.record["psi_tip_max"] > 1.0
    power_in, dissipated = _power_balance(res.problem, fold.x, fold.lam)
    assert dissipated > 0
    assert power_in == pytest.approx(dissipated, rel=1e-7)


def test_the_middle_of_the_hysteresis_is_unstable_and_the_rest_stable():
    """The horizontal beam at 0.06 g (modal N = 20, H = 16, the report's curve): Hill's
    method marks every point between the two folds unstable (one real multiplier beyond
    1, the saddle-node pair), though they are four, fewer than the stride of the
    stability's bisection between two stable points, and the branch stable outside them
    (no other bifurcation in the window)."""
    case = Case.paper(level=0.06, direction=TRANSVERSE, gravity_angle=HORIZONTAL)
    res = frequency_response_primary(ModalBeam(case, 20), "hb", n_harmonics=16)
    first, last = sorted(sp.index for sp in res.branch.special_points if sp.kind == "fold")
    stable = [point.record["stable"] for point in res.branch.points]
    assert last - first >= 2 and not any(stable[first + 1 : last])
    assert all(stable[:first]) and all(stable[last + 1 :])


def test_modal_harmonic_balance_and_shooting_find_the_same_fold():
    """The fold of the upright beam at 0.06 g shaken sideways (modal N = 3): harmonic
    balance (H = 20, within 2e-8 of H = 24) and shooting (Gauss-Legendre s = 3, 48 steps
    per period, within 1e-7 of 96 steps) agree to 1e-9 in Omega and 3e-7 in the tip
    maxima."""
    case = Case.paper(level=0.06, direction=TRANSVERSE)
    values = []
    for method in ("hb", "shooting"):
        res = frequency_response_primary(
            ModalBeam(case, 3), method, n_harmonics=20, stability=False, to_peaks=True
        )
        assert res.success
        fold, peaks = fold_and_peaks(res.problem, res.branch, res.options)
        values.append(
            point_values(
                res.problem, fold, {k: v for k, v in peaks.items() if not k.endswith("balance_max")}
            )
        )
    hb, shooting = values
    assert shooting["fold_Omega"] == pytest.approx(hb["fold_Omega"], rel=1e-9)
    for key in ("fold_w", "fold_psi", "fold_u", "peak_w", "peak_psi", "peak_u"):
        assert shooting[key] == pytest.approx(hb[key], rel=3e-7)


def test_frequency_response_dispatches_by_the_excitation():
    """A forced case gets the period-1 primary resonance (PrimaryFrequencyResponse, its
    JSON without tongue edges); the period is the problem's own unless overridden, and a
    parametric case keeps its period 2; the threshold of a forced case is refused."""
    forced = Case.paper(level=1e-4, direction=TRANSVERSE)
    res = frequency_response(ModalBeam(forced, 2), "hb", n_harmonics=3, stability=False)
    assert isinstance(res, PrimaryFrequencyResponse) and res.success
    out = res.to_json()
    assert out["p"] == 1 and out["branch"] and res.tongue_edges() == (None, None)
    assert period_multiple(forced) == 1 and period_multiple(forced, 2) == 2
    assert period_multiple(Case.paper(level=0.2)) == 2
    with pytest.raises(BadInput, match="period_multiple"):
        period_multiple(Case.paper(level=0.2), 1)
    with pytest.raises(BadInput, match="straight"):
        threshold(ModalBeam(forced, 2), forced)
