"""Located amplitude extrema along branches (solvers.extrema) against closed forms and
dense resampling of the continuous branch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.continuation import continuation
from solvers.extrema import BranchPath, locate_extrema
from solvers.hb import HarmonicBalanceProblem
from solvers.options import ContinuationOptions, ShootingOptions
from solvers.shooting import ShootingProblem
from tests.reference.oscillators import DuffingMathieu, DuffingParams

# Forced hardening Duffing: its frequency response has a fold, and its amplitude peak
# (dA/ds = 0) is not at the fold.
DUFFING = DuffingParams(omega0=1.0, zeta=0.05, alpha=1.0, F=0.1, Omega=0.5)
OPTIONS = ContinuationOptions(ds=0.05, ds_max=0.3, lam_min=0.5, lam_max=2.5, max_steps=400)


def duffing_h1_peak(par: DuffingParams) -> float:
    """Largest amplitude A of the single-harmonic Duffing response
    A^2 [(w0^2 - W^2 + 3/4 alpha A^2)^2 + (2 zeta w0 W)^2] = F^2 over W: dF/dW = 0 at
    fixed A gives w0^2 - W^2 + 3/4 alpha A^2 = 2 zeta^2 w0^2, hence
    3 zeta^2 w0^2 alpha A^4 + 4 zeta^2 w0^4 (1 - zeta^2) A^2 - F^2 = 0."""
    z, w0, a, F = par.zeta, par.omega0, par.alpha, par.F
    roots = np.roots([3 * z**2 * w0**2 * a, 4 * z**2 * w0**4 * (1 - z**2), -(F**2)])
    return math.sqrt(float(max(r.real for r in roots if abs(r.imag) == 0 and r.real > 0)))


def _branch(problem):
    return continuation(problem, np.zeros(problem.n_unknowns), DUFFING.Omega, OPTIONS)


def test_hb_duffing_peak_equals_single_harmonic_closed_form():
    """H = 1 harmonic balance of the cubic Duffing is the single-harmonic closed form to
    round-off (N >= 4H + 1 samples project the cubic exactly), so the located maximum of
    max |q| along the branch must equal the closed-form peak to ~1e-12; the largest
    stored point misses it by O(ds^2) (here 2e-3)."""
    problem = HarmonicBalanceProblem(DuffingMathieu(DUFFING), 1, p=1)
    branch = _branch(problem)
    peak = locate_extrema(problem, branch, OPTIONS, names=("w_tip_max",))["w_tip_max"]
    exact = duffing_h1_peak(DUFFING)
    assert peak.located
    assert abs(peak.value - exact) < 1e-11
    assert exact - peak.stored_max > 1e-4
    folds = [sp.lam for sp in branch.special_points if sp.kind == "fold"]
    assert min(abs(f - peak.lam) for f in folds) > 1e-3  # the peak is not the fold


def test_shooting_observable_maxima_converge_at_order_6_to_the_closed_form():
    """Linear forced oscillator (alpha = 0): the orbit is A cos(W t - phi) with
    A = F / sqrt((w0^2 - W^2)^2 + (2 zeta w0 W)^2). The maximum from fractional
    Gauss-Legendre steps (s = 3) converges at the method's order 6 (measured 6.0: errors
    1.7e-5, 2.7e-7, 4.2e-9, 6.6e-11 at 8 to 64 steps), whereas the Hermite samples of
    ``record`` do not (2e-7 at 32 steps)."""
    par = DuffingParams(omega0=1.0, zeta=0.05, F=0.1, Omega=0.93)
    exact = par.F / math.hypot(par.omega0**2 - par.Omega**2, 2 * par.zeta * par.omega0 * par.Omega)
    errors = []
    for steps in (16, 32, 64):
        problem = ShootingProblem(
            DuffingMathieu(par), p=1, options=ShootingOptions(stages=3, steps_per_period=steps)
        )
        x = np.zeros(2)
        for _ in range(3):  # Newton on the linear problem
            R = problem.residual(x, par.Omega)
            x = x - np.linalg.solve(problem.jacobian(x, par.Omega)[0], R)
        errors.append(abs(problem.observable_maxima(x, par.Omega)["w_tip_max"] - exact))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 6.0) < 0.2)
    assert errors[1] < 1e-8 * exact


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["hb", "shooting"])
def test_located_peak_equals_dense_resampling(kind):
    """The located maximum equals the maximum of the branch densely resampled (40 corrected
    points, 5e-5 of the bracket apart, around it) to 1e-8, and exceeds every sample."""
    system = DuffingMathieu(DUFFING)
    problem = (
        HarmonicBalanceProblem(system, 5, p=1)
        if kind == "hb"
        else ShootingProblem(system, p=1, options=ShootingOptions(stages=3, steps_per_period=32))
    )
    branch = _branch(problem)
    peak = locate_extrema(problem, branch, OPTIONS, names=("w_tip_max",))["w_tip_max"]
    path = BranchPath(problem, branch, OPTIONS)
    samples = []
    for step in (peak.index - 1, peak.index):
        for s in np.linspace(0.0, path.length[step], 11):
            samples.append(problem.observable_maxima(*path.point(step, s))["w_tip_max"])
    near = _resample_around(problem, path, peak)
    assert peak.located and peak.value >= max(samples) - 1e-12
    assert peak.value >= max(near) - 1e-12
    assert peak.value - max(near) < 1e-8 * peak.value
    assert peak.value > peak.stored_max


def _resample_around(problem, path, peak, name="w_tip_max", n=40, width=1e-3) -> list:
    """Amplitudes of n corrected points within +-width (of the bracket) of the peak (n
    even: the located point itself is not among them)."""
    i = peak.index
    L0, L1 = path.length[i - 1], path.length[i]
    z = path.corrector.to_z(peak.x, peak.lam)
    sigma = float((z - path.z[i - 1]) @ path.normal[i - 1])
    if sigma > L0:
        sigma = L0 + float((z - path.z[i]) @ path.normal[i])
    out = []
    for s in sigma + width * (L0 + L1) * np.linspace(-1.0, 1.0, n):
        step, local = (i - 1, s) if s <= L0 else (i, s - L0)
        out.append(
            problem.observable_maxima(*path.point(step, min(max(local, 0.0), path.length[step])))[
                name
            ]
        )
    return out


def test_maximum_at_the_end_of_a_monotone_branch_is_reported_as_such():
    """On a branch whose amplitude grows all the way (stopped below the peak) the maximum
    is the end point, flagged not located."""
    problem = HarmonicBalanceProblem(DuffingMathieu(DUFFING), 1, p=1)
    options = ContinuationOptions(ds=0.05, ds_max=0.1, lam_min=0.5, lam_max=0.9, max_steps=100)
    branch = continuation(problem, np.zeros(problem.n_unknowns), 0.5, options)
    peak = locate_extrema(problem, branch, options, names=("w_tip_max",))["w_tip_max"]
    assert not peak.located and "end" in peak.message
    assert peak.lam == branch.points[-1].lam
    assert peak.value == pytest.approx(branch.points[-1].record["w_tip_max"], rel=1e-12)


def test_locate_extrema_refuses_a_problem_without_observable_maxima():
    class Bare:
        n_unknowns, parameter = 1, "lam"

    with pytest.raises(ValueError, match="observable_maxima"):
        locate_extrema(Bare(), None)


@pytest.mark.slow
def test_modal_beam_located_peaks_equal_dense_resampling():
    """Modal beam (N = 3, H = 12, 0.20 g) harmonic-balance branch: each located peak of
    max |w_tip|, max |psi_tip|, max u_tip equals the dense resampling around it to 1e-8
    and exceeds the stored maximum (at N = 6, H = 40 by 1.5e-4, 1.0e-3 and 3.2e-4)."""
    from analysis.frc_hb import frequency_response_hb
    from modal_model.model import ModalBeam
    from physics.case import Case

    res = frequency_response_hb(ModalBeam(Case.paper(level=0.2), 3), n_harmonics=12)
    assert res.success
    path = BranchPath(res.problem, res.branch, res.options)
    for name, peak in locate_extrema(res.problem, res.branch, res.options).items():
        near = _resample_around(res.problem, path, peak, name)
        assert peak.located
        assert 0.0 <= peak.value - max(near) < 1e-8 * peak.value
        assert peak.value > peak.stored_max
