"""Natural frequencies of the finite-element beam: convergence to the exact no-gravity
values at the observed order, and agreement with the converged modal model with
gravity (the exact tip-mass frequency equation and heavy-column shooting)."""

import numpy as np
import pytest

from fem import FEBeam, natural_frequencies, natural_modes, tip_mass_frequencies
from fem.modes import frequency_convergence
from fem.statics import static_equilibrium
from physics.case import Case
from physics.errors import NoSolution

ELEMENTS = ["reissner", "corotational"]


def test_fem_tip_mass_frequency_equation_limits():
    """gamma = 0: the clamped-free roots b = 1.8751, 4.6941, 7.8548 (omega = b^2 =
    3.5160, 22.0345, 61.6972), to 1e-4; the default gamma = 0.570 gives 1.92720 (the
    paper's N = 6 model: 1.9288, a 0.08 % difference it reports)."""
    assert tip_mass_frequencies(0.0) == pytest.approx([3.51602, 22.03449, 61.69721], rel=1e-5)
    assert tip_mass_frequencies(0.570)[0] == pytest.approx(1.927204, rel=1e-6)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_no_gravity_frequencies_converge_at_order_2(element):
    """Without gravity omega_1..3 converge to the exact Euler-Bernoulli tip-mass values
    at the observed order 2 +- 0.15 (np.polyfit on 8..64 elements; shear and
    extensibility shift the limit by ~ (h/L)^2 ~ 1e-6, below the errors fitted, and
    the rotary inertia J_d = 2.5e-12 by ~ 1e-11)."""
    table = frequency_convergence(Case.paper(gravity=False), element, n_els=(8, 16, 32, 64))
    assert table.order == pytest.approx([2.0, 2.0, 2.0], abs=0.15)
    assert np.all(table.error[-1] < [1e-4, 1e-3, 3e-3])


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_first_frequency_with_gravity_matches_converged_modal_value(element):
    """With gravity, omega_1 at 32 elements agrees with the modal model at N = 14 to
    1e-4 relative (the modal model converges to 1.823417, its N = 14 value is within
    5e-6 of that; measured FE errors at 32 elements: 8e-6 Simo-Reissner with lumped
    mass, 2e-5 corotational)."""
    from modal_model.model import ModalBeam

    omega_modal = ModalBeam(Case.paper(), 14).natural_frequencies()[0]
    omega_fe = natural_frequencies(FEBeam(Case.paper(), 32, element), 1)[0]
    assert omega_fe == pytest.approx(omega_modal, rel=1e-4)


@pytest.mark.slow
@pytest.mark.accuracy
@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_first_frequency_512_elements_matches_modal_to_1e5(element, accuracy):
    """512 elements: omega_1 with gravity equals the modal N = 14 value to 1e-5 (both
    converged; the models differ physically only by shear and extensibility, ~1e-6)."""
    from modal_model.model import ModalBeam

    omega_modal = ModalBeam(Case.paper(), 14).natural_frequencies()[0]
    accuracy.check(
        f"omega_1 gravity, FE {element} 512 el. vs modal N=14",
        natural_frequencies(FEBeam(Case.paper(), 512, element), 1)[0],
        omega_modal,
        1e-5,
    )


@pytest.mark.accuracy
@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_first_frequency_32_elements_matches_heavy_column_to_1e4(element, accuracy):
    """The report's agreement row: omega_1 with gravity at 32 elements within 1e-4 of the
    shooting solution of the heavy column with tip mass (verification.exact; second-order
    elements, measured about 2e-5)."""
    from verification.exact import heavy_column_frequencies

    case = Case.paper()
    accuracy.check(
        f"omega_1 gravity, FE {element} 32 el. vs heavy-column shooting",
        natural_frequencies(FEBeam(case, 32, element), 1)[0],
        heavy_column_frequencies(case.Gamma, case.tip_mass_ratio, 1)[0],
        1e-4,
    )


def test_fem_mode_shapes_are_mass_orthonormal():
    """The returned shapes satisfy Phi^T M Phi = I to 1e-10 and Phi^T K Phi =
    diag(omega^2) to 1e-8 relative (K symmetric at v = 0)."""
    beam = FEBeam(Case.paper(), 16, "reissner")
    q_s = static_equilibrium(beam)
    omega, Phi = natural_modes(beam, 3, q_static=q_s)
    M = beam.mass_matrix.toarray()
    K = beam.tangent_stiffness(q_s).toarray()
    assert np.allclose(Phi.T @ M @ Phi, np.eye(3), atol=1e-10)
    assert np.allclose(Phi.T @ K @ Phi, np.diag(omega**2), rtol=1e-8, atol=1e-8 * omega[-1] ** 2)


def test_fem_gravity_lowers_frequency_and_buckled_state_is_rejected():
    """Compressive gravity lowers omega_1 (1.8234 < 1.9272), and beyond the buckling load
    (Gamma = 3 > Gamma_cr = 2.826 with the tip mass) natural_modes refuses the unstable
    equilibrium with a RuntimeError."""
    with_g = natural_frequencies(FEBeam(Case.paper(), 16, "corotational"), 1)[0]
    without = natural_frequencies(FEBeam(Case.paper(gravity=False), 16, "corotational"), 1)[0]
    assert with_g < without
    assert with_g == pytest.approx(1.8234, abs=5e-4) and without == pytest.approx(1.9272, abs=5e-4)
    with pytest.raises(NoSolution, match="unstable"):
        natural_frequencies(FEBeam(Case.paper(Gamma=3.0), 16, "corotational"), 1)
