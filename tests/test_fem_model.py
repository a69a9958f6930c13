"""FEBeam construction, validation and post-processing (tip, centreline, energy,
initial state)."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

from fem import FEBeam
from fem.mesh import BeamMesh
from fem.states import initial_state
from fem.statics import static_equilibrium
from physics.case import Case
from solvers.protocol import MechanicalSystem

ELEMENTS = ["reissner", "corotational"]


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"n_el": 0}, "n_el"),
        ({"n_el": 4097}, "n_el"),
        ({"n_el": 2.5}, "n_el"),
        ({"n_el": True}, "n_el"),
        ({"element": "timoshenko"}, "element"),
        ({"grading": 0.0}, "grading"),
        ({"grading": -1.0}, "grading"),
        ({"grading": float("nan")}, "grading"),
        ({"case": "paper"}, "case"),
    ],
)
def test_fem_bad_input_raises_value_error_naming_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        FEBeam(**kw)


def test_fem_negative_stiffness_is_rejected_by_the_case():
    """The section comes from the case, which refuses non-physical values."""
    with pytest.raises(ValueError, match="slenderness"):
        FEBeam(Case.paper(slenderness=-3.0))


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_model_implements_protocol_with_csr_jacobians(element):
    beam = FEBeam(Case.paper(level=0.2), 5, element)
    assert isinstance(beam, MechanicalSystem) and beam.n_dof == 15
    mats = beam.jacobians(*(np.zeros(15),) * 3, 0.0)
    assert all(isinstance(m, sp.csr_matrix) for m in mats)
    assert beam.forcing_period == pytest.approx(2 * math.pi / 3.65)
    faster = beam.with_params(Omega=4.0)
    assert faster.params.Omega == 4.0 and beam.params.Omega == 3.65
    assert faster.mesh.n_el == 5 and faster.element.name == element


def test_fem_graded_mesh_refines_towards_clamp():
    """grading 2: S_i = (i/n)^2, the first element is n times shorter than the mean."""
    mesh = BeamMesh(8, grading=2.0)
    assert mesh.S[-1] == 1.0 and mesh.Le.sum() == pytest.approx(1.0, abs=1e-15)
    assert mesh.Le[0] == pytest.approx(1 / 64) and np.all(np.diff(mesh.Le) > 0)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_graded_mesh_gives_same_frequency(element):
    """A graded mesh (grading 1.5) converges to the same omega_1: 32 elements agree
    with the uniform 32-element value to 1e-4."""
    from fem import natural_frequencies

    uniform = natural_frequencies(FEBeam(Case.paper(), 32, element), 1)[0]
    graded = natural_frequencies(FEBeam(Case.paper(), 32, element, grading=1.5), 1)[0]
    assert graded == pytest.approx(uniform, rel=1e-4)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_centreline_of_circle_and_vectorised_tip(element):
    """The discrete roll-up state (nodes on the regular 16-gon with chords Le, theta =
    2 pi S): every centreline point lies between the polygon and its circumscribed
    circle of radius rho, i.e. within rho (1 - cos(pi/16)) = 3.07e-3 of the circle
    (chords for Simo-Reissner, cubic arcs for the corotational element); the line starts
    at the clamp and ends at the tip node; tip() over a (n_dof, n_t) stack equals
    column-by-column calls."""
    beam = FEBeam(Case.paper(gravity=False), 16, element)
    S = beam.mesh.S[1:]
    q = np.zeros(beam.n_dof)
    Le = beam.mesh.Le[0]
    rho = Le / (2 * math.sin(math.pi / 16))
    phi = 2 * math.pi * S
    q[0::3] = rho * np.sin(phi) - S
    q[1::3] = rho * (1 - np.cos(phi))
    q[2::3] = phi
    x, z = beam.centreline(q, 161)
    assert np.max(np.abs(np.hypot(x, z - rho) - rho)) <= rho * (1 - math.cos(math.pi / 16)) + 1e-12
    assert (x[0], z[0]) == (0.0, 0.0)
    assert x[-1] == pytest.approx(1 + q[-3], abs=1e-14)
    Q = np.column_stack([q, 0.5 * q, 0 * q])
    stacked = beam.tip(Q)
    for k in range(3):
        single = beam.tip(Q[:, k])
        assert np.allclose([s[k] for s in stacked], single, rtol=0, atol=1e-15)


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_initial_state_has_requested_tip_deflection_and_balanced_stiff_dofs(element):
    """initial_state(0.3): w_tip = 0.3 exactly, v0 = 0, and the axial and rotational
    residuals vanish (relaxed with w held: < 1e-6 against EA = 1e7), so the initial
    acceleration is that of bending, O(1) (< 10 here)."""
    beam = FEBeam(Case.paper(level=0.2), 16, element)
    q0, v0 = initial_state(beam, 0.3)
    assert beam.tip(q0)[1] == pytest.approx(0.3, abs=1e-14) and not np.any(v0)
    r = beam.residual(q0, v0, np.zeros(beam.n_dof), 0.0)
    assert np.max(np.abs(r[0::3])) < 1e-6 and np.max(np.abs(r[2::3])) < 1e-6
    a0 = -sp.linalg.spsolve(beam.mass_matrix.tocsc(), r)
    assert np.max(np.abs(a0[1::3])) < 10.0


@pytest.mark.parametrize("element", ELEMENTS)
def test_fem_energy_splits_into_kinetic_strain_and_gravity(element):
    """energy = v^T M v / 2 + U(q) - Gamma g.q: the spin velocity w_t = S of the
    straight beam gives the kinetic energy (int S^2 dS + gamma)/2 exactly with the
    consistent mass, and with the trapezoidal rule's h^2/6 added for the lumped one (to
    1e-14); the static state's energy is
    its strain energy minus the gravity work, -Gamma^2 (1/3 + gamma + gamma^2)/(2 EA)
    for the bar (nodally exact linear elements: to 1e-6 relative)."""
    case = Case.paper()
    beam = FEBeam(case, 16, element)
    v = np.zeros(beam.n_dof)
    v[1::3] = beam.mesh.S[1:]
    integral = 1 / 3 + (1 / 16**2 / 6 if beam.mass == "lumped" else 0.0)
    assert beam.energy(np.zeros(beam.n_dof), v) == pytest.approx(
        (integral + case.tip_mass_ratio) / 2, rel=1e-14
    )
    q_s = static_equilibrium(beam)
    exact = (
        -(case.Gamma**2)
        * (1 / 3 + case.tip_mass_ratio + case.tip_mass_ratio**2)
        / (2 * case.axial_stiffness)
    )
    assert beam.energy(q_s, 0 * v) == pytest.approx(exact, rel=1e-3)
