"""The static equilibrium of the modal model under the weight in any direction.

At rest (v = a = 0, no base motion) Eq. (11) with the body acceleration of Eq. (B1)
reduces to

    beta_k^2 q_k + int_0^1 ((1 - S) + gamma) (-G_x sin psi + G_z cos psi) Phi_k dS = 0,   (S1)

(G_x, G_z) = Gamma_g (cos theta, sin theta). Upright or hanging (G_z = 0) the straight
beam q = 0 solves it exactly; a horizontal or inclined beam sags, and (S1) is solved by
Newton with the exact tangent of the kernels (Eq. K3 at v = a = 0), the weight applied in
load steps lam = k / n_steps (each from the last converged state; a step whose Newton
fails is split in two, up to MAX_SPLITS times).
"""

from __future__ import annotations

import numpy as np

from modal_model import _kernels
from physics.errors import ConvergenceFailure

#: Newton: the update's max norm relative to 1 + max |q| at convergence (quadratic
#: convergence leaves about its square), and the iterations per load step.
NEWTON_TOL = 1e-13
MAX_NEWTON = 30
#: Load steps of the weight, and how often a failed step may be split in two.
LOAD_STEPS = 2
MAX_SPLITS = 10


def static_equilibrium(beam) -> np.ndarray:
    """The solution q_s (N,) of Eq. (S1) for ``beam`` (a ModalBeam) under its static body
    acceleration ``beam.params.static_gravity``: exactly 0 without a transverse component.

    Raises ConvergenceFailure when a load step does not converge after MAX_SPLITS
    splittings, saying at which load factor."""
    G_x, G_z = beam.params.static_gravity
    q = np.zeros(beam.n_dof)
    if G_z == 0.0:
        return q
    lam, step, splits = 0.0, 1.0 / LOAD_STEPS, 0
    while lam < 1.0:
        target = min(1.0, lam + step)
        trial, converged = _newton(beam, q, target * G_x, target * G_z)
        if converged:
            lam, q = target, trial
            continue
        splits += 1
        if splits > MAX_SPLITS:
            raise ConvergenceFailure(
                f"static equilibrium of the modal model: Newton failed "
                f"from load factor {lam:.6g} to {target:.6g} of the "
                f"weight (G_x, G_z) = ({G_x:.6g}, {G_z:.6g})"
            )
        step *= 0.5
    return q


def _newton(beam, q0: np.ndarray, G_x: float, G_z: float):
    """(q, converged): Newton on Eq. (S1) at the body acceleration (G_x, G_z) from q0."""
    p = beam.params
    zero = np.zeros(beam.n_dof)
    q = q0.copy()
    for _ in range(MAX_NEWTON):
        r, K, _, _ = _kernels.modal_residual_jacobians(
            q,
            zero,
            zero,
            G_x,
            G_z,
            p.J_d,
            p.c_d,
            p.eta_d,
            p.tip_mass_ratio,
            beam.P,
            beam._C,
            beam._w,
            beam.w_G,
            beam.K_diag,
            beam._G,
            beam._G_mu,
        )
        dq = np.linalg.solve(K, -r)
        if not np.all(np.isfinite(dq)):
            return q, False
        q = q + dq
        if np.max(np.abs(dq)) <= NEWTON_TOL * (1.0 + np.max(np.abs(q))):
            return q, True
    return q, False
