"""Cross-checks of the modal frequency-response curve : the period-2
orbits found by shooting are reached by plain time integration, and their Floquet
multipliers agree with a monodromy matrix built independently by finite differences of an
adaptive DOP853 flow."""

import numpy as np
import pytest

from analysis.response import frequency_response
from analysis.simulate import tip_maxima
from modal_model.model import ModalBeam
from physics.case import Case
from solvers.floquet import multipliers
from solvers.options import ShootingOptions
from solvers.shooting import ShootingProblem
from solvers.time import integrate


@pytest.fixture(scope="module")
def branch_020():
    """N = 4 keeps it quick; the check is of the solvers, not of N."""
    model = ModalBeam(Case.paper(level=0.20), 4)
    frc = frequency_response(model)
    assert frc.success, frc.message
    return model, frc.branch


def _stable_points(branch, n=3):
    """Stable points with w_tip > 0.3 that attract at least at 0.98 per response period
    (near the PD point and the fold |mu| -> 1 and convergence from a perturbation stalls)."""
    stable = [
        pt
        for pt in branch.points
        if pt.record["stable"]
        and not pt.special
        and pt.record["w_tip_max"] > 0.3
        and pt.record["max_abs_multiplier"] < 0.98
    ]
    idx = np.linspace(0, len(stable) - 1, n).round().astype(int)
    return [stable[i] for i in idx]


@pytest.mark.slow
@pytest.mark.accuracy
def test_time_integration_reaches_shooting_orbit(branch_020, accuracy):
    """From the shooting orbit perturbed by 1e-3, 150 forcing periods of DOP853 (rtol 1e-10)
    return to it: tip maxima within 1e-4 at three stable frequencies. (A fixed-step scheme
    needs care here: the orbit attracts weakly, |mu| ~ 0.97 per response period, so a
    per-period defect d of the integrator shifts its periodic orbit by ~ d / (1 - |mu|);
    Newmark at 400 steps per period lands 6e-4 away.)"""
    model, branch = branch_020
    for pt in _stable_points(branch):
        system = model.with_params(Omega=pt.lam)
        n = system.n_dof
        q0, v0 = pt.x[:n] * (1 + 1e-3), pt.x[n:] * (1 - 1e-3)
        T = system.forcing_period
        hist = integrate(
            system,
            q0,
            v0,
            0.0,
            150 * T,
            method="dop853",
            dt=T / 200,
            store_from=148 * T,
            rtol=1e-10,
            atol=1e-12,
        )
        got = tip_maxima(system, hist.q)
        for key in ("w_tip_max", "u_tip_max", "psi_tip_max"):
            accuracy.check(
                f"{key} at Omega={pt.lam:.4f}, DOP853 vs shooting (modal N=4)",
                got[key],
                pt.record[key],
                1e-4,
                relative=False,
            )


@pytest.mark.slow
@pytest.mark.accuracy
def test_shooting_multipliers_match_finite_difference_monodromy(branch_020, accuracy):
    """Monodromy by central differences (step 1e-6) of a DOP853 flow at rtol 1e-12 over the
    response period: the dominant (stability-deciding) multipliers agree with the shooting
    ones to 1e-6, and every other one within 3x the shooting's own error estimate
    (ShootingProblem.multiplier_error, Richardson on a halved step)."""
    model, branch = branch_020
    pt = _stable_points(branch, 1)[0]
    system = model.with_params(Omega=pt.lam)
    n = system.n_dof
    T2 = 2 * system.forcing_period

    def flow(y):
        h = integrate(system, y[:n], y[n:], 0.0, T2, method="dop853", dt=T2, rtol=1e-12, atol=1e-13)
        return np.concatenate([h.q[:, -1], h.v[:, -1]])

    eps = 1e-6
    Phi = np.column_stack(
        [(flow(pt.x + eps * e) - flow(pt.x - eps * e)) / (2 * eps) for e in np.eye(2 * n)]
    )
    mu_fd = np.sort_complex(multipliers(Phi))
    mu = np.sort_complex(np.asarray(pt.record["multipliers"]))
    dominant = np.abs(mu) > 0.5
    accuracy.check(
        f"dominant Floquet multipliers at Omega={pt.lam:.4f}: max |shooting - "
        f"finite-difference monodromy|",
        np.max(np.abs(mu_fd[dominant] - mu[dominant])),
        0.0,
        1e-6,
        relative=False,
    )
    problem = ShootingProblem(
        model, p=2, parameter="Omega", options=ShootingOptions(steps_per_period=48, stages=3)
    )
    estimate = problem.multiplier_error(pt.x, pt.lam)
    assert np.max(np.abs(mu_fd - mu)) < 3 * estimate + 1e-8
