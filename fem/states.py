"""Initial states of the finite-element beam for time integration.

Kept apart from :mod:`fem.model`: building a state needs the static and modal analyses
(:mod:`fem.statics`, :mod:`fem.modes`), which themselves use the model, so the model
does not import them.
"""

from __future__ import annotations

import numpy as np

from fem.mesh import W
from fem.modes import natural_modes
from fem.statics import relaxed_shape, static_equilibrium
from physics.errors import BadInput


def initial_state(beam, w_tip: float) -> tuple[np.ndarray, np.ndarray]:
    """The static equilibrium plus a first-mode lateral perturbation, at rest.

    The transverse DOFs w are set to the first mode about the gravity-loaded equilibrium,
    scaled to the tip deflection ``w_tip``; u and theta are then relaxed to static
    equilibrium with w held (:func:`fem.statics.relaxed_shape`), so that the stiff axial
    and rotary equations start balanced and the initial acceleration is that of the
    bending motion only.

    Parameters
    ----------
    beam : FEBeam.
    w_tip : float, the tip deflection over L of the perturbation (finite).

    Returns
    -------
    q0, v0 : ndarray (n_dof,) each; v0 = 0.
    """
    if not np.isfinite(w_tip):
        raise BadInput(f"w_tip must be a finite number, got {w_tip!r}")
    q_s = static_equilibrium(beam)
    _, shapes = natural_modes(beam, n_modes=1, q_static=q_s)
    phi = shapes[:, 0] * (w_tip / shapes[beam.dof(beam.mesh.tip_node, "w"), 0])
    held = np.arange(W, beam.n_q, 3)
    n_steps = max(1, int(np.ceil(abs(w_tip) / 0.1)))
    return relaxed_shape(beam, q_s, phi, held, n_steps), np.zeros(beam.n_dof)
